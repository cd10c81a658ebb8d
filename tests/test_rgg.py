"""Random geometric graphs: geometry, mean degree, boundary sets (contactnet._rgg)."""

import math

import numpy as np
import pytest

from contactnet._rgg import connection_distance, expected_mean_degree, rgg


def _mean_degree(g):
    return 2.0 * g.n_contacts / g.n_particles


def test_connection_distance_solves_eq_s16():
    R = connection_distance(0.6363, 6.0)
    assert 0.6363 * math.pi * R**2 == pytest.approx(6.0, rel=1e-12)
    R3 = connection_distance(0.5, 6.0, dim=3)
    assert 0.5 * 4 / 3 * math.pi * R3**3 == pytest.approx(6.0, rel=1e-12)


@pytest.mark.parametrize("periodic", [False, True])
def test_contacts_are_exactly_the_pairs_within_R(periodic):
    g = rgg(6, seed=3, periodic=periodic)
    R = connection_distance(0.6363, 6.0)
    x = g.positions
    d = x[:, None, :] - x[None, :, :]
    if periodic:
        side = 6 * R
        d -= side * np.round(d / side)
    dist = np.linalg.norm(d, axis=2)
    iu = np.triu_indices(len(x), 1)
    brute = {(int(a), int(b)) for a, b, dd in zip(*iu, dist[iu], strict=True) if dd <= R}
    got = set(zip(g.contacts["i"].tolist(), g.contacts["j"].tolist(), strict=True))
    assert got == brute
    assert np.allclose(g.particles["radius"], R / 2)
    # Normals point from i to j through the minimum image.
    ci, cj = g.contact_index()
    n = g.normals
    dij = g.box.minimum_image(x[cj] - x[ci])
    assert np.allclose(n, dij / np.linalg.norm(dij, axis=1)[:, None])
    assert g.contacts["fn"].isna().all() and not g.has_forces
    assert not g.particles["wall"].any()


def test_fixed_number_of_points_is_density_times_area():
    for L, dim in ((10, 2), (23.5, 2), (6, 3)):
        g = rgg(L, seed=0, dim=dim)
        R = connection_distance(0.6363, 6.0, dim)
        assert g.n_particles == round(0.6363 * (L * R) ** dim)
        assert np.allclose(g.box.lengths, L * R)


def test_poisson_number_of_points():
    L = 5
    mean = 0.6363 * (L * connection_distance(0.6363, 6.0)) ** 2
    n = np.array([rgg(L, seed=s, n_points="poisson").n_particles for s in range(200)])
    # Poisson: mean and variance both equal `mean`; 4 standard errors.
    assert abs(n.mean() - mean) < 4 * math.sqrt(mean / n.size)
    assert n.var(ddof=1) == pytest.approx(mean, rel=0.35)


@pytest.mark.parametrize(
    ("L", "dim", "periodic", "n_conf"),
    [(20, 2, False, 40), (12, 2, True, 40), (7, 3, False, 40), (6, 3, True, 40)],
)
def test_mean_degree_within_statistical_error(L, dim, periodic, n_conf):
    k = np.array([_mean_degree(rgg(L, dim=dim, periodic=periodic, seed=s)) for s in range(n_conf)])
    want = expected_mean_degree(L, dim=dim, periodic=periodic)
    se = k.std(ddof=1) / math.sqrt(n_conf)
    assert abs(k.mean() - want) < 4 * se
    if periodic:
        # Fully periodic, the expectation is the requested <k> times
        # (N - 1) / (rho V): one point fewer to connect to, N rounded.
        n = rgg(L, dim=dim, periodic=True, seed=0).n_particles
        vol = (L * connection_distance(0.6363, 6.0, dim)) ** dim
        assert want == pytest.approx(6.0 * (n - 1) / (0.6363 * vol), rel=1e-12)


def test_expected_mean_degree_tends_to_requested_value():
    assert expected_mean_degree(4000) == pytest.approx(6.0, rel=2e-3)
    assert expected_mean_degree(10) < expected_mean_degree(40) < 6.0
    # A Monte-Carlo check of the square's pair probability, independent of rgg.
    rng = np.random.default_rng(0)
    t = 0.3
    a, b = rng.random((2, 400_000, 2))
    mc = (np.linalg.norm(a - b, axis=1) <= t).mean()
    assert mc == pytest.approx(
        math.pi * t**2 - 8 / 3 * t**3 + t**4 / 2, abs=4 * math.sqrt(mc / 4e5)
    )
    a, b = rng.random((2, 400_000, 3))
    mc = (np.linalg.norm(a - b, axis=1) <= t).mean()
    want = 4 / 3 * math.pi * t**3 - 1.5 * math.pi * t**4 + 1.6 * t**5 - t**6 / 6
    assert mc == pytest.approx(want, abs=4 * math.sqrt(mc / 4e5))


@pytest.mark.parametrize("boundary", [1.0, 0.5, 2.0])
def test_boundary_sets_are_points_within_boundary_R_of_each_face(boundary):
    L = 12
    g = rgg(L, seed=7, boundary=boundary)
    R = connection_distance(0.6363, 6.0)
    x = g.positions
    ids = g.particles["id"].to_numpy()
    sides = g.wall_sides()
    assert sorted(sides) == [0, 1]
    for ax in (0, 1):
        lo, hi = sides[ax]
        assert set(lo.tolist()) == set(ids[x[:, ax] <= boundary * R].tolist())
        assert set(hi.tolist()) == set(ids[x[:, ax] >= L * R - boundary * R].tolist())
        assert lo.size > 0 and hi.size > 0
    # A corner point sits on two faces.
    corner = ids[(x[:, 0] <= boundary * R) & (x[:, 1] <= boundary * R)]
    assert set(corner.tolist()) <= set(sides[0][0].tolist()) & set(sides[1][0].tolist())


def test_periodic_axes_have_no_boundary_sets():
    g = rgg(10, seed=1, periodic=(True, False))
    sides = g.wall_sides()
    assert sorted(sides) == [1]
    assert list(g.box.periodic) == [True, False]
    assert rgg(10, seed=1, periodic=True).wall_sides() == {}
    g3 = rgg(5, seed=1, dim=3, periodic=(True, True, False))
    assert sorted(g3.wall_sides()) == [2]


def test_same_seed_same_graph():
    a, b, c = rgg(8, seed=11), rgg(8, seed=11), rgg(8, seed=12)
    assert a.equals(b)
    assert not a.contacts[["i", "j"]].equals(c.contacts[["i", "j"]])


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(L=0),
        dict(L=5, density=-1),
        dict(L=5, mean_degree=0),
        dict(L=5, dim=4),
        dict(L=5, boundary=0),
        dict(L=5, n_points="grid"),
        dict(L=float("nan")),
    ],
)
def test_bad_parameters(kwargs):
    with pytest.raises(ValueError):
        rgg(**kwargs)
