"""Stress and fabric tensors, and their alignment (beyond the paper; its conclusion; docs/forces.md).

``stress_tensor`` stays a plain per-frame function returning the ``dim x dim``
matrix (a DataFrame labelled by axis): it is one frame's value, the building
block :func:`alignment` averages, and is used as a matrix; the ensemble
analyses (``fabric_tensor``, ``alignment``) return results and run through
the ensemble runner.

``stress_tensor``
    The Love-Weber average stress ``σ = -(1/V) Σ_c f ⊗ l`` over contacts.
``fabric_tensor``
    The classical contact-normal fabric ``<n ⊗ n>``, and a fabric built from
    the orientations of the clusters at linearity r, which the paper argues
    reflects the macroscopic stress much better.
``alignment``
    The angle between each fabric's principal direction and the stress's.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from .._args import bad, check_r
from ._common import AXES, TableResult, check_seed_args, contact_force_vectors, frame_rng, network
from ._ensemble import run_ensemble
from ._orientation import cluster_vectors
from ._result import Result

__all__ = ["Alignment", "Fabric", "alignment", "fabric_tensor", "stress_tensor"]


def _wall_extent(snap) -> np.ndarray:
    """Length per axis of the region the stress is averaged over (``region=None``).

    Periodic axes: the box length. Non-periodic axes with wall particles on
    both sides: the distance between the mean centre coordinates of the low
    and the high wall particles (the walls' centre planes, where the virial
    theorem puts the boundary forces). Otherwise the box length.
    """
    L = snap.box.lengths.copy()
    sides = snap.wall_sides()
    ids = snap.particles["id"].to_numpy()
    x = snap.positions
    for ax, (lo, hi) in sides.items():
        if len(lo) and len(hi):
            a = x[np.searchsorted(ids, np.asarray(lo, dtype=np.int64)), ax].mean()
            b = x[np.searchsorted(ids, np.asarray(hi, dtype=np.int64)), ax].mean()
            if b > a:
                L[ax] = b - a
    return L


def stress_tensor(
    snapshot, region=None, *, volume=None, include_wall_wall: bool = False
) -> pd.DataFrame:
    r"""Average stress tensor from the contact forces (Love-Weber formula).

    ``σ_ab = -(1/V) Σ_c f_a l_b`` with ``f`` the force on particle i from j
    (the table's ``fx fy fz``, else its normal part ``-fn n`` only: the
    tables carry the tangential force as a magnitude) and ``l = x_j - x_i``
    the branch vector (minimum image). The sign makes **compression
    positive** (the soil-mechanics convention): a repulsive contact along
    ``n`` adds ``fn |l| n ⊗ n / V``. With a region, the per-particle form
    ``σ = -(1/V) Σ_{p in region} Σ_{c ∋ p} f^p ⊗ (x_c - x_p)`` is summed over
    the particles of the region, with ``x_c`` the contact point (docs/definitions.md
    §3) and ``f^p`` the force on p; summed over all particles it equals the
    contact form. The first index is the force component.

    Parameters
    ----------
    snapshot : Snapshot
        One frame with contact forces.
    region : None, (lo, hi) or array_like of bool
        ``None``: every contact (wall-wall pairs excluded unless
        ``include_wall_wall``), ``V`` the region between the walls' centre
        planes along non-periodic axes with walls on both sides, the box
        length elsewhere (so for a static packing ``σ_xx`` is the force on
        the x walls over the area of the wall between the other walls'
        centre planes). ``(lo, hi)``: the particles whose centres lie in
        that axis-aligned box, ``V`` its volume (area in 2-D). A boolean mask
        over the particles table: those particles, ``V`` = ``volume`` or, by
        default, the particles' own volume (area in 2-D), which gives the
        mean stress inside the grains.
    volume : float, optional
        Overrides ``V`` (length units cubed; squared in 2-D).
    include_wall_wall : bool
        Count contacts between two wall particles (normally forces inside the
        boundary, not the material).

    Returns
    -------
    pandas.DataFrame
        ``dim x dim`` tensor, index and columns the axis names, in force per
        area (3-D) or per length (2-D). It can be asymmetric when torques are
        not balanced; :func:`alignment` uses its symmetric part.

    Examples
    --------
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lammps-compress-2d")[1]
    >>> sig = cn.stress_tensor(s, include_wall_wall=True, volume=s.box.volume)
    >>> round(float(sig.to_numpy().trace()) / 2, 4)  # LAMMPS thermo Press: 33.25414
    33.2541
    """
    snap = snapshot
    dim = snap.dim
    f = contact_force_vectors(snap)
    ci, cj = snap.contact_index()
    use = np.ones(snap.n_contacts, bool) if include_wall_wall else snap.network_mask()
    x = snap.positions
    if region is None:
        branch = snap.box.minimum_image(x[cj] - x[ci])
        s = -np.einsum("ka,kb->ab", f[use], branch[use])
        V = float(np.prod(_wall_extent(snap))) if volume is None else float(volume)
    else:
        if isinstance(region, tuple | list) and len(region) == 2 and np.ndim(region[0]) == 1:
            lo = np.asarray(region[0], dtype=np.float64)
            hi = np.asarray(region[1], dtype=np.float64)
            if lo.size != dim or hi.size != dim or np.any(hi <= lo):
                raise bad(
                    "region",
                    "stress_tensor",
                    f"(lo, hi) with {dim} entries each and hi > lo",
                    region,
                )
            inreg = np.all((x >= lo) & (x < hi), axis=1)
            V = float(np.prod(hi - lo)) if volume is None else float(volume)
        else:
            inreg = np.asarray(region)
            if inreg.dtype != bool or inreg.shape != (snap.n_particles,):
                raise bad(
                    "region",
                    "stress_tensor",
                    f"None, (lo, hi) or a boolean mask over the {snap.n_particles} particles",
                    region,
                )
            rad = snap.particles["radius"].to_numpy()[inreg]
            solid = (
                float(np.sum(np.pi * rad**2))
                if dim == 2
                else float(np.sum(4 / 3 * np.pi * rad**3))
            )
            V = solid if volume is None else float(volume)
        xc = snap.contact_points()
        s = np.zeros((dim, dim))
        for rows_p, sign in ((ci, 1.0), (cj, -1.0)):
            sel = use & inreg[rows_p]
            arm = snap.box.minimum_image(xc[sel] - x[rows_p[sel]])
            s -= np.einsum("ka,kb->ab", sign * f[sel], arm)
    if not V > 0:
        raise bad("volume", "stress_tensor", "> 0", V)
    names = list(AXES[:dim])
    return pd.DataFrame(s / V, index=names, columns=names)


def _principal(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (descending) and eigenvectors (columns) of the symmetric part."""
    sym = 0.5 * (t + t.T)
    w, v = np.linalg.eigh(sym)
    order = np.argsort(w)[::-1]
    return w[order], v[:, order]


class Fabric(Result):
    """A second-order fabric tensor ``<u ⊗ u>`` of unit vectors (trace 1, dimensionless).

    Attributes
    ----------
    tensor : numpy.ndarray, shape (dim, dim)
    kind : str
        ``"contacts"`` or ``"clusters"``.
    r : float or None
        Linearity of the clusters (``"clusters"`` only).
    n : int
        Vectors averaged.
    fourth : numpy.ndarray, shape (dim,)*4
        The fourth-order moment ``<u ⊗ u ⊗ u ⊗ u>`` (it tells a square lattice,
        ``<u_x^4> = 1/2``, from a triangular one, ``3/8``, whose second-order
        fabrics are both ``I/2``).
    """

    title = "Fabric tensor"

    def __init__(self, tensor, fourth, kind: str, r, n: int, params: dict | None = None):
        super().__init__(params)
        self.tensor = tensor
        self.fourth = fourth
        self.kind = kind
        self.r = r
        self.n = int(n)

    @property
    def eigenvalues(self) -> np.ndarray:
        """Principal values, descending."""
        return _principal(self.tensor)[0]

    @property
    def principal_direction(self) -> np.ndarray:
        """Unit eigenvector of the largest principal value (sign arbitrary)."""
        return _principal(self.tensor)[1][:, 0]

    @property
    def anisotropy(self) -> float:
        """Deviatoric magnitude: ``λ1 - λ2`` in 2-D, ``λ1 - λ3`` in 3-D (0 when isotropic)."""
        w = self.eigenvalues
        return float(w[0] - w[-1])

    def to_frame(self) -> pd.DataFrame:
        """One row per tensor component: ``kind``, ``r`` (NaN for contacts), ``a``, ``b``
        (axis names), ``value`` (``<u_a u_b>``), ``n`` (vectors averaged)."""
        names = list(AXES[: self.tensor.shape[0]])
        a, b = np.meshgrid(names, names, indexing="ij")
        return pd.DataFrame(
            {
                "kind": self.kind,
                "r": np.nan if self.r is None else float(self.r),
                "a": a.ravel(),
                "b": b.ravel(),
                "value": np.asarray(self.tensor).ravel(),
                "n": self.n,
            }
        )

    def summary(self) -> dict:
        out: dict[str, str | float | int] = {"kind": self.kind}
        if self.r is not None:
            out["r"] = float(self.r)
        out["n"] = self.n
        if self.n:
            d = self.principal_direction
            out["eigenvalues"] = ", ".join(f"{v:.4g}" for v in self.eigenvalues)
            out["anisotropy"] = self.anisotropy
            out["major direction (deg from x, x-y plane)"] = float(
                np.degrees(np.arctan2(d[1], d[0])) % 180
            )
        return out

    def plot(self, ax=None):
        """Polar rose ``u(θ)·F·u(θ)`` in the x-y plane (:func:`contactnet.plot.fabric`)."""
        from ..plot import fabric

        return fabric(self, ax=ax)


def _moments(vectors_iter, dim: int) -> tuple[np.ndarray, np.ndarray, int]:
    m2 = np.zeros((dim, dim))
    m4 = np.zeros((dim,) * 4)
    n = 0
    for v in vectors_iter:
        u = v / np.linalg.norm(v, axis=1, keepdims=True)
        m2 += np.einsum("ka,kb->ab", u, u)
        m4 += np.einsum("ka,kb,kc,kd->abcd", u, u, u, u)
        n += u.shape[0]
    return m2, m4, n


def _frame_moments(index, snap, kind, r, seeds, seed_fraction, seed):
    """``(m2, m4, n)``: moment sums of one frame's contact normals or cluster vectors."""
    if kind == "contacts":
        return _moments([snap.normals[snap.network_mask()]], snap.dim)
    net = network(snap)
    return _moments(
        (
            v
            for _, v in cluster_vectors(
                snap, net, r, seeds=seeds, seed_fraction=seed_fraction, seed=frame_rng(seed, index)
            )
        ),
        snap.dim,
    )


def _fabric_frame(index, snap, *, kind, r, seeds, seed_fraction, seed):
    return _frame_moments(index, snap, kind, r, seeds, seed_fraction, seed)


def _fabric_of(m2, m4, n, kind, r, params=None) -> Fabric:
    if n == 0:
        return Fabric(np.full(m2.shape, np.nan), np.full(m4.shape, np.nan), kind, r, 0, params)
    return Fabric(m2 / n, m4 / n, kind, r, n, params)


def _fabric_reduce(results, kind, r, params) -> Fabric:
    m2, m4, n = (sum(res[q] for res in results) for q in range(3))
    return _fabric_of(m2, m4, n, kind, r, params)


def _seed_params(seeds, seed_fraction, seed) -> dict:
    return {
        "seeds": seeds if isinstance(seeds, str) else "explicit",
        "seed_fraction": seed_fraction,
        "seed": seed,
    }


def fabric_tensor(
    data,
    kind: str = "contacts",
    r=None,
    *,
    seeds="random",
    seed_fraction=0.1,
    seed=0,
    progress=None,
    n_jobs=None,
    client=None,
) -> Fabric:
    r"""Fabric tensor of the contact normals or of the linearity clusters.

    ``kind="contacts"``: ``F = <n ⊗ n>`` over the network contacts (wall-wall
    pairs excluded), the classical contact fabric. ``kind="clusters"``:
    ``F = <u ⊗ u>`` over the unit vectors ``u`` from each sampled seed
    contact to every other contact of its cluster at linearity r (the
    vectors of :func:`cluster_orientation`), pooled over seeds; the paper
    argues this fabric, at r_c, is the one that reflects the stress. Both
    have trace 1 and are dimensionless; isotropy gives ``I / dim``
    (docs/forces.md "Stress and fabric tensors").

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
        Frames are pooled (each vector counts once).
    kind : {"contacts", "clusters"}
    r : float
        Linearity in [0, 1], required for ``"clusters"``.
    seeds, seed_fraction, seed
        Seed options of ``LinearityNetwork.clusters`` (frame ``k`` draws from
        ``numpy.random.SeedSequence([seed, k])``, as :func:`percolation`).
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md).

    Returns
    -------
    Fabric
        ``.tensor``, ``.fourth``, ``.eigenvalues``, ``.anisotropy``;
        ``.to_frame()``: ``kind, r, a, b, value, n``.

    Examples
    --------
    >>> import contactnet as cn
    >>> f = cn.fabric_tensor(cn.datasets.load("lattice-2d")[0])
    >>> round(float(f.tensor.trace()), 12)
    1.0
    """
    who = "fabric_tensor"
    if kind not in ("contacts", "clusters"):
        raise bad("kind", who, "'contacts' or 'clusters'", kind)
    if kind == "clusters":
        if r is None:
            raise bad(
                "r",
                who,
                "a number in [0, 1] (fabric_tensor(kind='clusters') needs the linearity r)",
                r,
            )
        r = check_r(r, who)
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed)
    params = {"kind": kind, "r": r, **_seed_params(seeds, seed_fraction, seed)}
    func = functools.partial(
        _fabric_frame, kind=kind, r=r, seeds=seeds, seed_fraction=seed_fraction, seed=seed
    )
    return run_ensemble(
        func,
        data,
        functools.partial(_fabric_reduce, kind=kind, r=r, params=params),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
    )


def _direction_angle_deg(u: np.ndarray) -> float:
    """2-D: angle of an undirected direction counter-clockwise from +x in [0, 180)."""
    return float(np.degrees(np.mod(np.arctan2(u[1], u[0]), np.pi)))


class Alignment(TableResult):
    """Result of :func:`alignment`: each fabric's principal direction against the stress's.

    Attributes
    ----------
    table : pandas.DataFrame
        The :meth:`to_frame` table, one row per fabric: ``fabric``, ``r``,
        ``angle_deg``, ``anisotropy``, ``stress_anisotropy`` and in 2-D
        ``fabric_dir_deg``, ``stress_dir_deg``.
    stress : numpy.ndarray, shape (dim, dim)
        The stress tensor averaged over frames (compression positive).
    fabrics : dict
        ``"contacts"`` and ``"clusters"`` :class:`Fabric` results.
    """

    title = "Fabric-stress alignment"

    def __init__(
        self, table: pd.DataFrame, stress: np.ndarray, fabrics: dict, params: dict | None = None
    ):
        super().__init__(table, params)
        self.stress = stress
        self.fabrics = fabrics

    def summary(self) -> dict:
        return {
            f"angle {f} (deg)": float(a)
            for f, a in zip(self.table["fabric"], self.table["angle_deg"], strict=True)
        }

    def plot(self, ax=None):
        """Both fabrics' roses with the major stress direction (:func:`contactnet.plot.fabric`)."""
        from ..plot import fabric

        return fabric(list(self.fabrics.values()), ax=ax, stress=self.stress)


def _alignment_frame(index, snap, *, r, seeds, seed_fraction, seed, stress_region):
    """One frame's stress tensor and the moment sums of both fabrics."""
    return (
        stress_tensor(snap, stress_region).to_numpy(),
        _frame_moments(index, snap, "contacts", None, seeds, seed_fraction, seed),
        _frame_moments(index, snap, "clusters", r, seeds, seed_fraction, seed),
    )


def _alignment_reduce(results, r, params) -> Alignment:
    sig = sum(res[0] for res in results) / len(results)
    fabrics = {}
    for q, key in ((1, "contacts"), (2, "clusters")):
        m2, m4, n = (sum(res[q][k] for res in results) for k in range(3))
        fabrics[key] = _fabric_of(m2, m4, n, key, r if key == "clusters" else None)
    w, v = _principal(sig)
    s_dir = v[:, 0]
    s_aniso = (
        float((w[0] - w[-1]) / abs(np.trace(sig) / sig.shape[0])) if np.trace(sig) != 0 else np.nan
    )
    rows = []
    for fab in fabrics.values():
        d = fab.principal_direction if fab.n else np.full(sig.shape[0], np.nan)
        ang = (
            float(np.degrees(np.arccos(np.clip(abs(float(d @ s_dir)), 0, 1)))) if fab.n else np.nan
        )
        row = {
            "fabric": fab.kind,
            "r": np.nan if fab.r is None else fab.r,
            "angle_deg": ang,
            "anisotropy": fab.anisotropy if fab.n else np.nan,
            "stress_anisotropy": s_aniso,
        }
        if sig.shape[0] == 2:
            row["fabric_dir_deg"] = _direction_angle_deg(d) if fab.n else np.nan
            row["stress_dir_deg"] = _direction_angle_deg(s_dir)
        rows.append(row)
    return Alignment(pd.DataFrame(rows), sig, fabrics, params)


def alignment(
    data,
    r,
    *,
    seeds="random",
    seed_fraction=0.1,
    seed=0,
    stress_region=None,
    progress=None,
    n_jobs=None,
    client=None,
) -> Alignment:
    """Angle between each fabric's principal direction and the stress's.

    The major principal direction of the stress is the eigenvector of the
    largest eigenvalue of the symmetric part of :func:`stress_tensor`
    (compression positive, so: the direction of major compression). Each
    fabric's is the eigenvector of its largest eigenvalue. The angle between
    two undirected directions ``a``, ``b`` is ``arccos |a·b|`` in [0°, 90°]
    (docs/forces.md "Stress and fabric tensors").

    Parameters
    ----------
    data : Snapshot, Dataset or iterable of configurations
        One frame, or frames pooled for the fabrics with the stress averaged
        over frames.
    r : float
        Linearity of the cluster fabric in [0, 1] (the critical linearity r_c).
    seeds, seed_fraction, seed
        Seeds of the cluster fabric.
    stress_region
        ``region`` of :func:`stress_tensor`.
    progress, n_jobs, client
        Progress bar, local processes, Dask client (docs/dask.md).

    Returns
    -------
    Alignment
        ``.to_frame()``: one row per fabric (``"contacts"``, ``"clusters"``):
        ``fabric``, ``r``, ``angle_deg`` (to the stress direction),
        ``anisotropy`` (fabric ``λ1 - λ_min``), ``stress_anisotropy``
        (``(σ1 - σ_min) / |trace/dim|``), and in 2-D the directions
        ``fabric_dir_deg`` and ``stress_dir_deg`` (counter-clockwise from +x,
        [0°, 180°)). The angle is meaningless (near-degenerate eigenvectors)
        when an anisotropy is near 0.

    Examples
    --------
    >>> import contactnet as cn
    >>> a = cn.alignment(cn.datasets.load("lammps-compress-2d"), 0.7)
    >>> a.to_frame()["fabric"].tolist()
    ['contacts', 'clusters']
    """
    who = "alignment"
    r = check_r(r, who)
    seeds, seed_fraction, seed = check_seed_args(who, seeds, seed_fraction, seed)
    params = {"r": r, **_seed_params(seeds, seed_fraction, seed)}
    func = functools.partial(
        _alignment_frame,
        r=r,
        seeds=seeds,
        seed_fraction=seed_fraction,
        seed=seed,
        stress_region=stress_region,
    )
    return run_ensemble(
        func,
        data,
        functools.partial(_alignment_reduce, r=r, params=params),
        who=who,
        n_jobs=n_jobs,
        client=client,
        progress=progress,
    )
