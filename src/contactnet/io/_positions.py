"""Position-only trajectories: ``contactnet.read(particles_dump, contacts="overlap")``.

A LAMMPS/LIGGGHTS ``dump custom`` without a contact dump is read frame by
frame as the ``lammps`` reader reads its particles file, and each frame's
contacts are built from the particle overlaps by
:func:`contactnet.find_contacts` (docs/positions-only.md).
"""

from __future__ import annotations

import os
from collections.abc import Iterator

from .._args import bad
from ..tables import find_contacts
from ._atoms import (
    FMT_ATOMS,
    particle_usecols,
    prefetch_series,
    read_particle_block,
    static_from_blocks,
)
from ._core import build_snapshot
from ._registry import ReaderFormat
from ._scan import expand_paths
from ._script import parse_script
from ._walls import check_walls_spec

__all__ = ["iter_read_positions", "positions_format"]

#: Formats whose per-particle file the position-only reader understands.
_POSITION_FORMATS = ("lammps", "liggghts")


def positions_format(fmt: ReaderFormat, contacts, opts: dict) -> ReaderFormat:
    """The reader ``read``/``iter_read`` use for ``contacts="overlap"``.

    Checks ``contacts`` and the options against the position-only reader and
    returns a format that keeps the name and engine of ``fmt`` (for the
    provenance) but reads ``path`` as the particles file.
    """
    if contacts != "overlap":
        raise bad("contacts", "read", 'None (path is a contact file) or "overlap"', contacts)
    if fmt.name not in _POSITION_FORMATS:
        raise bad(
            "contacts",
            "read",
            f'None for format {fmt.name!r} ("overlap" reads the dump custom '
            "of LAMMPS or LIGGGHTS)",
            contacts,
        )
    for key in ("particles", "columns", "wall_contacts"):
        if opts.get(key) is not None:
            raise bad(
                key,
                "read",
                'None with contacts="overlap" (path is then the particles file and '
                "the contacts come from the overlaps)",
                opts[key],
            )
    return ReaderFormat(
        name=fmt.name,
        description=f"{fmt.name} dump custom, contacts from the particle overlaps",
        target="contactnet.io._positions:iter_read_positions",
        sniff=fmt.sniff,
        engine=fmt.engine,
    )


def iter_read_positions(
    path,
    *,
    walls=None,
    input_script=None,
    frames=None,
    dim: int | None = None,
    tolerance: float = 0.0,
    progress_callback=None,
    allow_truncated: bool = False,
) -> Iterator:
    """Yield one Snapshot per frame of a ``dump custom``, contacts from the overlaps.

    Parameters
    ----------
    path : str, path-like, list or glob pattern
        The ``dump custom`` file(s) with ``id``, positions and ``radius`` or
        ``diameter`` (as the ``particles=`` file of the ``lammps`` reader).
    walls, input_script, frames, dim
        As for the ``lammps`` reader (``input_script`` only decides the
        dimension here).
    tolerance : float
        Gap still counted as a contact, see :func:`contactnet.find_contacts`.
    allow_truncated : bool
        Read a file whose last line has no newline (refused as truncated by default).

    Yields
    ------
    Snapshot
        ``frame`` is the timestep; ``fn`` and ``ft`` are NaN.
    """
    check_walls_spec(walls)
    paths = expand_paths(path)
    script = parse_script(input_script) if input_script else None
    if dim is None and script is not None and script.is_2d:
        dim = 2
    want = None if frames is None else {int(f) for f in frames}
    static = static_from_blocks(paths, dim, allow_truncated) if walls == "auto" else None
    blocks = prefetch_series(
        paths, FMT_ATOMS, "atoms", want, lambda b: particle_usecols(b, dim), allow_truncated
    )
    try:
        for b in blocks:
            if progress_callback is not None and "bytes_read" in b.extra:
                progress_callback(b.extra["bytes_read"])
            if want is not None and b.timestep not in want:
                continue
            parts, box, _ = read_particle_block(b, dim)
            src = f"lammps {os.path.basename(b.path)} (contacts from overlaps)"
            snap = build_snapshot(
                parts, None, box, b.where, time=b.time, walls=walls, static=static, source=src
            )
            yield find_contacts(snap, tolerance)
    finally:
        blocks.close()
