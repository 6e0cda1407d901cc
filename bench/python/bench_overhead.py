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
    walls, cpp = [], []
    magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)  # warm-up (allocator, pages)
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fit = magcal.calibrate(raw, u, reference_nT=ref, channel_names=names)
        walls.append(time.perf_counter() - t0)
        cpp.append(fit.time_s)
    w, c = statistics.median(walls), statistics.median(cpp)
    over = [100 * (a / b - 1) for a, b in zip(walls, cpp)]
    print(f"calibrate N=86400 K=4: python {w * 1e3:.1f} ms, C++ fit {c * 1e3:.1f} ms "
          f"(median of {args.repeats}); overhead median {statistics.median(over):.1f} %, "
          f"min {min(over):.1f} %, max {max(over):.1f} %")

    n = 10_000_000
    raw, u, _ = synthetic.chunk(2, n, 4)
    cor = magcal.corrector(synthetic.truth(4))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        out = magcal.correct(cor, raw, u)
        times.append(time.perf_counter() - t0)
    t = min(times)
    print(f"correct N=1e7 K=4: {t:.3f} s = {t / n * 1e9:.2f} ns/sample")
    if args.corrector_ns:
        print(f"  C++ Corrector (bench_realtime BM_CorrectorK4): {args.corrector_ns:.2f} ns/sample; "
              f"ratio {t / n * 1e9 / args.corrector_ns:.2f}")
    del out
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
