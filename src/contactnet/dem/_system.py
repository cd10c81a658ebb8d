"""The state of a DEM run: particles, wall groups, box, and the stepping loop."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import ValidationError
from ..tables import Box, Snapshot
from . import _kernels as K
from ._model import DENSITY, ContactModel

__all__ = ["System", "WallGroup"]

_AXES = "xyz"


class WallGroup:
    """A rigid group of fixed-size wall particles moving as one piston.

    Attributes
    ----------
    index : int
        Group number (the ``group`` of its particles).
    velocity : numpy.ndarray (3,)
        Group velocity (d_p / sqrt(d_p/g)); prescribed along axes that are
        not force-controlled.
    control : numpy.ndarray of bool (3,)
        Axes along which the group moves under ``force`` plus the contact
        forces on it, with mass ``mass`` (m_p).
    force : numpy.ndarray (3,)
        Applied external force on the group (m_p g), used along controlled axes.
    side : (int, int) or None
        ``(axis, 0 low | 1 high)``: the wall side this group is, for the
        ``wall_side`` column of the output.
    """

    def __init__(self, system: System, index: int, side, mass: float):
        self._system = system
        self.index = index
        self.side = side
        self.mass = float(mass)

    @property
    def velocity(self) -> np.ndarray:
        return self._system._gvel[self.index]

    @property
    def control(self) -> np.ndarray:
        return self._system._gctrl[self.index]

    @property
    def force(self) -> np.ndarray:
        return self._system._gforce[self.index]

    @property
    def contact_force(self) -> np.ndarray:
        """Sum of the contact forces the grains exert on the group (m_p g)."""
        return self._system._gsum[self.index].copy()

    @property
    def members(self) -> np.ndarray:
        return np.flatnonzero(self._system.group == self.index)

    def position(self, axis: int) -> float:
        """Mean coordinate of the group's particles along ``axis``."""
        return float(self._system.x[self.members, axis].mean())


class System:
    """A DEM system in 2-D (spheres confined to the x-y plane) or 3-D.

    Particles are spheres of density 6/pi, so a sphere of diameter d has
    mass ``d^3`` and moment of inertia ``(2/5) m R^2`` (units d_p = m_p = g = 1).
    Walls are particles in rigid :class:`WallGroup` s; wall-wall pairs never
    interact. The time step defaults to t_coll/50 (eq. S8, m = m_p).

    Parameters
    ----------
    dim : {2, 3}
    lo, hi : array_like (dim,)
        Box bounds. Along periodic axes they set the period; along the others
        they are only the initial output box (the output box is the bounding
        box of the particles).
    periodic : bool or array_like of bool (dim,)
    model : ContactModel, optional
    gravity : array_like (dim,), optional
        Gravitational acceleration vector (g), default zero.
    dt : float, optional
        Time step (sqrt(d_p/g)); default ``model.time_step()``.
    skin : float
        Verlet skin (d_p); the list is rebuilt when a particle has moved skin/2.

    Examples
    --------
    A head-on collision of two spheres of mass m_p; the restitution is
    ``exp(-gamma_n t_coll / 2)`` = 0.765 up to the O(dt) integration error:

    >>> from contactnet.dem import System
    >>> s = System(2, [-2, -2], [2, 2])
    >>> _ = s.add_particles([[-0.5005, 0], [0.5005, 0]], 0.5, v=[[1, 0], [-1, 0]])
    >>> s.run(100)
    >>> round(float(s.v[1, 0] - s.v[0, 0]) / 2, 2)
    0.77
    """

    _start: np.ndarray  # CSR neighbour-list offsets, built on first use (_prime)

    def __init__(
        self,
        dim: int,
        lo,
        hi,
        periodic=False,
        *,
        model: ContactModel | None = None,
        gravity=None,
        dt: float | None = None,
        skin: float = 0.2,
    ):
        if dim not in (2, 3):
            raise ValidationError(
                f"The 'dim' parameter must be 2 or 3. Got {dim!r} instead.", problem="dim"
            )
        self.dim = int(dim)
        self.model = model or ContactModel()
        self.dt = float(dt) if dt is not None else self.model.time_step()
        self.skin = float(skin)
        lo3 = np.zeros(3)
        hi3 = np.ones(3)
        lo3[:dim] = np.asarray(lo, float)
        hi3[:dim] = np.asarray(hi, float)
        per = np.zeros(3, bool)
        per[:dim] = np.broadcast_to(np.asarray(periodic, bool), (dim,))
        self.lo, self.length, self.periodic = lo3, hi3 - lo3, per
        g = np.zeros(3)
        if gravity is not None:
            g[:dim] = np.asarray(gravity, float)
        self.gravity = g
        #: Viscous drag rate on the grains (1/sqrt(d_p/g)): force -drag m v, torque
        #: -drag I w. Zero (the paper's model) unless set; protocols use it only
        #: when asked, to bring a packing to rest faster.
        self.drag = 0.0
        #: Friction coefficient of grain-wall contacts; None (the paper's model)
        #: means ``model.mu``. Protocols lower it only while preparing a packing.
        self.wall_mu: float | None = None
        self.time = 0.0
        self.step = 0
        self.rebuilds = 0
        n = 0
        self.x = np.zeros((n, 3))
        self.v = np.zeros((n, 3))
        self.w = np.zeros((n, 3))
        self.f = np.zeros((n, 3))
        self.tq = np.zeros((n, 3))
        self.radius = np.zeros(n)
        self.mass = np.zeros(n)
        self.inv_inertia = np.zeros(n)
        self.group = np.zeros(n, np.int64)
        self.type = np.zeros(n, np.int32)
        #: Extra external force per particle (m_p g), beside gravity.
        self.extra_force = np.zeros((n, 3))
        self.walls: list[WallGroup] = []
        self._gvel = np.zeros((0, 3))
        self._gctrl = np.zeros((0, 3), bool)
        self._gforce = np.zeros((0, 3))
        self._gsum = np.zeros((0, 3))
        self._dirty = True

    # ------------------------------------------------------------- building
    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def grains(self) -> np.ndarray:
        """Boolean mask of the non-wall particles."""
        return self.group < 0

    def add_particles(
        self,
        x,
        radius,
        *,
        v=None,
        wall: WallGroup | None = None,
        type: int | None = None,
        rotate: bool = True,
    ) -> np.ndarray:
        """Add spheres; return their indices (ids are index + 1).

        Parameters
        ----------
        x : array_like (n, dim)
            Centres (d_p).
        radius : float or array_like (n,)
            Radii (d_p).
        v : array_like (n, dim), optional
            Initial velocities.
        wall : WallGroup, optional
            Make them wall particles of this group.
        type : int, optional
            Output ``type``; default 1 for grains, 2 for walls.
        rotate : bool
            False gives them infinite moment of inertia (no rotation), for
            the sliding-block test.
        """
        x = np.atleast_2d(np.asarray(x, float))
        k = x.shape[0]
        x3 = np.zeros((k, 3))
        x3[:, : self.dim] = x[:, : self.dim]
        r = np.broadcast_to(np.asarray(radius, float), (k,)).copy()
        if np.any(r <= 0):
            raise ValidationError("Every radius must be > 0.", problem="radius")
        v3 = np.zeros((k, 3))
        if v is not None:
            v3[:, : self.dim] = np.atleast_2d(np.asarray(v, float))[:, : self.dim]
        m = DENSITY * (4.0 / 3.0) * math.pi * r**3
        inv_i = 1.0 / (0.4 * m * r * r) if rotate else np.zeros(k)
        g = -1 if wall is None else wall.index
        if wall is not None:
            inv_i = np.zeros(k)
            v3[:] = self._gvel[g]
        idx = np.arange(self.n, self.n + k)
        self.x = np.vstack([self.x, x3])
        self.v = np.vstack([self.v, v3])
        self.w = np.vstack([self.w, np.zeros((k, 3))])
        self.f = np.vstack([self.f, np.zeros((k, 3))])
        self.tq = np.vstack([self.tq, np.zeros((k, 3))])
        self.radius = np.concatenate([self.radius, r])
        self.mass = np.concatenate([self.mass, m])
        self.inv_inertia = np.concatenate([self.inv_inertia, inv_i])
        self.group = np.concatenate([self.group, np.full(k, g, np.int64)])
        self.type = np.concatenate(
            [self.type, np.full(k, (1 if wall is None else 2) if type is None else type, np.int32)]
        )
        self.extra_force = np.vstack([self.extra_force, np.zeros((k, 3))])
        self._dirty = True
        return idx

    def add_wall_group(self, side=None, mass: float | None = None) -> WallGroup:
        """A new, initially static, wall group; add its particles with ``add_particles(wall=...)``.

        ``mass`` (m_p) is the piston mass for force control; default: the
        total mass of its particles, set when the run starts.
        """
        g = len(self.walls)
        self._gvel = np.vstack([self._gvel, np.zeros((1, 3))])
        self._gctrl = np.vstack([self._gctrl, np.zeros((1, 3), bool)])
        self._gforce = np.vstack([self._gforce, np.zeros((1, 3))])
        self._gsum = np.vstack([self._gsum, np.zeros((1, 3))])
        wg = WallGroup(self, g, side, mass if mass is not None else float("nan"))
        self.walls.append(wg)
        return wg

    # -------------------------------------------------------------- running
    def _ext(self) -> np.ndarray:
        ext = self.mass[:, None] * self.gravity[None, :] + self.extra_force
        ext[~self.grains] = 0.0
        return ext

    def _prime(self) -> None:
        for wg in self.walls:
            if not math.isfinite(wg.mass):
                wg.mass = float(self.mass[wg.members].sum()) or 1.0
        self._gmass = np.array([wg.mass for wg in self.walls] or [1.0])
        if not hasattr(self, "_start") or self._start.shape[0] != self.n + 1 or self._dirty:
            old = getattr(self, "_start", np.zeros(1, np.int64))
            old_n = getattr(self, "_nbr", np.zeros(0, np.int64))
            old_s = getattr(self, "_shear", np.zeros((0, 3)))
            self._wrap()
            self._start, self._nbr, self._shear = K.build_neighbors(
                self.x,
                self.radius,
                self.group,
                self.lo,
                self.length,
                self.periodic,
                self.skin,
                old,
                old_n,
                old_s,
            )
            self._xb = self.x.copy()
            self.rebuilds += 1
        m = self._nbr.shape[0]
        self._pforce = np.zeros((m, 3))
        self._pnormal = np.zeros(m)
        self._povl = np.zeros(m)
        self._ptouch = np.zeros(m, bool)
        # Forces for the first half-kick; on a scratch copy of the history so
        # that it is not advanced twice for this step.
        K.compute_forces(
            self.x,
            self.v,
            self.w,
            self.radius,
            self.mass,
            self.group,
            self._ext(),
            self._start,
            self._nbr,
            self._shear.copy(),
            self.f,
            self.tq,
            self.model.kn,
            self.model.k_t,
            self.model.gamma_n,
            self.model.g_t,
            self.model.mu,
            self._wall_mu(),
            self.dt,
            self.length,
            self.periodic,
            self.dim == 2,
            self.drag,
            True,
            self._pforce,
            self._pnormal,
            self._povl,
            self._ptouch,
        )
        K._group_sums(self.f, self.group, len(self.walls), self._gsum)
        self._dirty = False

    def _wall_mu(self) -> float:
        return float(self.model.mu if self.wall_mu is None else self.wall_mu)

    def _wrap(self) -> None:
        for a in range(3):
            if self.periodic[a]:
                self.x[:, a] = self.lo[a] + np.mod(self.x[:, a] - self.lo[a], self.length[a])

    def run(self, nsteps: int) -> None:
        """Advance ``nsteps`` time steps."""
        nsteps = int(nsteps)
        if nsteps <= 0:
            return
        if self._dirty:
            self._prime()
        inv_m = np.where(self.grains, 1.0 / self.mass, 0.0)
        gvel = self._gvel
        out = K.run_steps(
            nsteps,
            self.x,
            self.v,
            self.w,
            self.radius,
            self.mass,
            inv_m,
            self.inv_inertia,
            self.group,
            self._ext(),
            gvel,
            self._gctrl,
            self._gforce,
            self._gmass,
            self._gsum,
            self._start,
            self._nbr,
            self._shear,
            self._xb,
            self.f,
            self.tq,
            self.model.kn,
            self.model.k_t,
            self.model.gamma_n,
            self.model.g_t,
            self.model.mu,
            self._wall_mu(),
            self.dt,
            self.lo,
            self.length,
            self.periodic,
            self.dim == 2,
            self.skin,
            self.drag,
            self._pforce,
            self._pnormal,
            self._povl,
            self._ptouch,
        )
        (
            self._start,
            self._nbr,
            self._shear,
            nreb,
            self._pforce,
            self._pnormal,
            self._povl,
            self._ptouch,
        ) = out
        self.rebuilds += int(nreb)
        self.step += nsteps
        self.time += nsteps * self.dt

    def set_extra_force(self, index, force) -> None:
        """Set an extra external force (m_p g) on particle ``index`` (applies from the next step)."""
        self.extra_force[index, : self.dim] = np.asarray(force, float)[: self.dim]
        # the kernel reads ext at each call; forces of the current step are
        # refreshed by priming so the first half-kick sees the new force
        self._dirty = True

    # ------------------------------------------------------------ observing
    def kinetic_energy(
        self, per_particle: bool = True, rotational: bool = False, walls: bool = False
    ) -> float:
        """Translational kinetic energy of the grains (m_p g d_p), per grain by default.

        The paper's stopping criterion ("kinetic energy per particle") uses
        the translational part, as LAMMPS ``thermo ke`` does. ``walls`` adds
        the pistons' energy ``1/2 M_g |V_g|^2`` of the force-controlled wall
        groups, so that a packing still being squeezed by moving walls is not
        taken for one at rest.
        """
        g = self.grains
        e = 0.5 * float(np.sum(self.mass[g, None] * self.v[g] ** 2))
        if rotational:
            inertia = 0.4 * self.mass[g] * self.radius[g] ** 2
            e += 0.5 * float(np.sum(inertia[:, None] * self.w[g] ** 2))
        if walls:
            for wg in self.walls:
                if wg.control.any():
                    e += 0.5 * wg.mass * float(np.sum(wg.velocity[wg.control] ** 2))
        if per_particle:
            return e / max(int(g.sum()), 1)
        return e

    def contact_arrays(self) -> dict:
        """The touching pairs at the current state (from the last force evaluation).

        Returns
        -------
        dict
            ``i, j`` (indices, i < j), ``d`` (x_i - x_j, minimum image),
            ``force`` (force on i from j), ``normal`` (signed normal force along
            n_ij = d/|d|, > 0 repulsive), ``overlap``, ``shear`` (u_t).
        """
        if self._dirty:
            self._prime()
        rows = np.repeat(np.arange(self.n), np.diff(self._start))
        t = self._ptouch
        i, j = rows[t], self._nbr[t]
        d = self.x[i] - self.x[j]
        for a in range(3):
            if self.periodic[a]:
                d[:, a] -= self.length[a] * np.floor(d[:, a] / self.length[a] + 0.5)
        return {
            "i": i,
            "j": j,
            "d": d,
            "force": self._pforce[t].copy(),
            "normal": self._pnormal[t].copy(),
            "overlap": self._povl[t].copy(),
            "shear": self._shear[t].copy(),
        }

    def potential_energy(self) -> float:
        """Elastic energy of the springs plus the gravitational energy (m_p g d_p).

        ``sum 1/2 k_n delta^2 + 1/2 k_t |u_t|^2`` over contacts, plus
        ``-sum m g.x`` over grains.
        """
        c = self.contact_arrays()
        el = 0.5 * self.model.kn * np.sum(c["overlap"] ** 2) + 0.5 * self.model.k_t * np.sum(
            c["shear"] ** 2
        )
        g = self.grains
        return float(el - np.sum(self.mass[g] * (self.x[g] @ self.gravity)))

    def output_box(self) -> Box:
        lo = self.lo.copy()
        hi = self.lo + self.length
        for a in range(self.dim):
            if not self.periodic[a]:
                lo[a] = float(np.min(self.x[:, a] - self.radius))
                hi[a] = float(np.max(self.x[:, a] + self.radius))
        return Box(lo[: self.dim], hi[: self.dim], periodic=self.periodic[: self.dim])

    def snapshot(self, frame: int | None = None, *, source: str = "contactnet.dem") -> Snapshot:
        """The current state as a canonical :class:`~contactnet.Snapshot`.

        Particles carry ``v`` and the total force ``f`` (contacts + gravity +
        extra), wall particles ``wall = True`` and the ``wall_side`` bit of
        their group. Contacts carry ``nx ny nz`` (unit vector from i to j),
        ``fx fy fz`` (force on i from j), ``fn`` (normal component,
        compressive >= 0; a momentarily tensile dashpot force is reported as 0),
        ``ft`` (magnitude of the tangential part) and ``overlap``.
        """
        if self._dirty:
            self._prime()
        self._wrap()
        dim = self.dim
        ids = np.arange(1, self.n + 1, dtype=np.int64)
        p = {"id": ids, "type": self.type, "radius": self.radius, "wall": ~self.grains}
        for a in range(dim):
            p[_AXES[a]] = self.x[:, a]
        for a in range(dim):
            p["v" + _AXES[a]] = self.v[:, a]
        for a in range(dim):
            p["f" + _AXES[a]] = self.f[:, a]
        bits = np.zeros(self.n, np.int8)
        for wg in self.walls:
            if wg.side is not None:
                ax, s = wg.side
                bits[self.group == wg.index] |= np.int8(1 << (2 * ax + s))
        if any(wg.side is not None for wg in self.walls):
            p["wall_side"] = bits
        parts = pd.DataFrame(p)
        c = self.contact_arrays()
        dist = np.linalg.norm(c["d"], axis=1)
        nij = c["d"] / dist[:, None]
        fnormal = c["normal"]
        ftan = c["force"] - fnormal[:, None] * nij
        con = {"i": ids[c["i"]], "j": ids[c["j"]]}
        for a in range(3):
            con["n" + _AXES[a]] = -nij[:, a]
        con["fn"] = np.maximum(fnormal, 0.0)
        con["ft"] = np.linalg.norm(ftan, axis=1)
        for a in range(3):
            con["f" + _AXES[a]] = c["force"][:, a]
        con["overlap"] = c["overlap"]
        cons = pd.DataFrame(con)
        return Snapshot.from_pandas(
            parts,
            cons,
            self.output_box(),
            frame=self.step if frame is None else frame,
            time=self.time,
            source=source,
        )
