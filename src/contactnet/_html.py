"""``report.html``: the analysis report as one self-contained page.

Figures are embedded as base64 data URIs, the tables are sortable by a few
lines of inline JavaScript, and nothing is fetched: the page opens from disk
with no server and no network (its Content-Security-Policy forbids any
request). Rendered by Jinja2 with autoescaping, so a file name from the input
is shown as text, never as markup.
"""

from __future__ import annotations

import base64
import contextlib
import datetime as _dt
import logging
import math
import platform
import warnings
from pathlib import Path

import numpy as np

from ._report import SUMMARY_LABELS, _id_ranges, json_safe
from ._version import __version__

__all__ = ["MAX_TABLE_ROWS", "recording_warnings", "render_html"]

#: Rows of each table shown in the page (the CSV and Parquet files hold all of them).
MAX_TABLE_ROWS = 500

_MIME = {"png": "image/png", "svg": "image/svg+xml"}
# estimates whose interval or error the page never shows beside an undefined r_c
_R_C_ERRORS = ("r_c_bootstrap_std", "r_c_ci95")


class _ListHandler(logging.Handler):
    """Keeps WARNING records; passes them on to logging's last resort when nothing else would show them."""

    def __init__(self, sink: list, last_resort: bool):
        super().__init__(logging.WARNING)
        self._sink, self._last_resort = sink, last_resort

    def emit(self, record: logging.LogRecord) -> None:
        self._sink.append(f"{record.levelname.lower()}: {record.getMessage()}")
        if self._last_resort and logging.lastResort is not None:
            logging.lastResort.handle(record)


@contextlib.contextmanager
def recording_warnings():
    """Collect the warnings raised inside (Python warnings and contactnet's WARNING log records).

    Yields a list that holds, after the block, one line per warning
    (``"SkippedFramesWarning: ..."``). The warnings are still shown as usual:
    each is re-issued when the block ends, under the caller's filters.
    """
    caught: list[str] = []
    logger = logging.getLogger("contactnet")
    handler = _ListHandler(caught, last_resort=not logger.hasHandlers())
    logger.addHandler(handler)
    ws: list = []
    try:
        with warnings.catch_warnings(record=True) as ws:
            yield caught
    finally:  # also when the block fails: what it warned before is still shown
        logger.removeHandler(handler)
        for w in ws:
            caught.append(f"{w.category.__name__}: {w.message}")
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _finite(v) -> bool:
    return isinstance(v, int | float | np.number) and not isinstance(v, bool) and math.isfinite(v)


def _value(v) -> tuple[str, str]:
    """(text shown, ``data-value``) of a cell: numbers keep full precision in ``data-value``."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool) or v is None:
        return ("n/a" if v is None else str(v)), ("" if v is None else str(v))
    if isinstance(v, int):
        return str(v), str(v)
    if isinstance(v, float):
        return ("n/a", "") if not math.isfinite(v) else (f"{v:.4g}", repr(v))
    return str(v), str(v)


def _estimates(s: dict) -> list[dict]:
    rows = []
    for key, label in SUMMARY_LABELS.items():
        v = s.get(key)
        undefined = key in _R_C_ERRORS and not _finite(s.get("r_c"))
        row = {"key": key, "label": label, "low": None, "high": None}
        if isinstance(v, list | tuple):  # an interval
            ends = [_value(x) for x in v]
            shown = (
                "n/a"
                if undefined or any(e[1] == "" for e in ends)
                else f"[{ends[0][0]}, {ends[1][0]}]"
            )
            row.update(
                text=shown,
                value="",
                low=ends[0][1] if len(ends) else "",
                high=ends[1][1] if len(ends) > 1 else "",
            )
        else:
            text, value = ("n/a", "") if undefined else _value(v)
            row.update(text=text, value=value)
        rows.append(row)
    return rows


def _table(name: str, df) -> dict:
    df = df.reset_index(drop=True)
    shown = df.head(MAX_TABLE_ROWS)
    cols = [str(c) for c in shown.columns]
    rows = [[_value(v) for v in rec] for rec in shown.itertuples(index=False, name=None)]
    return {"name": name, "columns": cols, "rows": rows, "n_rows": len(df)}


def _figure(directory: Path, file: str, caption: str) -> dict:
    name, ext = file.rsplit(".", 1)
    data = base64.b64encode((directory / file).read_bytes()).decode("ascii")
    return {
        "name": name,
        "caption": caption,
        "file": file,
        "src": f"data:{_MIME[ext]};base64,{data}",
    }


def _versions() -> list[tuple[str, str]]:
    import matplotlib
    import pandas
    import scipy

    return [
        ("contactnet", __version__),
        ("Python", platform.python_version()),
        ("NumPy", np.__version__),
        ("SciPy", scipy.__version__),
        ("pandas", pandas.__version__),
        ("Matplotlib", matplotlib.__version__),
        ("platform", f"{platform.system()} {platform.machine()}"),
    ]


def render_html(
    report,
    directory,
    figures,
    omitted=None,
    *,
    source: str = "",
    inputs=(),
    warnings=(),
    parameters=None,
) -> str:
    """The page of ``report``, whose figures ``[(file, caption)]`` are PNG or SVG files in ``directory``.

    ``inputs``: the input files (named in the provenance); ``warnings``: the
    lines of :func:`recording_warnings`; ``parameters``: the run's options
    (e.g. the command line's), shown with the summary's own.
    """
    import jinja2

    s = report.summary
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("contactnet", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
    )
    params = {
        "seed": s["seed"],
        "seed_fraction": s["seed_fraction"],
        "frame_selection": s["frame_selection"],
        "free_surface_axes": ", ".join(s["free_surface_axes"]) or "none",
        "spanning_axes": ", ".join(s["spanning_axes"]) or "none",
    }
    params.update({str(k): v for k, v in (parameters or {}).items() if v is not None})
    params = {
        k: ", ".join(map(str, v)) if isinstance(v, list | tuple) else v
        for k, v in json_safe(params).items()
    }
    return env.get_template("report.html.j2").render(
        s=s,
        source=source,
        inputs=[str(i) for i in inputs],
        created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        versions=_versions(),
        parameters=params,
        estimates=_estimates(s),
        frames_used=_id_ranges(s["frames_used"]),
        warnings=list(warnings),
        figures=[_figure(Path(directory), f, c) for f, c in figures],
        omitted=dict(omitted or {}),
        tables=[_table(n, t) for n, t in report.tables.items()],
        max_rows=MAX_TABLE_ROWS,
    )
