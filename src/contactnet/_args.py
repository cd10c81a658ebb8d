"""The package's argument vocabulary, checked in one place.

Every public function that takes one of these arguments checks it here, so
the rule and the error text are the same everywhere:

``r``
    Linearity, a triplet's ``r_t = n(a->b) . n(b->c)`` threshold; finite and
    in ``[0, 1]`` (``r = 0`` keeps every triplet with ``r_t >= 0``). Only a
    network that keeps non-positive triplets (``keep_nonpositive=True``, the
    maximal-linearity path) accepts ``[-1, 1]``.
``seeds``
    ``"random"``, ``"strong"``, ``"walls"``, contact rows (integers), a
    boolean mask over the contacts, or a ``(k, 2)`` array of particle-id
    pairs. Floats are refused (they would be truncated to rows).
``seed``
    The random seed: an int >= 0, a ``numpy.random.SeedSequence`` or a
    ``numpy.random.Generator``.
``seed_fraction``
    Fraction of contacts drawn as random seeds, in ``(0, 1]``.
``axis``
    ``"x"``, ``"y"``, ``"z"`` or ``0 .. dim - 1``; ``None`` where "any
    non-periodic axis" is meant.
``progress``
    ``None`` (a bar when on a terminal or in a notebook), ``True`` or ``False``.
``n_jobs``
    ``None`` or 1 (this process), an int > 1 (local processes), -1 (one per CPU).
``n_threads``
    Threads sharing the seeds of one configuration: ``None`` or 1 (one
    thread), an int > 1, -1 (one per CPU). The numbers do not depend on it.
``client``
    ``None`` or a ``dask.distributed.Client``.

Errors are :class:`~contactnet.errors.ParameterError` (a ``ValueError``) or
``TypeError``, with the message *"The 'r' parameter of percolation must be in
[0, 1]. Got 1.5 instead."*
"""

from __future__ import annotations

import numbers

import numpy as np

from .errors import ParameterError

__all__ = [
    "AXES",
    "axis_index",
    "bad",
    "check_client",
    "check_count",
    "check_fraction",
    "check_n_jobs",
    "check_n_threads",
    "check_progress",
    "check_r",
    "check_r_grid",
    "check_seed",
    "check_seeds",
]

AXES = "xyz"
SEED_CHOICES = ("random", "strong", "walls")


def _show(value) -> str:
    if isinstance(value, np.ndarray):
        flat = value.ravel()
        head = ", ".join(repr(v.item()) for v in flat[:5])
        return f"array([{head}{', ...' if flat.size > 5 else ''}], dtype={value.dtype})"
    return repr(value)


def bad(name: str, who: str, expected: str, got, *, cls=ParameterError) -> Exception:
    """The package's one argument-error message, as an exception to raise.

    >>> bad("r", "percolation", "in [0, 1]", 1.5)
    ParameterError("The 'r' parameter of percolation must be in [0, 1]. Got 1.5 instead.")
    """
    return cls(f"The {name!r} parameter of {who} must be {expected}. Got {_show(got)} instead.")


def check_r(r, who: str, *, negative: bool = False) -> float:
    """One linearity as a float, in ``[0, 1]`` (``[-1, 1]`` with ``negative``)."""
    rng = "[-1, 1]" if negative else "[0, 1]"
    if isinstance(r, bool) or not isinstance(r, numbers.Real):
        raise bad("r", who, f"a number in {rng}", r, cls=TypeError)
    v = float(r)
    if not (np.isfinite(v) and (-1.0 if negative else 0.0) <= v <= 1.0):
        raise bad("r", who, f"in {rng}", r)
    return v


def check_r_grid(r, who: str, *, default=None, negative: bool = False) -> np.ndarray:
    """Linearities as a sorted, unique, non-empty float64 array, each as :func:`check_r`.

    ``None`` gives ``default`` (an array), when one is given.
    """
    if r is None and default is not None:
        r = default
    rng = "[-1, 1]" if negative else "[0, 1]"
    try:
        arr = np.asarray(r, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise bad("r", who, f"numbers in {rng}", r, cls=TypeError) from None
    if arr.size == 0:
        raise bad("r", who, f"a non-empty array of numbers in {rng}", r)
    lo = -1.0 if negative else 0.0
    if not (np.all(np.isfinite(arr)) and arr.min() >= lo and arr.max() <= 1.0):
        raise bad("r", who, f"finite values in {rng}", r)
    return np.unique(arr)


def check_fraction(value, who: str, name: str = "seed_fraction") -> float:
    """A fraction in ``(0, 1]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 < float(value) <= 1:
        raise bad(name, who, "in (0, 1]", value)
    return float(value)


def check_count(value, who: str, name: str) -> int:
    """A count (of shuffles, bootstrap replicates, ...): an int >= 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < 0:
        raise bad(name, who, "an int >= 0", value)
    return int(value)


def check_seed(seed, who: str):
    """A random seed: int >= 0, SeedSequence or Generator (returned as given)."""
    if isinstance(seed, np.random.Generator | np.random.SeedSequence):
        return seed
    expected = "an int >= 0, a numpy SeedSequence or a numpy Generator"
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise bad("seed", who, expected, seed, cls=TypeError)
    if int(seed) < 0:
        raise bad("seed", who, expected, seed)
    return int(seed)


def check_seeds(seeds, who: str):
    """``seeds`` as one of :data:`SEED_CHOICES` or an int64 / bool array.

    Integer arrays are contact rows (1-D) or particle-id pairs (shape
    ``(k, 2)``); a bool array is a mask over the contacts. Floats, and
    strings other than the choices, are refused.
    """
    if isinstance(seeds, str):
        if seeds not in SEED_CHOICES:
            raise bad(
                "seeds",
                who,
                "'random', 'strong', 'walls', contact rows, a boolean mask or (i, j) pairs",
                seeds,
            )
        return seeds
    arr = np.asarray(seeds)
    if arr.dtype == bool:
        if arr.ndim != 1:
            raise bad("seeds", who, "a 1-D boolean mask over the contacts", arr)
        return arr
    if arr.size == 0:
        return np.zeros(0, np.int64)
    if not np.issubdtype(arr.dtype, np.integer):
        raise bad(
            "seeds",
            who,
            "'random', 'strong', 'walls', integer contact rows, a boolean mask or integer "
            "(i, j) pairs",
            arr,
            cls=TypeError,
        )
    if arr.ndim > 2 or (arr.ndim == 2 and arr.shape[1] != 2):
        raise bad(
            "seeds",
            who,
            "1-D contact rows or a (k, 2) array of particle-id pairs",
            f"an array of shape {arr.shape}",
        )
    return arr.astype(np.int64)


def axis_index(axis, dim: int, who: str) -> int:
    """The axis as 0 .. dim - 1 (from ``"x"``, ``"y"``, ``"z"`` or an int)."""
    names = list(AXES[:dim])
    expected = f"one of {names} or 0..{dim - 1}"
    if isinstance(axis, str):
        if axis not in names:
            raise bad("axis", who, expected, axis)
        return AXES.index(axis)
    if isinstance(axis, bool) or not isinstance(axis, numbers.Integral):
        raise bad("axis", who, expected, axis, cls=TypeError)
    if not 0 <= int(axis) < dim:
        raise bad("axis", who, expected, axis)
    return int(axis)


def check_progress(progress, who: str):
    """``None``, ``True`` or ``False``."""
    if progress is not None and not isinstance(progress, bool | np.bool_):
        raise bad("progress", who, "None, True or False", progress, cls=TypeError)
    return None if progress is None else bool(progress)


def check_n_jobs(n_jobs, who: str) -> int:
    """Worker processes: ``None``/1 -> 1, ``-1`` -> one per CPU, else an int >= 1."""
    import os

    if n_jobs is None:
        return 1
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, numbers.Integral):
        raise bad("n_jobs", who, "None, -1 or an int >= 1", n_jobs, cls=TypeError)
    if int(n_jobs) == -1:
        return os.cpu_count() or 1
    if int(n_jobs) < 1:
        raise bad("n_jobs", who, "None, -1 or an int >= 1", n_jobs)
    return int(n_jobs)


def check_n_threads(n_threads, who: str) -> int:
    """Threads over the seeds of one configuration: ``None``/1 -> 1, ``-1`` -> one per CPU, else an int >= 1."""
    import os

    expected = "None, -1 or an int >= 1"
    if n_threads is None:
        return 1
    if isinstance(n_threads, bool) or not isinstance(n_threads, numbers.Integral):
        raise bad("n_threads", who, expected, n_threads, cls=TypeError)
    if int(n_threads) == -1:
        return os.cpu_count() or 1
    if int(n_threads) < 1:
        raise bad("n_threads", who, expected, n_threads)
    return int(n_threads)


def check_client(client, who: str):
    """``None`` or an object with Dask's ``map``/``gather`` (a ``dask.distributed.Client``)."""
    if client is not None and not (hasattr(client, "map") and hasattr(client, "gather")):
        raise bad("client", who, "None or a dask.distributed.Client", client, cls=TypeError)
    return client
