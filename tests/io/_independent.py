"""Independent ways to get the answers the readers must give (no contactnet code).

A plain line-by-line parser of LAMMPS-style dumps, pair search by brute force
with the minimum image, and per-particle force sums.
"""

from __future__ import annotations

import gzip
import re
from pathlib import Path

import numpy as np

SAMPLES = Path(__file__).resolve().parents[2] / "src" / "contactnet" / "data_samples"


def frames_of(path) -> list[dict]:
    """Every frame of a LAMMPS/LIGGGHTS text dump: timestep, box, columns, rows (float array)."""
    path = Path(path)
    with gzip.open(path, "rt") if path.suffix == ".gz" else open(path) as f:
        text = f.read()
    out = []
    lines = text.splitlines()
    k = 0
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP", lines[k]
        step = int(lines[k + 1])
        n = int(lines[k + 3])
        flags = lines[k + 4].split()[3:]
        bounds = [list(map(float, lines[k + 5 + q].split())) for q in range(3)]
        cols = lines[k + 8].split()[2:]
        rows = [list(map(float, ln.split())) for ln in lines[k + 9 : k + 9 + n]]
        out.append(
            {
                "timestep": step,
                "periodic": [f == "pp" for f in flags],
                "lo": np.array([b[0] for b in bounds]),
                "hi": np.array([b[1] for b in bounds]),
                "columns": cols,
                "rows": np.array(rows).reshape(n, len(cols)),
            }
        )
        k += 9 + n
    return out


def col(frame, name):
    return frame["rows"][:, frame["columns"].index(name)]


def sorted_files(pattern: str) -> list[Path]:
    files = list(SAMPLES.glob(pattern))
    return sorted(files, key=lambda p: int(re.findall(r"\d+", p.name)[-1]))


def touching_pairs(ids, x, r, lo, hi, periodic, slack=0.0) -> set:
    """Pairs {a, b} (a < b) with centre distance < r_a + r_b - slack, minimum image, brute force."""
    L = hi - lo
    out = set()
    n = len(ids)
    for a in range(n):
        d = x[a + 1 :] - x[a]
        for q in range(x.shape[1]):
            if periodic[q]:
                d[:, q] -= L[q] * np.round(d[:, q] / L[q])
        dist = np.sqrt((d**2).sum(axis=1))
        for b in np.flatnonzero(dist < r[a] + r[a + 1 :] - slack):
            p, q = int(ids[a]), int(ids[a + 1 + b])
            out.add((min(p, q), max(p, q)))
    return out


def force_sums(snap) -> np.ndarray:
    """Sum over contacts of the force on each particle (fx on i, -fx on j), rows as snap.particles."""
    d = snap.dim
    F = snap.contacts[["fx", "fy", "fz"][:d]].to_numpy()
    ids = snap.particles["id"].to_numpy()
    i = np.searchsorted(ids, snap.contacts["i"].to_numpy())
    j = np.searchsorted(ids, snap.contacts["j"].to_numpy())
    tot = np.zeros((len(ids), d))
    for k in range(len(F)):
        tot[i[k]] += F[k]
        tot[j[k]] -= F[k]
    return tot


def min_image(d, box) -> np.ndarray:
    """Minimum image by hand: fractional coordinates through the cell matrix, rounded."""
    dim = d.shape[1]
    H = np.diag(np.asarray(box.hi) - np.asarray(box.lo))
    if box.tilt is not None:
        H[0, 1] = box.tilt[0]
        if dim == 3:
            H[0, 2], H[1, 2] = box.tilt[1], box.tilt[2]
    s = np.linalg.solve(H, d.T).T
    per = np.asarray(box.periodic)
    s[:, per] -= np.round(s[:, per])
    return s @ H.T
