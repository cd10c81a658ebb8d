"""``contactnet rgg-scaling``: the paper's random-geometric-graph result by finite-size scaling."""

from __future__ import annotations

import time

#: Supplement section 4 / main text: r_c = 0.646 +- 0.0009, nu = 0.98 +- 0.034,
#: phi = 1.42 +- 0.037 (95 % regression intervals, 50000 configurations).
PAPER = {"r_c": (0.646, 0.0009), "nu": (0.98, 0.034), "phi": (1.42, 0.037)}

DEFAULT_SIZES = (10, 20, 40, 80)
DEFAULT_CONFIGS = (10000, 6000, 3000, 1200)
DEFAULT_STATS = (1500, 800, 400, 150)


def register(sub) -> None:
    p = sub.add_parser(
        "rgg-scaling",
        help="critical linearity r_c and exponents nu, phi of random geometric graphs (paper Fig. S4)",
        description="Generate random geometric graphs (density 0.6363, mean degree 6) at several "
        "sizes, compute exact percolation thresholds and sampled cluster sizes, and "
        "estimate r_c, nu and phi by finite-size scaling with bootstrap confidence "
        "intervals, printed beside the paper's values.",
    )
    p.add_argument(
        "--sizes",
        type=float,
        nargs="+",
        default=list(DEFAULT_SIZES),
        help="box sides L in units of the connection distance (default: 10 20 40 80)",
    )
    p.add_argument(
        "--configs",
        type=int,
        nargs="+",
        default=list(DEFAULT_CONFIGS),
        help="configurations per size, one number or one per size (default: 10000 6000 3000 1200)",
    )
    p.add_argument(
        "--stats",
        type=int,
        nargs="+",
        default=list(DEFAULT_STATS),
        help="how many of them get the sampled cluster statistics (for phi), one number or one "
        "per size (default: 1500 800 400 150)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--n-jobs",
        dest="n_jobs",
        type=int,
        default=None,
        help="local worker processes (-1: all CPUs)",
    )
    p.add_argument(
        "--dask",
        type=int,
        default=None,
        metavar="N",
        help="run on a local Dask cluster of N single-threaded workers instead",
    )
    p.add_argument(
        "--n-boot",
        dest="n_boot",
        type=int,
        default=1000,
        help="bootstrap replicates (default 1000)",
    )
    p.add_argument(
        "--r-min",
        dest="r_min",
        type=float,
        default=0.60,
        help="lowest r of the sampled statistics",
    )
    p.add_argument(
        "--r-max",
        dest="r_max",
        type=float,
        default=0.70,
        help="highest r of the sampled statistics",
    )
    p.add_argument(
        "--r-step",
        dest="r_step",
        type=float,
        default=0.0025,
        help="r step of the sampled statistics",
    )
    p.add_argument(
        "--boundary",
        type=float,
        default=1.0,
        help="thickness of the boundary layers in units of R (default 1)",
    )
    p.add_argument("--axis", default=None, help="spanning axis (x or y; default: either)")
    p.add_argument(
        "--out",
        default=None,
        help="directory for the tables (estimates, sizes, collapse, per-config); "
        "never a folder contactnet did not write",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace a previous rgg-scaling output at --out"
    )
    p.add_argument(
        "--compare-backends",
        dest="compare",
        type=int,
        default=0,
        metavar="N",
        help="first time N configurations serially, with 2 processes and on a 2-worker Dask "
        "cluster, and check the results are identical",
    )
    p.add_argument(
        "--compare-size",
        dest="compare_size",
        type=float,
        default=40.0,
        help="size L of the backend comparison (default 40)",
    )
    p.add_argument("--progress", action="store_true", help="show progress bars")
    p.set_defaults(func=run)


def _dask_client(n):
    from dask.distributed import Client

    from ._common import local_cluster

    cluster = local_cluster(n)
    return Client(cluster), cluster


def compare_backends(L: float, n: int, *, seed: int = 0, r=None, progress=None) -> dict:
    """Seconds for ``n`` configurations at size ``L``: serial, 2 processes, 2 Dask workers.

    Raises ``AssertionError`` when the three per-configuration tables differ.
    """
    import pandas as pd

    from .. import rgg_ensemble

    out = {}
    t = time.perf_counter()
    a = rgg_ensemble([L], n, seed=seed, r=r, progress=progress)
    out["serial"] = time.perf_counter() - t
    t = time.perf_counter()
    b = rgg_ensemble([L], n, seed=seed, r=r, n_jobs=2, progress=progress)
    out["processes (n_jobs=2)"] = time.perf_counter() - t
    t = time.perf_counter()
    client, cluster = _dask_client(2)
    out["dask cluster start"] = time.perf_counter() - t
    try:
        t = time.perf_counter()
        c = rgg_ensemble([L], n, seed=seed, r=r, client=client, progress=progress)
        out["dask (2 workers)"] = time.perf_counter() - t
    finally:
        client.close()
        cluster.close()
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame())
    pd.testing.assert_frame_equal(a.to_frame(), c.to_frame())
    return out


def paper_table(res):
    """Our estimates beside the paper's, as a DataFrame."""
    import pandas as pd

    rows = []
    for _, e in res.estimates.iterrows():  # one row per estimate, in finite_size_scaling's order
        q = e["quantity"]
        pv, pe = PAPER.get(q, (float("nan"), float("nan")))
        # Consistent when the two intervals overlap.
        overlap = (e["ci_low"] <= pv + pe) and (pv - pe <= e["ci_high"]) if q in PAPER else None
        rows.append(
            {
                "quantity": q,
                "value": e["value"],
                "ci_low": e["ci_low"],
                "ci_high": e["ci_high"],
                "paper": pv,
                "paper_err": pe,
                "consistent": "" if overlap is None else ("yes" if overlap else "NO"),
            }
        )
    return pd.DataFrame(rows)


def run(args) -> int:
    import numpy as np
    import pandas as pd

    from .. import finite_size_scaling, rgg_ensemble

    sizes = [float(L) for L in args.sizes]

    def per_size(values, name):
        if len(values) == 1:
            return {L: values[0] for L in sizes}
        if len(values) == len(sizes):
            return dict(zip(sizes, values, strict=True))
        raise SystemExit(f"contactnet rgg-scaling: --{name} takes one number or one per size")

    if args.out:  # the output rule before any work (docs/safety.md)
        from .._atomic import check_output

        check_output(args.out, kind="rgg-scaling", overwrite=args.overwrite)
    counts = per_size(args.configs, "configs")
    n_stats = {L: min(v, counts[L]) for L, v in per_size(args.stats, "stats").items()}
    r = np.round(np.arange(args.r_min, args.r_max + args.r_step / 2, args.r_step), 6)
    progress = True if args.progress else None

    if args.compare:
        L = args.compare_size
        t = compare_backends(L, args.compare, seed=args.seed, r=r, progress=progress)
        print(f"backends, {args.compare} configurations at L = {L:g} (identical results):")
        for k, v in t.items():
            print(f"  {k:22s} {v:8.1f} s")
        print(flush=True)

    client = cluster = None
    if args.dask:
        client, cluster = _dask_client(args.dask)
    t0 = time.perf_counter()
    try:
        ens = rgg_ensemble(
            sizes,
            counts,
            n_stats=n_stats,
            r=r,
            seed=args.seed,
            boundary=args.boundary,
            axis=args.axis,
            n_jobs=args.n_jobs,
            client=client,
            progress=progress,
        )
    finally:
        if client is not None:
            assert cluster is not None  # _dask_client makes both
            client.close()
            cluster.close()
    t_ens = time.perf_counter() - t0
    frame = ens.to_frame()
    t0 = time.perf_counter()
    res = finite_size_scaling(frame, n_boot=args.n_boot, seed=args.seed, progress=progress)
    t_fss = time.perf_counter() - t0
    # Corrections to scaling: the same analysis without the smallest size.
    res_big = None
    if len(sizes) > 3:
        res_big = finite_size_scaling(
            frame[frame["L"] > min(sizes)], n_boot=args.n_boot, seed=args.seed, progress=progress
        )

    backend = (
        f"dask ({args.dask} workers)"
        if args.dask
        else f"{args.n_jobs} processes"
        if args.n_jobs and args.n_jobs != 1
        else "serial"
    )
    print(
        "random geometric graphs: density 0.6363, mean degree 6, boundary layers "
        f"{args.boundary:g} R, spanning {'any axis' if args.axis is None else 'along ' + args.axis}"
    )
    print(f"sizes and configurations ({backend}):")
    for L in sizes:
        ts, tt = ens.timings[L]
        print(
            f"  L = {L:5g}  N = {ens.n_particles[L]:7.0f}  configs = {counts[L]:6d} "
            f"(statistics {n_stats[L]:5d}: {ts:7.1f} s, thresholds only: {tt:7.1f} s)"
        )
    print(
        f"ensembles {t_ens:.1f} s, finite-size scaling ({args.n_boot} bootstrap replicates) {t_fss:.1f} s"
    )
    print()
    with pd.option_context(
        "display.width", 200, "display.max_columns", 20, "display.precision", 4
    ):
        print("per size:")
        print(res.sizes.to_string(index=False))
        print()
        print(f"estimates ({100 * res.level:.0f} % bootstrap intervals) beside the paper:")
        print(paper_table(res).to_string(index=False))
        if res_big is not None:
            print()
            print(f"the same without L = {min(sizes):g} (corrections to scaling):")
            print(paper_table(res_big).to_string(index=False))
    if args.out:
        from .._atomic import atomic_directory

        # one complete write, atomically, or nothing (the output lock and rule as for every writer)
        with atomic_directory(args.out, kind="rgg-scaling", overwrite=args.overwrite) as tmp:
            frame.to_parquet(tmp / "per_config.parquet")
            res.estimates.to_csv(tmp / "estimates.csv", index=False)
            if res_big is not None:
                res_big.estimates.to_csv(tmp / "estimates_without_smallest.csv", index=False)
            res.sizes.to_csv(tmp / "sizes.csv", index=False)
            res.collapse.to_parquet(tmp / "collapse.parquet")
        print(f"\ntables written to {args.out}")
    return 0
