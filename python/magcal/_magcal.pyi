"""Type stubs of the C++ extension magcal._magcal (units and frames in the names)."""
from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

__version__: str


class SensorModel:
    """raw = T·B + bias + S·u (sensor frame, nT); T from a, b, c (dimensionless) and rho, phi,
    lambda_ (rad); bias_nT (3,) nT; s_nT_per_unit (3, K) nT per channel unit."""
    a: float
    b: float
    c: float
    rho: float
    phi: float
    lambda_: float
    bias_nT: Array
    s_nT_per_unit: Array
    def __init__(self, num_channels: int = 0) -> None: ...
    @property
    def num_channels(self) -> int: ...
    def pack(self) -> Array: ...
    @staticmethod
    def unpack(parameters: ArrayLike) -> SensorModel: ...
    @staticmethod
    def parameter_names(channel_names: Sequence[str]) -> list[str]: ...
    def scale_skew(self) -> Array: ...
    def correction_matrix(self) -> Array: ...
    def is_valid(self) -> bool: ...
    def correct(self, raw_nT: ArrayLike, channels: ArrayLike | None = None) -> Array:
        """B (N, 3) nT sensor frame, any K."""


class Progress:
    """One progress report of long work, given to a `progress` callback: phase ("reading
    data.csv", "fitting, level full"), done and total (0: not known ahead) in unit ("bytes",
    "samples" or "iterations"), finished (the last report of the phase)."""
    phase: str
    done: int
    total: int
    unit: str
    finished: bool


class Dataset:
    """Samples in the library's layout: raw_nT (N, 3) nT sensor frame, channels (N, K),
    reference_nT (N,) nT or None, time_s (N,) Unix UTC s or None."""
    def __init__(self, raw_nT: ArrayLike, channels: ArrayLike | None = None,
                 channel_names: Sequence[str] = ..., reference_nT: ArrayLike | None = None,
                 time_s: ArrayLike | None = None, source: str = "<array>") -> None: ...
    @property
    def size(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def num_channels(self) -> int: ...
    @property
    def has_reference(self) -> bool:
        """True if the data set has a per-sample reference magnitude (nT)."""
    @property
    def channel_names(self) -> list[str]: ...
    @property
    def source(self) -> str: ...
    @property
    def raw_nT(self) -> Array: ...
    @property
    def channels(self) -> Array: ...
    @property
    def reference_nT(self) -> Array | None: ...
    @property
    def time_s(self) -> Array | None: ...
    def slice(self, begin: int, count: int) -> Dataset: ...


class Diagnostic:
    severity: str  # "info", "warning", "error"
    code: str
    message: str
    value: float
    threshold: float
    def to_dict(self) -> dict: ...


class FitOptions:
    """Options of a fit (calibrate.h), read/write, the library's defaults."""
    level: str
    reference: str  # "given" or "unknown"
    loss: str
    loss_scale_nT: float
    outlier_threshold_sigma: float
    max_iterations: int
    function_tolerance: float
    parameter_tolerance: float
    num_threads: int
    start_from_identity: bool
    prior: SensorModel | None
    hold: str
    estimate_time_shift: bool
    time_shift_max_s: float
    time_shift_grid_points: int
    temperature_channel: str
    estimate_temperature_scale: bool
    temperature_reference_degC: float
    estimate_bias_drift: bool
    bias_drift_reference_time_s: float
    def __init__(self) -> None: ...
    def is_valid(self) -> tuple[bool, str]: ...


class DatasetOptions:
    """How to read a data set: the flags of `magcal calibrate` (dataset_reader.h)."""
    field_columns: list[str]
    units: str
    counts_scale_nT: float
    check_units: bool
    time_column: str
    time_units: str
    time_offset: str
    aux_columns: list[str]
    aux_units: list[str]
    telemetry_file: str
    telemetry_time_column: str
    max_gap_s: float
    skip_bad_rows: bool
    reference: str  # none, column, constant, unknown-constant, model
    ref_column: str
    ref_constant_nT: float
    ref_model: str
    tle_file: str
    tle_satellite: str
    tle_max_age_days: float
    position_columns: list[str]
    position_units: str
    log_topic: str
    log_instance: int
    log_as_logged: bool
    attitude_columns: list[str]
    attitude_convention: str
    attitude_frame: str
    compute_checksum: bool
    def __init__(self) -> None: ...
    def is_valid(self) -> tuple[bool, str]: ...


class CalibrateRequest:
    """What the calibrate job needs besides the samples (calibrate_request.h)."""
    input: str
    data: DatasetOptions
    level: str
    fit: FitOptions
    prior: str
    prior_calibration: CalibrationFile | None
    fix: list[str]
    bins: str
    bin_column: str
    per_bin: str
    bin_values: Array | None
    bin_min_samples_per_parameter: float
    vector: bool
    correct_noise_bias: bool
    vector_mismatch_ratio: float
    vector_noise_ratio: float
    def __init__(self) -> None: ...
    def validate(self) -> None: ...


class CalibrateOutcome:
    """What the calibrate job returns (calibrate_job.h); the selected level's attributes (and a
    vector or binned fit's) are read through it."""
    file: CalibrationFile
    summary: str
    warnings: list[str]
    notes: list[str]
    usable: bool
    refusal: str
    levels: list[FitResult]
    selected: FitResult
    selected_index: int
    fit: FitResult
    vector_levels: list[VectorFitResult]
    vector: VectorFitResult | None
    binned: BinnedFitResult | None
    def __getattr__(self, name: str) -> Any: ...


MODEL_LEVELS: tuple[str, ...]
MAX_CORRECTOR_CHANNELS: int
def run_calibrate(request: CalibrateRequest,
                  progress: Callable[[Progress], None] | None = None) -> CalibrateOutcome: ...
def run_calibrate_arrays(request: CalibrateRequest, raw_nT: ArrayLike, channels: ArrayLike | None,
                         channel_names: Sequence[str], reference_nT: ArrayLike | None,
                         time_s: ArrayLike | None, source: str, reference_source: str,
                         progress: Callable[[Progress], None] | None = None) -> CalibrateOutcome:
    """The calibrate job on arrays read in place (DatasetView): float64 with non-negative
    strides is not copied; anything else is converted once. GIL released during the fit."""
def run_calibrate_dataset(request: CalibrateRequest, data: Dataset, reference_source: str,
                          attitude: ArrayLike | None = None, convention: str = "",
                          b_ref_nT: ArrayLike | None = None, frame: str = "ned",
                          progress: Callable[[Progress], None] | None = None) -> CalibrateOutcome: ...
def run_calibrate_sums(request: CalibrateRequest, sums: Callable[[SumRequest], PartialSums],
                       channel_names: Sequence[str], reference_source: str) -> CalibrateOutcome: ...
def truth_file(model: SensorModel, channels: Sequence[str],
               channel_units: Sequence[str]) -> CalibrationFile: ...
def choose_reference(options: DatasetOptions, ref_column: str, ref_constant_nT: float,
                     ref_unknown: bool, ref_model: str) -> None: ...
def default_level(num_channels: int) -> str: ...
def run_export(calibration: CalibrationFile, format: str, level: str = "",
               symbol_prefix: str = "magcal_cal", instance: int | None = None,
               compensation_channel: str = "", compensation_type: str = "",
               compensation_unit: str = "", px4_battery_instance: int = 0, source: str = "",
               log: str = "") -> tuple[str, list[str]]: ...
def _with_staging(options: FitOptions, prior: SensorModel | None, hold: str,
                  fixed: Sequence[tuple[str, float | None]], estimate_time_shift: bool,
                  time_shift_max_s: float, time_shift_grid_points: int,
                  temperature_channel: str, estimate_temperature_scale: bool,
                  temperature_reference_degC: float, estimate_bias_drift: bool = False,
                  bias_drift_reference_time_s: float = ...) -> FitOptions:
    """`options` with a prior, held groups ("scale,angles,shape,bias,channels"), fixed
    parameters (name, value or None = the prior's) and the model terms (τ in s, k in 1/°C)."""
def align_prior_channels(prior: SensorModel, prior_channels: Sequence[str],
                         data_channels: Sequence[str]) -> tuple[SensorModel, list[str]]:
    """The prior with its S columns in the data's channel order (S = 0 for channels it lacks)
    and the prior channels the data lack."""


class FitResult:
    """A fit at one level; parameters in parameter_names order (scales dimensionless, angles
    rad, biases nT sensor frame, S nT per channel unit); RMSEs nT."""
    level: str
    model: SensorModel
    parameters: Array
    sigma: Array
    covariance: Array
    correlation: Array
    parameter_names: list[str]
    channel_names: list[str]
    estimated: list[bool]
    reference: str  # "given" or "unknown"
    reference_nT: float
    reference_sigma_nT: float
    num_samples: int
    rmse_before_nT: float
    rmse_after_nT: float
    rmse_all_nT: float
    bic: float
    holdout_rmse_nT: float
    outliers: list[int]
    time_shift_s: float  # τ (s): the channels enter as u(t − τ); 0 without the term
    time_shift_sigma_s: float
    time_shift_profile_s: list[float]  # the start's τ grid (s)
    time_shift_profile_rmse_nT: list[float]  # RMS residual (nT) of the closed form at each τ
    temperature_channel: str
    temperature_scale_per_degC: Array  # k (3,), 1/°C: a(θ) = a·(1 + k_x(θ − θ₀)), likewise b, c
    temperature_scale_sigma_per_degC: Array
    temperature_reference_degC: float  # θ₀ (°C)
    has_bias_drift: bool
    bias_drift_nT_per_day: Array  # ḃ (3,), nT/day: bias(t) = bias + ḃ·(t − t₀)/86400
    bias_drift_sigma_nT_per_day: Array
    bias_drift_reference_time_s: float  # t₀ (s)
    alignment: Alignment  # vector fit only; else alignment.estimated is False
    diagnostics: list[Diagnostic]
    status: str  # "converged", "max-iterations", "failed", "refused"
    message: str
    iterations: int
    time_s: float
    usable: bool
    def has_errors(self) -> bool: ...
    def brief_report(self) -> str: ...
    def to_dict(self) -> dict: ...


class SumRequest:
    x: Array
    def to_vector(self) -> Array: ...
    @staticmethod
    def from_vector(v: ArrayLike) -> SumRequest: ...


class PartialSums:
    count: int
    total: int
    jtj: Array
    jtr: Array
    cost: float
    outliers: list[int]
    def __add__(self, other: PartialSums) -> PartialSums: ...
    def __iadd__(self, other: PartialSums) -> PartialSums: ...
    def to_vector(self) -> Array: ...
    @staticmethod
    def from_vector(v: ArrayLike) -> PartialSums: ...


def accumulate_chunk(chunk: Dataset, offset: int, request: SumRequest,
                     threads: int = 1) -> PartialSums: ...
def _array_layout(raw_nT: ArrayLike, channels: ArrayLike | None = None,
                  reference_nT: ArrayLike | None = None,
                  time_s: ArrayLike | None = None) -> dict[str, str]:
    """'view' (read in place), 'copy' (converted) or 'none' for each input."""
def magnitude_residuals(model: SensorModel, data: Dataset,
                        constant_reference_nT: float = 0.0) -> Array: ...
def angular_accuracy_deg(rmse_nT: float, field_nT: float) -> float: ...


class MagneticModel:
    """IGRF-14 / WMM2025 / a coefficient file; geodetic positions on WGS84."""
    def __init__(self, name_or_path: str = "igrf14") -> None: ...
    name: str
    valid_from_year: float
    valid_to_year: float
    max_degree: int
    def is_valid_at(self, decimal_year: float) -> bool: ...
    def field_ecef(self, decimal_year: ArrayLike, r_ecef_km: ArrayLike) -> Array:
        """B (N, 3) nT in ECEF at ECEF positions (N, 3) km."""
    def field_ned(self, decimal_year: ArrayLike, lat_rad: ArrayLike, lon_rad: ArrayLike,
                  height_km: ArrayLike) -> Array:
        """B (N, 3) nT in the local geodetic north-east-down frame."""


class Tle:
    name: str
    line1: str
    line2: str
    satellite_number: int
    epoch_unix_s: float
    epoch_year: int
    epoch_day_of_year: float
    inclination_rad: float
    raan_rad: float
    eccentricity: float
    arg_perigee_rad: float
    mean_anomaly_rad: float
    mean_motion_rev_day: float
    bstar_per_earth_radii: float
    @staticmethod
    def parse(line1: str, line2: str, name: str = "", verify_checksum: bool = True) -> Tle: ...


class Sgp4:
    def __init__(self, tle: Tle) -> None: ...
    init_status: int
    deep_space: bool
    tle: Tle
    def propagate(self, unix_s: ArrayLike) -> tuple[Array, Array, npt.NDArray[np.int32]]:
        """(r_teme_km (N, 3), v_teme_km_s (N, 3), status (N,))."""
    def positions_ecef_km(self, unix_s: ArrayLike) -> Array: ...


def read_tle_file(path: str, verify_checksum: bool = True) -> list[Tle]: ...
def select_tle(sets: Sequence[Tle], name_or_number: str, context: str = "") -> Tle: ...
def teme_to_ecef(unix_s: ArrayLike, r_teme_km: ArrayLike) -> Array: ...
def sgp4_status_message(status: int) -> str: ...


class Corrector:
    def __init__(self, model: SensorModel, channel_names: Sequence[str] = ...) -> None: ...
    num_channels: int
    channel_names: list[str]
    model: SensorModel
    def correction_matrix(self) -> Array: ...
    def correct(self, raw_nT: ArrayLike, channels: ArrayLike | None = None) -> Array:
        """B (N, 3) nT sensor frame from raw (N, 3) nT and channels (N, K)."""


class PassConfig:
    seed: int
    start_unix_s: float
    duration_s: float
    rate_hz: float
    tle_line1: str
    tle_line2: str
    field_model: str
    altitude_km: float
    inclination_deg: float
    raan_deg: float
    arg_latitude0_deg: float
    inertia_kg_m2: Array
    body_rate0_deg_s: Array
    sun_eci: Array
    panel_current_max_A: float
    panel_current_noise_A: float
    channel_names: list[str]
    truth: SensorModel
    noise_nT: float
    quantization_nT: float
    time_shift_s: float
    temperature_swing_degC: float
    temperature_mean_degC: float
    temperature_period_s: float
    temperature_scale_per_degC: Array
    temperature_offset_nT_per_degC: Array
    temperature_channel_name: str
    misalignment_deg: Array  # rotation vector (deg) of R_sensor_from_body
    bias_drift_nT_per_day: Array
    def is_valid(self) -> bool: ...


class SimulatedPass:
    data: Dataset
    truth: SensorModel
    b_sensor_nT: Array
    r_ecef_km: Array
    b_body_nT: Array
    b_teme_nT: Array
    q_teme_from_body: Array  # (N, 4) w, x, y, z, Hamilton
    misalignment_rad: Array
    time_shift_s: float
    temperature_scale_per_degC: Array
    temperature_reference_degC: float
    bias_drift_nT_per_day: Array
    in_eclipse: list[bool]
    noise_floor_nT: float


def simulate_pass(config: PassConfig) -> SimulatedPass: ...
def default_truth() -> SensorModel: ...


class CalibrationMetadata:
    kind: str
    magcal_version: str
    created_utc: str
    input_file: str
    input_sha256: str
    channel_names: list[str]
    channel_units: list[str]
    field_columns: list[str]
    field_unit: str
    field_scale_to_nT: float
    reference_source: str
    reference_detail: str
    reference_constant_nT: float


class CalibrationFile:
    meta: CalibrationMetadata
    levels: list[FitResult]
    selected: int
    def selected_level(self) -> FitResult: ...
    def to_json(self) -> str: ...


def make_calibration_file(meta: CalibrationMetadata, levels: Sequence[FitResult],
                          selected: int = -1) -> CalibrationFile: ...
def select_best_level(levels: Sequence[FitResult]) -> int: ...
def calibration_from_json(text: str, source: str = "<string>") -> CalibrationFile: ...
def read_calibration_json(path: str) -> CalibrationFile: ...
def write_calibration_json(file: CalibrationFile, path: str) -> None: ...
def format_calibration_summary(file: CalibrationFile) -> str: ...
def reference_magnitudes(model: str, tle_file: str, positions: ArrayLike | None, frame: str,
                         unix_s: ArrayLike) -> Array: ...
def parse_iso8601_utc(text: str, context: str = "") -> float: ...
def format_iso8601_utc(unix_s: float, decimals: int = 3) -> str: ...
def decimal_year(unix_s: ArrayLike) -> Array: ...
def load_dataset(path: str, field_columns: Sequence[str], units: str, counts_scale_nT: float,
                 check_units: bool, time_column: str, aux_columns: Sequence[str],
                 telemetry_file: str, telemetry_time_column: str, max_gap_s: float,
                 reference: str, ref_column: str, ref_constant_nT: float, ref_model: str,
                 tle_file: str, position_columns: Sequence[str],
                 compute_checksum: bool,
                 progress: Callable[[Progress], None] | None = None) -> tuple[Dataset, CalibrationMetadata, list[str]]: ...


class Alignment:
    """R_sensor_from_body = exp([θ]×) of the attitude-aided vector fit."""
    estimated: bool
    rotation_rad: Array  # θ (3,), rad
    rotation_sigma_rad: Array
    reference_frame: str
    attitude_convention: str
    vector_rmse_nT: float
    vector_rmse_start_nT: float
    def sensor_from_body(self) -> Array: ...


class VectorFitResult:
    fit: FitResult
    scalar: FitResult
    covariance_with_rotation: Array  # (9 + 3K + 3)², packed model then θ
    start_sensor_from_body: Array
    start_rmse_nT: float
    misalignment_deg: Array
    misalignment_sigma_deg: Array


class BinInfo:
    label: str
    begin_s: float
    end_s: float
    column_value: float
    num_samples: int


class BinFit:
    info: BinInfo
    model: SensorModel
    parameters: Array
    sigma: Array
    covariance: Array
    reference_nT: float
    rmse_nT: float


class BinnedFitResult:
    fit: FitResult
    per_bin: list[bool]
    per_bin_groups: str
    bin_kind: str  # "days", "week", "month", "column"
    bins: list[BinFit]
    bin_parameters: Array  # (bins, 9 + 3K)
    bin_sigma: Array  # (bins, 9 + 3K)



