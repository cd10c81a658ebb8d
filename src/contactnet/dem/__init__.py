"""The built-in DEM: the paper's contact model and loading protocols, producing canonical tables.

A small discrete-element code faithful to the paper's simulations
(Supplement sections 1 and 3), so that contactnet runs and is tested with
no external engine. Units are d_p = m_p = g = 1.

* :class:`ContactModel` - linear spring-dashpot normal force with the effective
  mass, tangential spring with history kept in the tangent plane and a
  Coulomb slider (eqs. S1-S8, defaults of Fig. S1), as LAMMPS
  ``pair gran/hooke/history`` computes it.
* :class:`System` - particles, rigid wall groups (movable or force-controlled
  pistons made of unit spheres), periodic axes, gravity; cell + Verlet
  neighbour lists and numba kernels.
* Protocols, each ``f(n_particles, dim, seed, ...) -> Dataset`` whose contacts
  carry ``fx fy fz``, ``fn`` and ``ft``: :func:`isotropic_compression`,
  :func:`uniaxial_compression`, :func:`plane_shear`, :func:`silo`,
  :func:`point_force`; :func:`ensemble` collects final frames over seeds.

Nothing in ``tables``, ``io``, ``graph``, ``analysis`` or ``plot`` imports this package.
"""

from ._ensemble import ensemble
from ._model import ContactModel, damping_for_restitution
from ._protocols import (
    PAPER_KE_THRESHOLD,
    PAPER_RAMP_TIME,
    isotropic_compression,
    plane_shear,
    point_force,
    silo,
    uniaxial_compression,
)
from ._system import System, WallGroup

__all__ = [
    "PAPER_KE_THRESHOLD",
    "PAPER_RAMP_TIME",
    "ContactModel",
    "System",
    "WallGroup",
    "damping_for_restitution",
    "ensemble",
    "isotropic_compression",
    "plane_shear",
    "point_force",
    "silo",
    "uniaxial_compression",
]
