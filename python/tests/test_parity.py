"""One job, every front end: the same inputs through `magcal calibrate` (the CLI),
magcal.calibrate_file (the job on the same file), magcal.calibrate on the arrays, and
magcal.dask.calibrate (the job through partial sums) give the same status, the same diagnostic
codes, the same parameters (<= 1e-9 relative) and the same refusals in the same words."""
import json
import pathlib
import re

import numpy as np
import pandas as pd
import pytest

import magcal
from conftest import run_cli

dd = pytest.importorskip("dask.dataframe")
import dask  # noqa: E402

import magcal.dask as mdask  # noqa: E402

CH = ["i_px_A", "i_nx_A", "i_py_A", "i_ny_A"]
FLAGS = ["--aux", ",".join(CH), "--ref-column", "bref_nT", "--threads", "1"]
LOGS = pathlib.Path(__file__).resolve().parents[2] / "tests" / "io" / "data" / "logs"
TLE = pathlib.Path(__file__).resolve().parents[2] / "tests" / "cli" / "data" / "iss_2008.tle"


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("parity")
    csv = d / "pass.csv"
    run_cli("simulate", "--duration", 3000, "--seed", 4, "-o", csv)
    return {"dir": d, "csv": csv, "frame": pd.read_csv(csv, float_precision="round_trip")}


def variant(base, name, change):
    """The pass with `change(frame)` applied, written as CSV: (path, frame)."""
    f = base["frame"].copy()
    f = change(f) if change else f
    path = base["dir"] / f"{name}.csv"
    f.to_csv(path, index=False, float_format="%.17g")
    return path, pd.read_csv(path, float_precision="round_trip")


class Cli:
    """What `magcal calibrate` said: exit code, the summary on stdout, the error on stderr, the
    JSON it wrote (None when refused)."""

    def __init__(self, path, *flags, out=None):
        out = out or pathlib.Path(str(path) + ".cal.json")
        p = run_cli("calibrate", path, *flags, "-o", out, check=False)
        self.rc, self.stdout, self.stderr = p.returncode, p.stdout, p.stderr
        self.json = json.loads(out.read_text()) if p.returncode == 0 else None
        self.summary = self.stdout.split("\nCalibration written to")[0]

    def codes(self):
        """(level, severity, code) of every diagnostic in the summary."""
        return sorted(re.findall(r"^  \[(\S+)\] (info|warning|error) (\w+):", self.summary, re.M))

    def error(self):
        return self.stderr.strip().removeprefix("magcal: error: ")

    def parameters(self):
        (sel,) = [lv for lv in self.json["levels"] if lv.get("selected")]
        return np.array(sel["packed"], dtype=float)


def codes(outcome):
    return sorted((f.level, d.severity, d.code) for f in outcome.levels for d in f.diagnostics)


def same_parameters(a, b):
    rel = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
    assert rel.max() <= 1e-9, rel.max()


def front_ends(path, frame, **fit):
    """The job through the Python file reader, the arrays, and Dask partitions (4)."""
    with _quiet():
        f = magcal.calibrate_file(path, aux=CH, ref_column="bref_nT", threads=1, **fit)
        a = magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT",
                             threads=1, **fit)
        with dask.config.set(scheduler="sync"):
            d = mdask.calibrate(dd.from_pandas(frame, npartitions=4), channel_columns=CH,
                                reference_column="bref_nT", **fit)
    return f, a, d


class _quiet:
    def __enter__(self):
        import warnings
        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", magcal.CalibrationRefused)

    def __exit__(self, *exc):
        return self._w.__exit__(*exc)


def assert_parity(cli, f, a, d):
    # The file path runs the CLI's reader and job: the same summary, word for word.
    assert f.summary == cli.summary
    assert (cli.rc == 0) == f.usable == a.usable == d.usable
    assert codes(f) == cli.codes() == codes(a) == codes(d)
    assert f.status == a.status == d.status
    same_parameters(a.parameters, f.parameters)
    same_parameters(d.parameters, f.parameters)
    if cli.json is not None:
        same_parameters(cli.parameters(), f.parameters)
    else:
        assert cli.error().startswith("the fit was " + f.status)
        assert f.refusal == a.refusal == d.refusal


def test_clean_data(base):
    path, frame = variant(base, "clean", None)
    cli = Cli(path, *FLAGS)
    f, a, d = front_ends(path, frame)
    assert cli.rc == 0 and f.usable and f.status == "converged"
    assert_parity(cli, f, a, d)


def test_a_microtesla_reference_named_nT_is_refused_alike(base):
    def ut(f):
        f["bref_nT"] = f["bref_nT"] / 1000.0
        return f
    path, frame = variant(base, "ut_ref", ut)
    cli = Cli(path, *FLAGS)
    assert cli.rc == 1 and cli.json is None
    with pytest.raises(ValueError) as file_err:
        magcal.calibrate_file(path, aux=CH, ref_column="bref_nT")
    with pytest.raises(ValueError) as array_err:
        magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT")
    with pytest.raises(ValueError) as dask_err, dask.config.set(scheduler="sync"):
        mdask.calibrate(dd.from_pandas(frame, npartitions=4), channel_columns=CH,
                        reference_column="bref_nT")
    assert str(file_err.value) == cli.error()
    # The arrays' source is not the file, the reason is the same sentence.
    reason = cli.error().split(": ", 1)[1]
    assert str(array_err.value).endswith(reason)
    assert "the reference column 'bref_nT'" in str(dask_err.value)


def test_implausible_scale_factors_are_refused_alike(base):
    def scaled(f):
        f[["bx_nT", "by_nT", "bz_nT"]] *= 2.5
        return f
    path, frame = variant(base, "scaled", scaled)
    cli = Cli(path, *FLAGS)
    f, a, d = front_ends(path, frame)
    assert not f.usable and f.status == "refused"
    assert ("full", "error", "implausible_scale") in codes(f)
    assert_parity(cli, f, a, d)


def test_a_constant_current_channel_is_refused_alike(base):
    def constant(f):
        f["i_px_A"] = 0.3
        return f
    path, frame = variant(base, "constant", constant)
    cli = Cli(path, *FLAGS)
    f, a, d = front_ends(path, frame)
    assert not f.usable
    assert ("full", "error", "channel_excitation") in codes(f)
    assert_parity(cli, f, a, d)


def test_poor_coverage_alike(base):
    path, frame = variant(base, "short", lambda f: f.iloc[:150])
    cli = Cli(path, *FLAGS)
    f, a, d = front_ends(path, frame)
    assert any(c == "too_few_samples" for _, _, c in codes(f))
    assert_parity(cli, f, a, d)


def test_every_parameter_held_is_refused_alike(base):
    path, frame = variant(base, "staged", None)
    prior = base["dir"] / "prior.json"
    run_cli("calibrate", path, *FLAGS, "-o", prior)
    cli = Cli(path, *FLAGS, "--prior", prior, "--fix", "shape,bias,channels")
    assert cli.rc == 1
    held = dict(prior=magcal.read_calibration(prior), hold="shape,bias,channels")
    with pytest.raises(ValueError) as file_err:
        magcal.calibrate_file(path, aux=CH, ref_column="bref_nT", **held)
    with pytest.raises(ValueError) as array_err:
        magcal.calibrate(data=frame, channel_columns=CH, reference_column="bref_nT", **held)
    with pytest.raises(ValueError) as dask_err, dask.config.set(scheduler="sync"):
        mdask.calibrate(dd.from_pandas(frame, npartitions=4), channel_columns=CH,
                        reference_column="bref_nT", **held)
    assert str(file_err.value) == str(array_err.value) == str(dask_err.value) == cli.error()


def test_a_stale_tle_is_refused_alike(base):
    path, _ = variant(base, "tle", None)
    cli = Cli(path, "--aux", ",".join(CH), "--ref-model", "igrf", "--tle", TLE)
    assert cli.rc == 1
    with pytest.raises(ValueError) as err:
        magcal.calibrate_file(path, aux=CH, ref_model="igrf", tle_file=str(TLE))
    assert str(err.value) == cli.error() and "TLE" in str(err.value)


def test_a_flight_log_alike(tmp_path):
    log = LOGS / "sample.ulg"
    cli = Cli(log, "--log-topic", "sensor_combined", "--ref-unknown", "--threads", "1",
              out=tmp_path / "log.json")
    with _quiet():
        f = magcal.calibrate_file(log, log_topic="sensor_combined", ref_unknown=True, threads=1)
    assert f.summary == cli.summary and codes(f) == cli.codes()
    assert (cli.rc == 0) == f.usable
    assert cli.stderr.count("magcal: ") >= 1
    for note in f.notes:
        assert note in cli.stderr


def test_microseconds_since_boot_read_as_seconds_are_refused_alike(base):
    """PX4's ulog2csv writes `timestamp` in µs since boot: read as seconds the samples would be
    hours apart (and a field model evaluated years away). Refused, naming --time-units us; with
    it the same data calibrate."""
    def boot_us(f):
        f["timestamp"] = (f["unix_s"] - f["unix_s"].iloc[0]) * 1e6 + 2.5e7
        return f.drop(columns=["unix_s", "time_utc"])
    path, _ = variant(base, "ulog2csv", boot_us)
    start = str(base["frame"]["unix_s"].iloc[0] - 25.0)
    flags = ["--aux", ",".join(CH), "--ref-column", "bref_nT", "--time-offset", start]
    cli = Cli(path, *flags)
    assert cli.rc == 1 and "--time-units us" in cli.error()
    with pytest.raises(ValueError) as err:
        magcal.calibrate_file(path, aux=CH, ref_column="bref_nT", time_offset=start)
    assert str(err.value) == cli.error()
    ok = Cli(path, *flags, "--time-units", "us")
    assert ok.rc == 0, ok.stderr


def test_a_throttle_in_another_unit_than_declared_is_refused_alike(base):
    def throttle(f):
        f["thr"] = 1000.0 * f["i_px_A"] / f["i_px_A"].max()  # 0..1000, as some logs write it
        return f
    path, _ = variant(base, "throttle", throttle)
    flags = ["--aux", "thr", "--aux-units", "1", "--ref-column", "bref_nT"]
    cli = Cli(path, *flags)
    assert cli.rc == 1 and "declared 1" in cli.error() and "--aux-units" in cli.error()
    with pytest.raises(ValueError) as err:
        magcal.calibrate_file(path, aux=["thr"], aux_units=["1"], ref_column="bref_nT")
    assert str(err.value) == cli.error()


def test_an_unknown_field_no_surface_has_is_refused_alike(base):
    """--ref-unknown estimating |B| = 16 µT (a scale error of the data): refused as
    implausible_field by every front end; --no-unit-check (lab data) accepts it."""
    def weak(f):
        f[["bx_nT", "by_nT", "bz_nT"]] *= 0.35
        return f
    path, frame = variant(base, "weak", weak)
    cli = Cli(path, "--ref-unknown", "--level", "constant", "--threads", "1")
    with _quiet():
        f = magcal.calibrate_file(path, ref_unknown=True, level="constant", threads=1)
        a = magcal.calibrate(frame[["bx_nT", "by_nT", "bz_nT"]].to_numpy(), level="constant")
        with dask.config.set(scheduler="sync"):
            d = mdask.calibrate(dd.from_pandas(frame, npartitions=4), level="constant")
    assert cli.rc == 1 and f.summary == cli.summary
    for o in (f, a, d):
        assert not o.usable and ("constant", "error", "implausible_field") in codes(o)
    lab = Cli(path, "--ref-unknown", "--level", "constant", "--no-unit-check")
    assert ("constant", "error", "implausible_field") not in lab.codes()


def test_positions_over_a_whole_day_are_accepted_and_metres_as_km_refused(tmp_path):
    """The orbital-speed check of positions uses neighbouring samples: a day of GPS positions
    (first and last nearly coincide) is read; a drone's heights in metres named as km are still
    refused, by the CLI and the Python reader alike."""
    day = tmp_path / "day.csv"
    run_cli("simulate", "--duration", 86400, "--rate", 0.05, "-o", day)
    flags = ["--aux", "i_px,i_nx,i_py,i_ny", "--ref-model",
             "igrf", "--position-columns", "lat_deg,lon_deg,alt_km", "--threads", "1"]
    cli = Cli(day, *flags)
    assert cli.rc == 0, cli.stderr
    with _quiet():
        f = magcal.calibrate_file(day, aux=["i_px", "i_nx", "i_py", "i_ny"], ref_model="igrf",
                                  position_columns=["lat_deg", "lon_deg", "alt_km"], threads=1)
    assert f.usable and f.summary == cli.summary
    # A hovering drone at 450 m written as 450 km: orbital heights that barely move.
    frame = pd.read_csv(day, float_precision="round_trip").iloc[:400].copy()
    frame["alt_km"] = 450.0
    frame["lat_deg"] = 47.4 + 1e-6 * np.arange(len(frame))
    frame["lon_deg"] = 8.5
    hover = tmp_path / "hover.csv"
    frame.to_csv(hover, index=False, float_format="%.17g")
    bad = Cli(hover, *flags)
    assert bad.rc == 1 and "metres read as km" in bad.error()
    with pytest.raises(ValueError) as err:
        magcal.calibrate_file(hover, aux=["i_px", "i_nx", "i_py", "i_ny"], ref_model="igrf",
                              position_columns=["lat_deg", "lon_deg", "alt_km"])
    assert str(err.value) == bad.error()


def test_two_channels_of_one_name_are_refused_at_the_fit(sim_pass):
    """A calibration file names each S column by its channel: a fit with two channels of one
    name would write a file its own reader refuses. Refused at the fit, naming the channel."""
    d = sim_pass.data
    with pytest.raises(ValueError, match="channel 'i' is given twice"):
        magcal.calibrate(d.raw_nT, d.channels[:, :2], channel_names=["i", "i"],
                         reference_nT=d.reference_nT)
