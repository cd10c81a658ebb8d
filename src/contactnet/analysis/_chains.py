"""Force chains after Peters et al. (2005), the classical baseline, and their overlap with the linearity network.

``force_chains``
    Per-particle Love-Weber stress tensors, the most compressive principal
    stress of each grain, and chains of highly stressed grains whose branch
    vectors follow the grains' principal directions (Peters, Muthuswamy,
    Wibowo & Tordesillas, "Characterization of force chains in granular
    material", Phys. Rev. E 72, 041307, 2005).
``chain_overlap``
    The fraction of the chain contacts that lie inside the linearity
    subnetwork at ``r``, beside the same fraction for force-shuffled copies.

The rules, and where they differ from a literal reading of Peters et al.,
are in docs/force-chains.md.
"""

from __future__ import annotations

import numbers

import numpy as np
import pandas as pd
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from .._args import bad, check_r, check_seed
from ..errors import ParameterError
from ..tables import Snapshot
from ._common import contact_force_vectors, frame_rng, require_forces
from ._null import shuffle_snapshot
from ._result import Result

__all__ = ["ChainOverlap", "ForceChains", "chain_overlap", "force_chains", "particle_stress"]

_AXES = "xyz"


# ---------------------------------------------------------------- stress
def particle_stress(snap: Snapshot) -> np.ndarray:
    r"""Love-Weber stress tensor of every particle, shape (n_particles, dim, dim).

    ``σ^p_ab = -(1/V_p) Σ_c f^p_a (x_c - x_p)_b`` over the network contacts
    ``c`` of particle ``p`` (wall-wall contacts left out), ``f^p`` the force
    on ``p`` (``fx fy fz`` on i and its opposite on j, or the normal part
    ``-fn n`` when the table has no vectors), ``x_c`` the contact point
    (:meth:`Snapshot.contact_points`), the arm taken through the minimum
    image, ``V_p`` the particle's volume (``π R²`` in 2-D, ``4/3 π R³`` in
    3-D). Compression positive, first index the force component, as
    :func:`stress_tensor`. Units: force per area (3-D) or per length (2-D).
    """
    dim = snap.dim
    n = snap.n_particles
    out = np.zeros((n, dim, dim))
    if snap.n_contacts == 0:
        return out
    f = contact_force_vectors(snap)
    use = snap.network_mask()
    ci, cj = snap.contact_index()
    x = snap.positions
    xc = snap.contact_points()
    for rows, sign in ((ci, 1.0), (cj, -1.0)):
        r, fp = rows[use], sign * f[use]
        arm = snap.box.minimum_image(xc[use] - x[r])
        outer = -(fp[:, :, None] * arm[:, None, :]).reshape(len(r), dim * dim)
        for k in range(dim * dim):
            out.reshape(n, dim * dim)[:, k] += np.bincount(r, weights=outer[:, k], minlength=n)
    R = snap.particles["radius"].to_numpy(dtype=np.float64)
    vol = np.pi * R**2 if dim == 2 else 4.0 / 3.0 * np.pi * R**3
    return out / vol[:, None, None]


def _principal_stress(sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Largest and smallest eigenvalue of each symmetric part, and the unit eigenvector of the largest."""
    w, v = np.linalg.eigh(0.5 * (sigma + np.swapaxes(sigma, 1, 2)))
    return w[:, -1], w[:, 0], v[:, :, -1]


# ------------------------------------------------------------ arguments
def _check_angle(angle, who: str) -> float:
    if isinstance(angle, bool) or not isinstance(angle, numbers.Real):
        raise bad("angle", who, "a number in (0, 90) (degrees)", angle, cls=TypeError)
    if not 0.0 < float(angle) < 90.0:
        raise bad("angle", who, "in (0, 90)", angle)
    return float(angle)


def _check_stress(stress, who: str):
    if isinstance(stress, str):
        if stress != "mean":
            raise bad("stress", who, "'mean' or a finite number (stress units)", stress)
        return stress
    if (
        isinstance(stress, bool)
        or not isinstance(stress, numbers.Real)
        or not np.isfinite(float(stress))
    ):
        raise bad(
            "stress",
            who,
            "'mean' or a finite number (stress units)",
            stress,
            cls=ParameterError if isinstance(stress, numbers.Real) else TypeError,
        )
    return float(stress)


def _check_min_length(min_length, who: str) -> int:
    if isinstance(min_length, bool) or not isinstance(min_length, numbers.Integral):
        raise bad("min_length", who, "an int >= 2", min_length, cls=TypeError)
    if int(min_length) < 2:
        raise bad("min_length", who, "an int >= 2", min_length)
    return int(min_length)


# --------------------------------------------------------------- chains
def _pick_links(snap, d, stressed, cos_max):
    """Contact rows of the links kept: qualifying at both ends and each end's best on its side.

    Returns the rows and, per row, the weaker of its two alignments ``|cos|``.
    """
    ci, cj = snap.contact_index()
    cand = np.flatnonzero(snap.network_mask() & stressed[ci] & stressed[cj])
    x = snap.positions
    b = snap.box.minimum_image(x[cj[cand]] - x[ci[cand]])
    b /= np.linalg.norm(b, axis=1)[:, None]
    cos_i = np.einsum("ka,ka->k", b, d[ci[cand]])
    cos_j = np.einsum("ka,ka->k", b, d[cj[cand]])
    ok = (np.abs(cos_i) > cos_max) & (np.abs(cos_j) > cos_max)
    cand, cos_i, cos_j = cand[ok], cos_i[ok], cos_j[ok]
    m = cand.size
    # Half-links: the end p, the side of p's principal axis the partner lies on, p's alignment.
    p = np.concatenate([ci[cand], cj[cand]])
    q = np.concatenate([cj[cand], ci[cand]])
    side = np.concatenate([cos_i > 0, -cos_j > 0])
    score = np.abs(np.concatenate([cos_i, cos_j]))
    order = np.lexsort((q, -score, side, p))
    first = np.ones(order.size, bool)
    first[1:] = (p[order][1:] != p[order][:-1]) | (side[order][1:] != side[order][:-1])
    chosen = np.bincount(order[first] % max(m, 1), minlength=m)
    keep = chosen == 2
    return cand[keep], np.minimum(np.abs(cos_i), np.abs(cos_j))[keep]


def _components(n, a, b):
    g = coo_matrix((np.ones(a.size), (a, b)), shape=(n, n)).tocsr()
    return g, connected_components(g, directed=False)[1]


def _chain_paths(n, a, b, weak, min_length):
    """Order the paths of the kept links (degree <= 2): (particle rows, chain of each, kept link mask).

    A closed loop is opened at its weakest link (smallest ``weak``, the last
    such link on ties). Paths shorter than ``min_length`` are dropped.
    """
    g, lab = _components(n, a, b)
    nv = np.bincount(lab)
    ne = np.bincount(lab[a], minlength=nv.size)
    loop = (ne == nv) & (ne > 0)
    keep = np.ones(a.size, bool)
    if loop.any():
        e = np.flatnonzero(loop[lab[a]])
        o = e[np.lexsort((-e, weak[e], lab[a[e]]))]
        head = np.ones(o.size, bool)
        head[1:] = lab[a[o]][1:] != lab[a[o]][:-1]
        keep[o[head]] = False
        g, lab = _components(n, a[keep], b[keep])
    nv = np.bincount(lab)
    long = nv >= min_length
    deg = np.bincount(np.concatenate([a[keep], b[keep]]), minlength=n)
    ends = np.flatnonzero((deg == 1) & long[lab])
    starts = ends[np.unique(lab[ends], return_index=True)[1]]  # the end with the lower row
    if starts.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), keep & long[lab[a]]
    dist = dijkstra(g, directed=False, indices=starts, unweighted=True, min_only=True)
    rows = np.flatnonzero(long[lab])
    rows = rows[np.lexsort((dist[rows], lab[rows]))]
    return rows, lab[rows], keep & long[lab[a]]


class ForceChains(Result):
    """Force chains of one frame (:func:`force_chains`).

    Attributes
    ----------
    threshold : float
        The σ1 above which a grain is highly stressed (stress units).
    frame : int
        The snapshot's frame id.
    contact_rows : numpy.ndarray of int64
        Rows of the snapshot's contacts table that join consecutive particles
        of a chain, with :attr:`contact_chain` the chain of each.
    """

    title = "Force chains (Peters et al. 2005)"

    def __init__(
        self, snapshot, chains, members, stress, contact_rows, contact_chain, threshold, params
    ):
        super().__init__(params)
        self._snapshot = snapshot
        self._chains = chains
        self._members = members
        self._stress = stress
        self.contact_rows = contact_rows
        self.contact_chain = contact_chain
        self.threshold = float(threshold)
        self.frame = snapshot.frame

    @property
    def n_chains(self) -> int:
        return len(self._chains)

    def to_frame(self) -> pd.DataFrame:
        """One row per chain.

        Columns ``chain`` (id from 0, in the order of each chain's smallest
        particle id), ``particles`` (tuple of particle ids in order along the
        chain), ``length`` (number of particles), ``mean_stress`` (mean σ1 of
        its particles, stress units), ``orientation`` (degrees: in 2-D the
        angle of the end-to-end vector from +x, counter-clockwise, in
        ``[0, 180)``; in 3-D its polar angle from +z, in ``[0, 90]``; the
        particles are ordered so the vector points up), ``extent`` (length
        of the end-to-end vector, length units, minimum image step by step).
        """
        return self._chains.copy()

    def particles_frame(self) -> pd.DataFrame:
        """Chain membership: columns ``chain``, ``id``, ``position`` (0 .. length - 1 along the chain)."""
        return self._members.copy()

    def particle_stress(self) -> pd.DataFrame:
        """Per particle: ``id``, ``wall``, ``sigma1``, ``sigma_min`` (largest and smallest principal
        stress, compression positive), ``d_x d_y (d_z)`` (unit direction of σ1, sign arbitrary),
        ``stressed`` (highly stressed grain) and ``chain`` (-1 for none)."""
        return self._stress.copy()

    def summary(self) -> dict:
        grains = ~self._stress["wall"].to_numpy()
        n_in = len(self._members)
        return {
            "frame": self.frame,
            "chains": self.n_chains,
            "mean length": float(self._chains["length"].mean()) if self.n_chains else float("nan"),
            "grains in chains": n_in / max(int(grains.sum()), 1),
            "threshold": self.threshold,
        }

    def plot(self, ax=None, **kwargs):
        """The packing (:func:`contactnet.plot.packing`) with the chain contacts highlighted; return the Axes."""
        from ..plot import packing

        return packing(self._snapshot, ax=ax, highlight=self.contact_rows, **kwargs)


def force_chains(
    snap: Snapshot, *, angle: float = 45.0, stress="mean", min_length: int = 3
) -> ForceChains:
    r"""Force chains after Peters et al. (2005): aligned paths of highly stressed grains.

    1. **Particle stress** (Love-Weber): ``σ^p = -(1/V_p) Σ_c f^p ⊗ (x_c - x_p)``
       over the contacts of particle p (:func:`particle_stress`; compression
       positive, ``V_p`` the particle's volume, its area in 2-D).
    2. **Principal stress**: σ1, the largest eigenvalue of the symmetric part
       of ``σ^p`` (the most compressive), and its unit eigenvector ``d_p``
       (an axis: its sign is irrelevant).
    3. **Highly stressed grains**: non-wall particles with ``σ1 > 0`` and
       ``σ1 >= threshold``, the threshold the mean σ1 over the non-wall
       particles (``stress="mean"``) or the number given. Ties count as
       above (within ``1e-12`` of the largest σ1), so a packing in which every
       grain carries the same stress is all highly stressed; an unloaded one
       (all σ1 = 0) has none. Wall particles are never in a chain.
    4. **Qualifying links**: network contacts between two highly stressed
       grains whose branch vector (centre to centre, minimum image) makes an
       angle strictly below ``angle`` with the principal axis of *both*
       grains (``|cos| > cos(angle)``).
    5. **Best link on each side**: a grain's qualifying partners lie on one
       of the two sides of its principal axis (sign of ``branch · d_p``).
       On each side the grain chooses the partner best aligned with its
       axis (largest ``|cos|``; the lower id on ties). A link is kept when
       *both* its grains choose it. Every grain then has at most two kept
       links, one ahead and one behind, so the kept links form paths (and,
       rarely, closed loops, opened at their weakest link: the smallest of
       the two alignments). This is Peters' propagation -- from a grain
       to its best-aligned qualifying neighbour, from both ends -- made
       independent of where the search starts; each grain is in at most one
       chain.
    6. **Chains**: the paths of at least ``min_length`` grains.

    Parameters
    ----------
    snap : Snapshot
        One frame with contact forces (``fx fy fz`` used when present, else
        the normal part ``-fn n``).
    angle : float
        Largest angle (degrees, in (0, 90)) between a link's branch vector
        and each of its grains' principal axes. Peters et al. use 45.
    stress : "mean" or float
        The σ1 threshold of a highly stressed grain: the mean over the
        non-wall particles, or a value in stress units (force per area in
        3-D, per length in 2-D).
    min_length : int
        Fewest particles in a chain (>= 2); Peters et al. use 3.

    Returns
    -------
    ForceChains
        ``to_frame()``: one row per chain (``chain``, ``particles``,
        ``length``, ``mean_stress``, ``orientation``, ``extent``);
        ``particles_frame()``: ``chain, id, position``; ``particle_stress()``;
        ``contact_rows``: the contacts joining consecutive chain particles.

    Raises
    ------
    ParameterError
        On an angle outside (0, 90), a bad ``stress`` or ``min_length``.
    DataError
        When the frame has contacts but no forces.

    Examples
    --------
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lammps-compress-2d")[0]
    >>> fc = cn.force_chains(s)
    >>> fc.n_chains > 0
    True
    >>> sorted(fc.to_frame().columns)
    ['chain', 'extent', 'length', 'mean_stress', 'orientation', 'particles']
    """
    who = "force_chains"
    if not isinstance(snap, Snapshot):
        raise TypeError(
            f"The 'snap' parameter of {who} must be a Snapshot. Got {type(snap).__name__} instead."
        )
    angle = _check_angle(angle, who)
    stress = _check_stress(stress, who)
    min_length = _check_min_length(min_length, who)
    require_forces(snap, who)
    dim, n = snap.dim, snap.n_particles
    wall = snap.particles["wall"].to_numpy(dtype=bool)
    ids = snap.particles["id"].to_numpy()
    s1, smin, d = _principal_stress(particle_stress(snap))
    grains = ~wall
    thr = (float(s1[grains].mean()) if grains.any() else 0.0) if stress == "mean" else stress
    tol = 1e-12 * (float(np.abs(s1[grains]).max()) if grains.any() else 0.0)
    stressed = grains & (s1 > 0) & (s1 >= thr - tol)

    rows_kept, weak = _pick_links(snap, d, stressed, np.cos(np.radians(angle)))
    ci, cj = snap.contact_index()
    a, b = ci[rows_kept], cj[rows_kept]
    order, lab, link_ok = _chain_paths(n, a, b, weak, min_length)

    # Renumber chains 0.. in label order (= order of each chain's smallest particle row, i.e. id).
    labels, start, length = np.unique(lab, return_index=True, return_counts=True)
    chain_of_row = np.full(n, -1, np.int64)
    pos = np.arange(order.size) - np.repeat(start, length)
    cid = np.repeat(np.arange(labels.size), length)
    # End-to-end vectors, summed step by step through the minimum image; flip chains that point down.
    x = snap.positions
    step = np.zeros((order.size, dim))
    if order.size:
        step[1:] = snap.box.minimum_image(x[order[1:]] - x[order[:-1]])
        step[start] = 0.0
    e = np.add.reduceat(step, start, axis=0) if order.size else np.zeros((0, dim))
    lead = np.zeros(labels.size, bool)
    decided = np.zeros(labels.size, bool)
    for ax in range(dim - 1, -1, -1):  # the highest nonzero component must be positive
        nz = ~decided & (e[:, ax] != 0)
        lead[nz] = e[nz, ax] < 0
        decided |= nz
    flip = np.repeat(lead, length)
    pos = np.where(flip, np.repeat(length, length) - 1 - pos, pos)
    e[lead] *= -1
    order = order[np.lexsort((pos, cid))]
    pos = np.arange(order.size) - np.repeat(start, length)
    chain_of_row[order] = cid

    if dim == 2:
        orient = np.degrees(np.arctan2(e[:, 1], e[:, 0])) % 180.0 if labels.size else np.zeros(0)
    else:
        ext = np.linalg.norm(e, axis=1)
        orient = np.degrees(np.arccos(np.clip(e[:, 2] / np.where(ext > 0, ext, 1), -1, 1)))
    part_ids = ids[order]
    chains = pd.DataFrame(
        {
            "chain": np.arange(labels.size, dtype=np.int64),
            "particles": [
                tuple(int(v) for v in part_ids[s : s + k])
                for s, k in zip(start, length, strict=True)
            ],
            "length": length.astype(np.int64),
            "mean_stress": np.add.reduceat(s1[order], start) / length
            if labels.size
            else np.zeros(0),
            "orientation": orient,
            "extent": np.linalg.norm(e, axis=1),
        }
    )
    members = pd.DataFrame(
        {"chain": cid, "id": part_ids.astype(np.int64), "position": pos.astype(np.int64)}
    )
    stress_tab = pd.DataFrame(
        {
            "id": ids,
            "wall": wall,
            "sigma1": s1,
            "sigma_min": smin,
            **{f"d_{_AXES[k]}": d[:, k] for k in range(dim)},
            "stressed": stressed,
            "chain": chain_of_row,
        }
    )
    crow = rows_kept[link_ok]
    corder = np.argsort(crow)
    crow = crow[corder]
    params = {"angle": angle, "stress": stress, "min_length": min_length}
    return ForceChains(
        snap, chains, members, stress_tab, crow, chain_of_row[ci[crow]], thr, params
    )


# -------------------------------------------------------------- overlap
class ChainOverlap(Result):
    """Share of the Peters chain contacts inside the linearity subnetwork, real and shuffled forces.

    Attributes
    ----------
    r : float
        The linearity of the subnetwork.
    fraction : float
        The share for the frame's own forces (NaN without chains).
    null : numpy.ndarray
        The share for each force-shuffled copy (NaN for a copy without chains).
    baseline : float
        The share of all network contacts that lie in the subnetwork: what
        contacts drawn at random would give.
    """

    title = "Peters chains in the linearity subnetwork"

    def __init__(self, table: pd.DataFrame, r: float, baseline: float, params):
        super().__init__(params)
        self._table = table
        self.r = float(r)
        self.baseline = float(baseline)
        self.fraction = float(table["fraction"].iloc[0])
        self.null = table.loc[table["forces"] == "shuffled", "fraction"].to_numpy(dtype=np.float64)

    def to_frame(self) -> pd.DataFrame:
        """One row per force set: ``forces`` ("real" or "shuffled"), ``copy`` (0 for the real forces),
        ``chains``, ``chain_contacts``, ``inside`` (chain contacts in the subnetwork), ``fraction``."""
        return self._table.copy()

    def summary(self) -> dict:
        null = self.null[np.isfinite(self.null)]
        return {
            "r": self.r,
            "fraction": self.fraction,
            "null mean": float(null.mean()) if null.size else float("nan"),
            "null std": float(null.std(ddof=1)) if null.size > 1 else float("nan"),
            "baseline": self.baseline,
        }

    def plot(self, ax=None, **kwargs):
        """The shuffled copies' fractions as a histogram, the real one and the baseline as lines."""
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots(layout="constrained")
        null = self.null[np.isfinite(self.null)]
        if null.size:
            ax.hist(
                null, bins=kwargs.pop("bins", 10), color="0.7", label="shuffled forces", **kwargs
            )
        ax.axvline(self.fraction, color="C3", label="real forces")
        ax.axvline(self.baseline, color="k", ls="--", label="all network contacts")
        ax.set_xlabel(f"fraction of chain contacts in the subnetwork at r = {self.r:g}")
        ax.set_ylabel("copies")
        ax.legend()
        return ax


def chain_overlap(
    snap: Snapshot,
    r: float,
    *,
    seed=0,
    n_null: int = 20,
    angle: float = 45.0,
    stress="mean",
    min_length: int = 3,
) -> ChainOverlap:
    """How much of the Peters force chains lies inside the linearity subnetwork at ``r``.

    The chain contacts are the contacts joining consecutive particles of a
    chain of :func:`force_chains`; the subnetwork is
    ``LinearityNetwork(snap).subnetwork_contacts(r)`` (contacts in at least
    one triplet with ``r_t >= r``, docs/definitions.md). The fraction of the
    chain contacts inside it is computed for the frame's forces and for
    ``n_null`` force-shuffled copies (:func:`shuffle_forces`; copy ``m``
    permuted with ``default_rng(SeedSequence([seed, m]))``). The subnetwork
    depends on geometry only, so it is the same for every copy: only the
    chains move. A real fraction well above the copies says the stress
    chains follow the quasilinear geometry beyond what any force
    assignment on that network gives.

    Parameters
    ----------
    snap : Snapshot
        One frame with contact forces.
    r : float
        Linearity in [0, 1], e.g. the critical linearity.
    seed : int >= 0, SeedSequence or Generator
        Seed of the shuffles.
    n_null : int
        Number of shuffled copies (>= 0).
    angle, stress, min_length
        As :func:`force_chains`.

    Returns
    -------
    ChainOverlap
        ``fraction``, ``null`` (one per copy), ``baseline`` (share of all
        network contacts in the subnetwork), ``to_frame()``.

    Examples
    --------
    >>> import contactnet as cn
    >>> s = cn.datasets.load("lammps-compress-2d")[0]
    >>> ov = cn.chain_overlap(s, 0.6, n_null=3)
    >>> 0 <= ov.fraction <= 1 and len(ov.null) == 3
    True
    """
    from ..graph import LinearityNetwork

    who = "chain_overlap"
    if not isinstance(snap, Snapshot):
        raise TypeError(
            f"The 'snap' parameter of {who} must be a Snapshot. Got {type(snap).__name__} instead."
        )
    r = check_r(r, who)
    seed = check_seed(seed, who)
    if isinstance(n_null, bool) or not isinstance(n_null, numbers.Integral):
        raise bad("n_null", who, "an int >= 0", n_null, cls=TypeError)
    if int(n_null) < 0:
        raise bad("n_null", who, "an int >= 0", n_null)
    opts = {"angle": angle, "stress": stress, "min_length": min_length}
    inside = np.zeros(snap.n_contacts, bool)
    inside[LinearityNetwork(snap).subnetwork_contacts(r)] = True
    net = snap.network_mask()
    baseline = float(inside[net].mean()) if net.any() else float("nan")

    def row(forces, copy, fc):
        k = int(fc.contact_rows.size)
        hit = int(inside[fc.contact_rows].sum())
        return {
            "forces": forces,
            "copy": copy,
            "chains": fc.n_chains,
            "chain_contacts": k,
            "inside": hit,
            "fraction": hit / k if k else float("nan"),
        }

    rows = [row("real", 0, force_chains(snap, **opts))]
    for m in range(int(n_null)):
        null = shuffle_snapshot(snap, frame_rng(seed, m), who)
        rows.append(row("shuffled", m, force_chains(null, **opts)))
    params = {"r": r, "seed": seed, "n_null": int(n_null), **opts}
    return ChainOverlap(pd.DataFrame(rows), r, baseline, params)
