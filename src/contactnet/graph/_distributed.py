"""One configuration's seeds as Dask tasks (``LinearityNetwork.accumulate(..., client=)``).

For a configuration too large for one machine's cores: the prepared
:class:`~contactnet.graph._sweep.Sweep` (level graph, positions, forces,
walls, the shared giant reach) is scattered to every worker once, and the
seeds are cut into contiguous chunks, one task each. A task runs
:func:`~contactnet.graph._sweep.seed_block` over its chunk with its own
:class:`~contactnet.graph._sweep.UnionLevels` and returns the chunk's
per-seed arrays and union levels.

For the sums, each chunk is folded by a small task that takes the sums so
far and the chunk (a chain in seed order), so the running float sums are
added in exactly the serial order and the per-seed arrays never travel to
the client: it receives only the final sums and union, O(contacts + K).
The union levels are maxima, merged in any order. Every task is a pure
function of its inputs, so a task Dask reruns (a lost worker) gives the
same result.
"""

from __future__ import annotations

import copy
import itertools
import os
import warnings

import numpy as np

from ._sweep import (
    BLOCKS_PER_THREAD,
    MIN_BLOCK,
    SumsAccumulator,
    UnionLevels,
    default_block,
    map_blocks,
)

__all__ = ["check_worker_malloc", "dask_accumulate", "dask_blocks"]

#: The glibc variable Dask's nanny sets in every worker it spawns (``65536`` by default).
TRIM_VARIABLE = "MALLOC_TRIM_THRESHOLD_"
#: The Dask setting that removes it: ``None`` unsets the variable in the spawned workers.
TRIM_CONFIG = "distributed.nanny.pre-spawn-environ." + TRIM_VARIABLE
#: Schedulers whose workers were checked already (one warning per cluster and process).
_checked: set[str] = set()


def _trim_threshold() -> str | None:
    return os.environ.get(TRIM_VARIABLE)


def check_worker_malloc(client) -> None:
    """Warn once per cluster when its workers run with ``MALLOC_TRIM_THRESHOLD_`` set.

    Dask's nanny sets that glibc variable (to 64 KiB) in every worker it starts, so
    that freed memory goes back to the system at once. Setting it also fixes glibc's
    mmap threshold at 128 KiB, so every larger NumPy array of an analysis is mapped
    and its pages faulted in anew: on the 2-D RGGs of ``benchmarks/bench_dask.py`` a
    worker then spends ~6x the system time and ~25 % more CPU in all than the same
    work in a plain process (docs/dask.md, "Worker memory setting"). Nothing is
    changed in the user's workers; the warning says how to start them without it.

    Every ensemble analysis and ``LinearityNetwork.accumulate(..., client=)``
    call this before their first task; a user may call it on a new client too.

    Parameters
    ----------
    client : dask.distributed.Client
        The client of the cluster; asked once per scheduler address and process.

    Warns
    -----
    ContactnetWarning
        The workers have ``MALLOC_TRIM_THRESHOLD_`` in their environment.
    """
    try:
        address = client.scheduler.address
        if address in _checked:
            return
        answers = client.run(_trim_threshold)
        values = sorted({v for v in answers.values() if v is not None})
    except Exception:  # a client that cannot answer (closed, asynchronous): no advice
        return
    if not answers:  # no worker yet: ask again next time
        return
    _checked.add(address)
    if values:
        from ..errors import ContactnetWarning

        warnings.warn(
            f"The Dask workers of {address} run with {TRIM_VARIABLE}={'/'.join(values)} "
            "(Dask's nanny sets it by default), which makes contactnet's analyses cost about "
            "a quarter more CPU there: large arrays are mapped and unmapped anew each time. "
            f"Start the workers without it: dask.config.set({{{TRIM_CONFIG!r}: None}}) "
            "around the creation of a LocalCluster, or that key set to null in a Dask "
            "config file the workers read (~/.config/dask/); docs/dask.md, 'Worker memory "
            "setting'.",
            ContactnetWarning,
            stacklevel=_caller_level(),
        )


def _caller_level() -> int:
    """The ``stacklevel`` of the first frame outside contactnet: the user's call, however
    deep the analysis that checked the workers."""
    import sys
    import types

    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    frame: types.FrameType | None = sys._getframe(1)  # the frame that calls warnings.warn
    level = 1
    while frame is not None and frame.f_code.co_filename.startswith(package + os.sep):
        frame, level = frame.f_back, level + 1
    return level


#: The per-seed arrays SumsAccumulator.add reads (what a chunk of an accumulation ships).
FOLD_KEYS = ("is_cluster", "span", "size", "fn_sum", "rg")


def chunk_starts(client, n_seeds: int) -> list[int]:
    """Starts of the contiguous seed chunks: ``BLOCKS_PER_THREAD`` per worker thread of the cluster."""
    threads = sum(client.nthreads().values()) or 1
    size = max(MIN_BLOCK, -(-n_seeds // (BLOCKS_PER_THREAD * threads)))
    return list(range(0, n_seeds, size)) + [n_seeds]


def chunk_task(sw, seeds, block, n_threads, n_contacts, n_particles, keys):
    """One chunk in a worker: its blocks (:func:`map_blocks`), ``keys`` of their arrays
    concatenated in seed order, and the chunk's union levels."""
    union = UnionLevels(n_contacts, n_particles)
    parts: list = []
    map_blocks(
        sw, seeds, default_block(seeds.size, n_threads, block), n_threads, union, parts.append
    )
    arrays = (
        {k: np.concatenate([p[k] for p in parts]) for k in (keys or parts[0])} if parts else None
    )
    return arrays, union.contact, union.particle


def fold_task(state, chunk, start: SumsAccumulator):
    """The ``(sums, union)`` after one more chunk; ``state`` None before the first (sums from
    ``start``, the client's empty accumulator). A new state: Dask may still hold the old one."""
    arrays, contact, particle = chunk
    if state is None:
        acc, union = copy.deepcopy(start), UnionLevels(contact.size, particle.size)
    else:
        acc, union = copy.deepcopy(state)
    if arrays is not None:
        acc.add(arrays)
    np.maximum(union.contact, contact, out=union.contact)
    np.maximum(union.particle, particle, out=union.particle)
    return acc, union


def _submit_chunks(client, sw, seed_q, union, block, n_threads, keys) -> list:
    sw_future = client.scatter(sw, broadcast=True, hash=False)
    starts = chunk_starts(client, seed_q.size)
    return [
        client.submit(
            chunk_task,
            sw_future,
            seed_q[a:b],
            block,
            n_threads,
            union.contact.size,
            union.particle.size,
            keys,
            pure=False,
        )
        for a, b in itertools.pairwise(starts)
    ]


def dask_accumulate(
    client,
    sw,
    seed_q: np.ndarray,
    acc: SumsAccumulator,
    union: UnionLevels,
    *,
    block=None,
    n_threads: int = 1,
) -> None:
    """Fold every seed of ``seed_q`` into ``acc`` and ``union`` (both updated in place) on ``client``'s
    workers, chunk by chunk in seed order (:func:`fold_task`); ``block`` seeds per kernel call and
    ``n_threads`` threads inside each task (:func:`map_blocks`)."""
    if seed_q.size == 0:
        return
    check_worker_malloc(client)
    chunks = _submit_chunks(client, sw, seed_q, union, block, n_threads, FOLD_KEYS)
    state = None
    for fut in chunks:
        state = client.submit(fold_task, state, fut, acc, pure=False)
    del chunks, fut  # each chunk's arrays are released once folded
    final_acc, final_union = client.gather(state)
    acc.sums.update(final_acc.sums)
    union.merge(final_union)


def dask_blocks(client, sw, seed_q: np.ndarray, union: UnionLevels, *, n_threads: int = 1) -> list:
    """Every seed's arrays of :func:`~contactnet.graph._sweep.seed_block`, one dict per chunk in seed
    order, computed on ``client``'s workers; the chunks' union levels are merged into ``union``."""
    check_worker_malloc(client)
    futures = _submit_chunks(client, sw, seed_q, union, None, n_threads, None)
    out = []
    for arrays, contact, particle in client.gather(futures):
        out.append(arrays)
        np.maximum(union.contact, contact, out=union.contact)
        np.maximum(union.particle, particle, out=union.particle)
    return out
