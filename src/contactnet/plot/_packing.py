"""The force-chain picture: the packing drawn to scale with its contact forces."""

from __future__ import annotations

import numpy as np

from ._style import OKABE_ITO, ONE_COLUMN, new_axes, styled

__all__ = ["packing"]

_AXES = "xyz"
_MAX_HEIGHT = 4.5  # inches


def _normal_axis(snapshot) -> int:
    """A vertical section: normal to the first periodic (wall-less) axis of y, x; else y."""
    bounded = {ax for ax, (lo, hi) in snapshot.wall_sides().items() if len(lo) or len(hi)}
    for ax in (1, 0):
        if snapshot.box.periodic[ax] or ax not in bounded:
            return ax
    return 1


def _default_slab(coord, rad, grains):
    """Two mean grain diameters thick, centred on the median grain coordinate (the bed, not the box)."""
    ref = grains if grains.any() else np.ones(len(coord), bool)
    if not ref.any():
        return (0.0, 0.0)
    mid = float(np.median(coord[ref]))
    d = 2 * float(rad[ref].mean())
    return (mid - d, mid + d)


@styled
def packing(
    snapshot,
    ax=None,
    *,
    r: float | None = None,
    highlight=None,
    slab=None,
    normal_axis: int | None = None,
    cmap: str = "viridis",
    max_width: float = 2.5,
    colorbar: bool = True,
    show_walls: bool = True,
    note: bool = True,
):
    """Draw the packing to scale with contacts as lines whose width and colour follow fn.

    Parameters
    ----------
    snapshot : Snapshot
        The frame to draw.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new one-column figure shaped like the packing when
        omitted.
    r : float, optional
        Highlight the subnetwork of linearity ``r`` (contacts in at least one
        triplet with ``r_t >= r``, docs/definitions.md §3), e.g. the critical
        linearity; the other contacts are drawn thin and grey.
    highlight : array of int, optional
        Contact rows to highlight instead (e.g. the members of clusters).
    slab : (float, float) or "all", optional
        3-D only: draw the particles whose coordinate along ``normal_axis``
        lies in ``[lo, hi]``, projected onto the other two axes; ``"all"``
        projects every particle. Default: a slab two mean grain diameters
        thick centred on the median grain coordinate (through the bed, not
        the middle of the box, which may be empty above a settled bed).
    normal_axis : int, optional
        3-D only: the axis the slab is perpendicular to. Default: a vertical
        section, normal to y (or to x when y is bounded by walls, as in a
        silo), so the loading axis z is in the picture.
    cmap : str
        Colormap of the contact lines by ``fn``.
    max_width : float
        Line width (points) of the strongest contact; widths scale with
        ``fn / max(fn)``. Without forces, every contact has width 1.
    colorbar : bool
        Add a colour bar for ``fn``, exactly as tall as the axes.
    show_walls : bool
        Draw wall particles (in dark grey).
    note : bool
        Say in the x-axis label which slab is drawn (3-D) and which contacts
        are highlighted.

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

    p = snapshot.particles
    c = snapshot.contacts
    dim = snapshot.dim
    x_all = snapshot.positions
    rad = p["radius"].to_numpy()
    wall = p["wall"].to_numpy()
    keep = np.ones(len(p), bool)
    plane = [0, 1]
    where = ""
    if dim == 3:
        if normal_axis is None:
            normal_axis = _normal_axis(snapshot)
        plane = [a for a in range(3) if a != normal_axis]
        coord = x_all[:, normal_axis]
        n = _AXES[normal_axis]
        if isinstance(slab, str) and slab == "all":
            where = f"projection of all particles along ${n}$"
        else:
            if slab is None:
                slab = _default_slab(coord, rad, ~wall)
            keep = (coord >= slab[0]) & (coord <= slab[1])
            where = f"slab ${slab[0]:.3g} \\leq {n} \\leq {slab[1]:.3g}$ ({int(keep.sum())} particles), projected"
    if not show_walls:
        keep &= ~wall
    xy = x_all[:, plane]
    lo, hi = _view(snapshot, xy, rad, keep, wall, plane)
    if ax is None:
        aspect = float(np.clip((hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-12), 0.25, 4.0))
        width = min(ONE_COLUMN, _MAX_HEIGHT / aspect)  # one column wide, at most _MAX_HEIGHT tall
        ax = new_axes(None, width=width, aspect=aspect)
    face = np.where(wall[keep, None], [[0.35, 0.35, 0.35, 1.0]], [[0.85, 0.85, 0.88, 1.0]])
    discs = EllipseCollection(
        2 * rad[keep],
        2 * rad[keep],
        np.zeros(keep.sum()),
        units="xy",
        offsets=xy[keep],
        offset_transform=ax.transData,
        facecolors=face,
        edgecolors="0.55",
        linewidths=0.3,
        zorder=1,
    )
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
            fmax = (
                np.nanmax(fn) or 1.0
            )  # of the contacts shown (a 3-D slab holds a part of the range)
            widths = 0.2 + (max_width - 0.2) * fn / fmax
            norm = mcolors.Normalize(vmin=0.0, vmax=fmax)
        else:
            widths = np.ones(len(seg_rows))
            norm = None
        if hl is not None:
            h = hl[seg_rows]
            bg = LineCollection(segs[~h], colors="0.6", linewidths=0.4 if has_f else 0.6, zorder=2)
            ax.add_collection(bg)
            lines = LineCollection(
                segs[h],
                linewidths=widths[h],
                zorder=3,
                cmap=cmap if has_f else None,
                norm=norm,
                colors=None if has_f else OKABE_ITO[1],
            )
            if has_f:
                lines.set_array(fn[h])
        else:
            lines = LineCollection(
                list(segs),
                linewidths=widths,
                zorder=3,
                cmap=cmap if has_f else None,
                norm=norm,
                colors=None if has_f else "k",
            )
            if has_f:
                lines.set_array(fn)
        lines.set_label("contacts")
        ax.add_collection(lines)
        if colorbar and has_f:
            # in axes coordinates: exactly as tall as the (equal-aspect) axes, right beside them
            cax = ax.inset_axes([1.03, 0.0, 0.04, 1.0])
            ax.figure.colorbar(lines, cax=cax, label=r"$F_n$")

    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    xlabel = f"${_AXES[plane[0]]}$"
    if note:
        lines_ = [where] if where else []
        if hl is not None:
            what = (
                f"the subnetwork of linearity $r$ = {r:.3g}"
                if highlight is None
                else "the highlighted contacts"
            )
            lines_.append(f"colour: {what}; grey: the other contacts")
        xlabel = "\n".join([xlabel, *lines_])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"${_AXES[plane[1]]}$")
    return ax


def _view(snapshot, xy, rad, keep, wall, plane):
    """Limits showing the grains and the walls next to them.

    Walls of fixed particles often run on far beyond the packing (taller side
    walls, crossing wall lines), so the view follows the grains.
    """
    shown = xy[keep]
    grains = keep & ~wall
    ref = xy[grains] if grains.any() else shown
    if len(ref):
        rmax = float(rad[keep].max())
        pad = 2.5 * rmax
        lo = np.maximum(ref.min(axis=0) - pad, shown.min(axis=0) - rmax)
        hi = np.minimum(ref.max(axis=0) + pad, shown.max(axis=0) + rmax)
    else:
        lo, hi = np.asarray(snapshot.box.lo)[plane], np.asarray(snapshot.box.hi)[plane]
    return lo, hi
