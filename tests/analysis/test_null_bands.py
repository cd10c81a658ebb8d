"""The force-shuffled null bands of force_correlation and force_distribution (docs/forces.md).

Values computed another way: each null curve against the same analysis run
explicitly on ``shuffle_forces(data, seed=null_seed + j)``; the band against
quantiles of those runs; null=0 against the columns without a null.
"""

import numpy as np
import pandas as pd
import pytest

import contactnet as cn

J, NULL_SEED = 3, 4


@pytest.fixture(scope="module", params=["lammps-compress-2d", "dem-isotropic-2d"])
def ds(request):
    return list(cn.datasets.load(request.param))


def _explicit(fun, data, **kw):
    return [fun(cn.shuffle_forces(data, seed=NULL_SEED + j), **kw).to_frame() for j in range(J)]


@pytest.mark.parametrize("subnetwork", ["clusters", "triplets"])
def test_correlation_null_curves_equal_explicit_shuffled_runs(ds, subnetwork):
    kw = dict(r=[0.5, 0.6], subnetwork=subnetwork, seed=1)
    fc = cn.force_correlation(ds, **kw, null=J, null_seed=NULL_SEED)
    runs = _explicit(cn.force_correlation, ds, **kw)
    nc = fc.null_curves
    assert list(nc.columns) == ["shuffle", "r", "l", "C_norm"] and len(nc) == J * len(fc.bins)
    for j, run in enumerate(runs):
        got = nc[nc["shuffle"] == NULL_SEED + j]
        np.testing.assert_allclose(got["l"], run["l"])
        np.testing.assert_allclose(got["C_norm"], run["C_norm"], rtol=1e-9, atol=1e-14)
    want = np.stack([run["C_norm"].to_numpy() for run in runs])
    t = fc.to_frame()
    np.testing.assert_allclose(t["C_norm_null_mean"], np.nanmean(want, 0), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(
        t["C_norm_null_lo"], np.nanpercentile(want, 2.5, 0), rtol=1e-9, atol=1e-14
    )
    np.testing.assert_allclose(
        t["C_norm_null_hi"], np.nanpercentile(want, 97.5, 0), rtol=1e-9, atol=1e-14
    )
    assert (t["C_norm_null_lo"] <= t["C_norm_null_hi"]).all()


def test_correlation_null_within_equals_explicit_shuffled_runs():
    ds = list(cn.datasets.load("lammps-compress-2d"))
    kw = dict(r=0.7, subnetwork="within", seed=0)
    fc = cn.force_correlation(ds, **kw, null=2, null_seed=NULL_SEED)
    for j in range(2):
        run = cn.force_correlation(cn.shuffle_forces(ds, seed=NULL_SEED + j), **kw).to_frame()
        got = fc.null_curves[fc.null_curves["shuffle"] == NULL_SEED + j]
        np.testing.assert_allclose(got["C_norm"], run["C_norm"], rtol=1e-9, atol=1e-14)


def test_correlation_null_zero_keeps_the_old_columns(ds):
    a = cn.force_correlation(ds, 0.6, seed=2)
    b = cn.force_correlation(ds, 0.6, seed=2, null=2)
    cols = [
        "r",
        "l_lo",
        "l_hi",
        "l",
        "C",
        "C_err",
        "C_norm",
        "C_norm_err",
        "pairs",
        "n_contacts",
        "n_clusters",
    ]
    assert list(a.to_frame().columns) == cols and a.null_curves.empty and "null" not in a.params
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame()[cols])
    pd.testing.assert_frame_equal(a.fits, b.fits)


def test_correlation_null_band_contains_zero_far_away(ds):
    # On shuffled data the forces carry no spatial correlation: beyond two diameters the band holds ~0.
    shuffled = cn.shuffle_forces(ds, seed=99)
    fc = cn.force_correlation(shuffled, 0.6, null=20)
    t = fc.to_frame()
    d = 2.0 * np.mean([s.particles["radius"].mean() for s in ds])
    far = t[(t["l_lo"] > 2 * d) & (t["pairs"] > 0)]
    assert len(far) >= 3
    # C_norm is dimensionless (the real curve is ~0.1 at contact); a permutation biases a pair
    # product by about -var(F'/<fn>) / N, here ~1e-3.
    tol = 0.005
    assert ((far["C_norm_null_lo"] <= tol) & (far["C_norm_null_hi"] >= -tol)).all(), far
    assert np.abs(far["C_norm_null_mean"]).max() < 2 * tol


@pytest.mark.parametrize("seeds", [None, "random"])
def test_distribution_null_curves_equal_explicit_shuffled_runs(ds, seeds):
    kw = dict(r=[None, 0.6], seeds=seeds, seed=3)
    fd = cn.force_distribution(ds, **kw, null=J, null_seed=NULL_SEED)
    runs = _explicit(cn.force_distribution, ds, **kw)
    nc = fd.null_curves
    assert list(nc.columns) == ["shuffle", "r", "x", "P", "count"]
    for j, run in enumerate(runs):
        got = nc[nc["shuffle"] == NULL_SEED + j]
        np.testing.assert_array_equal(got["count"], run["count"])
        np.testing.assert_allclose(got["P"], run["P"], rtol=1e-12)
    want = np.stack([run["P"].to_numpy() for run in runs])
    t = fd.to_frame()
    np.testing.assert_allclose(t["P_null_mean"], want.mean(0), rtol=1e-12)
    np.testing.assert_allclose(t["P_null_lo"], np.percentile(want, 2.5, 0), rtol=1e-12)
    np.testing.assert_allclose(t["P_null_hi"], np.percentile(want, 97.5, 0), rtol=1e-12)
    # r=None: the whole network, whose histogram a permutation keeps
    whole = t[t["r"].isna()]
    np.testing.assert_allclose(whole["P_null_mean"], whole["P"], rtol=1e-12)


def test_distribution_null_zero_keeps_the_old_columns(ds):
    a = cn.force_distribution(ds, 0.6, seeds="random")
    b = cn.force_distribution(ds, 0.6, seeds="random", null=2)
    cols = ["r", "x_lo", "x_hi", "x", "P", "count", "n"]
    assert list(a.to_frame().columns) == cols and a.null_curves.empty
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame()[cols])


@pytest.mark.parametrize("fun", [cn.force_correlation, cn.force_distribution])
@pytest.mark.parametrize("bad", [-1, 1.5, True])
def test_null_is_checked(fun, bad):
    s = cn.datasets.load("lammps-compress-2d")[0]
    with pytest.raises(cn.ParameterError, match="null"):
        fun(s, 0.6, null=bad)
    with pytest.raises(cn.ParameterError, match="null_seed"):
        fun(s, 0.6, null=1, null_seed=bad)
