"""The force-chain picture: the packing drawn to scale with its contact forces."""

from __future__ import annotations

import numpy as np

__all__ = ["packing"]

_AXES = "xyz"


def _new_axes(ax):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(6, 6), layout="constrained")
    return ax


def packing(snapshot, ax=None, *, r: float | None = None, highlight=None, slab=None, normal_axis: int = 2,
            cmap: str = "viridis", max_width: float = 4.0, colorbar: bool = True, show_walls: bool = True):
    """Draw the packing to scale with contacts as lines whose width and colour follow fn.

    Parameters
    ----------
    snapshot : Snapshot
        The frame to draw.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new square figure when omitted.
    r : float, optional
        Highlight the subnetwork of linearity ``r`` (contacts in at least one
        triplet with ``r_t >= r``, docs/definitions.md §3), e.g. the critical
        linearity; the other contacts are drawn thin and grey.
    highlight : array of int, optional
        Contact rows to highlight instead (e.g. the members of clusters).
    slab : (float, float), optional
        3-D only: draw the particles whose coordinate along ``normal_axis``
        lies in ``[lo, hi]``, projected onto the other two axes (default: a
        slab two mean diameters thick through the middle of the box).
    normal_axis : int
        3-D only: the axis the slab is perpendicular to (default z).
    cmap : str
        Colormap of the contact lines by ``fn``.
    max_width : float
        Line width (points) of the strongest contact; widths scale with
        ``fn / max(fn)``. Without forces, every contact has width 1.
    colorbar : bool
        Add a colorbar for ``fn``.
    show_walls : bool
        Draw wall particles (in dark grey).

    Returns
    -------
    matplotlib.axes.Axes

    Notes
    -----
    A contact across a periodic boundary is drawn as two half-length stubs,
    one from each particle towards its partner's nearest image, so no line
    crosses the box.
    """
    import matplotlib.colors as mcolors
    from matplotlib.collections import EllipseCollection, LineCollection

    ax = _new_axes(ax)
    p = snapshot.particles
    c = snapshot.contacts
    dim = snapshot.dim
    x_all = snapshot.positions
    rad = p["radius"].to_numpy()
    keep = np.ones(len(p), bool)
    plane = [0, 1]
    if dim == 3:
        plane = [a for a in range(3) if a != normal_axis]
        coord = x_all[:, normal_axis]
        if slab is None:
            mid = 0.5 * (snapshot.box.lo[normal_axis] + snapshot.box.hi[normal_axis])
            d = 2 * rad.mean() if len(rad) else 1.0
            slab = (mid - d / 2, mid + d / 2)
        keep = (coord >= slab[0]) & (coord <= slab[1])
    if not show_walls:
        keep &= ~p["wall"].to_numpy()
    xy = x_all[:, plane]
    wall = p["wall"].to_numpy()
    face = np.where(wall[keep, None], [[0.35, 0.35, 0.35, 1.0]], [[0.85, 0.85, 0.88, 1.0]])
    discs = EllipseCollection(2 * rad[keep], 2 * rad[keep], np.zeros(keep.sum()), units="xy",
                              offsets=xy[keep], offset_transform=ax.transData, facecolors=face,
                              edgecolors="0.55", linewidths=0.3, zorder=1)
    ax.add_collection(discs)

    ci, cj = snapshot.contact_index()
    sel = keep[ci] & keep[cj] if len(c) else np.zeros(0, bool)
    rows = np.flatnonzero(sel)
    hl = None
    if highlight is not None:
        hl = np.zeros(len(c), bool)
        hl[np.asarray(highlight, dtype=np.int64)] = True
    elif r is not None:
        from ..graph import LinearityNetwork

        hl = np.zeros(len(c), bool)
        hl[LinearityNetwork(snapshot).subnetwork_contacts(r)] = True

    if rows.size:
        d = snapshot.box.minimum_image(x_all[cj[rows]] - x_all[ci[rows]])[:, plane]
        a, b = xy[ci[rows]], xy[cj[rows]]
        crosses = np.any(np.abs((b - a) - d) > 1e-9, axis=1)
        # Direct segments for ordinary contacts; two stubs for periodic ones.
        segs = np.stack([a, a + d], axis=1)
        stubs = np.stack([b[crosses], b[crosses] - d[crosses] / 2], axis=1)
        segs[crosses, 1] = a[crosses] + d[crosses] / 2
        seg_rows = np.concatenate([rows, rows[crosses]])
        segs = np.concatenate([segs, stubs])
        fn = c["fn"].to_numpy()[seg_rows]
        has_f = snapshot.has_forces
        if has_f:
            fmax = np.nanmax(c["fn"].to_numpy()) or 1.0
            widths = 0.2 + (max_width - 0.2) * fn / fmax
            norm = mcolors.Normalize(vmin=0.0, vmax=fmax)
        else:
            widths = np.ones(len(seg_rows))
            norm = None
        if hl is not None:
            h = hl[seg_rows]
            bg = LineCollection(segs[~h], colors="0.6", linewidths=0.4 if has_f else 0.6, zorder=2)
            ax.add_collection(bg)
            lines = LineCollection(segs[h], linewidths=widths[h], zorder=3,
                                   cmap=cmap if has_f else None, norm=norm,
                                   colors=None if has_f else "tab:red")
            if has_f:
                lines.set_array(fn[h])
        else:
            lines = LineCollection(segs, linewidths=widths, zorder=3, cmap=cmap if has_f else None,
                                   norm=norm, colors=None if has_f else "k")
            if has_f:
                lines.set_array(fn)
        lines.set_label("contacts")
        ax.add_collection(lines)
        if colorbar and has_f:
            ax.figure.colorbar(lines, ax=ax, label=r"$F_n$", shrink=0.8)

    # View: the grains and the walls next to them (walls of fixed particles often run on
    # far beyond the packing: taller side walls, crossing wall lines).
    shown = xy[keep]
    grains = keep & ~wall
    ref = xy[grains] if grains.any() else shown
    if len(ref):
        pad = 2.5 * float(rad[keep].max())
        lo = np.maximum(ref.min(axis=0) - pad, shown.min(axis=0) - rad[keep].max())
        hi = np.minimum(ref.max(axis=0) + pad, shown.max(axis=0) + rad[keep].max())
    else:
        lo, hi = snapshot.box.lo[plane], snapshot.box.hi[plane]
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel(_AXES[plane[0]])
    ax.set_ylabel(_AXES[plane[1]])
    title = f"frame {snapshot.frame}"
    if r is not None:
        title += f", subnetwork of linearity r = {r:g}"
    ax.set_title(title)
    return ax
