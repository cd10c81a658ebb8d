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

import logging as _logging

from . import datasets, plot
from ._export import to_vtk
from ._rgg import rgg, rgg_ensemble
from ._version import __version__
from .analysis import (
    PercolationResult,
    alignment,
    cluster_orientation,
    fabric_tensor,
    finite_size_scaling,
    force_correlation,
    force_distribution,
    force_percolation,
    force_response,
    max_linearity_path,
    mean_force,
    percolation,
    stress_tensor,
    wall_profile,
)
from .errors import (
    ContactnetError,
    DumpParseError,
    FormatError,
    SchemaVersionError,
    ValidationError,
)
from .graph import LinearityNetwork
from .io import iter_read, read, write_lammps
from .tables import Box, Dataset, Snapshot
from .tables import open_dataset as open

_logging.getLogger(__name__).addHandler(_logging.NullHandler())

__all__ = [
    "Box",
    "ContactnetError",
    "Dataset",
    "DumpParseError",
    "FormatError",
    "LinearityNetwork",
    "PercolationResult",
    "SchemaVersionError",
    "Snapshot",
    "ValidationError",
    "__version__",
    "alignment",
    "cluster_orientation",
    "datasets",
    "fabric_tensor",
    "finite_size_scaling",
    "force_correlation",
    "force_distribution",
    "force_percolation",
    "force_response",
    "iter_read",
    "max_linearity_path",
    "mean_force",
    "open",
    "percolation",
    "plot",
    "read",
    "rgg",
    "rgg_ensemble",
    "stress_tensor",
    "to_vtk",
    "wall_profile",
    "write_lammps",
]
