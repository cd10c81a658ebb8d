"""Subcommands of the ``contactnet`` command, one module each.

Each module defines ``register(subparsers)``, which adds its parser and sets
``func`` to a function ``(args) -> int``. :mod:`contactnet.cli` discovers the
modules in this package, so adding a subcommand touches no other file.
"""
