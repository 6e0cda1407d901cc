"""correct() through the library's Corrector: against the CLI's `apply`, the simulation's truth,
and without copying its inputs."""
import tracemalloc

import numpy as np
import pandas as pd
import pytest

import magcal
from conftest import CHANNELS, arrays, run_cli


def test_noise_free_pass_is_inverted_exactly():
    p = magcal.simulate(duration_s=800.0, noise_nT=0.0, quantization_nT=0.0)
    d = p.data
    b = magcal.correct(p.truth, d.raw_nT, d.channels)
    np.testing.assert_allclose(b, p.b_sensor_nT, rtol=0, atol=1e-7)


def test_same_numbers_as_cli_apply(sim_csv, cli_fit):
    out = sim_csv["dir"] / "applied.csv"
    run_cli("apply", cli_fit["path"], sim_csv["csv"], "--decimals", 9, "-o", out)
    cli = pd.read_csv(out, float_precision="round_trip")[["bx_cal_nT", "by_cal_nT", "bz_cal_nT"]]
    cal = magcal.read_calibration(cli_fit["path"])
    raw, ch, _ = arrays(sim_csv["frame"])
    mine = magcal.correct(cal, raw, ch)
    np.testing.assert_allclose(mine, cli.to_numpy(), rtol=0, atol=0.6e-9)
    # Channels picked from a DataFrame by the calibration's names, any column order.
    frame = sim_csv["frame"][list(reversed(CHANNELS))]
    np.testing.assert_array_equal(magcal.correct(cal, raw, frame), mine)


def test_layouts_dtypes_and_any_k(sim_pass):
    d = sim_pass.data
    fit = magcal.calibrate(data=d)
    a = magcal.correct(fit, d.raw_nT, d.channels)
    np.testing.assert_array_equal(magcal.correct(fit, d.raw_nT.T, d.channels).T, a)
    f32 = magcal.correct(fit, d.raw_nT.astype(np.float32), d.channels.astype(np.float32))
    assert f32.dtype == np.float64
    np.testing.assert_allclose(f32, a, atol=0.1)
    # K = 1 and K = 0.
    m1 = magcal.SensorModel(1)
    m1.s_nT_per_unit = np.array([[100.0], [0.0], [-50.0]])
    raw = np.array([[1000.0, 2000.0, 3000.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(magcal.correct(m1, raw, np.array([2.0, 0.0])),
                               [[800.0, 2000.0, 3100.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(magcal.correct(magcal.SensorModel(0), raw), raw)


def test_no_copy_of_c_contiguous_float64_input():
    n = 1_000_000
    raw = np.random.default_rng(1).normal(size=(n, 3)) * 30000.0
    ch = np.random.default_rng(2).random((n, 4))
    c = magcal.corrector(magcal.SensorModel(4))
    tracemalloc.start()
    c.correct(raw, ch)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out_bytes = n * 3 * 8
    assert peak < out_bytes * 1.1  # the output only: the inputs were read in place
    tracemalloc.start()
    magcal.correct(c, raw.astype(np.float32), ch)
    _, peak32 = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak32 > 1.9 * out_bytes  # float32 is converted (a copy), as documented


def test_correct_errors(sim_pass):
    fit = magcal.calibrate(data=sim_pass.data)
    with pytest.raises(ValueError, match="4 telemetry channels"):
        magcal.correct(fit, sim_pass.data.raw_nT)
    with pytest.raises(ValueError, match="no column 'i_px'"):
        magcal.correct(fit, sim_pass.data.raw_nT, pd.DataFrame({"x": np.zeros(sim_pass.data.size)}))
    with pytest.raises(TypeError):
        magcal.correct("nope", sim_pass.data.raw_nT)


def test_twenty_channels_against_the_formula():
    rng = np.random.default_rng(4)
    m = magcal.SensorModel(20)
    m.a, m.b, m.c, m.rho, m.phi, m.lambda_ = 1.02, 0.98, 1.01, 0.01, -0.02, 0.03
    m.bias_nT = np.array([100.0, -200.0, 300.0])
    m.s_nT_per_unit = rng.normal(size=(3, 20)) * 500.0
    raw = rng.normal(size=(1000, 3)) * 30000.0
    u = rng.random((1000, 20))
    want = (raw - m.bias_nT - u @ m.s_nT_per_unit.T) @ m.correction_matrix().T
    np.testing.assert_allclose(magcal.correct(m, raw, u), want, rtol=1e-12, atol=1e-8)
    small = magcal.SensorModel(2)
    small.s_nT_per_unit = m.s_nT_per_unit[:, :2]
    np.testing.assert_allclose(small.correct(raw, u[:, :2]), magcal.correct(small, raw, u[:, :2]),
                               rtol=1e-14, atol=1e-9)
