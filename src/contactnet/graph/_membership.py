"""Force sums of many force assignments on the same cluster memberships (docs/definitions.md §8, §12).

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
permutations.
"""

from __future__ import annotations

import numpy as np

from ._kernels import permuted_sums
from ._sweep import level_graph, run_ordered, suffix

__all__ = ["force_sums"]

#: Seeds per call of the kernel. The float sums of a block start from zero and the blocks'
#: sums are added in block order, so the numbers depend on this constant but not on the
#: number of threads that run the blocks.
FORCE_BLOCK = 1024


def force_sums(
    built,
    r_grid: np.ndarray,
    seed_pos: np.ndarray,
    use: np.ndarray,
    fnp: np.ndarray,
    *,
    n_threads: int = 1,
) -> dict:
    """See :meth:`LinearityNetwork.force_sums` (seeds as positions in ``contact_rows``)."""
    K = r_grid.size
    J, m = fnp.shape
    lg = level_graph(built, r_grid)
    dst = np.ascontiguousarray(lg.dst, dtype=np.int64)
    lev = np.ascontiguousarray(lg.level)
    mean_sum, pooled_fn = np.zeros((J, K)), np.zeros((J, K))
    n_cl, pooled_size = np.zeros((J, K), np.int64), np.zeros((J, K), np.int64)
    union_level = np.zeros((J, m), np.int32)

    def block(start: int, union: np.ndarray) -> tuple:
        p_mean, p_fn = np.zeros((J, K)), np.zeros((J, K))
        p_n, p_size = np.zeros((J, K), np.int64), np.zeros((J, K), np.int64)
        stop = start + FORCE_BLOCK
        permuted_sums(
            lg.indptr,
            dst,
            lev,
            int(K),
            seed_pos[start:stop],
            use[start:stop],
            fnp,
            p_mean,
            p_n,
            p_fn,
            p_size,
            union,
        )
        return p_mean, p_n, p_fn, p_size

    def fold(part: tuple) -> None:
        for total, p in zip((mean_sum, n_cl, pooled_fn, pooled_size), part, strict=True):
            total += p

    if seed_pos.size and m:
        starts = list(range(0, seed_pos.size, FORCE_BLOCK))
        n = min(int(n_threads), len(starts))
        if n <= 1:
            for s in starts:
                fold(block(s, union_level))
        else:
            unions = [np.zeros((J, m), np.int32) for _ in range(n)]
            run_ordered(block, starts, unions, fold)
            for u in unions:
                np.maximum(union_level, u, out=union_level)
    u_fn, u_n = np.zeros((J, K)), np.zeros((J, K), np.int64)
    for j in range(J):
        u_fn[j] = suffix(union_level[j], K, fnp[j])[1:]
        u_n[j] = suffix(union_level[j], K)[1:]
    return {"cluster": (mean_sum, n_cl), "pooled": (pooled_fn, pooled_size), "union": (u_fn, u_n)}
