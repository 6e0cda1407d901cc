"""IGRF/WMM on arrays against published values; TLE parsing and SGP4 against python-sgp4
(Vallado's reference implementation, an independent code)."""
import os

import numpy as np
import pytest

import magcal

# WMM2025 Technical Report test points (NOAA NCEI / BGS): year, h_km, lat, lon, X, Y, Z (nT).
WMM = np.array([
    [2025.0, 0.0, 80.0, 0.0, 6521.6, 145.9, 54791.5],
    [2025.0, 0.0, 0.0, 120.0, 39677.8, -109.6, -10580.2],
    [2025.0, 0.0, -80.0, 240.0, 6117.5, 15751.9, -52022.5],
    [2025.0, 100.0, 80.0, 0.0, 6216.0, 92.4, 52598.8],
    [2027.5, 100.0, -80.0, 240.0, 5984.0, 14760.1, -49317.7],
])


def test_wmm_published_points_on_arrays():
    t = np.array([magcal.parse_iso8601_utc("2025-01-01") if y == 2025.0 else
                  magcal.parse_iso8601_utc("2027-07-02T12:00:00") for y in WMM[:, 0]])
    years = magcal.decimal_year(t)
    np.testing.assert_allclose(years, WMM[:, 0], atol=2e-3)
    m = magcal.MagneticModel("wmm2025")
    b = m.field_ned(WMM[:, 0], np.radians(WMM[:, 2]), np.radians(WMM[:, 3]), WMM[:, 1])
    np.testing.assert_allclose(b, WMM[:, 4:7], atol=0.06)


def test_field_helper_geodetic_ecef_and_datetime64():
    times = np.array(["2010-12-01T00:00", "2010-12-01T06:00"], dtype="datetime64[ns]")
    ned = magcal.field(times, lat_deg=[45.0, -30.0], lon_deg=[10.0, 200.0], alt_km=650.0)
    assert ned.shape == (2, 3)
    # The same points in ECEF: the magnitude is frame-free.
    lat, lon, h = np.radians([45.0, -30.0]), np.radians([10.0, 200.0]), 650.0
    a, e2 = 6378.137, 6.69437999014e-3
    nrad = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    r = np.stack([(nrad + h) * np.cos(lat) * np.cos(lon), (nrad + h) * np.cos(lat) * np.sin(lon),
                  (nrad * (1 - e2) + h) * np.sin(lat)], axis=1)
    ecef = magcal.field(times, r_ecef_km=r)
    np.testing.assert_allclose(np.linalg.norm(ecef, axis=1), np.linalg.norm(ned, axis=1),
                               rtol=1e-9)
    unix = times.astype(np.int64) / 1e9
    np.testing.assert_array_equal(magcal.field(unix, r_ecef_km=r), ecef)


def test_field_errors():
    with pytest.raises(ValueError, match="igrf99: cannot open the coefficient file"):
        magcal.MagneticModel("igrf99")
    with pytest.raises(ValueError, match="latitude|lat"):
        magcal.field([1.3e9], lat_deg=[95.0], lon_deg=[0.0], alt_km=0.0)


ISS = ("1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927",
       "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537")


def test_tle_fields_and_sgp4_against_python_sgp4():
    sgp4_api = pytest.importorskip("sgp4.api")
    tle = magcal.parse_tle(*ISS, name="ISS")
    assert tle.satellite_number == 25544 and tle.name == "ISS"
    np.testing.assert_allclose(tle.inclination_rad, np.radians(51.6416), rtol=1e-12)
    t = tle.epoch_unix_s + np.arange(0.0, 86400.0, 600.0)
    r, v, status = magcal.propagate(tle, t)
    assert np.all(status == 0)
    sat = sgp4_api.Satrec.twoline2rv(*ISS, sgp4_api.WGS72)
    days = np.floor(t / 86400.0)
    e, rr, vv = sat.sgp4_array(days + 2440587.5, (t - days * 86400.0) / 86400.0)
    assert np.all(e == 0)
    np.testing.assert_allclose(r, rr, atol=1e-6)  # km
    np.testing.assert_allclose(v, vv, atol=1e-9)  # km/s
    times = (t * 1e9).astype("datetime64[ns]")
    ecef = magcal.propagate(tle, times, frame="ecef")
    np.testing.assert_allclose(ecef, magcal.teme_to_ecef(t, r), atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(ecef, axis=1), np.linalg.norm(r, axis=1), rtol=1e-12)


def test_tle_errors_name_the_columns(tmp_path):
    bad = ISS[0][:20] + "X" + ISS[0][21:]
    with pytest.raises(ValueError, match="column"):
        magcal.parse_tle(bad, ISS[1])
    with pytest.raises(ValueError, match="checksum"):
        magcal.parse_tle(ISS[0][:-1] + "0", ISS[1])
    path = tmp_path / "two.tle"
    path.write_text("ISS\n" + ISS[0] + "\n" + ISS[1] + "\n")
    sets = magcal.read_tle_file(str(path))
    assert magcal.select_tle(sets, "ISS").satellite_number == 25544
    with pytest.raises(ValueError):
        magcal.read_tle_file(str(tmp_path / "missing.tle"))
