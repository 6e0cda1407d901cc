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
                                       ("ardupilot", [])])
def test_export_same_text_as_cli(cli_fit, fmt, extra):
    cal = magcal.read_calibration(cli_fit["path"])
    cli = run_cli("export", cli_fit["path"], "--format", fmt, *extra).stdout
    opts = {"compensation_channel": "i_px"} if extra else {}
    mine = magcal.export(cal, fmt, source=str(cli_fit["path"]), **opts)
    assert mine.strip() == cli.strip()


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
