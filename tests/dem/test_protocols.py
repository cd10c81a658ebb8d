"""The loading protocols produce canonical tables with the geometry and loading they promise."""

import numpy as np
import pytest

from contactnet import Dataset
from contactnet.dem import (
    ensemble,
    isotropic_compression,
    plane_shear,
    point_force,
    uniaxial_compression,
)


def _check_tables(snap):
    c = snap.contacts
    for col in ("fx", "fy", "fz", "fn", "ft", "overlap"):
        assert col in c.columns
    assert (c["fn"] >= 0).all() and (c["overlap"] > 0).all()
    # the canonical validation passes (normals, i < j, ids)
    snap.validate()


def test_plane_shear_2d_moves_walls_apart_along_x():
    ds = plane_shear(
        80, dim=2, seed=1, ramp_time=1.0, strain=0.2, wall_velocity=1.0, n_frames=2, progress=False
    )
    assert isinstance(ds, Dataset) and len(ds) == 2
    a, b = ds[0], ds[1]
    assert a.box.periodic.tolist() == [True, False]
    _check_tables(b)
    sides = b.wall_sides()
    assert set(sides) == {1}
    p0 = a.particles.set_index("id")
    p1 = b.particles.set_index("id")
    low, high = sides[1]
    # walls translate at -V_w (bottom) and +V_w (top): mean x velocities of the wall particles
    assert p1.loc[low, "vx"].mean() == pytest.approx(-1.0)
    assert p1.loc[high, "vx"].mean() == pytest.approx(1.0)
    assert b.time > a.time
    del p0


def test_point_force_returns_both_states_and_loads_the_surface_grain():
    ds = point_force(
        80,
        dim=2,
        seed=0,
        width=8.0,
        force=1.0,
        pour_fraction=0.3,
        pour_height=6.0,
        gap=3.0,
        max_time=30.0,
        load_time=15.0,
        ke_threshold=1e-11,
        settle_drag=2.0,
        progress=False,
    )
    assert len(ds) == 2
    before, after = ds[0], ds[1]
    k = ds.provenance["loaded_id"]
    for s in (before, after):
        _check_tables(s)
    p = after.particles.set_index("id")
    grains = p[~p["wall"]]
    # the loaded grain is on top near the axis
    assert p.loc[k, "y"] > grains["y"].quantile(0.8)
    # static after loading: the contacts hold the grain against gravity (m g) plus F_L
    c = after.contacts
    on_i = c["i"] == k
    on_j = c["j"] == k
    fy = c.loc[on_i, "fy"].sum() - c.loc[on_j, "fy"].sum()
    m = (2 * p.loc[k, "radius"]) ** 3
    assert fy == pytest.approx(m + 1.0, rel=1e-3)

    # the extra load shows up as a larger total base force
    def base_load(s):
        pp = s.particles
        base = pp.loc[pp["wall"] & (pp["y"] < 0), "id"].to_numpy()
        cc = s.contacts
        return -(cc.loc[cc["i"].isin(base), "fy"].sum() - cc.loc[cc["j"].isin(base), "fy"].sum())

    assert base_load(after) > base_load(before)


@pytest.mark.filterwarnings(
    "ignore:isotropic_compression. not at rest:RuntimeWarning"
)  # 2 time units
def test_ensemble_collects_final_frames_deterministically():
    kw = dict(n_particles=30, dim=2, ramp_time=1.0, max_time=2.0)
    ds = ensemble(isotropic_compression, [3, 4], **kw)
    assert ds.frames.tolist() == [0, 1]
    assert ds.provenance["seeds"] == [3, 4]
    one = isotropic_compression(seed=4, progress=False, **kw)
    last = one[len(one) - 1]
    np.testing.assert_array_equal(
        ds[1].particles[["x", "y"]].to_numpy(), last.particles[["x", "y"]].to_numpy()
    )


def test_bad_parameters_are_rejected():
    from contactnet.errors import ValidationError

    with pytest.raises(ValidationError, match="'dim' parameter"):
        isotropic_compression(10, dim=4)
    with pytest.raises(ValidationError, match="'n_particles' parameter"):
        isotropic_compression(1)


def test_plane_shear_3d_shears_at_the_target_volume_fraction_with_friction():
    target, mu, vw = 0.595, 0.5, 0.5
    ds = plane_shear(
        300,
        dim=3,
        seed=1,
        strain=0.3,
        wall_velocity=vw,
        n_frames=2,
        target_fraction=target,
        progress=False,
    )
    assert ds.provenance["target_reached"]
    a, b = ds[0], ds[1]
    fractions = []
    for snap in (a, b):
        _check_tables(snap)
        p = snap.particles.set_index("id")
        ((low, high),) = snap.wall_sides().values()
        gap = (p.loc[high, "y"].mean() - 0.5) - (p.loc[low, "y"].mean() + 0.5)
        lx = snap.box.hi[0] - snap.box.lo[0]
        lz = snap.box.hi[2] - snap.box.lo[2]
        r = p.loc[~p["wall"], "radius"].to_numpy()
        fractions.append(np.sum(4 / 3 * np.pi * r**3) / (lx * lz * gap))
        # constant volume: walls fixed along y, moving at -+V_w along x
        assert p.loc[low, "vy"].abs().max() == 0 and p.loc[high, "vy"].abs().max() == 0
        assert p.loc[low, "vx"].mean() == pytest.approx(-vw) and p.loc[
            high, "vx"
        ].mean() == pytest.approx(vw)
    # the compression stops on reaching the target: the volume is then that of
    # the target fraction up to one step's worth of piston travel
    assert fractions[0] == pytest.approx(fractions[1], rel=1e-12)
    assert target <= fractions[0] < target + 0.01
    # and the shear is frictional again (Coulomb, some contacts sliding at mu fn)
    c = b.contacts
    loaded = c["fn"] > 1e-3 * c["fn"].mean()
    ratio = c.loc[loaded, "ft"] / c.loc[loaded, "fn"]
    assert ratio.max() <= mu + 1e-9 and ratio.max() > 0.9 * mu


def test_plane_shear_3d_warns_when_the_target_is_out_of_reach():
    # beyond random close packing (0.64) no compression of these spheres gets there
    # (50 grains in a 4 x 4 periodic cross-section jam at 0.625, as 100 in 5 x 5 at 0.633)
    with pytest.warns(RuntimeWarning, match="target_fraction"):
        ds = plane_shear(
            50,
            dim=3,
            seed=1,
            strain=0.05,
            n_frames=1,
            ramp_time=0.2,
            length=4.0,
            target_fraction=0.75,
            progress=False,
        )
    assert ds.provenance["target_reached"] is False


@pytest.mark.parametrize("n, dim", [(200, 3), (300, 3), (60, 3), (200, 2), (1000, 2)])
def test_periodic_boxes_hold_the_loose_state(n, dim):
    # plane_shear(dim=3) with its default 200 grains used to fail: the narrow
    # periodic box had room for 198 lattice sites 1.5 d_p apart
    import math

    from contactnet.dem._build import mean_grain_volume
    from contactnet.dem._protocols import _periodic_box_size

    size = _periodic_box_size(n, dim, 0.595 if dim == 3 else 0.81, 0.1)
    sites = math.prod(int(s // 1.5) for s in size)
    assert sites >= n
    h0 = n * mean_grain_volume(dim) / (0.1 * size[0] ** (dim - 1))  # the initial fraction's height
    assert size[1] >= h0 - 1e-9
    if size[1] > h0 + 1e-9:  # made taller only as far as needed
        lower = list(size)
        lower[1] -= 1.5
        assert math.prod(int(s // 1.5) for s in lower) < n


@pytest.mark.parametrize("protocol, seed", [(isotropic_compression, 1), (uniaxial_compression, 3)])
def test_default_compression_ends_at_rest(protocol, seed):
    # With the default arguments the run must meet its own kinetic-energy criterion
    # before max_time (without settling drag, 200 grains in 2-D ended at max_time = 40
    # with KE 1e-5 per grain, carried by the rattlers, and static False; uniaxial
    # seed 3 with drag was still at KE 8e-5 at t = 40 and comes to rest at t = 43).
    ds = protocol(n_particles=200, dim=2, seed=seed, progress=False)
    assert ds.provenance["static"]
    assert ds.provenance["kinetic_energy"] < ds.provenance["parameters"]["ke_threshold"]
    assert ds.provenance["time"] < ds.provenance["parameters"]["max_time"]


def test_a_run_that_ends_before_rest_warns():
    with pytest.warns(
        RuntimeWarning, match=r"isotropic_compression: not at rest after max_time = 2 "
    ):
        ds = isotropic_compression(30, dim=2, seed=1, ramp_time=1.0, max_time=2.0, progress=False)
    assert ds.provenance["static"] is False
