"""contactnet: linearity percolation and contact-network analysis for DEM output.

Read LAMMPS, LIGGGHTS or YADE output (or your own arrays) into canonical
tables, store them as Parquet, and analyse the contact network: force chains
as linearity percolation (Krishnaraj & Nott), cluster and force statistics,
finite-size scaling and random-geometric-graph controls.

>>> import contactnet as cn
>>> ds = cn.datasets.load("lattice-2d")
>>> ds[0]
<Snapshot frame=0 dim=2 particles=... contacts=... periodic=none>
"""

import importlib as _importlib
import logging as _logging

from . import datasets
from ._version import __version__
from .errors import (
    ContactnetError,
    ContactnetWarning,
    DataError,
    DumpParseError,
    FormatError,
    NoWallsWarning,
    ParameterError,
    SchemaVersionError,
    SkippedFramesWarning,
    ValidationError,
)
from .io import iter_read, read, write_lammps
from .tables import Box, Dataset, Snapshot
from .tables import open_dataset as open

# The network and analysis layers load numba and SciPy (~0.5 s): they are
# imported on first use, so that reading and converting dumps starts quickly.
# Every name of __all__ not bound above lives in .analysis unless listed here.
_ELSEWHERE = {
    "ClusterSweep": ".graph",
    "LinearityNetwork": ".graph",
    "rgg": "._rgg",
    "rgg_ensemble": "._rgg",
    "to_vtk": "._export",
    "plot": ".plot",
    "dem": ".dem",
    "find_contacts": ".tables._overlap",
    "from_mdanalysis": ".io._mdanalysis",
}
_MODULES = {"plot", "dem"}


def __getattr__(name: str):
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module 'contactnet' has no attribute {name!r}")
    module = _importlib.import_module(where, __name__)
    value = module if name in _MODULES else getattr(module, name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


_logging.getLogger(__name__).addHandler(_logging.NullHandler())

__all__ = [
    "Alignment",
    "Box",
    "ChainOverlap",
    "ClusterOrientation",
    "ClusterSweep",
    "ContactnetError",
    "ContactnetWarning",
    "DataError",
    "Dataset",
    "DumpFiles",
    "DumpParseError",
    "Fabric",
    "ForceChains",
    "ForceCorrelation",
    "ForceDistribution",
    "ForcePaths",
    "ForceResponse",
    "FormatError",
    "LinearityNetwork",
    "MeanForce",
    "NoWallsWarning",
    "ParameterError",
    "PercolationResult",
    "Result",
    "ScalingResult",
    "SchemaVersionError",
    "SkippedFramesWarning",
    "Snapshot",
    "ValidationError",
    "WallProfile",
    "__version__",
    "alignment",
    "chain_overlap",
    "cluster_orientation",
    "datasets",
    "dem",
    "fabric_tensor",
    "find_contacts",
    "finite_size_scaling",
    "force_chains",
    "force_correlation",
    "force_distribution",
    "force_percolation",
    "force_response",
    "from_mdanalysis",
    "iter_read",
    "map_configs",
    "max_linearity_path",
    "mean_force",
    "open",
    "percolation",
    "plot",
    "read",
    "rgg",
    "rgg_ensemble",
    "shuffle_forces",
    "stress_tensor",
    "to_vtk",
    "wall_profile",
    "write_lammps",
]

_LAZY = {name: _ELSEWHERE.get(name, ".analysis") for name in __all__ if name not in globals()}
