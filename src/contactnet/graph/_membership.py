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
from ._sweep import level_graph, suffix

__all__ = ["force_sums"]


def force_sums(
    built, r_grid: np.ndarray, seed_pos: np.ndarray, use: np.ndarray, fnp: np.ndarray
) -> dict:
    """See :meth:`LinearityNetwork.force_sums` (seeds as positions in ``contact_rows``)."""
    K = r_grid.size
    J, m = fnp.shape
    lg = level_graph(built, r_grid)
    mean_sum, pooled_fn = np.zeros((J, K)), np.zeros((J, K))
    n_cl, pooled_size = np.zeros((J, K), np.int64), np.zeros((J, K), np.int64)
    union_level = np.zeros((J, m), np.int32)
    if seed_pos.size and m:
        permuted_sums(
            lg.indptr,
            np.ascontiguousarray(lg.dst, dtype=np.int64),
            np.ascontiguousarray(lg.level),
            int(K),
            seed_pos,
            use,
            fnp,
            mean_sum,
            n_cl,
            pooled_fn,
            pooled_size,
            union_level,
        )
    u_fn, u_n = np.zeros((J, K)), np.zeros((J, K), np.int64)
    for j in range(J):
        u_fn[j] = suffix(union_level[j], K, fnp[j])[1:]
        u_n[j] = suffix(union_level[j], K)[1:]
    return {"cluster": (mean_sum, n_cl), "pooled": (pooled_fn, pooled_size), "union": (u_fn, u_n)}
