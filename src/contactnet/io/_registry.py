"""The reader registry: format name -> lazily imported reader, plus sniffing.

A format registers a name, a one-line description, the dotted path of its
``iter_read`` function (imported only when used) and a ``sniff(path, head)``
predicate that looks at the path and the first few kB. ``format=`` wins;
otherwise the first format whose sniffer accepts the file is used.
"""

from __future__ import annotations

import gzip
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import FormatError
from ._core import compression

__all__ = ["FORMATS", "ReaderFormat", "get_reader", "register_format", "sniff_format"]

SNIFF_BYTES = 8192


@dataclass(frozen=True)
class ReaderFormat:
    """One registered input format.

    Attributes
    ----------
    name : str
        What users pass as ``format=``.
    description : str
        One line for error messages and ``contactnet info``.
    target : str
        ``"module:function"`` of a generator ``iter_read(path, **options)``
        yielding :class:`~contactnet.Snapshot` objects; the module is
        imported on first use.
    sniff : callable
        ``sniff(path: Path, head: bytes) -> bool``; ``head`` is the first
        8 kB (decompressed for ``.gz``).
    engine : str
        Engine name recorded in provenance.
    """

    name: str
    description: str
    target: str
    sniff: Callable[[Path, bytes], bool]
    engine: str = ""

    def load(self) -> Callable:
        mod, func = self.target.split(":")
        return getattr(importlib.import_module(mod), func)


FORMATS: dict[str, ReaderFormat] = {}


def register_format(fmt: ReaderFormat) -> ReaderFormat:
    """Add (or replace) a format in the registry."""
    FORMATS[fmt.name] = fmt
    return fmt


def read_head(path: Path, n: int = SNIFF_BYTES) -> bytes:
    """First ``n`` bytes of a file, decompressed when it is gzip; b"" for directories."""
    if path.is_dir():
        return b""
    with open(path, "rb") as f:
        head = f.read(n)
    if compression(head) == "gzip":
        try:
            with gzip.open(path, "rb") as f:
                head = f.read(n)
        except (OSError, EOFError):
            return b""
    return head


def _known() -> str:
    return "\n".join(f"  {f.name:<18} {f.description}" for f in FORMATS.values())


def get_reader(name: str) -> ReaderFormat:
    """The registered format called ``name``; a FormatError listing the known ones otherwise."""
    try:
        return FORMATS[name]
    except KeyError:
        raise FormatError(
            f"Unknown format {name!r}. Known formats:\n{_known()}\n"
            "Pass one of these names as format=, e.g. contactnet.read(path, format='parquet')."
        ) from None


def sniff_format(path) -> ReaderFormat:
    """Detect the format of ``path`` from its name and first bytes."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"No such file or directory: '{path}'")
    head = read_head(path)
    for fmt in FORMATS.values():
        if fmt.sniff(path, head):
            return fmt
    raise FormatError(
        f"Cannot detect the format of '{path}'. Known formats:\n{_known()}\n"
        "Pass the format explicitly, e.g. contactnet.read(path, format='lammps')."
    )
