"""magcal: attitude-independent magnetometer calibration on numpy arrays.

The sensor model is ``raw = T·B + bias + S·u`` in the sensor frame (nT): T lower-triangular from
the scale factors a, b, c and the non-orthogonality angles rho, phi, lambda (rad), bias the
hard-iron bias (nT), S (3, K) the bias per unit of each telemetry channel u_k. A fit needs only
|B| (the reference magnitude): a per-sample array, a constant, unknown (ground data), or a field
model (IGRF/WMM) at positions and times.

Arrays: vectors (N, 3) (or (3, N)), channels (N, K), times Unix UTC seconds or datetime64.
Everything here calls the C++ library (the CLI's library); see docs/python.md.
"""
from __future__ import annotations

import json as _json
from typing import Sequence

import numpy as _np

from . import _arrays
from ._magcal import (  # noqa: F401  (re-exported)
    Alignment,
    BinFit,
    BinInfo,
    BinnedFitResult,
    CalibrateOutcome,
    CalibrateRequest,
    CalibrationFile,
    CalibrationMetadata,
    Corrector,
    Dataset,
    DatasetOptions,
    Diagnostic,
    FitOptions,
    FitResult,
    MagneticModel,
    PartialSums,
    PassConfig,
    Progress,
    SensorModel,
    Sgp4,
    SimulatedPass,
    SumRequest,
    Tle,
    VectorFitResult,
    __version__,
    accumulate_chunk,
    angular_accuracy_deg,
    align_prior_channels,
    calibration_from_json,
    decimal_year,
    default_truth,
    format_calibration_summary,
    format_iso8601_utc,
    magnitude_residuals,
    parse_iso8601_utc,
    read_tle_file,
    select_best_level,
    select_tle,
    sgp4_status_message,
    teme_to_ecef,
)
from . import _magcal as _core

#: The model levels, in order (the library's names).
LEVELS = _core.MODEL_LEVELS
#: Channels the real-time Corrector (the C API's fixed-size struct) holds.
MAX_CORRECTOR_CHANNELS = _core.MAX_CORRECTOR_CHANNELS


def _frame_columns(df, names, what):
    missing = [c for c in names if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: no column {missing[0]!r} in the DataFrame "
                         f"(columns: {', '.join(map(str, df.columns))})")
    return df[list(names)].to_numpy(dtype=_np.float64)


def _inputs(raw_nT=None, channels=None, *, data=None,
            channel_names: Sequence[str] | None = None, reference_nT=None, times=None,
            model: str | None = None, positions=None, position_frame: str = "geodetic",
            tle_file: str | None = None, raw_columns: Sequence[str] = ("bx_nT", "by_nT", "bz_nT"),
            channel_columns: Sequence[str] | None = None, reference_column: str | None = None,
            time_column: str | None = None, position_columns: Sequence[str] | None = None,
            source: str = "<array>"):
    """The arrays of a data set as given, not converted (raw (N, 3) or (3, N), channels, names,
    reference (N,) or None, times (N,) Unix s or None, source); see make_dataset."""
    if data is not None:
        raw_nT = _frame_columns(data, raw_columns, "raw_columns")
        if channel_columns:
            channels = _frame_columns(data, channel_columns, "channel_columns")
            channel_names = list(channel_columns) if channel_names is None else channel_names
        if reference_column is not None:
            reference_nT = _frame_columns(data, [reference_column], "reference_column")[:, 0]
        if time_column is not None:
            if time_column not in data.columns:
                raise ValueError(f"time_column: no column {time_column!r} in the DataFrame")
            times = data[time_column]
        if position_columns is not None:
            positions = _frame_columns(data, position_columns, "position_columns")
    if raw_nT is None:
        raise ValueError("no raw magnetometer readings (raw_nT or data)")
    raw = _np.asarray(raw_nT)
    n = _arrays.num_rows3(raw, "raw_nT")
    t = None if times is None else _arrays.unix_seconds(times, n)
    ref = None
    if model is not None:
        if t is None:
            raise ValueError("a field model needs the time of each sample (times)")
        pos = None if positions is None else _arrays.rows3(positions, "positions")
        if pos is None and not tle_file:
            raise ValueError("a field model needs positions or a tle_file")
        ref = _core.reference_magnitudes(model, tle_file or "", pos, position_frame, t)
    elif isinstance(reference_nT, str):
        if reference_nT != "unknown":
            raise ValueError(f"reference_nT {reference_nT!r}: expected an array, a number or 'unknown'")
    elif reference_nT is not None and _np.ndim(reference_nT) == 0:
        ref = _np.broadcast_to(_np.float64(reference_nT), (n,))  # stride 0: no N-long array
    elif reference_nT is not None:
        ref = _np.asarray(reference_nT).reshape(-1)
    aux = None if channels is None else _np.asarray(channels)
    return raw, aux, list(channel_names or []), ref, t, source


def make_dataset(raw_nT=None, channels=None, **kwargs) -> Dataset:
    """A Dataset (copied into the library's layout) from arrays or a pandas DataFrame.

    raw_nT: (N, 3) raw magnetometer readings, sensor frame (nT). channels: (N, K) telemetry
    channels (own units), named by channel_names. The reference magnitude |B| (nT) is one of:
    reference_nT an (N,) array or a constant; "unknown" (or None without a model) for an unknown
    constant; or model ("igrf14", "wmm2025" or a coefficient file) with times and either
    positions (N, 3) (position_frame "geodetic": latitude deg, longitude deg, height above WGS84
    km; "ecef": km) or tle_file (SGP4 positions). times: (N,) Unix UTC seconds or datetime64.
    data: a DataFrame whose columns raw_columns, channel_columns, reference_column, time_column
    and position_columns give the same arrays. calibrate() reads arrays in place instead (no
    Dataset needed).
    """
    raw, aux, names, ref, t, source = _inputs(raw_nT, channels, **kwargs)
    raw = _arrays.rows3(raw, "raw_nT")
    n = raw.shape[0]
    aux = None if aux is None else _arrays.rows_k(aux, n)
    ref = None if ref is None else _arrays.vector(ref, n, "reference_nT")
    return Dataset(raw, aux, names, ref, t, source)


def load_dataset(path: str, *, field_columns: Sequence[str] = (), units: str = "",
                 counts_scale_nT: float = 0.0, check_units: bool = True, time_column: str = "",
                 aux: Sequence[str] = (), telemetry_file: str = "",
                 telemetry_time_column: str = "", max_gap_s: float = 0.0,
                 ref_column: str | None = None, ref_constant_nT: float | None = None,
                 ref_unknown: bool = False, ref_model: str | None = None, tle_file: str = "",
                 position_columns: Sequence[str] = (), compute_checksum: bool = True,
                 progress=None):
    """Reads a CSV with the CLI's reader (the flags of `magcal calibrate`, same names):
    returns (Dataset, CalibrationMetadata, warnings). Field columns in any supported unit are
    converted to nT; channels by name (aux), from the file or a telemetry CSV merged by time.
    progress: None or a function called with a magcal.Progress (phase, done, total, unit
    "bytes", finished) after each block read, as `magcal calibrate` shows it on a terminal; an
    exception it raises is raised again when the read ends."""
    if ref_column:
        reference = "column"
    elif ref_constant_nT is not None:
        reference = "constant"
    elif ref_unknown:
        reference = "unknown"
    elif ref_model:
        reference = "model"
    else:
        reference = "none"
    return _core.load_dataset(str(path), list(field_columns), units, counts_scale_nT,
                              check_units, time_column, list(aux), telemetry_file,
                              telemetry_time_column, max_gap_s, reference, ref_column or "",
                              ref_constant_nT or 0.0, ref_model or "", tle_file,
                              list(position_columns), compute_checksum, progress)


def _fixed_list(fixed):
    """fixed as [(name, value or None)]: a mapping name -> value (None: the prior's), or a
    sequence of "name" / "name=value" strings (the CLI's --fix)."""
    if not fixed:
        return []
    if hasattr(fixed, "items"):
        return [(str(k), None if v is None else float(v)) for k, v in fixed.items()]
    out = []
    for item in fixed:
        name, eq, value = str(item).partition("=")
        try:
            out.append((name.strip(), float(value) if eq else None))
        except ValueError:
            raise ValueError(f"fixed {item!r}: the value after '=' is not a number") from None
    return out


def fit_options(level: str = "full", *, reference: str = "given", loss: str = "squared",
                loss_scale_nT: float = 0.0, outlier_threshold_sigma: float = 5.0,
                max_iterations: int = 50, function_tolerance: float = 1e-12,
                parameter_tolerance: float = 1e-10, threads: int = 1,
                start_from_identity: bool = False, prior: SensorModel | None = None,
                hold: str = "", fixed=None, estimate_time_shift: bool = False,
                time_shift_max_s: float = 2.0, time_shift_grid_points: int = 41,
                temperature_channel: str = "", estimate_temperature_scale: bool = False,
                temperature_reference_degC: float = float("nan"),
                estimate_bias_drift: bool = False,
                bias_drift_reference_time_s: float = float("nan")) -> FitOptions:
    """Options of a fit (FitOptions in calibrate.h; the defaults are the library's).

    Staged calibration: prior a SensorModel whose values every parameter not estimated takes
    (its S columns in the data's channel order, or none); hold a comma list of groups held at
    the prior's values ("scale", "angles", "shape", "bias", "channels"); fixed single parameters
    ({"bias_x_nT": 120.0, "rho_rad": None} or ["bias_x_nT=120", "rho_rad"]; None / no value: the
    prior's). Model terms: estimate_time_shift (τ (s) of the channels, |τ| <= time_shift_max_s,
    profiled over time_shift_grid_points; needs strictly increasing times), temperature_channel
    (°C) with estimate_temperature_scale (k per axis, 1/°C, about temperature_reference_degC, NaN =
    the mean). estimate_bias_drift: a slow linear bias drift b(t) = b0 + drift·(t − t0)/86400
    (nT/day per axis, the CLI's --drift; needs times) about bias_drift_reference_time_s (s; NaN =
    the mean sample time): FitResult.bias_drift_nT_per_day and its 1σ.
    """
    o = _core._fit_options(level, reference, loss, loss_scale_nT, outlier_threshold_sigma,
                           max_iterations, function_tolerance, parameter_tolerance, threads,
                           start_from_identity)
    if (prior is None and not hold and not fixed and not estimate_time_shift
            and not temperature_channel and not estimate_temperature_scale
            and not estimate_bias_drift):
        return o
    return _core._with_staging(o, prior, hold, _fixed_list(fixed), estimate_time_shift,
                               time_shift_max_s, time_shift_grid_points, temperature_channel,
                               estimate_temperature_scale, temperature_reference_degC,
                               estimate_bias_drift, bias_drift_reference_time_s)


def _fix_items(hold: str = "", fixed=None) -> list:
    """hold (comma list of groups) and fixed (see fit_options) as the request's fix items."""
    items = [hold] if hold else []
    for name, value in _fixed_list(fixed):
        items.append(name if value is None else f"{name}={value!r}")
    return items


def _prior_file(prior, channel_names=()):
    """A prior (FitResult, CalibrationFile, SensorModel) as a CalibrationFile (None: none); a
    SensorModel's S columns are taken in the data's channel order (`channel_names`)."""
    if isinstance(prior, CalibrateOutcome):
        return prior.file
    if prior is None or isinstance(prior, CalibrationFile):
        return prior
    if isinstance(prior, FitResult):
        return calibration_file([prior], selected=0)
    if isinstance(prior, SensorModel):
        names = list(channel_names)[:prior.num_channels]
        names += [f"u{c}" for c in range(len(names), prior.num_channels)]
        return _core.truth_file(prior, names, [""] * len(names))
    raise TypeError("prior must be a FitResult, CalibrationFile or SensorModel")


def calibrate_request(*, level: str | None = None, loss: str = "squared",
                      loss_scale_nT: float = 0.0, outlier_threshold_sigma: float = 5.0,
                      max_iterations: int = 50, function_tolerance: float = 1e-12,
                      parameter_tolerance: float = 1e-10, threads: int = 1,
                      start_from_identity: bool = False, prior=None, hold: str = "",
                      fixed=None, estimate_time_shift: bool = False,
                      time_shift_max_s: float = 2.0, time_shift_grid_points: int = 41,
                      temperature_channel: str = "", estimate_temperature_scale: bool = False,
                      temperature_reference_degC: float = float("nan"),
                      estimate_bias_drift: bool = False,
                      bias_drift_reference_time_s: float = float("nan"), bins=None,
                      per_bin: str = "bias", check_units: bool = True,
                      correct_noise_bias: bool = True,
                      channel_names: Sequence[str] = ()) -> CalibrateRequest:
    """The CalibrateRequest of calibrate()'s keywords (the same job as `magcal calibrate`)."""
    r = CalibrateRequest()
    r.level = "" if level is None else level
    f = r.fit
    for name, value in dict(
            loss=loss, loss_scale_nT=loss_scale_nT, outlier_threshold_sigma=outlier_threshold_sigma,
            max_iterations=max_iterations, function_tolerance=function_tolerance,
            parameter_tolerance=parameter_tolerance, num_threads=threads,
            start_from_identity=start_from_identity, estimate_time_shift=estimate_time_shift,
            time_shift_max_s=time_shift_max_s, time_shift_grid_points=time_shift_grid_points,
            temperature_channel=temperature_channel,
            estimate_temperature_scale=estimate_temperature_scale,
            temperature_reference_degC=temperature_reference_degC,
            estimate_bias_drift=estimate_bias_drift,
            bias_drift_reference_time_s=bias_drift_reference_time_s).items():
        setattr(f, name, value)
    r.fit = f
    r.prior_calibration = _prior_file(prior, channel_names)
    r.fix = _fix_items(hold, fixed)
    if isinstance(bins, str):
        r.bins = bins
    elif bins is not None and _np.ndim(bins) == 0:
        r.bins = repr(float(bins))
    elif bins is not None:
        r.bin_values = _np.ascontiguousarray(_np.asarray(bins, dtype=_np.float64).reshape(-1))
    r.per_bin = per_bin
    r.correct_noise_bias = correct_noise_bias
    d = r.data
    d.check_units = check_units
    r.data = d
    return r


_REQUEST_KEYS = ("level", "loss", "loss_scale_nT", "outlier_threshold_sigma", "max_iterations",
                 "function_tolerance", "parameter_tolerance", "threads", "start_from_identity",
                 "prior", "hold", "fixed", "estimate_time_shift", "time_shift_max_s",
                 "time_shift_grid_points", "temperature_channel", "estimate_temperature_scale",
                 "temperature_reference_degC", "estimate_bias_drift",
                 "bias_drift_reference_time_s", "bins", "per_bin", "check_units",
                 "correct_noise_bias")


def _refused(outcome: CalibrateOutcome) -> CalibrateOutcome:
    if not outcome.usable:
        import warnings
        warnings.warn(f"magcal: {outcome.refusal}", CalibrationRefused, stacklevel=3)
    return outcome


class CalibrationRefused(UserWarning):
    """The calibrate job refused every level (CalibrateOutcome.usable is False; `refusal` and the
    diagnostics say why): `magcal calibrate` exits 1 on the same data."""


def _reference_source(ref, model) -> str:
    if model is not None:
        return "model"
    if ref is None:
        return "unknown-constant"
    return "constant" if getattr(ref, "strides", (1,))[0] == 0 else "column"


def calibrate(raw_nT=None, channels=None, *, data=None, progress=None,
              **options) -> CalibrateOutcome:
    """Fits the sensor model to raw readings from |B| alone: the calibrate job of the C++
    library, the one `magcal calibrate` runs (same checks, diagnostics and refusals).

    Inputs as make_dataset (raw_nT (N, 3) nT sensor frame, channels (N, K), reference_nT array /
    constant / "unknown", or model + positions/tle_file + times; or data=DataFrame / Dataset).
    level: "bias", "bias-scale", "constant", "full" (default: full with channels, else
    constant) or "all" (every level up to that, with hold-out RMSE; the best usable selected).
    loss: "squared", "huber" or "cauchy"; loss_scale_nT 0 picks 2.5 robust σ. threads: for the
    normal equations. bins: "day", "week", "month", a number of days, or an (N,) array of bin
    values, with per_bin (the groups fitted per bin). check_units: refuse a median |raw| or
    reference outside the Earth's range (the CLI's --no-unit-check is check_units=False).
    Staged calibration and model terms as fit_options (prior a FitResult, CalibrationFile or
    SensorModel whose S columns are matched to the data's channels by name; hold, fixed,
    estimate_time_shift, temperature_channel, estimate_bias_drift, ...).
    Returns a CalibrateOutcome, whatever the level: .levels (every FitResult), .selected, .file
    (the calibration file), .summary (the CLI's text), .warnings, .usable and .refusal; the
    selected level's attributes (model, sigma, status, diagnostics, ...) read through it. A
    refused outcome also raises a CalibrationRefused warning. The GIL is released during the fit;
    arrays are read in place (float64): do not modify them from another thread meanwhile.
    progress: None or a function called with a magcal.Progress after each Levenberg-Marquardt
    step; an exception it raises is raised again when the fit ends.
    """
    keys = {k: options.pop(k) for k in _REQUEST_KEYS if k in options}
    if isinstance(data, Dataset):
        if options:
            raise TypeError(f"unexpected arguments with a Dataset: {', '.join(options)}")
        request = calibrate_request(channel_names=data.channel_names, **keys)
        source = "unknown-constant" if not data.has_reference else "column"
        return _refused(_core.run_calibrate_dataset(request, data, source, progress=progress))
    raw, aux, names, ref, t, source = _inputs(raw_nT, channels, data=data, **options)
    k = _arrays.num_channels(aux, _arrays.num_rows3(raw, "raw_nT"))
    request = calibrate_request(channel_names=names or [f"u{c}" for c in range(k)], **keys)
    request.data = _reference_options(request.data, ref, options)
    ref_source = _reference_source(ref, options.get("model"))
    return _refused(_core.run_calibrate_arrays(request, raw, aux, names, ref, t, source,
                                               ref_source, progress))


def _reference_options(d: DatasetOptions, ref, options) -> DatasetOptions:
    """The request's reference, for the job's unit checks: a column named as given (its unit
    from the name: reference_nT), a constant, or a model."""
    if options.get("model") is not None:
        d.reference = "model"
        d.ref_model = str(options["model"])
    elif ref is not None and getattr(ref, "strides", (1,))[0] == 0:
        d.reference = "constant"
        d.ref_constant_nT = float(ref[0]) if len(ref) else 0.0
    elif ref is not None:
        d.reference = "column"
        d.ref_column = options.get("reference_column") or "reference_nT"
    else:
        d.reference = "unknown-constant"
    return d


def calibrate_file(path: str, *, progress=None, field_columns: Sequence[str] = (),
                   units: str = "", counts_scale_nT: float = 0.0, time_column: str = "",
                   time_units: str = "", time_offset: str = "", aux: Sequence[str] = (),
                   aux_units: Sequence[str] = (), telemetry_file: str = "",
                   telemetry_time_column: str = "", max_gap_s: float = 0.0,
                   skip_bad_rows: bool = False, ref_column: str = "", ref_constant_nT: float = 0.0,
                   ref_unknown: bool = False, ref_model: str = "", tle_file: str = "",
                   tle_satellite: str = "", tle_max_age_days: float = 14.0,
                   position_columns: Sequence[str] = (), position_units: str = "",
                   log_topic: str = "", log_instance: int = 0, log_as_logged: bool = False,
                   bin_column: str = "", **options) -> CalibrateOutcome:
    """The calibrate job on a file (CSV, PX4 ULog or ArduPilot DataFlash log), read as
    `magcal calibrate PATH` reads it: the keywords are its flags (same names, '_' for '-';
    ref_constant_nT is --ref-constant). Fit keywords as calibrate(). Returns a CalibrateOutcome.
    """
    request = calibrate_request(**{k: options.pop(k) for k in _REQUEST_KEYS if k in options})
    if options:
        raise TypeError(f"unexpected arguments: {', '.join(options)}")
    request.input = str(path)
    request.bin_column = bin_column
    d = request.data
    d.field_columns, d.units, d.counts_scale_nT = list(field_columns), units, counts_scale_nT
    d.time_column, d.time_units, d.time_offset = time_column, time_units, time_offset
    d.aux_columns, d.aux_units = list(aux), list(aux_units)
    d.telemetry_file, d.telemetry_time_column = telemetry_file, telemetry_time_column
    d.max_gap_s, d.skip_bad_rows = max_gap_s, skip_bad_rows
    d.tle_file, d.tle_satellite, d.tle_max_age_days = tle_file, tle_satellite, tle_max_age_days
    d.position_units = position_units
    if ref_model:
        d.position_columns = list(position_columns)
    d.log_topic, d.log_instance, d.log_as_logged = log_topic, log_instance, log_as_logged
    _core.choose_reference(d, ref_column, ref_constant_nT, ref_unknown, ref_model)
    request.data = d
    return _refused(_core.run_calibrate(request, progress))


def _as_dataset(raw_nT, channels, dataset_args) -> Dataset:
    data = dataset_args.pop("data", None)
    if isinstance(data, Dataset):
        return data
    return make_dataset(raw_nT, channels, data=data, **dataset_args)


def calibrate_vector(raw_nT=None, channels=None, *, attitude, b_ref_nT,
                     attitude_convention: str = "", frame: str = "ned",
                     level: str | None = None, loss: str = "squared",
                     max_iterations: int = 50, threads: int = 1,
                     mismatch_ratio: float = 10.0, noise_ratio: float = 3.0,
                     progress=None, **dataset_args) -> CalibrateOutcome:
    """Attitude-aided vector calibration: the calibrate job with vector=True (the CLI's
    --vector): fits T, bias, S and the alignment rotation θ (R_sensor_from_body = exp([θ]×)) to
    the vector residuals T·R·B_body + bias + S·u − raw, B_body = R_body_from_ref·b_ref.

    attitude: (N, 4) quaternion columns as the file gives them, read with attitude_convention
    (the CLI's --attitude-convention: comma list of scalar-first|scalar-last,
    body-to-ref|ref-to-body, hamilton|jpl; default scalar-first,body-to-ref,hamilton, PX4's
    vehicle_attitude.q). b_ref_nT: (N, 3) reference field vectors (nT) in `frame` (the frame the
    attitude rotates the body into: "ned", "ecef", "teme"). The reference magnitude is |b_ref|
    unless reference_nT is given. Other inputs as make_dataset (raw, channels, times, data=...).
    Returns a CalibrateOutcome: .fit (the selected FitResult; fit.alignment.rotation_rad and its
    1σ), .vector (its VectorFitResult: misalignment_deg, covariance_with_rotation, the scalar
    start; also read through the outcome), .vector_levels for level "all" (one per level up to
    full, constant without channels, compared by BIC).
    """
    b_ref = _arrays.rows3(b_ref_nT, "b_ref_nT")
    if dataset_args.get("reference_nT") is None and "model" not in dataset_args:
        dataset_args["reference_nT"] = _np.linalg.norm(b_ref, axis=1)
    ds = _as_dataset(raw_nT, channels, dataset_args)
    request = calibrate_request(level=level, loss=loss, max_iterations=max_iterations,
                                threads=threads, channel_names=ds.channel_names)
    request.vector = True
    request.vector_mismatch_ratio, request.vector_noise_ratio = mismatch_ratio, noise_ratio
    q = _np.ascontiguousarray(_np.asarray(attitude, dtype=_np.float64))
    return _refused(_core.run_calibrate_dataset(
        request, ds, "column", attitude=q, convention=attitude_convention,
        b_ref_nT=_np.ascontiguousarray(b_ref), frame=frame, progress=progress))


def calibrate_binned(raw_nT=None, channels=None, *, bins="day", per_bin: str = "bias",
                     level: str | None = None, loss: str = "squared", max_iterations: int = 50,
                     threads: int = 1, min_samples_per_parameter: float = 5.0, progress=None,
                     **dataset_args) -> CalibrateOutcome:
    """Joint fit of bins of samples: the calibrate job with bins (the CLI's --bins /
    --bin-column / --per-bin): the per_bin groups (comma list of scale, angles, shape, bias,
    channels) are fitted per bin, the level's other parameters shared by every bin; block
    elimination, never a dense (bins × p)² system.

    bins: "day", "week" (ISO), "month" (UTC), a number of days (e.g. 7 or "0.5"), all needing
    times; or an (N,) array of bin values (a pass or data-set id, the CLI's --bin-column).
    Inputs as make_dataset. Returns a CalibrateOutcome: .fit (the joint FitResult), .binned (the
    BinnedFitResult: each bin's label, bounds, model and 1σ, bin_parameters / bin_sigma (bins,
    9 + 3K); also read through the outcome), .file (with the bins).
    """
    ds = _as_dataset(raw_nT, channels, dataset_args)
    request = calibrate_request(level=level, loss=loss, max_iterations=max_iterations,
                                threads=threads, bins=bins, per_bin=per_bin,
                                channel_names=ds.channel_names)
    request.bin_min_samples_per_parameter = min_samples_per_parameter
    source = "column" if ds.has_reference else "unknown-constant"
    return _refused(_core.run_calibrate_dataset(request, ds, source, progress=progress))


def calibrate_sums(sums, channel_names: Sequence[str], *, reference: str = "column",
                   **options) -> CalibrateOutcome:
    """The calibrate job driven by `sums(SumRequest) -> PartialSums` (a map over chunks and a
    reduction, e.g. on Dask; magcal.dask.calibrate builds one): the same outcome as
    calibrate() on the concatenated data, to rounding. reference: "column" (each chunk has a
    reference magnitude), "constant" or "unknown-constant". Fit keywords as calibrate()."""
    request = calibrate_request(channel_names=channel_names, **options)
    d = request.data
    d.reference = reference
    request.data = d
    return _refused(_core.run_calibrate_sums(request, sums, list(channel_names), reference))


def _model_and_names(calibration):
    if isinstance(calibration, CalibrateOutcome):
        calibration = calibration.file
    if isinstance(calibration, Corrector):
        return calibration.model, list(calibration.channel_names)
    if isinstance(calibration, CalibrationFile):
        calibration = calibration.selected_level()
    if isinstance(calibration, FitResult):
        return calibration.model, list(calibration.channel_names)
    if isinstance(calibration, SensorModel):
        return calibration, []
    raise TypeError("calibration must be a FitResult, CalibrationFile, SensorModel or Corrector")


def corrector(calibration) -> Corrector:
    """The library's Corrector for a FitResult, CalibrationFile or SensorModel."""
    if isinstance(calibration, Corrector):
        return calibration
    model, names = _model_and_names(calibration)
    return Corrector(model, names)


def correct(calibration, raw_nT, channels=None) -> _np.ndarray:
    """Calibrated field B = A·(raw − bias − S·u) (nT, sensor frame), vectorised, any K.

    raw_nT (N, 3) or (3, N) (the result has the same layout), channels (N, K) in the model's
    channel order (or a DataFrame, whose columns are picked by the calibration's channel names).
    Runs the library's Corrector (the C API's arithmetic) with the GIL released.
    """
    if isinstance(calibration, Corrector):
        c, names = calibration, list(calibration.channel_names)
    else:
        model, names = _model_and_names(calibration)
        # The Corrector (the C API's arithmetic) holds up to MAX_CORRECTOR_CHANNELS channels;
        # beyond, SensorModel.correct (the same formula in the library's model class).
        c = Corrector(model, names) if model.num_channels <= MAX_CORRECTOR_CHANNELS else model
    transposed = _arrays.was_columns(raw_nT)
    raw = _arrays.rows3(raw_nT, "raw_nT")
    aux = None
    if channels is not None:
        if hasattr(channels, "columns") and names:
            channels = _frame_columns(channels, names, "channels")
        aux = _arrays.rows_k(channels, raw.shape[0])
    out = c.correct(raw, aux)
    return out.T if transposed else out


def field(times, *, model: str | MagneticModel = "igrf14", lat_deg=None, lon_deg=None,
          alt_km=None, r_ecef_km=None) -> _np.ndarray:
    """Main field B (N, 3) (nT) from IGRF/WMM at times (Unix UTC s or datetime64).

    Geodetic points (lat_deg, lon_deg, alt_km above WGS84) give B in the local north-east-down
    frame; ECEF positions r_ecef_km (N, 3) give B in ECEF. The GIL is released.
    """
    m = model if isinstance(model, MagneticModel) else MagneticModel(model)
    if r_ecef_km is not None:
        r = _arrays.rows3(r_ecef_km, "r_ecef_km")
        return m.field_ecef(decimal_year(_arrays.unix_seconds(times, r.shape[0])), r)
    if lat_deg is None or lon_deg is None or alt_km is None:
        raise ValueError("give lat_deg, lon_deg and alt_km, or r_ecef_km")
    lat = _np.atleast_1d(_np.asarray(lat_deg, dtype=_np.float64))
    n = lat.shape[0]
    lon = _np.broadcast_to(_np.asarray(lon_deg, dtype=_np.float64), (n,))
    alt = _np.broadcast_to(_np.asarray(alt_km, dtype=_np.float64), (n,))
    t = _arrays.unix_seconds(times)
    t = _np.broadcast_to(t, (n,)) if t.shape[0] == 1 else t
    return m.field_ned(decimal_year(_arrays.vector(t, n, "times")), _np.radians(lat),
                       _np.ascontiguousarray(_np.radians(lon)), _np.ascontiguousarray(alt))


def parse_tle(line1: str, line2: str, name: str = "", verify_checksum: bool = True) -> Tle:
    """Parses a two-line element set (ValueError naming the columns on a bad set)."""
    return Tle.parse(line1, line2, name, verify_checksum)


def propagate(tle: Tle, times, frame: str = "teme"):
    """SGP4 at times (Unix UTC s or datetime64): frame "teme" -> (r_km (N, 3), v_km_s (N, 3),
    status (N,)); frame "ecef" -> r_ecef_km (N, 3) (ValueError where propagation fails)."""
    s = Sgp4(tle)
    t = _arrays.unix_seconds(times)
    if frame == "teme":
        return s.propagate(t)
    if frame == "ecef":
        return s.positions_ecef_km(t)
    raise ValueError(f"frame {frame!r}: expected teme or ecef")


def simulate(**settings) -> SimulatedPass:
    """A RAX-like pass with known truth (PassConfig's settings as keywords, units in the names:
    seed, duration_s, rate_hz, field_model, noise_nT, quantization_nT, truth, ...)."""
    cfg = PassConfig()
    for k, v in settings.items():
        if not hasattr(cfg, k):
            raise ValueError(f"unknown simulation setting {k!r}")
        setattr(cfg, k, v)
    return _core.simulate_pass(cfg)


def calibration_file(results, meta: CalibrationMetadata | None = None,
                     selected: int = -1) -> CalibrationFile:
    """A calibration file of one FitResult or a list (the best level selected unless given)."""
    if isinstance(results, CalibrateOutcome):
        if meta is None:
            return results.file
        # The job's levels with the metadata given (e.g. load_dataset's); the outcome unchanged.
        return _core.make_calibration_file(meta, results.levels, results.selected_index)
    levels = [results] if isinstance(results, FitResult) else list(results)
    levels = [r.selected if isinstance(r, CalibrateOutcome) else r for r in levels]
    if meta is None:
        meta = CalibrationMetadata()
        meta.channel_names = list(levels[0].channel_names) if levels else []
        meta.channel_units = [""] * len(meta.channel_names)
        meta.reference_source = "column"
    return _core.make_calibration_file(meta, levels, selected)


def write_calibration(path: str, results, meta: CalibrationMetadata | None = None) -> None:
    """Writes the calibration JSON (the CLI's format, docs/json-schema.md) atomically."""
    f = results if isinstance(results, CalibrationFile) else calibration_file(results, meta)
    _core.write_calibration_json(f, str(path))


def read_calibration(path: str) -> CalibrationFile:
    """Reads a calibration JSON written by `magcal calibrate` or write_calibration."""
    return _core.read_calibration_json(str(path))


def export(calibration, format: str = "json", *, level: str = "", symbol_prefix: str = "magcal_cal",
           instance: int | None = None, compensation_channel: str = "",
           compensation_type: str = "", compensation_unit: str = "",
           px4_battery_instance: int = 0, source: str = "", log: str = "") -> str:
    """The calibration for flight software, by the export job `magcal export` runs: "json",
    "c-header", "px4" or "ardupilot". calibration: a CalibrateOutcome, CalibrationFile, FitResult
    or SensorModel. The keywords are the CLI's flags: level (default the selected one), instance
    (default: the slot of the flight log's magnetometer the calibration records, else 0; one
    that contradicts it is refused), compensation_channel (default: the only channel with a
    fitted S; several are refused unless one is chosen), compensation_type ("current" or
    "throttle"; default from the channel's unit), compensation_unit, px4_battery_instance, log
    (the flight log whose CAL_MAG*_ID tell PX4's slot). Refusals raise ValueError with the CLI's
    words; the CLI's warnings are raised as UserWarning."""
    f = _export_file(calibration)
    text, warned = _core.run_export(f, format, level, symbol_prefix, instance,
                                    compensation_channel, compensation_type, compensation_unit,
                                    px4_battery_instance, source, str(log))
    if warned:
        import warnings
        for w in warned:
            warnings.warn(f"magcal: {w}", UserWarning, stacklevel=2)
    return text


def _export_file(calibration) -> CalibrationFile:
    if isinstance(calibration, CalibrateOutcome):
        return calibration.file
    if isinstance(calibration, CalibrationFile):
        return calibration
    if isinstance(calibration, FitResult):
        return calibration_file([calibration], selected=0)
    if isinstance(calibration, SensorModel):
        return _core.truth_file(calibration, [f"u{c}" for c in range(calibration.num_channels)],
                                [""] * calibration.num_channels)
    raise TypeError("calibration must be a CalibrateOutcome, CalibrationFile, FitResult or "
                    "SensorModel")


def to_json_dict(results) -> dict:
    """The calibration file of `results` as the dict json.load gives for the CLI's output."""
    f = results if isinstance(results, CalibrationFile) else calibration_file(results)
    return _json.loads(f.to_json())


def _fit_from_json(text: str) -> FitResult:
    return calibration_from_json(text, "<pickle>").levels[0]


def _reduce_fit(result: FitResult):
    # Through the calibration file's JSON, which round-trips every number bit for bit.
    return _fit_from_json, (calibration_file([result], selected=0).to_json(),)


def _file_from_json(text: str) -> CalibrationFile:
    return calibration_from_json(text, "<pickle>")


def _reduce_file(f: CalibrationFile):
    return _file_from_json, (f.to_json(),)


import copyreg as _copyreg  # noqa: E402

_copyreg.pickle(FitResult, _reduce_fit)


def _outcome_from(file_json, summary, warnings, notes, usable, refusal):
    o = CalibrateOutcome()
    o.file = _file_from_json(file_json)
    o.summary, o.warnings, o.notes, o.usable, o.refusal = summary, warnings, notes, usable, refusal
    return o


def _reduce_outcome(o: CalibrateOutcome):
    return _outcome_from, (o.file.to_json(), o.summary, list(o.warnings), list(o.notes),
                           o.usable, o.refusal)


_copyreg.pickle(CalibrateOutcome, _reduce_outcome)


def _outcome_getattr(self, name):
    # The estimator's result read through the outcome: a binned fit's (bin_parameters, ...), a
    # vector fit's (misalignment_deg, ...), else the selected level's (model, sigma, status, ...).
    if name.startswith("__"):
        raise AttributeError(name)
    for extra in (self.binned, self.vector):
        if extra is not None and hasattr(extra, name):
            return getattr(extra, name)
    return getattr(self.selected, name)


CalibrateOutcome.__getattr__ = _outcome_getattr
CalibrateOutcome.fit = property(lambda self: self.selected,
                                doc="the selected FitResult (as .selected)")
_copyreg.pickle(CalibrationFile, _reduce_file)
