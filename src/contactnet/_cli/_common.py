"""What the subcommands share: refusing bad paths before any work starts."""

from __future__ import annotations

import os


def require_files(**flags) -> None:
    """Each ``--flag`` value (a path, a list of paths, or None) must not be a directory.

    Keyword names are the flags' dest names (``input_script`` for
    ``--input-script``). Glob patterns and missing files are left to the
    readers, which name them.
    """
    from ..errors import ParameterError

    for dest, value in flags.items():
        for v in ([] if value is None else [value] if isinstance(value, str) else value):
            if os.path.isdir(v):
                flag = "--" + dest.replace("_", "-")
                raise ParameterError(f"{flag} must name a file. Got the directory {v!r} instead.")


def check_output_first(args, kind: str, inputs) -> None:
    """Apply the output rule (contactnet._atomic.check_output) to ``-o`` before reading anything."""
    from .._atomic import check_output

    check_output(args.output, kind=kind, overwrite=args.overwrite, inputs=inputs)
