"""Make the bundled 'lattice-2d' sample: a 2-D hexagonal disc packing between walls.

Run from anywhere: ``python make_lattice.py``. It writes ``lattice-2d/`` beside
this script. Three frames compress the lattice a little more each time; the
normal force is a linear spring on the overlap (k_n = 1.336e5, the paper's
value in units d_p = m_p = g = 1). No randomness is involved.
"""

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

import contactnet as cn

KN = 1.336e5
NX, NY = 12, 11  # lattice columns and rows; the outer ring is the wall


def lattice_frame(frame: int, spacing: float) -> cn.Snapshot:
    rows = []
    pid = 1
    for row in range(NY):
        for col in range(NX):
            x = spacing * (col + 0.5 * (row % 2))
            y = spacing * row * np.sqrt(3) / 2
            wall = row in (0, NY - 1) or col == 0 or col == NX - 1
            rows.append(
                {"id": pid, "type": 2 if wall else 1, "x": x, "y": y, "radius": 0.5, "wall": wall}
            )
            pid += 1
    p = pd.DataFrame(rows)
    xy = p[["x", "y"]].to_numpy()
    pairs = cKDTree(xy).query_pairs(r=1.0, output_type="ndarray")
    d = np.linalg.norm(xy[pairs[:, 1]] - xy[pairs[:, 0]], axis=1)
    overlap = 1.0 - d
    c = pd.DataFrame(
        {
            "i": p["id"].to_numpy()[pairs[:, 0]],
            "j": p["id"].to_numpy()[pairs[:, 1]],
            "fn": KN * overlap,
            "ft": np.zeros(len(pairs)),
            "overlap": overlap,
        }
    )
    box = cn.Box([-1.0, -1.0], [NX * spacing + 1.0, NY * spacing + 1.0], periodic=False)
    return cn.Snapshot.from_pandas(p, c, box, frame=frame, source="contactnet make_lattice.py")


if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "lattice-2d"
    snaps = [lattice_frame(k, 0.995 - 0.002 * k) for k in range(3)]
    cn.Dataset(
        snaps,
        provenance={
            "engine": "contactnet (hand-built)",
            "units": "d_p = m_p = g = 1",
            "source_files": ["make_lattice.py"],
        },
    ).to_parquet(out, overwrite=True)
    print(f"wrote {out}")
