"""Cluster orientation (straight chains, isotropic RGG) and the silo wall profile on hand-built walls."""

import numpy as np
import pandas as pd
import pytest

from contactnet import Box, Snapshot
from contactnet._rgg import rgg
from contactnet.analysis._orientation import cluster_orientation, direction_angles, wall_profile


def _chain(direction, n=8, dim=2, fn=1.0):
    u = np.asarray(direction, dtype=float)
    u /= np.linalg.norm(u)
    x = 20.0 + np.arange(n)[:, None] * u[None, :]
    parts = pd.DataFrame(
        {"id": np.arange(n), "radius": 0.5, **{a: x[:, q] for q, a in enumerate("xyz"[:dim])}}
    )
    cons = pd.DataFrame({"i": np.arange(n - 1), "j": np.arange(1, n), "fn": fn})
    return Snapshot.from_pandas(parts, cons, Box(np.zeros(dim), np.full(dim, 40.0), False))


def test_direction_angles_fold_undirected():
    a = direction_angles(np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-1.0, -1.0]]))["theta"]
    np.testing.assert_allclose(a, [0, 0, np.pi / 2, np.pi / 4])
    b = direction_angles(np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 1.0], [0.0, -1.0, -1.0]]))
    np.testing.assert_allclose(b["theta"], [0, np.pi / 4, np.pi / 4])
    np.testing.assert_allclose(b["phi"][1:], [0, np.pi / 2])


@pytest.mark.parametrize("deg", [0.0, 37.0, 152.0])
def test_straight_chain_orientation_2d(deg):
    th = np.radians(deg)
    snap = _chain([np.cos(th), np.sin(th)], n=8)
    d = cluster_orientation(snap, 0.95, bins=18, seed_fraction=1.0).to_frame()
    k = int(th // (np.pi / 18))
    for kind in ("cluster", "contacts"):
        g = d[d.kind == kind]
        assert g["count"].iloc[k] == g["n"].iloc[0] and g["count"].sum() == g["n"].iloc[0]
        assert (g["P"] * (g["hi"] - g["lo"])).sum() == pytest.approx(1.0)
    # Every one of the 7 contacts seeds the whole chain: 7 * 6 vectors.
    assert d[d.kind == "cluster"]["n"].iloc[0] == 42


def test_straight_chain_orientation_3d():
    th, ph = np.radians(53.0), np.radians(203.0)
    u = [np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]
    d = cluster_orientation(_chain(u, n=6, dim=3), 0.95, bins=9, seed_fraction=1.0).to_frame()
    g = d[d.kind == "cluster"]
    t, p = g[g.angle == "theta"], g[g.angle == "phi"]
    assert t["count"].iloc[int(th // (np.pi / 18))] == t["n"].iloc[0]
    assert p["count"].iloc[int(ph // (np.pi / 9))] == p["n"].iloc[0]


@pytest.mark.slow  # 5 s of statistics; the analytic chains stay in the default suite
def test_isotropic_rgg_is_flat_within_noise():
    per_config = []
    contacts = []
    for s in range(10):
        d = cluster_orientation(
            rgg(15, periodic=True, seed=s), 0.85, bins=6, seed_fraction=0.5, seed=s
        ).to_frame()
        per_config.append(d[d.kind == "cluster"]["P"].to_numpy() * np.pi)
        contacts.append(d[d.kind == "contacts"]["P"].to_numpy() * np.pi)
    P = np.array(per_config)
    mean, se = P.mean(axis=0), P.std(axis=0, ddof=1) / np.sqrt(len(P))
    # Vectors of one cluster are correlated: the noise is the spread between configurations.
    assert se.max() < 0.15
    assert np.all(np.abs(mean - 1) < 4 * se)
    np.testing.assert_allclose(np.mean(contacts, axis=0), 1.0, atol=0.08)


def test_isotropic_3d_contact_normals_follow_sin_theta():
    d = cluster_orientation(
        [rgg(8, periodic=True, dim=3, seed=s) for s in range(2)], 0.95, bins=6, seed_fraction=0.05
    ).to_frame()
    g = d[(d.kind == "contacts")]
    for name in ("theta", "phi"):
        h = g[g.angle == name]
        expected = h["n"] * h["P_iso"] * (h["hi"] - h["lo"])
        # Contact normals of an RGG are independent: binomial noise.
        assert np.all(np.abs(h["count"] - expected) < 4 * np.sqrt(expected))


# ------------------------------------------------------------------ wall profile


def _silo(chains, *, side="low", fx=None, height=20, width=12.0):
    """Two columns of wall particles (x = 0 and x = width) and straight chains leaving a wall.

    ``chains`` is a list of (wall-particle height, angle from the inward
    horizontal (positive up), number of grains, fn). Contacts are given explicitly.
    """
    parts, cons = [], []
    pid = 0
    wid = {}
    for xw in (0.0, width):
        for y in range(height + 1):
            pid += 1
            wid[(xw, y)] = pid
            parts.append({"id": pid, "x": xw, "y": float(y), "radius": 0.5, "wall": True})
    xw, inward = (0.0, 1.0) if side == "low" else (width, -1.0)
    for y0, ang, n, fn in chains:
        u = np.array([inward * np.cos(np.radians(ang)), np.sin(np.radians(ang))])
        prev = wid[(xw, y0)]
        for k in range(1, n + 1):
            pid += 1
            p = np.array([xw, y0]) + k * u
            parts.append({"id": pid, "x": p[0], "y": p[1], "radius": 0.5, "wall": False})
            cons.append({"i": prev, "j": pid, "fn": fn})
            prev = pid
    c = pd.DataFrame(cons)
    if fx is not None:
        # Force on i from j: the normal part -fn n plus a tangential part t (perpendicular).
        P = pd.DataFrame(parts).set_index("id")
        d = np.stack(
            [P.x[c.j].to_numpy() - P.x[c.i].to_numpy(), P.y[c.j].to_numpy() - P.y[c.i].to_numpy()],
            1,
        )
        n = d / np.linalg.norm(d, axis=1, keepdims=True)
        t = np.stack([-n[:, 1], n[:, 0]], 1)
        f = -c.fn.to_numpy()[:, None] * n + fx * t
        c["fx"], c["fy"] = f[:, 0], f[:, 1]
    return Snapshot.from_pandas(
        pd.DataFrame(parts), c, Box([-1, -1], [width + 1, height + 1], False)
    )


@pytest.mark.parametrize("side", ["low", "high"])
def test_wall_profile_angles_and_stress(side):
    snap = _silo([(5, 30.0, 5, 2.0), (15, -45.0, 4, 3.0)], side=side)
    t = wall_profile(snap, f"x-{side}", r=0.9, dz=10.0).to_frame()
    assert t["z_lo"].tolist() == [0.0, 10.0]
    np.testing.assert_allclose(t["theta_deg"], [30.0, -45.0])
    np.testing.assert_array_equal(t["n_wall"], [1, 1])
    np.testing.assert_array_equal(t["n_wall_particles"], [10, 11])
    # Force on the wall particle from the first grain: -fn u; its downward part is fn sin(angle).
    np.testing.assert_allclose(
        t["sigma"], [2.0 * 0.5 / 10.0, 3.0 * np.sin(np.radians(-45.0)) / 10.0]
    )
    # theta > 0 goes with sigma > 0 at either wall.
    assert np.all(np.sign(t["theta"]) == np.sign(t["sigma"]))
    top = snap.particles[~snap.particles.wall].eval("y + radius").max()
    np.testing.assert_allclose(t["depth"], top - t["z"])


def test_wall_profile_uses_force_vectors_and_ignores_the_other_wall():
    snap = _silo([(5, 30.0, 5, 2.0)], fx=0.4)
    t = wall_profile(snap, "x-low", r=0.9, dz=10.0).to_frame()
    # Tangential part on i (wall) from j: +0.4 t with t = (-u_y, u_x); force on the wall is that
    # (the wall is i), so its downward component is -(0.4 u_x) plus the normal fn sin(30).
    u = np.array([np.cos(np.radians(30)), np.sin(np.radians(30))])
    f_on_wall = -2.0 * u + 0.4 * np.array([-u[1], u[0]])
    assert t["sigma"].iloc[0] == pytest.approx(-f_on_wall[1] / 10.0)
    other = wall_profile(snap, "x-high", r=0.9, dz=10.0).to_frame()
    assert (other["n_wall"] == 0).all() and np.allclose(other["sigma"], 0)
    assert other["theta"].isna().all()


def test_wall_profile_pools_frames_and_checks_arguments():
    a = _silo([(5, 30.0, 5, 2.0)])
    b = _silo([(5, 10.0, 5, 4.0)])
    t = wall_profile([a, b], "x-low", r=0.9, dz=10.0).to_frame()
    assert t["theta_deg"].iloc[0] == pytest.approx(20.0)
    assert t["sigma"].iloc[0] == pytest.approx((1.0 + 4.0 * np.sin(np.radians(10))) / 2 / 10.0)
    assert t["n_wall"].iloc[0] == 2 and t["n_frames"].iloc[0] == 2
    with pytest.raises(ValueError, match="'wall' parameter"):
        wall_profile(a, "left", r=0.9)
    with pytest.raises(ValueError, match="must differ"):
        wall_profile(a, "y-low", r=0.9, vertical="y")


def test_wall_profile_3d_uses_wall_width():
    # Wall particles on the x = 0 plane (y, z grid), one chain rising at 30 degrees in the x-z plane.
    parts, pid = [], 0
    for y in range(5):
        for z in range(11):
            pid += 1
            parts.append(
                {"id": pid, "x": 0.0, "y": float(y), "z": float(z), "radius": 0.5, "wall": True}
            )
    for y in range(5):
        for z in range(11):
            pid += 1
            parts.append(
                {"id": pid, "x": 9.0, "y": float(y), "z": float(z), "radius": 0.5, "wall": True}
            )
    w0 = 1 * 11 + 4 + 1  # y = 1, z = 4 on the x = 0 wall
    u = np.array([np.cos(np.radians(30)), 0.0, np.sin(np.radians(30))])
    start = np.array([0.0, 1.0, 4.0])
    cons, prev = [], w0
    for k in range(1, 5):
        pid += 1
        p = start + k * u
        parts.append({"id": pid, "x": p[0], "y": p[1], "z": p[2], "radius": 0.5, "wall": False})
        cons.append({"i": prev, "j": pid, "fn": 2.0})
        prev = pid
    snap = Snapshot.from_pandas(
        pd.DataFrame(parts),
        pd.DataFrame(cons),
        Box([-1, -0.5, -1], [10, 4.5, 12], [False, True, False]),
    )
    t = wall_profile(snap, "x-low", r=0.9, dz=5.0).to_frame()
    assert t["theta_deg"].iloc[0] == pytest.approx(30.0)
    # sigma = F_down / (L dz), L = 5 (the periodic y length), dz = 5.
    assert t["sigma"].iloc[0] == pytest.approx(2.0 * 0.5 / (5.0 * 5.0))
    assert t["sigma"].iloc[1:].abs().max() == 0


def test_long_chain_across_periodic_boundaries_is_unwrapped():
    # A 32-degree chain of 13 discs in a 14 x 14 periodic box: end-to-end it is longer
    # than half the box, where the minimum image would fold the vectors (to ~125 deg).
    th = np.radians(32.0)
    u = np.array([np.cos(th), np.sin(th)])
    x = np.array([5.0, 9.0]) + np.arange(13)[:, None] * u
    parts = pd.DataFrame({"id": np.arange(13), "x": x[:, 0], "y": x[:, 1], "radius": 0.5})
    cons = pd.DataFrame({"i": np.arange(12), "j": np.arange(1, 13), "fn": 1.0})
    snap = Snapshot.from_pandas(parts, cons, Box([0, 0], [14, 14], True))
    assert snap.particles["x"].max() < 14  # positions were wrapped
    d = cluster_orientation(snap, 0.95, bins=36, seed_fraction=1.0).to_frame()
    g = d[d.kind == "cluster"]
    assert g["count"].iloc[(32 // 5)] == g["n"].iloc[0] == 12 * 11
