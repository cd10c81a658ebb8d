"""Compiled search kernels (numba) for the linearity graph.

Why numba: igraph has BFS, subcomponents and strongly connected components,
and SciPy has shortest paths, but neither has a *bottleneck* (maximin)
search, and the all-r cluster statistics need one per seed with per-seed
bookkeeping that would cost a Python call per vertex otherwise
(``benchmarks/bench_percolation.py`` measures the alternatives).

Conventions: a vertex's bottleneck value ``b`` is the best, over directed
paths from the sources, of the smallest edge value on the path; sources have
``+inf`` (float kernels) or ``K`` (level kernels, where an edge's level is the
number of grid values ``r_k <= r_t``, so an edge is kept at the ``k``-th
grid value, 1-based, exactly when its level is ``>= k``).
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["bucket_maximin", "bucket_maximin_unwrap", "cluster_levels", "reach", "widest"]


@nb.njit(cache=True)
def widest(indptr, dst, weight, sources):
    """Float bottleneck values from ``sources`` (Dijkstra with a binary max-heap).

    Returns float64 ``b`` with ``+inf`` at sources and ``-inf`` where unreached,
    and the widest-path tree ``parent`` (-1 at sources and unreached vertices).
    """
    nv = indptr.size - 1
    b = np.full(nv, -np.inf)
    parent = np.full(nv, -1, np.int64)
    done = np.zeros(nv, np.bool_)
    cap = dst.size + sources.size + 1
    hv = np.empty(cap, np.float64)
    hi = np.empty(cap, np.int64)
    size = 0
    for s in sources:
        b[s] = np.inf
        # push
        k = size
        size += 1
        hv[k] = np.inf
        hi[k] = s
        while k > 0:
            p = (k - 1) >> 1
            if hv[p] >= hv[k]:
                break
            hv[p], hv[k] = hv[k], hv[p]
            hi[p], hi[k] = hi[k], hi[p]
            k = p
    while size > 0:
        val = hv[0]
        v = hi[0]
        size -= 1
        hv[0] = hv[size]
        hi[0] = hi[size]
        k = 0
        while True:
            left = 2 * k + 1
            if left >= size:
                break
            c = left
            if left + 1 < size and hv[left + 1] > hv[left]:
                c = left + 1
            if hv[k] >= hv[c]:
                break
            hv[c], hv[k] = hv[k], hv[c]
            hi[c], hi[k] = hi[k], hi[c]
            k = c
        if done[v] or val < b[v]:
            continue
        done[v] = True
        for e in range(indptr[v], indptr[v + 1]):
            u = dst[e]
            nbv = min(val, weight[e])
            if nbv > b[u]:
                b[u] = nbv
                parent[u] = v
                k = size
                size += 1
                hv[k] = nbv
                hi[k] = u
                while k > 0:
                    p = (k - 1) >> 1
                    if hv[p] >= hv[k]:
                        break
                    hv[p], hv[k] = hv[k], hv[p]
                    hi[p], hi[k] = hi[k], hi[p]
                    k = p
    return b, parent


@nb.njit(cache=True, nogil=True)
def bucket_maximin(indptr, dst, level, n_levels, sources, floor):
    """Integer bottleneck levels from ``sources`` with a bucket queue (O(E + K)).

    Returns int32 ``b``: ``n_levels`` at sources, 0 where unreached. Only
    the levels above ``floor`` are searched (0: all): ``b`` is exact where it
    is ``> floor`` and 0 elsewhere, at the cost of the reach above ``floor``.
    """
    nv = indptr.size - 1
    K = n_levels
    b = np.zeros(nv, np.int32)
    bucket = np.full(K + 1, -1, np.int64)
    nxt = np.empty(dst.size + sources.size + 1, np.int64)
    item = np.empty(dst.size + sources.size + 1, np.int64)
    npool = 0
    for s in sources:
        b[s] = K
        item[npool] = s
        nxt[npool] = bucket[K]
        bucket[K] = npool
        npool += 1
    done = np.zeros(nv, np.bool_)
    for lev in range(K, floor, -1):
        while bucket[lev] >= 0:
            slot = bucket[lev]
            bucket[lev] = nxt[slot]
            v = item[slot]
            if done[v] or b[v] != lev:
                continue
            done[v] = True
            for e in range(indptr[v], indptr[v + 1]):
                u = dst[e]
                nl = min(lev, level[e])
                if nl > b[u]:
                    b[u] = nl
                    item[npool] = u
                    nxt[npool] = bucket[nl]
                    bucket[nl] = npool
                    npool += 1
    if floor > 0:
        for v in range(nv):
            if b[v] <= floor:
                b[v] = 0
    return b


@nb.njit(cache=True, nogil=True)
def bucket_maximin_unwrap(indptr, dst, level, n_levels, source, head, disp, pos, floor):
    """:func:`bucket_maximin` from one ``source`` (above ``floor``), plus the head
    position of each reached vertex unwrapped along the widest-path tree
    (``pos`` of the source's tail, then ``+ disp`` per step). Returns ``(b, upos)``."""
    nv = indptr.size - 1
    K = n_levels
    dim = pos.shape[1]
    b = np.zeros(nv, np.int32)
    parent = np.full(nv, -1, np.int64)
    upos = np.zeros((nv, dim))
    bucket = np.full(K + 1, -1, np.int64)
    nxt = np.empty(dst.size + 2, np.int64)
    item = np.empty(dst.size + 2, np.int64)
    b[source] = K
    item[0] = source
    nxt[0] = -1
    bucket[K] = 0
    npool = 1
    tail = head[source ^ 1]
    for a in range(dim):
        upos[source, a] = pos[tail, a] + disp[source, a]
    done = np.zeros(nv, np.bool_)
    for lev in range(K, floor, -1):
        while bucket[lev] >= 0:
            slot = bucket[lev]
            bucket[lev] = nxt[slot]
            v = item[slot]
            if done[v] or b[v] != lev:
                continue
            done[v] = True
            pv = parent[v]
            if pv >= 0:
                for a in range(dim):
                    upos[v, a] = upos[pv, a] + disp[v, a]
            for e in range(indptr[v], indptr[v + 1]):
                u = dst[e]
                nl = min(lev, level[e])
                if nl > b[u]:
                    b[u] = nl
                    parent[u] = v
                    item[npool] = u
                    nxt[npool] = bucket[nl]
                    bucket[nl] = npool
                    npool += 1
    if floor > 0:
        for v in range(nv):
            if b[v] <= floor:
                b[v] = 0
    return b, upos


@nb.njit(cache=True)
def reach(indptr, dst, weight, sources, r):
    """Vertices reachable from ``sources`` along edges with ``weight >= r`` (BFS)."""
    nv = indptr.size - 1
    seen = np.zeros(nv, np.bool_)
    queue = np.empty(nv, np.int64)
    n = 0
    for s in sources:
        if not seen[s]:
            seen[s] = True
            queue[n] = s
            n += 1
    k = 0
    while k < n:
        v = queue[k]
        k += 1
        for e in range(indptr[v], indptr[v + 1]):
            u = dst[e]
            if weight[e] >= r and not seen[u]:
                seen[u] = True
                queue[n] = u
                n += 1
    return queue[:n]


@nb.njit(cache=True, nogil=True)  # seed blocks run on threads (graph/_sweep.map_blocks)
def cluster_levels(
    indptr,
    dst,
    level,
    n_levels,
    seeds,
    head,
    disp,
    pos,
    unwrap,
    fn,
    wallbits,
    n_axes,
    fz,
    hubg,
    hubid,
    rc,
    pr,
    use_giant,
    out_size,
    out_np,
    out_fn,
    out_sx,
    out_sxx,
    out_span,
    out_seedlev,
    out_hit,
    out_hitv,
    out_hitpos,
    out_hub,
    cmax,
    pmax,
):
    """Cluster statistics of every seed at every level, one bottleneck search each.

    For seed contact ``q`` (vertices ``2q``, ``2q+1`` as sources) the search
    gives each vertex its level ``b``; the cluster at level ``k`` is every
    contact with a vertex of ``b >= k``, for ``k`` up to the seed's own level
    (the best level of an out-edge of either direction: below it the seed has
    no kept triplet and is no cluster).

    Shared hubs (``use_giant``): hub ``m`` is a root vertex ``z_m``;
    ``fz[m, v]`` is the level at which ``z_m`` reaches ``v``, and
    ``hubg[v]`` the highest level up to which ``v`` is in the strongly
    connected component of some hub, ``hubid[v]`` (one such hub). When the
    search pops a vertex ``v`` with ``hubg[v] >= lev`` (the first such pop is
    at the highest level ``h`` of any hub's component, since levels are popped
    in decreasing order), the seed reaches ``z = z_hubid[v]``, hence everything
    ``z`` reaches, at every level ``<= h``; it keeps that one hub. Vertices
    popped afterwards at a level ``l <= h`` with ``fz[hub, v] >= l`` are in
    that shared part, and so is all they reach at levels ``<= l``: they are
    not expanded. The shared part's totals are added by the caller; here
    every found contact / particle is counted only on the levels where it is
    not already in the shared part (``rc`` / ``pr``, rows per hub: the levels
    of contacts / particles from ``z_m``).

    Outputs per seed and level ``k`` (column ``k``, 1..K): found-part size,
    particles, sum of fn, sums of (unwrapped) positions and squared positions;
    per seed: the best level of a found contact touching the low (column
    ``2a``) and the high (``2a+1``) wall of each axis,
    its seed level, hit level ``h`` (0 when it never reaches a hub) and hub,
    the vertex where it entered the hub's component and that vertex's unwrapped
    head position in the seed's frame (to align the shared part, whose
    positions are unwrapped along the hub's tree, with periodic boundaries).
    ``cmax`` / ``pmax`` accumulate over seeds the best level at which each
    contact / particle belongs to some seed's found part.
    """
    nv = indptr.size - 1
    K = n_levels
    dim = pos.shape[1]
    n_contacts = nv // 2
    n_part = pos.shape[0]
    b = np.zeros(nv, np.int32)
    done = np.zeros(nv, np.bool_)
    parent = np.full(nv, -1, np.int64)
    upos = np.zeros((nv, dim))
    bucket = np.full(K + 1, -1, np.int64)
    cap = dst.size + 3
    nxt = np.empty(cap, np.int64)
    item = np.empty(cap, np.int64)
    popped = np.empty(nv, np.int64)
    touched = np.empty(nv, np.int64)
    cval = np.zeros(n_contacts, np.int32)
    pval = np.zeros(n_part, np.int32)
    ppos = np.zeros((n_part, dim))
    clist = np.empty(n_contacts, np.int64)
    plist = np.empty(n_part, np.int64)
    d_cnt = np.zeros(K + 2, np.int64)
    d_np = np.zeros(K + 2, np.int64)
    d_fn = np.zeros(K + 2)
    d_sx = np.zeros((K + 2, dim))
    d_sxx = np.zeros(K + 2)
    lowl = np.zeros(3, np.int32)
    highl = np.zeros(3, np.int32)

    for si in range(seeds.size):
        q = seeds[si]
        s1 = 2 * q
        s2 = s1 + 1
        seedlev = 0
        for s in (s1, s2):
            for e in range(indptr[s], indptr[s + 1]):
                if level[e] > seedlev:
                    seedlev = level[e]
        out_seedlev[si] = seedlev
        if seedlev == 0:
            continue
        # ---- bottleneck search from both directions of the seed
        npool = 0
        ntouch = 0
        npop = 0
        h = 0
        hub = 0
        for s in (s1, s2):
            b[s] = K
            parent[s] = -1
            item[npool] = s
            nxt[npool] = bucket[K]
            bucket[K] = npool
            npool += 1
            touched[ntouch] = s
            ntouch += 1
        # Unwrapped head positions: tail of i->j at the particle's own position.
        t0 = head[s2]
        for a in range(dim):
            upos[s1, a] = pos[t0, a] + disp[s1, a]
            upos[s2, a] = pos[t0, a]
        for lev in range(K, 0, -1):
            while bucket[lev] >= 0:
                slot = bucket[lev]
                bucket[lev] = nxt[slot]
                v = item[slot]
                if done[v] or b[v] != lev:
                    continue
                done[v] = True
                popped[npop] = v
                npop += 1
                if unwrap and parent[v] >= 0:
                    pv = parent[v]
                    for a in range(dim):
                        upos[v, a] = upos[pv, a] + disp[v, a]
                if use_giant:
                    if h == 0 and hubg[v] >= lev:
                        h = lev
                        hub = hubid[v]
                        out_hitv[si] = v
                        for a in range(dim):
                            out_hitpos[si, a] = upos[v, a]
                    if h > 0 and lev <= h and fz[hub, v] >= lev:
                        continue  # in the shared reach of the hub: counted by the caller
                for e in range(indptr[v], indptr[v + 1]):
                    u = dst[e]
                    nl = min(lev, level[e])
                    if nl > b[u]:
                        if b[u] == 0:
                            touched[ntouch] = u
                            ntouch += 1
                        b[u] = nl
                        parent[u] = v
                        item[npool] = u
                        nxt[npool] = bucket[nl]
                        bucket[nl] = npool
                        npool += 1
        out_hit[si] = min(h, seedlev)  # a seed that is in a hub's component itself: h = K
        out_hub[si] = hub
        # ---- per-contact and per-particle levels in the found part
        nc = 0
        npt = 0
        for k in range(npop):
            v = popped[k]
            lv = b[v]
            c = v >> 1
            if cval[c] == 0:
                cval[c] = lv
                clist[nc] = c
                nc += 1
            p = head[v]
            if pval[p] == 0:
                pval[p] = lv
                plist[npt] = p
                npt += 1
                for a in range(dim):
                    ppos[p, a] = upos[v, a] if unwrap else pos[p, a]
        for a in range(3):
            lowl[a] = 0
            highl[a] = 0
        for k in range(nc):
            c = clist[k]
            hi = min(cval[c], seedlev)
            lo = min(h, rc[hub, c]) if use_giant else 0
            if hi > cmax[c]:
                cmax[c] = hi
            wb = wallbits[c]
            for a in range(n_axes):
                if (wb >> (2 * a)) & 1 and hi > lowl[a]:
                    lowl[a] = hi
                if (wb >> (2 * a + 1)) & 1 and hi > highl[a]:
                    highl[a] = hi
            if hi > lo:
                d_cnt[hi] += 1
                d_cnt[lo] -= 1
                d_fn[hi] += fn[c]
                d_fn[lo] -= fn[c]
            cval[c] = 0
        for k in range(npt):
            p = plist[k]
            hi = min(pval[p], seedlev)
            lo = min(h, pr[hub, p]) if use_giant else 0
            if hi > pmax[p]:
                pmax[p] = hi
            if hi > lo:
                d_np[hi] += 1
                d_np[lo] -= 1
                sq = 0.0
                for a in range(dim):
                    xa = ppos[p, a]
                    d_sx[hi, a] += xa
                    d_sx[lo, a] -= xa
                    sq += xa * xa
                d_sxx[hi] += sq
                d_sxx[lo] -= sq
            pval[p] = 0
        for a in range(n_axes):
            out_span[si, 2 * a] = lowl[a]
            out_span[si, 2 * a + 1] = highl[a]
        acc_c = 0
        acc_p = 0
        acc_f = 0.0
        acc_q = 0.0
        acc_x = np.zeros(dim)
        for k in range(K + 1, 0, -1):
            acc_c += d_cnt[k]
            acc_p += d_np[k]
            acc_f += d_fn[k]
            acc_q += d_sxx[k]
            for a in range(dim):
                acc_x[a] += d_sx[k, a]
            if k <= K:
                out_size[si, k] = acc_c
                out_np[si, k] = acc_p
                out_fn[si, k] = acc_f
                out_sxx[si, k] = acc_q
                for a in range(dim):
                    out_sx[si, k, a] = acc_x[a]
        for k in range(K + 2):
            d_cnt[k] = 0
            d_np[k] = 0
            d_fn[k] = 0.0
            d_sxx[k] = 0.0
            for a in range(dim):
                d_sx[k, a] = 0.0
        for k in range(ntouch):
            v = touched[k]
            b[v] = 0
            done[v] = False
            parent[v] = -1


@nb.njit(cache=True, nogil=True)
def permuted_sums(
    indptr, dst, lev, K, seeds, use, fnp, mean_sum, n_cl, pooled_fn, pooled_size, union_level
):
    """Per-seed cluster levels by a bucket maximin search (reset per seed, O(edges reached)),
    and the per-cluster, pooled and union force sums of J force assignments on them
    (:meth:`LinearityNetwork.force_sums`)."""
    nv = indptr.size - 1
    J = fnp.shape[0]
    best = np.zeros(nv, np.int32)
    done = np.zeros(nv, np.bool_)
    head = np.full(K + 1, -1, np.int64)
    cap = dst.size + 2
    ent_v = np.empty(cap, np.int64)
    ent_nx = np.empty(cap, np.int64)
    touched = np.empty(nv, np.int64)
    clev = np.zeros(nv // 2, np.int32)
    members = np.empty(nv // 2, np.int64)
    hsum = np.zeros((J, K + 1))
    hcnt = np.zeros(K + 1, np.int64)
    for si in range(seeds.size):
        q = seeds[si]
        a, b = 2 * q, 2 * q + 1
        sl = 0
        for e in range(indptr[a], indptr[b + 1]):  # out-edges of both directions
            if lev[e] > sl:
                sl = lev[e]
        if sl == 0:
            continue
        n_t = 0
        n_e = 0
        for v in (a, b):
            best[v] = K
            ent_v[n_e] = v
            ent_nx[n_e] = head[K]
            head[K] = n_e
            n_e += 1
        for L in range(K, 0, -1):
            while head[L] != -1:
                i = head[L]
                head[L] = ent_nx[i]
                v = ent_v[i]
                if done[v] or best[v] != L:
                    continue
                done[v] = True
                touched[n_t] = v
                n_t += 1
                for e in range(indptr[v], indptr[v + 1]):
                    w = dst[e]
                    nl = L if lev[e] > L else lev[e]
                    if nl > best[w] and not done[w]:
                        best[w] = nl
                        if n_e >= cap:  # cannot happen: one entry per improving edge
                            n_e = cap - 1
                        ent_v[n_e] = w
                        ent_nx[n_e] = head[nl]
                        head[nl] = n_e
                        n_e += 1
        n_m = 0
        for t in range(n_t):
            v = touched[t]
            c = v >> 1
            if clev[c] == 0:
                members[n_m] = c
                n_m += 1
            lv = best[v] if c != q else sl
            if lv > sl:
                lv = sl
            if lv > clev[c]:
                clev[c] = lv
        for t in range(n_m):
            c = members[t]
            lv = clev[c]
            hcnt[lv] += 1
            for j in range(J):
                if use[si, j]:
                    hsum[j, lv] += fnp[j, c]
                    if lv > union_level[j, c]:
                        union_level[j, c] = lv
        # suffix sums: the cluster at level k holds the contacts of level >= k
        size = 0
        acc = np.zeros(J)
        for k in range(K, 0, -1):
            size += hcnt[k]
            for j in range(J):
                acc[j] += hsum[j, k]
            if k <= sl:
                for j in range(J):
                    if use[si, j]:
                        n_cl[j, k - 1] += 1
                        pooled_size[j, k - 1] += size
                        pooled_fn[j, k - 1] += acc[j]
                        mean_sum[j, k - 1] += acc[j] / size
        # reset
        for t in range(n_t):
            v = touched[t]
            best[v] = 0
            done[v] = False
        for t in range(n_m):
            clev[members[t]] = 0
        for k in range(K + 1):
            hcnt[k] = 0
            head[k] = -1
            for j in range(J):
                hsum[j, k] = 0.0
