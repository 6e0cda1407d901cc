"""Overhead of the Python module over the C++ library.

1. magcal.calibrate on numpy arrays (read in place through the library's DatasetView) vs the
   C++ Calibrate() on a Dataset holding the same data, N = 86,400 and 10^6, K = 4 and 20
   (target <= 5 %), and the peak memory of a fit on arrays.
2. magcal.correct on 10^7 samples vs the Corrector's own per-sample speed (C++ benchmark figure
   passed with --corrector-ns, from bench_realtime BM_CorrectorK4), and the peak memory of
   both calls (tracemalloc sees numpy's allocations; the library's are reported by ru_maxrss).

    PYTHONPATH=build/python python3 bench/python/bench_overhead.py [--corrector-ns 4.1]
        [--repeats 11] [--skip-correct]
"""
import argparse
import resource
import statistics
import time
import tracemalloc

import numpy as np

import magcal
import synthetic


def rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _status_mib(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(field)


def peak_growth_mib(fn):
    """Peak RSS during fn() above the RSS before it (Linux: clear_refs 5 resets the peak)."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    before = _status_mib("VmRSS")
    fn()
    return _status_mib("VmHWM") - before


def bench_calibrate(n: int, k: int, repeats: int, layout: str = "C (N,3)"):
    """CPU times (s) of magcal.calibrate on the arrays and of the C++ calibrate job on a Dataset
    holding the same data (the library alone: one copy of the Dataset, the fit, the checks),
    alternating the order of the two."""
    raw, u, ref = synthetic.chunk(1, n, k)
    if layout == "C (3,N)":  # each axis contiguous: another memory layout than the Dataset's
        raw, u = np.ascontiguousarray(raw.T), np.ascontiguousarray(u.T)
    names = [f"u{j}" for j in range(k)]
    ds = magcal.make_dataset(raw, u, reference_nT=ref, channel_names=names)
    req = magcal.calibrate_request(level="full")
    a = magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)  # warm-up
    b = magcal._magcal.run_calibrate_dataset(req, ds, "column")
    assert np.array_equal(a.parameters, b.parameters)  # the same fit, bit for bit
    # CPU time (process_time: this process, user + system), not wall time: the machine is
    # shared, and wall time measures the other jobs as much as this one.
    py_cpu, cpp_cpu = [], []
    for i in range(repeats):
        for which in ((0, 1) if i % 2 == 0 else (1, 0)):  # alternate the order
            t0 = time.process_time()
            if which == 0:
                magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)
                py_cpu.append(time.process_time() - t0)
            else:
                magcal._magcal.run_calibrate_dataset(req, ds, "column")  # the C++ job alone
                cpp_cpu.append(time.process_time() - t0)
    return py_cpu, cpp_cpu


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--corrector-ns", type=float, default=None)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--skip-correct", action="store_true")
    args = ap.parse_args()

    print("| N | K | layout | magcal.calibrate (ms CPU) | C++ Calibrate() (ms CPU) | overhead, "
          "medians | overhead, minima |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for n, k, layout in [(86_400, 4, "C (N,3)"), (86_400, 4, "C (3,N)"), (86_400, 20, "C (N,3)"),
                         (1_000_000, 4, "C (N,3)"), (1_000_000, 20, "C (N,3)")]:
        reps = args.repeats if n < 500_000 else max(3, args.repeats // 3)
        py_cpu, cpp_cpu = bench_calibrate(n, k, reps, layout)
        a, b = statistics.median(py_cpu), statistics.median(cpp_cpu)
        print(f"| {n:,} | {k} | {layout} | {a * 1e3:.1f} | {b * 1e3:.1f} | "
              f"{100 * (a / b - 1):+.1f} % | {100 * (min(py_cpu) / min(cpp_cpu) - 1):+.1f} % |",
              flush=True)
    n = 1_000_000
    raw, u, ref = synthetic.chunk(3, n, 4)
    names = [f"u{j}" for j in range(4)]
    view = peak_growth_mib(lambda: magcal.calibrate(raw, u, reference_nT=ref, channel_names=names))
    copy = peak_growth_mib(lambda: magcal.calibrate(
        data=magcal.make_dataset(raw, u, reference_nT=ref, channel_names=names)))
    print(f"calibrate N=1e6 K=4, {(raw.nbytes + u.nbytes + ref.nbytes) / 2**20:.0f} MiB of "
          f"input: peak RSS above the start {view:.0f} MiB on the arrays (read in place), "
          f"{copy:.0f} MiB through a Dataset (one copy)")
    if args.skip_correct:
        return

    n = 10_000_000
    raw, u, _ = synthetic.chunk(2, n, 4)
    cor = magcal.corrector(synthetic.truth(4))
    times = []
    for _ in range(5):
        t0 = time.process_time()
        out = magcal.correct(cor, raw, u)
        times.append(time.process_time() - t0)
        del out
    t = statistics.median(times)
    print(f"correct N=1e7 K=4 (CPU time, median of 5): {t:.3f} s = {t / n * 1e9:.2f} ns/sample "
          f"(output allocation included)")
    if args.corrector_ns:
        print(f"  C++ Corrector (bench_realtime BM_CorrectorK4): {args.corrector_ns:.2f} ns/sample; "
              f"ratio {t / n * 1e9 / args.corrector_ns:.2f}")
    tracemalloc.start()
    out = magcal.correct(cor, raw, u)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  peak numpy allocation during correct: {peak / 2**20:.0f} MiB "
          f"(output {out.nbytes / 2**20:.0f} MiB, inputs {(raw.nbytes + u.nbytes) / 2**20:.0f} MiB: "
          f"not copied)")
    r32 = raw.astype(np.float32)
    tracemalloc.start()
    magcal.correct(cor, r32, u)
    _, peak32 = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  float32 input: peak {peak32 / 2**20:.0f} MiB (the documented conversion copy)")


if __name__ == "__main__":
    main()
