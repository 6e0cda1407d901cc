#!/usr/bin/env python3
"""Whole-process benchmark of the magcal command line: what a user times, not only the engine.

Generates the files, times each command (wall time and peak RSS of the process, from wait4),
compares with a SciPy least_squares script on the same one-day file, and prints the ratios
against the goals.

  bench/whole_process.py [--magcal build/bin/magcal] [--work DIR] [--big] [--many] [--repeat 5] [--repeat-big 3]

  (default)  one day at 1 Hz (86,400 rows, K = 4): calibrate, calibrate --level bias, the same
             day with only the 9 columns the fit reads, --version, and the SciPy script
             (python3-scipy) beside it
  --big      10^7 rows (a 3.8 GB CSV, written once into --work; about a minute to generate);
             its calibration is run --repeat-big times (default 3), the best shown
  --many     K = 20 channels at N = 10^6 (numpy generates it)
The files stay in --work (default: a fresh temporary directory, removed at the end).
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
AUX4 = "i_px_A,i_nx_A,i_py_A,i_ny_A"


TIME = "/usr/bin/time" if os.access("/usr/bin/time", os.X_OK) else None


def run(cmd):
    """Wall seconds, peak RSS (bytes) and CPU seconds (user + system) of one process: from
    /usr/bin/time if present (its small fork gives the command's own peak), else wait4."""
    t0 = time.perf_counter()
    if TIME:
        with tempfile.NamedTemporaryFile("r") as f:
            p = subprocess.run([TIME, "-f", "%e %M %U %S", "-o", f.name] + cmd,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
            if p.returncode != 0:
                sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}")
            _, rss_kb, user, sys_s = f.read().split()[-4:]
            return wall, int(rss_kb) * 1024, float(user) + float(sys_s)
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"failed ({os.waitstatus_to_exitcode(status)}): {' '.join(cmd)}")
    return wall, ru.ru_maxrss * 1024, ru.ru_utime + ru.ru_stime


def best(cmd, repeat):
    """Fastest of `repeat` runs (the others are the machine's noise), and its peak RSS."""
    return min(run(cmd) for _ in range(repeat))


def row(name, wall, rss, cpu, goal=None, extra=""):
    g = f"  goal {goal}" if goal else ""
    print(f"{name:<44} {wall * 1e3:10.1f} ms {cpu * 1e3:10.1f} ms {rss / 2**20:9.1f} MiB{g}{extra}")


def simulate(magcal, path, duration):
    if not os.path.exists(path):
        subprocess.run([magcal, "simulate", "--duration", str(duration), "-o", path], check=True,
                       stdout=subprocess.DEVNULL)


def narrow(src, path, columns=("unix_s", "bx_nT", "by_nT", "bz_nT") + tuple(AUX4.split(","))
           + ("bref_nT",)):
    """The columns a fit reads, from a simulated file: the shape of a logged telemetry export
    (the simulator writes 24 columns, truth and attitude among them)."""
    if os.path.exists(path):
        return
    with open(src) as f, open(path, "w") as out:
        header = f.readline().rstrip("\n").split(",")
        idx = [header.index(c) for c in columns]
        out.write(",".join(columns) + "\n")
        for line in f:
            cells = line.rstrip("\n").split(",")
            out.write(",".join(cells[i] for i in idx) + "\n")


def many_channels(path, n=1_000_000, k=20, seed=1):
    """N samples with K telemetry channels: raw = T·B + b + S·u + noise, |B| as reference."""
    if os.path.exists(path):
        return
    import numpy as np

    rng = np.random.default_rng(seed)
    t = np.arange(n, dtype=float)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    ref = 40000 + 15000 * np.sin(2 * np.pi * t / 5800)
    b_true = d * ref[:, None]
    u = np.abs(np.sin(2 * np.pi * (t[:, None] / rng.uniform(300, 3000, k) + rng.uniform(0, 1, k))))
    s = rng.normal(scale=300, size=(3, k))
    tmat = np.array([[1.01, 0, 0], [0.002, 0.99, 0], [-0.003, 0.001, 1.005]])
    raw = b_true @ tmat.T + np.array([800, -1200, 400]) + u @ s.T + rng.normal(scale=60, size=(n, 3))
    names = [f"c{i:02d}" for i in range(k)]
    with open(path, "w") as f:
        f.write("unix_s,bx_nT,by_nT,bz_nT," + ",".join(names) + ",bref_nT\n")
        table = np.column_stack([t, raw, u, ref])
        np.savetxt(f, table, delimiter=",", fmt=["%.0f"] + ["%.1f"] * 3 + ["%.6f"] * k + ["%.3f"])
    return names


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--magcal", default=os.path.join(HERE, "..", "build", "bin", "magcal"))
    ap.add_argument("--work", default=None)
    ap.add_argument("--big", action="store_true")
    ap.add_argument("--many", action="store_true")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--repeat-big", type=int, default=3,
                    help="runs of the 10^7-row calibration (the best is shown)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--python", default=None, help="Python with SciPy for the comparison")
    a = ap.parse_args()
    magcal = os.path.abspath(a.magcal)
    work = a.work or tempfile.mkdtemp(prefix="magcal_bench_")
    os.makedirs(work, exist_ok=True)
    th = ["--threads", str(a.threads)]
    try:
        print(f"{'command':<44} {'wall':>13} {'CPU':>13} {'peak RSS':>13}")
        empty = best(["/bin/true"], a.repeat)
        row("/bin/true (the machine's process floor)", *empty)
        version = best([magcal, "--version"], a.repeat)
        row("magcal --version", *version, "<= 5 ms")

        day = os.path.join(work, "day.csv")
        simulate(magcal, day, 86400)
        mb = os.path.getsize(day) / 1e6
        cal = [magcal, "calibrate", day, "--aux", AUX4, "--ref-column", "bref_nT", "-o",
               os.path.join(work, "cal.json")]
        full = best(cal + th, a.repeat)
        row(f"calibrate, 1 day at 1 Hz, K = 4 ({mb:.0f} MB)", *full, "<= 50 ms")
        bias = best(cal + ["--level", "bias"] + th, a.repeat)
        row("calibrate --level bias, same file", *bias)
        day9 = os.path.join(work, "day9.csv")
        narrow(day, day9)
        mb9 = os.path.getsize(day9) / 1e6
        cal9 = [magcal, "calibrate", day9, "--aux", AUX4, "--ref-column", "bref_nT", "-o",
                os.path.join(work, "cal9.json")]
        full9 = best(cal9 + th, a.repeat)
        row(f"calibrate, same day, its 9 columns ({mb9:.0f} MB)", *full9, "<= 50 ms")
        app = best([magcal, "apply", os.path.join(work, "cal.json"), day, "-o", "-"], a.repeat)
        row("apply, same file (to stdout)", *app, "", f"  ({mb / 1e3 / app[0]:.2f} GB/s)")
        py = a.python or sys.executable
        if subprocess.run([py, "-c", "import scipy"], stderr=subprocess.DEVNULL).returncode == 0:
            sp = best([py, os.path.join(HERE, "scipy_fit.py"), day, AUX4], 1)
            row("scipy least_squares script, same file", *sp)
            print(f"  ratio scipy / magcal calibrate: {sp[0] / full[0]:.0f}x wall, "
                  f"{sp[2] / full[2]:.0f}x CPU (goal >= 50x)")
            sp9 = best([py, os.path.join(HERE, "scipy_fit.py"), day9, AUX4], 1)
            row("scipy least_squares script, 9-column file", *sp9)
            print(f"  ratio on the 9-column file: {sp9[0] / full9[0]:.0f}x wall, "
                  f"{sp9[2] / full9[2]:.0f}x CPU")
        else:
            print(f"  ({py} has no scipy (Debian: python3-scipy; or --python): no SciPy comparison)")

        if a.big:
            big = os.path.join(work, "big.csv")
            simulate(magcal, big, 10_000_000)
            gb = os.path.getsize(big) / 1e9
            w, rss, cpu = best([magcal, "calibrate", big, "--aux", AUX4, "--ref-column",
                                "bref_nT", "-o", os.path.join(work, "big.json")] + th, a.repeat_big)
            arrays = 10_000_000 * 8 * 8  # raw 3 + aux 4 + reference 1 doubles per sample
            row(f"calibrate, 10^7 rows ({gb:.1f} GB)", w, rss, cpu, "<= 5 s, <= 1.2x arrays",
                f"  ({rss / arrays:.2f}x the fit's arrays; {gb / w:.2f} GB/s whole)")
            w, rss, cpu = run([magcal, "apply", os.path.join(work, "cal.json"), big, "-o", "-"])
            row("apply, 10^7 rows (to stdout)", w, rss, cpu, "constant memory",
                f"  ({gb / w:.2f} GB/s; peak RSS as for the one-day file)")
        if a.many:
            many = os.path.join(work, "many.csv")
            many_channels(many)
            names = ",".join(f"c{i:02d}" for i in range(20))
            w, rss, cpu = run([magcal, "calibrate", many, "--aux", names, "--ref-column", "bref_nT",
                          "-o", os.path.join(work, "many.json")] + th)
            row("calibrate, K = 20 at N = 10^6", w, rss, cpu, "<= 2 s")
    finally:
        if not a.work:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
