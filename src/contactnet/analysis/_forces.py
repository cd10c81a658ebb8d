"""Force correlation C_F(l) in linearity subnetworks (docs/definitions.md §8; docs/forces.md; paper eq. 2, Fig. 3a).

``force_correlation``
    C_F(l) = <F'_i F'_j> over pairs of contacts of the subnetwork at linearity
    r, by weighted pair counts on a k-d tree (periodic through ``boxsize``),
    with power-law and exponential fits and a force-shuffled null band.

The helpers shared by the force analyses (null checks and bands, argument
text) live here too; :mod:`._distributions` holds P(fn, r) and the point
force response, :mod:`._mean_force` the mean cluster force and r_c. Each is a
per-frame function returning small arrays and a reduction, run by
:func:`~contactnet.analysis._ensemble.run_ensemble` (``n_jobs=``,
``client=``, ``progress=``); the frame-level helpers live in ``_common``.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pandas as pd

from .._args import bad, check_count
from ..errors import DataError, ParameterError
from ..tables import Snapshot
from ._common import (
    check_seed_args,
    frame_rng,
    mean_fn,
    network,
    r_list,
    sampled_clusters,
    selected_rows,
)
from ._ensemble import DumpFiles, iter_configs, resolve_config, run_ensemble
from ._result import Result

__all__ = [
    "ForceCorrelation",
    "compare_fits",
    "fit_correlation",
    "force_correlation",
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
        raise ParameterError(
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
            raise ParameterError("Several r in this result; pass r=.")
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
    """Configurations that can be iterated twice (a list unless they already can; files
    on disk stay there, to be read by the workers)."""
    return (
        configs
        if isinstance(configs, DumpFiles)
        or (hasattr(configs, "__len__") and hasattr(configs, "__getitem__"))
        else list(configs)
    )


def _seeds_param(seeds):
    return seeds if seeds is None or isinstance(seeds, str) else "explicit"
