import io
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contactnet as cn
from contactnet import Box, ContactnetError, Dataset, SchemaVersionError, Snapshot
from contactnet.tables import _dataset


def random_snapshot(rng, frame, n=None, dim=2, periodic=False, extra=False, empty_contacts=False):
    n = int(rng.integers(2, 30)) if n is None else n
    L = 10.0
    x = rng.uniform(0, L, size=(n, dim))
    p = pd.DataFrame(
        {
            "id": rng.permutation(np.arange(1, 3 * n + 1))[:n] * 7,
            "radius": rng.uniform(0.3, 0.7, n),
            "type": rng.integers(1, 4, n),
            "wall": rng.random(n) < 0.2,
        }
    )
    for k, a in enumerate("xyz"[:dim]):
        p[a] = x[:, k]
    if extra:
        p["vx"] = rng.normal(size=n)
        p["fz"] = rng.normal(size=n)
    box = Box([0.0] * dim, [L] * dim, periodic)
    if empty_contacts:
        c = None
    else:
        pairs = np.array([(a, b) for a in range(n) for b in range(a + 1, n)])
        take = pairs[rng.random(len(pairs)) < 0.2] if len(pairs) else pairs
        c = pd.DataFrame(
            {
                "i": p.id.to_numpy()[take[:, 0]] if len(take) else [],
                "j": p.id.to_numpy()[take[:, 1]] if len(take) else [],
                "fn": rng.uniform(0, 5, len(take)),
                "ft": rng.uniform(0, 1, len(take)),
            }
        )
        if extra and len(take):
            c["fx"] = rng.normal(size=len(take))
            c["overlap"] = rng.uniform(0, 0.01, len(take))
    return Snapshot.from_pandas(
        p, c, box, frame=frame, time=0.5 * frame, source=f"test frame {frame}"
    )


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.sampled_from([2, 3]),
    periodic=st.booleans(),
    extra=st.booleans(),
    empty=st.booleans(),
)
def test_parquet_round_trip_equal_in_every_column_and_dtype(
    tmp_path, seed, dim, periodic, extra, empty
):
    rng = np.random.default_rng(seed)
    snaps = [
        random_snapshot(
            rng, f, dim=dim, periodic=periodic, extra=extra, empty_contacts=empty and f == 1
        )
        for f in range(3)
    ]
    out = tmp_path / f"ds-{seed}-{dim}-{periodic}-{extra}-{empty}"
    back = Dataset(snaps).to_parquet(out)
    assert len(back) == 3
    for a, b in zip(snaps, back):
        assert a.equals(b), (a, b)
        for col in a.particles.columns:
            assert a.particles[col].dtype == b.particles[col].dtype
        for col in a.contacts.columns:
            assert a.contacts[col].dtype == b.contacts[col].dtype


def test_empty_frames_round_trip(tmp_path):
    p = pd.DataFrame({"id": [], "x": [], "y": [], "radius": []})
    empty = Snapshot.from_pandas(p, None, Box([0, 0], [1, 1]), frame=3)
    rng = np.random.default_rng(0)
    ds = Dataset([random_snapshot(rng, 1), empty, random_snapshot(rng, 5)]).to_parquet(
        tmp_path / "d"
    )
    back = ds.frame(3)
    assert back.n_particles == 0 and back.n_contacts == 0
    assert back.equals(empty)
    assert ds.frames.tolist() == [1, 3, 5]


def test_access_by_position_id_slice_and_errors(tmp_path):
    rng = np.random.default_rng(1)
    ds = Dataset([random_snapshot(rng, f) for f in (10, 20, 30)]).to_parquet(tmp_path / "d")
    assert ds[-1].frame == 30 and ds.frame(20).frame == 20
    assert [s.frame for s in ds[1:]] == [20, 30]
    with pytest.raises(KeyError, match="No frame with id 25"):
        ds.frame(25)
    with pytest.raises(IndexError):
        ds[3]
    with pytest.raises(cn.ValidationError, match="already has a frame with id 10"):
        ds.append(random_snapshot(rng, 10))
    assert ds.frames_table()["source"].tolist() == [
        "test frame 10",
        "test frame 20",
        "test frame 30",
    ]


def test_append_to_disk_dataset_and_provenance(tmp_path):
    rng = np.random.default_rng(2)
    prov = {"engine": "lammps", "source_files": ["a.dump"], "units": "lj"}
    ds = Dataset([random_snapshot(rng, 0)], provenance=prov).to_parquet(tmp_path / "d")
    new = random_snapshot(rng, 1)
    ds.append(new)
    again = cn.open(tmp_path / "d")
    assert again.frames.tolist() == [0, 1]
    assert again.frame(1).equals(new)
    assert again.provenance["engine"] == "lammps" and again.provenance["units"] == "lj"
    assert again.provenance["contactnet_version"] == cn.__version__


def test_newer_schema_version_is_refused(tmp_path):
    rng = np.random.default_rng(3)
    Dataset([random_snapshot(rng, 0)]).to_parquet(tmp_path / "d")
    m = tmp_path / "d" / "frames.parquet"
    t = pq.read_table(m)
    meta = json.loads(t.schema.metadata[b"contactnet"])
    meta["schema_version"] = 99
    pq.write_table(t.replace_schema_metadata({b"contactnet": json.dumps(meta).encode()}), m)
    with pytest.raises(SchemaVersionError, match="schema version 99"):
        cn.open(tmp_path / "d")


def test_refuses_to_overwrite_without_flag_and_foreign_directories(tmp_path):
    rng = np.random.default_rng(4)
    ds = Dataset([random_snapshot(rng, 0)])
    ds.to_parquet(tmp_path / "d")
    with pytest.raises(ContactnetError, match="overwrite=True"):
        ds.to_parquet(tmp_path / "d")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "x.txt").write_text("mine")
    with pytest.raises(ContactnetError, match="not a contactnet dataset"):
        ds.to_parquet(tmp_path / "other")
    with pytest.raises(ContactnetError, match=r"no frames\.parquet"):
        cn.open(tmp_path / "other")


def _listing(path: Path):
    return sorted((p.name, p.stat().st_size) for p in path.iterdir())


def _failing(snaps, at):
    for k, s in enumerate(snaps):
        if k == at:
            raise RuntimeError("injected failure")
        yield s


def test_failed_new_write_leaves_nothing(tmp_path):
    rng = np.random.default_rng(5)
    snaps = [random_snapshot(rng, f) for f in range(5)]
    with pytest.raises(RuntimeError, match="injected"):
        Dataset.from_snapshots(_failing(snaps, 3), path=tmp_path / "new")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("where", ["source", "commit"])
def test_failed_overwrite_keeps_old_dataset_and_leaves_no_leftovers(tmp_path, monkeypatch, where):
    rng = np.random.default_rng(6)
    old = [random_snapshot(rng, f) for f in range(3)]
    Dataset(old).to_parquet(tmp_path / "d")
    before = _listing(tmp_path / "d")
    new = [random_snapshot(rng, f) for f in range(4)]
    if where == "source":
        with pytest.raises(RuntimeError, match="injected"):
            Dataset.from_snapshots(_failing(new, 2), path=tmp_path / "d", overwrite=True)
    else:

        def broken_replace(src, dst):
            raise OSError("injected failure at commit")

        monkeypatch.setattr(_dataset.os, "replace", broken_replace)
        with pytest.raises(OSError, match="injected"):
            Dataset(new).to_parquet(tmp_path / "d", overwrite=True)
        monkeypatch.undo()
    assert _listing(tmp_path / "d") == before
    back = cn.open(tmp_path / "d")
    assert all(a.equals(b) for a, b in zip(old, back)) and len(back) == 3


def test_failed_append_keeps_old_dataset(tmp_path, monkeypatch):
    rng = np.random.default_rng(7)
    ds = Dataset([random_snapshot(rng, 0)]).to_parquet(tmp_path / "d")
    before = _listing(tmp_path / "d")
    monkeypatch.setattr(
        _dataset.os, "replace", lambda a, b: (_ for _ in ()).throw(OSError("injected"))
    )
    with pytest.raises(OSError):
        ds.append(random_snapshot(rng, 1))
    monkeypatch.undo()
    assert _listing(tmp_path / "d") == before
    assert cn.open(tmp_path / "d").frames.tolist() == [0]


def test_kill_during_overwrite_leaves_old_dataset(tmp_path):
    rng = np.random.default_rng(8)
    old = [random_snapshot(rng, f) for f in range(3)]
    Dataset(old).to_parquet(tmp_path / "d")
    ready = tmp_path / "ready"
    script = textwrap.dedent(f"""
        import time, numpy as np, pandas as pd, contactnet as cn
        from pathlib import Path
        def frames():
            for f in range(10**6):
                p = pd.DataFrame({{"id": [1, 2], "x": [0.0, 0.9], "y": [0.0, 0.0], "radius": [0.5, 0.5]}})
                yield cn.Snapshot.from_pandas(p, pd.DataFrame({{"i": [1], "j": [2]}}), cn.Box([-1, -1], [2, 2]), frame=f)
                if f == 20:
                    Path({str(ready)!r}).write_text("go")
                time.sleep(0.01)
        cn.Dataset.from_snapshots(frames(), path={str(tmp_path / "d")!r}, overwrite=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    try:
        for _ in range(600):
            if ready.exists() or proc.poll() is not None:
                break
            import time

            time.sleep(0.05)
        assert ready.exists(), "writer did not start"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    back = cn.open(tmp_path / "d")
    assert len(back) == 3 and all(a.equals(b) for a, b in zip(old, back))
    # the next write collects the parts the killed writer left
    Dataset(old).to_parquet(tmp_path / "d", overwrite=True)
    parts = [p for p in (tmp_path / "d").iterdir() if p.name.startswith("part-")]
    assert len(parts) == 2


class CountingFile(io.RawIOBase):
    """A file that records every (offset, length) read from it."""

    def __init__(self, path, log):
        self._f = open(path, "rb")
        self.size = os.path.getsize(path)
        self.log = log

    def readable(self):
        return True

    def seekable(self):
        return True

    def seek(self, pos, whence=0):
        return self._f.seek(pos, whence)

    def tell(self):
        return self._f.tell()

    def readinto(self, b):
        pos = self._f.tell()
        n = self._f.readinto(b)
        self.log.append((pos, n))
        return n

    def close(self):
        self._f.close()
        super().close()


def _row_group_spans(md):
    spans = []
    for k in range(md.num_row_groups):
        rg = md.row_group(k)
        starts, ends = [], []
        for c in range(rg.num_columns):
            col = rg.column(c)
            start = col.data_page_offset
            if col.has_dictionary_page and col.dictionary_page_offset is not None:
                start = min(start, col.dictionary_page_offset)
            starts.append(start)
            ends.append(start + col.total_compressed_size)
        spans.append((min(starts), max(ends)))
    return spans


def test_reading_one_frame_of_1000_touches_only_its_row_group(tmp_path, monkeypatch):
    rng = np.random.default_rng(9)
    base = random_snapshot(rng, 0, n=40)

    def frames():
        for f in range(1000):
            p = base.particles.assign(x=base.particles.x + 1e-3 * f)
            yield Snapshot(p.assign(frame=f), base.contacts.assign(frame=f), base.box, frame=f)

    Dataset.from_snapshots(frames(), path=tmp_path / "big")
    manifest = pq.read_table(tmp_path / "big" / "frames.parquet").to_pandas()
    rg_of = dict(zip(manifest["frame"], manifest["_row_group"]))
    # row groups of several frames: frame 500 shares its row group, and there are many
    assert manifest["_row_group"].nunique() >= 10
    assert (manifest["_row_group"] == rg_of[500]).sum() > 1
    logs = {}

    def counting_open(path):
        logs[Path(path).name] = log = []
        return pq.ParquetFile(pa.PythonFile(CountingFile(path, log), mode="r"))

    monkeypatch.setattr(_dataset, "_open_parquet", counting_open)
    ds = cn.open(tmp_path / "big")
    assert logs == {}  # opening reads the manifest only
    snap = ds.frame(500)
    assert snap.frame == 500
    np.testing.assert_allclose(snap.particles.x, base.particles.x + 0.5)
    pd.testing.assert_frame_equal(
        snap.contacts.drop(columns="frame"), base.contacts.drop(columns="frame")
    )
    assert len(logs) == 2
    for name, log in logs.items():
        path = tmp_path / "big" / name
        md = pq.ParquetFile(path).metadata
        size = os.path.getsize(path)
        footer_start = size - 8 - md.serialized_size
        spans = _row_group_spans(md)
        touched = set()
        for off, n in log:
            end = off + n
            if off >= footer_start or n == 0:
                continue
            # The reader's first speculative read of the file tail may start a bit before the
            # footer; count it as footer (it is bounded, not frame data asked for).
            if end == size:
                continue
            touched |= {k for k, (a, b) in enumerate(spans) if off < b and end > a}
        assert touched == {rg_of[500]}, (name, sorted(touched)[:10])
        data_bytes = sum(n for off, n in log if off + n != size and off < footer_start)
        a, b = spans[rg_of[500]]
        assert data_bytes <= (b - a), (name, data_bytes, b - a)
        # the next frame of the same row group is served without reading the file again
        before = len(log)
        nxt = int(
            manifest["frame"][
                (manifest["_row_group"] == rg_of[500]) & (manifest["frame"] > 500)
            ].min()
        )
        assert ds.frame(nxt).frame == nxt
        assert len(log) == before
