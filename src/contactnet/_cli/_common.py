"""What the subcommands share: refusing bad paths before any work starts."""

from __future__ import annotations

import contextlib
import os


def require_files(**flags) -> None:
    """Each ``--flag`` value (a path, a list of paths, or None) must not be a directory.

    Keyword names are the flags' dest names (``input_script`` for
    ``--input-script``). Glob patterns and missing files are left to the
    readers, which name them.
    """
    from ..errors import ParameterError

    for dest, value in flags.items():
        for v in [] if value is None else [value] if isinstance(value, str) else value:
            if os.path.isdir(v):
                flag = "--" + dest.replace("_", "-")
                raise ParameterError(f"{flag} must name a file. Got the directory {v!r} instead.")


def check_output_first(args, kind: str, inputs) -> None:
    """Apply the output rule (contactnet._atomic.check_output) to ``-o`` before reading anything."""
    from .._atomic import check_output

    check_output(args.output, kind=kind, overwrite=args.overwrite, inputs=inputs)


def parse_walls(text: str | None):
    """``'auto'``, ``'none'``, ``'types:2,3'`` or ``'ids:1000-1131,5'`` (joined by ``;``) -> ``walls=``.

    Lists are integers and inclusive ranges ``a-b``. ``None`` (no flag) stays
    ``None``: the reader's default (``walls="auto"`` by motion evidence).
    """
    from .._frames import parse_id_list
    from ..errors import ContactnetError

    if text is None:
        return None
    if text in ("auto", "none"):
        return "auto" if text == "auto" else False
    out = {}
    for part in text.split(";"):
        key, _, vals = part.partition(":")
        if key not in ("types", "ids") or not vals:
            raise ContactnetError(
                f"--walls must be 'auto', 'none', 'types:2,3' or 'ids:1000-1131,5'. Got {text!r} instead."
            )
        out[key] = parse_id_list(vals, f"--walls {key}")
    return out


def parse_free_surface(text: str | None):
    """``--free-surface``: ``auto``, ``none``, ``top``, ``bottom`` or ``z:high`` (joined by ``,``)."""
    from ..errors import ParameterError

    if text is None or text == "auto":
        return "auto"
    if text in ("none", "top", "bottom"):
        return None if text == "none" else text
    out = {}
    for part in text.split(","):
        ax, _, side = part.partition(":")
        if ax not in ("x", "y", "z") or side not in ("low", "high"):
            raise ParameterError(
                f"--free-surface must be 'auto', 'none', 'top', 'bottom' or axis:side such as "
                f"'z:high'. Got {text!r} instead."
            )
        out[ax] = side
    return out


def reader_options(args) -> dict:
    """The ``cn.read`` options of the shared input flags (--format, --particles, --input-script, --walls)."""
    walls = parse_walls(getattr(args, "walls", None))
    opts = {
        k: v
        for k, v in (
            ("format", args.format),
            ("particles", args.particles),
            ("input_script", args.input_script),
        )
        if v
    }
    if walls is not None:
        opts["walls"] = walls
    wc = getattr(args, "wall_contacts", None)
    if wc:
        opts["wall_contacts"] = wc if len(wc) > 1 else wc[0]
    return opts


def parse_scheduler(scheduler: str | None, n_jobs: int | None = None):
    """``--scheduler`` checked before any work: ``None``, ``("local", N)`` or ``("address", ADDRESS)``."""
    from ..errors import ParameterError

    if scheduler is None:
        return None
    if n_jobs is not None:
        raise ParameterError(
            "--scheduler and --n-jobs exclude each other: give the workers to the Dask cluster "
            "(e.g. --scheduler local:4) or use local processes (--n-jobs 4)."
        )
    if scheduler.startswith("local:"):
        n = scheduler.partition(":")[2]
        if not n.isdigit() or int(n) < 1:
            raise ParameterError(
                f"--scheduler local:N needs a number of workers N >= 1. Got {scheduler!r} instead."
            )
        return ("local", int(n))
    return ("address", scheduler)


def local_cluster(n_workers: int):
    """A ``LocalCluster`` of ``n_workers`` single-threaded worker processes, started
    without the ``MALLOC_TRIM_THRESHOLD_`` Dask's nanny sets by default (it costs
    the analyses about a quarter more CPU: docs/dask.md, "Worker memory setting")."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        return LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None
        )


@contextlib.contextmanager
def dask_client(spec):
    """A ``dask.distributed.Client`` for :func:`parse_scheduler`'s ``spec`` (``None``: none).

    ``("address", A)`` connects to the running scheduler at ``A``
    (``tcp://host:8786``), which is left running; ``("local", N)`` starts a
    local cluster of N single-threaded worker processes for the run and
    stops it afterwards. The client is closed on exit.
    """
    from ..errors import ContactnetError

    if spec is None:
        yield None
        return
    try:
        from dask.distributed import Client
    except ImportError:
        raise ContactnetError(
            "--scheduler needs Dask's distributed scheduler: pip install 'contactnet[dask]'."
        ) from None
    kind, value = spec
    with contextlib.ExitStack() as stack:
        if kind == "local":
            cluster = stack.enter_context(local_cluster(value))
            address = cluster.scheduler_address
        else:
            address = value
        try:
            client = stack.enter_context(Client(address, timeout="20s"))
        except OSError as exc:  # refused, unreachable or timed out
            raise ContactnetError(
                f"--scheduler: no Dask scheduler answers at {value!r} ({exc})."
            ) from None
        yield client
