"""Force percolation P_F and the maximal-linearity path r_m against brute force and hand-built cases."""

from collections import deque

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, Snapshot
from contactnet.analysis._paths import force_percolation, force_threshold, max_linearity_path

# ----------------------------------------------------------------- brute force


def _spans_particles(snap, F, axis):
    """Plain BFS over particles through contacts with fn >= F (wall-wall excluded)."""
    p = snap.particles
    wall = dict(zip(p.id, p.wall, strict=True))
    adj = {int(i): [] for i in p.id}
    for i, j, f in zip(snap.contacts.i, snap.contacts.j, snap.contacts.fn, strict=True):
        if f >= F and not (wall[i] and wall[j]):
            adj[int(i)].append(int(j))
            adj[int(j)].append(int(i))
    lo, hi = snap.wall_sides()[axis]
    seen = set(int(x) for x in lo)
    todo = deque(seen)
    while todo:
        a = todo.popleft()
        for b in adj[a]:
            if b not in seen:
                seen.add(b)
                todo.append(b)
    return bool(seen & set(int(x) for x in hi))


def _brute_rm(snap, F, axis):
    """Largest r such that a directed contact path with every r_t >= r joins the two walls.

    Directed contacts and triplets are built with plain loops; every distinct
    triplet weight is tried as r with a BFS (exhaustive over r, no widest-path search).
    """
    p = snap.particles
    pos = {int(i): np.array([x, y]) for i, x, y in zip(p.id, p.x, p.y, strict=True)}
    wall = dict(zip(p.id, p.wall, strict=True))
    lo, hi = (set(int(x) for x in s) for s in snap.wall_sides()[axis])
    dirc = []
    for i, j, f in zip(snap.contacts.i, snap.contacts.j, snap.contacts.fn, strict=True):
        i, j = int(i), int(j)
        if f >= F and not (wall[i] and wall[j]):
            dirc += [(i, j), (j, i)]
    unit = {d: (pos[d[1]] - pos[d[0]]) / np.linalg.norm(pos[d[1]] - pos[d[0]]) for d in dirc}
    edges = {d: [] for d in dirc}
    for a in dirc:
        for b in dirc:
            if b[0] == a[1] and b[1] != a[0]:
                edges[a].append((b, float(unit[a] @ unit[b])))
    start = [d for d in dirc if d[0] in lo or d[1] in lo]
    goal = {d for d in dirc if d[0] in hi or d[1] in hi}
    cands = sorted({w for e in edges.values() for _, w in e}, reverse=True)
    for r in cands:
        seen = set(start)
        todo = deque(start)
        while todo:
            a = todo.popleft()
            for b, w in edges[a]:
                if w >= r - 1e-12 and b not in seen:
                    seen.add(b)
                    todo.append(b)
        if seen & goal:
            return r
    return np.nan


# ------------------------------------------------------------- hand-built cases


def _column_lattice(b, h, n=4):
    """n x n square grid of grains between bottom and top wall rows; x non-periodic, no side walls.

    Vertical contacts of column m carry b[m], horizontal contacts h.
    """
    parts, cons = [], []
    pid = {}
    k = 0
    for m in range(n):
        for q in range(n + 2):  # q = 0 and n+1 are the wall rows
            k += 1
            pid[(m, q)] = k
            parts.append(
                {"id": k, "x": float(m), "y": float(q), "radius": 0.5, "wall": q in (0, n + 1)}
            )
    for m in range(n):
        for q in range(n + 1):
            cons.append({"i": pid[(m, q)], "j": pid[(m, q + 1)], "fn": float(b[m])})
    for m in range(n - 1):
        for q in range(1, n + 1):
            cons.append({"i": pid[(m, q)], "j": pid[(m + 1, q)], "fn": float(h)})
    return Snapshot.from_pandas(
        pd.DataFrame(parts), pd.DataFrame(cons), Box([-1, -1], [n, n + 2], False)
    )


def test_force_threshold_of_column_pattern():
    b = [3.0, 7.0, 5.0, 4.0]
    snap = _column_lattice(b, h=1.0)
    # Walls: only top/bottom rows are walls, so only y has both sides.
    assert force_threshold(snap, "y") == 7.0
    assert force_threshold(snap) == 7.0
    mean = snap.contacts.fn.mean()
    t = np.array([0.0, 6.99, 7.0, 7.01]) / mean
    res = force_percolation(snap, t)
    np.testing.assert_array_equal(res.to_frame()["P_F"], [1.0, 1.0, 1.0, 0.0])
    assert res.frame_thresholds["F_star"].iloc[0] == 7.0


def test_force_threshold_matches_bfs_on_random_forces():
    rng = np.random.default_rng(3)
    base = cn.datasets.load("lattice-2d")[0]
    for _ in range(2):
        c = base.contacts.copy()
        c["fn"] = rng.exponential(size=len(c)).round(3)
        snap = Snapshot.from_pandas(base.particles, c, base.box)
        for axis in (0, 1):
            fstar = force_threshold(snap, axis)
            levels = np.unique(c.fn)
            want = max((f for f in levels if _spans_particles(snap, f, axis)), default=-np.inf)
            assert fstar == want
        # axis=None: the best axis.
        assert force_threshold(snap) == max(force_threshold(snap, 0), force_threshold(snap, 1))


def test_force_percolation_pools_frames():
    a = _column_lattice([3, 7, 5, 4], 1.0)
    b = _column_lattice([2, 2, 2, 2], 1.0)
    ma, mb = a.contacts.fn.mean(), b.contacts.fn.mean()
    res = force_percolation([a, b], [6.0 / ma])
    # Frame a spans at F = 6 <fn>_a / <fn>_a * ...: thresholds are relative per frame.
    pf = res.per_frame
    assert pf["spans"].tolist() == [7.0 >= 6.0, 2.0 >= 6.0 / ma * mb]
    assert res.to_frame()["P_F"].iloc[0] == pytest.approx(np.mean(pf["spans"]))


def _two_chains(beta_deg=40.0, weak=1.0, strong=10.0):
    """A straight vertical chain with one weak contact, and a bent chain of strong contacts."""
    beta = np.radians(beta_deg)
    b = [np.array([10.0, 0.0]), np.array([10.0, 1.0])]
    b.append(b[-1] + [np.sin(beta), np.cos(beta)])
    b.append(b[-1] + [0.0, 1.0])
    b.append(b[-1] + [0.0, 1.0])  # top wall particle of chain B
    ytop = b[-1][1]
    a = [np.array([0.0, y]) for y in np.linspace(0, ytop, 5)]
    parts = []
    for k, p in enumerate(a + b):
        parts.append({"id": k + 1, "x": p[0], "y": p[1], "radius": 0.5, "wall": k in (0, 4, 5, 9)})
    cons = [{"i": k, "j": k + 1, "fn": strong if k != 2 else weak} for k in range(1, 5)]
    cons += [{"i": k, "j": k + 1, "fn": strong} for k in range(6, 10)]
    return Snapshot.from_pandas(
        pd.DataFrame(parts), pd.DataFrame(cons), Box([-1, -1], [12, ytop + 1], False)
    ), beta


def test_max_linearity_path_of_two_chains():
    snap, beta = _two_chains()
    mean = snap.contacts.fn.mean()
    F = np.array([0.0, 1.0, 1.5, 10.0, 10.5])
    res = max_linearity_path(snap, F / mean, axis="y")
    t = res.to_frame()
    np.testing.assert_allclose(t["r_m"].to_numpy()[:4], [1.0, 1.0, np.cos(beta), np.cos(beta)])
    assert np.isnan(t["r_m"].iloc[4])
    np.testing.assert_array_equal(t["P_F"], [1, 1, 1, 1, 0])
    np.testing.assert_array_equal(t["n_paths"], [1, 1, 1, 1, 0])


def test_max_linearity_path_can_be_negative():
    # A bend sharper than 90 degrees: the only path has r_t = cos(120 deg) = -0.5.
    snap, beta = _two_chains(beta_deg=120.0, weak=0.0)
    snap = Snapshot.from_pandas(snap.particles, snap.contacts[snap.contacts.fn > 0], snap.box)
    res = max_linearity_path(snap, [0.0], axis="y")
    assert res.to_frame()["r_m"].iloc[0] == pytest.approx(np.cos(beta))


def test_max_linearity_path_matches_brute_force_on_jittered_lattice():
    base = cn.datasets.load("lattice-2d")[0]
    rng = np.random.default_rng(7)
    p = base.particles.copy()
    grains = ~p["wall"].to_numpy()
    p.loc[grains, "x"] = p.loc[grains, "x"] + rng.normal(scale=0.05, size=grains.sum())
    p.loc[grains, "y"] = p.loc[grains, "y"] + rng.normal(scale=0.05, size=grains.sum())
    c = base.contacts[["i", "j"]].copy()
    c["fn"] = rng.exponential(size=len(c))
    snap = Snapshot.from_pandas(p, c, base.box)
    mean = float(c.fn[~(np.isin(c.i, p.id[~grains]) & np.isin(c.j, p.id[~grains]))].mean())
    F = np.array([0.0, 0.3, 0.6, 0.9])
    res = max_linearity_path(snap, F, axis="y").per_frame
    for q, f in enumerate(F):
        want = _brute_rm(snap, f * mean, 1)
        got = res["r_m"].iloc[q]
        if np.isnan(want):
            assert np.isnan(got)
        else:
            assert got == pytest.approx(want, abs=1e-12)
        assert bool(res["spans"].iloc[q]) == _spans_particles(snap, f * mean, 1)
    rm = res["r_m"].to_numpy()
    ok = np.isfinite(rm)
    assert np.all(np.diff(rm[ok]) <= 1e-12)  # non-increasing in F
    assert (ok == res["spans"].to_numpy()).all()


def test_paths_need_walls_and_forces():
    box = Box([0, 0], [4, 4], True)
    snap = Snapshot.from_pandas(
        pd.DataFrame({"id": [1, 2], "x": [1.0, 2.0], "y": [1.0, 1.0], "radius": 0.5}),
        pd.DataFrame({"i": [1], "j": [2], "fn": [1.0]}),
        box,
    )
    with pytest.raises(ValueError, match="wall particles"):
        force_percolation(snap)
    nof = Snapshot.from_pandas(snap.particles, pd.DataFrame({"i": [1], "j": [2]}), box)
    with pytest.raises(cn.ContactnetError, match="no 'fn'"):
        max_linearity_path(nof)


def _with_fn(snap, fn):
    return Snapshot(snap.particles, snap.contacts.assign(fn=fn), snap.box, snap.frame)


def test_zero_force_frames_are_skipped_not_divided_by():
    # issue item 13: F* / <fn> with <fn> = 0 was a ZeroDivisionError
    a, b = cn.datasets.load("lammps-compress-2d")
    zero = _with_fn(b, 0.0)
    assert force_threshold(zero) == 0.0  # defined in force units
    t = [0.0, 0.5, 1.0]
    for func in (force_percolation, max_linearity_path):
        with pytest.warns(
            cn.SkippedFramesWarning,
            match=r"left 1 of 2 frames .*all fn = 0 .*\(frame 180000\); "
            r"1 frame remains",
        ) as rec:
            res = func([a, zero], t)
        assert len(rec) == 1
        pd.testing.assert_frame_equal(res.to_frame(), func(a, t).to_frame())
        # every frame zero: an empty result (NaN statistics), the warning says why
        with pytest.warns(cn.SkippedFramesWarning, match="0 frames remain"):
            empty = func([zero], t)
        assert len(empty.to_frame()) == 0 and np.isnan(empty.frame_thresholds["F_star_rel"].mean())


def test_frames_without_walls_or_contacts_are_skipped():
    a, b = cn.datasets.load("lammps-compress-2d")
    free = Snapshot(b.particles.assign(wall=False), b.contacts, b.box, b.frame)
    none = Snapshot(b.particles, b.contacts.iloc[:0], b.box, 5)
    with pytest.warns(cn.SkippedFramesWarning) as rec:
        res = force_percolation([a, free, none], [0.0, 1.0])
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert "no wall particles touching grains on both sides (frame 180000)" in msg
    assert "no grain contacts (frame 5)" in msg and "1 frame remains" in msg
    assert res.to_frame()["n_frames"].tolist() == [1, 1]  # P_F over the frame that can span
