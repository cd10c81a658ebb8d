"""An independent reference for ``contactnet.percolation``: numba, one BFS per seed per r, giant-SCC shortcut.

The baseline issue 16 ("Scale") measured contactnet against, rebuilt so the
target "percolation at most half the reference's time at 50k points" can be
measured (docs/performance.md, "Against an independent reference"). It
shares no code with contactnet's sweep: it takes only the network's public
arrays (``net.edges``, ``net.contact_rows``, ``net.vertex_tail`` /
``vertex_head``, ``net.wall_vertices``) and the snapshot's positions and
forces, and computes, for each r of the grid and the random seeds
``percolation`` draws for configuration 0 (docs/percolation.md, "Seeds" and
"Sampled statistics"):

* per seed, the cluster as directed reachability along edges with
  ``r_t >= r`` from both directions of the seed, counted as undirected
  contacts (a seed with no kept edge is no cluster): its size, its particles
  (the endpoints of its contacts), its radius of gyration, its fn sum and
  whether it spans an axis (a low-wall and a high-wall contact);
* the giant-SCC shortcut: at each r the largest strongly connected component
  ``G`` of the kept edges (iterative Tarjan) and everything ``G`` reaches,
  ``R(G)``, with its totals. A seed's search that meets a vertex of ``G``
  does not expand it: the seed's cluster is then its explored set united with
  ``R(G)``, counted as ``R(G)``'s totals plus what it explored outside
  ``R(G)`` (explored contacts and particles inside ``R(G)`` are kept in a
  second tally, used only when the search never meets ``G``); after the meet,
  vertices of ``R(G)`` are not expanded either. Exact: any vertex reachable
  from a vertex of ``G`` is in ``R(G)``;
* per r the sums ``percolation`` reports per configuration: ``n_clusters``
  (non-spanning), ``n_spanning``, ``sum_s``, ``sum_s2``, ``sum_rg``, the
  force sums, the union of all clusters (``union_contacts``,
  ``union_particles`` = ``N``, ``union_fn``), and ``P`` (1 when a cluster
  seeded at a low-wall contact spans: a multi-source BFS from the low-wall
  vertices per axis and r).

Boxes with periodic axes are refused (the radius of gyration would need the
cluster's unwrapping). Usage as a benchmark (each code version in its own
process, interleaved; the calibration of docs/performance.md)::

    python benchmarks/reference_percolation.py --sizes 12500 50000 --repeat 2 \
        --src src --src /tmp/old16/src
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numba as nb
import numpy as np

R_GRID = np.linspace(0, 1, 101)


def random_seed_positions(m: int, seed: int, config: int = 0, fraction: float = 0.1) -> np.ndarray:
    """Positions (in ``net.contact_rows``) of the random seeds ``percolation`` draws for configuration ``config``.

    ``round(fraction * m)`` (at least 1) of the ``m`` contacts, without
    replacement, from ``default_rng(SeedSequence([seed, config]))``, sorted
    (docs/percolation.md, "Seeds").
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(config)]))
    k = min(m, max(1, round(fraction * m))) if m else 0
    return np.sort(rng.choice(m, size=k, replace=False)).astype(np.int64)


# ----------------------------------------------------------------- kernels
# Out-edges of each vertex are sorted by weight, descending, so "the edges with
# r_t >= r" is a prefix of the row: every loop below stops at the first w < r.


@nb.njit(cache=True)
def largest_scc(indptr, dst, w, r, n):
    """Mask of the largest strongly connected component of the edges with ``w >= r`` (iterative Tarjan)."""
    index = np.full(n, -1, np.int64)
    low = np.zeros(n, np.int64)
    onstack = np.zeros(n, np.bool_)
    stack = np.empty(n, np.int64)
    comp = np.full(n, -1, np.int64)
    cs_v = np.empty(n, np.int64)  # call stack: vertex and next edge
    cs_e = np.empty(n, np.int64)
    sp = 0
    counter = 0
    ncomp = 0
    best, best_size = -1, 0
    for root in range(n):
        if index[root] >= 0:
            continue
        depth = 0
        cs_v[0] = root
        cs_e[0] = indptr[root]
        index[root] = counter
        low[root] = counter
        counter += 1
        stack[sp] = root
        sp += 1
        onstack[root] = True
        while depth >= 0:
            v = cs_v[depth]
            e = cs_e[depth]
            end = indptr[v + 1]
            descended = False
            while e < end and w[e] >= r:
                u = dst[e]
                e += 1
                if index[u] < 0:
                    cs_e[depth] = e
                    depth += 1
                    cs_v[depth] = u
                    cs_e[depth] = indptr[u]
                    index[u] = counter
                    low[u] = counter
                    counter += 1
                    stack[sp] = u
                    sp += 1
                    onstack[u] = True
                    descended = True
                    break
                if onstack[u] and index[u] < low[v]:
                    low[v] = index[u]
            if descended:
                continue
            if low[v] == index[v]:
                size = 0
                while True:
                    sp -= 1
                    x = stack[sp]
                    onstack[x] = False
                    comp[x] = ncomp
                    size += 1
                    if x == v:
                        break
                if size > best_size:
                    best, best_size = ncomp, size
                ncomp += 1
            depth -= 1
            if depth >= 0:
                p = cs_v[depth]
                if low[v] < low[p]:
                    low[p] = low[v]
    return comp == best


@nb.njit(cache=True)
def reach_of(indptr, dst, w, r, sources_mask):
    """Vertices reachable along edges with ``w >= r`` from the vertices of ``sources_mask``."""
    n = sources_mask.size
    seen = sources_mask.copy()
    queue = np.empty(n, np.int64)
    tail = 0
    for v in range(n):
        if seen[v]:
            queue[tail] = v
            tail += 1
    head = 0
    while head < tail:
        v = queue[head]
        head += 1
        for e in range(indptr[v], indptr[v + 1]):
            if w[e] < r:
                break
            u = dst[e]
            if not seen[u]:
                seen[u] = True
                queue[tail] = u
                tail += 1
    return seen


@nb.njit(cache=True)
def spans_from_low(indptr, dst, w, r, lo_c, hi_c):
    """Whether a cluster seeded at a low-wall contact contains a high-wall contact at ``r``."""
    n = indptr.size - 1
    seen = np.zeros(n, np.bool_)
    queue = np.empty(n, np.int64)
    tail = 0
    for c in range(lo_c.size):
        if lo_c[c]:
            a, b = 2 * c, 2 * c + 1
            cluster = (indptr[a] < indptr[a + 1] and w[indptr[a]] >= r) or (
                indptr[b] < indptr[b + 1] and w[indptr[b]] >= r
            )
            if cluster and hi_c[c]:
                return True
            seen[a] = seen[b] = True
            queue[tail] = a
            queue[tail + 1] = b
            tail += 2
    head = 0
    while head < tail:
        v = queue[head]
        head += 1
        for e in range(indptr[v], indptr[v + 1]):
            if w[e] < r:
                break
            u = dst[e]
            if hi_c[u >> 1]:
                return True
            if not seen[u]:
                seen[u] = True
                queue[tail] = u
                tail += 1
    return False


@nb.njit(cache=True)
def sweep_r(
    indptr, dst, w, r, seeds, c_tail, c_head, fn, x, wallbits, span_mask, shortcut, out, k
):
    """All seeds' clusters at one ``r``, folded into row ``k`` of the per-r sums ``out``.

    ``out`` columns: 0 n_clusters, 1 n_spanning, 2 sum_s, 3 sum_s2, 4 sum_rg,
    5 n_all, 6 fn_cluster_sum, 7 fn_pooled_sum, 8 size_pooled,
    9 union_contacts, 10 union_particles, 11 union_fn.
    """
    n = indptr.size - 1
    nc = n // 2
    npart = x.shape[0]
    dim = x.shape[1]
    if shortcut:
        giant = largest_scc(indptr, dst, w, r, n)
        greach = reach_of(indptr, dst, w, r, giant)
    else:
        giant = np.zeros(n, np.bool_)
        greach = np.zeros(n, np.bool_)
    # R(G)'s totals: contacts, their fn and wall bits, its particles' count and sums.
    in_c = np.zeros(nc, np.bool_)
    in_p = np.zeros(npart, np.bool_)
    g_size, g_fn, g_wall, g_np = 0, 0.0, 0, 0
    g_sx = np.zeros(dim)
    g_sxx = 0.0
    for c in range(nc):
        if greach[2 * c] or greach[2 * c + 1]:
            in_c[c] = True
            g_size += 1
            g_fn += fn[c]
            g_wall |= wallbits[c]
            for p in (c_tail[c], c_head[c]):
                if not in_p[p]:
                    in_p[p] = True
                    g_np += 1
                    for d in range(dim):
                        g_sx[d] += x[p, d]
                        g_sxx += x[p, d] * x[p, d]
    vstamp = np.full(n, -1, np.int64)
    cstamp = np.full(nc, -1, np.int64)
    pstamp = np.full(npart, -1, np.int64)
    in_union = np.zeros(nc, np.bool_)
    union_giant = False
    queue = np.empty(n, np.int64)
    sx_o = np.zeros(dim)  # explored outside R(G)
    sx_i = np.zeros(dim)  # explored inside R(G)
    for s in range(seeds.size):
        q = seeds[s]
        a, b = 2 * q, 2 * q + 1
        if not (
            (indptr[a] < indptr[a + 1] and w[indptr[a]] >= r)
            or (indptr[b] < indptr[b + 1] and w[indptr[b]] >= r)
        ):
            continue  # no kept triplet: not a cluster
        hit = False
        size_o = size_i = np_o = np_i = 0
        fn_o = fn_i = sxx_o = sxx_i = 0.0
        sx_o[:] = 0.0
        sx_i[:] = 0.0
        wall = 0
        tail = 0
        for v in (a, b):
            vstamp[v] = s
            if giant[v]:
                hit = True
            else:
                queue[tail] = v
                tail += 1
        head = 0
        while head < tail:
            v = queue[head]
            head += 1
            if hit and greach[v]:
                continue  # R(G) is counted whole
            c = v >> 1
            if cstamp[c] != s:
                cstamp[c] = s
                in_union[c] = True
                wall |= wallbits[c]
                if in_c[c]:
                    size_i += 1
                    fn_i += fn[c]
                else:
                    size_o += 1
                    fn_o += fn[c]
                for p in (c_tail[c], c_head[c]):
                    if pstamp[p] != s:
                        pstamp[p] = s
                        if in_p[p]:
                            np_i += 1
                            for d in range(dim):
                                sx_i[d] += x[p, d]
                                sxx_i += x[p, d] * x[p, d]
                        else:
                            np_o += 1
                            for d in range(dim):
                                sx_o[d] += x[p, d]
                                sxx_o += x[p, d] * x[p, d]
            for e in range(indptr[v], indptr[v + 1]):
                if w[e] < r:
                    break
                u = dst[e]
                if vstamp[u] == s:
                    continue
                vstamp[u] = s
                if giant[u]:
                    hit = True
                elif not (hit and greach[u]):
                    queue[tail] = u
                    tail += 1
        if hit:
            union_giant = True
            size = size_o + g_size
            fsum = fn_o + g_fn
            np_all = np_o + g_np
            sxx = sxx_o + g_sxx
            wall |= g_wall
            sx = sx_o + g_sx
        else:
            size = size_o + size_i
            fsum = fn_o + fn_i
            np_all = np_o + np_i
            sxx = sxx_o + sxx_i
            sx = sx_o + sx_i
        m2 = 0.0
        for d in range(dim):
            m2 += (sx[d] / np_all) ** 2
        rg = np.sqrt(max(sxx / np_all - m2, 0.0))
        out[k, 5] += 1
        out[k, 6] += fsum / size
        out[k, 7] += fsum
        out[k, 8] += size
        spans = False
        for ax in range(dim):
            if (span_mask >> (2 * ax)) & 3 and (wall >> (2 * ax)) & 3 == 3:
                spans = True
        if spans:
            out[k, 1] += 1
        else:
            out[k, 0] += 1
            out[k, 2] += size
            out[k, 3] += size * size
            out[k, 4] += rg
    # the union of all clusters
    u_c, u_fn, u_p = 0, 0.0, 0
    pu = np.zeros(npart, np.bool_)
    for c in range(nc):
        if in_union[c] or (union_giant and in_c[c]):
            u_c += 1
            u_fn += fn[c]
            for p in (c_tail[c], c_head[c]):
                if not pu[p]:
                    pu[p] = True
                    u_p += 1
    out[k, 9] = u_c
    out[k, 10] = u_p
    out[k, 11] = u_fn


COLUMNS = (
    "n_clusters",
    "n_spanning",
    "sum_s",
    "sum_s2",
    "sum_rg",
    "n_all",
    "fn_cluster_sum",
    "fn_pooled_sum",
    "size_pooled",
    "union_contacts",
    "union_particles",
    "union_fn",
)


def network_arrays(net) -> dict:
    """The network as the reference's arrays, from public attributes only."""
    snap = net.snapshot
    if np.asarray(snap.box.periodic).any():
        raise ValueError("the reference handles boxes without periodic axes only")
    src, dst, w = net.edges
    n = net.n_vertices
    order = np.lexsort((-w, src))  # rows by source, weights descending inside a row
    indptr = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=indptr[1:])
    ids = snap.particles["id"].to_numpy()
    by_id = np.argsort(ids, kind="stable")
    rows_of = by_id[np.searchsorted(ids, net.vertex_tail[0::2], sorter=by_id)]
    rows_hd = by_id[np.searchsorted(ids, net.vertex_head[0::2], sorter=by_id)]
    x = snap.positions.astype(np.float64)
    x = x - np.asarray(snap.box.lo) - np.asarray(snap.box.lengths) / 2  # centred: rg from sums
    fn = np.nan_to_num(snap.contacts["fn"].to_numpy(np.float64)[net.contact_rows], nan=0.0)
    axes = [ax for ax in range(snap.dim) if not snap.box.periodic[ax]]
    wallbits = np.zeros(net.contact_rows.size, np.int64)
    lo_hi = []
    for ax in axes:
        masks = []
        for side, verts in enumerate(net.wall_vertices(ax)):
            mk = np.zeros(net.contact_rows.size, bool)
            mk[np.asarray(verts, np.int64) >> 1] = True
            wallbits |= mk.astype(np.int64) << (2 * ax + side)
            masks.append(mk)
        lo_hi.append(tuple(masks))
    span_mask = 0
    for ax in axes:
        span_mask |= 3 << (2 * ax)
    return {
        "indptr": indptr,
        "dst": np.ascontiguousarray(dst[order], np.int64),
        "w": np.ascontiguousarray(w[order], np.float64),
        "c_tail": rows_of.astype(np.int64),
        "c_head": rows_hd.astype(np.int64),
        "fn": fn,
        "x": np.ascontiguousarray(x),
        "wallbits": wallbits,
        "axes": axes,
        "lo_hi": lo_hi,
        "span_mask": span_mask,
    }


def reference_percolation(net, r=R_GRID, seed: int = 0, *, shortcut: bool = True) -> dict:
    """Per-r sums of the random seeds ``percolation(snap, r=r, seed=seed)`` draws for configuration 0.

    Returns a dict of arrays of shape (K,): the :data:`COLUMNS` (spanning:
    a low-wall and a high-wall contact of one non-periodic axis), ``P`` (1.0
    where a cluster seeded at a low-wall contact spans, i.e.
    ``r* >= r``), and ``n_seeds``. ``shortcut=False`` searches every seed in
    full (same numbers, for checking the shortcut).
    """
    a = network_arrays(net)
    r = np.asarray(r, np.float64)
    seeds = random_seed_positions(net.contact_rows.size, seed)
    out = np.zeros((r.size, len(COLUMNS)))
    P = np.zeros(r.size)
    for k, rv in enumerate(r):
        if seeds.size:
            sweep_r(
                a["indptr"],
                a["dst"],
                a["w"],
                float(rv),
                seeds,
                a["c_tail"],
                a["c_head"],
                a["fn"],
                a["x"],
                a["wallbits"],
                a["span_mask"],
                shortcut,
                out,
                k,
            )
        P[k] = float(
            any(
                spans_from_low(a["indptr"], a["dst"], a["w"], float(rv), lo, hi)
                for lo, hi in a["lo_hi"]
            )
        )
    res = {c: out[:, i].copy() for i, c in enumerate(COLUMNS)}
    res["P"] = P
    res["n_seeds"] = seeds.size
    return res


def compare(ref: dict, per_config, rtol: float = 1e-9) -> list[str]:
    """Differences between :func:`reference_percolation` and ``percolation(...).per_config`` of configuration 0.

    Counts (clusters, sizes, union, P) must be equal; float sums (rg, fn)
    within ``rtol`` (the order of additions inside a cluster differs).
    Returns the names of the columns that differ (empty: all equal).
    """
    pc = per_config[per_config["config"] == 0]
    pairs_exact = {
        "n_clusters": "n_clusters",
        "n_spanning": "n_spanning",
        "sum_s": "sum_s",
        "sum_s2": "sum_s2",
        "union_particles": "N",
        "P": "P",
    }
    pairs_close = {"sum_rg": "sum_rg"}
    if "fn_pooled_sum" in pc and np.isfinite(pc["fn_pooled_sum"]).any():
        pairs_exact.update({"n_all": "fn_cluster_count", "size_pooled": "fn_pooled_count"})
        pairs_exact["union_contacts"] = "fn_union_count"
        pairs_close.update(
            {
                "fn_cluster_sum": "fn_cluster_sum",
                "fn_pooled_sum": "fn_pooled_sum",
                "union_fn": "fn_union_sum",
            }
        )
    bad = [
        k for k, c in pairs_exact.items() if not np.array_equal(ref[k], pc[c].to_numpy(np.float64))
    ]
    bad += [
        k
        for k, c in pairs_close.items()
        if not np.allclose(ref[k], pc[c].to_numpy(np.float64), rtol=rtol, atol=1e-12)
    ]
    return bad


# --------------------------------------------------------------- benchmark
def _one(n: int, seed: int) -> dict:
    """Geometry-only RGG of ``n`` points: time ``percolation`` and the reference in this process."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_percolation import rgg

    import contactnet

    def cpu(f):
        t, c = time.perf_counter(), time.process_time()
        v = f()
        return v, time.perf_counter() - t, time.process_time() - c

    small = rgg(600, 2, 0.6363, 6.0, 2)
    contactnet.percolation(small, progress=False)  # compiled kernels loaded / compiled
    reference_percolation(contactnet.LinearityNetwork(small))
    snap = rgg(n, 2, 0.6363, 6.0, seed)
    res, pw, pc = cpu(lambda: contactnet.percolation(snap, r=R_GRID, seed=0, progress=False))
    net, bw, bc = cpu(lambda: contactnet.LinearityNetwork(snap))
    ref, rw, rc = cpu(lambda: reference_percolation(net, R_GRID, seed=0))
    return {
        "n": n,
        "contactnet": os.path.dirname(contactnet.__file__),
        "contacts": int(net.contact_rows.size),
        "seeds": int(ref["n_seeds"]),
        "percolation": [pw, pc],
        "build": [bw, bc],
        "reference": [rw, rc],
        "differs": compare(ref, res.per_config),
        "load": os.getloadavg()[0],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[12_500, 50_000])
    ap.add_argument(
        "--src",
        action="append",
        help="a contactnet src/ directory to time (repeatable; default: the one installed)",
    )
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--json", help="also write the measurements here")
    args = ap.parse_args()
    if args.one:
        print(json.dumps(_one(args.one, seed=1)))
        return
    srcs = args.src or [None]
    rows = []
    for rep in range(args.repeat):
        for n in args.sizes:
            for src in srcs:  # interleaved: each version beside its own reference, in one process
                env = dict(os.environ, NUMBA_NUM_THREADS="1")
                if src:
                    env["PYTHONPATH"] = src
                cmd = [sys.executable, __file__, "--one", str(n)]
                res = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env)
                d = json.loads(res.stdout.strip().splitlines()[-1])
                d["repeat"] = rep
                rows.append(d)
                print(f"  done {n} points, {d['contactnet']}", file=sys.stderr, flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    print(
        "2-D RGG (geometry only), density 0.6363, mean degree 6, 101 r, 10 % random seeds, one thread; "
        f"{os.cpu_count()} CPUs shared; load at the end {os.getloadavg()[0]:.1f}"
    )
    print(
        f"{'points':>8s} {'contacts':>9s} {'rep':>3s} {'percolation CPU/wall s':>22s} "
        f"{'reference CPU/wall s':>21s} {'ratio CPU':>9s} {'equal':>6s} {'load':>5s}  contactnet"
    )
    for d in rows:
        p, rf = d["percolation"], d["reference"]
        print(
            f"{d['n']:8d} {d['contacts']:9d} {d['repeat']:3d} {p[1]:11.2f}/{p[0]:9.2f} "
            f"{rf[1]:10.2f}/{rf[0]:9.2f} {p[1] / rf[1]:9.2f} {'yes' if not d['differs'] else ','.join(d['differs']):>6s} "
            f"{d['load']:5.1f}  {d['contactnet']}"
        )


if __name__ == "__main__":
    main()
