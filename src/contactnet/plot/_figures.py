"""The paper's figures, for your data.

Each function takes results (objects or their ``to_frame()`` tables),
``ax=None`` (a new figure when omitted), returns the Axes and never calls
``show()``. Figure numbers refer to the paper and its Supplement.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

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


def _axes(ax, **kw):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(5, 3.6), layout="constrained", **kw)
    return ax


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


def percolation_probability(results, ax=None, *, labels=None, r_c=None, collapse=None):
    """P(r) with standard errors, one curve per result (Fig. 2a, 2c, S4a).

    Parameters
    ----------
    results : PercolationResult, DataFrame, or mapping label -> either
        E.g. ``{"L = 20": res20, "L = 40": res40}`` or one curve per forcing.
    r_c : float, optional
        Draw a dashed line at the critical linearity.
    collapse : ScalingResult, optional
        Add the data-collapse inset (P against ``(r - r_c) N^(1/(dν))``).
    """
    ax = _axes(ax)
    for lab, res in _labelled(results, labels):
        t = _table(res)
        ax.errorbar(t["r"], t["P"], yerr=t.get("P_err"), fmt="o-", ms=3, lw=1, label=lab or None)
    if r_c is not None and np.isfinite(r_c):
        ax.axvline(r_c, ls="--", c="k", lw=0.8)
    if collapse is not None:
        inset = ax.inset_axes([0.62, 0.5, 0.35, 0.42])
        scaling(collapse, kind="collapse", ax=inset, legend=False)
        inset.tick_params(labelsize=7)
        inset.xaxis.label.set_size(7)
        inset.yaxis.label.set_size(7)
    ax.set_xlabel("linearity r")
    ax.set_ylabel("P(r)")
    if any(lab for lab, _ in _labelled(results, labels)):
        ax.legend(loc="lower left")
    return ax


def cluster_size(results, ax=None, *, labels=None, column: str = "S"):
    """Mean cluster size S(r) (eq. S10) on a log axis, one curve per result (Fig. 2b, S4b).

    ``column="S_site"`` plots the plain mean size per seed instead.
    """
    ax = _axes(ax)
    for lab, res in _labelled(results, labels):
        t = _table(res)
        ok = t[column] > 0
        ax.semilogy(t["r"][ok], t[column][ok], "o-", ms=3, lw=1, label=lab or None)
    ax.set_xlabel("linearity r")
    ax.set_ylabel("S(r)" if column == "S" else "mean s per seed")
    if any(lab for lab, _ in _labelled(results, labels)):
        ax.legend()
    return ax


def mean_force(result, ax=None, *, rg: bool = True):
    """F̄n(r)/<F_n> for random and strong seeds, with r_c and R_g (Fig. 3b, S2.1).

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
    for col, smooth, lab, mk in (("fn_mean", "fn_smooth", "random seeds", "s"),
                                 ("fn_mean_strong", "fn_smooth_strong", r"seeds with $F_n \geq \langle F_n\rangle$", "o")):
        line, = ax.plot(c["r"], c[col] / result.fn_all, mk, ms=3, label=lab)
        ax.plot(c["r"], c[smooth] / result.fn_all, "-", color=line.get_color(), lw=1)
    if np.isfinite(result.r_c):
        ax.axvline(result.r_c, color="k", ls="--", lw=0.8, label=f"$r_c$ = {result.r_c:.3f}")
    ax.set_xlabel("linearity r")
    ax.set_ylabel(r"$\bar F_n / \langle F_n \rangle$")
    ax.legend(loc="upper left", fontsize=8)
    if rg and getattr(result, "percolation", None) is not None:
        t = result.percolation.to_frame()
        ax2 = ax.twinx()
        ax2.plot(t["r"], t["Rg"], "-", c="0.5", lw=1)
        ax2.set_ylabel(r"$R_g$ (grey)")
    return ax


def _powerlaw(x, a, b):
    return a * x**b


def _exponential(x, a, xi):
    return a * np.exp(-x / xi)


def force_correlation(result, ax=None, *, fit: str | None = "power"):
    """C_F(l) on log-log axes, one series per r, with the fitted curve (Fig. 3a).

    Parameters
    ----------
    result : ForceCorrelation
        From :func:`contactnet.force_correlation`.
    fit : {"power", "exp", None}
        Which fit to draw (``a l^b`` or ``a exp(-l/ξ)``).
    """
    ax = _axes(ax)
    for r, g in result.bins.groupby("r", dropna=False, sort=True):
        pos = g["C"] > 0
        pts, = ax.loglog(g["l"][pos], g["C"][pos], "o", ms=3, label=f"r = {r:g}")
        if fit:
            f = result.fits[(result.fits["model"] == fit)]
            f = f[np.isclose(f["r"].to_numpy(dtype=float), r)] if "r" in f else f
            p = dict(zip(f["parameter"], f["value"], strict=True))
            if p and np.all(np.isfinite(list(p.values()))):
                lf = np.geomspace(g["l"][pos].min(), g["l"][pos].max(), 50) if pos.any() else g["l"]
                fun = _powerlaw if fit == "power" else _exponential
                lab = f"$a l^b$: a={p.get('a', np.nan):.3g}, b={p.get('b', np.nan):.3g}" if fit == "power" else None
                ax.loglog(lf, fun(lf, *p.values()), "-", lw=1, color=pts.get_color(), label=lab)
    ax.set_xlabel("distance l")
    ax.set_ylabel(r"$C_F(l)$")
    ax.legend(fontsize=8)
    return ax


def force_distribution(table, ax=None, *, column: str = "P", xlabel: str = r"$F_n / \langle F_n \rangle$"):
    """P(F_n/<F_n>, r) on a log axis, one curve per r (Fig. 3c).

    ``table`` is the frame of :func:`contactnet.force_distribution` (or the
    ``.distribution`` of a force response); rows with ``r`` NaN are all
    contacts.
    """
    ax = _axes(ax)
    t = _table(table)
    for r, g in t.groupby("r", dropna=False, sort=False):
        lab = "all contacts" if not np.isfinite(r) else f"r = {r:g}"
        pos = g[column] > 0
        ax.semilogy(g["x"][pos], g[column][pos], "o-", ms=3, lw=1, label=lab)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$P(F_n, r)$")
    ax.legend(fontsize=8)
    return ax


def cluster_orientation(table, ax=None, *, angle: str = "theta"):
    """Polar plot of P_cl(θ, r) for each r beside the contact normals (Fig. 4a-c).

    2-D angles in [0, π) are mirrored to [π, 2π) so the rose is complete
    (directions are undirected). ``ax`` must be a polar Axes when given.
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(4.5, 4.5), subplot_kw={"projection": "polar"}, layout="constrained")
    t = _table(table)
    t = t[t["angle"] == angle]
    full = t["hi"].max() <= np.pi + 1e-9 and angle == "theta"
    for (kind, r), g in t.groupby(["kind", "r"], dropna=False, sort=False):
        th, P = g["mid"].to_numpy(), g["P"].to_numpy()
        if full:
            th, P = np.r_[th, th + np.pi], np.r_[P, P]
        th, P = np.r_[th, th[:1]], np.r_[P, P[:1]]
        lab = "contact normals" if kind == "contacts" else f"clusters, r = {r:g}"
        ax.plot(th, P, lw=1.2 if kind == "cluster" else 0.8, ls="-" if kind == "cluster" else "--", label=lab)
    ax.set_rlabel_position(100)
    ax.tick_params(axis="y", labelsize=7)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.9, 0.9))
    return ax


def wall_profile(table, ax=None):
    """Mean critical-cluster angle θ(z) beside the wall shear stress σ_yz(z) (Fig. 4e-f).

    θ (degrees, left axis) and σ_yz (right axis) against depth below the
    free surface, as in the paper.
    """
    ax = _axes(ax)
    t = _table(table)
    y = t["depth"] if "depth" in t else t["z"]
    ax.errorbar(t["theta_deg"], y, xerr=np.degrees(t["theta_sem"]) if "theta_sem" in t else None,
                fmt="o-", ms=3, lw=1, color="tab:green", label=r"$\theta$")
    ax.set_xlabel(r"$\theta$ (degrees)", color="tab:green")
    ax.set_ylabel("depth" if "depth" in t else "z")
    if "depth" in t:
        ax.invert_yaxis()
    ax2 = ax.twiny()
    ax2.errorbar(t["sigma"], y, xerr=t.get("sigma_sem"), fmt="s-", ms=3, lw=1, color="tab:blue")
    ax2.set_xlabel(r"$\sigma_{yz}$", color="tab:blue")
    return ax


def max_linearity(result, ax=None):
    """r_m(F) with the force-percolation probability P_F(F) against F/<F_n> (Fig. S2.2)."""
    ax = _axes(ax)
    t = _table(result)
    ax.plot(t["F_rel"], t["P_F"], "s-", ms=3, lw=1, label=r"$P_F$")
    if "r_m" in t:
        ax.plot(t["F_rel"], t["r_m"], "o-", ms=3, lw=1, label=r"$r_m$")
    ax.axhline(0.0, c="0.7", lw=0.5)
    ax.set_xlabel(r"$F_n / \langle F_n \rangle$")
    ax.legend()
    return ax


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
        ax.set_xlabel("r" if kind == "P" else r"$(r - r_c) N^{1/(d\nu)}$")
        ax.set_ylabel("P(r)" if kind != "S" else r"$S N^{-\varphi}$")
    elif kind == "r_eff":
        nu = result["nu"]
        s = result.sizes
        x = s["L"].to_numpy() ** (-1 / nu)
        ax.errorbar(x, s["r_eff"], yerr=s["r_eff_se"], fmt="o", label="P = 1/2")
        # the weighted line of the r_c estimate (weights 1 / se^2)
        a, rc = np.polyfit(x, s["r_eff"].to_numpy(), 1, w=1 / s["r_eff_se"].to_numpy())
        xs = np.linspace(0, float(x.max()), 50)
        ax.plot(xs, rc + a * xs, "-", label=f"r_c = {rc:.4f}")
        ax.set_xlabel(r"$L^{-1/\nu}$")
        ax.set_ylabel(r"$r_c^{\mathrm{eff}}(L)$")
    else:
        raise ValueError(f"The 'kind' parameter of scaling must be 'P', 'collapse', 'S' or 'r_eff'. Got {kind!r} instead.")
    if legend:
        ax.legend(fontsize=8)
    return ax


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
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(4.5, 4.5), subplot_kw={"projection": "polar"}, layout="constrained")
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
    ax.tick_params(axis="y", labelsize=7)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.9, 0.9))
    return ax
