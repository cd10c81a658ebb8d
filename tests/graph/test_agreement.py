"""The fast all-r kernels against the plain BFS reference, on hundreds of random instances.

Every seed (every contact) and every r of a grid that also holds exact edge
weights of the instance (ties with the inclusive rule r_t >= r).
"""

import math

import numpy as np
import pytest
from _cn_graph_helpers import packing_snapshot, rgg_snapshot

from contactnet.graph import LinearityNetwork
from contactnet.graph import _sweep as sweep_mod  # the giant shortcut's size bar, lowered below
from contactnet.graph._reference import reference_cluster, reference_threshold

# (generator, kwargs) families; each test case draws several instances.
FAMILIES = {
    "rgg2d": lambda s: rgg_snapshot(int(20 + s % 25), seed=s),
    "rgg2d_periodic": lambda s: rgg_snapshot(int(16 + s % 12), periodic=True, seed=s),
    "rgg2d_periodic_x": lambda s: rgg_snapshot(int(18 + s % 15), periodic=[True, False], seed=s),
    "rgg3d": lambda s: rgg_snapshot(int(20 + s % 25), dim=3, degree=7.0, seed=s),
    "rgg3d_periodic": lambda s: rgg_snapshot(
        int(20 + s % 10), dim=3, degree=6.0, periodic=[False, True, True], seed=s
    ),
    "packing": lambda s: packing_snapshot(4 + s % 2, 5, seed=s),
    "packing_periodic": lambda s: packing_snapshot(4, 5, seed=s, periodic_x=True),
}
N_INSTANCES = {
    "rgg2d": 40,
    "rgg2d_periodic": 20,
    "rgg2d_periodic_x": 20,
    "rgg3d": 35,
    "rgg3d_periodic": 15,
    "packing": 35,
    "packing_periodic": 15,
}  # 180 instances
#: Families whose small instances have components beside the giant above its level.
HUB_FAMILIES = set(FAMILIES) - {"rgg3d"}


def r_values(net, rng):
    grid = list(np.linspace(0.0, 1.0, 11))
    w = net.edges[2]
    if w.size:
        grid += list(rng.choice(w, size=min(4, w.size), replace=False))  # exact ties
    return np.unique(np.asarray(grid))


def wall_positions(net, ax):
    """Positions in ``net.contact_rows`` of the contacts touching the low and the high wall of ``ax``."""
    lo, hi = net.wall_vertices(ax)
    return np.unique(lo >> 1), np.unique(hi >> 1)


def check_instance(snap, rng, share_giant):
    net = LinearityNetwork(snap)
    r = r_values(net, rng)
    st = net.sweep(r, net.contact_rows, share_giant=share_giant)
    assert np.array_equal(st.seed_rows, net.contact_rows) and np.array_equal(st.r, r)
    n_compared = 0
    fn_mean = st.fn_mean
    for k, rv in enumerate(r):
        union_c, union_p, union_fn = set(), set(), 0.0
        for si, row in enumerate(net.contact_rows):
            ref = reference_cluster(net, int(row), float(rv))
            if ref is None:
                assert not st.is_cluster[si, k]
                continue
            n_compared += 1
            assert st.is_cluster[si, k]
            assert st.size[si, k] == ref["size"]
            assert st.n_particles[si, k] == ref["n_particles"]
            assert tuple(st.span[si, k]) == ref["spans"]
            assert math.isclose(fn_mean[si, k], ref["fn_mean"], rel_tol=1e-9, abs_tol=1e-12)
            if not ref["wraps"]:  # a wrapping cluster's unwrapping (and rg) depends on the tree
                assert math.isclose(st.rg[si, k], ref["rg"], rel_tol=1e-7, abs_tol=1e-9)
            union_c |= set(ref["contacts"].tolist())
            union_p |= set(ref["particles"].tolist())
        fn = snap.contacts["fn"].to_numpy()
        union_fn = fn[sorted(union_c)].sum() if union_c else 0.0
        assert st.union_contacts[k] == len(union_c)
        assert st.union_particles[k] == len(union_p)
        assert st.union_fn[k] == pytest.approx(union_fn, rel=1e-9, abs=1e-12)
    return n_compared, st.shared_root, st.n_hubs


def low_hub_bars(monkeypatch):
    """Low size bars for the shared giant and the other hubs, so that they run on small graphs."""
    monkeypatch.setattr(sweep_mod, "GIANT_MIN_VERTICES", 8)
    monkeypatch.setattr(sweep_mod, "HUB_MIN_VERTICES", 3)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_fast_clusters_equal_reference_bfs(family, monkeypatch):
    low_hub_bars(monkeypatch)
    rng = np.random.default_rng(1234)
    total, with_giant, with_hubs = 0, 0, 0
    for s in range(N_INSTANCES[family]):
        snap = FAMILIES[family](1000 + s)
        n, z, hubs = check_instance(snap, rng, share_giant=True)
        total += n
        with_giant += z >= 0
        with_hubs += hubs > 1
    assert total > 200 * N_INSTANCES[family] // 10
    assert with_giant > 0  # the shared-giant shortcut was exercised
    if family in HUB_FAMILIES:
        assert with_hubs > 0  # and so were hubs beside the giant


@pytest.mark.parametrize("family", ["rgg2d", "rgg2d_periodic_x", "rgg3d_periodic"])
def test_hubs_give_the_reference_clusters_on_larger_graphs(family, monkeypatch):
    # Graphs of a few hundred contacts, large enough for components beside the giant
    # above the giant's level; every seed at every r against the plain BFS.
    low_hub_bars(monkeypatch)
    # A giant of a fifth of the graph: its level is lower, and above it
    # there are other components of a few vertices to share.
    monkeypatch.setattr(sweep_mod, "GIANT_MIN_FRACTION", 0.2)
    make = {
        "rgg2d": lambda s: rgg_snapshot(120, seed=s),
        "rgg2d_periodic_x": lambda s: rgg_snapshot(100, periodic=[True, False], seed=s),
        "rgg3d_periodic": lambda s: rgg_snapshot(
            90, dim=3, degree=6.0, periodic=[False, True, True], seed=s
        ),
    }[family]
    rng = np.random.default_rng(99)
    hubs, seeds_on_other_hubs = [], 0
    for s in range(3):
        snap = make(500 + s)
        _, _, h = check_instance(snap, rng, share_giant=True)
        hubs.append(h)
        net = LinearityNetwork(snap)
        seed_q = np.arange(net.contact_rows.size)
        sw, union = sweep_mod._prepared(
            snap, net._built, net._wallbits, np.linspace(0, 1, 11), seed_q, True, 1
        )
        sums = sweep_mod.run_kernel(sw, seed_q, union)
        seeds_on_other_hubs += int(((sums.hub > 0) & (sums.hit > 0)).sum())
    assert max(hubs) >= 2, hubs
    assert seeds_on_other_hubs > 0  # some seeds shared a hub other than the giant


@pytest.mark.parametrize("periodic", [False, [True, False]])
def test_giant_shortcut_off_gives_same_numbers(monkeypatch, periodic):
    low_hub_bars(monkeypatch)
    snap = rgg_snapshot(400, seed=77, periodic=periodic)
    net = LinearityNetwork(snap)
    r = np.linspace(0, 1, 41)
    a = net.sweep(r, net.contact_rows, share_giant=True)
    b = net.sweep(r, net.contact_rows, share_giant=False)
    assert a.shared_root >= 0 and b.shared_root == -1
    assert a.n_hubs > 1 and b.n_hubs == 0
    for key in ("size", "n_particles", "span", "is_cluster", "union_contacts", "union_particles"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    keys = ("rg", "fn_mean", "union_fn") if not periodic else ("fn_mean", "union_fn")
    for key in keys:  # (rg of clusters wrapping the periodic axis depends on the tree)
        assert np.allclose(getattr(a, key), getattr(b, key), rtol=1e-9, equal_nan=True), key


@pytest.mark.parametrize("family", ["rgg2d", "rgg3d", "packing", "rgg2d_periodic_x"])
def test_threshold_equals_brute_force_sweep(family):
    n_checked = 0
    for s in range(12):
        snap = FAMILIES[family](2000 + s)
        net = LinearityNetwork(snap)
        w = np.unique(net.edges[2])
        for ax in net.wall_axes:
            fast = net.threshold(ax)
            # r* is one of the edge weights (or -inf): sweep them all, highest first
            brute = reference_threshold(net, ax, w)
            assert fast == brute
            n_checked += 1
            if np.isfinite(fast):
                # the spanning path is a low-to-high wall path whose weakest triplet is r*
                path = net.spanning_path(ax)
                lo, hi = wall_positions(net, ax)
                pos = np.searchsorted(net.contact_rows, path)
                assert pos[0] in lo and pos[-1] in hi
                if path.size > 1:
                    src, dst, wt = net.edges
                    lookup = {
                        (int(a) >> 1, int(b) >> 1): 0.0 for a, b in zip(src, dst, strict=True)
                    }
                    for a, b, x in zip(src, dst, wt, strict=True):
                        key = (int(a) >> 1, int(b) >> 1)
                        lookup[key] = max(lookup[key], x)
                    steps = [lookup[(int(pos[i]), int(pos[i + 1]))] for i in range(pos.size - 1)]
                    assert min(steps) >= fast
    assert n_checked >= 10


@pytest.mark.parametrize("family", ["rgg2d", "packing", "rgg3d"])
def test_wall_seeded_clusters_span_exactly_below_threshold(family):
    for s in range(10):
        snap = FAMILIES[family](3000 + s)
        net = LinearityNetwork(snap)
        for ax in net.wall_axes:
            rstar = net.threshold(ax)
            col = f"spans_{'xyz'[ax]}"
            probes = list(np.linspace(0, 1, 21))
            if np.isfinite(rstar):
                probes += [rstar, np.nextafter(rstar, 2.0)]
            # seeds on this axis' walls (a seed on another axis' wall can be a "Y")
            wall_rows = net.contact_rows[np.union1d(*wall_positions(net, ax))]
            for r in probes:
                spans = bool(net.clusters(r, seeds=wall_rows)[col].any())
                assert spans == (r <= rstar), (s, ax, r, rstar)


@pytest.mark.parametrize("family", ["rgg2d", "packing", "rgg3d_periodic"])
def test_cluster_criterion_threshold_equals_brute_force(family):
    for s in range(8):
        snap = FAMILIES[family](4000 + s)
        net = LinearityNetwork(snap)
        w = np.unique(net.edges[2])[::-1]
        for ax in net.wall_axes:
            fast = net.threshold(ax, criterion="cluster")
            brute = -np.inf
            for r in w:  # highest r at which any seed's cluster spans
                if any(
                    (cl := reference_cluster(net, int(row), float(r))) is not None
                    and cl["spans"][ax]
                    for row in net.contact_rows
                ):
                    brute = float(r)
                    break
            assert fast == brute
            assert fast >= net.threshold(ax)


def test_cluster_members_equal_reference():
    rng = np.random.default_rng(5)
    for s in range(10):
        snap = FAMILIES["rgg2d"](5000 + s) if s % 2 else FAMILIES["rgg2d_periodic"](5000 + s)
        net = LinearityNetwork(snap)
        for row in rng.choice(net.contact_rows, size=10, replace=False):
            for r in (0.0, 0.4, 0.7, 0.95):
                ref = reference_cluster(net, int(row), r)
                got = net.cluster_members(int(row), r)
                want = np.zeros(0, np.int64) if ref is None else ref["contacts"]
                assert np.array_equal(got, want)


@pytest.mark.parametrize("periodic", [False, [True, False]])
def test_hub_searches_above_the_giant_equal_full_searches(monkeypatch, periodic):
    # A hub inside the giant's component up to level g is searched only above
    # g and takes the giant's levels below; that must equal its full search.
    low_hub_bars(monkeypatch)
    monkeypatch.setattr(sweep_mod, "GIANT_MIN_FRACTION", 0.2)
    from contactnet.graph._kernels import bucket_maximin

    n_truncated = 0
    for s in range(500, 506):
        snap = rgg_snapshot(160, periodic=periodic, seed=s)
        net = LinearityNetwork(snap)
        seed_q = np.arange(net.contact_rows.size)
        sw, _ = sweep_mod._prepared(
            snap, net._built, net._wallbits, np.linspace(0, 1, 11), seed_q, True, 1
        )
        sh, lg = sw.shared, sw.lg
        nv = lg.n_vertices
        full = [bucket_maximin(*lg, np.array([z], np.int64), 0) for z in sh.roots]
        back = [bucket_maximin(*lg, np.array([z ^ 1], np.int64), 0) for z in sh.roots]
        comp = [np.minimum(f, b[np.arange(nv) ^ 1]) for f, b in zip(full, back, strict=True)]
        for m in range(sh.roots.size):
            assert np.array_equal(sh.fz[m], full[m])
            assert np.array_equal(sh.rc[m], np.maximum(full[m][0::2], full[m][1::2]))
        assert np.array_equal(sh.hubg, np.max(comp, axis=0))
        n_truncated += sum(comp[0][z] > 0 for z in sh.roots[1:])
    assert n_truncated > 0


def test_hub_searches_on_threads_equal_serial(monkeypatch):
    low_hub_bars(monkeypatch)
    monkeypatch.setattr(sweep_mod, "GIANT_MIN_FRACTION", 0.3)
    monkeypatch.setattr(sweep_mod, "HUB_MIN_VERTICES", 2)
    n_hubs = []
    for periodic in (False, [True, False]):
        snap = rgg_snapshot(1000, periodic=periodic, seed=41)
        net = LinearityNetwork(snap)
        r = np.linspace(0, 1, 41)
        a, b = (
            sweep_mod.prepare(
                snap, net._built, net._wallbits, r, share_giant=True, any_seeds=True, n_threads=t
            ).shared
            for t in (1, 3)
        )
        n_hubs.append(a.roots.size)
        for name in ("roots", "fz", "hubg", "hubid", "rc", "pr", "upz", "ppos"):
            x, y = getattr(a, name), getattr(b, name)
            assert (x is None and y is None) or np.array_equal(x, y), name
    assert min(n_hubs) > 2, n_hubs  # the threaded path ran
