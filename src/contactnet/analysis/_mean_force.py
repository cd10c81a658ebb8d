"""The mean cluster force F̄n(r) and r_c from its peak (docs/definitions.md §8, §11; paper Fig. 3b, S2.1).

``mean_force``
    F̄n(r) for random and strong seeds (per-cluster, pooled or union
    average), its force-shuffled null band from the same cluster
    memberships, and the estimate of r_c at the first significant peak of
    the random-seed curve, with a bootstrap interval over configurations.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from .._args import bad, check_count, check_r_grid
from ..errors import DataError
from ._common import (
    check_seed_args,
    frame_rng,
    require_forces,
)
from ._ensemble import Skip, run_ensemble
from ._forces import (
    _band,
    _check_null,
    _seeds_param,
)
from ._result import Result

__all__ = [
    "MeanForce",
    "bootstrap_peak",
    "mean_force",
    "peak_estimate",
    "smoothed_maximum",
]


class MeanForce(Result):
    """Result of :func:`mean_force`: F̄n(r), its force-shuffled null band and the r_c estimate.

    Attributes
    ----------
    curve : pandas.DataFrame
        The :meth:`to_frame` table.
    average : str
        ``"cluster"`` (each cluster's own mean fn, averaged over the sampled
        clusters: the paper's "average cluster force"), ``"pooled"`` or
        ``"union"`` (docs/definitions.md §8).
    r_c : float
        The peak of the random-seed (seeds asked for) curve that stands out
        of its noise, within the r where clusters are large, and above the
        force-shuffled null (docs/definitions.md §11); NaN otherwise, with
        the reason in :attr:`r_c_reason`.
    r_c_reason : str
        Why :attr:`r_c` is what it is (``"peak above the force-shuffled null"``, ...).
    r_c_interval : tuple of float
        2.5 % and 97.5 % quantiles of the peak over bootstrap resamples of
        the configurations (NaN when r_c is NaN or with fewer than 2
        configurations).
    r_c_boot : ndarray
        The bootstrap estimates (NaN where a resample has no peak).
    peak : dict
        ``height`` (smoothed F̄n/<fn> at the peak), ``prominence``,
        ``noise`` (its standard error), ``null_hi`` (the 97.5 % null
        quantile there), ``window`` (the r range searched).
    r_max_strong : float
        r of the maximum of the smoothed strong-seed curve. Not an r_c
        estimate: that curve rises sharply up to r_c and then keeps rising
        (linearly) above it (paper Fig. 3b).
    fn_all : float
        Pooled ``<fn>`` of all network contacts (force units).
    null_curves : pandas.DataFrame
        One row per shuffle and r: ``shuffle`` (the ``seed`` of
        :func:`shuffle_forces`), ``r``, ``fn_mean_scaled``,
        ``fn_mean_strong_scaled``; empty with ``null=0``.
    percolation : PercolationResult
        The percolation statistics of the same sweeps (all three averages
        for both seed choices are in its ``to_frame()``).
    """

    title = "Mean cluster force F̄n(r)"

    def __init__(
        self,
        curve: pd.DataFrame,
        r_c: float,
        r_max_strong: float,
        fn_all: float,
        perc,
        params: dict | None = None,
        *,
        average: str = "cluster",
        r_c_reason: str = "",
        r_c_interval=(float("nan"), float("nan")),
        r_c_boot=None,
        peak=None,
        null_curves=None,
    ):
        super().__init__(params)
        self.curve = curve
        self.r_c = r_c
        self.r_max_strong = r_max_strong
        self.fn_all = fn_all
        self.percolation = perc
        self.average = average
        self.r_c_reason = r_c_reason
        self.r_c_interval = tuple(float(v) for v in r_c_interval)
        self.r_c_boot = np.zeros(0) if r_c_boot is None else np.asarray(r_c_boot)
        self.peak = dict(peak or {})
        self.null_curves = pd.DataFrame() if null_curves is None else null_curves

    def to_frame(self) -> pd.DataFrame:
        """One row per r: ``r``, ``fn_mean`` / ``fn_mean_err`` (the seeds asked for) and
        ``fn_mean_strong`` / ``fn_mean_strong_err`` (strong seeds, ``fn >= <fn>``) in
        force units, averaged as :attr:`average` says, each also over ``fn_all``
        (``*_scaled``, dimensionless); the smoothed curves ``fn_smooth`` /
        ``fn_smooth_strong``; ``Rg``, ``N``, ``P`` from :attr:`percolation` and
        ``in_window`` (the r searched for the peak); with ``null=K`` the null
        band of the scaled curves, ``null_mean``, ``null_lo``, ``null_hi``
        (mean, 2.5 % and 97.5 % quantiles over the K shuffles) and
        ``null_strong_mean``, ``null_strong_lo``, ``null_strong_hi``. Like
        ``PercolationResult.to_frame()``, the two seed choices are two
        variables measured at each r."""
        return self.curve.copy()

    def summary(self) -> dict:
        lo, hi = self.r_c_interval
        return {
            "average": self.average,
            "r_c": float(self.r_c),
            "r_c lo": lo,
            "r_c hi": hi,
            "r_c reason": self.r_c_reason,
            "peak": float(self.peak.get("height", float("nan"))),
            "r_max_strong": float(self.r_max_strong),
            "fn_all": float(self.fn_all),
            "shuffles": int(self.params.get("null", 0)),
            "r values": len(self.curve),
        }

    def plot(self, ax=None, *, rg: bool = True):
        """F̄n(r)/<fn> for both seed choices with r_c (:func:`contactnet.plot.mean_force`)."""
        from ..plot import mean_force

        return mean_force(self, ax=ax, rg=rg)


def smoothed_maximum(r, y, *, window: int = 5) -> tuple[float, np.ndarray]:
    """The r of the maximum of a smoothed curve, and the smoothed curve.

    Smoothing: Savitzky-Golay (local quadratic least squares over ``window``
    points, odd, shrunk to the data length); the maximum is refined by the
    vertex of the parabola through the largest smoothed point and its two
    neighbours (kept between them). NaN points are dropped first.

    Returns ``(nan, smooth)`` when fewer than 3 finite points exist.
    """
    from scipy.signal import savgol_filter

    r = np.asarray(r, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    smooth = np.full(y.shape, np.nan)
    ok = np.isfinite(y) & np.isfinite(r)
    rr, yy = r[ok], y[ok]
    if rr.size < 3:
        return float("nan"), smooth
    order = np.argsort(rr)
    rr, yy = rr[order], yy[order]
    w = min(int(window) | 1, rr.size if rr.size % 2 else rr.size - 1)
    ys = savgol_filter(yy, w, 2, mode="interp") if w >= 3 else yy.copy()
    back = np.empty_like(ys)
    back[order] = ys
    smooth[ok] = back
    k = int(np.argmax(ys))
    if 0 < k < rr.size - 1:
        x0, x1, x2 = rr[k - 1 : k + 2]
        y0, y1, y2 = ys[k - 1 : k + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        B = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / den
        if A < 0:
            return float(np.clip(-B / (2 * A), x0, x2)), smooth
    return float(rr[k]), smooth


def _mean_force_frame(
    index, snap, *, r, seeds, seed_fraction, seed, axis, average, null, null_seed, n_threads=1
) -> dict | Skip:
    """One frame: the percolation sums of both sweeps, ``<fn>`` sums, and the null sums of ``null`` shuffles."""
    from ._null import network_permutation
    from ._percolation import config_frame

    got = config_frame(
        index,
        snap,
        r=r,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        strong=True,
        n_threads=n_threads,
    )  # accumulated sums; the strong curve is always drawn
    if isinstance(got, Skip):
        return got
    fn = require_forces(snap, "mean_force")
    net, sw, out = got
    fn_net = fn[net.contact_rows]
    out["fn_total"], out["fn_n"] = float(fn_net.sum()), int(fn_net.size)
    J, K, m = int(null), r.size, fn_net.size
    out["null"] = out["null_strong"] = (np.zeros((J, K)), np.zeros((J, K), np.int64))
    if J == 0 or m == 0:
        return out
    fnp = np.empty((J, m))
    for j in range(J):
        _rows, perm = network_permutation(snap, frame_rng(null_seed + j, index))
        fnp[j] = fn_net[
            perm
        ]  # rows == net.contact_rows: the forces shuffle_forces(seed=null_seed + j) gives
    # strong seeds of each shuffled frame, chosen as LinearityNetwork.seed_rows("strong") would
    strong_mask = np.stack([fnp[j] >= np.nanmean(fnp[j]) for j in range(J)])  # (J, m)
    pos = np.searchsorted(net.contact_rows, sw.seed_rows)
    if isinstance(seeds, str) and seeds == "strong":
        main_pos, main_use = np.flatnonzero(strong_mask.any(axis=0)), None
    else:
        main_pos, main_use = pos, np.ones((pos.size, J), bool)
    spos = np.flatnonzero(strong_mask.any(axis=0))
    sums_strong = net.force_sums(
        r, net.contact_rows[spos], fnp, use=strong_mask[:, spos].T, n_threads=n_threads
    )[average]
    if main_use is None:
        out["null"] = out["null_strong"] = sums_strong
    else:
        out["null"] = net.force_sums(
            r, net.contact_rows[main_pos], fnp, use=main_use, n_threads=n_threads
        )[average]
        out["null_strong"] = sums_strong
    return out


#: Defaults of the r_c estimator (docs/definitions.md §11).
RC_EXTENT = 0.5  # clusters are "large" where R_g >= RC_EXTENT * max R_g
RC_Z = 2.0  # a peak stands out of the noise when its prominence is >= RC_Z standard errors


def peak_estimate(
    r, y, y_err, rg, *, window: int = 5, extent: float = RC_EXTENT, z: float = RC_Z, null_hi=None
) -> tuple[float, str, dict]:
    """The r_c estimate from a random-seed F̄n(r)/<fn> curve (docs/definitions.md §11).

    1. Smooth ``y`` (Savitzky-Golay, quadratic, ``window`` points).
    2. The window: the contiguous r around the maximum of ``rg`` (the mean
       R_g of the non-spanning clusters) where ``rg >= extent * max rg`` —
       clusters there are large (the paper's rise of F̄n above r_c, where
       R_g drops, is left out).
    3. The first (smallest r) local maximum of the smoothed curve inside the
       window whose prominence (its height above the higher of the lowest
       smoothed points on either side, within the window and its two
       neighbours) is at least ``z`` times the standard error ``y_err``
       there (any prominence > 0 when the error is unknown); its r is
       refined by the vertex of the parabola through it and its neighbours.
    4. With ``null_hi`` (the 97.5 % quantile of the force-shuffled curves),
       the smoothed peak must lie above it.

    Returns ``(r_c, reason, info)``; ``r_c`` is NaN when a step fails, and
    ``reason`` says which.
    """
    r = np.asarray(r, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    err = np.asarray(y_err, dtype=np.float64)
    rg = np.asarray(rg, dtype=np.float64)
    info = {
        "height": float("nan"),
        "prominence": float("nan"),
        "noise": float("nan"),
        "null_hi": float("nan"),
        "window": (float("nan"), float("nan")),
    }
    _, ys = smoothed_maximum(r, y, window=window)
    good = np.isfinite(rg) & (rg > 0)
    if not np.isfinite(ys).any():
        return (
            float("nan"),
            "F̄n/<Fn> is undefined at every r (no sampled cluster, or every normal force is zero)",
            info,
        )
    if not good.any():
        return float("nan"), "no non-spanning clusters (R_g undefined at every r)", info
    top = int(np.nanargmax(np.where(good, rg, -np.inf)))
    big = good & (rg >= extent * rg[top])
    lo = hi = top
    while lo > 0 and big[lo - 1]:
        lo -= 1
    while hi < r.size - 1 and big[hi + 1]:
        hi += 1
    info["window"] = (float(r[lo]), float(r[hi]))
    a, b = max(lo - 1, 0), min(hi + 1, r.size - 1)
    cands = []
    for k in range(max(lo, 1), min(hi, r.size - 2) + 1):
        if not (np.isfinite(ys[k - 1]) and np.isfinite(ys[k]) and np.isfinite(ys[k + 1])):
            continue
        if ys[k] >= ys[k - 1] and ys[k] > ys[k + 1]:
            base = max(np.nanmin(ys[a : k + 1]), np.nanmin(ys[k : b + 1]))
            cands.append((k, float(ys[k] - base)))
    if not cands:
        return (
            float("nan"),
            f"no local maximum of the smoothed F̄n(r) where clusters are large "
            f"(R_g >= {extent:g} max R_g, r in [{r[lo]:.3g}, {r[hi]:.3g}])",
            info,
        )
    chosen = None
    for k, prom in cands:
        noise = float(err[k]) if np.isfinite(err[k]) else 0.0
        if prom >= z * noise and prom > 0:
            chosen = (k, prom, noise)
            break
    if chosen is None:
        k, prom = max(cands, key=lambda c: c[1])
        info.update(height=float(ys[k]), prominence=prom, noise=float(err[k]))
        return (
            float("nan"),
            f"no local maximum stands out of the noise (largest prominence {prom:.3g} "
            f"< {z:g} standard errors, {z * err[k]:.3g})",
            info,
        )
    k, prom, noise = chosen
    info.update(height=float(ys[k]), prominence=prom, noise=noise)
    x0, x1, x2 = r[k - 1 : k + 2]
    y0, y1, y2 = ys[k - 1 : k + 2]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    B = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / den
    rc = float(np.clip(-B / (2 * A), x0, x2)) if A < 0 else float(x1)
    if null_hi is None:
        return rc, "peak not tested against the force-shuffled null (null=0)", info
    nh = float(np.asarray(null_hi, dtype=np.float64)[k])
    info["null_hi"] = nh
    if not ys[k] > nh:
        return (
            float("nan"),
            f"the peak (F̄n/<fn> = {ys[k]:.4g} at r = {r[k]:.3g}) does not stand above the "
            f"force-shuffled null (97.5 % quantile {nh:.4g})",
            info,
        )
    return rc, "peak above the force-shuffled null", info


def _pooled_curve(num, den, fn_tot, fn_n):
    from ._percolation import _ratio

    y, e = _ratio(num, den)
    fa = fn_tot.sum() / fn_n.sum()
    return y / fa, e / fa


def bootstrap_peak(
    num,
    den,
    fn_tot,
    fn_n,
    rg_sum,
    rg_n,
    r,
    *,
    n_boot: int,
    seed,
    window: int = 5,
    extent: float = RC_EXTENT,
    z: float = RC_Z,
) -> np.ndarray:
    """:func:`peak_estimate` (without the null test) on ``n_boot`` resamples of the configurations.

    ``num``, ``den`` (n_configs, K): the per-configuration sums of the
    random-seed F̄n; ``fn_tot``, ``fn_n`` (n_configs,): each configuration's
    sum and number of network forces; ``rg_sum``, ``rg_n``: its sums of R_g
    over the non-spanning clusters and their number. Configurations are
    drawn with replacement by ``numpy.random.default_rng(SeedSequence([seed, n_configs]))``.
    """
    from ._percolation import _ratio

    n = num.shape[0]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(n)]))
    out = np.full(int(n_boot), np.nan)
    for b in range(int(n_boot)):
        k = rng.integers(0, n, n)
        y, e = _pooled_curve(num[k], den[k], fn_tot[k], fn_n[k])
        rg = _ratio(rg_sum[k], rg_n[k])[0]
        out[b] = peak_estimate(r, y, e, rg, window=window, extent=extent, z=z)[0]
    return out


def _null_band(num, den, fn_all):
    """Per shuffle j the pooled null curve over fn_all, and its mean, 2.5 % and 97.5 % quantiles per r."""
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = den.sum(axis=0)
        curves = (
            np.where(sd > 0, num.sum(axis=0) / np.where(sd > 0, sd, 1), np.nan) / fn_all
        )  # (J, K)
    return (curves, *_band(curves, 0))


def _mean_force_result(
    results,
    *,
    rs,
    seeds,
    seed_fraction,
    seed,
    axis,
    window,
    average,
    null,
    null_seed,
    n_boot,
    extent,
) -> MeanForce:
    from ._percolation import mean_column, percolation_result

    fn_tot = np.array([res["fn_total"] for res in results])
    fn_n = np.array([res["fn_n"] for res in results], dtype=np.float64)
    if fn_n.sum() == 0:
        raise DataError("mean_force got no configurations with network contacts.")
    fn_all = float(fn_tot.sum() / fn_n.sum())
    pparams = {
        "r": rs,
        "seeds": _seeds_param(seeds),
        "seed_fraction": seed_fraction,
        "seed": seed,
        "axis": axis,
        "strong": True,
    }
    perc = percolation_result(results, rs, pparams)
    t = perc.to_frame()
    out = pd.DataFrame({"r": t["r"].to_numpy()})
    for tag in ("", "_strong"):
        src = mean_column(tag, average)
        out[f"fn_mean{tag}"] = t[src].to_numpy()
        out[f"fn_mean{tag}_err"] = t[f"{src}_err"].to_numpy()
        out[f"fn_mean{tag}_scaled"] = out[f"fn_mean{tag}"] / fn_all
    _, sm = smoothed_maximum(out["r"], out["fn_mean"], window=window)
    rs_, sm2 = smoothed_maximum(out["r"], out["fn_mean_strong"], window=window)
    out["fn_smooth"] = sm
    out["fn_smooth_strong"] = sm2
    for col in ("Rg", "N", "P"):
        out[col] = t[col].to_numpy()
    null_hi, nulls = None, None
    if null:
        rows = []
        for tag, key in (("", "null"), ("_strong", "null_strong")):
            num = np.stack([res[key][0] for res in results])  # (n_configs, J, K)
            den = np.stack([res[key][1] for res in results])
            curves, mean, lo, hi = _null_band(num, den, fn_all)
            out[f"null{tag}_mean"], out[f"null{tag}_lo"], out[f"null{tag}_hi"] = mean, lo, hi
            rows.append(curves)
            if tag == "":
                null_hi = hi
        J = rows[0].shape[0]
        nulls = pd.DataFrame(
            {
                "shuffle": np.repeat(null_seed + np.arange(J), rs.size),
                "r": np.tile(rs, J),
                "fn_mean_scaled": rows[0].ravel(),
                "fn_mean_strong_scaled": rows[1].ravel(),
            }
        )
    rc, reason, peak = peak_estimate(
        out["r"],
        out["fn_mean_scaled"],
        out["fn_mean_err"] / fn_all,
        out["Rg"],
        window=window,
        extent=extent,
        null_hi=null_hi,
    )
    w0, w1 = peak["window"]
    out["in_window"] = (out["r"] >= w0) & (out["r"] <= w1)
    pc = perc.per_config
    n, K = perc.n_configs, rs.size

    def mat(col):
        return pc[col].to_numpy(dtype=np.float64).reshape(n, K)

    boot = np.zeros(0)
    interval = (float("nan"), float("nan"))
    if n_boot and n >= 2 and np.isfinite(rc):
        boot = bootstrap_peak(
            mat(f"fn_{average}_sum"),
            mat(f"fn_{average}_count"),
            fn_tot,
            fn_n,
            mat("sum_rg"),
            mat("n_clusters"),
            rs,
            n_boot=n_boot,
            seed=seed,
            window=window,
            extent=extent,
        )
        ok = boot[np.isfinite(boot)]
        if ok.size >= 2:
            interval = (float(np.percentile(ok, 2.5)), float(np.percentile(ok, 97.5)))
    params = {
        "r": f"{rs.size} in [{rs.min():g}, {rs.max():g}]",
        "seeds": _seeds_param(seeds),
        "seed_fraction": seed_fraction,
        "seed": seed,
        "axis": axis,
        "window": window,
        "average": average,
        "null": int(null),
        "null_seed": null_seed,
        "n_boot": int(n_boot),
        "extent": extent,
    }
    return MeanForce(
        out,
        rc,
        rs_,
        fn_all,
        perc,
        params,
        average=average,
        r_c_reason=reason,
        r_c_interval=interval,
        r_c_boot=boot,
        peak=peak,
        null_curves=nulls,
    )


def mean_force(
    data,
    r=None,
    *,
    seeds="random",
    seed_fraction=0.1,
    seed=0,
    axis=None,
    average: str = "cluster",
    null: int = 20,
    null_seed: int = 0,
    n_boot: int = 200,
    extent: float = RC_EXTENT,
    window: int = 5,
    progress=None,
    n_jobs=None,
    client=None,
    n_threads=None,
) -> MeanForce:
    """Mean cluster force F̄n(r), its force-shuffled null band, and r_c from its peak.

    ``F̄n(r)`` (docs/definitions.md §8, docs/forces.md "Mean force and
    r_c"), by ``average``:

    * ``"cluster"`` (default, the paper's "average cluster force", Fig. 3b,
      S2.1): for each sampled cluster at r, the mean ``fn`` over its own
      contacts; averaged over the clusters of every configuration (each
      seed's cluster once, spanning clusters included), pooled as
      ``Σ cluster means / Σ clusters``;
    * ``"pooled"``: ``Σ fn over the clusters / Σ their sizes`` (a size-weighted mean);
    * ``"union"``: the mean ``fn`` over the distinct contacts of the union
      of the clusters (what earlier versions computed).

    It is computed for the seeds asked for and for the strong seeds
    (``fn >= <fn>``). With ``null=K``, the same for K force-shuffled copies
    (:func:`shuffle_forces` with ``seed = null_seed .. null_seed + K - 1``),
    from the same cluster memberships (clusters depend on geometry only; the
    strong seeds are those of each shuffled frame): the band of the scaled
    curves. ``r_c`` is the peak of the random-seed curve where clusters are
    large, standing out of its noise and above the null band
    (docs/definitions.md §11; NaN with :attr:`MeanForce.r_c_reason`
    otherwise), with a bootstrap interval over configurations.

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
    r : array_like, optional
        Linearities in [0, 1]; default ``0.02, 0.04, ..., 0.98``.
    seeds : str or array_like
        Seeds of the main curve (``LinearityNetwork.seed_rows`` options);
        the strong-seed curve is always computed too.
    seed_fraction, seed, axis, progress, n_jobs, client, n_threads
        As in :func:`percolation` (configuration ``k`` draws its seeds from
        ``numpy.random.SeedSequence([seed, k])``; ``n_threads`` threads share
        the seeds of each configuration, in the sweeps and in the null's
        :meth:`LinearityNetwork.force_sums`, with the same numbers bit for
        bit; with one configuration, ``n_jobs`` means threads).
    average : {"cluster", "pooled", "union"}
        Which mean cluster force (above).
    null : int
        Force-shuffled copies for the null band and the r_c test (0: none;
        r_c is then not tested against the null).
    null_seed : int
        Shuffle ``j`` is ``shuffle_forces(data, seed=null_seed + j)``.
    n_boot : int
        Bootstrap resamples of the configurations for ``r_c_interval`` (0: none).
    extent : float
        Clusters are large where R_g >= ``extent`` x its maximum: the r
        range searched for the peak.
    window : int
        Savitzky-Golay window (points) of the smoothing.

    Returns
    -------
    MeanForce
        ``.to_frame()`` (one row per r), ``.r_c``, ``.r_c_reason``,
        ``.r_c_interval``, ``.null_curves``, ``.percolation``.

    Notes
    -----
    One pass over the configurations. The null costs one bucket search per
    seed that is random or strong in some shuffle (nearly every contact, for
    the strong seeds) without the giant-component sharing of
    ``LinearityNetwork.sweep``, plus a sum over each cluster per shuffle;
    ``benchmarks/bench_null.py`` compares it with explicit shuffled runs.

    Examples
    --------
    >>> import contactnet as cn
    >>> mf = cn.mean_force(cn.datasets.load("dem-isotropic-2d"), null=5, n_boot=20)
    >>> mf.average, round(mf.peak["height"], 2) > 1.0
    ('cluster', True)
    >>> cn.mean_force(cn.shuffle_forces(cn.datasets.load("dem-isotropic-2d")), null=5).r_c
    nan
    """
    who = "mean_force"
    rs = check_r_grid(r, who, default=np.round(np.arange(1, 50) * 0.02, 10))
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed)
    if average not in ("cluster", "pooled", "union"):
        raise bad("average", who, "'cluster', 'pooled' or 'union'", average)
    null, null_seed = _check_null(who, null, null_seed)
    n_boot = check_count(n_boot, who, "n_boot")
    if not (isinstance(extent, int | float) and 0 < extent < 1):
        raise bad("extent", who, "a number in (0, 1)", extent)
    from ._percolation import workers

    n_jobs, n_threads = workers(data, n_jobs, n_threads, who)
    func = functools.partial(
        _mean_force_frame,
        r=rs,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        average=average,
        null=int(null),
        null_seed=int(null_seed),
        n_threads=n_threads,
    )
    reduce = functools.partial(
        _mean_force_result,
        rs=rs,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        window=window,
        average=average,
        null=int(null),
        null_seed=int(null_seed),
        n_boot=int(n_boot),
        extent=float(extent),
    )
    return run_ensemble(
        func, data, reduce, who=who, n_jobs=n_jobs, client=client, progress=progress
    )
