"""Helpers shared by the force, orientation, path and fabric analyses.

Frame-level pieces every "one frame -> small arrays" function needs: the
seed generator of frame ``k``, the force checks, the network contacts (every
contact but wall-wall, ``Snapshot.network_mask``), force vectors, the
contacts of a linearity subnetwork, linearity lists and density histograms.
Definitions: docs/definitions.md §3 (contact points, subnetworks), §5
(walls) and docs/forces.md (common quantities).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .._args import check_r, check_seed
from ..errors import DataError
from ..tables import Snapshot
from ._result import Result

__all__ = [
    "AXES",
    "TableResult",
    "contact_force_vectors",
    "frame_rng",
    "histogram_rows",
    "mean_fn",
    "network",
    "r_list",
    "require_forces",
    "sampled_clusters",
    "selected_rows",
]

AXES = "xyz"


def frame_rng(seed, k: int) -> np.random.Generator:
    """The generator of configuration ``k``: ``SeedSequence([seed, k])``, as :func:`percolation` draws.

    ``seed`` is an int >= 0 or a ``SeedSequence`` (then spawned with key
    ``k``), so every backend gives the same draws; a ``Generator`` is used
    as given (reproducible in one process only).
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        return np.random.default_rng(
            np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, int(k)))
        )
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(k)]))


def require_forces(snap: Snapshot, who: str) -> np.ndarray:
    """``fn`` of every contact; :class:`DataError` when a frame with contacts lacks them."""
    # An empty frame (e.g. before the grains reach the floor) has no forces to lack.
    if snap.n_contacts and not snap.has_forces:
        raise DataError(
            f"{who} needs contact forces, but frame {snap.frame} has no 'fn' values (all NaN). "
            "Read a dump with force columns."
        )
    fn = snap.contacts["fn"].to_numpy(dtype=np.float64)
    if np.isnan(fn).any():
        raise DataError(
            f"{who} needs a normal force on every contact, but frame {snap.frame} has "
            f"{int(np.isnan(fn).sum())} contact(s) with fn = NaN."
        )
    return fn


def mean_fn(snap: Snapshot, who: str) -> tuple[np.ndarray, float]:
    """``fn`` of every contact and ``<fn>`` over the network contacts (force units).

    ``<fn>`` is NaN for a frame without network contacts (grains still
    falling, an empty frame); ensemble reductions skip such frames.
    """
    fn = require_forces(snap, who)
    mask = snap.network_mask()
    if not mask.any():
        return fn, float("nan")
    return fn, float(fn[mask].mean())


def contact_force_vectors(snap: Snapshot) -> np.ndarray:
    """Force on particle ``i`` from ``j`` for every contact, shape (n_contacts, dim), force units.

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
    fn = require_forces(snap, "The contact force vector")
    return -fn[:, None] * snap.normals


def r_list(r, who: str, *, allow_none: bool = False) -> list:
    """Linearities as a list of floats in [0, 1] (``_args.check_r``), in the order given.

    ``allow_none``: ``None`` (alone or inside the sequence) stands for the
    whole contact network.
    """
    if r is None and allow_none:
        return [None]
    items = [r] if np.ndim(r) == 0 else list(np.asarray(r, dtype=object).ravel())
    if not items:
        from .._args import bad

        raise bad("r", who, "a number in [0, 1] or a non-empty sequence of them", r)
    return [None if (v is None and allow_none) else check_r(v, who) for v in items]


def network(snap: Snapshot, **kwargs):
    """The snapshot's ``LinearityNetwork`` (imported lazily: the graph layer loads numba)."""
    from ..graph import LinearityNetwork

    return LinearityNetwork(snap, **kwargs)


def sampled_clusters(
    net, r, *, seeds="random", seed_fraction=0.1, seed=0
) -> tuple[list, np.ndarray]:
    """The distinct sampled clusters at ``r`` and how many seeds grew each.

    Every seed option of ``LinearityNetwork.clusters``; seeds that are no
    cluster (no kept triplet) are left out. Seeds that grow the same set of
    contacts (e.g. every seed in the giant strongly connected component)
    give one entry. Returns ``(members, multiplicity)``: a list of sorted
    contact-row arrays and an int64 array of the number of seeds behind each
    (docs/definitions.md §4, §7).
    """
    cl = net.clusters(r, seeds=seeds, seed_fraction=seed_fraction, seed=seed)
    index: dict = {}
    members: list = []
    mult: list = []
    for s in cl["seed_row"].to_numpy():
        m = np.sort(np.asarray(net.cluster_members(int(s), r), dtype=np.int64))
        key = (m.size, m.tobytes())
        k = index.get(key)
        if k is None:
            index[key] = len(members)
            members.append(m)
            mult.append(1)
        else:
            mult[k] += 1
    return members, np.asarray(mult, dtype=np.int64)


def selected_rows(net, r, *, seeds=None, seed_fraction=0.1, seed=0) -> np.ndarray:
    """Contact rows of the subnetwork at ``r`` (``seeds=None``) or of the sampled clusters.

    ``seeds=None`` gives the subnetwork of docs/definitions.md §3 (contacts in
    at least one triplet with ``r_t >= r``); any seed option of ``clusters``
    gives the union of the contacts of the clusters grown from those seeds
    (:func:`sampled_clusters`).
    """
    if seeds is None:
        return np.asarray(net.subnetwork_contacts(r), dtype=np.int64)
    parts, _ = sampled_clusters(net, r, seeds=seeds, seed_fraction=seed_fraction, seed=seed)
    if not parts:
        return np.zeros(0, np.int64)
    return np.unique(np.concatenate(parts))


def histogram_rows(count: np.ndarray, edges: np.ndarray, total: int, **labels) -> pd.DataFrame:
    """Density per bin from counts, normalised by every counted value (also those outside the bins)."""
    count = np.asarray(count)
    width = np.diff(edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        P = count / (total * width) if total else np.full(count.size, np.nan)
    df = pd.DataFrame(
        {
            "x_lo": edges[:-1],
            "x_hi": edges[1:],
            "x": 0.5 * (edges[:-1] + edges[1:]),
            "P": P,
            "count": count.astype(np.int64),
            "n": int(total),
        }
    )
    for k, v in reversed(labels.items()):
        df.insert(0, k, v)
    return df


def check_seed_args(who: str, seeds, seed_fraction, seed, *, allow_none: bool = False):
    """``seeds``, ``seed_fraction`` and ``seed`` checked through :mod:`contactnet._args`."""
    from .._args import check_fraction, check_seeds

    if not (allow_none and seeds is None):
        seeds = check_seeds(seeds, who)
    return seeds, check_fraction(seed_fraction, who), check_seed(seed, who)


class TableResult(Result):
    """A result held as one tidy table, :attr:`table`; :meth:`to_frame` returns a copy.

    Subclasses document the columns and add :meth:`summary` and :meth:`plot`.
    """

    def __init__(self, table: pd.DataFrame, params: dict | None = None):
        super().__init__(params)
        self.table = table

    def to_frame(self) -> pd.DataFrame:
        """The result's table (see the class docstring for its columns)."""
        return self.table.copy()
