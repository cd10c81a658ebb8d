"""The built graph: edges against a plain triple loop, skew symmetry, vertex map, walls."""

import itertools

import numpy as np
import pandas as pd
import pytest
from _cn_graph_helpers import rgg_snapshot

from contactnet.graph import LinearityNetwork
from contactnet.tables import Box, Snapshot


def brute_edges(snap, keep_nonpositive=False):
    """Every triplet a->b => b->c by a plain loop over contacts, from positions."""
    p = snap.particles
    ids = p["id"].to_numpy()
    wall = dict(zip(ids, p["wall"].to_numpy(), strict=True))
    x = dict(zip(ids, snap.positions, strict=True))
    c = snap.contacts
    pairs = [
        (int(a), int(b)) for a, b in zip(c["i"], c["j"], strict=True) if not (wall[a] and wall[b])
    ]
    directed = pairs + [(b, a) for a, b in pairs]

    def unit(a, b):
        d = snap.box.minimum_image((x[b] - x[a])[None, :])[0]
        return d / np.linalg.norm(d)

    out = {}
    for (a, b), (b2, c2) in itertools.product(directed, directed):
        if b2 == b and c2 != a:
            w = float(unit(a, b) @ unit(b, c2))
            if keep_nonpositive or w >= 0:
                out[(a, b, b2, c2)] = w
    return out


def net_edges(net):
    src, dst, w = net.edges
    t, h = net.vertex_tail, net.vertex_head
    return {(t[u], h[u], t[v], h[v]): float(x) for u, v, x in zip(src, dst, w, strict=True)}


@pytest.mark.parametrize(
    "kw",
    [
        dict(dim=2),
        dict(dim=2, periodic=True),
        dict(dim=3),
        dict(dim=3, periodic=[True, False, True]),
    ],
)
@pytest.mark.parametrize("keep", [False, True])
def test_edges_match_triple_loop(kw, keep):
    snap = rgg_snapshot(60, seed=11, **kw)
    net = LinearityNetwork(snap, keep_nonpositive=keep)
    got, want = net_edges(net), brute_edges(snap, keep)
    assert got.keys() == want.keys()
    assert np.allclose([got[k] for k in want], list(want.values()), atol=1e-12)
    if keep:
        assert min(want.values()) < 0  # the option matters on this instance


@pytest.mark.parametrize("chunk", [1, 7, 64])
def test_edges_built_in_chunks_match_triple_loop(chunk, monkeypatch):
    # Million-contact frames build in chunks of candidates; tiny chunks here,
    # down to one vertex's candidates at a time, against the plain loop.
    from contactnet.graph import _build

    monkeypatch.setattr(_build, "BUILD_CHUNK", chunk)
    snap = rgg_snapshot(60, seed=12, dim=3, periodic=[True, False, True])
    net = LinearityNetwork(snap)
    got, want = net_edges(net), brute_edges(snap)
    assert got.keys() == want.keys()
    assert np.allclose([got[k] for k in want], list(want.values()), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_skew_symmetric(seed):
    snap = rgg_snapshot(200, dim=2 + seed % 2, periodic=bool(seed % 3 == 0), seed=seed)
    net = LinearityNetwork(snap, keep_nonpositive=bool(seed % 2))
    src, dst, w = net.edges
    fwd = sorted(zip(src.tolist(), dst.tolist(), w.tolist(), strict=True))
    rev = sorted(zip((dst ^ 1).tolist(), (src ^ 1).tolist(), w.tolist(), strict=True))
    assert len(fwd) > 100
    assert [f[:2] for f in fwd] == [r[:2] for r in rev]
    assert np.allclose([f[2] for f in fwd], [r[2] for r in rev], rtol=0, atol=1e-12)


def test_vertex_map_and_igraph():
    snap = rgg_snapshot(120, seed=3)
    net = LinearityNetwork(snap)
    c = snap.contacts
    rows = net.contact_rows
    assert net.n_vertices == 2 * rows.size
    assert np.array_equal(net.vertex_contact[0::2], rows) and np.array_equal(
        net.vertex_contact[1::2], rows
    )
    assert np.array_equal(net.vertex_tail[0::2], c["i"].to_numpy()[rows])
    assert np.array_equal(net.vertex_head[0::2], c["j"].to_numpy()[rows])
    assert np.array_equal(net.vertex_tail[1::2], net.vertex_head[0::2])
    for row in rows[:10]:
        v = net.vertex_of(row)
        assert net.vertex_of(row, reverse=True) == v ^ 1
        assert net.vertex_contact[v] == row
    g = net.graph
    assert g.is_directed() and g.vcount() == net.n_vertices and g.ecount() == net.n_edges
    src, dst, w = net.edges
    el = np.array(g.get_edgelist())
    assert np.array_equal(el[:, 0], src) and np.array_equal(el[:, 1], dst)
    assert np.array_equal(np.array(g.es["weight"]), w)


def test_wall_wall_contacts_excluded_and_contact_selection():
    snap = rgg_snapshot(150, seed=4)
    wall = dict(zip(snap.particles["id"], snap.particles["wall"], strict=True))
    c = snap.contacts
    ww = np.array([wall[a] and wall[b] for a, b in zip(c["i"], c["j"], strict=True)])
    assert ww.any()
    net = LinearityNetwork(snap)
    assert np.array_equal(net.contact_rows, np.flatnonzero(~ww))
    with pytest.raises(ValueError, match="not in this network"):
        net.vertex_of(int(np.flatnonzero(ww)[0]))
    sel = np.arange(0, snap.n_contacts, 2)
    sub = LinearityNetwork(snap, contacts=sel)
    assert np.array_equal(sub.contact_rows, np.setdiff1d(sel, np.flatnonzero(ww)))
    mask = np.zeros(snap.n_contacts, bool)
    mask[sel] = True
    assert np.array_equal(LinearityNetwork(snap, contacts=mask).contact_rows, sub.contact_rows)
    # every edge of the subnetwork is an edge of the full network between selected contacts
    full = net_edges(net)
    part = net_edges(sub)
    assert part and all(k in full for k in part)


def test_wall_vertices_follow_wall_sides():
    # 3x3 grid, walls on the bottom and top rows (y), contacts along rows and columns.
    pts = [(x, y) for y in range(3) for x in range(3)]
    parts = pd.DataFrame(
        {
            "id": np.arange(9),
            "x": [p[0] + 0.5 for p in pts],
            "y": [p[1] + 0.5 for p in pts],
            "radius": 0.5,
            "wall": [p[1] in (0, 2) for p in pts],
        }
    )
    con = [
        (a, b)
        for a in range(9)
        for b in range(a + 1, 9)
        if abs(pts[a][0] - pts[b][0]) + abs(pts[a][1] - pts[b][1]) == 1
    ]
    snap = Snapshot.from_pandas(parts, pd.DataFrame(con, columns=["i", "j"]), Box([0, 0], [3, 3]))
    net = LinearityNetwork(snap)
    lo, hi = net.wall_vertices("y")
    # non-wall-wall contacts touching y=0 row: the three vertical ones 0-3, 1-4, 2-5
    assert sorted({tuple(sorted((net.vertex_tail[v], net.vertex_head[v]))) for v in lo}) == [
        (0, 3),
        (1, 4),
        (2, 5),
    ]
    assert sorted({tuple(sorted((net.vertex_tail[v], net.vertex_head[v]))) for v in hi}) == [
        (3, 6),
        (4, 7),
        (5, 8),
    ]
    assert lo.size == 6 and hi.size == 6
    # explicit sides: the vertices are those of the network contacts touching them
    ex = LinearityNetwork(snap.with_wall_sides({"x": ([0, 3, 6], [2, 5, 8])}))
    lx, hx = ex.wall_vertices("x")
    assert {frozenset((ex.vertex_tail[v], ex.vertex_head[v])) for v in lx} == {
        frozenset(p) for p in [(0, 3), (3, 6), (3, 4)]
    }
    assert {frozenset((ex.vertex_tail[v], ex.vertex_head[v])) for v in hx} == {
        frozenset(p) for p in [(2, 5), (5, 8), (4, 5)]
    }


def test_subnetwork_contacts_definition():
    snap = rgg_snapshot(150, seed=5)
    net = LinearityNetwork(snap)
    src, dst, w = net.edges
    for r in (0.0, 0.5, 0.9):
        k = w >= r
        want = np.unique(np.concatenate([net.vertex_contact[src[k]], net.vertex_contact[dst[k]]]))
        assert np.array_equal(net.subnetwork_contacts(r), want)


def test_negative_r_needs_keep_nonpositive():
    snap = rgg_snapshot(50, seed=6)
    with pytest.raises(ValueError, match="keep_nonpositive"):
        LinearityNetwork(snap).clusters(-0.2, seeds="walls")
    df = LinearityNetwork(snap, keep_nonpositive=True).clusters(-0.2, seeds=np.arange(3))
    assert len(df) > 0
