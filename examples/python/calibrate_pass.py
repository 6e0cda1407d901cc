"""A first calibration in Python: simulate (or load) a pass, calibrate, inspect, correct.

Run from the repository after building (or after `cmake --install`, without PYTHONPATH):

    PYTHONPATH=build/python python3 examples/python/calibrate_pass.py [your.csv]

Your CSV needs field columns bx_nT, by_nT, bz_nT (sensor frame, nT), telemetry channel columns
(e.g. panel currents in A) and a reference |B| column bref_nT (nT), or edit the column names in
step 1. Cells are written as a notebook's would be: run them one by one in Jupyter if you like.
"""
# %% 1. Data: a simulated RAX-like pass, or your own CSV
import sys

import numpy as np

import magcal

CHANNELS = ["i_px", "i_nx", "i_py", "i_ny"]  # the telemetry the bias depends on (A)

if len(sys.argv) > 1:
    import pandas as pd
    frame = pd.read_csv(sys.argv[1])
    data = magcal.make_dataset(data=frame, raw_columns=("bx_nT", "by_nT", "bz_nT"),
                               channel_columns=CHANNELS, reference_column="bref_nT")
    truth = None
else:
    sim = magcal.simulate(duration_s=9000.0, seed=1)   # 1.5 orbits at 1 Hz, |B| from IGRF-14
    data, truth = sim.data, sim.truth
    print(f"simulated {data.size} samples, noise floor {sim.noise_floor_nT:.1f} nT per axis")

# %% 2. Calibrate every model level and pick the best by BIC
outcome = magcal.calibrate(data=data, level="all")   # the calibrate job, as `magcal calibrate`
fits, best = outcome.levels, outcome.selected
print(f"\n{'level':<11} {'RMSE nT':>9} {'hold-out nT':>12} {'BIC':>12}  status")
for f in fits:
    print(f"{f.level:<11} {f.rmse_after_nT:9.1f} {f.holdout_rmse_nT:12.1f} {f.bic:12.1f}  {f.status}")
print(f"selected: {best.level}; before calibration {best.rmse_before_nT:.1f} nT, "
      f"attitude accuracy at 50 uT {magcal.angular_accuracy_deg(best.rmse_after_nT, 50000):.3f} deg")

# %% 3. Inspect: parameters with 1-sigma (against the truth when simulated), diagnostics
for j, name in enumerate(best.parameter_names):
    if not best.estimated[j]:
        continue
    line = f"  {name:<16} {best.parameters[j]: .6g} +/- {best.sigma[j]:.2g}"
    if truth is not None:
        line += f"   truth {truth.pack()[j]: .6g}  ({(best.parameters[j] - truth.pack()[j]) / best.sigma[j]:+.1f} sigma)"
    print(line)
for d in best.diagnostics:
    print(f"  [{d.severity}] {d.code}: {d.message}")
corr = np.abs(best.correlation - np.eye(len(best.parameters))).max()
print(f"  largest |correlation| between two parameters: {corr:.2f}")

# %% 4. Correct raw readings (the library's Corrector: what flight code computes)
b_nT = magcal.correct(best, data.raw_nT, data.channels)       # (N, 3), sensor frame, nT
if data.reference_nT is not None:
    resid = np.linalg.norm(b_nT, axis=1) - data.reference_nT
    print(f"\n|B| residual after correction: RMS {np.sqrt(np.mean(resid ** 2)):.1f} nT")

# %% 5. Save the calibration (the CLI's JSON) and export it for flight software
magcal.write_calibration("calibration.json", outcome)
print(magcal.export(best, "c-header")[:200], "...")

# %% 6. Optional plot
try:
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
if plt is not None and data.reference_nT is not None:
    t = np.arange(data.size) / 60.0
    plt.plot(t, np.linalg.norm(data.raw_nT, axis=1), lw=0.5, label="raw |B|")
    plt.plot(t, np.linalg.norm(b_nT, axis=1), lw=0.5, label=f"calibrated ({best.level})")
    plt.plot(t, data.reference_nT, "k--", lw=0.8, label="reference")
    plt.xlabel("time (min)")
    plt.ylabel("|B| (nT)")
    plt.legend()
    plt.savefig("magnitude.png", dpi=120)
    print("figure: magnitude.png")
