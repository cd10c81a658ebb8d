"""Force statistics in linearity subnetworks (docs/definitions.md §8; paper Fig. 3).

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

The helpers at the top (snapshot iteration, network contacts, force vectors)
are shared by the other force / orientation / path / fabric modules.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable

import numpy as np
import pandas as pd

from .._progress import progress_bar
from ..errors import ContactnetError
from ..tables import Snapshot

__all__ = [
    "ForceCorrelation",
    "ForceResponse",
    "MeanForce",
    "fit_correlation",
    "force_correlation",
    "force_distribution",
    "force_response",
    "match_contacts",
    "mean_force",
    "smoothed_maximum",
    "weighted_pair_sums",
]

_AXES = "xyz"


# ====================================================================== helpers
def _snapshots(data, *, progress=None, desc=None) -> Iterable[Snapshot]:
    """Iterate the snapshots of a Snapshot, a Dataset, or an iterable of Snapshots
    or of zero-argument callables returning one (as ``analysis._ensemble``)."""
    from ._ensemble import iter_configs, resolve_config

    items = iter_configs(data)
    total = len(items) if hasattr(items, "__len__") else None
    return (resolve_config(it) for it in progress_bar(items, progress=progress, total=total, desc=desc, unit="frame"))


def _frame_rng(seed, k: int):
    """The seed generator of configuration ``k``, drawn as :func:`percolation` draws it."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(k)]))


def _network_mask(snap: Snapshot) -> np.ndarray:
    """Contacts that enter the linearity network: every contact but wall-wall (docs/data-model.md)."""
    return snap.network_mask()


def _require_forces(snap: Snapshot, who: str) -> np.ndarray:
    # An empty frame (e.g. before the grains reach the floor) has no forces to lack.
    if snap.n_contacts and not snap.has_forces:
        raise ContactnetError(
            f"{who} needs contact forces, but frame {snap.frame} has no 'fn' values (all NaN). "
            "Read a dump with force columns."
        )
    fn = snap.contacts["fn"].to_numpy(dtype=np.float64)
    if np.isnan(fn).any():
        raise ContactnetError(
            f"{who} needs a normal force on every contact, but frame {snap.frame} has "
            f"{int(np.isnan(fn).sum())} contact(s) with fn = NaN."
        )
    return fn


def _mean_fn(snap: Snapshot, who: str) -> tuple[np.ndarray, float]:
    """``fn`` of every contact and ``<fn>`` over the network contacts (non wall-wall).

    ``<fn>`` is NaN for a frame without network contacts (grains still
    falling, an empty frame); ensemble callers skip such frames.
    """
    fn = _require_forces(snap, who)
    mask = _network_mask(snap)
    if not mask.any():
        return fn, float("nan")
    return fn, float(fn[mask].mean())


def _contact_force_vectors(snap: Snapshot) -> np.ndarray:
    """Force on particle ``i`` from ``j`` for every contact, shape (n_contacts, dim).

    The table's ``fx fy fz`` when present (normal plus tangential); otherwise
    only the normal part, ``-fn n`` (repulsive: it pushes i away from j),
    because the tables carry the tangential force as a magnitude only.
    """
    c = snap.contacts
    cols = ["fx", "fy", "fz"][: snap.dim]
    if all(k in c.columns for k in cols):
        f = c[cols].to_numpy(dtype=np.float64)
        if not np.isnan(f).any():
            return f
    fn = _require_forces(snap, "The contact force vector")
    return -fn[:, None] * snap.normals


def _as_r_list(r) -> tuple[list, bool]:
    if r is None:
        return [None], True
    if np.ndim(r) == 0:
        return [float(r)], True
    return [None if v is None else float(v) for v in r], False


def _check_r(r: float, who: str, *, allow_nonpositive: bool = False) -> None:
    if r is None:
        return
    lo_ok = r >= -1 if allow_nonpositive else r > 0
    if not (lo_ok and r <= 1):
        rng = "[-1, 1]" if allow_nonpositive else "(0, 1]"
        raise ValueError(f"The 'r' parameter of {who} must be in {rng}. Got {r!r} instead.")


def _network(snap: Snapshot, **kwargs):
    # Imported lazily: the graph layer is optional for the force-only parts
    # (pair sums, distributions of the whole network, response matching).
    from ..graph import LinearityNetwork

    return LinearityNetwork(snap, **kwargs)


def _selected_rows(net, r, *, seeds=None, seed_fraction=0.1, seed=0) -> np.ndarray:
    """Contact rows of the subnetwork at ``r`` (``seeds=None``) or of the sampled clusters.

    ``seeds=None`` gives the subnetwork of docs/definitions.md §3 (contacts in at least
    one triplet with ``r_t >= r``); any seed option of ``clusters`` gives the
    union of the contacts of the clusters grown from those seeds.
    """
    if seeds is None:
        return np.asarray(net.subnetwork_contacts(r), dtype=np.int64)
    cl = net.clusters(r, seeds=seeds, seed_fraction=seed_fraction, seed=seed)
    if len(cl) == 0:
        return np.zeros(0, np.int64)
    parts = [np.asarray(net.cluster_members(int(s), r), dtype=np.int64) for s in cl["seed_row"].to_numpy()]
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)


# ============================================================ C_F pair sums
def _tree_points(points: np.ndarray, box) -> tuple[np.ndarray, np.ndarray | None]:
    """Points shifted for a cKDTree and its ``boxsize`` (0 on non-periodic axes)."""
    per = np.asarray(box.periodic, dtype=bool)
    if not per.any():
        return np.asarray(points, dtype=np.float64), None
    if box.triclinic:
        raise ContactnetError(
            "force_correlation cannot pair-count in a periodic triclinic box: the k-d tree's "
            "periodic 'boxsize' is orthogonal only. Remap the frame to an orthogonal box first."
        )
    L = box.lengths
    x = np.array(points, dtype=np.float64, copy=True) - box.lo
    x[:, per] = np.mod(x[:, per], L[per])
    # np.mod can round up to exactly L; the tree wants [0, L).
    x[:, per] = np.where(x[:, per] >= L[per], 0.0, x[:, per])
    return x, np.where(per, L, 0.0)


def weighted_pair_sums(points, weights, edges, box, *, errors: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    from scipy.spatial import cKDTree

    edges = np.asarray(edges, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0) or edges[0] < 0:
        raise ValueError(
            "The 'bins' edges must be a 1-D increasing array of at least 2 non-negative distances. "
            f"Got {edges.tolist()[:6]} instead."
        )
    w = np.asarray(weights, dtype=np.float64)
    m = w.size
    nb = edges.size - 1
    if m < 2:
        z = np.zeros(nb)
        return z, z.copy(), z.copy()
    x, boxsize = _tree_points(points, box)
    if boxsize is not None:
        half = 0.5 * boxsize[boxsize > 0].min()
        if edges[-1] > half * (1 + 1e-12):
            warnings.warn(
                f"Bins reach l = {edges[-1]:g}, beyond half the shortest periodic length ({half:g}); "
                "counts there are cut by the minimum image.",
                RuntimeWarning,
                stacklevel=3,
            )
    tree = cKDTree(x, boxsize=boxsize)
    # Non-cumulative counts: entry 0 is d <= edges[0], entry k is edges[k-1] < d <= edges[k].
    n = tree.count_neighbors(tree, edges, cumulative=False)[1:].astype(np.float64)
    s1 = tree.count_neighbors(tree, edges, weights=w, cumulative=False)[1:]
    if errors:
        s2 = np.asarray(tree.count_neighbors(tree, edges, weights=w * w, cumulative=False)[1:]) / 2.0
    else:
        s2 = np.full(nb, np.nan)
    return n / 2.0, np.asarray(s1) / 2.0, s2


def _powerlaw(ell, a, b):
    return a * np.power(ell, b)


def _exponential(ell, a, xi):
    return a * np.exp(-ell / xi)


def fit_correlation(ell, C, C_err=None) -> pd.DataFrame:
    """Fit ``C = a l^b`` and ``C = a exp(-l / xi)`` to a correlation function.

    Parameters
    ----------
    ell, C : array_like
        Bin centres and correlation values; only points with ``C > 0`` and
        finite values enter (both models are positive).
    C_err : array_like, optional
        Standard errors used as ``sigma`` in the least squares; the fit is
        unweighted unless every fitted point has a positive finite error.

    Returns
    -------
    pandas.DataFrame
        Long form, one row per parameter: ``model`` (``"power"`` or
        ``"exponential"``), ``parameter`` (``a``, ``b`` / ``a``, ``xi``),
        ``value``, ``error`` (square root of the covariance diagonal, scaled
        by the reduced chi-square), ``n_points``. NaN where a fit needs more
        points (at least 3) or does not converge.
    """
    from scipy.optimize import curve_fit

    ell = np.asarray(ell, dtype=np.float64)
    C = np.asarray(C, dtype=np.float64)
    ok = np.isfinite(ell) & np.isfinite(C) & (C > 0) & (ell > 0)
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
            except (RuntimeError, ValueError):
                pass
        for pn, v, e in zip(pnames, vals, errs, strict=True):
            rows.append({"model": name, "parameter": pn, "value": float(v), "error": float(e),
                         "n_points": int(lx.size)})
    return pd.DataFrame(rows)


class ForceCorrelation:
    """Result of :func:`force_correlation`.

    Attributes
    ----------
    bins : pandas.DataFrame
        One row per ``r`` and distance bin: ``r``, ``l_lo``, ``l_hi``, ``l``
        (bin centre), ``C`` (``<F'_i F'_j>``, force units squared), ``C_err``
        (naive standard error ``sqrt((<(F'F')^2> - C^2) / pairs)``, which
        ignores correlations between pairs), ``pairs`` (unordered contact
        pairs, pooled over frames), ``n_contacts`` (subnetwork contacts,
        pooled).
    fits : pandas.DataFrame
        :func:`fit_correlation` per ``r`` (column ``r``).
    """

    def __init__(self, bins: pd.DataFrame, fits: pd.DataFrame):
        self.bins = bins
        self.fits = fits

    def to_frame(self) -> pd.DataFrame:
        """The binned correlation function, one row per distance bin (and r)."""
        return self.bins.copy()

    def fit_params(self, model: str = "power", r=None) -> dict:
        """``{parameter: value}`` of one fit (the only r when ``r`` is None)."""
        f = self.fits[self.fits["model"] == model]
        if r is not None:
            f = f[np.isclose(f["r"].to_numpy(dtype=float), r)]
        elif f["r"].nunique(dropna=False) > 1:
            raise ValueError("Several r in this result; pass r=.")
        return dict(zip(f["parameter"], f["value"], strict=True))

    def plot(self, ax=None, *, fit: str | None = "power"):
        """C_F(l) per r on log-log axes with a fit line (:func:`contactnet.plot.force_correlation`)."""
        from ..plot import force_correlation

        return force_correlation(self, ax=ax, fit=fit)

    def _repr_html_(self) -> str:
        from .._repr import html_summary

        rows = {"linearities r": ", ".join(f"{v:g}" for v in sorted(self.bins["r"].unique()))}
        for _, f in self.fits.iterrows():
            rows[f"{f['model']} fit {f['parameter']} (r = {f.get('r', float('nan')):g})"] = float(f["value"])
        return html_summary("ForceCorrelation C_F(l)", rows)

    def __repr__(self) -> str:
        return f"<ForceCorrelation r={sorted(self.bins['r'].unique().tolist())} bins={self.bins.groupby('r').size().iloc[0]}>"


def _default_edges(snap: Snapshot, bins) -> np.ndarray:
    """Bin edges ``0, l_1, ..., L/2`` with ``l_1..`` log-spaced from the mean radius to half the shortest box length."""
    if bins is None or np.ndim(bins) == 0:
        nb = 20 if bins is None else int(bins)
        if nb < 1:
            raise ValueError(f"The 'bins' parameter must be a positive count or an array of edges. Got {bins!r} instead.")
        lmax = 0.5 * float(np.min(snap.box.lengths))
        lmin = min(float(snap.particles["radius"].mean()), lmax / 2)
        return np.r_[0.0, np.geomspace(lmin, lmax, nb)]
    return np.asarray(bins, dtype=np.float64)


def force_correlation(data, r, bins=None, *, seeds=None, seed_fraction=0.1, seed=0,
                      fit_range=None, errors: bool = True, progress=None) -> ForceCorrelation:
    """Spatial correlation of the normal force in the subnetwork of linearity r.

    ``C_F(l) = <F'_i F'_j>`` over unordered pairs of distinct contacts of the
    subnetwork whose contact points are a distance in ``(l_lo, l_hi]`` apart
    (minimum image on periodic axes), with ``F' = fn - <fn>`` and ``<fn>`` the
    mean over all network contacts of the same frame (paper eq. 2; docs/definitions.md
    §8). Contact points are those of docs/definitions.md §3
    (:meth:`Snapshot.contact_points`).

    Parameters
    ----------
    data : Snapshot, Dataset or sequence of Snapshots
        Frames; pair sums are pooled over them (each frame uses its own
        ``<fn>``), so the ensemble ``C`` is ``Σ F'F' / Σ pairs``.
    r : float or sequence of float
        Linearity in (0, 1]; one curve per value.
    bins : int or array_like, optional
        The bin edges in length units, or a number ``n`` (default 20) of
        edges log-spaced from the mean particle radius to half the shortest
        box length, after a first bin from 0 (log bins suit the power-law
        fit and keep the tree traversals cheap: their cost grows with the
        largest edge and the number of edges).
    seeds : None or a seed option of ``LinearityNetwork.clusters``
        ``None`` (default) uses the whole subnetwork (contacts in at least one
        triplet with ``r_t >= r``); ``"random"``, ``"strong"``, ``"walls"``,
        rows or pairs use the union of the sampled clusters' contacts.
    seed_fraction, seed : float, int
        Passed to ``clusters`` when ``seeds`` is not None.
    fit_range : (float, float), optional
        Range of bin centres ``l`` used by the fits (default: all bins).
    errors : bool
        Compute ``C_err`` (one more tree traversal, a third of the cost);
        without it ``C_err`` is NaN and the fits are unweighted.
    progress : bool, optional
        Progress bar over frames.

    Returns
    -------
    ForceCorrelation
        ``.to_frame()`` has columns ``r, l_lo, l_hi, l, C, C_err, pairs,
        n_contacts``; ``.fits`` holds the power-law ``a l^b`` and exponential
        ``a exp(-l/xi)`` fits with errors.

    Notes
    -----
    Computed by weighted pair counts (``cKDTree.count_neighbors`` with
    ``weights`` and a periodic ``boxsize``; a dual-tree traversal whose cost
    grows with the number and size of the bin edges), never a loop over
    pairs. Periodic triclinic boxes are not supported (the tree's
    periodicity is orthogonal).

    Examples
    --------
    >>> import contactnet as cn
    >>> from contactnet.analysis._forces import force_correlation
    >>> fc = force_correlation(cn.datasets.load("lattice-2d"), 0.6, bins=[0, 2, 4, 6])
    >>> fc.to_frame()[["l_lo", "l_hi", "pairs"]].to_numpy().tolist()[0]
    [0.0, 2.0, 17367.0]
    """
    rs, _ = _as_r_list(r)
    if any(v is None for v in rs):
        raise ValueError("The 'r' parameter of force_correlation must be a number in (0, 1] or a sequence of them.")
    for v in rs:
        _check_r(v, "force_correlation")
    edges = None
    acc = {v: [0.0, None, None, None] for v in rs}
    for k, snap in enumerate(_snapshots(data, progress=progress, desc="force_correlation")):
        fn, mean = _mean_fn(snap, "force_correlation")
        if not np.isfinite(mean):
            continue  # no network contacts: no pairs
        if edges is None:
            edges = _default_edges(snap, bins)
            for v in rs:
                acc[v][1:] = [np.zeros(edges.size - 1) for _ in range(3)]
        net = _network(snap)
        pts = snap.contact_points()
        for v in rs:
            rows = _selected_rows(net, v, seeds=seeds, seed_fraction=seed_fraction, seed=_frame_rng(seed, k))
            n, s1, s2 = weighted_pair_sums(pts[rows], fn[rows] - mean, edges, snap.box, errors=errors)
            a = acc[v]
            a[0] += rows.size
            a[1] += n
            a[2] += s1
            a[3] += s2
    if edges is None:
        raise ValueError("force_correlation got no frames.")
    frames, fits = [], []
    lo, hi = edges[:-1], edges[1:]
    mid = 0.5 * (lo + hi)
    for v in rs:
        m, n, s1, s2 = acc[v]
        with np.errstate(invalid="ignore", divide="ignore"):
            C = np.where(n > 0, s1 / n, np.nan)
            var = np.where(n > 0, s2 / n - C**2, np.nan)
            err = np.sqrt(np.clip(var, 0, None) / n)
        df = pd.DataFrame({"r": v, "l_lo": lo, "l_hi": hi, "l": mid, "C": C, "C_err": err,
                           "pairs": n.astype(np.int64), "n_contacts": int(m)})
        frames.append(df)
        sel = np.ones(mid.size, bool)
        if fit_range is not None:
            sel = (mid >= fit_range[0]) & (mid <= fit_range[1])
        f = fit_correlation(mid[sel], C[sel], err[sel] if errors else None)
        f.insert(0, "r", v)
        fits.append(f)
    return ForceCorrelation(pd.concat(frames, ignore_index=True), pd.concat(fits, ignore_index=True))


# ============================================================ distributions
def _histogram_rows(values: np.ndarray, edges: np.ndarray, total: int, **labels) -> pd.DataFrame:
    """Density per bin, normalised by every counted value (also those outside the bins)."""
    count, _ = np.histogram(values, bins=edges)
    width = np.diff(edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        P = count / (total * width) if total else np.full(count.size, np.nan)
    df = pd.DataFrame({"x_lo": edges[:-1], "x_hi": edges[1:], "x": 0.5 * (edges[:-1] + edges[1:]),
                       "P": P, "count": count.astype(np.int64), "n": int(total)})
    for k, v in reversed(labels.items()):
        df.insert(0, k, v)
    return df


def force_distribution(data, r=None, bins=None, *, seeds=None, seed_fraction=0.1, seed=0,
                       progress=None) -> pd.DataFrame:
    """Distribution of the scaled normal force ``fn / <fn>`` in subnetworks of linearity r.

    Parameters
    ----------
    data : Snapshot, Dataset or sequence of Snapshots
        Frames; counts are pooled over them, each frame scaled by its own
        ``<fn>`` (mean over all network contacts, wall-wall pairs excluded).
    r : float, sequence of float, or None
        Linearity in (0, 1]. ``None`` (or ``None`` inside the sequence) is the
        whole contact network, reported with ``r = NaN``.
    bins : int or array_like, optional
        Edges in units of ``<fn>``; default 60 bins on [0, 6].
    seeds, seed_fraction, seed
        As in :func:`force_correlation`: ``None`` is the whole subnetwork.

    Returns
    -------
    pandas.DataFrame
        One row per ``r`` and bin: ``r, x_lo, x_hi, x, P, count, n`` where
        ``P`` is the probability density of ``fn / <fn>`` (normalised over
        all ``n`` contacts of the subnetwork, including values beyond the last
        edge) and ``count`` the contacts in the bin.

    Examples
    --------
    >>> import contactnet as cn
    >>> from contactnet.analysis._forces import force_distribution
    >>> d = force_distribution(cn.datasets.load("lattice-2d")[0], r=0.9, bins=[0, 0.99, 1.01, 6])
    >>> d["count"].tolist()  # the lattice's forces are all equal
    [0, 307, 0]
    """
    rs, _ = _as_r_list(r)
    for v in rs:
        _check_r(v, "force_distribution")
    edges = np.linspace(0, 6, 61) if bins is None else (
        np.linspace(0, 6, int(bins) + 1) if np.ndim(bins) == 0 else np.asarray(bins, dtype=np.float64))
    vals = {v: [] for v in rs}
    got = False
    for k, snap in enumerate(_snapshots(data, progress=progress, desc="force_distribution")):
        got = True
        fn, mean = _mean_fn(snap, "force_distribution")
        if not np.isfinite(mean):
            continue  # no network contacts
        x = fn / mean
        net = _network(snap) if any(v is not None for v in rs) else None
        for v in rs:
            rows = np.flatnonzero(_network_mask(snap)) if v is None else _selected_rows(
                net, v, seeds=seeds, seed_fraction=seed_fraction, seed=_frame_rng(seed, k))
            vals[v].append(x[rows])
    if not got:
        raise ValueError("force_distribution got no frames.")
    out = []
    for v in rs:
        a = np.concatenate(vals[v]) if vals[v] else np.zeros(0)
        out.append(_histogram_rows(a, edges, a.size, r=np.nan if v is None else v))
    return pd.concat(out, ignore_index=True)


class ForceResponse:
    """Result of :func:`force_response`.

    Attributes
    ----------
    contacts : pandas.DataFrame
        Matched contacts of every pair of frames: ``pair`` (index of the frame
        pair), ``i, j``, ``fn_before``, ``fn_after``, ``dfn`` (``fn_after -
        fn_before``; only ``dfn > 0`` kept), and one boolean column
        ``in_r=<r>`` per linearity telling whether the contact belongs to that
        subnetwork.
    distribution : pandas.DataFrame
        ``r, x_lo, x_hi, x, P, count, n``: density of ``dfn / scale`` per r
        (``r = NaN``: every matched contact with ``dfn > 0``).
    """

    def __init__(self, contacts: pd.DataFrame, distribution: pd.DataFrame, scale: float):
        self.contacts = contacts
        self.distribution = distribution
        self.scale = scale

    def to_frame(self) -> pd.DataFrame:
        """The distribution of ΔF_n per r (one row per bin)."""
        return self.distribution.copy()

    def plot(self, ax=None):
        """Semi-log P(ΔF_n / scale, r) (:func:`contactnet.plot.force_distribution`)."""
        from ..plot import force_distribution

        return force_distribution(self.distribution, ax=ax, xlabel=r"$\Delta F_n$ / scale")

    def _repr_html_(self) -> str:
        from .._repr import html_summary

        d = self.contacts["dfn"]
        return html_summary("ForceResponse ΔF_n", {
            "matched contacts with ΔF_n > 0": len(d), "scale": self.scale,
            "mean ΔF_n": float(d.mean()) if len(d) else float("nan"),
            "max ΔF_n": float(d.max()) if len(d) else float("nan"),
        })



def _pair_frames(before, after):
    if isinstance(before, Snapshot) and isinstance(after, Snapshot):
        return [(before, after)]
    if isinstance(before, Snapshot) or isinstance(after, Snapshot):
        raise TypeError("force_response needs two Snapshots or two Datasets of equal length.")
    if len(before) != len(after):
        raise ValueError(f"force_response pairs frames by position: got {len(before)} 'before' and {len(after)} 'after' frames.")
    return zip(before, after, strict=True)


def match_contacts(before: Snapshot, after: Snapshot, *, include_new: bool = False) -> pd.DataFrame:
    """Contacts of two snapshots matched by particle pair ``(i, j)``.

    Returns ``i, j, fn_before, fn_after, dfn, row_before, row_after`` (rows in
    each contacts table; -1 where absent). With ``include_new`` a contact
    present only in ``after`` counts with ``fn_before = 0`` (a contact that
    formed under the load); contacts that opened are never kept (their
    ``dfn < 0``).
    """
    fb = _require_forces(before, "force_response")
    fa = _require_forces(after, "force_response")
    b = pd.DataFrame({"i": before.contacts["i"].to_numpy(), "j": before.contacts["j"].to_numpy(),
                      "fn_before": fb, "row_before": np.arange(fb.size)})
    a = pd.DataFrame({"i": after.contacts["i"].to_numpy(), "j": after.contacts["j"].to_numpy(),
                      "fn_after": fa, "row_after": np.arange(fa.size)})
    m = a.merge(b, on=["i", "j"], how="left" if include_new else "inner", sort=True)
    missing = m["row_before"].isna().to_numpy()
    m["fn_before"] = m["fn_before"].fillna(0.0).astype(np.float64)
    m["row_before"] = m["row_before"].fillna(-1).astype(np.int64)
    m["row_after"] = m["row_after"].astype(np.int64)
    m["dfn"] = m["fn_after"] - m["fn_before"]
    m["new"] = missing
    return m[["i", "j", "fn_before", "fn_after", "dfn", "row_before", "row_after", "new"]]


def force_response(before, after, r=None, bins=None, *, network: str = "after", include_new: bool = False,
                   scale: float | None = None, seeds=None, seed_fraction=0.1, seed=0,
                   progress=None) -> ForceResponse:
    """Incremental normal force ΔF_n between two states of the same particles.

    For a point force ``F_L`` applied on a free surface (Supplement 3.4), the
    response of a contact is ``ΔF_n = fn(after) - fn(before)``; contacts are
    matched by their particle pair ``(i, j)`` and, as in the paper, only
    contacts with ``ΔF_n > 0`` are kept (plastic rearrangements reduce or
    open a few contacts).

    Parameters
    ----------
    before, after : Snapshot or Dataset
        The unloaded and loaded states; Datasets are paired frame by frame.
    r : float, sequence of float, or None
        Linearities in (0, 1]; ``None`` is every matched contact (``r = NaN``).
    bins : int or array_like, optional
        Edges in units of ``scale``; an int (default 50) gives equal bins from
        0 to the largest pooled ``ΔF_n / scale``.
    network : {"after", "before"}
        Which state's geometry defines the linearity subnetworks.
    include_new : bool
        Count contacts that exist only in ``after`` with ``fn_before = 0``.
    scale : float, optional
        Force unit of the distribution (e.g. ``F_L``); default 1 (force units).
    seeds, seed_fraction, seed
        As in :func:`force_correlation`.

    Returns
    -------
    ForceResponse
        ``.contacts`` (matched contacts with ``dfn > 0``) and ``.to_frame()``
        (the density of ``dfn / scale`` per r).
    """
    if network not in ("after", "before"):
        raise ValueError(f"The 'network' parameter of force_response must be 'after' or 'before'. Got {network!r} instead.")
    rs, _ = _as_r_list(r)
    for v in rs:
        _check_r(v, "force_response")
    scale = 1.0 if scale is None else float(scale)
    if not scale > 0:
        raise ValueError(f"The 'scale' parameter of force_response must be > 0. Got {scale!r} instead.")
    tables = []
    for k, (b, a) in enumerate(progress_bar(_pair_frames(before, after), progress=progress, desc="force_response")):
        m = match_contacts(b, a, include_new=include_new)
        m = m[m["dfn"].to_numpy() > 0].reset_index(drop=True)
        m.insert(0, "pair", k)
        ref = a if network == "after" else b
        net = _network(ref) if any(v is not None for v in rs) else None
        ref_rows = m["row_after"].to_numpy() if network == "after" else m["row_before"].to_numpy()
        for v in rs:
            if v is None:
                continue
            sub = _selected_rows(net, v, seeds=seeds, seed_fraction=seed_fraction, seed=_frame_rng(seed, k))
            inside = np.zeros(ref.n_contacts, bool)
            inside[sub] = True
            m[f"in_r={v:g}"] = (ref_rows >= 0) & inside[np.clip(ref_rows, 0, None)]
        tables.append(m)
    if not tables:
        raise ValueError("force_response got no frames.")
    allc = pd.concat(tables, ignore_index=True)
    x_all = allc["dfn"].to_numpy() / scale
    if bins is None or np.ndim(bins) == 0:
        nb = 50 if bins is None else int(bins)
        top = float(x_all.max()) if x_all.size else 1.0
        edges = np.linspace(0.0, top * (1 + 1e-9), nb + 1)
    else:
        edges = np.asarray(bins, dtype=np.float64)
    out = []
    for v in rs:
        x = x_all if v is None else x_all[allc[f"in_r={v:g}"].to_numpy()]
        out.append(_histogram_rows(x, edges, x.size, r=np.nan if v is None else v))
    return ForceResponse(allc, pd.concat(out, ignore_index=True), scale)


# ============================================================ mean force
class MeanForce:
    """Result of :func:`mean_force`.

    Attributes
    ----------
    curve : pandas.DataFrame
        One row per r: ``r``, ``fn_mean`` and ``fn_mean_err`` (the seeds
        asked for), ``fn_mean_strong`` and ``fn_mean_strong_err`` (strong
        seeds, ``fn >= <fn>``), in force units, each also divided by the
        pooled ``<fn>`` of all network contacts (``*_scaled``), and the
        smoothed curves ``fn_smooth`` / ``fn_smooth_strong``.
    r_c : float
        r of the maximum of the smoothed ``fn_mean`` (random seeds by
        default): the estimate of the critical linearity.
    r_max_strong : float
        r of the maximum of the smoothed strong-seed curve. Not an r_c
        estimate: that curve rises sharply up to r_c and then keeps rising
        (linearly) above it (paper Fig. 3b).
    fn_all : float
        Pooled ``<fn>`` of all network contacts (force units).
    percolation : PercolationResult
        The :func:`percolation` run the curves come from.
    """

    def __init__(self, curve: pd.DataFrame, r_c: float, r_max_strong: float, fn_all: float, perc):
        self.curve = curve
        self.r_c = r_c
        self.r_max_strong = r_max_strong
        self.fn_all = fn_all
        self.percolation = perc

    def to_frame(self) -> pd.DataFrame:
        return self.curve.copy()

    def plot(self, ax=None, *, rg: bool = True):
        """F̄n(r)/<fn> for both seed choices with r_c (:func:`contactnet.plot.mean_force`)."""
        from ..plot import mean_force

        return mean_force(self, ax=ax, rg=rg)

    def _repr_html_(self) -> str:
        from .._repr import html_summary

        return html_summary("MeanForce F̄n(r)", {
            "r_c (maximum of smoothed F̄n, random seeds)": self.r_c,
            "maximum of the strong-seed curve": self.r_max_strong,
            "<F_n> over all contacts": self.fn_all,
            "linearities": len(self.curve),
        })

    def __repr__(self) -> str:
        return f"<MeanForce r_c={self.r_c:.4g} r values={len(self.curve)}>"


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
        x0, x1, x2 = rr[k - 1: k + 2]
        y0, y1, y2 = ys[k - 1: k + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        B = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / den
        if A < 0:
            return float(np.clip(-B / (2 * A), x0, x2)), smooth
    return float(rr[k]), smooth


def mean_force(data, r=None, seeds="random", *, seed_fraction=0.1, seed=0, axis=None, window: int = 5,
               progress=None, n_jobs=None, client=None) -> MeanForce:
    """Mean normal force F̄n(r) in the sampled clusters, and r_c from its maximum.

    ``F̄n(r)`` is the mean ``fn`` over the distinct contacts of the union of
    the clusters grown at linearity r from the sampled seeds, pooled over
    configurations (docs/definitions.md §8): exactly the ``fn_mean`` (seeds asked for)
    and ``fn_mean_strong`` (seeds with ``fn >= <fn>``) of :func:`percolation`,
    which this function runs. With random seeds the curve has a small peak at
    r_c; with strong seeds it rises sharply up to r_c and then linearly above
    it (paper Fig. 3b). Where finite-size scaling is not available, r_c is
    estimated as the maximum of the smoothed random-seed curve (Supplement
    2.2, Fig. S2.1; docs/definitions.md §11).

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
    r : array_like, optional
        Linearities in (0, 1]; default ``0.02, 0.04, ..., 0.98``.
    seeds : str or array_like
        Seeds of the main curve (``LinearityNetwork.clusters`` options);
        the strong-seed curve is always computed too.
    seed_fraction, seed, axis, progress, n_jobs, client
        As in :func:`percolation` (configuration ``k`` draws its seeds from
        ``numpy.random.SeedSequence([seed, k])``).
    window : int
        Savitzky-Golay window (points) of the smoothing.

    Notes
    -----
    ``<fn>`` for the scaled columns needs one extra pass over the
    configurations (configurations given as callables are generated twice).

    Returns
    -------
    MeanForce
        ``.to_frame()`` (one row per r), ``.r_c``.

    Examples
    --------
    >>> import contactnet as cn
    >>> from contactnet.analysis._forces import mean_force
    >>> mf = mean_force(cn.datasets.load("lammps-compress-2d"), r=[0.5, 0.6, 0.7, 0.8, 0.9])
    >>> 0.5 <= mf.r_c <= 0.9
    True
    """
    from ._ensemble import iter_configs, resolve_config
    from ._percolation import percolation

    rs = np.round(np.arange(1, 50) * 0.02, 10) if r is None else np.unique(np.asarray(r, dtype=np.float64).ravel())
    for v in rs:
        _check_r(float(v), "mean_force")
    configs = iter_configs(data)
    if not hasattr(configs, "__len__") or not hasattr(configs, "__getitem__"):
        configs = list(configs)
    fn_sum, fn_n = 0.0, 0
    for item in configs:
        snap = resolve_config(item)
        fn = _require_forces(snap, "mean_force")
        mask = _network_mask(snap)
        fn_sum += float(fn[mask].sum())
        fn_n += int(mask.sum())
    if fn_n == 0:
        raise ValueError("mean_force got no configurations with network contacts.")
    fn_all = fn_sum / fn_n
    perc = percolation(configs, rs, seeds=seeds, seed_fraction=seed_fraction, seed=seed, axis=axis,
                       progress=progress, n_jobs=n_jobs, client=client)
    t = perc.to_frame()
    out = pd.DataFrame({"r": t["r"].to_numpy()})
    for col in ("fn_mean", "fn_mean_strong"):
        out[col] = t[col].to_numpy()
        out[f"{col}_err"] = t[f"{col}_err"].to_numpy()
        out[f"{col}_scaled"] = out[col] / fn_all
    rc, sm = smoothed_maximum(out["r"], out["fn_mean"], window=window)
    rs_, sm2 = smoothed_maximum(out["r"], out["fn_mean_strong"], window=window)
    out["fn_smooth"] = sm
    out["fn_smooth_strong"] = sm2
    return MeanForce(out, rc, rs_, fn_all, perc)
