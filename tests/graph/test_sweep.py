"""The public cluster engine (LinearityNetwork.sweep -> ClusterSweep) and its argument rules."""

import dataclasses

import numpy as np
import pytest
from _cn_graph_helpers import rgg_snapshot

import contactnet as cn
from contactnet.errors import ParameterError
from contactnet.graph import ClusterSweep, LinearityNetwork


@pytest.fixture(scope="module")
def net():
    return LinearityNetwork(rgg_snapshot(200, seed=11))


def test_exported():
    assert cn.ClusterSweep is ClusterSweep and cn.LinearityNetwork is LinearityNetwork


def test_sweep_shapes_and_read_only(net):
    r = [0.9, 0.0, 0.5, 0.5]  # sorted and made unique
    sw = net.sweep(r, seeds="random", seed_fraction=0.2, seed=3)
    S = sw.n_seeds
    assert isinstance(sw, ClusterSweep) and S == round(0.2 * net.contact_rows.size)
    assert sw.r.tolist() == [0.0, 0.5, 0.9]
    assert np.array_equal(sw.seed_rows, net.seed_rows("random", seed_fraction=0.2, seed=3))
    for name in ("is_cluster", "size", "n_particles", "fn_sum", "rg", "fn_mean"):
        assert getattr(sw, name).shape == (S, 3), name
    assert sw.span.shape == (S, 3, 2) and sw.dim == 2
    for name in ("union_contacts", "union_fn", "union_particles", "union_fn_mean"):
        assert getattr(sw, name).shape == (3,), name
    with pytest.raises(dataclasses.FrozenInstanceError):
        sw.size = None
    with pytest.raises(ValueError, match="read-only"):
        sw.size[0, 0] = 7
    assert repr(sw) == f"<ClusterSweep seeds={S} r=3 in [0, 0.9] dim=2>"


def test_sweep_agrees_with_clusters_at_each_r(net):
    r = np.array([0.0, 0.3, 0.6, 0.85])
    sw = net.sweep(r, seeds="walls")
    for k, rv in enumerate(r):
        df = net.clusters(rv, seeds="walls")
        ok = sw.is_cluster[:, k]
        assert np.array_equal(df["seed_row"], sw.seed_rows[ok])
        assert np.array_equal(df["size"], sw.size[ok, k])
        assert np.array_equal(df["n_particles"], sw.n_particles[ok, k])
        assert np.allclose(df["rg"], sw.rg[ok, k])
        assert np.allclose(df["fn_mean"], sw.fn_mean[ok, k])
        assert np.array_equal(df["spans_x"] | df["spans_y"], sw.spans()[ok, k])
        assert np.array_equal(df["spans_y"], sw.spans("y")[ok, k])
        assert np.array_equal(df["spans_x"], sw.spans([0])[ok, k])
    assert not sw.spans([]).any()
    assert np.all(sw.size[~sw.is_cluster] == 0) and np.isnan(sw.rg[~sw.is_cluster]).all()
    with np.errstate(invalid="ignore"):
        assert np.allclose(sw.union_fn_mean, sw.union_fn / sw.union_contacts, equal_nan=True)


def test_share_giant_off_gives_the_same_numbers(net):
    r = np.linspace(0, 1, 11)
    a = net.sweep(r, net.contact_rows)
    b = net.sweep(r, net.contact_rows, share_giant=False)
    assert b.shared_root == -1
    for name in ("is_cluster", "size", "n_particles", "span", "union_contacts", "union_particles"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.allclose(a.rg, b.rg, equal_nan=True) and np.allclose(a.fn_sum, b.fn_sum)


def test_no_forces_gives_nan_fn_mean():
    net = LinearityNetwork(rgg_snapshot(80, seed=2, forces=False))
    sw = net.sweep([0.2, 0.6], seeds="random", seed_fraction=0.5)
    assert not sw.forces and np.isnan(sw.fn_mean).all() and sw.size.sum() > 0


# ---------------------------------------------------------- argument rules
def test_r_outside_the_range_is_refused(net):
    for call in (
        lambda: net.clusters(1.5),
        lambda: net.subnetwork_contacts(2.0),
        lambda: net.cluster_members(int(net.contact_rows[0]), 1.5),
        lambda: net.sweep([0.5, 1.5]),
        lambda: net.sweep([]),
        lambda: net.clusters(np.nan),
    ):
        with pytest.raises(ParameterError, match="'r' parameter of LinearityNetwork"):
            call()
    with pytest.raises(ParameterError, match=r"must be in \[0, 1\]\. Got 1\.5"):
        net.clusters(1.5)
    with pytest.raises(TypeError, match="'r' parameter"):
        net.clusters("0.5")
    with pytest.raises(ParameterError, match="keep_nonpositive"):
        net.sweep([-0.5, 0.5])
    full = LinearityNetwork(net.snapshot, keep_nonpositive=True)
    assert full.sweep([-0.5, 0.5]).r.tolist() == [-0.5, 0.5]
    with pytest.raises(ParameterError, match=r"\[-1, 1\]"):
        full.clusters(-1.5)
    assert net.clusters(np.float64(0.5)).equals(
        net.clusters(np.array(0.5))
    )  # 0-d arrays are numbers


def test_bool_mask_seeds_are_a_mask(net):
    m = net.snapshot.n_contacts
    rows = np.sort(np.random.default_rng(0).choice(net.contact_rows, size=9, replace=False))
    mask = np.zeros(m, bool)
    mask[rows] = True
    assert np.array_equal(net.seed_rows(mask), rows)
    assert net.clusters(0.4, seeds=mask).equals(net.clusters(0.4, seeds=rows))
    a, b = net.sweep([0.2, 0.7], seeds=mask), net.sweep([0.2, 0.7], seeds=rows)
    assert np.array_equal(a.seed_rows, b.seed_rows) and np.array_equal(a.size, b.size)
    with pytest.raises(ParameterError, match="one entry per contact"):
        net.clusters(0.4, seeds=mask[:-1])


def test_float_seeds_are_refused(net):
    with pytest.raises(TypeError, match=r"'seeds' parameter of LinearityNetwork\.clusters"):
        net.clusters(0.5, seeds=np.array([1.0, 2.0]))
    with pytest.raises(TypeError):
        net.sweep([0.5], seeds=[0.5])
    with pytest.raises(TypeError):
        net.seed_rows([3.7])
    with pytest.raises(ParameterError, match="'seeds' parameter"):
        net.clusters(0.5, seeds="everything")
    with pytest.raises(ParameterError, match="'seed_fraction' parameter"):
        net.sweep([0.5], seed_fraction=0)
    with pytest.raises(TypeError, match="'seed' parameter"):
        net.sweep([0.5], seed=1.5)


def test_explicit_seeds_keep_their_order(net):
    rows = net.contact_rows[[7, 2, 5]]
    assert net.seed_rows(rows).tolist() == rows.tolist()
    assert net.sweep([0.3], rows).seed_rows.tolist() == rows.tolist()
    c = net.snapshot.contacts
    pairs = np.column_stack(
        [c["j"].to_numpy()[rows], c["i"].to_numpy()[rows]]
    )  # either order in a pair
    assert net.seed_rows(pairs).tolist() == rows.tolist()


def test_axis_goes_through_axis_index(net):
    assert [v.size for v in net.wall_vertices("y")] == [v.size for v in net.wall_vertices(1)]
    with pytest.raises(TypeError, match=r"'axis' parameter of LinearityNetwork\.wall_vertices"):
        net.wall_vertices(1.0)
    with pytest.raises(ParameterError, match=r"'axis' parameter of LinearityNetwork\.threshold"):
        net.threshold("z")  # a 2-D network
    with pytest.raises(ParameterError, match=r"'axis' parameter of ClusterSweep\.spans"):
        net.sweep([0.5]).spans("z")
    with pytest.raises(ParameterError, match="'criterion' parameter"):
        net.threshold(criterion="widest")


def test_thresholds_are_searched_once_per_axis(net):
    per_axis = net.thresholds()
    assert net.threshold() == max(per_axis.values())
    assert net.threshold("y") == per_axis[1]
