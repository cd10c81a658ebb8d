"""The native format: a contactnet Parquet dataset directory."""

from __future__ import annotations

from pathlib import Path

from ..tables import MANIFEST, open_dataset

__all__ = ["iter_read_parquet", "sniff_parquet"]


def sniff_parquet(path: Path, head: bytes) -> bool:
    return path.is_dir() and (path / MANIFEST).is_file()


def iter_read_parquet(path, frames=None, **options):
    """Yield the snapshots of a contactnet Parquet dataset, optionally only ``frames`` (ids)."""
    if options:
        raise TypeError(
            f"The parquet format takes no options besides frames=. Got {sorted(options)} instead."
        )
    ds = open_dataset(path)
    if frames is None:
        yield from ds
    else:
        for f in frames:
            yield ds.frame(f)
