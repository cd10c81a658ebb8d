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

from . import datasets
from ._version import __version__
from .errors import ContactnetError, DumpParseError, FormatError, SchemaVersionError, ValidationError
from .io import iter_read, read
from .tables import Box, Dataset, Snapshot
from .tables import open_dataset as open

_logging.getLogger(__name__).addHandler(_logging.NullHandler())

__all__ = [
    "Box",
    "ContactnetError",
    "Dataset",
    "DumpParseError",
    "FormatError",
    "SchemaVersionError",
    "Snapshot",
    "ValidationError",
    "__version__",
    "datasets",
    "iter_read",
    "open",
    "read",
]
