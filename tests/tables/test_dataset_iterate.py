"""Iterating a disk-backed dataset gives the Snapshots that reading each frame alone gives.

``for snap in ds`` checks the row ranges of a whole row group at once and
slices its frames without the per-frame checks of ``ds[k]`` (both in
``tables/_dataset.py``). Each test compares every table
(``pandas.testing.assert_frame_equal``: values, dtypes, index, column order)
and every attribute of each iterated frame with ``ds[k]`` read on a freshly
opened dataset, and with the snapshot the frame was written from.
"""

import itertools
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import contactnet as cn
from contactnet.errors import DatasetIntegrityError
from contactnet.tables import _dataset

DATA = Path(__file__).resolve().parents[1] / "data"


def _frames(n_frames, seed=5):
    """Frames of different sizes (some without contacts, one without particles, one large), boxes, times.

    Velocities in frames 8 to 13 only: other columns, so those frames go to
    a part file of their own, and the dataset has several parts.
    """
    rng = np.random.default_rng(seed)
    out = []
    for f in range(n_frames):
        # frames 20, 21 are larger than the row-group cap of the fixture below: 21 is a row group
        # of its own (a row group closes after the frame that fills it)
        n = 0 if f == 4 else 250 if f in (20, 21) else 20 + (f * 13) % 37
        p = pd.DataFrame(
            {
                "id": np.arange(1, n + 1) * 2,
                "x": rng.uniform(0, 20, n),
                "y": rng.uniform(0, 20, n),
                "radius": rng.uniform(0.4, 0.6, n),
            }
        )
        if 8 <= f < 14:
            p["vx"] = rng.normal(size=n)
            p["vy"] = rng.normal(size=n)
        # no contacts in some frames; frame 14 is the first of its part file
        m = 0 if n == 0 or f % 7 == 3 or f == 14 else n - 1 - f % 5
        c = pd.DataFrame(
            {
                "i": 2 * np.arange(1, m + 1),
                "j": 2 * np.arange(2, m + 2),
                "fn": rng.exponential(1.0, m) if f % 4 else np.full(m, np.nan),
                "ft": rng.exponential(0.2, m),
            }
        )
        # the box changes every third frame, its periodicity every fifth, a tilt in some
        tilt = [0.25 * (f // 3)] if f % 9 == 2 else None
        box = cn.Box([0, 0], [20 + 0.5 * (f // 3), 20], [f % 5 == 0, False], tilt=tilt)
        time = None if f % 3 == 1 else 0.01 * f
        out.append(
            cn.Snapshot.from_pandas(p, c, box, frame=100 + 3 * f, time=time, source=f"run {f % 2}")
        )
    return out


def _assert_same(got, want):
    assert got.frame == want.frame
    assert got.time == want.time
    assert got.source == want.source
    assert got.box == want.box
    assert type(got.time) is type(want.time)
    for a, b in ((got.particles, want.particles), (got.contacts, want.contacts)):
        pd.testing.assert_frame_equal(a, b, check_exact=True)
        assert isinstance(a.index, pd.RangeIndex) and a.index.equals(pd.RangeIndex(len(b)))


def _singles(path, positions):
    """Each frame read alone (``ds[k]``) from a dataset opened for it: no row group kept."""
    return [cn.open(path)[k] for k in positions]


def _count_gets(monkeypatch):
    calls = []
    get = _dataset._ParquetStore.get

    def counting(self, k):
        calls.append(k)
        return get(self, k)

    monkeypatch.setattr(_dataset._ParquetStore, "get", counting)
    return calls


@pytest.fixture
def multi(tmp_path, monkeypatch):
    """A dataset of 30 frames in three parts, 1 to 8 frames a row group."""
    monkeypatch.setattr(_dataset, "_RG_ROWS", 200)
    snaps = _frames(30)
    cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "ds")
    monkeypatch.undo()
    manifest = pq.read_table(tmp_path / "ds" / "frames.parquet").to_pandas()
    per_group = manifest.groupby(["_part", "_row_group"], sort=False).size()
    assert manifest["_part"].nunique() == 3  # velocities in the middle frames: three parts
    assert per_group.min() == 1 and per_group.max() >= 4
    return tmp_path / "ds", snaps


def test_iterating_gives_each_frame_as_read_alone(multi, monkeypatch):
    path, snaps = multi
    singles = _singles(path, range(len(snaps)))
    calls = _count_gets(monkeypatch)
    ds = cn.open(path)
    got = list(ds)
    assert calls == []  # every row group went through the checks at once, none frame by frame
    assert len(got) == len(snaps)
    for g, s, w in zip(got, singles, snaps, strict=True):
        _assert_same(g, s)
        _assert_same(g, w)
    # a second pass over the same dataset (its layout and last row group kept) gives the same
    for g, w in zip(ds, snaps, strict=True):
        _assert_same(g, w)


def test_iterated_frames_share_a_box_only_when_the_boxes_are_equal(multi):
    path, snaps = multi
    got = list(cn.open(path))
    for a, b, sa, sb in zip(got, got[1:], snaps, snaps[1:]):
        assert (a.box is b.box) <= (sa.box == sb.box)
        if sa.box == sb.box:
            assert a.box is b.box  # built once for a run of equal boxes


def test_editing_an_iterated_frame_changes_no_other(multi):
    path, snaps = multi
    ds = cn.open(path)
    it = iter(ds)
    first, second = next(it), next(it)
    first.particles.loc[0, "x"] = -1.0
    first.contacts["fn"] = 7.0
    rest = list(it)
    _assert_same(second, snaps[1])
    for g, w in zip(rest, snaps[2:], strict=True):
        _assert_same(g, w)
    _assert_same(ds[0], snaps[0])


def test_frames_and_whole_tables_can_be_edited_and_edits_reach_no_later_read(multi, tmp_path):
    # pyarrow's zero-copy arrays are read-only, and pandas refuses `.loc` edits of them once no
    # other view is alive (it did for a frame read alone, and for the bundled samples)
    import gc

    path, snaps = multi
    snap = cn.open(path)[17]  # its dataset, and the row group it kept, are gone
    gc.collect()
    snap.particles.loc[0, "x"] = -1.0
    snap.contacts.loc[snap.contacts.index[:3], "fn"] = 0.0
    assert snap.particles["x"].iloc[0] == -1.0 and (snap.contacts["fn"].iloc[:3] == 0).all()
    _assert_same(cn.open(path)[17], snaps[17])
    # a frame that is a whole row group, the store keeping that row group: a read after the edit
    # gives the frame as written
    shutil.copytree(DATA / "dataset-v1", tmp_path / "v1")
    v1 = cn.open(tmp_path / "v1")
    want = list(cn.open(tmp_path / "v1"))
    first = v1[0]
    first.contacts.loc[0, "fn"] = -3.0
    _assert_same(v1[0], want[0])
    ds = cn.open(path)
    for kind in ("particles", "contacts"):
        table = getattr(ds, f"{kind}_table")()
        col = "x" if kind == "particles" else "ft"
        table.loc[table.index[:5], col] = 99.0
        assert (table[col].iloc[:5] == 99.0).all()
        _assert_table(getattr(ds, f"{kind}_table")(), _concat(snaps, kind))
        for g, w in zip(ds, snaps, strict=True):
            _assert_same(g, w)


def test_subsets_and_take_iterate_as_frames_read_alone(multi, monkeypatch):
    path, snaps = multi
    ds = cn.open(path)
    perm = np.random.default_rng(2).permutation(len(snaps))
    cases = {
        "slice": list(range(5, 23)),
        "step": list(range(0, 30, 4)),
        "permutation": perm.tolist(),
        "repeats": [3, 3, 4, 2, 2, 2],
        "one": [17],
        "empty alone": [14, 4, 3, 24],  # no rows of a kind, at a row group's start and inside
    }
    for name, ks in cases.items():
        sub = ds[5:23] if name == "slice" else ds[0:30:4] if name == "step" else ds.take(ks)
        assert sub.frames.tolist() == [snaps[k].frame for k in ks], name
        for g, s, k in zip(sub, _singles(path, ks), ks, strict=True):
            _assert_same(g, s)
            _assert_same(g, snaps[k])
    # a slice keeps whole runs of a row group's frames: checked at once, not frame by frame
    calls = _count_gets(monkeypatch)
    assert len(list(ds[5:23])) == 18
    assert calls == []


def test_version_1_dataset_iterates_as_frames_read_alone(tmp_path, monkeypatch):
    path = tmp_path / "v1"
    shutil.copytree(DATA / "dataset-v1", path)
    ds = cn.open(path)
    singles = _singles(path, range(len(ds)))
    calls = _count_gets(monkeypatch)
    got = list(ds)
    assert calls == []
    assert len(got) == len(singles) > 1
    for g, s in zip(got, singles, strict=True):
        _assert_same(g, s)
    sub = list(ds.take([2, 0, 1, 1]))
    for g, s in zip(sub, _singles(path, [2, 0, 1, 1]), strict=True):
        _assert_same(g, s)


def test_layout_rows_are_the_manifest_records(multi):
    path, _ = multi
    manifest = pq.read_table(path / "frames.parquet").to_pandas()
    layout = _dataset._Layout(manifest)
    records = manifest.to_dict("records")
    for k, rec in enumerate(records):
        row = layout.row(k)
        assert row.keys() == rec.keys()
        for c, v in rec.items():
            w = row[c]
            assert type(w) is type(v) and (w == v or (w != w and v != v)), (k, c)
    # box_same, against the keys the single-frame read compares (NaN as None)
    keys = [
        tuple(None if v != v else v for v in (r.get(c) for c in _dataset._BOX_COLS))
        for r in records
    ]
    want = [False] + [a == b for a, b in itertools.pairwise(keys)]
    assert layout.box_same.tolist() == want
    assert any(want) and not all(want)
    # the row-group runs cover every frame once, in order
    spans = [(a, b) for _, _, a, b in layout.groups]
    assert spans[0][0] == 0 and spans[-1][1] == len(records)
    assert all(b0 == a1 for (_, b0), (a1, _) in itertools.pairwise(spans))
    for part, rg, a, b in layout.groups:
        assert set(manifest["_part"][a:b]) == {part} and set(manifest["_row_group"][a:b]) == {rg}


# ------------------------------------------------------- damaged manifests, while iterating
def _set_columns(path, **cols):
    import json

    import pyarrow as pa

    t = pq.read_table(path / "frames.parquet")
    meta = json.loads(t.schema.metadata[b"contactnet"])
    for name, values in cols.items():
        i = t.column_names.index(name)
        t = t.set_column(i, name, pa.array(values, type=t.schema.field(name).type))
    pq.write_table(
        t.replace_schema_metadata({b"contactnet": json.dumps(meta).encode()}),
        path / "frames.parquet",
    )


def _two_per_group(tmp_path, monkeypatch):
    monkeypatch.setattr(_dataset, "_RG_FRAMES", 2)
    snaps = [_frames(6)[f] for f in (0, 1, 2, 5)]  # each with particles and contacts
    cn.Dataset.from_snapshots(iter(snaps), path=tmp_path / "d")
    monkeypatch.undo()
    return tmp_path / "d", snaps


def _ranges(snaps, kind):
    n = [len(getattr(s, kind)) for s in snaps]
    return [0, n[0], 0, n[2]], n


# each kind of damage to the manifest, the message that names it
_DAMAGES = [
    ("swap", "hold frame"),
    ("short", "outside the rows"),
    ("long", "hold frame"),
    ("past", "not the rows"),
    ("whole", "hold frame"),
    ("pointer", "hold frame"),
]


def _damage(path, snaps, damage) -> int:
    """Damage the manifest of ``_two_per_group``'s dataset; return the damaged frame's position."""
    off, n = _ranges(snaps, "contacts")
    assert pq.read_table(path / "frames.parquet").column("_contacts_offset").to_pylist() == off
    assert min(n) > 0
    damaged_frame = {
        "swap": ({"_contacts_offset": [off[1], 0, 0, off[3]]}, 0),
        "short": ({"_contacts_rows": [n[0] - 1, n[1], n[2], n[3]]}, 0),
        "long": ({"_contacts_rows": [n[0] + 1, n[1], n[2], n[3]]}, 0),
        "past": ({"_contacts_offset": [0, off[1], 0, off[3] + 1]}, 3),
        "whole": ({"_contacts_rows": [-1, n[1], n[2], n[3]]}, 0),
        "pointer": ({"_row_group": [0, 0, 0, 1]}, 2),
    }
    cols, k = damaged_frame[damage]
    _set_columns(path, **cols)
    return k


@pytest.mark.parametrize("damage, match", _DAMAGES)
def test_a_damaged_manifest_raises_in_iteration_and_whole_tables_as_reading_the_frame_alone(
    tmp_path, monkeypatch, damage, match
):
    path, snaps = _two_per_group(tmp_path, monkeypatch)
    k = _damage(path, snaps, damage)
    with pytest.raises(DatasetIntegrityError, match=match) as alone:
        cn.open(path)[k]
    # iterating: the same error at the same frame, after the frames before it
    got = []
    with pytest.raises(DatasetIntegrityError, match=match) as iterating:
        for snap in cn.open(path):
            got.append(snap)
    assert str(iterating.value) == str(alone.value)
    assert iterating.value.frame == alone.value.frame
    assert len(got) == k
    for g, w in zip(got, snaps, strict=False):
        _assert_same(g, w)  # handed out equal to what was written
    # all frames as one table: the same frame named
    with pytest.raises(DatasetIntegrityError, match=match) as whole:
        cn.open(path).contacts_table()
    assert whole.value.frame == alone.value.frame
    if damage == "pointer":
        # the row group of both kinds is wrong: the frame alone names its particles part first
        assert whole.value.path.endswith(".contacts.parquet")
        assert alone.value.path.endswith(".particles.parquet")
        with pytest.raises(DatasetIntegrityError, match=match) as particles:
            cn.open(path).particles_table()
        assert str(particles.value) == str(alone.value)
    else:
        assert str(whole.value) == str(alone.value)
        # the particles' rows are where the manifest says
        _assert_table(cn.open(path).particles_table(), _concat(snaps, "particles"))


def test_rows_is_the_reindexed_slice():
    snap = _frames(3)[2]
    df = snap.particles
    n = len(df)
    for a, b in ((0, n), (0, 5), (3, 9), (n - 1, n), (4, 4), (n, n)):
        got = _dataset._rows(df, a, b)
        pd.testing.assert_frame_equal(got, df.iloc[a:b].reset_index(drop=True), check_exact=True)
        assert isinstance(got.index, pd.RangeIndex)
        if 0 < b - a < n:
            got.loc[0, "x"] = -5.0  # copy on write: the row group's table is unchanged
            assert df["x"].iloc[a] != -5.0


def test_reading_frames_alone_while_iterating_and_stopping_early(multi):
    import threading

    path, snaps = multi
    ds = cn.open(path)
    n = len(snaps)
    # ds[k] of another row group between the frames handed out (the read-ahead threads read
    # with their own file handles, so both reads stay right)
    for k, got in enumerate(ds):
        _assert_same(got, snaps[k])
        _assert_same(ds[n - 1 - k], snaps[n - 1 - k])
    for k, _ in enumerate(ds):
        if k == 2:
            break
    # the loop stopped: its threads are gone, and a new pass reads every frame again
    assert not [t for t in threading.enumerate() if t.name.startswith("contactnet-read-ahead")]
    for g, w in zip(ds, snaps, strict=True):
        _assert_same(g, w)


# ------------------------------------------------------- all frames at once, as one table
# ``ds.particles_table()`` / ``ds.contacts_table()`` read every frame's rows at once (Arrow's
# threads, zero-copy slices of each row group). The reference is the brute force: each frame's
# table, as written, concatenated in the dataset's order.
def _concat(snaps, kind, columns=None):
    tables = [getattr(s, kind) for s in snaps]
    if columns is None:
        cols = [c for c in tables[0].columns if all(c in t.columns for t in tables)]
    else:
        cols = [c for c in tables[0].columns if c in {"frame", *columns}]
    return pd.concat([t[cols] for t in tables], ignore_index=True)


def _assert_table(got, want):
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    assert isinstance(got.index, pd.RangeIndex)


@pytest.mark.parametrize("kind", ["particles", "contacts"])
def test_whole_tables_are_every_frame_concatenated(multi, monkeypatch, kind):
    path, snaps = multi
    calls = _count_gets(monkeypatch)
    ds = cn.open(path)
    read = getattr(ds, f"{kind}_table")
    got = read()
    assert calls == []  # row groups checked at once, none frame by frame
    _assert_table(got, _concat(snaps, kind))
    assert got.groupby("frame", sort=False).size().tolist() == [
        len(getattr(s, kind)) for s in snaps if len(getattr(s, kind))
    ]
    some = ["radius", "x"] if kind == "particles" else ["fn", "j"]
    _assert_table(read(some), _concat(snaps, kind, some))
    # the same frames in memory give the same table
    _assert_table(getattr(cn.Dataset(snaps), f"{kind}_table")(some), _concat(snaps, kind, some))
    # velocities only in the frames that have them: left out by default, refused when asked for
    # from all frames, read from the frames that have them
    if kind == "particles":
        assert "vx" not in got.columns
        with pytest.raises(cn.errors.DataError, match="no column 'vx'"):
            ds.particles_table(["vx"])
        with pytest.raises(cn.errors.DataError, match="no column 'vx'"):
            cn.Dataset(snaps).particles_table(["vx"])
        _assert_table(ds[8:14].particles_table(["vx"]), _concat(snaps[8:14], kind, ["vx"]))
        _assert_table(ds[8:14].particles_table(), _concat(snaps[8:14], kind))
        assert "vy" in ds[8:14].particles_table().columns


def test_whole_tables_of_views_are_their_frames_concatenated(multi):
    path, snaps = multi
    ds = cn.open(path)
    perm = np.random.default_rng(3).permutation(len(snaps)).tolist()
    cases = {
        "slice": (ds[5:23], list(range(5, 23))),
        "step": (ds[0:30:4], list(range(0, 30, 4))),
        "permutation": (ds.take(perm), perm),
        "repeats": (ds.take([3, 3, 4, 2, 2, 2, 29]), [3, 3, 4, 2, 2, 2, 29]),
        "no rows": (ds.take([4, 14]), [4, 14]),  # frame 4 has no particles, 14 no contacts
    }
    for sub, ks in cases.values():
        want = [snaps[k] for k in ks]
        for kind in ("particles", "contacts"):
            got = getattr(sub, f"{kind}_table")(["x"] if kind == "particles" else ["fn"])
            _assert_table(got, _concat(want, kind, ["x"] if kind == "particles" else ["fn"]))


def test_whole_tables_of_empty_datasets_and_bad_columns(multi):
    path, _ = multi
    for ds in (cn.Dataset(), cn.open(path).take([])):
        got = ds.contacts_table(["fn"])
        assert len(got) == 0 and list(got.columns) == ["frame", "fn"]
        assert got.dtypes.tolist() == [np.dtype("int64"), np.dtype("float64")]
    ds = cn.open(path)
    with pytest.raises(cn.errors.ParameterError, match=r"'columns'.*contacts_table.*'radius'"):
        ds.contacts_table(["fn", "radius"])
    with pytest.raises(cn.errors.ParameterError, match="a list of column names"):
        ds.particles_table("x")


def test_whole_tables_of_a_version_1_dataset(tmp_path):
    path = tmp_path / "v1"
    shutil.copytree(DATA / "dataset-v1", path)
    snaps = list(cn.open(path))
    ds = cn.open(path)
    for kind in ("particles", "contacts"):
        _assert_table(getattr(ds, f"{kind}_table")(), _concat(snaps, kind))
        _assert_table(
            getattr(ds.take([2, 0, 1, 1]), f"{kind}_table")(),
            _concat([snaps[k] for k in (2, 0, 1, 1)], kind),
        )
