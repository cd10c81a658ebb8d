"""Contacts from particle overlaps, for position-only data (docs/positions-only.md).

A DEM trajectory without a contact dump, a packing from an experiment or an
MDAnalysis universe has positions and radii but no contact list. Linearity
percolation is purely geometric, so the overlaps of the particles are enough:
:func:`find_contacts` builds the canonical contacts table from them, with the
forces unknown (NaN).
"""

from __future__ import annotations

import itertools
import numbers

import numpy as np

from .._args import bad
from ..errors import DataError
from ._box import Box
from ._snapshot import Snapshot, _canonical_contacts

__all__ = ["find_contacts"]


def find_contacts(snapshot: Snapshot, tolerance: float = 0.0) -> Snapshot:
    """The snapshot with its contacts built from the overlaps of its particles.

    Two particles are in contact when ``|x_i - x_j| < r_i + r_j + tolerance``,
    the distance taken through the minimum image along the periodic axes. With
    the default ``tolerance = 0`` a contact is an overlap, the rule the engine
    readers apply to neighbour rows (``dist < r_i + r_j``): discs exactly at
    ``d = r_i + r_j`` do not touch.

    Parameters
    ----------
    snapshot : Snapshot
        Positions, radii and walls are used; its contacts, if any, are replaced.
    tolerance : float
        Extra gap, in length units, still counted as a contact (>= 0). Useful
        for experimental packings or positions written with few digits.

    Returns
    -------
    Snapshot
        Same particles, box, frame, time and source; contacts ``i < j`` with
        the unit normal from i to j through the minimum image,
        ``overlap = r_i + r_j - d`` (negative within the tolerance gap),
        contact point ``x_i + (r_i - overlap/2) n`` (midway through the
        overlap) in ``cx cy cz``, and ``fn = ft = NaN`` (unknown). Wall-wall
        pairs are kept, as in the engine tables; the network ignores them
        (:meth:`Snapshot.network_mask`).

    Raises
    ------
    ParameterError
        When ``tolerance`` is negative or not finite.
    DataError
        When the largest contact distance ``2 max(r) + tolerance`` reaches half
        the width of the box along a periodic axis (the minimum image would be
        ambiguous).
    ValidationError
        When two particles have the same position (their normal is undefined).

    Notes
    -----
    Candidate pairs within ``2 max(r) + tolerance`` come from
    ``scipy.spatial.cKDTree.query_pairs`` (``boxsize`` for the periodic axes of
    an orthogonal box; for a periodic triclinic box, the tree of the
    particles is queried against images of the particles near the faces,
    shifted by the box vectors); each is then kept by its own radii.

    Examples
    --------
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lammps-compress-2d")[0]
    >>> g = cn.find_contacts(s)
    >>> g.has_forces, bool((g.contacts["overlap"] > 0).all())
    (False, True)
    """
    if not isinstance(snapshot, Snapshot):
        raise bad(
            "snapshot",
            "find_contacts",
            "a contactnet.Snapshot",
            type(snapshot).__name__,
            cls=TypeError,
        )
    tol = _check_tolerance(tolerance, "find_contacts")
    box = snapshot.box
    x = snapshot.positions
    r = snapshot.particles["radius"].to_numpy(dtype=np.float64)
    ids = snapshot.particles["id"].to_numpy()
    cutoff = 2.0 * float(r.max()) + tol if r.size else 0.0
    pairs = candidate_pairs(x, box, cutoff) if r.size > 1 else np.zeros((0, 2), np.int64)
    a, b = pairs[:, 0], pairs[:, 1]
    d = box.minimum_image(x[b] - x[a])
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    touch = dist < r[a] + r[b] + tol
    a, b, dist = a[touch], b[touch], dist[touch]
    cons = {
        "i": ids[a],
        "j": ids[b],
        "overlap": r[a] + r[b] - dist,
        "fn": np.full(a.size, np.nan),
        "ft": np.full(a.size, np.nan),
    }
    table = _canonical_contacts(cons, snapshot.particles, box, snapshot.frame, check_normals=False)
    out = Snapshot(
        snapshot.particles, table, box, snapshot.frame, time=snapshot.time, source=snapshot.source
    )
    c = out.contact_points()
    for k, name in enumerate(("cx", "cy", "cz")):
        table[name] = c[:, k] if k < out.dim else np.zeros(len(table))
    return out


def _check_tolerance(tolerance, who: str) -> float:
    if isinstance(tolerance, bool) or not isinstance(tolerance, numbers.Real):
        raise bad("tolerance", who, "a number >= 0", tolerance, cls=TypeError)
    tol = float(tolerance)
    if not (np.isfinite(tol) and tol >= 0):
        raise bad(
            "tolerance", who, ">= 0" if np.isfinite(tol) else "a finite number >= 0", tolerance
        )
    return tol


def _widths(box: Box) -> np.ndarray:
    """Perpendicular width of the box along each axis (the edge length when orthogonal)."""
    return 1.0 / np.linalg.norm(np.linalg.inv(box.matrix), axis=1)


def candidate_pairs(x: np.ndarray, box: Box, cutoff: float) -> np.ndarray:
    """Row pairs ``(a, b)``, ``a < b``, whose minimum-image distance may be <= ``cutoff``.

    Every pair at distance <= ``cutoff`` is among them, once.

    Raises
    ------
    DataError
        When ``cutoff`` reaches half the width of the box along a periodic axis.
    """
    from scipy.spatial import cKDTree

    per = box.periodic
    if not per.any():
        return cKDTree(x).query_pairs(cutoff, output_type="ndarray").astype(np.int64)
    width = _widths(box)
    half = 0.5 * float(width[per].min())
    if cutoff >= half:
        raise DataError(
            f"find_contacts needs the largest contact distance 2 max(radius) + tolerance = {cutoff:g} "
            f"below half the shortest periodic width of the box ({half:g}); otherwise a pair could "
            "touch through two images. Use a larger box or a smaller tolerance."
        )
    if not box.triclinic:
        L = box.lengths
        y = np.array(x, dtype=np.float64, copy=True) - box.lo
        y[:, per] = np.mod(y[:, per], L[per])
        # np.mod can round up to exactly L; the tree wants [0, L).
        y[:, per] = np.where(y[:, per] >= L[per], 0.0, y[:, per])
        tree = cKDTree(y, boxsize=np.where(per, L, 0.0))
        return tree.query_pairs(cutoff, output_type="ndarray").astype(np.int64)
    return _image_pairs(x, box, cutoff, width)


def _image_pairs(x: np.ndarray, box: Box, cutoff: float, width: np.ndarray) -> np.ndarray:
    """:func:`candidate_pairs` in a periodic triclinic box, through explicit images.

    The particles within ``cutoff`` (perpendicular distance) of a periodic face
    are copied across it, shifted by the box vectors (every combination of
    faces, at most 26 shifts); the tree of the particles is queried within
    itself and against the images, and each image pair is mapped back to rows.
    """
    from scipy.spatial import cKDTree

    h = box.matrix
    f = (x - box.lo) @ np.linalg.inv(h).T
    axes = np.flatnonzero(box.periodic)
    c = cutoff / width
    images, source = [], []
    for k in itertools.product((-1, 0, 1), repeat=axes.size):  # the shifts, not the pairs
        if not any(k):
            continue
        sel = np.ones(len(x), dtype=bool)
        for a, s in zip(axes, k):
            if s:  # an image shifted by +h_a is near the high face when the particle is near the low one
                sel &= f[:, a] < c[a] if s > 0 else f[:, a] > 1.0 - c[a]
        vec = np.zeros(box.dim)
        vec[axes] = k
        images.append(x[sel] + h @ vec)
        source.append(np.flatnonzero(sel))
    tree = cKDTree(x)
    pairs = [tree.query_pairs(cutoff, output_type="ndarray").astype(np.int64)]
    src = np.concatenate(source)
    if src.size:
        near = tree.sparse_distance_matrix(
            cKDTree(np.concatenate(images)), cutoff, output_type="ndarray"
        )
        a, b = near["i"].astype(np.int64), src[near["j"]]
        keep = a != b
        pairs.append(np.column_stack([np.minimum(a, b), np.maximum(a, b)])[keep])
    return np.unique(np.concatenate(pairs), axis=0)
