"""Reading engine output into canonical tables.

``read`` and ``iter_read`` dispatch through the plain registry in
:mod:`contactnet.io._registry`; engine modules (``lammps``, ``liggghts``,
``yade``) are imported only when used. ``write_lammps`` writes LAMMPS-style
dumps that the ``lammps`` reader reads back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._frames import select_frames, static_frames
from ..tables import Dataset, open_dataset
from ._core import expand_paths
from ._parquet import sniff_parquet
from ._registry import FORMATS, ReaderFormat, get_reader, read_head, register_format, sniff_format
from ._walls import DEFAULT_WALLS

__all__ = [
    "FORMATS",
    "ReaderFormat",
    "expand_paths",
    "get_reader",
    "iter_read",
    "read",
    "register_format",
    "resolve_format",
    "select_frames",
    "static_frames",
    "write_lammps",
]


def _sniff_lammps(path: Path, head: bytes) -> bool:
    # dump_modify units/time yes puts ITEM: UNITS / ITEM: TIME before the timestep
    return (
        path.is_file()
        and head.lstrip().startswith((b"ITEM: TIMESTEP", b"ITEM: UNITS", b"ITEM: TIME"))
        and not _sniff_liggghts(path, head)
    )


def _sniff_liggghts(path: Path, head: bytes) -> bool:
    # the header is LAMMPS's; the rows of one pair/gran/local compute show its layout
    if b"ITEM: ENTRIES c_" not in head or not path.is_file():
        return False
    from .liggghts import sniff_liggghts

    return sniff_liggghts(path, head)


def _sniff_yade(path: Path, head: bytes) -> bool:
    if not path.is_file():
        return False
    h = head.lstrip()
    return (
        h.startswith(b"# contactnet-yade-interactions")
        or h.startswith(b"#format x_y_z_r")
        or (
            h.startswith(b"# vtk DataFile")
            and (
                b"-intrs-" in path.name.encode()
                or b"LINES" in head
                or b"-spheres-" in path.name.encode()
            )
        )
    )


register_format(
    ReaderFormat(
        name="parquet",
        description="contactnet Parquet dataset directory (written by to_parquet / contactnet ingest)",
        target="contactnet.io._parquet:iter_read_parquet",
        sniff=sniff_parquet,
        engine="contactnet",
    )
)
register_format(
    ReaderFormat(
        name="yade",
        description="YADE export: interactions CSV (docs snippet) or VTKExporter intrs, with particles= textExt/VTK spheres",
        target="contactnet.io.yade:iter_read_yade",
        sniff=_sniff_yade,
        engine="yade",
    )
)
register_format(
    ReaderFormat(
        name="lammps",
        description="LAMMPS dump local (compute pair/local + property/local) with particles= dump custom",
        target="contactnet.io.lammps:iter_read_lammps",
        sniff=_sniff_lammps,
        engine="lammps",
    )
)
register_format(
    ReaderFormat(
        name="liggghts",
        description="LIGGGHTS dump local of compute pair/gran/local (+ wall_contacts=), particles= dump custom",
        target="contactnet.io.liggghts:iter_read_liggghts",
        sniff=_sniff_liggghts,
        engine="liggghts",
    )
)


def _first_path(path):
    if isinstance(path, list | tuple):
        path = path[0]
    p = str(path)
    if "*" in p or "?" in p:
        p = expand_paths(p)[0]
    return Path(p)


def resolve_format(path, format=None, input_script=None) -> ReaderFormat:
    """The reader for ``path``: ``format`` by name when given, else sniffed from the file.

    A dump header cannot tell LIGGGHTS from LAMMPS: a dump local whose rows
    show a ``pair/gran/local`` layout is LIGGGHTS; with ``input_script`` the
    script (or log) decides. Raises :class:`~contactnet.errors.FormatError`
    listing the known formats when nothing matches.
    """
    if format is not None:
        return get_reader(format)
    first = _first_path(path)
    fmt = sniff_format(first)
    if fmt.name in ("lammps", "liggghts") and input_script:
        # the script or log names the engine better than the rows do
        head = read_head(Path(input_script), 1 << 16)
        if b"LIGGGHTS" in head or b"pair/gran/local" in head or b"wall/gran/local" in head:
            return get_reader("liggghts")
        from ._script import parse_script, script_engine

        engine = script_engine(parse_script(input_script))
        if engine is not None:
            return get_reader(engine)
    return fmt


def _check_paths(particles, input_script, options) -> None:
    from ._core import check_path_arg

    check_path_arg("particles", particles)
    check_path_arg("input_script", input_script)
    check_path_arg("wall_contacts", options.get("wall_contacts"))


#: ``walls=`` when the caller gives nothing (resolved to :data:`~contactnet.io._walls.DEFAULT_WALLS`).
_UNSET = object()


def _options(particles, columns, walls, input_script, frames, options):
    out = dict(options)
    for k, v in (
        ("particles", particles),
        ("columns", columns),
        ("walls", walls),
        ("input_script", input_script),
        ("frames", frames),
    ):
        if v is not None and v is not _UNSET:
            out[k] = v
    return out


def _default_walls(fmt, opts, walls) -> None:
    """``walls="auto"`` (motion evidence only) for an engine format when the caller named none."""
    if walls is _UNSET and fmt.name != "parquet":
        opts["walls"] = DEFAULT_WALLS


def _free_surfaces(snaps, free_surface, depth):
    """Each snapshot with :meth:`Snapshot.with_free_surface` applied (unchanged for ``None``)."""
    if free_surface is None or free_surface is False:
        yield from snaps
        return
    for snap in snaps:
        yield snap.with_free_surface(free_surface, depth=depth)


def _check_free_surface(free_surface) -> None:
    from ..errors import ParameterError
    from ..tables import free_surface_spec

    try:
        free_surface_spec(free_surface, 3)
    except ValueError as err:
        raise ParameterError(str(err)) from None


def iter_read(
    path,
    format: str | None = None,
    *,
    particles=None,
    columns=None,
    walls=_UNSET,
    input_script=None,
    frames=None,
    contacts=None,
    free_surface=None,
    free_surface_depth=None,
    **options,
):
    """Yield the snapshots in ``path`` one at a time (one frame in memory).

    Parameters
    ----------
    path : str, path-like, list or glob pattern
        The contact file (LAMMPS/LIGGGHTS ``dump local``, a YADE interactions
        export) or a contactnet dataset directory. A ``*`` pattern is a
        ``dump.*`` series, sorted numerically; ``.gz`` is read transparently.
    format : str, optional
        A name from ``contactnet.io.FORMATS`` (``lammps``, ``liggghts``,
        ``yade``, ``parquet``); detected from the file when omitted (a
        LIGGGHTS dump is recognised from its ``input_script``).
    particles : str, path-like, list or glob pattern, optional
        The per-particle file(s): ``dump custom`` or YADE spheres export.
    columns : dict or list, optional
        Meaning of anonymous ``c_ID[k]`` columns (see the engine readers).
    walls : "auto", None, False or dict, optional
        Wall particles: ``{"types": [...]}`` and/or ``{"ids": [...]}``, or
        ``"auto"``: the source's fixed flag, else particles whose velocity is
        exactly 0 and (with two or more particle frames) that never move,
        else (explicit ``"auto"`` only) particles on a non-periodic box face.
        Not given: ``"auto"`` without the box-face guess. ``None``: none but
        the source's own fixed bodies (YADE); ``False``: none at all (see
        :mod:`contactnet.io._walls`). Ignored for a contactnet dataset, which
        keeps its walls.
    input_script : str or path-like, optional
        The engine input script or log; ``compute`` lines name the columns.
    frames : iterable of int, optional
        Frame ids (timesteps / iterations) to read.
    contacts : None or "overlap", optional
        ``None``: ``path`` is the contact file. ``"overlap"``: ``path`` is a
        LAMMPS/LIGGGHTS ``dump custom`` of positions only (no contact dump;
        ``particles`` and ``columns`` must be None) and each frame's contacts
        are the particle overlaps, :func:`contactnet.find_contacts`, with
        ``fn``/``ft`` NaN; the option ``tolerance=`` passes its gap
        (docs/positions-only.md).
    free_surface : None, "auto", "top", "bottom" or mapping, optional
        Free surfaces given to every frame as wall sides
        (:meth:`Snapshot.with_free_surface`, docs/definitions.md §5):
        ``"top"`` the high side of the gravity axis (z in 3-D, y in 2-D),
        ``{"z": "high"}`` named sides, ``"auto"`` a free top for a settled
        bed (a floor of walls, no wall particles on the high side). Default
        none, as in the file.
    free_surface_depth : float, optional
        Depth of a free surface: default one mean grain diameter.
    **options
        Engine-specific options (``dim``, LIGGGHTS ``wall_contacts``, YADE
        ``box``; ``tolerance`` with ``contacts="overlap"``) and, for every
        text format, ``allow_truncated=True``: read a file whose last line
        has no newline (refused as truncated by default).

    Raises
    ------
    FormatError
        When the format is unknown or cannot be detected; the message lists
        the known formats.
    ParameterError
        When ``particles``, ``input_script`` or ``wall_contacts`` is a directory.
    DumpParseError
        When a file is malformed (file, frame, line and what was expected).
    """
    _check_paths(particles, input_script, options)
    _check_free_surface(free_surface)
    fmt = resolve_format(path, format, input_script)
    opts = _options(particles, columns, walls, input_script, frames, options)
    if contacts is not None:  # path is a particles file; contacts from the overlaps
        from ._positions import positions_format

        fmt = positions_format(fmt, contacts, opts)
    _default_walls(fmt, opts, walls)
    yield from _free_surfaces(fmt.load()(path, **opts), free_surface, free_surface_depth)


def read(
    path,
    format: str | None = None,
    *,
    particles=None,
    columns=None,
    walls=_UNSET,
    input_script=None,
    frames=None,
    contacts=None,
    free_surface=None,
    free_surface_depth=None,
    **options,
) -> Dataset:
    """Read ``path`` into a :class:`~contactnet.Dataset`.

    A contactnet Parquet dataset is opened lazily (no frame is read until
    asked for); other formats are read into memory. To convert a large dump
    to disk without holding it, use ``Dataset.from_snapshots(iter_read(...),
    path=...)`` or ``contactnet ingest``.

    See :func:`iter_read` for the parameters.

    Examples
    --------
    >>> import contactnet as cn
    >>> ds = cn.read(cn.datasets.path("lattice-2d"))
    >>> ds[0].dim
    2
    >>> ds = cn.datasets.load("lammps-compress-2d")
    >>> ds[0].dim, bool(ds[0].particles["wall"].any())
    (2, True)
    """
    _check_paths(particles, input_script, options)
    _check_free_surface(free_surface)
    fmt = resolve_format(path, format, input_script)
    opts = _options(particles, columns, walls, input_script, frames, options)
    if contacts is not None:  # path is a particles file; contacts from the overlaps
        from ._positions import positions_format

        fmt = positions_format(fmt, contacts, opts)
    _default_walls(fmt, opts, walls)
    if fmt.name == "parquet" and not opts and free_surface in (None, False):
        return open_dataset(path)
    first = _first_path(path)
    prov: dict[str, Any] = {
        "engine": fmt.engine or fmt.name,
        "format": fmt.name,
        "source_files": [str(first)],
    }
    for key in ("particles", "input_script", "wall_contacts"):
        if opts.get(key):
            prov["source_files"].append(str(opts[key]))
    snaps = _free_surfaces(fmt.load()(path, **opts), free_surface, free_surface_depth)
    return Dataset(list(snaps), provenance=prov)


def write_lammps(data, particles_path, contacts_path, **kwargs) -> None:
    """Write a Snapshot or Dataset as LAMMPS ``dump custom`` + ``dump local`` text.

    See :func:`contactnet.io.lammps.write_lammps`.
    """
    from .lammps import write_lammps as _w

    _w(data, particles_path, contacts_path, **kwargs)
