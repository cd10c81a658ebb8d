"""Benchmark of the linearity network engine (issue 4, DESIGN.md section 4).

Prints one table: building the graph, the exact threshold r*, the full
percolation statistics (101 r, 10 % random seeds) on a 2-D random geometric
graph of 12,500 points (density 0.6363, mean degree 6), against baselines
measured in the same run with the same seeds and r:

  (a) a BFS per seed per r with igraph (``subcomponent(mode="out")`` from both
      directions of the seed on the subgraph of edges with r_t >= r);
  (b) the same with networkx;
  (c) one bottleneck (maximin) search per seed, numba, without sharing the
      giant component (what one search per seed costs; igraph and SciPy have
      no maximin search, which is why the kernels are compiled).

The baselines run on a subset of seeds and r and are extrapolated (labelled).
Their cluster sizes are compared with the fast path on that subset. Then a
3-D configuration of 100,000 points: build, r*, peak memory (own process).

The machine is shared: timings are noisy, compare ratios within one run.
Usage: python benchmarks/bench_percolation.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from contactnet.tables import Box, Snapshot


def rgg(
    n: int, dim: int, density: float, degree: float, seed: int, periodic_x: bool = False
) -> Snapshot:
    """RGG; points within R/2 of a non-periodic face are wall particles."""
    rng = np.random.default_rng(seed)
    L = (n / density) ** (1 / dim)
    R = (
        np.sqrt(degree / (np.pi * density))
        if dim == 2
        else (3 * degree / (4 * np.pi * density)) ** (1 / 3)
    )
    x = rng.uniform(0, L, size=(n, dim))
    per = np.zeros(dim, bool)
    per[0] = periodic_x
    tree = cKDTree(x, boxsize=np.where(per, L, 1e9 * L)) if periodic_x else cKDTree(x)
    pairs = tree.query_pairs(R, output_type="ndarray")
    wall = ((x < R / 2) | (x > L - R / 2))[:, ~per].any(axis=1)
    parts = pd.DataFrame({"id": np.arange(n), "radius": R / 2, "wall": wall})
    for a, k in enumerate("xyz"[:dim]):
        parts[k] = x[:, a]
    con = pd.DataFrame({"i": pairs[:, 0], "j": pairs[:, 1]})
    return Snapshot.from_pandas(parts, con, Box(np.zeros(dim), np.full(dim, L), per))


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def timed(f, repeat=1):
    """Best wall time of ``repeat`` runs; the CPU time of that run is left in ``timed.last_cpu``."""
    best, out, cpu = np.inf, None, np.inf
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        out = f()
        w, c = time.perf_counter() - t, time.process_time() - c
        if w < best:
            best, cpu = w, c
    timed.last_cpu = cpu
    return best, out


def part_3d(n: int) -> dict:
    from contactnet.graph import LinearityNetwork

    t0 = time.perf_counter()
    snap = rgg(n, 3, 1.0, 6.0, seed=7)
    t_gen = time.perf_counter() - t0
    LinearityNetwork(rgg(500, 3, 1.0, 6.0, 1)).threshold()  # load compiled kernels
    t_build, net = timed(lambda: LinearityNetwork(snap))
    t_ig, _ = timed(lambda: net.graph)
    t_r, rstar = timed(lambda: net.threshold())
    return {
        "n": n,
        "contacts": int(net.contact_rows.size),
        "edges": net.n_edges,
        "gen": t_gen,
        "build": t_build,
        "igraph": t_ig,
        "rstar_time": t_r,
        "rstar": rstar,
        "peak_mib": peak_rss_mib(),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller baseline subsets")
    ap.add_argument("--part", default="all")
    ap.add_argument("--n3d", type=int, default=100_000)
    args = ap.parse_args()
    if args.part == "3d":
        print(json.dumps(part_3d(args.n3d)))
        return

    import igraph as ig
    import networkx as nx

    from contactnet import LinearityNetwork, percolation

    rows = []

    def row(what, seconds, note="", cpu=None):
        rows.append((what, seconds, timed.last_cpu if cpu is None else cpu, note))

    snap = rgg(12_500, 2, 0.6363, 6.0, seed=1)
    # warm-up: load the cached compiled kernels outside the timings
    percolation(rgg(600, 2, 0.6363, 6.0, seed=2))

    t_build, net = timed(lambda: LinearityNetwork(snap), repeat=3)
    row(
        "graph build (NumPy arrays)",
        t_build,
        f"{net.contact_rows.size} contacts, {net.n_vertices} vertices, {net.n_edges} edges",
    )
    t_ig, _ = timed(lambda: LinearityNetwork(snap).graph, repeat=2)
    row("graph build + igraph.Graph", t_ig)
    fresh = iter(
        [LinearityNetwork(snap) for _ in range(3)]
    )  # a network caches its wall-to-wall searches
    t_r, rstar = timed(lambda: next(fresh).threshold(), repeat=3)
    row("exact r* (widest path, both axes)", t_r, f"r* = {rstar:.6f}")
    r = np.linspace(0, 1, 101)
    t_perc, _ = timed(lambda: percolation(snap, r=r, seed=0), repeat=3)
    c_perc = timed.last_cpu
    row(
        "percolation(): 101 r, 10 % seeds, all stats",
        t_perc,
        "build + r* + S, S_site, N, Rg, spans ...",
    )

    snap_p = rgg(12_500, 2, 0.6363, 6.0, seed=1, periodic_x=True)
    percolation(rgg(600, 2, 0.6363, 6.0, seed=2, periodic_x=True))
    t_pp, _ = timed(lambda: percolation(snap_p, r=r, seed=0), repeat=2)
    row(
        "percolation(), same points, x periodic (walls y)",
        t_pp,
        "positions unwrapped along the search trees",
    )

    seed_rows = net.seed_rows("random", seed=np.random.default_rng(np.random.SeedSequence([0, 0])))
    seeds_q = np.searchsorted(
        net.contact_rows, seed_rows
    )  # vertices 2q, 2q + 1 (the baselines' BFS)
    n_seeds = seeds_q.size
    t_fast, st = timed(lambda: net.sweep(r, seed_rows), repeat=3)
    c_fast = timed.last_cpu
    row(
        "  of which cluster statistics (net.sweep, shared giant)",
        t_fast,
        f"{n_seeds} seeds x 101 r",
    )
    t_noshare, st2 = timed(lambda: net.sweep(r, seed_rows, share_giant=False))
    c_noshare = timed.last_cpu
    same = np.array_equal(st.size, st2.size) and np.array_equal(st.span, st2.span)
    row("(c) maximin per seed, no sharing (numba)", t_noshare, f"identical: {same}")

    # (a) igraph BFS per seed per r, on a subset, extrapolated
    g = net.graph
    r_sub = r[::20] if not args.quick else r[::50]
    n_sub = 400 if not args.quick else 100
    sub = seeds_q[np.linspace(0, n_seeds - 1, n_sub).astype(int)]
    t_ig_total, c_ig_total, mismatches, compared = 0.0, 0.0, 0, 0
    for rv in r_sub:
        t, c = time.perf_counter(), time.process_time()
        h = g.subgraph_edges(g.es.select(weight_ge=rv), delete_vertices=False)
        t_sub, c_sub = time.perf_counter() - t, time.process_time() - c
        t, c = time.perf_counter(), time.process_time()
        sizes = []
        for q in sub:
            a = h.subcomponent(2 * q, mode="out")
            b = h.subcomponent(2 * q + 1, mode="out")
            reach = np.unique(np.concatenate([a, b]) >> 1)
            # a seed with no kept triplet is not a cluster (size 0 in the fast arrays)
            sizes.append(reach.size if (len(a) > 1 or len(b) > 1) else 0)
        t_bfs, c_bfs = time.perf_counter() - t, time.process_time() - c
        k = int(np.searchsorted(r, rv))
        pos = np.searchsorted(seeds_q, sub)
        mismatches += int((np.array(sizes) != st.size[pos, k]).sum())
        compared += len(sub)
        t_ig_total += t_sub + t_bfs * n_seeds / len(sub)
        c_ig_total += c_sub + c_bfs * n_seeds / len(sub)
    t_a = t_ig_total * r.size / len(r_sub)
    c_a = c_ig_total * r.size / len(r_sub)
    row(
        "(a) igraph BFS per seed per r [extrapolated]",
        t_a,
        cpu=c_a,
        note=f"from {len(sub)} seeds x {len(r_sub)} r; {compared} sizes compared, {mismatches} differ",
    )

    # (b) networkx, smaller subset
    src, dst, w = net.edges
    r_nx = r[20::30]
    sub_nx = sub[:: max(1, len(sub) // (40 if not args.quick else 10))]
    t_nx_total, c_nx_total, nx_mis = 0.0, 0.0, 0
    for rv in r_nx:
        t, c = time.perf_counter(), time.process_time()
        G = nx.DiGraph()
        G.add_nodes_from(range(net.n_vertices))
        k = w >= rv
        G.add_edges_from(zip(src[k].tolist(), dst[k].tolist(), strict=True))
        t_sub, c_sub = time.perf_counter() - t, time.process_time() - c
        t, c = time.perf_counter(), time.process_time()
        kk = int(np.searchsorted(r, rv))
        for q in sub_nx:
            a = nx.descendants(G, 2 * q) | {2 * q}
            b = nx.descendants(G, 2 * q + 1) | {2 * q + 1}
            size = len({v >> 1 for v in a | b}) if (len(a) > 1 or len(b) > 1) else 0
            nx_mis += int(size != st.size[np.searchsorted(seeds_q, q), kk])
        t_bfs, c_bfs = time.perf_counter() - t, time.process_time() - c
        t_nx_total += t_sub + t_bfs * n_seeds / len(sub_nx)
        c_nx_total += c_sub + c_bfs * n_seeds / len(sub_nx)
    t_b = t_nx_total * r.size / len(r_nx)
    c_b = c_nx_total * r.size / len(r_nx)
    row(
        "(b) networkx BFS per seed per r [extrapolated]",
        t_b,
        cpu=c_b,
        note=f"from {len(sub_nx)} seeds x {len(r_nx)} r; {nx_mis} sizes differ",
    )

    peak2d = peak_rss_mib()
    out = subprocess.run(
        [sys.executable, __file__, "--part", "3d", "--n3d", str(args.n3d)],
        capture_output=True,
        text=True,
        check=True,
    )
    d3 = json.loads(out.stdout.strip().splitlines()[-1])

    print(
        f"contactnet percolation benchmark  (igraph {ig.__version__}, networkx {nx.__version__}; "
        "shared 2-core machine: timings are noisy, compare ratios)"
    )
    print(
        f"2-D RGG: 12,500 points, density 0.6363, mean degree 6, {n_seeds} seeds (10 %), 101 r in [0, 1]"
    )
    print(f"{'step':52s} {'wall s':>10s} {'CPU s':>10s} {'CPU vs percolation()':>21s}  note")
    for what, s, c, note in rows:
        print(f"{what:52s} {s:10.3f} {c:10.3f} {c / c_perc:20.1f}x  {note}")
    print(f"{'peak RSS of the 2-D process (MiB)':52s} {peak2d:12.0f}")
    print(
        "(wall = best of repeats; CPU = process time of that run, i.e. one core; the baselines' wall"
    )
    print(
        " times are extrapolated from their subsets as  per-r subgraph cost + per-seed BFS cost x all seeds, x 101/len(r subset))"
    )
    print(
        f"speed-up (CPU) of the cluster statistics vs (a): {c_a / c_fast:,.0f}x; percolation() vs (a): {c_a / c_perc:,.0f}x; "
        f"vs (b): {c_b / c_perc:,.0f}x; shared giant vs (c): {c_noshare / c_fast:,.1f}x"
    )
    print(
        f"(same in wall time: {t_a / t_fast:,.0f}x, {t_a / t_perc:,.0f}x, {t_b / t_perc:,.0f}x, {t_noshare / t_fast:,.1f}x)"
    )
    print(
        f"3-D RGG: {d3['n']:,} points, density 1, mean degree 6: {d3['contacts']:,} contacts, {d3['edges']:,} edges"
    )
    print(f"{'  build (NumPy arrays)':52s} {d3['build']:12.3f}")
    print(f"{'  igraph.Graph':52s} {d3['igraph']:12.3f}")
    print(f"{'  exact r* (all three axes)':52s} {d3['rstar_time']:12.3f}  r* = {d3['rstar']:.6f}")
    print(
        f"{'  build + igraph + r* (target < 30 s)':52s} {d3['build'] + d3['igraph'] + d3['rstar_time']:12.3f}"
    )
    print(f"{'  peak RSS of the 3-D process (MiB)':52s} {d3['peak_mib']:12.0f}")


if __name__ == "__main__":
    main()
