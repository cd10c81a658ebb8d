"""Peters force chains: analytic packings, a real sample checked by a plain loop, and the overlap comparison."""

import math

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, Snapshot
from contactnet.analysis._chains import _chain_paths
from contactnet.errors import DataError, ParameterError

R = 0.5  # every disc in the hand-built packings


def _snap(xy, pairs, fn, wall=None, box=None, periodic=False):
    """Discs of radius R at ``xy`` (ids 0..), contacts ``pairs`` with normal forces ``fn``."""
    xy = np.asarray(xy, dtype=float)
    dim = xy.shape[1]
    parts = pd.DataFrame(
        {"id": np.arange(len(xy)), "radius": R, **{a: xy[:, k] for k, a in enumerate("xyz"[:dim])}}
    )
    parts["wall"] = np.zeros(len(xy), bool) if wall is None else np.asarray(wall)
    cons = pd.DataFrame(pairs, columns=["i", "j"]).assign(
        fn=np.broadcast_to(fn, len(pairs)).astype(float), ft=0.0
    )
    if box is None:
        box = Box(xy.min(0) - 1, xy.max(0) + 1, periodic)
    return Snapshot.from_pandas(parts, cons, box)


def _column(n, F=1.0):
    """A wall disc, n grains stacked on it (ids 1..n, y = 1..n) and a wall disc on top: every contact carries F."""
    xy = [(0.0, float(k)) for k in range(n + 2)]
    wall = [True] + [False] * n + [True]
    return _snap(xy, [(k, k + 1) for k in range(n + 1)], F, wall)


def test_a_column_loaded_top_and_bottom_is_one_chain():
    F = 2.0
    fc = cn.force_chains(_column(6, F))
    t = fc.to_frame()
    assert len(t) == 1
    row = t.iloc[0]
    assert row["particles"] == (1, 2, 3, 4, 5, 6)  # all loaded discs, bottom to top
    assert row["length"] == 6
    # Each grain: two contacts, each adds fn R n⊗n, over the area π R²: σ1 = 2 F / (π R).
    assert row["mean_stress"] == pytest.approx(2 * F / (math.pi * R))
    assert row["orientation"] == pytest.approx(90.0)
    assert row["extent"] == pytest.approx(5.0)
    pf = fc.particles_frame()
    assert pf["id"].tolist() == [1, 2, 3, 4, 5, 6] and pf["position"].tolist() == list(range(6))
    # The chain contacts are the five grain-grain contacts (rows 1..5), not the two wall contacts.
    assert fc.contact_rows.tolist() == [1, 2, 3, 4, 5]
    st = fc.particle_stress()
    np.testing.assert_allclose(np.abs(st.loc[~st["wall"], "d_y"]), 1.0)


def test_a_chain_is_listed_bottom_to_top_whatever_the_ids():
    n = 5
    xy = [(0.0, float(n + 1 - k)) for k in range(n + 2)]  # id 0 is the lid, id n + 1 the floor
    wall = [True] + [False] * n + [True]
    t = cn.force_chains(_snap(xy, [(k, k + 1) for k in range(n + 1)], 1.0, wall)).to_frame()
    assert t["particles"].tolist() == [(5, 4, 3, 2, 1)]
    assert t.iloc[0]["orientation"] == pytest.approx(90.0)


def _lattice(nx, ny, F=1.0, Fh=0.0):
    """Square lattice of nx x ny grains (spacing 2R) between a floor and a lid of wall discs, one per column.

    Vertical contacts carry F, horizontal ones Fh.
    """
    ids = {}
    xy, wall = [], []
    for c in range(nx):
        for r in range(ny + 2):
            ids[c, r] = len(xy)
            xy.append((float(c), float(r)))
            wall.append(r in (0, ny + 1))
    pairs, fn = [], []
    for (c, r), i in ids.items():
        if (c, r + 1) in ids:
            pairs.append((i, ids[c, r + 1]))
            fn.append(F)
        if (c + 1, r) in ids and 0 < r <= ny:
            pairs.append((i, ids[c + 1, r]))
            fn.append(Fh)
    return _snap(xy, pairs, np.array(fn), wall), ids


@pytest.mark.parametrize("Fh", [0.0, 0.05])
def test_b_square_lattice_under_vertical_load_gives_the_columns(Fh):
    nx, ny = 4, 5
    snap, ids = _lattice(nx, ny, F=1.0, Fh=Fh)
    t = cn.force_chains(snap).to_frame()
    columns = {tuple(ids[c, r] for r in range(1, ny + 1)) for c in range(nx)}
    assert set(t["particles"]) == columns
    np.testing.assert_allclose(t["orientation"], 90.0)
    assert (t["length"] == ny).all()


def test_c_unloaded_packing_has_no_chains():
    snap, _ = _lattice(3, 3, F=0.0, Fh=0.0)
    fc = cn.force_chains(snap)
    assert fc.n_chains == 0
    t = fc.to_frame()
    assert len(t) == 0 and list(t.columns) == [
        "chain",
        "particles",
        "length",
        "mean_stress",
        "orientation",
        "extent",
    ]
    assert len(fc.particles_frame()) == 0 and fc.contact_rows.size == 0
    assert fc.summary()["chains"] == 0
    assert not fc.particle_stress()["stressed"].any()
    fc.plot()


def _bent(n1=4, n2=4, turn=60.0):
    """A wall disc, n1 grains straight up, then n2 grains along a line turned by ``turn`` degrees, then a wall."""
    xy = [(0.0, float(k)) for k in range(n1 + 1)]
    u = (math.sin(math.radians(turn)), math.cos(math.radians(turn)))
    xy += [(k * u[0], n1 + k * u[1]) for k in range(1, n2 + 2)]
    wall = [True] + [False] * (n1 + n2) + [True]
    return _snap(xy, [(k, k + 1) for k in range(n1 + n2 + 1)], 1.0, wall)


def test_d_bent_chain_is_split_beyond_the_angle():
    snap = (
        _bent()
    )  # the bend grain is id 4; its principal axis bisects the two lines, 30 degrees off each
    # A stress threshold every grain passes isolates the angle criterion.
    whole = cn.force_chains(snap, angle=45.0, stress=0.1).to_frame()
    assert whole["particles"].tolist() == [(1, 2, 3, 4, 5, 6, 7, 8)]
    split = cn.force_chains(snap, angle=25.0, stress=0.1).to_frame()
    assert split["particles"].tolist() == [(1, 2, 3), (5, 6, 7, 8)]
    np.testing.assert_allclose(split["orientation"], [90.0, 30.0])
    # With the default mean threshold the bend grain drops out too: its σ1 is (1 + cos 60°)/2 of the others'.
    st = cn.force_chains(snap).particle_stress().set_index("id")
    assert st.loc[4, "sigma1"] == pytest.approx(0.75 * st.loc[2, "sigma1"])
    assert cn.force_chains(snap).to_frame()["particles"].tolist() == [(1, 2, 3), (5, 6, 7, 8)]
    # min_length drops the short piece.
    assert cn.force_chains(snap, angle=25.0, stress=0.1, min_length=4).to_frame()[
        "particles"
    ].tolist() == [(5, 6, 7, 8)]


def test_periodic_ring_is_opened_once():
    n = 6
    xy = [(0.0, float(k)) for k in range(n)]
    box = Box([-1.0, 0.0], [1.0, float(n)], [False, True])
    snap = _snap(xy, [(k, (k + 1) % n) for k in range(n)], 1.0, box=box)
    t = cn.force_chains(snap).to_frame()
    assert (
        len(t) == 1
        and t.iloc[0]["length"] == n
        and sorted(t.iloc[0]["particles"]) == list(range(n))
    )
    assert t.iloc[0]["extent"] == pytest.approx(n - 1)  # summed through the minimum image
    assert t.iloc[0]["orientation"] == pytest.approx(90.0)


def test_loop_opened_at_its_weakest_link():
    a = np.array([0, 1, 2, 3, 4])
    b = np.array([1, 2, 3, 4, 0])
    weak = np.array([0.9, 0.8, 0.7, 0.95, 0.99])  # link 2-3 is the weakest
    rows, lab, kept = _chain_paths(5, a, b, weak, 3)
    assert rows.tolist() == [2, 1, 0, 4, 3]  # the path 2-1-0-4-3, from its end with the lower row
    assert lab.tolist() == [lab[0]] * 5
    assert kept.tolist() == [True, True, False, True, True]


def test_three_d_column_polar_angle():
    xyz = [(0.0, 0.0, float(k)) for k in range(6)]
    snap = _snap(
        xyz, [(k, k + 1) for k in range(5)], 1.0, wall=[True, False, False, False, False, True]
    )
    t = cn.force_chains(snap).to_frame()
    assert t["particles"].tolist() == [(1, 2, 3, 4)]
    assert t.iloc[0]["orientation"] == pytest.approx(0.0)
    # σ1 = 2 F R / (4/3 π R³)
    assert t.iloc[0]["mean_stress"] == pytest.approx(2 / (4 / 3 * math.pi * R**2))


def test_arguments():
    snap = _column(3)
    with pytest.raises(
        ParameterError,
        match=r"^The 'angle' parameter of force_chains must be in \(0, 90\)\. "
        r"Got 120 instead\.$",
    ):
        cn.force_chains(snap, angle=120)
    with pytest.raises(ParameterError, match="'stress' parameter of force_chains"):
        cn.force_chains(snap, stress="median")
    with pytest.raises(ParameterError, match="'min_length' parameter of force_chains"):
        cn.force_chains(snap, min_length=1)
    with pytest.raises(TypeError, match="'snap' parameter of force_chains"):
        cn.force_chains(cn.datasets.load("lammps-compress-2d"))
    parts = pd.DataFrame({"id": [1, 2], "x": [0.0, 1.0], "y": [0.0, 0.0], "radius": 0.5})
    bare = Snapshot.from_pandas(parts, pd.DataFrame({"i": [1], "j": [2]}), Box([-1, -1], [2, 1]))
    with pytest.raises(DataError, match="needs contact forces"):
        cn.force_chains(bare)


# ------------------------------------------------------------ real sample
@pytest.fixture(scope="module")
def sample():
    return cn.datasets.load("lammps-compress-2d")[0]


def _sigma_loop(snap, pid):
    """σ of particle ``pid`` by a plain loop over the contacts (fx fy fz on i; compression positive)."""
    p = snap.particles.set_index("id")
    xp = np.array([p.loc[pid, "x"], p.loc[pid, "y"]])
    sig = np.zeros((2, 2))
    pts = snap.contact_points()
    for k, c in enumerate(snap.contacts.itertuples()):
        if pid not in (c.i, c.j) or (p.loc[c.i, "wall"] and p.loc[c.j, "wall"]):
            continue
        f = np.array([c.fx, c.fy]) * (1 if c.i == pid else -1)
        arm = pts[k] - xp
        for a in range(2):
            for b in range(2):
                sig[a, b] -= f[a] * arm[b]
    return sig / (math.pi * p.loc[pid, "radius"] ** 2)


def test_e_real_sample_stress_by_a_plain_loop(sample):
    fc = cn.force_chains(sample)
    st = fc.particle_stress().set_index("id")
    grains = st.index[~st["wall"]]
    for pid in list(grains[:3]) + list(fc.particles_frame()["id"][:3]):
        sig = _sigma_loop(sample, pid)
        w, v = np.linalg.eigh(0.5 * (sig + sig.T))
        assert st.loc[pid, "sigma1"] == pytest.approx(w[-1], rel=1e-9)
        assert abs(v[:, -1] @ st.loc[pid, ["d_x", "d_y"]].to_numpy(float)) == pytest.approx(
            1.0, abs=1e-9
        )
    assert fc.threshold == pytest.approx(st.loc[grains, "sigma1"].mean())


def test_e_particle_stresses_sum_to_the_contact_stress(sample):
    # Σ_p V_p σ^p = -Σ_c f ⊗ (x_j - x_i): the per-particle form summed is the contact form of stress_tensor.
    from contactnet.analysis._chains import particle_stress

    V = math.pi * sample.particles["radius"].to_numpy() ** 2
    total = np.einsum("p,pab->ab", V, particle_stress(sample))
    np.testing.assert_allclose(total, cn.stress_tensor(sample, volume=1.0).to_numpy(), rtol=1e-9)


def test_e_real_sample_chain_invariants(sample):
    angle = 45.0
    fc = cn.force_chains(sample, angle=angle)
    t = fc.to_frame()
    assert fc.n_chains > 5
    st = fc.particle_stress().set_index("id")
    p = sample.particles.set_index("id")
    pairs = {
        (i, j): k
        for k, (i, j) in enumerate(zip(sample.contacts["i"], sample.contacts["j"], strict=True))
    }
    seen, links = set(), []
    for ch in t.itertuples():
        assert ch.length == len(ch.particles) >= 3
        assert not seen & set(ch.particles)  # each particle in one chain at most
        seen |= set(ch.particles)
        assert ch.mean_stress == pytest.approx(st.loc[list(ch.particles), "sigma1"].mean())
        for a, b in zip(ch.particles[:-1], ch.particles[1:], strict=True):
            links.append(pairs[min(a, b), max(a, b)])  # consecutive particles touch
            u = np.array([p.loc[b, "x"] - p.loc[a, "x"], p.loc[b, "y"] - p.loc[a, "y"]])
            u /= np.linalg.norm(u)
            for q in (a, b):
                assert st.loc[q, "stressed"] and not st.loc[q, "wall"]
                d = st.loc[q, ["d_x", "d_y"]].to_numpy(float)
                assert abs(u @ d) > math.cos(math.radians(angle))
        e = np.array(
            [
                p.loc[ch.particles[-1], "x"] - p.loc[ch.particles[0], "x"],
                p.loc[ch.particles[-1], "y"] - p.loc[ch.particles[0], "y"],
            ]
        )
        assert e[1] > 0 or (e[1] == 0 and e[0] > 0)  # ordered so the end-to-end vector points up
        assert ch.orientation == pytest.approx(math.degrees(math.atan2(e[1], e[0])))
    assert sorted(links) == fc.contact_rows.tolist()
    assert set(st.index[st["chain"] >= 0]) == seen
    # Tighter angles give fewer chain particles.
    assert len(cn.force_chains(sample, angle=20.0).particles_frame()) <= len(seen)


def test_plot_and_repr(sample):
    fc = cn.force_chains(sample)
    assert fc.plot() is not None
    assert "ForceChains" in repr(fc) and "chains" in fc._repr_html_()


# ----------------------------------------------------------------- overlap
def test_chain_overlap_matches_a_direct_count(sample):
    ov = cn.chain_overlap(sample, 0.6, n_null=4, seed=1)
    t = ov.to_frame()
    assert t["forces"].tolist() == ["real"] + ["shuffled"] * 4
    sub = set(cn.LinearityNetwork(sample).subnetwork_contacts(0.6).tolist())
    rows = cn.force_chains(sample).contact_rows
    assert ov.fraction == pytest.approx(np.mean([r in sub for r in rows]))
    # Copy m is force_chains on the shuffle with SeedSequence([seed, m]).
    rng = np.random.default_rng(np.random.SeedSequence([1, 1]))
    from contactnet.analysis._null import shuffle_snapshot

    rows1 = cn.force_chains(shuffle_snapshot(sample, rng)).contact_rows
    assert t.iloc[2]["chain_contacts"] == rows1.size
    assert t.iloc[2]["fraction"] == pytest.approx(np.mean([r in sub for r in rows1]))
    net = sample.network_mask()
    assert ov.baseline == pytest.approx(np.mean([r in sub for r in np.flatnonzero(net)]))
    again = cn.chain_overlap(sample, 0.6, n_null=4, seed=1)
    pd.testing.assert_frame_equal(again.to_frame(), t)
    assert ov.plot() is not None
    with pytest.raises(ParameterError, match="'r' parameter of chain_overlap"):
        cn.chain_overlap(sample, 1.5)
    with pytest.raises(ParameterError, match="'n_null' parameter of chain_overlap"):
        cn.chain_overlap(sample, 0.6, n_null=-1)
