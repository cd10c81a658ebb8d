"""MDAnalysis bridge, tables side: Snapshot -> Universe, and the box in both directions.

MDAnalysis is optional (``pip install "contactnet[mdanalysis]"``) and imported
only when one of these functions runs. ``contactnet.from_mdanalysis``
(Universe -> Snapshot) lives in :mod:`contactnet.io._mdanalysis`.
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ._box import Box

__all__ = ["box_from_dimensions", "dimensions_of", "require_mdanalysis", "to_mdanalysis"]


def require_mdanalysis(who: str):
    """The MDAnalysis module, or an ImportError saying how to install it."""
    try:
        import MDAnalysis
    except ImportError as e:
        raise ImportError(
            f'{who} needs MDAnalysis, which is not installed. Install it with: pip install "contactnet[mdanalysis]"'
        ) from e
    return MDAnalysis


def box_from_dimensions(dimensions, origin, periodic, dim: int) -> Box:
    """The :class:`Box` of MDAnalysis ``dimensions`` ``[a, b, c, alpha, beta, gamma]``.

    MDAnalysis puts edge ``a`` along x and ``b`` in the xy plane, as LAMMPS
    does, so the box vectors are ``(lx, 0, 0)``, ``(xy, ly, 0)``,
    ``(xz, yz, lz)``: the lengths and the LAMMPS tilt factors. ``origin`` is
    the lower corner (MDAnalysis keeps none). A 2-D box keeps ``a`` and ``b``
    and refuses a tilt of ``c``.
    """
    from MDAnalysis.lib.mdamath import triclinic_vectors

    h = np.asarray(triclinic_vectors(np.asarray(dimensions, dtype=np.float64)), dtype=np.float64)
    lengths = np.array([h[0, 0], h[1, 1], h[2, 2]])
    tilt = np.array([h[1, 0], h[2, 0], h[2, 1]])
    lo = np.asarray(origin, dtype=np.float64)[:dim]
    if dim == 2:
        if np.any(tilt[1:] != 0):
            raise DataError(
                f"The universe's box tilts its third edge (xz, yz = {tilt[1]:g}, {tilt[2]:g}); a 2-D "
                "snapshot can only tilt in the xy plane. Pass dim=3."
            )
        return Box(lo, lo + lengths[:2], periodic, tilt=tilt[:1] if tilt[0] != 0 else None)
    return Box(lo, lo + lengths, periodic, tilt=tilt if np.any(tilt != 0) else None)


def dimensions_of(box: Box, depth: float) -> np.ndarray:
    """MDAnalysis ``dimensions`` of ``box``; a 2-D box gets a third edge ``depth`` along z."""
    from MDAnalysis.lib.mdamath import triclinic_box

    h = np.zeros((3, 3))
    m = box.matrix  # edge vectors as columns
    h[: box.dim, : box.dim] = m.T
    if box.dim == 2:
        h[2, 2] = depth
    return np.asarray(triclinic_box(h[0], h[1], h[2]), dtype=np.float64)


def to_mdanalysis(snapshot):
    """A ``MDAnalysis.Universe`` of the particles of ``snapshot`` (see :meth:`Snapshot.to_mdanalysis`)."""
    mda = require_mdanalysis("Snapshot.to_mdanalysis")
    p = snapshot.particles
    n = len(p)
    vel = all(k in p.columns for k in ("vx", "vy", "vz")[: snapshot.dim])
    frc = all(k in p.columns for k in ("fx", "fy", "fz")[: snapshot.dim])
    u = mda.Universe.empty(n, trajectory=True, velocities=vel, forces=frc)
    u.add_TopologyAttr("ids", p["id"].to_numpy())
    u.add_TopologyAttr("types", p["type"].to_numpy().astype(str))
    u.add_TopologyAttr("radii", p["radius"].to_numpy(dtype=np.float64))
    if n:
        u.atoms.positions = p[["x", "y", "z"]].to_numpy(dtype=np.float64)
        for ok, name, cols in (
            (vel, "velocities", ("vx", "vy", "vz")),
            (frc, "forces", ("fx", "fy", "fz")),
        ):
            if ok:
                v = np.zeros((n, 3))
                for k, c in enumerate(cols[: snapshot.dim]):
                    v[:, k] = p[c].to_numpy(dtype=np.float64)
                setattr(u.atoms, name, v)
    r = p["radius"].to_numpy()
    u.dimensions = dimensions_of(snapshot.box, 2.0 * float(r.max()) if n else 1.0)
    u.trajectory.ts.data["step"] = snapshot.frame
    if snapshot.time is not None:
        u.trajectory.ts.data["time"] = snapshot.time
    return u
