"""Fits over data no single process holds, with Dask (and fleets of independent fits).

The fit of magcal is a sequence of passes over the data, each a sum over samples (normal
equations JᵀWJ, JᵀWr and the cost at a parameter vector; counts and channel moments; residual
sums, outliers and direction coverage) or a bounded deterministic subsample (the closed-form
start's rows, the robust σ's residuals): see magcal/estimation/partial_sums.h. Here every pass
is a map of ``accumulate_chunk`` over the partitions and a tree reduction of the small sums; the
Levenberg–Marquardt driver is the library's (``calibrate_from_sums``), so the distributed fit is
the in-memory fit of the concatenated data, to rounding.

No worker holds more than its partitions: with ``persist=True`` (default) each partition is
converted once to the library's layout and kept where it was computed; with ``persist=False``
every pass recomputes the partitions from their source (for data larger than the cluster's
memory, e.g. files read per pass or data generated per partition).
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

import dask
from dask.delayed import Delayed, delayed

import magcal as _mc


def _as_dataset(part, spec: dict) -> "_mc.Dataset":
    """A partition (pandas DataFrame, Dataset or dict of arrays) as a magcal Dataset."""
    if isinstance(part, _mc.Dataset):
        return part
    if isinstance(part, dict):
        return _mc.make_dataset(**{**spec.get("array_args", {}), **part})
    return _mc.make_dataset(data=part, **spec.get("frame_args", {}))


def _size(ds) -> int:
    return len(ds)


def _accumulate(ds, offset: int, request, threads: int):
    return _mc.accumulate_chunk(ds, int(offset), request, threads)


def _add(*parts):
    total = parts[0] + parts[1] if len(parts) > 1 else parts[0]
    for p in parts[2:]:
        total += p
    return total


def _tree_sum(items: list, split_every: int):
    while len(items) > 1:
        items = [delayed(_add, pure=True)(*items[i:i + split_every])
                 for i in range(0, len(items), split_every)]
    return items[0]


def _chunks_of(data, raw_nT, channels, reference_nT, times, spec) -> list:
    """Delayed Datasets, one per partition / block / delayed chunk."""
    if data is not None:
        if hasattr(data, "to_delayed") and hasattr(data, "npartitions"):  # dask DataFrame
            return [delayed(_as_dataset, pure=True)(p, spec) for p in data.to_delayed()]
        if isinstance(data, (list, tuple)):
            return [delayed(_as_dataset, pure=True)(p, spec) for p in data]
        raise TypeError("data must be a dask DataFrame or a list of delayed chunks")
    import dask.array as da
    if not isinstance(raw_nT, da.Array):
        raise TypeError("raw_nT must be a dask array (N, 3) chunked along samples only")
    if raw_nT.ndim != 2 or raw_nT.shape[1] != 3:
        raise ValueError(f"raw_nT must be (N, 3), got {raw_nT.shape}")
    raw = raw_nT.rechunk({1: 3})
    rows = raw.chunks[0]
    def blocks(a, ndim):
        if a is None:
            return [None] * len(rows)
        if not isinstance(a, da.Array):
            a = da.from_array(np.asarray(a), chunks=(rows,) + ((-1,) if ndim == 2 else ()))
        a = a.rechunk((rows,) + ((a.shape[1],) if a.ndim == 2 else ()))
        return [b for b in a.to_delayed().ravel()]
    raws = list(raw.to_delayed().ravel())
    chs = blocks(channels, 2)
    refs = blocks(reference_nT, 1)
    ts = blocks(times, 1)
    args = spec.get("array_args", {})
    out = []
    for r, c, ref, t in zip(raws, chs, refs, ts):
        part = dict(raw_nT=r, channels=c, times=t)
        if ref is not None:
            part["reference_nT"] = ref
        out.append(delayed(_mc.make_dataset, pure=True)(**{**args, **part}))
    return out


def _current_client():
    try:
        from distributed import get_client
        return get_client()
    except (ImportError, ValueError):
        return None


class DistributedProblem:
    """The partitions of one data set as delayed (or persisted) Datasets, their offsets, and
    the sum function the library's driver calls.

    With a distributed client and persist=True, each partition is computed once and every
    pass's task for it is pinned to the worker that holds it (no work stealing of partitions:
    no worker ever receives another's partition); only the small sums travel."""

    def __init__(self, chunks: list, *, persist: bool = True, split_every: int = 8,
                 threads: int = 1, client=None):
        self.split_every = max(2, int(split_every))
        self.threads = int(threads)
        self.client = client if client is not None else (_current_client() if persist else None)
        self.passes = 0
        if self.client is not None:
            from distributed import wait
            self.futures = self.client.compute(chunks)
            wait(self.futures)
            who = self.client.who_has(self.futures)
            self.homes = [list(who[f.key]) for f in self.futures]
            sizes = self.client.gather(
                [self.client.submit(_size, f, pure=False, workers=h, allow_other_workers=False)
                 for f, h in zip(self.futures, self.homes)])
            self.chunks = None
        else:
            if persist:
                chunks = list(dask.persist(*chunks))
            self.chunks = chunks
            sizes = dask.compute(*[delayed(_size, pure=True)(c) for c in chunks])
        self.sizes = [int(s) for s in sizes]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)[:-1]]).astype(int).tolist()

    @property
    def num_samples(self) -> int:
        return int(sum(self.sizes))

    def first(self, fn):
        """fn(first partition), computed where the partition is."""
        if self.client is not None:
            return self.client.submit(fn, self.futures[0], pure=False, workers=self.homes[0],
                                      allow_other_workers=False).result()
        return dask.compute(delayed(fn, pure=True)(self.chunks[0]))[0]

    def sums(self, request):
        """The reduced PartialSums of every partition for one request (one Dask computation)."""
        self.passes += 1
        if self.client is not None:
            c = self.client
            req = c.scatter(request, broadcast=True)
            parts = [c.submit(_accumulate, f, off, req, self.threads, pure=False, workers=h,
                              allow_other_workers=False)
                     for f, off, h in zip(self.futures, self.offsets, self.homes)]
            while len(parts) > 1:
                parts = [c.submit(_add, *parts[i:i + self.split_every], pure=False)
                         for i in range(0, len(parts), self.split_every)]
            return parts[0].result()
        req = delayed(request)  # one copy in the graph, shared by every task
        parts = [delayed(_accumulate, pure=True)(c, off, req, self.threads)
                 for c, off in zip(self.chunks, self.offsets)]
        (total,) = dask.compute(_tree_sum(parts, self.split_every))
        return total


def calibrate(data=None, *, raw_nT=None, channels=None, reference_nT=None, times=None,
              channel_names: Sequence[str] | None = None, level: str | None = None,
              loss: str = "squared", loss_scale_nT: float = 0.0,
              outlier_threshold_sigma: float = 5.0, max_iterations: int = 50,
              function_tolerance: float = 1e-12, parameter_tolerance: float = 1e-10,
              threads: int = 1, persist: bool = True, split_every: int = 8,
              raw_columns: Sequence[str] = ("bx_nT", "by_nT", "bz_nT"),
              channel_columns: Sequence[str] | None = None, reference_column: str | None = None,
              unknown_reference: bool | None = None, prior=None, hold: str = "", fixed=None,
              **array_args) -> "_mc.CalibrateOutcome":
    """Calibrates data spread over a Dask cluster: the library's calibrate job through partial
    sums, the same outcome as magcal.calibrate on the concatenated data (to rounding).

    data: a dask DataFrame (columns raw_columns, channel_columns, reference_column; one
    partition per task) or a list of dask.delayed chunks (each a magcal.Dataset, a pandas
    DataFrame with those columns, or a dict of make_dataset arguments). Or dask arrays:
    raw_nT (N, 3) nT, channels (N, K), reference_nT (N,) nT (a number for a constant), times.
    Without a reference the constant |B| is unknown (estimated). level, loss and the other
    options as magcal.calibrate; returns a CalibrateOutcome (level "all": every level with its
    hold-out RMSE in .levels, the best usable selected), with the job's diagnostics,
    plausibility checks and usable decision. Uses the current Dask client (or scheduler); each
    pass is one Dask computation.
    Staged calibration as magcal.calibrate: prior (a FitResult, CalibrationFile or SensorModel,
    matched to the channels by name), hold and fixed run through the sums. The model terms
    (estimate_time_shift, estimate_temperature_scale, estimate_bias_drift), bins and the vector
    fit are refused with a ValueError naming the option: they need the samples in one process
    (the time shift interpolates neighbouring samples across partition edges); fit them in
    memory.
    """
    terms = {key: array_args.pop(key) for key in _mc._REQUEST_KEYS if key in array_args}
    constant_reference = None
    spec: dict[str, Any] = {
        "frame_args": dict(raw_columns=raw_columns, channel_columns=channel_columns,
                           reference_column=reference_column, channel_names=channel_names),
        "array_args": dict(channel_names=channel_names, **array_args),
    }
    if reference_nT is not None and np.ndim(reference_nT) == 0 and not hasattr(reference_nT, "chunks"):
        constant_reference = reference_nT
        spec["frame_args"]["reference_nT"] = reference_nT
        spec["array_args"]["reference_nT"] = reference_nT
        reference_nT = None
    chunks = _chunks_of(data, raw_nT, channels, reference_nT, times, spec)
    if not chunks:
        raise ValueError("no partitions")
    problem = DistributedProblem(chunks, persist=persist, split_every=split_every,
                                 threads=threads)
    # Channel names and reference mode from the first partition (the others must agree; the
    # kData pass checks every partition's channel count and reference).
    names, k, has_ref = problem.first(_first_info)
    if unknown_reference is None:
        unknown_reference = not has_ref
    request = _mc.calibrate_request(
        level=level, loss=loss, loss_scale_nT=loss_scale_nT,
        outlier_threshold_sigma=outlier_threshold_sigma, max_iterations=max_iterations,
        function_tolerance=function_tolerance, parameter_tolerance=parameter_tolerance,
        threads=threads, prior=prior, hold=hold, fixed=fixed, channel_names=names, **terms)
    d = request.data
    if unknown_reference:
        d.reference = "unknown-constant"
    elif constant_reference is not None:
        d.reference, d.ref_constant_nT = "constant", float(constant_reference)
    else:
        d.reference, d.ref_column = "column", reference_column or "reference_nT"
    request.data = d
    # The job's passes through the partial sums: the fit (or every level with its hold-out),
    # the plausibility checks and the usable decision are the job's, as in memory.
    return _mc._refused(_mc._core.run_calibrate_sums(request, problem.sums, list(names),
                                                     d.reference))


def _first_info(ds):
    return list(ds.channel_names), ds.num_channels, ds.has_reference


def _fit_unit(unit_data, options: dict):
    if isinstance(unit_data, (list, tuple)):
        import pandas as pd
        frames = [d for d in unit_data]
        if all(isinstance(d, pd.DataFrame) for d in frames):
            unit_data = pd.concat(frames, ignore_index=True)
        else:
            raise TypeError("a unit's list of chunks must be pandas DataFrames")
    if callable(unit_data):
        unit_data = unit_data()
    if isinstance(unit_data, _mc.Dataset):
        return _mc.calibrate(data=unit_data, **options.get("fit", {}))
    return _mc.calibrate(data=unit_data, **options.get("frame", {}), **options.get("fit", {}))


def calibrate_fleet(units: Mapping[str, Any], *, raw_columns=("bx_nT", "by_nT", "bz_nT"),
                    channel_columns=None, reference_column=None, reference_nT=None,
                    **fit_options) -> dict:
    """Fleet mode: many units (satellites, vehicles) calibrated independently, in parallel, one
    in-memory fit per unit on whichever worker loads its data.

    units: name -> a delayed object (or callable) giving a pandas DataFrame or magcal.Dataset,
    a pandas DataFrame, a Dataset, or a list of DataFrames (one unit's files, concatenated).
    Column and fit options as magcal.calibrate. Returns name -> CalibrateOutcome.
    """
    options = {
        "frame": dict(raw_columns=raw_columns, channel_columns=channel_columns,
                      reference_column=reference_column, reference_nT=reference_nT),
        "fit": fit_options,
    }
    tasks = {name: delayed(_fit_unit, pure=True)(data, options) for name, data in units.items()}
    (results,) = dask.compute(tasks)
    return dict(results)
