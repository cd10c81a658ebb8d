"""Benchmark the force-shuffled nulls: memberships (F̄n) and shared contacts and trees (C_F) against explicit shuffled runs.

``mean_force(ds, null=K)`` computes the K null curves from the cluster
memberships of the real run (one bucket search per seed that is random, or
strong in some shuffle, then a sum over each cluster per shuffle;
``LinearityNetwork.force_sums``). The alternative is K separate runs
``mean_force(shuffle_forces(ds, seed=k), null=0)``, each repeating every
cluster search. Both give the same numbers (tests/analysis/test_mean_force.py);
this times them in the same process, after a warm-up that compiles the numba
kernels, and checks that the curves agree.

``force_correlation(ds, r, null=K)`` reuses each frame's cluster search,
contacts and k-d tree for the K shuffles (one weighted traversal per shuffle
and r); the alternative is K runs of ``force_correlation(shuffle_forces(ds,
seed=k), r)`` (cluster search, tree, 3 traversals each).

Run: ``python benchmarks/bench_null.py [--dataset dem-isotropic-2d] [--null 20] [--repeat 3] [--r 0.6]``.
Timings on a shared machine are noisy; the best of ``--repeat`` runs is shown.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import contactnet as cn


def best_of(fn, repeat):
    out, best = None, np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default="dem-isotropic-2d")
    ap.add_argument("--null", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--r", type=float, default=0.6, help="linearity of the C_F timing")
    a = ap.parse_args(argv)
    ds = list(cn.datasets.load(a.dataset))
    K = a.null
    cn.mean_force(ds[:1], null=1, n_boot=0, progress=False)  # compile
    t0, base = best_of(lambda: cn.mean_force(ds, null=0, n_boot=0, progress=False), a.repeat)
    t1, mf = best_of(lambda: cn.mean_force(ds, null=K, n_boot=0, progress=False), a.repeat)

    def explicit():
        return [
            cn.mean_force(cn.shuffle_forces(ds, seed=k), null=0, n_boot=0, progress=False)
            for k in range(K)
        ]

    t2, runs = best_of(explicit, a.repeat)
    want = np.array([m.curve["fn_mean_scaled"].to_numpy() for m in runs])
    got = mf.null_curves["fn_mean_scaled"].to_numpy().reshape(K, -1)
    diff = float(np.nanmax(np.abs(got - want)))
    m = sum(int(s.network_mask().sum()) for s in ds)
    print(
        f"{a.dataset}: {len(ds)} frames, {m} network contacts in all, {K} shuffles, best of {a.repeat}"
    )
    print("| task | time (s) |")
    print("|---|---:|")
    print(f"| mean_force(ds, null=0) | {t0:.3f} |")
    print(f"| mean_force(ds, null={K}) (memberships) | {t1:.3f} |")
    print(f"| {K} x mean_force(shuffle_forces(ds, seed=k), null=0) | {t2:.3f} |")
    print(
        f"null cost over the plain run: {t1 - t0:.3f} s; explicit runs / membership null: {t2 / max(t1 - t0, 1e-9):.1f}x"
    )
    print(f"largest difference of the null curves: {diff:.2e}")
    bench_correlation(ds, K, a.repeat, a.r)
    return base


def bench_correlation(ds, K, repeat, r):
    cn.force_correlation(ds[:1], r, null=1, progress=False)  # compile
    t0, _ = best_of(lambda: cn.force_correlation(ds, r, progress=False), repeat)
    t1, fc = best_of(lambda: cn.force_correlation(ds, r, null=K, progress=False), repeat)

    def explicit():
        return [
            cn.force_correlation(cn.shuffle_forces(ds, seed=k), r, progress=False)
            for k in range(K)
        ]

    t2, runs = best_of(explicit, repeat)
    want = np.array([f.bins["C_norm"].to_numpy() for f in runs])
    got = fc.null_curves["C_norm"].to_numpy().reshape(K, -1)
    diff = float(np.nanmax(np.abs(got - want)))
    print(f"\nforce_correlation at r = {r:g}, default bins and subnetwork, {K} shuffles")
    print("| task | time (s) |")
    print("|---|---:|")
    print(f"| force_correlation(ds, {r:g}) | {t0:.3f} |")
    print(f"| force_correlation(ds, {r:g}, null={K}) (same contacts and trees) | {t1:.3f} |")
    print(f"| {K} x force_correlation(shuffle_forces(ds, seed=k), {r:g}) | {t2:.3f} |")
    print(
        f"null cost over the plain run: {t1 - t0:.3f} s; explicit runs / shared null: {t2 / max(t1 - t0, 1e-9):.1f}x"
    )
    print(f"largest difference of the null curves: {diff:.2e}")


if __name__ == "__main__":
    main()
