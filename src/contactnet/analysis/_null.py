"""The force-shuffled null model: the same contact network with its forces permuted.

``shuffle_forces`` keeps every geometric quantity of a frame (positions,
radii, walls, contacts and their normals) and permutes the contact forces
among the network contacts. Whatever depends on geometry alone (the
linearity network, its subnetworks and thresholds) is unchanged; whatever
depends on where the large forces sit (force chains found from the
particle stresses, force statistics inside a subnetwork) loses its
correlation with the geometry. Comparing an analysis on the real and the
shuffled forces separates the two (docs/force-chains.md).
"""

from __future__ import annotations

import numpy as np

from .._args import check_seed
from ..tables import Dataset, Snapshot
from ._common import frame_rng, require_forces

__all__ = ["shuffle_forces"]

#: Contact columns dropped by the shuffle: a force vector cannot follow its magnitudes (see shuffle_forces).
FORCE_VECTOR_COLUMNS = ("fx", "fy", "fz")


def network_permutation(snap: Snapshot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The network contact rows of a frame and the permutation ``rng`` draws for them.

    Contact ``rows[i]`` receives the forces of ``rows[perm[i]]``; the one
    draw :func:`shuffle_forces` makes, so that a null computed from the
    permutation alone (``mean_force(..., null=K)``) uses the same shuffles.
    """
    rows = np.flatnonzero(snap.network_mask())
    return rows, rng.permutation(rows.size)


def shuffle_snapshot(
    snap: Snapshot, rng: np.random.Generator, who: str = "shuffle_forces"
) -> Snapshot:
    """One frame with its ``(fn, ft)`` pairs permuted among the network contacts by ``rng``."""
    c = snap.contacts
    require_forces(snap, who)
    fn = c["fn"].to_numpy(dtype=np.float64).copy()
    ft = c["ft"].to_numpy(dtype=np.float64).copy()
    rows, perm = network_permutation(snap, rng)
    take = rows[perm]
    fn[rows] = fn[take]
    ft[rows] = ft[take]
    out = c.drop(columns=[k for k in FORCE_VECTOR_COLUMNS if k in c.columns])
    out["fn"] = fn
    out["ft"] = ft
    return Snapshot(
        snap.particles.copy(), out, snap.box, snap.frame, time=snap.time, source=snap.source
    )


def shuffle_forces(data, seed=0):
    """The force-shuffled null model: each frame's contact forces permuted among its contacts.

    In every frame the pairs ``(fn, ft)`` (normal force and tangential force
    magnitude, force units) are permuted uniformly at random among the
    *network* contacts (every contact except those between two wall
    particles, :meth:`Snapshot.network_mask`); a contact receives the normal
    and the tangential force of one and the same contact, so the joint
    distribution of ``(fn, ft)`` and each frame's multiset of forces are
    kept exactly. Wall-wall contacts keep their forces. Positions, radii,
    walls, the box, the contacts and their normals, overlaps and contact
    points are unchanged, so everything that depends on geometry alone (the
    linearity network, :meth:`LinearityNetwork.threshold`) is unchanged too.

    The force vectors ``fx fy fz`` are **dropped** from the contacts table.
    Their normal part could be rebuilt as ``-fn n`` (the force on i from j,
    pushing i away from j), but the tangential direction cannot follow a
    magnitude moved to a contact with another normal (in 2-D its sign, in
    3-D its direction in the tangent plane is lost), and a column holding
    only the normal part would pass for the full force. Without them every
    analysis uses its documented fallback, the normal part ``-fn n``
    (docs/forces.md), built from the shuffled ``fn``. The particles table is
    copied unchanged, including the engine's per-particle ``fx fy fz`` (the
    total force on each particle), which the shuffle makes inconsistent with
    the contact forces.

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of Snapshot
        The frames.
    seed : int >= 0, numpy.random.SeedSequence or numpy.random.Generator
        Frame ``k`` (its position in ``data``, from 0) is permuted with
        ``numpy.random.default_rng(numpy.random.SeedSequence([seed, k]))``;
        a SeedSequence gives its ``k``-th child, a Generator is drawn from
        frame after frame.

    Returns
    -------
    Snapshot, Dataset or list of Snapshot
        A Snapshot for a Snapshot, an in-memory Dataset (same provenance)
        for a Dataset, a list for any other iterable.

    Raises
    ------
    DataError
        When a frame with contacts has no forces (``fn`` all NaN).

    Examples
    --------
    >>> import numpy as np
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lammps-compress-2d")[0]
    >>> null = cn.shuffle_forces(s, seed=1)
    >>> net = s.network_mask()
    >>> bool(np.array_equal(np.sort(null.contacts["fn"][net]), np.sort(s.contacts["fn"][net])))
    True
    >>> "fx" in null.contacts.columns
    False
    """
    seed = check_seed(seed, "shuffle_forces")
    if isinstance(data, Snapshot):
        return shuffle_snapshot(data, frame_rng(seed, 0))
    if isinstance(data, Dataset):
        return Dataset(
            (shuffle_snapshot(s, frame_rng(seed, k)) for k, s in enumerate(data)),
            provenance=dict(data.provenance),
        )
    if not hasattr(data, "__iter__") or isinstance(data, str | bytes):
        raise TypeError(
            "The 'data' parameter of shuffle_forces must be a Snapshot, a Dataset or an iterable of "
            f"Snapshots. Got {type(data).__name__} instead."
        )
    out = []
    for k, s in enumerate(data):
        if not isinstance(s, Snapshot):
            raise TypeError(
                "The 'data' parameter of shuffle_forces must be a Snapshot, a Dataset or an iterable "
                f"of Snapshots. Got an item of type {type(s).__name__} instead."
            )
        out.append(shuffle_snapshot(s, frame_rng(seed, k)))
    return out
