"""Force statistics in linearity subnetworks (docs/definitions.md §8; docs/forces.md; paper Fig. 3).

``mean_force``
    F̄n(r) for random and strong seeds and the estimate of r_c as the maximum
    of the smoothed curve (docs/definitions.md §11, Supplement 2.2 / Fig. S2.1).
``force_correlation``
    C_F(l) = <F'_i F'_j> over pairs of contacts of the subnetwork at linearity
    r, by weighted pair counts on a k-d tree (periodic through ``boxsize``),
    with power-law and exponential fits (paper eq. 2, Fig. 3a).
``force_distribution``
    P(fn / <fn>, r) in the subnetwork of linearity r.
``force_response``
    The increment ΔF_n between two snapshots of the same particles (a point
    force response, Supplement 3.4, Fig. 3c), distributed by r.

Each is a per-frame function returning small arrays and a reduction, run by
:func:`~contactnet.analysis._ensemble.run_ensemble` (``n_jobs=``,
``client=``, ``progress=``); the frame-level helpers live in ``_common``.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pandas as pd

from .._args import bad, check_count, check_r_grid
from ..errors import DataError
from ..tables import Snapshot
from ._common import (
    TableResult,
    check_seed_args,
    frame_rng,
    histogram_rows,
    mean_fn,
    network,
    r_list,
    require_forces,
    sampled_clusters,
    selected_rows,
)
from ._ensemble import Skip, iter_configs, resolve_config, run_ensemble, skip
from ._result import Result

__all__ = [
    "ForceCorrelation",
    "ForceDistribution",
    "ForceResponse",
    "MeanForce",
    "compare_fits",
    "fit_correlation",
    "force_correlation",
    "force_distribution",
    "force_response",
    "match_contacts",
    "mean_force",
    "smoothed_maximum",
    "weighted_pair_sums",
    "within_cluster_pair_sums",
]


def _r_text(rs) -> str:
    return ", ".join("all" if v is None or not np.isfinite(v) else f"{v:g}" for v in rs)


# ============================================================ C_F pair sums
def _tree_points(points: np.ndarray, box) -> tuple[np.ndarray, np.ndarray | None]:
    """Points shifted for a cKDTree and its ``boxsize`` (0 on non-periodic axes)."""
    per = np.asarray(box.periodic, dtype=bool)
    if not per.any():
        return np.asarray(points, dtype=np.float64), None
    if box.triclinic:
        raise DataError(
            "force_correlation cannot pair-count in a periodic triclinic box: the k-d tree's "
            "periodic 'boxsize' is orthogonal only. Remap the frame to an orthogonal box first."
        )
    L = box.lengths
    x = np.array(points, dtype=np.float64, copy=True) - box.lo
    x[:, per] = np.mod(x[:, per], L[per])
    # np.mod can round up to exactly L; the tree wants [0, L).
    x[:, per] = np.where(x[:, per] >= L[per], 0.0, x[:, per])
    return x, np.where(per, L, 0.0)


def weighted_pair_sums(
    points, weights, edges, box, *, errors: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pair counts and sums of ``w_i w_j`` and ``(w_i w_j)^2`` per distance bin.

    Parameters
    ----------
    points : array_like, shape (m, dim)
        Point positions (contact points), inside the box on periodic axes.
    weights : array_like, shape (m,)
        The weight of each point (``F' = fn - <fn>`` for C_F).
    edges : array_like, shape (n_bins + 1,)
        Increasing bin edges ``l_0 < l_1 < ...`` in length units; bin ``k``
        holds pairs with ``l_k < d <= l_{k+1}`` (half-open, as the tree counts).
    box : Box
        Distances use the minimum image along its periodic axes.
    errors : bool
        Also compute ``s2`` (one more traversal); NaN otherwise.

    Returns
    -------
    pairs, s1, s2 : numpy.ndarray, shape (n_bins,)
        Number of unordered pairs ``i != j`` per bin, ``Σ w_i w_j`` and
        ``Σ (w_i w_j)^2`` over them.

    Notes
    -----
    One dual-tree traversal of ``scipy.spatial.cKDTree.count_neighbors`` per
    sum (Gray & Moore), never a loop over pairs. The tree counts ordered
    pairs including ``i == j`` (at distance 0, so below ``l_1`` whenever
    ``l_0 >= 0``); halving the ordered counts gives unordered pairs.
    """
    w = np.asarray(weights, dtype=np.float64)
    n, s1, s2 = _pair_sums(points, w[None, :], edges, box, errors=errors)
    return n, s1[0], s2


def _check_edges(edges) -> np.ndarray:
    edges = np.asarray(edges, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0) or edges[0] < 0:
        raise ValueError(
            "The 'bins' edges must be a 1-D increasing array of at least 2 non-negative distances. "
            f"Got {edges.tolist()[:6]} instead."
        )
    return edges


def _pair_sums(
    points, W, edges, box, *, errors: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`weighted_pair_sums` for several weight sets on the same points and one tree.

    ``W`` (J, m): returns ``pairs`` (n_bins,), ``s1`` (J, n_bins) and ``s2``
    (n_bins,) of the first row only (NaN without ``errors``): one traversal
    for the counts, one per row, one for ``s2`` (the force-shuffled null
    changes the weights only).
    """
    from scipy.spatial import cKDTree

    edges = _check_edges(edges)
    W = np.asarray(W, dtype=np.float64)
    J, m = W.shape
    nb = edges.size - 1
    if m < 2:
        return np.zeros(nb), np.zeros((J, nb)), np.zeros(nb)
    x, boxsize = _tree_points(points, box)
    if boxsize is not None:
        half = 0.5 * boxsize[boxsize > 0].min()
        if edges[-1] > half * (1 + 1e-12):
            warnings.warn(
                f"Bins reach l = {edges[-1]:g}, beyond half the shortest periodic length ({half:g}); "
                "counts there are cut by the minimum image.",
                RuntimeWarning,
                stacklevel=4,
            )
    tree = cKDTree(x, boxsize=boxsize)
    # Non-cumulative counts: entry 0 is d <= edges[0], entry k is edges[k-1] < d <= edges[k].
    n = tree.count_neighbors(tree, edges, cumulative=False)[1:].astype(np.float64)
    s1 = np.stack(
        [np.asarray(tree.count_neighbors(tree, edges, weights=w, cumulative=False)[1:]) for w in W]
    )
    if errors:
        s2 = (
            np.asarray(
                tree.count_neighbors(tree, edges, weights=W[0] * W[0], cumulative=False)[1:]
            )
            / 2.0
        )
    else:
        s2 = np.full(nb, np.nan)
    return n / 2.0, s1 / 2.0, s2


#: Clusters up to this many contacts are pair-summed by explicit pair arrays
#: (all their pairs at once, vectorised across clusters of one size); larger
#: ones by the k-d tree of :func:`weighted_pair_sums`.
SMALL_CLUSTER = 48
_PAIR_CHUNK = 2_000_000


def _bin_of(dist: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Bin index of each distance (``l_k < d <= l_{k+1}``, as the tree counts); -1 outside."""
    k = np.searchsorted(edges, dist, side="left") - 1
    return np.where((k >= 0) & (k < edges.size - 1), k, -1)


def within_cluster_pair_sums(
    points, weights, clusters, multiplicity, edges, box, *, errors: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pair counts and sums of ``w_i w_j`` over pairs of contacts in the same cluster.

    Each cluster contributes all unordered pairs of its distinct contacts,
    times its ``multiplicity`` (the number of seeds that grew it); a pair in
    two clusters counts twice (docs/definitions.md §8, "within").

    Parameters
    ----------
    points : array_like, shape (m, dim)
        Contact points of every contact of the frame (indexed by the rows in
        ``clusters``).
    weights : array_like, shape (m,)
        The weight of each contact (``F'``).
    clusters : list of int arrays
        Contact rows of each cluster (distinct within a cluster).
    multiplicity : array_like of int, shape (len(clusters),)
        How many times each cluster counts.
    edges, box, errors
        As in :func:`weighted_pair_sums`.

    Returns
    -------
    pairs, s1, s2 : numpy.ndarray, shape (n_bins,)
        As :func:`weighted_pair_sums`, summed over the clusters.

    Notes
    -----
    Clusters of at most ``SMALL_CLUSTER`` contacts are grouped by size and
    all their pairs formed at once (``numpy.triu_indices``, minimum image,
    ``numpy.bincount``); larger clusters go through the k-d tree of
    :func:`weighted_pair_sums`. No Python loop over pairs.
    """
    w = np.asarray(weights, dtype=np.float64)
    n, s1, s2 = _within_sums(points, w[None, :], clusters, multiplicity, edges, box, errors=errors)
    return n, s1[0], s2


def _within_sums(points, W, clusters, multiplicity, edges, box, *, errors: bool):
    """:func:`within_cluster_pair_sums` for several weight sets ``W`` (J, m) on the same clusters.

    Returns ``pairs`` (n_bins,), ``s1`` (J, n_bins), ``s2`` (n_bins,) of the
    first row: each large cluster's tree and each size group's pair arrays
    are built once for all rows.
    """
    edges = _check_edges(edges)
    nb = edges.size - 1
    pts = np.asarray(points, dtype=np.float64)
    W = np.asarray(W, dtype=np.float64)
    J = W.shape[0]
    mult = np.asarray(multiplicity, dtype=np.float64)
    _tree_points(pts[:1], box)  # refuses periodic triclinic boxes, as the tree does
    n, s1, s2 = np.zeros(nb), np.zeros((J, nb)), np.zeros(nb)
    sizes = np.array([c.size for c in clusters], dtype=np.int64)
    for k in np.flatnonzero(sizes > SMALL_CLUSTER):
        c = np.asarray(clusters[k], dtype=np.int64)
        a, b, e = _pair_sums(pts[c], W[:, c], edges, box, errors=errors)
        n += mult[k] * a
        s1 += mult[k] * b
        s2 += mult[k] * e
    for size in np.unique(sizes[(sizes >= 2) & (sizes <= SMALL_CLUSTER)]):
        ks = np.flatnonzero(sizes == size)
        iu, ju = np.triu_indices(int(size), 1)
        per_chunk = max(1, _PAIR_CHUNK // (iu.size * J))
        for lo in range(0, ks.size, per_chunk):
            kk = ks[lo : lo + per_chunk]
            rows = np.stack([np.asarray(clusters[k], dtype=np.int64) for k in kk])  # (nk, size)
            A, B = rows[:, iu].ravel(), rows[:, ju].ravel()
            d = box.minimum_image(pts[B] - pts[A])
            binned = _bin_of(np.sqrt(np.einsum("ij,ij->i", d, d)), edges)
            ok = binned >= 0
            m = np.repeat(mult[kk], iu.size)[ok]
            A, B, binned = A[ok], B[ok], binned[ok]
            n += np.bincount(binned, weights=m, minlength=nb)
            for j in range(J):
                s1[j] += np.bincount(binned, weights=m * (W[j, A] * W[j, B]), minlength=nb)
            if errors:
                ww = W[0, A] * W[0, B]
                s2 += np.bincount(binned, weights=m * ww * ww, minlength=nb)
    if not errors:
        s2 = np.full(nb, np.nan)
    return n, s1, s2


def _powerlaw(ell, a, b):
    return a * np.power(ell, b)


def _exponential(ell, a, xi):
    return a * np.exp(-ell / xi)


def _fit_points(ell, C, contiguous: bool) -> np.ndarray:
    """Mask of the points a fit uses: finite, ``l > 0``, ``C > 0``; with
    ``contiguous`` only the run from the first such point up to the first
    bin after it where ``C <= 0`` (or is undefined)."""
    ok = np.isfinite(ell) & np.isfinite(C) & (C > 0) & (ell > 0)
    if contiguous and ok.any():
        first = int(np.argmax(ok))
        stop = np.flatnonzero(~ok[first:])
        end = first + (int(stop[0]) if stop.size else ok.size - first)
        ok = np.zeros_like(ok)
        ok[first:end] = True
    return ok


def fit_correlation(ell, C, C_err=None, *, contiguous: bool = False) -> pd.DataFrame:
    """Fit ``C = a l^b`` and ``C = a exp(-l / xi)`` to a correlation function.

    Parameters
    ----------
    ell, C : array_like
        Bin centres and correlation values; only points with ``C > 0`` and
        finite values enter (both models are positive).
    C_err : array_like, optional
        Standard errors used as ``sigma`` in the least squares; the fit is
        unweighted unless every fitted point has a positive finite error.
    contiguous : bool
        Fit only the leading run of positive points: from the first point
        with ``C > 0`` up to the first one after it with ``C <= 0``, so that
        the noise around zero past the decay does not enter.

    Returns
    -------
    pandas.DataFrame
        Long form, one row per parameter: ``model`` (``"power"`` or
        ``"exponential"``), ``parameter`` (``a``, ``b`` / ``a``, ``xi``),
        ``value``, ``error`` (square root of the covariance diagonal, scaled
        by the reduced chi-square), ``n_points``, ``rss_log`` (residual sum
        of squares of ``log C - log model`` over the fitted points) and
        ``aic`` (``n log(rss_log / n) + 2 k``, ``k = 2``; the smaller the
        better, and with two parameters each it orders the models as
        ``rss_log`` does). NaN where a fit needs more points (at least 3) or
        does not converge.
    """
    from scipy.optimize import curve_fit

    ell = np.asarray(ell, dtype=np.float64)
    C = np.asarray(C, dtype=np.float64)
    ok = _fit_points(ell, C, contiguous)
    sigma = None
    if C_err is not None:
        e = np.asarray(C_err, dtype=np.float64)[ok]
        # Weighted only when every fitted point has a usable error.
        if e.size and np.all(np.isfinite(e) & (e > 0)):
            sigma = e
    lx, cy = ell[ok], C[ok]
    rows = []
    specs = (("power", _powerlaw, ("a", "b")), ("exponential", _exponential, ("a", "xi")))
    for name, f, pnames in specs:
        vals, errs = [np.nan, np.nan], [np.nan, np.nan]
        rss = aic = np.nan
        if lx.size >= 3:
            # Starting values from the straight line in log-log (power) or log-lin (exponential).
            if name == "power":
                b, lna = np.polyfit(np.log(lx), np.log(cy), 1)
                p0 = (np.exp(lna), b)
            else:
                s, lna = np.polyfit(lx, np.log(cy), 1)
                p0 = (np.exp(lna), -1.0 / s if s < 0 else float(lx.max()))
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    popt, pcov = curve_fit(f, lx, cy, p0=p0, sigma=sigma, maxfev=20000)
                perr = np.sqrt(np.diag(pcov))
                if np.all(np.isfinite(popt)):
                    vals, errs = list(popt), list(perr)
                    with np.errstate(invalid="ignore", divide="ignore"):
                        model = f(lx, *popt)
                        rss = (
                            float(np.sum((np.log(cy) - np.log(model)) ** 2))
                            if np.all(model > 0)
                            else np.nan
                        )
                        aic = lx.size * np.log(rss / lx.size) + 4.0 if rss > 0 else np.nan
            except (RuntimeError, ValueError):
                pass
        for pn, v, e in zip(pnames, vals, errs, strict=True):
            rows.append(
                {
                    "model": name,
                    "parameter": pn,
                    "value": float(v),
                    "error": float(e),
                    "n_points": int(lx.size),
                    "rss_log": float(rss),
                    "aic": float(aic),
                }
            )
    return pd.DataFrame(rows)


def compare_fits(fits: pd.DataFrame) -> pd.DataFrame:
    """One row per ``r`` of a :func:`fit_correlation` table (with an ``r`` column): which model fits better.

    Columns ``r``, ``n_points``, ``a_power``, ``b``, ``b_err``, ``a_exp``,
    ``xi``, ``xi_err``, ``rss_power``, ``rss_exponential`` (log space),
    ``aic_power``, ``aic_exponential`` and ``best`` (``"power"`` or
    ``"exponential"``, the smaller ``rss_log``; ``""`` when a fit is
    missing).
    """
    rows = []
    for r, g in fits.groupby("r", sort=False, dropna=False):
        got = {
            (m, p): (val, err)
            for m, p, val, err in g[["model", "parameter", "value", "error"]].itertuples(
                index=False
            )
        }
        v = {
            key: got.get(key, (np.nan, np.nan))
            for key in (
                ("power", "a"),
                ("power", "b"),
                ("exponential", "a"),
                ("exponential", "xi"),
            )
        }
        rss = g.groupby("model")["rss_log"].first()
        aic = g.groupby("model")["aic"].first()
        rp, re = float(rss.get("power", np.nan)), float(rss.get("exponential", np.nan))
        best = (
            ""
            if not (np.isfinite(rp) and np.isfinite(re))
            else ("power" if rp <= re else "exponential")
        )
        rows.append(
            {
                "r": r,
                "n_points": int(g["n_points"].iloc[0]),
                "a_power": v[("power", "a")][0],
                "b": v[("power", "b")][0],
                "b_err": v[("power", "b")][1],
                "a_exp": v[("exponential", "a")][0],
                "xi": v[("exponential", "xi")][0],
                "xi_err": v[("exponential", "xi")][1],
                "rss_power": rp,
                "rss_exponential": re,
                "aic_power": float(aic.get("power", np.nan)),
                "aic_exponential": float(aic.get("exponential", np.nan)),
                "best": best,
            }
        )
    return pd.DataFrame(rows)


class ForceCorrelation(Result):
    """Result of :func:`force_correlation`: C_F(l) per linearity and its fits.

    Attributes
    ----------
    bins : pandas.DataFrame
        One row per ``r`` and distance bin: ``r``, ``l_lo``, ``l_hi``, ``l``
        (bin centre, length units), ``C`` (``<F'_i F'_j>``, force units
        squared), ``C_err`` (naive standard error ``sqrt((<(F'F')^2> - C^2) /
        pairs)``, which ignores correlations between pairs), ``C_norm`` and
        ``C_norm_err`` (the same with each frame's ``F'`` divided by its
        ``<fn>``: dimensionless, the paper's ``a = 0.11`` scale), ``pairs``
        (contact pairs counted, pooled over frames), ``n_contacts`` (distinct
        contacts of the subnetwork, pooled), ``n_clusters`` (sampled seeds
        that grew a cluster, pooled; 0 for ``subnetwork="triplets"``); with
        ``null=K``, ``C_norm_null_mean``, ``C_norm_null_lo``,
        ``C_norm_null_hi`` (the force-shuffled band of ``C_norm``: mean,
        2.5 % and 97.5 % quantiles over the K copies). The same table as
        :meth:`to_frame`.
    fits : pandas.DataFrame
        Long form, one row per ``r``, model and parameter, fitted to
        ``C_norm`` (``a`` dimensionless): ``r``, ``model``, ``parameter``,
        ``value``, ``error``, ``n_points``, ``rss_log``, ``aic``
        (:func:`fit_correlation`).
    comparison : pandas.DataFrame
        One row per ``r``: both fits side by side and ``best``, the model
        with the smaller residual sum of squares in log space
        (:func:`compare_fits`).
    null_curves : pandas.DataFrame
        One row per shuffled copy, r and bin: ``shuffle`` (the ``seed`` of
        :func:`shuffle_forces`), ``r``, ``l``, ``C_norm``; empty with
        ``null=0``.
    params : dict
        ``r``, ``subnetwork``, ``seeds``, ``seed_fraction``, ``seed``,
        ``fit_range``, ``errors`` (and ``null``, ``null_seed`` with a null).
    """

    title = "Force correlation C_F(l)"

    def __init__(
        self,
        bins: pd.DataFrame,
        fits: pd.DataFrame,
        params: dict | None = None,
        *,
        null_curves=None,
    ):
        super().__init__(params)
        self.bins = bins
        self.fits = fits
        self.comparison = compare_fits(fits) if len(fits) else pd.DataFrame()
        self.null_curves = pd.DataFrame() if null_curves is None else null_curves

    def to_frame(self) -> pd.DataFrame:
        """The binned correlation function, one row per r and distance bin."""
        return self.bins.copy()

    def fit_params(self, model: str = "power", r=None) -> dict:
        """``{parameter: value}`` of one fit (the only r when ``r`` is None)."""
        f = self.fits[self.fits["model"] == model]
        if r is not None:
            f = f[np.isclose(f["r"].to_numpy(dtype=float), r)]
        elif f["r"].nunique(dropna=False) > 1:
            raise ValueError("Several r in this result; pass r=.")
        return dict(zip(f["parameter"], f["value"], strict=True))

    def summary(self) -> dict:
        rs = sorted(self.bins["r"].unique().tolist())
        out = {
            "r": _r_text(rs),
            "subnetwork": self.params.get("subnetwork", ""),
            "bins": int(self.bins.groupby("r").size().iloc[0]) if len(self.bins) else 0,
        }
        for row in self.comparison.itertuples(index=False):
            out[f"r={row.r:g}: b / xi / best"] = (
                f"{row.b:.3g} / {row.xi:.3g} / {row.best or 'n/a'}"
            )
        return out

    def plot(self, ax=None, *, fit: str | None = "power"):
        """C_F(l)/<fn>² per r on log-log axes with a fit line (:func:`contactnet.plot.force_correlation`)."""
        from types import SimpleNamespace

        from ..plot import force_correlation

        # The fits are of C_norm: draw C_norm with them.
        view = SimpleNamespace(bins=self.bins.assign(C=self.bins["C_norm"]), fits=self.fits)
        ax = force_correlation(view, ax=ax, fit=fit)
        ax.set_ylabel(r"$C_F(l) / \langle F_n \rangle^2$")
        return ax


def _default_edges(snap: Snapshot, bins) -> np.ndarray:
    """Bin edges ``0, l_1, ..., L/2`` with ``l_1..`` log-spaced from the mean radius to half the shortest box length."""
    if bins is None or np.ndim(bins) == 0:
        nb = 20 if bins is None else int(bins)
        if nb < 1:
            raise bad("bins", "force_correlation", "a positive count or an array of edges", bins)
        lmax = 0.5 * float(np.min(snap.box.lengths))
        lmin = min(float(snap.particles["radius"].mean()), lmax / 2)
        return np.r_[0.0, np.geomspace(lmin, lmax, nb)]
    e = np.asarray(bins, dtype=np.float64)
    if e.ndim != 1 or e.size < 2:
        raise bad(
            "bins", "force_correlation", "a positive count or an array of at least 2 edges", bins
        )
    return e


def _plan_edges(configs, bins) -> tuple[np.ndarray, float]:
    """Bin edges of :func:`force_correlation` (given, or from the first frame with network
    contacts) and that frame's mean particle diameter (where the default fits start)."""
    for item in configs:
        snap = resolve_config(item)
        if np.isfinite(mean_fn(snap, "force_correlation")[1]):
            return _default_edges(snap, bins), 2.0 * float(snap.particles["radius"].mean())
    raise DataError(
        "force_correlation needs a frame with network contacts (non wall-wall); none has any."
    )


#: The subnetwork options of :func:`force_correlation` (docs/definitions.md §8).
SUBNETWORKS = ("triplets", "clusters", "within")
DEFAULT_SUBNETWORK = "clusters"


def _null_forces(
    snap: Snapshot, fn: np.ndarray, null: int, null_seed: int, index: int
) -> np.ndarray:
    """``fn`` of every contact in each of ``null`` force-shuffled copies, shape (null, n_contacts).

    Copy ``j`` is frame ``index`` of ``shuffle_forces(data, seed=null_seed + j)``:
    the same :func:`~contactnet.analysis._null.network_permutation`.
    """
    from ._null import network_permutation

    out = np.tile(fn, (int(null), 1))
    for j in range(int(null)):
        rows, perm = network_permutation(snap, frame_rng(null_seed + j, index))
        out[j, rows] = fn[rows[perm]]
    return out


def _correlation_frame(
    index, snap, *, rs, edges, subnetwork, seeds, seed_fraction, seed, errors, null=0, null_seed=0
):
    """Pair counts and sums per r of one frame.

    Returns ``(n_contacts, n_clusters (n_r,), pairs, s1, s2, s1_norm, s2_norm
    (n_r, n_bins), s1_norm_null (n_r, null, n_bins))``; the ``_norm`` sums
    use ``F' / <fn>``, the null ones the forces of ``null`` shuffled copies
    on the same contacts and pairs (a permutation keeps ``<fn>``).
    """
    nr, nb = len(rs), edges.size - 1
    out = (
        np.zeros(nr),
        np.zeros(nr),
        *(np.zeros((nr, nb)) for _ in range(5)),
        np.zeros((nr, int(null), nb)),
    )
    fn, mean = mean_fn(snap, "force_correlation")
    if not np.isfinite(mean):
        return out  # no network contacts: no pairs
    net = network(snap)
    pts = snap.contact_points()
    W = (
        np.vstack([fn, _null_forces(snap, fn, null, null_seed, index)]) - mean
    )  # row 0: the real F'
    for q, v in enumerate(rs):
        if subnetwork == "within":
            members, mult = sampled_clusters(
                net, v, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
            )
            out[0][q] = np.unique(np.concatenate(members)).size if members else 0
            out[1][q] = mult.sum()
            n, s1, s2 = _within_sums(pts, W, members, mult, edges, snap.box, errors=errors)
        else:
            if subnetwork == "triplets":
                rows = selected_rows(net, v)
            else:
                members, mult = sampled_clusters(
                    net, v, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
                )
                rows = np.unique(np.concatenate(members)) if members else np.zeros(0, np.int64)
                out[1][q] = mult.sum()
            out[0][q] = rows.size
            n, s1, s2 = _pair_sums(pts[rows], W[:, rows], edges, snap.box, errors=errors)
        out[2][q], out[3][q], out[4][q] = n, s1[0], s2
        out[5][q], out[6][q] = s1[0] / mean**2, s2 / mean**4
        out[7][q] = s1[1:] / mean**2
    return out


def _sum_frames(results):
    """Element-wise sum of the per-frame tuples of arrays."""
    return tuple(np.sum([res[q] for res in results], axis=0) for q in range(len(results[0])))


def _ratio_and_error(s1, s2, n):
    with np.errstate(invalid="ignore", divide="ignore"):
        C = np.where(n > 0, s1 / n, np.nan)
        var = np.where(n > 0, s2 / n - C**2, np.nan)
        return C, np.sqrt(np.clip(var, 0, None) / n)


def _band(curves: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean, 2.5 % and 97.5 % quantiles of null curves along ``axis`` (NaN-aware)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return (
            np.nanmean(curves, axis),
            np.nanpercentile(curves, 2.5, axis),
            np.nanpercentile(curves, 97.5, axis),
        )


def _correlation_tables(sums, rs, edges, fit_range, errors, fit_from, null_seed=0):
    """The bins table (with the null band when the sums have null curves), the fits and the null curves."""
    m, ncl, n, s1, s2, s1n, s2n, s1null = sums
    J = s1null.shape[1]
    lo, hi = edges[:-1], edges[1:]
    mid = 0.5 * (lo + hi)
    # Default: from one mean diameter on (below it C_F is the oscillating
    # structure of contacts on the same and neighbouring particles).
    sel = (
        lo >= fit_from * (1 - 1e-9)
        if fit_range is None
        else (mid >= fit_range[0]) & (mid <= fit_range[1])
    )
    frames, fits, nulls = [], [], []
    for q, v in enumerate(rs):
        C, err = _ratio_and_error(s1[q], s2[q], n[q])
        Cn, errn = _ratio_and_error(s1n[q], s2n[q], n[q])
        t = pd.DataFrame(
            {
                "r": v,
                "l_lo": lo,
                "l_hi": hi,
                "l": mid,
                "C": C,
                "C_err": err,
                "C_norm": Cn,
                "C_norm_err": errn,
                "pairs": n[q].astype(np.int64),
                "n_contacts": int(m[q]),
                "n_clusters": int(ncl[q]),
            }
        )
        if J:
            with np.errstate(invalid="ignore", divide="ignore"):
                curves = np.where(
                    n[q] > 0, s1null[q] / np.where(n[q] > 0, n[q], 1), np.nan
                )  # (J, n_bins)
            t["C_norm_null_mean"], t["C_norm_null_lo"], t["C_norm_null_hi"] = _band(curves)
            nulls.append(
                pd.DataFrame(
                    {
                        "shuffle": np.repeat(null_seed + np.arange(J), mid.size),
                        "r": v,
                        "l": np.tile(mid, J),
                        "C_norm": curves.ravel(),
                    }
                )
            )
        frames.append(t)
        f = fit_correlation(
            mid[sel], Cn[sel], errn[sel] if errors else None, contiguous=fit_range is None
        )
        f.insert(0, "r", v)
        fits.append(f)
    null_curves = pd.concat(nulls, ignore_index=True) if nulls else None
    return pd.concat(frames, ignore_index=True), pd.concat(fits, ignore_index=True), null_curves


def force_correlation(
    data,
    r,
    bins=None,
    *,
    subnetwork: str | None = None,
    seeds="random",
    seed_fraction=0.1,
    seed=0,
    fit_range=None,
    errors: bool = True,
    null: int = 0,
    null_seed: int = 0,
    progress=None,
    n_jobs=None,
    client=None,
) -> ForceCorrelation:
    """Spatial correlation of the normal force in the subnetwork of linearity r.

    ``C_F(l) = <F'_i F'_j>`` over pairs of distinct contacts of the
    subnetwork whose contact points are a distance in ``(l_lo, l_hi]`` apart
    (minimum image on periodic axes), with ``F' = fn - <fn>`` and ``<fn>`` the
    mean over all network contacts of the same frame (paper eq. 2;
    docs/definitions.md §8, docs/forces.md "Force correlation"). Contact
    points are those of docs/definitions.md §3 (:meth:`Snapshot.contact_points`).

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
        Frames; pair sums are pooled over them (each frame uses its own
        ``<fn>``), so the ensemble ``C`` is ``Σ F'F' / Σ pairs``.
    r : float or sequence of float
        Linearity in [0, 1] (dimensionless); one curve per value.
    bins : int or array_like, optional
        The bin edges in length units, or a number ``n`` (default 20) of
        edges log-spaced from the mean particle radius to half the shortest
        box length of the first frame with network contacts, after a first
        bin from 0 (log bins suit the power-law fit and keep the tree
        traversals cheap: their cost grows with the largest edge and the
        number of edges).
    subnetwork : {"clusters", "within", "triplets"}, optional
        Which pairs count (docs/definitions.md §8, docs/forces.md "Which
        option"). ``"clusters"`` (default): every pair of contacts of the
        union of the sampled clusters; ``"within"``: pairs of contacts of the
        same sampled cluster, each seed's cluster counted once (a pair in two
        sampled clusters counts twice; slow below r_c on large packings, one
        tree per distinct large cluster); ``"triplets"``: every pair of
        contacts in at least one triplet with ``r_t >= r`` (no seeds).
    seeds : str or array_like
        Seeds of the sampled clusters (``"random"``, ``"strong"``,
        ``"walls"``, rows, a mask or pairs; ``LinearityNetwork.clusters``);
        unused with ``subnetwork="triplets"``.
    seed_fraction : float
        Fraction of contacts drawn as random seeds, in (0, 1].
    seed : int
        Frame ``k`` draws from ``numpy.random.SeedSequence([seed, k])``.
    fit_range : (float, float), optional
        Range of bin centres ``l`` (length units) used by the fits. Default:
        the bins from one mean particle diameter (``l_lo >= 2 <radius>`` of
        the first frame) on, and of those the leading run with
        ``C_norm > 0`` (up to the first bin where it is ``<= 0``).
    errors : bool
        Compute ``C_err`` (one more tree traversal, a third of the cost);
        without it ``C_err`` is NaN and the fits are unweighted.
    null : int
        Force-shuffled copies for the null band of ``C_norm`` (0, the
        default: none). Copy ``j`` is ``shuffle_forces(data, seed=null_seed
        + j)``, computed on the same contacts, pairs and tree as the real
        curve (clusters depend on geometry only; a permutation keeps
        ``<fn>``): one more weighted traversal per copy and r.
    null_seed : int
        Seed of the first shuffled copy.
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md); every
        backend gives the same numbers.

    Returns
    -------
    ForceCorrelation
        ``.to_frame()`` has columns ``r, l_lo, l_hi, l, C, C_err, C_norm,
        C_norm_err, pairs, n_contacts, n_clusters``; ``.fits`` holds the
        power-law ``a l^b`` and exponential ``a exp(-l/xi)`` fits of
        ``C_norm`` with errors, ``.comparison`` one row per r with
        ``best``. With ``null=K`` also ``C_norm_null_mean``,
        ``C_norm_null_lo``, ``C_norm_null_hi`` (mean, 2.5 % and 97.5 %
        quantiles over the K copies, each pooled over frames as ``C_norm``)
        and ``.null_curves`` (long: ``shuffle, r, l, C_norm``).

    Notes
    -----
    Computed by weighted pair counts (``cKDTree.count_neighbors`` with
    ``weights`` and a periodic ``boxsize``; a dual-tree traversal whose cost
    grows with the number and size of the bin edges), never a loop over
    pairs; with ``"within"``, one tree per distinct large cluster and
    explicit pair arrays for the small ones
    (:func:`within_cluster_pair_sums`). Periodic triclinic boxes are not
    supported (the tree's periodicity is orthogonal). The first frame is
    read once more in this process, to fix the edges and the fit range.
    ``null=K`` adds K weighted traversals per r and frame (no cluster
    search, no tree build, no error traversal): about ``K / 3`` times the
    real curve's traversals (``benchmarks/bench_null.py``).

    Examples
    --------
    >>> import contactnet as cn
    >>> fc = cn.force_correlation(cn.datasets.load("lattice-2d"), 0.6, bins=[0, 2, 4, 6], subnetwork="triplets")
    >>> fc.to_frame()[["l_lo", "l_hi", "pairs"]].to_numpy().tolist()[0]
    [0.0, 2.0, 17367.0]
    """
    who = "force_correlation"
    rs = r_list(r, who)
    subnetwork = DEFAULT_SUBNETWORK if subnetwork is None else subnetwork
    if subnetwork not in SUBNETWORKS:
        raise bad("subnetwork", who, "'within', 'clusters' or 'triplets'", subnetwork)
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed)
    null, null_seed = _check_null(who, null, null_seed)
    configs = _indexable(iter_configs(data))
    edges, diameter = _plan_edges(configs, bins)
    func = functools.partial(
        _correlation_frame,
        rs=rs,
        edges=edges,
        subnetwork=subnetwork,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        errors=errors,
        null=null,
        null_seed=null_seed,
    )
    sums = run_ensemble(
        func, configs, _sum_frames, who=who, n_jobs=n_jobs, client=client, progress=progress
    )
    bins_t, fits, null_curves = _correlation_tables(
        sums, rs, edges, fit_range, errors, diameter, null_seed
    )
    params = {
        "r": rs,
        "subnetwork": subnetwork,
        "seeds": None if subnetwork == "triplets" else _seeds_param(seeds),
        "seed_fraction": seed_fraction,
        "seed": seed,
        "fit_range": fit_range,
        "errors": errors,
    }
    if null:
        params.update(null=null, null_seed=null_seed)
    return ForceCorrelation(bins_t, fits, params, null_curves=null_curves)


def _check_null(who: str, null, null_seed) -> tuple[int, int]:
    """``null`` and ``null_seed`` as ints >= 0."""
    return check_count(null, who, "null"), check_count(null_seed, who, "null_seed")


def _indexable(configs):
    """Configurations that can be iterated twice (a list unless they already can)."""
    return (
        configs
        if hasattr(configs, "__len__") and hasattr(configs, "__getitem__")
        else list(configs)
    )


def _seeds_param(seeds):
    return seeds if seeds is None or isinstance(seeds, str) else "explicit"


# ============================================================ distributions
class ForceDistribution(TableResult):
    """Result of :func:`force_distribution`: the density of ``fn / <fn>`` per linearity.

    Attributes
    ----------
    table : pandas.DataFrame
        The :meth:`to_frame` table, one row per ``r`` and bin: ``r`` (NaN: every
        network contact), ``x_lo, x_hi, x`` (``fn / <fn>``, dimensionless), ``P``
        (density, normalised over all ``n`` contacts, also those past the last
        edge), ``count``, ``n``; with ``null=K``, ``P_null_mean``,
        ``P_null_lo``, ``P_null_hi`` (mean, 2.5 % and 97.5 % quantiles of
        ``P`` over the K force-shuffled copies).
    null_curves : pandas.DataFrame
        One row per shuffled copy, r and bin: ``shuffle`` (the ``seed`` of
        :func:`shuffle_forces`), ``r``, ``x``, ``P``, ``count``; empty with
        ``null=0``.
    params : dict
        ``r``, ``seeds``, ``seed_fraction``, ``seed`` (and ``null``,
        ``null_seed`` with a null).
    """

    title = "Force distribution P(fn / <fn>, r)"

    def __init__(self, table: pd.DataFrame, params: dict | None = None, *, null_curves=None):
        super().__init__(table, params)
        self.null_curves = pd.DataFrame() if null_curves is None else null_curves

    def summary(self) -> dict:
        g = self.table.groupby("r", dropna=False, sort=False)["n"].first()
        return {
            "r": _r_text(g.index),
            "bins": int(g.size and len(self.table) // g.size),
            **{
                f"contacts (r={'all' if not np.isfinite(k) else f'{k:g}'})": int(v)
                for k, v in g.items()
            },
        }

    def plot(self, ax=None):
        """Semi-log P(fn / <fn>, r) per r (:func:`contactnet.plot.force_distribution`)."""
        from ..plot import force_distribution

        return force_distribution(self, ax=ax)


def _distribution_frame(
    index, snap, *, rs, edges, seeds, seed_fraction, seed, null=0, null_seed=0
):
    """Histogram counts (n_r, n_bins) of ``fn / <fn>``, contacts counted (n_r,) and the counts
    of ``null`` force-shuffled copies on the same contacts (n_r, null, n_bins) in one frame."""
    counts = np.zeros((len(rs), edges.size - 1), np.int64)
    n = np.zeros(len(rs), np.int64)
    cnull = np.zeros((len(rs), int(null), edges.size - 1), np.int64)
    fn, mean = mean_fn(snap, "force_distribution")
    if not np.isfinite(mean):
        return counts, n, cnull  # no network contacts
    X = (
        np.vstack([fn, _null_forces(snap, fn, null, null_seed, index)]) / mean
    )  # row 0: the real forces
    net = network(snap) if any(v is not None for v in rs) else None
    for q, v in enumerate(rs):
        rows = (
            np.flatnonzero(snap.network_mask())
            if v is None
            else selected_rows(
                net, v, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
            )
        )
        counts[q] = np.histogram(X[0, rows], bins=edges)[0]
        n[q] = rows.size
        for j in range(int(null)):
            cnull[q, j] = np.histogram(X[1 + j, rows], bins=edges)[0]
    return counts, n, cnull


def _edges(bins, default_top: float, default_n: int, who: str) -> np.ndarray:
    if bins is None or np.ndim(bins) == 0:
        nb = default_n if bins is None else int(bins)
        if nb < 1:
            raise bad("bins", who, "a positive count or an array of edges", bins)
        return np.linspace(0.0, default_top, nb + 1)
    e = np.asarray(bins, dtype=np.float64)
    if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0):
        raise bad("bins", who, "a positive count or an increasing array of edges", bins)
    return e


def force_distribution(
    data,
    r=None,
    bins=None,
    *,
    seeds=None,
    seed_fraction=0.1,
    seed=0,
    null: int = 0,
    null_seed: int = 0,
    progress=None,
    n_jobs=None,
    client=None,
) -> ForceDistribution:
    """Distribution of the scaled normal force ``fn / <fn>`` in subnetworks of linearity r.

    See docs/forces.md "Force distributions" and docs/definitions.md §8.

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
        Frames; counts are pooled over them, each frame scaled by its own
        ``<fn>`` (mean over all network contacts, wall-wall pairs excluded,
        force units).
    r : float, sequence of float, or None
        Linearity in [0, 1]. ``None`` (or ``None`` inside the sequence) is the
        whole contact network, reported with ``r = NaN``.
    bins : int or array_like, optional
        Edges in units of ``<fn>``; default 60 bins on [0, 6].
    seeds, seed_fraction, seed
        As in :func:`force_correlation`: ``None`` is the whole subnetwork.
    null, null_seed
        Force-shuffled copies for the null band of ``P`` (0, the default:
        none): copy ``j`` is ``shuffle_forces(data, seed=null_seed + j)``,
        histogrammed over the same contacts as the real forces (one
        permutation and one histogram per copy, r and frame; no new
        subnetwork or cluster search). For ``r=None`` the band is ``P``
        itself (a permutation among the network contacts keeps their
        histogram).
    progress, n_jobs, client
        As in :func:`force_correlation`.

    Returns
    -------
    ForceDistribution
        ``.to_frame()``: one row per ``r`` and bin, ``r, x_lo, x_hi, x, P,
        count, n`` where ``P`` is the probability density of ``fn / <fn>``
        (normalised over all ``n`` contacts of the subnetwork, including
        values beyond the last edge) and ``count`` the contacts in the bin;
        with ``null=K`` also ``P_null_mean, P_null_lo, P_null_hi`` (mean,
        2.5 % and 97.5 % quantiles over the K copies) and ``.null_curves``
        (long: ``shuffle, r, x, P, count``).

    Examples
    --------
    >>> import contactnet as cn
    >>> d = cn.force_distribution(cn.datasets.load("lattice-2d")[0], r=0.9, bins=[0, 0.99, 1.01, 6])
    >>> d.to_frame()["count"].tolist()  # the lattice's forces are all equal
    [0, 307, 0]
    """
    who = "force_distribution"
    rs = r_list(r, who, allow_none=True)
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed, allow_none=True)
    null, null_seed = _check_null(who, null, null_seed)
    edges = _edges(bins, 6.0, 60, who)
    func = functools.partial(
        _distribution_frame,
        rs=rs,
        edges=edges,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        null=null,
        null_seed=null_seed,
    )
    counts, n, cnull = run_ensemble(
        func, data, _sum_frames, who=who, n_jobs=n_jobs, client=client, progress=progress
    )
    tables, nulls = [], []
    for q, v in enumerate(rs):
        label = np.nan if v is None else v
        t = histogram_rows(counts[q], edges, int(n[q]), r=label)
        if null:
            curves = [
                histogram_rows(cnull[q, j], edges, int(n[q]), shuffle=null_seed + j, r=label)
                for j in range(null)
            ]
            t["P_null_mean"], t["P_null_lo"], t["P_null_hi"] = _band(
                np.stack([c["P"].to_numpy() for c in curves])
            )
            nulls += [c[["shuffle", "r", "x", "P", "count"]] for c in curves]
        tables.append(t)
    params = {"r": rs, "seeds": _seeds_param(seeds), "seed_fraction": seed_fraction, "seed": seed}
    if null:
        params.update(null=null, null_seed=null_seed)
    return ForceDistribution(
        pd.concat(tables, ignore_index=True),
        params,
        null_curves=pd.concat(nulls, ignore_index=True) if nulls else None,
    )


# ============================================================ force response
class ForceResponse(Result):
    """Result of :func:`force_response`: the increments ΔF_n and their distribution per r.

    Attributes
    ----------
    contacts : pandas.DataFrame
        Matched contacts of every pair of frames with ``dfn > 0``: ``pair``
        (index of the frame pair), ``i, j``, ``fn_before``, ``fn_after``,
        ``dfn`` (``fn_after - fn_before``, force units), ``row_before``,
        ``row_after``, ``new``.
    membership : pandas.DataFrame
        Long form, one row per matched contact and linearity: ``pair, i, j,
        r, in_subnetwork`` (whether the contact belongs to the subnetwork, or
        the sampled clusters, of that r).
    distribution : pandas.DataFrame
        The :meth:`to_frame` table.
    scale : float
        Force unit of the distribution.
    """

    title = "Force response ΔF_n"

    def __init__(
        self,
        contacts: pd.DataFrame,
        distribution: pd.DataFrame,
        scale: float,
        membership: pd.DataFrame | None = None,
        params: dict | None = None,
    ):
        super().__init__(params)
        self.contacts = contacts
        self.distribution = distribution
        self.scale = scale
        self.membership = (
            membership
            if membership is not None
            else pd.DataFrame({"pair": [], "i": [], "j": [], "r": [], "in_subnetwork": []})
        )

    def to_frame(self) -> pd.DataFrame:
        """``r, x_lo, x_hi, x, P, count, n``: density of ``dfn / scale`` per r and bin
        (``r = NaN``: every matched contact with ``dfn > 0``)."""
        return self.distribution.copy()

    def summary(self) -> dict:
        d = self.contacts["dfn"]
        return {
            "contacts with ΔF_n > 0": len(d),
            "scale": float(self.scale),
            "mean ΔF_n": float(d.mean()) if len(d) else float("nan"),
            "max ΔF_n": float(d.max()) if len(d) else float("nan"),
        }

    def plot(self, ax=None):
        """Semi-log P(ΔF_n / scale, r) (:func:`contactnet.plot.force_distribution`)."""
        from ..plot import force_distribution

        return force_distribution(self.distribution, ax=ax, xlabel=r"$\Delta F_n$ / scale")


def _pair_frames(before, after):
    if isinstance(before, Snapshot) and isinstance(after, Snapshot):
        return [(before, after)]
    if isinstance(before, Snapshot) or isinstance(after, Snapshot):
        raise TypeError("force_response needs two Snapshots or two Datasets of equal length.")
    if hasattr(before, "__len__") and hasattr(after, "__len__") and len(before) != len(after):
        raise ValueError(
            f"force_response pairs frames by position: got {len(before)} 'before' and {len(after)} 'after' frames."
        )
    return list(zip(before, after, strict=True))


def _resolve_pair(item):
    return resolve_config(item[0]), resolve_config(item[1])


def match_contacts(
    before: Snapshot, after: Snapshot, *, include_new: bool = False
) -> pd.DataFrame:
    """Contacts of two snapshots matched by particle pair ``(i, j)``.

    Returns ``i, j, fn_before, fn_after, dfn, row_before, row_after`` (rows in
    each contacts table; -1 where absent). With ``include_new`` a contact
    present only in ``after`` counts with ``fn_before = 0`` (a contact that
    formed under the load); contacts that opened are never kept (their
    ``dfn < 0``).
    """
    fb = require_forces(before, "force_response")
    fa = require_forces(after, "force_response")
    b = pd.DataFrame(
        {
            "i": before.contacts["i"].to_numpy(),
            "j": before.contacts["j"].to_numpy(),
            "fn_before": fb,
            "row_before": np.arange(fb.size),
        }
    )
    a = pd.DataFrame(
        {
            "i": after.contacts["i"].to_numpy(),
            "j": after.contacts["j"].to_numpy(),
            "fn_after": fa,
            "row_after": np.arange(fa.size),
        }
    )
    m = a.merge(b, on=["i", "j"], how="left" if include_new else "inner", sort=True)
    missing = m["row_before"].isna().to_numpy()
    m["fn_before"] = m["fn_before"].fillna(0.0).astype(np.float64)
    m["row_before"] = m["row_before"].fillna(-1).astype(np.int64)
    m["row_after"] = m["row_after"].astype(np.int64)
    m["dfn"] = m["fn_after"] - m["fn_before"]
    m["new"] = missing
    return m[["i", "j", "fn_before", "fn_after", "dfn", "row_before", "row_after", "new"]]


def _response_pair(index, pair, *, rs, network_side, include_new, seeds, seed_fraction, seed):
    """Matched contacts with ``dfn > 0`` of one pair, and their membership (n_r, n_matched) per r."""
    before, after = pair
    m = match_contacts(before, after, include_new=include_new)
    m = m[m["dfn"].to_numpy() > 0].reset_index(drop=True)
    m.insert(0, "pair", index)
    ref = after if network_side == "after" else before
    ref_rows = m["row_after" if network_side == "after" else "row_before"].to_numpy()
    net = network(ref) if rs else None
    inside = np.zeros((len(rs), len(m)), bool)
    for q, v in enumerate(rs):
        sub = np.zeros(ref.n_contacts, bool)
        sub[
            selected_rows(
                net, v, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
            )
        ] = True
        inside[q] = (ref_rows >= 0) & sub[np.clip(ref_rows, 0, None)]
    return m, inside


def _response_result(results, rs, bins, scale, params) -> ForceResponse:
    allc = pd.concat([m for m, _ in results], ignore_index=True)
    inside = (
        np.concatenate([f for _, f in results], axis=1) if rs else np.zeros((0, len(allc)), bool)
    )
    x_all = allc["dfn"].to_numpy() / scale
    edges = _edges(
        bins, (float(x_all.max()) if x_all.size else 1.0) * (1 + 1e-9), 50, "force_response"
    )
    dist = (
        [histogram_rows(np.histogram(x_all, bins=edges)[0], edges, x_all.size, r=np.nan)]
        if None in params["r"]
        else []
    )
    member = []
    for q, v in enumerate(rs):
        x = x_all[inside[q]]
        dist.append(histogram_rows(np.histogram(x, bins=edges)[0], edges, x.size, r=v))
        member.append(
            pd.DataFrame(
                {
                    "pair": allc["pair"],
                    "i": allc["i"],
                    "j": allc["j"],
                    "r": v,
                    "in_subnetwork": inside[q],
                }
            )
        )
    membership = pd.concat(member, ignore_index=True) if member else None
    return ForceResponse(allc, pd.concat(dist, ignore_index=True), scale, membership, params)


def force_response(
    before,
    after,
    r=None,
    bins=None,
    *,
    network: str = "after",
    include_new: bool = False,
    scale: float | None = None,
    seeds=None,
    seed_fraction=0.1,
    seed=0,
    progress=None,
    n_jobs=None,
    client=None,
) -> ForceResponse:
    """Incremental normal force ΔF_n between two states of the same particles.

    For a point force ``F_L`` applied on a free surface (Supplement 3.4,
    docs/forces.md "Force distributions"), the response of a contact is
    ``ΔF_n = fn(after) - fn(before)`` (force units); contacts are matched by
    their particle pair ``(i, j)`` and, as in the paper, only contacts with
    ``ΔF_n > 0`` are kept (plastic rearrangements reduce or open a few
    contacts).

    Parameters
    ----------
    before, after : Snapshot or Dataset
        The unloaded and loaded states; Datasets are paired frame by frame
        (pair ``k`` draws its seeds from ``SeedSequence([seed, k])``).
    r : float, sequence of float, or None
        Linearities in [0, 1]; ``None`` (alone or in the sequence) is every
        matched contact (``r = NaN``).
    bins : int or array_like, optional
        Edges in units of ``scale``; an int (default 50) gives equal bins from
        0 to the largest pooled ``ΔF_n / scale``.
    network : {"after", "before"}
        Which state's geometry defines the linearity subnetworks.
    include_new : bool
        Count contacts that exist only in ``after`` with ``fn_before = 0``.
    scale : float, optional
        Force unit of the distribution (e.g. ``F_L``); default 1 (force units).
    seeds, seed_fraction, seed, progress, n_jobs, client
        As in :func:`force_correlation`.

    Returns
    -------
    ForceResponse
        ``.contacts`` (matched contacts with ``dfn > 0``), ``.membership``
        (long: ``pair, i, j, r, in_subnetwork``) and ``.to_frame()`` (the
        density of ``dfn / scale`` per r).

    Examples
    --------
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lattice-2d")[0]
    >>> int(cn.force_response(s, s).to_frame()["n"].iloc[0])  # no contact gained force
    0
    """
    who = "force_response"
    if network not in ("after", "before"):
        raise bad("network", who, "'after' or 'before'", network)
    rs_all = r_list(r, who, allow_none=True)
    rs = [v for v in rs_all if v is not None]
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed, allow_none=True)
    scale = 1.0 if scale is None else float(scale)
    if not scale > 0:
        raise bad("scale", who, "> 0", scale)
    func = functools.partial(
        _response_pair,
        rs=rs,
        network_side=network,
        include_new=include_new,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
    )
    params = {
        "r": rs_all,
        "network": network,
        "include_new": include_new,
        "scale": scale,
        "seeds": _seeds_param(seeds),
        "seed_fraction": seed_fraction,
        "seed": seed,
    }
    return run_ensemble(
        func,
        _pair_frames(before, after),
        functools.partial(_response_result, rs=rs, bins=bins, scale=scale, params=params),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
        resolve=_resolve_pair,
    )


# ============================================================ mean force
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
    index, snap, *, r, seeds, seed_fraction, seed, axis, average, null, null_seed
) -> dict | Skip:
    """One frame: the percolation sums of both sweeps, ``<fn>`` sums, and the null sums of ``null`` shuffles."""
    from ._null import network_permutation
    from ._percolation import config_stats, config_sweeps

    if not snap.network_mask().any():
        return skip(snap, "no grain contacts")
    fn = require_forces(snap, "mean_force")
    net = network(snap)
    sw, strong = config_sweeps(
        index,
        snap,
        net,
        r=r,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        strong=True,
    )  # accumulated sums; the strong curve is always drawn
    out = config_stats(snap, net, sw, strong, r=r, axis=axis)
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
    sums_strong = net.force_sums(r, net.contact_rows[spos], fnp, use=strong_mask[:, spos].T)[
        average
    ]
    if main_use is None:
        out["null"] = out["null_strong"] = sums_strong
    else:
        out["null"] = net.force_sums(r, net.contact_rows[main_pos], fnp, use=main_use)[average]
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
    if not good.any() or not np.isfinite(ys).any():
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
    seed_fraction, seed, axis, progress, n_jobs, client
        As in :func:`percolation` (configuration ``k`` draws its seeds from
        ``numpy.random.SeedSequence([seed, k])``).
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
