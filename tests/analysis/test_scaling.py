"""Finite-size scaling (contactnet.analysis._scaling) on synthetic data with known r_c, nu, phi."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import optimize

from contactnet.analysis._scaling import finite_size_scaling

RC, NU, PHI = 0.646, 0.98, 1.42
SIZES = (10, 20, 40, 80)


def _density():
    return 6.0 / math.pi  # points per R^2 at <k> = 6


def synthetic(
    rc=RC,
    nu=NU,
    phi=PHI,
    *,
    sizes=SIZES,
    n=300,
    a=0.3,
    b=0.25,
    seed=1,
    r_grid=None,
    noise=0.3,
    n_inf=0,
):
    """Per-configuration thresholds and S(r) from a known scaling form.

    r* ~ Normal(rc + a L^(-1/nu), b L^(-1/nu)), so P_L(r) = 1 - Phi((r - r_eff) / Delta)
    with r_eff - rc and Delta both ~ L^(-1/nu); S_k(r) = N^phi g((r - rc) N^(1/(2 nu)))
    times per-configuration log-normal noise, g(x) = 1 / (1 + x^2).
    """
    rng = np.random.default_rng(seed)
    if r_grid is None:
        r_grid = np.round(np.arange(0.60, 0.70001, 0.002), 6)
    parts = []
    for L in sizes:
        N = _density() * L**2
        t = rng.normal(rc + a * L ** (-1 / nu), b * L ** (-1 / nu), n)
        t[:n_inf] = -np.inf
        x = (r_grid - rc) * N ** (1 / (2 * nu))
        S = N**phi / (1 + x[None, :] ** 2) * np.exp(rng.normal(0, noise, (n, 1)))
        parts.append(
            pd.DataFrame(
                {
                    "L": L,
                    "config": np.repeat(np.arange(n), r_grid.size),
                    "r_star": np.repeat(t, r_grid.size),
                    "n_particles": N,
                    "dim": 2,
                    "r": np.tile(r_grid, n),
                    "S": S.ravel(),
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


@pytest.fixture(scope="module")
def fss():
    return finite_size_scaling(synthetic(), n_boot=300, seed=0)


def test_recovers_rc_and_nu_within_ci(fss):
    for q, true in (("r_c", RC), ("nu", NU)):
        lo, hi = fss.ci(q)
        assert lo <= true <= hi, (q, fss[q], lo, hi)
    # The cross-check estimators: within 3 bootstrap standard errors (seven
    # correlated 95 % intervals would miss one now and then by chance).
    est = fss.estimates.set_index("quantity")
    for q, true in (
        ("r_c_collapse", RC),
        ("nu_collapse", NU),
        ("r_c_fit3", RC),
        ("nu_fit3", NU),
        ("r_c_mean", RC),
    ):
        assert abs(est.loc[q, "value"] - true) < 3 * est.loc[q, "se"], q
    # The intervals are informative, not vacuous.
    lo, hi = fss.ci("r_c")
    assert hi - lo < 0.005
    lo, hi = fss.ci("nu")
    assert hi - lo < 0.2


def test_recovers_phi_within_ci(fss):
    lo, hi = fss.ci("phi")
    assert lo <= PHI <= hi
    assert hi - lo < 0.1
    # S(r_c) per size is N^phi g(~0) up to the noise.
    s = fss.sizes
    assert np.allclose(np.log(s["S_rc"]), PHI * np.log(s["N"]), atol=0.1)


def test_effective_threshold_is_where_interpolated_exact_p_is_half():
    df = synthetic(n=101, seed=5)
    res = finite_size_scaling(df, n_boot=20, collapse=False)
    for L, g in df.groupby("L"):
        t = g.drop_duplicates("config")["r_star"].to_numpy()
        # Exact P(r) = fraction with r* >= r: a step at each threshold; join
        # the middles of the steps and solve P = 1/2 by root finding.
        ts = np.sort(t)[::-1]
        heights = (np.arange(1, ts.size + 1) - 0.5) / ts.size

        def p(r, ts=ts, heights=heights):
            return np.interp(-r, -ts, heights) - 0.5

        root = optimize.brentq(p, ts[-1], ts[0])
        got = res.sizes.loc[res.sizes["L"] == L, "r_eff"].iloc[0]
        assert got == pytest.approx(root, abs=1e-12)
        assert got == pytest.approx(np.median(t), abs=1e-12)


def test_width_is_std_of_thresholds_and_gives_nu():
    df = synthetic(n=200, seed=2)
    res = finite_size_scaling(df, n_boot=50, collapse=False)
    for L, g in df.groupby("L"):
        t = g.drop_duplicates("config")["r_star"].to_numpy()
        assert res.sizes.loc[res.sizes["L"] == L, "width"].iloc[0] == pytest.approx(t.std(ddof=1))
    # Width ~ b L^(-1/nu) with the generating b = 0.25.
    w = res.sizes["width"].to_numpy()
    assert np.allclose(w, 0.25 * res.sizes["L"].to_numpy() ** (-1 / NU), rtol=0.15)


def test_collapse_is_best_near_true_parameters(fss):
    c = fss.collapse
    assert {"L", "N", "r", "P", "x", "S", "y"} <= set(c.columns)
    q_true = fss["collapse_quality"]
    # A collapse with a wrong exponent is visibly worse.
    from contactnet.analysis._scaling import _collapse_quality, _p_steps, _transition_range

    df = synthetic()
    ts, steps, ranges, Ns = [], [], [], []
    for _, g in df.groupby("L"):
        t = np.sort(g.drop_duplicates("config")["r_star"].to_numpy())
        ts.append(t)
        steps.append(_p_steps(t, t.size))
        ranges.append(_transition_range(t, t.size))
        Ns.append(g["n_particles"].iloc[0])
    Ns = np.array(Ns)
    bad = _collapse_quality(ts, steps, ranges, Ns, 2, RC, 2 * NU)
    good = _collapse_quality(ts, steps, ranges, Ns, 2, RC, NU)
    assert good < 0.5 * bad
    assert q_true < 0.5 * bad
    # Sampling noise alone is about sqrt(P (1 - P) / n) <= 0.5 / sqrt(300).
    assert good < 2 * 0.5 / math.sqrt(300)
    # On the collapse axis, P = 1/2 sits at the same x for every size.
    half = [
        np.interp(
            0.5, g.sort_values("x")["P"].to_numpy()[::-1], g.sort_values("x")["x"].to_numpy()[::-1]
        )
        for _, g in c.groupby("L")
    ]
    assert np.ptp(half) < 0.1 * np.ptp(c["x"].quantile([0.25, 0.75]))


def test_configurations_that_never_span():
    # 20 of 300 configurations per size never span: P never reaches 1, the
    # crossing is still the median over all configurations.
    df = synthetic(n=300, n_inf=20, seed=3)
    res = finite_size_scaling(df, n_boot=100)
    assert (res.sizes["n_no_span"] == 20).all()
    for L, g in df.groupby("L"):
        t = g.drop_duplicates("config")["r_star"].to_numpy()
        assert res.sizes.loc[res.sizes["L"] == L, "r_eff"].iloc[0] == pytest.approx(np.median(t))
    assert abs(res["nu"] - NU) < 0.2


def test_pooled_sums_and_mapping_input():
    df = synthetic(n=100, seed=4)
    # S given as the two sums of the paper's ratio pools over configurations.
    df2 = df.rename(columns={"S": "S_num"}).assign(S_den=2.0)
    df2["S_num"] *= 2.0
    by = {L: g.drop(columns="L") for L, g in df2.groupby("L")}
    a = finite_size_scaling(df, n_boot=30, collapse=False, seed=9)
    b = finite_size_scaling(by, n_boot=30, collapse=False, seed=9)
    assert np.allclose(a.sizes["S_rc"], b.sizes["S_rc"])
    assert a["phi"] == pytest.approx(b["phi"])
    assert a["r_c"] == pytest.approx(b["r_c"])


def test_same_seed_same_intervals():
    df = synthetic(n=60, seed=6)
    a = finite_size_scaling(df, n_boot=40, seed=1)
    b = finite_size_scaling(df, n_boot=40, seed=1)
    pd.testing.assert_frame_equal(a.estimates, b.estimates)


def test_bad_input():
    df = synthetic(n=20)
    with pytest.raises(ValueError, match="at least 3"):
        finite_size_scaling(df[df["L"] <= 20], n_boot=20)
    with pytest.raises(ValueError, match="r_star"):
        finite_size_scaling(df.drop(columns="r_star"), n_boot=20)
    with pytest.raises(ValueError, match="'L'"):
        finite_size_scaling(df.drop(columns="L"), n_boot=20)
    with pytest.raises(ValueError, match="level"):
        finite_size_scaling(df, level=95)
    with pytest.raises(TypeError):
        finite_size_scaling([1, 2, 3])


# ------------------------------------------------- real RGG ensembles (engine)
from contactnet._rgg import rgg_ensemble  # noqa: E402

R_SMALL = [0.62, 0.64, 0.65, 0.66, 0.68]


@pytest.mark.slow
def test_small_rgg_ensemble_gives_paper_rc():
    # Thresholds of 40 graphs per size, sampled statistics for 2 of them:
    # the critical linearity of the paper, 0.646, within 0.03. L = 10 is left
    # out: its corrections to scaling pull a three-size extrapolation low.
    ens = rgg_ensemble([20, 40, 80], 40, n_stats=2, r=R_SMALL, seed=0, progress=False)
    assert all(len(t) == 40 for t in ens.thresholds.values())
    assert all(ens[L].n_configs == 2 for L in ens)
    res = ens.scaling(n_boot=50, seed=0, collapse=False)
    assert abs(res["r_c"] - 0.646) < 0.03
    # The effective thresholds approach r_c from above and the transition
    # narrows with L (spanning either axis of a square).
    s = res.sizes
    assert np.all(np.diff(s["width"]) < 0)
    assert np.all(s["r_eff"] > res["r_c"])


def test_threshold_only_configurations_match_percolation():
    a = rgg_ensemble([10, 14, 20], 6, r=R_SMALL, seed=3, progress=False)
    b = rgg_ensemble([10, 14, 20], 6, n_stats=1, r=R_SMALL, seed=3, progress=False)
    for L in a:
        pd.testing.assert_frame_equal(a.thresholds[L], b.thresholds[L])
        # Each graph is N = round(rho (L R)^2) points.
        assert (a.thresholds[L]["n_particles"] == a.n_particles[L]).all()
    # A plain mapping L -> PercolationResult gives the same analysis as the
    # ensemble's tidy frame when every configuration has statistics.
    kw = dict(n_boot=20, seed=0, collapse=False)
    via_map = finite_size_scaling({L: a[L] for L in a}, dim=2, n_particles=a.n_particles, **kw)
    via_frame = a.scaling(**kw)
    pd.testing.assert_frame_equal(via_map.sizes, via_frame.sizes)
    pd.testing.assert_frame_equal(via_map.estimates, via_frame.estimates)
    # A PercolationResult carries its dimension and particle counts, so the plain
    # mapping needs neither; they equal what the ensemble knows.
    for L in a:
        assert (a[L].per_config["dim"] == 2).all()
        assert (a[L].per_config["n_particles"] == a.n_particles[L]).all()
    bare = finite_size_scaling({L: a[L] for L in a}, **kw)
    pd.testing.assert_frame_equal(bare.sizes, via_map.sizes)
    pd.testing.assert_frame_equal(bare.estimates, via_map.estimates)


def test_serial_processes_and_dask_identical():
    # One size, both paths (configurations with and without sampled
    # statistics); every pool start costs worker imports, so keep it small.
    from dask_helpers import local_dask

    kw = dict(n_stats=3, r=R_SMALL, seed=5, progress=False)
    serial = rgg_ensemble([12], 6, **kw).to_frame()
    procs = rgg_ensemble([12], 6, n_jobs=2, **kw).to_frame()
    pd.testing.assert_frame_equal(serial, procs)
    with local_dask(processes=True) as client:
        dask = rgg_ensemble([12], 6, client=client, **kw).to_frame()
    pd.testing.assert_frame_equal(serial, dask)
    assert serial["r_star"].notna().all() and (serial["r"].notna().sum() == 3 * len(R_SMALL))


def test_plots_and_table(fss):
    import matplotlib.pyplot as plt

    for kind in ("P", "collapse", "S", "r_eff"):
        fig, ax = plt.subplots()
        assert fss.plot(kind, ax=ax) is ax
        plt.close(fig)
    # The r_eff line is the weighted fit whose intercept is r_c.
    fig, ax = plt.subplots()
    fss.plot("r_eff", ax=ax)
    line = ax.get_lines()[-1]
    assert line.get_ydata()[0] == pytest.approx(fss["r_c"], abs=1e-9)
    plt.close(fig)
    t = fss.to_frame()
    assert list(t["quantity"][:3]) == ["r_c", "nu", "phi"]
    main = t.set_index("quantity").loc[["r_c", "nu", "phi"]]
    assert (main["ci_low"] <= main["value"]).all() and (main["value"] <= main["ci_high"]).all()


def test_an_rgg_ensemble_passed_as_mapping_uses_every_configuration():
    # As a mapping an RGGEnsemble holds only the n_stats configurations with statistics;
    # finite_size_scaling must still use the thresholds of all of them.
    ens = rgg_ensemble([8, 12, 16], 30, n_stats=4, r=R_SMALL, seed=3, progress=False)
    direct = finite_size_scaling(ens, n_boot=20, seed=0)
    tidy = finite_size_scaling(ens.to_frame(), n_boot=20, seed=0)
    assert direct.sizes["n_configs"].tolist() == [30, 30, 30]
    pd.testing.assert_frame_equal(direct.to_frame(), tidy.to_frame())


# ------------------------------------------- fixed nu and the min_L table
def logistic_thresholds(
    rc=RC,
    nu=4 / 3,
    *,
    sizes=(10, 20, 40, 80, 160),
    n=201,
    a=0.3,
    b=0.1,
    c=0.0,
    noise=False,
    seed=0,
):
    """Thresholds whose P_L(r) is logistic((r_eff(L) - r) / (b L^(-1/nu))).

    r_eff(L) = rc + a L^(-1/nu) + c L^(-2/nu) (c: a correction to scaling, felt at
    small L). Without noise the thresholds are the exact quantiles
    r_eff + scale logit((k - 1/2) / n), so their median is r_eff(L) and their
    standard deviation is proportional to L^(-1/nu), both exactly; with noise,
    n random logistic draws.
    """
    rng = np.random.default_rng(seed)
    u = (np.arange(1, n + 1) - 0.5) / n
    parts = []
    for L in sizes:
        loc = rc + a * L ** (-1 / nu) + c * L ** (-2 / nu)
        scale = b * L ** (-1 / nu)
        t = loc + scale * (rng.logistic(size=n) if noise else np.log(u / (1 - u)))
        parts.append(
            pd.DataFrame(
                {
                    "L": L,
                    "config": np.arange(n),
                    "r_star": t,
                    "n_particles": _density() * L**2,
                    "dim": 2,
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


def test_fixed_nu_recovers_rc_exactly():
    df = logistic_thresholds()
    res = finite_size_scaling(df, nu=4 / 3, n_boot=50, collapse=False)
    assert res["r_c"] == pytest.approx(RC, abs=1e-10)
    assert res["nu"] == 4 / 3 and res.ci("nu") == (4 / 3, 4 / 3)
    # The width estimate is still there, and exact on these quantiles.
    assert res["nu_width"] == pytest.approx(4 / 3, rel=1e-9)
    est = res.estimates.set_index("quantity")
    assert "fixed" in est.loc["nu", "method"]
    # Every row of the min_L table is exact too: no corrections to scaling here.
    t = res.by_min_L()
    assert t["min_L"].tolist() == [10, 20, 40]
    assert t["n_sizes"].tolist() == [5, 4, 3]
    np.testing.assert_allclose(t["r_c"], RC, atol=1e-10)
    assert t["nu_fixed"].all() and (t["nu"] == 4 / 3).all()
    # A wrong nu shifts r_c.
    wrong = finite_size_scaling(df, nu=0.98, n_boot=20, collapse=False)
    assert abs(wrong["r_c"] - RC) > 0.002


def test_fixed_nu_with_noise_covers_rc_and_collapses():
    df = logistic_thresholds(noise=True, n=400, seed=3)
    res = finite_size_scaling(df, nu=4 / 3, n_boot=200, seed=1)
    lo, hi = res.ci("r_c")
    assert lo <= RC <= hi and hi - lo < 0.01
    # The collapse at fixed nu only moves r_c.
    assert res["nu_collapse"] == 4 / 3
    assert (
        abs(res["r_c_collapse"] - RC)
        < 3 * res.estimates.set_index("quantity").loc["r_c_collapse", "se"]
    )
    # Without nu the default estimator agrees within its interval.
    free = finite_size_scaling(df, n_boot=200, seed=1, collapse=False)
    lo, hi = free.ci("nu")
    assert lo <= 4 / 3 <= hi
    assert "nu_width" not in set(free.estimates["quantity"])


def test_min_L_table_drifts_with_corrections_to_scaling():
    # A correction c L^(-2/nu) pulls the small sizes off the straight line: the
    # estimate from all sizes is off, and it approaches r_c as the smallest
    # sizes are dropped.
    df = logistic_thresholds(c=-1.0)
    res = finite_size_scaling(df, nu=4 / 3, n_boot=50, collapse=False)
    t = res.by_min_L()
    err = np.abs(t["r_c"].to_numpy() - RC)
    assert np.all(np.diff(err) < 0), t
    assert err[0] > 0.002 and err[-1] < err[0] / 2
    # The table's first row is the main estimate; min_L= gives the later rows (up
    # to the fit weights, inverse bootstrap variances that a new run draws anew).
    assert t["r_c"].iloc[0] == pytest.approx(res["r_c"])
    for L, row, se in zip(
        t["min_L"].iloc[1:], t["r_c"].iloc[1:], t["r_c_se"].iloc[1:], strict=True
    ):
        sub = finite_size_scaling(df, nu=4 / 3, min_L=L, n_boot=50, collapse=False)
        assert abs(sub["r_c"] - row) < se
        assert sub.sizes["L"].min() == L
    # Width exponents per row: exact here (the correction is in the location only).
    np.testing.assert_allclose(t["nu_width"], 4 / 3, rtol=1e-9)


def test_nu_and_min_L_arguments():
    df = logistic_thresholds(n=21)
    with pytest.raises(ValueError, match="'nu'"):
        finite_size_scaling(df, nu=-1.0, n_boot=10)
    with pytest.raises(ValueError, match="'nu'"):
        finite_size_scaling(df, nu="4/3", n_boot=10)
    with pytest.raises(ValueError, match="'min_L'"):
        finite_size_scaling(df, min_L=80, n_boot=10)


@pytest.mark.slow  # 7 s; by_min_L on synthetic data stays in the default suite
def test_min_L_table_on_small_rgg_ensemble():
    # Thresholds only (no sampled statistics), 5 sizes: the estimates for each
    # smallest size kept rise towards the large-L value, or stay within errors.
    ens = rgg_ensemble([8, 12, 16, 24, 32], 60, r=R_SMALL, seed=1, progress=False)
    for nu in (None, 4 / 3):
        t = ens.scaling(nu=nu, n_boot=200, seed=0, collapse=False).by_min_L()
        assert len(t) == 3
        rc, se = t["r_c"].to_numpy(), t["r_c_se"].to_numpy()
        step = np.diff(rc)
        assert np.all((step >= 0) | (np.abs(step) <= 2 * np.hypot(se[1:], se[:-1]))), t
        assert np.all(t["r_c_low"] <= t["r_c"]) and np.all(t["r_c"] <= t["r_c_high"])
