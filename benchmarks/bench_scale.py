"""How percolation scales with the number of points (the "Scale" issue).

For 2-D (``--dim 3``: 3-D) random geometric graphs with normal forces
(exponential) of 12,500 / 50,000 / 200,000 points (density 0.6363, mean
degree 6, as ``bench_percolation.py``; ``--million`` adds 1,000,000), one thread, 101 r, 10 % random seeds, each size in its own
process so that its peak RSS is its own:

* stage wall / CPU times: generating the points, building the network, the
  exact thresholds r* (both axes), ``percolation()`` with its defaults and,
  where the installed contactnet has it, ``percolation(strong=True)`` (the
  extra strong-seed sweep ``mean_force`` needs);
* memory: the process's peak RSS after each stage (a high-water mark, so a
  stage only shows when it raises it), and the tracemalloc peak (NumPy and
  Python heap; the compiled kernels' scratch arrays are not traced) of one
  per-seed ``net.sweep`` and, where present, one ``net.accumulate`` of the
  same seeds;
* sizes above ``--full-max`` (default 50,000) only time build, r* and
  ``percolation()`` and trace ``accumulate`` (the per-seed sweep and the
  strong-seed run would take too long on a shared machine), and run
  ``percolation()`` first, so that the peak RSS after it is its own (on the
  generated points) rather than that of two networks;
* the fitted exponents ``t ~ n^a`` and ``peak RSS ~ n^b`` (least squares in
  log-log over the sizes run);
* a plain baseline measured in the same run, at the smallest size only: a
  BFS per seed per r with igraph (``subcomponent(mode="out")`` from both
  directions of each seed on the subgraph of edges with ``r_t >= r``) for a
  subset of seeds and 3 r, extrapolated to all seeds x 101 r;
* at sizes up to ``--reference-max`` (default 50,000; ``--no-reference``
  turns it off), the independent reference of
  ``benchmarks/reference_percolation.py`` (numba, a BFS per seed per r with
  the giant-SCC shortcut, all seeds x 101 r) beside ``percolation()``, both
  on the geometry-only RGG of the same points (no forces: the workload the
  "Scale" issue compared on), in the same process, with the ratio of their
  CPU times and whether the reference's per-r sums equal ``percolation``'s.
  The reference's time starts from the built network (its build is timed
  in ``percolation()`` only).

The machine is shared (2 cores, other sessions running): compare within one
run. Usage::

    python benchmarks/bench_scale.py [--sizes 12500 50000 200000] [--million] [--dim 3] [--json out.json]
        [--no-reference] [--reference-max 50000]
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_percolation import rgg as rgg_points

R = np.linspace(0, 1, 101)


def rgg(n: int, dim: int, density: float, degree: float, seed: int):
    """``bench_percolation``'s RGG with normal forces (exponential, mean 1) on its contacts."""
    from contactnet.tables import Snapshot

    snap = rgg_points(n, dim, density, degree, seed)
    con = snap.contacts.copy()
    con["fn"] = np.random.default_rng(seed + 1000).exponential(1.0, len(con))
    return Snapshot.from_pandas(snap.particles, con, snap.box)


def rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def stage(out: dict, name: str, f):
    t, c = time.perf_counter(), time.process_time()
    val = f()
    out[name] = {
        "wall": time.perf_counter() - t,
        "cpu": time.process_time() - c,
        "rss_mib": rss_mib(),
    }
    return val


def traced_peak_mib(f) -> float:
    tracemalloc.start()
    try:
        f()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def igraph_baseline(net, seed_rows, n_sub: int = 200, r_sub=(0.3, 0.6, 0.9)) -> dict:
    """BFS per seed per r with igraph on a subset, extrapolated to all seeds and 101 r."""
    g = net.graph
    q_all = np.searchsorted(net.contact_rows, seed_rows)
    sub = q_all[np.linspace(0, q_all.size - 1, min(n_sub, q_all.size)).astype(int)]
    wall = cpu = 0.0
    for rv in r_sub:
        t, c = time.perf_counter(), time.process_time()
        h = g.subgraph_edges(g.es.select(weight_ge=rv), delete_vertices=False)
        w_sub, c_sub = time.perf_counter() - t, time.process_time() - c
        t, c = time.perf_counter(), time.process_time()
        for q in sub:
            np.unique(
                np.concatenate(
                    [h.subcomponent(2 * q, mode="out"), h.subcomponent(2 * q + 1, mode="out")]
                )
                >> 1
            )
        w_bfs, c_bfs = time.perf_counter() - t, time.process_time() - c
        wall += w_sub + w_bfs * q_all.size / sub.size
        cpu += c_sub + c_bfs * q_all.size / sub.size
    scale = R.size / len(r_sub)
    return {"wall": wall * scale, "cpu": cpu * scale, "from": f"{sub.size} seeds x {len(r_sub)} r"}


def reference_stages(out: dict, n: int, dim: int) -> None:
    """``percolation()`` and the independent reference on the geometry-only RGG of the same points."""
    from reference_percolation import compare, reference_percolation

    from contactnet import LinearityNetwork, percolation

    reference_percolation(LinearityNetwork(rgg_points(600, 2, 0.6363, 6.0, 2)))  # compile
    geo = rgg_points(n, dim, 0.6363, 6.0, seed=1)
    res = stage(out, "percolation_geometry", lambda: percolation(geo, r=R, seed=0, progress=False))
    net = LinearityNetwork(geo)
    ref = stage(out, "reference", lambda: reference_percolation(net, R, seed=0))
    out["reference_differs"] = compare(ref, res.per_config)


def one_size(
    n: int,
    baseline: bool,
    lean: bool = False,
    dim: int = 2,
    reference: bool = False,
    build_only: bool = False,
) -> dict:
    import contactnet
    from contactnet import LinearityNetwork, percolation

    percolation(rgg(600, 2, 0.6363, 6.0, seed=2))  # load the cached compiled kernels
    out: dict = {
        "n": n,
        "contactnet": os.path.dirname(contactnet.__file__),
        "rss_start_mib": rss_mib(),
    }
    out["dim"] = dim
    snap = stage(out, "generate", lambda: rgg(n, dim, 0.6363, 6.0, seed=1))
    if build_only:  # the peak RSS after r* is then that of the network's build and r*
        net = stage(out, "build", lambda: LinearityNetwork(snap))
        stage(out, "thresholds", lambda: net.thresholds())
        out["contacts"], out["edges"] = int(net.contact_rows.size), int(net.n_edges)
        out["rss_peak_mib"] = rss_mib()
        out["seeds"] = out["strong_seeds"] = -1  # not drawn
        return out
    if lean:
        # First, so that the peak RSS after it is what a user's percolation() call
        # needs (the high-water mark would otherwise hold the network built below too).
        stage(out, "percolation", lambda: percolation(snap, r=R, seed=0, progress=False))
    net = stage(out, "build", lambda: LinearityNetwork(snap))
    stage(out, "thresholds", lambda: net.thresholds())
    out["contacts"], out["edges"] = int(net.contact_rows.size), int(net.n_edges)
    if not lean:
        stage(out, "percolation", lambda: percolation(snap, r=R, seed=0, progress=False))
    has_strong = "strong" in inspect.signature(percolation).parameters
    if has_strong and not lean:
        stage(
            out,
            "percolation_strong",
            lambda: percolation(snap, r=R, seed=0, progress=False, strong=True),
        )
    seed_rows = net.seed_rows("random", seed=np.random.default_rng(np.random.SeedSequence([0, 0])))
    out["seeds"] = int(seed_rows.size)
    out["strong_seeds"] = int(net.seed_rows("strong").size)
    if hasattr(net, "accumulate"):
        out["accumulate_traced_mib"] = traced_peak_mib(lambda: net.accumulate(R, seed_rows))
    if not lean:
        out["sweep_traced_mib"] = traced_peak_mib(lambda: net.sweep(R, seed_rows))
        if hasattr(net, "accumulate"):
            stage(out, "accumulate", lambda: net.accumulate(R, seed_rows))
        stage(out, "sweep", lambda: net.sweep(R, seed_rows))
    if baseline:
        out["igraph_bfs"] = igraph_baseline(net, seed_rows)
    out["rss_peak_mib"] = rss_mib()
    if reference:  # last, so that the RSS columns above are those of contactnet's stages
        reference_stages(out, n, dim)
    return out


def slope(ns, ys) -> float:
    ok = np.isfinite(ys) & (np.asarray(ys) > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(np.asarray(ns)[ok]), np.log(np.asarray(ys)[ok]), 1)[0])


def report(rows: list[dict]) -> None:
    print(f"contactnet scale benchmark: {rows[0]['contactnet']}")
    print(
        f"{rows[0].get('dim', 2)}-D RGG, density 0.6363, mean degree 6, 101 r, 10 % random seeds, one thread; "
        f"{os.cpu_count()} CPUs shared with other sessions, load {os.getloadavg()[0]:.1f}"
    )
    stages = [
        "generate",
        "build",
        "thresholds",
        "percolation",
        "percolation_strong",
        "accumulate",
        "sweep",
    ]
    print(
        f"{'points':>9s} {'contacts':>9s} {'seeds':>7s} {'strong':>7s} "
        + " ".join(f"{s[:12]:>12s}" for s in stages)
        + "   (wall s / CPU s)"
    )
    for d in rows:
        cells = [
            f"{d[s]['wall']:5.1f}/{d[s]['cpu']:5.1f}" if s in d else f"{'-':>11s}" for s in stages
        ]
        print(
            f"{d['n']:9d} {d['contacts']:9d} {d.get('seeds', -1):7d} {d.get('strong_seeds', -1):7d} "
            + " ".join(f"{c:>12s}" for c in cells)
        )
    print(
        f"{'points':>9s} "
        + " ".join(f"{'RSS>' + s[:8]:>13s}" for s in stages if s in rows[0])
        + f" {'sweep traced':>13s} {'accum traced':>13s}   (MiB)"
    )
    for d in rows:
        acc = d.get("accumulate_traced_mib", float("nan"))
        print(
            f"{d['n']:9d} "
            + " ".join(
                f"{d[s]['rss_mib']:13.0f}" if s in d else f"{'-':>13s}"
                for s in stages
                if s in rows[0]
            )
            + f" {d.get('sweep_traced_mib', float('nan')):13.1f} {acc:13.1f}"
        )
    ns = [d["n"] for d in rows]
    for s in ("build", "thresholds", "percolation", "percolation_strong", "sweep", "accumulate"):
        if all(s in d for d in rows):
            print(f"exponent: {s} CPU ~ n^{slope(ns, [d[s]['cpu'] for d in rows]):.2f}")

    def mib(key):
        return [d.get(key, float("nan")) for d in rows]

    print(
        f"exponent: peak RSS ~ n^{slope(ns, mib('rss_peak_mib')):.2f}; "
        f"sweep traced ~ n^{slope(ns, mib('sweep_traced_mib')):.2f}; "
        f"accumulate traced ~ n^{slope(ns, mib('accumulate_traced_mib')):.2f}"
    )
    for d in rows:
        if "igraph_bfs" in d:
            b = d["igraph_bfs"]
            print(
                f"baseline at {d['n']} points: igraph BFS per seed per r, all seeds x 101 r "
                f"[extrapolated from {b['from']}]: {b['wall']:.0f} s wall / {b['cpu']:.0f} s CPU; "
                f"percolation() CPU is {b['cpu'] / d['percolation']['cpu']:,.0f}x less"
            )
    ref_rows = [d for d in rows if "reference" in d]
    if ref_rows:
        print(
            "against the independent reference (benchmarks/reference_percolation.py: numba, BFS per "
            "seed per r, giant-SCC shortcut), geometry-only RGG of the same points, same process:"
        )
        print(
            f"{'points':>9s} {'percolation()':>14s} {'reference':>12s} {'ratio CPU':>10s} "
            f"{'ratio wall':>10s} {'equal sums':>10s}   (wall s / CPU s)"
        )
        for d in ref_rows:
            p, rf = d["percolation_geometry"], d["reference"]
            eq = "yes" if not d["reference_differs"] else "NO: " + ",".join(d["reference_differs"])
            print(
                f"{d['n']:9d} {p['wall']:6.2f}/{p['cpu']:6.2f} {rf['wall']:6.2f}/{rf['cpu']:6.2f} "
                f"{p['cpu'] / rf['cpu']:10.3f} {p['wall'] / rf['wall']:10.3f} {eq:>10s}"
            )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[12_500, 50_000, 200_000])
    ap.add_argument("--million", action="store_true", help="also 1,000,000 points")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--baseline", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--json", help="also write the measurements here")
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3), help="RGGs in 2-D or 3-D")
    ap.add_argument(
        "--full-max",
        type=int,
        default=50_000,
        help="larger sizes only time build, r* and percolation() and trace accumulate "
        "(no per-seed sweep, no strong=True run)",
    )
    ap.add_argument(
        "--no-reference",
        action="store_true",
        help="no independent reference (benchmarks/reference_percolation.py) beside percolation()",
    )
    ap.add_argument(
        "--reference-max",
        type=int,
        default=50_000,
        help="the reference runs at sizes up to this (default 50,000)",
    )
    ap.add_argument("--reference", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument(
        "--build-only",
        action="store_true",
        help="only generate, build and r* (their peak RSS is then their own; no percolation)",
    )
    args = ap.parse_args()
    if args.one:
        lean = args.one > args.full_max
        print(
            json.dumps(
                one_size(
                    args.one,
                    args.baseline,
                    lean=lean,
                    dim=args.dim,
                    reference=args.reference,
                    build_only=args.build_only,
                )
            )
        )
        return
    sizes = sorted(set(args.sizes + ([1_000_000] if args.million else [])))
    rows = []
    for k, n in enumerate(sizes):
        cmd = [sys.executable, __file__, "--one", str(n), "--full-max", str(args.full_max)]
        cmd += ["--dim", str(args.dim)] + (["--baseline"] if k == 0 and n <= args.full_max else [])
        cmd += ["--reference"] if not args.no_reference and n <= args.reference_max else []
        cmd += ["--build-only"] if args.build_only else []
        res = subprocess.run(cmd, capture_output=True, text=True, check=True)
        rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
        print(f"  done {n} points", file=sys.stderr, flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    report(rows)


if __name__ == "__main__":
    main()
