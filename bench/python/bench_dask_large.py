"""Fit 10^8 samples (K = 4) on a Dask LocalCluster, generated per partition on the workers
(never gathered): wall time and each worker's peak memory; then the single-process figure.

    PYTHONPATH=build/python python3 bench/python/bench_dask_large.py [--n 1e8] [--partitions 100]
"""
import argparse
import resource
import time

import dask
import distributed
import numpy as np

import magcal
import magcal.dask as mdask
import synthetic


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def rss_now_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=float, default=1e8)
    ap.add_argument("--partitions", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-persist", action="store_true",
                    help="regenerate every partition on every pass (bounded memory)")
    ap.add_argument("--single", action="store_true", help="also run the single-process fit")
    args = ap.parse_args()
    n, parts = int(args.n), args.partitions
    sizes = [n // parts + (1 if i < n % parts else 0) for i in range(parts)]

    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None,
                                       memory_limit=0, silence_logs=40)
    client = distributed.Client(cluster)
    import sys
    import os
    here = os.path.dirname(os.path.abspath(__file__))
    client.run(lambda: sys.path.insert(0, here))
    chunks = [dask.delayed(synthetic.dataset)(seed, m) for seed, m in enumerate(sizes)]
    t0 = time.perf_counter()
    problem = mdask.DistributedProblem(chunks, persist=not args.no_persist)
    t_gen = time.perf_counter() - t0
    fit = magcal.calibrate_sums(problem.sums, [f"u{j}" for j in range(4)], level="full")
    wall = time.perf_counter() - t0
    peaks = client.run(peak_rss_mib)
    now = client.run(rss_now_mib)
    held = {}
    if getattr(problem, "homes", None):
        for h, m in zip(problem.homes, sizes):
            held[h[0]] = held.get(h[0], 0) + m
    print(f"distributed: N = {n:.3g}, K = 4, {parts} partitions, {args.workers} workers, "
          f"persist = {not args.no_persist}")
    print(f"  status {fit.status}, {fit.iterations} LM iterations, rmse_after {fit.rmse_after_nT:.3f} nT")
    print(f"  wall time {wall:.1f} s (generation and conversion {t_gen:.1f} s, "
          f"{problem.passes} passes {wall - t_gen:.1f} s)")
    for w, p in peaks.items():
        n_w = held.get(w, 0)
        print(f"  worker {w}: {n_w:.3g} samples held ({n_w * 64 / 2**20:.0f} MiB of Datasets), "
              f"RSS after the fit {now[w]:.0f} MiB, peak RSS {p:.0f} MiB")
    truth = synthetic.truth(4).pack()
    err = np.abs(fit.parameters - truth)
    print(f"  max |estimate - truth| / sigma = {np.max(err[fit.sigma > 0] / fit.sigma[fit.sigma > 0]):.2f}")
    # |A(y - c)| of a noisy reading overestimates |B| by about sigma_n^2/|B| (two transverse
    # noise components), so the fitted scales come out larger by sigma_n^2/|B|^2: visible at
    # N = 1e8, where sigma of a scale factor is ~1e-7.
    print(f"  scale factors (est/truth - 1): {fit.parameters[:3] / truth[:3] - 1}; "
          f"first-order estimate of the noise bias sigma_n^2/|B|^2 = {50.0 ** 2 / 45000.0 ** 2:.2e}")
    client.close()
    cluster.close()

    if args.single:
        # One process, the same N: the chunks held in memory as Datasets, summed in a loop by the
        # same partial-sum driver (Calibrate on one array would need the N x 8 doubles twice).
        t0 = time.perf_counter()
        local = [synthetic.dataset(seed, m) for seed, m in enumerate(sizes)]
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
        t_gen = time.perf_counter() - t0

        def sums(req):
            total = None
            for ds, off in zip(local, offsets):
                s = magcal.accumulate_chunk(ds, int(off), req)
                total = s if total is None else total + s
            return total
        t1 = time.perf_counter()
        single = magcal.calibrate_sums(sums, local[0].channel_names, level="full")
        t_fit = time.perf_counter() - t1
        rel = np.max(np.abs(single.parameters - fit.parameters) / np.abs(fit.parameters))
        print(f"single process: generation {t_gen:.1f} s, fit {t_fit:.1f} s, "
              f"peak RSS {peak_rss_mib():.0f} MiB, max relative difference to the distributed "
              f"fit {rel:.2e}")


if __name__ == "__main__":
    main()
