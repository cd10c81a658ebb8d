"""``contactnet info PATH``: what a file or dataset holds."""

from __future__ import annotations

_AXES = "xyz"


def register(sub) -> None:
    p = sub.add_parser("info", help="print frames, particles, contacts, box and provenance of a file or dataset")
    p.add_argument("path", nargs="?", help="dump file, export or dataset directory (default: a bundled sample)")
    p.add_argument("--format", help="input format (detected when omitted)")
    p.add_argument("--particles", help="per-particle dump matching a contact dump")
    p.add_argument("--input-script", dest="input_script", help="engine input script or log naming the dump columns")
    p.set_defaults(func=run)


def _range(v) -> str:
    lo, hi = min(v), max(v)
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def run(args) -> int:
    from .. import datasets
    from ..io import read
    from ._common import require_files

    require_files(particles=args.particles, input_script=args.input_script)
    if args.path is None:
        target, opts = datasets.path("lattice-2d"), datasets.options("lattice-2d")
        print(f"(no PATH given: the bundled sample 'lattice-2d' at {target})")
    else:
        target = args.path
        opts = {k: v for k, v in (("format", args.format), ("particles", args.particles),
                                  ("input_script", args.input_script)) if v}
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
        print("box: " + "  ".join(f"{a}: [{lo:g}, {hi:g}]" for a, lo, hi in zip(_AXES, box.lo, box.hi)))
        per = [a for a, p in zip(_AXES, box.periodic) if p]
        print(f"periodic: {', '.join(per) if per else 'none'}")
        if box.triclinic:
            print(f"tilt: {box.tilt.tolist()}")
        n_p, n_c, n_w = [], [], []
        for snap in ds:
            n_p.append(snap.n_particles)
            n_c.append(snap.n_contacts)
            n_w.append(int(snap.particles["wall"].sum()))
        print(f"particles per frame: {_range(n_p)} (wall particles {_range(n_w)})")
        print(f"contacts per frame: {_range(n_c)}")
        print(f"forces: {'yes' if first.has_forces else 'no'}")
    print("provenance:")
    for k, v in ds.provenance.items():
        print(f"  {k}: {v}")
    return 0
