r"""Orientation of linearity clusters, and the wall profile of silos (docs/definitions.md §9; docs/forces.md; Fig. 4).

``cluster_orientation``
    P_cl(θ, r): the distribution of the directions of the vectors from a seed
    contact to every other contact of its cluster (Supplement 2.4, Fig.
    S2.3a), beside the distribution of the pair contact normals.
``wall_profile``
    For a silo or column: the mean angle θ(z) of the critical clusters
    seeded at a wall's contacts (Supplement eq. S12, Fig. S2.3b) beside the
    wall shear stress σ_yz(z) from the wall particles' contact forces (eq.
    S15).
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from .._args import axis_index, bad, check_fraction, check_r, check_seed
from ..errors import DataError
from ._common import (
    AXES,
    TableResult,
    check_seed_args,
    contact_force_vectors,
    frame_rng,
    network,
    r_list,
)
from ._ensemble import DumpFiles, iter_configs, resolve_config, run_ensemble

__all__ = [
    "ClusterOrientation",
    "WallProfile",
    "cluster_orientation",
    "cluster_vectors",
    "direction_angles",
    "wall_profile",
]


# ================================================================= angles
def direction_angles(v, *, polar_axis: int = 2) -> dict[str, np.ndarray]:
    """Angles of undirected directions (``v`` and ``-v`` are the same direction).

    Parameters
    ----------
    v : array_like, shape (n, dim)
        Non-zero vectors.
    polar_axis : int
        3-D only: the axis the polar angle is measured from (default z).

    Returns
    -------
    dict
        2-D: ``{"theta": θ}`` with ``θ = atan2(v_y, v_x)`` folded into
        ``[0, π)`` (counter-clockwise from +x). 3-D: each vector is first
        flipped into the hemisphere ``v[polar_axis] >= 0``; ``"theta"`` is the
        polar angle from ``+polar_axis`` in ``[0, π/2]`` and ``"phi"`` the
        azimuth in ``[0, 2π)`` of the other two axes in cyclic order (x, y
        for a z polar axis). All in radians.
    """
    v = np.asarray(v, dtype=np.float64)
    if v.shape[1] == 2:
        return {"theta": np.mod(np.arctan2(v[:, 1], v[:, 0]), np.pi)}
    a, b = (polar_axis + 1) % 3, (polar_axis + 2) % 3
    s = np.where(v[:, polar_axis] < 0, -1.0, 1.0)
    w = v * s[:, None]
    nrm = np.linalg.norm(w, axis=1)
    theta = np.arccos(np.clip(w[:, polar_axis] / nrm, -1.0, 1.0))
    phi = np.mod(np.arctan2(w[:, b], w[:, a]), 2 * np.pi)
    return {"theta": theta, "phi": phi}


def _angle_edges(dim: int, bins) -> dict[str, np.ndarray]:
    nb = 36 if bins is None else bins
    if np.ndim(nb) == 0:
        nb = int(nb)
        if nb < 1:
            raise bad(
                "bins",
                "cluster_orientation",
                "a positive number of bins or an array of edges",
                bins,
            )
        if dim == 2:
            return {"theta": np.linspace(0, np.pi, nb + 1)}
        return {
            "theta": np.linspace(0, np.pi / 2, nb + 1),
            "phi": np.linspace(0, 2 * np.pi, 2 * nb + 1),
        }
    e = np.asarray(nb, dtype=np.float64)
    if dim == 2:
        return {"theta": e}
    return {"theta": e, "phi": np.linspace(0, 2 * np.pi, 2 * (e.size - 1) + 1)}


def _iso_density(name: str, dim: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Bin-averaged density of isotropic directions under the folding of :func:`direction_angles`."""
    if dim == 2:
        return np.full(lo.size, 1 / np.pi)
    if name == "theta":
        return (np.cos(lo) - np.cos(hi)) / (hi - lo)
    return np.full(lo.size, 1 / (2 * np.pi))


def _unwrapped_contact_points(
    snap, rows: np.ndarray, root: int, pts: np.ndarray, ci, cj
) -> np.ndarray:
    """Contact points of ``rows`` unwrapped along the cluster's particle tree from contact ``root``.

    The particles of the contacts ``rows`` are joined by those contacts; a
    breadth-first spanning tree from an endpoint of ``root`` fixes one image
    per particle (each tree edge is a contact, whose minimum-image
    displacement is the true one); the positions along the tree are summed by
    pointer doubling (vectorised, log2(depth) steps). Each contact point is
    then its particle ``i``'s unwrapped position plus the minimum-image arm to
    the wrapped contact point.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    a, b = ci[rows], cj[rows]
    parts, inv = np.unique(np.concatenate([a, b]), return_inverse=True)
    la, lb = inv[: rows.size], inv[rows.size :]
    k = parts.size
    g = coo_matrix((np.ones(rows.size), (la, lb)), shape=(k, k)).tocsr()
    start = int(la[np.searchsorted(rows, root)]) if np.any(rows == root) else 0
    order, pred = breadth_first_order(g, start, directed=False, return_predecessors=True)
    x = snap.positions[parts]
    step = np.zeros((k, snap.dim))
    par = np.arange(k)
    reached = order[1:]
    par[reached] = pred[reached]
    step[reached] = snap.box.minimum_image(x[reached] - x[par[reached]])
    # Pointer doubling: after the loop step[v] is the sum of the tree displacements root -> v.
    while np.any(par != par[par]):
        step = step + step[par]
        par = par[par]
    u = x[start] + step
    arm = snap.box.minimum_image(pts[rows] - x[la])
    return u[la] + arm


def cluster_vectors(snap, net, r, *, seeds="random", seed_fraction=0.1, seed=0):
    """Yield ``(seed_row, vectors)`` for every sampled cluster at linearity ``r``.

    ``vectors`` has shape (k, dim): the vectors from the seed's contact point
    to each other contact point of its cluster (docs/definitions.md §3 positions),
    zero vectors dropped. With periodic axes the cluster is first unwrapped
    along itself (:func:`_unwrapped_contact_points`), so a cluster longer
    than half the box keeps its true extent; a cluster that wraps around the
    box onto itself has no unique unwrapping and gets one of them.
    """
    pts = snap.contact_points()
    periodic = bool(np.any(snap.box.periodic))
    ci, cj = snap.contact_index()
    cl = net.clusters(r, seeds=seeds, seed_fraction=seed_fraction, seed=seed)
    for s in cl["seed_row"].to_numpy():
        mem = np.asarray(net.cluster_members(int(s), r), dtype=np.int64)
        if mem.size < 2:
            continue
        if periodic:
            up = _unwrapped_contact_points(snap, mem, int(s), pts, ci, cj)
            at = np.searchsorted(mem, s)
            v = np.delete(up, at, axis=0) - up[at]
        else:
            v = pts[mem[mem != s]] - pts[s]
        v = v[np.linalg.norm(v, axis=1) > 0]
        if v.size:
            yield int(s), v


def _add_angles(hist, total, q, edges, vec, pax) -> None:
    for name, a in direction_angles(vec, polar_axis=pax).items():
        hist[name][q] += np.histogram(a, bins=edges[name])[0]
    total[q] += vec.shape[0]


class ClusterOrientation(TableResult):
    """Result of :func:`cluster_orientation`: P_cl(θ, r) beside the contact normals.

    Attributes
    ----------
    table : pandas.DataFrame
        The :meth:`to_frame` table, one row per kind, r, angle and bin: ``kind``
        (``"cluster"`` or ``"contacts"``), ``r`` (NaN for contacts), ``angle``
        (``"theta"`` or ``"phi"``), ``lo``, ``hi``, ``mid`` (radians), ``P``
        (density per radian), ``P_iso`` (isotropic density), ``count``, ``n``
        (vectors counted).
    params : dict
        ``r``, ``seeds``, ``seed_fraction``, ``seed``, ``polar_axis``.
    """

    title = "Cluster orientation P_cl(θ, r)"

    def summary(self) -> dict:
        g = self.table.groupby(["kind", "r"], dropna=False, sort=False)["n"].first()
        return {
            ("contact normals" if k == "contacts" else f"cluster vectors (r={r:g})"): int(v)
            for (k, r), v in g.items()
        }

    def plot(self, ax=None, *, angle: str = "theta"):
        """Polar plot of P_cl(θ, r) per r beside the normals (:func:`contactnet.plot.cluster_orientation`)."""
        from ..plot import cluster_orientation

        return cluster_orientation(self, ax=ax, angle=angle)


def _orientation_frame(index, snap, *, rs, bins, seeds, seed_fraction, seed, pax):
    """Angle histograms of one frame: (dim, {angle: counts (1 + n_r, n_bins)}, vectors (1 + n_r,)).

    Row 0 holds the contact normals, row ``1 + q`` the cluster vectors at ``rs[q]``.
    """
    edges = _angle_edges(snap.dim, bins)
    hist = {name: np.zeros((1 + len(rs), e.size - 1), np.int64) for name, e in edges.items()}
    total = np.zeros(1 + len(rs), np.int64)
    _add_angles(hist, total, 0, edges, snap.normals[snap.network_mask()], pax)
    net = network(snap)
    for q, v in enumerate(rs):
        for _, vec in cluster_vectors(
            snap, net, v, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
        ):
            _add_angles(hist, total, 1 + q, edges, vec, pax)
    return snap.dim, hist, total


def _orientation_table(results, rs, bins) -> pd.DataFrame:
    dims = {d for d, _, _ in results}
    if len(dims) > 1:
        raise DataError(f"cluster_orientation pools frames of one dimension; got {sorted(dims)}.")
    dim = dims.pop()
    edges = _angle_edges(dim, bins)
    total = np.sum([t for _, _, t in results], axis=0)
    out = []
    for q, v in enumerate([None, *rs]):
        for name, e in edges.items():
            c = np.sum([h[name][q] for _, h, _ in results], axis=0)
            lo, hi = e[:-1], e[1:]
            with np.errstate(invalid="ignore", divide="ignore"):
                P = c / (total[q] * (hi - lo)) if total[q] else np.full(c.size, np.nan)
            out.append(
                pd.DataFrame(
                    {
                        "kind": "contacts" if v is None else "cluster",
                        "r": np.nan if v is None else v,
                        "angle": name,
                        "lo": lo,
                        "hi": hi,
                        "mid": 0.5 * (lo + hi),
                        "P": P,
                        "P_iso": _iso_density(name, dim, lo, hi),
                        "count": c.astype(np.int64),
                        "n": int(total[q]),
                    }
                )
            )
    return pd.concat(out, ignore_index=True)


def cluster_orientation(
    data,
    r,
    bins=None,
    *,
    seeds="random",
    seed_fraction=0.1,
    seed=0,
    polar_axis="z",
    progress=None,
    n_jobs=None,
    client=None,
) -> ClusterOrientation:
    r"""Orientation distribution of linearity clusters, P_cl(θ, r), and of the contact normals.

    For each sampled seed contact, the cluster at linearity r is grown
    (docs/definitions.md §4) and the direction of the vector from the seed's contact
    point to every other contact of the cluster is recorded (Supplement 2.4,
    Fig. S2.3a; clusters unwrapped along themselves across periodic
    boundaries; docs/forces.md "Cluster orientation"); the counts are pooled
    over seeds and frames. Beside it, the distribution of the pair contact
    normals ``n`` of every network contact (wall-wall pairs excluded) is
    reported (the classical fabric).

    Directions are undirected (see :func:`direction_angles`): in 2-D the
    angle θ counter-clockwise from +x in ``[0, π)``; in 3-D the polar angle
    θ from ``polar_axis`` in ``[0, π/2]`` and the azimuth φ in ``[0, 2π)``.
    An isotropic distribution is flat in 2-D, ``∝ sin θ`` for the 3-D polar
    angle (see column ``P_iso``).

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
    r : float or sequence of float
        Linearities in [0, 1].
    bins : int or array_like, optional
        Number of θ bins (default 36; the 3-D azimuth gets twice as many) or
        the θ edges in radians.
    seeds, seed_fraction, seed
        Seed options of ``LinearityNetwork.clusters`` (default 10 % random
        contacts, ``numpy.random.SeedSequence([seed, k])`` for frame ``k``, as :func:`percolation`).
    polar_axis : str or int
        3-D polar axis (default ``"z"``).
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md).

    Returns
    -------
    ClusterOrientation
        ``.to_frame()``: one row per kind, r, angle and bin: ``kind, r, angle,
        lo, hi, mid`` (radians), ``P`` (per radian), ``P_iso``, ``count``, ``n``.

    Examples
    --------
    >>> import contactnet as cn
    >>> d = cn.cluster_orientation(cn.datasets.load("lattice-2d")[0], 0.9, bins=6, seed_fraction=1.0)
    >>> sorted(d.to_frame()["kind"].unique().tolist())
    ['cluster', 'contacts']
    """
    who = "cluster_orientation"
    rs = r_list(r, who)
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed)
    pax = axis_index(polar_axis, 3, who)
    func = functools.partial(
        _orientation_frame,
        rs=rs,
        bins=bins,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        pax=pax,
    )
    table = run_ensemble(
        func,
        data,
        functools.partial(_orientation_table, rs=rs, bins=bins),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
    )
    return ClusterOrientation(
        table,
        {
            "r": rs,
            "seeds": seeds if isinstance(seeds, str) else "explicit",
            "seed_fraction": seed_fraction,
            "seed": seed,
            "polar_axis": AXES[pax],
        },
    )


# ============================================================= wall profile
class WallProfile(TableResult):
    """Result of :func:`wall_profile`: θ(z) of the wall-seeded clusters beside σ_yz(z).

    Attributes
    ----------
    table : pandas.DataFrame
        The :meth:`to_frame` table, one row per height bin: ``z_lo, z_hi, z``
        (length units), ``depth``, ``theta`` (radians), ``theta_deg``,
        ``theta_sem``, ``n_wall``, ``n_wall_particles``, ``sigma`` (force per
        area in 3-D, per length in 2-D), ``sigma_sem``, ``n_frames``.
    params : dict
        ``wall``, ``r``, ``vertical``, ``seed_fraction``, ``seed``.
    """

    title = "Wall profile θ(z), σ_yz(z)"

    def summary(self) -> dict:
        t = self.table
        w = t["n_wall"].to_numpy()
        th = t["theta_deg"].to_numpy()
        ok = np.isfinite(th) & (w > 0)
        return {
            "bins": len(t),
            "frames": int(t["n_frames"].iloc[0]) if len(t) else 0,
            "mean θ (deg)": float(np.average(th[ok], weights=w[ok])) if ok.any() else float("nan"),
            "mean σ_yz": float(t["sigma"].mean()) if len(t) else float("nan"),
        }

    def plot(self, ax=None):
        """θ and σ_yz against depth (:func:`contactnet.plot.wall_profile`)."""
        from ..plot import wall_profile

        return wall_profile(self, ax=ax)


def _parse_wall(wall, dim: int) -> tuple[int, int]:
    if isinstance(wall, str):
        w = wall.replace("_", "-").replace(" ", "-").lower()
        parts = w.split("-")
        if len(parts) == 2 and parts[0] in AXES[:dim] and parts[1] in ("low", "high", "lo", "hi"):
            return AXES.index(parts[0]), 0 if parts[1] in ("low", "lo") else 1
    elif (
        isinstance(wall, tuple | list)
        and len(wall) == 2
        and wall[1] in ("low", "high", "lo", "hi", 0, 1)
    ):
        return axis_index(wall[0], dim, "wall_profile"), 0 if wall[1] in ("low", "lo", 0) else 1
    raise bad(
        "wall", "wall_profile", "a wall as 'x-low', 'x-high', ... or (axis, 'low'|'high')", wall
    )


def _face_rows(snap, ax: int, side: int) -> np.ndarray:
    """Particle rows of one wall face, touching a grain or not.

    The ``wall_side`` bits when the table has them; otherwise the wall
    particles whose coordinate along ``ax`` is within their own radius of the
    lowest (``side=0``) or highest wall-particle coordinate (docs/definitions.md §5).
    Unlike the spanning sides, the face keeps the wall particles no grain
    touches, so the height bins cover the whole wall.
    """
    p = snap.particles
    if "wall_side" in p.columns:
        bits = p["wall_side"].to_numpy().astype(np.int64)
        return np.flatnonzero((bits >> (2 * ax + side)) & 1 == 1)
    wall = np.flatnonzero(p["wall"].to_numpy(dtype=bool))
    if wall.size == 0:
        return wall
    c = snap.positions[wall, ax]
    r = p["radius"].to_numpy()[wall]
    return wall[c <= c.min() + r] if side == 0 else wall[c >= c.max() - r]


def _wall_setup(snap, wall, vertical) -> tuple[int, int, int, np.ndarray]:
    """``(axis, side, up axis, wall-face rows)`` of one frame, with the argument checks."""
    ax, side = _parse_wall(wall, snap.dim)
    up_ax = snap.dim - 1 if vertical is None else axis_index(vertical, snap.dim, "wall_profile")
    if up_ax == ax:
        raise bad(
            "vertical",
            "wall_profile",
            "an axis other than the wall's (the wall's axis and the vertical axis must differ)",
            vertical,
        )
    if snap.box.periodic[ax]:
        raise DataError(
            f"wall_profile: axis {AXES[ax]!r} of frame {snap.frame} is periodic; it has no walls."
        )
    w_rows = _face_rows(snap, ax, side)
    if w_rows.size == 0:
        raise DataError(
            f"wall_profile: frame {snap.frame} has no wall particles on side {wall!r}."
        )
    return ax, side, up_ax, w_rows


def _height_edges(snap, w_rows, up_ax: int, bins, dz) -> np.ndarray:
    """Bin edges along the vertical: ``bins``, or width ``dz`` (default 11 grain diameters) from the lowest wall particle."""
    if bins is not None:
        return np.asarray(bins, dtype=np.float64)
    rad = snap.particles["radius"].to_numpy()[~snap.particles["wall"].to_numpy(dtype=bool)]
    step = float(dz) if dz is not None else 11.0 * 2.0 * float(rad.mean())
    if not step > 0:
        raise bad("dz", "wall_profile", "> 0", dz)
    zw = snap.positions[w_rows, up_ax]
    nb = max(1, int(np.ceil((zw.max() - zw.min()) / step - 1e-9)))
    edges = zw.min() + step * np.arange(nb + 1)
    edges[-1] = max(edges[-1], zw.max() + 1e-9 * step)
    return edges


def _plan_wall(configs, wall, vertical, bins, dz, width) -> tuple[np.ndarray, float]:
    """Height edges and wall width ``L`` (eq. S15) from the first frame."""
    first = next(iter(configs), None)
    if first is None:
        raise bad("data", "wall_profile", "one configuration or more", [])
    snap = resolve_config(first)
    ax, _, up_ax, w_rows = _wall_setup(snap, wall, vertical)
    if width is not None:
        L = float(width)
    else:
        L = float(snap.box.lengths[3 - ax - up_ax]) if snap.dim == 3 else 1.0
    return _height_edges(snap, w_rows, up_ax, bins, dz), L


def _wall_forces(snap, onwall, grain) -> np.ndarray:
    """Total force on each particle from the grains, over its contacts with grains (n_particles, dim)."""
    ci, cj = snap.contact_index()
    f = contact_force_vectors(snap)  # on i from j
    F = np.zeros((snap.n_particles, snap.dim))
    sel = onwall[ci] & grain[cj]
    np.add.at(F, ci[sel], f[sel])
    sel = onwall[cj] & grain[ci]
    np.add.at(F, cj[sel], -f[sel])
    return F


def _cluster_angles(
    snap, rows, owner, bin_of_row, grain, up, inward, r
) -> list[tuple[int, float]]:
    """``(height bin, mean θ_i)`` per wall particle with clusters seeded at its contacts ``rows`` (eq. S12)."""
    if rows.size == 0:
        return []
    net = network(snap)
    ci, cj = snap.contact_index()
    x = snap.positions
    is_cl = np.isin(rows, net.clusters(r, seeds=rows)["seed_row"].to_numpy())
    rows, owner = rows[is_cl], owner[is_cl]
    out = []
    for wrow in np.unique(owner):
        b = bin_of_row[wrow]
        if b < 0:
            continue
        mem = np.unique(
            np.concatenate([net.cluster_members(int(s), r) for s in rows[owner == wrow]])
        )
        parts = np.unique(np.concatenate([ci[mem], cj[mem]]))
        parts = parts[grain[parts]]
        if parts.size:
            d = snap.box.minimum_image(x[parts] - x[wrow])
            out.append((int(b), float(np.arctan2(d @ up, d @ inward).mean())))
    return out


def _wall_frame(index, snap, *, wall, vertical, edges, L, r, seed_fraction, seed) -> dict:
    """One frame's free-surface height, wall particles, σ_yz and cluster angles per height bin."""
    ax, side, up_ax, w_rows = _wall_setup(snap, wall, vertical)
    nb = edges.size - 1
    grain = ~snap.particles["wall"].to_numpy(dtype=bool)
    rad = snap.particles["radius"].to_numpy()
    x = snap.positions
    up, inward = np.zeros(snap.dim), np.zeros(snap.dim)
    up[up_ax] = 1.0
    inward[ax] = 1.0 if side == 0 else -1.0
    zbin = np.searchsorted(edges, x[w_rows, up_ax], side="right") - 1
    zbin = np.where((zbin >= 0) & (zbin < nb), zbin, -1)
    bin_of_row = np.full(snap.n_particles, -1, np.int64)
    bin_of_row[w_rows] = zbin
    onwall = np.zeros(snap.n_particles, bool)
    onwall[w_rows] = True
    inside = zbin >= 0
    fdown = -(_wall_forces(snap, onwall, grain)[w_rows] @ up)
    # Seeds: each wall particle's contacts with grains (a fraction of them, drawn per frame).
    ci, cj = snap.contact_index()
    rows = np.flatnonzero((onwall[ci] & grain[cj]) | (onwall[cj] & grain[ci]))
    if seed_fraction < 1 and rows.size:
        rows = rows[frame_rng(seed, index).random(rows.size) < seed_fraction]
    owner = np.where(onwall[ci[rows]], ci[rows], cj[rows])
    return {
        "top": float((x[grain, up_ax] + rad[grain]).max()) if grain.any() else np.nan,
        "n_wall_particles": np.bincount(zbin[inside], minlength=nb),
        "sigma": np.bincount(zbin[inside], weights=fdown[inside], minlength=nb)
        / (L * np.diff(edges)),
        "theta": _cluster_angles(snap, rows, owner, bin_of_row, grain, up, inward, r),
    }


def _wall_table(results, edges) -> pd.DataFrame:
    """θ(z) pooled over wall particles and frames, σ_yz(z) averaged over frames."""
    nb = edges.size - 1
    th = np.array([t for res in results for t in res["theta"]], dtype=np.float64).reshape(-1, 2)
    tb = th[:, 0].astype(np.int64)
    nw = np.bincount(tb, minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        tmean = np.bincount(tb, weights=th[:, 1], minlength=nb) / nw
        tsq = np.bincount(tb, weights=th[:, 1] ** 2, minlength=nb) / nw
        tsem = np.sqrt(np.clip(tsq - tmean**2, 0, None) * nw / np.maximum(nw - 1, 1) / nw)
    sig = np.vstack([res["sigma"] for res in results])
    nf = sig.shape[0]
    ssem = sig.std(axis=0, ddof=1) / np.sqrt(nf) if nf > 1 else np.full(nb, np.nan)
    zmid = 0.5 * (edges[:-1] + edges[1:])
    return pd.DataFrame(
        {
            "z_lo": edges[:-1],
            "z_hi": edges[1:],
            "z": zmid,
            "depth": float(np.nanmean([res["top"] for res in results])) - zmid,
            "theta": tmean,
            "theta_deg": np.degrees(tmean),
            "theta_sem": np.where(nw > 1, tsem, np.nan),
            "n_wall": nw.astype(np.int64),
            "n_wall_particles": np.sum(
                [res["n_wall_particles"] for res in results], axis=0
            ).astype(np.int64),
            "sigma": sig.mean(axis=0),
            "sigma_sem": ssem,
            "n_frames": nf,
        }
    )


def wall_profile(
    data,
    wall="x-low",
    r=0.6,
    dz=None,
    *,
    vertical=None,
    bins=None,
    width=None,
    seed_fraction=1.0,
    seed=0,
    progress=None,
    n_jobs=None,
    client=None,
) -> WallProfile:
    r"""Mean cluster angle θ(z) at a silo wall beside the wall shear stress σ_yz(z).

    Definitions and sign conventions: docs/forces.md "Wall profile".
    Picture (2-D silo, left wall shown; ``up`` is ``+vertical``, gravity
    points down; ``in`` is the horizontal direction from the wall into the
    grains)::

            up
            ^        o  particle i of a cluster, above j: θ_i > 0
            |      /
          | W |  /  θ_i
          | W |o - - - - -> in
          | W |   \
          | W |     o        particle below j: θ_i < 0
           wall particle j

    * θ_i = ``atan2(d·up, d·in)`` with ``d`` the minimum-image vector from
      the wall particle j to a particle i of the clusters of linearity r
      seeded at j's contacts (radians; positive when i is above j). For the
      paper's right-hand (stationary) wall this is the clockwise angle from
      the horizontal of Fig. S2.3b; for a left wall it is the
      counter-clockwise one, so that the sign means the same at both walls.
    * θ(z) (eq. S12): for each wall particle j in the height bin with at
      least one cluster, the mean of θ_i over the N_c distinct non-wall
      particles of its clusters; then the mean over those N_w wall
      particles, pooled over frames.
    * σ_yz(z) (eq. S15): ``Σ_j F_down^j / (L Δz)`` over the wall particles
      of the bin, ``F_down^j = -F^j · up`` the downward component of the total
      force the grains exert on wall particle j (contacts with other wall
      particles excluded), ``Δz`` the bin width and ``L`` the wall's width
      along the third axis (3-D; 1 in 2-D, a force per unit length). Positive
      when the grains drag the wall down, i.e. the wall carries part of
      their weight (Janssen): the paper's σ_yz > 0 of a static column. A
      compressive chain rising from the wall into the bulk pushes the wall
      down, so θ > 0 goes with σ_yz > 0.

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
    wall : str or tuple
        ``"x-low"``, ``"x-high"``, ``"y-low"``, ... or ``(axis, "low"|"high")``:
        the wall particles of that face (the ``wall_side`` bits when given,
        else those within their radius of the extreme wall-particle
        coordinate on that axis, docs/definitions.md §5).
    r : float
        Linearity of the clusters in [0, 1] (the critical linearity r_c).
    dz : float, optional
        Bin width along the vertical (length units); default 11 mean grain
        diameters (the paper's Δz ≈ 11 d_p). Bins start at the lowest wall
        particle of the first frame.
    vertical : int or str, optional
        The up axis (against gravity); default the last axis (y in 2-D, z in
        3-D).
    bins : array_like, optional
        Explicit bin edges along the vertical (overrides ``dz``).
    width : float, optional
        ``L`` of eq. S15 (length units); default the box length along the
        third axis of the first frame (3-D) or 1 (2-D).
    seed_fraction, seed
        Fraction of each wall particle's contacts used as seeds (default all),
        drawn from ``numpy.random.SeedSequence([seed, k])`` in frame ``k``.
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md).

    Returns
    -------
    WallProfile
        ``.to_frame()``: one row per height bin: ``z_lo, z_hi, z`` (bin
        centre, length units), ``depth`` (mean over frames of the
        free-surface height, the top of the highest grain, minus ``z``),
        ``theta`` (radians), ``theta_deg``, ``theta_sem`` (standard error over
        the N_w wall particles), ``n_wall`` (N_w, pooled),
        ``n_wall_particles`` (wall particles in the bin, pooled), ``sigma``
        (σ_yz, force per area in 3-D, per length in 2-D, mean over frames),
        ``sigma_sem``, ``n_frames``.

    Examples
    --------
    >>> import contactnet as cn
    >>> wp = cn.wall_profile(cn.datasets.load("lattice-2d")[0], "x-low", r=0.9)
    >>> int(wp.to_frame()["n_frames"].iloc[0])
    1
    """
    who = "wall_profile"
    r = check_r(r, who)
    seed_fraction = check_fraction(seed_fraction, who)
    seed = check_seed(seed, who)
    configs = iter_configs(data)
    configs = (
        configs
        if isinstance(configs, DumpFiles)  # on disk: left there for the workers
        or (hasattr(configs, "__getitem__") and hasattr(configs, "__len__"))
        else list(configs)
    )
    edges, L = _plan_wall(configs, wall, vertical, bins, dz, width)
    func = functools.partial(
        _wall_frame,
        wall=wall,
        vertical=vertical,
        edges=edges,
        L=L,
        r=r,
        seed_fraction=seed_fraction,
        seed=seed,
    )
    table = run_ensemble(
        func,
        configs,
        functools.partial(_wall_table, edges=edges),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
    )
    return WallProfile(
        table,
        {"wall": wall, "r": r, "vertical": vertical, "seed_fraction": seed_fraction, "seed": seed},
    )
