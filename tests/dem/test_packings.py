"""Many-particle physics of the DEM: energy, equilibrium, packing fraction, Janssen, determinism."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from contactnet.dem import ContactModel, System, isotropic_compression, silo, uniaxial_compression


@pytest.fixture(scope="module")
def packing():
    """A 2-D isotropic compression at the paper's stress, brought to rest."""
    ds = isotropic_compression(
        200,
        dim=2,
        seed=3,
        stress=2.45,
        ramp_time=10.0,
        max_time=60.0,
        ke_threshold=1e-14,
        settle_drag=2.0,
        progress=False,
    )
    return ds


def _gas(seed, gravity, n=40, friction=True):
    rng = np.random.default_rng(seed)
    model = ContactModel(mu=0.5 if friction else 0.0)
    s = System(2, [0, 0], [12, 12], model=model, gravity=gravity)
    for ax, c in [(0, -0.5), (0, 12.5), (1, -0.5), (1, 12.5)]:
        g = s.add_wall_group()
        t = np.arange(-1.0, 14.0, 1.0)
        pts = np.zeros((t.size, 2))
        pts[:, ax] = c
        pts[:, 1 - ax] = t
        s.add_particles(pts, 0.5, wall=g)
    grid = np.stack(np.meshgrid(np.arange(1.0, 11.5, 1.6), np.arange(1.0, 11.5, 1.6)), -1).reshape(
        -1, 2
    )
    x = grid[rng.choice(len(grid), n, replace=False)]
    s.add_particles(x, rng.uniform(0.4, 0.6, n), v=rng.normal(0, 3.0, (n, 2)))
    return s


def _energy(s):
    return s.kinetic_energy(per_particle=False, rotational=True) + s.potential_energy()


@pytest.mark.parametrize("gravity", [None, [0.0, -1.0]])
def test_energy_never_increases_without_forcing(gravity):
    s = _gas(1, gravity)
    e0 = _energy(s)
    energies = [e0]
    for _ in range(150):
        s.run(20)
        energies.append(_energy(s))
    e = np.array(energies)
    rises = np.diff(e)
    # Velocity Verlet conserves a shadow energy: the sampled energy of a
    # spring of frequency w wobbles by ~ (w dt)^2 / 8 ~ 5e-4 of the energy in
    # contact (w dt = pi/50 at the paper's step), far below the total. Any real
    # energy source would show up as a systematic rise.
    assert rises.max() < 1e-3 * e0
    assert e[-1] < 0.9 * e0  # and the dashpots and sliders did dissipate


def test_frictionless_elastic_limit_conserves_energy():
    # gamma = 0, mu = 0: a conservative system; the energy must stay constant (Verlet, bounded error)
    rng = np.random.default_rng(0)
    s = System(2, [0, 0], [10, 10], periodic=True, model=ContactModel(gamma_n=0.0, mu=0.0))
    grid = np.stack(np.meshgrid(np.arange(0.5, 10, 1.25), np.arange(0.5, 10, 1.25)), -1).reshape(
        -1, 2
    )
    s.add_particles(grid, 0.5, v=rng.normal(0, 1.0, grid.shape))
    e0 = _energy(s)
    es = []
    for _ in range(100):
        s.run(20)
        es.append(_energy(s))
    assert np.max(np.abs(np.array(es) / e0 - 1)) < 2e-3


def _residuals(snap):
    """Net contact force and torque on every particle, from the contacts table alone."""
    p, c = snap.particles, snap.contacts
    ci, cj = snap.contact_index()
    f = c[["fx", "fy", "fz"]].to_numpy()
    n = c[["nx", "ny", "nz"]].to_numpy()
    r = p["radius"].to_numpy()
    ov = c["overlap"].to_numpy()
    force = np.zeros((len(p), 3))
    np.add.at(force, ci, f)
    np.add.at(force, cj, -f)
    # contact point on the line of centres; torque = lever arm x force
    torque = np.zeros((len(p), 3))
    np.add.at(torque, ci, np.cross((r[ci] - ov / 2)[:, None] * n, f))
    np.add.at(torque, cj, np.cross(-(r[cj] - ov / 2)[:, None] * n, -f))
    return force, torque


def test_static_packing_force_and_torque_balance(packing):
    assert packing.provenance["static"]
    snap = packing[len(packing) - 1]
    c = snap.contacts
    grains = ~snap.particles["wall"].to_numpy()
    force, torque = _residuals(snap)
    fmean = c["fn"].mean()
    assert np.abs(force[grains]).max() / fmean < 1e-3
    rmean = snap.particles["radius"][grains].mean()
    assert np.abs(torque[grains]).max() / (fmean * rmean) < 1e-3
    # table consistency: fn and ft are the normal and tangential parts of (fx, fy, fz)
    f = c[["fx", "fy", "fz"]].to_numpy()
    n = c[["nx", "ny", "nz"]].to_numpy()
    fn = -np.einsum("ij,ij->i", f, n)  # force on i points away from j when compressive
    np.testing.assert_allclose(np.maximum(fn, 0), c["fn"], atol=1e-9 * fmean)
    np.testing.assert_allclose(
        np.linalg.norm(f + fn[:, None] * n, axis=1), c["ft"], atol=1e-9 * fmean
    )
    assert np.all(c["ft"] <= 0.5 * c["fn"] + 1e-9 * fmean)  # Coulomb in the table


def _interior_area_fraction(snap, margin):
    """Covered fraction of a grid over the box interior, ``margin`` d_p inside the wall surfaces."""
    p = snap.particles
    walls = p["wall"].to_numpy()
    x = p[["x", "y"]].to_numpy()
    r = p["radius"].to_numpy()
    lo = np.empty(2)
    hi = np.empty(2)
    g = ~walls
    for a in range(2):
        # wall particles of the two walls normal to this axis: the ones beyond the grains
        lo[a] = x[g, a].min() - r[g].max()
        hi[a] = x[g, a].max() + r[g].max()
    h = 0.02
    gx, gy = np.meshgrid(
        np.arange(lo[0] + margin, hi[0] - margin, h), np.arange(lo[1] + margin, hi[1] - margin, h)
    )
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    tree = cKDTree(x[g])
    d, k = tree.query(pts, k=4)
    covered = np.any(d < r[g][k], axis=1)
    return covered.mean(), pts.shape[0] * h * h


def test_isotropic_compression_area_fraction_near_paper(packing):
    # The paper reports 0.8132 for 12,500 grains (L = 100 d_p) at sigma = 2.45.
    # With 200 grains (L ~ 15 d_p) the grains next to the bumpy walls pack
    # less densely, so the whole-box fraction is lower (0.79 here; 1000
    # grains give 0.809): measure the interior, two grain diameters inside
    # the walls, where the bulk value should hold. Its statistical spread:
    # ~ 120 grains in the window give sqrt(120) ~ 11 grains' worth of number
    # fluctuation at most, ~ 1 % of the area, so allow +-0.02.
    phi_box = packing.provenance["packing_fraction"]
    snap = packing[len(packing) - 1]
    phi_in, area = _interior_area_fraction(snap, 2.0)
    assert area > 80
    assert 0.77 < phi_box < 0.83
    assert abs(phi_in - 0.8132) < 0.02


def _force_on(snap, ids):
    """Total contact force (x, y, z) on the particles ``ids``, from the contacts table."""
    c = snap.contacts
    f = c[["fx", "fy", "fz"]].to_numpy()  # force on i from j
    on_i = np.isin(c["i"].to_numpy(), ids)
    on_j = np.isin(c["j"].to_numpy(), ids)
    return f[on_i].sum(axis=0) - f[on_j].sum(axis=0)


def test_compression_wall_stress_matches_target(packing):
    # At rest each wall piston is in force balance: the grains push it with the
    # applied force, sigma times its face, the distance between the surfaces of
    # the two perpendicular walls (wall particles have radius 1/2, d_p = 1).
    snap = packing[len(packing) - 1]
    p = snap.particles.set_index("id")
    sides = snap.wall_sides()
    spans = {}
    for ax, (low, high) in sides.items():
        col = "xy"[ax]
        spans[ax] = (p.loc[high, col].mean() - 0.5) - (p.loc[low, col].mean() + 0.5)
    for ax, (low, high) in sides.items():
        face = spans[1 - ax]
        assert -_force_on(snap, low)[ax] / face == pytest.approx(2.45, rel=1e-3)
        assert _force_on(snap, high)[ax] / face == pytest.approx(2.45, rel=1e-3)
    # and the box stays nearly square
    assert max(spans.values()) / min(spans.values()) < 1.2


@pytest.mark.filterwarnings(
    "ignore:uniaxial_compression. not at rest:RuntimeWarning"
)  # 1.5 time units
def test_same_seed_same_result():
    kw = dict(n_particles=40, dim=2, ramp_time=1.0, max_time=1.5, progress=False)
    a = uniaxial_compression(seed=5, **kw)
    b = uniaxial_compression(seed=5, **kw)
    c = uniaxial_compression(seed=6, **kw)
    assert a[0].equals(b[0])
    assert not a[0].particles.equals(c[0].particles)


def test_neighbour_list_finds_every_contact_periodic():
    # dense random discs in a periodic box with only 2 cells along x: compare with brute force
    rng = np.random.default_rng(2)
    n = 300
    s = System(2, [0, 0], [3.0, 60.0], periodic=[True, True], model=ContactModel())
    x = rng.uniform([0, 0], [3.0, 60.0], (n, 2))
    r = rng.uniform(0.3, 0.5, n)
    s.add_particles(x, r)
    c = s.contact_arrays()
    got = set(zip(c["i"].tolist(), c["j"].tolist(), strict=True))
    want = set()
    for i in range(n):
        d = x[i] - x[i + 1 :]
        d -= np.array([3.0, 60.0]) * np.round(d / np.array([3.0, 60.0]))
        hit = np.flatnonzero(np.linalg.norm(d, axis=1) < r[i] + r[i + 1 :])
        want |= {(i, i + 1 + k) for k in hit}
    assert got == want and len(want) > 100


# The Janssen test silo: 2W = 6 d_p, 200 grains filled ~ 5.5 widths high (~19 s per seed).
SILO = dict(
    dim=2,
    width=6.0,
    pour_fraction=0.3,
    pour_height=8.0,
    gap=3.0,
    max_time=30.0,
    ke_threshold=1e-10,
    settle_drag=2.0,
    progress=False,
)


def _silo_loads(seed, n_cuts=4):
    """Weight, side-wall and base loads of one test silo, and the load through horizontal cuts.

    ``profile[k]`` is the vertical load transmitted through a horizontal cut at
    depth k/n_cuts of the fill height, L(z) = weight above z - the side walls'
    vertical force on the grains above z, in units of the total weight
    (profile[0] = 0 at the free surface, profile[-1] = the base load).
    """
    ds = silo(200, seed=seed, **SILO)
    snap = ds[0]
    p, c = snap.particles, snap.contacts
    ids, walls = p["id"].to_numpy(), p["wall"].to_numpy()
    x, y = p["x"].to_numpy(), p["y"].to_numpy()
    mass = (2 * p["radius"].to_numpy()) ** 3
    grains = ~walls
    width = SILO["width"]
    side_ids = ids[walls & ((x < 0) | (x > width))]
    base_ids = ids[walls & (y < 0) & (x >= 0) & (x <= width)]
    f = c[["fx", "fy"]].to_numpy()  # force on i from j
    ci, cj = snap.contact_index()
    on_side_i = np.isin(c["i"].to_numpy(), side_ids)
    on_side_j = np.isin(c["j"].to_numpy(), side_ids)
    # vertical force on the side walls at each grain-wall contact, and the grain's height
    fy_side = np.concatenate([f[on_side_i, 1], -f[on_side_j, 1]])
    z_side = np.concatenate([y[cj[on_side_i]], y[ci[on_side_j]]])
    weight = mass[grains].sum()
    top = y[grains].max()
    zs = np.linspace(top, 0.0, n_cuts + 1)  # from the surface down
    load = np.array([mass[grains & (y > z)].sum() + fy_side[z_side > z].sum() for z in zs])
    return dict(
        static=bool(ds.provenance["static"]),
        weight=weight,
        side=-fy_side.sum() / weight,
        base=-_force_on(snap, base_ids)[1] / weight,
        profile=load / weight,
    )


def test_silo_walls_and_base_carry_the_weight():
    # One silo, only what holds seed by seed: static, and the side walls and the
    # base together carry the whole weight. Which share goes to the walls is NOT
    # a per-seed property of this silo: the side walls are lines of unit spheres,
    # grains sit in the gaps, and the walls' vertical load is the small remainder
    # of large normal forces on the bumps (friction barely engaged), so the base
    # share ranged 0.28-1.07 of the weight over seeds 0-15 and the load added per
    # quarter of the height swung by +-0.2 of the weight. Janssen saturation is an
    # ensemble statement: test_silo_janssen_saturation_ensemble (slow).
    r = _silo_loads(2)
    assert r["static"]
    # seeds 0-15: |side + base - 1| <= 1.1e-3 (the residual motion at KE/grain 1e-10)
    assert r["side"] + r["base"] == pytest.approx(1.0, abs=3e-3)
    assert 0.1 < r["base"] < 1.5  # seeds 0-15: 0.28-1.07
    assert r["profile"][-1] == pytest.approx(
        r["base"], abs=3e-3
    )  # the cut below everything is the base


@pytest.mark.slow
def test_silo_janssen_saturation_ensemble():
    # Janssen: friction on the side walls carries part of the weight, so the load
    # through a horizontal cut grows ever more slowly with depth and the base
    # carries well below the weight. Averaged over seeds 0-15 of this silo (this
    # machine): base 0.591 +- 0.052 (standard error) of the weight, 7.9 standard
    # errors below hydrostatic (1) and 4.0 below the bound 0.8; mean load through
    # cuts at depths 0, 1/8, ..., 1 of the fill: 0, 0.13, 0.26, 0.35, 0.49, 0.51,
    # 0.58, 0.56, 0.59 (a plateau from half depth down); the top half adds 0.485 +- 0.050 (hydrostatic ~0.5), the bottom half
    # 0.106 +- 0.079 (hydrostatic ~0.5), 3.1 standard errors below the bound 0.35.
    # Single seeds are a coin flip (3 of seeds 0-7 failed a per-seed version).
    runs = [_silo_loads(seed) for seed in range(16)]
    assert all(r["static"] for r in runs)
    base = np.array([r["base"] for r in runs])
    prof = np.array([r["profile"] for r in runs]).mean(axis=0)  # depth 0, 1/4, 1/2, 3/4, 1
    top_half, bottom_half = prof[2] - prof[0], prof[4] - prof[2]
    assert base.mean() < 0.8
    assert top_half > 0.3  # the upper bed is nearly hydrostatic ...
    assert bottom_half < 0.35  # ... the lower half adds far less: the load saturates
    assert bottom_half < top_half


# seed 0 in the default suite; the other two seeds (~5-8 s each) with the slow tests
@pytest.mark.parametrize(
    "seed", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)]
)
def test_3d_compression_load_is_carried_by_the_bulk_not_a_corner_wedge(seed):
    # A grain pressed into the edge where two rigid bumpy walls meet can lock
    # both (a frictional wedge: the normals to the bumps tilt by up to ~40 deg,
    # the friction cone adds atan(0.5) = 27 deg, more than the 45 deg needed).
    # The locked walls then stop on one or two grains while the others squeeze
    # the box flat. Under an isotropic wall stress an isotropic packing must
    # instead come out nearly cubic, each wall leaning on a layer of grains,
    # none of which carries a large share of the wall's force.
    stress = 2.45
    ds = isotropic_compression(
        120,
        dim=3,
        seed=seed,
        stress=stress,
        ramp_time=10.0,
        max_time=40.0,
        ke_threshold=1e-10,
        settle_drag=2.0,
        progress=False,
    )
    assert ds.provenance["static"]
    snap = ds[len(ds) - 1]
    p, c = snap.particles.set_index("id"), snap.contacts
    sides = snap.wall_sides()
    assert set(sides) == {0, 1, 2}
    spans = {
        ax: (p.loc[hi, "xyz"[ax]].mean() - 0.5) - (p.loc[lo, "xyz"[ax]].mean() + 0.5)
        for ax, (lo, hi) in sides.items()
    }
    assert max(spans.values()) / min(spans.values()) < 1.2
    walls = p.index[p["wall"]]
    gg = ~c["i"].isin(walls) & ~c["j"].isin(walls)
    # a loaded frictional packing has ~d+1 = 4 contacts per non-rattler; here
    # about a third of the grains touch a wall, so >= 2 grain-grain per grain
    assert 2 * gg.sum() / (~p["wall"]).sum() > 2.0
    for ax, pair in sides.items():
        face = np.prod([spans[a] for a in spans if a != ax])
        for ids, inward in zip(pair, (1.0, -1.0), strict=True):
            # at rest the grains push each wall with sigma times its face (to the
            # few 1e-3 left by the pistons' residual motion at KE 1e-10)
            assert -inward * _force_on(snap, ids)[ax] == pytest.approx(stress * face, rel=5e-3)
            on = c["i"].isin(ids) | c["j"].isin(ids)
            grain = np.where(c.loc[on, "i"].isin(ids), c.loc[on, "j"], c.loc[on, "i"])
            per_grain = c.loc[on, "fn"].groupby(grain).sum()
            # a dense layer has ~1.15 grains per d_p^2 against a flat wall; with
            # bumpy walls fewer touch, but far more than the few of a wedge
            assert len(per_grain) > 0.35 * face
            assert per_grain.max() < 0.4 * per_grain.sum()
