"""Figures: the packing with its force network, and the paper's figures for your data.

Every function takes ``ax=None`` (a new figure when omitted), returns the
Axes and never calls ``show()``.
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

__all__ = [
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
    "wall_profile",
]
