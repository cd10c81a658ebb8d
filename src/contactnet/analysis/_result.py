"""The one result type every analysis returns.

A result holds the small arrays an analysis reduced from its frames and shows
them four ways: ``to_frame()`` (a tidy, long-format pandas DataFrame: one row
per observation, one column per variable, values never in column names),
``plot(ax=None)`` (a Matplotlib Axes, from :mod:`contactnet.plot`),
``params`` (the arguments the analysis ran with) and a text / HTML repr of
its key numbers for terminals and notebooks.
"""

from __future__ import annotations

import html
import math
from typing import Any, ClassVar

import pandas as pd

__all__ = ["Result"]


def _fmt(v) -> str:
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


class Result:
    """Base class of the analysis results.

    Subclasses set :attr:`title`, store their data, and implement
    :meth:`to_frame`, :meth:`summary` and (where a figure exists)
    :meth:`plot`.

    Attributes
    ----------
    params : dict
        The arguments the analysis ran with (seeds, seed, r grid, axis, ...),
        enough to run it again.
    """

    #: Shown in the reprs, e.g. ``"Mean cluster force F̄n(r)"``.
    title: ClassVar[str] = ""

    params: dict[str, Any]

    def __init__(self, params: dict[str, Any] | None = None):
        self.params = dict(params or {})

    def to_frame(self) -> pd.DataFrame:
        """The result as one tidy DataFrame (long format)."""
        raise NotImplementedError

    def summary(self) -> dict[str, Any]:
        """Key numbers of the result, in display order (used by the reprs)."""
        return {}

    def plot(self, *args, **kwargs):
        """Draw the result on ``ax=`` (a new figure when None) and return the Axes.

        Subclasses take ``ax=None`` and their own options (e.g. ``kind``).
        """
        raise NotImplementedError(f"{type(self).__name__} has no figure.")

    def __repr__(self) -> str:
        items = " ".join(f"{k.replace(' ', '_')}={_fmt(v)}" for k, v in self.summary().items())
        return f"<{type(self).__name__}{' ' if items else ''}{items}>"

    def _repr_html_(self) -> str:
        def table(rows: dict) -> str:
            return (
                "<table>"
                + "".join(
                    f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                    f"<td>{html.escape(_fmt(v))}</td></tr>"
                    for k, v in rows.items()
                )
                + "</table>"
            )

        title = html.escape(self.title or type(self).__name__)
        parts = [f"<div><b>{title}</b>", table(self.summary())]
        if self.params:
            shown = {
                k: (
                    v if isinstance(v, str | int | float | bool | type(None)) else type(v).__name__
                )
                for k, v in self.params.items()
            }
            parts.append(f"<details><summary>parameters</summary>{table(shown)}</details>")
        try:
            frame = self.to_frame()
        except NotImplementedError:
            frame = None
        if frame is not None:
            parts.append(
                f"<details><summary>to_frame(): {len(frame)} rows</summary>"
                f"{frame.to_html(max_rows=10, max_cols=12)}</details>"
            )
        parts.append("</div>")
        return "".join(parts)
