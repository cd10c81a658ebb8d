"""Linearity percolation statistics over an ensemble (docs/definitions.md §6, §7)."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pandas as pd

from .._args import (
    AXES,
    axis_index,
    bad,
    check_fraction,
    check_n_jobs,
    check_n_threads,
    check_r_grid,
    check_seed,
    check_seeds,
)
from ..errors import NoWallsWarning
from ..graph import LinearityNetwork
from ._ensemble import Skip, run_ensemble, skip
from ._result import Result

__all__ = ["PercolationResult", "percolation"]


#: The three averages of the mean cluster force (docs/definitions.md §8): the mean over the sampled
#: clusters of each cluster's own mean fn (the paper's "average cluster force"), the size-weighted
#: pooled mean (sum of fn over the clusters / sum of their sizes) and the mean over the distinct
#: contacts of the union of the clusters.
AVERAGES = ("cluster", "pooled", "union")


def force_sums(sums) -> dict:
    """Numerators and denominators of the three F̄n averages of one sweep's
    :class:`~contactnet.graph.SweepSums` (every cluster, spanning included).

    ``cluster``: sum over the clusters of ``fn_sum / size`` and their number;
    ``pooled``: sum of ``fn_sum`` and of ``size`` over the clusters;
    ``union``: ``union_fn`` and ``union_contacts``. Arrays of shape (K,).
    """
    out = {
        "cluster": (sums.fn_cluster_sum, sums.n_all),
        "pooled": (sums.fn_pooled_sum, sums.size_pooled),
        "union": (sums.union_fn, sums.union_contacts),
    }
    if not sums.forces:
        out = {k: (np.full(num.shape, np.nan), den) for k, (num, den) in out.items()}
    return out


def _force_columns(out: dict, sums: dict, tag: str) -> None:
    for avg, (num, den) in sums.items():
        out[f"fn{tag}_{avg}_sum"] = np.asarray(num, dtype=np.float64)
        out[f"fn{tag}_{avg}_count"] = np.asarray(den, dtype=np.int64)


def _span_axes(snap, net, axis) -> tuple[dict, list]:
    """r* per non-periodic axis (path criterion) and the axes whose spanning counts."""
    ax = None if axis is None else axis_index(axis, snap.dim, "percolation")
    with (
        warnings.catch_warnings()
    ):  # the table's -inf per axis; r_star in config_stats warns when it is -inf
        warnings.simplefilter("ignore", NoWallsWarning)
        per_axis = net.thresholds("path")
    return per_axis, (sorted(per_axis) if ax is None else [ax])


def wants_strong(seeds, strong) -> bool:
    """Whether the strong-seed sums are computed: ``strong=True``, or ``None`` with ``seeds="strong"``."""
    is_strong = isinstance(seeds, str) and seeds == "strong"
    return bool(strong) if strong is not None else is_strong


def workers(data, n_jobs, n_threads, who: str) -> tuple[int, int]:
    """``(n_jobs, n_threads)`` of an ensemble analysis: processes over configurations and
    threads over the seeds inside each one.

    ``n_threads`` given: both as given. Not given (None) and ``data`` one
    configuration (a Snapshot, a callable, or a collection of length 1):
    the ``n_jobs`` workers become threads inside it (processes over one
    configuration would leave all but one idle). Otherwise one thread.
    """
    from ..tables import Snapshot

    n_jobs = check_n_jobs(n_jobs, who)
    if n_threads is not None:
        return n_jobs, check_n_threads(n_threads, who)
    single = isinstance(data, Snapshot) or (callable(data) and not hasattr(data, "__iter__"))
    if not single and hasattr(data, "__len__") and not isinstance(data, str | bytes):
        single = len(data) == 1
    return (1, n_jobs) if single else (n_jobs, 1)


def config_sweeps(
    index: int, snap, net, *, r, seeds, seed_fraction, seed, axis, strong=None, n_threads=1
):
    """The accumulated sweeps (:meth:`LinearityNetwork.accumulate`, ``n_threads`` threads) of configuration
    ``index``: the seeds asked for (drawn from ``SeedSequence([seed, index])``) and, when :func:`wants_strong`,
    the strong seeds (the same sums when ``seeds="strong"``); the second is None without forces or when not
    wanted."""
    rs = np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))
    _, axes = _span_axes(snap, net, axis)
    sums = net.accumulate(
        r, seeds, seed_fraction=seed_fraction, seed=rs, axes=axes, n_threads=n_threads
    )
    strong_sums = None
    if snap.has_forces and wants_strong(seeds, strong):
        is_strong = isinstance(seeds, str) and seeds == "strong"
        strong_sums = (
            sums if is_strong else net.accumulate(r, "strong", axes=axes, n_threads=n_threads)
        )
    return sums, strong_sums


def config_stats(snap, net, sums, strong, *, r, axis) -> dict:
    """Everything percolation needs from one configuration's :func:`config_sweeps` (small arrays only);
    the ``_strong`` force columns are NaN (count 0) when ``strong`` is None."""
    ax = None if axis is None else axis_index(axis, snap.dim, "percolation")
    per_axis, _ = _span_axes(snap, net, axis)
    out = {
        "frame": snap.frame,
        "dim": snap.dim,
        "n_particles": int(np.count_nonzero(~snap.particles["wall"].to_numpy())),
        "r_star": net.threshold(
            ax
        ),  # the best of per_axis over the requested axes (searched once)
        "r_star_axes": {AXES[a]: float(v) for a, v in per_axis.items()},
        "n_seeds": sums.n_seeds,
        "n_clusters": sums.n_clusters,
        "n_spanning": sums.n_spanning,
        "sum_s": sums.sum_s,
        "sum_s2": sums.sum_s2,
        "sum_rg": sums.sum_rg,
        "N": sums.union_particles,
    }
    K = np.asarray(r).size
    nan = {avg: (np.full(K, np.nan), np.zeros(K, np.int64)) for avg in AVERAGES}
    _force_columns(out, force_sums(sums) if snap.has_forces else nan, "")
    _force_columns(out, force_sums(strong) if strong is not None else nan, "_strong")
    return out


def config_frame(index: int, snap, *, r, seeds, seed_fraction, seed, axis, strong, n_threads=1):
    """``(network, sums of the seeds asked for, percolation's stats)`` of one configuration.

    An empty frame (no network contacts) is skipped: a :class:`Skip` instead.
    Shared by :func:`percolation` and :func:`contactnet.mean_force`, whose
    null model needs the network and the seeds as well.
    """
    if not snap.network_mask().any():
        return skip(snap, "no grain contacts")
    net = LinearityNetwork(snap)
    sums, strong_sums = config_sweeps(
        index,
        snap,
        net,
        r=r,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        strong=strong,
        n_threads=n_threads,
    )
    return net, sums, config_stats(snap, net, sums, strong_sums, r=r, axis=axis)


def _one_config(index: int, snap, **kw) -> dict | Skip:
    """Everything percolation needs from one configuration (small arrays only); an empty frame is skipped."""
    got = config_frame(index, snap, **kw)
    return got if isinstance(got, Skip) else got[2]


def mean_column(tag: str, average: str) -> str:
    """Column of a mean cluster force: ``fn_mean`` + ``tag`` (``""`` or ``"_strong"``) + ``_<average>``
    except for the per-cluster average (``fn_mean``, ``fn_mean_strong``)."""
    return f"fn_mean{tag}" if average == "cluster" else f"fn_mean{tag}_{average}"


def _ratio(num: np.ndarray, den: np.ndarray):
    """Pooled ratio sum(num)/sum(den) over configurations (axis 0) and its standard error.

    The error is the usual linearised (delta-method) estimate for a ratio of
    means, ``sqrt(sum((num - R den)^2) / (n (n - 1))) / mean(den)``; NaN with
    fewer than two configurations or a zero denominator.
    """
    n = num.shape[0]
    sn, sd = num.sum(axis=0), den.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        R = np.where(sd > 0, sn / np.where(sd > 0, sd, 1), np.nan)
        if n < 2:
            return R, np.full_like(R, np.nan)
        resid = num - R[None, :] * den
        se = np.sqrt((resid**2).sum(axis=0) / (n * (n - 1))) / (sd / n)
    return R, np.where(sd > 0, se, np.nan)


class PercolationResult(Result):
    """Result of :func:`percolation`.

    Attributes
    ----------
    r : ndarray
        The linearities (ascending).
    per_config : pandas.DataFrame
        One row per configuration and r: ``config``, ``frame``, ``dim``,
        ``n_particles`` (non-wall particles), ``r``,
        ``r_star``, ``P`` (1.0 when ``r_star >= r``), ``n_seeds``,
        ``n_clusters`` (non-spanning sampled clusters), ``n_spanning``,
        ``sum_s``, ``sum_s2``, ``S``, ``S_site``, ``N``, ``sum_rg``, ``Rg``,
        and the sums of the three averages of the mean cluster force
        (docs/definitions.md §8) for the seeds asked for and for the strong
        seeds (NaN sums, counts 0, unless ``params["strong"]``; see
        :func:`percolation`'s ``strong``): ``fn_<avg>_sum`` / ``fn_<avg>_count`` and
        ``fn_strong_<avg>_sum`` / ``fn_strong_<avg>_count`` with ``<avg>``
        ``cluster`` (sum over the clusters of each one's mean fn / number of
        clusters, spanning ones included), ``pooled`` (sum of fn over the
        clusters / sum of their sizes) or ``union`` (sum of fn / number of
        the distinct contacts of the union of the clusters), and the
        configuration's ratios ``fn_mean`` (per-cluster), ``fn_mean_pooled``,
        ``fn_mean_union`` and ``fn_mean_strong``, ``fn_mean_strong_pooled``,
        ``fn_mean_strong_union``.
    thresholds : ndarray
        r* of each configuration (path criterion, best over the requested
        axes; ``-inf`` where nothing spans).
    threshold_table : pandas.DataFrame
        ``config``, ``frame``, ``dim``, ``n_particles``, ``r_star`` and
        ``r_star_<axis>`` per non-periodic axis.
    params : dict
        ``r``, ``seeds`` (``"explicit"`` for given contacts),
        ``seed_fraction``, ``seed``, ``axis`` and ``strong`` (whether the
        strong-seed columns were computed) of the run.
    """

    title = "PercolationResult: linearity percolation"

    def __init__(self, r, per_config: pd.DataFrame, threshold_table: pd.DataFrame, params: dict):
        super().__init__(params)
        self.r = np.asarray(r)
        self.per_config = per_config
        self.threshold_table = threshold_table
        self.thresholds = threshold_table["r_star"].to_numpy()

    @property
    def n_configs(self) -> int:
        return len(self.thresholds)

    def to_frame(self) -> pd.DataFrame:
        """Statistics per r aggregated over configurations, with standard errors.

        Columns ``r``, ``P`` (fraction of configurations with ``r* >= r``;
        error ``sqrt(P(1-P)/n)``), ``S`` (``sum s^2 n_s / sum s n_s`` over the
        non-spanning sampled clusters pooled over configurations), ``S_site``
        (mean ``s`` over those clusters), ``N`` (mean over configurations of
        the number of distinct particles in the union of all sampled
        clusters), ``Rg`` (mean radius of gyration of the non-spanning
        clusters), ``fn_mean`` / ``fn_mean_strong`` (the mean cluster force
        of the seeds asked for / the strong seeds, NaN unless
        ``params["strong"]``: the mean over the sampled
        clusters of every configuration, spanning ones included, of each
        cluster's own mean fn, pooled as ``sum of cluster means / number of
        clusters``), ``fn_mean_pooled`` / ``fn_mean_strong_pooled`` (sum of
        fn over the clusters / sum of their sizes), ``fn_mean_union`` /
        ``fn_mean_strong_union`` (mean fn over the distinct contacts of the
        union of the clusters; the ``fn_mean`` of earlier versions),
        ``n_clusters`` (mean number of
        non-spanning clusters per configuration), each with ``<name>_err``,
        and ``n_configs``.
        """
        pc = self.per_config
        K = self.r.size
        n = self.n_configs

        def mat(col):
            return pc[col].to_numpy(dtype=np.float64).reshape(n, K)

        def mean_err(col):
            m = mat(col)
            return m.mean(axis=0), (
                m.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(K, np.nan)
            )

        out = {"r": self.r}
        P = mat("P").mean(axis=0)
        out["P"], out["P_err"] = P, np.sqrt(P * (1 - P) / n)
        out["S"], out["S_err"] = _ratio(mat("sum_s2"), mat("sum_s"))
        out["S_site"], out["S_site_err"] = _ratio(mat("sum_s"), mat("n_clusters"))
        out["N"], out["N_err"] = mean_err("N")
        out["Rg"], out["Rg_err"] = _ratio(mat("sum_rg"), mat("n_clusters"))
        for tag in ("", "_strong"):
            for avg in AVERAGES:
                name = mean_column(tag, avg)
                out[name], out[f"{name}_err"] = _ratio(
                    mat(f"fn{tag}_{avg}_sum"), mat(f"fn{tag}_{avg}_count")
                )
        out["n_clusters"], out["n_clusters_err"] = mean_err("n_clusters")
        out["n_configs"] = np.full(K, n, np.int64)
        return pd.DataFrame(out)

    def summary(self) -> dict:
        """Configurations, the r grid, and the mean and median exact threshold r* (P = 1/2 at the median)."""
        thr = self.thresholds[np.isfinite(self.thresholds)]
        return {
            "configs": self.n_configs,
            "r values": self.r.size,
            "r min": float(self.r.min()),
            "r max": float(self.r.max()),
            "mean r*": float(thr.mean()) if thr.size else float("nan"),
            "median r*": float(np.median(thr)) if thr.size else float("nan"),
            "never span": int(self.n_configs - thr.size),
        }

    def plot(self, kind: str = "P", ax=None):
        """P(r) (``kind="P"``) or S(r) (``kind="S"``) with :mod:`contactnet.plot`; return the Axes."""
        from ..plot import cluster_size, percolation_probability

        if kind == "P":
            return percolation_probability(self.to_frame(), ax=ax)
        if kind == "S":
            return cluster_size(self.to_frame(), ax=ax)
        raise bad("kind", "PercolationResult.plot", "'P' or 'S'", kind)


def _config_rows(k: int, res: dict, r: np.ndarray) -> pd.DataFrame:
    """The ``per_config`` rows of configuration ``k`` (one per r) from its :func:`_one_config` sums."""
    K = r.size

    def ratio(num, den):
        return np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)

    return pd.DataFrame(
        {
            "config": np.full(K, k, np.int64),
            "frame": np.full(K, res["frame"], np.int64),
            "dim": np.full(K, res["dim"], np.int64),
            "n_particles": np.full(K, res["n_particles"], np.int64),
            "r": r,
            "r_star": np.full(K, res["r_star"]),
            "P": (res["r_star"] >= r).astype(np.float64),
            "n_seeds": np.full(K, res["n_seeds"], np.int64),
            "n_clusters": res["n_clusters"].astype(np.int64),
            "n_spanning": res["n_spanning"].astype(np.int64),
            "sum_s": res["sum_s"],
            "sum_s2": res["sum_s2"],
            "S": ratio(res["sum_s2"], res["sum_s"]),
            "S_site": ratio(res["sum_s"], res["n_clusters"]),
            "N": res["N"].astype(np.int64),
            "sum_rg": res["sum_rg"],
            "Rg": ratio(res["sum_rg"], res["n_clusters"]),
            **{
                k: v
                for tag in ("", "_strong")
                for avg in AVERAGES
                for k, v in (
                    (f"fn{tag}_{avg}_sum", res[f"fn{tag}_{avg}_sum"]),
                    (f"fn{tag}_{avg}_count", res[f"fn{tag}_{avg}_count"].astype(np.int64)),
                    (
                        mean_column(tag, avg),
                        ratio(res[f"fn{tag}_{avg}_sum"], res[f"fn{tag}_{avg}_count"]),
                    ),
                )
            },
        }
    )


def percolation(
    data,
    r=None,
    *,
    seeds="random",
    seed_fraction: float = 0.1,
    seed: int = 0,
    axis=None,
    strong: bool | None = None,
    progress=None,
    n_jobs: int | None = None,
    client=None,
    n_threads: int | None = None,
) -> PercolationResult:
    """Linearity percolation probability and cluster statistics (docs/definitions.md §6, §7).

    Parameters
    ----------
    data : Snapshot, Dataset or iterable
        Configurations: Snapshots, or zero-argument picklable callables that
        return one (called inside the worker, e.g.
        ``functools.partial(rgg, L, seed=s)``).
    r : array_like of float, optional
        Linearities in [0, 1]; default 101 values ``numpy.linspace(0, 1, 101)``.
        Sorted and made unique.
    seeds : {"random", "strong", "walls"} or array_like
        Seed contacts of the sampled statistics (see
        :meth:`LinearityNetwork.seed_rows`).
    seed_fraction : float
        Fraction of contacts drawn as random seeds, in (0, 1].
    seed : int
        Random seed; configuration ``k`` draws from
        ``numpy.random.SeedSequence([seed, k])``, so serial, ``n_jobs`` and
        Dask runs give the same numbers.
    axis : int, str or None
        Axis whose spanning counts; ``None``: any non-periodic axis.
    strong : bool or None
        Also the mean cluster forces of the strong seeds (``fn >= <fn>``),
        the ``fn_mean_strong*`` columns: ``None`` (default) only when
        ``seeds="strong"`` (then they are the same sweep, at no cost),
        ``True`` always (one more sweep per configuration, from about a
        third of the contacts; :func:`mean_force` asks for it), ``False``
        never. Columns not computed are NaN (counts 0).
    progress : bool or None
        Progress bar over configurations.
    n_jobs : int, optional
        Local worker processes over the configurations (see
        :func:`map_configs`); with a single configuration (a Snapshot, or
        data of length 1) and no ``n_threads``, threads over its seeds
        instead.
    client : dask.distributed.Client, optional
        Run the configurations on a Dask cluster (for the seeds of one huge
        configuration on Dask, :meth:`LinearityNetwork.accumulate` takes a
        ``client``).
    n_threads : int, optional
        Threads over the seeds inside each configuration (``None``: 1, or
        ``n_jobs`` for a single configuration; -1: one per CPU). Use
        ``n_jobs x n_threads`` at most the cores. The numbers do not depend
        on it, bit for bit (:meth:`LinearityNetwork.accumulate`;
        docs/performance.md, "Seeds in parallel").

    Returns
    -------
    PercolationResult

    Examples
    --------
    >>> import contactnet as cn
    >>> res = cn.percolation(cn.datasets.load("lattice-2d"), r=[0.5, 0.9, 1.0])
    >>> res.thresholds.tolist()  # three lattice frames: straight wall-to-wall lines
    [1.0, 1.0, 1.0]
    >>> res.to_frame()["P"].tolist()
    [1.0, 1.0, 1.0]

    Notes
    -----
    P(r) is exact for every r: it is the fraction of configurations whose
    threshold r* (the widest low-wall -> high-wall path, the paper's
    wall-seeded subgraphs) is ``>= r``. The sampled statistics (S, S_site,
    Rg, n_clusters) exclude clusters spanning the chosen axes; N uses the
    union of all sampled clusters; the mean cluster forces count every
    cluster, spanning ones included (docs/definitions.md §8). The clusters
    come from :meth:`LinearityNetwork.accumulate` (the per-r sums of
    :meth:`LinearityNetwork.sweep` without its per-seed arrays: memory
    O(contacts + len(r)) per configuration, not O(seeds x len(r))).

    Frames without network contacts are left out of every statistic, with
    one :class:`~contactnet.SkippedFramesWarning` naming them. Frames with
    no wall particles on a side of an axis stay in with ``r* = -inf``
    (nothing spans: P = 0 there), with one :class:`~contactnet.NoWallsWarning`
    naming them and what to pass.
    """
    who = "percolation"
    r = check_r_grid(r, who, default=np.linspace(0.0, 1.0, 101))
    seeds = check_seeds(seeds, who)
    seed_fraction = check_fraction(seed_fraction, who)
    if not isinstance(check_seed(seed, who), int):
        raise bad(
            "seed",
            who,
            "an int >= 0 (configuration k draws from SeedSequence([seed, k]))",
            seed,
            cls=TypeError,
        )
    if axis is not None:
        axis_index(axis, 3, who)  # early; each configuration checks it against its own dimension
    if strong is not None and not isinstance(strong, bool | np.bool_):
        raise bad("strong", who, "True, False or None", strong, cls=TypeError)
    n_jobs, n_threads = workers(data, n_jobs, n_threads, who)
    func = functools.partial(
        _one_config,
        r=r,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        axis=axis,
        strong=strong,
        n_threads=n_threads,
    )
    # frames without network contacts are left out (one SkippedFramesWarning); frames without walls
    # stay in (r* = -inf there, one NoWallsWarning)
    results = run_ensemble(
        func, data, list, who=who, n_jobs=n_jobs, client=client, progress=progress
    )
    if not results:
        raise bad("data", who, "one or more configurations", data)
    params = {
        "r": r,
        "seeds": seeds if isinstance(seeds, str) else "explicit",
        "seed_fraction": seed_fraction,
        "seed": seed,
        "axis": axis,
        "strong": wants_strong(seeds, strong),
    }
    return percolation_result(results, r, params)


def percolation_result(results: list, r: np.ndarray, params: dict) -> PercolationResult:
    """The :class:`PercolationResult` of the per-configuration :func:`config_stats` dicts."""
    with np.errstate(invalid="ignore", divide="ignore"):
        blocks = [_config_rows(k, res, r) for k, res in enumerate(results)]
    trows = [
        {
            "config": k,
            "frame": res["frame"],
            "dim": res["dim"],
            "n_particles": res["n_particles"],
            "r_star": res["r_star"],
            **{f"r_star_{a}": v for a, v in res["r_star_axes"].items()},
        }
        for k, res in enumerate(results)
    ]
    return PercolationResult(r, pd.concat(blocks, ignore_index=True), pd.DataFrame(trows), params)
