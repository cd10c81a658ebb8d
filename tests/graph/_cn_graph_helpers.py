"""Small random geometric graphs and packings for the graph tests."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from contactnet.tables import Box, Snapshot


def rgg_snapshot(
    n: int,
    *,
    dim: int = 2,
    degree: float = 6.0,
    periodic=False,
    seed=0,
    wall_frac: float = 0.5,
    forces: bool = True,
    frame: int = 0,
) -> Snapshot:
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
    return Snapshot.from_pandas(parts, con, box, frame=frame)


def packing_snapshot(
    nx: int, ny: int, *, seed=0, jitter=0.08, reach=1.12, periodic_x=False
) -> Snapshot:
    """Jittered, slightly polydisperse triangular packing (2-D) with wall rows at the
    bottom and top: near-straight chains, 60-degree turns and near-ties."""
    rng = np.random.default_rng(seed)
    pts = []
    for y in range(ny):
        for x in range(nx):
            pts.append((x + 0.5 * (y % 2) + 0.25, y * np.sqrt(3) / 2 + 0.5))
    x = np.array(pts) + rng.normal(0, jitter, size=(len(pts), 2))
    Lx, Ly = nx, ny * np.sqrt(3) / 2 + 0.5
    x[:, 1] = np.clip(x[:, 1], 0.01, Ly - 0.01)
    if periodic_x:
        x[:, 0] %= Lx
        tree = cKDTree(np.column_stack([x[:, 0], x[:, 1]]), boxsize=[Lx, 1e9])
    else:
        tree = cKDTree(x)
    pairs = tree.query_pairs(reach, output_type="ndarray")
    rows = np.repeat(np.arange(ny), nx)
    parts = pd.DataFrame(
        {
            "id": np.arange(len(x)),
            "x": x[:, 0],
            "y": x[:, 1],
            "radius": rng.uniform(0.45, 0.55, len(x)),
            "wall": (rows == 0) | (rows == ny - 1),
        }
    )
    con = pd.DataFrame({"i": pairs[:, 0], "j": pairs[:, 1], "fn": rng.gamma(2.0, 0.5, len(pairs))})
    box = Box([0.0, 0.0], [float(Lx), float(Ly)], [bool(periodic_x), False])
    return Snapshot.from_pandas(parts, con, box)
