"""Plain reference implementation: one breadth-first search per seed per r.

Deliberately simple (Python sets and a deque over the network's edge list);
the tests compare the fast kernels against it. Do not optimise this module.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["reference_cluster", "reference_threshold"]


def _plain(net) -> dict:
    """The network as Python lists (built once per network and kept on it)."""
    cache = getattr(net, "_reference_cache", None)
    if cache is None:
        bg = net._built
        snap = net.snapshot
        cache = {
            "indptr": bg.indptr.tolist(),
            "dst": bg.dst.tolist(),
            "weight": bg.weight.tolist(),
            "tail": bg.tail.tolist(),
            "head": bg.head.tolist(),
            "disp": bg.disp,
            "x": snap.positions,
            "fn": snap.contacts["fn"].to_numpy(),
        }
        net._reference_cache = cache
    return cache


def reference_cluster(net, seed_row: int, r: float) -> dict | None:
    """Cluster of contact ``seed_row`` at linearity ``r`` by BFS (docs/definitions.md §4).

    The union of what a directed BFS along edges with weight ``>= r`` reaches
    from both directions of the seed, as undirected contacts. Returns ``None``
    when the seed has no kept triplet; else a dict with ``contacts`` (sorted
    contact rows), ``particles`` (particle-table rows), ``size``,
    ``n_particles``, ``spans`` (tuple of bools per axis), ``rg``, ``fn_mean``
    and ``wraps`` (the cluster closes a loop around a periodic axis, so its
    unwrapped positions and radius of gyration depend on the unwrapping
    tree).
    """
    g = _plain(net)
    indptr, dst, weight, tail, head = g["indptr"], g["dst"], g["weight"], g["tail"], g["head"]
    q = net._position_of_row(seed_row)
    sources = [2 * q, 2 * q + 1]
    if not any(weight[e] >= r for s in sources for e in range(indptr[s], indptr[s + 1])):
        return None
    seen = set(sources)
    queue = deque(sources)
    while queue:
        v = queue.popleft()
        for e in range(indptr[v], indptr[v + 1]):
            u = dst[e]
            if weight[e] >= r and u not in seen:
                seen.add(u)
                queue.append(u)
    qs = sorted({v // 2 for v in seen})
    bg = net._built
    rows = bg.rows[qs]
    particles = sorted({tail[2 * c] for c in qs} | {head[2 * c] for c in qs})
    x = g["x"]
    box = net.snapshot.box
    wraps = False
    if not box.periodic.any():
        pts = x[particles]  # no periodic axis: positions are already unwrapped
    else:
        # Unwrap particle positions by BFS over the cluster's contacts from the seed's i.
        nbrs: dict[int, list[tuple[int, np.ndarray]]] = {}
        for c in qs:
            a, bb = tail[2 * c], head[2 * c]
            d = g["disp"][2 * c]
            nbrs.setdefault(a, []).append((bb, d))
            nbrs.setdefault(bb, []).append((a, -d))
        start = tail[2 * q]
        un = {start: x[start].copy()}
        dq = deque([start])
        while dq:
            a = dq.popleft()
            for bb, d in nbrs[a]:
                if bb not in un:
                    un[bb] = un[a] + d
                    dq.append(bb)
        tol = 1e-6 * max(1.0, float(box.lengths.max()))
        for c in qs:
            a, bb = tail[2 * c], head[2 * c]
            if np.abs(un[bb] - un[a] - g["disp"][2 * c]).max() > tol:
                wraps = True
                break
        pts = np.array([un[p] for p in particles])
    rg = float(np.sqrt(((pts - pts.mean(axis=0)) ** 2).sum(axis=1).mean()))
    spans = []
    for ax in range(net.snapshot.dim):
        lo, hi = net._wall_contact_masks.get(ax, (None, None))
        if lo is None:
            spans.append(False)
        else:
            spans.append(bool(lo[qs].any() and hi[qs].any()))
    fn = g["fn"][rows]
    return {
        "contacts": np.sort(rows),
        "particles": np.array(particles, dtype=np.int64),
        "size": len(qs),
        "n_particles": len(particles),
        "spans": tuple(spans),
        "rg": rg,
        "fn_mean": float(fn.mean()),
        "wraps": wraps,
    }


def reference_threshold(net, axis: int, r_values) -> float:
    """r* by brute force: the largest ``r`` in ``r_values`` at which some cluster
    seeded at a low-wall contact of ``axis`` spans it (a BFS per wall seed per r).
    Returns ``-inf`` when none spans at any of the values.
    """
    lo, _ = net._wall_contact_masks.get(axis, (None, None))
    if lo is None:
        return -np.inf
    seeds = net._built.rows[np.flatnonzero(lo)]
    for r in sorted(r_values, reverse=True):
        for s in seeds:
            cl = reference_cluster(net, int(s), r)
            if cl is not None and cl["spans"][axis]:
                return float(r)
    return -np.inf
