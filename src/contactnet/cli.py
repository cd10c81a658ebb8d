"""The ``contactnet`` command line; subcommands live in :mod:`contactnet._cli`."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import __version__, _cli
from .errors import ContactnetError

__all__ = ["build_parser", "main"]

# Messages of the Python API name the keyword argument; on the command line name the flag.
# (Only whole phrases known to be advice: a message quoting a Python call is left alone.)
_KEYWORDS = {"overwrite=True": "--overwrite"}


def cli_words(message: str) -> str:
    """``Pass overwrite=True`` -> ``Pass --overwrite`` in an error message."""
    for kw, flag in _KEYWORDS.items():
        message = message.replace(kw, flag)
    return message


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="contactnet", description="Contact-network analysis of DEM simulations."
    )
    p.add_argument("--version", action="version", version=f"contactnet {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(_cli.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{_cli.__name__}.{info.name}").register(sub)
    return p


def main(argv=None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ContactnetError, FileNotFoundError, ValueError) as exc:
        # ValueError: a parameter out of range, raised with a message meant for the user
        print(f"contactnet {args.command}: error: {cli_words(str(exc))}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into head and closed early
        sys.stderr.close()
        return 0
    except KeyError as exc:
        print(
            f"contactnet {args.command}: error: {cli_words(str(exc.args[0] if exc.args else exc))}",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
