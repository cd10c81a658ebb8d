"""``contactnet analyze``: from dump files (or a dataset) to the paper's figures and numbers."""

from __future__ import annotations

import json

DEFAULT_SAMPLE = "lammps-compress-2d"


def register(sub) -> None:
    p = sub.add_parser(
        "analyze",
        help="percolation, r_c, force statistics, orientation and paths, written as a report directory",
        description="Compute linearity percolation (exact thresholds, S, N, Rg, mean force), the r_c "
        "estimate, the force statistics at r_c, orientation, the maximal-linearity path and "
        "force percolation, and write figures, tables and summary.md to a report directory.",
    )
    p.add_argument(
        "inputs",
        nargs="*",
        metavar="INPUT",
        help="contact dump(s), an engine export or a contactnet dataset; default: the bundled "
        f"LAMMPS sample '{DEFAULT_SAMPLE}'",
    )
    p.add_argument(
        "-o",
        "--output",
        default="contactnet-report",
        help="report directory (default: %(default)s)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a previous contactnet report at -o (never a directory contactnet did not write)",
    )
    p.add_argument("--format", help="input format (detected when omitted)")
    p.add_argument("--particles", help="per-particle dump matching the contact dump")
    p.add_argument(
        "--input-script", dest="input_script", help="engine input script or log naming the columns"
    )
    p.add_argument(
        "--walls",
        help="wall particles: 'auto' (default: particles that never move), 'none', "
        "'types:2,3' or 'ids:1000-1131,5' (ranges and lists, joined by ';')",
    )
    p.add_argument(
        "--wall-contacts",
        dest="wall_contacts",
        nargs="+",
        help="LIGGGHTS compute wall/gran/local dump(s) (mesh and primitive walls)",
    )
    p.add_argument(
        "--free-surface",
        dest="free_surface",
        default="auto",
        help="free surfaces: 'auto' (default: a settled bed's open top), 'none', 'top', 'bottom' or "
        "'z:high' (docs/definitions.md §5)",
    )
    p.add_argument(
        "--frames",
        help="frame ids to analyse: '3,5-8' (ids and inclusive ranges, as `contactnet info`"
        " lists them)",
    )
    p.add_argument("--last", type=int, help="only the last N frames (after --frames)")
    p.add_argument(
        "--static",
        action="store_true",
        help="only static frames: force-balance residual mean|F_i|/<fn> <= threshold (particle "
        "forces), else kinetic energy per grain / the run's largest <= threshold (velocities)",
    )
    p.add_argument(
        "--static-threshold",
        type=float,
        dest="static_threshold",
        help="threshold of --static (default 1e-2 for forces, 1e-4 for velocities; docs/api.md)",
    )
    p.add_argument(
        "--axis", help="spanning axis (x, y or z; default: any non-periodic axis with walls)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument(
        "--seed-fraction",
        type=float,
        default=0.1,
        dest="seed_fraction",
        help="fraction of contacts used as seeds (default: %(default)s)",
    )
    p.add_argument(
        "--n-jobs",
        type=int,
        default=None,
        dest="n_jobs",
        help="local worker processes over the frames (one frame: threads over its seeds)",
    )
    p.add_argument(
        "--n-threads",
        type=int,
        default=None,
        dest="n_threads",
        help="threads over the seeds of each frame in the percolation sweep, the expensive "
        "step; with --n-jobs, n_jobs x n_threads should not exceed the cores (same numbers "
        "as one thread)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the ensemble steps on Dask: a scheduler's address (tcp://host:8786), or "
        "'local:N' for a local cluster of N single-threaded worker processes; a dataset INPUT "
        "is read by the workers themselves (docs/dask.md)",
    )
    p.add_argument(
        "--formats",
        default="png",
        help="figure formats, comma-separated, of png, pdf, svg (default: %(default)s; "
        "e.g. png,pdf for print), or 'none': tables and summaries only, figures drawn later "
        "from the tables with contactnet.plot",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import datasets
    from .._frames import parse_id_list
    from .._html import recording_warnings
    from .._report import build_report, check_formats, json_safe, write_report
    from ..io import iter_read, read
    from ..tables import Dataset
    from ._common import (
        check_output_first,
        dask_client,
        parse_free_surface,
        parse_scheduler,
        reader_options,
        require_files,
    )

    require_files(
        particles=args.particles, input_script=args.input_script, wall_contacts=args.wall_contacts
    )
    formats = check_formats(args.formats)
    scheduler = parse_scheduler(args.scheduler, args.n_jobs)
    inputs = [
        i
        for i in (*args.inputs, args.particles, args.input_script, *(args.wall_contacts or []))
        if i
    ]
    check_output_first(args, "report", inputs)
    progress = False if args.no_progress else None
    free_surface = parse_free_surface(args.free_surface)
    frames = parse_id_list(args.frames, "--frames") if args.frames else None
    if not args.inputs:
        ds = datasets.load(DEFAULT_SAMPLE)
        source = f"bundled sample {DEFAULT_SAMPLE} ({datasets.path(DEFAULT_SAMPLE).name})"
        print(f"(no INPUT given: analysing the bundled sample '{DEFAULT_SAMPLE}')")
    else:
        opts = reader_options(args)
        if len(args.inputs) == 1:
            ds = read(args.inputs[0], **opts)
        else:
            ds = Dataset([s for path in args.inputs for s in iter_read(path, **opts)])
        source = ", ".join(args.inputs)
    with (
        dask_client(scheduler) as client,
        recording_warnings() as caught,  # for report.html; still shown on the terminal
    ):
        report = build_report(
            ds,
            seed=args.seed,
            axis=args.axis,
            seed_fraction=args.seed_fraction,
            n_jobs=args.n_jobs,
            n_threads=args.n_threads,
            client=client,
            progress=progress,
            free_surface=free_surface,
            frames=frames,
            last=args.last,
            static=args.static,
            static_threshold=args.static_threshold,
        )
    options = (
        "format",
        "particles",
        "input_script",
        "walls",
        "wall_contacts",
        "free_surface",
        "frames",
        "last",
        "static",
        "static_threshold",
        "axis",
        "n_jobs",
        "n_threads",
        "scheduler",
        "formats",
    )
    out = write_report(
        report,
        args.output,
        source=source,
        overwrite=args.overwrite,
        inputs=inputs,
        formats=formats,
        progress=progress,
        warnings=caught,
        parameters={k: getattr(args, k) for k in options},
    )
    s = report.summary
    print(f"report: {out}/summary.md, {out}/report.html")
    line = {
        k: s[k]
        for k in ("frames", "frames_used", "r_star_mean", "r_c", "r_c_bootstrap_std", "r_analysis")
    }
    print(json.dumps(json_safe(line), allow_nan=False))
    return 0
