"""Map a per-configuration function over an ensemble: in-process, local processes or Dask.

The one piece of map/reduce machinery of the analyses (docs/index.md):
a per-configuration function ``func(index, snapshot)`` and a reduction over
its results in configuration order. Configurations given as zero-argument
callables are called inside the worker, so they are generated there and
never shipped. Any randomness must be derived from ``index`` (e.g.
``numpy.random.SeedSequence([seed, index])``) so that every backend gives the
same numbers.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from typing import Any

from .._progress import progress_bar

__all__ = ["iter_configs", "map_configs", "resolve_config", "run_ensemble"]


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
        raise TypeError(f"An ensemble item must be a Snapshot or a callable returning one. Got {type(snap).__name__} instead.")
    return snap


def _bar(iterable, progress, **kw):
    """A progress bar only when one would show: a disabled tqdm still starts its
    monitor thread, which would stop :func:`map_configs` from forking."""
    import sys

    from .._progress import _in_notebook

    show = progress if progress is not None else (
        _in_notebook() or (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()))
    return progress_bar(iterable, progress=True, **kw) if show else iterable


def _call(func, index, item, resolve=resolve_config):
    return func(index, resolve(item))


def map_configs(func: Callable[[int, Any], Any], items, *, n_jobs: int | None = None, client=None,
                progress=None, desc: str | None = None, resolve: Callable = resolve_config) -> list:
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
    """
    items = iter_configs(items)
    total = len(items) if hasattr(items, "__len__") else None
    if client is not None:
        seq = list(items)
        futures = client.map(_call, [func] * len(seq), list(range(len(seq))), seq, resolve=resolve, pure=False)
        try:
            from dask.distributed import as_completed

            for _ in _bar(as_completed(futures), progress, total=len(seq), desc=desc, unit="config"):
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
    method = "fork" if ("fork" in mp.get_all_start_methods() and threading.active_count() == 1) else "spawn"
    with ProcessPoolExecutor(max_workers=int(n_jobs), mp_context=mp.get_context(method)) as ex:
        futs = [ex.submit(_call, func, k, item, resolve) for k, item in enumerate(seq)]
        for _ in _bar(_as_done(futs), progress, total=len(futs), desc=desc, unit="config"):
            pass
        return [f.result() for f in futs]


def _as_done(futs):
    from concurrent.futures import as_completed

    return as_completed(futs)


def run_ensemble(func: Callable[[int, Any], Any], data, reduce: Callable[[list], Any], *, who: str,
                 n_jobs=None, client=None, progress=None, resolve: Callable = resolve_config):
    """The one ensemble runner: ``reduce([func(k, config_k) ...])``, map on the chosen backend.

    Every ensemble analysis is written as a per-frame function ``func(index,
    snapshot) -> small arrays`` (picklable: module-level, or a
    ``functools.partial`` of one) and a ``reduce`` over those results in
    configuration order, run here in this process. ``n_jobs``, ``client``
    and ``progress`` are checked through :mod:`contactnet._args` (the error
    names ``who``) and passed to :func:`map_configs`; since randomness comes
    from ``SeedSequence([seed, index])`` inside ``func``, serial, ``n_jobs``
    and Dask runs give identical numbers.

    Raises
    ------
    ParameterError
        ``data`` holds no configuration.
    """
    from .._args import bad, check_client, check_n_jobs, check_progress

    n_jobs = check_n_jobs(n_jobs, who)
    client = check_client(client, who)
    progress = check_progress(progress, who)
    results = map_configs(func, data, n_jobs=n_jobs, client=client, progress=progress, desc=who, resolve=resolve)
    if not results:
        raise bad("data", who, "one configuration or more", [])
    return reduce(results)
