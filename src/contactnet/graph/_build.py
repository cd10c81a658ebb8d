"""Vectorised construction of the directed contact (linearity) graph.

Vertex map (docs/definitions.md §1): the network keeps the contacts ``rows`` of
``snapshot.contacts`` (sorted); the ``q``-th kept contact gives vertex ``2q``
(``i -> j``) and vertex ``2q + 1`` (``j -> i``), so the reverse of vertex
``v`` is ``v ^ 1`` and its contact is ``v >> 1``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

__all__ = ["BuiltGraph", "build_arrays"]

#: Candidate triplets per chunk of :func:`build_arrays`.
BUILD_CHUNK = 1 << 22


@dataclass
class BuiltGraph:
    """Plain arrays of the directed contact graph (CSR by source vertex).

    Attributes
    ----------
    rows : int64 (n_contacts_kept,)
        Rows of ``snapshot.contacts`` that are vertices (two each).
    tail, head : int64 (n_vertices,)
        Particle-table rows of the tail and head of each directed contact.
    disp : float64 (n_vertices, dim)
        Minimum-image separation ``x_head - x_tail``.
    indptr, dst, weight : CSR arrays
        Out-edges of vertex ``v`` are ``dst[indptr[v]:indptr[v+1]]`` with
        triplet linearity ``weight`` (``r_t = n(a->b) . n(b->c)``).
    """

    rows: np.ndarray
    tail: np.ndarray
    head: np.ndarray
    disp: np.ndarray
    indptr: np.ndarray
    dst: np.ndarray
    weight: np.ndarray

    @property
    def n_vertices(self) -> int:
        return int(self.tail.size)

    @property
    def src(self) -> np.ndarray:
        """Source vertex of every edge (expanded from ``indptr``)."""
        return np.repeat(np.arange(self.n_vertices, dtype=np.int64), np.diff(self.indptr))


def build_arrays(snapshot, rows: np.ndarray, *, keep_nonpositive: bool = False) -> BuiltGraph:
    """Build the triplet edges of the contacts ``rows`` of ``snapshot``.

    For directed contacts ``a -> b`` and ``b -> c`` with ``c != a`` there is an
    edge ``a->b => b->c`` of weight ``n(a->b) . n(b->c)``. Edges with weight
    ``< 0`` are dropped unless ``keep_nonpositive`` (they never matter for
    ``r >= 0``); weight-0 edges are kept so that ``r = 0`` is exact under the
    inclusive rule ``r_t >= r`` (square lattices have exact right angles). Fully vectorised: the
    out-contacts of every particle are found through a CSR index by tail
    particle, and each directed contact is paired with every out-contact of
    its head in one ``np.repeat``. The weights are computed from the unit
    normals ``n(tail -> head)`` (minimum image), which are not kept.
    """
    dim = snapshot.dim
    rows = np.asarray(rows, dtype=np.int64)
    m = rows.size
    ci_all, cj_all = snapshot.contact_index()
    ci, cj = ci_all[rows], cj_all[rows]
    n = snapshot.normals[rows]
    x = snapshot.positions
    d = snapshot.box.minimum_image(x[cj] - x[ci]) if m else np.zeros((0, dim))

    nv = 2 * m
    tail = np.empty(nv, np.int64)
    head = np.empty(nv, np.int64)
    tail[0::2], tail[1::2] = ci, cj
    head[0::2], head[1::2] = cj, ci
    direction = np.empty((nv, dim))
    direction[0::2], direction[1::2] = n, -n
    disp = np.empty((nv, dim))
    disp[0::2], disp[1::2] = d, -d
    del ci, cj, n, d

    n_part = snapshot.n_particles
    # Out-contacts grouped by tail particle.
    out_sorted = np.argsort(tail, kind="stable").astype(np.int64)
    out_ptr = np.zeros(n_part + 1, np.int64)
    np.cumsum(np.bincount(tail, minlength=n_part), out=out_ptr[1:])

    cnt = (
        out_ptr[head + 1] - out_ptr[head]
    )  # candidates of each vertex: all out-contacts of its head
    # In chunks of about BUILD_CHUNK candidates, so that the temporaries (a few
    # int64 and (candidates, dim) float arrays) stay bounded on million-contact
    # frames; each chunk's edges are those of the whole, in the same order. Only
    # the kept edges' dst and weight are held (the source vertex is implied by the
    # CSR order, its out-degree counted per chunk), and each is joined separately,
    # so the peak is 24 bytes per edge rather than twice (src, dst, weight).
    ends = np.cumsum(cnt)
    cuts = np.searchsorted(ends, np.arange(BUILD_CHUNK, int(ends[-1]) if nv else 0, BUILD_CHUNK))
    bounds = np.unique(np.concatenate([[0], cuts + 1, [nv]])) if nv else np.array([0])
    del ends, cuts
    degree = np.zeros(nv, np.int64)
    dsts, weights = [], []
    for v0, v1 in itertools.pairwise(bounds.tolist()):
        c = cnt[v0:v1]
        total = int(c.sum())
        src = np.repeat(np.arange(v0, v1, dtype=np.int64), c)
        start = np.repeat(out_ptr[head[v0:v1]] - (np.cumsum(c) - c), c)
        dst = out_sorted[np.arange(total, dtype=np.int64) + start]
        del start
        keep = dst != (src ^ 1)  # c != a: not straight back along the same contact
        src, dst = src[keep], dst[keep]
        w = np.einsum("ij,ij->i", direction[src], direction[dst])
        if not keep_nonpositive:
            pos = w >= 0
            src, dst, w = src[pos], dst[pos], w[pos]
        degree[v0:v1] = np.bincount(src - v0, minlength=v1 - v0)
        dsts.append(dst)
        weights.append(w)
    del direction, cnt, out_sorted, out_ptr
    dst = np.concatenate(dsts) if dsts else np.zeros(0, np.int64)
    del dsts
    w = np.concatenate(weights) if weights else np.zeros(0)
    del weights
    indptr = np.zeros(nv + 1, np.int64)
    np.cumsum(degree, out=indptr[1:])
    return BuiltGraph(rows, tail, head, disp, indptr, dst, w)
