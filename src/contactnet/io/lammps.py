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
import re
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..tables import Box, IdLookup, Snapshot
from ._atoms import (
    int_column,
    matched_frames,
    particle_matcher,
    particle_usecols,
    prefetch_series,
    read_particle_block,
    static_from_blocks,
)
from ._core import (
    POS_ERR,
    build_snapshot,
    check_against_particles,
    check_finite,
    expand_paths,
    position_error,
    printed_eps,
)
from ._scan import Block, parse_numeric
from ._script import ScriptInfo, parse_script
from ._walls import check_walls_spec

__all__ = ["iter_read_lammps", "read_particle_block", "write_lammps"]

FMT_LOCAL = "lammps dump local"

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
                raise ParameterError(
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


def _local_frame(block: Block, kw: list, parts: dict, box: Box, granular: bool) -> dict:
    arr = parse_numeric(block)
    usecols = local_usecols(kw, box.dim)  # what the worker parsed (2-D: no z components)
    check_finite(arr, block.where, block.data_line, block.columns, usecols)
    col = {k: q for q, k in enumerate(kw) if k is not None and q in usecols}
    i = int_column(block, arr, col["patom1"], "atom id")
    j = int_column(block, arr, col["patom2"], "atom id")
    ri, rj = IdLookup(parts["id"])(i, j)
    unknown = (ri < 0) | (rj < 0)
    if unknown.any():
        r = int(np.flatnonzero(unknown)[0])
        raise block.where.error(
            f"the contact ({i[r]}, {j[r]}) names a particle that is not in the particles "
            "frame of the same timestep; expected every patom1/patom2 id to be an atom id",
            block.data_line + r,
        )
    rad = parts["radius"]
    radsum = rad[ri] + rad[rj]
    dim = box.dim
    axes = "xyz"[:dim]

    def separation(ri, rj):  # x_j - x_i through the minimum image, one array per axis
        return box.minimum_image_columns([parts[a][rj] - parts[a][ri] for a in axes])

    if "dist" in col:
        dist = arr[:, col["dist"]]
        perr = parts.get(POS_ERR)
        if perr is None:  # positions from elsewhere (MDAnalysis): as if printed with %g
            perr = position_error(printed_eps(b""), [parts[a] for a in axes])
        _check_dist(block, col["dist"], i, j, dist, separation(ri, rj), perr[:dim])
    else:
        dist = np.sqrt(sum(v * v for v in separation(ri, rj)))
    keep = dist < radsum
    for k in ("force", "fx", "fy", "fz", "p1", "p2", "p3"):
        if k in col:
            keep |= arr[:, col[k]] != 0
    # the force columns used below, each a contiguous copy of the kept rows
    # (np.compress of a column is ~3x faster than arr[keep, q] on these sizes)
    sel = {
        k: np.compress(keep, arr[:, q])
        for k, q in col.items()
        if k not in ("patom1", "patom2", "dist")
    }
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


def _check_dist(block: Block, q: int, i, j, dist, sep, pos_err) -> None:
    """The ``dist`` column against the centre distance of the particles file (minimum image).

    Both are printed numbers: a coordinate within ``pos_err`` (per axis, see
    :func:`~contactnet.io._core.position_error`) makes each separation
    component within ``2 pos_err``, so the distance within ``2 sum(pos_err)``;
    ``dist`` itself is within ``eps dist`` (``eps`` from its printed digits).
    A larger difference is another run's particles or a moved particle.
    """
    d = sep[0] * sep[0]
    for v in sep[1:]:
        d += v * v
    np.sqrt(d, out=d)
    # one bound for the frame (eps max|dist| instead of eps |dist| per row: looser by
    # at most 5e-6 of the cutoff, and a scalar keeps the check at a few array passes)
    eps = printed_eps(block.data, [q])
    tol = (2.0 * float(np.sum(pos_err)) + eps * float(np.abs(dist).max(initial=0))) * (1 + 1e-9)
    check_against_particles(block.where, block.data_line, i, j, dist, d, tol, "dist column")


def _ensure_required(block: Block, kw: list, script: ScriptInfo | str | None) -> None:
    """Refuse a frame without patom1/patom2; ``script`` (or a fixed hint string) says what to pass."""
    missing = [k for k in ("patom1", "patom2") if k not in kw]
    unknown = [h for h, k in zip(block.columns, kw, strict=False) if k is None]
    if not missing and isinstance(script, ScriptInfo) and unknown:
        lost = _lost_computes(unknown, script)
        if lost:  # the columns of a compute the script does not define would be dropped unread
            raise block.where.error(
                f"cannot tell what the columns {' '.join(unknown)} are: "
                + "; ".join(script.not_found(c) for c in lost)
                + ".",
                block.header_line,
            )
    if missing:
        raise block.where.error(
            f"cannot tell which columns hold {', '.join(missing)} (the pair's atom ids). The header has "
            f"{' '.join(block.columns)}; unresolved: {' '.join(unknown) or 'none'}. "
            + (script if isinstance(script, str) else _hint(unknown, script)),
            block.header_line,
        )


def _hint(unknown: list, script: ScriptInfo | None) -> str:
    """What to pass: the computes the script lacks, or LIGGGHTS when one compute makes every column."""
    ids = _compute_ids(unknown)
    if script is not None:
        lost = _lost_computes(unknown, script)
        if lost:
            return "; ".join(script.not_found(c) for c in lost) + "."
        return _HINT
    if len(ids) == 1 and len(unknown) >= 3:
        return (
            f"Every column is from compute '{ids[0]}': the file may be a LIGGGHTS pair/gran/local "
            "dump (read it with format='liggghts', or pass its input_script=) or a LAMMPS one "
            "(pass input_script= with the compute lines, or columns=)."
        )
    return _HINT


def _compute_ids(columns: list) -> list[str]:
    return sorted({m.group(1) for h in columns if (m := re.fullmatch(r"c_([^\[]+)(\[\d+\])?", h))})


def _lost_computes(columns: list, script: ScriptInfo) -> list[str]:
    return [c for c in _compute_ids(columns) if c not in script.computes]


_HINT = (
    "Pass input_script= (the input script or log.lammps with the compute lines), or columns= "
    "mapping each c_ID[k] to its keyword, e.g. columns={'c_prop[1]': 'patom1', 'c_prop[2]': 'patom2', "
    "'c_pl[1]': 'dist', ...}."
)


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
    allow_truncated: bool = False,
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
    allow_truncated : bool
        Read a file whose last line has no newline as if it had one. LAMMPS
        ends every line with a newline, so by default such a file is
        truncated (a cut inside the last number reads as a shorter number)
        and refused.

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
            "The 'particles' parameter of the lammps reader is required: the dump custom file "
            "with id, positions and radius (the dump local has no positions). Got None instead."
        )
    cpaths = expand_paths(path)
    ppaths = expand_paths(particles, "particles")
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
    static = static_from_blocks(ppaths, dim, allow_truncated) if walls == "auto" else None

    def contact_cols(block):  # the worker parses only the columns the frame needs
        try:
            return local_usecols(resolve_local_columns(block.columns, columns, script), dim)
        except ValueError:
            return None  # the main thread reports the bad columns= when it gets there

    matcher = particle_matcher(ppaths, want, lambda b: particle_usecols(b, dim), allow_truncated)
    blocks = prefetch_series(
        cpaths, FMT_LOCAL, want=want, usecols=contact_cols, allow_truncated=allow_truncated
    )
    try:
        yield from _lammps_frames(
            blocks, matcher, want, dim, columns, script, granular, walls, static, progress_callback
        )
    finally:
        matcher.close()
        blocks.close()


def _lammps_frames(
    blocks, matcher, want, dim, columns, script, granular, walls, static, progress_callback
):
    frames = matched_frames(
        blocks, matcher, want, dim, "contact dump local (ITEM: ENTRIES)", progress_callback
    )
    for cb, parts, box in frames:
        kw = resolve_local_columns(cb.columns, columns, script)
        _ensure_required(cb, kw, script)
        cons = _local_frame(cb, kw, parts, box, granular)
        src = f"lammps {os.path.basename(cb.path)}"
        yield build_snapshot(
            parts, cons, box, cb.where, time=cb.time, walls=walls, static=static, source=src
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
