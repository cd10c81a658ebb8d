"""``contactnet info PATH``: what a file or dataset holds."""

from __future__ import annotations

_AXES = "xyz"


def register(sub) -> None:
    p = sub.add_parser(
        "info", help="print frames, particles, contacts, box and provenance of a file or dataset"
    )
    p.add_argument(
        "path",
        nargs="?",
        help="dump file, export or dataset directory (default: a bundled sample)",
    )
    p.add_argument("--format", help="input format (detected when omitted)")
    p.add_argument("--particles", help="per-particle dump matching a contact dump")
    p.add_argument(
        "--input-script",
        dest="input_script",
        help="engine input script or log naming the dump columns",
    )
    p.add_argument(
        "--walls",
        nargs="?",
        const="",
        default=None,
        metavar="SPEC",
        help="print the wall sides per axis and frame (counts, coordinate ranges, free surfaces); "
        "SPEC ('auto', 'none', 'types:2', 'ids:1000-1131') marks the walls when reading",
    )
    p.add_argument(
        "--free-surface",
        dest="free_surface",
        default="auto",
        help="free surfaces shown with --walls: 'auto' (default, as analyze), 'none', 'top', 'z:high'",
    )
    p.set_defaults(func=run)


def _range(v) -> str:
    lo, hi = min(v), max(v)
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def _walls_spec(args):
    """``args`` with ``--walls`` without a value (only print the sides) as no walls option."""
    import argparse

    ns = argparse.Namespace(**vars(args))
    ns.walls = args.walls or None
    return ns


def _span(c) -> str:
    return f"{c.min():.4g} to {c.max():.4g}" if len(c) else "-"


def wall_side_lines(snap, free_surface="auto") -> list[str]:
    """Per non-periodic axis: the low and high wall sides (count, coordinate range) and free surfaces."""
    from ._common import parse_free_surface

    free = snap.free_surfaces(parse_free_surface(free_surface))
    done = snap.with_free_surface(parse_free_surface(free_surface)) if free else snap
    p = done.particles
    lines = []
    sides = done.wall_sides()
    if not sides:
        return ["  no non-periodic axis: no walls"]
    for ax, (lo, hi) in sides.items():
        a = _AXES[ax]
        c = p.set_index("id")[a]
        parts = []
        for name, ids in (("low", lo), ("high", hi)):
            what = "free surface" if free.get(a) == name else "wall"
            parts.append(
                f"{name}: {len(ids)} {what} particles, {a} {_span(c.loc[ids].to_numpy())}"
            )
        lines.append(f"  {a}: " + "; ".join(parts))
    return lines


def _print_walls(ds, args) -> None:
    print(f"wall sides (docs/definitions.md §5; free surfaces: {args.free_surface}):")
    for snap in ds:
        print(f" frame {snap.frame}:")
        for line in wall_side_lines(snap, args.free_surface):
            print(line)


def run(args) -> int:
    import pandas as pd

    from .. import datasets
    from ..io import read
    from ._common import reader_options, require_files

    require_files(particles=args.particles, input_script=args.input_script)
    if args.path is None:
        target, opts = datasets.path("lattice-2d"), datasets.options("lattice-2d")
        print(f"(no PATH given: the bundled sample 'lattice-2d' at {target})")
    else:
        target = args.path
        opts = reader_options(_walls_spec(args))
    ds = read(target, **opts)
    print(f"dataset: {target}")
    print(f"frames: {len(ds)}")
    if len(ds):
        ids = ds.frames.tolist()
        shown = ids if len(ids) <= 6 else [*ids[:3], "...", *ids[-2:]]
        print(f"frame ids: {', '.join(str(i) for i in shown)}")
        first = ds[0]
        box = first.box
        print(f"dimension: {first.dim}")
        print(
            "box: "
            + "  ".join(f"{a}: [{lo:g}, {hi:g}]" for a, lo, hi in zip(_AXES, box.lo, box.hi))
        )
        per = [a for a, p in zip(_AXES, box.periodic) if p]
        print(f"periodic: {', '.join(per) if per else 'none'}")
        if box.triclinic:
            print(f"tilt: {box.tilt.tolist()}")
        # two columns of all frames at once: a stored run is not decoded frame by frame
        frames = pd.Index(ds.frames)
        walls = ds.particles_table(["wall"]).groupby("frame")["wall"]
        n_p = walls.size().reindex(frames, fill_value=0).tolist()
        n_w = walls.sum().reindex(frames, fill_value=0).astype(int).tolist()
        n_c = ds.contacts_table([]).groupby("frame").size().reindex(frames, fill_value=0).tolist()
        print(f"particles per frame: {_range(n_p)} (wall particles {_range(n_w)})")
        print(f"contacts per frame: {_range(n_c)}")
        print(f"forces: {'yes' if first.has_forces else 'no'}")
        if args.walls is not None:
            _print_walls(ds, args)
    print("provenance:")
    for k, v in ds.provenance.items():
        print(f"  {k}: {v}")
    return 0
