"""Notebook representations shared by the result objects."""

from __future__ import annotations

import html
import math

__all__ = ["html_summary"]


def _fmt(v) -> str:
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else f"{v:.4g}"
    return html.escape(str(v))


def html_summary(title: str, rows: dict) -> str:
    """A small two-column HTML table (key numbers of a result) for ``_repr_html_``."""
    body = "".join(
        f"<tr><th style='text-align:left'>{html.escape(str(k))}</th><td>{_fmt(v)}</td></tr>"
        for k, v in rows.items()
    )
    return f"<div><b>{html.escape(title)}</b><table>{body}</table></div>"
