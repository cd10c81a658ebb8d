"""Building blocks of the protocols: polydisperse grains, loose initial states, particle walls."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ValidationError

__all__ = [
    "lattice_capacity",
    "loose_packing",
    "mean_grain_volume",
    "polydisperse_radii",
    "wall_line",
    "wall_plane",
]

#: Diameter range of the grains, as a fraction of d_p (Supplement sec. 1).
DIAMETER_RANGE = (0.8, 1.2)
#: Minimum centre distance in the initial loose state (Supplement sec. 3.1), d_p.
MIN_DISTANCE = 1.5


def polydisperse_radii(rng: np.random.Generator, n: int, diameters=DIAMETER_RANGE) -> np.ndarray:
    """Radii of ``n`` grains whose diameters are uniform in ``diameters`` (d_p)."""
    lo, hi = diameters
    return 0.5 * rng.uniform(lo, hi, size=n)


def mean_grain_volume(dim: int, diameters=DIAMETER_RANGE) -> float:
    """Mean area (2-D: pi d^2/4) or volume (3-D: pi d^3/6) of a grain, d uniform in ``diameters``."""
    lo, hi = diameters
    if dim == 2:
        d2 = (hi**3 - lo**3) / (3 * (hi - lo))
        return math.pi / 4 * d2
    d3 = (hi**4 - lo**4) / (4 * (hi - lo))
    return math.pi / 6 * d3


def lattice_capacity(lo, hi, spacing: float = MIN_DISTANCE) -> int:
    """How many grains :func:`loose_packing` can place in ``[lo, hi]`` at least ``spacing`` apart."""
    span = np.asarray(hi, float) - np.asarray(lo, float)
    return int(np.prod(np.floor(span / spacing)))


def loose_packing(
    rng: np.random.Generator,
    n: int,
    lo,
    hi,
    *,
    min_distance: float = MIN_DISTANCE,
    max_diameter: float = DIAMETER_RANGE[1],
) -> np.ndarray:
    """``n`` centres in the box ``[lo, hi]`` no two closer than ``min_distance`` and no overlap.

    A jittered simple-cubic lattice: as many sites as fit with spacing
    ``a >= max(min_distance, max_diameter) `` is laid out, ``n`` of them are
    drawn at random, and each is displaced uniformly by up to
    ``(a - min_distance)/2`` per axis, so any two centres stay at least
    ``min_distance`` apart. Centres keep half a spacing from the faces.
    """
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    dim = lo.size
    span = hi - lo
    need = max(min_distance, max_diameter)
    # largest spacing that still gives n sites
    a = (np.prod(span) / n) ** (1.0 / dim)
    while a > need:
        counts = np.floor(span / a).astype(int)
        if np.prod(counts) >= n:
            break
        a = max(a * 0.99, need)
    counts = np.floor(span / a).astype(int)
    if np.prod(counts) < n:
        raise ValidationError(
            f"Cannot place {n} grains {min_distance} d_p apart in a box of size {span.tolist()}; "
            "make the box larger or the number of grains smaller.",
            problem="loose_packing",
        )
    sites = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), axis=-1).reshape(
        -1, dim
    )
    pick = rng.choice(len(sites), size=n, replace=False)
    pick.sort()
    jitter = 0.5 * (a - need)
    steps = span / counts
    x = lo + (sites[pick] + 0.5) * steps + rng.uniform(-jitter, jitter, size=(n, dim))
    return x


def wall_line(
    axis: int,
    coord: float,
    along: int,
    start: float,
    stop: float,
    *,
    periodic: bool = False,
    dim: int = 2,
) -> np.ndarray:
    """Centres of a close-packed line of unit-diameter wall particles.

    The line lies at ``x[axis] = coord`` and runs along axis ``along`` from
    ``start`` to ``stop`` (inclusive, spacing 1). Along a periodic axis,
    ``stop - start`` is the period and the spacing is adjusted to
    ``period / round(period)`` so the line closes on itself.
    """
    length = stop - start
    if periodic:
        k = max(round(length), 1)
        s = np.arange(k) * (length / k) + start
    else:
        k = math.ceil(length) + 1
        s = start + np.arange(k) * (length / (k - 1) if k > 1 else 0.0)
    x = np.zeros((s.size, dim))
    x[:, axis] = coord
    x[:, along] = s
    return x


def wall_plane(
    axis: int,
    coord: float,
    p_axis: int,
    p_range,
    q_axis: int,
    q_range,
    *,
    p_periodic: bool = False,
    q_periodic: bool = False,
) -> np.ndarray:
    """Centres of a triangular lattice of unit-diameter wall particles in a plane (3-D).

    Rows run along ``p_axis`` (spacing 1), stacked along ``q_axis`` every
    sqrt(3)/2 with alternate rows shifted by half a spacing. Along periodic
    directions the spacings are stretched slightly so the lattice closes on
    itself (an even number of rows along a periodic ``q``).
    """
    p0, p1 = p_range
    q0, q1 = q_range
    lp, lq = p1 - p0, q1 - q0
    if p_periodic:
        npnt = max(round(lp), 1)
        sp = lp / npnt
    else:
        npnt = math.ceil(lp) + 1
        sp = lp / (npnt - 1)
    h = math.sqrt(3) / 2
    if q_periodic:
        nrow = max(2 * round(lq / (2 * h)), 2)
        sq = lq / nrow
    else:
        nrow = math.ceil(lq / h) + 1
        sq = lq / (nrow - 1)
    pts = []
    for r in range(nrow):
        shift = 0.5 * sp if r % 2 else 0.0
        p = p0 + shift + np.arange(npnt) * sp
        if not p_periodic and r % 2:
            p = p[p <= p1 + 1e-9]
        row = np.zeros((p.size, 3))
        row[:, axis] = coord
        row[:, p_axis] = p
        row[:, q_axis] = q0 + r * sq
        pts.append(row)
    return np.vstack(pts)
