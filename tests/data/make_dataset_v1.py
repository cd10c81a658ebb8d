"""Write ``dataset-v1/``: a small dataset in schema version 1 (one row group per frame).

The fixture was written once by the contactnet of ``main`` at 89272a9 (the last
one to write version 1), with ``PYTHONPATH`` pointing at that checkout::

    mkdir -p /tmp/v1 && git archive 89272a9 src | tar -x -C /tmp/v1 && \
        PYTHONPATH=/tmp/v1/src python tests/data/make_dataset_v1.py

and is kept as written, so that tests/tables/test_dataset_versions.py checks that
newer code reads what older code wrote. :func:`snapshots` builds the same frames
from exact arithmetic (no random numbers, no transcendental functions), so the
test can rebuild them on any machine and compare value by value.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

import contactnet as cn

HERE = Path(__file__).resolve().parent


def snapshots() -> list[cn.Snapshot]:
    """Five frames: varying contact counts, a frame without contacts, an optional column in two."""
    out = []
    for f in range(5):
        n = 30 + 3 * f
        k = np.arange(n)
        p = pd.DataFrame(
            {
                "id": k + 1,
                "x": ((k * 7919 + 13 * f) % 1000) / 100.0,
                "y": ((k * 104729 + 7 * f) % 1000) / 100.0,
                "radius": 0.25 + (k % 4) / 16.0,
                "type": 1 + (k % 3 == 0),
            }
        )
        if f in (2, 3):
            p["vx"] = (k - n / 2) / 64.0
        m = 0 if f == 1 else n - 1 - f
        c = pd.DataFrame(
            {
                "i": np.arange(1, m + 1),
                "j": np.arange(2, m + 2),
                "fn": (np.arange(m) * 37 % 101) / 8.0,
                "ft": (np.arange(m) * 11 % 53) / 32.0,
            }
        )
        out.append(
            cn.Snapshot.from_pandas(
                p, c, cn.Box([0, 0], [10, 10], [True, False]), frame=100 * f, time=0.5 * f
            )
        )
    return out


if __name__ == "__main__":
    target = HERE / "dataset-v1"
    cn.Dataset(snapshots(), provenance={"engine": "fixture"}).to_parquet(
        target, overwrite="--overwrite" in sys.argv
    )
    print(f"wrote {target}")
