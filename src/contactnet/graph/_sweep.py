"""The cluster engine: the cluster of every seed at every r of a grid, in one pass.

:meth:`LinearityNetwork.sweep <contactnet.graph.LinearityNetwork.sweep>` is
the entry point and :class:`ClusterSweep` its result. A sweep runs in three
steps, each a function here:

1. :func:`level_graph`: edge weights become levels on the r grid (an edge is
   kept at the ``k``-th r, 1-based, exactly when its level is ``>= k``).
2. Shared hubs: :func:`hub_roots` picks a root ``z`` in the largest
   strongly connected component and one root in each of the other large
   components at the levels just above the giant's, and
   :func:`shared_reach` searches from each root once; every seed whose
   search enters a hub's component shares that hub's reach instead of
   exploring it again (docs/performance.md, "Work shared between seeds").
3. :func:`seed_block`: the compiled kernel over a block of seeds, the shared
   totals added, and the per-seed arrays assembled. The union statistics come
   from a :class:`UnionLevels` (one level per contact and per particle) that
   every block updates.

Memory: the per-seed arrays of a :class:`ClusterSweep` are O(seeds x K)
(about 12.5 KB per seed at K = 101 in 2-D). :func:`run_accumulate`
(``LinearityNetwork.accumulate``, ``sweep(per_seed=False)``) instead runs
:func:`seed_block` on blocks of ``SEED_BLOCK`` seeds and folds each block into
the per-r sums of a :class:`SweepSums` (:class:`SumsAccumulator`), so it needs
O(edges + contacts + particles + SEED_BLOCK x K) whatever the number of seeds.
The fold adds the seeds in order (a running sum down the seed axis), so the
sums equal those of :meth:`ClusterSweep.sums` on the whole sweep, bit for bit.

Parallel seeds: a block's per-seed arrays do not depend on the other seeds,
and the union levels are maxima. So :func:`map_blocks` runs the blocks on a
thread pool (``n_threads``; the kernel releases the GIL), each thread with
its own :class:`UnionLevels`, and hands the blocks to the fold in block
order; :mod:`~contactnet.graph._distributed` does the same with Dask tasks.
Either way the numbers are the serial ones, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

import numpy as np

from .._args import axis_index
from ._kernels import bucket_maximin, bucket_maximin_unwrap, cluster_levels

__all__ = ["ClusterSweep", "SweepSums"]

#: Smallest strongly connected component worth sharing across seeds (also
#: at least 1 % of the vertices). Tests lower it to exercise the shortcut on
#: small graphs.
GIANT_MIN_VERTICES = 64
GIANT_MIN_FRACTION = 0.01
GIANT_CLIMB = True
#: Further hubs (see :func:`hub_roots`): strongly connected components of at
#: least ``max(HUB_MIN_VERTICES, HUB_MIN_FRACTION * n_vertices)`` vertices at
#: the levels ``L + d`` above the giant's level ``L``, ``d`` in HUB_STEPS;
#: at most MAX_HUBS hubs and HUB_MEMORY bytes of per-hub arrays.
HUB_MIN_VERTICES = 64
HUB_MIN_FRACTION = 0.0003
HUB_STEPS = (1, 2, 3, 4, 6, 8, 11, 16, 23, 32)
MAX_HUBS = 64
HUB_MEMORY = 512 * 2**20
#: Seeds per call of the kernel when accumulating (``LinearityNetwork.accumulate``):
#: the per-block arrays are about SEED_BLOCK x 12.5 KB at K = 101.
SEED_BLOCK = 2048
#: With threads (``n_threads > 1``) and no block size given, blocks of about a quarter of
#: a thread's share of the seeds (so a slow block does not leave a thread idle for long),
#: at most SEED_BLOCK and at least MIN_BLOCK: every block's kernel call allocates and
#: clears O(vertices) scratch. The numbers never depend on the block size.
BLOCKS_PER_THREAD = 4
MIN_BLOCK = 64


# --------------------------------------------------------------- the result
@dataclass(frozen=True, eq=False, repr=False, kw_only=True)
class _SweepResult:
    """What :class:`ClusterSweep` and :class:`SweepSums` share: the grid, the seeds, the union, flags."""

    r: np.ndarray
    seed_rows: np.ndarray
    union_contacts: np.ndarray
    union_fn: np.ndarray
    union_particles: np.ndarray
    forces: bool = True
    shared_root: int = field(default=-1)
    n_hubs: int = field(default=0)

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    @property
    def n_seeds(self) -> int:
        """Number of seeds ``S``."""
        return int(self.seed_rows.size)

    @property
    def union_fn_mean(self) -> np.ndarray:
        """Mean ``fn`` over the distinct contacts of the union, shape (K,); NaN where it is empty."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(
                self.union_contacts > 0, self.union_fn / np.maximum(self.union_contacts, 1), np.nan
            )


#: The fields of :class:`_SweepResult` after ``r`` and ``seed_rows``.
UNION_FIELDS = (
    "union_contacts",
    "union_fn",
    "union_particles",
    "forces",
    "shared_root",
    "n_hubs",
)


@dataclass(frozen=True, eq=False, repr=False, kw_only=True)
class ClusterSweep(_SweepResult):
    """Every seed's cluster at every linearity of a grid (:meth:`LinearityNetwork.sweep`).

    The cluster of a seed contact at r is what a directed search reaches from
    both directions of the seed along triplet edges with ``r_t >= r``,
    counted as undirected contacts (docs/definitions.md, "Cluster of a seed
    contact"); a seed with no kept triplet at r is no cluster there. ``S``
    seeds, ``K`` values of r. The arrays are read-only.

    Attributes
    ----------
    r : ndarray of float64, shape (K,)
        The linearities, ascending and unique (dimensionless).
    seed_rows : ndarray of int64, shape (S,)
        Row of ``snapshot.contacts`` of each seed, in the order of the seed
        option (random seeds sorted).
    is_cluster : ndarray of bool, shape (S, K)
        The seed has a kept triplet at ``r[k]`` (true for every ``r`` up to
        the best out-edge linearity of either direction of the seed).
    size : ndarray of int64, shape (S, K)
        Contacts in the cluster (``s``; 0 where it is no cluster).
    n_particles : ndarray of int64, shape (S, K)
        Distinct particles of those contacts (0 where it is no cluster).
    fn_sum : ndarray of float64, shape (S, K)
        Sum of the normal force ``fn`` over the cluster's contacts (force
        unit; contacts without a force count 0).
    rg : ndarray of float64, shape (S, K)
        Radius of gyration of the cluster's particles (length unit;
        docs/definitions.md, "Radius of gyration"), positions unwrapped along
        the search tree with periodic axes; NaN where it is no cluster.
    span : ndarray of bool, shape (S, K, dim)
        The cluster has a contact touching the low and one touching the high
        wall of each axis (docs/definitions.md, "Spanning"); always false
        along periodic axes.
    union_contacts, union_particles : ndarray of int64, shape (K,)
        Distinct contacts / particles in the union of all the seeds' clusters.
    union_fn : ndarray of float64, shape (K,)
        Sum of ``fn`` over the union's distinct contacts (force unit; NaN
        when one of them has no force).
    forces : bool
        Some contact of the network has a normal force; without,
        :attr:`fn_mean` is NaN.
    shared_root : int
        The vertex whose reach the seeds shared (the giant-component
        shortcut), -1 when none was used. A diagnostic: the numbers do not
        depend on it.
    n_hubs : int
        Number of shared hubs (the giant's root and the roots of other large
        components whose reach seeds shared; docs/performance.md), 0 when
        none. A diagnostic too.

    Examples
    --------
    >>> import contactnet as cn
    >>> net = cn.LinearityNetwork(cn.datasets.load("lattice-2d")[0])
    >>> sw = net.sweep([0.5, 1.0], seeds="walls")
    >>> sw.size.shape == (sw.seed_rows.size, 2)
    True
    >>> bool(sw.spans("y").any())  # straight wall-to-wall lines, even at r = 1
    True
    """

    is_cluster: np.ndarray
    size: np.ndarray
    n_particles: np.ndarray
    fn_sum: np.ndarray
    rg: np.ndarray
    span: np.ndarray

    @property
    def dim(self) -> int:
        """Dimension of the snapshot (the last axis of :attr:`span`)."""
        return int(self.span.shape[2])

    @property
    def fn_mean(self) -> np.ndarray:
        """Mean ``fn`` over each cluster's contacts, shape (S, K) (force unit).

        ``fn_sum / size``; NaN where the seed is no cluster, and everywhere
        when the network has no forces.
        """
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(self.is_cluster, self.fn_sum / np.maximum(self.size, 1), np.nan)
        if not self.forces:
            out[:] = np.nan
        return out

    def spans(self, axes=None) -> np.ndarray:
        """Whether each cluster spans any of ``axes``, shape (S, K) bool.

        Parameters
        ----------
        axes : int, str, sequence of them, or None
            ``"x"``, ``"y"``, ``"z"`` or ``0 .. dim - 1``; ``None``: any axis
            (periodic axes never span); an empty sequence gives all false.
        """
        return np.asarray(
            self.span[:, :, list(span_axes(axes, self.dim, "ClusterSweep.spans"))].any(axis=2)
        )

    def sums(self, axes=None) -> SweepSums:
        """The per-r sums of this sweep (what :meth:`LinearityNetwork.accumulate` gives without
        keeping the per-seed arrays); ``axes`` are the axes whose spanning counts, as in :meth:`spans`."""
        sel = span_axes(axes, self.dim, "ClusterSweep.sums")
        acc = SumsAccumulator(self.r.size, sel)
        acc.add({f.name: getattr(self, f.name) for f in fields(self)})
        return acc.result(self.r, self.seed_rows, **{k: getattr(self, k) for k in UNION_FIELDS})

    def __repr__(self) -> str:
        rng = f" in [{self.r[0]:g}, {self.r[-1]:g}]" if self.r.size else ""
        return f"<ClusterSweep seeds={self.n_seeds} r={self.r.size}{rng} dim={self.dim}>"


def span_axes(axes, dim: int, who: str) -> tuple[int, ...]:
    """``axes`` of :meth:`ClusterSweep.spans` as a tuple of indices (``None``: every axis)."""
    if axes is None:
        return tuple(range(dim))
    seq = [axes] if isinstance(axes, str | int | np.integer) else list(axes)
    return tuple(sorted({axis_index(a, dim, who) for a in seq}))


@dataclass(frozen=True, eq=False, repr=False, kw_only=True)
class SweepSums(_SweepResult):
    """Per-r sums over the seeds' clusters, without per-seed arrays (:meth:`LinearityNetwork.accumulate`).

    Everything :func:`contactnet.percolation` and :func:`contactnet.mean_force`
    need from a sweep; equal, bit for bit, to :meth:`ClusterSweep.sums` of the
    per-seed sweep of the same seeds. Arrays of shape (K,), read-only.
    "Spanning" means spanning one of :attr:`axes`.

    Attributes
    ----------
    r, seed_rows, union_contacts, union_fn, union_particles, forces, shared_root, n_hubs
        As in :class:`ClusterSweep`.
    axes : tuple of int
        The axes whose spanning counts (periodic axes never span).
    n_clusters : ndarray of int64
        Seeds that are clusters and do not span.
    n_spanning : ndarray of int64
        Seeds that are clusters and span.
    sum_s, sum_s2, sum_rg : ndarray of float64
        Sums of ``size``, ``size**2`` and ``rg`` over the non-spanning clusters.
    n_all : ndarray of int64
        Seeds that are clusters (``n_clusters + n_spanning``).
    fn_cluster_sum : ndarray of float64
        Sum over all clusters (spanning included) of each one's mean fn,
        ``fn_sum / size`` (force unit; contacts without a force count 0).
    fn_pooled_sum : ndarray of float64
        Sum of ``fn_sum`` over all clusters (force unit).
    size_pooled : ndarray of int64
        Sum of ``size`` over all clusters.

    Examples
    --------
    >>> import contactnet as cn
    >>> net = cn.LinearityNetwork(cn.datasets.load("lattice-2d")[0])
    >>> acc = net.accumulate([0.5, 1.0], seeds="walls", axes="y")
    >>> bool((acc.n_spanning > 0).all()), acc.n_clusters.shape
    (True, (2,))
    """

    axes: tuple
    n_clusters: np.ndarray
    n_spanning: np.ndarray
    sum_s: np.ndarray
    sum_s2: np.ndarray
    sum_rg: np.ndarray
    n_all: np.ndarray
    fn_cluster_sum: np.ndarray
    fn_pooled_sum: np.ndarray
    size_pooled: np.ndarray

    def __repr__(self) -> str:
        rng = f" in [{self.r[0]:g}, {self.r[-1]:g}]" if self.r.size else ""
        return f"<SweepSums seeds={self.n_seeds} r={self.r.size}{rng} axes={list(self.axes)}>"


class SumsAccumulator:
    """Folds blocks of per-seed arrays (:func:`per_seed_arrays`) into the sums of a :class:`SweepSums`.

    Integer sums are exact in any order; the float sums are running sums
    down the seed axis (``cumsum``), the order in which ``ndarray.sum(axis=0)``
    adds the rows of a C-ordered (S, K) array for K > 1, so blocking does not
    change a bit. (For K = 1 NumPy sums a column pairwise; the fold stays
    sequential, so a single-r grid can differ from ``sum`` in the last bit.)
    """

    INT = ("n_clusters", "n_spanning", "n_all", "size_pooled")
    FLOAT = ("sum_s", "sum_s2", "sum_rg", "fn_cluster_sum", "fn_pooled_sum")

    def __init__(self, n_levels: int, axes: tuple):
        self.axes = tuple(axes)
        self.sums: dict[str, np.ndarray] = {k: np.zeros(n_levels, np.int64) for k in self.INT}
        self.sums.update({k: np.zeros(n_levels) for k in self.FLOAT})

    def _fold(self, name: str, block: np.ndarray) -> None:
        if name in self.INT:
            self.sums[name] += block.sum(axis=0, dtype=np.int64)
        elif block.shape[0]:
            self.sums[name] = np.cumsum(np.concatenate([self.sums[name][None, :], block]), axis=0)[
                -1
            ]

    def add(self, arrays: dict) -> None:
        ic = arrays["is_cluster"]
        span = arrays["span"][:, :, list(self.axes)].any(axis=2)
        ok = ic & ~span
        size = np.where(ok, arrays["size"], 0).astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            means = np.where(ic, arrays["fn_sum"] / np.maximum(arrays["size"], 1), 0.0)
        self._fold("n_clusters", ok)
        self._fold("n_spanning", ic & span)
        self._fold("sum_s", size)
        self._fold("sum_s2", size**2)
        self._fold("sum_rg", np.where(ok, arrays["rg"], 0.0))
        self._fold("n_all", ic)
        self._fold("fn_cluster_sum", means)
        self._fold("fn_pooled_sum", np.where(ic, arrays["fn_sum"], 0.0))
        self._fold("size_pooled", np.where(ic, arrays["size"], 0))

    def result(
        self, r, seed_rows, union_contacts, union_fn, union_particles, forces, shared_root, n_hubs
    ) -> SweepSums:
        return SweepSums(
            r=r,
            seed_rows=seed_rows,
            axes=self.axes,
            **self.sums,
            union_contacts=union_contacts,
            union_fn=union_fn,
            union_particles=union_particles,
            forces=bool(forces),
            shared_root=int(shared_root),
            n_hubs=int(n_hubs),
        )


# ------------------------------------------------------ step 1: level graph
class LevelGraph(NamedTuple):
    """The triplet edges kept at the lowest r of the grid, with levels, CSR by source vertex."""

    indptr: np.ndarray
    dst: np.ndarray
    level: np.ndarray  #: int32; kept at the k-th r of the grid (1-based) iff level >= k
    n_levels: int

    @property
    def n_vertices(self) -> int:
        return self.indptr.size - 1


def level_graph(built, r_grid: np.ndarray) -> LevelGraph:
    """Edge weights as levels ``#{r_k <= r_t}`` (the comparison ``r_t >= r`` of the definitions)."""
    nv = built.n_vertices
    lev_all = np.searchsorted(r_grid, built.weight, side="right").astype(np.int32)
    keep = lev_all > 0
    indptr = np.zeros(nv + 1, np.int64)
    np.cumsum(np.bincount(built.src[keep], minlength=nv), out=indptr[1:])
    return LevelGraph(indptr, built.dst[keep], lev_all[keep], int(r_grid.size))


def suffix(levels: np.ndarray, n_levels: int, weights=None) -> np.ndarray:
    """``out[k]`` = count (or weight sum) of the items with level ``>= k``, for k = 0 .. n_levels."""
    h = np.bincount(levels, weights=weights, minlength=n_levels + 1)
    return np.cumsum(h[::-1])[::-1]


# ------------------------------------------- step 2: the shared giant reach
def _scc_labels(lg: LevelGraph, src: np.ndarray, k: int) -> np.ndarray:
    """Strongly connected component labels of the graph of the edges kept at level ``k``."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    nv = lg.n_vertices
    # edges are sorted by source, so the kept ones form a CSR matrix directly
    keep = lg.level >= k
    ptr = np.zeros(nv + 1, np.int64)
    np.cumsum(np.bincount(src[keep], minlength=nv), out=ptr[1:])
    mat = csr_matrix((np.ones(int(keep.sum()), np.int8), lg.dst[keep], ptr), shape=(nv, nv))
    return connected_components(mat, directed=True, connection="strong")[1]


class _Labels(dict):
    """Strongly connected component labels per level, each computed once."""

    def __init__(self, lg: LevelGraph):
        super().__init__()
        self.lg = lg
        self.src = np.repeat(np.arange(lg.n_vertices), np.diff(lg.indptr))

    def __missing__(self, k: int) -> np.ndarray:
        self[k] = lab = _scc_labels(self.lg, self.src, k)
        return lab


def _giant(lg: LevelGraph, labels: _Labels) -> tuple[int, int]:
    """``(z, L)``: the root vertex z of the shared giant reach and its level L; ``(-1, 0)`` if none.

    First the highest grid level ``L`` where the largest strongly
    connected component has at least
    ``max(GIANT_MIN_VERTICES, GIANT_MIN_FRACTION * n_vertices)`` vertices
    (largest-SCC size only grows as r decreases, so this is a bisection
    over the levels). Then z climbs: at each level above ``L``, keep the
    largest strongly connected component *inside* the current one, while
    it has at least ``GIANT_MIN_VERTICES // 4`` vertices. Every candidate
    stays in the same component at level ``L`` and below, so the giant
    below ``L`` is unchanged while seeds also share the work at the
    higher levels.
    """
    K = lg.n_levels
    nv = lg.n_vertices
    need = max(GIANT_MIN_VERTICES, int(GIANT_MIN_FRACTION * nv))
    if nv < need:
        return -1, 0

    def largest(k):
        lab = labels[k]
        cnt = np.bincount(lab)
        big = int(np.argmax(cnt))
        return int(cnt[big]), lab == big

    size, members = largest(1)
    if size < need:
        return -1, 0
    lo_k, hi_k = 1, K  # invariant: level lo_k has a giant
    while lo_k < hi_k:
        mid = (lo_k + hi_k + 1) // 2
        s, mm = largest(mid)
        if s >= need:
            lo_k, members = mid, mm
        else:
            hi_k = mid - 1
    # Keep (O(vertices) each) only the labels of levels the hubs may ask for.
    for k in [k for k in labels if k - lo_k not in HUB_STEPS]:
        del labels[k]
    climb = max(2, GIANT_MIN_VERTICES // 4)
    for k in range(lo_k + 1, (K + 1) if GIANT_CLIMB else 0):
        lab = labels[k][members]
        if k - lo_k not in HUB_STEPS:
            del labels[k]
        cnt = np.bincount(lab)
        best = int(np.argmax(cnt))
        if cnt[best] < climb:
            break
        idx = np.flatnonzero(members)
        members = np.zeros(nv, bool)
        members[idx[lab == best]] = True
    return int(np.flatnonzero(members)[0]), lo_k


def hub_dtype(n_levels: int):
    """The integer type of the per-hub level arrays: the smallest that holds ``n_levels``."""
    return np.int16 if n_levels < np.iinfo(np.int16).max else np.int32


def hub_roots(lg: LevelGraph, *, bytes_per_hub: int) -> np.ndarray:
    """Roots of the shared hubs: the giant's root first, then one per other large component.

    Just above the giant's level ``L`` the largest component is small, yet
    near the percolation threshold many seeds reach thousands of vertices
    there, through other large components that merge into the giant only
    below ``L``. So at the levels ``L + d`` (``d`` in ``HUB_STEPS``) every
    strongly connected component of at least
    ``max(HUB_MIN_VERTICES, HUB_MIN_FRACTION * n_vertices)`` vertices that
    holds no such component at the next of those levels (a leaf of the
    nesting of large components) and not the giant's root gets a root, its
    lowest vertex. The largest come first, up to ``MAX_HUBS`` hubs and
    ``HUB_MEMORY`` bytes. Any set of roots gives the same clusters: a hub is
    used by a seed only from the level at which the seed enters its
    component, where the seed reaches all the hub reaches.
    """
    cache = _Labels(lg)
    z, L = _giant(lg, cache)
    if z < 0:
        return np.zeros(0, np.int64)
    K = lg.n_levels
    cap = min(MAX_HUBS, max(1, HUB_MEMORY // max(1, bytes_per_hub)))
    m = max(HUB_MIN_VERTICES, int(HUB_MIN_FRACTION * lg.n_vertices))
    ks = sorted({L + d for d in HUB_STEPS if L + d <= K})
    found: list[tuple[int, int]] = []  # (size, root)
    for i, k in enumerate(ks):
        lab = cache.pop(k)
        nxt = cache[ks[i + 1]] if i + 1 < len(ks) else None
        cnt = np.bincount(lab)
        for c in np.flatnonzero(cnt >= m):
            if lab[z] == c:
                continue
            members = np.flatnonzero(lab == c)
            if nxt is not None and np.bincount(nxt[members]).max() >= m:
                continue  # not a leaf: its large part at the next level gets the root
            found.append((int(cnt[c]), int(members[0])))
    found.sort(key=lambda t: (-t[0], t[1]))
    return np.array([z] + [r for _, r in found[: cap - 1]], np.int64)


@dataclass
class SharedReach:
    """What each hub root reaches, at every level.

    ``roots`` (M,) are the hub roots, the giant's first; empty when there is
    no shortcut (then the per-hub arrays hold one row of zeros and nothing is
    shared). Per hub ``m``: ``fz[m]`` (per vertex) the level at which its
    root reaches it; ``rc[m]`` / ``pr[m]`` the level at which it reaches each
    contact / particle; ``upz[m]`` unwrapped head positions along its tree
    (periodic boxes only, else None); ``ppos[m]`` particle positions, those of
    its reach unwrapped along its tree (None when there is nothing to unwrap:
    then the positions are the network's). ``hubg`` (per vertex): the highest
    level up to which the vertex is in some hub's strongly connected
    component, ``hubid`` that hub (the earliest on ties).
    """

    roots: np.ndarray
    fz: np.ndarray
    hubg: np.ndarray
    hubid: np.ndarray
    rc: np.ndarray
    pr: np.ndarray
    upz: np.ndarray | None
    ppos: np.ndarray | None
    #: per hub, over the levels 0 .. K (:func:`hub_totals`): contacts, particles, sum of fn,
    #: sums of positions and squared positions; and the best level of a low (2a) / high (2a+1)
    #: wall contact of each axis in the reach
    totals: dict = field(default_factory=dict)

    @property
    def used(self) -> bool:
        return self.roots.size > 0

    @property
    def root(self) -> int:
        """The giant's root, or -1."""
        return int(self.roots[0]) if self.used else -1


def no_shared_reach(nv: int, m: int, n_part: int, n_levels: int) -> SharedReach:
    dt = hub_dtype(n_levels)
    return SharedReach(
        np.zeros(0, np.int64),
        np.zeros((1, nv), dt),
        np.zeros(nv, dt),
        np.zeros(nv, np.int64),
        np.zeros((1, m), dt),
        np.zeros((1, n_part), dt),
        None,
        None,
    )


def shared_reach(
    built,
    lg: LevelGraph,
    roots: np.ndarray,
    pos: np.ndarray,
    unwrap: bool,
    n_part: int,
    *,
    n_threads: int = 1,
) -> SharedReach:
    """The searches from each hub root ``z`` and ``rev(z)`` that the seeds entering its component share.

    The giant's root (first) is searched at every level. Another hub's root
    ``a`` is in the giant's component up to a level ``g`` (0 if never);
    there the two components are one and reach the same vertices, so ``a``
    is searched only above ``g`` (a few thousand vertices instead of most of
    the graph) and takes the giant's levels, capped at ``g``, below. With
    ``n_threads > 1`` the other roots' searches run on that many threads (the
    kernels release the GIL); the arrays are the same.
    """
    indptr, dst, lev, K = lg
    nv = lg.n_vertices
    M = roots.size
    dt = hub_dtype(K)
    fz = np.zeros((M, nv), dt)
    rc = np.zeros((M, built.rows.size), dt)
    pr = np.zeros((M, n_part), dt)
    hubg = np.zeros(nv, dt)
    hubid = np.zeros(nv, np.int64)
    upz = np.zeros((M, nv, pos.shape[1])) if unwrap else None
    ppos = np.repeat(pos[None], M, axis=0) if unwrap else None
    rev = np.arange(nv) ^ 1
    giant_comp = hubg  # the giant's component levels, once its root is searched

    def search(m: int):
        z = int(roots[m])
        g = int(giant_comp[z]) if m else 0
        up = None
        if unwrap:
            f, up = bucket_maximin_unwrap(indptr, dst, lev, K, z, built.head, built.disp, pos, g)
        else:
            f = bucket_maximin(indptr, dst, lev, K, np.array([z], np.int64), g)
        fr = bucket_maximin(indptr, dst, lev, K, np.array([z ^ 1], np.int64), g)
        return g, f, up, fr

    def searches():
        # The giant first (the others need its component levels), then the
        # others, at most n_threads at a time so that their O(vertices)
        # results do not pile up.
        nonlocal giant_comp
        giant = search(0)
        giant_comp = np.minimum(giant[1], giant[3][rev])
        yield giant
        rest = range(1, M)
        if n_threads > 1 and M > 2:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(min(n_threads, M - 1)) as pool:
                for i in range(0, len(rest), n_threads):
                    yield from pool.map(search, rest[i : i + n_threads])
        else:
            yield from map(search, rest)

    for m, (z, (g, f, up, fr)) in enumerate(zip(roots, searches(), strict=True)):
        if unwrap:
            if g:
                # Below g the reach is the giant's, in the giant's frame shifted onto z's.
                shift = up[z] - upz[0, z]  # type: ignore[index]
                up = np.where((f > 0)[:, None], up, upz[0] + shift)  # type: ignore[index]
            upz[m] = up  # type: ignore[index]
        in_comp = np.minimum(f, fr[rev])  # > g, or 0
        if g:
            f = np.maximum(f, np.minimum(fz[0], g))
        fz[m] = f
        better = in_comp > hubg  # strictly: on ties the earlier hub (the giant first) stays
        hubg[better] = in_comp[better]
        hubid[better] = m
        rc[m] = np.maximum(f[0::2], f[1::2])
        np.maximum.at(pr[m], built.tail[0::2], rc[m])
        np.maximum.at(pr[m], built.head[0::2], rc[m])
        if unwrap:
            # Each particle of the reach placed from its best vertex (head or
            # tail), i.e. along the root's tree inside the reach at that level.
            vz = np.flatnonzero(f > 0)
            cp = np.concatenate([built.head[vz], built.tail[vz]])
            cl = np.concatenate([f[vz], f[vz]])
            cx = np.concatenate([up[vz], up[vz] - built.disp[vz]])
            order = np.lexsort((-cl, cp))
            best = order[np.r_[True, cp[order][1:] != cp[order][:-1]]] if order.size else order
            ppos[m, cp[best]] = cx[best]  # type: ignore[index]
    return SharedReach(roots.astype(np.int64), fz, hubg, hubid, rc, pr, upz, ppos)


def hub_totals(sh: SharedReach, fn_k: np.ndarray, pos: np.ndarray, wallbits, K: int, dim: int):
    """Fill ``sh.totals``: what each hub's reach adds to a seed at each level, computed once."""
    M = sh.roots.size
    t = {
        "size": np.zeros((M, K + 1), np.int64),
        "n_particles": np.zeros((M, K + 1), np.int64),
        "fn": np.zeros((M, K + 1)),
        "sx": np.zeros((M, K + 1, dim)),
        "sxx": np.zeros((M, K + 1)),
        "wall": np.zeros((M, 2 * dim), np.int64),
    }
    walls = [(wallbits >> j) & 1 == 1 for j in range(2 * dim)]
    for m in range(M):
        rc, pr = sh.rc[m].astype(np.intp), sh.pr[m].astype(np.intp)
        ppos = pos if sh.ppos is None else sh.ppos[m]
        t["size"][m] = suffix(rc, K)
        t["fn"][m] = suffix(rc, K, fn_k)
        t["n_particles"][m] = suffix(pr, K)
        t["sx"][m] = np.stack([suffix(pr, K, ppos[:, a]) for a in range(dim)], axis=1)
        t["sxx"][m] = suffix(pr, K, (ppos**2).sum(axis=1))
        for j, mk in enumerate(walls):
            t["wall"][m, j] = int(rc[mk].max()) if mk.any() else 0
    sh.totals = t


# ------------------------------------------------- step 3: seeds and union
class UnionLevels:
    """Best level at which each contact / particle is in some seed's cluster.

    O(contacts + particles) whatever the number of seeds; every
    :func:`seed_block` updates it, :meth:`totals` gives the union statistics.
    """

    def __init__(self, n_contacts: int, n_particles: int):
        self.contact = np.zeros(n_contacts, np.int32)
        self.particle = np.zeros(n_particles, np.int32)
        #: hub -> the level up to which its reach is already in ``contact`` / ``particle``
        self.hub_hit: dict[int, int] = {}

    def merge(self, other: UnionLevels) -> None:
        """Take the best level of ``other`` too (the union of two sets of seeds; order-free)."""
        np.maximum(self.contact, other.contact, out=self.contact)
        np.maximum(self.particle, other.particle, out=self.particle)

    def totals(self, fn: np.ndarray, n_levels: int):
        """``(union_contacts, union_fn, union_particles)`` per level 1 .. n_levels."""
        return (
            suffix(self.contact, n_levels)[1:],
            suffix(self.contact, n_levels, fn)[1:],
            suffix(self.particle, n_levels)[1:],
        )


@dataclass
class Sweep:
    """Everything a block of seeds needs: the level graph, positions, forces, walls, the shared reach."""

    built: Any  # graph._build.BuiltGraph: the network's arrays
    lg: LevelGraph
    pos: np.ndarray  #: particle positions relative to the box centre
    unwrap: bool
    fn: np.ndarray  #: fn of the network's contacts (NaN where missing)
    fn_k: np.ndarray  #: the same, 0 where missing (the kernel's sums)
    wallbits: np.ndarray
    dim: int
    shared: SharedReach
    #: position of each of the network's contacts in the sweep's own (spatial) order
    seed_map: np.ndarray


def morton_order(x: np.ndarray) -> np.ndarray:
    """The order of the points ``x`` (n, dim) along a Z-order (Morton) curve of their bounding box."""
    n, dim = x.shape
    if n == 0:
        return np.zeros(0, np.int64)
    bits = 64 // dim
    lo, span = x.min(axis=0), np.ptp(x, axis=0)
    cell = ((x - lo) / np.where(span > 0, span, 1.0) * (2**bits - 1)).astype(np.uint64)
    key = np.zeros(n, np.uint64)
    for b in range(bits):
        for a in range(dim):
            bit = (cell[:, a] >> np.uint64(b)) & np.uint64(1)
            key |= bit << np.uint64(b * dim + a)
    return np.argsort(key, kind="stable").astype(np.int64)


def localize(built, pos: np.ndarray):
    """The network's arrays with particles and contacts renumbered along a Z-order curve.

    A seed's search touches vertices that are neighbours in space; numbered
    in the order of the input (engines' ids, often random in space) they are
    scattered over arrays of millions of entries, and the kernel waits on
    memory. Renumbered in space, they share cache lines (about 2x faster at
    50,000 points; docs/performance.md). Every count is the same; only the
    order of float additions inside one cluster changes.

    Returns ``(built, pos, corder, cinv)``: the renumbered arrays (contact
    ``q`` of the input is contact ``cinv[q]`` here, and ``corder = argsort(cinv)``),
    and the particle positions in the new particle order.
    """
    porder = morton_order(pos)
    pinv = np.empty_like(porder)
    pinv[porder] = np.arange(porder.size)
    m = built.rows.size
    corder = morton_order(pos[built.tail[0::2]] + built.disp[0::2] / 2) if m else porder[:0]
    cinv = np.empty_like(corder)
    cinv[corder] = np.arange(m)
    vorder = np.empty(2 * m, np.int64)  # new vertex -> old vertex
    vorder[0::2], vorder[1::2] = 2 * corder, 2 * corder + 1
    vinv = np.empty_like(vorder)
    vinv[vorder] = np.arange(vorder.size)
    cnt = np.diff(built.indptr)[vorder]
    indptr = np.zeros(vorder.size + 1, np.int64)
    np.cumsum(cnt, out=indptr[1:])
    # old edge index of every new edge: each new vertex's old range, in order
    start = np.repeat(built.indptr[vorder] - indptr[:-1], cnt)
    old_e = np.arange(int(indptr[-1]), dtype=np.int64) + start
    new = type(built)(
        rows=built.rows[corder],
        tail=pinv[built.tail[vorder]],
        head=pinv[built.head[vorder]],
        disp=built.disp[vorder],
        indptr=indptr,
        dst=vinv[built.dst[old_e]],
        weight=built.weight[old_e],
    )
    return new, pos[porder], corder, cinv


def prepare(
    snapshot, built, wallbits, r_grid, *, share_giant: bool, any_seeds: bool, n_threads: int = 1
) -> Sweep:
    """Steps 1 and 2: the level graph and, when worth it, the shared reach of the hubs."""
    centre = snapshot.box.lo + snapshot.box.lengths / 2
    built, pos, corder, cinv = localize(built, snapshot.positions - centre)
    wallbits = wallbits[corder]
    lg = level_graph(built, r_grid)
    # With periodic axes positions are unwrapped along the search trees.
    unwrap = bool(snapshot.box.periodic.any())
    n_part = snapshot.n_particles
    roots = np.zeros(0, np.int64)
    if share_giant and any_seeds:
        item = np.dtype(hub_dtype(lg.n_levels)).itemsize
        per_hub = item * (lg.n_vertices + built.rows.size + n_part)
        if unwrap:
            per_hub += 8 * snapshot.dim * (lg.n_vertices + n_part)
        roots = hub_roots(lg, bytes_per_hub=per_hub)
    fn = snapshot.contacts["fn"].to_numpy(dtype=np.float64)[built.rows]
    fn_k = np.where(np.isnan(fn), 0.0, fn)
    if roots.size:
        shared = shared_reach(built, lg, roots, pos, unwrap, n_part, n_threads=n_threads)
        hub_totals(shared, fn_k, pos, wallbits, lg.n_levels, snapshot.dim)
    else:
        shared = no_shared_reach(lg.n_vertices, built.rows.size, n_part, lg.n_levels)
    return Sweep(built, lg, pos, unwrap, fn, fn_k, wallbits, snapshot.dim, shared, cinv)


class SeedSums(NamedTuple):
    """The kernel's per-seed sums over levels 0 .. K (column 0 unused) and search bookkeeping."""

    size: np.ndarray  #: (S, K+1) contacts
    n_particles: np.ndarray  #: (S, K+1)
    fn: np.ndarray  #: (S, K+1) sum of fn
    sx: np.ndarray  #: (S, K+1, dim) sum of positions
    sxx: np.ndarray  #: (S, K+1) sum of squared positions
    wall_levels: np.ndarray  #: (S, 2 dim) best level touching the low (2a) / high (2a+1) wall
    seed_level: np.ndarray  #: (S,) up to which level the seed is a cluster
    hit: np.ndarray  #: (S,) level at which the seed entered a hub's component (0: never)
    hit_vertex: np.ndarray  #: (S,)
    hit_pos: np.ndarray  #: (S, dim) that vertex's unwrapped head position, seed's frame
    hub: np.ndarray  #: (S,) that hub (0 when it never entered one)


def empty_sums(S: int, K: int, dim: int) -> SeedSums:
    """Zeroed kernel outputs for ``S`` seeds, ``K`` levels, ``dim`` axes."""
    return SeedSums(
        np.zeros((S, K + 1), np.int64),
        np.zeros((S, K + 1), np.int64),
        np.zeros((S, K + 1)),
        np.zeros((S, K + 1, dim)),
        np.zeros((S, K + 1)),
        np.zeros((S, 2 * dim), np.int32),
        np.zeros(S, np.int32),
        np.zeros(S, np.int32),
        np.zeros(S, np.int64),
        np.zeros((S, dim)),
        np.zeros(S, np.int64),
    )


def kernel_inputs(sw: Sweep, seed_q: np.ndarray) -> tuple:
    """The input arguments of :func:`~contactnet.graph._kernels.cluster_levels` for the seeds
    at positions ``seed_q``, in its order (the outputs follow: :func:`empty_sums`, then the
    union levels)."""
    sh, bg = sw.shared, sw.built
    return (
        *sw.lg,
        seed_q,
        bg.head,
        bg.disp,
        sw.pos,
        sw.unwrap,
        sw.fn_k,
        sw.wallbits,
        sw.dim,
        sh.fz,
        sh.hubg,
        sh.hubid,
        sh.rc,
        sh.pr,
        sh.used,
    )


def run_kernel(sw: Sweep, seed_q: np.ndarray, union: UnionLevels) -> SeedSums:
    """One bottleneck search per seed (:func:`~contactnet.graph._kernels.cluster_levels`)."""
    S, dim = seed_q.size, sw.dim
    out = empty_sums(S, sw.lg.n_levels, dim)
    if S:
        # the outputs in the kernel's order: SeedSums' fields, then the union levels
        args = (*kernel_inputs(sw, seed_q), *out, union.contact, union.particle)
        cluster_levels(*args)
    return out


def add_shared(sw: Sweep, sums: SeedSums, union: UnionLevels) -> None:
    """Add its hub's reach to every seed that entered a hub's component, at the levels up to its hit level."""
    sh, K = sw.shared, sw.lg.n_levels
    t = sh.totals
    hub, hit = sums.hub, sums.hit
    inR = np.arange(K + 1)[None, :] <= hit[:, None]  # (S, K+1): the seed holds its hub's reach
    sums.size[...] += inR * t["size"][hub]
    sums.n_particles[...] += inR * t["n_particles"][hub]
    sums.fn[...] += inR * t["fn"][hub]
    Rx = t["sx"][hub]  # (S, K+1, dim)
    if sh.upz is None:
        sums.sx[...] += inR[:, :, None] * Rx
        sums.sxx[...] += inR * t["sxx"][hub]
    else:
        # Shift the hub's frame onto the seed's at the vertex where they met
        # (exact whenever the cluster does not wrap around the box).
        shift = np.where(hit[:, None] > 0, sums.hit_pos - sh.upz[hub, sums.hit_vertex], 0.0)
        Rn = t["n_particles"][hub]
        sx = Rx + Rn[:, :, None] * shift[:, None, :]
        sxx = (
            t["sxx"][hub]
            + 2 * np.einsum("skd,sd->sk", Rx, shift)
            + Rn * (shift**2).sum(axis=1)[:, None]
        )
        sums.sx[...] += inR[:, :, None] * sx
        sums.sxx[...] += inR * sxx
    np.maximum(sums.wall_levels, np.minimum(hit[:, None], t["wall"][hub]), out=sums.wall_levels)
    # The union takes each hub's reach up to the best hit level on it; updated
    # only when that level rises (seeds of later blocks seldom raise it).
    for m in np.unique(hub[hit > 0]):
        H = int(hit[hub == m].max())
        if H > union.hub_hit.get(int(m), 0):
            union.hub_hit[int(m)] = H
            np.maximum(union.contact, np.minimum(H, sh.rc[m]), out=union.contact)
            np.maximum(union.particle, np.minimum(H, sh.pr[m]), out=union.particle)


def per_seed_arrays(sums: SeedSums) -> dict:
    """The (S, K) arrays of :class:`ClusterSweep` from the per-level sums."""
    K = sums.size.shape[1] - 1
    ks = np.arange(1, K + 1)
    is_cluster = ks[None, :] <= sums.seed_level[:, None]
    n = np.maximum(sums.n_particles[:, 1:], 1)
    mean = sums.sx[:, 1:, :] / n[:, :, None]
    rg = np.sqrt(np.maximum(sums.sxx[:, 1:] / n - (mean**2).sum(axis=2), 0.0))
    span_lev = np.minimum(sums.wall_levels[:, 0::2], sums.wall_levels[:, 1::2])  # (S, dim)
    return {
        "is_cluster": is_cluster,
        "size": sums.size[:, 1:] * is_cluster,
        "n_particles": sums.n_particles[:, 1:] * is_cluster,
        "fn_sum": sums.fn[:, 1:],
        "rg": np.where(is_cluster, rg, np.nan),
        "span": (ks[None, :, None] <= span_lev[:, None, :]) & is_cluster[:, :, None],
    }


def seed_block(sw: Sweep, seed_q: np.ndarray, union: UnionLevels) -> dict:
    """Step 3 for one block of seeds (positions in ``contact_rows``): kernel, shared totals, arrays."""
    sums = run_kernel(sw, sw.seed_map[np.asarray(seed_q, dtype=np.int64)], union)
    if sw.shared.used:
        add_shared(sw, sums, union)
    return per_seed_arrays(sums)


def _union_result(sw: Sweep, union: UnionLevels) -> dict:
    u_contacts, u_fn, u_particles = union.totals(sw.fn, sw.lg.n_levels)
    forces = not (sw.fn.size and np.isnan(sw.fn).all())
    return {
        "union_contacts": u_contacts,
        "union_fn": u_fn,
        "union_particles": u_particles,
        "forces": bool(forces),
        "shared_root": sw.shared.root,
        "n_hubs": int(sw.shared.roots.size),
    }


def default_block(n_seeds: int, n_workers: int, block: int | None) -> int:
    """Seeds per :func:`seed_block` call: ``block`` when given, else ``SEED_BLOCK`` for one
    worker and smaller blocks (``BLOCKS_PER_THREAD`` per worker) to share among several."""
    if block is not None:
        return max(1, int(block))
    if n_workers <= 1:
        return SEED_BLOCK
    share = -(-n_seeds // (BLOCKS_PER_THREAD * n_workers))
    return max(MIN_BLOCK, min(SEED_BLOCK, share))


def run_ordered(work, items: list, states: list, consume) -> None:
    """``consume(work(item, state))`` for each item, in item order, on ``len(states)`` threads.

    Each thread works with a state of its own from ``states`` (never two
    threads the same one: at most ``len(states)`` calls run at once), and
    ``consume`` runs here, in this thread, one result at a time in item
    order. At most ``2 * len(states)`` results are computed ahead of it.
    """
    import queue
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    free: queue.SimpleQueue = queue.SimpleQueue()
    for st in states:
        free.put(st)

    def call(item):
        st = free.get()
        try:
            return work(item, st)
        finally:
            free.put(st)

    todo = iter(items)
    n = len(states)
    with ThreadPoolExecutor(n, thread_name_prefix="contactnet-seeds") as pool:
        pending = deque(pool.submit(call, it) for _, it in zip(range(2 * n), todo, strict=False))
        try:
            while pending:
                result = pending.popleft().result()
                nxt = next(todo, None)
                if nxt is not None:
                    pending.append(pool.submit(call, nxt))
                consume(result)
        finally:
            for f in pending:
                f.cancel()


def map_blocks(
    sw: Sweep, seed_q: np.ndarray, block: int, n_threads: int, union: UnionLevels, consume
) -> None:
    """``consume(seed_block(...))`` for each block of ``block`` seeds of ``seed_q``, in block order.

    With ``n_threads > 1`` the blocks run on a pool of that many threads
    (:func:`~contactnet.graph._kernels.cluster_levels` releases the GIL;
    :func:`run_ordered`): each thread updates its own :class:`UnionLevels`,
    merged into ``union`` at the end (a maximum, so in any order), and
    ``consume`` still sees the blocks one at a time in block order, in this
    thread. A block's arrays do not depend on the other seeds, so the
    results are those of the serial loop, bit for bit. Memory: up to
    ``2 * n_threads`` blocks ahead, and a union per thread.
    """
    starts = list(range(0, seed_q.size, block))
    n = min(int(n_threads), len(starts))
    if n <= 1:
        for s in starts:
            consume(seed_block(sw, seed_q[s : s + block], union))
        return
    unions = [UnionLevels(union.contact.size, union.particle.size) for _ in range(n)]
    run_ordered(lambda s, u: seed_block(sw, seed_q[s : s + block], u), starts, unions, consume)
    for u in unions:
        union.merge(u)


def run_sweep(
    snapshot,
    built,
    wallbits,
    r_grid: np.ndarray,
    seed_q: np.ndarray,
    *,
    share_giant: bool = True,
    n_threads: int = 1,
    client=None,
) -> ClusterSweep:
    """All three steps for the seeds at positions ``seed_q`` and the ascending, unique ``r_grid``.

    One :func:`seed_block` call for all the seeds; with ``n_threads > 1`` or a
    Dask ``client``, blocks on threads (:func:`map_blocks`) or tasks
    (:mod:`~contactnet.graph._distributed`), concatenated in seed order.
    """
    seed_q = np.asarray(seed_q, dtype=np.int64)
    sw, union = _prepared(snapshot, built, wallbits, r_grid, seed_q, share_giant, n_threads)
    if client is not None:
        from ._distributed import dask_blocks

        parts = dask_blocks(client, sw, seed_q, union, n_threads=n_threads)
    elif n_threads > 1:
        parts = []
        block = default_block(seed_q.size, n_threads, None)
        map_blocks(sw, seed_q, block, n_threads, union, parts.append)
    else:
        parts = [seed_block(sw, seed_q, union)]
    if len(parts) == 1:
        arrays = parts[0]
    elif parts:
        arrays = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    else:  # no seeds: the empty arrays of the right shapes
        arrays = seed_block(sw, seed_q, union)
    return ClusterSweep(
        r=r_grid, seed_rows=built.rows[seed_q], **arrays, **_union_result(sw, union)
    )


def _prepared(snapshot, built, wallbits, r_grid, seed_q, share_giant: bool, n_threads: int):
    """The prepared :class:`Sweep` of :func:`prepare` and an empty :class:`UnionLevels`."""
    sw = prepare(
        snapshot,
        built,
        wallbits,
        r_grid,
        share_giant=share_giant,
        any_seeds=seed_q.size > 0,
        n_threads=n_threads,
    )
    return sw, UnionLevels(built.rows.size, snapshot.n_particles)


def run_accumulate(
    snapshot,
    built,
    wallbits,
    r_grid: np.ndarray,
    seed_q: np.ndarray,
    axes: tuple,
    *,
    share_giant: bool = True,
    block: int | None = None,
    n_threads: int = 1,
    client=None,
) -> SweepSums:
    """:func:`run_sweep` folded into per-r sums block by block (``block`` seeds, default
    :func:`default_block`), on ``n_threads`` threads (:func:`map_blocks`) or, with a Dask
    ``client``, as tasks (:func:`~contactnet.graph._distributed.dask_accumulate`); the blocks
    are folded in block order whatever runs them, so the numbers are the same bit for bit."""
    seed_q = np.asarray(seed_q, dtype=np.int64)
    sw, union = _prepared(snapshot, built, wallbits, r_grid, seed_q, share_giant, n_threads)
    acc = SumsAccumulator(r_grid.size, axes)
    if client is not None:
        from ._distributed import dask_accumulate

        dask_accumulate(client, sw, seed_q, acc, union, block=block, n_threads=n_threads)
    else:
        block = default_block(seed_q.size, n_threads, block)
        map_blocks(sw, seed_q, block, n_threads, union, acc.add)
    return acc.result(r_grid, built.rows[seed_q], **_union_result(sw, union))
