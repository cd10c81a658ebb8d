"""Small random geometric graphs and packings for the graph tests."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from contactnet.tables import Box, Snapshot


def rgg_snapshot(n: int, *, dim: int = 2, degree: float = 6.0, periodic=False, seed=0,
                 wall_frac: float = 0.5, forces: bool = True) -> Snapshot:
    """Random geometric graph in a unit-density box; points within ``wall_frac * R``
    of a non-periodic face are wall particles. Radius R/2, so every pair within
    R is a contact."""
    rng = np.random.default_rng(seed)
    L = n ** (1.0 / dim)
    per = np.broadcast_to(np.asarray(periodic, bool), (dim,)).copy()
    x = rng.uniform(0, L, size=(n, dim))
    if dim == 2:
        R = np.sqrt(degree / np.pi)
    else:
        R = (3 * degree / (4 * np.pi)) ** (1 / 3)
    if per.all():
        tree = cKDTree(x, boxsize=L)
    elif per.any():
        # cKDTree periodic per axis: non-periodic axes get a huge box.
        bs = np.where(per, L, 1e9)
        tree = cKDTree(x, boxsize=bs)
    else:
        tree = cKDTree(x)
    pairs = tree.query_pairs(R, output_type="ndarray")
    wall = np.zeros(n, bool)
    for a in range(dim):
        if not per[a]:
            wall |= (x[:, a] < wall_frac * R) | (x[:, a] > L - wall_frac * R)
    parts = pd.DataFrame({"id": np.arange(n) * 3 + 5, "radius": np.full(n, R / 2), "wall": wall})
    for a, k in enumerate("xyz"[:dim]):
        parts[k] = x[:, a]
    con = pd.DataFrame({"i": pairs[:, 0] * 3 + 5, "j": pairs[:, 1] * 3 + 5})
    if forces:
        con["fn"] = rng.exponential(1.0, size=len(con))
    box = Box(np.zeros(dim), np.full(dim, L), per)
    return Snapshot.from_pandas(parts, con, box)
