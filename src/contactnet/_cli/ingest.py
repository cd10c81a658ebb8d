"""``contactnet ingest DUMP... -o DATASET``: engine output -> Parquet dataset, streamed.

Frames are read one at a time and handed to a writer thread, which gathers
consecutive frames into row groups (docs/performance.md, "Ingest and store"),
so memory stays bounded whatever the length of the run; the dataset is built
in a hidden sibling directory and renamed into place at the end, so an error
(or Ctrl-C) leaves no output behind. The progress bar counts input bytes.
"""

from __future__ import annotations

import json
import os
from typing import Any

from ._common import parse_walls


def register(sub) -> None:
    p = sub.add_parser(
        "ingest", help="convert engine dumps/exports into a contactnet Parquet dataset"
    )
    p.add_argument(
        "dump",
        nargs="+",
        help="contact file(s): dump local, YADE interactions export; "
        "several files or a quoted 'dump.*' pattern form one series",
    )
    p.add_argument("-o", "--output", required=True, help="dataset directory to write")
    p.add_argument("--format", help="lammps, liggghts or yade (detected when omitted)")
    p.add_argument(
        "--particles", nargs="+", help="per-particle file(s) (dump custom, YADE spheres export)"
    )
    p.add_argument(
        "--input-script", dest="input_script", help="engine input script or log naming the columns"
    )
    p.add_argument(
        "--walls",
        help="'auto', 'none', 'types:2,3' or 'ids:1000-1131,5' (default: 'auto' from particles that never move)",
    )
    p.add_argument(
        "--wall-contacts",
        dest="wall_contacts",
        nargs="+",
        help="LIGGGHTS compute wall/gran/local dump(s)",
    )
    p.add_argument("--columns", help="JSON list or object mapping dump columns to keywords")
    p.add_argument("--frames", help="comma-separated frame ids (timesteps) to keep")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset")
    p.add_argument(
        "--no-progress",
        dest="progress",
        action="store_false",
        default=None,
        help="never show the progress bar",
    )
    p.set_defaults(func=run)


def _total_bytes(paths) -> int:
    from ..io import expand_paths

    return sum(os.path.getsize(p) for p in expand_paths(paths))


def run(args) -> int:
    from .._progress import progress_bar
    from ..errors import ContactnetError
    from ..io import get_reader, iter_read, resolve_format
    from ..tables import Dataset
    from ._common import check_output_first, require_files

    require_files(
        particles=args.particles, input_script=args.input_script, wall_contacts=args.wall_contacts
    )
    inputs = [
        i
        for i in (
            *args.dump,
            *(args.particles or []),
            args.input_script,
            *(args.wall_contacts or []),
        )
        if i
    ]
    check_output_first(args, "dataset", inputs)
    dumps = args.dump if len(args.dump) > 1 else args.dump[0]
    opts = {}
    if args.particles:
        opts["particles"] = args.particles if len(args.particles) > 1 else args.particles[0]
    if args.input_script:
        opts["input_script"] = args.input_script
    if args.walls is not None:
        opts["walls"] = parse_walls(args.walls)
    if args.wall_contacts:
        opts["wall_contacts"] = (
            args.wall_contacts if len(args.wall_contacts) > 1 else args.wall_contacts[0]
        )
    if args.columns:
        try:
            opts["columns"] = json.loads(args.columns)
        except json.JSONDecodeError as e:
            raise ContactnetError(
                f"--columns must be JSON (a list or an object). Got {args.columns!r}: {e}"
            ) from None
    if args.frames:
        try:
            opts["frames"] = [int(f) for f in args.frames.split(",") if f]
        except ValueError:
            raise ContactnetError(
                f"--frames must be comma-separated integers. Got {args.frames!r}."
            ) from None
    fmt = (
        get_reader(args.format) if args.format else resolve_format(dumps, None, args.input_script)
    )
    total = _total_bytes(dumps)
    bar = progress_bar(
        total=total, progress=args.progress, desc="ingest", unit="B", unit_scale=True
    )
    done = [0]

    def advance(nbytes):
        # readers report bytes read so far; gzip files report decompressed bytes, so clamp
        step = min(nbytes, total) - done[0]
        if step > 0:
            bar.update(step)
            done[0] += step

    prov: dict[str, Any] = {  # str values and the source_files list
        "engine": fmt.engine or fmt.name,
        "format": fmt.name,
        "source_files": [str(d) for d in (args.dump + (args.particles or []))],
    }
    if args.input_script:
        prov["source_files"].append(args.input_script)
    try:
        snaps = iter_read(dumps, format=fmt.name, progress_callback=advance, **opts)
        ds = Dataset.from_snapshots(
            snaps, path=args.output, provenance=prov, overwrite=args.overwrite, progress=False
        )
    except (ValueError, TypeError) as e:
        if isinstance(e, ContactnetError):
            raise
        raise ContactnetError(str(e)) from e
    finally:
        bar.close()
    print(f"wrote {len(ds)} frame(s) to {args.output}")
    return 0
