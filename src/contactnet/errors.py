"""Exceptions raised and warnings issued by contactnet.

Every error about what contactnet was given (an argument, a file, the data)
is one of these classes, each a :class:`ContactnetError` and the builtin that
fits it, so ``except cn.ContactnetError`` catches them all and ``except
ValueError`` keeps working for users who do not know the package's classes.
The container protocol keeps Python's own: a position out of range is an
``IndexError``, an unknown frame id or sample name a ``KeyError``, an argument
of the wrong type a ``TypeError``, a missing input file a
``FileNotFoundError``.
"""

from __future__ import annotations

__all__ = [
    "ContactnetError",
    "ContactnetWarning",
    "DataError",
    "DatasetIntegrityError",
    "DumpParseError",
    "FormatError",
    "MissingPartError",
    "NoWallsWarning",
    "OutputError",
    "OutputLockedError",
    "ParameterError",
    "SchemaVersionError",
    "SkippedFramesWarning",
    "ValidationError",
]


class ContactnetError(Exception):
    """Base class of every error contactnet raises on purpose."""


class ValidationError(ContactnetError, ValueError):
    """A table does not satisfy the canonical schema or its invariants.

    Attributes
    ----------
    problem : str
        Short machine-readable name of the broken rule, e.g. ``"duplicate_pairs"``.
    rows : list
        The first few offending ids or rows (at most 5).
    count : int
        How many rows break the rule.
    """

    def __init__(self, message: str, *, problem: str = "", rows=(), count: int = 0):
        super().__init__(message)
        self.problem = problem
        self.rows = list(rows)
        self.count = int(count)


class ParameterError(ContactnetError, ValueError):
    """An argument of a public function is outside what it accepts.

    The message follows one template (:func:`contactnet._args.bad`): *"The 'r'
    parameter of percolation must be in [0, 1]. Got 1.5 instead."*
    """


class DataError(ContactnetError, ValueError):
    """The data lack what an analysis needs (forces, walls, contacts), or hold
    a case it cannot handle (e.g. pair counts in a periodic triclinic box)."""


class FormatError(ContactnetError, ValueError):
    """The format of a file is unknown, cannot be detected, or is not supported."""


class SchemaVersionError(ContactnetError, ValueError):
    """A stored dataset was written with a schema this version cannot read."""


class DumpParseError(ContactnetError, ValueError):
    """A dump or export file cannot be parsed.

    The message names the file, the frame (timestep) and line where known, and
    what was expected, e.g. ``lammps dump local 'contacts.dump', frame 3
    (timestep 30000), line 4821: expected 9 columns, found 8`` (the template
    of docs/reading.md, "Errors").

    Attributes
    ----------
    path : str or None
        The file, as given.
    line : int or None
        1-based line of the problem, when known.
    timestep : int or None
        The frame's timestep (YADE: iteration), when known.
    """

    def __init__(self, message: str, *, path=None, line=None, timestep=None):
        super().__init__(message)
        self.path = path
        self.line = line
        self.timestep = timestep


class OutputError(ContactnetError, FileExistsError):
    """An output path cannot be written without putting someone's files at risk.

    Raised before any work starts when the output is a directory contactnet
    did not write (it is never deleted or replaced), a previous contactnet
    output and overwriting was not asked for, ``.``, a parent of the inputs,
    or an input itself.
    """


class OutputLockedError(ContactnetError, BlockingIOError):
    """Another process is writing the same output right now."""


class DatasetIntegrityError(ContactnetError, ValueError):
    """A stored dataset is damaged: a part file is truncated, altered, lacks a
    required column, or the manifest points at the wrong rows.

    Attributes
    ----------
    path : str or None
        The damaged file.
    frame : int or None
        The frame being read, where there is one.
    """

    def __init__(self, message: str, *, path=None, frame=None):
        super().__init__(message)
        self.path = None if path is None else str(path)
        self.frame = frame


class MissingPartError(DatasetIntegrityError, FileNotFoundError):
    """A file the manifest of a dataset names does not exist."""


class ContactnetWarning(UserWarning):
    """Base class of every warning contactnet issues on purpose.

    Filter them all with ``warnings.simplefilter("ignore", cn.ContactnetWarning)``.
    An ensemble analysis collects the warnings of its frames and issues each
    kind once, naming the frames (docs/api.md, "Warnings").
    """


class SkippedFramesWarning(ContactnetWarning):
    """An ensemble analysis left frames out of its estimates (no contacts, no walls,
    all forces zero: whatever that analysis needs); the message names them and
    says how many frames remain."""


class NoWallsWarning(ContactnetWarning):
    """A non-periodic axis has no wall particles on its low side, its high side or
    both, so nothing can span it and the percolation threshold is ``-inf``.

    Attributes
    ----------
    frame : int or None
        The frame (``None`` in the message of an ensemble, which names them).
    missing : dict
        Axis name -> ``"low"``, ``"high"`` or ``"both"``: the sides without walls.
    """

    def __init__(self, message: str, *, frame=None, missing=None):
        super().__init__(message)
        self.frame = frame
        self.missing = dict(missing or {})
