"""The shared ``ITEM:`` block scanner for LAMMPS and LIGGGHTS text dumps.

Both engines write frames as ``ITEM:`` blocks::

    ITEM: UNITS / ITEM: TIME  (optional, ``dump_modify units/time yes``;
                               LAMMPS writes UNITS in the first frame only)
    ITEM: TIMESTEP            (required)
    ITEM: NUMBER OF ATOMS     (or NUMBER OF ENTRIES for ``dump local``)
    ITEM: BOX BOUNDS [xy xz yz] xx yy zz
    ITEM: ATOMS col ...       (or ENTRIES col ... for ``dump local``)
    <rows>

Frames are found by the text, never by a fixed number of lines per frame: the
rows of a frame are the bytes between the end of its ``ATOMS``/``ENTRIES``
line and the next line that starts with ``ITEM:`` (or the end of the file),
and their count must equal the header's. Each numeric block is parsed in one
vectorised call (``pyarrow.csv`` with a NumPy fallback for irregular
whitespace). Files are read in chunks and frames are yielded one at a time,
so memory holds one frame; gzip is read transparently; a ``dump.*`` series is
sorted by the number in place of ``*``.
"""

from __future__ import annotations

import bisect
import io
import mmap
import os
import re
from collections.abc import Generator, Iterator
from dataclasses import dataclass

import numpy as np

from ..errors import DumpParseError
from ._core import (
    TRUNCATED,
    GzipDamage,
    Where,
    expand_paths,
    file_compression,
    first_bad_row,
    open_binary,
    split_rows,
)

__all__ = [
    "Block",
    "BoxInfo",
    "expand_paths",
    "index_frames",
    "iter_blocks",
    "parse_numeric",
    "prefetch_blocks",
]

_CHUNK = 1 << 22
#: Frames with more row bytes than this are parsed with pyarrow's own threads too.
_THREADED_PARSE = 64 << 20
_ITEM = b"ITEM:"


@dataclass
class BoxInfo:
    """Box of one frame as written in ``ITEM: BOX BOUNDS``.

    ``lo``/``hi`` are the bounds of the un-tilted edges (the bound extension of
    a triclinic LAMMPS box is removed), ``periodic`` the ``pp`` flags, ``tilt``
    ``(xy, xz, yz)`` or None.
    """

    lo: np.ndarray
    hi: np.ndarray
    periodic: np.ndarray
    tilt: tuple | None = None


class _Lines:
    """Line numbers of byte offsets in one file, counted only when asked for.

    Counting newlines costs as much as finding the frames; error messages and
    :func:`index_frames` are the only users, so the scanner records offsets
    and this turns them into line numbers on demand, from the nearest known
    ``(offset, line)`` checkpoint forward (in the live map, or by re-reading
    the file once the scan has closed it).
    """

    def __init__(self, path: str, data=None, base: tuple[int, int] = (0, 1)):
        self.path = path
        self.data = data  # an open mmap, or None
        self._offsets = [base[0]]
        self._lines = [base[1]]

    def add(self, offset: int, line: int) -> None:
        k = bisect.bisect_left(self._offsets, offset)
        if k < len(self._offsets) and self._offsets[k] == offset:
            return
        self._offsets.insert(k, offset)
        self._lines.insert(k, line)

    def at(self, offset: int) -> int:
        """1-based line number of the line containing byte ``offset``."""
        k = bisect.bisect_right(self._offsets, offset) - 1
        if k < 0:  # before the first checkpoint (a scan started mid-file): count from 0
            off0, line0 = 0, 1
        else:
            off0, line0 = self._offsets[k], self._lines[k]
        if off0 == offset:
            return line0
        line = line0 + self._count(off0, offset)
        self.add(offset, line)
        return line

    def _count(self, a: int, b: int) -> int:
        step = 1 << 24
        if self.data is not None and not self.data.closed:
            return sum(self.data[q : min(q + step, b)].count(b"\n") for q in range(a, b, step))
        n = 0
        with open_binary(self.path) as f:
            f.seek(a)
            left = b - a
            while left > 0:
                chunk = f.read(min(step, left))
                if not chunk:
                    break
                n += chunk.count(b"\n")
                left -= len(chunk)
        return n


class Block:
    """One frame of a dump: header items and the raw bytes of its rows.

    Attributes
    ----------
    path, kind, timestep, index, n, columns, box, data
        File, ``"atoms"`` or ``"entries"``, timestep, running frame index in
        the file (0-based), the header's row count, column names,
        :class:`BoxInfo` and the rows' bytes.
    fmt : str
        Format label for messages (``"lammps dump local"``); :attr:`where`
        is the frame's location.
    offset, data_offset : int
        Byte offsets (decompressed) of the frame's first header line (``ITEM:
        UNITS``/``TIME`` when written before ``ITEM: TIMESTEP``, else ``ITEM:
        TIMESTEP``) and of its first row.
    line, data_line : int
        Their 1-based line numbers (counted when first read).
    at_eof : bool
        The rows ran to the end of the file.
    parsed, parse_error
        Rows parsed ahead of time by :func:`prefetch_blocks`, or the error
        parsing raised.
    """

    def __init__(
        self,
        path: str,
        kind: str,
        timestep: int,
        index: int,
        n: int,
        columns: list[str],
        box: BoxInfo,
        data: bytes,
        data_line: int | None = None,
        offset: int = 0,
        line: int | None = None,
        time: float | None = None,
        units: str | None = None,
        extra: dict | None = None,
        *,
        data_offset: int | None = None,
        lines: _Lines | None = None,
        at_eof: bool = False,
        fmt: str = "dump",
    ):
        self.fmt = fmt
        self.path, self.kind, self.timestep, self.index, self.n = path, kind, timestep, index, n
        self.columns, self.box, self.data = columns, box, data
        self.offset, self.data_offset, self.at_eof = offset, data_offset, at_eof
        self.time, self.units = time, units
        self.extra = extra if extra is not None else {}
        self._lines = lines
        self._data_line = data_line
        self._line = line if line is not None else (None if lines is not None else 1)
        self.parsed: np.ndarray | None = None
        self.parse_error: Exception | None = None

    @property
    def data_line(self) -> int:
        if self._data_line is None:
            if self._lines is None:
                self._data_line = 1
            else:
                assert self.data_offset is not None, "a Block with lines= has a data_offset"
                self._data_line = self._lines.at(self.data_offset)
        return self._data_line

    @property
    def line(self) -> int:
        if self._line is None:
            assert self._lines is not None, "line=None is kept only when lines= is given"
            self._line = self._lines.at(self.offset)
        return self._line

    @property
    def header_line(self) -> int:
        """Line of the ``ITEM: ATOMS``/``ENTRIES`` line that names the columns."""
        return self.data_line - 1

    @property
    def where(self) -> Where:
        """The frame's location (file, format, frame index, timestep), for errors."""
        return Where(self.path, self.fmt, self.index, self.timestep)


class _Stream:
    """Chunked byte reader that tracks line numbers and finds ``ITEM:`` lines."""

    def __init__(self, path: str, fmt: str, start: int = 0, line: int = 1):
        self.path = path
        self.fmt = fmt
        self.f = open_binary(path)
        if start:
            self.f.seek(start)  # gzip seeks by decompressing up to the offset
        self.buf = bytearray()
        self.base = start  # file offset (decompressed) of buf[0]
        self.cur = 0
        self.line = line
        self.eof = False
        self.bytes_read = start
        self.lines = _Lines(path, None, (start, line))
        self.where = Where(path, fmt)  # the frame being scanned, kept by iter_blocks
        self.unterminated = False  # the last line read had no newline

    def tell(self) -> int:
        """Offset in the (decompressed) file of the next unread byte."""
        return self.base + self.cur

    def mark(self) -> int:
        """The current offset, its line number kept for :attr:`lines` (counted anyway here)."""
        off = self.tell()
        self.lines.add(off, self.line)
        return off

    def close(self):
        self.f.close()

    def _fill(self) -> bool:
        """Append a chunk, dropping consumed bytes (so ``cur`` becomes 0)."""
        if self.eof:
            return False
        try:
            data = self.f.read(_CHUNK)
        except GzipDamage as e:
            # the line reached when decompression failed, in the frame being scanned
            raise self.where.error(str(e), e.line) from None
        except (OSError, EOFError) as e:
            raise self.where.error(
                f"the file cannot be read ({e}); a truncated or corrupt gzip file?", self.line
            ) from None
        if not data:
            self.eof = True
            return False
        self.bytes_read += len(data)
        if self.cur:
            del self.buf[: self.cur]
            self.base += self.cur
            self.cur = 0
        self.buf += data
        return True

    def readline(self) -> bytes | None:
        """Next line without its newline; None at end of file."""
        while True:
            k = self.buf.find(b"\n", self.cur)
            if k >= 0:
                out = bytes(self.buf[self.cur : k])
                self.cur = k + 1
                self.line += 1
                return out.rstrip(b"\r")
            if len(self.buf) - self.cur > 1 << 20:
                raise Where(self.path, self.fmt).error(
                    "a header line longer than 1 MB; expected a text dump (is this a binary file?)",
                    self.line,
                )
            if not self._fill():
                if self.cur < len(self.buf):
                    out = bytes(self.buf[self.cur :])
                    self.cur = len(self.buf)
                    self.line += 1
                    self.unterminated = True
                    return out.rstrip(b"\r")
                return None

    def _take(self, a: int, b: int) -> bytes:
        # one copy (slicing the bytearray first would make two); the view is released at once
        with memoryview(self.buf) as m:
            return bytes(m[a:b])

    def read_rows(self) -> bytes:
        """Bytes from here up to the next line starting with ``ITEM:`` (exclusive) or EOF."""
        while len(self.buf) - self.cur < len(_ITEM) and self._fill():
            pass
        if self.buf.startswith(_ITEM, self.cur):
            return b""
        searched = self.cur
        while True:
            k = self.buf.find(b"\n" + _ITEM, searched)
            if k >= 0:
                out = self._take(self.cur, k + 1)
                self.cur = k + 1
                self.line += out.count(b"\n")
                return out
            rel = max(0, len(self.buf) - self.cur - len(_ITEM))
            if not self._fill():
                out = self._take(self.cur, len(self.buf))
                self.cur = len(self.buf)
                self.line += out.count(b"\n")
                return out
            searched = rel

    @property
    def exhausted(self) -> bool:
        return self.eof and self.cur >= len(self.buf)


class _MappedStream:
    """The :class:`_Stream` interface over a memory-mapped plain file.

    Frames are found with single-byte searches (``memchr`` speed) instead of
    a multi-byte pattern, rows are one slice of the map, and no newline is
    counted until a line number is asked for (:class:`_Lines`): on a large
    dump this is about 6x less scanning work than the chunked reader.
    """

    def __init__(self, path: str, fmt: str, start: int = 0, line: int = 1):
        self.path = path
        self.fmt = fmt
        self.f = open(path, "rb")
        self.size = os.fstat(self.f.fileno()).st_size
        self.mm = mmap.mmap(self.f.fileno(), 0, access=mmap.ACCESS_READ) if self.size else None
        self.cur = start
        self._released = 0
        self.lines = _Lines(path, self.mm, (start, line))
        self.where = Where(path, fmt)
        self.unterminated = False

    @property
    def bytes_read(self) -> int:
        return self.cur

    @property
    def line(self) -> int:
        return self.lines.at(self.cur)

    def tell(self) -> int:
        return self.cur

    def mark(self) -> int:
        return self.cur

    def close(self):
        if self.mm is not None:
            self.mm.close()
        self.f.close()

    @property
    def exhausted(self) -> bool:
        return self.cur >= self.size

    def readline(self) -> bytes | None:
        if self.cur >= self.size:
            return None
        assert self.mm is not None  # mm is None only for an empty file (size 0)
        k = self.mm.find(b"\n", self.cur, self.cur + (1 << 20) + 1)
        if k < 0:
            if self.size - self.cur > 1 << 20:
                raise Where(self.path, self.fmt).error(
                    "a header line longer than 1 MB; expected a text dump (is this a binary file?)",
                    self.line,
                )
            k = self.size
            self.unterminated = True
        out = self.mm[self.cur : k]
        self.cur = min(k + 1, self.size)
        return out.rstrip(b"\r")

    def _next_item(self, a: int) -> int:
        # 'I' occurs in numeric rows only in a stray 'Inf', so memchr for it and check
        mm = self.mm
        assert mm is not None  # called only with bytes left, so the file is not empty
        while True:
            k = mm.find(b"I", a)
            if k < 0:
                return self.size
            if mm[k - 1 : k] == b"\n" and mm[k : k + 5] == _ITEM:
                return k
            a = k + 1

    def read_rows(self) -> bytes:
        if self.cur >= self.size:
            return b""
        assert self.mm is not None  # mm is None only for an empty file (size 0)
        if self.mm[self.cur : self.cur + 5] == _ITEM:
            return b""
        end = self._next_item(self.cur)
        out = self.mm[self.cur : end]
        self.cur = end
        self._release()
        return out

    def _release(self) -> None:
        # Unmap the pages read so far: they stay in the page cache, but a long scan
        # would otherwise count the whole file in this process's resident memory.
        upto = self.cur // mmap.PAGESIZE * mmap.PAGESIZE
        advice = getattr(mmap, "MADV_DONTNEED", None)  # not on every platform
        if upto - self._released >= 1 << 24 and advice is not None:
            assert self.mm is not None  # pages were read, so the file is not empty
            self.mm.madvise(advice, self._released, upto - self._released)
            self._released = upto


def _open_stream(path: str, fmt: str, start: int = 0, line: int = 1):
    """A mapped stream for a plain regular file, else (gzip, a pipe) the chunked reader."""
    if file_compression(path) is None and os.path.isfile(path):
        try:
            return _MappedStream(path, fmt, start, line)
        except (OSError, ValueError):  # a file system without mmap
            pass
    return _Stream(path, fmt, start, line)


def _parse_box(stream: _Stream, header: bytes, where: Where) -> BoxInfo:
    words = header.decode("ascii", "replace").split()[3:]
    tilt_names = [w for w in words if w in ("xy", "xz", "yz")]
    flags = [w for w in words if w not in ("xy", "xz", "yz")]
    periodic = np.array([f == "pp" for f in flags] + [False] * (3 - len(flags)))[:3]
    vals = []
    for _ in range(3):
        off = stream.mark()
        line = stream.readline()
        if line is None:
            raise where.error(
                "the file ends inside ITEM: BOX BOUNDS; expected 3 lines of bounds",
                stream.lines.at(off),
            )
        try:
            v = [float(x) for x in line.split()]
        except ValueError:
            raise where.error(
                f"expected numeric box bounds, found {line[:80]!r}", stream.lines.at(off)
            ) from None
        need = 3 if tilt_names else 2
        if len(v) < need or not all(np.isfinite(v)):
            raise where.error(
                f"expected {need} finite numbers in a box bounds line, found {line[:80]!r}",
                stream.lines.at(off),
            )
        vals.append(v)
    lo = np.array([v[0] for v in vals])
    hi = np.array([v[1] for v in vals])
    tilt = None
    if tilt_names:
        xy, xz, yz = vals[0][2], vals[1][2], vals[2][2]
        # ITEM: BOX BOUNDS of a triclinic box holds the bounding box; remove the extension.
        lo[0] -= min(0.0, xy, xz, xy + xz)
        hi[0] -= max(0.0, xy, xz, xy + xz)
        lo[1] -= min(0.0, yz)
        hi[1] -= max(0.0, yz)
        tilt = (xy, xz, yz)
    return BoxInfo(lo, hi, periodic, tilt)


def _is_pre_item(line: bytes) -> bool:
    return line.startswith(b"ITEM: UNITS") or (
        line.startswith(b"ITEM: TIME") and not line.startswith(b"ITEM: TIMESTEP")
    )


def _parse_time(v: bytes | None, where: Where, at, off: int) -> float:
    if v is not None:  # None: the file ends after ITEM: TIME
        try:
            return float(v.strip())
        except ValueError:
            pass
    raise where.error(f"expected a number after ITEM: TIME, found {v!r}", at(off))


def index_frames(path: str, *, fmt: str = "dump") -> list[tuple[int, int, int]]:
    """Byte-offset index of a dump: ``(timestep, offset, line)`` of each frame's first header line.

    The rows are located and counted but not parsed. Pass an entry's
    ``(offset, line, k)`` as ``start=`` to :func:`iter_blocks` to begin at frame k.
    """
    return [(b.timestep, b.offset, b.line) for b in iter_blocks(path, fmt=fmt, count_rows=True)]


def iter_blocks(
    path: str,
    *,
    fmt: str = "dump",
    kind: str | None = None,
    start: tuple[int, int, int] | None = None,
    count_rows: bool = False,
    allow_truncated: bool = False,
) -> Iterator[Block]:
    """Yield the frames of one dump file in order, rows unparsed.

    Parameters
    ----------
    path : str
        A LAMMPS/LIGGGHTS text dump, possibly gzip-compressed.
    fmt : str
        Name used in error messages, e.g. ``"lammps dump local"``.
    kind : {"atoms", "entries"}, optional
        Require this kind of block.
    start : (offset, line, index), optional
        Begin at the frame whose first header line is at this byte offset and
        line (from :func:`index_frames`), numbered ``index``.
    count_rows : bool
        Check each frame's row count against its header here. By default
        :func:`parse_numeric` checks it, so frames never parsed cost no
        counting.
    allow_truncated : bool
        Accept a file whose last line has no newline. The engines end every
        line with one, so by default such a file is taken as truncated (a
        cut inside the last number would read as a shorter number) and
        refused.

    Raises
    ------
    DumpParseError
        On a missing or malformed header item, a row count that disagrees with
        the header (with ``count_rows``), or a truncated file; the message
        names file, frame (timestep), line and what was expected.
    """
    s = _open_stream(path, fmt, *(start[:2] if start else ()))
    at = s.lines.at
    units = None  # LAMMPS writes ITEM: UNITS in the first frame only; it holds for the file
    try:
        index = start[2] if start else 0
        while True:
            off = s.mark()
            line = s.readline()
            while line is not None and not line.strip():
                off = s.mark()
                line = s.readline()
            if line is None:
                if index == 0:
                    raise Where(path, fmt).error(
                        "the file is empty or has no ITEM: TIMESTEP; expected a LAMMPS-style text dump",
                        at(off),
                    )
                return
            frame_off = off
            s.where = Where(path, fmt, index)
            time = None
            # dump_modify units/time yes: LAMMPS writes these two items before ITEM: TIMESTEP
            while line is not None and _is_pre_item(line):
                voff = s.mark()
                v = s.readline()
                if line.startswith(b"ITEM: UNITS"):
                    units = (v or b"").decode("ascii", "replace").strip()
                else:
                    time = _parse_time(v, Where(path, fmt, index), at, voff)
                off = s.mark()
                line = s.readline()
            if line is None:
                raise Where(path, fmt, index).error(
                    "the file ends inside the frame header; expected ITEM: TIMESTEP", at(off)
                )
            if not line.startswith(b"ITEM: TIMESTEP"):
                what = (
                    "ITEM: TIMESTEP"
                    if index == 0
                    else "ITEM: TIMESTEP after the rows of the previous frame"
                )
                raise Where(path, fmt, index).error(
                    f"expected {what}, found {line[:60]!r}", at(off)
                )
            off = s.mark()
            tline = s.readline()
            try:
                timestep = int(tline.split()[0]) if tline is not None else None
            except (ValueError, IndexError):
                timestep = None
            if timestep is None:
                raise Where(path, fmt, index).error(
                    f"expected an integer timestep, found {tline!r}", at(off)
                )
            where = s.where = Where(path, fmt, index, timestep)

            def fail(what, off, _w=where):
                return _w.error(what, at(off))

            n = None
            box = None
            columns = None
            bkind = None
            label = b"ENTRIES"  # dump_modify label renames ENTRIES in both header lines
            while columns is None:
                off = s.mark()
                h = s.readline()
                if h is None:
                    raise fail(
                        "the file ends inside the frame header; expected ITEM: ATOMS or ITEM: ENTRIES",
                        off,
                    )
                if not h.startswith(_ITEM):
                    raise fail(
                        f"expected an ITEM: line of the frame header, found {h[:60]!r}", off
                    )
                if h.startswith(b"ITEM: NUMBER OF"):
                    words = h.split()
                    if len(words) > 3 and words[3] != b"ATOMS":
                        label = words[3]
                    off = s.mark()
                    v = s.readline()
                    try:
                        n = int(v.strip())
                    except (ValueError, AttributeError):
                        n = -1
                    if n < 0:
                        raise fail(f"expected a non-negative integer count, found {v!r}", off)
                elif h.startswith(b"ITEM: BOX BOUNDS"):
                    box = _parse_box(s, h, where)
                elif h.startswith(b"ITEM: TIME"):
                    off = s.mark()
                    time = _parse_time(s.readline(), where, at, off)
                elif h.startswith(b"ITEM: UNITS"):
                    v = s.readline()
                    units = (v or b"").decode("ascii", "replace").strip()
                elif h.startswith(b"ITEM: ATOMS") or h.startswith(b"ITEM: " + label + b" "):
                    bkind = "atoms" if h.startswith(b"ITEM: ATOMS") else "entries"
                    columns = h.decode("ascii", "replace").split()[2:]
                else:
                    raise fail(
                        f"unknown header item {h[:60]!r}; expected "
                        "NUMBER OF ATOMS/ENTRIES, BOX BOUNDS, TIME, UNITS, ATOMS or ENTRIES",
                        off,
                    )
            if n is None or box is None:
                missing = [k for k, v in (("NUMBER OF", n), ("BOX BOUNDS", box)) if v is None]
                raise fail(f"the frame header lacks ITEM: {', '.join(missing)}", off)
            assert bkind is not None  # set together with columns, which ended the loop
            if kind is not None and bkind != kind:
                want = (
                    "ITEM: ATOMS (a dump custom/atom file)"
                    if kind == "atoms"
                    else "ITEM: ENTRIES (a dump local file)"
                )
                raise fail(f"expected {want}, found ITEM: {bkind.upper()}", off)
            if not columns:
                raise fail(f"the ITEM: {bkind.upper()} line names no columns", off)
            data_off = s.mark()
            data = s.read_rows()
            if not allow_truncated and s.exhausted:
                _check_final_newline(s, where, data, data_off, off)
            if n == 0 and not data.strip():
                data = b""
            block = Block(
                path=path,
                kind=bkind,
                timestep=timestep,
                index=index,
                n=n,
                columns=columns,
                box=box,
                data=data,
                offset=frame_off,
                data_offset=data_off,
                lines=s.lines,
                at_eof=s.exhausted,
                time=time,
                units=units,
                extra={"bytes_read": s.bytes_read},
                fmt=fmt,
            )
            if count_rows:
                check_row_count(block, count_data_rows(data))
            yield block
            index += 1
    finally:
        s.close()


def _check_final_newline(s, where: Where, data: bytes, data_off: int, header_off: int) -> None:
    """Refuse a last line without its newline (a cut file), naming that line.

    ``header_off`` is the offset of the frame's ``ITEM: ATOMS``/``ENTRIES`` line.
    """
    if data:
        if data.endswith(b"\n"):
            return
        raise where.error(TRUNCATED, s.lines.at(data_off + data.rfind(b"\n") + 1))
    if s.unterminated:  # the file ends in the ITEM: ENTRIES/ATOMS line
        raise where.error(TRUNCATED, s.lines.at(header_off))


def count_data_rows(data: bytes) -> int:
    """Rows in a block's bytes: its lines, blank (whitespace-only) lines excepted."""
    if not data:
        return 0
    lines = data.count(b"\n")
    blank = len(re.findall(rb"(?m)^[ \t\r]*\n", data))
    tail = data[data.rfind(b"\n") + 1 :]
    if tail:  # a last line without its newline
        lines += 1
        blank += not tail.strip()
    return lines - blank


def check_row_count(block: Block, nrows: int) -> None:
    """Raise a :class:`DumpParseError` when ``nrows`` differs from the header's count."""
    n = block.n
    if nrows == n:
        return
    if nrows < n:
        what = f"the header says {n} rows but only {nrows} follow before " + (
            "the end of the file (truncated?)" if block.at_eof else "the next ITEM: line"
        )
        lno = block.data_line + nrows
    else:
        what = f"the header says {n} rows but {nrows} follow"
        lno = block.data_line + n
    raise block.where.error(what, lno)


def parse_numeric(block: Block, usecols=None) -> np.ndarray:
    """Parse the rows of ``block`` into a float64 array of shape (n, ncols).

    Uses ``pyarrow.csv`` on the byte range (single-space delimited, as the
    engines write, with the trailing space LAMMPS leaves), falling back to a
    NumPy split for other whitespace. Non-numeric fields and wrong column
    counts raise :class:`DumpParseError` with the offending line; so does a
    row count that disagrees with the header.

    Parameters
    ----------
    usecols : collection of int, optional
        Header positions of the columns the caller reads. The others are not
        converted (each skipped column saves ~5 % of the parse) and are NaN
        in the result; the pyarrow path does not check their text.
    """
    if block.parse_error is not None:
        raise block.parse_error
    if block.parsed is not None:
        return block.parsed
    ncols = len(block.columns)
    if block.n == 0:
        check_row_count(block, count_data_rows(block.data))
        return np.empty((0, ncols))
    arr = _parse_pyarrow(block.data, ncols, usecols)
    if arr is None:
        arr = split_rows(block.data, ncols)
    if arr is None:
        # a count that disagrees (a truncated file) explains a broken last row best
        check_row_count(block, count_data_rows(block.data))
        raise first_bad_row(block.data, ncols, block.where, block.data_line, block.columns)
    check_row_count(block, arr.shape[0])
    return arr


def _parse_pyarrow(data: bytes, ncols: int, usecols=None):
    import pyarrow as pa
    import pyarrow.csv as pcsv

    keep = range(ncols) if usecols is None else frozenset(usecols)
    names = [f"c{k}" for k in range(ncols)]
    trailing = data[: data.find(b"\n")].endswith(b" ") if b"\n" in data else data.endswith(b" ")
    if trailing:
        names.append("_trailing")
    try:
        t = pcsv.read_csv(
            io.BytesIO(data),
            # One block on one thread per frame: the readers already parse the next
            # frame (and the particles) in worker threads while this one is assembled,
            # and pyarrow's own threads would only add their overhead (~1.5x the CPU
            # for 9 MB frames). A very large frame still gets them.
            read_options=pcsv.ReadOptions(
                column_names=names,
                use_threads=len(data) > _THREADED_PARSE,
                block_size=len(data) + 1 if len(data) <= _THREADED_PARSE else 1 << 23,
            ),
            parse_options=pcsv.ParseOptions(
                delimiter=" ", quote_char=False, ignore_empty_lines=True
            ),
            convert_options=pcsv.ConvertOptions(
                column_types={n: pa.float64() for n in names[:ncols]},
                strings_can_be_null=False,
                quoted_strings_can_be_null=False,
                include_columns=None
                if usecols is None
                else [names[k] for k in range(ncols) if k in keep] + names[ncols:],
            ),
        )
    except (
        pa.ArrowInvalid,
        pa.ArrowTypeError,
        pa.ArrowNotImplementedError,
        pa.ArrowKeyError,
        UnicodeDecodeError,
        OverflowError,
    ):
        return None
    if trailing and t.column("_trailing").null_count != t.num_rows:
        return None
    # column-major output: each column is one contiguous copy, and readers slice by column
    out = np.empty((t.num_rows, ncols), order="F")
    for k, n in enumerate(names[:ncols]):
        if k not in keep:
            out[:, k] = np.nan
            continue
        c = t.column(n)
        if c.null_count:
            return None
        out[:, k] = c.to_numpy()
    return out


_DONE = object()


def prefetch_blocks(
    blocks_factory, want=None, usecols=None, workers: int = 2
) -> Generator[Block, None, None]:
    """Scan ahead in a worker thread and parse the next frames in a small pool.

    Parameters
    ----------
    blocks_factory : callable
        Returns the block iterator (created and closed inside the scanning
        thread, so its file is opened and closed there); each block carries
        its format label for errors.
    want : callable, optional
        ``want(timestep) -> bool``: frames for which it is False are passed on
        unparsed (the caller skips them).
    usecols : callable, optional
        ``usecols(block)`` -> the ``usecols`` of :func:`parse_numeric` for
        that frame (None: every column).
    workers : int
        Frames parsed at the same time. pyarrow's parser releases the GIL, so
        two frames parse on two cores while the caller builds the previous
        one; with one parse thread the pipeline waited on it at its start and
        whenever the caller was quick.

    Yields
    ------
    Block
        In file order, with ``parsed`` filled in; a parse error is stored in
        the block and raised when the caller asks for its rows, a scan error
        is raised where it occurred in the sequence. At most ``workers + 1``
        frames are held at once (one queued, one waiting behind it, one with
        the caller; up to ``workers`` of them being parsed).
    """
    import queue
    import threading
    from concurrent.futures import ThreadPoolExecutor

    q: queue.Queue = queue.Queue(maxsize=max(workers - 1, 1))
    stop = threading.Event()
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="contactnet-parse")

    def put(item) -> bool:
        while not stop.is_set():
            try:
                q.put(item, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def parse(b: Block) -> None:
        try:
            b.parsed = parse_numeric(b, usecols(b) if usecols else None)
        except DumpParseError as e:
            b.parse_error = e

    def work():
        try:
            it = blocks_factory()
            try:
                for b in it:
                    fut = pool.submit(parse, b) if want is None or want(b.timestep) else None
                    if not put(("block", b, fut)):
                        return
            finally:
                close = getattr(it, "close", None)
                if close is not None:
                    close()
            put(("done", _DONE, None))
        except BaseException as e:  # handed to the caller, in order
            put(("error", e, None))

    t = threading.Thread(target=work, name="contactnet-scan", daemon=True)
    t.start()
    try:
        while True:
            kind, item, fut = q.get()
            if kind == "done":
                return
            if kind == "error":
                raise item
            if fut is not None:
                fut.result()
            yield item
    finally:
        stop.set()
        while True:  # unblock a scanner waiting to put
            try:
                q.get_nowait()
            except queue.Empty:
                break
        t.join(timeout=10)
        pool.shutdown(wait=True, cancel_futures=True)
