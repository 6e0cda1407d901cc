"""Synthetic calibration data generated with numpy from a known sensor model (K channels)."""
import numpy as np

import magcal


def truth(k: int = 4) -> "magcal.SensorModel":
    m = magcal.SensorModel(k)
    m.a, m.b, m.c = 1.03, 0.97, 1.02
    m.rho, m.phi, m.lambda_ = 0.01, -0.02, 0.015
    m.bias_nT = np.array([1200.0, -800.0, 450.0])
    m.s_nT_per_unit = np.tile(np.array([[1500.0], [-900.0], [600.0]]), (1, k)) * np.linspace(1, 2, k)
    return m


def chunk(seed: int, n: int, k: int = 4, field_nT: float = 45000.0, noise_nT: float = 50.0):
    """raw (n, 3) nT, channels (n, k), reference (n,) nT: random directions, |B| = field_nT."""
    rng = np.random.default_rng(seed)
    b = rng.normal(size=(n, 3))
    b *= field_nT / np.linalg.norm(b, axis=1, keepdims=True)
    u = rng.random((n, k))
    m = truth(k)
    raw = b @ m.scale_skew().T + m.bias_nT + u @ m.s_nT_per_unit.T
    raw += rng.normal(scale=noise_nT, size=(n, 3))
    return np.ascontiguousarray(raw), u, np.full(n, field_nT)


def dataset(seed: int, n: int, k: int = 4) -> "magcal.Dataset":
    raw, u, ref = chunk(seed, n, k)
    return magcal.make_dataset(raw, u, reference_nT=ref,
                               channel_names=[f"u{j}" for j in range(k)])
