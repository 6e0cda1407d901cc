"""Overhead of the Python module over the C++ library.

1. magcal.calibrate on arrays vs the C++ fit (FitResult.time_s, measured inside Calibrate) at
   N = 86,400, K = 4 (target <= 5 %).
2. magcal.correct on 10^7 samples vs the Corrector's own per-sample speed (C++ benchmark figure
   passed with --corrector-ns, from bench_realtime BM_CorrectorK4), and the peak memory of
   both calls (tracemalloc sees numpy's allocations; the library's are reported by ru_maxrss).

    PYTHONPATH=build/python python3 bench/python/bench_overhead.py [--corrector-ns 4.1]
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--corrector-ns", type=float, default=None)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()

    raw, u, ref = synthetic.chunk(1, 86400, 4)
    names = [f"u{j}" for j in range(4)]
    ds = magcal.make_dataset(raw, u, reference_nT=ref, channel_names=names)
    opts = magcal.fit_options("full")
    magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)  # warm-up (allocator, pages)
    # CPU time (process_time: this process, user + system), not wall time: the machine is shared,
    # and wall time measures the other jobs as much as this one.
    py_cpu, cpp_cpu, inside = [], [], []
    for i in range(args.repeats):
        for which in ((0, 1) if i % 2 == 0 else (1, 0)):  # alternate the order
            t0 = time.process_time()
            if which == 0:
                fit = magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)
                py_cpu.append(time.process_time() - t0)
                inside.append(fit.time_s)
            else:
                magcal._magcal.calibrate_dataset(ds, "full", opts)  # the C++ Calibrate() alone
                cpp_cpu.append(time.process_time() - t0)
    conv = []
    for _ in range(args.repeats):
        t0 = time.process_time()
        magcal.make_dataset(raw, u, reference_nT=ref, channel_names=names)
        conv.append(time.process_time() - t0)
    print(f"the binding's own work on the way in (arrays -> Dataset: checks and one copy): "
          f"{statistics.median(conv) * 1e3:.2f} ms CPU")
    a, b = statistics.median(py_cpu), statistics.median(cpp_cpu)
    print(f"calibrate N=86400 K=4 (CPU time, median of {args.repeats}): magcal.calibrate on "
          f"arrays {a * 1e3:.1f} ms, C++ Calibrate() on the same data {b * 1e3:.1f} ms; "
          f"overhead {100 * (a / b - 1):.1f} % (of the minima "
          f"{100 * (min(py_cpu) / min(cpp_cpu) - 1):.1f} %; wall time inside the fit "
          f"{statistics.median(inside) * 1e3:.1f} ms)")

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
    before = rss_mib()
    fit = magcal.calibrate(raw, u, reference_nT=np.full(n, 45000.0), channel_names=[f"u{j}" for j in range(4)])
    print(f"calibrate N=1e7: peak RSS grew by {rss_mib() - before:.0f} MiB for "
          f"{(raw.nbytes + u.nbytes) / 2**20:.0f} MiB of input (the fit copies the input once "
          f"into the library's Dataset)")


if __name__ == "__main__":
    main()
