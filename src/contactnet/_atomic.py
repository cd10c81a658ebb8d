"""Write a directory atomically: build it beside the target, then rename it into place."""

from __future__ import annotations

import contextlib
import os
import shutil
import uuid
from pathlib import Path

__all__ = ["atomic_directory"]


@contextlib.contextmanager
def atomic_directory(out, *, overwrite: bool = True):
    """Yield a hidden sibling directory of ``out``; on success it replaces ``out``.

    An exception inside the block removes the sibling and leaves ``out`` as it
    was (absent, or the previous version), so no half-written output remains.
    Replacing an existing ``out`` takes two renames; between them ``out`` is
    briefly absent, and the old version is kept as ``.NAME.old-*`` until the
    new one is in place.
    """
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(f"'{out}' exists; pass overwrite=True to replace it.")
    tmp = out.parent / f".{out.name}.tmp-{uuid.uuid4().hex}"
    tmp.mkdir(parents=True)
    try:
        yield tmp
        if out.exists():
            old = out.parent / f".{out.name}.old-{uuid.uuid4().hex}"
            os.rename(out, old)
            os.rename(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
