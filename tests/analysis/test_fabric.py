"""Stress and fabric tensors: analytic lattices, wall forces of hand-built static packings, alignment."""

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, Snapshot
from contactnet.analysis._fabric import alignment, fabric_tensor, stress_tensor


def _lattice(vectors, n, *, bonds=None, angle=0.0, periodic=True):
    """Periodic Bravais lattice with basis ``vectors`` (2-D/3-D), contacts along ``bonds`` (integer offsets)."""
    vectors = np.asarray(vectors, dtype=float)
    dim = vectors.shape[0]
    idx = np.array(np.meshgrid(*[np.arange(n)] * dim, indexing="ij")).reshape(dim, -1).T
    x = idx @ vectors
    L = n * np.linalg.norm(vectors, axis=1)
    ids = np.arange(len(x))
    lookup = {tuple(k): i for i, k in enumerate(idx)}
    cons = []
    for b in bonds:
        for k, i in zip(idx, ids, strict=True):
            j = lookup[tuple((k + b) % n)]
            cons.append((i, j))
    parts = pd.DataFrame(
        {"id": ids, "radius": 0.5, **{a: x[:, q] for q, a in enumerate("xyz"[:dim])}}
    )
    return Snapshot.from_pandas(
        parts,
        pd.DataFrame(cons, columns=["i", "j"]).assign(fn=1.0),
        Box(np.zeros(dim), L, periodic),
    )


def test_fabric_square_and_cubic_lattices():
    sq = _lattice([[1, 0], [0, 1]], 6, bonds=[(1, 0), (0, 1)])
    f = fabric_tensor(sq)
    np.testing.assert_allclose(f.tensor, np.eye(2) / 2, atol=1e-12)
    assert f.n == 72 and f.anisotropy == pytest.approx(0, abs=1e-12)
    assert f.fourth[0, 0, 0, 0] == pytest.approx(0.5)
    cub = _lattice(np.eye(3), 4, bonds=[(1, 0, 0), (0, 1, 0), (0, 0, 1)])
    np.testing.assert_allclose(fabric_tensor(cub).tensor, np.eye(3) / 3, atol=1e-12)
    # Horizontal bonds only: all weight on x.
    chains = _lattice([[1, 0], [0, 1]], 6, bonds=[(1, 0)])
    np.testing.assert_allclose(fabric_tensor(chains).tensor, [[1, 0], [0, 0]], atol=1e-12)


def test_fabric_triangular_lattice():
    # Rows of a triangular lattice are sheared, not rectangular: use a periodic box
    # of 6 x 6 cells with an even number of rows via the basis (1, 0), (1/2, sqrt3/2)
    # folded into an orthogonal box of 2 rows per period.
    n = 6
    rows = []
    for q in range(2 * n):
        for m in range(n):
            rows.append((m + 0.5 * (q % 2), q * np.sqrt(3) / 2))
    x = np.array(rows)
    box = Box([0, 0], [n, 2 * n * np.sqrt(3) / 2], True)
    parts = pd.DataFrame({"id": np.arange(len(x)), "x": x[:, 0], "y": x[:, 1], "radius": 0.5})
    snap0 = Snapshot.from_pandas(parts, None, box)
    from scipy.spatial import cKDTree

    pairs = cKDTree(snap0.positions, boxsize=box.lengths).query_pairs(
        1.0 + 1e-9, output_type="ndarray"
    )
    snap = Snapshot.from_pandas(
        parts, pd.DataFrame({"i": pairs[:, 0], "j": pairs[:, 1], "fn": 1.0}), box
    )
    assert len(pairs) == 3 * len(x)
    f = fabric_tensor(snap)
    np.testing.assert_allclose(f.tensor, np.eye(2) / 2, atol=1e-12)
    # Isotropic to fourth order too, unlike the square lattice: <n_x^4> = 3/8.
    assert f.fourth[0, 0, 0, 0] == pytest.approx(3 / 8)
    # Drop the horizontal bonds: the 60 and 120 degree bonds give diag(1/4, 3/4).
    keep = np.abs(snap.normals[:, 1]) > 0.1
    snap2 = Snapshot.from_pandas(parts, snap.contacts[keep], box)
    np.testing.assert_allclose(fabric_tensor(snap2).tensor, [[0.25, 0], [0, 0.75]], atol=1e-12)


def _walled_square(a, b, n=4, tangential=False):
    """n x n grains on a unit grid inside four rows of wall particles (no corners, no wall-wall contacts).

    Row k of horizontal contacts carries a[k], column m of vertical contacts b[m]:
    every grain is in equilibrium. With ``tangential`` the force vectors are given
    explicitly (``fx fy``), still along the normals.
    """
    parts, cons = [], []
    pid = {}
    k = 0
    for m in range(n + 2):
        for q in range(n + 2):
            if (m in (0, n + 1)) and (q in (0, n + 1)):
                continue
            k += 1
            pid[(m, q)] = k
            parts.append(
                {
                    "id": k,
                    "x": float(m),
                    "y": float(q),
                    "radius": 0.5,
                    "wall": m in (0, n + 1) or q in (0, n + 1),
                }
            )
    for q in range(1, n + 1):
        for m in range(n + 1):
            cons.append(
                {
                    "i": pid[(m, q)],
                    "j": pid[(m + 1, q)],
                    "fn": float(a[q - 1]),
                    "fx": -float(a[q - 1]),
                    "fy": 0.0,
                }
            )
    for m in range(1, n + 1):
        for q in range(n + 1):
            cons.append(
                {
                    "i": pid[(m, q)],
                    "j": pid[(m, q + 1)],
                    "fn": float(b[m - 1]),
                    "fx": 0.0,
                    "fy": -float(b[m - 1]),
                }
            )
    c = pd.DataFrame(cons)
    if not tangential:
        c = c.drop(columns=["fx", "fy"])
    return Snapshot.from_pandas(pd.DataFrame(parts), c, Box([-1, -1], [n + 2, n + 2], False))


@pytest.mark.parametrize("vectors", [False, True])
def test_stress_of_static_packing_equals_wall_force_over_area(vectors):
    a, b = [1.0, 2.0, 3.0, 4.0], [5.0, 1.0, 1.0, 2.0]
    snap = _walled_square(a, b, tangential=vectors)
    s = stress_tensor(snap).to_numpy()
    # Force on the right wall (x = 5) is sum(a) over its length between the
    # bottom and top walls' centre lines, 5 (y = 0 .. 5); likewise the top wall.
    np.testing.assert_allclose(s, [[sum(a) / 5, 0], [0, sum(b) / 5]], atol=1e-12)
    # Compression is positive.
    assert s[0, 0] > 0
    # A particle mask of all particles with volume 25 gives the same tensor.
    allp = np.ones(snap.n_particles, bool)
    np.testing.assert_allclose(stress_tensor(snap, allp, volume=25.0).to_numpy(), s, atol=1e-12)


def test_stress_virial_identity_on_lattice_sample():
    # Grains of the bundled lattice are in equilibrium, so -sum_c f (x) l equals
    # sum over wall particles of (total force on w) (x) x_w (virial theorem).
    snap = cn.datasets.load("lattice-2d")[1]
    p = snap.particles.set_index("id")
    F = {w: np.zeros(2) for w in p.index[p.wall]}
    for i, j, fn, nx, ny in zip(
        snap.contacts.i,
        snap.contacts.j,
        snap.contacts.fn,
        snap.contacts.nx,
        snap.contacts.ny,
        strict=True,
    ):
        if p.wall[i] and p.wall[j]:
            continue
        f_on_i = -fn * np.array([nx, ny])
        if p.wall[i]:
            F[i] += f_on_i
        if p.wall[j]:
            F[j] -= f_on_i
    want = sum(np.outer(F[w], [p.x[w], p.y[w]]) for w in F)
    got = stress_tensor(snap, volume=1.0).to_numpy()
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-6)
    # Same sum through the per-particle form with every particle in the region.
    reg = stress_tensor(snap, ([-1, -1], [20, 20]), volume=1.0).to_numpy()
    np.testing.assert_allclose(reg, got, rtol=1e-9, atol=1e-6)


def test_stress_of_triangular_lattice_interior():
    # Each interior grain has 6 contacts of force f at arm a/2: sigma = sqrt(3) f / a * I
    # over the cell area sqrt(3)/2 a^2 per grain.
    snap = cn.datasets.load("lattice-2d")[0]
    a = 0.995
    f = float(np.median(snap.contacts.fn))
    grains = ~snap.particles["wall"].to_numpy()
    V = grains.sum() * np.sqrt(3) / 2 * a**2
    s = stress_tensor(snap, grains, volume=V).to_numpy()
    np.testing.assert_allclose(s, np.sqrt(3) * f / a * np.eye(2), rtol=1e-9, atol=1e-6)


def test_stress_rejects_bad_region():
    snap = cn.datasets.load("lattice-2d")[0]
    with pytest.raises(ValueError, match="region"):
        stress_tensor(snap, np.ones(3, bool))
    with pytest.raises(ValueError, match="region"):
        stress_tensor(snap, ([0, 0], [-1, 1]))


def _rotated_chains(angle_deg):
    """Horizontal chains (fn = 3) linked by sparse vertical contacts (fn = 1), rotated by ``angle``."""
    n = 8
    th = np.radians(angle_deg)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    idx = np.array([(m, q) for q in range(n) for m in range(n)], dtype=float)
    x = idx @ R.T + 20
    ids = np.arange(len(x))
    cons = []
    for q in range(n):
        for m in range(n - 1):
            cons.append((q * n + m, q * n + m + 1, 3.0))
    for q in range(n - 1):
        for m in range(q % 3, n, 3):  # staggered: no two vertical contacts in line
            cons.append((q * n + m, (q + 1) * n + m, 1.0))
    parts = pd.DataFrame({"id": ids, "x": x[:, 0], "y": x[:, 1], "radius": 0.5})
    return Snapshot.from_pandas(
        parts, pd.DataFrame(cons, columns=["i", "j", "fn"]), Box([0, 0], [40, 40], False)
    )


@pytest.mark.parametrize("angle", [0.0, 30.0, 115.0])
def test_alignment_of_rotated_chains(angle):
    snap = _rotated_chains(angle)
    t = alignment(snap, 0.9, seed_fraction=1.0).to_frame().set_index("fabric")
    np.testing.assert_allclose(t["angle_deg"], [0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(t["stress_dir_deg"], [angle % 180] * 2, atol=1e-6)
    np.testing.assert_allclose(t["fabric_dir_deg"], [angle % 180] * 2, atol=1e-6)
    # At r = 0.9 clusters are the straight chains only: fully anisotropic.
    assert t.loc["clusters", "anisotropy"] == pytest.approx(1.0)
    assert t.loc["contacts", "anisotropy"] < 1.0


def test_cluster_fabric_reproducible_and_pooled():
    ds = cn.datasets.load("lattice-2d")
    f1 = fabric_tensor(ds, "clusters", 0.6, seed=5)
    f2 = fabric_tensor(ds, "clusters", 0.6, seed=5)
    np.testing.assert_array_equal(f1.tensor, f2.tensor)
    assert np.trace(f1.tensor) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="needs the linearity"):
        fabric_tensor(ds, "clusters")


def test_stress_matches_lammps_pressure_of_bundled_sample():
    # LAMMPS's thermo Press (2-D, static, T ~ 0) is the pair virial over the box area,
    # every pair counted (wall-wall too): -trace(sum f (x) l) / (2 A).
    ds = cn.datasets.load("lammps-compress-2d")
    log = (
        (cn.datasets.path("lammps-compress-2d").parent / "log.compress2d").read_text().splitlines()
    )
    press = {}
    for k, line in enumerate(log):
        if line.split()[:1] == ["Step"] and "Press" in line:
            col = line.split().index("Press")
            for row in log[k + 1 :]:
                f = row.split()
                if not f or not f[0].isdigit():
                    break
                press[int(f[0])] = float(f[col])
    checked = 0
    for snap in ds:
        if snap.frame in press:
            s = stress_tensor(snap, include_wall_wall=True, volume=snap.box.volume).to_numpy()
            assert np.trace(s) / 2 == pytest.approx(press[snap.frame], rel=1e-6)
            checked += 1
    assert checked >= 1


def test_alignment_pools_frames_like_fabric_tensor():
    ds = cn.datasets.load("lammps-compress-2d")
    t = alignment(ds, 0.7, seed=3).to_frame().set_index("fabric")
    assert t.loc["clusters", "anisotropy"] == pytest.approx(
        fabric_tensor(ds, "clusters", 0.7, seed=3).anisotropy
    )
    assert t.loc["contacts", "anisotropy"] == pytest.approx(fabric_tensor(ds).anisotropy)
    sig = np.mean([stress_tensor(s).to_numpy() for s in ds], axis=0)
    w = np.linalg.eigvalsh(0.5 * (sig + sig.T))  # the symmetric part (tangential forces)
    assert t.loc["contacts", "stress_anisotropy"] == pytest.approx(
        (w[1] - w[0]) / (np.trace(sig) / 2)
    )
    assert ((t["angle_deg"] >= 0) & (t["angle_deg"] <= 90)).all()
