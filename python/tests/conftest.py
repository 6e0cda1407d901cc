"""Shared fixtures: a pass simulated by the CLI (the C++ side of every comparison)."""
import json
import os
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

import magcal

CHANNELS = ["i_px", "i_nx", "i_py", "i_ny"]


def cli_path():
    path = os.environ.get("MAGCAL_CLI") or shutil.which("magcal")
    if not path or not os.path.exists(path):
        pytest.skip("the magcal CLI is not built (MAGCAL_CLI unset)")
    return path


def run_cli(*args, check=True):
    p = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"magcal {' '.join(map(str, args))} failed: {p.stderr}")
    return p


@pytest.fixture(scope="session")
def sim_csv(tmp_path_factory):
    """A 2000 s pass simulated by `magcal simulate` (CSV, truth JSON) and read with pandas."""
    d = tmp_path_factory.mktemp("sim")
    csv, truth = d / "pass.csv", d / "truth.json"
    run_cli("simulate", "--duration", 2000, "-o", csv, "--truth", truth)
    frame = pd.read_csv(csv, float_precision="round_trip")
    # The CLI writes the channels with their unit (i_px_A); the tests use the bare names.
    frame = frame.rename(columns={c + "_A": c for c in CHANNELS})
    return {"csv": csv, "truth": truth, "frame": frame, "dir": d}


@pytest.fixture(scope="session")
def cli_fit(sim_csv):
    """`magcal calibrate` on the pass: the JSON it writes."""
    out = sim_csv["dir"] / "cal.json"
    run_cli("calibrate", sim_csv["csv"], "--aux", ",".join(CHANNELS), "--ref-column", "bref_nT",
            "-o", out)
    return {"path": out, "json": json.loads(out.read_text())}


@pytest.fixture(scope="session")
def sim_pass():
    return magcal.simulate(duration_s=3000.0)


def arrays(frame):
    raw = frame[["bx_nT", "by_nT", "bz_nT"]].to_numpy()
    return np.ascontiguousarray(raw), frame[CHANNELS].to_numpy(), frame["bref_nT"].to_numpy()
