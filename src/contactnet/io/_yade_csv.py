"""Delimited files written by a user's own YADE script -> the YADE reader's columns.

A user who loops over ``O.interactions`` / ``O.bodies`` and writes rows with
``csv.writer`` (or ``numpy.savetxt``, or ``print``) gets a header line and
rows, with the names the user chose. :func:`read_table` splits any such file
(comma, tab, semicolon or whitespace; a ``#`` header line as ``numpy.savetxt``
writes it), :func:`interaction_columns` and :func:`body_columns` map its
columns through ``columns=`` and the common YADE names (:data:`INTERACTION_NAMES`,
:data:`BODY_NAMES`) to the columns of the snippet's CSV and of ``textExt``.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ._core import Where, check_finite, printed_eps

__all__ = ["BODY_NAMES", "INTERACTION_NAMES", "body_columns", "interaction_columns", "read_table"]

#: Recognised names (lower case) of the interaction quantities. A vector's
#: components are its name or a short name followed by ``x y z`` / ``0 1 2``
#: (``nx``, ``normal_x``, ``normalForce[0]``, ``fn.x``); a vector's own name
#: is a column holding the three numbers in one cell (``Vector3(1,2,3)``,
#: ``"1 2 3"``) or, when the rows have two more fields per such name, three columns.
INTERACTION_NAMES = {
    "id1": ("id1", "i", "body1", "b1", "id_1", "i.id1"),
    "id2": ("id2", "j", "body2", "b2", "id_2", "i.id2"),
    "penetrationDepth": (
        "penetrationdepth",
        "pen",
        "overlap",
        "un",
        "delta",
        "depth",
        "i.geom.penetrationdepth",
    ),
    "normal": ("normal", "n", "i.geom.normal"),
    "contactPoint": ("contactpoint", "cp", "c", "contact_point", "i.geom.contactpoint"),
    "normalForce": ("normalforce", "fn", "normal_force", "forcen", "i.phys.normalforce"),
    "shearForce": ("shearforce", "fs", "ft", "shear_force", "forces", "i.phys.shearforce"),
    "cellDist": ("celldist", "cd", "i.celldist"),
}
#: The reader's component columns of each interaction vector.
INTERACTION_VECTORS = {
    "normal": ("nx", "ny", "nz"),
    "contactPoint": ("cx", "cy", "cz"),
    "normalForce": ("fnx", "fny", "fnz"),
    "shearForce": ("fsx", "fsy", "fsz"),
    "cellDist": ("cdx", "cdy", "cdz"),
}
#: Recognised names (lower case) of the body quantities; ``dynamic``
#: (0 = fixed), ``fixed``/``isFixed`` (1 or True = fixed) or ``blockedDOFs``
#: (fixed when x, y and z are all blocked) mark the walls.
BODY_NAMES = {
    "id": ("id", "b.id", "body", "bodyid", "body_id"),
    "pos": ("pos", "position", "b.state.pos", "p"),
    "radius": ("radius", "r", "rad", "b.shape.radius"),
    "diameter": ("diameter", "d", "diam"),
    "type": ("type", "matid", "material", "b.material.id"),
    "vel": ("vel", "v", "velocity", "b.state.vel"),
    "dynamic": ("dynamic", "b.dynamic"),
    "fixed": ("fixed", "isfixed", "wall"),
    "blockedDOFs": ("blockeddofs", "b.state.blockeddofs", "dofs"),
}
BODY_VECTORS = {"pos": ("x", "y", "z"), "vel": ("vx", "vy", "vz")}
_COMPONENT = re.compile(r"^(?P<base>.+?)[ _.\[(]?(?P<c>[xyz012])[\])]?$")


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    lines: np.ndarray  # 1-based line of each row
    header_line: int
    sep: str | None  # None: whitespace


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def read_table(where: Where, raw: bytes, what: str) -> Table:
    """Header and rows of a delimited text file (``what`` names the file kind for messages)."""
    text = raw.decode("utf-8", "replace")
    lines = text.split("\n")
    k = 0
    comment = None
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        if lines[k].strip():
            comment = (k, lines[k].lstrip()[1:])
        k += 1
    if k == len(lines):
        raise where.error(
            f"expected a {what} with a header line naming its columns; found no rows", 1
        )
    first = lines[k].rstrip("\r")
    lead = re.split(r"[,\t; ]", first.strip(), maxsplit=1)[0].strip('"')
    if _is_number(lead):  # rows start with an id, a header with a name
        if comment is None:
            raise where.error(
                f"expected a header line naming the columns of the {what} (e.g. 'id1,id2,nx,ny,nz,...'), "
                f"found the numbers {first[:60]!r}",
                k + 1,
            )
        header_line, head = comment[0] + 1, comment[1]  # numpy.savetxt: '# a b c'
        start = k
    else:
        header_line, head = k + 1, first
        start = k + 1
    head = head.rstrip("\r")
    sep = "," if "," in head else "\t" if "\t" in head else ";" if ";" in head else None
    header = [h.strip().strip('"').strip() for h in _split(head, sep)]
    body = [(q, ln.rstrip("\r")) for q, ln in enumerate(lines[start:], start + 1)]
    body = [(q, ln) for q, ln in body if ln.strip() and not ln.lstrip().startswith("#")]
    split = (
        (lambda ls: list(csv.reader(ls, delimiter=sep)))
        if sep
        else (lambda ls: [s.split() for s in ls])
    )
    try:
        rows = split([ln for _, ln in body])
    except csv.Error as e:
        raise where.error(f"cannot split the rows of the {what}: {e}", header_line + 1) from None
    at = np.array([q for q, _ in body], dtype=np.int64)
    if len(rows) != len(at):  # a quoted cell spanning lines
        raise where.error(
            f"expected one row per line in the {what} (a quoted cell spans lines?)",
            header_line + 1,
        )
    return Table(header, rows, at, header_line, sep)


def _split(line: str, sep):
    if sep is None:
        return line.split()
    return next(csv.reader([line], delimiter=sep), [])


def _resolve(name: str, names: dict, vectors: dict):
    """``(quantity, component)`` of a header name: component None for a scalar or a whole vector."""
    low = name.strip().lower()
    for q, al in names.items():
        if low in al or low == q.lower():
            return q, None
    for q, comps in vectors.items():
        if low in comps:
            return q, comps.index(low)
    m = _COMPONENT.match(low)
    if m:
        base, c = m.group("base").rstrip(" _.[("), m.group("c")
        for q in vectors:
            if base in names[q] or base == q.lower():
                return q, "xyz012".index(c) % 3
    return None


def _recognised(names: dict, vectors: dict) -> str:
    out = []
    for q, al in names.items():
        s = q if q.lower() in al else f"{q}"
        extra = [a for a in al if a != q.lower()][:4]
        if q in vectors:
            extra = [*vectors[q], *extra]
        out.append(f"{s} ({', '.join(extra)})" if extra else s)
    return "; ".join(out)


def _map_header(where: Where, t: Table, columns, names: dict, vectors: dict, what: str):
    """``{quantity: column index}`` (scalars, whole vectors) and ``{(quantity, k): index}``."""
    if columns is not None and not isinstance(columns, Mapping):
        raise ParameterError(
            "The yade reader's 'columns' parameter must be a mapping {header name: YADE name}, "
            f"e.g. {{'Fn': 'normalForce', 'a': 'id1'}}; got {type(columns).__name__}."
        )
    header = list(t.header)
    ncols = max((len(r) for r in t.rows), default=len(header))
    got: list[tuple[str, int | None] | None] = []  # (quantity, component) of each column
    for name in header:
        target = columns.get(name, name) if columns else name
        if target is None:
            got.append(None)
            continue
        r = _resolve(str(target), names, vectors)
        if r is None and columns and name in columns:
            raise ParameterError(
                f"The 'columns' parameter maps {name!r} to {target!r}, which is not a name the yade "
                f"reader knows. Recognised: {_recognised(names, vectors)}."
            )
        got.append(r)
    # a vector named once in the header but written as three fields
    whole = [k for k, g in enumerate(got) if g is not None and g[1] is None and g[0] in vectors]
    if ncols == len(header) + 2 * len(whole) and whole:
        wide: list[tuple[str, int | None] | None] = []
        for g in got:
            wide.extend(
                [(g[0], q) for q in range(3)]
                if g is not None and g[1] is None and g[0] in vectors
                else [g]
            )
        got = wide
        header = [h for k, h in enumerate(t.header) for _ in range(3 if k in whole else 1)]
    for r, q in zip(t.rows, t.lines, strict=True):
        if len(r) != len(got):
            raise where.error(
                f"expected {len(got)} fields in each row of the {what} (header: {','.join(t.header)}), "
                f"found {len(r)}",
                int(q),
            )
    out: dict[tuple[str, int | None], int] = {}
    for k, g in enumerate(got):
        if g is None:
            continue
        if g in out:
            raise where.error(
                f"two columns of the {what} mean {g[0]}{'' if g[1] is None else '[' + 'xyz'[g[1]] + ']'}: "
                f"{header[out[g]]!r} and {header[k]!r}; pass columns={{'{header[k]}': None}} to ignore one",
                t.header_line,
            )
        out[g] = k
    return out, header


def _numbers(where: Where, t: Table, k: int, name: str) -> np.ndarray:
    cells = [r[k].strip() for r in t.rows]
    try:
        v = np.array(cells, dtype=np.float64) if cells else np.empty(0)
    except ValueError:
        low = [c.lower() for c in cells]
        if all(c in ("true", "false") for c in low):
            return np.array([c == "true" for c in low], dtype=np.float64)
        for c, q in zip(cells, t.lines, strict=True):
            if not _is_number(c) and c.lower() not in ("true", "false"):
                raise where.error(f"expected a number, found {c[:40]!r}", int(q), name) from None
        v = np.array(
            [
                1.0 if c.lower() == "true" else 0.0 if c.lower() == "false" else float(c)
                for c in cells
            ]
        )
    if len(v):
        check_finite(v[:, None], where, int(t.lines[0]), [name])
    return v


_VEC_CELL = re.compile(r"^\s*(?:[A-Za-z_][A-Za-z0-9_]*)?\s*[(\[]?(.*?)[)\]]?\s*$")


def _vector_cells(where: Where, t: Table, k: int, name: str) -> np.ndarray:
    out = np.empty((len(t.rows), 3))
    for r, (row, q) in enumerate(zip(t.rows, t.lines, strict=True)):
        m = _VEC_CELL.match(row[k])
        parts = [p for p in re.split(r"[,\s;]+", m.group(1) if m else "") if p]
        try:
            values = [float(p) for p in parts] if len(parts) == 3 else None
        except ValueError:
            values = None
        if values is None:
            raise where.error(
                f"expected a vector of 3 numbers (e.g. 'Vector3(1,2,3)' or '1 2 3'), found {row[k][:60]!r}",
                int(q),
                name,
            )
        out[r] = values
    if len(out):
        check_finite(out, where, int(t.lines[0]), [name] * 3)
    return out


def _gather(where, t: Table, found, header, vectors, keys: dict) -> dict:
    """Arrays of the found quantities; ``keys`` maps a vector to its output component names."""
    cols = {}
    for (q, c), k in found.items():
        if c is None and q in vectors:
            v = _vector_cells(where, t, k, header[k])
            for a in range(3):
                cols[keys[q][a]] = v[:, a]
        elif q == "blockedDOFs":  # fixed when the three translations are blocked
            cols[q] = np.array([all(a in r[k] for a in "xyz") for r in t.rows])
        elif c is None:
            cols[q] = _numbers(where, t, k, header[k])
        else:
            cols[keys[q][c]] = _numbers(where, t, k, header[k])
    return cols


def _missing(where, t, what, need, names, vectors, header_line):
    return where.error(
        f"the {what} has no column for {' and '.join(need)}. Its header: {','.join(t.header)}. "
        f"Recognised names (case-insensitive): {_recognised(names, vectors)}; or pass "
        f"columns={{'<header name>': '{need[0]}', ...}}",
        header_line,
    )


def _z_and_complete(where, t, cols, vectors, keys, what):
    for q in vectors:
        comp = keys[q]
        have = [c in cols for c in comp]
        if any(have) and not all(have[:2]):
            raise where.error(
                f"the {what} has {', '.join(c for c, h in zip(comp, have, strict=True) if h)} but not "
                f"{', '.join(c for c, h in zip(comp, have, strict=True) if not h)} (the components of {q})",
                t.header_line,
            )
        if have[0] and have[1] and not have[2]:
            cols[comp[2]] = np.zeros(len(t.rows))  # a 2-D run written without z


def interaction_columns(where: Where, raw: bytes, columns=None) -> tuple[dict, int]:
    """The snippet-CSV columns (``id1 id2 nx ... cdz``) of a user's interactions file, and its first row's line."""
    what = "interactions file"
    t = read_table(where, raw, what)
    found, header = _map_header(where, t, columns, INTERACTION_NAMES, INTERACTION_VECTORS, what)
    need = [q for q in ("id1", "id2") if (q, None) not in found]
    if need:
        raise _missing(where, t, what, need, INTERACTION_NAMES, INTERACTION_VECTORS, t.header_line)
    cols = _gather(where, t, found, header, INTERACTION_VECTORS, INTERACTION_VECTORS)
    _z_and_complete(where, t, cols, INTERACTION_VECTORS, INTERACTION_VECTORS, what)
    first = int(t.lines[0]) if len(t.lines) else t.header_line + 1
    return cols, first


def body_columns(where: Where, raw: bytes, columns=None) -> tuple[dict, int, float]:
    """``id x y z radius`` (+ ``type vx vy vz dynamic``) of a user's bodies file, its first row's line and rounding."""
    what = "bodies file"
    t = read_table(where, raw, what)
    found, header = _map_header(where, t, columns, BODY_NAMES, BODY_VECTORS, what)
    cols = _gather(where, t, found, header, BODY_VECTORS, BODY_VECTORS)
    if "radius" not in cols and "diameter" in cols:
        cols["radius"] = cols.pop("diameter") / 2
    need = [q for q in ("x", "y", "radius") if q not in cols]
    if need:
        raise _missing(where, t, what, need, BODY_NAMES, BODY_VECTORS, t.header_line)
    _z_and_complete(where, t, cols, BODY_VECTORS, BODY_VECTORS, what)
    fixed = None
    for q, is_fixed in (
        ("dynamic", lambda v: v == 0),
        ("fixed", lambda v: v != 0),
        ("blockedDOFs", lambda v: v.astype(bool)),
    ):
        if q in cols:
            f = is_fixed(cols.pop(q))
            fixed = f if fixed is None else fixed | f
    if fixed is not None:
        cols["dynamic"] = (~fixed).astype(np.float64)
    first = int(t.lines[0]) if len(t.lines) else t.header_line + 1
    sep = t.sep.encode() if t.sep else None
    pos = [found[("pos", a)] for a in range(2) if ("pos", a) in found]
    eps = printed_eps(raw.split(b"\n", t.header_line)[-1], pos or None, sep)
    return cols, first, eps
