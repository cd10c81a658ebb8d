"""One figure style for the package: journal column widths, no titles, colour-blind-safe colours."""

from __future__ import annotations

import functools
from contextlib import contextmanager
from typing import Any

__all__ = ["OKABE_ITO", "ONE_COLUMN", "TWO_COLUMN", "new_axes", "style", "styled"]

#: Figure widths in inches: one journal column and the full page width.
ONE_COLUMN = 3.4
TWO_COLUMN = 7.0

#: The Okabe–Ito colours (distinguishable with every common colour-vision deficiency), in cycle order.
OKABE_ITO = (
    "#0072B2",
    "#D55E00",
    "#009E73",
    "#E69F00",
    "#56B4E9",
    "#CC79A7",
    "#F0E442",
    "#000000",
)

_RC = {
    "figure.figsize": (ONE_COLUMN, 0.75 * ONE_COLUMN),
    "figure.dpi": 100,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "legend.handlelength": 1.6,
    "axes.linewidth": 0.6,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.minor.width": 0.4,
    "ytick.minor.width": 0.4,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "lines.linewidth": 1.0,
    "lines.markersize": 3,
    "errorbar.capsize": 0,
    "image.cmap": "viridis",
    "mathtext.fontset": "dejavusans",
}


@contextmanager
def style(**overrides):
    """The package's matplotlib style, as a context manager.

    Every function of :mod:`contactnet.plot` and ``contactnet analyze`` draw
    inside it: 8-pt text, one-column figures (:data:`ONE_COLUMN` = 3.4 in
    wide; :data:`TWO_COLUMN` = 7.0 in for the full page), no frame around
    legends, Okabe–Ito line colours and the viridis map, and tight saving
    (small margins). ``overrides`` are further rcParams.

    Examples
    --------
    >>> import contactnet as cn
    >>> with cn.plot.style():
    ...     ax = cn.plot.percolation_probability(table)      # doctest: +SKIP
    ...     ax.figure.savefig("P.pdf")                       # doctest: +SKIP
    """
    import matplotlib as mpl
    from cycler import cycler

    rc = dict(_RC, **{"axes.prop_cycle": cycler(color=list(OKABE_ITO))})
    rc.update(overrides)
    # rc_context restores every rcParam on exit, "interactive" too: a first figure that pyplot
    # switched to interactive mode inside (the notebook inline backend) must keep it, or the
    # notebook shows no later figure.
    interactive = None
    try:
        with mpl.rc_context(rc):
            try:
                yield
            finally:
                interactive = mpl.is_interactive()
    finally:
        if interactive is not None:
            mpl.interactive(interactive)


def styled(fn):
    """Decorator: run a plot function inside :func:`style`."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with style():
            return fn(*args, **kwargs)

    return wrapper


def new_axes(ax=None, *, width: float = ONE_COLUMN, aspect: float = 0.75, polar: bool = False):
    """``ax`` itself, or the Axes of a new figure ``width`` inches wide and ``aspect * width`` high."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    kw: dict[str, Any] = {"subplot_kw": {"projection": "polar"}} if polar else {}
    _, ax = plt.subplots(figsize=(width, aspect * width), **kw)
    return ax
