"""numpy conventions of the magcal package (front-end only: no calibration logic here).

Samples are rows: vectors are (N, 3) arrays (a (3, N) array is accepted and transposed),
channels (N, K). float64 and float32 are accepted; a C-contiguous float64 (N, 3) array reaches
the library without a copy. Times are Unix UTC seconds (float) or numpy datetime64 / pandas
timestamps.
"""
from __future__ import annotations

import numpy as np

_NS_PER_S = 1e9


def rows3(a, name: str = "array") -> np.ndarray:
    """(N, 3) float64 C-contiguous view or copy of `a` ((N, 3) or (3, N))."""
    a = np.asarray(a)
    if a.ndim != 2 or (a.shape[1] != 3 and a.shape[0] != 3):
        raise ValueError(f"{name} must be an (N, 3) or (3, N) array, got shape {a.shape}")
    if a.shape[1] != 3:
        a = a.T
    return np.ascontiguousarray(a, dtype=np.float64)


def num_rows3(a, name: str = "array") -> int:
    """N of an (N, 3) or (3, N) array (an (3, 3) one is read as rows)."""
    if a.ndim != 2 or (a.shape[1] != 3 and a.shape[0] != 3):
        raise ValueError(f"{name} must be an (N, 3) or (3, N) array, got shape {a.shape}")
    return a.shape[0] if a.shape[1] == 3 else a.shape[1]


def num_channels(a, n: int) -> int:
    """K of channels given as None, (N,), (N, K) or (K, N) (the rule calibrate_arrays uses)."""
    if a is None:
        return 0
    if a.ndim == 1:
        return 1
    if a.ndim != 2:
        raise ValueError(f"channels must be an (N, K) array, got shape {a.shape}")
    return a.shape[1] if (a.shape[0] == n or a.shape[1] != n) else a.shape[0]


def was_columns(a) -> bool:
    """True if `a` is (3, N) with N != 3 (the result is then returned as (3, N) too)."""
    a = np.asarray(a)
    return a.ndim == 2 and a.shape[0] == 3 and a.shape[1] != 3


def rows_k(a, n: int, name: str = "channels") -> np.ndarray:
    """(N, K) float64 C-contiguous; a 1-D array of N values is one channel."""
    a = np.asarray(a)
    if a.ndim == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2:
        raise ValueError(f"{name} must be an (N, K) array, got shape {a.shape}")
    if a.shape[0] != n and a.shape[1] == n:
        a = a.T
    if a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} rows but there are {n} samples")
    return np.ascontiguousarray(a, dtype=np.float64)


def vector(a, n: int | None = None, name: str = "array") -> np.ndarray:
    a = np.ascontiguousarray(np.asarray(a, dtype=np.float64).reshape(-1))
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} values but there are {n} samples")
    return a


def unix_seconds(t, n: int | None = None, name: str = "times") -> np.ndarray:
    """Unix UTC seconds (float64) from numbers, numpy datetime64 or pandas timestamps."""
    if hasattr(t, "to_numpy"):  # pandas Series / Index
        t = t.to_numpy()
    a = np.asarray(t)
    if a.ndim == 0:
        a = a.reshape(1)
    if np.issubdtype(a.dtype, np.datetime64):
        ns = a.astype("datetime64[ns]").astype(np.int64)
        if np.any(np.isnat(a)):
            raise ValueError(f"{name} holds NaT (a missing time)")
        out = ns / _NS_PER_S
    else:
        out = a.astype(np.float64)
    return vector(out, n, name)
