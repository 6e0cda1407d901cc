"""magcal.calibrate against the CLI (the same library on the same numbers) and the simulation."""
import threading

import numpy as np
import pytest

import magcal
from conftest import CHANNELS, arrays


def packed(level_json):
    return np.array(level_json["packed"], dtype=float)


def test_same_numbers_as_the_cli(sim_csv, cli_fit):
    raw, ch, ref = arrays(sim_csv["frame"])
    fit = magcal.calibrate(raw, ch, channel_names=CHANNELS, reference_nT=ref)
    level = cli_fit["json"]["levels"][0]
    assert fit.status == level["summary"]["status"] == "converged"
    # Same doubles in, same library: the same bits out.
    np.testing.assert_array_equal(fit.parameters, packed(level))
    np.testing.assert_array_equal(fit.sigma, np.array(level["packed_sigma"], dtype=float))
    np.testing.assert_array_equal(fit.covariance, np.array(level["covariance"], dtype=float))
    assert fit.rmse_after_nT == level["metrics"]["rmse_after_nT"]
    assert fit.bic == level["metrics"]["bic"]
    assert fit.parameter_names == level["parameter_names"]
    # The calibration file the module writes is the CLI's, apart from provenance.
    mine = magcal.to_json_dict(fit)["levels"][0]
    assert mine["packed"] == level["packed"] and mine["metrics"] == level["metrics"]


def test_dataframe_by_column_names_equals_arrays(sim_csv):
    f = sim_csv["frame"]
    a = magcal.calibrate(data=f, channel_columns=CHANNELS, reference_column="bref_nT")
    raw, ch, ref = arrays(f)
    b = magcal.calibrate(raw.T, ch, channel_names=CHANNELS, reference_nT=ref)  # (3, N) input
    c = magcal.calibrate(raw.astype(np.float32), ch.astype(np.float32), reference_nT=ref,
                         channel_names=CHANNELS)
    np.testing.assert_array_equal(a.parameters, b.parameters)
    assert a.channel_names == CHANNELS
    # float32 rounds the inputs (128 nT quantisation survives; currents lose digits).
    np.testing.assert_allclose(c.parameters, a.parameters, rtol=1e-3, atol=3 * a.sigma.max())


def test_recovers_the_truth_within_3_sigma(sim_pass):
    d = sim_pass.data
    fit = magcal.calibrate(data=d)
    assert fit.usable and not fit.has_errors()
    err = np.abs(fit.parameters - sim_pass.truth.pack())
    assert np.all(err < 3 * fit.sigma + 1e-12)
    assert abs(fit.rmse_after_nT / sim_pass.noise_floor_nT - 1) < 0.05


def test_every_level_and_all(sim_pass):
    d = sim_pass.data
    outcome = magcal.calibrate(data=d, level="all")
    fits = outcome.levels  # one result type whatever the level: every level inside it
    assert [f.level for f in fits] == list(magcal.LEVELS)
    assert all(f.holdout_rmse_nT > 0 for f in fits)
    assert fits[-1].rmse_after_nT < fits[0].rmse_after_nT
    for f in fits:
        single = magcal.calibrate(data=d, level=f.level)
        np.testing.assert_array_equal(single.parameters, f.parameters)
    assert magcal.select_best_level(fits) == 3
    assert outcome.selected_index == 3 and outcome.selected.level == "full" and outcome.usable


def test_constant_reference_equals_constant_array(sim_pass):
    d = sim_pass.data
    a = magcal.calibrate(d.raw_nT, d.channels, reference_nT=45000.0, level="constant")
    b = magcal.calibrate(d.raw_nT, d.channels, reference_nT=np.full(d.size, 45000.0),
                         level="constant")
    np.testing.assert_array_equal(a.parameters, b.parameters)


def test_unknown_reference_fixes_a_and_estimates_r():
    def ground(t, r):
        return np.array([19000.0, -1500.0, 44600.0])
    p = magcal.simulate(duration_s=3000.0, field_model="dipole")
    raw = p.data.raw_nT
    fit = magcal.calibrate(raw, reference_nT="unknown", level="constant")
    assert fit.reference == "unknown" and fit.reference_nT > 0
    assert fit.model.a == 1.0 and fit.sigma[0] == 0.0


def test_model_positions_and_times_reference(sim_csv):
    f = sim_csv["frame"]
    ds = magcal.make_dataset(data=f, channel_columns=CHANNELS, model="igrf14",
                             time_column="unix_s", position_columns=["lat_deg", "lon_deg", "alt_km"])
    # The simulation's reference is IGRF-14 along the same track.
    np.testing.assert_allclose(ds.reference_nT, f["bref_nT"].to_numpy(), rtol=1e-9)
    t = f["time_utc"].str.rstrip("Z").astype("datetime64[ns]")
    ds2 = magcal.make_dataset(data=f, channel_columns=CHANNELS, model="igrf14", times=t,
                              positions=f[["lat_deg", "lon_deg", "alt_km"]].to_numpy())
    np.testing.assert_allclose(ds2.reference_nT, ds.reference_nT, rtol=1e-12)
    fit = magcal.calibrate(data=ds)
    assert fit.usable


def test_cli_model_reference_same_numbers(sim_csv):
    out = sim_csv["dir"] / "model.json"
    from conftest import run_cli
    import json
    run_cli("calibrate", sim_csv["csv"], "--aux", ",".join(CHANNELS), "--ref-model", "igrf",
            "--position-columns", "lat_deg,lon_deg,alt_km", "--time-column", "unix_s", "-o", out)
    cli = json.loads(out.read_text())["levels"][0]
    f = sim_csv["frame"]
    fit = magcal.calibrate(data=f, channel_columns=CHANNELS, model="igrf", time_column="unix_s",
                           position_columns=["lat_deg", "lon_deg", "alt_km"])
    np.testing.assert_array_equal(fit.parameters, packed(cli))


@pytest.mark.parametrize("loss", ["huber", "cauchy"])
def test_robust_loss_and_threads(sim_pass, loss):
    d = sim_pass.data
    raw = d.raw_nT.copy()
    rng = np.random.default_rng(3)
    bad = rng.choice(d.size, 40, replace=False)
    raw[bad] *= 1.2  # |B| off by ~8000 nT
    plain = magcal.calibrate(raw, d.channels, reference_nT=d.reference_nT)
    robust = magcal.calibrate(raw, d.channels, reference_nT=d.reference_nT, loss=loss)
    two = magcal.calibrate(raw, d.channels, reference_nT=d.reference_nT, loss=loss, threads=2)
    truth = sim_pass.truth.pack()
    assert np.abs(robust.parameters - truth)[6:9].max() < np.abs(plain.parameters - truth)[6:9].max()
    assert set(bad) <= set(robust.outliers)
    np.testing.assert_allclose(two.parameters, robust.parameters, rtol=1e-9)


def test_to_dict_and_diagnostics(sim_pass):
    d = sim_pass.data
    fit = magcal.calibrate(d.raw_nT[:60], d.channels[:60], reference_nT=d.reference_nT[:60])
    dd = fit.to_dict()
    assert dd["status"] == fit.status
    assert set(dd["parameters"]) == set(fit.parameter_names)
    assert dd["diagnostics"] == [x.to_dict() for x in fit.diagnostics]
    assert any(x.code == "too_few_samples" for x in fit.diagnostics)
    np.testing.assert_array_equal(dd["correlation"], fit.correlation)


def test_gil_is_released_during_the_fit():
    p = magcal.simulate(duration_s=40000.0)
    d = p.data
    ticks = []
    t = threading.Thread(target=lambda: magcal.calibrate(data=d))
    t.start()
    while t.is_alive():
        ticks.append(1)
        threading.Event().wait(0.001)
    t.join()
    assert len(ticks) > 5  # the main thread ran while the fit did


def test_input_errors_are_value_errors_with_the_library_message(sim_pass):
    d = sim_pass.data
    with pytest.raises(ValueError, match=r"level: 'fancy': expected bias, bias-scale, constant, full or all"):
        magcal.calibrate(d.raw_nT, reference_nT=d.reference_nT, level="fancy")
    with pytest.raises(ValueError, match="unknown loss function 'l1'"):
        magcal.calibrate(d.raw_nT, reference_nT=d.reference_nT, loss="l1")
    raw = d.raw_nT.copy()
    raw[17, 1] = np.nan
    with pytest.raises(ValueError, match="18|17"):
        magcal.calibrate(raw, reference_nT=d.reference_nT)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        magcal.calibrate(np.zeros((10, 4)))
    with pytest.raises(ValueError, match="no column 'bx_nT'"):
        import pandas as pd
        magcal.calibrate(data=pd.DataFrame({"x": [1.0]}))
    with pytest.raises(ValueError, match="max_iterations|fit options"):
        magcal.calibrate(d.raw_nT, reference_nT=d.reference_nT, max_iterations=0)


def _shifted_pass(tau_s, n=12000, dt_s=0.25, seed=3):
    """Random field directions at |B| = 45000 nT, smooth channels; the readings see the channels
    tau_s late (u(t - tau)), as a lagging telemetry clock does."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt_s
    b = rng.normal(size=(n, 3))
    b *= 45000.0 / np.linalg.norm(b, axis=1, keepdims=True)
    periods = np.array([37.0, 53.0])
    u_of = lambda tt: 1.0 + 0.8 * np.sin(2 * np.pi * tt[:, None] / periods)  # noqa: E731
    truth = magcal.SensorModel(2)
    truth.a, truth.b, truth.c = 1.02, 0.98, 1.01
    truth.bias_nT = np.array([500.0, -300.0, 200.0])
    truth.s_nT_per_unit = np.array([[900.0, -400.0], [-600.0, 700.0], [300.0, 500.0]])
    raw = b @ truth.scale_skew().T + truth.bias_nT + u_of(t - tau_s) @ truth.s_nT_per_unit.T
    raw += rng.normal(scale=5.0, size=raw.shape)
    return t, raw, u_of(t), truth


def test_time_shift_term_recovers_the_simulated_lag():
    t, raw, u, truth = _shifted_pass(0.6)
    fit = magcal.calibrate(raw, u, reference_nT=45000.0, times=t, estimate_time_shift=True,
                           time_shift_max_s=2.0)
    assert fit.usable, fit.message
    assert abs(fit.time_shift_s - 0.6) < 5 * fit.time_shift_sigma_s + 1e-3, fit.time_shift_s
    np.testing.assert_allclose(fit.model.s_nT_per_unit, truth.s_nT_per_unit, atol=5.0)
    plain = magcal.calibrate(raw, u, reference_nT=45000.0)
    assert fit.rmse_after_nT < 0.5 * plain.rmse_after_nT  # the lag is what the plain fit misses
    assert len(fit.time_shift_profile_s) == 41


def test_prior_hold_and_fixed_keep_their_values():
    t, raw, u, truth = _shifted_pass(0.0)
    prior = magcal.SensorModel(2)
    prior.a, prior.b, prior.c = truth.a, truth.b, truth.c
    prior.bias_nT = truth.bias_nT + np.array([30.0, 0.0, 0.0])
    fit = magcal.calibrate(raw, u, reference_nT=45000.0, prior=prior, hold="shape,bias",
                           fixed=["s_x_u1=-400"])
    assert fit.usable
    assert (fit.model.a, fit.model.b, fit.model.c) == (truth.a, truth.b, truth.c)
    np.testing.assert_array_equal(fit.model.bias_nT, prior.bias_nT)
    assert fit.model.s_nT_per_unit[0, 1] == -400.0
    assert fit.estimated == [False] * 9 + [True, True, True, False, True, True]
    assert fit.sigma[:9].tolist() == [0.0] * 9
    with pytest.raises(ValueError, match="fix: 'nonsense' is neither a parameter group nor a parameter of this model"):
        magcal.calibrate(raw, u, reference_nT=45000.0, fixed={"nonsense": 1.0})
