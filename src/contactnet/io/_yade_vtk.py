"""Body ids of a ``VTKExporter.exportInteractions`` file written without them.

With YADE's default ``what`` an interactions file holds, per interaction,
the two end points of a line and nothing else: ``pos(id1)`` (unwrapped in a
periodic cell) and ``pos(id2) + hSize . cellDist``, both at ``%g``. Each end
point is matched to the nearest sphere of the spheres export of the same
iteration (``exportSpheres``: wrapped positions; ``textExt``: unwrapped) with
a KD-tree, through the periodic cell when there is one (``exportPeriodicCell``
or ``box=``). The tolerance is the rounding of the printed numbers; an end
point with no sphere within it, or with two, is refused.
"""

from __future__ import annotations

import numpy as np

from ._core import Where

__all__ = ["match_end_points", "peri_cell"]


def peri_cell(where: Where, points: np.ndarray, line: int) -> np.ndarray:
    """``hSize`` (3 x 3, columns the cell vectors) from the 8 vertices ``exportPeriodicCell`` writes."""
    if points.shape != (8, 3):
        raise where.error(
            f"expected the 8 vertices of VTKExporter.exportPeriodicCell, found {len(points)} points",
            line,
        )
    # vertices hSize * (0,0,1), (0,1,1), (1,1,1), (1,0,1), (0,0,0), (0,1,0), (1,1,0), (1,0,0)
    h = np.column_stack([points[7], points[5], points[0]])
    corner = np.array(
        [[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1], [0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]]
    )
    expect = corner @ h.T
    scale = max(float(np.abs(h).max()), 1e-300)
    if np.abs(expect - points).max() > 1e-5 * scale or np.any(np.diag(h) <= 0):
        raise where.error(
            "the 8 points are not the vertices of a periodic cell as exportPeriodicCell writes them",
            line,
        )
    return h


def match_end_points(
    where: Where,
    p1: np.ndarray,
    p2: np.ndarray,
    first_line: int,
    points_line: int,
    x: np.ndarray,
    ids: np.ndarray,
    eps: float,
    cell: tuple[np.ndarray, np.ndarray] | None,
    periodic_hint: str,
) -> tuple[np.ndarray, np.ndarray]:
    """``(id1, id2)`` of each interaction from its end points ``p1``, ``p2`` (rows of 3).

    Parameters
    ----------
    first_line : int
        Line of interaction 0 (its ``LINES`` entry): interaction ``r`` is at ``first_line + r``.
    points_line : int
        Line of the first end point (``p1[0]``); ``p1[r]`` is at ``points_line + 2 r``.
    x, ids : numpy.ndarray
        Sphere positions (rows of 3) and body ids of the spheres export.
    eps : float
        Relative rounding of the printed numbers (``%g``: 5e-6).
    cell : (lo, L) or None
        The periodic cell: origin and edge lengths (all three axes periodic).
    periodic_hint : str
        What to say when an end point matches nothing (how to give the cell).
    """
    from scipy.spatial import cKDTree

    n = len(p1)
    if not len(x):
        raise where.error(
            "the interactions have end points but the spheres export has no spheres", first_line
        )
    pts = np.concatenate([p1, p2]) if n else np.empty((0, 3))
    # each coordinate printed with %g is within eps |value| of the double: an end point and
    # its sphere (the same double, or it shifted by a whole cell vector) differ by at most
    # eps (|end point| + |sphere|), plus the cell edges' own rounding times the images
    scale = np.abs(pts).max(axis=0) if n else np.zeros(3)
    scale = scale + np.abs(x).max(axis=0)
    if cell is not None:
        lo, L = cell
        scale = scale + 2 * L + np.abs(lo)
        tol = 2 * eps * float(scale.max()) * (1 + 1e-9)
        xs = np.mod(x - lo, L)
        ps = np.mod(pts - lo, L)
        xs[xs >= L] = 0.0
        ps[ps >= L] = 0.0
        tree = cKDTree(xs, boxsize=L)
    else:
        tol = 2 * eps * float(scale.max()) * (1 + 1e-9)
        xs, ps = x, pts
        tree = cKDTree(xs)
    k = 2 if len(x) > 1 else 1
    d, q = tree.query(ps, k=k, p=np.inf)
    if k == 1:
        d, q = d[:, None], q[:, None]
        d = np.column_stack([d[:, 0], np.full(len(d), np.inf)])
    far = d[:, 0] > tol
    twice = d[:, 1] <= tol
    bad = far | twice
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        r, end = e % n, e // n
        p = pts[e]
        at = f"end point {end + 1} of interaction {r} ({p[0]:.6g} {p[1]:.6g} {p[2]:.6g}, line {points_line + 2 * r + end})"
        if far[e]:
            why = (
                f"{at} is {d[e, 0]:.3g} from the nearest sphere of the spheres export (tolerance "
                f"{tol:.2g}, the rounding of the printed numbers); expected every end point at a "
                f"sphere's centre: the spheres export of the same iteration, all spheres exported, "
                f"no facet, box or wall bodies (an export without ids cannot name them: export with "
                f"what=dict(id1='i.id1', id2='i.id2', ...)){periodic_hint}"
            )
        else:
            a, b = ids[q[e, 0]], ids[q[e, 1]]
            why = (
                f"{at} is within the tolerance {tol:.2g} of two spheres, {a} and {b} (distances "
                f"{d[e, 0]:.3g} and {d[e, 1]:.3g}): ambiguous; export the interactions with "
                "what=dict(id1='i.id1', id2='i.id2', ...)"
            )
        raise where.error(why, first_line + r)
    id1, id2 = ids[q[:n, 0]], ids[q[n:, 0]]
    same = id1 == id2
    if same.any():
        r = int(np.flatnonzero(same)[0])
        raise where.error(
            f"both end points of interaction {r} (lines {points_line + 2 * r} and {points_line + 2 * r + 1}) "
            f"are sphere {id1[r]}: a sphere with its own periodic image, or a wrong cell",
            first_line + r,
        )
    return id1, id2
