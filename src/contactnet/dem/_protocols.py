"""The loading protocols of Supplement section 3, each returning a :class:`~contactnet.Dataset`.

Units: d_p = m_p = g = 1 (time sqrt(d_p/g), force m_p g, stress m_p g/d_p^2
in 2-D, m_p g/d_p^2 per unit depth in 3-D). Paper values of long times and
thresholds are module constants (``PAPER_*``); the defaults are scaled down
so the functions run in seconds, and are documented as such.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from .._progress import progress_bar
from ..errors import ValidationError
from ..tables import Dataset
from ._build import (
    MIN_DISTANCE,
    lattice_capacity,
    loose_packing,
    mean_grain_volume,
    polydisperse_radii,
    wall_line,
    wall_plane,
)
from ._model import ContactModel
from ._system import System

__all__ = [
    "PAPER_KE_THRESHOLD",
    "PAPER_RAMP_TIME",
    "isotropic_compression",
    "packing_fraction",
    "plane_shear",
    "point_force",
    "silo",
    "uniaxial_compression",
]

#: Ramp time of the wall force in compression (sqrt(d_p/g)), Supplement 3.1-3.2.
PAPER_RAMP_TIME = 940.0
#: Ramp time of the normal force in plane shear, Supplement 3.3.
PAPER_SHEAR_RAMP_TIME = 1880.0
#: Kinetic energy per particle that ends a compression (m_p g d_p), Supplement 3.1.
PAPER_KE_THRESHOLD = 1e-11
#: Kinetic energy per particle that ends a silo fill or point-force run, Supplement 3.4.
PAPER_SILO_KE_THRESHOLD = 1e-12
#: Kinetic energy per grain, pistons included (m_p g d_p), below which a compressed packing
#: counts as jammed: per-face wall stress control and any requested settling drag start.
JAMMED_KE = 1e-4
#: Default ``settle_drag`` of the compressions (1/sqrt(d_p/g)): with the scaled-down default
#: times, a packing without drag (the paper's model, 0) is still far from the kinetic-energy
#: criterion at ``max_time`` (rattlers lose energy by collisions alone).
DEFAULT_SETTLE_DRAG = 2.0
#: Margin (d_p) by which walls overhang the box so that perpendicular walls cross at corners.
_MARGIN = 2.0


def _check(name: str, value, ok: bool, want: str):
    if not ok:
        raise ValidationError(
            f"The '{name}' parameter must be {want}. Got {value!r} instead.", problem=name
        )


def _check_common(n_particles, dim):
    _check(
        "n_particles",
        n_particles,
        isinstance(n_particles, int | np.integer) and n_particles >= 2,
        "an integer >= 2",
    )
    _check("dim", dim, dim in (2, 3), "2 or 3")


class _Box:
    """A box with particle walls on its bounded axes (one force-controllable group per side)."""

    def __init__(self, system: System, size, periodic, wall_mass=None):
        self.s = system
        self.size = np.asarray(size, float)
        self.periodic = np.asarray(periodic, bool)
        self.dim = system.dim
        self.walls = {}
        #: Whether perpendicular walls meet (more than one bounded axis).
        self.corners = int(np.count_nonzero(~self.periodic)) > 1
        for ax in range(self.dim):
            if self.periodic[ax]:
                continue
            for side in (0, 1):
                wg = system.add_wall_group(side=(ax, side), mass=wall_mass)
                coord = -0.5 if side == 0 else self.size[ax] + 0.5
                system.add_particles(self._wall_points(ax, coord), 0.5, wall=wg)
                self.walls[(ax, side)] = wg

    def _range(self, ax):
        if self.periodic[ax]:
            return (0.0, self.size[ax])
        return (-_MARGIN, self.size[ax] + _MARGIN)

    def _wall_points(self, ax, coord):
        others = [a for a in range(self.dim) if a != ax]
        if self.dim == 2:
            o = others[0]
            r = self._range(o)
            return wall_line(ax, coord, o, r[0], r[1], periodic=bool(self.periodic[o]))
        p, q = others
        return wall_plane(
            ax,
            coord,
            p,
            self._range(p),
            q,
            self._range(q),
            p_periodic=bool(self.periodic[p]),
            q_periodic=bool(self.periodic[q]),
        )

    def span(self, ax) -> float:
        """Distance between the wall surfaces (or the period) along ``ax``."""
        if self.periodic[ax]:
            return float(self.s.length[ax])
        lo = self.walls[(ax, 0)].position(ax) + 0.5
        hi = self.walls[(ax, 1)].position(ax) - 0.5
        return hi - lo

    def inner_volume(self) -> float:
        return float(np.prod([self.span(a) for a in range(self.dim)]))

    def face_area(self, ax) -> float:
        return float(np.prod([self.span(a) for a in range(self.dim) if a != ax]))

    def set_pressure(self, p, axes=None, *, per_face: bool = False) -> None:
        """Push every wall on ``axes`` inward with force ``p`` times a face area.

        With one walled axis, or with ``per_face``, the area is the wall's own
        current face (the spans of the other axes): the stress on every wall is
        then ``p`` exactly. Otherwise every wall gets the same force
        ``p Lbar^(dim-1)``, Lbar the mean wall-to-wall distance. The equal force
        is for the loose, gas-like stage: there a per-face force is unstable
        (a wall pair running ahead shrinks the others' faces, hence their
        forces, and the box flattens). Once the packing is jammed it resists
        such a runaway, and the per-face control makes the stress isotropic.
        """
        walled = [a for a in range(self.dim) if not self.periodic[a]]
        if len(walled) > 1 and not per_face:
            lbar = float(np.mean([self.span(a) for a in walled]))
            area = {a: lbar ** (self.dim - 1) for a in walled}
        else:
            area = {a: self.face_area(a) for a in walled}
        for (ax, side), wg in self.walls.items():
            if axes is not None and ax not in axes:
                continue
            wg.control[ax] = True
            wg.force[ax] = (1.0 if side == 0 else -1.0) * p * area[ax]


def grain_coordination(system: System) -> float:
    """Mean number of grain-grain contacts per grain, ``2 N_gg / N_grains``.

    A check that the bulk carries the load: ~2.2-2.8 for the compressed
    packings of :func:`isotropic_compression`; a box whose walls were held
    apart by grains wedged at its edges (prevented there by frictionless
    grain-wall contacts until jamming) shows much lower values.
    """
    c = system.contact_arrays()
    gg = system.grains[c["i"]] & system.grains[c["j"]]
    return 2.0 * float(np.count_nonzero(gg)) / max(int(system.grains.sum()), 1)


def packing_fraction(system: System, box: _Box) -> float:
    """Grain area (2-D, pi R^2) or volume (3-D) over the space between the wall surfaces."""
    g = system.grains
    r = system.radius[g]
    vol = np.sum(math.pi * r**2) if system.dim == 2 else np.sum(4.0 / 3.0 * math.pi * r**3)
    return float(vol / box.inner_volume())


def _new_system(dim, size, periodic, model, gravity=None, dt=None):
    s = System(
        dim, np.zeros(dim), np.asarray(size, float), periodic, model=model, gravity=gravity, dt=dt
    )
    return s


def _add_grains(system, rng, n, lo, hi):
    r = polydisperse_radii(rng, n)
    x = loose_packing(rng, n, lo, hi)
    return system.add_particles(x, r)


def _run_until(
    system,
    t_end,
    *,
    chunk,
    ke_threshold=None,
    t_min=0.0,
    on_chunk=None,
    frames=None,
    frame_times=(),
    progress=None,
    desc="dem",
    can_stop=None,
):
    """Step in chunks until time ``t_end`` or, after ``t_min``, until KE per grain < ``ke_threshold``.

    The kinetic energy counts the grains and the force-controlled wall pistons;
    ``can_stop()``, when given, must also be true. Returns True when the
    kinetic-energy criterion stopped the run.
    """
    pending = sorted(t for t in frame_times if t > system.time)
    total = max(round((t_end - system.time) / system.dt), 0)
    bar = progress_bar(total=total, progress=progress, desc=desc, unit="step")
    stopped = False
    try:
        while system.time < t_end - 0.5 * system.dt:
            if on_chunk is not None:
                on_chunk(system)
            n = min(chunk, round((t_end - system.time) / system.dt))
            if pending:
                n = max(min(n, round((pending[0] - system.time) / system.dt)), 1)
            system.run(n)
            bar.update(n)
            if pending and system.time >= pending[0] - 0.5 * system.dt and frames is not None:
                frames.append(system.snapshot())
                pending.pop(0)
            if (
                ke_threshold is not None
                and system.time >= t_min
                and (can_stop is None or can_stop())
                and system.kinetic_energy(walls=True) < ke_threshold
            ):
                stopped = True
                break
    finally:
        bar.close()
    return stopped


def _warn_not_static(protocol, system, ke_threshold, max_time, hint, stacklevel):
    """A run that hit its time limit before the kinetic-energy criterion: say so (provenance ``static`` False)."""
    ke = system.kinetic_energy(walls=True)
    warnings.warn(
        f"{protocol}: not at rest after max_time = {max_time:g} (time {system.time:.4g}): kinetic energy "
        f"per grain {ke:.2e} >= ke_threshold = {ke_threshold:g}; provenance['static'] is False. {hint}",
        RuntimeWarning,
        stacklevel=stacklevel,
    )


def _dataset(snaps, protocol, params, extra=None):
    prov = {
        "engine": "contactnet.dem",
        "protocol": protocol,
        "units": "d_p = m_p = g = 1",
        "parameters": {
            k: (v if isinstance(v, int | float | str | bool | type(None) | list) else repr(v))
            for k, v in params.items()
        },
    }
    if extra:
        prov.update(extra)
    return Dataset(snaps, provenance=prov)


def _model_params(model: ContactModel) -> dict:
    return {
        "kn": model.kn,
        "kt": model.k_t,
        "gamma_n": model.gamma_n,
        "gamma_t": model.g_t,
        "mu": model.mu,
    }


def _compress(
    system,
    box,
    stress,
    ramp_time,
    max_time,
    ke_threshold,
    chunk,
    progress,
    axes=None,
    stop_fraction=None,
    frames=None,
    frame_interval=None,
    drag=0.0,
):
    """Ramp the wall pressure linearly to ``stress`` over ``ramp_time``, then hold until static."""
    state = {"reached": False}

    def on_chunk(s):
        frac = s.time / ramp_time if ramp_time > 0 else 1.0
        # a compression to a target fraction keeps raising the stress until it gets there
        frac = frac if stop_fraction is not None else min(frac, 1.0)
        # equal wall forces while loose; each wall's own stress once jammed (after the ramp,
        # little kinetic energy left), so that the final stress is the same on every wall
        if (
            "jammed" not in state
            and s.time >= ramp_time
            and s.kinetic_energy(walls=True) < JAMMED_KE
        ):
            state["jammed"] = s.time
        box.set_pressure(stress * frac, axes, per_face="jammed" in state)
        # frictionless grain-wall contacts until jammed where walls meet at corners:
        # a grain pressed into a corner by two rigid bumpy walls locks them both
        # (a frictional wedge) unless mu_wall = 0, see isotropic_compression
        if box.corners:
            s.wall_mu = None if "jammed" in state else 0.0
        # the drag must not slow the closing of the walls: it starts once the
        # packing has jammed (ramp over, little kinetic energy left) and stays on
        if drag and not state.get("drag") and "jammed" in state:
            state["drag"] = True
            s.drag = drag
        if stop_fraction is not None and packing_fraction(s, box) >= stop_fraction:
            state["reached"] = True

    times = ()
    if frame_interval:
        times = list(np.arange(frame_interval, max_time + 1e-9, frame_interval))
    if stop_fraction is not None:
        t = system.time
        while t < max_time and not state["reached"]:
            t = min(t + chunk * system.dt, max_time)
            _run_until(system, t, chunk=chunk, on_chunk=on_chunk, progress=False)
        return state["reached"]
    # at rest only after the walls have worked under their final (per-face) forces for a while
    return _run_until(
        system,
        max_time,
        chunk=chunk,
        ke_threshold=ke_threshold,
        t_min=ramp_time,
        on_chunk=on_chunk,
        frames=frames,
        frame_times=times,
        progress=progress,
        desc="compression",
        can_stop=lambda: "jammed" in state and system.time > state["jammed"] + 1.0,
    )


def _compression_dataset(
    system,
    box,
    name,
    params,
    *,
    stress,
    ramp_time,
    max_time,
    ke_threshold,
    chunk,
    progress,
    frame_interval,
    drag,
):
    """Compress to rest, keep the final frame, and wrap the frames with the run's summary."""
    frames = []
    static = _compress(
        system,
        box,
        stress,
        ramp_time,
        max_time,
        ke_threshold,
        chunk,
        progress,
        frames=frames,
        frame_interval=frame_interval,
        drag=drag,
    )
    if not static:
        _warn_not_static(
            name,
            system,
            ke_threshold,
            max_time,
            "Raise max_time or settle_drag (rattlers lose energy by collisions alone when it is 0).",
            stacklevel=4,
        )
    if not frames or frames[-1].frame != system.step:
        frames.append(system.snapshot())
    params = {**params, "dt": system.dt}
    return _dataset(
        frames,
        name,
        params,
        {
            "packing_fraction": packing_fraction(system, box),
            "static": bool(static),
            "kinetic_energy": system.kinetic_energy(walls=True),
            "time": system.time,
            "spans": [box.span(a) for a in range(system.dim)],
            "grain_coordination": grain_coordination(system),
        },
    )


def isotropic_compression(
    n_particles: int = 200,
    dim: int = 2,
    seed: int = 0,
    *,
    settle_drag: float = DEFAULT_SETTLE_DRAG,
    wall_mass: float | None = None,
    stress: float = 2.45,
    ramp_time: float = 10.0,
    max_time: float = 40.0,
    ke_threshold: float = 1e-9,
    initial_fraction: float = 0.1,
    model: ContactModel | None = None,
    dt: float | None = None,
    frame_interval: float | None = None,
    chunk: int = 500,
    progress=None,
) -> Dataset:
    """Isotropic compression of a loose polydisperse packing by walls of particles (Supplement 3.1).

    ``n_particles`` grains (diameters uniform in [0.8, 1.2] d_p) start in a
    square (cube) at packing fraction ``initial_fraction`` with centres at
    least 1.5 d_p apart. Each of the 2 dim walls, a close-packed line (2-D) or
    triangular lattice (3-D) of unit spheres overhanging the box so that
    perpendicular walls cross at the corners, is a piston pushed inward with
    the same force ``F = sigma(t) Lbar^(dim-1)`` (times d_p in 2-D), where Lbar
    is the current mean wall-to-wall distance and ``sigma`` rises linearly from 0
    to ``stress`` in ``ramp_time``. Once the ramp is over and the packing has
    jammed (kinetic energy per grain, pistons included, below
    ``JAMMED_KE``), each wall is pushed with ``stress`` times its own
    current face (length between the other walls in 2-D, area in 3-D), so
    that at rest the stress is ``stress`` on every wall; this is held until the
    translational kinetic energy per grain falls below ``ke_threshold`` or
    ``max_time`` is reached. Until jammed the grain-wall contacts are
    frictionless, afterwards they have the model's ``mu``: a grain pressed
    into an edge where two bumpy walls meet would otherwise lock both walls
    (a frictional wedge) while the others squeeze the bulk flat.

    Parameters
    ----------
    n_particles, dim, seed
        Number of grains, 2 or 3, and the random seed (same seed, same result).
    stress : float
        Final wall stress sigma (m_p g/d_p^2); the paper's 2.45 (its
        ``F_max/(L d_p)`` at the final size, which this controls directly).
    ramp_time : float
        sqrt(d_p/g); the paper used ``PAPER_RAMP_TIME`` = 940.
    max_time, ke_threshold
        Stopping: the paper ran until KE/particle ~ ``PAPER_KE_THRESHOLD`` (1e-11).
    frame_interval : float, optional
        Also store frames every this much time; by default only the final state.
    settle_drag : float
        Viscous drag rate (1/sqrt(d_p/g)) on the grains (force
        ``-settle_drag m v``), switched on in the hold phase once the kinetic
        energy per grain is below ``JAMMED_KE`` (1e-4: jammed, only rattlers
        and creep left). Default ``DEFAULT_SETTLE_DRAG`` = 2, which brings the
        jammed packing to rest quickly (the defaults end static at t ~ 20).
        0, the paper's model, leaves rattlers to lose energy by collisions
        alone, which takes very long (KE ~ 1/t^2): with the default
        ``max_time`` the run then ends at ``max_time`` with KE per grain ~ 1e-5
        (200 grains, 2-D).
    wall_mass : float, optional
        Mass of each wall piston (m_p); default the total mass of its
        particles. With ramps much shorter than the paper's, heavy pistons
        arrive fast; lighter ones (tens of m_p) close the box more gently.

    Returns
    -------
    Dataset
        Frames (``frame`` = time step); provenance holds the parameters,
        ``packing_fraction``, ``kinetic_energy``, ``static`` (whether the
        kinetic-energy criterion was met), the wall ``spans`` and
        ``grain_coordination`` (grain-grain contacts per grain, see
        :func:`grain_coordination`). A ``RuntimeWarning`` says when the run
        ended at ``max_time`` before the kinetic-energy criterion (``static``
        False).

    Examples
    --------
    >>> import warnings
    >>> from contactnet.dem import isotropic_compression
    >>> with warnings.catch_warnings(record=True) as caught:  # 2 time units: not at rest yet
    ...     warnings.simplefilter("always")
    ...     ds = isotropic_compression(30, seed=1, ramp_time=1.0, max_time=2.0)
    >>> ds.provenance["static"], [w.category.__name__ for w in caught]
    (False, ['RuntimeWarning'])
    >>> snap = ds[len(ds) - 1]
    >>> {"fx", "fy", "fn", "ft"} <= set(snap.contacts.columns), sorted(snap.wall_sides())
    (True, [0, 1])
    """
    _check_common(n_particles, dim)
    model = model or ContactModel()
    rng = np.random.default_rng(seed)
    vol = n_particles * mean_grain_volume(dim) / initial_fraction
    size = np.full(dim, vol ** (1.0 / dim))
    system = _new_system(dim, size, False, model, dt=dt)
    box = _Box(system, size, np.zeros(dim, bool), wall_mass)
    _add_grains(system, rng, n_particles, np.zeros(dim), size)
    params = dict(
        n_particles=n_particles,
        dim=dim,
        seed=seed,
        stress=stress,
        ramp_time=ramp_time,
        max_time=max_time,
        ke_threshold=ke_threshold,
        initial_fraction=initial_fraction,
        settle_drag=settle_drag,
        wall_mass=wall_mass,
        **_model_params(model),
    )
    return _compression_dataset(
        system,
        box,
        "isotropic_compression",
        params,
        stress=stress,
        ramp_time=ramp_time,
        max_time=max_time,
        ke_threshold=ke_threshold,
        chunk=chunk,
        progress=progress,
        frame_interval=frame_interval,
        drag=settle_drag,
    )


def _periodic_box_size(n_particles, dim, final_fraction, initial_fraction, length=None):
    """Lateral (periodic) lengths for a roughly cubic final state, and the initial wall gap."""
    vol_final = n_particles * mean_grain_volume(dim) / final_fraction
    lat = length if length is not None else vol_final ** (1.0 / dim)
    lat_area = lat ** (dim - 1)
    h0 = n_particles * mean_grain_volume(dim) / (initial_fraction * lat_area)
    size = np.full(dim, float(lat))
    if dim == 3:
        # a periodic z that the wall's triangular lattice (rows sqrt(3)/2 apart) closes on
        rows = max(2 * round(lat / math.sqrt(3)), 2)
        size[2] = rows * math.sqrt(3) / 2
    size[1] = h0
    # a narrow box may hold too few lattice sites for the loose state at any
    # height that the fraction gives: make it taller, one site row at a time
    while lattice_capacity(np.zeros(dim), size) < n_particles:
        size[1] += MIN_DISTANCE
    return size


def uniaxial_compression(
    n_particles: int = 200,
    dim: int = 2,
    seed: int = 0,
    *,
    settle_drag: float = DEFAULT_SETTLE_DRAG,
    stress: float = 0.75,
    ramp_time: float = 10.0,
    max_time: float = 60.0,
    ke_threshold: float = 1e-9,
    initial_fraction: float = 0.1,
    length: float | None = None,
    model: ContactModel | None = None,
    dt: float | None = None,
    frame_interval: float | None = None,
    chunk: int = 500,
    progress=None,
) -> Dataset:
    """Uniaxial compression between two particle walls, periodic across (Supplement 3.2).

    Periodic in x (and z in 3-D) with period ``length`` (default: the side of a
    square/cube at packing fraction 0.81); walls normal to y pushed with
    ``sigma(t) L_x d_p`` (2-D) or ``sigma(t) L_x L_z`` (3-D), ramped to ``stress``
    (the paper's 0.75 m_p g/d_p^2) over ``ramp_time``, then held until the
    kinetic energy per grain is below ``ke_threshold``. Returns a Dataset like
    :func:`isotropic_compression` (``settle_drag`` as there; a ``RuntimeWarning`` when not
    at rest by ``max_time``, whose default 60 leaves room: 200 grains come to rest at t ~ 40-45).
    """
    _check_common(n_particles, dim)
    model = model or ContactModel()
    rng = np.random.default_rng(seed)
    size = _periodic_box_size(n_particles, dim, 0.81, initial_fraction, length)
    periodic = np.ones(dim, bool)
    periodic[1] = False
    system = _new_system(dim, size, periodic, model, dt=dt)
    box = _Box(system, size, periodic)
    _add_grains(system, rng, n_particles, np.zeros(dim), size)
    params = dict(
        n_particles=n_particles,
        dim=dim,
        seed=seed,
        stress=stress,
        ramp_time=ramp_time,
        max_time=max_time,
        ke_threshold=ke_threshold,
        initial_fraction=initial_fraction,
        length=float(size[0]),
        settle_drag=settle_drag,
        **_model_params(model),
    )
    return _compression_dataset(
        system,
        box,
        "uniaxial_compression",
        params,
        stress=stress,
        ramp_time=ramp_time,
        max_time=max_time,
        ke_threshold=ke_threshold,
        chunk=chunk,
        progress=progress,
        frame_interval=frame_interval,
        drag=settle_drag,
    )


def plane_shear(
    n_particles: int = 200,
    dim: int = 2,
    seed: int = 0,
    *,
    stress: float = 0.75,
    wall_velocity: float = 0.5,
    ramp_time: float = 10.0,
    strain: float = 2.0,
    n_frames: int = 4,
    target_fraction: float = 0.595,
    initial_fraction: float = 0.1,
    length: float | None = None,
    model: ContactModel | None = None,
    dt: float | None = None,
    chunk: int = 500,
    progress=None,
) -> Dataset:
    """Plane shear between two particle walls moving at +-V_w along x (Supplement 3.3).

    2-D: periodic in x; the walls (normal to y) are pushed together with a
    normal stress ramped to ``stress`` over ``ramp_time`` while moving at
    ``+wall_velocity`` (top) and ``-wall_velocity`` (bottom); the shear then
    continues at constant normal stress until the shear strain
    ``gamma = 2 V_w t / L_y`` (counted from the end of the ramp) reaches
    ``strain``. 3-D: periodic in x and z; the loose packing is compressed
    by a wall stress rising at ``stress/ramp_time`` (without cap), with
    frictionless contacts, until the volume fraction (grain volume over
    ``L_x L_z`` times the gap between the wall surfaces, provenance
    ``packing_fraction``) reaches ``target_fraction`` (the paper's 0.595);
    the wall positions are then fixed (constant volume), friction restored
    and the walls sheared at +-V_w. Frictional spheres jam below 0.595 in
    small boxes (0.55-0.58) and then hardly compress, frictionless ones near
    0.64; the shear erases the preparation. A ``RuntimeWarning`` says when the
    target was not reached within 50 ramp times (``target_reached`` False). ``n_frames`` frames are stored evenly over
    the second half of the strain (the steady state in the paper's runs,
    gamma ~ 30 (2-D) and 100 (3-D); these defaults are far shorter).
    """
    _check_common(n_particles, dim)
    _check("strain", strain, strain > 0, "> 0")
    _check("n_frames", n_frames, isinstance(n_frames, int) and n_frames >= 1, "an integer >= 1")
    model = model or ContactModel()
    rng = np.random.default_rng(seed)
    size = _periodic_box_size(
        n_particles, dim, 0.81 if dim == 2 else target_fraction, initial_fraction, length
    )
    periodic = np.ones(dim, bool)
    periodic[1] = False
    system = _new_system(dim, size, periodic, model, dt=dt)
    box = _Box(system, size, periodic)
    _add_grains(system, rng, n_particles, np.zeros(dim), size)
    bottom, top = box.walls[(1, 0)], box.walls[(1, 1)]
    reached = None
    if dim == 2:
        bottom.velocity[0] = -wall_velocity
        top.velocity[0] = wall_velocity

        def on_chunk(s):
            frac = min(s.time / ramp_time, 1.0) if ramp_time > 0 else 1.0
            box.set_pressure(stress * frac)

        _run_until(
            system, ramp_time, chunk=chunk, on_chunk=on_chunk, progress=progress, desc="shear ramp"
        )
    else:
        max_compress = 50.0 * max(ramp_time, 1.0)
        # frictionless while compressing: frictional spheres jam near 0.55-0.58
        # in boxes this small and then barely compress, frictionless ones only
        # near 0.64; the shear at fixed volume then erases the preparation
        system.model = dataclasses.replace(model, mu=0.0)
        reached = _compress(
            system,
            box,
            stress,
            ramp_time,
            system.time + max_compress,
            None,
            chunk,
            False,
            stop_fraction=target_fraction,
        )
        system.model = model
        if not reached:
            warnings.warn(
                f"plane_shear: the volume fraction reached only {packing_fraction(system, box):.3f} < "
                f"target_fraction = {target_fraction} after {max_compress:g} time units of compression "
                "(frictionless spheres jam near 0.64, less in small boxes); shearing at this volume.",
                RuntimeWarning,
                stacklevel=2,
            )
        for wg in (bottom, top):
            wg.control[:] = False
            wg.velocity[:] = 0.0
        bottom.velocity[0] = -wall_velocity
        top.velocity[0] = wall_velocity

        def on_chunk(s):
            pass

    gap = box.span(1)
    t0 = system.time
    t_end = t0 + strain * gap / (2.0 * wall_velocity)
    times = list(t0 + (t_end - t0) * (0.5 + 0.5 * np.arange(1, n_frames + 1) / n_frames))
    frames: list = []
    _run_until(
        system,
        t_end,
        chunk=chunk,
        on_chunk=on_chunk,
        frames=frames,
        frame_times=times,
        progress=progress,
        desc="shear",
    )
    if not frames or frames[-1].frame != system.step:
        frames.append(system.snapshot())
    params = dict(
        n_particles=n_particles,
        dim=dim,
        seed=seed,
        stress=stress,
        wall_velocity=wall_velocity,
        ramp_time=ramp_time,
        strain=strain,
        n_frames=n_frames,
        target_fraction=target_fraction,
        initial_fraction=initial_fraction,
        length=float(size[0]),
        dt=system.dt,
        **_model_params(model),
    )
    return _dataset(
        frames,
        "plane_shear",
        params,
        {
            "packing_fraction": packing_fraction(system, box),
            "gap": box.span(1),
            "target_reached": reached,
            "savage_number": (2 * wall_velocity / box.span(1)) ** 2 * (6 / math.pi) / stress,
        },
    )


def _silo_system(n_particles, dim, width, depth, model, dt, pour_top, fill_fraction=0.75):
    """A container open at the top: walls left/right (and periodic x in 3-D) and a base.

    The side walls reach ``pour_top`` above the expected fill height, so that
    the pouring region always lies between them.
    """
    grav = np.zeros(dim)
    up = dim - 1
    grav[up] = -1.0
    fill_h = (
        n_particles
        * mean_grain_volume(dim)
        / (fill_fraction * width * (depth if dim == 3 else 1.0))
    )
    height = fill_h + pour_top
    if dim == 2:
        size = np.array([width, height])
        periodic = np.array([False, False])
    else:
        rows = max(2 * round(depth / math.sqrt(3)), 2)
        size = np.array([rows * math.sqrt(3) / 2, width, height])
        periodic = np.array([True, False, False])
    system = _new_system(dim, size, periodic, model, gravity=grav, dt=dt)
    wall_ax = 0 if dim == 2 else 1
    walls = {}
    for side in (0, 1):
        wg = system.add_wall_group(side=(wall_ax, side))
        coord = -0.5 if side == 0 else width + 0.5
        if dim == 2:
            pts = wall_line(wall_ax, coord, up, -0.5, height)
        else:
            pts = wall_plane(
                wall_ax, coord, 0, (0.0, size[0]), up, (-0.5, height), p_periodic=True
            )
        system.add_particles(pts, 0.5, wall=wg)
        walls[(wall_ax, side)] = wg
    wg = system.add_wall_group(side=(up, 0))
    if dim == 2:
        pts = wall_line(up, -0.5, 0, -0.5, width + 0.5)
    else:
        pts = wall_plane(up, -0.5, 0, (0.0, size[0]), 1, (-0.5, width + 0.5), p_periodic=True)
    system.add_particles(pts, 0.5, wall=wg)
    walls[(up, 0)] = wg
    return system, walls, size, height


def _rain(
    system, rng, n_particles, size, *, pour_fraction, pour_height, gap, chunk, max_time, progress
):
    """Create grains batch by batch in a pouring region above the free surface; let them fall."""
    dim = system.dim
    up = dim - 1
    lat_lo = np.zeros(dim - 1)
    lat_hi = np.array(size[: dim - 1], float)
    lat_lo = lat_lo + 0.5
    lat_hi = lat_hi - 0.5
    area = float(np.prod(lat_hi - lat_lo))
    per_batch = max(int(pour_fraction * area * pour_height / mean_grain_volume(dim)), 1)
    placed = 0
    bar = progress_bar(total=n_particles, progress=progress, desc="raining", unit="grain")
    try:
        while placed < n_particles:
            # the free surface is the top of the grains at rest on the pile, not of
            # the ones still falling
            g = system.grains & (np.linalg.norm(system.v, axis=1) < 0.3)
            surface = float(np.max(system.x[g, up] + system.radius[g])) if g.any() else 0.0
            # and the new batch must clear every grain still in the air
            g = system.grains
            highest = float(np.max(system.x[g, up] + system.radius[g])) if g.any() else 0.0
            base = max(surface + gap, highest + 0.5)
            lo = np.concatenate([lat_lo, [base]])
            hi = np.concatenate([lat_hi, [base + pour_height]])
            k = min(per_batch, n_particles - placed, lattice_capacity(lo, hi))
            x = loose_packing(rng, k, lo, hi, min_distance=1.5)
            system.add_particles(x, polydisperse_radii(rng, k))
            placed += k
            bar.update(k)
            # wait until the batch has left the pouring region
            t_stop = system.time + max_time
            t_in = system.time
            t_fall = math.sqrt(2.0 * (pour_height + gap))
            while system.time < t_stop:
                system.run(chunk)
                new = np.arange(system.n - k, system.n)
                if float(np.max(system.x[new, up])) < base - 1.0:
                    break
                # a batch that landed on a pile reaching into the pouring region
                if (
                    system.time - t_in > t_fall
                    and float(np.max(np.linalg.norm(system.v[new], axis=1))) < 0.5
                ):
                    break
    finally:
        bar.close()


def silo(
    n_particles: int = 300,
    dim: int = 2,
    seed: int = 0,
    *,
    width: float = 10.0,
    depth: float = 6.0,
    pour_fraction: float = 0.05,
    pour_height: float = 20.0,
    gap: float = 5.0,
    max_time: float = 200.0,
    ke_threshold: float = 1e-7,
    settle_drag: float = 0.0,
    model: ContactModel | None = None,
    dt: float | None = None,
    chunk: int = 500,
    progress=None,
) -> Dataset:
    """Fill a container by raining grains under gravity, then let it come to rest (Supplement 3.4).

    2-D: side walls (vertical lines of unit spheres) ``width`` (2W) apart and a
    base, gravity along -y. 3-D: walls normal to y ``width`` apart, periodic in
    x with period ~``depth`` (L), a base, gravity along -z. Grains are created
    in batches at packing fraction ``pour_fraction`` (paper: 0.01) in a
    pouring region of height ``pour_height`` whose base is ``gap`` above the
    free surface; a new batch is created when the last one has fallen out of
    it. Once all are poured the run ends when the kinetic energy per grain
    drops below ``ke_threshold`` (paper: ``PAPER_SILO_KE_THRESHOLD`` = 1e-12)
    or after ``max_time`` more. The paper's 2-D silo is 2W = 40, H = 490; 3-D 2W = 20, L = 25,
    H = 265. Returns one frame (the settled state); the side walls carry
    ``wall_side`` bits of their axis, the base the low side of the vertical axis;
    provenance says whether the kinetic-energy criterion was met (``static``;
    a ``RuntimeWarning`` when it was not).
    ``settle_drag`` (default 0, the paper's model) adds a viscous drag on the
    grains once all have been poured, to reach rest sooner.
    """
    return _make_silo(
        n_particles,
        dim,
        seed,
        width=width,
        depth=depth,
        pour_fraction=pour_fraction,
        pour_height=pour_height,
        gap=gap,
        max_time=max_time,
        ke_threshold=ke_threshold,
        settle_drag=settle_drag,
        model=model,
        dt=dt,
        chunk=chunk,
        progress=progress,
    )[0]


def _make_silo(
    n_particles,
    dim,
    seed,
    *,
    width,
    depth,
    pour_fraction=0.05,
    pour_height=20.0,
    gap=5.0,
    max_time,
    ke_threshold,
    settle_drag=0.0,
    model,
    dt,
    chunk,
    progress,
):
    _check_common(n_particles, dim)
    model = model or ContactModel()
    rng = np.random.default_rng(seed)
    system, _walls, size, _height = _silo_system(
        n_particles, dim, width, depth, model, dt, pour_top=gap + pour_height + 5.0
    )
    _rain(
        system,
        rng,
        n_particles,
        size,
        pour_fraction=pour_fraction,
        pour_height=pour_height,
        gap=gap,
        chunk=chunk,
        max_time=max_time,
        progress=progress,
    )
    system.drag = settle_drag
    static = _run_until(
        system,
        system.time + max_time,
        chunk=chunk,
        ke_threshold=ke_threshold,
        progress=progress,
        desc="settling",
    )
    if not static:
        _warn_not_static(
            "silo", system, ke_threshold, max_time, "Raise max_time or settle_drag.", stacklevel=4
        )
    params = dict(
        n_particles=n_particles,
        dim=dim,
        seed=seed,
        width=width,
        depth=float(size[0]) if dim == 3 else None,
        pour_fraction=pour_fraction,
        pour_height=pour_height,
        gap=gap,
        max_time=max_time,
        ke_threshold=ke_threshold,
        settle_drag=settle_drag,
        dt=system.dt,
        **_model_params(model),
    )
    return _dataset(
        [system.snapshot()],
        "silo",
        params,
        {"static": bool(static), "kinetic_energy": system.kinetic_energy(), "time": system.time},
    ), system


def surface_particle_nearest_axis(system: System) -> int:
    """Index of the free-surface grain closest to the vertical mid-plane of a 2-D bed.

    A grain is on the free surface when no other grain overlaps its column
    (horizontal distance < R_i + R_j) higher up.
    """
    up = system.dim - 1
    g = np.flatnonzero(system.grains)
    x = system.x[g]
    r = system.radius[g]
    lat = x[:, :up]
    mid = np.array(
        [0.5 * (float(np.min(lat[:, a])) + float(np.max(lat[:, a]))) for a in range(up)]
    )
    order = np.argsort(np.linalg.norm(lat - mid, axis=1), kind="stable")
    for k in order:
        dl = np.linalg.norm(lat - lat[k], axis=1)
        above = (x[:, up] > x[k, up]) & (dl < r + r[k])
        if not above.any():
            return int(g[k])
    return int(g[order[0]])


def point_force(
    n_particles: int = 300,
    dim: int = 2,
    seed: int = 0,
    *,
    width: float = 20.0,
    force: float = 1.0,
    depth: float = 6.0,
    max_time: float = 200.0,
    load_time: float = 50.0,
    ke_threshold: float = 1e-7,
    model: ContactModel | None = None,
    dt: float | None = None,
    chunk: int = 500,
    progress=None,
    **silo_kw,
) -> Dataset:
    """A static bed under gravity, then a point force on the surface grain nearest the axis (Supplement 3.4).

    The bed is made by :func:`silo` (``width`` = 2W; the paper's 2-D bed is
    2W = 100, H = 50). A downward force ``force`` (F_L, paper m_p g = 1) is
    then applied to the free-surface grain nearest the vertical mid-line and
    the run continued for at most ``load_time`` until the kinetic energy per
    grain is below ``ke_threshold`` (paper 1e-12).

    Returns
    -------
    Dataset
        Two frames: 0, the bed before loading, and 1, after; provenance holds
        ``loaded_id`` (particle id with the force) and the force vector. The
        response analysis takes Delta F_n = fn(frame 1) - fn(frame 0) per contact.
    """
    ds, system = _make_silo(
        n_particles,
        dim,
        seed,
        width=width,
        depth=depth,
        max_time=max_time,
        ke_threshold=ke_threshold,
        model=model,
        dt=dt,
        chunk=chunk,
        progress=progress,
        **silo_kw,
    )
    before = system.snapshot(frame=0)
    k = surface_particle_nearest_axis(system)
    fvec = np.zeros(dim)
    fvec[dim - 1] = -float(force)
    system.set_extra_force(k, fvec)
    static = _run_until(
        system,
        system.time + load_time,
        chunk=chunk,
        ke_threshold=ke_threshold,
        progress=progress,
        desc="point force",
    )
    if not static:
        _warn_not_static(
            "point_force (after loading)",
            system,
            ke_threshold,
            load_time,
            "Raise load_time.",
            stacklevel=3,
        )
    after = system.snapshot(frame=1)
    prov = dict(ds.provenance)
    prov["protocol"] = "point_force"
    prov["parameters"] = dict(prov.get("parameters", {}), force=force, load_time=load_time)
    prov.update(
        {
            "loaded_id": int(k + 1),
            "point_force": fvec.tolist(),
            "static_after": bool(static),
            "kinetic_energy_after": system.kinetic_energy(),
        }
    )
    return Dataset([before, after], provenance=prov)
