"""Map a per-configuration function over an ensemble: in-process, local processes or Dask.

The one piece of map/reduce machinery of the analyses (docs/index.md):
a per-configuration function ``func(index, snapshot)`` and a reduction over
its results in configuration order. Configurations given as zero-argument
callables are called inside the worker, so they are generated there and
never shipped. Any randomness must be derived from ``index`` (e.g.
``numpy.random.SeedSequence([seed, index])``) so that every backend gives the
same numbers.

Frames an analysis cannot use (no contacts, no walls, all forces zero) are
left out by returning :func:`skip` from the per-frame function;
:func:`run_ensemble` drops them and issues one
:class:`~contactnet.errors.SkippedFramesWarning` naming them. Warnings of
the :class:`~contactnet.errors.ContactnetWarning` family issued inside the
per-frame function are collected (also from worker processes and Dask) and
issued once per kind by :func:`map_configs`, naming the frames.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterable
from typing import Any

from .._messages import frame_list, no_walls_message
from .._progress import progress_bar
from ..errors import ContactnetWarning, DataError, NoWallsWarning, SkippedFramesWarning

__all__ = [
    "Skip",
    "frame_list",
    "iter_configs",
    "map_configs",
    "resolve_config",
    "run_ensemble",
    "skip",
]


class Skip:
    """What a per-frame function returns for a frame the estimate must leave out.

    Made by :func:`skip`; :func:`run_ensemble` drops it from the results and
    names the frame in one :class:`~contactnet.errors.SkippedFramesWarning`.
    """

    __slots__ = ("frame", "reason")

    def __init__(self, frame, reason: str):
        self.frame = frame
        self.reason = str(reason)

    def __reduce__(self):
        return (Skip, (self.frame, self.reason))

    def __repr__(self) -> str:
        return f"Skip(frame={self.frame!r}, reason={self.reason!r})"


def skip(snap, reason: str) -> Skip:
    """The marker of a frame left out of the ensemble, e.g. ``skip(snap, "no contacts")``."""
    return Skip(getattr(snap, "frame", None), reason)


def iter_configs(data) -> Iterable:
    """The configurations of ``data``: a Snapshot, a Dataset, or an iterable of
    Snapshots or of zero-argument callables returning a Snapshot."""
    from ..tables import Snapshot

    if isinstance(data, Snapshot) or (callable(data) and not hasattr(data, "__iter__")):
        return [data]
    if hasattr(data, "__iter__"):
        return data
    raise TypeError(
        f"The 'data' parameter must be a Snapshot, a Dataset or an iterable of Snapshots or of callables returning one. Got {type(data).__name__} instead."
    )


def resolve_config(item):
    """A Snapshot from an ensemble item (calls a zero-argument callable)."""
    from ..tables import Snapshot

    snap = item() if callable(item) and not isinstance(item, Snapshot) else item
    if not isinstance(snap, Snapshot):
        raise TypeError(
            f"An ensemble item must be a Snapshot or a callable returning one. Got {type(snap).__name__} instead."
        )
    return snap


def _bar(iterable, progress, **kw):
    """A progress bar only when one would show: a disabled tqdm still starts its
    monitor thread, which would stop :func:`map_configs` from forking."""
    import sys

    from .._progress import _in_notebook

    show = (
        progress
        if progress is not None
        else (_in_notebook() or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()))
    )
    return progress_bar(iterable, progress=True, **kw) if show else iterable


def _frame_of(config, index):
    if isinstance(config, tuple) and config:  # a pair of snapshots (force_response)
        config = config[0]
    frame = getattr(config, "frame", None)
    return index if frame is None else frame


def _call(func, index, item, resolve=resolve_config):
    """``(func(index, config), warnings)``: the warnings the call issued, as picklable records
    ``(category, message, frame, missing, (filename, lineno))``, issued in the caller by
    :func:`_reissue` (so that those of worker processes are not lost)."""
    config = resolve(item)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = func(index, config)
    notes = []
    for w in caught:
        frame = getattr(w.message, "frame", None)
        notes.append(
            (
                w.category,
                str(w.message),
                _frame_of(config, index) if frame is None else frame,
                getattr(w.message, "missing", None),
                (w.filename, w.lineno),
            )
        )
    return out, notes


def _reissue(notes: list, who: str | None, n_frames: int) -> None:
    """Issue each kind of collected warning once: a contactnet warning with one frame's own message or
    one naming the frames; any other warning as if it had not been caught, once per text and place."""
    by_kind: dict = {}
    for cat, msg, frame, missing, where in notes:
        if not issubclass(cat, ContactnetWarning):
            by_kind.setdefault((cat, msg, where), [])
            continue
        by_kind.setdefault(cat, []).append((msg, frame, missing))
    for kind, recs in by_kind.items():
        if isinstance(kind, tuple):
            cat, msg, (filename, lineno) = kind
            warnings.warn_explicit(msg, cat, filename, lineno)
            continue
        cat = kind
        frames = list(dict.fromkeys(f for _, f, _ in recs))
        if issubclass(cat, NoWallsWarning) and (n_frames > 1 or len(recs) > 1):
            sides: dict = {}
            for _, f, m in recs:
                for ax, side in (m or {}).items():
                    sides.setdefault((ax, side), []).append(f)
            groups = {k: list(dict.fromkeys(v)) for k, v in sides.items()}
            warnings.warn(
                NoWallsWarning(
                    no_walls_message(who or "the ensemble", groups, frames, n_frames),
                    missing={ax: side for ax, side in groups},
                ),
                stacklevel=4,
            )
            continue
        for msg in dict.fromkeys(m for m, _, _ in recs):
            warnings.warn(cat(msg), stacklevel=4)


def map_configs(
    func: Callable[[int, Any], Any],
    items,
    *,
    n_jobs: int | None = None,
    client=None,
    progress=None,
    desc: str | None = None,
    resolve: Callable = resolve_config,
) -> list:
    """``[func(k, snapshot_k) for k, item in enumerate(items)]`` on the chosen backend.

    Parameters
    ----------
    func : callable
        ``func(index, snapshot) -> result``; must be picklable (a module-level
        function or a ``functools.partial`` of one) for ``n_jobs`` or ``client``.
    items : Snapshot, Dataset or iterable
        Snapshots, or zero-argument picklable callables returning one (called
        in the worker).
    n_jobs : int or None
        ``None`` or 1: in this process. ``k > 1``: ``k`` local processes;
        ``-1``: one per CPU. The processes are forked when this process runs
        a single thread (fast: nothing is re-imported) and spawned otherwise
        (forking a multi-threaded process can deadlock).
    client : dask.distributed.Client, optional
        Run on this Dask cluster instead (``n_jobs`` is then ignored).
    progress : bool or None
        Progress bar (see :func:`contactnet._progress.progress_bar`).
    resolve : callable
        Turns an item into what ``func`` takes, inside the worker (default
        :func:`resolve_config`; a pair of snapshots for ``force_response``).
        Module-level, so that it pickles.

    Returns
    -------
    list
        The results in configuration order, identical for every backend.

    Notes
    -----
    The runner of every ensemble analysis of the package, public for users'
    own per-frame statistics (docs/dask.md). Warnings raised inside the
    workers are collected and issued once here.

    Examples
    --------
    >>> import contactnet as cn
    >>> def grain_contacts(index, snap):
    ...     return int(snap.network_mask().sum())
    >>> counts = cn.map_configs(grain_contacts, cn.datasets.load("lattice-2d"))
    >>> len(counts), all(c > 0 for c in counts)
    (3, True)
    """
    outcomes = _map_outcomes(
        func, items, n_jobs=n_jobs, client=client, progress=progress, desc=desc, resolve=resolve
    )
    _reissue([n for _, notes in outcomes for n in notes], desc, len(outcomes))
    return [out for out, _ in outcomes]


def _map_outcomes(func, items, *, n_jobs, client, progress, desc, resolve) -> list:
    """:func:`map_configs` before its warnings are issued: ``[(result, warning records), ...]``."""
    items = iter_configs(items)
    total = len(items) if hasattr(items, "__len__") else None
    if client is not None:
        seq = list(items)
        futures = client.map(
            _call, [func] * len(seq), list(range(len(seq))), seq, resolve=resolve, pure=False
        )
        try:
            from dask.distributed import as_completed

            for _ in _bar(
                as_completed(futures), progress, total=len(seq), desc=desc, unit="config"
            ):
                pass
        except ImportError:  # pragma: no cover - dask is installed with distributed
            pass
        return client.gather(futures)
    if n_jobs == -1:
        n_jobs = os.cpu_count() or 1
    if n_jobs is None or int(n_jobs) <= 1:
        out = []
        for k, item in enumerate(_bar(items, progress, total=total, desc=desc, unit="config")):
            out.append(_call(func, k, item, resolve))
        return out
    import multiprocessing as mp
    import threading
    from concurrent.futures import ProcessPoolExecutor

    seq = list(items)
    method = (
        "fork"
        if ("fork" in mp.get_all_start_methods() and threading.active_count() == 1)
        else "spawn"
    )
    with ProcessPoolExecutor(max_workers=int(n_jobs), mp_context=mp.get_context(method)) as ex:
        futs = [ex.submit(_call, func, k, item, resolve) for k, item in enumerate(seq)]
        for _ in _bar(_as_done(futs), progress, total=len(futs), desc=desc, unit="config"):
            pass
        return [f.result() for f in futs]


def _as_done(futs):
    from concurrent.futures import as_completed

    return as_completed(futs)


def run_ensemble(
    func: Callable[[int, Any], Any],
    data,
    reduce: Callable[[list], Any],
    *,
    who: str,
    n_jobs=None,
    client=None,
    progress=None,
    resolve: Callable = resolve_config,
    on_empty: Callable[[list], Any] | None = None,
):
    """The one ensemble runner: ``reduce([func(k, config_k) ...])``, map on the chosen backend.

    Every ensemble analysis is written as a per-frame function ``func(index,
    snapshot) -> small arrays`` (picklable: module-level, or a
    ``functools.partial`` of one) and a ``reduce`` over those results in
    configuration order, run here in this process. ``n_jobs``, ``client``
    and ``progress`` are checked through :mod:`contactnet._args` (the error
    names ``who``) and passed to :func:`map_configs`; since randomness comes
    from ``SeedSequence([seed, index])`` inside ``func``, serial, ``n_jobs``
    and Dask runs give identical numbers.

    A frame for which ``func`` returns :func:`skip` is left out of ``reduce``;
    the skipped frames are named in one
    :class:`~contactnet.errors.SkippedFramesWarning` (the first few frame
    numbers, each reason, and how many frames remain). When every frame is
    skipped, ``on_empty(skips)`` gives the result (it may raise), and
    without it a :class:`~contactnet.errors.DataError` names the reasons.

    Raises
    ------
    ParameterError
        ``data`` holds no configuration.
    DataError
        Every frame was skipped and there is no ``on_empty``.
    """
    from .._args import bad, check_client, check_n_jobs, check_progress

    n_jobs = check_n_jobs(n_jobs, who)
    client = check_client(client, who)
    progress = check_progress(progress, who)
    results = map_configs(
        func, data, n_jobs=n_jobs, client=client, progress=progress, desc=who, resolve=resolve
    )
    if not results:
        raise bad("data", who, "one configuration or more", [])
    skips = [res for res in results if isinstance(res, Skip)]
    if not skips:
        return reduce(results)
    kept = [res for res in results if not isinstance(res, Skip)]
    if not kept:
        if on_empty is None:
            raise DataError(f"{who} has no frame to use: {_skip_text(skips)}.")
        out = on_empty(skips)
    else:
        out = reduce(kept)
    warnings.warn(
        SkippedFramesWarning(
            f"{who} left {len(skips)} of {len(results)} frames out of its estimates: {_skip_text(skips)}; "
            f"{len(kept)} frame{'' if len(kept) == 1 else 's'} remain{'s' if len(kept) == 1 else ''}."
        ),
        stacklevel=3,
    )
    return out


def _skip_text(skips: list) -> str:
    """``"no contacts (frames 0, 7), all fn = 0 (frame 3)"``."""
    by: dict = {}
    for s in skips:
        by.setdefault(s.reason, []).append(s.frame)
    return ", ".join(
        f"{reason} (frame{'s' if len(fr) > 1 else ''} {frame_list(fr)})"
        for reason, fr in by.items()
    )
