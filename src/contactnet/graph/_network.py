"""LinearityNetwork: the directed contact graph of one snapshot."""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from ._build import build_arrays
from ._kernels import bucket_maximin, bucket_maximin_unwrap, cluster_levels, reach, widest

__all__ = ["LinearityNetwork"]

_log = logging.getLogger(__name__)
_AXES = "xyz"
#: Smallest strongly connected component worth sharing across seeds (also
#: at least 1 % of the vertices). Tests lower it to exercise the shortcut on
#: small graphs.
GIANT_MIN_VERTICES = 64
GIANT_MIN_FRACTION = 0.01
GIANT_CLIMB = True


def _axis_index(axis, dim: int) -> int:
    if isinstance(axis, str):
        if axis not in _AXES[:dim]:
            raise ValueError(f"The 'axis' parameter must be one of {list(_AXES[:dim])} or 0..{dim - 1}. Got {axis!r} instead.")
        return _AXES.index(axis)
    ax = int(axis)
    if not 0 <= ax < dim:
        raise ValueError(f"The 'axis' parameter must be one of {list(_AXES[:dim])} or 0..{dim - 1}. Got {axis!r} instead.")
    return ax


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
    >>> from contactnet.graph import LinearityNetwork
    >>> net = LinearityNetwork(cn.datasets.load("lattice-2d")[0])
    >>> net.n_vertices == 2 * len(net.contact_rows)
    True
    """

    def __init__(self, snapshot, *, contacts=None, keep_nonpositive: bool = False):
        self.snapshot = snapshot
        self.keep_nonpositive = bool(keep_nonpositive)
        m = snapshot.n_contacts
        mask = np.ones(m, bool)
        if contacts is not None:
            sel = np.asarray(contacts)
            if sel.dtype == bool:
                if sel.shape != (m,):
                    raise ValueError(f"The 'contacts' mask must have one entry per contact ({m}). Got shape {sel.shape} instead.")
                mask = sel.copy()
            else:
                sel = sel.astype(np.int64).ravel()
                if sel.size and (sel.min() < 0 or sel.max() >= m):
                    raise ValueError(f"The 'contacts' rows must be in [0, {m}). Got values outside that range.")
                mask = np.zeros(m, bool)
                mask[sel] = True
        mask &= snapshot.network_mask()
        rows = np.flatnonzero(mask)
        self._built = build_arrays(snapshot, rows, keep_nonpositive=self.keep_nonpositive)
        ids = snapshot.particles["id"].to_numpy()
        self.contact_rows = rows
        self.vertex_contact = np.repeat(rows, 2)
        self.vertex_tail = ids[self._built.tail]
        self.vertex_head = ids[self._built.head]
        self._graph = None
        self._row_pos = np.full(m, -1, np.int64)
        self._row_pos[rows] = np.arange(rows.size)
        self._init_walls()
        bg = self._built
        vmax = np.full(self.n_vertices, -np.inf)
        if bg.weight.size:
            np.maximum.at(vmax, bg.src, bg.weight)
        #: best out-edge weight of either direction of each kept contact: the
        #: seed is a cluster at r exactly when r <= this.
        self._contact_level = np.maximum(vmax[0::2], vmax[1::2]) if rows.size else np.zeros(0)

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
            raise ValueError(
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
        for ax, (lo_ids, hi_ids) in snap.wall_sides().items():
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
        ax = _axis_index(axis, self.snapshot.dim)
        if ax not in self._wall_contact_masks:
            e = np.zeros(0, np.int64)
            return e, e
        out = []
        for mk in self._wall_contact_masks[ax]:
            q = np.flatnonzero(mk)
            out.append(np.sort(np.concatenate([2 * q, 2 * q + 1])))
        return out[0], out[1]

    def _axes(self, axis) -> list[int]:
        if axis is None:
            return sorted(self._wall_contact_masks)
        return [_axis_index(axis, self.snapshot.dim)]

    def _check_r(self, r) -> None:
        r = np.asarray(r, dtype=np.float64)
        if r.size and not np.all(np.isfinite(r)):
            raise ValueError("The linearity values 'r' must be finite.")
        if r.size and not self.keep_nonpositive and r.min() < 0:
            raise ValueError(
                f"Linearity r < 0 needs LinearityNetwork(..., keep_nonpositive=True) (edges with r_t < 0 are dropped). Got r = {r.min()!r}."
            )

    # ------------------------------------------------------------- subnetwork
    def subnetwork_contacts(self, r: float) -> np.ndarray:
        """Rows of ``snapshot.contacts`` in at least one triplet with ``r_t >= r`` (docs/definitions.md §3)."""
        self._check_r(r)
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
        self._check_r(r)
        q = self._position_of_row(seed_row)
        if not self._contact_level[q] >= r:
            return np.zeros(0, np.int64)
        bg = self._built
        vis = reach(bg.indptr, bg.dst, bg.weight, np.array([2 * q, 2 * q + 1], np.int64), float(r))
        return bg.rows[np.unique(vis >> 1)]

    # ------------------------------------------------------------- thresholds
    def _path_search(self, ax: int):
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
            ``seeds``, given as contact rows) spans: one widest-path search
            from each wall, combined per contact. Always ``>=`` the path
            value (a "Y" from the bulk spans without a wall-to-wall path).
            P(r) uses ``"path"`` (the paper's wall-seeded subgraphs).

        Returns
        -------
        float
            r* (dimensionless); ``-inf`` when no spanning cluster exists at
            any r (no walls on the axis, or no connection).
        """
        if criterion not in ("path", "cluster"):
            raise ValueError(f"The 'criterion' parameter of threshold must be 'path' or 'cluster'. Got {criterion!r} instead.")
        best = -np.inf
        for ax in self._axes(axis):
            if criterion == "path":
                v = self._path_search(ax)[0]
            else:
                v = self._cluster_threshold(ax, seeds)
            best = max(best, v)
        return float(best)

    def thresholds(self, criterion: str = "path") -> dict[int, float]:
        """``{axis: r*}`` for every non-periodic axis (see :meth:`threshold`)."""
        return {ax: self.threshold(ax, criterion) for ax in sorted(self._wall_contact_masks)}

    def _cluster_threshold(self, ax: int, seeds=None) -> float:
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
        if seeds is not None:
            q = self._seed_positions(seeds)
            val = val[q]
        return float(val.max()) if val.size else -np.inf

    def spanning_path(self, axis=None) -> np.ndarray:
        """Contact rows of a widest low-wall -> high-wall path of ``axis`` (``None``: the best axis).

        Ordered from the low wall to the high wall; its smallest triplet
        linearity is r* (:meth:`threshold`). Empty when no path exists.
        """
        best, path = -np.inf, np.zeros(0, np.int64)
        for ax in self._axes(axis):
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
    def _seed_positions(self, seeds, seed_fraction=0.1, seed=0, fn_threshold=None) -> np.ndarray:
        """Positions (in ``contact_rows``) of the seed contacts."""
        m = self.contact_rows.size
        if isinstance(seeds, str):
            if seeds == "random":
                if not 0 < seed_fraction <= 1:
                    raise ValueError(f"The 'seed_fraction' parameter must be in (0, 1]. Got {seed_fraction!r} instead.")
                rng = np.random.default_rng(seed)
                k = min(m, max(1, round(seed_fraction * m))) if m else 0
                return np.sort(rng.choice(m, size=k, replace=False)).astype(np.int64)
            if seeds == "strong":
                fn = self.snapshot.contacts["fn"].to_numpy()[self.contact_rows]
                if fn.size and np.isnan(fn).all():
                    raise ValueError("The 'strong' seeds need normal forces, but this snapshot's contacts have none (fn is NaN).")
                if fn.size == 0:
                    return np.zeros(0, np.int64)
                thr = np.nanmean(fn) if fn_threshold is None else fn_threshold
                return np.flatnonzero(fn >= thr).astype(np.int64)
            if seeds == "walls":
                mk = np.zeros(m, bool)
                for lo, hi in self._wall_contact_masks.values():
                    mk |= lo | hi
                return np.flatnonzero(mk).astype(np.int64)
            raise ValueError(f"The 'seeds' parameter must be 'random', 'strong', 'walls' or an array of contact rows or (i, j) pairs. Got {seeds!r} instead.")
        arr = np.asarray(seeds)
        if arr.ndim == 2:
            if arr.shape[1] != 2:
                raise ValueError(f"Seed pairs must have shape (k, 2). Got {arr.shape} instead.")
            a = np.minimum(arr[:, 0], arr[:, 1]).astype(np.int64)
            b = np.maximum(arr[:, 0], arr[:, 1]).astype(np.int64)
            c = self.snapshot.contacts
            idx = pd.MultiIndex.from_arrays([c["i"].to_numpy(), c["j"].to_numpy()]).get_indexer(
                pd.MultiIndex.from_arrays([a, b]))
            if (idx < 0).any():
                bad = [(int(x), int(y)) for x, y in zip(a[idx < 0][:5], b[idx < 0][:5], strict=True)]
                raise ValueError(f"Seed pairs {bad} are not contacts of this snapshot.")
            arr = idx
        rows = arr.astype(np.int64).ravel()
        return np.array([self._position_of_row(r) for r in rows], dtype=np.int64) if rows.size else rows

    # ------------------------------------------------------ cluster statistics
    def _giant_root(self, indptr, dst, lev, K):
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

        nv = self.n_vertices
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

    def _level_stats(self, r_grid, seed_q, *, giant: bool | None = None) -> dict:
        """Per-seed cluster statistics at every r of ``r_grid`` (ascending, unique).

        Returns a dict of arrays of shape (n_seeds, K) (``size``, ``n_particles``,
        ``fn_sum``, ``rg``, ``is_cluster``), ``span`` (n_seeds, K, dim) bools, and
        per r ``union_contacts``/``union_fn``/``union_particles`` for the
        union of all the seeds' clusters.
        """
        snap = self.snapshot
        bg = self._built
        r_grid = np.asarray(r_grid, dtype=np.float64)
        self._check_r(r_grid)
        K = r_grid.size
        dim = snap.dim
        nv = self.n_vertices
        n_part = snap.n_particles
        seed_q = np.asarray(seed_q, dtype=np.int64)
        S = seed_q.size
        lev_all = np.searchsorted(r_grid, bg.weight, side="right").astype(np.int32)
        keep = lev_all > 0
        indptr = np.zeros(nv + 1, np.int64)
        np.cumsum(np.bincount(bg.src[keep], minlength=nv), out=indptr[1:])
        dst = bg.dst[keep]
        lev = lev_all[keep]
        centre = snap.box.lo + snap.box.lengths / 2
        pos = snap.positions - centre
        # With periodic axes positions are unwrapped along the search trees.
        unwrap = bool(snap.box.periodic.any())
        use_giant = True if giant is None else bool(giant)
        fn_all = snap.contacts["fn"].to_numpy(dtype=np.float64)
        fn = fn_all[bg.rows]
        z = self._giant_root(indptr, dst, lev, K) if (use_giant and S > 0) else -1
        use_giant = z >= 0
        m = bg.rows.size
        ppos_z = pos
        upz = None
        if use_giant:
            if unwrap:
                fz, upz = bucket_maximin_unwrap(indptr, dst, lev, K, z, bg.head, bg.disp, pos)
                # Each particle of z's reach placed from its best vertex (head or
                # tail), i.e. along z's tree inside the reach at that level.
                vz = np.flatnonzero(fz > 0)
                cp = np.concatenate([bg.head[vz], bg.tail[vz]])
                cl = np.concatenate([fz[vz], fz[vz]])
                cx = np.concatenate([upz[vz], upz[vz] - bg.disp[vz]])
                order = np.lexsort((-cl, cp))
                first = order[np.r_[True, cp[order][1:] != cp[order][:-1]]] if order.size else order
                ppos_z = pos.copy()
                ppos_z[cp[first]] = cx[first]
            else:
                fz = bucket_maximin(indptr, dst, lev, K, np.array([z], np.int64))
            fzr = bucket_maximin(indptr, dst, lev, K, np.array([z ^ 1], np.int64))
            glevel = np.minimum(fz, fzr[np.arange(nv) ^ 1]).astype(np.int32)
            rc = np.maximum(fz[0::2], fz[1::2]).astype(np.int32)
            pr = np.zeros(n_part, np.int32)
            np.maximum.at(pr, bg.tail[0::2], rc)
            np.maximum.at(pr, bg.head[0::2], rc)
        else:
            fz = np.zeros(nv, np.int32)
            glevel = fz
            rc = np.zeros(m, np.int32)
            pr = np.zeros(n_part, np.int32)

        out_size = np.zeros((S, K + 1), np.int64)
        out_np = np.zeros((S, K + 1), np.int64)
        out_fn = np.zeros((S, K + 1))
        out_sx = np.zeros((S, K + 1, dim))
        out_sxx = np.zeros((S, K + 1))
        out_span = np.zeros((S, 2 * dim), np.int32)
        seedlev = np.zeros(S, np.int32)
        hit = np.zeros(S, np.int32)
        hitv = np.zeros(S, np.int64)
        hitpos = np.zeros((S, dim))
        cmax = np.zeros(m, np.int32)
        pmax = np.zeros(n_part, np.int32)
        fn_k = np.where(np.isnan(fn), 0.0, fn)
        if S:
            cluster_levels(indptr, dst, lev, K, seed_q, bg.head, bg.disp, pos, unwrap,
                           fn_k, self._wallbits, dim, fz, glevel, rc, pr, use_giant,
                           out_size, out_np, out_fn, out_sx, out_sxx, out_span, seedlev,
                           hit, hitv, hitpos, cmax, pmax)
        ks = np.arange(K + 1)
        if use_giant:
            # Totals of the shared reach of z at each level (suffix sums over levels).
            def suffix(levels, weights=None):
                h = np.bincount(levels, weights=weights, minlength=K + 1)
                return np.cumsum(h[::-1])[::-1]

            R_size = suffix(rc)
            R_fn = suffix(rc, fn_k)
            R_np = suffix(pr)
            R_sx = np.stack([suffix(pr, ppos_z[:, a]) for a in range(dim)], axis=1)
            R_sxx = suffix(pr, (ppos_z**2).sum(axis=1))
            inR = ks[None, :] <= hit[:, None]  # (S, K+1): the seed holds z's reach
            out_size += inR * R_size[None, :].astype(np.int64)
            out_np += inR * R_np[None, :].astype(np.int64)
            out_fn += inR * R_fn[None, :]
            if upz is None:
                out_sx += inR[:, :, None] * R_sx[None, :, :]
                out_sxx += inR * R_sxx[None, :]
            else:
                # Shift z's frame onto the seed's at the vertex where they met
                # (exact whenever the cluster does not wrap around the box).
                shift = np.where(hit[:, None] > 0, hitpos - upz[hitv], 0.0)  # (S, dim)
                sx = R_sx[None, :, :] + R_np[None, :, None] * shift[:, None, :]
                sxx = (R_sxx[None, :] + 2 * np.einsum("kd,sd->sk", R_sx, shift)
                       + R_np[None, :] * (shift**2).sum(axis=1)[:, None])
                out_sx += inR[:, :, None] * sx
                out_sxx += inR * sxx
            H = int(hit.max()) if S else 0
            cmax = np.maximum(cmax, np.minimum(H, rc))
            pmax = np.maximum(pmax, np.minimum(H, pr))
            for a in range(dim):
                for side in (0, 1):
                    mk = (self._wallbits >> (2 * a + side)) & 1 == 1
                    rl = int(rc[mk].max()) if mk.any() else 0
                    out_span[:, 2 * a + side] = np.maximum(out_span[:, 2 * a + side], np.minimum(hit, rl))
        span_lev = np.minimum(out_span[:, 0::2], out_span[:, 1::2])  # (S, dim)
        is_cluster = ks[None, 1:] <= seedlev[:, None]
        n = np.maximum(out_np[:, 1:], 1)
        mean = out_sx[:, 1:, :] / n[:, :, None]
        rg2 = out_sxx[:, 1:] / n - (mean**2).sum(axis=2)
        rg = np.sqrt(np.maximum(rg2, 0.0))
        size = out_size[:, 1:] * is_cluster
        with np.errstate(invalid="ignore", divide="ignore"):
            fn_mean = np.where(is_cluster, out_fn[:, 1:] / np.maximum(size, 1), np.nan)
        if np.isnan(fn).all() and fn.size:
            fn_mean[:] = np.nan
        span = (ks[None, 1:, None] <= span_lev[:, None, :]) & is_cluster[:, :, None]
        # Union of all seeds' clusters per level.
        cnt_c = np.bincount(cmax, minlength=K + 1)
        union_contacts = np.cumsum(cnt_c[::-1])[::-1][1:]
        union_fn = np.cumsum(np.bincount(cmax, weights=fn, minlength=K + 1)[::-1])[::-1][1:]
        union_particles = np.cumsum(np.bincount(pmax, minlength=K + 1)[::-1])[::-1][1:]
        return {
            "size": size,
            "n_particles": out_np[:, 1:] * is_cluster,
            "fn_sum": out_fn[:, 1:],
            "fn_mean": fn_mean,
            "rg": np.where(is_cluster, rg, np.nan),
            "is_cluster": is_cluster,
            "span": span,
            "union_contacts": union_contacts,
            "union_fn": union_fn,
            "union_particles": union_particles,
            "giant_root": z,
        }

    def clusters(self, r: float, seeds="random", *, seed_fraction: float = 0.1, seed=0) -> pd.DataFrame:
        """The clusters of the chosen seeds at linearity ``r`` (docs/definitions.md §4, §5, §7).

        Parameters
        ----------
        r : float
            Linearity: triplets with ``r_t >= r`` are kept.
        seeds : {"random", "strong", "walls"} or array_like
            ``"random"``: a fraction ``seed_fraction`` of the network's
            contacts drawn with ``numpy.random.default_rng(seed)``;
            ``"strong"``: contacts with ``fn >=`` the mean ``fn`` of the
            network's contacts; ``"walls"``: contacts touching any wall; or
            explicit contact rows of ``snapshot.contacts``, or a (k, 2) array
            of particle-id pairs.

        Returns
        -------
        pandas.DataFrame
            One row per seed that is a cluster (it has a kept triplet):
            ``seed_row``, ``seed_i``, ``seed_j``, ``size`` (unique contacts),
            ``n_particles``, ``spans_x/y/z`` (bool; a contact touching the
            low and one touching the high wall), ``rg`` (radius of gyration
            of the cluster's particles, length unit, positions unwrapped along
            the cluster), ``fn_mean`` (mean fn over its contacts, NaN without
            forces). Members: :meth:`cluster_members`.
        """
        q = self._seed_positions(seeds, seed_fraction, seed)
        st = self._level_stats(np.array([float(r)]), q)
        ok = st["is_cluster"][:, 0]
        rows = self.contact_rows[q]
        c = self.snapshot.contacts
        dim = self.snapshot.dim
        out = {
            "seed_row": rows[ok],
            "seed_i": c["i"].to_numpy()[rows[ok]],
            "seed_j": c["j"].to_numpy()[rows[ok]],
            "size": st["size"][ok, 0],
            "n_particles": st["n_particles"][ok, 0],
        }
        for a in range(3):
            out[f"spans_{_AXES[a]}"] = st["span"][ok, 0, a] if a < dim else np.zeros(int(ok.sum()), bool)
        out["rg"] = st["rg"][ok, 0]
        out["fn_mean"] = st["fn_mean"][ok, 0]
        return pd.DataFrame(out)

    def __repr__(self) -> str:
        return f"<LinearityNetwork contacts={self.contact_rows.size} vertices={self.n_vertices} edges={self.n_edges}>"
