"""A streaming write (frames written as they come, in a background thread) keeps content and bounded memory."""

import gc
import tracemalloc

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Dataset, Snapshot
from contactnet.tables import _dataset


def _frames(n_frames, n=3000, seed=0):
    """A generator: each frame is built when asked for, as a reader yields them."""
    rng = np.random.default_rng(seed)
    for f in range(n_frames):
        m = n - 1 - (f % 5)  # contact counts vary, some frames have optional columns
        p = pd.DataFrame(
            {
                "id": np.arange(1, n + 1),
                "x": rng.uniform(0, 100, n),
                "y": rng.uniform(0, 100, n),
                "radius": rng.uniform(0.4, 0.6, n),
                "type": rng.integers(1, 3, n),
            }
        )
        if f % 7 == 3:
            p["vx"] = rng.normal(size=n)
        c = pd.DataFrame(
            {
                "i": np.arange(1, m + 1),
                "j": np.arange(2, m + 2),
                "fn": rng.exponential(1.0, m),
                "ft": rng.exponential(0.2, m),
            }
        )
        yield Snapshot.from_pandas(p, c, cn.Box([0, 0], [100, 100]), frame=10 * f)


def test_streaming_write_equals_list_write_frame_by_frame(tmp_path):
    streamed = Dataset.from_snapshots(_frames(40, n=300), path=tmp_path / "stream")
    listed = Dataset(list(_frames(40, n=300))).to_parquet(tmp_path / "list")
    assert len(streamed) == len(listed) == 40
    pd.testing.assert_frame_equal(streamed.frames_table(), listed.frames_table())
    for a, b, m in zip(streamed, listed, _frames(40, n=300), strict=True):
        assert a.equals(b) and a.equals(m), a.frame
    streamed.validate()


def test_error_in_the_writer_thread_is_raised_and_leaves_nothing(tmp_path, monkeypatch):
    calls = []

    def failing(self, pt, ct):
        calls.append(1)
        if len(calls) == 3:
            raise OSError("disk full (simulated)")
        return real(self, pt, ct)

    real = _dataset._PartWriter.write
    monkeypatch.setattr(_dataset._PartWriter, "write", failing)
    with pytest.raises(OSError, match="disk full"):
        Dataset.from_snapshots(_frames(20, n=50), path=tmp_path / "d")
    assert not (tmp_path / "d").exists()
    assert [p.name for p in tmp_path.iterdir()] == []


def _peak(path, n_frames):
    gc.collect()
    tracemalloc.start()
    try:
        Dataset.from_snapshots(_frames(n_frames), path=path)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_streaming_write_peak_memory_does_not_grow_with_frames(tmp_path, monkeypatch):
    # Row groups of about 3 frames, so that both runs are well past the first row groups,
    # where the memory in flight (one row group buffered, one being encoded, the frames
    # handed over meanwhile) reaches its bound; with the default cap of 2^17 rows that
    # takes ~90 of these frames (benchmarks/bench_readers.py measures the default).
    monkeypatch.setattr(_dataset, "_RG_ROWS", 9000)
    one_frame = sum(
        s.particles.memory_usage().sum() + s.contacts.memory_usage().sum() for s in _frames(1)
    )
    p50 = _peak(tmp_path / "a", 50)
    p200 = _peak(tmp_path / "b", 200)
    # 150 more frames would add ~150 frames' worth if frames were kept; allow the manifest
    # records (small dicts) and noise: well under two frames more
    assert p200 < p50 + 2 * one_frame, (p50, p200, one_frame)
    assert p200 < 1.5 * p50, (p50, p200)
