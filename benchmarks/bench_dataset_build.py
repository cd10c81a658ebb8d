"""Benchmark building a Dataset from snapshots, and the cost of the integrity records.

1. ``cn.Dataset(snapshots)`` for 2k, 4k and 8k frames (small frames, so the
   time is the collection's own): it must grow linearly (it was quadratic:
   each frame was checked against an array of all frame ids built anew).
2. Writing and validating a dataset of ``--big`` frames of 2,000 particles:
   the time of SHA-256 hashing the part files at write time
   (``_file_record``), the time of ``Dataset.validate()`` split into hashing
   and frame checks, and the time to open the dataset (one stat per part).

Run: ``python benchmarks/bench_dataset_build.py [--big 200]``. Timings on a
shared machine are noisy; take the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import contactnet as cn
from contactnet.tables import _dataset


def small(f: int) -> cn.Snapshot:
    p = pd.DataFrame(
        {"id": [1, 2, 3], "x": [0.0, 0.9, 1.8], "y": [0.0, 0.0, 0.0], "radius": [0.5] * 3}
    )
    return cn.Snapshot.from_pandas(
        p, pd.DataFrame({"i": [1, 2], "j": [2, 3]}), cn.Box([-1, -1], [3, 3]), frame=f
    )


def big(f: int, n=2000) -> cn.Snapshot:
    rng = np.random.default_rng(f)
    p = pd.DataFrame(
        {
            "id": np.arange(1, n + 1),
            "x": rng.uniform(0, 50, n),
            "y": rng.uniform(0, 50, n),
            "radius": rng.uniform(0.4, 0.6, n),
        }
    )
    m = 2 * n
    i = rng.integers(1, n, m)
    c = pd.DataFrame({"i": i, "j": i + 1, "fn": rng.uniform(0, 1, m), "ft": rng.uniform(0, 1, m)})
    c = c.drop_duplicates(["i", "j"])
    return cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [50, 50]), frame=f)


def best(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--big", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()

    print("Dataset(snapshots):")
    for n in (2000, 4000, 8000):
        snaps = [small(f) for f in range(n)]
        t = best(lambda snaps=snaps: cn.Dataset(snaps), a.repeat)
        print(f"  {n:5d} frames: {t:.3f} s ({1e6 * t / n:.1f} us/frame)")

    tmp = Path(tempfile.mkdtemp())
    try:
        snaps = [big(f) for f in range(a.big)]
        ds = cn.Dataset(snaps)
        hashed = []
        real = _dataset._file_record

        def timed_record(path):
            t0 = time.perf_counter()
            r = real(path)
            hashed.append(time.perf_counter() - t0)
            return r

        _dataset._file_record = timed_record
        t0 = time.perf_counter()
        ds.to_parquet(tmp / "d")
        t_write = time.perf_counter() - t0
        _dataset._file_record = real
        size = sum(p.stat().st_size for p in (tmp / "d").iterdir())
        print(
            f"write {a.big} frames of 2,000 particles ({size / 1e6:.1f} MB): {t_write:.2f} s, of which "
            f"hashing {sum(hashed):.3f} s ({100 * sum(hashed) / t_write:.1f} %)"
        )
        t_open = best(lambda: cn.open(tmp / "d"), a.repeat)
        print(f"open (manifest + one stat and size check per part): {1e3 * t_open:.1f} ms")
        d = cn.open(tmp / "d")
        t_hash = best(lambda: d._store.verify_files(), a.repeat)
        t_read = best(lambda: [None for _ in cn.open(tmp / "d")], a.repeat)
        t_val = best(lambda: cn.open(tmp / "d").validate(), a.repeat)
        print(
            f"validate(): {t_val:.2f} s = hashes {t_hash:.3f} s ({size / 1e6 / t_hash:.0f} MB/s) + reading "
            f"every frame {t_read:.2f} s + Snapshot.validate"
        )
    finally:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
