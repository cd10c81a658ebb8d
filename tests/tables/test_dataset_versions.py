"""Store layouts: row groups of several frames (schema version 2) and datasets written in version 1.

Every frame read back is compared with the snapshot it was written from: read
again directly from the engine's dump, or rebuilt by the fixture's own
exact-arithmetic generator (tests/data/make_dataset_v1.py).
"""

import importlib.util
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import contactnet as cn
from contactnet.cli import main
from contactnet.errors import DatasetIntegrityError
from contactnet.tables import FRAMES, SCHEMA_VERSION, _dataset

DATA = Path(__file__).resolve().parents[1] / "data"
DUMP_SAMPLES = [
    n for n in cn.datasets.names() if n.split("-")[0] in ("lammps", "liggghts", "yade")
]


def _v1_snapshots():
    spec = importlib.util.spec_from_file_location("make_dataset_v1", DATA / "make_dataset_v1.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.snapshots()


@pytest.fixture
def v1_path(tmp_path):
    path = tmp_path / "v1"
    shutil.copytree(DATA / "dataset-v1", path)
    return path


def _manifest(path):
    t = pq.read_table(path / "frames.parquet")
    return t, json.loads(t.schema.metadata[b"contactnet"])


def _assert_same_frames(ds, snaps):
    assert len(ds) == len(snaps)
    assert ds.frames.tolist() == [s.frame for s in snaps]
    for got, want in zip(ds, snaps, strict=True):
        assert got.equals(want), got.frame
    # the box, dimension, source and time of every frame (an absent optional value is None in
    # memory and NaN on disk: compared as floats)
    floats = dict.fromkeys(FRAMES.optional, float)
    pd.testing.assert_frame_equal(
        ds.frames_table().astype(floats),
        cn.Dataset(snaps).frames_table().astype(floats),
        check_dtype=False,
    )


# ------------------------------------------------------------------ version 1
def test_version_1_fixture_is_what_main_wrote():
    # the fixture is version 1, one row group per frame, with part records
    t, meta = _manifest(DATA / "dataset-v1")
    assert meta["schema_version"] == 1 and SCHEMA_VERSION == 2
    assert "_contacts_offset" not in t.column_names and len(meta["parts"]) == 6
    per_part = t.to_pandas().groupby("_part")["frame"].apply(list)
    for name in meta["parts"]:
        pf = pq.ParquetFile(DATA / "dataset-v1" / name)
        frames = per_part[name.split(".")[0]]
        assert pf.num_row_groups == len(frames)
        for rg, fr in enumerate(frames):
            assert set(pf.read_row_group(rg).column("frame").to_pylist()) <= {fr}


def test_version_1_dataset_reads_every_frame_and_validates(v1_path):
    snaps = _v1_snapshots()
    ds = cn.open(v1_path)
    _assert_same_frames(ds, snaps)
    ds.validate()
    # frames in any order and slices
    order = [3, 0, 4, 1, 2, 0]
    for got, k in zip(ds.take(order), order, strict=True):
        assert got.equals(snaps[k])
    assert [s.frame for s in ds[1:4]] == [100, 200, 300]


def test_version_1_row_group_pointer_at_another_frame_is_refused(v1_path):
    t, _ = _manifest(v1_path)
    rg = t.column("_row_group").to_pylist()
    assert rg[:2] == [0, 1]  # frames 0 and 100 are row groups 0 and 1 of one part
    t = t.set_column(
        t.column_names.index("_row_group"),
        "_row_group",
        pa.array([1, 0, *rg[2:]], type=t.schema.field("_row_group").type),
    )
    pq.write_table(t, v1_path / "frames.parquet")
    ds = cn.open(v1_path)
    assert ds[2].equals(_v1_snapshots()[2])
    with pytest.raises(DatasetIntegrityError, match=r"frame 0.*hold frame 100"):
        ds[0]


def test_appending_to_a_version_1_dataset_makes_it_version_2_and_keeps_every_frame(v1_path):
    snaps = _v1_snapshots()
    extra = snaps[0].particles.assign(frame=900)
    new = cn.Snapshot(extra, snaps[0].contacts.assign(frame=900), snaps[0].box, frame=900)
    cn.open(v1_path).append(new)
    _, meta = _manifest(v1_path)
    assert meta["schema_version"] == SCHEMA_VERSION
    ds = cn.open(v1_path).validate()
    _assert_same_frames(ds, [*snaps, new])


# ------------------------------------------------------------------ version 2
@pytest.mark.parametrize("name", DUMP_SAMPLES)
@pytest.mark.parametrize("caps", [(None, None), (None, 2), (1, None)])
def test_ingested_samples_read_back_equal_to_the_dumps(tmp_path, monkeypatch, name, caps):
    rows, frames = caps
    if rows is not None:
        monkeypatch.setattr(_dataset, "_RG_ROWS", rows)  # every frame its own row group
    if frames is not None:
        monkeypatch.setattr(_dataset, "_RG_FRAMES", frames)
    path, opts = cn.datasets.path(name), cn.datasets.options(name)
    ds = cn.Dataset.from_snapshots(cn.iter_read(path, **opts), path=tmp_path / "ds")
    direct = list(cn.iter_read(path, **opts))
    _assert_same_frames(ds, direct)
    # the stored bytes (validate() would also re-check frames whose wall contacts' normals
    # point at virtual walls, which Snapshot.validate refuses)
    assert ds._store.verify_files() > 0
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    per_rg = manifest.groupby(["_part", "_row_group"]).size()
    assert per_rg.max() <= (frames or _dataset._RG_FRAMES)
    if rows == 1:
        assert (per_rg == 1).all()
    # reversed order: every frame needs another row group than the one read last
    for got, want in zip(ds.take(range(len(ds) - 1, -1, -1)), direct[::-1], strict=True):
        assert got.equals(want)


def test_ingest_cli_writes_several_frames_per_row_group_read_back_equal(tmp_path):
    name = "lammps-settle-3d"
    opts = cn.datasets.options(name)
    argv = ["ingest", str(cn.datasets.path(name)), "--particles", str(opts["particles"])]
    argv += ["--input-script", str(opts["input_script"]), "-o", str(tmp_path / "ds")]
    assert main([*argv, "--no-progress"]) == 0
    ds = cn.open(tmp_path / "ds")
    _assert_same_frames(ds, list(cn.iter_read(cn.datasets.path(name), **opts)))
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    assert len(ds) == 5 and manifest["_row_group"].tolist() == [0] * 5
    # each frame's recorded row range is exactly its rows
    for kind in ("particles", "contacts"):
        (f,) = (tmp_path / "ds").glob(f"*.{kind}.parquet")
        frame = pq.read_table(f, columns=["frame"]).column("frame").to_numpy()
        off, n = manifest[f"_{kind}_offset"], manifest[f"_{kind}_rows"]
        for fr, a, b in zip(manifest["frame"], off, off + n, strict=True):
            assert (frame[a:b] == fr).all() and not (np.delete(frame, np.s_[a:b]) == fr).any()


def _varied(n_frames, seed=3):
    """Frames of varying sizes and boxes, some without contacts or forces, radii repeated in the first half."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.4, 0.6, 60)
    out = []
    for f in range(n_frames):
        n = 50 + (f * 7) % 11
        p = pd.DataFrame(
            {
                "id": np.arange(1, n + 1),
                "x": rng.uniform(0, 20, n),
                "y": rng.uniform(0, 20, n),
                "radius": radius[:n] if f < n_frames // 2 else rng.uniform(0.4, 0.6, n),
            }
        )
        m = 0 if f % 6 == 5 else n - 1 - f % 4
        c = pd.DataFrame(
            {
                "i": np.arange(1, m + 1),
                "j": np.arange(2, m + 2),
                "fn": rng.exponential(1.0, m) if f % 4 else np.full(m, np.nan),
                "ft": rng.exponential(0.2, m) if f % 4 else np.full(m, np.nan),
            }
        )
        # the box changes every third frame (and its periodicity every fifth)
        box = cn.Box([0, 0], [20 + 0.5 * (f // 3), 20], [f % 5 == 0, False])
        out.append(cn.Snapshot.from_pandas(p, c, box, frame=f * 5))
    return out


@pytest.mark.parametrize("rows", [1, 170, 1000, 1 << 17])
def test_frame_ranges_read_back_in_any_order(tmp_path, monkeypatch, rows):
    monkeypatch.setattr(_dataset, "_RG_ROWS", rows)
    snaps = _varied(40)
    ds = cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "ds")
    _assert_same_frames(ds, snaps)
    perm = np.random.default_rng(rows).permutation(len(snaps))
    for got, k in zip(ds.take(perm), perm, strict=True):
        assert got.equals(snaps[k])
    for a, b in ((0, 7), (13, 29), (35, 40)):
        assert all(g.equals(w) for g, w in zip(ds[a:b], snaps[a:b], strict=True))
    assert ds.frame(95).equals(snaps[19])
    ds.validate()
    # the radius column is dictionary-encoded when the first row group has at most a quarter
    # of its radii distinct (repeated across its frames); later frames with other radii are
    # still read back exactly (above)
    (f,) = (tmp_path / "ds").glob("*.particles.parquet")
    md = pq.ParquetFile(f).metadata
    col = md.row_group(0).column(md.schema.names.index("radius"))
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    first = [s for s, rg in zip(snaps, manifest["_row_group"], strict=True) if rg == 0]
    radii = np.concatenate([s.particles["radius"].to_numpy() for s in first])
    assert ("RLE_DICTIONARY" in col.encodings) == (4 * len(np.unique(radii)) <= len(radii))
    if rows == 1000:
        assert "RLE_DICTIONARY" in col.encodings  # the case is exercised


def test_a_column_is_lz4_only_where_it_is_at_most_4_percent_larger_than_zstd(tmp_path):
    # full-precision positions (LZ4 about as small as zstd), and forces as an engine writes them
    # to text (six significant digits, %g), 30 % of them changing from frame to frame over 40
    # frames (too many distinct values for a dictionary): zstd is much smaller there
    rng = np.random.default_rng(11)

    def text(v):
        return np.array([float(f"{x:g}") for x in v])

    forces = text(rng.exponential(1.0, 399))
    snaps = []
    for f in range(40):
        changed = rng.random(399) < 0.3
        forces[changed] = text(rng.exponential(1.0, changed.sum()))
        n = 400
        p = pd.DataFrame(
            {
                "id": np.arange(1, n + 1),
                "x": rng.uniform(0, 20, n),
                "y": rng.uniform(0, 20, n),
                "radius": rng.uniform(0.4, 0.6, n),
            }
        )
        c = pd.DataFrame(
            {
                "i": np.arange(1, n),
                "j": np.arange(2, n + 1),
                "fn": forces.copy(),
                "ft": 0.1 * forces,
            }
        )
        snaps.append(cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [20, 20]), frame=f))
    cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "ds")
    codecs = {}
    for f in (tmp_path / "ds").glob("part-*.parquet"):
        pf = pq.ParquetFile(f)
        md = pf.metadata.row_group(0)
        first = pf.read_row_group(0)
        # the same rows by plain pyarrow with the file's encodings, statistics and checksums,
        # once with each codec
        enc = {}
        for k in range(md.num_columns):
            col = md.column(k)
            if "RLE_DICTIONARY" not in col.encodings:
                enc[col.path_in_schema] = next(
                    e
                    for e in ("BYTE_STREAM_SPLIT", "DELTA_BINARY_PACKED", "RLE")
                    if e in col.encodings
                )
        sizes = {}
        for codec in ("zstd", "lz4"):
            out = tmp_path / f"{f.name}.{codec}"
            pq.write_table(
                first,
                out,
                row_group_size=first.num_rows,
                compression=codec,
                compression_level=3 if codec == "zstd" else None,
                use_dictionary=[c for c in first.column_names if c not in enc],
                column_encoding=enc,
                write_statistics=["frame"],
                write_page_checksum=True,
            )
            m = pq.ParquetFile(out).metadata.row_group(0)
            sizes[codec] = {
                m.column(k).path_in_schema: m.column(k).total_compressed_size
                for k in range(m.num_columns)
            }
        for k in range(md.num_columns):
            col = md.column(k)
            name, zstd, lz4 = col.path_in_schema, sizes["zstd"], sizes["lz4"]
            codecs[name] = col.compression
            assert col.compression == ("LZ4" if lz4[name] <= 1.04 * zstd[name] else "ZSTD"), name
            assert col.total_compressed_size == (zstd if col.compression == "ZSTD" else lz4)[name]
    assert codecs["x"] == "LZ4" and codecs["fn"] == "ZSTD"  # both cases are exercised
    for got, want in zip(cn.open(tmp_path / "ds"), snaps, strict=True):
        assert got.equals(want)


def test_part_files_align_row_groups_of_both_kinds(tmp_path, monkeypatch):
    monkeypatch.setattr(_dataset, "_RG_ROWS", 300)
    ds = cn.Dataset.from_snapshots(iter(_varied(30)), path=tmp_path / "ds")
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    files = {
        k: pq.ParquetFile(next((tmp_path / "ds").glob(f"*.{k}.parquet")))
        for k in ("particles", "contacts")
    }
    n_rg = {k: f.num_row_groups for k, f in files.items()}
    assert n_rg["particles"] == n_rg["contacts"] == manifest["_row_group"].nunique() > 3
    for k, f in files.items():
        sizes = [f.metadata.row_group(r).num_rows for r in range(f.num_row_groups)]
        got = manifest.groupby("_row_group")[f"_{k}_rows"].sum().tolist()
        assert got == sizes
    assert len(ds) == 30


def test_editing_a_frame_read_from_disk_changes_no_other_frame(tmp_path):
    snaps = _varied(12)
    ds = cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "ds")
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    assert manifest["_row_group"].tolist()[:2] == [0, 0]  # frames 0 and 1 share a row group
    a = ds[1]
    a.particles.loc[0, "x"] = 999.0
    a.particles["y"] *= 2
    a.contacts.loc[:, "fn"] = -1.0
    for k in (0, 1, 2):  # the row group read last is kept: re-reads must not see the edits
        assert ds[k].equals(snaps[k])
    assert a.particles.loc[0, "x"] == 999.0


def test_to_arrow_stores_nan_forces_as_nulls_and_reads_them_back_as_nan():
    snaps = _varied(5)
    no_forces = snaps[4]  # f % 4 == 0: fn and ft NaN in every row
    assert no_forces.contacts["fn"].isna().all() and len(no_forces.contacts)
    pt, ct = no_forces.to_arrow()
    assert ct.column("fn").null_count == ct.num_rows == len(no_forces.contacts)
    assert pt.column("x").null_count == 0
    assert ct.schema.equals(
        cn.tables.CONTACTS.schema(
            [c for c in no_forces.contacts if c in cn.tables.CONTACTS.optional]
        )
    )
    back = cn.Snapshot.from_arrow(no_forces.frame_row(), pt, ct)
    assert back.equals(no_forces)
    # the same as pyarrow's own conversion, column by column
    ref = pa.Table.from_pandas(
        no_forces.contacts[ct.schema.names], schema=ct.schema, preserve_index=False
    )
    assert ct.equals(ref)


def test_a_dataset_pickled_after_reading_carries_no_row_groups_and_reads_the_same(tmp_path):
    import pickle

    snaps = _varied(30)
    ds = cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "ds")
    assert ds[3].equals(snaps[3])  # a row group decoded and files opened
    blob = pickle.dumps(ds)
    # the manifest only, as a dataset just opened (the row group read is 30 frames' rows)
    assert len(blob) == len(pickle.dumps(cn.open(tmp_path / "ds")))
    assert len(blob) < sum(s.particles.memory_usage().sum() for s in snaps)
    _assert_same_frames(pickle.loads(blob), snaps)
