"""Force percolation and the maximal-linearity path (docs/definitions.md §10; Supplement 2.3, Fig. S2.2).

``force_percolation``
    P_F(F): do the particles linked by contacts with ``fn >= F`` connect the
    low and the high wall? Computed exactly for every F at once: the largest
    F at which a frame spans, ``F*``, is the bottleneck (maximin) value of
    the wall-to-wall path in a maximum spanning tree of the particle graph
    weighted by ``fn``.
``max_linearity_path``
    r_m(F): the widest-path linearity between opposite walls in the
    linearity network restricted to contacts with ``fn >= F``, the same
    search as the percolation threshold (``LinearityNetwork.threshold``),
    with triplets of ``r_t <= 0`` kept since r_m can be 0 or below.

Both take thresholds on one axis of ``F / <fn>`` (``<fn>``: mean over the
network contacts of each frame, wall-wall pairs excluded).
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from .._args import axis_index, bad
from ..errors import DataError
from ._common import mean_fn, network
from ._ensemble import run_ensemble, skip
from ._result import Result

__all__ = ["ForcePaths", "force_percolation", "force_threshold", "max_linearity_path"]


def _axis_list(snap, axis, who: str = "force_percolation") -> list[int]:
    if axis is None:
        return [ax for ax, (lo, hi) in snap.wall_sides().items() if len(lo) and len(hi)]
    return [axis_index(axis, snap.dim, who)]


def force_threshold(snapshot, axis=None) -> float:
    """Largest ``F`` at which contacts with ``fn >= F`` link the low and the high wall.

    Parameters
    ----------
    snapshot : Snapshot
        One frame with normal forces and wall particles.
    axis : int, str or None
        The axis whose two walls must be linked; ``None`` takes the best over
        the non-periodic axes with walls on both sides (docs/definitions.md §5).

    Returns
    -------
    float
        ``F*`` in force units: the maximum over particle paths from a
        low-wall particle to a high-wall particle (wall-wall contacts never
        count) of the minimum ``fn`` along the path. ``-inf`` when no path
        exists at all; ``+inf`` when one particle belongs to both walls.
        Defined in force units also when every ``fn`` is 0 (then 0.0 where
        a path exists); only ``F* / <fn>`` is undefined there, so the
        ensemble functions skip such frames.

    Notes
    -----
    The bottleneck value between two vertices is the smallest weight on their
    path in a maximum spanning tree (a cut argument), so one
    ``scipy.sparse.csgraph.minimum_spanning_tree`` on rank-transformed
    weights (exact ties, no float arithmetic on fn) answers every F at once.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    fn, _ = mean_fn(snapshot, "force_percolation")
    mask = snapshot.network_mask()
    ci, cj = snapshot.contact_index()
    ci, cj, f = ci[mask], cj[mask], fn[mask]
    levels, inv = np.unique(f, return_inverse=True)
    # Rank weights: the strongest contact gets 2, the weakest 2 + (n_levels - 1);
    # virtual wall edges get 1, lighter than any contact.
    w_c = 2.0 + (levels.size - 1 - inv)
    n = snapshot.n_particles
    low_node, high_node = n, n + 1
    ids = snapshot.particles["id"].to_numpy()
    sides = snapshot.wall_sides()
    best = -np.inf
    for ax in _axis_list(snapshot, axis):
        lo_ids, hi_ids = sides.get(ax, (np.zeros(0), np.zeros(0)))
        lo = np.searchsorted(ids, np.asarray(lo_ids, dtype=np.int64))
        hi = np.searchsorted(ids, np.asarray(hi_ids, dtype=np.int64))
        if lo.size == 0 or hi.size == 0:
            continue
        if np.intersect1d(lo, hi).size:
            return float("inf")
        rows = np.concatenate([ci, np.full(lo.size, low_node), np.full(hi.size, high_node)])
        cols = np.concatenate([cj, lo, hi])
        data = np.concatenate([w_c, np.ones(lo.size + hi.size)])
        g = coo_matrix((data, (rows, cols)), shape=(n + 2, n + 2)).tocsr()
        tree = minimum_spanning_tree(g)
        sym = (tree + tree.T).tocsr()
        _, pred = breadth_first_order(sym, low_node, directed=False, return_predecessors=True)
        if pred[high_node] < 0:
            continue
        # Walk the tree path high -> low (its length is at most n).
        p = pred.tolist()
        path = [high_node]
        while path[-1] != low_node:
            path.append(p[path[-1]])
        nodes = np.asarray(path)
        wts = np.asarray(sym[nodes[:-1], nodes[1:]]).ravel()
        real = wts[wts >= 2.0]
        if real.size == 0:
            return float("inf")
        rank = int(real.max()) - 2  # the weakest contact on the path
        best = max(best, float(levels[levels.size - 1 - rank]))
    return float(best)


def _thresholds(fn_thresholds) -> np.ndarray:
    t = (
        np.linspace(0.0, 2.5, 51)
        if fn_thresholds is None
        else np.atleast_1d(np.asarray(fn_thresholds, dtype=np.float64))
    )
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise bad(
            "fn_thresholds",
            "force_percolation",
            "a 1-D array of finite F / <fn> values",
            fn_thresholds,
        )
    return t


class ForcePaths(Result):
    """Result of :func:`force_percolation` and :func:`max_linearity_path`.

    Attributes
    ----------
    per_frame : pandas.DataFrame
        One row per frame and threshold: ``frame``, ``F_rel`` (``F / <fn>``),
        ``F`` (force units), ``spans`` (bool), and for
        :func:`max_linearity_path` ``r_m`` (NaN where no path spans).
    frame_thresholds : pandas.DataFrame
        One row per frame: ``frame``, ``fn_mean``, ``F_star`` (force units)
        and ``F_star_rel`` (``F* / <fn>``), the largest spanning threshold.
    """

    title = "Force percolation P_F(F) and r_m(F)"

    def __init__(
        self, per_frame: pd.DataFrame, frame_thresholds: pd.DataFrame, params: dict | None = None
    ):
        super().__init__(params)
        self.per_frame = per_frame
        self.frame_thresholds = frame_thresholds

    def to_frame(self) -> pd.DataFrame:
        """One row per threshold ``F_rel``: ``F_rel``, ``F`` (mean over frames, force units),
        ``P_F`` (fraction of frames that span), ``n_frames``, and with
        ``r_m``: ``r_m`` (mean over the frames with a spanning path),
        ``r_m_std``, ``n_paths``."""
        g = self.per_frame.groupby("F_rel", sort=True)
        out = pd.DataFrame(
            {
                "F_rel": g["F_rel"].first(),
                "F": g["F"].mean(),
                "P_F": g["spans"].mean(),
                "n_frames": g.size(),
            }
        )
        if "r_m" in self.per_frame.columns:
            out["r_m"] = g["r_m"].mean()
            out["r_m_std"] = g["r_m"].std(ddof=1)
            out["n_paths"] = g["r_m"].count()
        return out.reset_index(drop=True)

    def summary(self) -> dict:
        ft = self.frame_thresholds
        return {
            "frames": len(ft),
            "F*/<fn> mean": float(ft["F_star_rel"].mean()),
            "thresholds": int(self.per_frame["F_rel"].nunique()),
        }

    def plot(self, ax=None):
        """r_m and P_F against F / <fn> (Fig. S2.2; :func:`contactnet.plot.max_linearity`)."""
        from ..plot import max_linearity

        return max_linearity(self, ax=ax)


def _walled_axes(snap, axis, who: str) -> list[int]:
    """The axes of ``axis`` (``None``: every non-periodic one) with wall particles on both sides."""
    sides = snap.wall_sides()
    return [
        ax
        for ax in _axis_list(snap, axis, who)
        if ax in sides and len(sides[ax][0]) and len(sides[ax][1])
    ]


_NO_WALLS = "no wall particles touching grains on both sides"
_ZERO_FORCES = "all fn = 0 (<fn> = 0: F / <fn> undefined)"


def _paths_frame(index, snap, *, t, axis, with_rm: bool, who: str):
    """One frame: its ``F*`` row and its per-threshold rows; :func:`skip` for a frame
    without grain contacts, without walls on both sides, or whose forces are all zero."""
    fn, mean = mean_fn(snap, who)
    if not np.isfinite(mean):
        return skip(snap, "no grain contacts")
    if not _walled_axes(snap, axis, who):
        # e.g. grains not yet touching the floor: P_F of this frame would be 0 by construction
        return skip(snap, _NO_WALLS + ("" if axis is None else f" of {axis!r}"))
    if not mean > 0:
        return skip(snap, _ZERO_FORCES)
    F = t * mean
    rec = {
        "frame": np.full(t.size, snap.frame),
        "F_rel": t,
        "F": F,
        "spans": np.zeros(t.size, bool),
    }
    if with_rm:
        rec["r_m"] = np.full(t.size, np.nan)
    fstar = force_threshold(snap, axis)
    rec["spans"] = F <= fstar
    if with_rm:
        # Above F* no path exists (r_m undefined): no network to build.
        for q in np.flatnonzero(rec["spans"]):
            v = network(snap, contacts=fn >= F[q], keep_nonpositive=True).threshold(axis)
            rec["r_m"][q] = v if np.isfinite(v) else np.nan
    return (
        {"frame": snap.frame, "fn_mean": mean, "F_star": fstar, "F_star_rel": fstar / mean},
        pd.DataFrame(rec),
    )


def _paths_reduce(results, params: dict) -> ForcePaths:
    return ForcePaths(
        pd.concat([rows for _, rows in results], ignore_index=True),
        pd.DataFrame([f for f, _ in results]),
        params,
    )


def _paths_empty(skips, axis, with_rm: bool, who: str, params: dict) -> ForcePaths:
    """Every frame skipped: a DataError unless some frame was left out for zero forces only
    (then an empty result: the statistics are NaN, and the warning says why)."""
    if not any(s.reason == _ZERO_FORCES for s in skips):
        raise DataError(
            f"{who} needs wall particles touching grains on both sides of a non-periodic axis"
            + ("" if axis is None else f" ({axis!r})")
            + "; no frame has them."
        )
    cols = ["frame", "F_rel", "F", "spans"] + (["r_m"] if with_rm else [])
    return ForcePaths(
        pd.DataFrame({c: pd.Series(dtype=bool if c == "spans" else np.float64) for c in cols}),
        pd.DataFrame(
            {c: pd.Series(dtype=np.float64) for c in ("frame", "fn_mean", "F_star", "F_star_rel")}
        ),
        params,
    )


def _run(data, fn_thresholds, axis, with_rm: bool, progress, n_jobs, client) -> ForcePaths:
    who = "max_linearity_path" if with_rm else "force_percolation"
    t = _thresholds(fn_thresholds)
    params = {"fn_thresholds": f"{t.size} in [{t.min():g}, {t.max():g}]", "axis": axis}
    func = functools.partial(_paths_frame, t=t, axis=axis, with_rm=with_rm, who=who)
    return run_ensemble(
        func,
        data,
        functools.partial(_paths_reduce, params=params),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
        on_empty=functools.partial(
            _paths_empty, axis=axis, with_rm=with_rm, who=who, params=params
        ),
    )


def force_percolation(
    data, fn_thresholds=None, *, axis=None, progress=None, n_jobs=None, client=None
) -> ForcePaths:
    """Plain force-percolation probability P_F(F) (Supplement 2.3, Fig. S2.2).

    A frame percolates at ``F`` when the particles linked by contacts with
    ``fn >= F`` (wall-wall contacts excluded, inclusive threshold) connect a
    particle of the low wall to one of the high wall of ``axis``.

    Parameters
    ----------
    data : Snapshot, Dataset or sequence of Snapshots
    fn_thresholds : array_like, optional
        Thresholds in units of each frame's ``<fn>``; default
        ``0, 0.05, ..., 2.5``.
    axis : int, str or None
        Axis to span; ``None``: any non-periodic axis with walls (docs/definitions.md
        §5, isotropic systems).
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md).

    Returns
    -------
    ForcePaths
        ``.to_frame()``: ``F_rel, F, P_F, n_frames``; ``.frame_thresholds``:
        each frame's exact ``F*``.

    Warns
    -----
    SkippedFramesWarning
        Frames that cannot enter P_F are left out, named in one warning:
        frames without grain contacts, without wall particles on both sides
        (of ``axis``), and frames whose forces are all zero (``<fn> = 0``,
        so ``F / <fn>`` is undefined). When every frame is skipped and some
        for zero forces, the result is empty (its statistics are NaN);
        otherwise a :class:`~contactnet.DataError` says that no frame has walls.

    Examples
    --------
    >>> import contactnet as cn
    >>> res = cn.force_percolation(cn.datasets.load("lammps-compress-2d"), [0.0, 0.5, 5.0])
    >>> res.to_frame()["P_F"].tolist()
    [1.0, 1.0, 0.0]
    """
    return _run(data, fn_thresholds, axis, False, progress, n_jobs, client)


def max_linearity_path(
    data, fn_thresholds=None, *, axis=None, progress=None, n_jobs=None, client=None
) -> ForcePaths:
    """Maximal linearity r_m(F) of the force-percolated subnetworks (Supplement 2.3).

    ``r_m(F)`` is the widest-path value between the low-wall and the
    high-wall contacts (the maximum over directed contact paths of the
    minimum triplet linearity on the path) in the linearity network of the
    contacts with ``fn >= F``; the search is
    ``LinearityNetwork(snapshot, contacts=fn >= F, keep_nonpositive=True).threshold(axis)``,
    the same algorithm as the percolation threshold (docs/definitions.md §6, §10).
    r_m is dimensionless in [-1, 1] and non-increasing in F; it is undefined
    (NaN) where no path spans, which is exactly where P_F = 0 for that frame.

    Parameters
    ----------
    data, fn_thresholds, axis, progress, n_jobs, client
        As in :func:`force_percolation`.

    Returns
    -------
    ForcePaths
        ``.to_frame()``: ``F_rel, F, P_F, n_frames, r_m, r_m_std, n_paths``
        (``r_m`` averaged over the frames with a spanning path). Frames are
        skipped as in :func:`force_percolation` (one
        :class:`~contactnet.SkippedFramesWarning`).

    Examples
    --------
    >>> import contactnet as cn
    >>> t = cn.max_linearity_path(cn.datasets.load("lattice-2d")[0], [0.0]).to_frame()
    >>> float(t["r_m"].iloc[0])  # straight rows of the lattice span
    1.0
    """
    return _run(data, fn_thresholds, axis, True, progress, n_jobs, client)
