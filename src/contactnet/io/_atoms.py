"""``dump custom`` particle frames, and their pairing with ``dump local`` frames.

LAMMPS and LIGGGHTS write particles with the same ``dump custom`` command
(LIGGGHTS is a LAMMPS fork), so both readers take their particles, the
matching of contact frames to particle frames and the checks on integer
columns from here; what differs, the meaning of the contact columns, stays in
:mod:`contactnet.io.lammps` and :mod:`contactnet.io.liggghts`.
"""

from __future__ import annotations

from collections.abc import Generator, Iterator
from typing import Any

import numpy as np

from ..errors import ValidationError
from ..tables import Box
from ._core import (
    NO_TYPE,
    POS_EPS,
    POS_ERR,
    FrameMatcher,
    check_finite,
    check_integers,
    position_error,
    printed_eps,
)
from ._scan import Block, iter_blocks, parse_numeric, prefetch_blocks
from ._walls import static_ids

__all__ = [
    "FMT_ATOMS",
    "int_column",
    "matched_frames",
    "particle_usecols",
    "prefetch_series",
    "read_particle_block",
]

FMT_ATOMS = "lammps dump custom"

_ID_EXACT_LIMIT = 1_000_000


def box_of(block: Block, dim: int) -> Box:
    """The frame's :class:`~contactnet.tables.Box` in ``dim`` dimensions (tilt only when non-zero)."""
    b = block.box
    tilt = None
    if b.tilt is not None and any(t != 0 for t in b.tilt):
        tilt = (b.tilt[0],) if dim == 2 else b.tilt
    try:
        return Box(b.lo[:dim], b.hi[:dim], b.periodic[:dim], tilt=tilt)
    except ValidationError as e:
        raise block.where.error(f"invalid box: {e}") from None


def int_column(block: Block, arr: np.ndarray, k: int, what: str) -> np.ndarray:
    """Column ``k`` of the parsed rows as int64, refusing fractions and ``%g``-rounded ids."""
    v = arr[:, k]
    name = block.columns[k]
    check_integers(v, block.where, block.data_line, what, name)
    if v.size and np.abs(v).max() >= _ID_EXACT_LIMIT:
        # %g (6 significant digits, the engines' default) turns 1234567 into 1.23457e+06
        for r, line in enumerate(block.data.splitlines()):
            words = line.split()
            if len(words) > k and (b"e" in words[k] or b"E" in words[k]):
                raise block.where.error(
                    f"the {what} {words[k].decode()!r} is written with 6 significant digits (%g), "
                    "so ids of 10^6 and more are ambiguous; write them exactly, e.g. "
                    "`dump_modify <dump-ID> format float %.15g` (LAMMPS) or `format line` with %d",
                    block.data_line + r,
                    name,
                )
    return v.astype(np.int64)


def check_unique_ids(block: Block, ids: np.ndarray) -> None:
    """Refuse an atom id written twice in a frame, naming the line of its second row."""
    if len(ids) < 2:
        return
    lo = int(ids.min())
    if int(ids.max()) - lo < 4 * len(ids) + 1024:  # dense ids: one counting pass
        counts = np.bincount(ids - lo)
        if counts.max() <= 1:
            return
        dup = np.flatnonzero(counts > 1) + lo
    else:
        u, counts = np.unique(ids, return_counts=True)
        if counts.max() <= 1:
            return
        dup = u[counts > 1]
    rows = np.flatnonzero(np.isin(ids, dup))
    first: dict[int, int] = {}  # atom id -> its first row
    for r in rows:
        v = int(ids[r])
        if v in first:
            raise block.where.error(
                f"atom id {v} appears twice in the frame (also at line "
                f"{block.data_line + first[v]}); expected each atom once",
                block.data_line + int(r),
                block.columns[block.columns.index("id")],
            )
        first[v] = int(r)


_PARTICLE_COLUMNS = frozenset(
    {"id", "type", "radius", "diameter", "vx", "vy", "vz", "fx", "fy", "fz"}
    | {f"{a}{k}" for a in "xyz" for k in ("", "u", "s", "su")}
)


def particle_usecols(block: Block, dim: int | None) -> set[int]:
    """Header positions of the ``dump custom`` columns :func:`read_particle_block` reads."""
    skip = {"vz", "fz"} if dim == 2 else set()
    return {q for q, c in enumerate(block.columns) if c in _PARTICLE_COLUMNS and c not in skip}


def read_particle_block(block: Block, dim: int | None):
    """Parse a ``dump custom`` frame into canonical particle columns.

    Parameters
    ----------
    block : Block
        An ``ITEM: ATOMS`` frame.
    dim : int or None
        2 or 3; None detects 2-D when every z is equal.

    Returns
    -------
    (dict, Box, int)
        Column arrays (``id type x y z radius`` and any of ``vx..fz``), the
        box and the dimension.

    Raises
    ------
    DumpParseError
        A required column is missing, or a value is not finite or not an
        integer id/type (file, frame, line).
    """
    arr = parse_numeric(block)
    check_finite(arr, block.where, block.data_line, block.columns, particle_usecols(block, dim))
    cols = {c: k for k, c in enumerate(block.columns)}
    missing = []
    if "id" not in cols:
        missing.append("id")
    pos_kind = None
    for kind in ("", "u", "s", "su"):
        if all(f"{a}{kind}" in cols for a in "xy"):
            pos_kind = kind
            break
    if pos_kind is None:
        missing.append("x y (or xs ys, xu yu, xsu ysu)")
    if "radius" not in cols and "diameter" not in cols:
        missing.append("radius (or diameter)")
    if missing:
        raise block.where.error(
            f"missing required column(s) {', '.join(missing)}; the header has "
            f"{' '.join(block.columns)}. Add them to the dump custom command.",
            block.header_line,
        )
    # columns, plus the Where of a missing type column (NO_TYPE) and the printed eps (POS_EPS)
    out: dict[str, Any] = {"id": int_column(block, arr, cols["id"], "atom id")}
    check_unique_ids(block, out["id"])
    n = len(out["id"])
    if "type" in cols:
        out["type"] = int_column(block, arr, cols["type"], "atom type")
    else:
        out["type"] = np.ones(n, np.int64)
        out[NO_TYPE] = block.where.at(block.header_line, "type")
    z_name = f"z{pos_kind}"
    has_z = z_name in cols
    s = np.zeros((n, 3))
    for q, a in enumerate("xyz"):
        name = f"{a}{pos_kind}"
        if name in cols:
            s[:, q] = arr[:, cols[name]]
    if dim is None:
        dim = 2 if (not has_z or n == 0 or np.all(s[:, 2] == s[0, 2])) and n > 1 else 3
        if not has_z:
            dim = 2
    b = block.box
    pcols = [cols[f"{a}{pos_kind}"] for a in "xyz" if f"{a}{pos_kind}" in cols]
    rcol = cols["radius"] if "radius" in cols else cols["diameter"]
    eps = printed_eps(block.data, [*pcols, rcol])
    scaled = None
    if pos_kind in ("s", "su"):
        lo, hi = b.lo, b.hi
        L = hi - lo
        xy, xz, yz = b.tilt if b.tilt is not None else (0.0, 0.0, 0.0)
        scaled = (L, (xy, xz, yz))
    perr = position_error(eps, [s[:, q] for q in range(3)], scaled)
    if scaled is not None:
        x = lo[0] + s[:, 0] * L[0] + s[:, 1] * xy + s[:, 2] * xz
        y = lo[1] + s[:, 1] * L[1] + s[:, 2] * yz
        z = lo[2] + s[:, 2] * L[2]
        s = np.column_stack([x, y, z])
    out[POS_ERR] = perr
    out[POS_EPS] = eps
    out["x"], out["y"], out["z"] = s[:, 0], s[:, 1], s[:, 2]
    out["radius"] = arr[:, cols["radius"]] if "radius" in cols else arr[:, cols["diameter"]] / 2
    for k in ("vx", "vy", "vz", "fx", "fy", "fz"):
        if k in cols and (dim == 3 or k[-1] != "z"):
            out[k] = arr[:, cols[k]]
    return out, box_of(block, dim), dim


def iter_series(
    paths: list[str], fmt: str, kind: str | None = None, allow_truncated: bool = False
) -> Iterator[Block]:
    """The frames of several dump files, one file after the other (``allow_truncated``: see
    :func:`~contactnet.io._scan.iter_blocks`)."""
    for p in paths:
        yield from iter_blocks(p, fmt=fmt, kind=kind, allow_truncated=allow_truncated)


def prefetch_series(
    paths: list[str],
    fmt: str,
    kind: str | None = None,
    want=None,
    usecols=None,
    allow_truncated: bool = False,
) -> Generator[Block, None, None]:  # a generator: callers close() it
    """:func:`iter_series` with the next frame scanned and parsed in a worker thread."""
    return prefetch_blocks(
        lambda: iter_series(paths, fmt, kind, allow_truncated),
        None if want is None else (lambda t: t in want),
        usecols,
    )


def particle_matcher(
    paths: list[str], want=None, usecols=None, allow_truncated: bool = False
) -> FrameMatcher:
    """A :class:`FrameMatcher` over the ``dump custom`` files ``paths``, parsed ahead."""
    return FrameMatcher(
        prefetch_series(paths, FMT_ATOMS, "atoms", want, usecols, allow_truncated),
        ", ".join(paths),
    )


def static_from_blocks(
    paths: list[str], dim_hint, allow_truncated: bool = False
) -> np.ndarray | None:
    """Ids that keep their position in every particle frame (``walls="auto"``)."""

    def frames():
        for b in iter_series(paths, FMT_ATOMS, "atoms", allow_truncated):
            parts, _box, _ = read_particle_block(b, dim_hint)
            yield parts["id"], np.column_stack([parts["x"], parts["y"], parts["z"]])

    return static_ids(frames())


def matched_frames(blocks, matcher, want, dim, what: str, progress_callback=None):
    """Contact blocks paired with their particle frame: yields ``(block, particles, box)``.

    Skips frames not in ``want`` unparsed, reports bytes read, and refuses a
    per-atom dump given as the contact file (``what`` names the expected dump).
    """
    for cb in blocks:
        if cb.kind == "atoms":
            raise cb.where.error(
                f"this is a per-atom dump (ITEM: ATOMS); expected the {what} as path and this "
                "file as particles=",
                cb.header_line,
            )
        if progress_callback is not None:
            progress_callback(cb.extra["bytes_read"])
        if want is not None and cb.timestep not in want:
            continue
        pb = matcher.get(cb.where, cb.line)
        if cb.time is None:
            cb.time = pb.time
        parts, box, _ = read_particle_block(pb, dim)
        yield cb, parts, box
