"""The paper's figures, for your data.

Each function takes results (objects or their ``to_frame()`` tables),
``ax=None`` (a new figure when omitted), returns the Axes and never calls
``show()``. Figure numbers refer to the paper and its Supplement.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ._style import new_axes, styled

__all__ = [
    "cluster_orientation",
    "cluster_size",
    "fabric",
    "force_correlation",
    "force_distribution",
    "max_linearity",
    "mean_force",
    "percolation_probability",
    "scaling",
    "wall_profile",
]


_axes = new_axes

R_LABEL = "linearity $r$"
F_LABEL = r"$F_n / \langle F_n \rangle$"


def _band(ax, x, y, err, color):
    """A shaded band ``y ± err`` (where both are finite) behind a curve."""
    if err is None:
        return
    x, y, e = (np.asarray(v, dtype=float) for v in (x, y, err))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(e)
    if ok.sum() >= 2 and np.any(e[ok] > 0):
        lo = y - e
        if ax.get_yscale() == "log":
            lo = np.where(lo > 0, lo, y * 1e-3)
        ax.fill_between(x, lo, y + e, where=ok, color=color, alpha=0.25, lw=0, zorder=1)


def _plain_log_ticks(axis):
    """Log-axis tick labels as plain numbers (0.5, 1, 2, 10), minor ones only at 2 and 5 (no overlap)."""
    from matplotlib.ticker import FuncFormatter

    def minor(v, _):
        lead = v / 10 ** np.floor(np.log10(v)) if v > 0 else 0
        return f"{v:g}" if np.isclose(lead, 2) or np.isclose(lead, 5) else ""

    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(FuncFormatter(minor))


def _legend(ax, **kw):
    if any(not h.startswith("_") for h in ax.get_legend_handles_labels()[1]):
        ax.legend(**kw)


def _labelled(results, labels=None) -> list[tuple[str, object]]:
    """(label, result) pairs from one result, a mapping label -> result, or a sequence."""
    if isinstance(results, Mapping):
        return [(str(k), v) for k, v in results.items()]
    if isinstance(results, list | tuple):
        labels = labels or [f"{k}" for k in range(len(results))]
        return list(zip(labels, results, strict=True))
    return [(labels[0] if labels else "", results)]


def _table(result) -> pd.DataFrame:
    return result if isinstance(result, pd.DataFrame) else result.to_frame()


@styled
def percolation_probability(results, ax=None, *, labels=None, r_c=None, collapse=None):
    """P(r) with standard errors, one curve per result (Fig. 2a, 2c, S4a).

    Parameters
    ----------
    results : PercolationResult, DataFrame, or mapping label -> either
        E.g. ``{"L = 20": res20, "L = 40": res40}`` or one curve per forcing.
        Error bars are ``P_err`` (the standard error over configurations).
    r_c : float, optional
        Draw a dashed line at the critical linearity.
    collapse : ScalingResult, optional
        Add the data-collapse inset (P against ``(r - r_c) N^(1/(dν))``).
    """
    ax = _axes(ax)
    for lab, res in _labelled(results, labels):
        t = _table(res)
        ax.errorbar(
            t["r"],
            t["P"],
            yerr=t.get("P_err"),
            fmt="o-",
            ms=2.5,
            elinewidth=0.6,
            label=lab or None,
        )
    if r_c is not None and np.isfinite(r_c):
        ax.axvline(r_c, ls="--", c="k", lw=0.8, label=f"$r_c$ = {r_c:.3f}")
    if collapse is not None:
        inset = ax.inset_axes([0.62, 0.5, 0.35, 0.42])
        scaling(collapse, kind="collapse", ax=inset, legend=False)
        inset.tick_params(labelsize=6)
        inset.xaxis.label.set_size(6)
        inset.yaxis.label.set_size(6)
    ax.set_xlabel(R_LABEL)
    ax.set_ylabel("$P(r)$")
    ax.set_ylim(-0.03, 1.03)
    _legend(ax, loc="lower left")
    return ax


@styled
def cluster_size(results, ax=None, *, labels=None, column: str = "S"):
    """Mean cluster size S(r) (eq. S10) on a log axis, one curve per result (Fig. 2b, S4b).

    ``column="S_site"`` plots the plain mean size per seed instead. A band
    shows ``<column>_err`` (standard error over configurations) when the
    table has it.
    """
    ax = _axes(ax)
    ax.set_yscale("log")
    for lab, res in _labelled(results, labels):
        t = _table(res)
        ok = (t[column] > 0).to_numpy()
        (line,) = ax.plot(t["r"][ok], t[column][ok], "o-", ms=2.5, label=lab or None)
        err = t[f"{column}_err"][ok] if f"{column}_err" in t else None
        _band(ax, t["r"][ok], t[column][ok], err, line.get_color())
    ax.set_xlabel(R_LABEL)
    _plain_log_ticks(ax.yaxis)
    ax.set_ylabel("$S(r)$" if column == "S" else r"$\langle s \rangle$ per seed")
    _legend(ax)
    return ax


@styled
def mean_force(result, ax=None, *, rg: bool = True):
    """F̄n(r)/<F_n> for random and strong seeds, with r_c and R_g (Fig. 3b, S2.1).

    Markers are the estimates, shaded bands their standard errors over
    configurations (``fn_mean_err``), lines the smoothed curves.

    Parameters
    ----------
    result : MeanForce
        From :func:`contactnet.mean_force`.
    rg : bool
        Add the radius of gyration of the non-spanning clusters on a second
        axis (grey).
    """
    ax = _axes(ax)
    c = result.curve
    for col, smooth, lab, mk in (
        ("fn_mean", "fn_smooth", "random seeds", "s"),
        ("fn_mean_strong", "fn_smooth_strong", r"seeds with $F_n \geq \langle F_n\rangle$", "o"),
    ):
        (line,) = ax.plot(c["r"], c[col] / result.fn_all, mk, ms=2.5, label=lab, zorder=3)
        ax.plot(c["r"], c[smooth] / result.fn_all, "-", color=line.get_color(), lw=0.9, zorder=3)
        err = c[f"{col}_err"] / result.fn_all if f"{col}_err" in c else None
        _band(ax, c["r"], c[col] / result.fn_all, err, line.get_color())
    if np.isfinite(result.r_c):
        ax.axvline(result.r_c, color="k", ls="--", lw=0.8, label=f"$r_c$ = {result.r_c:.3f}")
    ax.set_xlabel(R_LABEL)
    ax.set_ylabel(r"$\bar F_n / \langle F_n \rangle$")
    ax.legend(loc="upper left")
    if rg and getattr(result, "percolation", None) is not None:
        t = result.percolation.to_frame()
        ax2 = ax.twinx()
        ax2.plot(t["r"], t["Rg"], "-", c="0.55", lw=0.9)
        ax2.set_ylabel(r"$R_g$ (grey)", color="0.4")
        ax2.tick_params(axis="y", colors="0.4")
        ax.set_zorder(ax2.get_zorder() + 1)  # the force curves above the grey line
        ax.patch.set_visible(False)
    return ax


def _powerlaw(x, a, b):
    return a * x**b


def _exponential(x, a, xi):
    return a * np.exp(-x / xi)


@styled
def force_correlation(result, ax=None, *, fit: str | None = "power", d: float | None = None):
    """C_F(l) on log-log axes, one series per r, with the fitted curve (Fig. 3a).

    Only the positive bins can be drawn on a log axis; error bars are
    ``C_err`` (standard error over configurations).

    Parameters
    ----------
    result : ForceCorrelation
        From :func:`contactnet.force_correlation`.
    fit : {"power", "exp", None}
        Which fit to draw (``a l^b`` or ``a exp(-l/ξ)``).
    d : float, optional
        A length (e.g. the mean particle diameter): the abscissa is then
        ``l/d`` (the fit is drawn in the same units).
    """
    ax = _axes(ax)
    scale = float(d) if d else 1.0
    for r, g in result.bins.groupby("r", dropna=False, sort=True):
        pos = (g["C"] > 0).to_numpy()
        err = g["C_err"].to_numpy(dtype=float)[pos] if "C_err" in g else None
        cont = ax.errorbar(
            g["l"].to_numpy(dtype=float)[pos] / scale,
            g["C"].to_numpy(dtype=float)[pos],
            yerr=err,
            fmt="o",
            ms=2.5,
            elinewidth=0.6,
            label=f"$r$ = {r:.3g}",
        )
        pts = cont.lines[0]
        ax.set_xscale("log")
        ax.set_yscale("log")
        if fit:
            f = result.fits[(result.fits["model"] == fit)]
            f = f[np.isclose(f["r"].to_numpy(dtype=float), r)] if "r" in f else f
            p = dict(zip(f["parameter"], f["value"], strict=True))
            if p and pos.any() and np.all(np.isfinite(list(p.values()))):
                lf = np.geomspace(g["l"][pos].min(), g["l"][pos].max(), 50)
                fun = _powerlaw if fit == "power" else _exponential
                lab = (
                    f"$a l^b$, $b$ = {p.get('b', np.nan):.3g}"
                    if fit == "power"
                    else f"$a e^{{-l/\\xi}}$, $\\xi$ = {p.get('xi', np.nan) / scale:.3g}"
                )
                ax.plot(
                    lf / scale, fun(lf, *p.values()), "-", lw=0.9, color=pts.get_color(), label=lab
                )
    _plain_log_ticks(ax.xaxis)
    ax.set_xlabel("$l/d$" if d else "$l$")
    ax.set_ylabel(r"$C_F(l)$")
    _legend(ax)
    return ax


@styled
def force_distribution(
    table, ax=None, *, column: str = "P", xlabel: str = r"$F_n / \langle F_n \rangle$"
):
    """P(F_n/<F_n>, r) on a log axis, one curve per r (Fig. 3c).

    ``table`` is the frame of :func:`contactnet.force_distribution` (or the
    ``.distribution`` of a force response); rows with ``r`` NaN are all
    contacts. A band shows ``<column>_err`` when the table has it.
    """
    ax = _axes(ax)
    ax.set_yscale("log")
    t = _table(table)
    styles = iter(["o-", "s-", "^-", "v-", "D-"] * 10)
    for r, g in t.groupby("r", dropna=False, sort=False):
        lab = "all contacts" if not np.isfinite(r) else f"$r$ = {r:.3g}"
        pos = (g[column] > 0).to_numpy()
        (line,) = ax.plot(
            g["x"][pos], g[column][pos], next(styles), ms=2.5, mfc="none", mew=0.7, label=lab
        )
        err = g[f"{column}_err"][pos] if f"{column}_err" in g else None
        _band(ax, g["x"][pos], g[column][pos], err, line.get_color())
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$P(F_n / \langle F_n \rangle)$" if column == "P" else column)
    _legend(ax)
    return ax


_ANGLE_NAMES = {"theta": r"$\theta$", "phi": r"$\varphi$"}


@styled
def cluster_orientation(table, ax=None, *, angle: str = "theta"):
    """Polar plot of P_cl(θ, r) for each r beside the contact normals (Fig. 4a-c).

    2-D: θ is the angle from the x axis, in [0, π), mirrored to [π, 2π) so
    the rose is complete (directions are undirected). 3-D: ``angle="theta"``
    is the polar angle from z in [0, π/2] (drawn from the top, z up, and
    mirrored left-right), ``"phi"`` the azimuth in the x-y plane from x. The
    figure names the angle; radial tick labels (densities) are off. ``ax``
    must be a polar Axes when given.
    """
    ax = _axes(ax, aspect=1.0, polar=True)
    t = _table(table)
    t = t[t["angle"] == angle]
    hi = float(t["hi"].max()) if len(t) else np.pi
    polar_3d = angle == "theta" and hi <= np.pi / 2 + 1e-9
    full = angle == "theta" and hi <= np.pi + 1e-9
    styles = iter(["-", "-.", ":", "-"] * 10)
    for (kind, r), g in t.groupby(["kind", "r"], dropna=False, sort=False):
        th, P = g["mid"].to_numpy(), g["P"].to_numpy()
        if (
            polar_3d
        ):  # θ from z on both sides of the vertical, and the lower half for a closed rose
            th, P = (
                np.r_[th, np.pi - th[::-1], np.pi + th, 2 * np.pi - th[::-1]],
                np.r_[P, P[::-1], P, P[::-1]],
            )
        elif full:
            th, P = np.r_[th, th + np.pi], np.r_[P, P]
        th, P = np.r_[th, th[:1]], np.r_[P, P[:1]]
        contacts = kind == "contacts"
        lab = "contact normals" if contacts else f"clusters, $r$ = {r:.3g}"
        ax.plot(
            th,
            P,
            lw=0.8 if contacts else 1.1,
            ls="--" if contacts else next(styles),
            color="0.35" if contacts else None,
            label=lab,
        )
    if polar_3d:
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        ax.set_xticks(np.radians([0, 45, 90, 135, 180]), ["0°", "45°", "90°", "135°", "180°"])
        ax.set_xlabel(r"$\theta$, polar angle from $z$")
    elif angle == "phi":
        ax.set_xlabel(r"$\varphi$, azimuth in the $x$–$y$ plane from $x$")
    else:
        ax.set_xlabel(r"$\theta$, angle from the $x$ axis")
    ax.set_yticklabels([])
    ax.tick_params(axis="x", pad=1)
    ax.legend(loc="upper left", bbox_to_anchor=(0.98, 1.0), fontsize=6)
    return ax


@styled
def wall_profile(table, ax=None):
    """Mean critical-cluster angle θ(z) beside the wall shear stress σ_yz(z) (Fig. 4e-f).

    θ (degrees, bottom axis) and σ_yz (top axis) against depth below the
    free surface, as in the paper.
    """
    from ._style import OKABE_ITO

    ax = _axes(ax)
    t = _table(table)
    y = t["depth"] if "depth" in t else t["z"]
    c1, c2 = OKABE_ITO[2], OKABE_ITO[0]
    ax.errorbar(
        t["theta_deg"],
        y,
        xerr=np.degrees(t["theta_sem"]) if "theta_sem" in t else None,
        fmt="o-",
        ms=2.5,
        elinewidth=0.6,
        color=c1,
        label=r"$\theta$",
    )
    ax.set_xlabel(r"$\theta$ (degrees)", color=c1)
    ax.set_ylabel("depth $h$" if "depth" in t else "$z$")
    if "depth" in t:
        ax.invert_yaxis()
    ax2 = ax.twiny()
    ax2.errorbar(
        t["sigma"], y, xerr=t.get("sigma_sem"), fmt="s-", ms=2.5, elinewidth=0.6, color=c2
    )
    ax2.set_xlabel(r"$\sigma_{yz}$", color=c2)
    return ax


@styled
def max_linearity(result, ax=None):
    """r_m(F) with the force-percolation probability P_F(F) against F/<F_n> (Fig. S2.2).

    A band shows ``r_m_std`` (the spread over configurations) when present.
    """
    ax = _axes(ax)
    t = _table(result)
    ax.plot(t["F_rel"], t["P_F"], "s-", ms=2.5, label=r"$P_F$")
    if "r_m" in t:
        (line,) = ax.plot(t["F_rel"], t["r_m"], "o-", ms=2.5, label=r"$r_m$")
        _band(ax, t["F_rel"], t["r_m"], t.get("r_m_std"), line.get_color())
    ax.axhline(0.0, c="0.7", lw=0.5)
    ax.set_xlabel(r"$F / \langle F_n \rangle$")
    ax.set_ylabel(r"$P_F$, $r_m$")
    ax.legend()
    return ax


@styled
def scaling(result, kind: str = "collapse", ax=None, *, legend: bool = True):
    """Finite-size scaling plots of a ScalingResult (Fig. 2a inset, 2b, S4).

    kind : ``"P"`` (P against r per size), ``"collapse"`` (P against
    ``(r - r_c) N^(1/(dν))``), ``"S"`` (``S N^-φ`` against the same
    variable), or ``"r_eff"`` (``r_c^eff(L)`` against ``L^(-1/ν)`` with the
    fitted line).
    """
    ax = _axes(ax)
    c = result.collapse
    if kind in ("P", "collapse", "S"):
        for L, g in c.groupby("L", sort=True):
            g = g.sort_values("r")
            if kind == "S":
                g = g.dropna(subset=["y"])
                ax.plot(g["x"], g["y"], ".-", label=f"L = {L:g}")
            else:
                g = g.drop_duplicates("r")
                ax.plot(g["r"] if kind == "P" else g["x"], g["P"], "-", label=f"L = {L:g}")
        ax.set_xlabel(R_LABEL if kind == "P" else r"$(r - r_c) N^{1/(d\nu)}$")
        ax.set_ylabel("$P(r)$" if kind != "S" else r"$S N^{-\varphi}$")
    elif kind == "r_eff":
        nu = result["nu"]
        s = result.sizes
        x = s["L"].to_numpy() ** (-1 / nu)
        ax.errorbar(x, s["r_eff"], yerr=s["r_eff_se"], fmt="o", label="P = 1/2")
        # the weighted line of the r_c estimate (weights 1 / se^2)
        a, rc = np.polyfit(x, s["r_eff"].to_numpy(), 1, w=1 / s["r_eff_se"].to_numpy())
        xs = np.linspace(0, float(x.max()), 50)
        ax.plot(xs, rc + a * xs, "-", label=f"$r_c$ = {rc:.4f}")
        ax.set_xlabel(r"$L^{-1/\nu}$")
        ax.set_ylabel(r"$r_c^{\mathrm{eff}}(L)$")
    else:
        raise ParameterError(
            f"The 'kind' parameter of scaling must be 'P', 'collapse', 'S' or 'r_eff'. Got {kind!r} instead."
        )
    if legend:
        ax.legend()
    return ax


@styled
def fabric(results, ax=None, *, stress=None):
    """Polar rose ``u(θ)·F·u(θ)`` of one or more fabric tensors, in the plane of the first two axes.

    Parameters
    ----------
    results : Fabric or sequence of Fabric
        From :func:`contactnet.fabric_tensor` (or :attr:`Alignment.fabrics`).
    stress : array_like, optional
        A stress tensor (compression positive): its major principal direction
        is drawn as a dashed line. ``ax`` must be a polar Axes when given.
    """
    ax = _axes(ax, aspect=1.0, polar=True)
    fabs = list(results) if isinstance(results, list | tuple) else [results]
    th = np.linspace(0, 2 * np.pi, 181)
    u = np.stack([np.cos(th), np.sin(th)], axis=1)
    top = 0.0
    for f in fabs:
        t = np.asarray(f.tensor, dtype=float)[:2, :2]
        rho = np.einsum("ka,ab,kb->k", u, t, u)
        top = max(top, float(np.nanmax(rho)) if np.isfinite(rho).any() else 0.0)
        lab = f.kind if f.r is None else f"{f.kind}, r = {f.r:g}"
        ax.plot(th, rho, lw=1.2, label=lab)
    if stress is not None:
        s = np.asarray(stress, dtype=float)[:2, :2]
        _, v = np.linalg.eigh(0.5 * (s + s.T))
        a = float(np.arctan2(v[1, -1], v[0, -1]))
        ax.plot([a, a + np.pi], [top, top], "k--", lw=0.8, label="major stress")
    ax.set_yticklabels([])
    ax.set_xlabel(r"direction $\theta$ from the $x$ axis")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.98, 1.0))
    return ax
