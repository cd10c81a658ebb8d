"""What every engine reader shares: error locations, compression, paths, frame
pairing, numeric checks and the last step from columns to a Snapshot.

The engine modules (``lammps``, ``liggghts``, ``yade``) hold only their
format and import from here (and from the ``ITEM:`` scanner
:mod:`contactnet.io._scan` and the ``dump custom`` reader
:mod:`contactnet.io._atoms` that LAMMPS and LIGGGHTS share), never from one
another.

Every error about a file's content is built by :meth:`Where.error`, so all
messages follow one template (docs/reading.md, "Errors")::

    lammps dump local 'contacts.dump', frame 3 (timestep 30000), line 4821: expected 9 columns, found 8
"""

from __future__ import annotations

import dataclasses
import glob
import os
import re
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DumpParseError, ParameterError, ValidationError
from ..tables import Box, Snapshot
from ._walls import wall_mask

__all__ = [
    "FrameMatcher",
    "GzipDamage",
    "Where",
    "build_snapshot",
    "check_finite",
    "check_integers",
    "compression",
    "expand_paths",
    "open_binary",
    "parse_text_rows",
]

_GZIP_MAGIC = b"\x1f\x8b"

#: Key of a particle-column dict whose ``type`` was filled in (the file has no
#: type column); its value is the :class:`Where` of the file's header, for the
#: error ``walls={"types": ...}`` raises (:func:`contactnet.io._walls.wall_mask`).
NO_TYPE = "_no_type"


# ----------------------------------------------------------------- locations
@dataclass(frozen=True)
class Where:
    """Where in an input file something is: the one source of error locations.

    Attributes
    ----------
    file : str
        The path as the user gave it.
    fmt : str
        Format label, e.g. ``"lammps dump local"``, ``"yade export"``.
    frame : int, optional
        0-based index of the frame in its file (or in the series, for YADE).
    timestep : int, optional
        The frame id: LAMMPS/LIGGGHTS timestep, YADE iteration.
    line : int, optional
        1-based line number.
    column : str or int, optional
        Header name or 1-based position of the column.
    step : str
        What the frame id is called in messages (``"timestep"``, ``"iteration"``).
    """

    file: str
    fmt: str = "dump"
    frame: int | None = None
    timestep: int | None = None
    line: int | None = None
    column: str | int | None = None
    step: str = "timestep"

    def at(self, line: int | None = None, column: str | int | None = None) -> Where:
        """The same place, narrowed to ``line`` (and ``column``)."""
        return dataclasses.replace(self, line=line, column=column)

    def __str__(self) -> str:
        parts = [f"{self.fmt} '{self.file}'"]
        step = f"{self.step} {self.timestep}" if self.timestep is not None else None
        if self.frame is not None:
            parts.append(f"frame {self.frame}" + (f" ({step})" if step else ""))
        elif step:
            parts.append(step)
        if self.line is not None:
            parts.append(f"line {self.line}")
        if self.column is not None:
            parts.append(
                f"column '{self.column}'"
                if isinstance(self.column, str)
                else f"column {self.column}"
            )
        return ", ".join(parts)

    def error(
        self, what: str, line: int | None = None, column: str | int | None = None
    ) -> DumpParseError:
        """A :class:`DumpParseError` ``"<where>: <what>"`` with ``path``, ``line`` and ``timestep`` set.

        ``line`` and ``column`` narrow the location (default: this one's).
        """
        w = (
            self
            if line is None and column is None
            else self.at(
                line if line is not None else self.line,
                column if column is not None else self.column,
            )
        )
        return DumpParseError(f"{w}: {what}", path=w.file, line=w.line, timestep=w.timestep)


# --------------------------------------------------------------- files, paths
def compression(head: bytes) -> str | None:
    """``"gzip"`` when ``head`` (the first bytes of a file) is gzip's magic, else None."""
    return "gzip" if head[:2] == _GZIP_MAGIC else None


def file_compression(path) -> str | None:
    """:func:`compression` of the file at ``path``."""
    with open(path, "rb") as f:
        return compression(f.read(2))


class GzipDamage(OSError):
    """A gzip file that cannot be decompressed further (damaged or truncated).

    ``line`` is the line reached when decompression failed (1 + the newlines
    of everything decompressed before), ``offset`` the decompressed bytes.
    """

    def __init__(self, message: str, line: int, offset: int):
        super().__init__(message)
        self.line = line
        self.offset = offset


class GzipReader:
    """Read-only gzip stream that keeps every byte decompressed before a failure.

    :func:`gzip.open` raises on a damaged block or a missing end marker and
    discards what its last ``read`` had decompressed, and a damaged deflate
    block escapes as a raw ``zlib.error``. This reader hands out all bytes
    decompressed before the failure, then raises :class:`GzipDamage` with
    the line reached. Multi-member files are read; output per input chunk is
    bounded (no allocation for a gzip bomb).
    """

    _IN = 1 << 18
    _OUT = 1 << 22

    def __init__(self, path):
        self.f = open(path, "rb")
        self._d = zlib.decompressobj(16 + zlib.MAX_WBITS)
        self._pending = bytearray()
        self._newlines = 0  # in every byte decompressed so far
        self._made = 0
        self._pos = 0  # bytes delivered
        self._error: GzipDamage | None = None
        self._done = False

    def _damage(self, what: str) -> GzipDamage:
        return GzipDamage(what, self._newlines + 1, self._made)

    def _more(self) -> None:
        d = self._d
        if d.eof:
            rest = d.unused_data or self.f.read(self._IN)
            if not rest.strip(b"\0"):  # end of the last member (zero padding allowed)
                self._done = True
                return
            d = self._d = zlib.decompressobj(16 + zlib.MAX_WBITS)
            chunk = rest
        else:
            chunk = d.unconsumed_tail or self.f.read(self._IN)
            if not chunk:
                raise self._damage(
                    "the gzip data end before the end-of-stream marker (a truncated .gz file)"
                )
        saved = d.copy()
        try:
            out = d.decompress(chunk, self._OUT)
        except zlib.error as e:
            # the failed call's output is lost: redo it in small steps to keep every byte
            # decoded before the damage, so the error names the line it reached
            self._take(_salvage(saved, chunk, self._OUT))
            raise self._damage(f"damaged gzip data ({e})") from None
        self._take(out)

    def _take(self, out: bytes) -> None:
        self._newlines += out.count(b"\n")
        self._made += len(out)
        self._pending += out

    def read(self, n: int = -1) -> bytes:
        while (n < 0 or len(self._pending) < n) and not self._done and self._error is None:
            try:
                self._more()
            except GzipDamage as e:
                self._error = e
        if self._error is not None and (n < 0 or not self._pending):
            raise self._error  # read-all gets the error; a sized read gets the bytes first
        k = len(self._pending) if n < 0 else min(n, len(self._pending))
        out = bytes(self._pending[:k])
        del self._pending[:k]
        self._pos += k
        return out

    def tell(self) -> int:
        return self._pos

    def seek(self, offset: int) -> int:
        """Forward to the decompressed ``offset`` (by decompressing up to it)."""
        if offset < self._pos:
            raise OSError("GzipReader seeks forward only")
        while self._pos < offset and self.read(min(offset - self._pos, self._OUT)):
            pass
        return self._pos

    def close(self) -> None:
        self.f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _salvage(d, chunk: bytes, limit: int) -> bytes:
    """What ``d`` decodes from ``chunk`` before the byte at which it fails (at most ``limit`` bytes)."""
    out = bytearray()
    for a in range(0, len(chunk), 1024):
        piece = chunk[a : a + 1024]
        keep = d.copy()
        try:
            out += d.decompress(piece)
        except zlib.error:
            d = keep
            for b in range(len(piece)):
                try:
                    out += d.decompress(piece[b : b + 1])
                except zlib.error:
                    return bytes(out[:limit])
        if len(out) >= limit:
            break
    return bytes(out[:limit])


def open_binary(path: str):
    """Open a file for reading bytes, decompressing gzip transparently (:class:`GzipReader`)."""
    if file_compression(path) == "gzip":
        return GzipReader(path)
    return open(path, "rb")


def read_all(path: str, where: Where) -> bytes:
    """The whole (decompressed) file; a damaged gzip file is a DumpParseError at the line reached."""
    with open_binary(path) as f:
        try:
            return f.read()
        except GzipDamage as e:
            raise where.error(str(e), e.line) from None


TRUNCATED = (
    "the file ends inside this line, without the newline the engines end every line with: "
    "a truncated file? (pass allow_truncated=True to read its last line as complete)"
)


def check_final_newline(raw: bytes, where: Where, allow_truncated: bool = False) -> None:
    """Refuse a whole file ``raw`` whose last line has no newline (a cut file), naming that line."""
    if raw and not raw.endswith(b"\n") and not allow_truncated:
        raise where.error(TRUNCATED, raw.count(b"\n") + 1)


def check_path_arg(name: str, value) -> None:
    """Refuse a directory given as the file parameter ``name`` (``particles``, ``input_script``, ...)."""
    if value is None:
        return
    for v in value if isinstance(value, list | tuple) else [value]:
        p = os.fspath(v) if isinstance(v, str | os.PathLike) else None
        if p is None or not os.path.isdir(p):
            continue
        if name == "input_script":
            hint = f"give the input script or log file in it, e.g. {name}='{os.path.join(p, 'log.lammps')}'"
        else:
            hint = (
                f"for a dump.* series in it pass a quoted pattern, e.g. "
                f"{name}='{os.path.join(p, 'dump.*')}', or a list of files"
            )
        raise ParameterError(
            f"The '{name}' parameter must be a file, a list of files or a glob pattern. "
            f"Got the directory '{p}' instead; {hint}."
        )


def _num_key(path: str, pattern: str) -> tuple:
    # Sort a dump.* series by the number that replaced '*' (dump.1000 after dump.200).
    rx = "^" + re.escape(pattern).replace(r"\*", "(.*?)") + "$"
    m = re.match(rx, path)
    parts = m.groups() if m else (path,)
    key = []
    for p in parts:
        nums = re.findall(r"\d+", p)
        key.append((int(nums[0]) if nums else float("inf"), p))
    return tuple(key)


def expand_paths(path, name: str = "path") -> list[str]:
    """One path, a list of paths, or a glob pattern with ``*`` (sorted numerically).

    ``name`` is the parameter, for the error on a directory.
    """
    if isinstance(path, list | tuple):
        out = []
        for p in path:
            out.extend(expand_paths(p, name))
        return out
    check_path_arg(name, path)
    p = str(path)
    if "*" in p or "?" in p:
        found = glob.glob(p)
        if not found:
            raise FileNotFoundError(f"No files match the pattern '{p}'.")
        return sorted(found, key=lambda s: _num_key(s, p))
    if not Path(p).exists():
        raise FileNotFoundError(f"No such file: '{p}'")
    return [p]


# ----------------------------------------------------------------- numbers
def parse_text_rows(
    data: bytes, ncols: int, where: Where, first_line: int, names=None
) -> np.ndarray:
    """Whitespace-separated numeric rows -> float64 array ``(rows, ncols)``.

    Blank lines are skipped. On failure the first offending row is named:
    a wrong field count or a word that is not a number, at its line
    (``first_line`` is the line of the first byte of ``data``).
    """
    arr = split_rows(data, ncols)
    if arr is not None:
        return arr
    raise first_bad_row(data, ncols, where, first_line, names)


def split_rows(data: bytes, ncols: int) -> np.ndarray | None:
    """:func:`parse_text_rows` without the diagnosis: None when the rows do not parse."""
    if not data.strip():
        return np.empty((0, ncols))
    words = data.split()
    if len(words) % ncols:
        return None
    # the count per line is checked row by row only on failure
    lines = [ln for ln in data.splitlines() if ln.strip()]
    if len(words) != ncols * len(lines):
        return None
    try:
        arr = np.array(words).astype(np.float64)
    except (ValueError, OverflowError):
        return None
    return arr.reshape(len(lines), ncols)


def first_bad_row(
    data: bytes, ncols: int, where: Where, first_line: int, names=None
) -> DumpParseError:
    """The error for the first row of ``data`` that is not ``ncols`` numbers (slow; failures only)."""
    for k, raw in enumerate(data.splitlines()):
        words = raw.split()
        if not words:
            continue
        if len(words) != ncols:
            named = f" ({' '.join(names)})" if names else ""
            return where.error(
                f"expected {ncols} columns{named}, found {len(words)}", first_line + k
            )
        for w in words:
            try:
                float(w)
            except ValueError:
                return where.error(f"expected a number, found {w[:40]!r}", first_line + k)
    return where.error("the rows cannot be parsed as numbers", first_line)


def check_finite(arr: np.ndarray, where: Where, first_line: int, names, cols=None) -> None:
    """Raise on the first NaN/inf (lowest row) of ``arr`` in the columns ``cols`` (default all).

    ``names`` are the column names for the message, row 0 is at ``first_line``.
    """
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
        raise where.error(f"expected finite numbers, found {arr[r, c]}", first_line + r, names[c])


def check_integers(v: np.ndarray, where: Where, first_line: int, what: str, column=None) -> None:
    """Raise when a value of ``v`` (row 0 at ``first_line``) is not a whole number.

    ``what`` names the values (``"atom id"``), ``column`` their column.
    """
    bad = v != np.round(v)
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        raise where.error(
            f"expected an integer {what}, found {float(v[r])!r}", first_line + r, column
        )


# ------------------------------------------- consistency with the particles
#: Key of a particle-column dict holding, per axis, a bound on the error of the
#: printed positions (:func:`position_error`); popped before the Snapshot.
POS_ERR = "_pos_err"
#: Key of the relative rounding of the particle file's numbers (:func:`printed_eps`).
POS_EPS = "_eps"


def printed_eps(data: bytes, cols=None, sep: bytes | None = None) -> float:
    """Relative rounding of the numbers of ``data``: half a unit of the last printed digit.

    ``p``, the most significant digits of the fields ``cols`` (whitespace
    positions; all when None) in three 4 kB windows of ``data`` (start,
    middle, end: the first rows of a dump are often lattice walls printed
    with 2 digits), gives ``0.5 * 10**(1 - p)``: a number printed with ``p``
    digits (``%g`` writes 6) is within that fraction of its value. Fewer
    digits seen than written only loosens the bound.
    """
    p = 1
    n = len(data)
    for a in {0, max(0, n // 2 - 2048), max(0, n - 4096)}:
        chunk = data[a : a + 4096]
        lines = chunk.split(b"\n")[1 if a else 0 : -1]  # whole lines only
        for line in lines:
            words = (line.replace(sep, b" ") if sep else line).split()
            for k in range(len(words)) if cols is None else cols:
                if k < len(words):
                    m = words[k].lstrip(b"+-").replace(b"E", b"e").split(b"e")[0]
                    p = max(p, len(m.replace(b".", b"").lstrip(b"0")))
    return 0.5 * 10.0 ** (1 - min(p, 6))


def position_error(eps: float, coords, scaled=None) -> np.ndarray:
    """Per-axis bound on the printing error of every particle's position.

    ``coords`` are the printed coordinates per axis; a position printed with
    relative rounding ``eps`` is off by at most ``eps * |x|``. For scaled
    coordinates (``scaled = (L, tilt)``), ``x = lo + s L + ...`` is off by
    ``eps (|s_x| L_x + |s_y| |xy| + |s_z| |xz|)`` (and likewise for y).
    """
    m = np.array([float(np.abs(c).max()) if len(c) else 0.0 for c in coords])
    if scaled is None:
        return eps * m
    L, (xy, xz, yz) = scaled
    return eps * np.array(
        [m[0] * L[0] + m[1] * abs(xy) + m[2] * abs(xz), m[1] * L[1] + m[2] * abs(yz), m[2] * L[2]]
    )


def check_against_particles(
    where: Where, first_line: int, i, j, found, expected, tol, what: str, rows=None
) -> None:
    """Refuse rows whose ``found`` (the contact file's) and ``expected`` (from the particles) differ by more than ``tol``.

    Names the first few offending pairs and their lines (row ``r`` at
    ``first_line + rows[r]``, ``rows`` default ``r``).
    """
    diff = np.subtract(found, expected)
    np.abs(diff, out=diff)
    with np.errstate(invalid="ignore"):
        bad = ~(diff <= tol)  # NaN is bad too
    if not bad.any():
        return
    k = np.flatnonzero(bad)
    tol = np.broadcast_to(tol, bad.shape)
    line = (
        (lambda r: first_line + int(rows[r]))
        if rows is not None
        else (lambda r: first_line + int(r))
    )
    shown = "; ".join(
        f"({i[r]}, {j[r]}) at line {line(r)}: {found[r]:.9g} here, {expected[r]:.9g} from the "
        f"particles (tolerance {tol[r]:.2g})"
        for r in k[:3]
    )
    raise where.error(
        f"the {what} of {len(k)} of {len(bad)} rows disagree with the particles frame of the same "
        f"timestep beyond the rounding of the printed numbers: {shown}"
        f"{'; ...' if len(k) > 3 else ''}. Expected the contact and particle files of the same run "
        "(a particles file of another run, or edited positions?)",
        line(k[0]),
    )


# ------------------------------------------------------------------ frames
def format_steps(s: list) -> str:
    """The first few timesteps of ``s`` for a message (``"none"`` when empty)."""
    return ", ".join(map(str, s[:6])) + (", ..." if len(s) > 6 else "") if s else "none"


class FrameMatcher:
    """Pairs contact frames with the frames of another stream of the same timestep.

    Both streams are read forward once (timesteps increase in a dump); a
    contact frame whose timestep the other stream skips is an error that lists
    the timesteps seen.

    Parameters
    ----------
    frames : iterator
        The other stream (particle or wall frames); each item has ``timestep``.
    other_path : str
        Its file(s), for the message.
    """

    def __init__(self, frames: Iterator, other_path: str):
        self.it = frames
        self.ppath = other_path
        self.pending = None
        self.seen: list[int] = []  # timesteps read from the other stream

    def close(self) -> None:
        """Close the other stream now (its file), not whenever the generator is collected."""
        close = getattr(self.it, "close", None)
        if close is not None:
            close()

    def get(self, where: Where, line: int | None = None):
        """The frame of timestep ``where.timestep``; ``line`` (the contact frame's first) for errors."""
        t = where.timestep
        while True:
            pb = self.pending if self.pending is not None else next(self.it, None)
            self.pending = None
            if pb is None:
                raise where.error(
                    f"no particle frame with timestep {t} in '{self.ppath}' "
                    f"(particle timesteps read: {format_steps(self.seen)}); expected the particle and "
                    "contact dumps to be written at the same timesteps (same dump interval).",
                    line,
                )
            self.seen.append(pb.timestep)
            if pb.timestep == t:
                return pb
            if pb.timestep > t:
                self.pending = pb
                raise where.error(
                    f"the particles file '{self.ppath}' has no frame with timestep {t} "
                    f"(next particle timestep {pb.timestep}; read so far: "
                    f"{format_steps(self.seen)}); expected matching timesteps.",
                    line,
                )


def build_snapshot(
    parts: dict,
    cons: dict | None,
    box: Box,
    where: Where,
    *,
    time=None,
    walls,
    static,
    fixed=None,
    source: str,
    check_normals: bool = True,
    extra_parts=None,
) -> Snapshot:
    """Wall flags + validation; a ValidationError becomes a DumpParseError naming file and frame."""
    p = dict(parts)
    p["wall"] = wall_mask(walls, p, box.lo, box.hi, box.periodic, fixed=fixed, static=static)
    p.pop("fixed", None)
    for k in (NO_TYPE, POS_ERR, POS_EPS):
        p.pop(k, None)
    # plain column arrays: from_pandas takes them without building a DataFrame first
    pdf = p
    if extra_parts is not None:
        pdf = pd.concat([pd.DataFrame(p), pd.DataFrame(extra_parts)], ignore_index=True)
    assert where.timestep is not None  # a frame's Where carries its timestep
    try:
        return Snapshot.from_pandas(
            pdf,
            cons,
            box,
            frame=where.timestep,
            time=time,
            source=source,
            check_normals=check_normals,
        )
    except ValidationError as e:
        raise where.error(str(e)) from e
