"""``contactnet export-vtk``: particles and contacts as VTK files for ParaView and OVITO."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser(
        "export-vtk", help="write frames as VTK (particles as points, contacts as lines)"
    )
    p.add_argument("input", help="contact dump, engine export or contactnet dataset")
    p.add_argument(
        "-o", "--output", required=True, help="output directory (one pair of files per frame)"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a previous contactnet VTK export at -o (never a directory contactnet did not write)",
    )
    p.add_argument("--format", help="input format (detected when omitted)")
    p.add_argument("--particles", help="per-particle dump matching the contact dump")
    p.add_argument(
        "--input-script", dest="input_script", help="engine input script or log naming the columns"
    )
    p.add_argument(
        "--walls", help="wall particles: 'auto', 'types:2,3' or 'ids:1,2,3' (joined by ';')"
    )
    p.add_argument(
        "--r",
        type=float,
        default=None,
        help="label contacts with their linearity-cluster id at this linearity (e.g. r_c)",
    )
    p.add_argument("--frames", type=int, nargs="*", help="frame ids to export (default: all)")
    p.add_argument("--legacy", action="store_true", help="legacy .vtk files instead of .vtu")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from .._atomic import atomic_directory
    from .._export import to_vtk
    from .._progress import progress_bar
    from ..io import iter_read
    from ._common import check_output_first, reader_options, require_files

    require_files(particles=args.particles, input_script=args.input_script)
    inputs = [i for i in (args.input, args.particles, args.input_script) if i]
    check_output_first(args, "vtk", inputs)
    opts = reader_options(args)
    if args.frames:
        opts["frames"] = args.frames
    out = Path(args.output)
    n = 0
    with atomic_directory(out, kind="vtk", overwrite=args.overwrite, inputs=inputs) as tmp:
        for snap in progress_bar(iter_read(args.input, **opts), desc="export-vtk", unit="frame"):
            to_vtk(snap, tmp / (f"frame_{snap.frame}" + (".vtk" if args.legacy else "")), r=args.r)
            n += 1
    print(f"wrote {n} frame(s) to {out}/ (frame_<id>.particles.vt* and frame_<id>.contacts.vt*)")
    return 0
