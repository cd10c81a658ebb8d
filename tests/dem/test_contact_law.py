"""The contact model against closed-form solutions of the equations it implements.

Answers come from physics written out here, not from the DEM's own helpers:
the damped oscillator of a Hookean dashpot contact, Coulomb's law, and a
block / ball on an incline.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from contactnet.dem import ContactModel, System

KN = 1.336e5
GAMMA_N = 87.82
MU = 0.5


def _oscillator(kn, gamma, m_eff):
    """Contact time and restitution of m_eff x'' = -kn x - gamma m_eff x' (eq. S5 along the normal)."""
    w = math.sqrt(kn / m_eff - gamma**2 / 4)
    t_c = math.pi / w
    return t_c, math.exp(-gamma * t_c / 2)


def _collide(system, i, j, nsteps):
    """Step one at a time; return the overlap history and per-step pair forces."""
    ov, force, unit = [], [], []
    for _ in range(nsteps):
        system.run(1)
        c = system.contact_arrays()
        hit = (c["i"] == min(i, j)) & (c["j"] == max(i, j))
        if hit.any():
            ov.append(c["overlap"][hit][0])
            force.append(c["force"][hit][0])
            d = c["d"][hit][0]
            unit.append(d / np.linalg.norm(d))
        else:
            ov.append(-1.0)
            force.append(np.zeros(3))
            unit.append(np.zeros(3))
    return np.array(ov), np.array(force), np.array(unit)


def _contact_duration(ov_before, ov, dt):
    """Time between the two zero crossings of the overlap, linearly interpolated."""
    # overlap from the geometry, also when apart, so crossings can be interpolated
    inside = np.flatnonzero(ov > 0)
    a, b = inside[0], inside[-1]
    prev = ov_before[a - 1]
    t_in = (a - 1) * dt + dt * (-prev) / (ov[a] - prev)
    nxt = ov_before[b + 1]
    t_out = b * dt + dt * ov[b] / (ov[b] - nxt)
    return t_out - t_in


def _head_on(dim, model, wall=False):
    s = System(dim, [-5] * dim, [5] * dim, model=model)
    x0 = np.zeros((1, dim))
    if wall:
        g = s.add_wall_group()
        s.add_particles([[0.5005] + [0.0] * (dim - 1)], 0.5, wall=g)
        s.add_particles([[-0.5005] + [0.0] * (dim - 1)], 0.5, v=[[1.0] + [0.0] * (dim - 1)])
    else:
        s.add_particles(
            [[-0.5005] + [0.0] * (dim - 1), [0.5005] + [0.0] * (dim - 1)],
            0.5,
            v=[[1.0] + [0.0] * (dim - 1), [-1.0] + [0.0] * (dim - 1)],
        )
    del x0
    v_before = s.v[:, 0].copy()
    n_steps = 150
    geo = []
    for _ in range(n_steps):
        s.run(1)
        d = np.linalg.norm(s.x[0] - s.x[1])
        geo.append(1.0 - d)  # signed overlap from the positions (radii 0.5)
    geo = np.array(geo)
    return s, v_before, geo


@pytest.mark.parametrize("dim", [2, 3])
def test_head_on_collision_time_and_restitution_paper_parameters(dim):
    model = ContactModel()
    s, v_before, geo = _head_on(dim, model)
    t_c = _contact_duration(geo, geo, s.dt)
    # eq. S8 with m = m_p: two spheres of diameter d_p (mass 1)
    t_s8 = math.pi * (2 * KN / 1.0 - GAMMA_N**2 / 4) ** -0.5
    assert abs(t_c / t_s8 - 1) < 0.01
    assert s.dt == pytest.approx(t_s8 / 50, rel=1e-12)
    e = (s.v[1, 0] - s.v[0, 0]) / (v_before[0] - v_before[1])
    _, e_exact = _oscillator(KN, GAMMA_N, 0.5)
    assert abs(e / e_exact - 1) < 0.01
    # the paper's gamma_n gives 0.765 for a pair of m_p spheres, not exactly its quoted 0.7
    assert 0.74 < e < 0.78


def test_head_on_restitution_0p7():
    # gamma_n for e = 0.7 solved here from the oscillator, independently of the package
    def miss(g):
        return _oscillator(KN, g, 0.5)[1] - 0.7

    gamma = brentq(miss, 1.0, 500.0)
    model = ContactModel(gamma_n=gamma)
    s, v_before, geo = _head_on(2, model)
    e = (s.v[1, 0] - s.v[0, 0]) / (v_before[0] - v_before[1])
    t_c = _contact_duration(geo, geo, s.dt)
    assert abs(t_c / _oscillator(KN, gamma, 0.5)[0] - 1) < 0.01
    # Velocity Verlet evaluates the dashpot with the half-kicked velocity, an
    # O(gamma_n dt) bias: at dt = t_c/50 it is ~1 % here (e = 0.707). It must
    # vanish with dt; at dt/4 it is four times smaller.
    assert abs(e - 0.7) < 0.015
    s4 = System(2, [-5, -5], [5, 5], model=model, dt=s.dt / 4)
    s4.add_particles([[-0.5005, 0.0], [0.5005, 0.0]], 0.5, v=[[1.0, 0.0], [-1.0, 0.0]])
    s4.run(600)
    e4 = (s4.v[1, 0] - s4.v[0, 0]) / 2.0
    assert abs(e4 - 0.7) < 0.35 * abs(e - 0.7)


def test_grain_against_wall_particle_uses_grain_mass():
    # a wall particle has infinite mass: m_eff is the grain's mass
    s, v_before, geo = _head_on(2, ContactModel(), wall=True)
    t_c = _contact_duration(geo, geo, s.dt)
    t_exact, e_exact = _oscillator(KN, GAMMA_N, 1.0)
    assert abs(t_c / t_exact - 1) < 0.01
    assert abs(-s.v[1, 0] / v_before[1] / e_exact - 1) < 0.01
    assert np.all(s.x[0] == [0.5005, 0, 0])


def _flat_wall(s, dim, big=1.0e4):
    """One huge fixed wall particle whose top is the plane y = 0 (locally flat)."""
    g = s.add_wall_group()
    c = np.zeros((1, dim))
    c[0, 1] = -big
    s.add_particles(c, big, wall=g)
    return g


@pytest.mark.parametrize("vt", [6.0, 0.05])
def test_oblique_collision_obeys_coulomb(vt):
    s = System(2, [-20, -5], [20, 5], model=ContactModel())
    _flat_wall(s, 2)
    k = s.add_particles([[0.0, 0.5001]], 0.5, v=[[vt, -1.0]])[0]
    p0 = s.mass[k] * s.v[k].copy()
    w0 = s.w[k, 2]
    ov, f, n = _collide(s, 0, k, 200)
    n = -n  # unit normal from the wall centre to the grain
    f_on_grain = -f  # the pair force is on i = wall from j = grain
    f_n = np.einsum("ij,ij->i", f_on_grain, n)
    f_t = np.linalg.norm(f_on_grain - f_n[:, None] * n, axis=1)
    touching = ov > 0
    # Coulomb: |F_t| <= mu |F_n| at every step
    assert np.all(f_t[touching] <= MU * np.abs(f_n[touching]) * (1 + 1e-9) + 1e-12)
    dp = s.mass[k] * s.v[k] - p0
    jt = abs(dp[0])
    jn_abs = np.sum(np.abs(f_n)) * s.dt
    if vt == 6.0:
        # The slip speed falls by 3.5 J_t / m (J_t slows the centre, 2.5 J_t / m
        # spins the rim); with J_t <= mu (1 + e) v_n ~ 0.9 a tangential speed of
        # 6 keeps the contact sliding throughout: the slider is at its limit at every step
        np.testing.assert_allclose(f_t[touching], MU * np.abs(f_n[touching]), rtol=1e-9)
        assert jt == pytest.approx(
            MU * jn_abs, rel=1e-4
        )  # the R = 1e4 plane tilts the normal by ~x/R ~ 1e-5
        # and the tangential impulse spins the ball: I dw = R J_t
        inertia = 0.4 * s.mass[k] * 0.25
        assert abs(inertia * (s.w[k, 2] - w0)) == pytest.approx(0.5 * jt, rel=1e-4)
    else:
        # small tangential speed: the contact sticks for part of the collision
        assert np.any(f_t[touching] < 0.9 * MU * np.abs(f_n[touching]))
        assert jt < MU * jn_abs


def _incline(theta, rotate, dim=2):
    g = np.zeros(dim)
    g[0], g[1] = math.sin(theta), -math.cos(theta)
    s = System(dim, [-50] * dim, [50] * dim, model=ContactModel(), gravity=g)
    _flat_wall(s, dim)
    # start at the static overlap m g cos(theta) / k_n so there is no bounce
    m = 1.0
    delta = m * math.cos(theta) / KN
    x = np.zeros((1, dim))
    x[0, 1] = 0.5 - delta
    k = s.add_particles(x, 0.5, rotate=rotate)[0]
    return s, k


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_block_on_incline_sticks_below_and_slides_above_tan_mu(factor):
    theta = math.atan(factor * MU)
    s, k = _incline(theta, rotate=False)
    s.run(2000)
    x1, v1, t1 = s.x[k, 0], s.v[k, 0], s.time
    s.run(4000)
    x2, v2, t2 = s.x[k, 0], s.v[k, 0], s.time
    if factor < 1:
        assert abs(x2 - x1) < 1e-6
        assert abs(v2) < 1e-4
    else:
        a = (v2 - v1) / (t2 - t1)
        assert a == pytest.approx(math.sin(theta) - MU * math.cos(theta), rel=0.01)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("tan_theta, rolls", [(1.0, True), (2.2, False)])
def test_ball_on_incline_rolls_or_slides(tan_theta, rolls, dim):
    # a free sphere rolls without slipping (a = 5/7 g sin) while tan < 7 mu / 2, else slides
    theta = math.atan(tan_theta)
    s, k = _incline(theta, rotate=True, dim=dim)
    s.run(2000)
    v1, t1 = s.v[k, 0], s.time
    s.run(6000)
    v2, t2 = s.v[k, 0], s.time
    a = (v2 - v1) / (t2 - t1)
    want = 5 / 7 * math.sin(theta) if rolls else math.sin(theta) - MU * math.cos(theta)
    assert a == pytest.approx(want, rel=0.01)
    if rolls:
        # no slip at the contact: v = w R
        assert s.v[k, 0] == pytest.approx(-s.w[k, 2] * 0.5, rel=1e-3)
