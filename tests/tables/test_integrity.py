"""A damaged dataset is refused with a named error naming the file (and frame), never read wrong."""

import json
import shutil

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import contactnet as cn
from contactnet.errors import (
    ContactnetError,
    DatasetIntegrityError,
    MissingPartError,
    SchemaVersionError,
)
from contactnet.tables import _dataset


def _snap(f, n=40):
    rng = np.random.default_rng(f)
    p = pd.DataFrame(
        {
            "id": np.arange(1, n + 1),
            "x": rng.uniform(0, 10, n),
            "y": rng.uniform(0, 10, n),
            "radius": np.full(n, 0.5),
        }
    )
    c = pd.DataFrame(
        {
            "i": np.arange(1, n),
            "j": np.arange(2, n + 1),
            "fn": rng.uniform(0, 1, n - 1),
            "ft": rng.uniform(0, 1, n - 1),
        }
    )
    return cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [10, 10]), frame=10 * f)


@pytest.fixture
def ds_path(tmp_path):
    path = tmp_path / "d"
    cn.Dataset([_snap(f) for f in range(3)]).to_parquet(path)
    return path


def _part(path, kind):
    (f,) = [p for p in path.iterdir() if p.name.endswith(f".{kind}.parquet")]
    return f


def _meta(path):
    t = pq.read_table(path / "frames.parquet")
    return t, json.loads(t.schema.metadata[b"contactnet"])


def _put_meta(path, table, meta):
    pq.write_table(
        table.replace_schema_metadata({b"contactnet": json.dumps(meta).encode()}),
        path / "frames.parquet",
    )


def _rerecord(path, f):
    """Record the current size and hashes of part ``f`` (as if it had been written so)."""
    t, meta = _meta(path)
    meta["parts"][f.name] = _dataset._file_record(f)
    _put_meta(path, t, meta)


def test_clean_dataset_validates_and_reads_back(ds_path):
    ds = cn.open(ds_path).validate()
    assert all(a.equals(b) for a, b in zip([_snap(f) for f in range(3)], ds))
    _, meta = _meta(ds_path)
    assert set(meta["parts"]) == {
        _part(ds_path, "particles").name,
        _part(ds_path, "contacts").name,
    }


def _flip_in_data(f, rg=1, col=6):
    """Flip one byte in the middle of a data page: column ``col`` (fn) of row group ``rg``."""
    md = pq.ParquetFile(f).metadata.row_group(rg).column(col)
    off = md.data_page_offset + md.total_compressed_size // 2
    b = bytearray(f.read_bytes())
    b[off] ^= 0x5A
    f.write_bytes(bytes(b))


@pytest.fixture
def ds_path_2rg(tmp_path, monkeypatch):
    """Frames 0, 10 in row group 0 and 20, 30 in row group 1 (at most two frames a row group)."""
    monkeypatch.setattr(_dataset, "_RG_FRAMES", 2)
    path = tmp_path / "d2"
    cn.Dataset([_snap(f) for f in range(4)]).to_parquet(path)
    rgs = pq.read_table(path / "frames.parquet").column("_row_group").to_pylist()
    assert rgs == [0, 0, 1, 1]
    return path


@pytest.mark.parametrize("rg", [0, 1])
def test_flipped_byte_in_a_page_is_an_error_on_read_and_in_validate(ds_path_2rg, rg):
    f = _part(ds_path_2rg, "contacts")
    _flip_in_data(f, rg=rg)
    ds = cn.open(ds_path_2rg)  # same size: opening succeeds
    damaged = [2 * rg, 2 * rg + 1]
    for k in range(4):
        if k in damaged:
            with pytest.raises(DatasetIntegrityError, match=f"frame {10 * k}") as e:
                ds[k]
            assert e.value.path == str(f) and e.value.frame == 10 * k
        else:
            assert ds[k].equals(_snap(k))  # frames of the other row group still read
    with pytest.raises(DatasetIntegrityError, match="SHA-256") as e:
        cn.open(ds_path_2rg).validate()
    assert e.value.path == str(f)


@pytest.mark.parametrize("rg", [0, 1])
def test_flipped_byte_in_a_page_is_an_error_in_the_whole_table(ds_path_2rg, rg):
    f = _part(ds_path_2rg, "contacts")
    _flip_in_data(f, rg=rg)
    ds = cn.open(ds_path_2rg)
    with pytest.raises(DatasetIntegrityError, match=f"frame {20 * rg}: row group {rg}") as e:
        ds.contacts_table()
    assert e.value.path == str(f) and e.value.frame == 20 * rg
    # another column of the row group, and the particles, are read; fn is damaged in both
    want = [_snap(k) for k in range(4)]
    got = ds.contacts_table(["ft"])
    assert got["ft"].tolist() == [v for s in want for v in s.contacts["ft"]]
    assert got["frame"].tolist() == [s.frame for s in want for _ in range(s.n_contacts)]
    assert ds.particles_table(["x"])["x"].tolist() == [v for s in want for v in s.particles["x"]]
    with pytest.raises(DatasetIntegrityError, match=f"row group {rg}"):
        ds.contacts_table(["fn"])


def test_flipped_byte_anywhere_is_never_read_as_other_values(ds_path):
    # bytes of the contacts part flipped one at a time (a sample of the pages, more densely the
    # footer, where a changed offset once returned another frame's rows): an error, or exactly
    # the values written
    f = _part(ds_path, "contacts")
    orig = f.read_bytes()
    footer = len(orig) - 8 - pq.ParquetFile(f).metadata.serialized_size
    want = [_snap(k).contacts for k in range(3)]
    outcomes = {"error": 0, "same": 0}
    for off in [*range(0, footer, 97), *range(footer, len(orig), 23)]:
        b = bytearray(orig)
        b[off] ^= 0xA5
        f.write_bytes(bytes(b))
        try:
            got = [s.contacts for s in cn.open(ds_path)]
        except ContactnetError:
            outcomes["error"] += 1
            continue
        assert all(a.equals(g) for a, g in zip(want, got)), f"byte {off} altered values silently"
        outcomes["same"] += 1
        with pytest.raises(DatasetIntegrityError):
            cn.open(ds_path).validate()
    assert outcomes["error"] > outcomes["same"]


def test_truncated_part_is_refused_on_open(ds_path):
    f = _part(ds_path, "particles")
    f.write_bytes(f.read_bytes()[:-100])
    with pytest.raises(DatasetIntegrityError, match="truncated") as e:
        cn.open(ds_path)
    assert e.value.path == str(f)


def test_deleted_part_is_refused_on_open(ds_path):
    f = _part(ds_path, "contacts")
    f.unlink()
    with pytest.raises(MissingPartError, match="missing") as e:
        cn.open(ds_path)
    assert isinstance(e.value, FileNotFoundError) and e.value.path == str(f) and e.value.frame == 0


def test_empty_or_garbage_manifest_is_refused(ds_path):
    m = ds_path / "frames.parquet"
    m.write_bytes(b"")
    with pytest.raises(DatasetIntegrityError, match=r"frames\.parquet") as e:
        cn.open(ds_path)
    assert e.value.path == str(m)
    m.write_bytes(b"PAR1 not really PAR1")
    with pytest.raises(DatasetIntegrityError, match="damaged"):
        cn.open(ds_path)


@pytest.mark.parametrize("col", ["_row_group", "_contacts_offset", "_particles_rows"])
def test_manifest_lacking_columns_is_refused(ds_path, col):
    t, meta = _meta(ds_path)
    _put_meta(ds_path, t.drop([col]), meta)
    with pytest.raises(DatasetIntegrityError, match=col):
        cn.open(ds_path)


@pytest.mark.parametrize("drop", [("contacts", "fn"), ("contacts", "j"), ("particles", "radius")])
def test_part_lacking_a_required_column_is_refused(ds_path, drop):
    kind, col = drop
    f = _part(ds_path, kind)
    pf = pq.ParquetFile(f)
    with pq.ParquetWriter(
        f.with_suffix(".new"), pf.schema_arrow.remove(pf.schema_arrow.get_field_index(col))
    ) as w:
        for k in range(pf.num_row_groups):
            w.write_table(pf.read_row_group(k).drop([col]))
    f.with_suffix(".new").replace(f)
    _rerecord(ds_path, f)
    ds = cn.open(ds_path)
    with pytest.raises(
        DatasetIntegrityError, match=rf"lacks the required {kind} columns \['{col}'\]"
    ) as e:
        ds[0]
    assert e.value.path == str(f)


def _set_columns(path, **cols):
    t, meta = _meta(path)
    for name, values in cols.items():
        i = t.column_names.index(name)
        t = t.set_column(i, name, pa.array(values, type=t.schema.field(name).type))
    _put_meta(path, t, meta)


def test_row_group_pointer_at_another_frame_is_refused(ds_path_2rg):
    # frame 0 pointed at the row group (and so the rows) of frame 20
    _set_columns(ds_path_2rg, _row_group=[1, 0, 1, 1])
    ds = cn.open(ds_path_2rg)
    assert ds[2].equals(_snap(2))
    with pytest.raises(DatasetIntegrityError, match=r"frame 0.*hold frame 20"):
        ds[0]
    # a pointer past the end
    _set_columns(ds_path_2rg, _row_group=[0, 0, 1, 7])
    with pytest.raises(DatasetIntegrityError, match="no row group 7"):
        cn.open(ds_path_2rg)[3]


@pytest.mark.parametrize(
    "rows, match",
    [
        ({"_contacts_offset": [39, 0, 0, 39]}, r"frame 0.*hold frame 10"),  # swapped ranges
        ({"_contacts_rows": [38, 39, 39, 39]}, "outside the rows 0 to 38"),  # cut short
        ({"_contacts_rows": [40, 39, 39, 39]}, "hold frame"),  # into the next frame
        ({"_particles_offset": [0, 41, 0, 40]}, "has 80 rows, not the rows 41 to 81"),
        ({"_contacts_rows": [-1, 39, 39, 39], "_contacts_offset": [0, 39, 0, 39]}, "hold frame 0"),
    ],
)
def test_row_range_pointing_at_other_rows_is_refused(ds_path_2rg, rows, match):
    # each frame has 40 particles and 39 contacts; frames 0 and 10 share row group 0
    t, _ = _meta(ds_path_2rg)
    assert t.column("_contacts_offset").to_pylist() == [0, 39, 0, 39]
    assert t.column("_particles_rows").to_pylist() == [40] * 4
    _set_columns(ds_path_2rg, **rows)
    ds = cn.open(ds_path_2rg)
    with pytest.raises(DatasetIntegrityError, match=match) as e:
        [ds[k] for k in range(4)]
    assert e.value.frame in (0, 10)
    assert ds[2].equals(_snap(2)) and ds[3].equals(_snap(3))


@pytest.mark.parametrize("version", [0, -7, None, "1", "abc", 1.5, True])
def test_bad_schema_versions_are_refused_with_how_to_reingest(ds_path, version):
    t, meta = _meta(ds_path)
    if version is None:
        del meta["schema_version"]
    else:
        meta["schema_version"] = version
    _put_meta(ds_path, t, meta)
    with pytest.raises(SchemaVersionError, match="contactnet ingest") as e:
        cn.open(ds_path)
    assert "frames.parquet" in str(e.value) or str(ds_path) in str(e.value)


def test_dataset_without_recorded_parts_stays_readable(ds_path, caplog):
    # written before part sizes and hashes were recorded
    t, meta = _meta(ds_path)
    del meta["parts"]
    _put_meta(ds_path, t, meta)
    ds = cn.open(ds_path)
    assert all(a.equals(b) for a, b in zip([_snap(f) for f in range(3)], ds))
    ds.validate()
    assert "records no part hashes" in caplog.text
    ds.append(_snap(5))  # appending keeps it a dataset without records, still readable
    assert cn.open(ds_path).frames.tolist() == [0, 10, 20, 50]


def test_bundled_datasets_still_open():
    ds = cn.datasets.load("lattice-2d")
    assert len(ds) == 3


def test_append_records_the_new_parts(ds_path):
    ds = cn.open(ds_path)
    ds.append(_snap(7))
    ds = cn.open(ds_path).validate()
    assert ds.frames.tolist() == [0, 10, 20, 70]
    _, meta = _meta(ds_path)
    assert len(meta["parts"]) == 4


def test_copy_of_a_dataset_validates(ds_path, tmp_path):
    shutil.copytree(ds_path, tmp_path / "copy")
    assert len(cn.open(tmp_path / "copy").validate()) == 3
