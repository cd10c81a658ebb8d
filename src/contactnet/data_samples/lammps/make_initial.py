"""Initial configurations for the LAMMPS samples (numpy only, fixed seed).

Writes ``init2d.data`` (2-D: discs in a rectangle bounded by rows of fixed
wall discs, type 2) and ``init3d.data`` (3-D: spheres above a floor of fixed
spheres, type 2, periodic in x and y). Positions are drawn by random
sequential addition, so no two particles overlap at the start.
"""

import numpy as np


def rsa(rng, n, lo, hi, rmin, rmax, placed, dim, periodic=None, tries=200000):
    pos, rad = [], []
    allp = [np.asarray(p) for p, _ in placed]
    allr = [r for _, r in placed]
    L = np.asarray(hi) - np.asarray(lo)
    for _ in range(tries):
        if len(pos) == n:
            break
        r = rng.uniform(rmin, rmax)
        x = rng.uniform(np.asarray(lo) + r, np.asarray(hi) - r)
        if allp:
            d = np.asarray(allp) - x
            if periodic is not None:
                d[:, periodic] -= L[periodic] * np.round(d[:, periodic] / L[periodic])
            if np.any(np.linalg.norm(d, axis=1) < np.asarray(allr) + r):
                continue
        pos.append(x)
        rad.append(r)
        allp.append(x)
        allr.append(r)
    assert len(pos) == n, len(pos)
    return pos, rad


def write(path, dim, box, atoms):
    with open(path, "w") as f:
        f.write(
            f"contactnet LAMMPS sample initial configuration ({dim}-D)\n\n{len(atoms)} atoms\n2 atom types\n\n"
        )
        for a, (lo, hi) in zip("xyz", box):
            f.write(f"{lo:.6f} {hi:.6f} {a}lo {a}hi\n")
        f.write("\nAtoms # sphere\n\n")
        for k, (t, x, r) in enumerate(atoms, start=1):
            z = x[2] if dim == 3 else 0.0
            f.write(f"{k} {t} {2 * r:.6f} 1.0 {x[0]:.6f} {x[1]:.6f} {z:.6f}\n")


def main():
    rng = np.random.default_rng(20261213)
    # 2-D: walls of discs of radius 0.5 at spacing 0.9 (they overlap each other,
    # so wall-wall contacts exist), interior discs r in [0.35, 0.55].
    W, H = 20.0, 24.0
    walls = []
    xs = np.arange(0.5, W - 0.49, 0.9)
    ys = np.arange(0.5, H - 0.49, 0.9)
    for x in xs:
        walls.append((2, (x, 0.5), 0.5))
    for y in ys[1:]:
        walls.append((2, (0.5, y), 0.5))
        walls.append((2, (xs[-1], y), 0.5))
    # the top wall sits inside the side walls so it can move down between them
    for x in xs[1:-1]:
        walls.append((2, (x, ys[-1] + 1.0), 0.5))
    placed = [(np.asarray(p), r) for _, p, r in walls]
    pos, rad = rsa(rng, 280, (1.0, 1.0), (xs[-1] - 0.5, ys[-1] + 0.45), 0.35, 0.55, placed, 2)
    atoms = [(t, np.asarray(p), r) for t, p, r in walls] + [(1, p, r) for p, r in zip(pos, rad)]
    write("init2d.data", 2, [(-1.0, W + 1.0), (-1.0, H + 3.0), (-0.5, 0.5)], atoms)

    # 3-D: periodic 6 x 6 in x, y; a floor of spheres r = 0.52 on a unit square
    # lattice (overlapping neighbours: wall-wall contacts).
    L = 6.0
    floor = [(2, (x + 0.5, y + 0.5, 0.52), 0.52) for x in range(6) for y in range(6)]
    placed = [(np.asarray(p), r) for _, p, r in floor]
    pos, rad = rsa(
        rng,
        300,
        (0.0, 0.0, 1.2),
        (L, L, 30.0),
        0.4,
        0.6,
        placed,
        3,
        periodic=np.array([True, True, False]),
    )
    atoms = [(t, np.asarray(p), r) for t, p, r in floor] + [(1, p, r) for p, r in zip(pos, rad)]
    write("init3d.data", 3, [(0.0, L), (0.0, L), (-0.5, 32.0)], atoms)


if __name__ == "__main__":
    main()
