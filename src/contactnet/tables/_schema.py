"""The canonical Arrow schemas, declared once (docs/data-model.md).

Every reader produces these three tables and every analysis reads only them.
Required columns are always present; optional columns are present only when
the source has them, never filled with made-up values.
"""

from __future__ import annotations

import pyarrow as pa

__all__ = [
    "CONTACTS",
    "FRAMES",
    "PARTICLES",
    "SCHEMA_VERSION",
    "TableSpec",
]

#: Version of the stored layout and schemas. Bump when a stored dataset would
#: be read wrongly by older code. 1: one row group per frame; 2: row groups of
#: several frames, each frame's row range in the manifest (docs/performance.md).
#: This contactnet reads every version up to this one.
SCHEMA_VERSION = 2


class TableSpec:
    """Required and optional columns of one canonical table, with Arrow types.

    Parameters
    ----------
    name : str
        ``"frames"``, ``"particles"`` or ``"contacts"``.
    required, optional : list of (str, pyarrow.DataType)
        Columns in canonical order.
    nullable : iterable of str
        Required columns whose values may be null (unknown), e.g. forces of a
        source that has none.
    """

    def __init__(self, name: str, required, optional, nullable=()):
        self.name = name
        self.nullable = frozenset(nullable)
        self.required = dict(required)
        self.optional = dict(optional)
        self.types = {**self.required, **self.optional}

    @property
    def columns(self) -> list[str]:
        """All column names, required first, in canonical order."""
        return list(self.types)

    def schema(self, present=()) -> pa.Schema:
        """Arrow schema with the required columns and the optional ones in ``present``."""
        present = set(present)
        fields = [pa.field(n, t, nullable=n in self.nullable) for n, t in self.required.items()]
        fields += [pa.field(n, t) for n, t in self.optional.items() if n in present]
        return pa.schema(fields)

    def numpy_dtypes(self) -> dict:
        """Column name -> NumPy dtype, for building pandas frames."""
        return {n: t.to_pandas_dtype() for n, t in self.types.items()}

    def __repr__(self) -> str:
        return f"TableSpec({self.name!r}, required={list(self.required)}, optional={list(self.optional)})"


_f64 = pa.float64()

#: One row per frame.
FRAMES = TableSpec(
    "frames",
    required=[
        ("frame", pa.int64()),
        ("dim", pa.int8()),
        ("xlo", _f64),
        ("xhi", _f64),
        ("ylo", _f64),
        ("yhi", _f64),
        ("zlo", _f64),
        ("zhi", _f64),
        ("periodic_x", pa.bool_()),
        ("periodic_y", pa.bool_()),
        ("periodic_z", pa.bool_()),
        ("source", pa.string()),
    ],
    optional=[("time", _f64), ("xy", _f64), ("xz", _f64), ("yz", _f64)],
)

#: One row per particle and frame. ``wall_side`` is a bit mask of the wall
#: sides the user assigned explicitly: bit ``2*axis`` is the low wall of that
#: axis, bit ``2*axis + 1`` the high wall (absent: sides follow docs/definitions.md §5).
PARTICLES = TableSpec(
    "particles",
    required=[
        ("frame", pa.int64()),
        ("id", pa.int64()),
        ("type", pa.int32()),
        ("x", _f64),
        ("y", _f64),
        ("z", _f64),
        ("radius", _f64),
        ("wall", pa.bool_()),
    ],
    optional=[
        ("vx", _f64),
        ("vy", _f64),
        ("vz", _f64),
        ("fx", _f64),
        ("fy", _f64),
        ("fz", _f64),
        ("wall_side", pa.int8()),
    ],
)

#: One row per contact and frame, ``i < j``, each pair once. ``fn`` and ``ft``
#: are magnitudes; they are NaN in every row when the source has no forces
#: (a geometric graph, an experiment without force measurement).
CONTACTS = TableSpec(
    "contacts",
    required=[
        ("frame", pa.int64()),
        ("i", pa.int64()),
        ("j", pa.int64()),
        ("nx", _f64),
        ("ny", _f64),
        ("nz", _f64),
        ("fn", _f64),
        ("ft", _f64),
    ],
    optional=[
        ("fx", _f64),
        ("fy", _f64),
        ("fz", _f64),
        ("overlap", _f64),
        ("cx", _f64),
        ("cy", _f64),
        ("cz", _f64),
        ("wall_side", pa.int8()),
    ],
    nullable=("fn", "ft"),
)
