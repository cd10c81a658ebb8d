"""Finite-size scaling of linearity percolation (docs/definitions.md §11, Supplement 2.2).

From percolation results at several system sizes ``L`` this estimates the
critical linearity ``r_c`` and the exponents ``nu`` and ``phi`` the way
Rintoul & Torquato (J. Phys. A 30, L585, 1997) and Pathak et al. do for
continuum percolation:

* the *effective threshold* ``r_c^eff(L)``: where the exact percolation
  probability ``P_L(r)`` (the fraction of configurations whose threshold
  ``r* >= r``) crosses 1/2;
* the *width* ``Delta(L)`` of the transition, the standard deviation of the
  per-configuration thresholds, which scales as ``L^(-1/nu)`` and gives
  ``nu`` from a straight line in log-log;
* ``r_c`` as the intercept of ``r_c^eff(L) = r_c + a L^(-1/nu)``, a straight
  line in ``L^(-1/nu)``;
* ``phi`` from ``S(r_c) ~ N^phi``, ``N`` the number of particles;
* the collapse of ``P_L(r)`` against ``(r - r_c) N^(1/(d nu))`` and its
  quality, and the ``(r_c, nu)`` that make it best.

Every estimate gets a bootstrap confidence interval: the configurations of
each size are resampled with replacement and the whole chain (effective
thresholds, widths, fits, ``S`` at the replicate's ``r_c``) is recomputed.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import optimize

from ..errors import DataError, ParameterError
from ._result import Result

__all__ = ["ScalingResult", "finite_size_scaling"]


# ------------------------------------------------------------------ inputs
@dataclass
class _Size:
    """What the estimators need of one system size."""

    L: float
    N: float  # particles per configuration (mean)
    dim: int
    thresholds: np.ndarray  # r* per configuration, -inf when it never spans
    r: np.ndarray | None = None  # r grid of the sampled statistics, increasing
    S: dict | None = None  # name -> (numerator, denominator), each (n_configs, n_r)

    @property
    def n(self) -> int:
        return self.thresholds.size


def _pooled(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return num / den


def _size_from_frame(L, df: pd.DataFrame, dim, N) -> _Size:
    # One row per configuration (r_star) or per configuration and r (r_star
    # repeated, S columns per r): the concatenation of per-configuration
    # tables with an L column.
    need = {"config", "r_star"}
    missing = need - set(df.columns)
    if missing:
        raise ParameterError(
            f"The tidy frame given to finite_size_scaling is missing column(s) {sorted(missing)}."
        )
    first = df.drop_duplicates("config").sort_values("config")
    t = first["r_star"].to_numpy(dtype=np.float64)
    if N is None:
        if "n_particles" not in df.columns:
            raise ParameterError(
                "finite_size_scaling needs the number of particles per configuration: "
                "an 'n_particles' column or the 'n_particles' parameter."
            )
        N = float(first["n_particles"].mean())
    r = S = None
    specs = _moment_specs(df)
    if "r" in df.columns and specs:
        configs = first["config"].to_numpy()
        rv = df["r"].to_numpy(dtype=np.float64)
        # Rows with r = NaN are configurations with a threshold only (no
        # sampled statistics); they take part in everything but phi.
        has = np.isfinite(rv)
        r = np.unique(rv[has])
        row_c = np.searchsorted(configs, df["config"].to_numpy()[has])
        row_r = np.searchsorted(r, rv[has])

        def matrix(col):
            m = np.full((configs.size, r.size), np.nan)
            m[row_c, row_r] = df[col].to_numpy(dtype=np.float64)[has]
            return m

        S = {}
        for name, (num_col, den_col) in specs.items():
            num = matrix(num_col)
            if den_col is None:
                # Per-configuration values only: average them (weight 1 where defined).
                den = np.isfinite(num).astype(np.float64)
            else:
                den = matrix(den_col)
            # A configuration without clusters at some r (or without sampled
            # statistics) contributes nothing to the pooled ratio.
            bad = ~np.isfinite(num) | ~np.isfinite(den)
            S[name] = (np.where(bad, 0.0, num), np.where(bad, 0.0, den))
    return _Size(float(L), float(N), int(dim), t, r, S)


def _moment_specs(df) -> dict:
    """Columns (numerator, denominator) of the pooled S and S_site.

    The engine's per-configuration sums (``sum_s2``, ``sum_s``,
    ``n_clusters``: S = sum s^2 n_s / sum s n_s and S_site = sum s n_s /
    sum n_s, pooled over configurations like ``PercolationResult.to_frame``),
    or ``S_num`` / ``S_den`` (and ``S_site_num`` / ``S_site_den``), or the
    per-configuration values ``S`` / ``S_site`` alone (then averaged).
    """
    cols = set(df.columns)
    out: dict[str, tuple[str, str | None]] = {}  # None: per-configuration values, no denominator
    if {"sum_s2", "sum_s"} <= cols:
        out["S"] = ("sum_s2", "sum_s")
        if "n_clusters" in cols:
            out["S_site"] = ("sum_s", "n_clusters")
        return out
    for name in ("S", "S_site"):
        if {f"{name}_num", f"{name}_den"} <= cols:
            out[name] = (f"{name}_num", f"{name}_den")
        elif name in cols:
            out[name] = (name, None)
    return out


def _size_from_result(L, res, dim, N) -> _Size:
    pc = getattr(res, "per_config", None)
    if not isinstance(pc, pd.DataFrame):
        raise TypeError(
            f"finite_size_scaling got a {type(res).__name__} for L={L}; expected a "
            "PercolationResult (with .per_config) or a tidy DataFrame."
        )
    if "r_star" not in pc.columns:
        th = np.asarray(res.thresholds, dtype=np.float64)
        pc = pc.assign(r_star=th[pc["config"].to_numpy()])
    if dim is None and "dim" in pc.columns:
        dims = np.unique(pc["dim"].to_numpy())
        if dims.size > 1:
            raise DataError(f"The configurations of L={L} mix dimensions {dims.tolist()}.")
        dim = int(dims[0])
    if dim is None:
        raise ParameterError(
            "finite_size_scaling needs the dimension of PercolationResult inputs: "
            "pass 'dim' (rgg_ensemble results carry it)."
        )
    return _size_from_frame(L, pc, dim, N)


def _collect(results_by_size, dim, n_particles) -> list[_Size]:
    if isinstance(results_by_size, Mapping) and hasattr(results_by_size, "to_frame"):
        # An RGGEnsemble: as a mapping it holds only the configurations with sampled
        # statistics; its tidy frame has the thresholds of every configuration.
        if n_particles is None:
            n_particles = getattr(results_by_size, "n_particles", None)
        if dim is None:
            dim = getattr(results_by_size, "dim", None)
        results_by_size = results_by_size.to_frame()
    if not isinstance(results_by_size, pd.DataFrame):
        # An RGGEnsemble knows its particle counts and dimension.
        if n_particles is None:
            n_particles = getattr(results_by_size, "n_particles", None)
        if dim is None:
            dim = getattr(results_by_size, "dim", None)
    if isinstance(results_by_size, pd.DataFrame):
        if "L" not in results_by_size.columns:
            raise ParameterError("A tidy frame given to finite_size_scaling needs an 'L' column.")
        groups = list(results_by_size.groupby("L", sort=True))
    elif isinstance(results_by_size, Mapping):
        groups = sorted(results_by_size.items(), key=lambda kv: float(kv[0]))
    else:
        raise TypeError(
            "finite_size_scaling takes a mapping L -> PercolationResult or a tidy "
            f"DataFrame with an 'L' column. Got {type(results_by_size).__name__} instead."
        )
    if len(groups) < 3:
        raise DataError(
            f"finite_size_scaling needs at least 3 system sizes. Got {len(groups)} instead."
        )
    sizes = []
    for L, item in groups:
        N = (
            None
            if n_particles is None
            else (n_particles[L] if isinstance(n_particles, Mapping) else None)
        )
        if isinstance(item, pd.DataFrame):
            d = (
                dim
                if dim is not None
                else (int(item["dim"].iloc[0]) if "dim" in item.columns else None)
            )
            if d is None:
                raise ParameterError(
                    "finite_size_scaling needs the dimension: a 'dim' column or the 'dim' parameter."
                )
            sizes.append(_size_from_frame(L, item, d, N))
        else:
            sizes.append(_size_from_result(L, item, dim, N))
    for s in sizes:
        if s.dim not in (2, 3):
            raise DataError(f"finite_size_scaling needs dim 2 or 3. Got {s.dim!r} for L={s.L:g}.")
        if np.isfinite(s.thresholds).sum() < 2:
            raise DataError(
                f"Size L={s.L:g} has fewer than 2 configurations with a spanning path."
            )
    return sizes


# -------------------------------------------------------------- estimators
def _crossing(t: np.ndarray, axis: int = -1) -> np.ndarray:
    """r where the exact P_L(r) crosses 1/2.

    P_L(r) = #(r* >= r) / n drops by 1/n at each sorted threshold; joining
    the mid-heights of its steps, (t_(k), (k - 1/2) / n) for t in decreasing
    order, by straight lines and solving P = 1/2 gives exactly the sample
    median of r* (the middle value, or the mean of the two middle values).
    """
    return np.median(t, axis=axis)


def _width(t: np.ndarray, axis: int = -1) -> np.ndarray:
    # Configurations that never span (r* = -inf) sit outside the transition;
    # the width is the spread of the finite thresholds.
    f = np.where(np.isfinite(t), t, np.nan)
    return np.nanstd(f, axis=axis, ddof=1)


def _finite_mean(t: np.ndarray, axis: int = -1) -> np.ndarray:
    f = np.where(np.isfinite(t), t, np.nan)
    return np.nanmean(f, axis=axis)


def _wls_line(x, y, w):
    """Weighted least-squares line y = a + b x; rows are replicates.

    Returns (a, b) with the shape of ``x[..., 0]``.
    """
    sw = w.sum(-1)
    mx = (w * x).sum(-1) / sw
    my = (w * y).sum(-1) / sw
    b = (w * (x - mx[..., None]) * (y - my[..., None])).sum(-1) / (
        w * (x - mx[..., None]) ** 2
    ).sum(-1)
    return my - b * mx, b


def _wls_ci(x, y, w, level):
    # Classical confidence interval of intercept and slope (the paper's
    # "confidence interval bounds from regression analysis"), residual
    # variance from the fit, t quantile with n - 2 degrees of freedom.
    x, y, w = (np.asarray(v, dtype=np.float64) for v in (x, y, w))
    n = x.size
    if n < 3:
        return (np.nan, np.nan), (np.nan, np.nan)
    X = np.column_stack([np.ones(n), x])
    W = np.diag(w)
    cov = np.linalg.inv(X.T @ W @ X)
    beta = cov @ X.T @ W @ y
    res = y - X @ beta
    s2 = (w * res**2).sum() / (n - 2)
    se = np.sqrt(np.diag(cov) * s2)
    from scipy import stats  # imported here: scipy.stats costs ~0.4 s at package import

    q = stats.t.ppf(0.5 + level / 2, n - 2)
    return (beta[0] - q * se[0], beta[0] + q * se[0]), (beta[1] - q * se[1], beta[1] + q * se[1])


def _three_param(L, reff, sig):
    # r_eff(L) = r_c + a L^(-1/nu), all three free (Supplement eq. S11).
    def f(Lv, rc, a, nu):
        return rc + a * Lv ** (-1.0 / nu)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            p, _ = optimize.curve_fit(
                f,
                L,
                reff,
                p0=(reff[-1], (reff[0] - reff[-1]) * L[0], 1.0),
                sigma=sig,
                absolute_sigma=False,
                bounds=([-np.inf, -np.inf, 0.05], [np.inf, np.inf, 20.0]),
                maxfev=2000,
            )
        return p[0], p[2]
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        return np.nan, np.nan


def _p_steps(sorted_t: np.ndarray, n_total: int):
    """Mid-heights of the steps of the exact P_L at its finite thresholds.

    ``sorted_t`` holds the finite thresholds in increasing order; the
    ``n_total - sorted_t.size`` configurations that never span sit below all
    of them. At the k-th smallest threshold P drops by 1/n_total; the
    piecewise-linear P used for crossings and collapses joins the middles of
    those drops. Returns the heights and P below the lowest finite threshold.
    """
    nf = sorted_t.size
    n_inf = n_total - nf
    return 1.0 - (n_inf + np.arange(1, nf + 1) - 0.5) / n_total, nf / n_total


#: Collapse "quality" where it is undefined (exponent out of range, no common
#: x range): finite, so that Nelder-Mead's simplex arithmetic stays finite,
#: and far above any real spread (at most 0.5).
_COLLAPSE_PENALTY = 10.0


def _transition_range(sorted_t, n_total, q=(0.1, 0.9)):
    # The thresholds between which P_L falls from 1 - q[0] to 1 - q[1]: the
    # (n_total - nf) configurations that never span sit below every finite
    # one, and a quantile falling among them is clipped to the lowest finite
    # threshold.
    n_inf = n_total - sorted_t.size
    pos = np.asarray(q) * (n_total - 1) - n_inf
    return np.interp(pos, np.arange(sorted_t.size), sorted_t)


def _collapse_quality(sorted_t, steps, ranges, Ns, dim, rc, nu, n_grid=41):
    """RMS spread between sizes of P_L at equal x = (r - r_c) N^(1/(d nu)).

    Each P_L is the exact step function joined through the mid-heights of
    its steps. The comparison runs over the x range where every size has
    0.1 <= P <= 0.9 (the transition, away from the flat tails that agree
    trivially); the quality is the root mean square over that range of the
    standard deviation across sizes. 0 is a perfect collapse; sampling noise
    alone gives about sqrt(P (1 - P) / n_configs).
    """
    # Outside 0.1 <= nu <= 20 the abscissa over- or underflows; no physical
    # exponent is there, so the minimiser is simply kept away.
    if not (np.isfinite(nu) and 0.1 <= nu <= 20 and np.isfinite(rc)):
        return _COLLAPSE_PENALTY
    scale = Ns ** (1.0 / (dim * nu))
    lo = max((rg[0] - rc) * c for rg, c in zip(ranges, scale, strict=True))
    hi = min((rg[1] - rc) * c for rg, c in zip(ranges, scale, strict=True))
    if not hi > lo:
        return _COLLAPSE_PENALTY
    grid = np.linspace(lo, hi, n_grid)
    P = np.array(
        [
            np.interp(grid, (t - rc) * c, h, left=left, right=0.0)
            for t, (h, left), c in zip(sorted_t, steps, scale, strict=True)
        ]
    )
    return float(np.sqrt(np.mean(P.var(axis=0, ddof=1))))


def _best_collapse(sorted_t, steps, ranges, Ns, dim, rc0, nu0, nu_fixed=None):
    if nu_fixed is not None:
        # nu given: only r_c moves (a bounded 1-D search around the start).
        if not np.isfinite(rc0):
            return np.nan, np.nan, np.nan

        def q1(x):
            return _collapse_quality(sorted_t, steps, ranges, Ns, dim, x, nu_fixed)

        # A coarse grid first (the spread is undefined far from the transition), then Brent
        # between the neighbours of the best grid point.
        grid = rc0 + np.linspace(-0.05, 0.05, 21)
        vals = np.array([q1(x) for x in grid])
        k = int(np.argmin(vals))
        if not vals[k] < _COLLAPSE_PENALTY:
            return np.nan, np.nan, np.nan
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        res = optimize.minimize_scalar(
            q1, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6}
        )
        x, f = (
            (float(res.x), float(res.fun))
            if res.fun <= vals[k]
            else (float(grid[k]), float(vals[k]))
        )
        return x, float(nu_fixed), f

    def q(p):
        return _collapse_quality(sorted_t, steps, ranges, Ns, dim, p[0], p[1])

    if not (np.isfinite(rc0) and np.isfinite(nu0) and nu0 > 0):
        return np.nan, np.nan, np.nan
    res = optimize.minimize(
        q,
        x0=(rc0, nu0),
        method="Nelder-Mead",
        options={
            "xatol": 1e-5,
            "fatol": 1e-7,
            "initial_simplex": [(rc0, nu0), (rc0 + 0.01, nu0), (rc0, nu0 * 1.2)],
        },
    )
    if not res.fun < _COLLAPSE_PENALTY:
        return np.nan, np.nan, np.nan
    return float(res.x[0]), float(res.x[1]), float(res.fun)


# ----------------------------------------------------------------- result
class ScalingResult(Result):
    """Finite-size-scaling estimates and the data behind them (docs/scaling.md, docs/definitions.md §11).

    Attributes
    ----------
    estimates : pandas.DataFrame
        One row per estimate: ``quantity`` (``r_c``, ``nu``, ``nu_width``
        (only with a fixed ``nu``), ``phi``, ``phi_site``, ``r_c_mean``, ``r_c_fit3``, ``nu_fit3``,
        ``r_c_collapse``, ``nu_collapse``, ``collapse_quality``), ``value``,
        bootstrap ``se``, ``ci_low`` / ``ci_high`` (percentile interval at
        ``level``), ``reg_low`` / ``reg_high`` (classical regression
        interval where the estimate is a straight-line fit, NaN elsewhere),
        ``n_boot_ok`` (replicates where it was defined) and ``method``.
    sizes : pandas.DataFrame
        One row per size: ``L``, ``N`` (particles), ``n_configs``,
        ``n_no_span`` (configurations with no spanning path), ``r_eff``
        (P = 1/2) and its bootstrap ``r_eff_se``, ``r_mean`` and ``r_mean_se``
        (mean finite threshold), ``width`` (std of the thresholds) and
        ``width_se``, ``S_rc`` / ``S_site_rc`` (S at the estimated r_c, when
        sampled statistics were given).
    collapse : pandas.DataFrame
        Data for the collapse plots: ``L``, ``N``, ``r``, ``P`` (exact, at
        every threshold step and at the sampled r grid), ``x = (r - r_c)
        N^(1/(d nu))``, and where sampled statistics exist ``S`` and
        ``y = S N^(-phi)`` (NaN on rows without them).
    replicates : pandas.DataFrame
        The bootstrap replicates of every estimate (one row each).
    min_L_table : pandas.DataFrame
        One row per smallest size kept (``L >= min_L``, at least 3 sizes),
        from the same bootstrap replicates: ``min_L``, ``n_sizes``, ``nu``
        (the exponent used: fixed, or the width exponent of those sizes),
        ``nu_fixed``, ``nu_width`` with ``nu_width_low`` / ``nu_width_high``,
        ``r_c`` (the straight-line intercept at ``nu``) with bootstrap
        ``r_c_se``, ``r_c_low``, ``r_c_high``. Also :meth:`by_min_L`.
    level : float
        Confidence level of the intervals.
    """

    title = "Finite-size scaling"

    def __init__(
        self,
        estimates,
        sizes,
        collapse,
        replicates,
        level,
        dim,
        params: dict | None = None,
        *,
        min_L_table: pd.DataFrame | None = None,
    ):
        super().__init__(params)
        self.min_L_table = min_L_table if min_L_table is not None else pd.DataFrame()
        self.estimates = estimates
        self.sizes = sizes
        self.collapse = collapse
        self.replicates = replicates
        self.level = level
        self.dim = dim

    def __getitem__(self, quantity: str) -> float:
        """The point estimate of ``quantity`` (e.g. ``res["r_c"]``)."""
        row = self.estimates.loc[self.estimates["quantity"] == quantity]
        if row.empty:
            raise KeyError(quantity)
        return float(row["value"].iloc[0])

    def by_min_L(self) -> pd.DataFrame:
        """The :attr:`min_L_table`: ``r_c`` (and ``nu``) for each smallest size kept, so the drift
        of the estimate with the sizes used is visible (docs/scaling.md)."""
        return self.min_L_table.copy()

    def ci(self, quantity: str) -> tuple[float, float]:
        """The bootstrap confidence interval of ``quantity``."""
        row = self.estimates.loc[self.estimates["quantity"] == quantity]
        if row.empty:
            raise KeyError(quantity)
        return float(row["ci_low"].iloc[0]), float(row["ci_high"].iloc[0])

    def to_frame(self) -> pd.DataFrame:
        """The table of estimates, one row per quantity: ``quantity``, ``value``, ``se``,
        ``ci_low``, ``ci_high`` (bootstrap), ``reg_low``, ``reg_high`` (regression),
        ``n_boot_ok``, ``method``."""
        return self.estimates.copy()

    def plot(self, kind: str = "collapse", ax=None):
        """``P`` against ``r`` (``"P"``), its collapse (``"collapse"``), ``S N^-phi``
        against x (``"S"``), or ``r_eff`` against ``L^(-1/nu)`` (``"r_eff"``), by
        :func:`contactnet.plot.scaling`. Returns the Axes. ``kind`` comes first, as
        in ``PercolationResult.plot``; pass ``ax=`` by keyword."""
        from ..plot import scaling

        return scaling(self, kind=kind, ax=ax)

    def summary(self) -> dict:
        out: dict[str, str | float] = {"sizes": ", ".join(f"{L:g}" for L in self.sizes["L"])}
        for q, v, lo, hi in self.estimates[["quantity", "value", "ci_low", "ci_high"]].itertuples(
            index=False
        ):
            if q in ("r_c", "nu", "phi"):
                out[q] = float(v)
                out[f"{q} {self.level:.0%} CI"] = f"[{lo:.4g}, {hi:.4g}]"
        return out


# --------------------------------------------------------------- the chain
def _estimate(
    sizes: list[_Size], t_by_size, S_by_size, dim, w_reff, w_width, collapse, nu_fixed=None
):
    """Every estimate from one (original or resampled) set of configurations.

    ``t_by_size``: list of threshold arrays; ``S_by_size``: list of dicts
    name -> pooled S curve on that size's r grid (or None).
    """
    L = np.array([s.L for s in sizes])
    N = np.array([s.N for s in sizes])
    reff = np.array([_crossing(t) for t in t_by_size])
    rmean = np.array([_finite_mean(t) for t in t_by_size])
    width = np.array([_width(t) for t in t_by_size])
    out = {}
    _, slope = _wls_line(np.log(L), np.log(width), w_width)
    nu = -1.0 / slope if slope < 0 else np.nan
    if nu_fixed is not None:
        out["nu_width"] = nu
        nu = float(nu_fixed)
    out["nu"] = nu
    if np.isfinite(nu):
        x = L ** (-1.0 / nu)
        out["r_c"] = _wls_line(x, reff, w_reff)[0]
        out["r_c_mean"] = _wls_line(x, rmean, w_reff)[0]
    else:
        out["r_c"] = out["r_c_mean"] = np.nan
    out["r_c_fit3"], out["nu_fit3"] = _three_param(L, reff, 1.0 / np.sqrt(w_reff))
    rc = out["r_c"]
    S_rc = {}
    for name in ("S", "S_site"):
        vals = []
        for s, Sd in zip(sizes, S_by_size, strict=True):
            if Sd is None or name not in Sd or not np.isfinite(rc):
                vals.append(np.nan)
                continue
            assert s.r is not None  # S statistics come with their r grid (_size_from_frame)
            curve = Sd[name]
            ok = np.isfinite(curve) & (curve > 0)
            if ok.sum() < 2 or not (s.r[ok][0] <= rc <= s.r[ok][-1]):
                vals.append(np.nan)
                continue
            # S grows steeply near r_c: interpolate log S, not S.
            vals.append(math.exp(np.interp(rc, s.r[ok], np.log(curve[ok]))))
        S_rc[name] = np.array(vals)
    sorted_t = [np.sort(t[np.isfinite(t)]) for t in t_by_size]
    n_tot = [t.size for t in t_by_size]
    ranges = [_transition_range(t, n) for t, n in zip(sorted_t, n_tot, strict=True)]
    steps = [_p_steps(t, n) for t, n in zip(sorted_t, n_tot, strict=True)]
    if np.isfinite(rc) and np.isfinite(nu):
        out["collapse_quality"] = _collapse_quality(sorted_t, steps, ranges, N, dim, rc, nu)
    else:
        out["collapse_quality"] = np.nan
    if collapse:
        out["r_c_collapse"], out["nu_collapse"], _ = _best_collapse(
            sorted_t, steps, ranges, N, dim, rc, nu, nu_fixed
        )
    return out, dict(reff=reff, rmean=rmean, width=width, S_rc=S_rc)


_METHOD = {
    "r_c": "intercept of r_eff(L) (P = 1/2) against L^(-1/nu), nu from the width",
    "nu": "width of the transition (std of r*) ~ L^(-1/nu), log-log line",
    "nu_width": "width of the transition (std of r*) ~ L^(-1/nu), log-log line (not used: nu fixed)",
    "phi": "S(r_c) ~ N^phi, log-log line, S = sum s^2 n_s / sum s n_s",
    "phi_site": "S_site(r_c) ~ N^phi, log-log line, S_site = mean cluster size per seed",
    "r_c_mean": "intercept of the mean threshold against L^(-1/nu)",
    "r_c_fit3": "3-parameter fit r_eff(L) = r_c + a L^(-1/nu)",
    "nu_fit3": "3-parameter fit r_eff(L) = r_c + a L^(-1/nu)",
    "collapse_quality": "RMS spread between sizes of P at equal (r - r_c) N^(1/(d nu)), 0.1 <= P <= 0.9",
    "r_c_collapse": "r_c minimising the collapse spread",
    "nu_collapse": "nu minimising the collapse spread",
}


def finite_size_scaling(
    results_by_size,
    *,
    dim: int | None = None,
    n_particles: Mapping | None = None,
    nu: float | None = None,
    min_L: float | None = None,
    n_boot: int = 1000,
    level: float = 0.95,
    seed=0,
    collapse: bool = True,
    progress=None,
) -> ScalingResult:
    """Critical linearity and exponents from percolation at several sizes.

    Parameters
    ----------
    results_by_size : mapping or pandas.DataFrame
        ``L -> PercolationResult`` (at least 3 sizes), or a tidy frame with
        columns ``L``, ``config``, ``r_star`` (the configuration's exact
        threshold, ``-inf`` when it never spans), ``n_particles`` and
        ``dim``, one row per configuration; for ``phi`` also ``r`` and ``S``
        (and ``S_site``), one row per configuration and ``r``, where ``S``
        is either the configuration's value (then averaged over
        configurations) or given as the sums ``S_num = sum s^2 n_s`` and
        ``S_den = sum s n_s`` (then pooled, ``S = sum S_num / sum S_den``).
    dim : int, optional
        Dimension ``d`` (taken from the results when omitted).
    n_particles : mapping, optional
        ``L -> N`` particles per configuration (taken from the results when
        omitted).
    nu : float, optional
        Fix the exponent instead of estimating it from the widths: ``r_c``
        (and ``r_c_mean``, the collapse abscissa, ``phi`` at that ``r_c``)
        then use ``L^(-1/nu)`` with this ``nu``, ``r_c_collapse`` minimises
        the collapse spread over ``r_c`` alone, and the width estimate is
        still reported, as ``nu_width`` (e.g. ``nu=4/3``, random percolation
        in 2-D).
    min_L : float, optional
        Leave out the sizes ``L < min_L`` (at least 3 must remain), to limit
        corrections to scaling. ``.min_L_table`` shows how the estimates move
        as the smallest sizes are dropped one by one.
    n_boot : int
        Bootstrap replicates: configurations of each size are resampled with
        replacement and every estimate recomputed.
    level : float
        Confidence level of the intervals (the paper uses 95 %).
    seed : int
        Seed of the bootstrap.
    collapse : bool
        Also find the ``(r_c, nu)`` that minimise the collapse spread (one
        Nelder-Mead minimisation per replicate).
    progress : bool or None
        Progress bar over the replicates.

    Returns
    -------
    ScalingResult
        ``.estimates`` (the table), ``.sizes`` (per-size effective
        thresholds, widths, ``S(r_c)``), ``.collapse`` (plot data),
        ``.replicates``, ``.min_L_table`` (``r_c`` and ``nu`` for each
        smallest size kept; :meth:`ScalingResult.by_min_L`).

    Notes
    -----
    ``r_c^eff(L)`` interpolates the exact ``P_L(r)`` linearly through the
    mid-heights of its steps, which makes it the median of the
    per-configuration thresholds. ``nu`` comes from the width
    ``Delta(L) = std(r*) ~ L^(-1/nu)`` (Rintoul & Torquato), ``r_c`` from
    the straight line ``r_c^eff(L) = r_c + a L^(-1/nu)`` at that ``nu``;
    ``r_c_fit3`` / ``nu_fit3`` fit all three of ``r_c, a, nu`` to the
    effective thresholds at once (the paper's eq. S11) and are less stable
    with few sizes. Straight-line fits weight each size by the inverse
    bootstrap variance of its ordinate. ``phi`` refers to the paper's
    ``S = sum s^2 n_s / sum s n_s`` over non-spanning sampled clusters,
    ``phi_site`` to the per-seed mean ``S_site``; ``N`` is the number of
    particles.
    """
    if not (0 < level < 1):
        raise ParameterError(
            f"The 'level' parameter of finite_size_scaling must be in (0, 1). Got {level!r} instead."
        )
    if int(n_boot) < 10:
        raise ParameterError(
            f"The 'n_boot' parameter of finite_size_scaling must be >= 10. Got {n_boot!r} instead."
        )
    from .._args import check_progress, check_seed
    from .._progress import progress_bar

    seed = check_seed(seed, "finite_size_scaling")
    progress = check_progress(progress, "finite_size_scaling")
    if nu is not None:
        if (
            isinstance(nu, bool)
            or not isinstance(nu, (int, float, np.integer, np.floating))
            or not (math.isfinite(float(nu)) and float(nu) > 0)
        ):
            raise ParameterError(
                f"The 'nu' parameter of finite_size_scaling must be None or a number > 0. "
                f"Got {nu!r} instead."
            )
        nu = float(nu)
    sizes = _collect(results_by_size, dim, n_particles)
    if min_L is not None:
        kept = [s for s in sizes if s.L >= float(min_L)]
        if len(kept) < 3:
            raise ParameterError(
                f"The 'min_L' parameter of finite_size_scaling must keep at least 3 system sizes. "
                f"Got {min_L!r} instead (sizes {[s.L for s in sizes]})."
            )
        sizes = kept
    dim = sizes[0].dim
    rng = np.random.default_rng(seed)
    n_boot = int(n_boot)

    def pooled(s, counts=None):
        if s.S is None:
            return None
        out = {}
        for name, (num, den) in s.S.items():
            if counts is None:
                out[name] = _pooled(num.sum(0), den.sum(0))
            else:
                out[name] = _pooled(counts @ num, counts @ den)
        return out

    # Bootstrap resamples, drawn once: thresholds per replicate and the
    # resampling counts that pool S the same way.
    boot_t, boot_S = [], []
    for s in sizes:
        idx = rng.integers(0, s.n, size=(n_boot, s.n))
        boot_t.append(s.thresholds[idx])
        if s.S is not None:
            counts = np.zeros((n_boot, s.n))
            np.add.at(counts, (np.repeat(np.arange(n_boot), s.n), idx.ravel()), 1.0)
            boot_S.append(pooled(s, counts))
        else:
            boot_S.append(None)

    # Weights of the straight-line fits: inverse bootstrap variances.
    def inv_var(a):
        v = np.nanvar(a, axis=1, ddof=1)
        v = np.where(v > 0, v, np.nanmin(v[v > 0]) if np.any(v > 0) else 1.0)
        return 1.0 / v

    reff_b = np.array([_crossing(t, axis=1) for t in boot_t])
    width_b = np.array([_width(t, axis=1) for t in boot_t])
    rmean_b = np.array([_finite_mean(t, axis=1) for t in boot_t])
    w_reff = inv_var(reff_b)
    w_width = inv_var(np.log(width_b))
    S0 = [pooled(s) for s in sizes]
    est, per = _estimate(
        sizes, [s.thresholds for s in sizes], S0, dim, w_reff, w_width, collapse, nu
    )

    reps = []
    for b in progress_bar(
        range(n_boot), progress=progress, total=n_boot, desc="bootstrap", unit="rep"
    ):
        Sb = [None if d is None else {k: v[b] for k, v in d.items()} for d in boot_S]
        e, p = _estimate(sizes, [t[b] for t in boot_t], Sb, dim, w_reff, w_width, collapse, nu)
        e["_S_rc"] = p["S_rc"]
        reps.append(e)
    # phi: log-log line of S(r_c) against N, each size weighted by the
    # inverse bootstrap variance of its log S(r_c).
    Nv = np.array([s.N for s in sizes])
    phi_w = {}
    for name, key in (("S", "phi"), ("S_site", "phi_site")):
        ls = np.log(np.array([r["_S_rc"][name] for r in reps]))
        ls = np.where(np.isfinite(ls), ls, np.nan)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: no S at that size
            v = np.nanvar(ls, axis=0, ddof=1)
        good = np.isfinite(v) & (v > 0)
        w = np.where(good, 1.0 / np.where(good, v, 1.0), 0.0)
        phi_w[name] = w

        def phi_of(vals, w=w):
            g = np.isfinite(vals) & (w > 0)
            return _wls_line(np.log(Nv[g]), np.log(vals[g]), w[g])[1] if g.sum() >= 2 else np.nan

        est[key] = phi_of(per["S_rc"][name])
        for r in reps:
            r[key] = phi_of(r["_S_rc"][name])
    for r in reps:
        r.pop("_S_rc")
    rep = pd.DataFrame(reps)

    # Regression intervals for the straight-line estimates.
    L = np.array([s.L for s in sizes])
    N = np.array([s.N for s in sizes])
    reg = {}
    width = per["width"]
    _, (sl_lo, sl_hi) = _wls_ci(np.log(L), np.log(width), w_width, level)
    reg["nu_width" if nu is not None else "nu"] = (
        tuple(sorted((-1 / sl_lo, -1 / sl_hi))) if sl_hi < 0 else (np.nan, np.nan)
    )
    if np.isfinite(est["nu"]):
        reg["r_c"] = _wls_ci(L ** (-1 / est["nu"]), per["reff"], w_reff, level)[0]
    if np.isfinite(per["S_rc"]["S"]).sum() >= 3:
        g = np.isfinite(per["S_rc"]["S"])
        reg["phi"] = _wls_ci(np.log(N[g]), np.log(per["S_rc"]["S"][g]), phi_w["S"][g], level)[1]

    a = (1 - level) / 2
    rows = []
    methods = dict(_METHOD)
    if nu is not None:
        methods["nu"] = f"fixed by the caller (nu={nu:g})"
        methods["r_c"] = "intercept of r_eff(L) (P = 1/2) against L^(-1/nu), nu fixed"
        methods["r_c_collapse"] = "r_c minimising the collapse spread, nu fixed"
        methods["nu_collapse"] = "fixed by the caller"
    for q in (
        "r_c",
        "nu",
        "nu_width",
        "phi",
        "phi_site",
        "r_c_mean",
        "r_c_fit3",
        "nu_fit3",
        "r_c_collapse",
        "nu_collapse",
        "collapse_quality",
    ):
        if q not in est:
            continue
        # Undefined estimates (e.g. phi when r_c falls outside the r grid of
        # the sampled statistics) keep their row, as NaN.
        v = rep[q].to_numpy(dtype=np.float64)
        ok = np.isfinite(v)
        lo, hi = np.quantile(v[ok], [a, 1 - a]) if ok.sum() >= 2 else (np.nan, np.nan)
        rl, rh = reg.get(q, (np.nan, np.nan))
        rows.append(
            {
                "quantity": q,
                "value": float(est[q]),
                "se": float(np.std(v[ok], ddof=1)) if ok.sum() > 1 else np.nan,
                "ci_low": float(lo),
                "ci_high": float(hi),
                "reg_low": float(rl),
                "reg_high": float(rh),
                "n_boot_ok": int(ok.sum()),
                "method": methods[q],
            }
        )
    estimates = pd.DataFrame(rows)

    size_rows = []
    for k, s in enumerate(sizes):
        size_rows.append(
            {
                "L": s.L,
                "N": s.N,
                "n_configs": s.n,
                "n_no_span": int((~np.isfinite(s.thresholds)).sum()),
                "r_eff": per["reff"][k],
                "r_eff_se": float(np.nanstd(reff_b[k], ddof=1)),
                "r_mean": per["rmean"][k],
                "r_mean_se": float(np.nanstd(rmean_b[k], ddof=1)),
                "width": per["width"][k],
                "width_se": float(np.nanstd(width_b[k], ddof=1)),
                "S_rc": per["S_rc"]["S"][k],
                "S_site_rc": per["S_rc"]["S_site"][k],
            }
        )
    sizes_df = pd.DataFrame(size_rows)
    collapse_df = _collapse_frame(sizes, S0, est, dim)
    min_L_table = _min_L_table(sizes, per, reff_b, width_b, w_reff, w_width, nu, level)
    params = {
        "dim": dim,
        "n_boot": n_boot,
        "level": level,
        "seed": seed,
        "collapse": collapse,
        "nu": nu,
        "min_L": min_L,
    }
    return ScalingResult(
        estimates, sizes_df, collapse_df, rep, level, dim, params, min_L_table=min_L_table
    )


def _min_L_table(sizes, per, reff_b, width_b, w_reff, w_width, nu_fixed, level) -> pd.DataFrame:
    """``r_c`` and ``nu`` (straight-line estimators) for each smallest size kept, at least 3 sizes.

    The same bootstrap replicates as the main estimates, restricted to the
    sizes ``L >= min_L``; ``nu`` is the width exponent of those sizes, or
    the fixed one.
    """
    L = np.array([s.L for s in sizes])
    a = (1 - level) / 2
    rows = []

    def interval(v):
        ok = np.isfinite(v)
        if ok.sum() < 2:
            return np.nan, np.nan, np.nan
        lo, hi = np.quantile(v[ok], [a, 1 - a])
        return float(np.std(v[ok], ddof=1)), float(lo), float(hi)

    for k in range(L.size - 2):
        sl = slice(k, None)
        Lk = L[sl]

        def fit(reff, width, Lk=Lk, sl=sl):
            # Replicates on the leading axis: reff, width (..., n_sizes).
            _, slope = _wls_line(np.log(Lk), np.log(width), w_width[sl])
            nu_w = np.where(slope < 0, -1.0 / np.where(slope < 0, slope, -1.0), np.nan)
            nu_u = np.full_like(nu_w, nu_fixed) if nu_fixed is not None else nu_w
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                x = Lk ** (-1.0 / nu_u[..., None])
                rc = _wls_line(x, reff, w_reff[sl])[0]
            return nu_w, rc

        nu_w, rc = fit(per["reff"][sl][None, :], per["width"][sl][None, :])
        nu_wb, rc_b = fit(reff_b[sl].T, width_b[sl].T)
        se, lo, hi = interval(rc_b)
        _, nlo, nhi = interval(nu_wb)
        rows.append(
            {
                "min_L": float(Lk[0]),
                "n_sizes": int(Lk.size),
                "nu": float(nu_fixed if nu_fixed is not None else nu_w[0]),
                "nu_fixed": nu_fixed is not None,
                "nu_width": float(nu_w[0]),
                "nu_width_low": nlo,
                "nu_width_high": nhi,
                "r_c": float(rc[0]),
                "r_c_se": se,
                "r_c_low": lo,
                "r_c_high": hi,
            }
        )
    return pd.DataFrame(rows)


def _collapse_frame(sizes, S0, est, dim) -> pd.DataFrame:
    rc, nu, phi = est.get("r_c", np.nan), est.get("nu", np.nan), est.get("phi", np.nan)
    parts = []
    for s, Sd in zip(sizes, S0, strict=True):
        t = np.sort(s.thresholds[np.isfinite(s.thresholds)])
        r = t if s.r is None else np.union1d(t, s.r)
        P = (s.thresholds[None, :] >= r[:, None]).mean(axis=1)
        S = np.full(r.size, np.nan)
        if Sd is not None and "S" in Sd:
            at = np.searchsorted(r, s.r)
            S[at] = Sd["S"]
        scale = s.N ** (1.0 / (dim * nu)) if np.isfinite(nu) and nu > 0 else np.nan
        parts.append(
            pd.DataFrame(
                {
                    "L": s.L,
                    "N": s.N,
                    "r": r,
                    "P": P,
                    "x": (r - rc) * scale,
                    "S": S,
                    "y": S * s.N ** (-phi) if np.isfinite(phi) else np.nan,
                }
            )
        )
    return pd.concat(parts, ignore_index=True)
