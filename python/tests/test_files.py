"""The calibration file and exports: the CLI's formats, through the same library code."""
import copy
import json
import pickle

import numpy as np
import pytest

import magcal
from conftest import CHANNELS, arrays, run_cli


def test_read_cli_file_and_round_trip(sim_csv, cli_fit, tmp_path):
    cal = magcal.read_calibration(cli_fit["path"])
    lvl = cal.selected_level()
    np.testing.assert_array_equal(lvl.parameters, np.array(cli_fit["json"]["levels"][0]["packed"]))
    assert cal.meta.channel_names == CHANNELS
    out = tmp_path / "again.json"
    magcal.write_calibration(out, cal)
    again = json.loads(out.read_text())
    assert again["levels"] == cli_fit["json"]["levels"]
    # A fit written from Python is read by the CLI (validate / export accept it).
    raw, ch, ref = arrays(sim_csv["frame"])
    fit = magcal.calibrate(raw, ch, channel_names=CHANNELS, reference_nT=ref)
    mine = tmp_path / "mine.json"
    meta = magcal.calibration_file(fit).meta
    meta.channel_units = ["A"] * len(CHANNELS)  # the CLI's file records them (i_px_A, ...)
    magcal.write_calibration(mine, fit, meta)
    exported = [json.loads(run_cli("export", f).stdout) for f in (mine, cli_fit["path"])]
    for e in exported:
        e.pop("source")
    assert exported[0] == exported[1]


# The simulated channels carry their unit (i_px_A); --comp-unit A agrees with it.
@pytest.mark.parametrize("fmt,extra", [("json", []), ("c-header", []),
                                       ("px4", ["--comp-channel", "i_px", "--comp-unit", "A"]),
                                       ("ardupilot", ["--comp-channel", "i_px"])])
def test_export_same_text_as_cli(cli_fit, fmt, extra):
    cal = magcal.read_calibration(cli_fit["path"])
    cli = run_cli("export", cli_fit["path"], "--format", fmt, *extra).stdout
    opts = {"compensation_channel": "i_px"} if extra else {}
    mine = magcal.export(cal, fmt, source=str(cli_fit["path"]), **opts)
    assert mine.strip() == cli.strip()


@pytest.mark.parametrize("fmt", ["px4", "ardupilot"])
def test_export_refuses_like_the_cli(cli_fit, fmt):
    """Four fitted channels and an autopilot that carries one: both front ends refuse, alike."""
    cal = magcal.read_calibration(cli_fit["path"])
    cli = run_cli("export", cli_fit["path"], "--format", fmt, check=False)
    assert cli.returncode == 1
    with pytest.raises(ValueError) as err:
        magcal.export(cal, fmt)
    assert str(err.value) == cli.stderr.strip().removeprefix("magcal: error: ")
    assert "--comp-channel" in str(err.value)


def test_pickle_fit_and_file_bit_for_bit(sim_pass):
    fit = magcal.calibrate(data=sim_pass.data)
    back = pickle.loads(pickle.dumps(fit))
    np.testing.assert_array_equal(back.parameters, fit.parameters)
    np.testing.assert_array_equal(back.covariance, fit.covariance)
    assert back.outliers == fit.outliers and back.status == fit.status
    f = magcal.calibration_file(fit)
    assert pickle.loads(pickle.dumps(f)).to_json() == f.to_json()
    ds = pickle.loads(pickle.dumps(sim_pass.data))
    np.testing.assert_array_equal(ds.raw_nT, sim_pass.data.raw_nT)
    assert ds.channel_names == sim_pass.data.channel_names


def test_summary_and_bad_files(cli_fit, tmp_path):
    cal = magcal.read_calibration(cli_fit["path"])
    assert "full" in magcal.format_calibration_summary(cal)
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "something-else/1"}')
    with pytest.raises(ValueError, match="bad.json"):
        magcal.read_calibration(bad)
    with pytest.raises(ValueError, match="json|format"):
        magcal.export(cal, "yaml")


def test_load_dataset_is_the_cli_reader(sim_csv, cli_fit, tmp_path):
    ds, meta, warnings = magcal.load_dataset(sim_csv["csv"], aux=CHANNELS, ref_column="bref_nT")
    assert meta.input_sha256 == cli_fit["json"]["input"]["sha256"]
    fit = magcal.calibrate(data=ds)
    np.testing.assert_array_equal(fit.parameters, np.array(cli_fit["json"]["levels"][0]["packed"]))
    out = tmp_path / "same.json"
    magcal.write_calibration(out, fit, meta)
    mine = json.loads(out.read_text())
    theirs = copy.deepcopy(cli_fit["json"])
    for d in (mine, theirs):
        d.pop("created_utc")
        for level in d["levels"]:
            level["summary"].pop("time_s")
    assert mine == theirs  # the CLI's file, apart from the creation time and the fit's wall time
    with pytest.raises(ValueError, match="missing.csv"):
        magcal.load_dataset(tmp_path / "missing.csv", ref_unknown=True)


def test_progress_callback_sees_the_read_and_the_fit(sim_csv, cli_fit):
    """The read reports bytes up to the file's size and ends once; the fit reports its steps
    from 0, a refinement ending with the fit's count; the answers are those of a call without a
    callback."""
    size = sim_csv["csv"].stat().st_size
    seen = []
    ds, meta, _ = magcal.load_dataset(sim_csv["csv"], aux=CHANNELS, ref_column="bref_nT",
                                      progress=seen.append)
    assert seen, "no progress report"
    assert all(isinstance(p, magcal.Progress) for p in seen)
    assert all(p.unit == "bytes" and p.total == size for p in seen)
    assert [p.done for p in seen] == sorted(p.done for p in seen)
    assert seen[-1].finished and seen[-1].done == size
    assert sum(p.finished for p in seen) == 1
    assert "reading" in seen[-1].phase and "Progress(" in repr(seen[-1])
    assert meta.input_sha256 == cli_fit["json"]["input"]["sha256"]

    steps = []
    fit = magcal.calibrate(data=ds, progress=steps.append)
    assert steps[-1].finished and steps[-1].unit == "iterations"
    assert steps[-1].phase == "fitting, level full"
    assert fit.iterations in [p.done for p in steps if p.finished]
    assert steps[0].done == 0 and not steps[0].finished
    np.testing.assert_array_equal(fit.parameters, magcal.calibrate(data=ds).parameters)
    raw, ch, ref = arrays(sim_csv["frame"])
    arrays_steps = []
    magcal.calibrate(raw, ch, channel_names=CHANNELS, reference_nT=ref,
                     progress=arrays_steps.append)
    assert arrays_steps and arrays_steps[-1].finished


def test_progress_callback_that_raises_ends_the_call_with_its_error(sim_csv):
    """The library must not be unwound by a Python exception: the work ends, then the call
    raises what the callback raised, and the callback is not called again after raising."""
    calls = []

    def stop(p):
        calls.append(p)
        raise KeyboardInterrupt("stop")

    with pytest.raises(KeyboardInterrupt, match="stop"):
        magcal.load_dataset(sim_csv["csv"], aux=CHANNELS, ref_column="bref_nT", progress=stop)
    assert len(calls) == 1
    ds, _, _ = magcal.load_dataset(sim_csv["csv"], aux=CHANNELS, ref_column="bref_nT")
    calls.clear()
    with pytest.raises(KeyboardInterrupt, match="stop"):
        magcal.calibrate(data=ds, progress=stop)
    assert len(calls) == 1
