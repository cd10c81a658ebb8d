"""Hand-built configurations whose clusters and thresholds are worked out by hand."""

import igraph as ig
import numpy as np
import pandas as pd
import pytest

from contactnet import NoWallsWarning
from contactnet.graph import LinearityNetwork
from contactnet.tables import Box, Snapshot


def make(points, contacts, walls=(), box=None, periodic=False, fn=None):
    pts = np.asarray(points, dtype=float)
    dim = pts.shape[1]
    parts = pd.DataFrame(
        {
            "id": np.arange(len(pts)),
            "radius": 0.5,
            "wall": [k in set(walls) for k in range(len(pts))],
        }
    )
    for a, k in enumerate("xyz"[:dim]):
        parts[k] = pts[:, a]
    con = pd.DataFrame(contacts, columns=["i", "j"])
    if fn is not None:
        con["fn"] = fn
    if box is None:
        lo, hi = pts.min(axis=0) - 1, pts.max(axis=0) + 1
        box = Box(lo, hi, periodic)
    return Snapshot.from_pandas(parts, con, box)


def chain(points, walls_ends=True, **kw):
    n = len(points)
    return make(
        points, [(k, k + 1) for k in range(n - 1)], walls=(0, n - 1) if walls_ends else (), **kw
    )


def test_straight_chain_threshold_is_one():
    snap = chain([(0.0, float(y)) for y in range(8)])
    net = LinearityNetwork(snap)
    assert net.threshold() == 1.0
    assert net.threshold("y") == 1.0
    path = net.spanning_path("y")
    assert sorted(path.tolist()) == list(range(7))
    # the cluster of the middle contact is the whole chain at every r in (0, 1]
    for r in (0.1, 0.5, 1.0):
        df = net.clusters(r, seeds=[3])
        assert df["size"].tolist() == [7] and df["n_particles"].tolist() == [8]
        assert bool(df["spans_y"].iloc[0])
        # 8 points at unit spacing on a line: rg^2 = (n^2 - 1) / 12
        assert df["rg"].iloc[0] == pytest.approx(np.sqrt((64 - 1) / 12))


def test_zigzag_threshold_is_cos_turn():
    turn = np.deg2rad(35.0)
    # alternate directions at +/- turn/2 from the y axis: every triplet turns by `turn`
    pts = [np.zeros(2)]
    for k in range(9):
        a = turn / 2 * (1 if k % 2 else -1)
        pts.append(pts[-1] + [np.sin(a), np.cos(a)])
    snap = chain(pts)
    net = LinearityNetwork(snap)
    assert net.threshold("y") == pytest.approx(np.cos(turn), abs=1e-12)
    assert net.threshold("y", criterion="cluster") == pytest.approx(np.cos(turn), abs=1e-12)
    just_above = np.cos(turn) + 1e-9
    assert net.clusters(just_above, seeds="walls").empty  # every triplet has r_t = cos(turn)
    assert set(net.clusters(np.cos(turn) - 1e-9, seeds="walls")["size"]) == {9}


def test_square_lattice():
    n = 5  # 5 x 5 lattice, bottom and top rows are walls
    pts = [(float(x), float(y)) for y in range(n) for x in range(n)]
    idx = {p: k for k, p in enumerate(pts)}
    con = [(idx[(x, y)], idx[(x + 1, y)]) for y in range(n) for x in range(n - 1)]
    con += [(idx[(x, y)], idx[(x, y + 1)]) for y in range(n - 1) for x in range(n)]
    walls = [k for k, p in enumerate(pts) if p[1] in (0, n - 1)]
    snap = make(pts, con, walls)
    net = LinearityNetwork(snap)
    # horizontal contacts within a wall row are wall-wall: 2 * 4 of them excluded
    assert net.contact_rows.size == len(con) - 2 * (n - 1)
    # only straight (1) and right-angle (0) triplets exist
    assert set(np.round(net.edges[2], 12)) == {0.0, 1.0}
    assert net.threshold("y") == 1.0  # straight columns
    # x sides given explicitly as the left and right columns: straight interior rows span
    cols = snap.with_wall_sides(
        {"x": ([idx[(0, y)] for y in range(n)], [idx[(n - 1, y)] for y in range(n)])}
    )
    assert LinearityNetwork(cols).threshold("x") == 1.0
    # only the corner particles as x sides: their only network contacts are vertical,
    # so any x path turns by a right angle: r* = 0 exactly (r_t = 0 edges are kept)
    corners = snap.with_wall_sides(
        {"x": ([idx[(0, 0)], idx[(0, n - 1)]], [idx[(n - 1, 0)], idx[(n - 1, n - 1)]])}
    )
    assert LinearityNetwork(corners).threshold("x") == 0.0
    row_of = {
        tuple(sorted(p)): k for k, p in enumerate(snap.contacts[["i", "j"]].to_numpy().tolist())
    }
    vertical = row_of[(idx[(2, 1)], idx[(2, 2)])]
    # at r in (0, 1]: the cluster of a vertical contact is its column (4 contacts)
    df = net.clusters(0.5, seeds=[vertical])
    assert (
        df["size"].tolist() == [n - 1]
        and bool(df["spans_y"].iloc[0])
        and not bool(df["spans_x"].iloc[0])
    )
    # at r = 0 right-angle turns are kept (inclusive) and everything not wall-wall is reached
    df0 = net.clusters(0.0, seeds=[vertical])
    assert df0["size"].tolist() == [net.contact_rows.size]
    horizontal = row_of[(idx[(1, 2)], idx[(2, 2)])]
    assert net.clusters(0.7, seeds=[horizontal])["size"].tolist() == [n - 1]


def test_triangle():
    h = np.sqrt(3) / 2
    snap = make([(0, 0), (1, 0), (0.5, h)], [(0, 1), (1, 2), (0, 2)])
    net = LinearityNetwork(snap)
    assert net.n_edges == 0  # every triplet turns by 120 degrees: r_t = -1/2
    assert net.clusters(0.0, seeds=[0]).empty
    full = LinearityNetwork(snap, keep_nonpositive=True)
    # each directed contact continues to the one other contact of its head
    assert full.n_edges == 6
    assert np.allclose(full.edges[2], -0.5)
    assert full.clusters(-0.5 - 1e-9, seeds=[0])["size"].tolist() == [
        3
    ]  # r_t = -1/2 up to rounding
    assert full.clusters(-0.49, seeds=[0]).empty
    # the two directions form two directed 3-cycles: two strong components
    comps = full.graph.connected_components(mode="strong")
    assert sorted(len(c) for c in comps) == [3, 3]


def test_reachability_weak_and_strong_components_differ():
    # A-B-C straight along x, then two 45-degree arms C-D (up) and C-E (down).
    c45 = np.sqrt(0.5)
    pts = [(-1, 0), (0, 0), (1, 0), (1 + c45, c45), (1 + c45, -c45)]
    A, B, C, D, E = range(5)
    con = [(A, B), (B, C), (C, D), (C, E)]
    snap = make(pts, con)
    net = LinearityNetwork(snap)
    r = 0.5
    row = {p: k for k, p in enumerate(map(tuple, snap.contacts[["i", "j"]].to_numpy().tolist()))}
    # Directed reachability, worked out by hand at r = 0.5:
    #   seed AB: A->B => B->C (1) => C->D, C->E (0.707); B->A has no successor -> {AB, BC, CD, CE}
    #   seed CD: D->C => C->B (0.707) => B->A (1); D->C => C->E is a right angle; C->D ends -> {CD, BC, AB}
    assert net.clusters(r, seeds=[row[(A, B)]])["size"].tolist() == [4]
    assert sorted(net.cluster_members(row[(C, D)], r).tolist()) == sorted(
        [row[(C, D)], row[(B, C)], row[(A, B)]]
    )
    assert net.clusters(r, seeds=[row[(C, D)]])["size"].tolist() == [3]
    # igraph's weak and strong components of the kept subgraph give different answers
    g = net.graph
    kept = g.subgraph_edges(g.es.select(weight_ge=r), delete_vertices=False)
    v = net.vertex_of(row[(C, D)])
    weak = kept.connected_components(mode="weak").membership
    strong = kept.connected_components(mode="strong").membership
    weak_contacts = {
        net.vertex_contact[u] for u in range(g.vcount()) if weak[u] in (weak[v], weak[v ^ 1])
    }
    strong_contacts = {
        net.vertex_contact[u] for u in range(g.vcount()) if strong[u] in (strong[v], strong[v ^ 1])
    }
    assert len(weak_contacts) == 4  # includes CE, which CD cannot reach
    assert len(strong_contacts) == 1  # a tree of directed contacts: singletons
    assert isinstance(kept, ig.Graph)


def test_y_spans_by_cluster_criterion_not_by_path():
    # Seed B-C along +x; at C two straight arms at +/-40 degrees climb to the top
    # and bottom walls. Entering C from one arm, the other arm is a turn of 100
    # degrees (r_t = -cos 80 < 0): no wall-to-wall path, but B->C reaches both.
    a = np.deg2rad(40)
    up, down = np.array([np.cos(a), np.sin(a)]), np.array([np.cos(a), -np.sin(a)])
    pts = [(-1.0, 0.0), (0.0, 0.0)]
    con = [(0, 1)]
    for arm in (up, down):
        prev = 1
        for k in range(1, 5):
            pts.append(tuple(k * arm))
            con.append((prev, len(pts) - 1))
            prev = len(pts) - 1
    walls = [5, 9]  # arm ends: top (up arm) and bottom (down arm)
    snap = make(pts, con, walls)
    net = LinearityNetwork(snap)
    assert net.threshold("y") == -np.inf
    assert net.threshold("y", criterion="cluster") == pytest.approx(np.cos(a))
    assert net.threshold("y", criterion="cluster", seeds=[1]) == -np.inf  # a seed on one arm only
    df = net.clusters(0.7, seeds=[0])
    assert df["size"].tolist() == [9] and bool(df["spans_y"].iloc[0])
    assert not net.clusters(0.7, seeds="walls")["spans_y"].any()
    # keeping r_t < 0 (maximal-linearity path): the wall-to-wall path turns by 100 degrees at C
    full = LinearityNetwork(snap, keep_nonpositive=True)
    assert full.threshold("y") == pytest.approx(-np.cos(np.deg2rad(80)), abs=1e-12)
    path = full.spanning_path("y")
    assert path.size == 8 and 0 not in path.tolist()  # both arms, not the seed contact B-C


def test_periodic_chain_across_boundary():
    # a zig-zag chain climbing y in a box periodic in x, positioned across x = 0
    L = 6.0
    turn = np.deg2rad(20.0)
    pts = [np.array([L - 0.3, 0.5])]
    for k in range(7):
        a = turn / 2 * (1 if k % 2 else -1) + np.pi / 2 - 0.4  # leaning so it crosses x = L
        pts.append(pts[-1] + [np.cos(a), np.sin(a)])
    unwrapped = np.array(pts)
    box = Box([0, 0], [L, 8.0], [True, False])
    snap = chain(unwrapped % [L, 100.0], box=box)
    assert (snap.particles["x"].to_numpy() < 2).any() and (
        snap.particles["x"].to_numpy() > 4
    ).any()
    net = LinearityNetwork(snap)
    assert net.threshold("y") == pytest.approx(np.cos(turn), abs=1e-12)
    assert net.threshold("x") == -np.inf  # periodic: no walls
    df = net.clusters(0.5, seeds=[3])
    rg_unwrapped = np.sqrt(((unwrapped - unwrapped.mean(axis=0)) ** 2).sum(axis=1).mean())
    assert df["size"].tolist() == [7]
    assert df["rg"].iloc[0] == pytest.approx(rg_unwrapped, rel=1e-9)
    # without periodicity the same positions are a broken chain: the step across x = 0 is not a unit step
    nonper = chain(unwrapped % [L, 100.0], box=Box([0, 0], [L, 8.0], False))
    # ... and the bottom wall's contact points away from the grains, so that wall is not found
    # (docs/definitions.md §5): r* = -inf, said by a NoWallsWarning
    with pytest.warns(NoWallsWarning, match="low side of y"):
        assert LinearityNetwork(nonper).threshold("y") == -np.inf


def test_seed_kinds():
    pts = [(0.0, float(y)) for y in range(6)]
    fn = [1.0, 5.0, 0.5, 4.0, 0.1]
    snap = chain(pts, fn=fn)
    net = LinearityNetwork(snap)
    # strong: fn >= mean (2.12) -> rows 1 and 3
    assert net.clusters(0.5, seeds="strong")["seed_row"].tolist() == [1, 3]
    assert net.clusters(0.5, seeds="walls")["seed_row"].tolist() == [0, 4]
    by_pairs = net.clusters(0.5, seeds=np.array([[2, 1], [3, 4]]))
    assert by_pairs["seed_row"].tolist() == [1, 3]
    assert by_pairs[["seed_i", "seed_j"]].to_numpy().tolist() == [[1, 2], [3, 4]]
    assert net.clusters(0.5, seeds=[2])["fn_mean"].iloc[0] == pytest.approx(np.mean(fn))
    rnd = net.clusters(0.5, seeds="random", seed_fraction=0.4, seed=7)
    assert len(rnd) == 2 and rnd.equals(
        net.clusters(0.5, seeds="random", seed_fraction=0.4, seed=7)
    )
    with pytest.raises(ValueError, match="seed_fraction"):
        net.clusters(0.5, seeds="random", seed_fraction=0)
    with pytest.raises(ValueError, match="not contacts"):
        net.clusters(0.5, seeds=np.array([[0, 5]]))
