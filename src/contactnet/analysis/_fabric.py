"""Stress and fabric tensors, and their alignment (beyond the paper; its conclusion).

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

import numpy as np
import pandas as pd

from ._forces import (
    _check_r,
    _contact_force_vectors,
    _frame_rng,
    _network,
    _network_mask,
    _snapshots,
)
from ._orientation import cluster_vectors

__all__ = ["Fabric", "alignment", "fabric_tensor", "stress_tensor"]

_AXES = "xyz"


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


def stress_tensor(snapshot, region=None, *, volume=None, include_wall_wall: bool = False) -> pd.DataFrame:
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
    >>> from contactnet.analysis._fabric import stress_tensor
    >>> s = cn.datasets.load("lammps-compress-2d")[1]
    >>> sig = stress_tensor(s, include_wall_wall=True, volume=s.box.volume)
    >>> round(float(sig.to_numpy().trace()) / 2, 4)  # LAMMPS thermo Press: 33.25414
    33.2541
    """
    snap = snapshot
    dim = snap.dim
    f = _contact_force_vectors(snap)
    ci, cj = snap.contact_index()
    use = np.ones(snap.n_contacts, bool) if include_wall_wall else _network_mask(snap)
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
                raise ValueError(f"The 'region' box must be (lo, hi) with {dim} entries each and hi > lo. Got {region!r} instead.")
            inreg = np.all((x >= lo) & (x < hi), axis=1)
            V = float(np.prod(hi - lo)) if volume is None else float(volume)
        else:
            inreg = np.asarray(region)
            if inreg.dtype != bool or inreg.shape != (snap.n_particles,):
                raise ValueError(
                    f"The 'region' parameter must be None, (lo, hi) or a boolean mask over the {snap.n_particles} particles. "
                    f"Got {type(region).__name__} instead."
                )
            rad = snap.particles["radius"].to_numpy()[inreg]
            solid = float(np.sum(np.pi * rad**2)) if dim == 2 else float(np.sum(4 / 3 * np.pi * rad**3))
            V = solid if volume is None else float(volume)
        xc = snap.contact_points()
        s = np.zeros((dim, dim))
        for rows_p, sign in ((ci, 1.0), (cj, -1.0)):
            sel = use & inreg[rows_p]
            arm = snap.box.minimum_image(xc[sel] - x[rows_p[sel]])
            s -= np.einsum("ka,kb->ab", sign * f[sel], arm)
    if not V > 0:
        raise ValueError(f"The averaging volume of stress_tensor must be > 0. Got {V!r} instead.")
    names = list(_AXES[:dim])
    return pd.DataFrame(s / V, index=names, columns=names)


def _principal(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (descending) and eigenvectors (columns) of the symmetric part."""
    sym = 0.5 * (t + t.T)
    w, v = np.linalg.eigh(sym)
    order = np.argsort(w)[::-1]
    return w[order], v[:, order]


class Fabric:
    """A second-order fabric tensor ``<u ⊗ u>`` of unit vectors (trace 1).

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

    def __init__(self, tensor, fourth, kind: str, r, n: int):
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
        names = list(_AXES[: self.tensor.shape[0]])
        return pd.DataFrame(self.tensor, index=names, columns=names)

    def _repr_html_(self) -> str:
        from .._repr import html_summary

        d = self.principal_direction
        rows = {"kind": self.kind, "vectors counted": self.n,
                "principal values": ", ".join(f"{v:.4g}" for v in self.eigenvalues),
                "anisotropy": self.anisotropy,
                "major direction (deg from x, in the x-y plane)": float(np.degrees(np.arctan2(d[1], d[0])) % 180)}
        if self.r is not None:
            rows["linearity r"] = float(self.r)
        return html_summary("Fabric tensor", rows)

    def __repr__(self) -> str:
        r = "" if self.r is None else f" r={self.r:g}"
        return f"<Fabric kind={self.kind}{r} n={self.n} eigenvalues={np.round(self.eigenvalues, 4).tolist()}>"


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


def fabric_tensor(data, kind: str = "contacts", r=None, *, seeds="random", seed_fraction=0.1, seed=0,
                  progress=None) -> Fabric:
    r"""Fabric tensor of the contact normals or of the linearity clusters.

    ``kind="contacts"``: ``F = <n ⊗ n>`` over the network contacts (wall-wall
    pairs excluded), the classical contact fabric. ``kind="clusters"``:
    ``F = <u ⊗ u>`` over the unit vectors ``u`` from each sampled seed
    contact to every other contact of its cluster at linearity r (the
    vectors of :func:`cluster_orientation`), pooled over seeds; the paper
    argues this fabric, at r_c, is the one that reflects the stress. Both
    have trace 1 and are dimensionless; isotropy gives ``I / dim``.

    Parameters
    ----------
    data : Snapshot, Dataset or sequence of Snapshots
        Frames are pooled (each vector counts once).
    kind : {"contacts", "clusters"}
    r : float
        Linearity in (0, 1], required for ``"clusters"``.
    seeds, seed_fraction, seed
        Seed options of ``LinearityNetwork.clusters`` (frame ``k`` draws from
        ``numpy.random.SeedSequence([seed, k])``, as :func:`percolation`).

    Returns
    -------
    Fabric

    Examples
    --------
    >>> import contactnet as cn
    >>> from contactnet.analysis._fabric import fabric_tensor
    >>> f = fabric_tensor(cn.datasets.load("lattice-2d")[0])
    >>> round(float(f.tensor.trace()), 12)
    1.0
    """
    if kind not in ("contacts", "clusters"):
        raise ValueError(f"The 'kind' parameter of fabric_tensor must be 'contacts' or 'clusters'. Got {kind!r} instead.")
    if kind == "clusters":
        if r is None:
            raise ValueError("fabric_tensor(kind='clusters') needs the linearity r.")
        _check_r(float(r), "fabric_tensor")
    m2 = m4 = None
    n = 0
    for k, snap in enumerate(_snapshots(data, progress=progress, desc="fabric_tensor")):
        if kind == "contacts":
            vecs = [snap.normals[_network_mask(snap)]]
        else:
            net = _network(snap)
            vecs = (v for _, v in cluster_vectors(snap, net, float(r), seeds=seeds,
                                                  seed_fraction=seed_fraction, seed=_frame_rng(seed, k)))
        a, b, c = _moments(vecs, snap.dim)
        m2 = a if m2 is None else m2 + a
        m4 = b if m4 is None else m4 + b
        n += c
    if m2 is None:
        raise ValueError("fabric_tensor got no frames.")
    if n == 0:
        return Fabric(np.full(m2.shape, np.nan), np.full(m4.shape, np.nan), kind, r, 0)
    return Fabric(m2 / n, m4 / n, kind, None if r is None else float(r), n)


def _direction_angle_deg(u: np.ndarray) -> float:
    """2-D: angle of an undirected direction counter-clockwise from +x in [0, 180)."""
    return float(np.degrees(np.mod(np.arctan2(u[1], u[0]), np.pi)))


def alignment(snapshot, r, *, seeds="random", seed_fraction=0.1, seed=0, stress_region=None) -> pd.DataFrame:
    """Angle between each fabric's principal direction and the stress's.

    The major principal direction of the stress is the eigenvector of the
    largest eigenvalue of the symmetric part of :func:`stress_tensor`
    (compression positive, so: the direction of major compression). Each
    fabric's is the eigenvector of its largest eigenvalue. The angle between
    two undirected directions ``a``, ``b`` is ``arccos |a·b|`` in [0°, 90°].

    Parameters
    ----------
    snapshot : Snapshot, Dataset or sequence of Snapshots
        One frame, or frames pooled for the fabrics with the stress averaged
        over frames.
    r : float
        Linearity of the cluster fabric (the critical linearity r_c).
    seeds, seed_fraction, seed
        Seeds of the cluster fabric.
    stress_region
        ``region`` of :func:`stress_tensor`.

    Returns
    -------
    pandas.DataFrame
        One row per fabric (``"contacts"``, ``"clusters"``): ``fabric``, ``r``,
        ``angle_deg`` (to the stress direction), ``anisotropy`` (fabric
        ``λ1 - λ_min``), ``stress_anisotropy`` (``(σ1 - σ_min) / |trace/dim|``),
        and in 2-D the directions ``fabric_dir_deg`` and ``stress_dir_deg``
        (counter-clockwise from +x, [0°, 180°)). The angle is meaningless
        (near-degenerate eigenvectors) when an anisotropy is near 0.
    """
    _check_r(float(r), "alignment")
    # One pass over the frames (one in memory at a time): stress sum and both fabrics' moments.
    sig = None
    mom = {"contacts": None, "clusters": None}
    nf = 0
    for k, snap in enumerate(_snapshots(snapshot, desc="alignment")):
        st = stress_tensor(snap, stress_region).to_numpy()
        sig = st if sig is None else sig + st
        nf += 1
        net = _network(snap)
        parts = {
            "contacts": _moments([snap.normals[_network_mask(snap)]], snap.dim),
            "clusters": _moments((v for _, v in cluster_vectors(snap, net, float(r), seeds=seeds,
                                                                 seed_fraction=seed_fraction,
                                                                 seed=_frame_rng(seed, k))), snap.dim),
        }
        for key, m in parts.items():
            mom[key] = m if mom[key] is None else tuple(a + b for a, b in zip(mom[key], m, strict=True))
    if sig is None:
        raise ValueError("alignment got no frames.")
    sig = sig / nf
    w, v = _principal(sig)
    s_dir = v[:, 0]
    s_aniso = float((w[0] - w[-1]) / abs(np.trace(sig) / sig.shape[0])) if np.trace(sig) != 0 else np.nan
    fabrics = []
    for key, (m2, m4, n) in mom.items():
        t2, t4 = (m2 / n, m4 / n) if n else (np.full(m2.shape, np.nan), np.full(m4.shape, np.nan))
        fabrics.append(Fabric(t2, t4, key, float(r) if key == "clusters" else None, n))
    rows = []
    for fab in fabrics:
        d = fab.principal_direction if fab.n else np.full(sig.shape[0], np.nan)
        ang = float(np.degrees(np.arccos(np.clip(abs(float(d @ s_dir)), 0, 1)))) if fab.n else np.nan
        row = {"fabric": fab.kind, "r": np.nan if fab.r is None else fab.r, "angle_deg": ang,
               "anisotropy": fab.anisotropy if fab.n else np.nan, "stress_anisotropy": s_aniso}
        if sig.shape[0] == 2:
            row["fabric_dir_deg"] = _direction_angle_deg(d) if fab.n else np.nan
            row["stress_dir_deg"] = _direction_angle_deg(s_dir)
        rows.append(row)
    return pd.DataFrame(rows)
