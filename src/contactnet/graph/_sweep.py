"""The cluster engine: the cluster of every seed at every r of a grid, in one pass.

:meth:`LinearityNetwork.sweep <contactnet.graph.LinearityNetwork.sweep>` is
the entry point and :class:`ClusterSweep` its result. A sweep runs in three
steps, each a function here:

1. :func:`level_graph`: edge weights become levels on the r grid (an edge is
   kept at the ``k``-th r, 1-based, exactly when its level is ``>= k``).
2. The giant-component shortcut: :func:`giant_root` picks a root ``z`` in the
   largest strongly connected component and :func:`shared_reach` searches
   from it once; every seed whose search enters ``z``'s component shares
   ``z``'s reach instead of exploring it again.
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
UNION_FIELDS = ("union_contacts", "union_fn", "union_particles", "forces", "shared_root")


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
    r, seed_rows, union_contacts, union_fn, union_particles, forces, shared_root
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
        self, r, seed_rows, union_contacts, union_fn, union_particles, forces, shared_root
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
def giant_root(lg: LevelGraph) -> int:
    """Root vertex z of the shared giant reach, or -1.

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
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    indptr, dst, lev, K = lg
    nv = lg.n_vertices
    need = max(GIANT_MIN_VERTICES, int(GIANT_MIN_FRACTION * nv))
    if nv < need:
        return -1
    src = np.repeat(np.arange(nv), np.diff(indptr))

    def labels(k):
        # edges are sorted by source, so the kept ones form a CSR matrix directly
        keep = lev >= k
        ptr = np.zeros(nv + 1, np.int64)
        np.cumsum(np.bincount(src[keep], minlength=nv), out=ptr[1:])
        mat = csr_matrix((np.ones(int(keep.sum()), np.int8), dst[keep], ptr), shape=(nv, nv))
        return connected_components(mat, directed=True, connection="strong")[1]

    def largest(k):
        lab = labels(k)
        cnt = np.bincount(lab)
        big = int(np.argmax(cnt))
        return int(cnt[big]), lab == big

    size, members = largest(1)
    if size < need:
        return -1
    lo_k, hi_k = 1, K  # invariant: level lo_k has a giant
    while lo_k < hi_k:
        mid = (lo_k + hi_k + 1) // 2
        s, mm = largest(mid)
        if s >= need:
            lo_k, members = mid, mm
        else:
            hi_k = mid - 1
    climb = max(2, GIANT_MIN_VERTICES // 4)
    for k in range(lo_k + 1, (K + 1) if GIANT_CLIMB else 0):
        lab = labels(k)[members]
        cnt = np.bincount(lab)
        best = int(np.argmax(cnt))
        if cnt[best] < climb:
            break
        idx = np.flatnonzero(members)
        members = np.zeros(nv, bool)
        members[idx[lab == best]] = True
    return int(np.flatnonzero(members)[0])


@dataclass
class SharedReach:
    """What the root ``z`` reaches, at every level, and its totals over those levels.

    ``root`` is -1 when there is no shortcut (then every level is 0 and
    nothing is shared). ``fz`` (per vertex): the level at which z reaches it;
    ``glevel``: the level up to which it is in z's strongly connected
    component; ``rc`` / ``pr``: the level at which z reaches each contact /
    particle; ``upz``: unwrapped head positions along z's tree (periodic
    boxes only, else None); ``ppos``: particle positions, those of z's reach
    unwrapped along z's tree.
    """

    root: int
    fz: np.ndarray
    glevel: np.ndarray
    rc: np.ndarray
    pr: np.ndarray
    upz: np.ndarray | None
    ppos: np.ndarray

    @property
    def used(self) -> bool:
        return self.root >= 0


def no_shared_reach(nv: int, m: int, n_part: int, pos: np.ndarray) -> SharedReach:
    fz = np.zeros(nv, np.int32)
    return SharedReach(-1, fz, fz, np.zeros(m, np.int32), np.zeros(n_part, np.int32), None, pos)


def shared_reach(
    built, lg: LevelGraph, z: int, pos: np.ndarray, unwrap: bool, n_part: int
) -> SharedReach:
    """The searches from ``z`` and ``rev(z)`` that every seed entering z's component shares."""
    indptr, dst, lev, K = lg
    nv = lg.n_vertices
    upz, ppos = None, pos
    if unwrap:
        fz, upz = bucket_maximin_unwrap(indptr, dst, lev, K, z, built.head, built.disp, pos)
        # Each particle of z's reach placed from its best vertex (head or
        # tail), i.e. along z's tree inside the reach at that level.
        vz = np.flatnonzero(fz > 0)
        cp = np.concatenate([built.head[vz], built.tail[vz]])
        cl = np.concatenate([fz[vz], fz[vz]])
        cx = np.concatenate([upz[vz], upz[vz] - built.disp[vz]])
        order = np.lexsort((-cl, cp))
        first = order[np.r_[True, cp[order][1:] != cp[order][:-1]]] if order.size else order
        ppos = pos.copy()
        ppos[cp[first]] = cx[first]
    else:
        fz = bucket_maximin(indptr, dst, lev, K, np.array([z], np.int64))
    fzr = bucket_maximin(indptr, dst, lev, K, np.array([z ^ 1], np.int64))
    glevel = np.minimum(fz, fzr[np.arange(nv) ^ 1]).astype(np.int32)
    rc = np.maximum(fz[0::2], fz[1::2]).astype(np.int32)
    pr = np.zeros(n_part, np.int32)
    np.maximum.at(pr, built.tail[0::2], rc)
    np.maximum.at(pr, built.head[0::2], rc)
    return SharedReach(int(z), fz, glevel, rc, pr, upz, ppos)


# ------------------------------------------------- step 3: seeds and union
class UnionLevels:
    """Best level at which each contact / particle is in some seed's cluster.

    O(contacts + particles) whatever the number of seeds; every
    :func:`seed_block` updates it, :meth:`totals` gives the union statistics.
    """

    def __init__(self, n_contacts: int, n_particles: int):
        self.contact = np.zeros(n_contacts, np.int32)
        self.particle = np.zeros(n_particles, np.int32)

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


def prepare(snapshot, built, wallbits, r_grid, *, share_giant: bool, any_seeds: bool) -> Sweep:
    """Steps 1 and 2: the level graph and, when worth it, the shared reach of the giant component."""
    lg = level_graph(built, r_grid)
    centre = snapshot.box.lo + snapshot.box.lengths / 2
    pos = snapshot.positions - centre
    # With periodic axes positions are unwrapped along the search trees.
    unwrap = bool(snapshot.box.periodic.any())
    fn = snapshot.contacts["fn"].to_numpy(dtype=np.float64)[built.rows]
    n_part = snapshot.n_particles
    z = giant_root(lg) if (share_giant and any_seeds) else -1
    if z >= 0:
        shared = shared_reach(built, lg, z, pos, unwrap, n_part)
    else:
        shared = no_shared_reach(lg.n_vertices, built.rows.size, n_part, pos)
    return Sweep(
        built, lg, pos, unwrap, fn, np.where(np.isnan(fn), 0.0, fn), wallbits, snapshot.dim, shared
    )


class SeedSums(NamedTuple):
    """The kernel's per-seed sums over levels 0 .. K (column 0 unused) and search bookkeeping."""

    size: np.ndarray  #: (S, K+1) contacts
    n_particles: np.ndarray  #: (S, K+1)
    fn: np.ndarray  #: (S, K+1) sum of fn
    sx: np.ndarray  #: (S, K+1, dim) sum of positions
    sxx: np.ndarray  #: (S, K+1) sum of squared positions
    wall_levels: np.ndarray  #: (S, 2 dim) best level touching the low (2a) / high (2a+1) wall
    seed_level: np.ndarray  #: (S,) up to which level the seed is a cluster
    hit: np.ndarray  #: (S,) level at which the seed entered z's component (0: never)
    hit_vertex: np.ndarray  #: (S,)
    hit_pos: np.ndarray  #: (S, dim) that vertex's unwrapped head position, seed's frame


def run_kernel(sw: Sweep, seed_q: np.ndarray, union: UnionLevels) -> SeedSums:
    """One bottleneck search per seed (:func:`~contactnet.graph._kernels.cluster_levels`)."""
    S, K, dim = seed_q.size, sw.lg.n_levels, sw.dim
    out = SeedSums(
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
    )
    if S:
        sh, bg = sw.shared, sw.built
        cluster_levels(
            *sw.lg,
            seed_q,
            bg.head,
            bg.disp,
            sw.pos,
            sw.unwrap,
            sw.fn_k,
            sw.wallbits,
            dim,
            sh.fz,
            sh.glevel,
            sh.rc,
            sh.pr,
            sh.used,
            out.size,
            out.n_particles,
            out.fn,
            out.sx,
            out.sxx,
            out.wall_levels,
            out.seed_level,
            out.hit,
            out.hit_vertex,
            out.hit_pos,
            union.contact,
            union.particle,
        )
    return out


def add_shared(sw: Sweep, sums: SeedSums, union: UnionLevels) -> None:
    """Add z's reach to every seed that entered z's component, at the levels up to its hit level."""
    sh, K, dim = sw.shared, sw.lg.n_levels, sw.dim
    R_size = suffix(sh.rc, K)
    R_fn = suffix(sh.rc, K, sw.fn_k)
    R_np = suffix(sh.pr, K)
    R_sx = np.stack([suffix(sh.pr, K, sh.ppos[:, a]) for a in range(dim)], axis=1)
    R_sxx = suffix(sh.pr, K, (sh.ppos**2).sum(axis=1))
    hit = sums.hit
    inR = np.arange(K + 1)[None, :] <= hit[:, None]  # (S, K+1): the seed holds z's reach
    sums.size[...] += inR * R_size[None, :].astype(np.int64)
    sums.n_particles[...] += inR * R_np[None, :].astype(np.int64)
    sums.fn[...] += inR * R_fn[None, :]
    if sh.upz is None:
        sums.sx[...] += inR[:, :, None] * R_sx[None, :, :]
        sums.sxx[...] += inR * R_sxx[None, :]
    else:
        # Shift z's frame onto the seed's at the vertex where they met
        # (exact whenever the cluster does not wrap around the box).
        shift = np.where(hit[:, None] > 0, sums.hit_pos - sh.upz[sums.hit_vertex], 0.0)  # (S, dim)
        sx = R_sx[None, :, :] + R_np[None, :, None] * shift[:, None, :]
        sxx = (
            R_sxx[None, :]
            + 2 * np.einsum("kd,sd->sk", R_sx, shift)
            + R_np[None, :] * (shift**2).sum(axis=1)[:, None]
        )
        sums.sx[...] += inR[:, :, None] * sx
        sums.sxx[...] += inR * sxx
    H = int(hit.max()) if hit.size else 0
    np.maximum(union.contact, np.minimum(H, sh.rc), out=union.contact)
    np.maximum(union.particle, np.minimum(H, sh.pr), out=union.particle)
    for a in range(dim):
        for side in (0, 1):
            mk = (sw.wallbits >> (2 * a + side)) & 1 == 1
            rl = int(sh.rc[mk].max()) if mk.any() else 0
            col = sums.wall_levels[:, 2 * a + side]
            np.maximum(col, np.minimum(hit, rl), out=col)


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
    sums = run_kernel(sw, np.asarray(seed_q, dtype=np.int64), union)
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
    sw = prepare(
        snapshot, built, wallbits, r_grid, share_giant=share_giant, any_seeds=seed_q.size > 0
    )
    union = UnionLevels(built.rows.size, snapshot.n_particles)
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
    sw = prepare(
        snapshot, built, wallbits, r_grid, share_giant=share_giant, any_seeds=seed_q.size > 0
    )
    union = UnionLevels(built.rows.size, snapshot.n_particles)
    acc = SumsAccumulator(r_grid.size, axes)
    if client is not None:
        from ._distributed import dask_accumulate

        dask_accumulate(client, sw, seed_q, acc, union, block=block, n_threads=n_threads)
    else:
        block = default_block(seed_q.size, n_threads, block)
        map_blocks(sw, seed_q, block, n_threads, union, acc.add)
    return acc.result(r_grid, built.rows[seed_q], **_union_result(sw, union))
