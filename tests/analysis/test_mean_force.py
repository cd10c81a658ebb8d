"""Mean cluster force F̄n(r): per-cluster average against a brute force, the union variant against the
numbers of earlier versions, the force-shuffled null from memberships against explicit shuffled runs, r_c."""

import numpy as np
import pytest

import contactnet as cn

R = np.array([0.4, 0.5, 0.6, 0.7, 0.8])


@pytest.fixture(scope="module")
def ds():
    return cn.datasets.load("dem-isotropic-2d")


def _brute_cluster_mean(frames, r, seeds, seed=0):
    """Per configuration and seed, the members by cluster_members, their mean fn; averaged over all clusters."""
    num, den = np.zeros(len(r)), np.zeros(len(r))
    for k, snap in enumerate(frames):
        net = cn.LinearityNetwork(snap)
        rng = np.random.default_rng(np.random.SeedSequence([seed, k]))
        rows = net.seed_rows(seeds, seed=rng)
        fn = snap.contacts["fn"].to_numpy()
        for i, rv in enumerate(r):
            for row in rows:
                members = net.cluster_members(int(row), float(rv))
                if members.size:  # a seed without a kept triplet is no cluster
                    num[i] += fn[members].mean()
                    den[i] += 1
    return num / den


def test_per_cluster_mean_equals_brute_force(ds):
    frames = list(ds)[:3]
    mf = cn.mean_force(frames, r=R, seed=0, null=0, n_boot=0)
    t = mf.to_frame()
    np.testing.assert_allclose(t["fn_mean"], _brute_cluster_mean(frames, R, "random"), rtol=1e-12)
    np.testing.assert_allclose(
        t["fn_mean_strong"], _brute_cluster_mean(frames, R, "strong"), rtol=1e-12
    )
    assert mf.average == "cluster"
    p = mf.percolation.to_frame()
    np.testing.assert_allclose(p["fn_mean"], t["fn_mean"])


def test_union_variant_equals_earlier_versions(ds):
    # numbers of mean_force(ds, r=R, seed=0) before the per-cluster average became the default
    old = [3.90792456, 3.99269912, 4.13824905, 4.23895177, 4.13153254]
    old_strong = [3.89677145, 3.99907355, 4.1761194, 4.50308866, 4.91460489]
    t = cn.mean_force(ds, r=R, seed=0, average="union", null=0, n_boot=0).to_frame()
    np.testing.assert_allclose(t["fn_mean"], old, rtol=1e-8)
    np.testing.assert_allclose(t["fn_mean_strong"], old_strong, rtol=1e-8)
    p = cn.percolation(ds, r=R, seed=0).to_frame()
    np.testing.assert_allclose(p["fn_mean_union"], old, rtol=1e-8)
    # the pooled (size-weighted) variant, written out from the sweeps
    num = den = 0
    for k, snap in enumerate(ds):
        sw = cn.LinearityNetwork(snap).sweep(
            R, seed=np.random.default_rng(np.random.SeedSequence([0, k]))
        )
        num = num + np.where(sw.is_cluster, sw.fn_sum, 0).sum(0)
        den = den + np.where(sw.is_cluster, sw.size, 0).sum(0)
    np.testing.assert_allclose(p["fn_mean_pooled"], num / den)


def test_null_band_from_memberships_equals_explicit_shuffles(ds):
    frames = list(ds)[:4]
    J = 3
    mf = cn.mean_force(frames, r=R, seed=1, null=J, null_seed=5, n_boot=0)
    nc = mf.null_curves
    explicit = []
    for j in range(J):
        m = cn.mean_force(cn.shuffle_forces(frames, seed=5 + j), r=R, seed=1, null=0, n_boot=0)
        assert m.fn_all == pytest.approx(mf.fn_all)
        got = nc[nc.shuffle == 5 + j]
        np.testing.assert_allclose(got["fn_mean_scaled"], m.curve["fn_mean_scaled"], rtol=1e-12)
        np.testing.assert_allclose(
            got["fn_mean_strong_scaled"], m.curve["fn_mean_strong_scaled"], rtol=1e-12
        )
        explicit.append(m.curve["fn_mean_scaled"].to_numpy())
        # geometry is untouched: P, S, R_g, N identical
        a, b = mf.percolation.to_frame(), m.percolation.to_frame()
        for col in ("P", "S", "Rg", "N", "n_clusters"):
            np.testing.assert_array_equal(a[col], b[col])
    explicit = np.array(explicit)
    t = mf.to_frame()
    np.testing.assert_allclose(t["null_mean"], explicit.mean(0), rtol=1e-12)
    np.testing.assert_allclose(t["null_hi"], np.percentile(explicit, 97.5, axis=0), rtol=1e-12)
    np.testing.assert_allclose(t["null_lo"], np.percentile(explicit, 2.5, axis=0), rtol=1e-12)


def test_null_of_other_averages_equals_explicit_shuffles(ds):
    frames = list(ds)[:2]
    for average in ("union", "pooled"):
        mf = cn.mean_force(frames, r=R, null=2, n_boot=0, average=average)
        for j in range(2):
            m = cn.mean_force(
                cn.shuffle_forces(frames, seed=j), r=R, null=0, n_boot=0, average=average
            )
            got = mf.null_curves[mf.null_curves.shuffle == j]
            np.testing.assert_allclose(
                got["fn_mean_scaled"], m.curve["fn_mean_scaled"], rtol=1e-12
            )
            np.testing.assert_allclose(
                got["fn_mean_strong_scaled"], m.curve["fn_mean_strong_scaled"], rtol=1e-12
            )


def test_r_c_peak_and_nan_with_reason_on_shuffled_data(ds):
    mf = cn.mean_force(ds, null=10, n_boot=0)
    assert 0.5 < mf.r_c < 0.7 and mf.r_c_reason == "peak above the force-shuffled null"
    assert mf.peak["height"] > mf.peak["null_hi"]
    w0, w1 = mf.peak["window"]
    assert w0 <= mf.r_c <= w1
    for seed in (0, 1):
        null = cn.mean_force(cn.shuffle_forces(ds, seed=100 + seed), null=10, n_boot=0)
        assert np.isnan(null.r_c) and null.r_c_reason, null.r_c_reason
        assert np.isnan(null.r_c_interval).all()
    untested = cn.mean_force(ds, null=0, n_boot=0)
    assert untested.r_c == pytest.approx(mf.r_c) and "not tested" in untested.r_c_reason


def test_bootstrap_interval_is_seeded_and_reproducible(ds):
    a = cn.mean_force(ds, null=0, n_boot=30, seed=2)
    b = cn.mean_force(ds, null=0, n_boot=30, seed=2)
    np.testing.assert_array_equal(a.r_c_boot, b.r_c_boot)
    assert a.r_c_interval == b.r_c_interval
    lo, hi = a.r_c_interval
    assert lo <= hi and a.r_c_boot.size == 30
    c = cn.mean_force(ds, null=0, n_boot=30, seed=3)
    assert not np.array_equal(np.nan_to_num(c.r_c_boot), np.nan_to_num(a.r_c_boot))


def test_bad_arguments(ds):
    with pytest.raises(cn.ParameterError, match="average"):
        cn.mean_force(ds, average="mean")
    with pytest.raises(cn.ParameterError, match="null"):
        cn.mean_force(ds, null=-1)
    with pytest.raises(cn.ParameterError, match="extent"):
        cn.mean_force(ds, extent=1.5)
