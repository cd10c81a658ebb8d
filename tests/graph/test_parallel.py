"""Seeds of one configuration on threads and on Dask workers: the serial numbers, bit for bit.

Every field of :class:`SweepSums` / :class:`ClusterSweep` is compared with
``np.array_equal`` (not allclose) against the serial run of the same seeds,
on the bundled samples and on RGGs with periodic axes, for several block
sizes (one seed per block, blocks smaller than the number of threads, fewer
blocks than threads, the default).
"""

import threading
import time

import numpy as np
import pandas as pd
import pytest
from _cn_graph_helpers import rgg_snapshot

import contactnet as cn
from contactnet.analysis._percolation import workers
from contactnet.errors import ParameterError
from contactnet.graph import (
    ClusterSweep,
    LinearityNetwork,
    SweepSums,
    _distributed,
    _membership,
    _sweep,
)
from dask_helpers import local_dask

R = np.linspace(0, 1, 21)


def samples():
    out = [
        (name, cn.datasets.load(name)[k])
        for name, k in (
            ("dem-isotropic-2d", 0),
            ("dem-silo-3d", 0),
            ("lammps-triclinic-2d", 0),
            ("yade-settle-3d", 2),
        )
    ]
    out += [
        ("rgg-2d-periodic-x", rgg_snapshot(600, periodic=[True, False], seed=5)),
        ("rgg-3d-periodic-xy", rgg_snapshot(500, dim=3, periodic=[True, True, False], seed=6)),
        ("rgg-2d-periodic", rgg_snapshot(500, periodic=True, seed=8)),
    ]
    return out


SAMPLES = samples()
IDS = [n for n, _ in SAMPLES]


def assert_identical(a, b):
    """Every dataclass field equal: arrays by np.array_equal with the same dtype, the rest by ==."""
    assert type(a) is type(b)
    for name in type(a).__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
        else:
            assert x == y, name


@pytest.fixture(scope="module")
def client():
    with local_dask(processes=False) as c:
        yield c


@pytest.fixture
def thread_names(monkeypatch):
    """The names of the threads that ran a block of seeds (so a test sees the pool was used)."""
    names: set = set()
    real = _sweep.seed_block

    def recording(sw, seed_q, union):
        names.add(threading.current_thread().name)
        return real(sw, seed_q, union)

    monkeypatch.setattr(_sweep, "seed_block", recording)
    return names


def seed_options(net, snap):
    out = [("random", {"seed_fraction": 0.4, "seed": 3}), ("walls", {})]
    if snap.has_forces:
        out.append(("strong", {}))
    return [(s, kw) for s, kw in out if net.seed_rows(s, **kw).size]


@pytest.mark.parametrize("name,snap", SAMPLES, ids=IDS)
def test_accumulate_on_threads_equals_serial_bit_for_bit(name, snap, small_giant, thread_names):
    net = LinearityNetwork(snap)
    shared = []
    for seeds, kw in seed_options(net, snap):
        want = net.accumulate(R, seeds, **kw)  # serial, one block of up to 2048 seeds
        shared.append(want.shared_root >= 0)
        n = want.n_seeds
        for n_threads in (2, 3):
            # one seed per block; blocks of 2 (< 3 threads); about n / 2 (fewer blocks than
            # threads); the threaded default (about a quarter of a thread's share)
            for block in (1, 2, max(1, n // 2), None):
                got = net.accumulate(R, seeds, n_threads=n_threads, seed_block=block, **kw)
                assert_identical(got, want)
        # the same seeds as explicit rows, fewer seeds than threads
        few = want.seed_rows[:2]
        assert_identical(net.accumulate(R, few, n_threads=4), net.accumulate(R, few))
    assert any(n.startswith("contactnet-seeds") for n in thread_names)  # the pool did run blocks
    if name.startswith("rgg"):
        assert any(shared)  # the giant shortcut's shared totals were added on the threads too


@pytest.mark.parametrize("name,snap", SAMPLES, ids=IDS)
def test_per_seed_sweep_on_threads_equals_serial(name, snap, small_giant, monkeypatch):
    net = LinearityNetwork(snap)
    monkeypatch.setattr(_sweep, "MIN_BLOCK", 3)  # several blocks on these small graphs
    for seeds, kw in seed_options(net, snap):
        want = net.sweep(R, seeds, **kw)
        got = net.sweep(R, seeds, n_threads=2, **kw)
        assert isinstance(got, ClusterSweep)
        assert_identical(got, want)
        # the per-seed arrays reduce to the threaded sums
        assert_identical(
            net.accumulate(R, seeds, n_threads=2, seed_block=5, **kw), want.sums(None)
        )


@pytest.mark.parametrize("name,snap", SAMPLES, ids=IDS)
def test_accumulate_on_dask_equals_serial_bit_for_bit(name, snap, small_giant, client):
    net = LinearityNetwork(snap)
    for seeds, kw in seed_options(net, snap):
        want = net.accumulate(R, seeds, axes=[snap.dim - 1], **kw)
        for block, n_threads in ((None, None), (3, None), (1, 2)):
            got = net.accumulate(
                R,
                seeds,
                axes=[snap.dim - 1],
                client=client,
                seed_block=block,
                n_threads=n_threads,
                **kw,
            )
            assert_identical(got, want)
        per_seed = net.sweep(R, seeds, client=client, **kw)
        assert_identical(per_seed, net.sweep(R, seeds, **kw))
        assert_identical(
            net.sweep(R, seeds, per_seed=False, client=client, **kw),
            net.accumulate(R, seeds, **kw),
        )


def test_dask_chunks_cover_every_seed_in_order(client):
    """More chunks than one: the fold chain runs, and the seeds stay in order."""
    net = LinearityNetwork(rgg_snapshot(2500, periodic=[True, False], seed=12))
    seeds = net.seed_rows("random", seed_fraction=0.5, seed=1)
    starts = _distributed.chunk_starts(client, seeds.size)
    assert len(starts) - 1 >= 4 and starts[-1] == seeds.size  # 4 chunks per worker thread
    got = net.accumulate(R, seeds, client=client)
    assert_identical(got, net.accumulate(R, seeds))
    assert got.seed_rows.tolist() == seeds.tolist()
    empty = net.accumulate(R, seeds[:0], client=client)
    assert_identical(empty, net.accumulate(R, seeds[:0]))


def test_accumulate_on_dask_worker_processes():
    """Worker processes: the Sweep is pickled and scattered, the kernels are loaded from numba's cache."""
    snap = rgg_snapshot(1200, periodic=[True, False], seed=9)
    net = LinearityNetwork(snap)
    want = net.accumulate(R, "random", seed_fraction=0.5)
    with local_dask(processes=True) as c:
        assert_identical(net.accumulate(R, "random", seed_fraction=0.5, client=c), want)


def test_run_ordered_consumes_in_item_order_whatever_finishes_first():
    # item k sleeps less the larger k is, so later items finish first
    items = list(range(8))
    seen: list = []
    states = [[], []]

    def work(k, state):
        time.sleep(0.002 * (8 - k))
        state.append(k)
        return k * k

    _sweep.run_ordered(work, items, states, seen.append)
    assert seen == [k * k for k in items]
    assert sorted(states[0] + states[1]) == items  # each item ran once, on one of the states


def test_force_sums_on_threads_are_the_block_sums_in_order(monkeypatch):
    snap = rgg_snapshot(900, periodic=[True, False], seed=4)
    net = LinearityNetwork(snap)
    rng = np.random.default_rng(0)
    J = 4
    fnp = rng.exponential(size=(J, net.contact_rows.size))
    seeds = net.contact_rows[rng.permutation(net.contact_rows.size)[:300]]
    use = rng.random((seeds.size, J)) < 0.7
    one_sum = net.force_sums(R, seeds, fnp, use=use)  # 300 seeds: one block of 1024

    monkeypatch.setattr(_membership, "FORCE_BLOCK", 7)
    # reference: each block of 7 seeds on its own (one running sum each), the blocks' sums
    # added in block order, the union levels taken over all seeds
    ref = None
    for a in range(0, seeds.size, 7):
        part = net.force_sums(R, seeds[a : a + 7], fnp, use=use[a : a + 7])
        if ref is None:
            ref = {k: [np.array(x) for x in v] for k, v in part.items()}
        else:
            for k in ("cluster", "pooled"):
                for total, x in zip(ref[k], part[k], strict=True):
                    total += x
    ref["union"] = list(one_sum["union"])
    serial = net.force_sums(R, seeds, fnp, use=use)
    for n_threads in (1, 2, 3):
        got = net.force_sums(R, seeds, fnp, use=use, n_threads=n_threads)
        for k in ("cluster", "pooled", "union"):
            for x, y, s in zip(got[k], ref[k], serial[k], strict=True):
                assert x.dtype == y.dtype and np.array_equal(x, y), (k, n_threads)
                assert np.array_equal(x, s)
            for x, y in zip(got[k], one_sum[k], strict=True):
                np.testing.assert_allclose(x, y, rtol=1e-12)  # the order changes last bits only


def test_percolation_and_mean_force_on_threads_equal_serial():
    ds = cn.datasets.load("dem-isotropic-2d")
    a = cn.percolation(ds, strong=True)
    b = cn.percolation(ds, strong=True, n_threads=2)
    pd.testing.assert_frame_equal(a.per_config, b.per_config, check_exact=True)
    a = cn.mean_force(ds, null=3, n_boot=0)
    b = cn.mean_force(ds, null=3, n_boot=0, n_threads=2)
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame(), check_exact=True)
    np.testing.assert_array_equal(a.null_curves, b.null_curves)


def test_n_jobs_means_threads_for_one_configuration(monkeypatch):
    ds = cn.datasets.load("dem-isotropic-2d")
    snap = ds[0]
    assert workers(snap, 2, None, "percolation") == (1, 2)
    assert workers([snap], 2, None, "percolation") == (1, 2)
    assert workers(lambda: snap, -1, None, "percolation")[0] == 1
    assert workers([snap, snap], 2, None, "percolation") == (2, 1)
    assert workers(ds, None, None, "percolation") == (1, 1)
    assert workers([snap], 2, 1, "percolation") == (2, 1)  # explicit n_threads wins
    assert workers(iter([snap]), 2, None, "percolation") == (2, 1)  # length unknown
    # percolation of one snapshot with n_jobs=2 asks accumulate for 2 threads
    asked: list = []
    real = LinearityNetwork.accumulate

    def spy(self, *args, **kw):
        asked.append(kw.get("n_threads"))
        return real(self, *args, **kw)

    monkeypatch.setattr(LinearityNetwork, "accumulate", spy)
    got = cn.percolation(snap, n_jobs=2)
    assert asked and set(asked) == {2}
    want = cn.percolation(snap)
    pd.testing.assert_frame_equal(got.per_config, want.per_config, check_exact=True)


def test_parallel_arguments():
    net = LinearityNetwork(rgg_snapshot(200, seed=11))
    for who, call in (
        ("accumulate", lambda v: net.accumulate([0.5], n_threads=v)),
        ("sweep", lambda v: net.sweep([0.5], n_threads=v)),
        (
            "force_sums",
            lambda v: net.force_sums(
                [0.5], net.contact_rows[:3], np.ones((1, net.contact_rows.size)), n_threads=v
            ),
        ),
        ("percolation", lambda v: cn.percolation(net.snapshot, r=[0.5], n_threads=v)),
    ):
        for bad in (0, -2):
            with pytest.raises(ParameterError, match=rf"'n_threads' parameter of \S*{who}\b"):
                call(bad)
        for bad in (1.5, True, "2"):
            with pytest.raises(TypeError, match=rf"'n_threads' parameter of \S*{who}\b"):
                call(bad)
        assert call(-1) is not None  # one per CPU
    with pytest.raises(TypeError, match=r"'client' parameter of LinearityNetwork\.accumulate"):
        net.accumulate([0.5], client=object())
    with pytest.raises(TypeError, match=r"'client' parameter of LinearityNetwork\.sweep"):
        net.sweep([0.5], client=3)
    assert isinstance(net.accumulate([0.5], n_threads=None), SweepSums)
