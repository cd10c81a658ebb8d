"""LIGGGHTS: ``dump custom`` particles + ``compute pair/gran/local`` (+ ``wall/gran/local``).

Conventions (from LIGGGHTS-PUBLIC 3.8 ``compute_pair_gran_local.cpp`` and
checked on the bundled real dumps, ``data_samples/liggghts/``):

* The columns come in an order fixed by the code, not by the keyword order:
  ``pos`` (6: x_i, x_j, both wrapped into the box), ``vel`` (6), ``id`` (3:
  i, j written as floats, and a periodic flag), ``force`` (3: total force on
  i), ``force_normal`` (3), ``force_tangential`` (3), ``torque`` (3),
  ``history`` (pair-style dependent), ``contactArea``, ``delta`` (overlap),
  ``contactPoint`` (3), ``heatFlux``. Which blocks are present depends on
  the keywords; with none, ``pos vel id force torque history contactArea``.
  The keyword list comes from ``columns=`` or the script/log.
* Only touching pairs are listed. The normal is computed from the particle
  positions through the minimum image (pairs across a periodic boundary carry
  positions a box length apart). ``fn = max(-F.n, 0)`` with ``F`` the force
  on i and ``n`` from i to j; ``ft = |F - (F.n) n|``.
* ``compute wall/gran/local`` (mesh walls): ``pos`` is the contact point then
  the particle position, ``id`` is (mesh index, triangle id, particle id),
  ``force`` the force on the particle, ``delta`` its overlap. Each face of a
  mesh (contacts grouped by mesh and by the dominant axis and sign of the
  direction from particle to contact point) becomes one virtual wall
  particle: id ``max particle id + 1 + 6*mesh + 2*axis + (direction > 0)``,
  type 0, at the mean contact point, radius the mean radius of the particles
  touching it, ``wall_side`` low when the wall lies below its particles along
  that axis, high otherwise. The contact normal is the engine's geometry
  (particle to contact point), not the virtual particle's position.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ..errors import FormatError, ParameterError
from ..tables import WALL_SIDE_RULE, Snapshot, id_rows
from ._atoms import (
    int_column,
    iter_series,
    matched_frames,
    particle_matcher,
    prefetch_series,
    static_from_blocks,
)
from ._core import (
    POS_EPS,
    POS_ERR,
    FrameMatcher,
    build_snapshot,
    check_against_particles,
    check_finite,
    expand_paths,
    printed_eps,
)
from ._scan import Block, parse_numeric
from ._script import parse_script
from ._walls import check_walls_spec, face_ids, virtual_particles, wall_mask

__all__ = ["COMMON_KEYWORDS", "infer_keywords", "iter_read_liggghts", "sniff_liggghts"]

FMT_PAIR = "liggghts pair/gran/local"
FMT_WALL = "liggghts wall/gran/local"

_BLOCKS = [
    ("pos", 6),
    ("vel", 6),
    ("id", 3),
    ("force", 3),
    ("force_normal", 3),
    ("force_tangential", 3),
    ("torque", 3),
    ("history", None),
    ("contactArea", 1),
    ("delta", 1),
    ("contactPoint", 3),
    ("heatFlux", 1),
]
_DEFAULT = ["pos", "vel", "id", "force", "torque", "history", "contactArea"]
_NAMES_PAIR = {
    "pos": ["x1", "y1", "z1", "x2", "y2", "z2"],
    "vel": ["vx1", "vy1", "vz1", "vx2", "vy2", "vz2"],
    "id": ["id1", "id2", "periodic"],
    "force": ["fx", "fy", "fz"],
    "force_normal": ["fnx", "fny", "fnz"],
    "force_tangential": ["ftx", "fty", "ftz"],
    "torque": ["tx", "ty", "tz"],
    "contactArea": ["area"],
    "delta": ["delta"],
    "contactPoint": ["cx", "cy", "cz"],
    "heatFlux": ["heatflux"],
}
_NAMES_WALL = dict(
    _NAMES_PAIR,
    pos=["cx", "cy", "cz", "x1", "y1", "z1"],
    vel=["wvx", "wvy", "wvz", "vx1", "vy1", "vz1"],
    id=["mesh", "tri", "id1"],
)
_WALL_SIDE_BITS = {"low": 0, "high": 1}


#: Keyword sets tried, in this order, when neither ``columns=`` nor a script names the
#: columns of a pair/gran/local dump (the default set first; each made by LIGGGHTS 3.8.0 for
#: the tests). A file fits one when its column count is the set's and its rows show the
#: set's ``id`` block (two integer ids >= 1, then a 0/1 periodic flag) and ``pos`` block
#: (inside the box bounds) where the set puts them.
COMMON_KEYWORDS = [
    [],
    ["pos", "id", "force"],
    ["pos", "id", "force", "delta"],
    ["pos", "id", "force", "contactArea"],
    ["pos", "vel", "id", "force"],
    ["pos", "id", "force_normal", "force_tangential"],
    ["pos", "id", "force", "force_normal", "force_tangential", "delta"],
    ["pos", "id", "force", "delta", "contactPoint"],
    ["id", "force"],
    ["id", "force", "delta"],
    ["id", "force", "contactArea"],
]
_COMPUTE_COL = re.compile(r"c_([A-Za-z0-9_\-]+)\[(\d+)\]")


def _one_compute(columns: list[str]) -> str | None:
    """The compute ID when the columns are exactly ``c_ID[1] ... c_ID[n]``, else None."""
    found = [_COMPUTE_COL.fullmatch(c) for c in columns]
    if not found or not all(found):
        return None
    ms = [m for m in found if m is not None]  # all of them, as all(found)
    if len({m.group(1) for m in ms}) != 1:
        return None
    if [int(m.group(2)) for m in ms] != list(range(1, len(ms) + 1)):
        return None
    return ms[0].group(1)


def fitting_keywords(ncols: int, rows: np.ndarray, lo, hi) -> list[list[str]]:
    """The :data:`COMMON_KEYWORDS` sets whose layout the rows (n x ncols) show."""
    out = []
    span = np.asarray(hi, float) - np.asarray(lo, float)
    for kws in COMMON_KEYWORDS:
        try:
            names = expand_keywords(kws, ncols, _NAMES_PAIR)
        except ValueError:
            continue
        if len(names) != ncols:
            continue
        if not len(rows):  # an empty frame shows nothing but the width
            out.append(kws)
            continue
        q = names.index("id1")
        ids, flag = rows[:, q : q + 2], rows[:, q + 2]
        if not (
            np.all(ids == np.round(ids)) and np.all(ids >= 1) and np.all(ids[:, 0] != ids[:, 1])
            and np.all((flag == 0) | (flag == 1))
        ):  # fmt: skip
            continue
        if "x1" in names:
            pos = rows[:, :6].reshape(-1, 2, 3)
            tol = 1e-3 * span + 1e-12
            if np.any(pos < np.asarray(lo) - tol) or np.any(pos > np.asarray(hi) + tol):
                continue
        out.append(kws)
    return out


def sniff_liggghts(path, head: bytes) -> bool:
    """A dump local whose columns are one compute's ``c_ID[1..n]`` and whose first rows
    show a pair/gran/local layout (:func:`fitting_keywords`)."""
    text = head.decode("ascii", "replace").split("\n")
    if len(head) >= 8192:
        text = text[:-1]  # the last line may be cut
    k = 0
    while k < len(text):
        if text[k].startswith("ITEM: ENTRIES"):
            cols = text[k].split()[2:]
            if _one_compute(cols) is None:
                return False
            bounds = []
            for b in range(k - 1, max(k - 5, -1), -1):
                if text[b].startswith("ITEM: BOX BOUNDS"):
                    bounds = [ln.split()[:2] for ln in text[b + 1 : b + 4]]
                    break
            rows = []
            for ln in text[k + 1 : k + 21]:
                if ln.startswith("ITEM:"):
                    break
                rows.append(ln.split())
            if rows and len(bounds) == 3:
                try:
                    arr = np.array(rows, dtype=float)
                    lo, hi = np.array(bounds, dtype=float).T
                except ValueError:
                    return False
                if arr.ndim != 2 or arr.shape[1] != len(cols):
                    return False
                return bool(fitting_keywords(len(cols), arr, lo, hi))
        k += 1
    return False


def infer_keywords(block: Block, arr: np.ndarray, parts: dict, box) -> list[str]:
    """The keywords of a pair/gran/local dump given without columns= or script.

    The rows' layout selects among :data:`COMMON_KEYWORDS`; where two sets differ only
    in ``delta`` against ``contactArea``, the one column that equals ``r_i + r_j - d``
    (the particles file's overlap) is ``delta``.
    """
    cid = _one_compute(block.columns)
    name = f"compute '{cid}'" if cid else "the compute"
    tried = "; ".join(" ".join(k) or "(default)" for k in COMMON_KEYWORDS)
    if cid is None:
        raise block.where.error(
            f"the columns {' '.join(block.columns[:4])} ... are not one compute's c_ID[1..n], so no "
            "pair/gran/local layout can be recognised; pass columns=[<keywords>] or input_script=",
            block.header_line,
        )
    fits = fitting_keywords(len(block.columns), arr[:50], block.box.lo, block.box.hi)
    if len(fits) > 1 and len(arr):
        fits = [k for k in fits if _delta_fits(k, arr, parts, box) is not False]
    if len(fits) == 1 or (fits and not len(arr)):
        return fits[0]
    if not fits:
        raise block.where.error(
            f"the {len(block.columns)} columns of {name} fit none of the common pair/gran/local "
            f"keyword sets ({tried}); the file may be a LAMMPS dump (pass format='lammps' with "
            "input_script=) or LIGGGHTS with other keywords (pass format='liggghts' with "
            "columns=[<keywords>] or input_script=)",
            block.header_line,
        )
    alts = " / ".join(" ".join(k) or "(default)" for k in fits)
    raise block.where.error(
        f"the {len(block.columns)} columns of {name} fit several pair/gran/local keyword sets "
        f"({alts}); pass columns=[<keywords>] or input_script= (the script or log with the "
        "compute line)",
        block.header_line,
    )


def _delta_fits(kws, arr, parts, box):
    """True when the set's ``delta`` column is the overlap, False when its ``delta`` is not, or its
    ``contactArea`` column is; None when the set has neither."""
    names = expand_keywords(kws, arr.shape[1], _NAMES_PAIR)
    q = (
        names.index("delta")
        if "delta" in names
        else names.index("area")
        if "area" in names
        else None
    )
    if q is None:
        return None
    qi = names.index("id1")
    ri = id_rows(parts["id"], arr[:, qi].astype(np.int64))
    rj = id_rows(parts["id"], arr[:, qi + 1].astype(np.int64))
    if (ri < 0).any() or (rj < 0).any():
        return None
    dim = box.dim
    d = box.minimum_image_columns([parts[a][rj] - parts[a][ri] for a in "xyz"[:dim]])
    rsum = parts["radius"][ri] + parts["radius"][rj]
    gap = rsum - np.sqrt(sum(v * v for v in d))
    tol = 2 * float(np.sum(parts[POS_ERR][:dim])) + 1e-5 * rsum
    is_delta = bool(np.all(np.abs(arr[:, q] - gap) <= tol))
    return is_delta if "delta" in names else not is_delta


def expand_keywords(
    keywords: list[str], ncols: int, names: dict, where: str | None = None
) -> list[str]:
    """Column names of a pair/wall gran local compute, in the code's fixed block order.

    ``ncols`` (the largest ``c_ID[k]`` of the dump) sizes the ``history`` block;
    ``where``, when given, prefixes the ValueError raised for keywords that do
    not fit.
    """
    pre = f"{where}: " if where else ""
    kws = [k for k in keywords if k in names or k == "history" or k == "ms_id"]
    if not kws:
        kws = list(_DEFAULT)
    present = set(kws)
    unknown = [k for k in keywords if k not in names and k not in ("history", "ms_id")]
    if unknown:
        raise FormatError(
            f"{pre}unknown pair/gran/local keyword(s) {unknown}; known: {[b for b, _ in _BLOCKS]}."
        )
    fixed = sum(n for b, n in _BLOCKS if b in present and n is not None)
    out = []
    for b, _n in _BLOCKS:
        if b not in present:
            continue
        if b == "history":
            nh = ncols - fixed
            if nh < 0:
                raise FormatError(
                    f"{pre}the keywords {kws} need at least {fixed} columns, the dump has {ncols}."
                )
            out += [f"h{k + 1}" for k in range(nh)]
        else:
            out += names[b]
    return out


def _column_map(block: Block, keywords, names, script=None) -> dict:
    style = block.fmt.split()[-1]
    ids = set()
    ks = []
    for c in block.columns:
        m = re.fullmatch(r"c_([A-Za-z0-9_\-]+)\[(\d+)\]", c)
        if not m:
            raise block.where.error(
                f"expected columns named c_ID[k] (a compute {style} array), found '{c}'",
                block.header_line,
            )
        ids.add(m.group(1))
        ks.append(int(m.group(2)))
    if len(ids) != 1:
        raise block.where.error(
            f"expected the columns of one compute, found computes {sorted(ids)}", block.header_line
        )
    cid = ids.pop()
    kw = keywords.get(cid) if isinstance(keywords, dict) else keywords
    if kw is None and script is not None:
        raise block.where.error(
            script.not_found(cid) + f"; or pass columns=[<keywords of {cid}>]", block.header_line
        )
    if kw is None:
        raise block.where.error(
            f"the meaning of the columns of compute '{cid}' is unknown; pass input_script= (the script or log "
            f"with `compute {cid} ... {style} <keywords>`) or columns=[<keywords>] "
            "(e.g. ['pos', 'id', 'force', 'delta'])",
            block.header_line,
        )
    try:
        full = expand_keywords(list(kw), max(ks), names)
    except ValueError as e:
        raise block.where.error(str(e), block.header_line) from None
    out = {}
    for q, k in enumerate(ks):
        if k > len(full):
            raise block.where.error(
                f"column c_{cid}[{k}] does not exist: the keywords {list(kw)} give {len(full)} "
                "columns",
                block.header_line,
            )
        out[full[k - 1]] = q
    return out


def _pair_frame(block, col, parts, box) -> dict:
    arr = parse_numeric(block)
    check_finite(arr, block.where, block.data_line, block.columns)
    if "id1" not in col or "id2" not in col:
        raise block.where.error(
            "the compute has no 'id' keyword: the pair ids are needed", block.header_line
        )
    i = int_column(block, arr, col["id1"], "particle id")
    j = int_column(block, arr, col["id2"], "particle id")
    dim = box.dim
    ri, rj = _rows(block, parts, i, j)
    x = np.column_stack([parts[a] for a in "xyz"[:dim]])
    d = box.minimum_image(x[rj] - x[ri]) if len(i) else np.zeros((0, dim))
    dist = np.linalg.norm(d, axis=1)
    bad = dist == 0
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        raise block.where.error(
            f"particles {i[r]} and {j[r]} are at the same position", block.data_line + r
        )
    n = d / dist[:, None]
    _check_geometry(block, col, arr, parts, box, i, j, ri, rj, dist)
    out = _contact_columns(i, j, n, arr, col, dim)
    if all(k in col for k in ("cx", "cy", "cz")):
        for a in "xyz":
            out[f"c{a}"] = arr[:, col[f"c{a}"]]
    return out


def _check_geometry(block, col, arr, parts, box, i, j, ri, rj, dist) -> None:
    """The compute's ``pos`` (else ``delta``) against the particles file.

    ``pos`` holds both centres: each must be the particle's position through
    the minimum image, within the rounding of both files (a coordinate of
    the particles file within ``pos_err`` per axis, see
    :func:`~contactnet.io._core.position_error`, one of this file within
    ``eps |x|``). ``delta`` must be ``r_i + r_j - |x_j - x_i|`` within
    ``2 sum(pos_err)`` (the distance) ``+ eps (r_i + r_j + delta)``.
    """
    dim = box.dim
    axes = "xyz"[:dim]
    perr = parts[POS_ERR][:dim]
    if all(f"{a}{k}" in col for a in axes for k in "12"):
        qs = [col[f"{a}{k}"] for k in "12" for a in axes]
        eps = printed_eps(block.data, qs)
        off = np.zeros(len(i))
        tol = float(np.sum(perr))
        for k, rows in (("1", ri), ("2", rj)):
            here = [arr[:, col[f"{a}{k}"]] for a in axes]
            gap = box.minimum_image_columns(
                [h - parts[a][rows] for h, a in zip(here, axes, strict=True)]
            )
            off = np.maximum(off, np.sqrt(sum(g * g for g in gap)))
            tol = tol + eps * sum(np.abs(h) for h in here) / 2
        check_against_particles(
            block.where,
            block.data_line,
            i,
            j,
            off,
            np.zeros(len(i)),
            tol * (1 + 1e-9),
            "distance from the pos centres to the particle positions",
        )
    elif "delta" in col:
        delta = arr[:, col["delta"]]
        rsum = parts["radius"][ri] + parts["radius"][rj]
        eps = max(parts[POS_EPS], printed_eps(block.data, [col["delta"]]))
        tol = 2 * float(np.sum(perr)) + eps * (rsum + np.abs(delta))
        check_against_particles(
            block.where,
            block.data_line,
            i,
            j,
            delta,
            rsum - dist,
            tol * (1 + 1e-9),
            "delta column",
        )


def _contact_columns(i, j, n, arr, col, dim) -> dict:
    """Ids, unit normal (i to j), forces and overlap of one block of contact rows."""
    out = {"i": i, "j": j}
    for q, a in enumerate("xyz"[:dim]):
        out[f"n{a}"] = n[:, q]
    if dim == 2:
        out["nz"] = np.zeros(len(i))
    _forces(out, arr, col, n, dim, "f")
    if "delta" in col:
        out["overlap"] = arr[:, col["delta"]]
    return out


def _forces(out, arr, col, n, dim, pre):
    m = len(n)
    if all(k in col for k in ("fx", "fy", "fz")):
        F = np.column_stack([arr[:, col[k]] for k in ("fx", "fy", "fz")])[:, :dim]
    elif all(k in col for k in ("fnx", "fny", "fnz", "ftx", "fty", "ftz")):
        F = np.column_stack(
            [
                arr[:, col[a]] + arr[:, col[b]]
                for a, b in (("fnx", "ftx"), ("fny", "fty"), ("fnz", "ftz"))
            ]
        )[:, :dim]
    else:
        return
    fdotn = np.einsum("ij,ij->i", F, n)
    out["fn"] = np.maximum(-fdotn, 0.0)
    out["ft"] = np.linalg.norm(F - fdotn[:, None] * n, axis=1)
    for q, a in enumerate("xyz"[:dim]):
        out[f"f{a}"] = F[:, q]
    if dim == 2:
        out["fz"] = np.zeros(m)


def _rows(block, parts, i, j):
    out = []
    for v in (i, j):
        if v is None:
            continue
        rows = id_rows(parts["id"], v)
        unknown = rows < 0
        if unknown.any():
            r = int(np.flatnonzero(unknown)[0])
            raise block.where.error(
                f"the contact names particle {v[r]}, which is not in the particles frame of the "
                "same timestep",
                block.data_line + r,
            )
        out.append(rows)
    return out


def _wall_frame(block, col, parts, box, base_id):
    """Particle-mesh contacts and their virtual wall particles."""
    arr = parse_numeric(block)
    check_finite(arr, block.where, block.data_line, block.columns)
    dim = box.dim
    need = [k for k in ("id1", "cx", "cy", "cz") if k not in col]
    if need:
        raise block.where.error(
            "wall/gran/local needs the 'pos' and 'id' keywords (contact point and particle id)",
            block.header_line,
        )
    pid = int_column(block, arr, col["id1"], "particle id")
    mesh = (
        int_column(block, arr, col["mesh"], "mesh index")
        if "mesh" in col
        else np.zeros(len(pid), np.int64)
    )
    (rp,) = _rows(block, parts, pid, None)
    x = np.column_stack([parts[a] for a in "xyz"[:dim]])
    cp = np.column_stack([arr[:, col[f"c{a}"]] for a in "xyz"])
    d = box.minimum_image(cp[:, :dim] - x[rp]) if len(pid) else np.zeros((0, dim))
    dist = np.linalg.norm(d, axis=1)
    if (dist == 0).any():
        r = int(np.flatnonzero(dist == 0)[0])
        raise block.where.error(
            "a wall contact point coincides with the particle centre", block.data_line + r
        )
    n = d / dist[:, None]
    wid = face_ids(n, mesh, base_id)
    out = _contact_columns(pid, wid, n, arr, col, dim)
    for a in "xyz":
        out[f"c{a}"] = cp[:, "xyz".index(a)]
    virt = virtual_particles(wid, base_id, parts["radius"][rp], cp, out, parts)
    for a in "xyz":
        if f"v{a}" in parts and f"wv{a}" in col:
            # the compute's wall velocity, averaged over the face's contacts
            inv = np.searchsorted(virt["id"], wid)
            cnt = np.bincount(inv, minlength=len(virt["id"]))
            virt[f"v{a}"] = np.bincount(inv, arr[:, col[f"wv{a}"]], minlength=len(cnt)) / cnt
    return out, virt


def _script_keywords(script, style):
    return (
        {cid: kws for cid, (st, kws) in script.computes.items() if st == style} if script else {}
    )


def iter_read_liggghts(
    path,
    *,
    particles=None,
    columns=None,
    walls=None,
    input_script=None,
    frames=None,
    wall_contacts=None,
    wall_columns=None,
    dim: int | None = None,
    progress_callback=None,
    allow_truncated: bool = False,
) -> Iterator[Snapshot]:
    """Yield one Snapshot per frame of a LIGGGHTS ``compute pair/gran/local`` dump.

    Parameters
    ----------
    path : str, path-like, list or glob pattern
        ``dump local`` file(s) of ``compute pair/gran/local``.
    particles : str, path-like, list or glob pattern
        ``dump custom`` file(s) with id, positions and radius (see the LAMMPS reader).
    columns : list of str or dict, optional
        The compute's keywords (``["pos", "id", "force", "delta"]``), or
        ``{compute ID: keywords}``; read from ``input_script`` when omitted.
    walls : None, "auto" or dict
        Wall particles (see :mod:`contactnet.io._walls`).
    input_script : str or path-like, optional
        Input script or log with the ``compute`` lines.
    frames : iterable of int, optional
        Timesteps to read.
    wall_contacts : str, path-like, list or glob pattern, optional
        ``dump local`` file(s) of ``compute wall/gran/local``; mesh faces become
        virtual wall particles (see the module docstring).
    wall_columns : list of str or dict, optional
        Keywords of the wall compute (default: from ``input_script``).
    dim : {2, 3}, optional
        Override the dimension.
    allow_truncated : bool
        Read files whose last line has no newline (by default refused as
        truncated; see the LAMMPS reader).

    Yields
    ------
    Snapshot
        ``frame`` is the timestep.

    Raises
    ------
    DumpParseError
        On malformed or inconsistent input (file, frame, line and what was expected).
    """
    check_walls_spec(walls)
    if particles is None:
        raise ParameterError(
            "The 'particles' parameter of the liggghts reader is required: the dump custom file "
            "with id, positions and radius. Got None instead."
        )
    cpaths, ppaths = expand_paths(path), expand_paths(particles, "particles")
    wpaths = None
    if wall_contacts is not None:
        try:
            wpaths = expand_paths(wall_contacts, "wall_contacts")
        except FileNotFoundError:
            # a relative name (e.g. from a samples.json) is looked up beside the contact dump
            wpaths = expand_paths(
                str(Path(cpaths[0]).parent / str(wall_contacts)), "wall_contacts"
            )
    script = parse_script(input_script) if input_script else None
    if dim is None and script is not None and script.is_2d:
        dim = 2
    pair_kw = columns if columns is not None else _script_keywords(script, "pair/gran/local")
    wall_kw = (
        wall_columns if wall_columns is not None else _script_keywords(script, "wall/gran/local")
    )
    if isinstance(pair_kw, dict) and not pair_kw:
        pair_kw = None
    if isinstance(wall_kw, dict) and not wall_kw:
        wall_kw = None
    want = None if frames is None else {int(f) for f in frames}
    static = static_from_blocks(ppaths, dim, allow_truncated) if walls == "auto" else None
    pm = particle_matcher(ppaths, want, allow_truncated=allow_truncated)
    wm = (
        FrameMatcher(iter_series(wpaths, FMT_WALL, "entries", allow_truncated), ", ".join(wpaths))
        if wpaths
        else None
    )
    blocks = prefetch_series(cpaths, FMT_PAIR, want=want, allow_truncated=allow_truncated)
    try:
        yield from _liggghts_frames(
            blocks, pm, wm, want, dim, pair_kw, wall_kw, walls, static, progress_callback, script
        )
    finally:
        for it in (pm, wm, blocks):
            if it is not None:
                it.close()


def _liggghts_frames(
    blocks, pm, wm, want, dim, pair_kw, wall_kw, walls, static, progress_callback, script=None
):
    frames = matched_frames(blocks, pm, want, dim, "pair/gran/local dump local", progress_callback)
    if pair_kw is not None or script is not None:
        for cb, parts, box in frames:
            yield _snapshot(cb, parts, box, pair_kw, wm, wall_kw, walls, static, script)
        return
    # neither columns= nor a script: the rows show the layout. Empty frames (which show only
    # the width) wait for the first frame with rows, so every frame is read with one layout.
    found, waiting = {}, []
    for cb, parts, box in frames:
        key = tuple(cb.columns)
        if key not in found:
            if not cb.n:
                waiting.append((cb, parts, box))
                continue
            found[key] = infer_keywords(cb, parse_numeric(cb), parts, box)
        for w in waiting + [(cb, parts, box)]:
            kw = found.get(tuple(w[0].columns)) or infer_keywords(
                w[0], parse_numeric(w[0]), *w[1:]
            )
            yield _snapshot(*w, kw, wm, wall_kw, walls, static, script)
        waiting = []
    for w in waiting:  # no frame with rows at all
        yield _snapshot(
            *w,
            infer_keywords(w[0], parse_numeric(w[0]), *w[1:]),
            wm,
            wall_kw,
            walls,
            static,
            script,
        )


def _snapshot(cb, parts, box, pair_kw, wm, wall_kw, walls, static, script):
    col = _column_map(cb, pair_kw, _NAMES_PAIR, script)
    cons = _pair_frame(cb, col, parts, box)
    src = f"liggghts {os.path.basename(cb.path)}"
    if wm is None:
        return build_snapshot(
            parts, cons, box, cb.where, time=cb.time, walls=walls, static=static, source=src
        )
    wb = wm.get(cb.where, cb.line)
    wcol = _column_map(wb, wall_kw, _NAMES_WALL, script)
    base = int(parts["id"].max()) + 1 if len(parts["id"]) else 1
    wcons, virt = _wall_frame(wb, wcol, parts, box, base)
    p = dict(parts)
    wall = wall_mask(walls, p, box.lo, box.hi, box.periodic, static=static)
    # the particle walls get their sides from the rule, the mesh walls carry theirs
    p["wall_side"] = np.where(wall, WALL_SIDE_RULE, 0).astype(np.int8)
    merged = {k: np.concatenate([cons[k], wcons[k]]) for k in cons if k in wcons}
    return build_snapshot(
        p,
        merged,
        box,
        cb.where,
        time=cb.time,
        walls=walls,
        static=static,
        source=src,
        check_normals=False,
        extra_parts=virt,
    )
