"""Which particles are walls: the ``walls=`` option of every reader.

``walls`` may be

* not given — :data:`DEFAULT_WALLS`: ``"auto"`` by the evidence of motion
  only (rules 1 and 2 below), never the box-face guess of rule 3, which a
  reader applies only when asked for ``walls="auto"`` explicitly;
* ``None`` — no wall particles, unless the source itself marks fixed bodies
  (YADE's ``dynamic`` flag);
* ``False`` — no wall particles at all, not even the source's fixed bodies;
* ``{"types": [...]}`` and/or ``{"ids": [...]}`` — those particles;
* ``"auto"`` — detected, in this order of evidence:

  1. a fixed flag in the source (YADE ``dynamic == 0``), used alone when present;
  2. otherwise a particle is a wall when every velocity component it has in
     the frame is exactly 0 (engines do not integrate fixed particles, so
     their velocity stays exactly 0; a moving particle is never exactly 0 in
     all components) **and**, when the particle file holds two or more
     frames, its position is identical in all of them;
  3. with neither velocities nor two frames, a particle is a wall when it
     touches a non-periodic face of the box (centre within its radius of the
     face), which suits shrink-wrapped boxes.

  When the evidence marks every particle of a frame (a packing frozen in all
  dumped frames, or a first frame where nothing moves yet and there is one
  frame), there is no grain to be walled in: "auto" then marks no walls.

  Limits: walls that move (a compressing piston) are not "auto" walls: name
  them by type or id.

Wall sides follow docs/definitions.md §5 in :meth:`Snapshot.wall_sides`; readers only
add an explicit ``wall_side`` for virtual walls (LIGGGHTS meshes).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import ParameterError

__all__ = ["DEFAULT_WALLS", "check_walls_spec", "static_ids", "wall_mask"]


class _DefaultAuto(str):
    """``"auto"`` as the readers' default: equal to ``"auto"``, without the box-face guess."""

    __slots__ = ()

    def __reduce__(self):  # pickles (worker processes) back to the one default
        return (_default_walls, ())


def _default_walls():
    return DEFAULT_WALLS


#: The ``walls=`` value when the user gives none: ``"auto"`` from the source's
#: fixed flag or from particles that never move (rules 1-2), not from the box
#: faces (rule 3).
DEFAULT_WALLS = _DefaultAuto("auto")


def check_walls_spec(walls) -> None:
    """Raise ValueError for a ``walls=`` value that is none of the documented forms."""
    if walls is None or walls is False or walls == "auto":
        return
    if isinstance(walls, Mapping) and walls and set(walls) <= {"types", "ids"}:
        for k, v in walls.items():
            try:
                np.asarray(list(v), dtype=np.int64)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"The 'walls' parameter's '{k}' must be a list of integers. Got {v!r} instead."
                ) from None
        return
    raise ParameterError(
        "The 'walls' parameter must be None, False, 'auto', or a dict with 'types' and/or 'ids' lists "
        f"(e.g. walls={{'types': [2]}}). Got {walls!r} instead."
    )


def static_ids(position_frames) -> np.ndarray | None:
    """Ids whose position is identical in every frame of ``position_frames``.

    Parameters
    ----------
    position_frames : iterable of (ids, positions)
        One entry per frame.

    Returns
    -------
    numpy.ndarray or None
        Sorted ids present and unmoved in all frames; None with fewer than two frames.
    """
    ref_ids = ref_x = None
    still = None
    nframes = 0
    for ids, x in position_frames:
        order = np.argsort(ids, kind="stable")
        ids, x = np.asarray(ids)[order], np.asarray(x)[order]
        nframes += 1
        if ref_ids is None:
            ref_ids, ref_x = ids, x
            still = np.ones(len(ids), bool)
            continue
        assert ref_x is not None  # set with ref_ids from the first frame
        pos = np.searchsorted(ids, ref_ids).clip(0, max(len(ids) - 1, 0))
        found = (ids[pos] == ref_ids) if len(ids) else np.zeros(len(ref_ids), bool)
        same = found.copy()
        same[found] = np.all(x[pos[found]] == ref_x[found], axis=1)
        still &= same
    if nframes < 2 or ref_ids is None:
        return None
    return ref_ids[still]


def wall_mask(
    walls, parts: Mapping, box_lo, box_hi, periodic, *, fixed=None, static=None
) -> np.ndarray:
    """Boolean wall flag per particle row.

    Parameters
    ----------
    walls : None, "auto" or dict
        See the module docstring.
    parts : mapping of column -> array
        At least ``id``, ``type``, positions ``x y z``, ``radius``; velocities
        ``vx vy vz`` when the source has them.
    box_lo, box_hi, periodic : array_like
        The box, per axis of the dimension used.
    fixed : numpy.ndarray of bool, optional
        The source's own fixed flag (YADE).
    static : numpy.ndarray, optional
        Ids that never move between frames (from :func:`static_ids`).
    """
    ids = np.asarray(parts["id"])
    n = len(ids)
    if walls is False:
        return np.zeros(n, bool)
    if walls is None:
        return np.asarray(fixed, bool) if fixed is not None else np.zeros(n, bool)
    if isinstance(walls, Mapping):
        m = np.zeros(n, bool)
        no_type = parts.get("_no_type")  # contactnet.io._core.NO_TYPE: the file has no type column
        if "types" in walls and no_type is not None:
            raise no_type.error(
                f"walls={{'types': {list(walls['types'])}}} needs the particle types, but the file "
                "has no 'type' column (every particle would be type 1); add the type to the export, "
                "or name the walls by id: walls={'ids': [...]}"
            )
        if "types" in walls:
            m |= np.isin(
                np.asarray(parts["type"]), np.asarray(list(walls["types"]), dtype=np.int64)
            )
        if "ids" in walls:
            m |= np.isin(ids, np.asarray(list(walls["ids"]), dtype=np.int64))
        return m
    # "auto"
    if fixed is not None:
        return np.asarray(fixed, bool)
    vel = [parts[k] for k in ("vx", "vy", "vz") if k in parts]
    have_evidence = False
    m = np.ones(n, bool)
    if vel:
        have_evidence = True
        for v in vel:
            m &= np.asarray(v) == 0
    if static is not None:
        have_evidence = True
        m &= np.isin(ids, static)
    if have_evidence:
        return m if not m.all() else np.zeros(n, bool)  # all "walls": nothing moves yet, no walls
    if isinstance(walls, _DefaultAuto):
        return np.zeros(n, bool)  # the box-face guess only when walls="auto" is asked for
    lo, hi = np.asarray(box_lo), np.asarray(box_hi)
    r = np.asarray(parts["radius"])
    m = np.zeros(n, bool)
    for ax, a in enumerate("xyz"[: len(lo)]):
        if periodic[ax]:
            continue
        c = np.asarray(parts[a])
        m |= (c - lo[ax] <= r * (1 + 1e-9)) | (hi[ax] - c <= r * (1 + 1e-9))
    return m if not m.all() else np.zeros(n, bool)


# ------------------------------------------------------------ virtual walls
def face_ids(n: np.ndarray, group: np.ndarray, base_id: int) -> np.ndarray:
    """Virtual wall id of each particle-wall contact.

    ``n`` (m, dim) is the unit vector from the particle to its contact point;
    ``group`` the engine's wall body (mesh index, YADE body rank). A face is
    a group and the dominant axis and sign of ``n``:
    ``base_id + 6 * group + 2 * axis + (n[axis] > 0)``.
    """
    axis = np.abs(n).argmax(axis=1) if len(n) else np.zeros(0, np.int64)
    side = (n[np.arange(len(n)), axis] > 0).astype(np.int64) if len(n) else np.zeros(0, np.int64)
    return base_id + 6 * np.asarray(group, np.int64) + 2 * axis + side


def virtual_particles(
    wid: np.ndarray,
    base_id: int,
    radius: np.ndarray,
    cp: np.ndarray,
    force_on_particles: dict | None,
    columns,
) -> dict:
    """One wall particle per face id in ``wid``.

    Parameters
    ----------
    wid : numpy.ndarray
        Face id per contact (:func:`face_ids`).
    radius : numpy.ndarray
        Radius of the particle of each contact.
    cp : numpy.ndarray, shape (m, 3)
        Contact points.
    force_on_particles : dict or None
        ``{"fx": ..., ...}`` force on the particle of each contact.
    columns : collection of str
        Optional particle columns present (``vx`` ... ``fz``): filled so the
        table keeps one schema. A face's force is minus the sum of the forces
        on its particles (Newton's third law); its velocity is 0 (walls at rest).

    Returns
    -------
    dict
        Particle columns: id, type 0, position = mean contact point, radius =
        mean radius of the face's particles, wall True, ``wall_side`` low
        (bit ``2 axis``) when the face lies below its particles, else high.
    """
    uw, inv = np.unique(wid, return_inverse=True)
    cnt = np.bincount(inv, minlength=len(uw)).astype(np.float64)
    virt = {"id": uw, "type": np.zeros(len(uw), np.int64), "wall": np.ones(len(uw), bool)}
    virt["radius"] = np.bincount(inv, radius, minlength=len(uw)) / cnt if len(uw) else np.zeros(0)
    for q, a in enumerate("xyz"):
        virt[a] = np.bincount(inv, cp[:, q], minlength=len(uw)) / cnt if len(uw) else np.zeros(0)
    ax = (uw - base_id) % 6 // 2
    sd = (uw - base_id) % 2
    virt["wall_side"] = (1 << (2 * ax + sd)).astype(np.int8)
    for a in "xyz":
        if f"f{a}" in columns:
            f = (force_on_particles or {}).get(f"f{a}")
            virt[f"f{a}"] = (
                -np.bincount(inv, f, minlength=len(uw)) if f is not None else np.zeros(len(uw))
            )
        if f"v{a}" in columns:
            virt[f"v{a}"] = np.zeros(len(uw))
    return virt
