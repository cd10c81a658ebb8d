"""LinearityNetwork.accumulate (per-r sums folded block by block) against the per-seed sweep."""

import tracemalloc

import numpy as np
import pytest
from _cn_graph_helpers import rgg_snapshot

import contactnet as cn
from contactnet.errors import ParameterError
from contactnet.graph import LinearityNetwork, SweepSums

R = np.linspace(0, 1, 21)
FIELDS = [f for f in SweepSums.__dataclass_fields__]


def samples():
    out = [
        (name, cn.datasets.load(name)[k])
        for name, k in (
            ("dem-isotropic-2d", 0),
            ("dem-uniaxial-2d", 1),
            ("dem-silo-3d", 0),
            ("lammps-triclinic-2d", 0),
            ("yade-settle-3d", 2),
            ("lattice-2d", 0),
        )
    ]
    out += [
        ("rgg-2d-periodic-x", rgg_snapshot(400, periodic=[True, False], seed=5)),
        ("rgg-3d-periodic-xy", rgg_snapshot(500, dim=3, periodic=[True, True, False], seed=6)),
        ("rgg-2d", rgg_snapshot(400, seed=7)),
    ]
    return out


def old_reduction(sw, axes):
    """What analysis/_percolation.config_stats computed from the per-seed arrays before accumulate."""
    span = sw.spans(axes)
    ok = sw.is_cluster & ~span
    size = np.where(ok, sw.size, 0).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(sw.is_cluster, sw.fn_sum / np.maximum(sw.size, 1), 0.0)
    return {
        "n_clusters": ok.sum(axis=0),
        "n_spanning": (sw.is_cluster & span).sum(axis=0),
        "sum_s": size.sum(axis=0),
        "sum_s2": (size**2).sum(axis=0),
        "sum_rg": np.where(ok, sw.rg, 0.0).sum(axis=0),
        "n_all": sw.is_cluster.sum(axis=0),
        "fn_cluster_sum": means.sum(axis=0),
        "fn_pooled_sum": np.where(sw.is_cluster, sw.fn_sum, 0.0).sum(axis=0),
        "size_pooled": np.where(sw.is_cluster, sw.size, 0).sum(axis=0),
    }


def assert_same(a: SweepSums, b: SweepSums):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), name
        else:
            assert x == y, name


@pytest.mark.parametrize("name,snap", samples(), ids=[n for n, _ in samples()])
def test_accumulate_is_the_reduction_of_the_sweep_exactly(name, snap, small_giant):
    net = LinearityNetwork(snap)
    options = [("random", {"seed_fraction": 0.3, "seed": 2}), ("walls", {})]
    if snap.has_forces:
        options.append(("strong", {}))
    shared = []
    for seeds, kw in options:
        if not net.seed_rows(seeds, **kw).size:
            continue
        sw = net.sweep(R, seeds, **kw)
        shared.append(sw.shared_root >= 0)
        for axes in (None, [snap.dim - 1], []):
            want = sw.sums(axes)
            for block in (1, 7, None) if sw.n_seeds < 100 else (7, None):
                assert_same(net.accumulate(R, seeds, axes=axes, seed_block=block, **kw), want)
            assert_same(net.sweep(R, seeds, per_seed=False, axes=axes, seed_block=5, **kw), want)
            for key, value in old_reduction(
                sw, axes
            ).items():  # the numbers percolation gave before
                np.testing.assert_array_equal(getattr(want, key), value, err_msg=key)
            np.testing.assert_array_equal(want.union_particles, sw.union_particles)
            assert want.n_seeds == sw.n_seeds and want.axes == tuple(
                range(snap.dim) if axes is None else axes
            )
    if name.startswith("rgg"):
        assert any(shared)  # the shortcut's shared totals are folded block by block too


def test_accumulate_memory_does_not_grow_with_seeds():
    net = LinearityNetwork(rgg_snapshot(1500, seed=3))
    r = np.linspace(0, 1, 101)
    net.accumulate(r, net.contact_rows[:10])  # compile / warm caches outside the traced calls

    def peak(f):
        tracemalloc.start()
        try:
            f()
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    seeds = net.contact_rows  # every contact a seed: S x K per-seed arrays
    p_sweep = peak(lambda: net.sweep(r, seeds))
    p_acc = peak(lambda: net.accumulate(r, seeds, seed_block=128))
    assert p_acc < p_sweep / 4
    assert seeds.size * r.size * 8 * 4 < p_sweep  # the sweep does hold several (S, K) arrays


def test_accumulate_arguments():
    net = LinearityNetwork(rgg_snapshot(200, seed=11))
    acc = net.accumulate([0.5, 0.2], seeds="random", seed_fraction=0.2, seed=3, axes="y")
    assert isinstance(acc, SweepSums) and acc.r.tolist() == [0.2, 0.5] and acc.axes == (1,)
    assert repr(acc) == f"<SweepSums seeds={acc.n_seeds} r=2 in [0.2, 0.5] axes=[1]>"
    with pytest.raises(ValueError, match="read-only"):
        acc.sum_s[0] = 1.0
    for bad in (0, -3, 1.5, True):
        with pytest.raises(ParameterError, match="seed_block"):
            net.accumulate([0.5], seed_block=bad)
    with pytest.raises(ParameterError, match="per_seed=False"):
        net.sweep([0.5], axes="y")
    with pytest.raises(ParameterError, match="per_seed=False"):
        net.sweep([0.5], seed_block=10)
    with pytest.raises(ParameterError):
        net.accumulate([1.5])
    empty = net.accumulate([0.5], seeds=np.zeros(0, np.int64))
    assert (
        empty.n_seeds == 0
        and empty.n_clusters.tolist() == [0]
        and empty.union_contacts.tolist() == [0]
    )
    with np.errstate(invalid="ignore"):
        assert np.isnan(empty.union_fn_mean).all()
