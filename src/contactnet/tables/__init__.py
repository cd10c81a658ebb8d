"""Canonical tables: schemas, the simulation box, Snapshot and Dataset.

This layer sits at the bottom of the package: it imports nothing from
``io``, ``graph``, ``analysis`` or ``plot``.
"""

from ._box import Box
from ._dataset import MANIFEST, Dataset, is_manifest, open_dataset
from ._ids import IdLookup, id_rows
from ._mdanalysis import box_from_dimensions, require_mdanalysis
from ._overlap import find_contacts
from ._schema import CONTACTS, FRAMES, PARTICLES, SCHEMA_VERSION, TableSpec
from ._snapshot import WALL_SIDE_RULE, Snapshot, free_surface_spec

__all__ = [
    "CONTACTS",
    "FRAMES",
    "MANIFEST",
    "PARTICLES",
    "SCHEMA_VERSION",
    "WALL_SIDE_RULE",
    "Box",
    "Dataset",
    "IdLookup",
    "Snapshot",
    "TableSpec",
    "box_from_dimensions",
    "find_contacts",
    "free_surface_spec",
    "id_rows",
    "is_manifest",
    "open_dataset",
    "require_mdanalysis",
]
