"""Plain reference implementation: one breadth-first search per seed per r.

Deliberately simple (Python sets and a deque over the network's edge list);
the tests compare the fast kernels against it. Do not optimise this module.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["reference_cluster", "reference_threshold"]


def _out_edges(net):
    bg = net._built
    return bg.indptr, bg.dst, bg.weight


def reference_cluster(net, seed_row: int, r: float) -> dict | None:
    """Cluster of contact ``seed_row`` at linearity ``r`` by BFS (DESIGN.md 3.4).

    The union of what a directed BFS along edges with weight ``>= r`` reaches
    from both directions of the seed, as undirected contacts. Returns ``None``
    when the seed has no kept triplet; else a dict with ``contacts`` (sorted
    contact rows), ``particles`` (particle-table rows), ``size``,
    ``n_particles``, ``spans`` (tuple of bools per axis), ``rg``, ``fn_mean``
    and ``wraps`` (the cluster closes a loop around a periodic axis, so its
    unwrapped positions and radius of gyration depend on the unwrapping
    tree).
    """
    indptr, dst, weight = _out_edges(net)
    q = net._position_of_row(seed_row)
    sources = [2 * q, 2 * q + 1]
    if not any(weight[e] >= r for s in sources for e in range(indptr[s], indptr[s + 1])):
        return None
    seen = set(sources)
    queue = deque(sources)
    while queue:
        v = queue.popleft()
        for e in range(indptr[v], indptr[v + 1]):
            u = int(dst[e])
            if weight[e] >= r and u not in seen:
                seen.add(u)
                queue.append(u)
    qs = sorted({v // 2 for v in seen})
    rows = net._built.rows[qs]
    bg = net._built
    tails = bg.tail[[2 * c for c in qs]]
    heads = bg.head[[2 * c for c in qs]]
    particles = sorted(set(tails.tolist()) | set(heads.tolist()))
    # Unwrap particle positions by BFS over the cluster's contacts from the seed's i.
    x = net.snapshot.positions
    box = net.snapshot.box
    nbrs: dict[int, list[tuple[int, np.ndarray]]] = {}
    for c in qs:
        a, bb = int(bg.tail[2 * c]), int(bg.head[2 * c])
        d = bg.disp[2 * c]
        nbrs.setdefault(a, []).append((bb, d))
        nbrs.setdefault(bb, []).append((a, -d))
    start = int(bg.tail[2 * q])
    un = {start: x[start].copy()}
    dq = deque([start])
    while dq:
        a = dq.popleft()
        for bb, d in nbrs[a]:
            if bb not in un:
                un[bb] = un[a] + d
                dq.append(bb)
    wraps = False
    for c in qs:
        a, bb = int(bg.tail[2 * c]), int(bg.head[2 * c])
        if np.abs(un[bb] - un[a] - bg.disp[2 * c]).max() > 1e-6 * max(1.0, box.lengths.max()):
            wraps = True
    pts = np.array([un[p] for p in particles])
    rg = float(np.sqrt(((pts - pts.mean(axis=0)) ** 2).sum(axis=1).mean()))
    spans = []
    for ax in range(net.snapshot.dim):
        lo, hi = net._wall_contact_masks.get(ax, (None, None))
        if lo is None:
            spans.append(False)
        else:
            spans.append(bool(lo[qs].any() and hi[qs].any()))
    fn = net.snapshot.contacts["fn"].to_numpy()[rows]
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
