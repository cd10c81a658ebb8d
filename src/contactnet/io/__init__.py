"""Reading engine output into canonical tables.

``read`` and ``iter_read`` dispatch through the plain registry in
:mod:`contactnet.io._registry`; engine modules register themselves here.
"""

from __future__ import annotations

from pathlib import Path

from ..tables import Dataset, open_dataset
from ._parquet import sniff_parquet
from ._registry import FORMATS, ReaderFormat, get_reader, register_format, sniff_format

__all__ = ["FORMATS", "ReaderFormat", "iter_read", "read", "register_format"]

register_format(ReaderFormat(
    name="parquet",
    description="contactnet Parquet dataset directory (written by to_parquet / contactnet ingest)",
    target="contactnet.io._parquet:iter_read_parquet",
    sniff=sniff_parquet,
    engine="contactnet",
))


def _resolve(path, format):
    return get_reader(format) if format is not None else sniff_format(path)


def iter_read(path, format: str | None = None, **options):
    """Yield the snapshots in ``path`` one at a time.

    Parameters
    ----------
    path : str or path-like
        A dump file, an engine export or a contactnet dataset directory.
    format : str, optional
        A name from ``contactnet.io.FORMATS``; detected from the file when
        omitted.
    **options
        Passed to the format's reader (e.g. ``particles=``, ``columns=``,
        ``walls=``, ``input_script=``, ``frames=``).

    Raises
    ------
    FormatError
        When the format is unknown or cannot be detected; the message lists
        the known formats.
    """
    fmt = _resolve(path, format)
    yield from fmt.load()(path, **options)


def read(path, format: str | None = None, **options) -> Dataset:
    """Read ``path`` into a :class:`~contactnet.Dataset`.

    A contactnet Parquet dataset is opened lazily (no frame is read until
    asked for); other formats are read into memory. To convert a large dump
    to disk without holding it, use ``Dataset.from_snapshots(iter_read(...),
    path=...)`` or ``contactnet ingest``.

    See :func:`iter_read` for the parameters.

    Examples
    --------
    >>> import contactnet as cn
    >>> ds = cn.read(cn.datasets.path("lattice-2d"))
    >>> ds[0].dim
    2
    """
    fmt = _resolve(path, format)
    if fmt.name == "parquet" and not options:
        return open_dataset(path)
    p = Path(path)
    prov = {"engine": fmt.engine or fmt.name, "format": fmt.name, "source_files": [str(p)]}
    for key in ("particles", "input_script"):
        if options.get(key):
            prov["source_files"].append(str(options[key]))
    return Dataset(fmt.load()(path, **options), provenance=prov)
