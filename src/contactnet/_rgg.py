"""Random geometric graphs (RGG) as contact networks (Supplement section 4).

A random geometric graph is ``N`` points uniform in a box, two points joined
when they are at most the connection distance ``R`` apart. The paper uses it
as a control: linearity percolation appears in an RGG with no forces, no
friction and no mechanical equilibrium, so it comes from the topology of the
contact network. :func:`rgg` returns one such graph as a :class:`Snapshot`
so that the whole engine (linearity network, percolation, clusters) runs on
it unchanged. :func:`rgg_ensemble` runs percolation over ensembles of them
at several sizes, for :func:`contactnet.finite_size_scaling` (this module
produces tables like ``dem``: the analysis layers never import it, it
imports them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from ._args import AXES
from .errors import ParameterError
from .tables import Box, Snapshot

__all__ = ["RGGEnsemble", "connection_distance", "expected_mean_degree", "rgg", "rgg_ensemble"]


def _unit_ball_volume(dim: int) -> float:
    return math.pi if dim == 2 else 4.0 * math.pi / 3.0


def connection_distance(density: float, mean_degree: float, dim: int = 2) -> float:
    """Connection distance ``R`` that gives ``mean_degree`` at ``density``.

    Solves ``<k> = rho pi R^2`` (2-D, the paper's eq. S16) or
    ``<k> = rho (4/3) pi R^3`` (3-D), the mean degree of an infinite (or
    periodic) Poisson RGG.

    Parameters
    ----------
    density : float
        Number density ``rho`` of points, per unit area (2-D) or volume (3-D)
        of the length unit the coordinates are in.
    mean_degree : float
        Mean number of connections per point, ``<k>``.
    dim : {2, 3}

    Returns
    -------
    float
        ``R`` in the length unit of ``density``.

    Examples
    --------
    >>> round(connection_distance(0.6363, 6.0), 4)
    1.7325
    """
    return (mean_degree / (density * _unit_ball_volume(dim))) ** (1.0 / dim)


def _pair_probability(r: float, dim: int) -> float:
    # Probability that two independent uniform points of the unit square
    # (cube) are at most r <= 1 apart: the integral over the ball of radius r
    # of the product of the triangular densities (1 - |u_i|) of the
    # coordinate differences.
    if dim == 2:
        return math.pi * r**2 - 8.0 / 3.0 * r**3 + 0.5 * r**4
    return 4.0 * math.pi / 3.0 * r**3 - 1.5 * math.pi * r**4 + 1.6 * r**5 - r**6 / 6.0


def expected_mean_degree(
    L: float,
    *,
    mean_degree: float = 6.0,
    density: float = 0.6363,
    periodic: bool | Sequence[bool] = False,
    dim: int = 2,
    n_points: int | None = None,
) -> float:
    """Expected mean degree of a fixed-``N`` RGG from :func:`rgg`.

    With ``N`` points uniform in a box of side ``L R`` the expected degree of
    a point is ``(N - 1) p``, ``p`` the probability that two uniform points are
    within ``R``. Periodic along every axis, ``p = <k> / (rho (L R)^d)``;
    with no periodic axis, ``p`` is the exact square (cube) result
    ``pi t^2 - 8/3 t^3 + t^4/2`` (2-D) or
    ``4/3 pi t^3 - 3/2 pi t^4 + 8/5 t^5 - t^6/6`` (3-D) with ``t = 1/L``,
    smaller because points near the edges lose neighbours. Mixed periodicity
    is not covered.

    Parameters
    ----------
    L : float
        Box side in units of ``R``; ``L >= 1`` when not periodic.
    mean_degree, density, periodic, dim
        As for :func:`rgg`.
    n_points : int, optional
        Number of points; default ``round(density (L R)^d)`` as in :func:`rgg`.

    Returns
    -------
    float
        Expected mean degree (connections per point).
    """
    per = np.broadcast_to(np.asarray(periodic, dtype=bool), (dim,))
    R = connection_distance(density, mean_degree, dim)
    n = round(density * (L * R) ** dim) if n_points is None else int(n_points)
    if per.all():
        p = _unit_ball_volume(dim) / L**dim
    elif not per.any():
        if L < 1:
            raise ParameterError(
                f"The 'L' parameter of expected_mean_degree must be >= 1 without periodic axes. Got {L} instead."
            )
        p = _pair_probability(1.0 / L, dim)
    else:
        raise ParameterError(
            "expected_mean_degree covers fully periodic or fully non-periodic boxes only."
        )
    return (n - 1) * p


def rgg(
    L: float,
    *,
    density: float = 0.6363,
    mean_degree: float = 6.0,
    periodic: bool | Sequence[bool] = False,
    dim: int = 2,
    seed=None,
    boundary: float = 1.0,
    n_points: str = "fixed",
    frame: int = 0,
) -> Snapshot:
    """A random geometric graph as a contact-network snapshot.

    ``N`` points are placed uniformly at random in a square (``dim=2``) or
    cube (``dim=3``) of side ``L R``; every pair at distance ``<= R`` is a
    contact. ``R`` solves ``mean_degree = density pi R^2`` (2-D, the paper's
    eq. S16) or ``mean_degree = density 4/3 pi R^3`` (3-D).

    Parameters
    ----------
    L : float
        Side of the box in units of the connection distance ``R`` (the
        paper's Fig. S4 sizes: 10, 20, 40, 80, ...).
    density : float
        Number density ``rho`` of points (the paper's 0.6363). It sets the
        length unit of the coordinates (``R = 1.7325`` for the defaults);
        the graph's statistics depend on ``L`` and ``mean_degree`` only,
        since ``rho R^d`` is fixed by ``mean_degree``.
    mean_degree : float
        Mean number of connections per point ``<k>`` of the infinite graph
        (the paper's 6). A finite non-periodic box has a slightly smaller
        mean degree (points near its edges lose neighbours); see
        :func:`expected_mean_degree`.
    periodic : bool or sequence of bool
        Periodicity per axis (a bool applies to every axis). Pairs are then
        found through the minimum image. Spanning is defined only along
        non-periodic axes, so a percolation study needs at least one; e.g.
        ``periodic=(True, False)`` spans along y with x periodic.
    dim : {2, 3}
        Dimension.
    seed : int, numpy.random.Generator or None
        Random seed; the same seed gives the same graph.
    boundary : float
        Thickness of the boundary layers, in units of ``R``. On every
        non-periodic axis the points within ``boundary * R`` of the low face
        form the low wall side, those within it of the high face the high
        side (stored in the ``wall_side`` column, bit ``2*axis`` low and
        ``2*axis + 1`` high, see :meth:`Snapshot.wall_sides`); a point in a
        corner belongs to both of its faces. The default 1 takes the points
        whose connection disc crosses the face, i.e. that would be connected
        to a point just outside: the RGG analogue of a grain touching a
        wall. A cluster spans when it has a contact with an endpoint on each
        side. The points stay ``wall=False`` so that no connection of the
        graph is dropped (the engine ignores wall-wall contacts).
    n_points : {"fixed", "poisson"}
        ``"fixed"`` (default): ``N = round(density (L R)^d)``, the paper's
        "number of points ... found using the values of rho and the area".
        ``"poisson"``: ``N`` drawn from a Poisson law of that mean (a
        Poisson point process).
    frame : int
        Frame id of the snapshot.

    Returns
    -------
    Snapshot
        Particles ``id = 0 .. N-1`` at the points, each with radius ``R/2``
        (so two particles touch exactly when their points are connected, the
        overlap is ``R - distance >= 0`` and the contact point, midway through
        the overlap, is the midpoint of the pair); contacts are the
        connections, with unit normals from the positions and ``fn`` / ``ft``
        NaN (an RGG has no forces). ``source`` records the parameters.

    Raises
    ------
    ValueError
        On a non-positive ``L``, ``density``, ``mean_degree`` or ``boundary``,
        ``dim`` not 2 or 3, or an unknown ``n_points``.

    Examples
    --------
    >>> import contactnet as cn
    >>> g = cn.rgg(10, seed=1)
    >>> g.n_particles
    191
    >>> sorted(g.wall_sides())
    [0, 1]
    """
    if dim not in (2, 3):
        raise ParameterError(f"The 'dim' parameter of rgg must be 2 or 3. Got {dim!r} instead.")
    for name, v in (
        ("L", L),
        ("density", density),
        ("mean_degree", mean_degree),
        ("boundary", boundary),
    ):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(
                f"The '{name}' parameter of rgg must be a positive number. Got {v!r} instead."
            )
    if n_points not in ("fixed", "poisson"):
        raise ParameterError(
            f"The 'n_points' parameter of rgg must be 'fixed' or 'poisson'. Got {n_points!r} instead."
        )
    per = np.broadcast_to(np.asarray(periodic, dtype=bool), (dim,)).copy()
    rng = np.random.default_rng(seed)
    R = connection_distance(density, mean_degree, dim)
    side = float(L) * R
    mean_n = density * side**dim
    n = round(mean_n) if n_points == "fixed" else int(rng.poisson(mean_n))

    x = rng.random((n, dim)) * side
    # cKDTree's torus needs coordinates in [0, side); rounding of u * side can
    # reach side itself.
    x = np.minimum(x, np.nextafter(side, 0.0))
    tree = cKDTree(x, boxsize=np.where(per, side, np.inf)) if per.any() else cKDTree(x)
    pairs = tree.query_pairs(R, output_type="ndarray")

    ids = np.arange(n, dtype=np.int64)
    parts: dict[str, np.ndarray] = {"id": ids}
    for k in range(dim):
        parts[AXES[k]] = x[:, k]
    parts["radius"] = np.full(n, R / 2.0)
    bits = np.zeros(n, dtype=np.int8)
    width = boundary * R
    for ax in range(dim):
        if per[ax]:
            continue
        bits |= ((x[:, ax] <= width).astype(np.int8) << (2 * ax)).astype(np.int8)
        bits |= ((x[:, ax] >= side - width).astype(np.int8) << (2 * ax + 1)).astype(np.int8)
    parts["wall_side"] = bits
    particles = pd.DataFrame(parts)
    contacts = pd.DataFrame({"i": pairs[:, 0].astype(np.int64), "j": pairs[:, 1].astype(np.int64)})
    box = Box(np.zeros(dim), np.full(dim, side), per)
    source = (
        f"rgg(L={L:g}, density={density:g}, mean_degree={mean_degree:g}, dim={dim}, "
        f"periodic={per.tolist()}, boundary={boundary:g}, n_points={n_points}, seed={seed!r})"
    )
    return Snapshot.from_pandas(particles, contacts, box, frame, source=source)


# -------------------------------------------------------------- ensembles
def _rgg_seed(seed: int, L: float, index: int) -> int:
    # The graph of configuration `index` at size L: a seed from (seed, L,
    # index) alone, so every backend and every run builds the same graph.
    ss = np.random.SeedSequence([int(seed), round(float(L) * 1000), int(index)])
    return int(ss.generate_state(1, np.uint64)[0])


def _threshold_only(index: int, snap, *, axis) -> dict:
    # The exact threshold r* of one configuration, as percolation's threshold
    # table has it (path criterion, best over the requested axes), without the
    # sampled cluster statistics, which cost several times more.
    from .graph import LinearityNetwork

    net = LinearityNetwork(snap)
    per_axis = net.thresholds("path")
    return {
        "r_star": net.threshold(axis),  # best of per_axis over the axes (searched once)
        **{f"r_star_{AXES[a]}": float(v) for a, v in per_axis.items()},
        "n_particles": snap.n_particles,
    }


class RGGEnsemble(Mapping):
    """RGG ensembles at several sizes: ``L -> PercolationResult``.

    A read-only mapping, ordered by ``L``, to the percolation results of the
    configurations with sampled statistics, carrying also the thresholds of
    every configuration and what :func:`contactnet.finite_size_scaling` needs.

    Attributes
    ----------
    thresholds : dict
        ``L -> DataFrame`` with ``config``, ``r_star``, ``r_star_<axis>`` and
        ``n_particles`` for every configuration (those with sampled
        statistics first, the same graphs as in the PercolationResult).
    n_particles : dict
        ``L -> N``, mean points per configuration.
    dim : int
    params : dict
        The arguments of :func:`rgg_ensemble`.
    timings : dict
        ``L -> (seconds for the sampled statistics, seconds for the
        thresholds-only configurations)`` of wall time.
    """

    def __init__(self, results, thresholds, n_particles, dim, params, timings):
        self._results = dict(sorted(results.items()))
        self.thresholds = dict(sorted(thresholds.items()))
        self.n_particles = dict(n_particles)
        self.dim = int(dim)
        self.params = params
        self.timings = dict(timings)

    def __getitem__(self, L):
        return self._results[L]

    def __iter__(self):
        return iter(self._results)

    def __len__(self):
        return len(self._results)

    def to_frame(self) -> pd.DataFrame:
        """The tidy input of :func:`contactnet.finite_size_scaling`: per-configuration
        rows of every size (``L``, ``dim``, ``n_particles``, ``r_star``; ``r``
        and the sampled sums for the configurations that have them, ``r`` NaN
        for the others)."""
        parts = []
        for L, th in self.thresholds.items():
            pc = self._results[L].per_config
            have = set(pc["config"].unique().tolist())
            stats = pc.drop(columns=["r_star", "n_particles", "dim"], errors="ignore").merge(
                th, on="config", how="left"
            )
            rest = th[~th["config"].isin(have)].assign(r=np.nan)
            parts.append(pd.concat([stats, rest], ignore_index=True).assign(L=L, dim=self.dim))
        return pd.concat(parts, ignore_index=True)

    def scaling(self, **kwargs):
        """:func:`contactnet.finite_size_scaling` of every configuration of every size.

        Returns the ``ScalingResult`` of :func:`contactnet.finite_size_scaling`.
        """
        from .analysis import finite_size_scaling

        return finite_size_scaling(self.to_frame(), **kwargs)

    def __repr__(self) -> str:
        sizes = ", ".join(
            f"{L:g}: {len(self.thresholds[L])} ({r.n_configs} with statistics)"
            for L, r in self._results.items()
        )
        return f"<RGGEnsemble dim={self.dim} configs per L {{{sizes}}}>"


def rgg_ensemble(
    sizes,
    n_configs,
    *,
    n_stats=None,
    r=None,
    seed: int = 0,
    density: float = 0.6363,
    mean_degree: float = 6.0,
    dim: int = 2,
    periodic=False,
    boundary: float = 1.0,
    n_points: str = "fixed",
    seeds="random",
    seed_fraction: float = 0.1,
    axis=None,
    n_jobs: int | None = None,
    client=None,
    progress=None,
) -> RGGEnsemble:
    """Linearity percolation of random-geometric-graph ensembles at several sizes.

    For each ``L`` in ``sizes``, ``n_configs`` graphs ``rgg(L, ...)`` get
    their exact threshold ``r*``; the first ``n_stats`` of them also the
    sampled cluster statistics (S, S_site, N, Rg) of
    :func:`contactnet.analysis.percolation`, which cost several times more
    and are needed only for ``phi``. Each graph is built inside the worker
    from ``(seed, L, index)`` (a ``functools.partial`` of
    :func:`rgg` is all that is shipped), so serial,
    ``n_jobs`` and Dask runs give identical results.

    Parameters
    ----------
    sizes : sequence of float
        Box sides ``L`` in units of the connection distance.
    n_configs : int or mapping
        Configurations per size (one number, or ``L -> count``).
    n_stats : int or mapping, optional
        How many of them (the first ones) get sampled statistics; default all.
    r : array_like, optional
        Linearities of the sampled statistics; make it fine around the
        critical linearity for ``phi``. Default ``0.55, 0.555, ..., 0.75``.
        ``P(r)`` and the thresholds are exact whatever the grid.
    seed : int
        Seed of the graphs and of the sampled seeds.
    density, mean_degree, dim, periodic, boundary, n_points
        Passed to :func:`rgg`.
    seeds, seed_fraction, axis
        Passed to :func:`contactnet.analysis.percolation`.
    n_jobs, client, progress
        Backend (see :func:`contactnet.map_configs`).

    Returns
    -------
    RGGEnsemble
        ``L -> PercolationResult`` (the configurations with statistics) with
        ``thresholds`` of all, ``n_particles``, ``dim`` and ``timings``;
        ``.scaling()`` runs :func:`contactnet.finite_size_scaling` on all of them.
    """
    import functools
    import time

    from .analysis import map_configs, percolation

    if r is None:
        r = np.round(np.arange(0.55, 0.75 + 1e-9, 0.005), 6)
    sizes = sorted(float(L) for L in sizes)

    def per_size(v, L, default):
        if v is None:
            return default
        return int(v[L] if isinstance(v, Mapping) else v)

    counts = {L: per_size(n_configs, L, None) for L in sizes}
    n_st = {L: min(per_size(n_stats, L, counts[L]), counts[L]) for L in sizes}
    for L in sizes:
        if n_st[L] < 1:
            raise ParameterError(
                f"rgg_ensemble needs at least one configuration with statistics per size. Got {n_st[L]} for L={L:g}."
            )
    R = connection_distance(density, mean_degree, dim)
    results, thresholds, n_part, timings = {}, {}, {}, {}
    for L in sizes:
        make = functools.partial(
            rgg,
            L,
            density=density,
            mean_degree=mean_degree,
            dim=dim,
            periodic=periodic,
            boundary=boundary,
            n_points=n_points,
        )
        items = [functools.partial(make, seed=_rgg_seed(seed, L, k)) for k in range(counts[L])]
        t0 = time.perf_counter()
        res = percolation(
            items[: n_st[L]],
            r,
            seeds=seeds,
            seed_fraction=seed_fraction,
            seed=seed,
            axis=axis,
            progress=progress,
            n_jobs=n_jobs,
            client=client,
        )
        t1 = time.perf_counter()
        rest = []
        if counts[L] > n_st[L]:
            rest = map_configs(
                functools.partial(_threshold_only, axis=axis),
                items[n_st[L] :],
                n_jobs=n_jobs,
                client=client,
                progress=progress,
                desc=f"thresholds L={L:g}",
            )
        t2 = time.perf_counter()
        tt = res.threshold_table.drop(columns=["frame", "dim"])
        npart = [make(seed=_rgg_seed(seed, L, 0)).n_particles] if n_points == "fixed" else None
        tt = tt.assign(n_particles=npart[0] if npart else np.nan)
        if rest:
            more = pd.DataFrame(rest).assign(config=np.arange(n_st[L], counts[L]))
            tt = pd.concat([tt, more[tt.columns]], ignore_index=True)
        if n_points != "fixed":
            # Poisson N: the mean of the law (per-graph counts are not in the
            # percolation result).
            tt["n_particles"] = density * (L * R) ** dim
        results[L], thresholds[L] = res, tt
        n_part[L] = float(tt["n_particles"].mean())
        timings[L] = (t1 - t0, t2 - t1)
    params = dict(
        sizes=sizes,
        n_configs=counts,
        n_stats=n_st,
        seed=seed,
        density=density,
        mean_degree=mean_degree,
        dim=dim,
        periodic=periodic,
        boundary=boundary,
        n_points=n_points,
        seeds=seeds,
        seed_fraction=seed_fraction,
        axis=axis,
    )
    return RGGEnsemble(results, thresholds, n_part, dim, params, timings)
