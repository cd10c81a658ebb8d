"""Mean cluster forces of permuted forces from the same cluster memberships (docs/definitions.md §12).

Clusters depend on geometry alone, so the force-shuffled null of the mean
cluster force (docs/definitions.md §8) needs no new cluster searches per
shuffle, only each seed's membership. Clusters are nested in r: a contact
is in the cluster of seed s at ``r_k`` exactly when its *level* for s (the
largest k at which it is in the cluster) is ``>= k``, and that level is the
bottleneck (maximin) value of the best path of kept triplets from either
direction of the seed. One bucket search per seed gives every level, then
for each permutation π

    fn_sum_π(s, r_k) = Σ_{c : level_s(c) >= k} fn[π(c)],

a suffix sum over the levels. Cost: one search per seed, O(edges reached)
each (no giant-component sharing, unlike ``LinearityNetwork.sweep``), plus
O(cluster size at the lowest r) per seed and per permutation for the sums:
about ``S x E + S x s_max x J`` for S seeds, E triplet edges, J
permutations. numba is imported on first use (as by the graph layer).
"""

from __future__ import annotations

import numpy as np

__all__ = ["permuted_force_sums"]

_KERNEL = None


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        from numba import njit

        @njit(cache=True, nogil=True)
        def permuted_sums(indptr, dst, lev, K, seeds, use, fnp, mean_sum, n_cl, pooled_fn, pooled_size,
                          union_level):  # pragma: no cover - compiled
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

        _KERNEL = permuted_sums
    return _KERNEL


def level_csr(net, r_grid: np.ndarray):
    """The network's triplet edges as a CSR by source vertex with integer levels on ``r_grid``.

    An edge is kept at ``r_grid[k-1]`` (k = 1 .. K) exactly when its level
    ``#{r_i <= r_t}`` is ``>= k`` (docs/definitions.md §3: ``r_t >= r``).
    """
    src, dst, w = net.edges  # sorted by source vertex
    lev = np.searchsorted(r_grid, w, side="right").astype(np.int32)
    keep = lev > 0
    nv = net.n_vertices
    indptr = np.zeros(nv + 1, np.int64)
    np.cumsum(np.bincount(src[keep], minlength=nv), out=indptr[1:])
    return indptr, np.ascontiguousarray(dst[keep], dtype=np.int64), np.ascontiguousarray(lev[keep])


def permuted_force_sums(net, r_grid, seed_pos, use, fnp) -> dict:
    """The three F̄n averages (sums per docs/definitions.md §8) of J force assignments at once.

    Parameters
    ----------
    net : LinearityNetwork
    r_grid : ndarray, shape (K,)
        Ascending, unique linearities.
    seed_pos : ndarray of int, shape (S,)
        Seeds as positions in ``net.contact_rows``.
    use : ndarray of bool, shape (S, J)
        Which seeds count for each force assignment (all, for random seeds;
        the strong ones of each permutation, for strong seeds).
    fnp : ndarray, shape (J, m)
        Normal force of each network contact (in ``net.contact_rows`` order)
        under each assignment.

    Returns
    -------
    dict
        ``"cluster"``, ``"pooled"``, ``"union"``: ``(num, den)`` arrays of
        shape (J, K), as :func:`contactnet.analysis._percolation.force_sums`
        gives for one sweep.
    """
    r_grid = np.asarray(r_grid, dtype=np.float64)
    K = r_grid.size
    fnp = np.ascontiguousarray(np.atleast_2d(fnp), dtype=np.float64)
    J, m = fnp.shape
    indptr, dst, lev = level_csr(net, r_grid)
    mean_sum, pooled_fn = np.zeros((J, K)), np.zeros((J, K))
    n_cl, pooled_size = np.zeros((J, K), np.int64), np.zeros((J, K), np.int64)
    union_level = np.zeros((J, m), np.int32)
    seeds = np.ascontiguousarray(seed_pos, dtype=np.int64)
    use = np.ascontiguousarray(use, dtype=np.bool_).reshape(seeds.size, J)
    if seeds.size and m:
        _kernel()(indptr, dst, lev, int(K), seeds, use, fnp, mean_sum, n_cl, pooled_fn, pooled_size, union_level)
    u_fn, u_n = np.zeros((J, K)), np.zeros((J, K), np.int64)
    for j in range(J):
        h = np.bincount(union_level[j], weights=fnp[j], minlength=K + 1)
        u_fn[j] = np.cumsum(h[::-1])[::-1][1:]
        u_n[j] = np.cumsum(np.bincount(union_level[j], minlength=K + 1)[::-1])[::-1][1:]
    return {"cluster": (mean_sum, n_cl), "pooled": (pooled_fn, pooled_size), "union": (u_fn, u_n)}
