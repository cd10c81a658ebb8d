"""Every analysis through the one ensemble runner: serial and n_jobs=2 give identical numbers;
results share the Result base; arguments follow one vocabulary (contactnet._args)."""

import functools
import html
import pathlib
import sys

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Snapshot
from contactnet._rgg import rgg

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from _analysis_helpers import dask_client, jittered_lattice


def _forced(seed):
    snap = rgg(6, periodic=True, seed=seed)
    c = snap.contacts.copy()
    c["fn"] = np.random.default_rng(seed).exponential(size=len(c))
    return Snapshot.from_pandas(snap.particles, c, snap.box)


_jittered = jittered_lattice


# Configurations as zero-argument callables: generated in the workers.
PERIODIC = [functools.partial(_forced, s) for s in range(3)]
WALLED = [functools.partial(_jittered, s) for s in range(3)]


def _same(a, b):
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame())


def _both(func, *args, **kw):
    return func(*args, **kw), func(*args, n_jobs=2, **kw)


def test_force_correlation_serial_equals_n_jobs():
    a, b = _both(
        cn.force_correlation, PERIODIC, [0.5, 0.8], bins=[0, 1, 2, 3], seeds="random", seed=3
    )
    _same(a, b)
    pd.testing.assert_frame_equal(a.fits, b.fits)


def test_force_distribution_serial_equals_n_jobs():
    _same(
        *_both(
            cn.force_distribution, PERIODIC, [None, 0.7], seeds="random", seed_fraction=0.3, seed=1
        )
    )


def test_force_response_serial_equals_n_jobs():
    before = [_jittered(s) for s in range(2)]
    after = [
        Snapshot.from_pandas(s.particles, s.contacts.assign(fn=s.contacts.fn * 1.3 + 0.1), s.box)
        for s in before
    ]
    a, b = _both(cn.force_response, before, after, r=[None, 0.6], seeds="random", seed=2)
    _same(a, b)
    pd.testing.assert_frame_equal(a.membership, b.membership)


def test_mean_force_serial_equals_n_jobs():
    a, b = _both(cn.mean_force, WALLED, np.linspace(0.2, 0.9, 8), seed=4)
    _same(a, b)
    assert a.fn_all == b.fn_all


def test_cluster_orientation_serial_equals_n_jobs():
    _same(*_both(cn.cluster_orientation, PERIODIC, [0.6, 0.9], bins=8, seed_fraction=0.3, seed=5))


def test_wall_profile_serial_equals_n_jobs():
    _same(*_both(cn.wall_profile, WALLED, "x-low", r=0.8, seed_fraction=0.5, seed=6))


def test_fabric_tensor_serial_equals_n_jobs():
    a, b = _both(cn.fabric_tensor, PERIODIC, "clusters", 0.7, seed=7)
    np.testing.assert_array_equal(a.tensor, b.tensor)
    np.testing.assert_array_equal(a.fourth, b.fourth)
    _same(a, b)


def test_alignment_serial_equals_n_jobs():
    a, b = _both(cn.alignment, WALLED, 0.7, seed=8)
    _same(a, b)
    np.testing.assert_array_equal(a.stress, b.stress)


def test_paths_serial_equal_n_jobs():
    _same(*_both(cn.force_percolation, WALLED, [0.0, 0.5, 1.0]))
    a, b = _both(cn.max_linearity_path, WALLED, [0.0, 0.5])
    _same(a, b)
    pd.testing.assert_frame_equal(a.frame_thresholds, b.frame_thresholds)


def test_force_analyses_on_dask_equal_serial():
    pytest.importorskip("dask.distributed")
    serial = cn.force_distribution(
        PERIODIC, [None, 0.7], seeds="random", seed_fraction=0.3, seed=1
    )
    with dask_client() as client:
        on_dask = cn.force_distribution(
            PERIODIC, [None, 0.7], seeds="random", seed_fraction=0.3, seed=1, client=client
        )
    _same(serial, on_dask)


def test_results_share_the_base_and_are_tidy():
    snap = _jittered(9)
    results = [
        cn.force_correlation(snap, 0.6, bins=[0, 2, 4]),
        cn.force_distribution(snap, [None, 0.6]),
        cn.force_response(snap, snap, r=0.6),
        cn.mean_force(snap, np.linspace(0.3, 0.9, 7)),
        cn.cluster_orientation(snap, 0.6, bins=6),
        cn.wall_profile(snap, "x-low", r=0.8),
        cn.fabric_tensor(snap),
        cn.alignment(snap, 0.6),
        cn.force_percolation(snap, [0.0, 1.0]),
    ]
    for res in results:
        assert isinstance(res, cn.Result), type(res).__name__
        t = res.to_frame()
        assert isinstance(t, pd.DataFrame) and len(t)
        assert not any("=" in str(c) for c in t.columns)  # no values in column names
        assert isinstance(res.params, dict)
        assert repr(res).startswith(f"<{type(res).__name__}")
        assert html.escape(res.title) in res._repr_html_()


def test_one_argument_vocabulary():
    snap = _jittered(10)
    msg = "The 'r' parameter of {} must be in [0, 1]. Got 1.5 instead."
    for func, args in (
        (cn.force_correlation, ()),
        (cn.force_distribution, ()),
        (cn.cluster_orientation, ()),
        (cn.mean_force, ()),
    ):
        with pytest.raises(cn.ParameterError) as e:
            func(snap, 1.5, *args)
        assert str(e.value) in (
            msg.format(func.__name__),
            f"The 'r' parameter of {func.__name__} must be finite values in [0, 1]. Got 1.5 instead.",
        )
    with pytest.raises(
        cn.ParameterError, match=r"The 'r' parameter of wall_profile must be in \[0, 1\]"
    ):
        cn.wall_profile(snap, r=-0.1)
    # r = 0 is a linearity like any other (the subnetwork of r_t >= 0).
    assert cn.force_distribution(snap, 0.0).to_frame()["n"].iloc[0] > 0
    with pytest.raises(cn.ParameterError, match="'seed_fraction' parameter of fabric_tensor"):
        cn.fabric_tensor(snap, "clusters", 0.5, seed_fraction=0)
    with pytest.raises(TypeError, match="'seed' parameter of cluster_orientation"):
        cn.cluster_orientation(snap, 0.5, seed=1.5)
    with pytest.raises(cn.ParameterError, match="'axis' parameter of force_percolation"):
        cn.force_percolation(snap, axis="w")
    with pytest.raises(cn.ParameterError, match="'n_jobs' parameter of alignment"):
        cn.alignment(snap, 0.5, n_jobs=0)
    with pytest.raises(TypeError, match="'progress' parameter of force_distribution"):
        cn.force_distribution(snap, progress="yes")
    with pytest.raises(TypeError, match="'seeds' parameter of force_correlation"):
        cn.force_correlation(snap, 0.5, seeds=np.array([0.5]))
    with pytest.raises(TypeError):
        cn.mean_force(snap, [0.5], "random")  # seeds is keyword-only, as in percolation
