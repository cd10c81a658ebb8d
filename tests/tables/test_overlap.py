"""find_contacts: contacts from particle overlaps (docs/positions-only.md).

Analytic packings, brute force over the periodic images, and the engines' own
contact lists on the bundled samples.
"""

import itertools

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, ContactnetError, DataError, ParameterError, Snapshot, ValidationError
from contactnet.tables._overlap import _image_pairs, _widths, candidate_pairs


def pairs_of(s: Snapshot) -> set:
    return set(zip(s.contacts["i"].tolist(), s.contacts["j"].tolist()))


def lattice(n, radius, periodic=False):
    """An n x n square lattice of spacing 1, ids row by row from 1."""
    gx, gy = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    p = pd.DataFrame(
        {
            "id": np.arange(1, n * n + 1),
            "x": gx.ravel() + 0.5,
            "y": gy.ravel() + 0.5,
            "radius": radius,
        }
    )
    return Snapshot.from_pandas(p, None, Box([0, 0], [n, n], periodic))


def four_neighbour_bonds(n, periodic=False) -> set:
    out = set()
    for row, col in itertools.product(range(n), range(n)):
        k = row * n + col + 1
        for dr, dc in ((0, 1), (1, 0)):
            r2, c2 = row + dr, col + dc
            if periodic:
                r2, c2 = r2 % n, c2 % n
            elif r2 >= n or c2 >= n:
                continue
            m = r2 * n + c2 + 1
            out.add((min(k, m), max(k, m)))
    return out


# ---------------------------------------------------------------- analytic
@pytest.mark.parametrize("periodic", [False, True])
def test_square_lattice_of_touching_discs_gives_its_four_neighbour_bonds(periodic):
    n, eps = 6, 1e-9
    g = cn.find_contacts(lattice(n, 0.5 + eps, periodic))
    assert pairs_of(g) == four_neighbour_bonds(n, periodic)
    assert g.n_contacts == (2 * n * n if periodic else 2 * n * (n - 1))
    c = g.contacts
    # unit normals along the lattice axes, from i to j (through the minimum image)
    np.testing.assert_allclose(np.abs(c[["nx", "ny"]].to_numpy()).sum(axis=1), 1.0)
    assert (c["nz"] == 0).all() and (c["cz"] == 0).all()
    np.testing.assert_allclose(c["overlap"], 2 * eps, atol=1e-12)
    assert c["fn"].isna().all() and c["ft"].isna().all() and not g.has_forces
    # the contact point is midway between the two centres (equal radii)
    x = g.positions
    ci, cj = g.contact_index()
    mid = g.box.wrap(x[ci] + 0.5 * g.box.minimum_image(x[cj] - x[ci]))
    np.testing.assert_allclose(c[["cx", "cy"]].to_numpy(), mid, atol=1e-9)


def test_exactly_touching_is_not_overlapping_unless_a_tolerance_allows_it():
    s = lattice(3, 0.5)  # d == r_i + r_j exactly
    assert cn.find_contacts(s).n_contacts == 0
    assert pairs_of(cn.find_contacts(s, tolerance=1e-12)) == four_neighbour_bonds(3)


def test_three_discs_in_a_row_with_a_gap_beyond_the_tolerance():
    p = pd.DataFrame({"id": [1, 2, 3], "x": [1.0, 1.9, 3.0], "y": [1.0, 1.0, 1.0], "radius": 0.5})
    s = Snapshot.from_pandas(p, None, Box([0, 0], [4, 2]))
    # 1-2 overlap by 0.1, 2-3 are 0.1 apart
    assert pairs_of(cn.find_contacts(s)) == {(1, 2)}
    assert pairs_of(cn.find_contacts(s, tolerance=0.05)) == {(1, 2)}
    g = cn.find_contacts(s, tolerance=0.15)
    assert pairs_of(g) == {(1, 2), (2, 3)}
    np.testing.assert_allclose(g.contacts["overlap"], [0.1, -0.1])
    np.testing.assert_allclose(g.contacts["nx"], [1.0, 1.0])
    np.testing.assert_allclose(g.contacts["cx"], [1.45, 2.45])


def test_periodic_pair_across_the_boundary():
    p = pd.DataFrame({"id": [1, 2], "x": [9.8, 0.3], "y": [1.0, 1.0], "radius": [0.5, 0.5]})
    s = Snapshot.from_pandas(p, None, Box([0, 0], [10, 2], [True, False]))
    g = cn.find_contacts(s)
    assert pairs_of(g) == {(1, 2)}
    row = g.contacts.iloc[0]
    assert (row.nx, row.ny) == pytest.approx((1.0, 0.0))  # from 1 to 2 through the image, +x
    assert row.overlap == pytest.approx(0.5)
    assert row.cx == pytest.approx(0.05)  # 9.8 + 0.25 = 10.05, wrapped
    # the same pair in a box that is not periodic is 9.5 apart
    assert cn.find_contacts(Snapshot.from_pandas(p, None, Box([0, 0], [10, 2]))).n_contacts == 0


def test_walls_and_snapshot_metadata_are_kept_and_old_contacts_replaced():
    p = pd.DataFrame(
        {
            "id": [5, 7, 9],
            "x": [0.5, 1.4, 2.3],
            "y": [0.5] * 3,
            "radius": 0.5,
            "wall": [True, True, False],
            "vx": [0.0, 0.0, 1.0],
        }
    )
    c = pd.DataFrame({"i": [5], "j": [9], "fn": [1.0], "ft": [0.0]})
    s = Snapshot.from_pandas(
        p, c, Box([0, 0], [3, 1]), frame=12, time=0.5, source="mine", check_normals=False
    )
    g = cn.find_contacts(s)
    assert pairs_of(g) == {(5, 7), (7, 9)}  # the wall-wall pair is kept, as in engine tables
    assert g.network_mask().tolist() == [False, True]
    assert g.particles.equals(s.particles) and g.box == s.box
    assert (g.frame, g.time, g.source) == (12, 0.5, "mine")
    assert (g.contacts["frame"] == 12).all()
    g.validate()


def test_force_statistics_refuse_position_only_contacts():
    g = cn.find_contacts(lattice(4, 0.5 + 1e-9))
    with pytest.raises(ContactnetError, match=r"mean_force needs contact forces.*all NaN"):
        cn.mean_force(g)
    with pytest.raises(ContactnetError, match="needs contact forces"):
        cn.force_distribution(g)


def test_bad_tolerance_and_snapshot():
    s = lattice(2, 0.5)
    with pytest.raises(
        ParameterError,
        match=r"^The 'tolerance' parameter of find_contacts must be >= 0\. "
        r"Got -1 instead\.$",
    ):
        cn.find_contacts(s, tolerance=-1)
    with pytest.raises(ParameterError, match="finite"):
        cn.find_contacts(s, tolerance=float("nan"))
    with pytest.raises(TypeError, match="'tolerance' parameter of find_contacts"):
        cn.find_contacts(s, tolerance="0.1")
    with pytest.raises(TypeError, match="'snapshot' parameter of find_contacts"):
        cn.find_contacts(s.particles)


def test_contact_distance_beyond_half_the_periodic_box_is_refused():
    with pytest.raises(DataError, match="half the shortest periodic width"):
        cn.find_contacts(lattice(3, 0.5, periodic=True), tolerance=0.6)


def test_coincident_particles_are_a_validation_error():
    p = pd.DataFrame({"id": [1, 2], "x": [1.0, 1.0], "y": [1.0, 1.0], "radius": 0.5})
    with pytest.raises(ValidationError, match="zero distance") as e:
        cn.find_contacts(Snapshot.from_pandas(p, None, Box([0, 0], [2, 2])))
    assert e.value.problem == "coincident"


def test_no_pairs_and_a_single_particle():
    p = pd.DataFrame({"id": [1], "x": [1.0], "y": [1.0], "radius": 0.5})
    g = cn.find_contacts(Snapshot.from_pandas(p, None, Box([0, 0], [2, 2])))
    assert g.n_contacts == 0 and list(g.contacts.columns)[-4:] == ["overlap", "cx", "cy", "cz"]


# ------------------------------------------------- brute force, any box
def brute_pairs(x, r, box, tol):
    """Every pair with a periodic image closer than r_i + r_j + tol (all 3^p images)."""
    h = box.matrix
    shifts = [
        h @ np.array(k)
        for k in itertools.product(*[(-1, 0, 1) if p else (0,) for p in box.periodic])
    ]
    n = len(x)
    a, b = np.triu_indices(n, 1)
    d = np.full(a.size, np.inf)
    for s in shifts:
        d = np.minimum(d, np.linalg.norm(x[b] - x[a] + s, axis=1))
    keep = d < r[a] + r[b] + tol
    return set(zip(a[keep].tolist(), b[keep].tolist()))


def random_packing(rng, n, box):
    f = rng.random((n, box.dim))
    x = f @ box.matrix.T + box.lo
    r = rng.uniform(0.3, 0.6, n)
    p = {"id": np.arange(n) * 3 + 2, "radius": r}
    for k, a in enumerate("xyz"[: box.dim]):
        p[a] = x[:, k]
    return Snapshot.from_pandas(pd.DataFrame(p), None, box)


BOXES = {
    "2d-closed": Box([0, 0], [8, 6]),
    "2d-periodic-x": Box([-1, 0], [7, 6], [True, False]),
    "2d-triclinic": Box([0, 0], [8, 7], [True, True], tilt=[2.5]),
    "2d-triclinic-negative-tilt": Box([0, 0], [8, 7], [True, True], tilt=[-3.0]),
    "3d-periodic-xy": Box([0, 0, 0], [6, 5, 7], [True, True, False]),
    "3d-triclinic": Box([0, 0, 0], [6, 6, 6], True, tilt=[1.5, -1.0, 2.0]),
    "3d-triclinic-periodic-x": Box(
        [0, 0, 0], [6, 6, 6], [True, False, False], tilt=[1.5, -1.0, 2.0]
    ),
}


@pytest.mark.parametrize("name", list(BOXES))
@pytest.mark.parametrize("tol", [0.0, 0.2])
def test_matches_brute_force_over_the_images(name, tol):
    box = BOXES[name]
    rng = np.random.default_rng(len(name))
    s = random_packing(rng, 120 if box.dim == 2 else 200, box)
    r = s.particles["radius"].to_numpy()
    ids = s.particles["id"].to_numpy()
    want = {(int(ids[a]), int(ids[b])) for a, b in brute_pairs(s.positions, r, box, tol)}
    g = cn.find_contacts(s, tolerance=tol)
    assert len(want) > 20
    assert pairs_of(g) == want
    g.validate()  # normals agree with the positions through the minimum image


def test_image_search_equals_the_periodic_tree_in_an_orthogonal_box():
    box = Box([0, 0, 0], [6, 5, 7], [True, True, False])
    s = random_packing(np.random.default_rng(3), 300, box)
    a = candidate_pairs(s.positions, box, 1.3)
    b = _image_pairs(s.positions, box, 1.3, _widths(box))
    d = np.linalg.norm(box.minimum_image(s.positions[a[:, 1]] - s.positions[a[:, 0]]), axis=1)
    e = np.linalg.norm(box.minimum_image(s.positions[b[:, 1]] - s.positions[b[:, 0]]), axis=1)
    near = {tuple(p) for p in a[d <= 1.3].tolist()}
    assert near == {tuple(p) for p in b[e <= 1.3].tolist()} and len(near) > 100


# ------------------------------------------- the engines' own contact lists
SAMPLES = [
    "lammps-compress-2d",
    "lammps-settle-3d",
    "liggghts-compress-2d",
    "yade-compress-2d",
    "lammps-triclinic-2d",
    "liggghts-settle-3d",
    "yade-settle-3d",
]


def engine_overlapping(s: Snapshot) -> np.ndarray:
    """Rows of the engine's contacts whose particles overlap, d < r_i + r_j (own minimum image)."""
    ids = s.particles["id"].to_numpy()
    row = {int(k): q for q, k in enumerate(ids)}
    ci = np.array([row[int(k)] for k in s.contacts["i"]], dtype=np.int64)
    cj = np.array([row[int(k)] for k in s.contacts["j"]], dtype=np.int64)
    x = s.positions
    r = s.particles["radius"].to_numpy()
    h = s.box.matrix
    f = (x[cj] - x[ci]) @ np.linalg.inv(h).T
    per = s.box.periodic
    f[:, per] -= np.round(f[:, per])
    d = np.linalg.norm(f @ h.T, axis=1)
    return d < r[ci] + r[cj]


@pytest.mark.parametrize("name", SAMPLES)
@pytest.mark.filterwarnings(
    "ignore::contactnet.NoWallsWarning"
)  # settled beds have no top wall; r* is compared
def test_engine_contacts_that_overlap_are_found_exactly(name):
    ds = cn.datasets.load(name)
    same = 0
    for s in ds:
        touching = engine_overlapping(s)
        g = cn.find_contacts(s)
        engine = s.contacts[touching]
        same += pairs_of(g) == set(zip(engine["i"].tolist(), engine["j"].tolist()))
        # geometry only: the same pairs with normals from the same positions give the same network
        ref = Snapshot.from_pandas(s.particles, engine[["i", "j"]], s.box, s.frame)
        a, b = cn.LinearityNetwork(g), cn.LinearityNetwork(ref)
        assert a.threshold() == b.threshold()
        assert a.thresholds("cluster") == b.thresholds("cluster")
        for u, v in zip(a.edges, b.edges):
            np.testing.assert_array_equal(u, v)
    print(f"{name}: identical contact sets in {same}/{len(ds)} frames")
    assert same == len(ds)
