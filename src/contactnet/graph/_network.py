"""LinearityNetwork: the directed contact graph of one snapshot."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._args import (
    AXES,
    axis_index,
    bad,
    check_client,
    check_fraction,
    check_n_threads,
    check_r,
    check_r_grid,
    check_seed,
    check_seeds,
)
from .._messages import no_walls_message
from ..errors import DataError, NoWallsWarning, ParameterError
from ._build import build_arrays
from ._kernels import reach, widest
from ._membership import force_sums
from ._sweep import ClusterSweep, SweepSums, run_accumulate, run_sweep, span_axes

__all__ = ["LinearityNetwork"]


class LinearityNetwork:
    """Directed contacts as vertices, triplets as weighted edges (docs/definitions.md §1-6).

    Parameters
    ----------
    snapshot : Snapshot
        The frame. Normals come from ``snapshot.contacts`` (minimum image).
    contacts : array_like of bool or int, optional
        Only these contacts of ``snapshot.contacts`` (a boolean mask over its
        rows, or row indices) become vertices; default all. Contacts between
        two wall particles are always excluded.
    keep_nonpositive : bool
        Keep triplet edges with ``r_t < 0`` (the maximal-linearity path can
        have ``r_m <= 0``); by default they are dropped, since they never
        matter for ``r >= 0`` (edges with ``r_t == 0`` are always kept, so
        ``r = 0`` is exact). Without it, linearities ``r < 0`` are refused.

    Attributes
    ----------
    snapshot : Snapshot
    graph : igraph.Graph
        Directed graph on ``n_vertices`` vertices; edge ``u -> v`` with edge
        attribute ``"weight"`` = ``r_t = n(u) . n(v)`` (dimensionless). Built on
        first access.
    n_vertices, n_edges : int
    contact_rows : ndarray of int64
        Rows of ``snapshot.contacts`` in the network, sorted; the ``q``-th gives
        vertices ``2q`` (``i -> j``) and ``2q + 1`` (``j -> i``), so the reverse
        of vertex ``v`` is ``v ^ 1``.
    vertex_contact : ndarray of int64
        Row of ``snapshot.contacts`` of each vertex.
    vertex_tail, vertex_head : ndarray of int64
        Particle ids at the tail and head of each directed contact.

    Notes
    -----
    A triplet edge ``a->b => b->c`` (``c != a``) has weight
    ``n(a->b) . n(b->c)``; the graph is skew-symmetric (``u => v`` with
    weight ``w`` implies ``rev(v) => rev(u)`` with weight ``w``). Clusters are
    *directed reachability* from both directions of a seed, not weak or
    strong components: a seed's forward search can leave a strongly connected
    component without coming back, and two seeds of one weak component can
    have different clusters.

    Examples
    --------
    >>> import contactnet as cn
    >>> net = cn.LinearityNetwork(cn.datasets.load("lattice-2d")[0])
    >>> net.n_vertices == 2 * len(net.contact_rows)
    True
    >>> net.threshold("y")  # straight wall-to-wall lines
    1.0
    """

    def __init__(self, snapshot, *, contacts=None, keep_nonpositive: bool = False):
        self.snapshot = snapshot
        self.keep_nonpositive = bool(keep_nonpositive)
        m = snapshot.n_contacts
        mask = np.ones(m, bool) if contacts is None else self._selection_mask(contacts, m)
        mask &= snapshot.network_mask()
        rows = np.flatnonzero(mask)
        self._built = build_arrays(snapshot, rows, keep_nonpositive=self.keep_nonpositive)
        ids = snapshot.particles["id"].to_numpy()
        self.contact_rows = rows
        self.vertex_contact = np.repeat(rows, 2)
        self.vertex_tail = ids[self._built.tail]
        self.vertex_head = ids[self._built.head]
        self._graph = None
        self._paths: dict = {}  # axis -> widest wall-to-wall path search (see _path_search)
        self._row_pos = np.full(m, -1, np.int64)
        self._row_pos[rows] = np.arange(rows.size)
        self._init_walls()
        bg = self._built
        vmax = np.full(self.n_vertices, -np.inf)
        # the best out-edge weight per vertex straight from the CSR rows (no src array)
        has_out = np.flatnonzero(np.diff(bg.indptr) > 0)
        if has_out.size:
            vmax[has_out] = np.maximum.reduceat(bg.weight, bg.indptr[has_out])
        #: best out-edge weight of either direction of each kept contact: the
        #: seed is a cluster at r exactly when r <= this.
        self._contact_level = np.maximum(vmax[0::2], vmax[1::2]) if rows.size else np.zeros(0)

    @staticmethod
    def _selection_mask(contacts, m: int) -> np.ndarray:
        """The ``contacts`` selection (bool mask or integer rows; floats refused) as a mask over the rows."""
        who = "LinearityNetwork"
        sel = np.asarray(contacts)
        if sel.dtype != bool and sel.size and not np.issubdtype(sel.dtype, np.integer):
            raise bad(
                "contacts",
                who,
                "a boolean mask over the contacts or integer contact rows",
                contacts,
                cls=TypeError,
            )
        if sel.dtype == bool:
            if sel.shape != (m,):
                raise bad(
                    "contacts",
                    who,
                    f"a boolean mask with one entry per contact ({m})",
                    f"shape {sel.shape}",
                )
            return sel.copy()
        sel = sel.astype(np.int64).ravel()
        if sel.size and (sel.min() < 0 or sel.max() >= m):
            raise bad("contacts", who, f"contact rows in [0, {m})", sel)
        mask = np.zeros(m, bool)
        mask[sel] = True
        return mask

    # ----------------------------------------------------------------- basics
    @property
    def n_vertices(self) -> int:
        return self._built.n_vertices

    @property
    def n_edges(self) -> int:
        return int(self._built.dst.size)

    @property
    def graph(self):
        """The igraph.Graph (directed; edge attribute ``"weight"``), built on first use."""
        if self._graph is None:
            import igraph as ig

            bg = self._built
            g = ig.Graph(n=self.n_vertices, edges=np.column_stack([bg.src, bg.dst]), directed=True)
            g.es["weight"] = bg.weight
            self._graph = g
        return self._graph

    @property
    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(src, dst, weight)`` arrays of all triplet edges, sorted by source vertex."""
        bg = self._built
        return bg.src, bg.dst, bg.weight

    def _position_of_row(self, row) -> int:
        row = int(row)
        if not 0 <= row < self._row_pos.size or self._row_pos[row] < 0:
            raise ParameterError(
                f"Contact row {row} is not in this network (wall-wall contacts and rows outside the 'contacts' selection are not vertices)."
            )
        return int(self._row_pos[row])

    def vertex_of(self, row, reverse: bool = False) -> int:
        """Vertex of contact ``row`` of ``snapshot.contacts`` as ``i -> j`` (or ``j -> i`` with ``reverse``)."""
        return 2 * self._position_of_row(row) + int(bool(reverse))

    # ------------------------------------------------------------------ walls
    def _init_walls(self) -> None:
        snap = self.snapshot
        ids = snap.particles["id"].to_numpy()
        bg = self._built
        ti, hj = bg.tail[0::2], bg.head[0::2]
        self._wall_contact_masks = {}
        bits = np.zeros(bg.rows.size, np.int64)
        sides = snap.wall_sides()
        #: non-periodic axes whose low / high / both sides have no wall particles
        self._missing_walls = {
            ax: ("both" if not (len(lo) or len(hi)) else "low" if not len(lo) else "high")
            for ax, (lo, hi) in sides.items()
            if not (len(lo) and len(hi))
        }
        for ax, (lo_ids, hi_ids) in sides.items():
            masks = []
            for side, sel in enumerate((lo_ids, hi_ids)):
                onwall = np.zeros(ids.size, bool)
                onwall[np.searchsorted(ids, np.asarray(sel, dtype=np.int64))] = True
                mk = onwall[ti] | onwall[hj]
                masks.append(mk)
                bits |= mk.astype(np.int64) << (2 * ax + side)
            self._wall_contact_masks[ax] = tuple(masks)
        self._wallbits = bits

    @property
    def wall_axes(self) -> list[int]:
        """Non-periodic axes that have wall contacts on both sides."""
        return [ax for ax, (lo, hi) in self._wall_contact_masks.items() if lo.any() and hi.any()]

    def wall_vertices(self, axis) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (both directions) of contacts touching the low and the high wall of ``axis``.

        A contact touches a wall when either particle belongs to it
        (``snapshot.wall_sides()``, docs/definitions.md §5). Empty for periodic axes.
        """
        ax = axis_index(axis, self.snapshot.dim, "LinearityNetwork.wall_vertices")
        if ax not in self._wall_contact_masks:
            e = np.zeros(0, np.int64)
            return e, e
        out = []
        for mk in self._wall_contact_masks[ax]:
            q = np.flatnonzero(mk)
            out.append(np.sort(np.concatenate([2 * q, 2 * q + 1])))
        return out[0], out[1]

    def _axes(self, axis, who: str) -> list[int]:
        if axis is None:
            return sorted(self._wall_contact_masks)
        return [axis_index(axis, self.snapshot.dim, who)]

    def _check_r(self, r, who: str, *, grid: bool = False):
        """``r`` through :func:`check_r` / :func:`check_r_grid`: [0, 1], or [-1, 1] with ``keep_nonpositive``."""
        if not grid and isinstance(r, np.ndarray) and r.ndim == 0:
            r = r.item()
        check = check_r_grid if grid else check_r
        try:
            return check(r, who, negative=self.keep_nonpositive)
        except ParameterError as err:
            if self.keep_nonpositive:
                raise
            outside = err
        try:
            check(r, who, negative=True)
        except ParameterError:
            raise outside from None  # outside [-1, 1] as well: the plain [0, 1] message
        raise bad(
            "r",
            who,
            "in [0, 1] (r < 0 needs LinearityNetwork(..., keep_nonpositive=True): "
            "triplets with r_t < 0 are dropped otherwise)",
            r,
        )

    # ------------------------------------------------------------- subnetwork
    def subnetwork_contacts(self, r: float) -> np.ndarray:
        """Rows of ``snapshot.contacts`` in at least one triplet with ``r_t >= r`` (docs/definitions.md §3)."""
        r = self._check_r(r, "LinearityNetwork.subnetwork_contacts")
        bg = self._built
        keep = bg.weight >= r
        inv = np.zeros(self.n_vertices, bool)
        inv[bg.src[keep]] = True
        inv[bg.dst[keep]] = True
        q = np.flatnonzero(inv[0::2] | inv[1::2])
        return bg.rows[q]

    def cluster_members(self, seed_row, r: float) -> np.ndarray:
        """Contact rows of the cluster of contact ``seed_row`` at linearity ``r`` (docs/definitions.md §4).

        The union of the directed reachability (edges with ``r_t >= r``) from
        both directions of the seed, as undirected contacts; empty when the
        seed has no kept triplet (it is then no cluster).
        """
        r = self._check_r(r, "LinearityNetwork.cluster_members")
        q = self._position_of_row(seed_row)
        if not self._contact_level[q] >= r:
            return np.zeros(0, np.int64)
        bg = self._built
        vis = reach(bg.indptr, bg.dst, bg.weight, np.array([2 * q, 2 * q + 1], np.int64), float(r))
        return bg.rows[np.unique(vis >> 1)]

    # ------------------------------------------------------------- thresholds
    def _path_search(self, ax: int):
        """``(r*, best high-wall vertex, widest-path tree)`` of axis ``ax``, searched once per axis."""
        if ax not in self._paths:
            self._paths[ax] = self._widest_wall_path(ax)
        return self._paths[ax]

    def _widest_wall_path(self, ax: int):
        lo, hi = self.wall_vertices(ax)
        if lo.size == 0 or hi.size == 0:
            return -np.inf, None, None
        bg = self._built
        b, parent = widest(bg.indptr, bg.dst, bg.weight, lo)
        # A target's value is also capped by its contact being a cluster at all
        # (a contact touching both walls spans only while it has a kept triplet).
        val = np.minimum(b[hi], self._contact_level[hi >> 1])
        k = int(np.argmax(val))
        return float(val[k]), int(hi[k]), parent

    def threshold(self, axis=None, criterion: str = "path", seeds=None) -> float:
        """Exact percolation threshold r* of this configuration (docs/definitions.md §6).

        Parameters
        ----------
        axis : int, str or None
            Axis to span; ``None`` = the best over the non-periodic axes.
        criterion : {"path", "cluster"}
            ``"path"``: the widest (maximin) directed path from a low-wall
            contact to a high-wall contact, i.e. the largest r at which a
            cluster seeded at a wall contact spans. ``"cluster"``: the largest
            r at which the cluster of some seed (any contact, or those in
            ``seeds``, any explicit seeds of :meth:`seed_rows`) spans: one widest-path search
            from each wall, combined per contact. Always ``>=`` the path
            value (a "Y" from the bulk spans without a wall-to-wall path).
            P(r) uses ``"path"`` (the paper's wall-seeded subgraphs).

        Returns
        -------
        float
            r* (dimensionless); ``-inf`` when no spanning cluster exists at
            any r (no walls on the axis, or no connection).

        Warns
        -----
        NoWallsWarning
            r* is ``-inf`` and a side of a requested non-periodic axis has
            no wall particles (walls not marked when reading, or a free
            surface): one warning per call, naming the axes and sides.
        """
        who = "LinearityNetwork.threshold"
        if criterion not in ("path", "cluster"):
            raise bad("criterion", who, "'path' or 'cluster'", criterion)
        q = None if seeds is None else self._seed_positions(seeds, 0.1, 0, who)
        axes = self._axes(axis, who)
        best = max((self._axis_threshold(ax, criterion, q) for ax in axes), default=-np.inf)
        if best == -np.inf:
            self._warn_no_walls(axes, who)
        return float(best)

    def thresholds(self, criterion: str = "path") -> dict[int, float]:
        """``{axis: r*}`` for every non-periodic axis (see :meth:`threshold`).

        Warns :class:`~contactnet.errors.NoWallsWarning` once when some axis
        lacks wall particles on a side (its r* is ``-inf``).
        """
        who = "LinearityNetwork.thresholds"
        if criterion not in ("path", "cluster"):
            raise bad("criterion", who, "'path' or 'cluster'", criterion)
        axes = sorted(self._wall_contact_masks)
        self._warn_no_walls(axes, who)
        return {ax: float(self._axis_threshold(ax, criterion)) for ax in axes}

    def _axis_threshold(self, ax: int, criterion: str, seed_q=None) -> float:
        return (
            self._path_search(ax)[0]
            if criterion == "path"
            else self._cluster_threshold(ax, seed_q)
        )

    def _warn_no_walls(self, axes, who: str) -> None:
        """One :class:`NoWallsWarning` naming the sides of ``axes`` without wall particles, if any."""
        import warnings

        missing = {AXES[ax]: self._missing_walls[ax] for ax in axes if ax in self._missing_walls}
        if missing:
            frame = self.snapshot.frame
            warnings.warn(
                NoWallsWarning(
                    no_walls_message(who, missing, frame), frame=frame, missing=missing
                ),
                stacklevel=3,
            )

    def _cluster_threshold(self, ax: int, seed_q=None) -> float:
        lo, hi = self.wall_vertices(ax)
        if lo.size == 0 or hi.size == 0:
            return -np.inf
        bg = self._built
        wl = widest(bg.indptr, bg.dst, bg.weight, lo)[0]
        wh = widest(bg.indptr, bg.dst, bg.weight, hi)[0]
        # By skew symmetry the best path from seed direction s to a low vertex
        # equals the best path from a low vertex into rev(s).
        a = np.maximum(wl[0::2], wl[1::2])
        b = np.maximum(wh[0::2], wh[1::2])
        val = np.minimum(np.minimum(a, b), self._contact_level)
        if seed_q is not None:
            val = val[seed_q]
        return float(val.max()) if val.size else -np.inf

    def spanning_path(self, axis=None) -> np.ndarray:
        """Contact rows of a widest low-wall -> high-wall path of ``axis`` (``None``: the best axis).

        Ordered from the low wall to the high wall; its smallest triplet
        linearity is r* (:meth:`threshold`). Empty when no path exists.
        """
        best, path = -np.inf, np.zeros(0, np.int64)
        for ax in self._axes(axis, "LinearityNetwork.spanning_path"):
            val, t, parent = self._path_search(ax)
            if parent is None or not np.isfinite(val) or val <= best:
                continue
            verts = [t]
            while parent[verts[-1]] >= 0:
                verts.append(int(parent[verts[-1]]))
            best = val
            path = self._built.rows[np.array(verts[::-1]) >> 1]
        return path

    # ---------------------------------------------------------------- seeds
    def seed_rows(self, seeds="random", *, seed_fraction: float = 0.1, seed=0) -> np.ndarray:
        """Contact rows of ``snapshot.contacts`` that a seed option selects.

        Parameters
        ----------
        seeds : {"random", "strong", "walls"} or array_like
            ``"random"``: ``round(seed_fraction * m)`` (at least one) of the
            network's ``m`` contacts, drawn without replacement with
            ``numpy.random.default_rng(seed)``, sorted; ``"strong"``:
            contacts with ``fn >=`` the mean ``fn`` of the network's contacts;
            ``"walls"``: contacts
            touching any wall; or explicit contacts: integer rows of
            ``snapshot.contacts``, a boolean mask over them, or a (k, 2)
            array of particle-id pairs (in any order within a pair).
            Explicit seeds keep their order. Floats are refused.
        seed_fraction : float
            In (0, 1]; used by ``"random"`` only.
        seed : int, numpy.random.SeedSequence or numpy.random.Generator
            Used by ``"random"`` only.

        Returns
        -------
        ndarray of int64
            Rows of ``snapshot.contacts``, every one a contact of this network.

        Raises
        ------
        ParameterError
            On an unknown option, a mask of the wrong length, or a seed that
            is not a contact of this network (wall-wall contacts never are).
        TypeError
            On float seeds.
        """
        return self.contact_rows[
            self._seed_positions(seeds, seed_fraction, seed, "LinearityNetwork.seed_rows")
        ]

    def _seed_positions(self, seeds, seed_fraction, seed, who: str) -> np.ndarray:
        """Positions (in ``contact_rows``) of the seed contacts; see :meth:`seed_rows`."""
        seeds = check_seeds(seeds, who)
        if isinstance(seeds, str):
            return self._named_seeds(seeds, seed_fraction, seed, who)
        if seeds.dtype == bool:
            m = self.snapshot.n_contacts
            if seeds.shape != (m,):
                raise bad(
                    "seeds",
                    who,
                    f"a boolean mask with one entry per contact ({m})",
                    f"shape {seeds.shape}",
                )
            rows = np.flatnonzero(seeds)
        elif seeds.ndim == 2:
            rows = self._pair_rows(seeds)
        else:
            rows = seeds.ravel()
        ok = (rows >= 0) & (rows < self._row_pos.size)
        pos = np.full(rows.size, -1, np.int64)
        pos[ok] = self._row_pos[rows[ok]]
        if (pos < 0).any():
            self._position_of_row(rows[pos < 0][0])  # raises, naming the row
        return pos

    def _named_seeds(self, name: str, seed_fraction, seed, who: str) -> np.ndarray:
        m = self.contact_rows.size
        if name == "random":
            fraction = check_fraction(seed_fraction, who)
            rng = np.random.default_rng(check_seed(seed, who))
            k = min(m, max(1, round(fraction * m))) if m else 0
            return np.sort(rng.choice(m, size=k, replace=False)).astype(np.int64)
        if name == "strong":
            fn = self.snapshot.contacts["fn"].to_numpy()[self.contact_rows]
            if fn.size and np.isnan(fn).all():
                raise DataError(
                    "The 'strong' seeds need normal forces, but this snapshot's contacts have none (fn is NaN)."
                )
            if fn.size == 0:
                return np.zeros(0, np.int64)
            return np.flatnonzero(fn >= np.nanmean(fn)).astype(np.int64)
        mk = np.zeros(m, bool)  # "walls"
        for lo, hi in self._wall_contact_masks.values():
            mk |= lo | hi
        return np.flatnonzero(mk).astype(np.int64)

    def _pair_rows(self, pairs: np.ndarray) -> np.ndarray:
        a = np.minimum(pairs[:, 0], pairs[:, 1])
        b = np.maximum(pairs[:, 0], pairs[:, 1])
        c = self.snapshot.contacts
        idx = pd.MultiIndex.from_arrays([c["i"].to_numpy(), c["j"].to_numpy()]).get_indexer(
            pd.MultiIndex.from_arrays([a, b])
        )
        if (idx < 0).any():
            missing = [
                (int(x), int(y)) for x, y in zip(a[idx < 0][:5], b[idx < 0][:5], strict=True)
            ]
            raise ParameterError(f"Seed pairs {missing} are not contacts of this snapshot.")
        return idx.astype(np.int64)

    # ------------------------------------------------------ cluster statistics
    def force_sums(
        self, r, seeds, forces, *, use=None, n_threads: int | None = None
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Cluster force sums of J force assignments on the same clusters (docs/definitions.md §8, §12).

        Clusters depend on the geometry alone, so the force-shuffled null of
        the mean cluster force needs no new search per shuffle: each seed's
        membership levels (the largest r at which a contact is in its
        cluster) are found once and every assignment is summed over them.

        Parameters
        ----------
        r : array_like of float
            Linearities in [0, 1].
        seeds : array_like of int
            Seed contacts, as rows of ``snapshot.contacts`` in this network.
        forces : array_like, shape (J, n_network_contacts)
            Normal force of each network contact (in :attr:`contact_rows`
            order) under each of J assignments, force units.
        use : array_like of bool, shape (n_seeds, J), optional
            Which seeds count for each assignment (default: all).
        n_threads : int, optional
            Threads sharing the seeds (``None`` or 1: one; -1: one per CPU).
            The seeds are summed in fixed blocks of
            ``contactnet.graph._membership.FORCE_BLOCK`` (1024) whose sums
            are added in block order, whatever runs them, so the result is
            the same bit for bit for every value (with more seeds than one
            block, it may differ in the last bits from one running sum over
            all the seeds).

        Returns
        -------
        dict
            ``"cluster"``: (sum over clusters of each cluster's mean force,
            number of clusters); ``"pooled"``: (sum of the forces over the
            clusters, sum of their sizes); ``"union"``: (sum of the forces of
            the distinct contacts of the union of the clusters, their
            number); each array of shape (J, len(r)).

        Notes
        -----
        One bucket search per seed, O(edges reached) each, without the giant
        component sharing of :meth:`sweep`, plus O(cluster size) per seed and
        assignment for the sums.
        """
        who = "LinearityNetwork.force_sums"
        r_grid = check_r_grid(r, who, negative=self.keep_nonpositive)
        n_threads = check_n_threads(n_threads, who)
        fnp = np.ascontiguousarray(np.atleast_2d(np.asarray(forces, dtype=np.float64)))
        if fnp.shape[1] != self.contact_rows.size:
            raise ParameterError(
                f"The 'forces' parameter of {who} must have one column per network "
                f"contact ({self.contact_rows.size}). Got shape {fnp.shape} instead."
            )
        pos = np.array(
            [self._position_of_row(q) for q in np.asarray(seeds, dtype=np.int64).ravel()], np.int64
        )
        J = fnp.shape[0]
        use = (
            np.ones((pos.size, J), bool)
            if use is None
            else np.asarray(use, dtype=bool).reshape(pos.size, J)
        )
        return force_sums(
            self._built, r_grid, pos, np.ascontiguousarray(use), fnp, n_threads=n_threads
        )

    def sweep(
        self,
        r,
        seeds="random",
        *,
        seed_fraction: float = 0.1,
        seed=0,
        share_giant: bool = True,
        per_seed: bool = True,
        axes=None,
        seed_block: int | None = None,
        n_threads: int | None = None,
        client=None,
    ) -> ClusterSweep | SweepSums:
        """The cluster of every seed at every linearity of ``r``, in one pass.

        The cluster of a seed contact at r is the union of the directed
        reachability from both directions of the seed along triplet edges
        with ``r_t >= r``, as undirected contacts (docs/definitions.md,
        "Cluster of a seed contact"). One bottleneck search per seed gives it
        at every r of the grid at once.

        Parameters
        ----------
        r : float or array_like of float
            Linearities (dimensionless), in [0, 1] ([-1, 1] with
            ``keep_nonpositive=True``); sorted and made unique.
        seeds, seed_fraction, seed
            The seed contacts, as for :meth:`seed_rows`.
        share_giant : bool
            Search once from the largest strongly connected component, and
            from each other large component just above its level, and share
            each one's reach among the seeds that enter it (exact, and much
            faster on large graphs; docs/percolation.md); ``False`` runs
            every seed's search in full, for checks and benchmarks.
        per_seed : bool
            ``True`` (default): keep every seed's cluster, a :class:`ClusterSweep`
            (memory O(seeds x len(r))); ``False``: only the per-r sums, as
            :meth:`accumulate` (``axes`` and ``seed_block`` apply then).
        axes, seed_block
            See :meth:`accumulate`; only with ``per_seed=False``.
        n_threads : int, optional
            Threads sharing the seeds: ``None`` or 1 (default) one, -1 one
            per CPU. Blocks of seeds run on a thread pool (the compiled
            kernel releases the GIL) and are put back in seed order, so
            the result is the same bit for bit for every value
            (docs/performance.md, "Seeds in parallel").
        client : dask.distributed.Client, optional
            Run the seeds as tasks on this Dask cluster instead: the
            prepared graph is scattered to every worker once and each task
            sweeps a contiguous chunk of seeds (``n_threads`` threads inside
            each task). Same numbers again, bit for bit. With
            ``per_seed=True`` the per-seed arrays come back to this
            process; with ``per_seed=False`` only the sums do.

        Returns
        -------
        ClusterSweep or SweepSums
            Per seed and r: ``is_cluster``, ``size``, ``n_particles``,
            ``fn_sum``, ``rg``, ``span``; per r the union of all the seeds'
            clusters. With ``per_seed=False`` the :class:`SweepSums` of
            :meth:`accumulate`.

        Examples
        --------
        >>> import contactnet as cn
        >>> net = cn.LinearityNetwork(cn.datasets.load("lattice-2d")[0])
        >>> sw = net.sweep([0.0, 0.5, 1.0], seeds="random", seed_fraction=0.2, seed=1)
        >>> sw.size.shape == (sw.n_seeds, 3)
        True
        """
        who = "LinearityNetwork.sweep"
        if not per_seed:
            return self._accumulate(
                r,
                seeds,
                seed_fraction,
                seed,
                share_giant,
                axes,
                seed_block,
                who,
                n_threads,
                client,
            )
        if axes is not None or seed_block is not None:
            raise ParameterError(
                f"The 'axes' and 'seed_block' parameters of {who} apply only with "
                "per_seed=False (use LinearityNetwork.accumulate)."
            )
        r_grid = self._check_r(r, who, grid=True)
        n_threads = check_n_threads(n_threads, who)
        client = check_client(client, who)
        return run_sweep(
            self.snapshot,
            self._built,
            self._wallbits,
            r_grid,
            self._seed_positions(seeds, seed_fraction, seed, who),
            share_giant=bool(share_giant),
            n_threads=n_threads,
            client=client,
        )

    def accumulate(
        self,
        r,
        seeds="random",
        *,
        seed_fraction: float = 0.1,
        seed=0,
        axes=None,
        share_giant: bool = True,
        seed_block: int | None = None,
        n_threads: int | None = None,
        client=None,
    ) -> SweepSums:
        """The per-r sums of :meth:`sweep` over the seeds' clusters, without per-seed arrays.

        The seeds run in blocks of ``seed_block`` and each block is folded
        into the sums, so memory is O(edges + contacts + particles +
        seed_block x len(r)) instead of O(seeds x len(r)); the numbers equal
        ``sweep(...).sums(axes)`` bit for bit. This is what
        :func:`contactnet.percolation` and :func:`contactnet.mean_force` use.

        Parameters
        ----------
        r, seeds, seed_fraction, seed, share_giant
            As in :meth:`sweep`.
        axes : int, str, sequence of them, or None
            Axes whose spanning counts (``n_clusters``, ``sum_s``, ... are
            over the clusters spanning none of them); ``None``: any axis
            (periodic axes never span).
        seed_block : int, optional
            Seeds per block (default ``contactnet.graph._sweep.SEED_BLOCK``,
            2048, and smaller blocks, about a quarter of each thread's share
            and at least 64, with ``n_threads > 1`` or a ``client``); the
            result does not depend on it.
        n_threads : int, optional
            Threads sharing the seeds (``None`` or 1: one; -1: one per
            CPU): the blocks run on a thread pool, each thread with its own
            union levels (merged by maximum), and are folded into the sums
            in block order in this thread, so the result is the same bit
            for bit for every value; memory grows by about ``2 x n_threads``
            blocks (docs/performance.md, "Seeds in parallel").
        client : dask.distributed.Client, optional
            Run the seeds as tasks on this Dask cluster (one huge
            configuration): the prepared graph is scattered to every worker
            once, each task sweeps a contiguous chunk of seeds (``n_threads``
            threads inside it), and a chain of small tasks folds the chunks
            in seed order; only the sums travel back. Same numbers, bit for
            bit.

        Returns
        -------
        SweepSums

        Examples
        --------
        >>> import contactnet as cn
        >>> net = cn.LinearityNetwork(cn.datasets.load("lattice-2d")[0])
        >>> acc = net.accumulate([0.0, 0.5, 1.0], seeds="random", seed_fraction=0.2, seed=1)
        >>> sw = net.sweep([0.0, 0.5, 1.0], seeds="random", seed_fraction=0.2, seed=1)
        >>> bool((acc.sum_s == sw.sums().sum_s).all())
        True
        """
        return self._accumulate(
            r,
            seeds,
            seed_fraction,
            seed,
            share_giant,
            axes,
            seed_block,
            "LinearityNetwork.accumulate",
            n_threads,
            client,
        )

    def _accumulate(
        self,
        r,
        seeds,
        seed_fraction,
        seed,
        share_giant,
        axes,
        seed_block,
        who,
        n_threads=None,
        client=None,
    ) -> SweepSums:
        r_grid = self._check_r(r, who, grid=True)
        n_threads = check_n_threads(n_threads, who)
        client = check_client(client, who)
        if seed_block is not None and (
            isinstance(seed_block, bool)
            or not isinstance(seed_block, int | np.integer)
            or seed_block < 1
        ):
            raise ParameterError(
                f"The 'seed_block' parameter of {who} must be an int >= 1 or None. "
                f"Got {seed_block!r} instead."
            )
        sel = span_axes(axes, self.snapshot.dim, who)
        return run_accumulate(
            self.snapshot,
            self._built,
            self._wallbits,
            r_grid,
            self._seed_positions(seeds, seed_fraction, seed, who),
            sel,
            share_giant=bool(share_giant),
            block=None if seed_block is None else int(seed_block),
            n_threads=n_threads,
            client=client,
        )

    def clusters(
        self, r: float, seeds="random", *, seed_fraction: float = 0.1, seed=0
    ) -> pd.DataFrame:
        """The clusters of the chosen seeds at linearity ``r`` (docs/definitions.md §4, §5, §7).

        Parameters
        ----------
        r : float
            Linearity: triplets with ``r_t >= r`` are kept; in [0, 1] ([-1, 1]
            with ``keep_nonpositive=True``).
        seeds : {"random", "strong", "walls"} or array_like
            ``"random"``: a fraction ``seed_fraction`` of the network's
            contacts drawn with ``numpy.random.default_rng(seed)``;
            ``"strong"``: contacts with ``fn >=`` the mean ``fn`` of the
            network's contacts; ``"walls"``: contacts touching any wall; or
            explicit contact rows of ``snapshot.contacts``, a boolean mask
            over them, or a (k, 2) array of particle-id pairs (see
            :meth:`seed_rows`).

        Returns
        -------
        pandas.DataFrame
            One row per seed that is a cluster (it has a kept triplet):
            ``seed_row``, ``seed_i``, ``seed_j``, ``size`` (unique contacts),
            ``n_particles``, ``spans_x/y/z`` (bool; a contact touching the
            low and one touching the high wall), ``rg`` (radius of gyration
            of the cluster's particles, length unit, positions unwrapped along
            the cluster), ``fn_mean`` (mean fn over its contacts, NaN without
            forces). Members: :meth:`cluster_members`; every r at once:
            :meth:`sweep`.
        """
        who = "LinearityNetwork.clusters"
        r = self._check_r(r, who)
        sw = run_sweep(
            self.snapshot,
            self._built,
            self._wallbits,
            np.array([r]),
            self._seed_positions(seeds, seed_fraction, seed, who),
        )
        ok = sw.is_cluster[:, 0]
        rows = sw.seed_rows[ok]
        c = self.snapshot.contacts
        out = {
            "seed_row": rows,
            "seed_i": c["i"].to_numpy()[rows],
            "seed_j": c["j"].to_numpy()[rows],
            "size": sw.size[ok, 0],
            "n_particles": sw.n_particles[ok, 0],
        }
        for a in range(3):
            out[f"spans_{AXES[a]}"] = (
                sw.span[ok, 0, a] if a < sw.dim else np.zeros(rows.size, bool)
            )
        out["rg"] = sw.rg[ok, 0]
        out["fn_mean"] = sw.fn_mean[ok, 0]
        return pd.DataFrame(out)

    def __repr__(self) -> str:
        return f"<LinearityNetwork contacts={self.contact_rows.size} vertices={self.n_vertices} edges={self.n_edges}>"
