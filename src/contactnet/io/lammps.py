"""LAMMPS: ``dump custom`` particles + ``dump local`` contacts -> canonical tables.

Conventions (observed in the bundled real dumps, ``data_samples/lammps/``):

* ``compute pair/local``: ``fx fy fz`` are the *normal* force on atom i
  (``patom1``) along ``x_i - x_j``; ``force`` is its signed magnitude
  (positive repulsive); ``dist`` the centre distance. For the granular pair
  styles (``gran/hooke``, ``gran/hooke/history``, ``gran/hertz/history``,
  ``granular``) ``p1 p2 p3`` are the tangential force on i and ``p4`` its
  magnitude. The canonical ``fx fy fz`` are the total, normal + tangential.
* With the default ``cutoff type`` many rows are neighbour pairs that do not
  touch (``dist >= r_i + r_j``, every force 0); a row is a contact when
  ``dist < r_i + r_j`` or any force in it is non-zero.
* ``fn`` is ``max(force, 0)``: the damping part of a Hookean/Hertzian normal
  force can make it tensile during unloading; the true vector stays in
  ``fx fy fz``.
* Column names are the user's ``c_ID[k]``: their meaning comes from
  ``columns=`` or from the ``compute`` lines of ``input_script=`` (an input
  script or ``log.lammps``). Columns already named by a keyword (``patom1``,
  ``dist``, ... via ``dump_modify colname`` or :func:`write_lammps`) need
  neither.
* ``index`` restarts each frame; frames can be empty; i/j order is
  arbitrary; positions may lie slightly outside the box (wrapped here along
  periodic axes).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DumpParseError, ValidationError
from ..tables import Box, Snapshot
from ..tables._ids import IdLookup
from ._scan import Block, expand_paths, iter_blocks, parse_numeric, prefetch_blocks
from ._script import ScriptInfo, parse_script
from ._walls import check_walls_spec, static_ids, wall_mask

__all__ = ["iter_read_lammps", "read_particle_block", "write_lammps"]

FMT_LOCAL = "lammps dump local"
FMT_ATOMS = "lammps dump custom"

#: Pair styles whose compute pair/local p1..p3 are the tangential force on i.
GRANULAR_STYLES = ("gran/hooke", "gran/hooke/history", "gran/hertz/history", "granular")

_LOCAL_KEYWORDS = {
    "index",
    "patom1",
    "patom2",
    "natom1",
    "natom2",
    "ptype1",
    "ptype2",
    "ntype1",
    "ntype2",
    "dist",
    "eng",
    "force",
    "fx",
    "fy",
    "fz",
} | {f"p{k}" for k in range(1, 21)}

_ID_EXACT_LIMIT = 1_000_000


# ------------------------------------------------------------------ particles
def _box_of(block: Block, dim: int) -> Box:
    b = block.box
    tilt = None
    if b.tilt is not None and any(t != 0 for t in b.tilt):
        tilt = (b.tilt[0],) if dim == 2 else b.tilt
    try:
        return Box(b.lo[:dim], b.hi[:dim], b.periodic[:dim], tilt=tilt)
    except ValidationError as e:
        raise block.error(f"invalid box: {e}") from None


def _check_finite(block: Block, arr: np.ndarray, fmt: str, cols=None) -> None:
    """Raise on the first NaN/inf (lowest row) in the columns ``cols`` (default all)."""
    first = None
    for c in range(arr.shape[1]) if cols is None else sorted(cols):
        v = arr[:, c]
        if np.isfinite(v.sum()):
            continue  # one pass per column; a sum that overflows falls through to the check
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size and (first is None or bad[0] < first[0]):
            first = (int(bad[0]), c)
    if first is not None:
        r, c = first
        raise block.error(
            f"expected finite numbers, found {arr[r, c]} in column '{block.columns[c]}'",
            block.data_line + r,
            fmt,
        )


def _int_column(block: Block, arr: np.ndarray, k: int, fmt: str, what: str) -> np.ndarray:
    v = arr[:, k]
    bad = v != np.round(v)
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        raise block.error(
            f"expected an integer {what} in column '{block.columns[k]}', found {v[r]!r}",
            block.data_line + r,
            fmt,
        )
    if v.size and np.abs(v).max() >= _ID_EXACT_LIMIT:
        # %g (6 significant digits, the engines' default) turns 1234567 into 1.23457e+06
        rows = block.data.splitlines()
        for r, line in enumerate(rows):
            words = line.split()
            if len(words) > k and (b"e" in words[k] or b"E" in words[k]):
                raise block.error(
                    f"the {what} {words[k].decode()!r} in column '{block.columns[k]}' is written with 6 "
                    "significant digits (%g), so ids of 10^6 and more are ambiguous; write them exactly, "
                    "e.g. `dump_modify <dump-ID> format float %.15g` (LAMMPS) or `format line` with %d",
                    block.data_line + r,
                    fmt,
                )
    return v.astype(np.int64)


_PARTICLE_COLUMNS = frozenset(
    {"id", "type", "radius", "diameter", "vx", "vy", "vz", "fx", "fy", "fz"}
    | {f"{a}{k}" for a in "xyz" for k in ("", "u", "s", "su")}
)


def particle_usecols(block: Block, dim: int | None) -> set[int]:
    """Header positions of the ``dump custom`` columns :func:`read_particle_block` reads."""
    skip = {"vz", "fz"} if dim == 2 else set()
    return {q for q, c in enumerate(block.columns) if c in _PARTICLE_COLUMNS and c not in skip}


def read_particle_block(block: Block, dim: int | None, fmt: str = FMT_ATOMS):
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
    """
    arr = parse_numeric(block, fmt)
    _check_finite(block, arr, fmt, particle_usecols(block, dim))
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
        raise block.error(
            f"missing required column(s) {', '.join(missing)}; the header has "
            f"{' '.join(block.columns)}. Add them to the dump custom command.",
            block.data_line - 1,
            fmt,
        )
    out = {"id": _int_column(block, arr, cols["id"], fmt, "atom id")}
    n = len(out["id"])
    out["type"] = (
        _int_column(block, arr, cols["type"], fmt, "atom type")
        if "type" in cols
        else np.ones(n, np.int64)
    )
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
    if pos_kind in ("s", "su"):
        lo, hi = b.lo, b.hi
        L = hi - lo
        xy, xz, yz = b.tilt if b.tilt is not None else (0.0, 0.0, 0.0)
        x = lo[0] + s[:, 0] * L[0] + s[:, 1] * xy + s[:, 2] * xz
        y = lo[1] + s[:, 1] * L[1] + s[:, 2] * yz
        z = lo[2] + s[:, 2] * L[2]
        s = np.column_stack([x, y, z])
    out["x"], out["y"], out["z"] = s[:, 0], s[:, 1], s[:, 2]
    out["radius"] = arr[:, cols["radius"]] if "radius" in cols else arr[:, cols["diameter"]] / 2
    for k in ("vx", "vy", "vz", "fx", "fy", "fz"):
        if k in cols and (dim == 3 or k[-1] != "z"):
            out[k] = arr[:, cols[k]]
    return out, _box_of(block, dim), dim


# ------------------------------------------------------------------ contacts
def resolve_local_columns(
    header: list[str],
    columns=None,
    script: ScriptInfo | None = None,
    dump_keywords=frozenset(_LOCAL_KEYWORDS),
) -> list[str | None]:
    """Map each dump-local header column to a compute keyword (None when unknown).

    ``columns`` wins: a mapping ``{header name: keyword}`` or a list of
    keywords, one per column. Then header names that already are keywords,
    then ``c_ID[k]`` looked up in the script's ``compute`` lines.
    """
    out: list[str | None] = [None] * len(header)
    if columns is not None:
        if isinstance(columns, Mapping):
            for k, h in enumerate(header):
                if h in columns:
                    out[k] = columns[h]
        else:
            columns = list(columns)
            if len(columns) != len(header):
                raise ValueError(
                    f"The 'columns' parameter lists {len(columns)} names but the dump has "
                    f"{len(header)} columns ({' '.join(header)})."
                )
            return [c if c else None for c in columns]
    for k, h in enumerate(header):
        if out[k] is None and h in dump_keywords:
            out[k] = h
        if out[k] is None and script is not None:
            out[k] = script.keywords_of(h)
    return out


def local_usecols(kw: list, dim: int | None) -> set[int]:
    """Header positions of the local columns :func:`_local_frame` reads (``kw`` from
    :func:`resolve_local_columns`); a 2-D frame needs no z components."""
    want = {"patom1", "patom2", "dist", "force", "fx", "fy", "p1", "p2", "p4"}
    if dim != 2:
        want |= {"fz", "p3"}
    return {q for q, k in enumerate(kw) if k in want}


def _local_frame(
    block: Block, kw: list, parts: dict, box: Box, granular: bool, fmt=FMT_LOCAL
) -> dict:
    arr = parse_numeric(block, fmt)
    usecols = local_usecols(kw, box.dim)  # what the worker parsed (2-D: no z components)
    _check_finite(block, arr, fmt, usecols)
    col = {k: q for q, k in enumerate(kw) if k is not None and q in usecols}
    i = _int_column(block, arr, col["patom1"], fmt, "atom id")
    j = _int_column(block, arr, col["patom2"], fmt, "atom id")
    ri, rj = IdLookup(parts["id"])(i, j)
    unknown = (ri < 0) | (rj < 0)
    if unknown.any():
        r = int(np.flatnonzero(unknown)[0])
        raise block.error(
            f"the contact ({i[r]}, {j[r]}) names a particle that is not in the particles "
            "frame of the same timestep; expected every patom1/patom2 id to be an atom id",
            block.data_line + r,
            fmt,
        )
    rad = parts["radius"]
    radsum = rad[ri] + rad[rj]
    dim = box.dim
    axes = "xyz"[:dim]

    def separation(ri, rj):  # x_j - x_i through the minimum image, one array per axis
        return box.minimum_image_columns([parts[a][rj] - parts[a][ri] for a in axes])

    if "dist" in col:
        dist = arr[:, col["dist"]]
    else:
        dist = np.sqrt(sum(v * v for v in separation(ri, rj)))
    keep = dist < radsum
    for k in ("force", "fx", "fy", "fz", "p1", "p2", "p3"):
        if k in col:
            keep |= arr[:, col[k]] != 0
    # the force columns used below, each a contiguous copy of the kept rows
    # (np.compress of a column is ~3x faster than arr[keep, q] on these sizes)
    sel = {k: np.compress(keep, arr[:, q]) for k, q in col.items() if k not in ("patom1", "patom2", "dist")}
    i, j, overlap = (np.compress(keep, v) for v in (i, j, radsum - dist))
    out = {"i": i, "j": j, "overlap": overlap}
    m = len(i)
    has_t = granular and all(f"p{k}" in col for k in (1, 2, 3)[:dim])
    fnvec = None
    if all(k in col for k in ("fx", "fy", "fz")[:dim]):
        fnvec = [sel[k] for k in ("fx", "fy", "fz")[:dim]]
    if "force" in col:
        fn_signed = sel["force"]
    elif fnvec is not None:
        # fx fy fz lie along x_i - x_j; repulsive when they point away from j
        d_ij = separation(np.compress(keep, ri), np.compress(keep, rj))
        with np.errstate(invalid="ignore", divide="ignore"):
            fn_signed = -sum(f * d for f, d in zip(fnvec, d_ij, strict=True)) / np.sqrt(
                sum(d * d for d in d_ij)
            )
        fn_signed = np.nan_to_num(np.asarray(fn_signed, dtype=np.float64))
    else:
        fn_signed = None
    if fn_signed is not None:
        out["fn"] = np.maximum(fn_signed, 0.0)
    if has_t:
        tvec = [sel[f"p{k}"] for k in (1, 2, 3)[:dim]]
        out["ft"] = np.abs(sel["p4"]) if "p4" in col else np.sqrt(sum(t * t for t in tvec))
        if fnvec is not None:
            for a, f, t in zip(axes, fnvec, tvec, strict=True):
                out[f"f{a}"] = f + t
            if dim == 2:
                out["fz"] = np.zeros(m)
    elif granular and "p4" in col:
        out["ft"] = np.abs(sel["p4"])
    return out


def _ensure_required(block: Block, kw: list, header_hint: str) -> None:
    missing = [k for k in ("patom1", "patom2") if k not in kw]
    if missing:
        unknown = [h for h, k in zip(block.columns, kw, strict=False) if k is None]
        raise block.error(
            f"cannot tell which columns hold {', '.join(missing)} (the pair's atom ids). The header has "
            f"{' '.join(block.columns)}; unresolved: {' '.join(unknown) or 'none'}. {header_hint}",
            block.data_line - 1,
            FMT_LOCAL,
        )


_HINT = (
    "Pass input_script= (the input script or log.lammps with the compute lines), or columns= "
    "mapping each c_ID[k] to its keyword, e.g. columns={'c_prop[1]': 'patom1', 'c_prop[2]': 'patom2', "
    "'c_pl[1]': 'dist', ...}."
)


class FrameMatcher:
    """Pairs contact frames with particle frames of the same timestep, streaming both."""

    def __init__(
        self, particle_blocks: Iterator[Block], fmt: str, contact_path: str, particle_path: str
    ):
        self.it = particle_blocks
        self.fmt = fmt
        self.cpath = contact_path
        self.ppath = particle_path
        self.pending = None
        self.seen = []

    def close(self) -> None:
        """Close the particle stream now (its file), not whenever the generator is collected."""
        close = getattr(self.it, "close", None)
        if close is not None:
            close()

    def get(self, cb: Block) -> Block:
        while True:
            pb = self.pending if self.pending is not None else next(self.it, None)
            self.pending = None
            if pb is None:
                raise DumpParseError(
                    f"{self.fmt} {cb.where()}: no particle frame with timestep {cb.timestep} in '{self.ppath}' "
                    f"(particle timesteps read: {_fmt_steps(self.seen)}); expected the particle and contact "
                    "dumps to be written at the same timesteps (same dump interval).",
                    path=cb.path,
                    timestep=cb.timestep,
                    line=cb.data_line - 9,
                )
            self.seen.append(pb.timestep)
            if pb.timestep == cb.timestep:
                return pb
            if pb.timestep > cb.timestep:
                self.pending = pb
                raise DumpParseError(
                    f"{self.fmt} {cb.where()}: the particles file '{self.ppath}' has no frame with timestep "
                    f"{cb.timestep} (next particle timestep {pb.timestep}; read so far: "
                    f"{_fmt_steps(self.seen)}); expected matching timesteps.",
                    path=cb.path,
                    timestep=cb.timestep,
                    line=cb.data_line - 9,
                )


def _fmt_steps(s: list) -> str:
    return ", ".join(map(str, s[:6])) + (", ..." if len(s) > 6 else "") if s else "none"


def iter_series(paths: list[str], fmt: str, kind: str | None = None) -> Iterator[Block]:
    for p in paths:
        yield from iter_blocks(p, fmt=fmt, kind=kind)


def prefetch_series(
    paths: list[str], fmt: str, kind: str | None = None, want=None, usecols=None
) -> Iterator[Block]:
    """:func:`iter_series` with the next frame scanned and parsed in a worker thread."""
    return prefetch_blocks(
        lambda: iter_series(paths, fmt, kind),
        fmt,
        None if want is None else (lambda t: t in want),
        usecols,
    )


def _static_from_blocks(paths: list[str], dim_hint) -> np.ndarray | None:
    def frames():
        for b in iter_series(paths, FMT_ATOMS, "atoms"):
            parts, _box, _ = read_particle_block(b, dim_hint)
            yield parts["id"], np.column_stack([parts["x"], parts["y"], parts["z"]])

    return static_ids(frames())


def build_snapshot(
    parts: dict,
    cons: dict | None,
    box: Box,
    block: Block,
    *,
    walls,
    static,
    fixed=None,
    source: str,
    fmt: str,
    check_normals: bool = True,
    extra_parts=None,
) -> Snapshot:
    """Wall flags + validation; a ValidationError becomes a DumpParseError naming file and frame."""
    p = dict(parts)
    p["wall"] = wall_mask(walls, p, box.lo, box.hi, box.periodic, fixed=fixed, static=static)
    p.pop("fixed", None)
    # plain column arrays: from_pandas takes them without building a DataFrame first
    pdf = p
    if extra_parts is not None:
        pdf = pd.concat([pd.DataFrame(p), pd.DataFrame(extra_parts)], ignore_index=True)
    try:
        return Snapshot.from_pandas(
            pdf,
            cons,
            box,
            frame=block.timestep,
            time=block.time,
            source=source,
            check_normals=check_normals,
        )
    except ValidationError as e:
        raise DumpParseError(
            f"{fmt} {block.where()}: {e}", path=block.path, timestep=block.timestep
        ) from e


def iter_read_lammps(
    path,
    *,
    particles=None,
    columns=None,
    walls=None,
    input_script=None,
    frames=None,
    dim: int | None = None,
    progress_callback=None,
) -> Iterator[Snapshot]:
    """Yield one Snapshot per frame of a LAMMPS ``dump local`` contact dump.

    Parameters
    ----------
    path : str, path-like, list or glob pattern
        The ``dump local`` file(s) of ``compute property/local patom1 patom2``
        and ``compute pair/local``; gzip is read transparently; a ``*``
        pattern is a ``dump.*`` series sorted numerically.
    particles : str, path-like, list or glob pattern
        The ``dump custom`` file(s) with ``id``, positions (``x y z``,
        ``xs ys zs``, ``xu yu zu`` or ``xsu ysu zsu``) and ``radius`` or
        ``diameter``; optional ``type``, ``vx vy vz``, ``fx fy fz``. Frames
        are matched to contact frames by timestep.
    columns : dict or list, optional
        Meaning of the local columns: ``{"c_pl[1]": "dist", ...}`` or one
        keyword per column (``patom1 patom2 dist force fx fy fz p1 ...``).
    walls : None, "auto" or dict
        See :mod:`contactnet.io._walls`.
    input_script : str or path-like, optional
        Input script or ``log.lammps``: its ``compute`` lines name the
        columns, its ``pair_style`` tells what ``p1..p3`` are, ``dimension 2``
        or ``fix enforce2d`` makes the frames 2-D.
    frames : iterable of int, optional
        Timesteps to read; other frames are skipped unparsed.
    dim : {2, 3}, optional
        Override the dimension (default: 2 when the script says so or every
        z is equal).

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
        raise ValueError(
            "The 'particles' parameter of the lammps reader is required: the dump custom file "
            "with id, positions and radius (the dump local has no positions). Got None instead."
        )
    cpaths = expand_paths(path)
    ppaths = expand_paths(particles)
    script = parse_script(input_script) if input_script else None
    if dim is None and script is not None and script.is_2d:
        dim = 2
    granular = True
    if script is not None and script.pair_style is not None:
        granular = any(
            script.pair_style.startswith(s) or s in script.pair_style.split()
            for s in GRANULAR_STYLES
        )
    want = None if frames is None else {int(f) for f in frames}
    static = _static_from_blocks(ppaths, dim) if walls == "auto" else None
    def contact_cols(block):  # the worker parses only the columns the frame needs
        try:
            return local_usecols(resolve_local_columns(block.columns, columns, script), dim)
        except ValueError:
            return None  # the main thread reports the bad columns= when it gets there

    matcher = FrameMatcher(
        prefetch_series(ppaths, FMT_ATOMS, "atoms", want, lambda b: particle_usecols(b, dim)),
        FMT_LOCAL,
        cpaths[0],
        ", ".join(ppaths),
    )
    blocks = prefetch_series(cpaths, FMT_LOCAL, want=want, usecols=contact_cols)
    try:
        yield from _lammps_frames(
            blocks, matcher, want, dim, columns, script, granular, walls, static, progress_callback
        )
    finally:
        matcher.close()
        blocks.close()


def matched_frames(blocks, matcher, want, dim, fmt: str, what: str, progress_callback=None):
    """Contact blocks paired with their particle frame: yields ``(block, particles, box)``.

    Skips frames not in ``want`` unparsed, reports bytes read, and refuses a
    per-atom dump given as the contact file (``what`` names the expected dump).
    """
    for cb in blocks:
        if cb.kind == "atoms":
            raise cb.error(
                f"this is a per-atom dump (ITEM: ATOMS); expected the {what} as path and this "
                "file as particles=",
                cb.data_line - 1,
                fmt,
            )
        if progress_callback is not None:
            progress_callback(cb.extra["bytes_read"])
        if want is not None and cb.timestep not in want:
            continue
        pb = matcher.get(cb)
        if cb.time is None:
            cb.time = pb.time
        parts, box, _ = read_particle_block(pb, dim)
        yield cb, parts, box


def _lammps_frames(
    blocks, matcher, want, dim, columns, script, granular, walls, static, progress_callback
):
    frames = matched_frames(
        blocks,
        matcher,
        want,
        dim,
        FMT_LOCAL,
        "contact dump local (ITEM: ENTRIES)",
        progress_callback,
    )
    for cb, parts, box in frames:
        kw = resolve_local_columns(cb.columns, columns, script)
        _ensure_required(cb, kw, _HINT)
        cons = _local_frame(cb, kw, parts, box, granular)
        src = f"lammps {os.path.basename(cb.path)}"
        yield build_snapshot(
            parts, cons, box, cb, walls=walls, static=static, source=src, fmt=FMT_LOCAL
        )


# -------------------------------------------------------------------- writer
def write_lammps(data, particles_path, contacts_path, *, overwrite: bool = False) -> None:
    """Write a Snapshot or Dataset as LAMMPS-style text dumps that :func:`read` reads back.

    Particles go to a ``dump custom`` file (``id type x y z radius`` plus any of
    ``vx vy vz fx fy fz``); contacts to a ``dump local`` file whose columns are
    named by their ``compute pair/local`` keywords (as ``dump_modify
    colname`` would), so no input script is needed to read it:
    ``index patom1 patom2 dist force fx fy fz p1 p2 p3 p4`` with the LAMMPS
    granular conventions (``fx fy fz`` the normal force on ``patom1`` along
    ``x_i - x_j``, ``p1 p2 p3`` the tangential force on ``patom1``, ``p4`` its
    magnitude, ``force`` = ``fn``). Numbers are written with 17 significant
    digits. Wall flags are not a LAMMPS column: read back with
    ``walls={"ids": ...}`` or ``"auto"``.

    Parameters
    ----------
    data : Snapshot or Dataset
        Frames to write, in order; ``frame`` becomes the timestep.
    particles_path, contacts_path : str or path-like
        Output files (``.gz`` compresses).
    overwrite : bool
        Replace existing files.
    """
    import gzip

    snaps = [data] if isinstance(data, Snapshot) else data
    for p in (particles_path, contacts_path):
        if Path(p).exists() and not overwrite:
            raise FileExistsError(f"'{p}' exists; pass overwrite=True to replace it.")

    def _open(p):
        return gzip.open(p, "wt") if str(p).endswith(".gz") else open(p, "w")

    tmp = [Path(str(p) + ".tmp-contactnet") for p in (particles_path, contacts_path)]
    try:
        with _open(tmp[0]) as fp, _open(tmp[1]) as fc:
            for s in snaps:
                _write_frame(s, fp, fc)
        os.replace(tmp[0], particles_path)
        os.replace(tmp[1], contacts_path)
    finally:
        for t in tmp:
            t.unlink(missing_ok=True)


def _g(a: np.ndarray) -> np.ndarray:
    return np.char.mod("%.17g", np.asarray(a, dtype=np.float64))


def _write_frame(s: Snapshot, fp, fc) -> None:
    box = s.box
    lo = np.zeros(3)
    hi = np.array([0.5, 0.5, 0.5])
    lo[: box.dim], hi[: box.dim] = box.lo, box.hi
    if box.dim == 2:
        lo[2], hi[2] = -0.5, 0.5
    per = list(box.periodic) + [True] * (3 - box.dim)
    flags = " ".join("pp" if p else "ff" for p in per)
    if box.triclinic:
        t = list(box.tilt) + [0.0] * (3 - len(box.tilt))
        xy, xz, yz = t
        blo = [lo[0] + min(0.0, xy, xz, xy + xz), lo[1] + min(0.0, yz), lo[2]]
        bhi = [hi[0] + max(0.0, xy, xz, xy + xz), hi[1] + max(0.0, yz), hi[2]]
        bounds = "".join(f"{blo[k]:.17g} {bhi[k]:.17g} {t[k]:.17g}\n" for k in range(3))
        bhead = f"ITEM: BOX BOUNDS xy xz yz {flags}\n"
    else:
        bounds = "".join(f"{lo[k]:.17g} {hi[k]:.17g}\n" for k in range(3))
        bhead = f"ITEM: BOX BOUNDS {flags}\n"
    p = s.particles
    pcols = ["id", "type", "x", "y", "z", "radius"] + [
        c for c in ("vx", "vy", "vz", "fx", "fy", "fz") if c in p.columns
    ]
    fp.write(
        f"ITEM: TIMESTEP\n{s.frame}\nITEM: NUMBER OF ATOMS\n{len(p)}\n{bhead}{bounds}"
        f"ITEM: ATOMS {' '.join(pcols)}\n"
    )
    if len(p):
        parts = [p["id"].to_numpy().astype(str), p["type"].to_numpy().astype(str)]
        parts += [_g(p[c].to_numpy()) for c in pcols[2:]]
        fp.write("\n".join(" ".join(r) for r in zip(*parts, strict=False)) + "\n")
    c = s.contacts
    m = len(c)
    ccols = ["index", "patom1", "patom2", "dist"]
    vals = []
    if m:
        ci, cj = s.contact_index()
        r = p["radius"].to_numpy()
        if "overlap" in c.columns:
            dist = r[ci] + r[cj] - c["overlap"].to_numpy()
        else:
            dist = np.linalg.norm(box.minimum_image(s.positions[cj] - s.positions[ci]), axis=1)
        n = np.zeros((m, 3))
        n[:, : box.dim] = s.normals
        fn = c["fn"].to_numpy()
        ft = c["ft"].to_numpy()
        vals = [
            np.arange(1, m + 1).astype(str),
            c["i"].to_numpy().astype(str),
            c["j"].to_numpy().astype(str),
            _g(dist),
        ]
        # a source without forces (NaN in every row) gets no force columns, never "nan"
        if not np.isnan(fn).all():
            fnorm = -fn[:, None] * n  # the normal force on i points away from j
            vals += [_g(fn)] + [_g(fnorm[:, q]) for q in range(3)]
            ccols += ["force", "fx", "fy", "fz"]
            if all(k in c.columns for k in ("fx", "fy", "fz")):
                tan = c[["fx", "fy", "fz"]].to_numpy() - fnorm
                vals += [_g(tan[:, q]) for q in range(3)]
                ccols += ["p1", "p2", "p3"]
        if not np.isnan(ft).all():
            vals.append(_g(ft))
            ccols.append("p4")
    else:
        ccols += ["force", "fx", "fy", "fz", "p1", "p2", "p3", "p4"]
    fc.write(
        f"ITEM: TIMESTEP\n{s.frame}\nITEM: NUMBER OF ENTRIES\n{m}\n{bhead}{bounds}"
        f"ITEM: ENTRIES {' '.join(ccols)}\n"
    )
    if m:
        fc.write("\n".join(" ".join(r) for r in zip(*vals, strict=False)) + "\n")
