"""The vector and binned fits of the Python module against simulation truth (and the CLI)."""
import numpy as np
import pytest

import magcal


@pytest.fixture(scope="module")
def misaligned():
    """A RAX-like pass whose magnetometer is rotated 1.5° from the body (attitude) axes."""
    theta = np.array([0.6, -0.5, 0.62])
    return magcal.simulate(seed=3, misalignment_deg=theta / np.linalg.norm(theta) * 1.5)


def test_vector_fit_recovers_the_misalignment_within_3_sigma(misaligned):
    p = misaligned
    d = p.data
    v = magcal.calibrate_vector(d.raw_nT, d.channels, channel_names=d.channel_names,
                                attitude=p.q_teme_from_body, b_ref_nT=p.b_teme_nT, frame="teme")
    assert v.fit.usable and not v.fit.has_errors()
    al = v.fit.alignment
    assert al.estimated and al.reference_frame == "teme"
    assert np.all(al.rotation_sigma_rad > 0)
    err = np.abs(al.rotation_rad - p.misalignment_rad)
    assert np.all(err < 3 * al.rotation_sigma_rad), (err, al.rotation_sigma_rad)
    assert np.degrees(np.linalg.norm(al.rotation_rad - p.misalignment_rad)) < 0.05
    np.testing.assert_allclose(v.misalignment_deg, np.degrees(al.rotation_rad))
    # T, bias and S too.
    perr = np.abs(v.fit.parameters - p.truth.pack())
    assert np.all(perr < 3 * v.fit.sigma + 1e-12)
    # At the noise floor (per axis).
    assert al.vector_rmse_nT < 1.3 * p.noise_floor_nT
    assert v.covariance_with_rotation.shape == (len(v.fit.parameters) + 3,) * 2


def test_vector_fit_reads_the_file_conventions(misaligned):
    """The same attitude given scalar-last and reference-to-body gives the same fit."""
    p = misaligned
    d = p.data
    q = p.q_teme_from_body
    # q_body_from_ref = conjugate, written x, y, z, w.
    conj = np.column_stack([-q[:, 1], -q[:, 2], -q[:, 3], q[:, 0]])
    a = magcal.calibrate_vector(data=d, attitude=q, b_ref_nT=p.b_teme_nT, frame="teme")
    b = magcal.calibrate_vector(data=d, attitude=conj, b_ref_nT=p.b_teme_nT, frame="teme",
                                attitude_convention="scalar-last,ref-to-body")
    np.testing.assert_allclose(b.fit.alignment.rotation_rad, a.fit.alignment.rotation_rad,
                               rtol=1e-9, atol=1e-12)
    # Read with the wrong direction, the attitude does not match the magnetometer.
    bad = magcal.calibrate_vector(data=d, attitude=q, b_ref_nT=p.b_teme_nT, frame="teme",
                                  attitude_convention="ref-to-body")
    assert any(x.code == "attitude_mismatch" for x in bad.fit.diagnostics)


def test_vector_fit_refuses_bad_input(misaligned):
    p = misaligned
    d = p.data
    with pytest.raises(ValueError, match="norm"):
        magcal.calibrate_vector(data=d, attitude=2 * p.q_teme_from_body, b_ref_nT=p.b_teme_nT)
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        magcal.calibrate_vector(data=d, attitude=p.q_teme_from_body[:, :3],
                                b_ref_nT=p.b_teme_nT)
    with pytest.raises(ValueError, match="squared loss"):
        magcal.calibrate_vector(data=d, attitude=p.q_teme_from_body, b_ref_nT=p.b_teme_nT,
                                loss="huber")


def test_vector_fit_at_every_level(misaligned):
    p = misaligned
    fits = magcal.calibrate_vector(data=p.data, attitude=p.q_teme_from_body,
                                   b_ref_nT=p.b_teme_nT, frame="teme", level="all").vector_levels
    assert [v.fit.level for v in fits] == list(magcal.LEVELS)
    assert magcal.select_best_level([v.fit for v in fits]) == 3
    rmse = [v.fit.alignment.vector_rmse_nT for v in fits]
    assert rmse[0] > 2 * rmse[3]


@pytest.fixture(scope="module")
def drifting():
    """Ten days at one sample per 50 s whose bias drifts 5 nT/day on each axis."""
    return magcal.simulate(seed=11, duration_s=10 * 86400.0, rate_hz=0.02, field_model="dipole",
                           bias_drift_nT_per_day=np.array([5.0, -5.0, 5.0]))


def daily_truth(p):
    """Each UTC day's true bias: at the mean time of the day's samples."""
    t = p.data.time_s
    day = np.floor(t / 86400.0)
    start = t[0]
    out = []
    for d in np.unique(day):
        tm = t[day == d].mean()
        out.append(p.truth.bias_nT + p.bias_drift_nT_per_day * (tm - start) / 86400.0)
    return np.array(out)


def test_binned_fit_recovers_each_days_bias_within_3_sigma(drifting):
    p = drifting
    r = magcal.calibrate_binned(data=p.data, bins="day", per_bin="bias")
    assert r.fit.usable and not r.fit.has_errors()
    assert r.bin_kind == "days" and r.per_bin_groups == "bias"
    truth = daily_truth(p)
    assert len(r.bins) == len(truth) == r.bin_parameters.shape[0]
    names = r.fit.parameter_names
    ib = [names.index(n) for n in ("bias_x_nT", "bias_y_nT", "bias_z_nT")]
    est, sig = r.bin_parameters[:, ib], r.bin_sigma[:, ib]
    assert np.all(sig > 0)
    assert np.all(np.abs(est - truth) < 3 * sig), np.abs(est - truth) / sig
    # The shared part (scale, angles, S) recovers the truth too.
    shared = [j for j, f in enumerate(r.per_bin) if not f]
    perr = np.abs(r.fit.parameters[shared] - p.truth.pack()[shared])
    assert np.all(perr < 3 * r.fit.sigma[shared] + 1e-12)
    # The drift is visible: a single constant fit is worse than the binned one.
    plain = magcal.calibrate(data=p.data)
    assert r.fit.rmse_after_nT < plain.rmse_after_nT


def test_binned_fit_by_column_equals_day_bins(drifting):
    d = drifting.data
    day = np.floor(d.time_s / 86400.0)
    a = magcal.calibrate_binned(data=d, bins="day")
    b = magcal.calibrate_binned(data=d, bins=day)
    np.testing.assert_allclose(b.bin_parameters, a.bin_parameters, rtol=1e-9, atol=1e-9)
    assert [x.info.column_value for x in b.bins] == list(np.unique(day))
    with pytest.raises(ValueError, match="times"):
        magcal.calibrate_binned(d.raw_nT, d.channels, reference_nT=d.reference_nT, bins="day")
    with pytest.raises(ValueError, match="values"):
        magcal.calibrate_binned(data=d, bins=day[:-1])


def test_bias_drift_recovered_within_3_sigma():
    """30 days whose bias drifts 5 nT/day: the drift term recovers it (the CLI's --drift)."""
    drift = np.array([5.0, -5.0, 5.0])
    p = magcal.simulate(seed=21, duration_s=30 * 86400.0, rate_hz=0.02, field_model="dipole",
                        bias_drift_nT_per_day=drift)
    fit = magcal.calibrate(data=p.data, estimate_bias_drift=True)
    assert fit.usable and not fit.has_errors() and fit.has_bias_drift
    s = fit.bias_drift_sigma_nT_per_day
    assert np.all(s > 0)
    assert np.all(np.abs(fit.bias_drift_nT_per_day - drift) < 3 * s)
    assert fit.bias_drift_reference_time_s == pytest.approx(p.data.time_s.mean())
    assert fit.to_dict()["has_bias_drift"]
    plain = magcal.calibrate(data=p.data)
    assert not plain.has_bias_drift and plain.rmse_after_nT > 1.1 * fit.rmse_after_nT
    # The calibration file keeps it.
    back = magcal.calibration_from_json(magcal.calibration_file([fit]).to_json(), "<t>").levels[0]
    np.testing.assert_array_equal(back.bias_drift_nT_per_day, fit.bias_drift_nT_per_day)
