"""Bundled sample data, findable from an installed package (like ``skimage.data``).

Each folder of ``contactnet/data_samples/`` (``data_samples/`` in the source
tree) that holds a ``samples.json`` registers its samples: a list of objects
with ``name``, ``path`` (relative to that folder), ``description``, and
optionally ``format``, ``engine`` and ``options`` (reader options; the values
of ``particles``, ``input_script`` and ``wall_contacts`` are paths relative to
the folder).

>>> import contactnet as cn
>>> "lattice-2d" in cn.datasets.names()
True
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pandas as pd

__all__ = ["describe", "load", "names", "options", "path"]

_ROOT = Path(__file__).resolve().parent.parent / "data_samples"
_PATH_OPTIONS = ("particles", "input_script", "wall_contacts")


@functools.cache  # the bundled files do not change while the package is imported
def _registry() -> dict[str, dict]:
    out = {}
    for reg in sorted(_ROOT.glob("*/samples.json")):
        for entry in json.loads(reg.read_text()):
            entry = dict(entry)
            entry["_folder"] = reg.parent
            out[entry["name"]] = entry
    return out


def names() -> list[str]:
    """Names of the bundled samples."""
    return list(_registry())


def _get(name: str) -> dict:
    reg = _registry()
    try:
        return reg[name]
    except KeyError:
        raise KeyError(f"No bundled sample named {name!r}. Known samples: {list(reg)}.") from None


def path(name: str) -> Path:
    """Path of a bundled sample (a file or a dataset directory)."""
    s = _get(name)
    return s["_folder"] / s["path"]


def options(name: str) -> dict:
    """The ``format`` and reader options that read a bundled sample, paths resolved."""
    s = _get(name)
    out = {}
    for k, v in s.get("options", {}).items():
        out[k] = str(s["_folder"] / v) if k in _PATH_OPTIONS and v else v
    if s.get("format"):
        out["format"] = s["format"]
    return out


def load(name: str):
    """Read a bundled sample into a :class:`~contactnet.Dataset`."""
    from ..io import read

    return read(path(name), **options(name))


def describe() -> pd.DataFrame:
    """One row per bundled sample: name, engine, format, path, description."""
    return pd.DataFrame(
        [
            {
                "name": n,
                "engine": s.get("engine", ""),
                "format": s.get("format", ""),
                "path": str(path(n)),
                "description": s["description"],
            }
            for n, s in _registry().items()
        ]
    )
