"""Compiled (numba) kernels of the built-in DEM: neighbour lists, contact forces, integration.

Everything here works on flat NumPy arrays in 3-D layout (``z = 0`` and no
out-of-plane motion in 2-D) so that one set of kernels serves both
dimensions. The Python side (:mod:`._system`) owns the arrays and calls
:func:`run_steps` in chunks.

Conventions (LAMMPS ``pair gran/hooke/history``, the code the paper used):
``del = x_i - x_j`` (minimum image), ``n_ij = del/|del|`` points from j to i,
the overlap is ``delta = R_i + R_j - |del|`` (eq. S1), and the pair force
computed here is the force on i from j; j receives its negative.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["build_neighbors", "compute_forces", "run_steps"]


@njit(cache=True)
def _min_image(d, length, periodic):
    for a in range(3):
        if periodic[a]:
            d[a] -= length[a] * np.floor(d[a] / length[a] + 0.5)


@njit(cache=True)
def _skip_offset(o, nc, per):
    # along a periodic axis with 1 or 2 cells, offsets -1 and +1 reach the same
    # cell (or the cell itself); visit each cell once
    if not per:
        return False
    return (nc == 1 and o != 0) or (nc == 2 and o == 1)


@njit(cache=True)
def _pair_pass(
    fill,
    x,
    rad,
    group,
    length,
    periodic,
    skin,
    big,
    cell_of,
    ncell,
    counts,
    order,
    start,
    nbr,
    pos,
):
    # fill=False: count the partners of each row into start[i+1]; fill=True: write them
    n = x.shape[0]
    d = np.empty(3)
    for i in range(n):
        if big[i]:
            for jj in range(n):
                if jj == i or (group[i] >= 0 and group[jj] >= 0):
                    continue
                if jj < i and big[jj]:
                    continue
                # the pair belongs to the row of min(i, jj)
                a_ = i if i < jj else jj
                b_ = jj if i < jj else i
                for a in range(3):
                    d[a] = x[a_, a] - x[b_, a]
                _min_image(d, length, periodic)
                cut = rad[a_] + rad[b_] + skin
                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut:
                    if fill:
                        nbr[pos[a_]] = b_
                        pos[a_] += 1
                    else:
                        start[a_ + 1] += 1
            continue
        cid = cell_of[i]
        cz = cid % ncell[2]
        cy = (cid // ncell[2]) % ncell[1]
        cx = cid // (ncell[1] * ncell[2])
        for ox in range(-1, 2):
            if _skip_offset(ox, ncell[0], periodic[0]):
                continue
            kx = cx + ox
            if periodic[0]:
                kx %= ncell[0]
            elif kx < 0 or kx >= ncell[0]:
                continue
            for oy in range(-1, 2):
                if _skip_offset(oy, ncell[1], periodic[1]):
                    continue
                ky = cy + oy
                if periodic[1]:
                    ky %= ncell[1]
                elif ky < 0 or ky >= ncell[1]:
                    continue
                for oz in range(-1, 2):
                    if _skip_offset(oz, ncell[2], periodic[2]):
                        continue
                    kz = cz + oz
                    if periodic[2]:
                        kz %= ncell[2]
                    elif kz < 0 or kz >= ncell[2]:
                        continue
                    c2 = (kx * ncell[1] + ky) * ncell[2] + kz
                    for p in range(counts[c2], counts[c2 + 1]):
                        j = order[p]
                        if j <= i or (group[i] >= 0 and group[j] >= 0):
                            continue
                        for a in range(3):
                            d[a] = x[i, a] - x[j, a]
                        _min_image(d, length, periodic)
                        cut = rad[i] + rad[j] + skin
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut:
                            if fill:
                                nbr[pos[i]] = j
                                pos[i] += 1
                            else:
                                start[i + 1] += 1


@njit(cache=True)
def build_neighbors(x, rad, group, lo, length, periodic, skin, old_start, old_list, old_shear):
    """Half Verlet list from a cell list, carrying the tangential history over.

    A pair (i, j), i < j, enters the list when ``|x_i - x_j| < R_i + R_j + skin``
    and at least one of the two is a grain (wall-wall pairs never interact).
    Row i holds the partners j > i, so a pair has the same owner at every
    rebuild and its tangential displacement ``u_t`` (eq. S4) is found in the
    old row of i and copied. Particles far larger than the grains (a flat
    plane made of one huge wall particle, used in tests) stay out of the
    cells and are checked against every particle.

    Returns
    -------
    start : int64 array (n+1,)
        Row offsets (CSR).
    nbr : int64 array (m,)
        Partner indices.
    shear : float64 array (m, 3)
        Tangential displacement history, zero for new pairs.
    """
    n = x.shape[0]
    grains_rmax = 0.5
    for i in range(n):
        if group[i] < 0 and rad[i] > grains_rmax:
            grains_rmax = rad[i]
    cs = 2.0 * grains_rmax + skin
    big = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if rad[i] > grains_rmax * (1.0 + 1e-9):
            big[i] = True
    cmin = np.zeros(3)
    span = np.zeros(3)
    for a in range(3):
        if periodic[a]:
            cmin[a] = lo[a]
            span[a] = length[a]
        else:
            mn = np.inf
            mx = -np.inf
            for i in range(n):
                if not big[i]:
                    mn = min(mn, x[i, a])
                    mx = max(mx, x[i, a])
            if mn > mx:
                mn = 0.0
                mx = 0.0
            cmin[a] = mn
            span[a] = mx - mn
    # A few stray particles far away (a pouring region) must not blow up the
    # grid: grow the cells of the bounded axes until there are at most ~4n.
    ncell = np.ones(3, dtype=np.int64)
    csize = np.empty(3)
    grow = 1.0
    while True:
        for a in range(3):
            if periodic[a]:
                ncell[a] = max(int(np.floor(length[a] / cs)), 1)
                csize[a] = length[a] / ncell[a]
            else:
                csize[a] = cs * grow
                ncell[a] = int(np.floor(span[a] / csize[a])) + 1
        if ncell[0] * ncell[1] * ncell[2] <= 4 * n + 64:
            break
        grow *= 1.25
    total = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, dtype=np.int64)
    counts = np.zeros(total + 1, dtype=np.int64)
    nsmall = 0
    for i in range(n):
        if big[i]:
            cell_of[i] = -1
            continue
        cid = 0
        for a in range(3):
            if periodic[a]:
                k = int(np.floor((x[i, a] - cmin[a]) / csize[a])) % ncell[a]
            else:
                k = min(max(int(np.floor((x[i, a] - cmin[a]) / csize[a])), 0), ncell[a] - 1)
            cid = cid * ncell[a] + k
        cell_of[i] = cid
        counts[cid + 1] += 1
        nsmall += 1
    for c in range(total):
        counts[c + 1] += counts[c]
    order = np.empty(nsmall, dtype=np.int64)
    fillpos = counts[:-1].copy()
    for i in range(n):
        if cell_of[i] >= 0:
            order[fillpos[cell_of[i]]] = i
            fillpos[cell_of[i]] += 1
    start = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int64)
    _pair_pass(
        False,
        x,
        rad,
        group,
        length,
        periodic,
        skin,
        big,
        cell_of,
        ncell,
        counts,
        order,
        start,
        dummy,
        dummy,
    )
    for i in range(n):
        start[i + 1] += start[i]
    nbr = np.empty(start[n], dtype=np.int64)
    pos = start[:-1].copy()
    _pair_pass(
        True,
        x,
        rad,
        group,
        length,
        periodic,
        skin,
        big,
        cell_of,
        ncell,
        counts,
        order,
        start,
        nbr,
        pos,
    )
    shear = np.zeros((nbr.shape[0], 3))
    n_old = old_start.shape[0] - 1
    for i in range(min(n, n_old)):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            for ko in range(old_start[i], old_start[i + 1]):
                if old_list[ko] == j:
                    shear[k, 0] = old_shear[ko, 0]
                    shear[k, 1] = old_shear[ko, 1]
                    shear[k, 2] = old_shear[ko, 2]
                    break
    return start, nbr, shear


@njit(cache=True)
def compute_forces(
    x,
    v,
    w,
    rad,
    mass,
    group,
    ext,
    start,
    nbr,
    shear,
    f,
    tq,
    kn,
    kt,
    gamman,
    gammat,
    mu,
    mu_wall,
    dt,
    length,
    periodic,
    two_d,
    drag,
    store,
    pforce,
    pnormal,
    povl,
    ptouch,
):
    """Contact forces and torques of the linear spring-dashpot-slider model.

    Implements eqs. S1-S7 as LAMMPS ``gran/hooke/history`` does:

    * ``F_n = k_n delta n_ij - gamma_n m_eff v_n`` (S5), ``m_eff = m_i m_j/(m_i+m_j)``,
      or the grain's mass against a wall particle (infinite mass);
    * ``v_t = v_ij - v_n - (R_i w_i + R_j w_j) x n_ij`` (S3, as LAMMPS writes it with
      ``del x (R_i w_i + R_j w_j)/|del|``);
    * ``u_t += v_t dt``, then projected onto the tangent plane (S4);
    * trial ``F_t = -k_t u_t - gamma_t m_eff v_t``; if ``|F_t| > mu |F_n|`` it is scaled
      to ``mu |F_n|`` and ``u_t`` reset so that the spring alone gives that force (S6);
    * torques ``-R_i n_ij x F_t`` on i and ``-R_j n_ij x F_t`` on j (S7).

    ``mu_wall`` is the friction coefficient of grain-wall pairs (the paper's
    model: ``mu_wall = mu``).

    ``f`` and ``tq`` are overwritten: external forces ``ext`` plus contact forces,
    plus, when ``drag > 0``, a viscous drag ``-drag m v`` and ``-drag I w`` on the
    grains (not part of the paper's model; an option to bring packings to rest).
    With ``store`` the per-pair force on i (``pforce``), the signed normal force
    along ``n_ij`` (``pnormal``, > 0 repulsive), the overlap and a contact flag
    are written for output.
    """
    n = x.shape[0]
    for i in range(n):
        for a in range(3):
            f[i, a] = ext[i, a]
            tq[i, a] = 0.0
    if drag > 0.0:
        for i in range(n):
            if group[i] < 0:
                for a in range(3):
                    f[i, a] -= drag * mass[i] * v[i, a]
                    tq[i, a] -= drag * 0.4 * mass[i] * rad[i] * rad[i] * w[i, a]
    d = np.empty(3)
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            for a in range(3):
                d[a] = x[i, a] - x[j, a]
            _min_image(d, length, periodic)
            rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            radsum = rad[i] + rad[j]
            if rsq >= radsum * radsum:
                shear[k, 0] = 0.0
                shear[k, 1] = 0.0
                shear[k, 2] = 0.0
                if store:
                    ptouch[k] = False
                    pforce[k, 0] = 0.0
                    pforce[k, 1] = 0.0
                    pforce[k, 2] = 0.0
                    pnormal[k] = 0.0
                    povl[k] = 0.0
                continue
            r = np.sqrt(rsq)
            rinv = 1.0 / r
            rsqinv = rinv * rinv
            vr0 = v[i, 0] - v[j, 0]
            vr1 = v[i, 1] - v[j, 1]
            vr2 = v[i, 2] - v[j, 2]
            vnnr = vr0 * d[0] + vr1 * d[1] + vr2 * d[2]
            vn0 = d[0] * vnnr * rsqinv
            vn1 = d[1] * vnnr * rsqinv
            vn2 = d[2] * vnnr * rsqinv
            vt0 = vr0 - vn0
            vt1 = vr1 - vn1
            vt2 = vr2 - vn2
            wr0 = (rad[i] * w[i, 0] + rad[j] * w[j, 0]) * rinv
            wr1 = (rad[i] * w[i, 1] + rad[j] * w[j, 1]) * rinv
            wr2 = (rad[i] * w[i, 2] + rad[j] * w[j, 2]) * rinv
            if group[i] >= 0:
                meff = mass[j]
            elif group[j] >= 0:
                meff = mass[i]
            else:
                meff = mass[i] * mass[j] / (mass[i] + mass[j])
            damp = meff * gamman * vnnr * rsqinv
            ccel = kn * (radsum - r) * rinv - damp
            vtr0 = vt0 - (d[2] * wr1 - d[1] * wr2)
            vtr1 = vt1 - (d[0] * wr2 - d[2] * wr0)
            vtr2 = vt2 - (d[1] * wr0 - d[0] * wr1)
            s0 = shear[k, 0] + vtr0 * dt
            s1 = shear[k, 1] + vtr1 * dt
            s2 = shear[k, 2] + vtr2 * dt
            shrmag = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
            # keep u_t in the tangent plane (second term of S4)
            rsht = (s0 * d[0] + s1 * d[1] + s2 * d[2]) * rsqinv
            s0 -= rsht * d[0]
            s1 -= rsht * d[1]
            s2 -= rsht * d[2]
            fs0 = -(kt * s0 + meff * gammat * vtr0)
            fs1 = -(kt * s1 + meff * gammat * vtr1)
            fs2 = -(kt * s2 + meff * gammat * vtr2)
            fs = np.sqrt(fs0 * fs0 + fs1 * fs1 + fs2 * fs2)
            fnmax = (mu if group[i] < 0 and group[j] < 0 else mu_wall) * abs(ccel * r)
            if fs > fnmax:
                if shrmag != 0.0:
                    ratio = fnmax / fs
                    c = meff * gammat / kt
                    s0 = ratio * (s0 + c * vtr0) - c * vtr0
                    s1 = ratio * (s1 + c * vtr1) - c * vtr1
                    s2 = ratio * (s2 + c * vtr2) - c * vtr2
                    fs0 *= ratio
                    fs1 *= ratio
                    fs2 *= ratio
                else:
                    fs0 = 0.0
                    fs1 = 0.0
                    fs2 = 0.0
            shear[k, 0] = s0
            shear[k, 1] = s1
            shear[k, 2] = s2
            fx = d[0] * ccel + fs0
            fy = d[1] * ccel + fs1
            fz = d[2] * ccel + fs2
            f[i, 0] += fx
            f[i, 1] += fy
            f[i, 2] += fz
            f[j, 0] -= fx
            f[j, 1] -= fy
            f[j, 2] -= fz
            t0 = rinv * (d[1] * fs2 - d[2] * fs1)
            t1 = rinv * (d[2] * fs0 - d[0] * fs2)
            t2 = rinv * (d[0] * fs1 - d[1] * fs0)
            tq[i, 0] -= rad[i] * t0
            tq[i, 1] -= rad[i] * t1
            tq[i, 2] -= rad[i] * t2
            tq[j, 0] -= rad[j] * t0
            tq[j, 1] -= rad[j] * t1
            tq[j, 2] -= rad[j] * t2
            if store:
                ptouch[k] = True
                pforce[k, 0] = fx
                pforce[k, 1] = fy
                pforce[k, 2] = fz
                pnormal[k] = ccel * r
                povl[k] = radsum - r
    if two_d:
        for i in range(n):
            f[i, 2] = 0.0
            tq[i, 0] = 0.0
            tq[i, 1] = 0.0


@njit(cache=True)
def _group_sums(f, group, ngroups, gsum):
    for g in range(ngroups):
        gsum[g, 0] = 0.0
        gsum[g, 1] = 0.0
        gsum[g, 2] = 0.0
    for i in range(f.shape[0]):
        g = group[i]
        if g >= 0:
            gsum[g, 0] += f[i, 0]
            gsum[g, 1] += f[i, 1]
            gsum[g, 2] += f[i, 2]


@njit(cache=True)
def run_steps(
    nsteps,
    x,
    v,
    w,
    rad,
    mass,
    inv_mass,
    inv_inertia,
    group,
    ext,
    gvel,
    gctrl,
    gforce,
    gmass,
    gsum,
    start,
    nbr,
    shear,
    x_build,
    f,
    tq,
    kn,
    kt,
    gamman,
    gammat,
    mu,
    mu_wall,
    dt,
    lo,
    length,
    periodic,
    two_d,
    skin,
    drag,
    pforce,
    pnormal,
    povl,
    ptouch,
):
    """Advance ``nsteps`` velocity-Verlet steps (LAMMPS ``fix nve/sphere``).

    Grains: ``v += dt/2 f/m; x += dt v; w += dt/2 t/I``; forces; the second
    half kicks. Wall particles (``group >= 0``) move rigidly with their group
    velocity ``gvel``. Along the axes where ``gctrl[g, a]`` is set, the group is
    force-controlled: ``M_g dV_a/dt = gforce[g, a] + sum of the contact forces
    on its particles`` (a piston of mass ``gmass[g]``); elsewhere its velocity
    is prescribed. The Verlet list is rebuilt when some particle has moved
    more than ``skin/2`` since the last build.

    Returns
    -------
    (start, nbr, shear, rebuilds)
        The (possibly rebuilt) neighbour list and the number of rebuilds.
    """
    n = x.shape[0]
    ngroups = gvel.shape[0]
    half = 0.5 * dt
    rebuilds = 0
    trig = 0.25 * skin * skin
    d = np.empty(3)
    for step in range(nsteps):
        for g in range(ngroups):
            for a in range(3):
                if gctrl[g, a]:
                    gvel[g, a] += half * (gforce[g, a] + gsum[g, a]) / gmass[g]
        for i in range(n):
            g = group[i]
            if g < 0:
                im = inv_mass[i]
                ii = inv_inertia[i]
                for a in range(3):
                    v[i, a] += half * f[i, a] * im
                    x[i, a] += dt * v[i, a]
                    w[i, a] += half * tq[i, a] * ii
            else:
                for a in range(3):
                    v[i, a] = gvel[g, a]
                    x[i, a] += dt * gvel[g, a]
        maxd = 0.0
        for i in range(n):
            for a in range(3):
                d[a] = x[i, a] - x_build[i, a]
            _min_image(d, length, periodic)
            dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            if dd > maxd:
                maxd = dd
        if maxd > trig:
            for i in range(n):
                for a in range(3):
                    if periodic[a]:
                        x[i, a] = lo[a] + (x[i, a] - lo[a]) % length[a]
            start, nbr, shear = build_neighbors(
                x, rad, group, lo, length, periodic, skin, start, nbr, shear
            )
            x_build[:, :] = x
            pforce = np.zeros((nbr.shape[0], 3))
            pnormal = np.zeros(nbr.shape[0])
            povl = np.zeros(nbr.shape[0])
            ptouch = np.zeros(nbr.shape[0], dtype=np.bool_)
            rebuilds += 1
        last = step == nsteps - 1
        compute_forces(
            x,
            v,
            w,
            rad,
            mass,
            group,
            ext,
            start,
            nbr,
            shear,
            f,
            tq,
            kn,
            kt,
            gamman,
            gammat,
            mu,
            mu_wall,
            dt,
            length,
            periodic,
            two_d,
            drag,
            last,
            pforce,
            pnormal,
            povl,
            ptouch,
        )
        _group_sums(f, group, ngroups, gsum)
        for i in range(n):
            if group[i] < 0:
                im = inv_mass[i]
                ii = inv_inertia[i]
                for a in range(3):
                    v[i, a] += half * f[i, a] * im
                    w[i, a] += half * tq[i, a] * ii
        for g in range(ngroups):
            for a in range(3):
                if gctrl[g, a]:
                    gvel[g, a] += half * (gforce[g, a] + gsum[g, a]) / gmass[g]
    return start, nbr, shear, rebuilds, pforce, pnormal, povl, ptouch
