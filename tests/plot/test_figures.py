"""Each figure renders under Agg and its artists carry the result's data."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from contactnet import plot
from contactnet.analysis._forces import ForceCorrelation
from contactnet.analysis._mean_force import MeanForce


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def perc_table(shift=0.0):
    r = np.linspace(0.01, 1, 12)
    P = 1 / (1 + np.exp((r - 0.6 - shift) / 0.05))
    return pd.DataFrame(
        {
            "r": r,
            "P": P,
            "P_err": 0.01 + 0 * r,
            "S": 10 * np.exp(-r),
            "S_site": 5 * np.exp(-r),
            "Rg": 1 + r,
        }
    )


def test_percolation_probability_lines_carry_P_per_label():
    a, b = perc_table(), perc_table(0.05)
    ax = plot.percolation_probability({"L = 20": a, "L = 40": b}, r_c=0.6)
    conts = [c for c in ax.containers if c.get_label() in ("L = 20", "L = 40")]
    assert len(conts) == 2
    np.testing.assert_allclose(np.asarray(conts[0].lines[0].get_ydata(), float), a.P)
    np.testing.assert_allclose(np.asarray(conts[1].lines[0].get_ydata(), float), b.P)
    xs = [np.asarray(ln.get_xdata(), float) for ln in ax.get_lines()]
    assert any(x.shape == (2,) and np.allclose(x, 0.6) for x in xs)


def test_cluster_size_is_log_and_carries_S():
    t = perc_table()
    ax = plot.cluster_size(t)
    assert ax.get_yscale() == "log"
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), t.S)


def test_mean_force_scaled_by_mean_and_marks_rc():
    r = np.linspace(0.02, 0.98, 49)
    curve = pd.DataFrame(
        {
            "r": r,
            "fn_mean": 2 + np.sin(3 * r),
            "fn_mean_strong": 3 + r,
            "fn_smooth": 2 + np.sin(3 * r),
            "fn_smooth_strong": 3 + r,
        }
    )
    mf = MeanForce(curve, r_c=0.52, r_max_strong=0.98, fn_all=2.0, perc=None)
    ax = plot.mean_force(mf, rg=False)
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), curve.fn_mean / 2.0)
    np.testing.assert_allclose(ax.get_lines()[2].get_ydata(), curve.fn_mean_strong / 2.0)
    assert np.allclose(ax.get_lines()[-1].get_xdata(), 0.52)


def test_force_correlation_loglog_with_power_fit():
    ell = np.geomspace(1, 20, 10)
    bins = pd.DataFrame(
        {"r": 0.6, "l": ell, "C": 0.11 * ell**-0.65, "l_lo": ell * 0.9, "l_hi": ell * 1.1}
    )
    fits = pd.DataFrame(
        {
            "r": [0.6, 0.6],
            "model": "power",
            "parameter": ["a", "b"],
            "value": [0.11, -0.65],
            "error": 0.0,
            "n_points": 10,
            "rss_log": 0.0,
            "aic": 0.0,
        }
    )
    ax = plot.force_correlation(ForceCorrelation(bins, fits))
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    pts, fit = ax.get_lines()[:2]
    np.testing.assert_allclose(pts.get_ydata(), bins.C)
    np.testing.assert_allclose(fit.get_ydata(), 0.11 * fit.get_xdata() ** -0.65)


def test_force_distribution_one_curve_per_r():
    x = np.linspace(0.05, 5.95, 60)
    t = pd.concat(
        [
            pd.DataFrame({"r": np.nan, "x": x, "P": np.exp(-x)}),
            pd.DataFrame({"r": 0.6, "x": x, "P": np.exp(-x / 2) / 2}),
        ]
    )
    ax = plot.force_distribution(t)
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert labels == ["all contacts", "$r$ = 0.6"]
    np.testing.assert_allclose(ax.get_lines()[1].get_ydata(), np.exp(-x / 2) / 2)


def test_cluster_orientation_polar_mirrors_2d_angles():
    edges = np.linspace(0, np.pi, 7)
    mid = (edges[:-1] + edges[1:]) / 2
    P = np.array([1, 2, 3, 4, 5, 6], float)
    t = pd.DataFrame(
        {
            "kind": "cluster",
            "r": 0.6,
            "angle": "theta",
            "lo": edges[:-1],
            "hi": edges[1:],
            "mid": mid,
            "P": P,
        }
    )
    ax = plot.cluster_orientation(t)
    assert ax.name == "polar"
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), np.r_[P, P, P[:1]])
    np.testing.assert_allclose(line.get_xdata()[:12], np.r_[mid, mid + np.pi])


def test_wall_profile_theta_and_sigma_against_depth():
    t = pd.DataFrame(
        {
            "z": [5.0, 15.0],
            "depth": [20.0, 10.0],
            "theta_deg": [30.0, 20.0],
            "theta_sem": [0.01, 0.01],
            "sigma": [3.0, 2.0],
            "sigma_sem": [0.1, 0.1],
        }
    )
    ax = plot.wall_profile(t)
    line = ax.containers[0].lines[0]
    np.testing.assert_allclose(np.asarray(line.get_xdata(), float), t.theta_deg)
    np.testing.assert_allclose(np.asarray(line.get_ydata(), float), t.depth)
    assert ax.yaxis_inverted()


def test_max_linearity_with_force_percolation():
    t = pd.DataFrame(
        {"F_rel": [0.5, 1.0, 1.5], "P_F": [1.0, 1.0, 0.0], "r_m": [0.3, 0.05, np.nan]}
    )
    ax = plot.max_linearity(t)
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), t.P_F)
    np.testing.assert_allclose(ax.get_lines()[1].get_ydata(), t.r_m)


def test_results_plot_delegates_and_has_notebook_repr():
    import contactnet as cn

    ds = cn.datasets.load("lattice-2d")
    res = cn.percolation(ds, seed=0)
    ax = res.plot()
    np.testing.assert_allclose(
        np.asarray(ax.containers[0].lines[0].get_ydata(), float), res.to_frame().P
    )
    html = res._repr_html_()
    assert "PercolationResult" in html and f"{np.mean(res.thresholds):.4g}" in html
    mf = cn.mean_force(ds, seed=0)
    ax = mf.plot(rg=False)
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), mf.curve.fn_mean / mf.fn_all)
    # a lattice has no peak of F̄n: r_c is NaN (shown "n/a") with its reason
    assert (f"{mf.r_c:.4g}" if np.isfinite(mf.r_c) else "n/a") in mf._repr_html_()


def test_fabric_notebook_repr_names_the_principal_values():
    import contactnet as cn

    snap = cn.datasets.load("lattice-2d")[0]
    fab = cn.fabric_tensor(snap)
    html = fab._repr_html_()
    assert "Fabric tensor" in html and f"{fab.eigenvalues[0]:.4g}" in html


def test_fabric_rose_carries_the_tensor():
    from contactnet import Fabric

    t = np.array([[0.7, 0.0], [0.0, 0.3]])
    ax = plot.fabric(
        Fabric(t, np.zeros((2,) * 4), "contacts", None, 10), stress=np.diag([2.0, 1.0])
    )
    assert ax.name == "polar"
    rose, stress = ax.get_lines()[:2]
    th = np.asarray(rose.get_xdata(), float)
    np.testing.assert_allclose(rose.get_ydata(), 0.7 * np.cos(th) ** 2 + 0.3 * np.sin(th) ** 2)
    assert np.allclose(np.mod(stress.get_xdata(), np.pi), 0.0)  # major compression along x


def test_every_result_plots():
    import contactnet as cn

    snap = cn.datasets.load("lattice-2d")[0]
    for res in (
        cn.force_distribution(snap, [None, 0.8]),
        cn.cluster_orientation(snap, 0.8, bins=6),
        cn.wall_profile(snap, "x-low", r=0.8),
        cn.fabric_tensor(snap),
        cn.alignment(snap, 0.8),
    ):
        ax = res.plot()
        assert ax.figure is not None, type(res).__name__


def test_every_plot_draws_in_the_package_style():
    import matplotlib as mpl

    before = mpl.rcParams["font.size"]
    ax = plot.cluster_size(perc_table())
    assert ax.figure.get_size_inches()[0] == pytest.approx(plot.ONE_COLUMN)
    assert ax.get_title() == ""
    assert ax.get_lines()[0].get_color().lower() == plot.OKABE_ITO[0].lower()
    assert mpl.rcParams["font.size"] == before  # the style is a context, not a global change
    with plot.style():
        assert mpl.rcParams["font.size"] == 8


def test_cluster_size_band_is_the_standard_error():
    t = perc_table()
    t["S_err"] = 0.1 * t.S
    ax = plot.cluster_size(t)
    band = ax.collections[0].get_paths()[0].vertices
    assert band[:, 1].max() == pytest.approx((t.S + t.S_err).max())


def test_orientation_3d_names_the_polar_angle_and_hides_radial_labels():
    edges = np.linspace(0, np.pi / 2, 4)
    t = pd.DataFrame(
        {
            "kind": "cluster",
            "r": 0.6,
            "angle": "theta",
            "lo": edges[:-1],
            "hi": edges[1:],
            "mid": (edges[:-1] + edges[1:]) / 2,
            "P": [1.0, 2.0, 3.0],
        }
    )
    ax = plot.cluster_orientation(t)
    assert "from $z$" in ax.get_xlabel()
    assert all(lab.get_text() == "" for lab in ax.get_yticklabels())
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata()[:6], [1, 2, 3, 3, 2, 1])
