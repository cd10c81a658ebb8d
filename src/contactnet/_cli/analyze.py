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
    p.add_argument("inputs", nargs="*", metavar="INPUT",
                   help="contact dump(s), an engine export or a contactnet dataset; default: the bundled "
                        f"LAMMPS sample '{DEFAULT_SAMPLE}'")
    p.add_argument("-o", "--output", default="contactnet-report", help="report directory (default: %(default)s)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a previous contactnet report at -o (never a directory contactnet did not write)")
    p.add_argument("--format", help="input format (detected when omitted)")
    p.add_argument("--particles", help="per-particle dump matching the contact dump")
    p.add_argument("--input-script", dest="input_script", help="engine input script or log naming the columns")
    p.add_argument("--walls", help="wall particles: 'auto', 'types:2,3' or 'ids:1,2,3' (joined by ';')")
    p.add_argument("--axis", help="spanning axis (x, y or z; default: any non-periodic axis with walls)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument("--seed-fraction", type=float, default=0.1, dest="seed_fraction",
                   help="fraction of contacts used as seeds (default: %(default)s)")
    p.add_argument("--n-jobs", type=int, default=None, dest="n_jobs", help="local worker processes")
    p.add_argument("--formats", default="png",
                   help="figure formats, comma-separated, of png, pdf, svg (default: %(default)s; "
                        "e.g. png,pdf for print)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import datasets
    from .._report import _check_formats, build_report, json_safe, write_report
    from ..io import iter_read, read
    from ..tables import Dataset
    from ._common import check_output_first, require_files
    from .ingest import parse_walls

    require_files(particles=args.particles, input_script=args.input_script)
    formats = _check_formats(args.formats)
    inputs = [i for i in (*args.inputs, args.particles, args.input_script) if i]
    check_output_first(args, "report", inputs)
    progress = False if args.no_progress else None
    if not args.inputs:
        ds = datasets.load(DEFAULT_SAMPLE)
        source = f"bundled sample {DEFAULT_SAMPLE} ({datasets.path(DEFAULT_SAMPLE).name})"
        print(f"(no INPUT given: analysing the bundled sample '{DEFAULT_SAMPLE}')")
    else:
        opts = {k: v for k, v in (("format", args.format), ("particles", args.particles),
                                  ("input_script", args.input_script), ("walls", parse_walls(args.walls))) if v}
        if len(args.inputs) == 1:
            ds = read(args.inputs[0], **opts)
        else:
            ds = Dataset([s for path in args.inputs for s in iter_read(path, **opts)])
        source = ", ".join(args.inputs)
    report = build_report(ds, seed=args.seed, axis=args.axis, seed_fraction=args.seed_fraction,
                          n_jobs=args.n_jobs, progress=progress)
    out = write_report(report, args.output, source=source, overwrite=args.overwrite, inputs=inputs,
                       formats=formats, progress=progress)
    s = report.summary
    print(f"report: {out}/summary.md")
    line = {k: s[k] for k in ("frames", "r_star_mean", "r_c", "r_c_bootstrap_std", "r_analysis")}
    print(json.dumps(json_safe(line), allow_nan=False))
    return 0
