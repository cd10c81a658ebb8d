"""The analysis report behind ``contactnet analyze``: every statistic of the paper for one dataset.

:func:`build_report` computes, :func:`write_report` writes a report
directory atomically (built in a hidden sibling directory, renamed into
place), so a failure never leaves a half-written report.
"""

from __future__ import annotations

import functools
import html
import json
import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ._version import __version__

__all__ = ["Report", "build_report", "json_safe", "write_report"]

log = logging.getLogger(__name__)


@dataclass
class Report:
    """Everything ``contactnet analyze`` computes for one dataset.

    Attributes
    ----------
    summary : dict
        The headline numbers (also written to ``summary.json``).
    tables : dict of str -> pandas.DataFrame
        Result tables, written as Parquet and CSV.
    results : dict
        The result objects (for their ``.plot()``).
    """

    summary: dict
    tables: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)
    snapshot: Any = None


def choose_r_c(mf, perc, *, seed: int = 0) -> dict:
    """Which r_c the report gives and at which r it computes the force statistics.

    1. Several system sizes (at least 3 distinct grain counts, 2 or more
       configurations each): finite-size scaling of the exact thresholds
       (docs/definitions.md §11).
    2. Otherwise the peak of the mean cluster force F̄n(r) (``mf.r_c``: the
       first significant peak where clusters are large, above the
       force-shuffled null).
    3. When that is NaN: the median of the per-frame thresholds r* (where
       P(r) = 1/2), and the report says so.

    Returns a dict with ``r_c``, ``r_c_method``, ``r_c_reason``,
    ``r_c_ci95``, ``r_analysis``, ``P_at_r_analysis``.
    """
    thr = perc.thresholds
    finite = thr[np.isfinite(thr)]
    tt = perc.threshold_table
    counts = tt["n_particles"].value_counts()
    sizes = counts[counts >= 2]
    out = {"r_c_reason": mf.r_c_reason, "r_c_ci95": list(mf.r_c_interval)}
    if sizes.size >= 3:
        from .analysis import finite_size_scaling

        df = tt[tt["n_particles"].isin(sizes.index)].copy()
        df["L"] = df["n_particles"].astype(float) ** (1.0 / df["dim"].astype(float))
        fss = finite_size_scaling(
            df[["L", "config", "r_star", "n_particles", "dim"]],
            n_boot=200,
            seed=seed,
            collapse=False,
            progress=False,
        )
        est = fss.estimates.set_index("quantity")
        r_c = float(est.loc["r_c", "value"])
        out.update(
            r_c=r_c,
            r_c_method=f"finite-size scaling of r* over {sizes.size} system sizes (eq. S11)",
            r_c_ci95=[float(est.loc["r_c", "ci_low"]), float(est.loc["r_c", "ci_high"])],
        )
    elif np.isfinite(mf.r_c):
        r_c = float(mf.r_c)
        out.update(
            r_c=r_c,
            r_c_method="peak of the mean cluster force F̄n(r), random seeds (paper Fig. 3b, "
            f"S2.1): {mf.r_c_reason}",
        )
    else:
        r_c = float("nan")
        out.update(r_c=r_c, r_c_method=f"no r_c from the mean cluster force ({mf.r_c_reason})")
    if np.isfinite(r_c):
        r_use, how = r_c, "r_c"
    elif finite.size:
        r_use, how = (
            float(np.median(finite)),
            "the median threshold r* (P = 1/2), since r_c is undefined",
        )
    else:
        r_use, how = 0.6, "r = 0.6 (no r_c and no frame spans)"
    if how == "r_c":
        r_use = float(np.round(r_use, 4))
    else:
        # 4 decimals, rounded down: rounding the median r* up could pass every frame's r*
        # (identical static frames) and leave the force statistics where nothing percolates
        r_use = float(np.floor(r_use * 1e4) / 1e4)
    r_use = float(np.clip(r_use, 0.01, 1.0))
    P = float(np.mean(thr >= r_use))
    note = f"force statistics at r = {r_use:.4g} ({how}), where P = {P:.3g}"
    if P == 0:
        note += "; no frame percolates there"
        log.warning("contactnet analyze: %s", note)
    out.update(r_analysis=r_use, P_at_r_analysis=P, r_analysis_method=note)
    out["r_c_method"] += f"; {note}"
    return out


_AXES = "xyz"


def complete_free_surface(snap, depth: float | None = None, free_surface="auto"):
    """``snap`` with its free surfaces as wall sides, and the axes given one.

    The rule is :meth:`Snapshot.with_free_surface` (docs/definitions.md §5),
    the same as ``cn.read(..., free_surface="auto")``: a settled bed (a floor
    of walls, no wall particles on the high side of the gravity axis) gets a
    free top, the grains within ``depth`` (default one mean diameter) of the
    highest one. Returns the snapshot (a copy when anything changed) and the
    axes completed.
    """
    axes = sorted(snap.free_surfaces(free_surface))
    if not axes:
        return snap, []
    return snap.with_free_surface(free_surface, depth=depth), axes


class _FreeSurfaceView:
    """The frames of a dataset with :func:`complete_free_surface` applied, read lazily."""

    def __init__(self, ds, free_surface="auto"):
        self._ds, self._free = ds, free_surface

    def __len__(self) -> int:
        return len(self._ds)

    def __iter__(self):
        for snap in self._ds:
            yield complete_free_surface(snap, free_surface=self._free)[0]

    def __getitem__(self, k):
        return complete_free_surface(self._ds[k], free_surface=self._free)[0]

    def __contactnet_source__(self):
        """``(frames, transform)``: the ensemble runner reads frames on disk in its
        workers and applies the transform there (docs/dask.md)."""
        return self._ds, functools.partial(_with_free_surface, free_surface=self._free)


def _with_free_surface(snap, free_surface):
    return complete_free_surface(snap, free_surface=free_surface)[0]


def build_report(
    ds,
    *,
    seed: int = 0,
    axis=None,
    seed_fraction: float = 0.1,
    n_jobs=None,
    client=None,
    progress=None,
    n_boot: int = 200,
    n_threads=None,
    free_surface="auto",
    frames=None,
    last=None,
    static: bool = False,
    static_threshold=None,
) -> Report:
    """Compute the paper's statistics for a dataset.

    Parameters
    ----------
    ds : Dataset
        The configurations (frames) to analyse as an ensemble.
    seed : int
        Random seed of every sampled quantity.
    axis : str or int, optional
        Spanning axis (default: any non-periodic axis with walls).
    seed_fraction : float
        Fraction of contacts used as random seeds (paper: 0.1).
    n_jobs : int, optional
        Local worker processes for the mean-force step (the expensive one).
    n_threads : int, optional
        Threads over each configuration's seeds in the mean-force step
        (:func:`contactnet.mean_force`); the numbers do not depend on it.
    client : dask.distributed.Client, optional
        Run every ensemble step on this Dask cluster instead (docs/dask.md).
    n_boot : int
        Bootstrap resamples for the r_c uncertainty.
    free_surface : None, "auto", "top" or mapping
        Free surfaces (:meth:`Snapshot.with_free_surface`); ``"auto"``: a
        settled bed's open top.
    frames, last, static, static_threshold
        Frame selection (:func:`contactnet._frames.select_frames`): frame
        ids, the last N, static frames only. The summary records
        ``frames_used`` and ``frames_left_out`` with the reasons.

    Returns
    -------
    Report
    """
    from .analysis import (
        cluster_orientation,
        force_correlation,
        force_distribution,
        max_linearity_path,
        mean_force,
    )

    if len(ds) == 0:
        from .errors import ContactnetError

        raise ContactnetError("The input has no frames to analyse.")
    from ._frames import select_frames

    n_input = len(ds)
    ds, selection = select_frames(
        ds, frames=frames, last=last, static=static, static_threshold=static_threshold
    )
    first = ds[0]
    if not any(snap.has_forces for snap in ds):
        from .errors import ContactnetError

        raise ContactnetError(
            "The input has no contact forces (fn); contactnet analyze needs them."
        )
    free_axes = {a for snap in ds for a in snap.free_surfaces(free_surface)}
    if free_axes:
        # lazily, one frame at a time: a disk-backed dataset is never held in memory
        ds = _FreeSurfaceView(ds, free_surface)
    window = 5
    mf = mean_force(
        ds,
        seed=seed,
        seed_fraction=seed_fraction,
        axis=axis,
        window=window,
        n_boot=n_boot,
        progress=progress,
        n_jobs=n_jobs,
        n_threads=n_threads,
        client=client,
    )
    perc = mf.percolation
    ptab = perc.to_frame()
    thr = perc.thresholds
    finite = thr[np.isfinite(thr)]
    rc = choose_r_c(mf, perc, seed=seed)
    r_c, r_use = rc["r_c"], rc["r_analysis"]
    boot = mf.r_c_boot[np.isfinite(mf.r_c_boot)]
    rc_std = float(boot.std(ddof=1)) if boot.size > 1 else float("nan")

    # n_jobs for the expensive step only: a process pool per cheap step costs more than
    # it saves; a Dask cluster is already running, so every step goes there
    par = {"client": client, "progress": progress}
    fc = force_correlation(ds, r_use, seed=seed, **par)
    fd = force_distribution(ds, r=[None, r_use], seed=seed, **par).to_frame()
    r_below = float(np.clip(np.round(r_use - 0.1, 4), 0.01, 1.0))
    orient = cluster_orientation(
        ds, [r_below, r_use], seed=seed, seed_fraction=seed_fraction, **par
    ).to_frame()
    spanning_axes = sorted(
        {
            _AXES[ax]
            for snap in ds
            for ax, (lo, hi) in snap.wall_sides().items()
            if len(lo) and len(hi)
        }
    )
    if spanning_axes:
        paths = max_linearity_path(ds, axis=axis, **par)
        ptable = paths.to_frame()
    else:
        # Nothing can span (e.g. a fully periodic cell): no path statistics.
        paths = None
        ptable = pd.DataFrame(
            {
                "F_rel": [],
                "F": [],
                "P_F": [],
                "n_frames": [],
                "r_m": [],
                "r_m_std": [],
                "n_paths": [],
            }
        )

    power = fc.fits[(fc.fits["model"] == "power")]
    pw = dict(zip(power["parameter"], power["value"], strict=True)) if len(power) else {}
    spans = ptable[ptable["P_F"] >= 0.5]
    summary = {
        "contactnet_version": __version__,
        "frames": len(ds),
        "frames_in_input": n_input,
        "frames_used": selection["frames_used"],
        "frames_left_out": selection["frames_left_out"],
        "frame_selection": selection["frame_selection"],
        "dim": first.dim,
        "particles_per_frame": int(first.n_particles),
        "contacts_first_frame": int(first.n_contacts),
        "seed": seed,
        "seed_fraction": seed_fraction,
        "free_surface_axes": sorted(free_axes),
        "r_star_mean": float(finite.mean()) if finite.size else float("nan"),
        "r_star_median": float(np.median(finite)) if finite.size else float("nan"),
        "r_star_std": float(finite.std(ddof=1)) if finite.size > 1 else float("nan"),
        "frames_spanning_at_r0": int(finite.size),
        "r_c": r_c,
        "r_c_method": rc["r_c_method"],
        "r_c_reason": rc["r_c_reason"],
        "r_c_bootstrap_std": rc_std,
        "r_c_ci95": rc["r_c_ci95"],
        "F_peak_rel": float(mf.peak.get("height", float("nan"))),
        "r_analysis": r_use,
        "r_analysis_method": rc["r_analysis_method"],
        "P_at_r_analysis": rc["P_at_r_analysis"],
        "fn_mean_all": float(mf.fn_all),
        "C_F_power_a": float(pw.get("a", float("nan"))),
        "C_F_power_b": float(pw.get("b", float("nan"))),
        "spanning_axes": spanning_axes,
        "F_star_rel_mean": float(paths.frame_thresholds["F_star_rel"].mean())
        if paths
        else float("nan"),
        "r_m_at_F_star": float(spans["r_m"].iloc[-1])
        if len(spans) and "r_m" in spans
        else float("nan"),
    }
    tables = {
        "percolation": ptab,
        "thresholds": perc.threshold_table,
        "mean_force": mf.to_frame(),
        "force_correlation": fc.to_frame(),
        "force_correlation_fits": fc.fits,
        "force_distribution": fd,
        "orientation": orient,
        "max_linearity_path": ptable,
    }
    results = {"percolation": perc, "mean_force": mf, "force_correlation": fc, "paths": paths}
    return Report(summary, tables, results, snapshot=ds[len(ds) - 1])


#: Figure formats written by default (``--formats`` adds ``pdf``, ``svg``).
DEFAULT_FORMATS = ("png",)
FIGURE_FORMATS = ("png", "pdf", "svg")


def _figure_specs(report: Report):
    """(file name, caption, draw) per figure; ``draw()`` returns the Axes, or a string: why there is none."""
    from . import plot

    s, t, res = report.summary, report.tables, report.results
    snap = report.snapshot
    p = snap.particles
    grains = p[~p["wall"]] if (~p["wall"]).any() else p
    d = 2 * float(grains["radius"].mean()) if len(grains) else None
    perc, mf, fc = t["percolation"], res["mean_force"], res["force_correlation"]
    fd, orient, paths = t["force_distribution"], t["orientation"], t["max_linearity_path"]

    def need(ok, reason, draw):
        return draw if ok else (lambda: reason)

    finite = lambda v: bool(np.isfinite(np.asarray(v, dtype=float)).any())  # noqa: E731
    curve = mf.curve
    no_paths = (
        "no frame has walls on both sides of an axis, so no path can span (no r_m or force percolation)"
        if not s["spanning_axes"]
        else "no frame gave a maximal-linearity path"
    )
    return [
        (
            "percolation_probability",
            "Percolation probability P(r), exact from r* per frame (standard errors over "
            "frames); dashed: r_c.",
            need(
                finite(perc["P"]),
                "no percolation probability (no frame with grain contacts)",
                lambda: plot.percolation_probability(perc, r_c=s["r_c"]),
            ),
        ),
        (
            "cluster_size",
            "Mean cluster size S(r) (eq. S10); band: standard error over frames.",
            need(
                bool((perc["S"] > 0).any()),
                "no clusters at any r (S = 0), so no cluster-size curve",
                lambda: plot.cluster_size(perc),
            ),
        ),
        (
            "mean_force",
            "Mean cluster force F̄n(r)/⟨Fn⟩ for random and strong seeds (bands: standard errors), "
            "r_c dashed, R_g of the non-spanning clusters in grey.",
            need(
                finite(curve["fn_mean"]) or finite(curve["fn_mean_strong"]),
                "no mean cluster force at any r (no sampled cluster has contacts), so no F̄n(r) figure",
                lambda: plot.mean_force(mf),
            ),
        ),
        (
            "force_correlation",
            f"Force correlation C_F(l) at r = {s['r_analysis']:.3g}, l in mean grain diameters d "
            "(positive bins; error bars: standard errors).",
            need(
                bool((fc.bins["C"] > 0).any()),
                "C_F(l) is not positive in any distance bin, so nothing to draw on log axes",
                lambda: plot.force_correlation(fc, d=d),
            ),
        ),
        (
            "force_distribution",
            "Distribution of the normal force, all contacts and the subnetwork at "
            f"r = {s['r_analysis']:.3g}.",
            need(
                bool((fd["P"] > 0).any()),
                "no contact force to histogram",
                lambda: plot.force_distribution(fd),
            ),
        ),
        (
            "orientation",
            "Orientation of the clusters and of the contact normals"
            + (" (θ: polar angle from z)." if s["dim"] == 3 else " (θ from the x axis)."),
            need(
                bool((orient["P"] > 0).any()),
                "no cluster or contact orientation to draw",
                lambda: plot.cluster_orientation(orient),
            ),
        ),
        (
            "max_linearity_path",
            "Maximal linearity r_m (band: spread over frames) and force-percolation probability "
            "P_F against F/⟨Fn⟩.",
            need(
                len(paths) > 0 and finite(paths["P_F"]),
                no_paths,
                lambda: plot.max_linearity(paths),
            ),
        ),
        (
            "force_chains",
            f"Frame {snap.frame}: contacts drawn with width and colour by Fn; the subnetwork at "
            f"r = {s['r_analysis']:.3g} in colour, the other contacts grey.",
            lambda: plot.packing(snap, r=s["r_analysis"]),
        ),
    ]


def _figures(report: Report, out: Path, formats=DEFAULT_FORMATS, *, progress=None):
    """Write the report's figures; return ``[(file, caption)]`` written and ``{name: reason}`` left out."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ._progress import progress_bar
    from .plot import style

    made, omitted = [], {}
    specs = _figure_specs(report)
    with style():
        for name, caption, draw in progress_bar(
            specs, progress=progress, desc="figures", unit="figure"
        ):
            ax = draw()
            if isinstance(ax, str):
                omitted[name] = ax
                continue
            for ext in formats:
                ax.figure.savefig(out / f"{name}.{ext}")
            plt.close(ax.figure)
            made.append((f"{name}.{formats[0]}", caption))
    return made, omitted


def json_safe(value):
    """``value`` with every NaN or infinity (Python or NumPy) replaced by ``None``.

    Strict JSON has no NaN: ``json.dumps`` would write a bare ``NaN`` that
    strict parsers reject, so a missing number is written as ``null``.
    """
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]()#+\-.!|~])")


def md_text(text) -> str:
    """Text from the input (file names, sources) made inert in Markdown: no markup, no HTML.

    Markdown punctuation is backslash-escaped and ``& < > " '`` become HTML
    entities, so a file name such as ``<img src=x onerror=...>`` shows as
    text instead of rendering; line breaks become spaces.
    """
    flat = " ".join(str(text).splitlines())
    return html.escape(_MD_SPECIAL.sub(r"\\\1", flat), quote=True)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "n/a" if not np.isfinite(v) else f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return md_text(v)


def _id_ranges(ids) -> str:
    """``[3, 5, 6, 7]`` -> ``"3, 5-7"`` for consecutive ids, else the ids."""
    ids = [int(i) for i in ids]
    if not ids:
        return "none"
    out, start = [], ids[0]
    for a, b in zip(ids, [*ids[1:], None], strict=True):
        if b != a + 1:
            out.append(str(start) if start == a else f"{start}-{a}")
            start = b
    return ", ".join(out)


#: The headline numbers of the report, in order, with their labels (summary.md, report.html).
SUMMARY_LABELS = {
    "r_star_mean": "exact percolation threshold r*, mean over the frames that span",
    "r_star_median": "r*, median over the frames that span",
    "r_star_std": "r*, standard deviation over the frames that span",
    "frames_spanning_at_r0": "frames that span at some r (the others never do: r* = -inf, P = 0)",
    "r_c": "critical linearity r_c",
    "r_c_bootstrap_std": "r_c bootstrap standard error (over frames)",
    "r_c_ci95": "r_c 95 % bootstrap interval",
    "r_analysis": "linearity used for the statistics below",
    "P_at_r_analysis": "P at that linearity",
    "fn_mean_all": "<F_n> over all contacts",
    "C_F_power_a": "C_F(l) power-law fit a (a l^b)",
    "C_F_power_b": "C_F(l) power-law fit b",
    "F_star_rel_mean": "force-percolation threshold F*/<F_n>, mean",
    "r_m_at_F_star": "maximal linearity r_m at the largest F with P_F >= 1/2",
}


def _summary_md(report: Report, figures, source: str, omitted=None) -> str:
    s = report.summary
    lines = [
        "# contactnet analysis report",
        "",
        f"Input: {md_text(source)} — {s['frames']} frame(s), {s['dim']}-D, {s['particles_per_frame']} particles per frame. "
        f"contactnet {s['contactnet_version']}, seed {s['seed']}, random seeds {s['seed_fraction']:g} of the contacts.",
        "",
        "| quantity | value |",
        "|---|---|",
    ]
    for k, lab in SUMMARY_LABELS.items():
        # never an interval or error beside an estimate the report calls n/a
        na = k in ("r_c_bootstrap_std", "r_c_ci95") and _fmt(s["r_c"]) == "n/a"
        lines.append(f"| {lab} | {'n/a' if na else _fmt(s[k])} |")
    lines += ["", f"r_c method: {s['r_c_method']}."]
    if not s["spanning_axes"]:
        lines.append(
            "No axis has walls on both sides (e.g. a fully periodic cell): nothing can span, so P(r) = 0 "
            "and there are no path or force-percolation statistics."
        )
    if s["free_surface_axes"]:
        lines.append(
            f"Free surface on {', '.join(s['free_surface_axes'])} (a floor of walls and no wall particles "
            "above it): the top side is the particles within one mean diameter of the highest grain "
            "(docs/definitions.md §5)."
        )
    used = s["frames_used"]
    lines.append(
        f"Frames used ({len(used)} of {s['frames_in_input']}, {md_text(s['frame_selection'])}): "
        f"{md_text(_id_ranges(used))}."
    )
    for g in s["frames_left_out"]:
        lines.append(f"- frame {g['frame']} left out: {md_text(g['reason'])}")
    lines.append("")
    for f, caption in figures:
        lines += [f"![{f.rsplit('.', 1)[0]}]({f})", "", caption, ""]
    for name, reason in (omitted or {}).items():
        lines += [f"No {name} figure: {reason}.", ""]
    lines += ["Tables: " + ", ".join(f"`{k}.parquet` / `{k}.csv`" for k in report.tables), ""]
    return "\n".join(lines)


def write_report(
    report: Report,
    out_dir,
    *,
    source: str = "",
    overwrite: bool = False,
    inputs=(),
    formats=DEFAULT_FORMATS,
    progress=None,
    warnings=(),
    parameters=None,
) -> Path:
    """Write figures, tables (Parquet, CSV), summary.md, summary.json and report.html atomically.

    ``formats``: the figure formats, any of ``"png"``, ``"pdf"``, ``"svg"``
    (default PNG only; every extra format costs about as much again), or
    ``"none"``: no figure now (the slowest stage), to be drawn later from
    the tables with :mod:`contactnet.plot`. A
    figure without data is not written: summary.md gives the reason instead.
    ``progress``: a bar for the figure stage (``None``: on a terminal).

    ``report.html`` is one self-contained page (:mod:`contactnet._html`):
    the figures embedded (PNG, else SVG), sortable tables, the estimates
    with their intervals, the run's ``parameters``, provenance (``source``,
    ``inputs``, versions) and ``warnings`` (lines, e.g. from
    :func:`contactnet._html.recording_warnings` around :func:`build_report`).

    ``out_dir`` follows the output rule of :func:`contactnet._atomic.check_output`:
    a previous report there is replaced only with ``overwrite=True``, and a
    directory contactnet did not write, or one holding ``inputs``, never.
    ``summary.json`` is strict JSON: a missing number (NaN) is ``null``.
    """
    from ._atomic import atomic_directory
    from ._html import render_html

    formats = check_formats(formats)
    # the page embeds PNG (else SVG); for a PDF-only report the PNGs are drawn for the page alone
    embed = "png" if "png" in formats else "svg" if "svg" in formats else None
    out = Path(out_dir)
    with atomic_directory(out, kind="report", overwrite=overwrite, inputs=inputs) as tmp:
        for name, table in report.tables.items():
            t = table.reset_index(drop=True)
            t.to_parquet(tmp / f"{name}.parquet", index=False)
            t.to_csv(tmp / f"{name}.csv", index=False)
        if formats:
            figs, omitted = _figures(
                report, tmp, formats if embed else (*formats, "png"), progress=progress
            )
        else:  # lazily: the tables are written, the figures are left to the user
            figs, omitted = [], {name: LAZY_FIGURES for name, _, _ in _figure_specs(report)}
        (tmp / "summary.json").write_text(
            json.dumps(json_safe(report.summary), indent=2, allow_nan=False)
        )
        (tmp / "summary.md").write_text(_summary_md(report, figs, source, omitted))
        shown = [(f"{f.rsplit('.', 1)[0]}.{embed or 'png'}", caption) for f, caption in figs]
        page = render_html(
            report,
            tmp,
            shown,
            omitted,
            source=source,
            inputs=inputs,
            warnings=warnings,
            parameters=parameters,
        )
        (tmp / "report.html").write_text(page, encoding="utf-8")
        if embed is None:
            for f, _ in shown:
                (tmp / f).unlink()
    return out


#: Why no figure is written with ``formats="none"`` (figures drawn later, from the tables).
LAZY_FIGURES = (
    "not drawn (--formats none): draw it later from the tables with contactnet.plot, "
    "or run again with --formats png"
)


def check_formats(formats) -> tuple[str, ...]:
    """``"png,pdf"``, a list of formats, or ``"none"`` / an empty list (no figures: ``()``)."""
    if isinstance(formats, str):
        if formats.strip().lower() == "none":
            return ()
        formats = formats.split(",")
    elif not len(formats):
        return ()
    out = tuple(dict.fromkeys(f.strip().lower().lstrip(".") for f in formats if f.strip()))
    bad = [f for f in out if f not in FIGURE_FORMATS]
    if bad or not out:
        from .errors import ParameterError

        raise ParameterError(
            f"The 'formats' parameter of write_report must be 'none' or a non-empty list of "
            f"{', '.join(map(repr, FIGURE_FORMATS))}. Got {formats!r} instead."
        )
    return out
