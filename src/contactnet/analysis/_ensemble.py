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

Data on disk is never shipped (docs/dask.md): for local processes or Dask a
disk-backed :class:`~contactnet.Dataset`, a dataset directory, dump files
(:class:`DumpFiles`, or a list of paths) become small picklable descriptors
(a path, a frame id or a frame's position in a file, the reader options)
that the worker resolves by reading that frame itself. In-memory snapshots
go to Dask once, with ``client.scatter``, not inside the task graph.
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from .._messages import frame_list, no_walls_message
from .._progress import progress_bar
from ..errors import ContactnetWarning, DataError, NoWallsWarning, SkippedFramesWarning

__all__ = [
    "DumpFiles",
    "Skip",
    "frame_list",
    "iter_configs",
    "lazy_configs",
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


def _is_path(x) -> bool:
    return isinstance(x, str | os.PathLike)


def iter_configs(data) -> Iterable:
    """The configurations of ``data``.

    ``data`` is a Snapshot, a Dataset, a :class:`DumpFiles`, a path (a
    contactnet dataset directory, opened lazily, or a dump file), a list of
    paths (dump files or dataset directories, read one after the other), or
    an iterable of Snapshots or of zero-argument callables returning one.
    """
    from ..tables import Snapshot

    if isinstance(data, Snapshot) or (callable(data) and not hasattr(data, "__iter__")):
        return [data]
    if _is_path(data):
        if os.path.isdir(data):  # a dataset directory: a lazy Dataset, indexable
            from ..tables import open_dataset

            return open_dataset(data)
        data = [data]
    if isinstance(data, list | tuple) and data and all(_is_path(x) for x in data):
        return DumpFiles(data)
    if hasattr(data, "__iter__"):
        return data
    raise TypeError(
        "The 'data' parameter must be a Snapshot, a Dataset, a path, a list of paths or an iterable "
        f"of Snapshots or of callables returning one. Got {type(data).__name__} instead."
    )


class DumpFiles:
    """Engine output files as an ensemble, each frame read where it is analysed.

    The configurations are the frames of ``iter_read(path, **options)`` for
    each path in turn, in order, numbered from 0 across the files. Passed to
    an analysis run with ``n_jobs`` or a Dask ``client``, only the paths, the
    options and each frame's position in its file travel to the workers;
    each worker reads its own frames (docs/dask.md). A contactnet dataset
    directory among the paths (with no options) is opened there, not copied.

    Parameters
    ----------
    paths : str, path-like or list of them
        Contact dumps (LAMMPS/LIGGGHTS ``dump local``, YADE exports), glob
        patterns of a ``dump.*`` series (one source), or dataset directories.
        Workers must see them at the same paths (a shared file system).
    **options
        Reader options of :func:`contactnet.read` (``format``, ``particles``,
        ``input_script``, ``walls``, ...), the same for every path.

    Notes
    -----
    Every path is read with the same options, independently: a reader's
    ``walls="auto"`` judges motion within one file. To analyse files with
    different options together, write them to one dataset first
    (``contactnet ingest``). For ``n_jobs`` or Dask the workers first count
    each file's frames (one read per file) unless a count was already made
    for this object.

    Examples
    --------
    >>> import contactnet as cn
    >>> files = cn.DumpFiles(cn.datasets.path("lammps-compress-2d"), **cn.datasets.options("lammps-compress-2d"))
    >>> [snap.frame for snap in files]
    [176000, 180000]
    """

    def __init__(self, paths, **options) -> None:
        paths = [paths] if _is_path(paths) else list(paths)
        if not paths or not all(_is_path(p) for p in paths):
            from .._args import bad

            raise bad("paths", "DumpFiles", "a path or a non-empty list of paths", paths)
        self.paths = [os.fspath(p) for p in paths]
        self.options = dict(options)
        self._counts: dict[int, int] = {}

    def __iter__(self) -> Iterator:
        for k in range(len(self.paths)):
            ds = self._dataset(k)
            yield from ds if ds is not None else self._read(k)

    def _read(self, k: int):
        from ..io import iter_read

        return iter_read(self.paths[k], **self.options)

    def _dataset(self, k: int):
        """The lazily opened dataset of path ``k`` when it is a dataset directory read as stored."""
        from ..tables import open_dataset

        if self.options.keys() - {"format"} or not os.path.isdir(self.paths[k]):
            return None
        return open_dataset(self.paths[k])

    def __repr__(self) -> str:
        opts = "".join(f", {k}={v!r}" for k, v in self.options.items())
        return f"DumpFiles({self.paths!r}{opts})"


def _count_frames(path: str, options: dict) -> int:
    """The number of frames of one file (called in a worker: the file is read there)."""
    return sum(1 for _ in DumpFiles(path, **options))


class _Lazy:
    """Base of the descriptors of a frame on disk: a zero-argument callable that reads it."""

    __slots__ = ()


class _DatasetFrame(_Lazy):
    """Frame ``frame`` (its id) of the dataset at ``path``; ``token`` names the run for the cache."""

    __slots__ = ("frame", "path", "token")

    def __init__(self, path: str, frame: int, token: str):
        self.path, self.frame, self.token = path, frame, token

    def __reduce__(self):
        return (_DatasetFrame, (self.path, self.frame, self.token))

    def __call__(self):
        return _open_dataset(self.path, self.token).frame(self.frame)

    def __repr__(self) -> str:
        return f"_DatasetFrame({self.path!r}, frame={self.frame})"


class _DumpFrame(_Lazy):
    """The frame at ``position`` (0-based) of ``iter_read(path, **options)``."""

    __slots__ = ("options", "path", "position", "source", "token")

    def __init__(self, path: str, options: dict, position: int, source: int, token: str):
        self.path, self.options, self.position = path, options, position
        self.source, self.token = source, token

    def __reduce__(self):
        return (_DumpFrame, (self.path, self.options, self.position, self.source, self.token))

    def __call__(self):
        return _dump_frame(self)

    def __repr__(self) -> str:
        return f"_DumpFrame({self.path!r}, position={self.position})"


class _Transformed(_Lazy):
    """``transform(config)`` of a lazy configuration, applied in the worker."""

    __slots__ = ("item", "transform")

    def __init__(self, transform: Callable, item):
        self.transform, self.item = transform, item

    def __reduce__(self):
        return (_Transformed, (self.transform, self.item))

    def __call__(self):
        return self.transform(resolve_config(self.item))


# Readers open in this process, per thread (a Dask worker runs tasks in several
# threads, and an open Parquet file or a dump generator is not for sharing):
# {(token, what, thread id): object}. A run's entries are dropped by
# _release(token) when it ends; an entry of an older run of the same thread is
# dropped when a new one is made, so at most a few are ever open.
_OPEN: dict = {}
_OPEN_LOCK = threading.Lock()


def _cached(token: str, what, make: Callable):
    key = (token, what, threading.get_ident())
    with _OPEN_LOCK:
        hit = _OPEN.get(key)
    if hit is not None:
        return hit
    value = make()
    with _OPEN_LOCK:
        stale = [k for k in _OPEN if k[2] == key[2] and k[0] != token]
        for k in stale:
            _close(_OPEN.pop(k))
        _OPEN[key] = value
    return value


def _close(entry) -> None:
    gen = entry[0] if isinstance(entry, list) else None
    if gen is not None:
        gen.close()


def _release(token: str) -> None:
    """Close the readers of one run (in a worker: ``client.run``; here: after a run)."""
    with _OPEN_LOCK:
        for k in [k for k in _OPEN if k[0] == token]:
            _close(_OPEN.pop(k))


def _open_dataset(path: str, token: str):
    from ..tables import open_dataset

    return _cached(token, ("dataset", path), lambda: open_dataset(path))


def _dump_frame(d: _DumpFrame):
    """Frame ``d.position`` of its file. The reader of the last file is kept open with
    its place: a worker given increasing positions of one file reads it once."""
    state = _cached(d.token, ("dump", d.source), lambda: [None, 0])
    gen, at = state
    if gen is None or at > d.position:
        if gen is not None:
            gen.close()
        gen, at = iter(DumpFiles(d.path, **d.options)), 0
    state[0] = gen
    for snap in gen:
        at += 1
        if at > d.position:
            state[1] = at
            return snap
    state[0], state[1] = None, 0
    raise DataError(
        f"'{d.path}' has fewer frames than when it was counted ({d.position + 1} or more); "
        "was it changed during the run?"
    )


def lazy_configs(data, token: str | None = None, count=None) -> list | None:
    """Picklable descriptors of the configurations of ``data`` when they are on disk, else None.

    Parameters
    ----------
    data
        What :func:`iter_configs` returned: a disk-backed Dataset (its path and
        frame ids), a :class:`DumpFiles` (paths, options, positions), or an
        object whose ``__contactnet_source__()`` gives ``(data, transform)``
        (the configurations of ``data``, each through ``transform``).
    token : str, optional
        Names the run, so that a worker opens each file once for it.
    count : callable, optional
        ``count([(path, options), ...]) -> [n_frames, ...]`` on the run's
        backend, for files whose frames are not yet counted (default: here).

    Returns
    -------
    list or None
        One zero-argument callable per configuration, in order; ``None`` when
        ``data`` is not on disk.
    """
    from ..tables import Dataset

    token = uuid.uuid4().hex if token is None else token
    source = getattr(data, "__contactnet_source__", None)
    if source is not None:
        inner, transform = source()
        lazy = lazy_configs(iter_configs(inner), token, count)
        return None if lazy is None else [_Transformed(transform, d) for d in lazy]
    if isinstance(data, Dataset):
        if data.path is None:
            return None
        path = os.fspath(data.path)
        return [_DatasetFrame(path, int(f), token) for f in data.frames]
    if not isinstance(data, DumpFiles):
        return None
    stores = {k: data._dataset(k) for k in range(len(data.paths))}
    files = [k for k, ds in stores.items() if ds is None and k not in data._counts]
    if files:
        jobs = [(data.paths[k], data.options) for k in files]
        counts = count(jobs) if count is not None else [_count_frames(*j) for j in jobs]
        data._counts.update(zip(files, (int(n) for n in counts)))
    out: list = []
    for k, path in enumerate(data.paths):
        ds = stores[k]
        if ds is not None:
            out += [_DatasetFrame(path, int(f), token) for f in ds.frames]
        else:
            out += [_DumpFrame(path, data.options, q, k, token) for q in range(data._counts[k])]
    return out


def _light(item) -> bool:
    """Whether an ensemble item is cheap to put in a task (a descriptor or a user's callable)."""
    from ..tables import Snapshot

    if isinstance(item, tuple):
        return all(_light(x) for x in item)
    return isinstance(item, _Lazy) or (callable(item) and not isinstance(item, Snapshot))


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
    items : Snapshot, Dataset, DumpFiles, path or iterable
        Snapshots, zero-argument picklable callables returning one (called
        in the worker), a dataset or dump files on disk (see
        :func:`iter_configs`). For ``n_jobs`` or ``client``, frames on disk
        travel as descriptors read by the worker (:func:`lazy_configs`), and
        in-memory snapshots are scattered to Dask once, outside the graph.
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
    if n_jobs == -1:
        n_jobs = os.cpu_count() or 1
    if client is None and (n_jobs is None or int(n_jobs) <= 1):
        total = len(items) if hasattr(items, "__len__") else None
        out = []
        for k, item in enumerate(_bar(items, progress, total=total, desc=desc, unit="config")):
            out.append(_call(func, k, item, resolve))
        return out
    token = uuid.uuid4().hex
    if client is not None:
        try:
            return _on_dask(
                func, items, client, token, progress=progress, desc=desc, resolve=resolve
            )
        finally:
            # close the workers' readers of this run; a failed cleanup (a closed client)
            # must not hide the run's own error
            with contextlib.suppress(Exception):
                client.run(_release, token)
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    method = (
        "fork"
        if ("fork" in mp.get_all_start_methods() and threading.active_count() == 1)
        else "spawn"
    )
    with ProcessPoolExecutor(max_workers=int(n_jobs), mp_context=mp.get_context(method)) as ex:

        def count(jobs):
            return list(ex.map(_count_frames, *zip(*jobs)))

        lazy = lazy_configs(items, token, count)
        seq = list(items) if lazy is None else lazy
        futs = [ex.submit(_call, func, k, item, resolve) for k, item in enumerate(seq)]
        for _ in _bar(_as_done(futs), progress, total=len(futs), desc=desc, unit="config"):
            pass
        return [f.result() for f in futs]


def _on_dask(func, items, client, token, *, progress, desc, resolve) -> list:
    """The Dask map: descriptors of frames on disk in the tasks, in-memory snapshots
    scattered once (never inside the task graph), small results gathered."""
    from ..graph import check_worker_malloc

    check_worker_malloc(client)

    def count(jobs):
        paths, options = zip(*jobs)
        return client.gather(client.map(_count_frames, paths, options, pure=False))

    lazy = lazy_configs(items, token, count)
    seq = list(items) if lazy is None else lazy
    heavy = [k for k, item in enumerate(seq) if not _light(item)]
    if heavy:
        for k, fut in zip(heavy, client.scatter([seq[k] for k in heavy], hash=False)):
            seq[k] = fut
    futures = client.map(
        functools.partial(_call, func, resolve=resolve), list(range(len(seq))), seq, pure=False
    )
    try:
        from dask.distributed import as_completed

        for _ in _bar(as_completed(futures), progress, total=len(seq), desc=desc, unit="config"):
            pass
    except ImportError:  # pragma: no cover - dask is installed with distributed
        pass
    return client.gather(futures)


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
