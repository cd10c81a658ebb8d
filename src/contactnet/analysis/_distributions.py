"""Force distributions in linearity subnetworks (docs/definitions.md §8; docs/forces.md; paper Fig. 3c).

``force_distribution``
    P(fn / <fn>, r) in the subnetwork of linearity r, with a force-shuffled null band.
``force_response``
    The increment ΔF_n between two snapshots of the same particles (a point
    force response, Supplement 3.4, Fig. 3c), distributed by r.
"""

from __future__ import annotations

import functools
import uuid

import numpy as np
import pandas as pd

from .._args import bad
from ..errors import ParameterError
from ..tables import Dataset, Snapshot
from ._common import (
    TableResult,
    check_seed_args,
    frame_rng,
    histogram_rows,
    mean_fn,
    network,
    r_list,
    require_forces,
    selected_rows,
)
from ._ensemble import lazy_configs, resolve_config, run_ensemble
from ._forces import (
    _band,
    _check_null,
    _null_forces,
    _r_text,
    _seeds_param,
    _sum_frames,
)
from ._result import Result

__all__ = [
    "ForceDistribution",
    "ForceResponse",
    "force_distribution",
    "force_response",
    "match_contacts",
]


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
        raise ParameterError(
            f"force_response pairs frames by position: got {len(before)} 'before' and {len(after)} 'after' frames."
        )
    if isinstance(before, Dataset) and isinstance(after, Dataset):
        # frames on disk are paired as descriptors, read where the pair is analysed
        token = uuid.uuid4().hex
        before = lazy_configs(before, token) or before
        after = lazy_configs(after, token) or after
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
