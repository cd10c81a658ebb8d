"""Ordered collections of frames, in memory or on disk as a Parquet dataset.

On-disk layout (one directory)::

    DATASET/
      frames.parquet                  # the manifest: canonical frames table plus
                                      # where each frame's rows are; its schema
                                      # metadata holds the schema version,
                                      # provenance, and the size and SHA-256 of
                                      # every part file. Replacing it commits a write.
      part-<uuid>.particles.parquet   # row groups of several frames, page checksums
      part-<uuid>.contacts.parquet    # the same frames in the same row groups
      .contactnet-output              # marker: this directory is contactnet's

Row group ``k`` of both part files holds the same consecutive frames; the
manifest records, per frame, its row group and, per kind, the offset of its
first row in that row group and its number of rows (schema version 2; a
version-1 dataset has one row group per frame and no offsets, and is read as
such). Reading a frame reads the one row group of each part file that holds
it and slices its rows out; the last row group read is kept, so iterating
decodes each row group once. A new dataset, or one replacing an old one, is
written complete in a hidden sibling directory and renamed into place (:mod:`contactnet._atomic`,
which also holds the rule of what may be replaced and the writer lock).
:meth:`Dataset.append` never modifies a part file: it writes new parts beside
the old ones, then replaces the manifest atomically (``os.replace``). An
exception or a kill at any point leaves the old dataset or the new one, never
a mixture. docs/safety.md lists what is checked on read.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import logging
import os
import uuid
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from .._args import bad
from .._atomic import atomic_directory, check_output, output_lock
from .._version import __version__
from ..errors import (
    ContactnetError,
    DataError,
    DatasetIntegrityError,
    FormatError,
    MissingPartError,
    SchemaVersionError,
    ValidationError,
)
from ._box import Box
from ._schema import CONTACTS, FRAMES, PARTICLES, SCHEMA_VERSION
from ._snapshot import Snapshot, _empty_frame, _from_arrow

__all__ = ["Dataset", "open_dataset"]

log = logging.getLogger(__name__)

MANIFEST = "frames.parquet"
_META_KEY = b"contactnet"
_PART_COL, _RG_COL = "_part", "_row_group"
# Schema version 2: where a frame's rows are in its row group, per kind. A row count of -1
# means the whole row group: a frame of a version-1 part (kept when appending to one).
_LOCATION = {
    "particles": ("_particles_offset", "_particles_rows"),
    "contacts": ("_contacts_offset", "_contacts_rows"),
}
_LOC_COLS = [c for pair in _LOCATION.values() for c in pair]
_BOX_COLS = ["dim", "xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]
_BOX_COLS += ["periodic_x", "periodic_y", "periodic_z", "xy", "xz", "yz"]
# A row group is closed once either kind holds this many rows, or it holds this many frames
# (docs/performance.md, "Ingest and store": store size, read and ingest speed against the
# row group's size). The writer buffers at most one row group: memory is bounded by these.
_RG_ROWS = 1 << 17
_RG_FRAMES = 64
# Row groups with more rows than this are decoded with Arrow's threads (fewer: one thread,
# which is faster for small ones).
_THREADED_ROWS = 1 << 15
# Row groups decoded ahead while iterating (each in a thread of its own), beside the one being
# sliced into frames.
_READ_AHEAD = 2
_KINDS = (("particles", PARTICLES), ("contacts", CONTACTS))
_KIND_NAMES = tuple(kind for kind, _ in _KINDS)
_REINGEST = (
    "Re-create it from the engine's dumps: `contactnet ingest DUMP... -o DIR --overwrite` "
    "(or Dataset.to_parquet(..., overwrite=True))."
)


def _manifest_schema() -> pa.Schema:
    fields = [pa.field(n, t, nullable=False) for n, t in FRAMES.required.items()]
    fields += [pa.field(n, t) for n, t in FRAMES.optional.items()]
    fields += [
        pa.field(_PART_COL, pa.string(), nullable=False),
        pa.field(_RG_COL, pa.int32(), nullable=False),
    ]
    fields += [pa.field(c, pa.int64(), nullable=False) for c in _LOC_COLS]
    return pa.schema(fields)


def _frame_record(snap: Snapshot) -> dict:
    row = {k: None for k in FRAMES.optional}
    row.update(snap.frame_row())
    return row


def _default_provenance(provenance) -> dict:
    prov = dict(provenance or {})
    prov.setdefault("engine", "unknown")
    prov.setdefault("source_files", [])
    prov.setdefault("units", None)
    prov["contactnet_version"] = __version__
    return prov


def _writer_options(schema: pa.Schema, dictionary=(), fast=()) -> dict:
    """Parquet writer settings of part files (docs/performance.md, "Encodings of part files").

    Row groups hold several frames, so columns that repeat from frame to
    frame (radii, and in some data normals or a constant ``z``) have few
    distinct values within a row group: those in ``dictionary`` (chosen by
    :func:`_dictionary_columns`) are dictionary-encoded. Other floats are
    byte-stream-split (zstd then sees the exponent bytes together), integers
    delta-binary-packed (sorted ids and the ``frame`` column shrink to a few
    bits a row), booleans run-length encoded. Compression zstd level 3, or
    LZ4 for the columns in ``fast`` (chosen by :func:`_fast_columns`: those
    LZ4 leaves hardly larger, and decodes faster). Statistics only for
    ``frame`` (min and max per row group, so other Parquet readers can skip
    row groups by frame).
    """

    def encoding(f: pa.Field) -> str:
        if pa.types.is_floating(f.type):
            return "BYTE_STREAM_SPLIT"
        if pa.types.is_boolean(f.type):
            return "RLE"
        if pa.types.is_integer(f.type):
            return "DELTA_BINARY_PACKED"
        return "PLAIN"

    dictionary = sorted(dictionary)
    return {
        "compression": {f.name: "lz4" if f.name in fast else "zstd" for f in schema},
        "compression_level": {f.name: 3 for f in schema if f.name not in fast},
        "use_dictionary": dictionary or False,
        "column_encoding": {f.name: encoding(f) for f in schema if f.name not in dictionary},
        "write_statistics": ["frame"],
        "write_page_checksum": True,
    }


def _dictionary_columns(table: pa.Table) -> list[str]:
    """Float columns of the first row group with at most a quarter of their values distinct.

    A dictionary of 8-byte floats plus an index of a few bits a row is then
    smaller than the byte-stream-split values (for a column repeated verbatim
    over 32 frames, half the size). The choice, made once per part file on
    its first row group, holds for the file; a later row group with many more
    distinct values falls back to plain encoding (Parquet's rule when the
    dictionary page outgrows its limit), larger but still exact.
    """
    out = []
    for f in table.schema:
        if pa.types.is_floating(f.type) and table.num_rows:
            distinct = pc.count_distinct(table.column(f.name), mode="all").as_py()
            if 4 * distinct <= table.num_rows:
                out.append(f.name)
    return out


#: LZ4 for a column whose first row group it leaves at most this much larger than zstd
_LZ4_SLACK = 1.04
#: rows of the first row group encoded with both codecs to choose (a frame of millions of
#: contacts is a row group of its own: the choice then costs a fraction of encoding it)
_LZ4_TRIAL_ROWS = 1 << 16


def _fast_columns(table: pa.Table, dictionary=()) -> list[str]:
    """Columns that LZ4 compresses to at most ``_LZ4_SLACK`` × zstd's bytes, in a first row group.

    LZ4 decodes several times faster than zstd, and on values with few
    repeats (full-precision positions and forces, byte-stream-split: their
    mantissa bytes are noise either codec stores nearly as they are) it is
    about as small; on values written as text by an engine (six significant
    digits, so most values recur) zstd is 10–25 % smaller, and stays. Each
    column of the first ``_LZ4_TRIAL_ROWS`` rows is encoded once with each
    codec, with the file's encodings, and the choice holds for the file
    (docs/performance.md, "Encodings of part files").
    """
    if not table.num_rows:
        return []
    table = table.slice(0, _LZ4_TRIAL_ROWS)
    sizes = []
    for codec in ("zstd", "lz4"):
        opts = _writer_options(
            table.schema, dictionary, fast=table.schema.names if codec == "lz4" else ()
        )
        buf = pa.BufferOutputStream()
        pq.write_table(table, buf, row_group_size=table.num_rows, **opts)
        md = pq.ParquetFile(pa.BufferReader(buf.getvalue())).metadata.row_group(0)
        sizes.append(
            {
                md.column(i).path_in_schema: md.column(i).total_compressed_size
                for i in range(md.num_columns)
            }
        )
    zstd, lz4 = sizes
    return [c for c in table.schema.names if lz4[c] <= _LZ4_SLACK * zstd[c]]


def _footer_sha256(path: Path) -> str:
    """SHA-256 of a Parquet file's footer (its metadata: schema, row-group offsets, statistics).

    Page checksums cover the data pages only; the footer has none, and a
    byte changed in a row-group offset can make a reader return other rows
    without any error. The footer is read anyway to open the file, so
    hashing it on open costs little.
    """
    with open(path, "rb") as f:
        f.seek(-8, os.SEEK_END)
        tail = f.read(8)
        n = int.from_bytes(tail[:4], "little")
        if tail[4:] != b"PAR1" or n + 8 > f.tell():
            return ""
        f.seek(-8 - n, os.SEEK_END)
        return hashlib.sha256(f.read(n)).hexdigest()


def _file_record(path: Path) -> dict:
    """Size, SHA-256 and footer SHA-256 of a part file, as recorded in the manifest."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
    return {
        "size": os.path.getsize(path),
        "sha256": h.hexdigest(),
        "footer_sha256": _footer_sha256(path),
    }


class _PartWriter:
    """Streams frames into one pair of part files, several consecutive frames per row group.

    Frames are buffered (as Arrow tables) until either kind holds
    ``max_rows`` rows or the buffer ``max_frames`` frames, then both kinds are
    written as row group ``k`` of their file; a frame is never split between
    row groups, so a frame larger than ``max_rows`` is a row group of its own.
    The Parquet writers are opened at the first row group, whose contents
    choose the dictionary-encoded columns.
    """

    def __init__(
        self,
        directory: Path,
        p_schema: pa.Schema,
        c_schema: pa.Schema,
        max_rows: int | None = None,
        max_frames: int | None = None,
    ):
        self.name = f"part-{uuid.uuid4().hex}"
        self.paths = [directory / _part_file(self.name, kind) for kind, _ in _KINDS]
        meta = {_META_KEY: json.dumps({"schema_version": SCHEMA_VERSION}).encode()}
        self.p_schema = p_schema.with_metadata(meta)
        self.c_schema = c_schema.with_metadata(meta)
        self.max_rows = _RG_ROWS if max_rows is None else max_rows
        self.max_frames = _RG_FRAMES if max_frames is None else max_frames
        self._w: list[pq.ParquetWriter] = []
        self._buf: tuple[list, list] = ([], [])
        self._rows = [0, 0]
        self.row_groups = 0

    def write(self, pt: pa.Table, ct: pa.Table) -> dict:
        """Add one frame; return where its rows are: row group, and offset and rows per kind."""
        loc: dict = {_RG_COL: self.row_groups}
        for k, ((kind, _), t) in enumerate(zip(_KINDS, (pt, ct))):
            off_col, n_col = _LOCATION[kind]
            loc[off_col], loc[n_col] = self._rows[k], t.num_rows
            self._buf[k].append(t)
            self._rows[k] += t.num_rows
        if max(self._rows) >= self.max_rows or len(self._buf[0]) >= self.max_frames:
            self.flush()
        return loc

    def flush(self) -> None:
        """Write the buffered frames as one row group of each file."""
        if not self._buf[0]:
            return
        schemas = (self.p_schema, self.c_schema)
        tables = [
            pa.concat_tables(b).replace_schema_metadata(sc.metadata)
            for b, sc in zip(self._buf, schemas)
        ]
        if not self._w:
            self._w = [
                pq.ParquetWriter(path, sc, **_writer_options(sc, d, _fast_columns(t, d)))
                for path, sc, t in zip(self.paths, schemas, tables)
                for d in [_dictionary_columns(t)]
            ]
        for w, t in zip(self._w, tables):
            # a row-group size of at least the rows makes one write_table call one row group
            # (an empty table gives an empty row group, so both files stay aligned)
            w.write_table(t, row_group_size=max(t.num_rows, 1))
        self._buf = ([], [])
        self._rows = [0, 0]
        self.row_groups += 1

    def close(self, flush: bool = True) -> None:
        """Write what is buffered (unless ``flush`` is false: the files are to be removed) and close."""
        try:
            if flush:
                self.flush()
        finally:
            for w in self._w:
                w.close()


def _part_file(part: str, kind: str) -> str:
    return f"{part}.{kind}.parquet"


def _open_parquet(path) -> pq.ParquetFile:
    # Single entry point for opening part files, so the cost of frame access can be measured.
    return pq.ParquetFile(path, page_checksum_verification=True)


def _write_manifest(
    directory: Path, records: list[dict], provenance: dict, parts: dict | None
) -> None:
    table = (
        pa.Table.from_pylist(records, schema=_manifest_schema())
        if records
        else _manifest_schema().empty_table()
    )
    meta = {
        _META_KEY: json.dumps(
            {"schema_version": SCHEMA_VERSION, "provenance": provenance, "parts": parts}
        ).encode()
    }
    table = table.replace_schema_metadata(meta)
    tmp = directory / f".{MANIFEST}.tmp-{uuid.uuid4().hex}"
    try:
        pq.write_table(table, tmp, write_page_checksum=True)
        os.replace(tmp, directory / MANIFEST)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def is_manifest(mpath: Path) -> bool:
    """Whether ``mpath`` is a Parquet file carrying contactnet's metadata (a manifest)."""
    try:
        return mpath.is_file() and _META_KEY in (pq.read_schema(mpath).metadata or {})
    except (OSError, pa.ArrowException):
        return False


def _schema_version(meta: dict, mpath: Path) -> int:
    version = meta.get("schema_version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise SchemaVersionError(
            f"The manifest '{mpath}' has no valid schema version (found {version!r}); this contactnet "
            f"{__version__} reads version {SCHEMA_VERSION}. {_REINGEST}"
        )
    if version > SCHEMA_VERSION:
        raise SchemaVersionError(
            f"The dataset '{mpath.parent}' uses schema version {version}, newer than the {SCHEMA_VERSION} this "
            f"contactnet {__version__} reads. Upgrade contactnet (pip install -U contactnet)."
        )
    if version < 1:
        raise SchemaVersionError(
            f"The dataset '{mpath.parent}' has schema version {version}, which no contactnet wrote; this "
            f"contactnet {__version__} reads version {SCHEMA_VERSION}. {_REINGEST}"
        )
    return version


def _read_manifest(path: Path) -> tuple[pd.DataFrame, dict, dict | None]:
    """Manifest table, provenance and recorded part files (``None`` before they were recorded).

    Checks, each failing with a named error that names the file: the
    manifest parses, carries contactnet metadata with a supported schema
    version and the required columns, and every part file it names exists
    with the recorded size.
    """
    mpath = path / MANIFEST
    if not mpath.is_file():
        raise FormatError(
            f"'{path}' is not a contactnet dataset: it has no {MANIFEST}. "
            "Create one with Dataset.to_parquet or `contactnet ingest`."
        )
    try:
        table = pq.read_table(mpath, page_checksum_verification=True)
    except (OSError, pa.ArrowException) as e:
        raise DatasetIntegrityError(
            f"The manifest '{mpath}' is damaged and cannot be read ({e}). {_REINGEST}", path=mpath
        ) from None
    raw = (table.schema.metadata or {}).get(_META_KEY)
    if raw is None:
        raise ContactnetError(
            f"'{mpath}' has no contactnet metadata; it was not written by contactnet."
        )
    try:
        meta = json.loads(raw)
    except ValueError:
        meta = None
    if not isinstance(meta, dict):
        raise DatasetIntegrityError(
            f"The contactnet metadata of '{mpath}' is damaged. {_REINGEST}", path=mpath
        )
    version = _schema_version(meta, mpath)
    want = [*FRAMES.required, _PART_COL, _RG_COL, *(_LOC_COLS if version >= 2 else [])]
    missing = [c for c in want if c not in table.column_names]
    if missing:
        raise DatasetIntegrityError(
            f"The manifest '{mpath}' lacks the columns {missing}. {_REINGEST}", path=mpath
        )
    manifest = table.to_pandas()
    if version < 2:
        # one row group per frame: each frame is all the rows of its row group
        for off_col, n_col in _LOCATION.values():
            manifest[off_col] = np.zeros(len(manifest), dtype=np.int64)
            manifest[n_col] = np.full(len(manifest), -1, dtype=np.int64)
    parts = meta.get("parts")
    if parts is not None and not isinstance(parts, dict):
        raise DatasetIntegrityError(
            f"The part list in the metadata of '{mpath}' is damaged. {_REINGEST}", path=mpath
        )
    _check_part_files(path, manifest, parts)
    return manifest, meta.get("provenance", {}), parts


def _check_part_files(path: Path, manifest: pd.DataFrame, parts: dict | None) -> None:
    """Every part file the manifest names exists, is recorded, and has its recorded size (one stat each)."""
    if not len(manifest):
        return
    first = manifest.groupby(_PART_COL, sort=False)["frame"].first()
    for part, frame in first.items():
        for kind, _ in _KINDS:
            name = _part_file(part, kind)
            f = path / name
            try:
                size = f.stat().st_size
            except FileNotFoundError:
                raise MissingPartError(
                    f"The part file '{f}' of the dataset '{path}' (frame {frame} and "
                    f"others) is missing. {_REINGEST}",
                    path=f,
                    frame=int(frame),
                ) from None
            if parts is None:
                continue
            rec = parts.get(name)
            if not isinstance(rec, dict):
                raise DatasetIntegrityError(
                    f"The part file '{f}' is not recorded in the manifest of '{path}'. "
                    f"{_REINGEST}",
                    path=f,
                    frame=int(frame),
                )
            if size != rec.get("size"):
                raise DatasetIntegrityError(
                    f"The part file '{f}' has {size} bytes, not the {rec.get('size')} written (truncated or "
                    f"altered; frame {frame} and others). {_REINGEST}",
                    path=f,
                    frame=int(frame),
                )


class _MemoryStore:
    def __init__(self, snapshots: list[Snapshot]):
        self.snapshots = snapshots
        self.ids = {s.frame for s in snapshots}

    def __len__(self):
        return len(self.snapshots)

    def add(self, snap: Snapshot) -> None:
        self.snapshots.append(snap)
        self.ids.add(snap.frame)

    def get(self, k: int) -> Snapshot:
        return self.snapshots[k]

    def frame_ids(self) -> np.ndarray:
        return np.array([s.frame for s in self.snapshots], dtype=np.int64)

    def frames_table(self) -> pd.DataFrame:
        return pd.DataFrame([_frame_record(s) for s in self.snapshots], columns=FRAMES.columns)

    def subset(self, idx) -> _MemoryStore:
        return _MemoryStore([self.snapshots[k] for k in idx])

    def table(self, kind: str, columns: list[str] | None) -> pd.DataFrame:
        spec = _SPECS[kind]
        tables = [getattr(s, kind) for s in self.snapshots]
        cols = _table_columns(
            spec, columns, [(list(t.columns), s.frame) for t, s in zip(tables, self.snapshots)]
        )
        if not tables:
            return _empty_frame(spec)[[c for c in spec.columns if c in cols]]
        rest = [c for c in cols if c != "frame"]
        parts = [t[rest].assign(frame=np.int64(s.frame)) for t, s in zip(tables, self.snapshots)]
        return pd.concat(parts, ignore_index=True)[cols]


def _rows(df: pd.DataFrame, start: int, stop: int) -> pd.DataFrame:
    """Rows ``start .. stop - 1`` of a row group's table, indexed from 0: a view, not a copy.

    pandas copies on write, so editing a frame never reaches another
    (tests/tables/test_dataset_versions.py). The same table as
    ``df.iloc[start:stop].reset_index(drop=True)`` at ~15 µs a table of 10
    columns instead of 35: ``reset_index`` copies the block manager again.
    """
    # always a view, even of the whole row group: the row group is kept (the store's last one),
    # and a view makes pandas copy it before an edit of the frame, which then reaches no other
    out = df.iloc[start:stop]
    out.index = pd.RangeIndex(stop - start)
    return out


_SPECS = dict(_KINDS)


def _table_columns(spec, columns, present: list[tuple[list, int]]) -> list[str]:
    """The columns of ``Dataset.particles_table`` / ``contacts_table``: canonical order, ``frame`` first.

    ``present`` holds the column names of each source (a part file or a
    frame) with a frame of it, named when a requested column is absent.
    Default: the canonical columns every source has (an optional column
    that some frames lack is left out rather than filled).
    """
    if columns is None:
        have = [c for c in spec.columns if all(c in names for names, _ in present)]
        return have if "frame" in have else ["frame", *have]
    names = None if isinstance(columns, str) else list(columns)
    if names is None or not all(isinstance(c, str) for c in names):
        raise bad("columns", f"Dataset.{spec.name}_table", "a list of column names", columns)
    columns = names
    unknown = [c for c in columns if c not in spec.columns]
    if unknown:
        raise bad(
            "columns",
            f"Dataset.{spec.name}_table",
            f"names of {spec.name} columns ({', '.join(spec.columns)})",
            unknown,
        )
    wanted = {"frame", *columns}
    for names, frame in present:
        lacking = [c for c in spec.columns if c in wanted and c not in names]
        if lacking:
            raise DataError(
                f"The {spec.name} of frame {frame} have no column {', '.join(map(repr, lacking))}: "
                f"it can be asked for only from frames that all have it "
                f"(columns=None gives those all frames have)."
            )
    return [c for c in spec.columns if c in wanted]


class _Layout:
    """The manifest as Python lists and NumPy arrays, built once per store.

    A frame's row as a dict from these lists costs microseconds, where
    ``manifest.to_dict("records")`` costs ~11 ms for 1,000 frames on every
    open (docs/performance.md, "Reading all frames").

    Attributes
    ----------
    columns : dict of str to list
        Every manifest column.
    frame : numpy.ndarray
        Frame ids (int64).
    loc : list of (numpy.ndarray, numpy.ndarray)
        Per kind (particles, contacts): row offset and row count of each
        frame in its row group (int64; count -1 for a version-1 frame).
    groups : list of (str, int, int, int)
        Runs of consecutive frames in one row group: part, row group, first
        position and the position after the last.
    box_same : numpy.ndarray
        Whether frame ``k``'s box columns equal frame ``k - 1``'s (bool;
        NaN equals NaN, as absent values; False for the first frame).
    """

    def __init__(self, manifest: pd.DataFrame):
        self.names = list(manifest.columns)
        self.columns = {c: manifest[c].tolist() for c in self.names}
        self.frame = manifest["frame"].to_numpy(dtype=np.int64)
        self.loc = [
            tuple(manifest[c].to_numpy(dtype=np.int64) for c in _LOCATION[kind])
            for kind, _ in _KINDS
        ]
        keys = list(zip(self.columns[_PART_COL], self.columns[_RG_COL]))
        starts = [k for k in range(len(keys)) if k == 0 or keys[k] != keys[k - 1]]
        self.groups = [
            (keys[a][0], int(keys[a][1]), a, b) for a, b in zip(starts, [*starts[1:], len(keys)])
        ]
        same = np.ones(max(len(manifest) - 1, 0), dtype=bool)
        for c in _BOX_COLS:
            if c not in manifest.columns:
                continue  # absent in every row: None in every key
            v = manifest[c].to_numpy()
            eq = v[1:] == v[:-1]
            if v.dtype.kind == "f":
                eq |= np.isnan(v[1:]) & np.isnan(v[:-1])
            same &= np.asarray(eq, dtype=bool)
        self.box_same = np.concatenate([[False], same]) if len(manifest) else same

    def row(self, k: int) -> dict:
        """Frame ``k``'s manifest row, as ``manifest.to_dict("records")[k]``."""
        return {c: self.columns[c][k] for c in self.names}


class _ParquetStore:
    def __init__(
        self,
        path: Path,
        manifest: pd.DataFrame,
        files: dict | None = None,
        view=False,
        parts: dict | None = None,
    ):
        self.path = path
        self.manifest = manifest.reset_index(drop=True)
        self._files = {} if files is None else files
        self.view = view
        self.parts = parts
        self._layout: _Layout | None = None
        # (part, row group, (particles, contacts)): the row group read last, so that
        # consecutive frames of one row group decode it once
        self._last: tuple | None = None
        self._box: tuple | None = None  # (the box columns of the frame read last, its Box)

    def __len__(self):
        return len(self.manifest)

    def __getstate__(self) -> dict:
        # open files and decoded row groups stay behind (they are not picklable, or large):
        # a copy sent to another process reopens what it reads
        state = self.__dict__.copy()
        state.update(_files={}, _last=None, _layout=None, _box=None)
        return state

    def _damaged(self, name: str, frame, what: str, exc=DatasetIntegrityError):
        f = self.path / name
        at = f", frame {frame}" if frame is not None else ""
        return exc(f"The part file '{f}'{at}: {what}. {_REINGEST}", path=f, frame=frame)

    def _pair(self, part: str, frame=None):
        if part not in self._files:
            self._files[part] = self._open_pair(part, frame)
        return self._files[part]

    def _open_pair(self, part: str, frame=None) -> tuple:
        """Both part files of ``part``, opened and checked (footer hash, required columns)."""
        pair = []
        for kind, spec in _KINDS:
            name = _part_file(part, kind)
            try:
                rec = (self.parts or {}).get(name)
                if rec is not None and rec.get("footer_sha256") != _footer_sha256(
                    self.path / name
                ):
                    raise self._damaged(
                        name, frame, "its metadata (footer) differs from what was written"
                    )
                pf = _open_parquet(self.path / name)
            except FileNotFoundError:
                raise self._damaged(name, frame, "missing", MissingPartError) from None
            except DatasetIntegrityError:
                raise
            except (OSError, ValueError, pa.ArrowException) as e:
                # ValueError: pyarrow's ArrowInvalid, or a damaged column name (UnicodeDecodeError)
                raise self._damaged(name, frame, f"cannot be read ({e})") from None
            lacking = [c for c in spec.required if c not in pf.schema_arrow.names]
            if lacking:
                raise self._damaged(name, frame, f"lacks the required {kind} columns {lacking}")
            pair.append(pf)
        return tuple(pair)

    def _index(self) -> _Layout:
        if self._layout is None:
            self._layout = _Layout(self.manifest)
        return self._layout

    def _row_group(self, part: str, rg: int, frame: int) -> tuple:
        """Row group ``rg`` of ``part``, both kinds: (DataFrame, its frame ids, id changes) each.

        Converted to pandas once per row group, so that each frame is a slice
        of it. A frame's tables are views of the row group's arrays: holding a
        frame keeps its row group (at most ``_RG_ROWS`` rows of each kind, or
        the frame itself when larger) in memory.
        """
        last = self._last
        if last is not None and last[0] == part and last[1] == rg:
            return last[2]
        pair = self._decode(part, rg, frame)
        self._last = (part, rg, pair)
        return pair

    def _decode(self, part: str, rg: int, frame: int, files: tuple | None = None) -> tuple:
        """Row group ``rg`` of both kinds, from ``files`` (default: this store's open files)."""
        out = []
        for (kind, spec), pf in zip(_KINDS, self._pair(part, frame) if files is None else files):
            name = _part_file(part, kind)
            if not 0 <= rg < pf.num_row_groups:
                raise self._damaged(
                    name, frame, f"has no row group {rg} (it has {pf.num_row_groups})"
                )
            threads = pf.metadata.row_group(rg).num_rows > _THREADED_ROWS
            try:
                t = pf.read_row_group(rg, use_threads=threads)
            except (OSError, ValueError, pa.ArrowException) as e:
                raise self._damaged(name, frame, f"row group {rg} is damaged ({e})") from None
            df = _from_arrow(t, spec, owned=True)
            ids = df["frame"].to_numpy()
            # where the frame id changes between consecutive rows: counted here (in the
            # read-ahead thread when iterating) for _ranges' check of a whole row group
            out.append((df, ids, int(np.count_nonzero(ids[1:] != ids[:-1]))))
        return tuple(out)

    def _ranges(self, pair: tuple, k0: int, k1: int, kinds=_KIND_NAMES) -> list | None:
        """Row ranges of the frames at positions ``k0 .. k1 - 1``, all in row group ``pair``.

        ``pair`` holds ``(table, frame ids, id changes)`` of each of ``kinds``
        (default both) in that row group. Per kind, ``(starts, stops)`` as
        lists, when the checks :meth:`get` makes frame by frame hold for all
        of them, checked at once: the
        frames' ids are distinct and their ranges follow each other inside
        the row group, every range that is not empty starts and ends with its
        frame's id, the frame column changes value exactly between
        consecutive ranges (so inside each range it is constant), and the
        row just before and just after each range is another frame's.
        ``None`` otherwise (a damaged manifest, or a view that repeats or
        skips frames of a row group): the caller then reads each frame with
        :meth:`get`, whose checks name the frame and what is wrong.
        """
        lay = self._index()
        frames = lay.frame[k0:k1]
        if len(np.unique(frames)) != len(frames):
            return None
        out = []
        locs = [lay.loc[_KIND_NAMES.index(kind)] for kind in kinds]
        for (_, ids, changes), (offs, rows) in zip(pair, locs, strict=True):
            n_rows = len(ids)
            off, n = offs[k0:k1], rows[k0:k1]
            # a version-1 frame (-1 rows at offset 0) is the whole row group
            n = np.where((n == -1) & (off == 0), n_rows, n)
            end = off + n
            lo, hi = int(off[0]), int(end[-1])
            if not (
                0 <= lo and hi <= n_rows and np.all(n >= 0) and np.array_equal(off[1:], end[:-1])
            ):
                return None
            if lo > 0 or hi < n_rows:  # some of the row group's frames: count in their rows
                span = ids[lo:hi]
                changes = int(np.count_nonzero(span[1:] != span[:-1]))
            full = n > 0
            mine = frames[full]
            if changes != max(len(mine) - 1, 0):
                return None
            if len(mine) and not (
                np.array_equal(ids[off[full]], mine) and np.array_equal(ids[end[full] - 1], mine)
            ):
                return None
            before, after = off > 0, end < n_rows
            if np.any(ids[off[before] - 1] == frames[before]) or np.any(
                ids[end[after]] == frames[after]
            ):
                return None
            out.append((off.tolist(), end.tolist()))
        return out

    def iterate(self) -> Iterator[Snapshot]:
        """Every frame in order, the next row groups decoded in threads meanwhile.

        Row groups ``g + 1 .. g + _READ_AHEAD`` are decoded (Parquet and
        Arrow, mostly outside the GIL) by ``_READ_AHEAD`` threads, each with
        its own handles of the part files (a ``ParquetFile`` is not safe to
        read from two threads), while row group ``g`` is sliced into frames
        and the caller works on them; at most ``_READ_AHEAD + 1`` row groups
        are held at a time. An error in a row group is raised at its first
        frame, as by :meth:`get`. The row ranges of a row group's frames are
        checked at once (:meth:`_ranges`), so a frame costs two slices and a
        Snapshot (docs/performance.md, "Reading all frames").
        """
        import threading
        from concurrent.futures import Future, ThreadPoolExecutor

        lay = self._index()
        groups = lay.groups
        times = lay.columns.get("time")
        sources = lay.columns.get("source")
        frames = lay.frame.tolist()
        box: Box | None = None
        ahead: dict[int, Future] = {}
        local = threading.local()  # each thread's part files, closed with the thread

        def decode(part: str, rg: int, frame: int) -> tuple:
            files = local.__dict__.setdefault("files", {})
            if part not in files:
                files[part] = self._open_pair(part, frame)
            return self._decode(part, rg, frame, files[part])

        pool = ThreadPoolExecutor(_READ_AHEAD, thread_name_prefix="contactnet-read-ahead")
        try:
            for g, (part, rg, k0, k1) in enumerate(groups):
                fut = ahead.pop(g, None)
                # Queued before waiting for g: the thread that ends g goes straight into the
                # next read, without waiting for the GIL that the slicing of g would hold.
                # Two threads: a single read uses two cores badly (docs/performance.md,
                # "Reading all frames").
                for h in range(g + 1, min(g + 1 + _READ_AHEAD, len(groups))):
                    if h not in ahead:
                        p2, rg2, k2, _ = groups[h]
                        ahead[h] = pool.submit(decode, p2, rg2, frames[k2])
                # the row group's error, if any, is raised here: at its first frame
                pair = fut.result() if fut is not None else self._row_group(part, rg, frames[k0])
                del fut
                self._last = (part, rg, pair)
                ranges = self._ranges(pair, k0, k1)
                if ranges is None:
                    for k in range(k0, k1):
                        yield self.get(k)
                    box = None
                    continue
                (pdf, _, _), (cdf, _, _) = pair
                (p_start, p_stop), (c_start, c_stop) = ranges
                for j, k in enumerate(range(k0, k1)):
                    if box is None or not lay.box_same[k]:
                        row = lay.row(k)
                        box = Box.from_dict(row, int(row["dim"]))
                    time = times[k] if times is not None else None
                    yield Snapshot(
                        _rows(pdf, p_start[j], p_stop[j]),
                        _rows(cdf, c_start[j], c_stop[j]),
                        box,
                        frames[k],
                        time=time,
                        source=(sources[k] if sources is not None else None) or "",
                    )
        finally:
            # a loop stopped early: row groups queued and not started are not read
            pool.shutdown(wait=True, cancel_futures=True)

    def _checked_range(self, kind: str, row: dict, ids: np.ndarray) -> tuple[int, int]:
        """Rows ``off .. end - 1`` of the frame ``row`` in its row group of ``kind``, checked.

        ``ids`` is that row group's frame column. The range must lie inside
        the row group, hold only this frame, and be all of it (the rows just
        outside it are other frames'); otherwise DatasetIntegrityError names
        the part file, the frame and what is wrong.
        """
        frame = int(row["frame"])
        rg = int(row[_RG_COL])
        name = _part_file(row[_PART_COL], kind)
        off_col, n_col = _LOCATION[kind]
        off, n = int(row[off_col]), int(row[n_col])
        if n == -1 and off == 0:
            n = len(ids)  # a version-1 frame: the whole row group
        end = off + n
        if off < 0 or n < 0 or end > len(ids):
            raise self._damaged(
                name,
                frame,
                f"row group {rg} has {len(ids)} rows, not the rows {off} to {end} "
                "the manifest points at",
            )
        mine = ids[off:end]
        if n and not (mine.min() == frame == mine.max()):
            raise self._damaged(
                name,
                frame,
                f"rows {off} to {end} of row group {rg} hold frame {mine.min()}, "
                "not the frame the manifest points at",
            )
        # a frame's rows are consecutive: the rows just outside the range are other frames',
        # so a range cut short is refused rather than read
        if (off > 0 and ids[off - 1] == frame) or (end < len(ids) and ids[end] == frame):
            raise self._damaged(
                name,
                frame,
                f"row group {rg} holds rows of this frame outside the rows {off} to {end} "
                "the manifest points at",
            )
        return off, end

    def get(self, k: int) -> Snapshot:
        row = self._index().row(k)
        frame = int(row["frame"])
        part = row[_PART_COL]
        rg = int(row[_RG_COL])
        tables = []
        for kind, (df, ids, _) in zip(_KIND_NAMES, self._row_group(part, rg, frame)):
            off, end = self._checked_range(kind, row, ids)
            tables.append(_rows(df, off, end))
        # consecutive frames often have the same box (fixed walls): build it once
        key = tuple(None if v != v else v for v in (row.get(c) for c in _BOX_COLS))
        last_box = self._box
        box = last_box[1] if last_box is not None and last_box[0] == key else None
        snap = Snapshot._from_row(row, tables[0], tables[1], box=box)
        self._box = (key, snap.box)
        return snap

    def verify_files(self) -> int:
        """Check the SHA-256 of every part file against the manifest; return the bytes read."""
        if self.parts is None:
            log.warning(
                "The dataset '%s' records no part hashes (written by an older contactnet): only its "
                "page checksums can be checked. Re-write it to record them.",
                self.path,
            )
            return 0
        nbytes = 0
        first = self.manifest.groupby(_PART_COL, sort=False)["frame"].first()
        for part, frame in first.items():
            for kind, _ in _KINDS:
                name = _part_file(part, kind)
                try:
                    got = _file_record(self.path / name)
                except FileNotFoundError:
                    raise self._damaged(name, int(frame), "missing", MissingPartError) from None
                want = self.parts.get(name) or {}
                if got != {k: want.get(k) for k in got}:
                    raise self._damaged(
                        name,
                        int(frame),
                        "its content differs from what was written (SHA-256 mismatch)",
                    )
                nbytes += got["size"]
        return nbytes

    def frame_ids(self) -> np.ndarray:
        return self.manifest["frame"].to_numpy(dtype=np.int64)

    def frames_table(self) -> pd.DataFrame:
        return self.manifest[FRAMES.columns].copy()

    def subset(self, idx) -> _ParquetStore:
        return _ParquetStore(
            self.path, self.manifest.iloc[list(idx)], self._files, view=True, parts=self.parts
        )

    def table(self, kind: str, columns: list[str] | None) -> pd.DataFrame:
        """All frames' rows of ``kind`` in this store's order, as one DataFrame.

        Each part file's row groups that hold frames of this store are
        decoded at once, by Arrow's threads, only ``columns`` and ``frame``;
        every frame's rows are checked as by :meth:`get` (a whole row
        group's run of frames at once, by :meth:`_ranges`), and the frames'
        row ranges, zero-copy slices, are converted to pandas once.
        """
        spec = _SPECS[kind]
        ki = _KIND_NAMES.index(kind)
        lay = self._index()
        frames = lay.frame.tolist()
        # the row groups each part file must give, and the first frame wanting each (named
        # in an error)
        wanted: dict[str, dict[int, int]] = {}
        for part, rg, k0, _ in lay.groups:
            wanted.setdefault(part, {}).setdefault(rg, frames[k0])
        files = {
            part: self._pair(part, next(iter(rgs.values())))[ki] for part, rgs in wanted.items()
        }
        cols = _table_columns(
            spec,
            columns,
            [
                (f.schema_arrow.names, next(iter(wanted[part].values())))
                for part, f in files.items()
            ],
        )
        if not frames:
            return _empty_frame(spec)[[c for c in spec.columns if c in cols]]
        # part -> (table of its wanted row groups, {row group: (first row in it, rows)}, frame ids)
        decoded: dict[str, tuple] = {}
        for part, rgs in wanted.items():
            pf, name = files[part], _part_file(part, kind)
            order = sorted(rgs)
            for rg in order:
                if not 0 <= rg < pf.num_row_groups:
                    raise self._damaged(
                        name, rgs[rg], f"has no row group {rg} (it has {pf.num_row_groups})"
                    )
            try:
                t = pf.read_row_groups(order, columns=cols, use_threads=True)
            except (OSError, ValueError, pa.ArrowException):
                # name the first damaged row group, as a frame-by-frame read would
                for rg in order:
                    try:
                        pf.read_row_group(rg, columns=cols, use_threads=False)
                    except (OSError, ValueError, pa.ArrowException) as e:
                        raise self._damaged(
                            name, rgs[rg], f"row group {rg} is damaged ({e})"
                        ) from None
                raise
            sizes = [pf.metadata.row_group(rg).num_rows for rg in order]
            starts = np.cumsum([0, *sizes[:-1]]).tolist()
            decoded[part] = (t, dict(zip(order, zip(starts, sizes))), t.column("frame").to_numpy())
        pieces: list[tuple[str, int, int]] = []
        for part, rg, k0, k1 in lay.groups:
            t, where, ids_all = decoded[part]
            base, n_rows = where[rg]
            ids = ids_all[base : base + n_rows]
            changes = int(np.count_nonzero(ids[1:] != ids[:-1]))
            ranges = self._ranges(((None, ids, changes),), k0, k1, kinds=(kind,))
            if ranges is None:
                # each frame's own checks raise, naming the frame and what is wrong; a view
                # that repeats frames passes them and gets each frame's rows in its order
                spans = [self._checked_range(kind, lay.row(k), ids) for k in range(k0, k1)]
            else:
                ((lo, hi),) = ((a[0], b[-1]) for a, b in ranges)
                spans = [(lo, hi)]  # the run's ranges follow each other: one slice
            for a, b in spans:
                last = pieces[-1] if pieces else None
                if last is not None and last[0] == part and last[2] == base + a:
                    pieces[-1] = (part, last[1], base + b)  # the next rows: one slice
                else:
                    pieces.append((part, base + a, base + b))
        # a whole store in order is one slice of each part file's table; a single slice
        # becomes pandas without a copy
        tables = [decoded[part][0].slice(a, b - a) for part, a, b in pieces]
        del decoded, pieces
        table = tables[0] if len(tables) == 1 else pa.concat_tables(tables)
        del tables
        return _from_arrow(table, spec, owned=True)


class Dataset:
    """An ordered collection of frames (snapshots), in memory or on disk.

    A dataset read from disk (:func:`contactnet.open`, :func:`contactnet.read`)
    keeps only its manifest and the row groups being read in memory;
    iterating yields one :class:`Snapshot` at a time, and ``ds[k]`` or
    ``ds.frame(f)`` reads the row group holding that frame (at most 64
    frames) and nothing else.

    Parameters
    ----------
    snapshots : iterable of Snapshot, optional
        Frames of an in-memory dataset. Frame ids must be unique.
    provenance : dict, optional
        ``engine``, ``source_files``, ``units`` and anything else worth
        keeping; the contactnet version is added.

    Examples
    --------
    >>> import contactnet as cn
    >>> ds = cn.datasets.load("lattice-2d")
    >>> len(ds), ds.frames[:2].tolist()
    (3, [0, 1])
    """

    def __init__(
        self, snapshots: Iterable[Snapshot] | None = None, *, provenance: dict | None = None
    ):
        self._store = _MemoryStore([])
        self.provenance = _default_provenance(provenance)
        for s in snapshots or ():
            self.append(s)

    # ----------------------------------------------------------- creation
    @classmethod
    def from_snapshots(
        cls,
        snapshots: Iterable[Snapshot],
        path=None,
        *,
        provenance: dict | None = None,
        overwrite: bool = False,
        progress=None,
    ) -> Dataset:
        """Collect snapshots into a dataset, streaming them to disk when ``path`` is given.

        Parameters
        ----------
        snapshots : iterable of Snapshot
            Consumed once, one at a time.
        path : str or path-like, optional
            Directory of a Parquet dataset to write; the result is then backed
            by it, and the memory held while writing is bounded by the size
            of a row group (docs/performance.md), not by the number of frames.
        overwrite : bool
            Replace an existing dataset at ``path`` (atomically).
        """
        if path is None:
            return cls(snapshots, provenance=provenance)
        _write(
            Path(path),
            snapshots,
            _default_provenance(provenance),
            overwrite=overwrite,
            progress=progress,
        )
        return open_dataset(path)

    @classmethod
    def _from_store(cls, store, provenance) -> Dataset:
        ds = cls.__new__(cls)
        ds._store = store
        ds.provenance = provenance
        return ds

    # ------------------------------------------------------------- access
    def __len__(self) -> int:
        return len(self._store)

    def __iter__(self) -> Iterator[Snapshot]:
        if isinstance(self._store, _ParquetStore):
            yield from self._store.iterate()
            return
        for k in range(len(self._store)):
            yield self._store.get(k)

    def take(self, positions) -> Dataset:
        """The frames at these positions (0 .. len - 1), in the order given, as a Dataset.

        A disk-backed dataset stays lazy: only the chosen frames are read
        when used.
        """
        idx = [int(k) for k in positions]
        n = len(self)
        bad = [k for k in idx if not 0 <= k < n]
        if bad:
            raise IndexError(
                f"Dataset positions {bad[:5]} are out of range for a dataset of {n} frames."
            )
        return Dataset._from_store(self._store.subset(idx), self.provenance)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return Dataset._from_store(
                self._store.subset(range(*k.indices(len(self)))), self.provenance
            )
        if isinstance(k, int | np.integer):
            n = len(self)
            kk = int(k) + n if k < 0 else int(k)
            if not 0 <= kk < n:
                raise IndexError(f"Dataset index {k} is out of range for a dataset of {n} frames.")
            return self._store.get(kk)
        raise TypeError(
            f"Dataset indices must be integers or slices (use ds.frame(id) for frame ids). Got {type(k).__name__} instead."
        )

    @property
    def frames(self) -> np.ndarray:
        """Frame ids in order (int64 array)."""
        return self._store.frame_ids()

    def frame(self, frame_id: int) -> Snapshot:
        """The snapshot whose frame id (e.g. the engine's timestep) is ``frame_id``."""
        ids = self.frames
        hit = np.flatnonzero(ids == int(frame_id))
        if hit.size == 0:
            shown = ids[:5].tolist()
            raise KeyError(
                f"No frame with id {frame_id} in this dataset of {len(ids)} frames (first ids: {shown})."
            )
        return self._store.get(int(hit[0]))

    def frames_table(self) -> pd.DataFrame:
        """The canonical frames table: one row per frame with box, dimension and source."""
        return self._store.frames_table()

    def particles_table(self, columns=None) -> pd.DataFrame:
        """Every frame's particles in one DataFrame: the canonical particles table.

        One row per particle per frame, the frames in this dataset's order
        (a view from :meth:`take` or a slice gives its own frames), the
        ``frame`` column saying whose row it is. For whole-run statistics
        (all positions or velocities at once) this is about three times
        faster than concatenating ``snap.particles`` over the frames: a
        disk-backed dataset decodes only the columns asked for, with Arrow's
        threads, and checks every frame's rows as reading that frame would
        (docs/performance.md, "All frames as one table").

        Parameters
        ----------
        columns : list of str, optional
            Particle columns to read (``frame`` is always included). Default:
            every canonical column that all frames have; an optional column
            (say ``vx``) that some frames lack is left out, never filled.

        Returns
        -------
        pandas.DataFrame
            Columns in the canonical order, ``frame`` first; a fresh
            ``RangeIndex``. Memory: all the rows at once (about 8 bytes per
            float column per particle per frame), so for data that do not
            fit, iterate over the frames instead.

        Raises
        ------
        ParameterError
            A name in ``columns`` is not a particles column.
        DataError
            A column asked for is absent from some frames (the message names
            one).
        DatasetIntegrityError
            A part file is damaged or the manifest points at the wrong rows.

        Examples
        --------
        >>> import contactnet as cn
        >>> ds = cn.datasets.load("lattice-2d")
        >>> p = ds.particles_table(["x", "y"])
        >>> list(p.columns), len(p) == sum(s.n_particles for s in ds)
        (['frame', 'x', 'y'], True)
        """
        return self._store.table("particles", columns)

    def contacts_table(self, columns=None) -> pd.DataFrame:
        """Every frame's contacts in one DataFrame: the canonical contacts table.

        One row per contact per frame, the frames in this dataset's order,
        the ``frame`` column saying whose row it is: for force statistics
        over a whole run (``ds.contacts_table(["fn"])``) without a loop over
        the frames. Like :meth:`particles_table`, which describes the
        parameters, the memory held and the errors; ``columns`` names
        contact columns (``i j nx ny nz fn ft`` and the optional ones).

        Examples
        --------
        >>> import contactnet as cn
        >>> ds = cn.datasets.load("lattice-2d")
        >>> c = ds.contacts_table(["fn"])
        >>> list(c.columns), c.groupby("frame").size().tolist() == [s.n_contacts for s in ds]
        (['frame', 'fn'], True)
        """
        return self._store.table("contacts", columns)

    @property
    def path(self) -> Path | None:
        """Directory backing this dataset, or ``None`` in memory."""
        return getattr(self._store, "path", None)

    # -------------------------------------------------------------- writing
    def append(self, snapshot: Snapshot) -> None:
        """Add a frame at the end. On a disk-backed dataset it is written (atomically) at once."""
        if not isinstance(snapshot, Snapshot):
            raise TypeError(
                f"Dataset.append takes a Snapshot. Got {type(snapshot).__name__} instead."
            )
        known = (
            (snapshot.frame in self._store.ids)
            if isinstance(self._store, _MemoryStore)
            else bool(np.any(self.frames == snapshot.frame))
        )
        if known:
            raise ValidationError(
                f"The dataset already has a frame with id {snapshot.frame}. Frame ids must be unique.",
                problem="duplicate_frames",
                rows=[snapshot.frame],
                count=1,
            )
        if isinstance(self._store, _MemoryStore):
            self._store.add(snapshot)
            return
        if self._store.view:
            raise ContactnetError(
                "Cannot append to a slice of a disk-backed dataset; append to the dataset itself."
            )
        _append(self._store.path, snapshot, self.provenance)
        manifest, prov, parts = _read_manifest(self._store.path)
        self._store = _ParquetStore(self._store.path, manifest, self._store._files, parts=parts)
        self.provenance = prov

    def validate(self) -> Dataset:
        """Check every frame (:meth:`Snapshot.validate`) and, on disk, every stored byte.

        For a disk-backed dataset every part file's size and SHA-256 are
        compared with those recorded when it was written, and every frame is
        read with its page checksums verified and its rows checked to be
        that frame's. Reads the whole dataset once (docs/safety.md).

        Raises
        ------
        DatasetIntegrityError
            Naming the damaged file (and frame).
        ValidationError
            When a frame breaks the canonical schema's invariants.
        """
        if isinstance(self._store, _ParquetStore):
            self._store.verify_files()
        for snap in self:
            snap.validate()
        return self

    def to_parquet(self, path, *, overwrite: bool = False, progress=None) -> Dataset:
        """Write the dataset to a Parquet dataset directory; return the dataset backed by it.

        The write is atomic: an exception or a kill leaves the previous
        dataset at ``path`` (or nothing, when there was none).
        """
        path = Path(path)
        _write(
            path,
            iter(self),
            self.provenance,
            overwrite=overwrite,
            progress=progress,
            total=len(self),
        )
        return open_dataset(path)

    def __repr__(self) -> str:
        where = f" at '{self.path}'" if self.path is not None else " in memory"
        return f"<Dataset of {len(self)} frames{where}, engine={self.provenance.get('engine')!r}>"


def open_dataset(path) -> Dataset:
    """Open a Parquet dataset directory written by contactnet (no frame is read).

    Raises
    ------
    SchemaVersionError
        When the dataset's schema version is newer than this contactnet
        reads, or missing or invalid.
    DatasetIntegrityError
        When the manifest is damaged or lacks required columns, or a part
        file is missing (:class:`MissingPartError`) or has another size than
        was written. Contents are checked as frames are read (page
        checksums) and in full by :meth:`Dataset.validate`.
    """
    path = Path(path)
    manifest, prov, parts = _read_manifest(path)
    return Dataset._from_store(_ParquetStore(path, manifest, parts=parts), prov)


# ------------------------------------------------------------- write paths
class _BackgroundWriter:
    """Converts and writes frames in one background thread while the caller parses the next.

    Arrow conversion and Parquet encoding release the GIL for most of their
    time, so on two cores parsing and writing overlap. The frames handed over
    and not yet converted hold at most ``max_rows`` rows (particles plus
    contacts; always at least one frame, however large): enough for the
    caller to keep parsing while a row group is encoded, and a bound on the
    memory in flight whatever the number of frames. The first error in the
    thread is raised in the caller at its next :meth:`put` or at
    :meth:`close`. Frames are written in the order given, so row groups and
    manifest records keep that order.
    """

    _STOP = object()

    def __init__(self, directory: Path, records: list, written: list, max_rows: int | None = None):
        import queue
        import threading

        self.directory, self.records, self.written = directory, records, written
        self._budget = _RG_ROWS if max_rows is None else max_rows
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self._cv = threading.Condition()
        self._rows = 0  # rows handed over and not yet converted
        self._frames = 0  # frames ditto
        self._error: BaseException | None = None
        self._thread = threading.Thread(
            target=self._run, name="contactnet-parquet-writer", daemon=True
        )
        self._thread.start()

    def _taken(self, rows: int) -> None:
        with self._cv:
            self._rows -= rows
            self._frames -= 1
            self._cv.notify_all()

    def _run(self) -> None:
        writer = None
        try:
            while (item := self._q.get()) is not self._STOP:
                snap, rec, rows = item
                try:
                    pt, ct = snap.to_arrow()
                finally:
                    self._taken(rows)
                del item, snap
                if writer is not None and (
                    pt.schema.names != writer.p_schema.names
                    or ct.schema.names != writer.c_schema.names
                ):
                    # other optional columns: a new pair of part files
                    writer.close()
                    writer = None
                if writer is None:
                    writer = _PartWriter(self.directory, pt.schema, ct.schema)
                    self.written.extend(writer.paths)
                rec[_PART_COL] = writer.name
                rec.update(writer.write(pt, ct))
                self.records.append(rec)
        except BaseException as e:
            self._error = e
            with self._cv:
                self._cv.notify_all()
            while (item := self._q.get()) is not self._STOP:
                self._taken(item[2])  # drain: the caller stops at its next put
        finally:
            if writer is not None:
                try:
                    writer.close(flush=self._error is None)
                except BaseException as e:
                    self._error = self._error or e

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def put(self, snap: Snapshot, rec: dict) -> None:
        rows = snap.n_particles + snap.n_contacts
        with self._cv:
            while self._frames and self._rows + rows > self._budget and self._error is None:
                self._cv.wait()
            self._rows += rows
            self._frames += 1
        self._raise()
        self._q.put((snap, rec, rows))

    def close(self) -> None:
        """Wait for every frame to be written and the files closed; raise the thread's error."""
        self._q.put(self._STOP)
        self._thread.join()
        self._raise()


def _stream_parts(
    directory: Path, snapshots, records: list, written: list, progress=None, total=None
):
    from .._progress import progress_bar

    seen = {r["frame"] for r in records}
    writer = _BackgroundWriter(directory, records, written)
    try:
        for snap in progress_bar(
            snapshots, progress=progress, total=total, desc="writing frames", unit="frame"
        ):
            if not isinstance(snap, Snapshot):
                raise TypeError(f"Datasets hold Snapshots. Got {type(snap).__name__} instead.")
            if snap.frame in seen:
                raise ValidationError(
                    f"Frame id {snap.frame} appears twice. Frame ids must be unique within a dataset.",
                    problem="duplicate_frames",
                    rows=[snap.frame],
                    count=1,
                )
            seen.add(snap.frame)
            writer.put(snap, _frame_record(snap))
    except BaseException:
        try:
            writer.close()  # the files must be closed before the caller removes them
        except BaseException:
            pass
        raise
    writer.close()


def _write(
    path: Path, snapshots, provenance: dict, *, overwrite: bool, progress=None, total=None
) -> None:
    with atomic_directory(path, kind="dataset", overwrite=overwrite) as tmp:
        records: list = []
        written: list = []
        _stream_parts(tmp, snapshots, records, written, progress, total)
        _write_manifest(tmp, records, provenance, {Path(f).name: _file_record(f) for f in written})


def _append(path: Path, snap: Snapshot, provenance: dict) -> None:
    with output_lock(path):
        check_output(path, kind="dataset", overwrite=True)
        manifest, _, parts = _read_manifest(path)
        records = [
            {k: (None if (isinstance(v, float) and np.isnan(v)) else v) for k, v in r.items()}
            for r in manifest.to_dict("records")
        ]
        written: list = []
        try:
            _stream_parts(path, [snap], records, written)
            provenance = dict(provenance)
            provenance["modified"] = _dt.datetime.now(_dt.timezone.utc).isoformat(
                timespec="seconds"
            )
            if parts is not None:
                parts = {**parts, **{Path(f).name: _file_record(f) for f in written}}
            _write_manifest(path, records, provenance, parts)
        except BaseException:
            for f in written:
                Path(f).unlink(missing_ok=True)
            raise
