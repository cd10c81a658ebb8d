"""MDAnalysis universes as snapshots: ``contactnet.from_mdanalysis`` (docs/positions-only.md).

MDAnalysis reads many particle formats (LAMMPS data and dumps, XYZ, DCD,
GROMACS, H5MD, ...). :func:`from_mdanalysis` turns one frame of a universe
into a :class:`~contactnet.Snapshot`; its contacts come from the particle
overlaps, from a LAMMPS ``dump local`` of the same run, or from a table of
your own. MDAnalysis is optional and imported only here.
"""

from __future__ import annotations

import numbers
import os
from collections.abc import Mapping

import numpy as np
import pandas as pd

from .._args import bad
from ..errors import DataError
from ..tables import Box, Snapshot, box_from_dimensions, find_contacts, require_mdanalysis
from ._walls import check_walls_spec, wall_mask

__all__ = ["from_mdanalysis"]

_WHO = "from_mdanalysis"


def from_mdanalysis(
    universe,
    frame: int = 0,
    *,
    radius,
    contacts=None,
    walls=None,
    periodic=False,
    origin=None,
    dim: int | None = None,
    tolerance: float = 0.0,
    columns=None,
    input_script=None,
) -> Snapshot:
    """One frame of an MDAnalysis universe as a Snapshot.

    Parameters
    ----------
    universe : MDAnalysis.Universe or AtomGroup
        The particles (an AtomGroup: a selection of them). Its trajectory is
        moved to ``frame``.
    frame : int
        Trajectory frame index (0-based, MDAnalysis's numbering). The
        snapshot's ``frame`` is the timestep when the reader records one
        (``ts.data["step"]``, LAMMPS dumps), else this index.
    radius : str, float or array_like
        The particle radii: a number for all particles; an array with one
        value per atom; or a name, looked up first as a per-atom attribute
        of the universe (``"radii"`` of a PQR file or of
        :meth:`Snapshot.to_mdanalysis`) and then in the frame's
        ``ts.data`` (the ``additional_columns`` of the LAMMPS dump reader,
        e.g. ``"radius"``). The name ``"diameter"`` is halved.
    contacts : None, "overlap", path or DataFrame
        ``None``: no contacts (call :func:`contactnet.find_contacts` later);
        ``"overlap"``: the particle overlaps (:func:`~contactnet.find_contacts`
        with ``tolerance``), forces NaN; a path: a LAMMPS ``dump local`` of
        ``compute property/local patom1 patom2`` + ``compute pair/local``
        (as for :func:`contactnet.read`, with ``columns`` / ``input_script``
        naming its columns), the frame of the same timestep; a DataFrame:
        a contacts table of your own (see :meth:`Snapshot.from_pandas`).
    walls : None, "auto" or dict
        Wall particles, as in :func:`contactnet.read`: ``{"types": [...]}``
        (numeric atom types), ``{"ids": [...]}`` or ``"auto"`` (zero
        velocity, else touching a non-periodic face).
    periodic : bool or sequence of bool
        Periodic axes. MDAnalysis does not record the boundary conditions,
        so the default is none.
    origin : sequence of float, optional
        The lower corner of the box in the universe's coordinates. MDAnalysis
        keeps only edge lengths and angles; its LAMMPS dump reader shifts the
        positions so that the corner is at 0, the default. A LAMMPS data
        file keeps the positions: pass its ``xlo ylo zlo``.
    dim : {2, 3}, optional
        2 when every z is equal (the default rule of the readers); z is then
        dropped.
    tolerance : float
        Gap still counted as a contact with ``contacts="overlap"``.
    columns, input_script
        Meaning of the ``dump local`` columns when ``contacts`` is a path.

    Returns
    -------
    Snapshot
        Positions in float64 from MDAnalysis's float32 (about 7 significant
        digits); a universe without a box gets the particles' bounding box,
        not periodic. ``time`` is MDAnalysis's ``ts.data["time"]`` when it
        has one (for a LAMMPS dump: timestep times the ``dt=`` given to the
        Universe, 1 by default).

    Raises
    ------
    ImportError
        When MDAnalysis is not installed (names ``pip install "contactnet[mdanalysis]"``).
    DataError
        When the radii cannot be found, a periodic axis is asked of a universe
        without a box, a 2-D frame's box tilts out of the plane, or the
        universe holds scaled LAMMPS dump coordinates (``xs ys zs``), which
        MDAnalysis up to 2.11 shifts the wrong way (its issue #4788).
    """
    mda = require_mdanalysis(_WHO)
    atoms = universe.atoms if isinstance(universe, mda.Universe) else universe
    if not isinstance(atoms, mda.AtomGroup):
        raise bad(
            "universe",
            _WHO,
            "an MDAnalysis Universe or AtomGroup",
            type(universe).__name__,
            cls=TypeError,
        )
    traj = atoms.universe.trajectory
    if (
        isinstance(frame, bool)
        or not isinstance(frame, numbers.Integral)
        or not 0 <= frame < len(traj)
    ):
        raise bad("frame", _WHO, f"a frame index in [0, {len(traj) - 1}]", frame)
    ts = traj[int(frame)]
    if str(getattr(traj, "lammps_coordinate_convention", "")).startswith("scaled"):
        # MDAnalysis <= 2.11 returns s L - lo for xs ys zs (MDAnalysis issue #4788): off by lo
        raise DataError(
            f"{_WHO}: MDAnalysis read scaled coordinates (xs ys zs) from this LAMMPS dump, which it "
            "shifts by the box's lower corner the wrong way (MDAnalysis issue #4788), and it keeps no "
            'corner to undo that. Read the dump with contactnet.read(path, contacts="overlap"), or '
            "dump x y z."
        )
    check_walls_spec(walls)
    x = np.asarray(atoms.positions, dtype=np.float64)
    n = len(x)
    r = _radii(atoms, ts, radius, n)
    if dim is None:
        dim = 2 if n > 1 and np.all(x[:, 2] == x[0, 2]) else 3
    if dim not in (2, 3):
        raise bad("dim", _WHO, "2, 3 or None", dim)
    per = np.broadcast_to(np.asarray(periodic, dtype=bool), (dim,))
    dims = ts.dimensions
    if dims is None or np.any(np.asarray(dims[:3]) <= 0):
        if per.any():
            raise DataError(
                f"{_WHO}: the universe has no box, so no axis can be periodic. Got periodic={periodic!r}."
            )
        lo = (x - r[:, None]).min(axis=0) if n else np.zeros(3)
        hi = (x + r[:, None]).max(axis=0) if n else np.ones(3)
        box = Box(lo[:dim], hi[:dim])
    else:
        box = box_from_dimensions(dims, np.zeros(3) if origin is None else origin, per, dim)

    parts = {
        "id": np.asarray(atoms.ids, dtype=np.int64)
        if hasattr(atoms, "ids")
        else atoms.indices + 1,
        "type": _numeric_types(atoms, n),
        "radius": r,
    }
    for k, a in enumerate("xyz"[:dim]):
        parts[a] = x[:, k]
    for has, name, cols in (
        (ts.has_velocities, "velocities", ("vx", "vy", "vz")),
        (ts.has_forces, "forces", ("fx", "fy", "fz")),
    ):
        if has:
            v = np.asarray(getattr(atoms, name), dtype=np.float64)
            for k, c in enumerate(cols[:dim]):
                parts[c] = v[:, k]
    parts["wall"] = wall_mask(walls, parts, box.lo, box.hi, box.periodic)
    step = int(ts.data["step"]) if "step" in ts.data else int(ts.frame)
    where = getattr(traj, "filename", None) or type(traj).__name__
    source = f"MDAnalysis {os.path.basename(str(where))}"
    table = None
    if isinstance(contacts, pd.DataFrame | Mapping):
        table = contacts
    elif contacts is not None and not (isinstance(contacts, str) and contacts == "overlap"):
        if not isinstance(contacts, str | os.PathLike):
            raise bad(
                "contacts",
                _WHO,
                'None, "overlap", a path to a LAMMPS dump local or a DataFrame',
                type(contacts).__name__,
                cls=TypeError,
            )
        table = _dump_local_contacts(contacts, step, parts, box, columns, input_script)
    snap = Snapshot.from_pandas(
        parts, table, box, frame=step, time=ts.data.get("time"), source=source
    )
    if isinstance(contacts, str) and contacts == "overlap":
        snap = find_contacts(snap, tolerance)
    return snap


def _radii(atoms, ts, radius, n: int) -> np.ndarray:
    if isinstance(radius, str):
        if hasattr(atoms, radius):
            r = np.asarray(getattr(atoms, radius), dtype=np.float64)
        elif radius in ts.data:
            r = np.asarray(ts.data[radius], dtype=np.float64)
        else:
            extra = sorted(k for k in ts.data if k not in ("step", "time", "dt"))
            raise DataError(
                f"{_WHO}: the universe has no per-atom attribute or frame data {radius!r} for the radii "
                f"(frame data: {extra or 'none'}). Give radius= a number or an array, or read a LAMMPS "
                'dump with additional_columns=["radius"].'
            )
        if radius == "diameter":
            r = r / 2
    elif isinstance(radius, numbers.Real) and not isinstance(radius, bool):
        r = np.full(n, float(radius))
    else:
        try:
            r = np.asarray(radius, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise bad(
                "radius", _WHO, "a number, an array or an attribute name", radius, cls=TypeError
            ) from None
    if r.shape != (n,):
        raise bad("radius", _WHO, f"one value per atom ({n})", f"{r.size} values")
    return r


def _numeric_types(atoms, n: int) -> np.ndarray:
    """Atom types as int32: numeric strings as they are, names numbered 1.. in sorted order."""
    if not hasattr(atoms, "types"):
        return np.ones(n, np.int32)
    t = np.asarray(atoms.types).astype(str)
    try:
        return t.astype(np.int64).astype(np.int32)
    except ValueError:
        codes = np.unique(t, return_inverse=True)[1]
        return (codes + 1).astype(np.int32)


def _dump_local_contacts(path, step: int, parts: dict, box, columns, input_script) -> dict:
    """The contacts of timestep ``step`` in a LAMMPS dump local, on these particles."""
    from ._atoms import iter_series
    from ._scan import expand_paths
    from ._script import parse_script
    from .lammps import (
        _HINT,
        FMT_LOCAL,
        _ensure_required,
        _local_frame,
        resolve_local_columns,
    )

    script = parse_script(input_script) if input_script else None
    granular = script is None or script.pair_style is None or "gran" in script.pair_style
    seen = []
    for block in iter_series(expand_paths(path), FMT_LOCAL):
        seen.append(block.timestep)
        if block.timestep != step:
            continue
        kw = resolve_local_columns(block.columns, columns, script)
        _ensure_required(block, kw, _HINT)
        return _local_frame(block, kw, parts, box, granular)
    shown = ", ".join(map(str, seen[:6])) + (", ..." if len(seen) > 6 else "")
    raise DataError(
        f"{_WHO}: the dump local {str(path)!r} has no frame of timestep {step} "
        f"(it has {shown or 'none'})."
    )
