"""Analyses of the linearity network: percolation, clusters, forces, orientation, scaling.

Each entry point takes a Snapshot (or a Dataset / iterable of snapshots for
ensembles) and returns a result (a subclass of :class:`Result`: tidy
``to_frame()``, ``plot(ax=None)``, ``params``, ``summary()``). The ensemble
analyses are a per-frame function and a reduction run by one runner
(``_ensemble.run_ensemble``), with ``n_jobs=``, ``client=`` and ``progress=``.
They are re-exported at the top level of contactnet. ``stress_tensor`` is a
plain per-frame function (one frame's matrix).
"""

from ._chains import ChainOverlap, ForceChains, chain_overlap, force_chains
from ._distributions import ForceDistribution, ForceResponse, force_distribution, force_response
from ._ensemble import DumpFiles, map_configs
from ._fabric import Alignment, Fabric, alignment, fabric_tensor, stress_tensor
from ._forces import ForceCorrelation, force_correlation
from ._mean_force import MeanForce, mean_force
from ._null import shuffle_forces
from ._orientation import ClusterOrientation, WallProfile, cluster_orientation, wall_profile
from ._paths import ForcePaths, force_percolation, max_linearity_path
from ._percolation import PercolationResult, percolation
from ._result import Result
from ._scaling import ScalingResult, finite_size_scaling

__all__ = [
    "Alignment",
    "ChainOverlap",
    "ClusterOrientation",
    "DumpFiles",
    "Fabric",
    "ForceChains",
    "ForceCorrelation",
    "ForceDistribution",
    "ForcePaths",
    "ForceResponse",
    "MeanForce",
    "PercolationResult",
    "Result",
    "ScalingResult",
    "WallProfile",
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
    "map_configs",
    "max_linearity_path",
    "mean_force",
    "percolation",
    "shuffle_forces",
    "stress_tensor",
    "wall_profile",
]
