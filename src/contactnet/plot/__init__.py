"""Figures: the packing with its force network, and the paper's figures for your data.

Every function takes ``ax=None`` (a new one-column figure when omitted),
returns the Axes, never calls ``show()`` and draws inside :func:`style`
(the package style, also usable around your own figures).
"""

from ._figures import (
    cluster_orientation,
    cluster_size,
    fabric,
    force_correlation,
    force_distribution,
    max_linearity,
    mean_force,
    percolation_probability,
    scaling,
    wall_profile,
)
from ._packing import packing
from ._style import OKABE_ITO, ONE_COLUMN, TWO_COLUMN, style

__all__ = [
    "OKABE_ITO",
    "ONE_COLUMN",
    "TWO_COLUMN",
    "cluster_orientation",
    "cluster_size",
    "fabric",
    "force_correlation",
    "force_distribution",
    "max_linearity",
    "mean_force",
    "packing",
    "percolation_probability",
    "scaling",
    "style",
    "wall_profile",
]
