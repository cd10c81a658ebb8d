"""Analyses of the linearity network: percolation, clusters, forces, orientation, scaling.

Each entry point takes a Snapshot (or a Dataset / iterable of snapshots for
ensembles) and returns a tidy DataFrame or a small result object with
``.to_frame()``. They are re-exported at the top level of contactnet.
"""

from ._chains import ChainOverlap, ForceChains, chain_overlap, force_chains
from ._fabric import alignment, fabric_tensor, stress_tensor
from ._forces import force_correlation, force_distribution, force_response, mean_force
from ._null import shuffle_forces
from ._orientation import cluster_orientation, wall_profile
from ._paths import force_percolation, max_linearity_path
from ._percolation import PercolationResult, percolation
from ._scaling import finite_size_scaling

__all__ = [
    "ChainOverlap",
    "ForceChains",
    "PercolationResult",
    "alignment",
    "chain_overlap",
    "cluster_orientation",
    "fabric_tensor",
    "finite_size_scaling",
    "force_chains",
    "force_correlation",
    "force_distribution",
    "force_percolation",
    "force_response",
    "max_linearity_path",
    "mean_force",
    "percolation",
    "shuffle_forces",
    "stress_tensor",
    "wall_profile",
]
