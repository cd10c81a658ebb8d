"""Ordered collections of frames, in memory or on disk as a Parquet dataset.

On-disk layout (one directory)::

    DATASET/
      frames.parquet                  # the manifest: canonical frames table plus
                                      # where each frame's rows are; its schema
                                      # metadata holds the schema version and
                                      # provenance. Replacing it commits a write.
      part-<uuid>.particles.parquet   # one row group per frame
      part-<uuid>.contacts.parquet    # one row group per frame

Reading a frame opens the manifest and reads exactly one row group of each
part file. Writes never modify a part file: new parts are written beside the
old ones, then the manifest is replaced atomically (``os.replace``), then
parts no longer referenced are removed. A new dataset is written in a hidden
sibling directory and renamed into place. An exception or a kill at any point
leaves the old dataset or the new one, never a mixture.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import shutil
import uuid
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .._version import __version__
from ..errors import ContactnetError, SchemaVersionError, ValidationError
from ._schema import FRAMES, SCHEMA_VERSION
from ._snapshot import Snapshot

__all__ = ["Dataset", "open_dataset"]

MANIFEST = "frames.parquet"
_META_KEY = b"contactnet"
_PART_COL, _RG_COL = "_part", "_row_group"


def _manifest_schema() -> pa.Schema:
    fields = [pa.field(n, t, nullable=False) for n, t in FRAMES.required.items()]
    fields += [pa.field(n, t) for n, t in FRAMES.optional.items()]
    fields += [pa.field(_PART_COL, pa.string(), nullable=False), pa.field(_RG_COL, pa.int32(), nullable=False)]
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


def _writer_options(schema: pa.Schema) -> dict:
    # Row groups are single frames, so dictionaries of float columns (nearly all
    # values distinct) only cost space; byte-stream-split floats compress ~5 %
    # better under zstd. Measured on 2,000-particle frames: 177 kB/frame vs 225
    # kB with pyarrow's defaults, and half the write time.
    floats = [f.name for f in schema if pa.types.is_floating(f.type)]
    small = [f.name for f in schema if f.name in ("frame", "type", "wall", "wall_side")]
    return {"compression": "zstd", "use_dictionary": small, "use_byte_stream_split": floats}


class _PartWriter:
    """Streams frames into one pair of part files, one row group per frame."""

    def __init__(self, directory: Path, p_schema: pa.Schema, c_schema: pa.Schema):
        self.name = f"part-{uuid.uuid4().hex}"
        self.paths = [directory / f"{self.name}.particles.parquet", directory / f"{self.name}.contacts.parquet"]
        meta = {_META_KEY: json.dumps({"schema_version": SCHEMA_VERSION}).encode()}
        self.p_schema = p_schema.with_metadata(meta)
        self.c_schema = c_schema.with_metadata(meta)
        self._w = [pq.ParquetWriter(self.paths[0], self.p_schema, **_writer_options(self.p_schema)),
                   pq.ParquetWriter(self.paths[1], self.c_schema, **_writer_options(self.c_schema))]
        self.n = 0

    def write(self, pt: pa.Table, ct: pa.Table) -> int:
        # One write_table call per frame gives one row group per frame (an empty
        # frame gives an empty row group), which is what frame pruning relies on.
        self._w[0].write_table(pt.replace_schema_metadata(self.p_schema.metadata),
                               row_group_size=max(pt.num_rows, 1))
        self._w[1].write_table(ct.replace_schema_metadata(self.c_schema.metadata),
                               row_group_size=max(ct.num_rows, 1))
        self.n += 1
        return self.n - 1

    def close(self) -> None:
        for w in self._w:
            w.close()


def _open_parquet(path) -> pq.ParquetFile:
    # Single entry point for opening part files, so the cost of frame access can be measured.
    return pq.ParquetFile(path)


def _write_manifest(directory: Path, records: list[dict], provenance: dict) -> None:
    table = pa.Table.from_pylist(records, schema=_manifest_schema()) if records else _manifest_schema().empty_table()
    meta = {_META_KEY: json.dumps({"schema_version": SCHEMA_VERSION, "provenance": provenance}).encode()}
    table = table.replace_schema_metadata(meta)
    tmp = directory / f".{MANIFEST}.tmp-{uuid.uuid4().hex}"
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, directory / MANIFEST)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _read_manifest(path: Path) -> tuple[pd.DataFrame, dict]:
    mpath = path / MANIFEST
    if not mpath.is_file():
        raise ContactnetError(
            f"'{path}' is not a contactnet dataset: it has no {MANIFEST}. "
            "Create one with Dataset.to_parquet or `contactnet ingest`."
        )
    table = pq.read_table(mpath)
    raw = (table.schema.metadata or {}).get(_META_KEY)
    if raw is None:
        raise ContactnetError(f"'{mpath}' has no contactnet metadata; it was not written by contactnet.")
    meta = json.loads(raw)
    version = int(meta.get("schema_version", -1))
    if version > SCHEMA_VERSION:
        raise SchemaVersionError(
            f"The dataset '{path}' uses schema version {version}, newer than the {SCHEMA_VERSION} this "
            f"contactnet {__version__} reads. Upgrade contactnet (pip install -U contactnet)."
        )
    return table.to_pandas(), meta.get("provenance", {})


class _MemoryStore:
    def __init__(self, snapshots: list[Snapshot]):
        self.snapshots = snapshots

    def __len__(self):
        return len(self.snapshots)

    def get(self, k: int) -> Snapshot:
        return self.snapshots[k]

    def frame_ids(self) -> np.ndarray:
        return np.array([s.frame for s in self.snapshots], dtype=np.int64)

    def frames_table(self) -> pd.DataFrame:
        return pd.DataFrame([_frame_record(s) for s in self.snapshots], columns=FRAMES.columns)

    def subset(self, idx) -> _MemoryStore:
        return _MemoryStore([self.snapshots[k] for k in idx])


class _ParquetStore:
    def __init__(self, path: Path, manifest: pd.DataFrame, files: dict | None = None, view=False):
        self.path = path
        self.manifest = manifest.reset_index(drop=True)
        self._files = {} if files is None else files
        self.view = view

    def __len__(self):
        return len(self.manifest)

    def _pair(self, part: str):
        if part not in self._files:
            self._files[part] = (
                _open_parquet(self.path / f"{part}.particles.parquet"),
                _open_parquet(self.path / f"{part}.contacts.parquet"),
            )
        return self._files[part]

    def get(self, k: int) -> Snapshot:
        row = self.manifest.iloc[k].to_dict()
        pf, cf = self._pair(row[_PART_COL])
        rg = int(row[_RG_COL])
        return Snapshot.from_arrow(row, pf.read_row_group(rg), cf.read_row_group(rg))

    def frame_ids(self) -> np.ndarray:
        return self.manifest["frame"].to_numpy(dtype=np.int64)

    def frames_table(self) -> pd.DataFrame:
        return self.manifest[FRAMES.columns].copy()

    def subset(self, idx) -> _ParquetStore:
        return _ParquetStore(self.path, self.manifest.iloc[list(idx)], self._files, view=True)


class Dataset:
    """An ordered collection of frames (snapshots), in memory or on disk.

    A dataset read from disk (:func:`contactnet.open`, :func:`contactnet.read`)
    keeps only its manifest in memory; iterating yields one
    :class:`Snapshot` at a time and ``ds[k]`` or ``ds.frame(f)`` reads one
    frame's row groups and nothing else.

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

    def __init__(self, snapshots: Iterable[Snapshot] | None = None, *, provenance: dict | None = None):
        self._store = _MemoryStore([])
        self.provenance = _default_provenance(provenance)
        for s in snapshots or ():
            self.append(s)

    # ----------------------------------------------------------- creation
    @classmethod
    def from_snapshots(cls, snapshots: Iterable[Snapshot], path=None, *, provenance: dict | None = None,
                       overwrite: bool = False, progress=None) -> Dataset:
        """Collect snapshots into a dataset, streaming them to disk when ``path`` is given.

        Parameters
        ----------
        snapshots : iterable of Snapshot
            Consumed once, one at a time.
        path : str or path-like, optional
            Directory of a Parquet dataset to write; the result is then backed
            by it and at most one frame is held in memory while writing.
        overwrite : bool
            Replace an existing dataset at ``path`` (atomically).
        """
        if path is None:
            return cls(snapshots, provenance=provenance)
        _write(Path(path), snapshots, _default_provenance(provenance), overwrite=overwrite, progress=progress)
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
        for k in range(len(self._store)):
            yield self._store.get(k)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return Dataset._from_store(self._store.subset(range(*k.indices(len(self)))), self.provenance)
        if isinstance(k, int | np.integer):
            n = len(self)
            kk = int(k) + n if k < 0 else int(k)
            if not 0 <= kk < n:
                raise IndexError(f"Dataset index {k} is out of range for a dataset of {n} frames.")
            return self._store.get(kk)
        raise TypeError(f"Dataset indices must be integers or slices (use ds.frame(id) for frame ids). Got {type(k).__name__} instead.")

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
            raise KeyError(f"No frame with id {frame_id} in this dataset of {len(ids)} frames (first ids: {shown}).")
        return self._store.get(int(hit[0]))

    def frames_table(self) -> pd.DataFrame:
        """The canonical frames table: one row per frame with box, dimension and source."""
        return self._store.frames_table()

    @property
    def path(self) -> Path | None:
        """Directory backing this dataset, or ``None`` in memory."""
        return getattr(self._store, "path", None)

    # -------------------------------------------------------------- writing
    def append(self, snapshot: Snapshot) -> None:
        """Add a frame at the end. On a disk-backed dataset it is written (atomically) at once."""
        if not isinstance(snapshot, Snapshot):
            raise TypeError(f"Dataset.append takes a Snapshot. Got {type(snapshot).__name__} instead.")
        if np.any(self.frames == snapshot.frame):
            raise ValidationError(
                f"The dataset already has a frame with id {snapshot.frame}. Frame ids must be unique.",
                problem="duplicate_frames", rows=[snapshot.frame], count=1,
            )
        if isinstance(self._store, _MemoryStore):
            self._store.snapshots.append(snapshot)
            return
        if self._store.view:
            raise ContactnetError("Cannot append to a slice of a disk-backed dataset; append to the dataset itself.")
        _append(self._store.path, snapshot, self.provenance)
        manifest, prov = _read_manifest(self._store.path)
        self._store = _ParquetStore(self._store.path, manifest, self._store._files)
        self.provenance = prov

    def to_parquet(self, path, *, overwrite: bool = False, progress=None) -> Dataset:
        """Write the dataset to a Parquet dataset directory; return the dataset backed by it.

        The write is atomic: an exception or a kill leaves the previous
        dataset at ``path`` (or nothing, when there was none).
        """
        path = Path(path)
        _write(path, iter(self), self.provenance, overwrite=overwrite, progress=progress, total=len(self))
        return open_dataset(path)

    def __repr__(self) -> str:
        where = f" at '{self.path}'" if self.path is not None else " in memory"
        return f"<Dataset of {len(self)} frames{where}, engine={self.provenance.get('engine')!r}>"


def open_dataset(path) -> Dataset:
    """Open a Parquet dataset directory written by contactnet (no frame is read).

    Raises
    ------
    SchemaVersionError
        When the dataset was written with a newer schema version.
    """
    path = Path(path)
    manifest, prov = _read_manifest(path)
    return Dataset._from_store(_ParquetStore(path, manifest), prov)


# ------------------------------------------------------------- write paths
def _stream_parts(directory: Path, snapshots, records: list, written: list, progress=None, total=None):
    from .._progress import progress_bar

    writer = None
    seen = {r["frame"] for r in records}
    try:
        for snap in progress_bar(snapshots, progress=progress, total=total, desc="writing frames", unit="frame"):
            if not isinstance(snap, Snapshot):
                raise TypeError(f"Datasets hold Snapshots. Got {type(snap).__name__} instead.")
            if snap.frame in seen:
                raise ValidationError(
                    f"Frame id {snap.frame} appears twice. Frame ids must be unique within a dataset.",
                    problem="duplicate_frames", rows=[snap.frame], count=1,
                )
            seen.add(snap.frame)
            pt, ct = snap.to_arrow()
            if writer is not None and (pt.schema.names != writer.p_schema.names or ct.schema.names != writer.c_schema.names):
                writer.close()
                writer = None
            if writer is None:
                writer = _PartWriter(directory, pt.schema, ct.schema)
                written.extend(writer.paths)
            rg = writer.write(pt, ct)
            rec = _frame_record(snap)
            rec[_PART_COL], rec[_RG_COL] = writer.name, rg
            records.append(rec)
    finally:
        if writer is not None:
            writer.close()


def _gc(directory: Path, keep_parts: set) -> None:
    for f in directory.iterdir():
        name = f.name
        if name.startswith("part-") and name.split(".")[0] not in keep_parts:
            f.unlink(missing_ok=True)
        elif name.startswith(f".{MANIFEST}.tmp-"):
            f.unlink(missing_ok=True)


def _write(path: Path, snapshots, provenance: dict, *, overwrite: bool, progress=None, total=None) -> None:
    if path.exists():
        if not path.is_dir():
            raise ContactnetError(f"Cannot write a dataset to '{path}': it exists and is not a directory.")
        is_dataset = (path / MANIFEST).is_file()
        if is_dataset and not overwrite:
            raise ContactnetError(f"A dataset already exists at '{path}'. Pass overwrite=True to replace it.")
        if not is_dataset and any(path.iterdir()):
            raise ContactnetError(f"Cannot write a dataset to '{path}': it is a non-empty directory that is not a contactnet dataset.")
        if is_dataset:
            records: list = []
            written: list = []
            try:
                _stream_parts(path, snapshots, records, written, progress, total)
                _write_manifest(path, records, provenance)
            except BaseException:
                for f in written:
                    Path(f).unlink(missing_ok=True)
                raise
            _gc(path, {r[_PART_COL] for r in records})
            return
        path.rmdir()
    tmp = path.parent / f".{path.name}.tmp-{uuid.uuid4().hex}"
    tmp.mkdir(parents=True)
    try:
        records = []
        _stream_parts(tmp, snapshots, records, [], progress, total)
        _write_manifest(tmp, records, provenance)
        os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _append(path: Path, snap: Snapshot, provenance: dict) -> None:
    manifest, _ = _read_manifest(path)
    records = [{k: (None if (isinstance(v, float) and np.isnan(v)) else v) for k, v in r.items()}
               for r in manifest.to_dict("records")]
    written: list = []
    try:
        _stream_parts(path, [snap], records, written)
        provenance = dict(provenance)
        provenance["modified"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        _write_manifest(path, records, provenance)
    except BaseException:
        for f in written:
            Path(f).unlink(missing_ok=True)
        raise

