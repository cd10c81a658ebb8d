"""One helper for progress bars (tqdm.auto), silent unless asked or on a terminal."""

from __future__ import annotations

import sys

__all__ = ["progress_bar"]


def _in_notebook() -> bool:
    shell = sys.modules.get("IPython")
    if shell is None:
        return False
    try:
        ip = shell.get_ipython()
    except AttributeError:
        return False
    return ip is not None and "IPKernelApp" in getattr(ip, "config", {})


def progress_bar(iterable=None, *, progress=None, total=None, desc=None, unit="it", **kwargs):
    """Wrap ``iterable`` in a tqdm bar.

    Parameters
    ----------
    progress : bool or None
        ``True`` always shows the bar, ``False`` never; ``None`` shows it only
        in a Jupyter kernel or when standard error is a terminal.
    """
    from tqdm.auto import tqdm

    if progress is None:
        progress = _in_notebook() or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(
        iterable, total=total, desc=desc, unit=unit, disable=not progress, leave=False, **kwargs
    )
