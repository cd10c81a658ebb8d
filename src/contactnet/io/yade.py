"""YADE exports -> canonical tables.

YADE writes no dump; users export from their script (docs/reading.md has the
snippet, ``data_samples/yade/contactnet_export.py``). Readable here:

* spheres: ``yade.export.textExt`` files (``#format x_y_z_r``,
  ``x_y_z_r_matId``, ``id_x_y_z_r_matId`` or ``x_y_z_r_attrs`` whose header
  comment names ``id``, ``dynamic``, ``vx vy vz``), or ``VTKExporter``
  ``*-spheres-*.vtk`` files (with ``what=dict(id='b.id', dynamic='b.dynamic',
  vel='b.state.vel')`` or the default ``what``), or a bodies file of the
  user's own script (any delimited file with a header: :mod:`._yade_csv`).
  Without an ``id`` column the row index is the body id, which holds when
  every body is a sphere.
* interactions: the snippet's CSV (``# contactnet-yade-interactions 1``),
  ``VTKExporter.exportInteractions`` files (with ``id1='i.id1',
  id2='i.id2'`` in ``what``, or without them: the bodies are then matched by
  the lines' end points, :mod:`._yade_vtk`, in the periodic cell of
  ``exportPeriodicCell``, ``cell=`` or ``box=``; ``normal``,
  ``normalForce``, ``shearForce``, ``penetrationDepth``, ``contactPoint``
  give the geometry and forces), or an interactions file of the user's own
  script, its columns named by its header and ``columns=``.

Non-spherical bodies (facets, boxes, ``utils.wall``) become virtual wall
particles (:func:`_canonical`). The CSV names them (``# nonspheres=``); a VTK
export cannot, so there a body id of an interaction that is missing from the
spheres export (``exportSpheres`` writes spheres only) is taken as one
(:func:`_vtk_nonspheres`).

Conventions (YADE ``ScGeom``/``FrictPhys``, checked on the bundled real
exports by force balance): the normal points from id1 to id2; ``normalForce``
and ``shearForce`` are the force on id2 (id1 receives the opposite), so the
canonical force on i = id1 is ``-(normalForce + shearForce)`` and ``fn =
max(normalForce . n, 0)``; body positions are unwrapped in periodic cells,
``cellDist`` giving the image of id2; bodies with ``dynamic == 0`` are fixed
and are the wall particles by default; fixed bodies have interactions among
themselves (kept; the network ignores wall-wall contacts).
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..tables import WALL_SIDE_RULE, Box, Snapshot
from ._core import (
    NO_TYPE,
    POS_EPS,
    POS_ERR,
    Where,
    build_snapshot,
    check_against_particles,
    check_final_newline,
    check_finite,
    check_integers,
    expand_paths,
    parse_text_rows,
    position_error,
    printed_eps,
    read_all,
)
from ._walls import (
    check_walls_spec,
    face_ids,
    static_ids,
    virtual_particles,
    wall_mask,
)
from ._yade_csv import body_columns, interaction_columns
from ._yade_vtk import match_end_points, peri_cell

__all__ = ["iter_read_yade", "read_interactions", "read_spheres"]

FMT = "yade export"


def _read_text(where: Where, allow_truncated: bool = False) -> bytes:
    raw = read_all(where.file, where)
    check_final_newline(raw, where, allow_truncated)
    return raw


def _where(path: str) -> Where:
    return Where(path, FMT, step="iteration")


def _numeric(where: Where, data: bytes, names: list[str], first_line: int, sep=None) -> np.ndarray:
    """Rows of finite numbers, one column per name; row 0 is at ``first_line``."""
    if sep is not None:
        data = data.replace(sep, b" ")
    arr = parse_text_rows(data, len(names), where, first_line, names)
    check_finite(arr, where, first_line, names)
    return arr


# ------------------------------------------------------------------ spheres
_TEXTEXT = {
    "x_y_z_r": ["x", "y", "z", "radius"],
    "x_y_z_r_matId": ["x", "y", "z", "radius", "type"],
    "id_x_y_z_r_matId": ["id", "x", "y", "z", "radius", "type"],
}


def _ids(where: Where, v, first_line):
    check_integers(v, where, first_line, "body id")
    if v.size and np.abs(v).max() >= 1_000_000:
        raise where.error(
            "body ids of 10^6 and more are written with 6 significant digits (%g) and are "
            "ambiguous; export them with '%d' (the contactnet snippet does)",
            first_line,
        )
    return v.astype(np.int64)


def read_spheres(path: str, columns=None) -> dict:
    """Particle columns from a textExt or VTK spheres file.

    Parameters
    ----------
    path : str
        A ``yade.export.textExt`` file or a ``VTKExporter`` spheres file
        (docs/reading.md, "YADE").

    Returns
    -------
    dict
        ``id type x y z radius``, any of ``vx vy vz``, and ``fixed`` from
        ``dynamic`` when exported.

    Raises
    ------
    DumpParseError
        On a malformed file (file, line and what was expected).
    """
    return _read_spheres(_where(path), columns=columns)


def _read_spheres(where: Where, allow_truncated: bool = False, columns=None) -> dict:
    raw = _read_text(where, allow_truncated)
    if raw.lstrip().startswith(b"# vtk DataFile"):
        return _vtk_spheres(where, raw)
    lines = raw.split(b"\n")
    if not lines[0].startswith(b"#format"):
        # a bodies file of the user's own script: a header and delimited rows
        cols, first, eps = body_columns(where, raw, columns)
        return _sphere_columns(where, cols, first, eps)
    fmt = lines[0].split()[1].decode("ascii", "replace") if len(lines[0].split()) > 1 else ""
    k = 1
    comments = []
    while k < len(lines) and lines[k].startswith(b"#"):
        comments.append(lines[k][1:].decode("ascii", "replace").split())
        k += 1
    if fmt == "x_y_z_r_attrs":
        if not comments or comments[-1][:4] != ["x", "y", "z", "r"]:
            raise where.error(
                "an x_y_z_r_attrs export needs the column names in its comment "
                "(comment='id dynamic vx vy vz', see docs/reading.md)",
                2,
            )
        names = ["x", "y", "z", "radius", *comments[-1][4:]]
    elif fmt in _TEXTEXT:
        names = _TEXTEXT[fmt]
    else:
        raise where.error(
            f"unsupported textExt format {fmt!r}; expected one of {[*_TEXTEXT, 'x_y_z_r_attrs']}",
            1,
        )
    body = b"\n".join(lines[k:])
    arr = _numeric(where, body, names, k + 1)
    cols = {n: arr[:, q] for q, n in enumerate(names)}
    return _sphere_columns(where, cols, k + 1, printed_eps(body, [0, 1, 2, 3]))


def _sphere_columns(where: Where, cols, first_line, eps: float) -> dict:
    n = len(cols["x"])
    out = {
        "id": _ids(where, cols["id"], first_line) if "id" in cols else np.arange(n, dtype=np.int64)
    }
    if "type" in cols:
        out["type"] = cols["type"].astype(np.int64)
    else:
        out["type"] = np.ones(n, np.int64)
        out[NO_TYPE] = where.at(first_line - 1, "type")
    for a in "xyz":
        out[a] = cols[a]
    out["radius"] = cols["radius"]
    for a in ("vx", "vy", "vz"):
        if a in cols:
            out[a] = cols[a]
    out[POS_ERR] = position_error(eps, [cols[a] for a in "xyz"])
    out[POS_EPS] = eps
    if "dynamic" in cols:
        out["fixed"] = cols["dynamic"] == 0
    return out


def _vtk_sections(where: Where, raw: bytes):
    """Legacy ASCII VTK: POINTS, LINES and named SCALARS/VECTORS arrays, with line numbers.

    Hand-written because meshio (5.3) reads no ``DATASET POLYDATA``, which is
    what ``VTKExporter`` writes (docs/reading.md, "YADE").
    """
    lines = raw.split(b"\n")
    out: dict[str, Any] = {"fields": {}}  # arrays, line numbers, the count and the fields
    k = 0
    n_lines = len(lines)

    def take(count, start):
        data = b"\n".join(lines[start : start + count])
        return data

    while k < n_lines:
        w = lines[k].split()
        if not w:
            k += 1
            continue
        head = w[0]
        if head == b"POINTS":
            try:
                n = int(w[1])
            except (IndexError, ValueError):
                raise where.error("expected 'POINTS <n> double'", k + 1) from None
            if n > len(lines):
                raise where.error(
                    f"POINTS claims {n} points but the file has only {len(lines)} lines", k + 1
                )
            out["points"] = _numeric(where, take(n, k + 1), ["x", "y", "z"], k + 2)
            out["points_line"] = k + 2
            k += n + 1
        elif head == b"LINES":
            try:
                n = int(w[1])
            except (IndexError, ValueError):
                raise where.error("expected 'LINES <n> <size>'", k + 1) from None
            if n > len(lines):
                raise where.error(
                    f"LINES claims {n} lines but the file has only {len(lines)} lines", k + 1
                )
            out["lines"] = _numeric(where, take(n, k + 1), ["2", "point1", "point2"], k + 2)
            out["lines_line"] = k + 2
            k += n + 1
        elif head in (b"SCALARS", b"VECTORS", b"TENSORS"):
            name = w[1].decode("ascii", "replace") if len(w) > 1 else ""
            count = out.get("count")
            if count is None:
                raise where.error(f"{head.decode()} {name} before POINT_DATA/CELL_DATA", k + 1)
            if head == b"SCALARS":
                k += 1
                if k < n_lines and lines[k].startswith(b"LOOKUP_TABLE"):
                    k += 1
                out["fields"][name] = (_numeric(where, take(count, k), [name], k + 1)[:, 0], k + 1)
                k += count
            elif head == b"VECTORS":
                k += 1
                names = [f"{name}[{q}]" for q in range(3)]
                out["fields"][name] = (_numeric(where, take(count, k), names, k + 1), k + 1)
                k += count
            else:
                k += 1 + 4 * count
        elif head in (b"POINT_DATA", b"CELL_DATA"):
            try:
                out["count"] = int(w[1])
            except (IndexError, ValueError):
                raise where.error(f"expected '{head.decode()} <n>'", k + 1) from None
            if out["count"] > len(lines):
                raise where.error(
                    f"{head.decode()} claims {out['count']} values but the file has only "
                    f"{len(lines)} lines",
                    k + 1,
                )
            k += 1
        else:
            k += 1
    return out


def _vtk_spheres(where: Where, raw) -> dict:
    sec = _vtk_sections(where, raw)
    if "points" not in sec or "radius" not in sec["fields"]:
        raise where.error("expected a VTKExporter spheres file with POINTS and a 'radius' array")
    x = sec["points"]
    cols = {"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "radius": sec["fields"]["radius"][0]}
    for name, (v, _) in sec["fields"].items():
        if name in ("id", "dynamic") and v.ndim == 1:
            cols[name] = v
        elif name in ("vel", "velocity") and v.ndim == 2:
            cols["vx"], cols["vy"], cols["vz"] = v[:, 0], v[:, 1], v[:, 2]
    for k, v in cols.items():
        if len(v) != len(x):
            raise where.error(f"array '{k}' has {len(v)} values for {len(x)} points")
    return _sphere_columns(where, cols, sec.get("points_line", 1), printed_eps(raw))


# ------------------------------------------------------------- interactions
_CSV_COLS = [
    "id1",
    "id2",
    "nx",
    "ny",
    "nz",
    "cx",
    "cy",
    "cz",
    "penetrationDepth",
    "fnx",
    "fny",
    "fnz",
    "fsx",
    "fsy",
    "fsz",
    "cdx",
    "cdy",
    "cdz",
]


def read_interactions(path: str, columns=None) -> tuple[dict, dict]:
    """Interaction columns and header facts of a CSV or VTK interactions export.

    Parameters
    ----------
    path : str
        The contactnet snippet's CSV or a ``VTKExporter`` interactions file
        (docs/reading.md, "YADE").

    Returns
    -------
    (dict, dict)
        Columns (``id1 id2`` and those exported: ``nx`` ... ``cdz``), and the
        header facts (``iter``, ``time``, ``periodic``, ``hSize``,
        ``nonspheres``; a VTK file gives ``iter`` from its name only).

    Raises
    ------
    DumpParseError
        On a malformed file (file, iteration when known, line, what was expected).
    """
    return _read_interactions(_where(path), columns=columns)


def _read_interactions(
    where: Where, allow_truncated: bool = False, columns=None
) -> tuple[dict, dict]:
    raw = _read_text(where, allow_truncated)
    if raw.lstrip().startswith(b"# vtk DataFile"):
        return _vtk_interactions(where, raw)
    lines = raw.split(b"\n")
    if not lines[0].startswith(b"# contactnet-yade-interactions"):
        # an interactions file of the user's own script: a header and delimited rows
        cols, first = interaction_columns(where, raw, columns)
        cols["_line"] = first
        return cols, {}
    meta = {}
    k = 1
    while k < len(lines) and lines[k].startswith(b"#"):
        for m in re.finditer(rb"(\w+)=((?:[-+0-9.eE]+ ?)+)", lines[k]):
            meta[m.group(1).decode()] = [float(v) for v in m.group(2).split()]
        k += 1
    if k >= len(lines) or lines[k].strip().split(b",") != [c.encode() for c in _CSV_COLS]:
        raise where.error(f"expected the column line {','.join(_CSV_COLS)}", k + 1)
    if "iter" in meta:
        where = dataclasses.replace(where, timestep=int(meta["iter"][0]))
    arr = _numeric(where, b"\n".join(lines[k + 1 :]), _CSV_COLS, k + 2, sep=b",")
    if "rows" in meta and len(arr) != int(meta["rows"][0]):
        # '# rows=N' (written by the snippet): a file cut at a row boundary shows here
        n = int(meta["rows"][0])
        found = len(arr)
        raise where.error(
            f"the header says rows={n} but {found} interaction rows follow"
            + (" (truncated?)" if found < n else ""),
            k + 2 + min(found, n),
        )
    cols = {c: arr[:, q] for q, c in enumerate(_CSV_COLS)}
    cols["_line"] = k + 2
    return cols, meta


def _vtk_interactions(where: Where, raw) -> tuple[dict, dict]:
    m = re.search(r"-(\d+)\.vtk$", Path(where.file).name)
    meta = {"iter": [float(m.group(1))]} if m else {}
    if m:
        where = dataclasses.replace(where, timestep=int(m.group(1)))
    sec = _vtk_sections(where, raw)
    f = sec["fields"]
    if "id1" in f and "id2" in f:
        cols = {"id1": f["id1"][0], "id2": f["id2"][0], "_line": f["id1"][1]}
    else:
        cols = _vtk_end_points(where, sec, f)
    for name, keys in (
        ("normal", ("nx", "ny", "nz")),
        ("contactPoint", ("cx", "cy", "cz")),
        ("normalForce", ("fnx", "fny", "fnz")),
        ("shearForce", ("fsx", "fsy", "fsz")),
    ):
        if name in f and f[name][0].ndim == 2:
            for q, kk in enumerate(keys):
                cols[kk] = f[name][0][:, q]
    if "penetrationDepth" in f:
        cols["penetrationDepth"] = f["penetrationDepth"][0]
    cols["_vtk"] = True  # no list of the non-sphere bodies: _vtk_nonspheres infers it
    return cols, meta


def _vtk_end_points(where: Where, sec, f) -> dict:
    """The end points of an export without ``id1``/``id2`` (YADE's default ``what``), for
    :func:`contactnet.io._yade_vtk.match_end_points`; interaction ``r`` is at the line of
    its ``LINES`` entry."""
    if "id1" in f or "id2" in f:
        raise where.error(
            f"the interactions export has '{'id1' if 'id1' in f else 'id2'}' but not "
            f"'{'id2' if 'id1' in f else 'id1'}': export both (what=dict(id1='i.id1', id2='i.id2', ...))",
            (f.get("id1") or f.get("id2"))[1],
        )
    if "lines" not in sec or "points" not in sec:
        raise where.error(
            "expected a VTKExporter interactions file (POINTS and LINES, or the arrays "
            "id1 and id2)"
        )
    lines, pts = sec["lines"], sec["points"]
    n = len(lines)
    want = np.column_stack([np.full(n, 2.0), 2.0 * np.arange(n), 2.0 * np.arange(n) + 1])
    if len(pts) != 2 * n or not np.array_equal(lines, want):
        bad = np.flatnonzero(np.any(lines != want, axis=1)) if len(pts) == 2 * n else [0]
        raise where.error(
            f"expected {n} lines '2 2k 2k+1' joining {2 * n} points, as VTKExporter writes them "
            f"(found {len(pts)} points); the end points of each interaction are read as its bodies",
            sec["lines_line"] + int(bad[0]),
        )
    for name, (v, line) in f.items():
        if len(v) != n:
            raise where.error(f"array '{name}' has {len(v)} values for {n} interactions", line)
    return {
        "_p1": pts[0::2],
        "_p2": pts[1::2],
        "_points_line": sec["points_line"],
        "_line": sec["lines_line"],
        "_noids": True,
    }


# ------------------------------------------------------------------- reader
def _box(meta, parts, dim, box_opt, where: Where):
    if box_opt is not None:
        if not isinstance(box_opt, Box):
            box_opt = Box(*box_opt)
        return box_opt
    if meta.get("periodic", [0])[0] and "hSize" in meta:
        h = np.array(meta["hSize"]).reshape(3, 3)
        if np.any(np.tril(h, -1) != 0):
            raise where.error(
                "the periodic cell is not upper triangular (a rotated cell); pass box= explicitly"
            )
        tilt = None
        if np.any(np.triu(h, 1) != 0):
            tilt = (h[0, 1],) if dim == 2 else (h[0, 1], h[0, 2], h[1, 2])
        return Box(np.zeros(dim), np.diag(h)[:dim], True, tilt=tilt)
    x = np.column_stack([parts[a] for a in "xyz"[:dim]])
    r = parts["radius"][:, None]
    if len(x) == 0:
        raise where.error("no spheres, and no box to put them in; pass box=")
    lo, hi = (x - r).min(axis=0), (x + r).max(axis=0)
    return Box(lo, hi, False)


def iter_read_yade(
    path,
    *,
    particles=None,
    columns=None,
    walls=None,
    input_script=None,
    frames=None,
    box=None,
    dim: int | None = None,
    progress_callback=None,
    allow_truncated: bool = False,
    cell=None,
) -> Iterator[Snapshot]:
    """Yield one Snapshot per YADE export (interactions file + spheres file).

    Parameters
    ----------
    path : str, path-like, list or glob pattern
        Interactions export(s): the snippet's CSV or VTKExporter ``-intrs-``
        files. A pattern is sorted numerically.
    particles : str, path-like, list or glob pattern
        Spheres export(s), one per interactions file, in the same sorted order.
    walls : None, "auto" or dict
        Default None: the fixed bodies (``dynamic == 0``) when the export has
        the flag, else no walls.
    frames : iterable of int, optional
        Iterations to read.
    box : Box or (lo, hi, periodic), optional
        The box; default: the periodic cell from the CSV header, else the
        bounding box of the spheres (non-periodic).
    dim : {2, 3}, optional
        Default 2 when every z is equal.
    allow_truncated : bool
        Read files whose last line has no newline (refused as truncated by
        default: the snippet and textExt end every line with one).
    columns : dict, optional
        ``{header name: YADE name}`` for a user's own CSV files (both the
        interactions and the bodies file; ``None`` ignores a column).
    cell : str, path-like, list or glob pattern, optional
        ``VTKExporter.exportPeriodicCell`` file(s): one for every frame or
        one per frame. Default: the file beside each VTK interactions file
        named with ``-periCell-`` for ``-intrs-``, when there is one.

    Yields
    ------
    Snapshot
        ``frame`` is the iteration (from the CSV header or the VTK file name;
        else the file's rank in the series).

    Raises
    ------
    DumpParseError
        On malformed or inconsistent input (file, iteration, line and what was expected).
    """
    check_walls_spec(walls)
    if input_script is not None:
        raise ParameterError(
            "The yade reader takes no input_script=: exports name their columns (a user's CSV "
            "through its header and columns=)."
        )
    if columns is not None and not isinstance(columns, dict):
        raise ParameterError(
            "The yade reader's 'columns' parameter must be a mapping {header name: YADE name}, "
            f"e.g. {{'Fn': 'normalForce', 'a': 'id1'}}; got {type(columns).__name__}."
        )
    if particles is None:
        raise ParameterError(
            "The 'particles' parameter of the yade reader is required: the spheres export "
            "(textExt or VTK). Got None instead."
        )
    ipaths, ppaths = expand_paths(path), expand_paths(particles, "particles")
    if len(ipaths) != len(ppaths):
        raise ParameterError(
            f"{len(ipaths)} interactions files but {len(ppaths)} spheres files; expected one "
            "spheres export per interactions export."
        )
    cpaths = _cell_paths(cell, ipaths)
    want = None if frames is None else {int(f) for f in frames}
    static = None
    if walls == "auto" and len(ppaths) > 1:

        def pos():
            for k, p in enumerate(ppaths):
                s = _read_spheres(
                    dataclasses.replace(_where(p), frame=k), allow_truncated, columns
                )
                yield s["id"], np.column_stack([s["x"], s["y"], s["z"]])

        static = static_ids(pos())
    done = 0
    for k, (ip, pp) in enumerate(zip(ipaths, ppaths, strict=False)):
        cons_raw, meta = _read_interactions(
            dataclasses.replace(_where(ip), frame=k), allow_truncated, columns
        )
        frame = int(meta["iter"][0]) if "iter" in meta else k
        where = Where(ip, FMT, k, frame, step="iteration")
        done += os.path.getsize(ip)
        if progress_callback is not None:
            progress_callback(done)
        if want is not None and frame not in want:
            continue
        parts = _read_spheres(Where(pp, FMT, k, frame, step="iteration"), allow_truncated, columns)
        if cpaths[k] is not None and "hSize" not in meta:
            meta["periodic"], meta["hSize"] = (
                [1.0],
                list(_read_cell(Where(cpaths[k], FMT, k, frame, step="iteration")).ravel()),
            )
        if cons_raw.get("_noids"):
            _ids_from_end_points(where, cons_raw, parts, meta, box)
        d = dim
        if d is None:
            z = parts["z"]
            d = 2 if len(z) > 1 and np.all(z == z[0]) else 3
        bx = _box(meta, parts, d, box, where)
        t = meta.get("time", [None])[0]
        first_line = cons_raw["_line"]
        fixed = parts.pop("fixed", None)
        if d == 2:
            parts.pop("vz", None)
        # ScGeom.normal is computed before NewtonIntegrator moves the bodies, so an export
        # lags the positions by one step (v dt / d rad): _canonical checks it loosely, and
        # the snapshot does not check it at 1e-3 rad.
        nonspheres = meta.get("nonspheres", ())
        if cons_raw.get("_vtk") and "nonspheres" not in meta:
            nonspheres = _vtk_nonspheres(where, first_line, cons_raw, parts["id"])
        it = meta.get("iter", [0])[0]
        dt = t / it if t is not None and it > 0 else None  # the mean time step
        cons, virt = _canonical(where, first_line, cons_raw, parts, bx, d, nonspheres, dt)
        if virt is not None:
            wall = wall_mask(walls, parts, bx.lo, bx.hi, bx.periodic, fixed=fixed, static=static)
            # the sphere walls get their sides from the rule, the virtual walls carry theirs
            parts["wall_side"] = np.where(wall, WALL_SIDE_RULE, 0).astype(np.int8)
        yield build_snapshot(
            parts,
            cons,
            bx,
            where,
            time=t,
            walls=walls,
            static=static,
            fixed=fixed,
            extra_parts=virt,
            source=f"yade {os.path.basename(ip)}",
            check_normals=False,
        )


def _cell_paths(cell, ipaths) -> list:
    """The ``exportPeriodicCell`` file of each interactions file: ``cell=`` (one file for
    all, or one per file), else the file beside it whose name has ``-periCell-`` for
    ``-intrs-`` (VTKExporter's names, same label), else None."""
    if cell is not None:
        cp = expand_paths(cell, "cell")
        if len(cp) == 1:
            return cp * len(ipaths)
        if len(cp) != len(ipaths):
            raise ParameterError(
                f"{len(ipaths)} interactions files but {len(cp)} cell files; expected one "
                "exportPeriodicCell file, or one per interactions export."
            )
        return cp
    out = []
    for ip in ipaths:
        d, name = os.path.split(ip)
        sib = os.path.join(d, name.replace("-intrs-", "-periCell-")) if "-intrs-" in name else None
        out.append(sib if sib is not None and os.path.isfile(sib) else None)
    return out


def _read_cell(where: Where) -> np.ndarray:
    """``hSize`` of a ``VTKExporter.exportPeriodicCell`` file."""
    raw = _read_text(where)
    if not raw.lstrip().startswith(b"# vtk DataFile"):
        raise where.error(
            "expected a VTKExporter.exportPeriodicCell file ('# vtk DataFile' first line)", 1
        )
    sec = _vtk_sections(where, raw)
    if "points" not in sec:
        raise where.error(
            "expected the POINTS of the cell's 8 vertices (VTKExporter.exportPeriodicCell)"
        )
    h = peri_cell(where, sec["points"], sec["points_line"])
    if np.any(h - np.diag(np.diag(h)) != 0):
        raise where.error(
            "the periodic cell is sheared (off-diagonal hSize): interactions without ids are matched "
            "in an orthogonal cell only; export with what=dict(id1='i.id1', id2='i.id2', ...)",
            sec["points_line"],
        )
    return h


def _ids_from_end_points(where, c, parts, meta, box_opt) -> None:
    """Set ``id1``/``id2`` of an interactions export without ids from its end points."""
    cell = None
    if box_opt is not None:
        b = box_opt if isinstance(box_opt, Box) else Box(*box_opt)
        lo, hi = np.zeros(3), np.zeros(3)
        lo[: b.dim], hi[: b.dim] = b.lo, b.hi
        if any(b.periodic):
            if not all(b.periodic) or b.dim != 3:
                raise ParameterError(
                    "Matching the end points of an interactions export without ids needs a box= "
                    "periodic along all three axes (YADE's cell), or a non-periodic one."
                )
            cell = (lo, hi - lo)
    elif meta.get("periodic", [0])[0] and "hSize" in meta:
        h = np.array(meta["hSize"]).reshape(3, 3)
        cell = (np.zeros(3), np.diag(h).copy())
    x = np.column_stack([parts[a] for a in "xyz"])
    hint = (
        ""
        if cell is not None
        else "; in a periodic run give the cell: the VTKExporter.exportPeriodicCell file of the same "
        "iteration beside the interactions file (the name with '-periCell-' for '-intrs-') or as "
        "cell=, or box="
    )
    c["id1"], c["id2"] = (
        v.astype(np.float64)
        for v in match_end_points(
            where,
            c["_p1"],
            c["_p2"],
            c["_line"],
            c["_points_line"],
            x,
            parts["id"],
            max(parts[POS_EPS], 0.5e-5),
            cell,
            hint,  # the end points: %g
        )
    )


def _canonical(
    where, first_line, c, parts, box, dim, nonspheres=(), dt=None
) -> tuple[dict, dict | None]:
    """Canonical contact columns, plus virtual wall particles for non-sphere bodies.

    ``where`` is the frame, ``first_line`` the line of the first interaction
    (of its ``id1`` value in a VTK file), ``dt`` the time step when known
    (for :func:`_check_penetration`).
    """
    i = _ids(where, c["id1"], first_line)
    j = _ids(where, c["id2"], first_line)
    ns = np.unique(np.asarray(list(nonspheres), dtype=np.int64))
    w1, w2 = np.isin(i, ns), np.isin(j, ns)
    ids = parts["id"]
    order = np.argsort(ids, kind="stable")
    sid = ids[order]
    for v, w in ((i, w1), (j, w2)):
        p = np.searchsorted(sid, v).clip(0, max(len(sid) - 1, 0))
        bad = (sid[p] != v if len(sid) else np.ones(len(v), bool)) & ~w
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise where.error(
                f"interaction ({i[r]}, {j[r]}) names body {v[r]}, which is neither a sphere of the "
                "spheres export nor listed as a non-sphere body ('# nonspheres=' header of the "
                "contactnet snippet)",
                first_line + r,
            )
    have_n = all(k in c for k in ("nx", "ny", "nz"))
    n = None
    if have_n:
        n = np.column_stack([c["nx"], c["ny"], c["nz"]])
        # VTK writes %g: renormalise, or a 6-digit unit vector reads as a 1e-3 rad tilt
        length = np.linalg.norm(n, axis=1)
        if np.any(np.abs(length - 1) > 1e-4):
            r = int(np.flatnonzero(np.abs(length - 1) > 1e-4)[0])
            raise where.error(
                f"the normal of interaction ({i[r]}, {j[r]}) has length {length[r]:.6g}; "
                "expected a unit vector",
                first_line + r,
            )
        n = n / length[:, None]
    FN = (
        np.column_stack([c["fnx"], c["fny"], c["fnz"]])
        if all(k in c for k in ("fnx", "fny", "fnz"))
        else None
    )
    FS = (
        np.column_stack([c["fsx"], c["fsy"], c["fsz"]])
        if all(k in c for k in ("fsx", "fsy", "fsz"))
        else None
    )
    cp = (
        np.column_stack([c["cx"], c["cy"], c["cz"]])
        if all(k in c for k in ("cx", "cy", "cz"))
        else None
    )
    pen = c.get("penetrationDepth")

    def columns(rows, flip):
        """Rows as canonical columns; ``flip``: the stored id2 is the canonical i."""
        k = len(rows)
        sign = np.where(flip, -1.0, 1.0)
        out = {}
        if n is not None:
            nn = n[rows] * sign[:, None]
            for q, a in enumerate("xyz"[:dim]):
                out[f"n{a}"] = nn[:, q]
            if dim == 2:
                out["nz"] = np.zeros(k)
        if pen is not None:
            out["overlap"] = pen[rows]
        if cp is not None:
            for q, a in enumerate("xyz"):
                out[f"c{a}"] = cp[rows, q]
        if FN is not None:
            fnv = FN[rows][:, :dim]
            out["fn"] = (
                np.maximum(np.einsum("ij,ij->i", fnv, n[rows][:, :dim]), 0.0)
                if n is not None
                else np.linalg.norm(fnv, axis=1)
            )
            if FS is not None:
                fsv = FS[rows][:, :dim]
                out["ft"] = np.linalg.norm(fsv, axis=1)
                # the stored forces act on id2: the force on id1 is the opposite
                tot = -(fnv + fsv) * sign[:, None]
                for q, a in enumerate("xyz"[:dim]):
                    out[f"f{a}"] = tot[:, q]
                if dim == 2:
                    out["fz"] = np.zeros(k)
        return out

    sph = np.flatnonzero(~w1 & ~w2)
    out = {"i": i[sph], "j": j[sph], **columns(sph, np.zeros(len(sph), bool))}
    if pen is not None:  # first: a position mismatch explains a wrong normal too
        _check_penetration(where, first_line, out, parts, box, dim, sph, dt)
    _check_normals_loose(where, first_line, out, parts, box, dim, rows=sph)
    wall_rows = np.flatnonzero(w1 ^ w2)  # wall-wall (facet-facet) pairs are no contacts
    if not len(ns) or not len(wall_rows):  # no contact with a non-sphere body: no virtual walls
        return out, None
    wc = columns(wall_rows, w2[wall_rows] == False)  # noqa: E712 -- flip when the sphere is id2
    sphere_id = np.where(w1[wall_rows], j[wall_rows], i[wall_rows])
    body = np.where(w1[wall_rows], i[wall_rows], j[wall_rows])
    if (n is None or cp is None) and len(wall_rows):
        raise where.error(
            "contacts with non-sphere bodies need the normal and the contact point",
            first_line + int(wall_rows[0]),
        )
    assert n is not None and cp is not None  # refused above when wall contacts lack them
    base = int(max(ids.max() if len(ids) else 0, ns.max())) + 1
    nn = np.column_stack([wc[f"n{a}"] for a in "xyz"[:dim]])
    wid = face_ids(nn, np.searchsorted(ns, body), base)
    rows_p = order[np.searchsorted(sid, sphere_id)]
    force = {k: wc[k] for k in ("fx", "fy", "fz") if k in wc}
    virt = virtual_particles(wid, base, parts["radius"][rows_p], cp[wall_rows], force, parts)
    wc["i"], wc["j"] = sphere_id, wid
    merged = {k: np.concatenate([out[k], wc[k]]) for k in out}
    return merged, virt


def _vtk_nonspheres(where, first_line, c, sphere_ids) -> np.ndarray:
    """Ids of the non-sphere bodies of a VTK interactions export.

    ``VTKExporter.exportSpheres`` writes spheres only, so an interaction body
    that is missing from the spheres export is a facet, box or wall: each
    such interaction becomes a contact with a virtual wall particle, as for
    the CSV's ``# nonspheres=`` list.

    Parameters
    ----------
    where : Where
        The frame (file, iteration), for the errors.
    first_line : int
        Line of the first interaction's ``id1`` value.
    c : dict
        Interaction columns of :func:`read_interactions` (``id1``, ``id2``
        and, when present, ``nx`` ... ``cz``).
    sphere_ids : numpy.ndarray
        Body ids of the spheres export.

    Returns
    -------
    numpy.ndarray
        Sorted ids: every id below the largest id of the frame that is not a
        sphere, plus the absent ids of the interactions. YADE numbers bodies
        0, 1, 2, ... in the order they are appended, so these are the CSV's
        ``nonspheres`` (and the virtual wall ids the CSV's) whenever the
        non-sphere bodies come before the last sphere -- also for a facet
        without contacts in this frame, whose rank would otherwise shift the
        ids of the next facets from frame to frame.

    Raises
    ------
    DumpParseError
        An interaction whose two bodies are both absent (then it is no
        sphere-wall contact, or the spheres export is incomplete), or an
        absent body in an export without the normal and contact point (a
        virtual wall is placed at its contact points).
    """
    i = _ids(where, c["id1"], first_line)
    j = _ids(where, c["id2"], first_line)
    ki, kj = np.isin(i, sphere_ids), np.isin(j, sphere_ids)
    geometry = all(k in c for k in ("nx", "ny", "nz", "cx", "cy", "cz"))
    bad = ~(ki | kj) | (~(ki & kj) & (not geometry))
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        if not (ki | kj)[r]:
            why = "neither body is in the spheres export"
        else:
            why = (
                f"body {i[r] if not ki[r] else j[r]} is not in the spheres export, and a "
                "non-sphere body (facet, box, wall) is read from the normal and the contact "
                "point, which this export lacks (what=dict(normal='i.geom.normal', "
                "contactPoint='i.geom.contactPoint', ...))"
            )
        raise where.error(
            f"interaction ({i[r]}, {j[r]}): {why}; expected every interaction to have a "
            "sphere of the spheres export, the other body being a sphere or a non-sphere "
            "body (a virtual wall)",
            first_line + r,
        )
    absent = np.union1d(i[~ki], j[~kj])
    if not absent.size:
        return absent
    top = int(max(sphere_ids.max() if len(sphere_ids) else 0, absent.max()))
    return np.union1d(np.setdiff1d(np.arange(top + 1), sphere_ids), absent)


#: Largest angle (rad) allowed between an exported normal and the centres' direction.
NORMAL_LAG_TOL = 0.05


def _check_penetration(where, first_line, cons, parts, box, dim, rows, dt) -> None:
    """``penetrationDepth`` against ``r1 + r2 - |x2 - x1|`` from the spheres export.

    Tolerance: the rounding of the printed numbers (positions within
    ``pos_err`` per axis, so the distance within ``2 sum(pos_err)``; radii
    and depth within ``eps`` of their value, :func:`printed_eps`), plus the
    lag of ``ScGeom`` behind the exported positions (computed before
    ``NewtonIntegrator`` moves the bodies): ``2 |v1 - v2| dt`` with ``dt``
    the mean time step ``time / iter`` of the CSV header, or, without
    velocities or a time (VTK exports), ``NORMAL_LAG_TOL (r1 + r2)``, the
    allowance the normal gets.
    """
    if not len(cons["i"]):
        return
    ids = parts["id"]
    order = np.argsort(ids, kind="stable")
    ri = order[np.searchsorted(ids[order], cons["i"])]
    rj = order[np.searchsorted(ids[order], cons["j"])]
    axes = "xyz"[:dim]
    d = box.minimum_image(np.column_stack([parts[a][rj] - parts[a][ri] for a in axes]))
    rsum = parts["radius"][ri] + parts["radius"][rj]
    expected = rsum - np.linalg.norm(d, axis=1)
    pen = cons["overlap"]
    eps = parts[POS_EPS]
    tol = 2 * float(np.sum(parts[POS_ERR][:dim])) + eps * rsum + printed_eps(b"") * np.abs(pen)
    vel = [f"v{a}" for a in axes]
    if dt is not None and all(v in parts for v in vel):
        dv = np.sqrt(sum((parts[v][rj] - parts[v][ri]) ** 2 for v in vel))
        tol = tol + 2 * dv * dt
    else:
        tol = tol + NORMAL_LAG_TOL * rsum
    check_against_particles(
        where,
        first_line,
        cons["i"],
        cons["j"],
        pen,
        expected,
        tol * (1 + 1e-9),
        "penetrationDepth",
        rows=rows,
    )


def _check_normals_loose(where, first_line, cons, parts, box, dim, rows=None) -> None:
    if "nx" not in cons or not len(cons["i"]):
        return
    ids = parts["id"]
    order = np.argsort(ids, kind="stable")
    ri = order[np.searchsorted(ids[order], cons["i"])]
    rj = order[np.searchsorted(ids[order], cons["j"])]
    x = np.column_stack([parts[a] for a in "xyz"[:dim]])
    d = box.minimum_image(x[rj] - x[ri])
    n = np.column_stack([cons[f"n{a}"] for a in "xyz"[:dim]])
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.einsum("ij,ij->i", n, d) / np.linalg.norm(d, axis=1)
    bad = ~(cos >= np.cos(NORMAL_LAG_TOL))
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        line = first_line + int(rows[r] if rows is not None else r)
        raise where.error(
            f"the normal of interaction ({cons['i'][r]}, {cons['j'][r]}) is "
            f"{np.degrees(np.arccos(np.clip(cos[r], -1, 1))):.3g} degrees off the line from id1 to id2; "
            "expected ScGeom.normal (from id1 to id2)",
            line,
        )
