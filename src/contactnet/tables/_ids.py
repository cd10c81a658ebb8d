"""Row lookup of particle ids, shared by the tables and the readers."""

from __future__ import annotations

import numpy as np

__all__ = ["IdLookup", "id_rows"]


class IdLookup:
    """Rows of particle ids in a table, built once and queried many times.

    Parameters
    ----------
    ids : array_like of int
        Particle ids, unique; in any order unless ``ids_sorted``.
    ids_sorted : bool
        ``ids`` is ascending (skips a sort on the sparse path).

    Notes
    -----
    Engine ids are usually a dense 1..N: a lookup table is then O(n) and
    avoids the cache misses of a binary search (about 4x faster for 10^5
    contacts); sparse ids fall back to a binary search.
    """

    def __init__(self, ids, *, ids_sorted: bool = False):
        ids = np.asarray(ids, dtype=np.int64)
        self.n = n = len(ids)
        self._table = self._sorted = self._order = None
        if n == 0:
            return
        lo, hi = int(ids.min()), int(ids.max())
        if lo >= 0 and hi < 4 * n + 1024:
            self._table = np.full(hi + 1, -1, dtype=np.int64)
            self._table[ids] = np.arange(n)
        else:
            self._order = None if ids_sorted else np.argsort(ids, kind="stable")
            self._sorted = ids if self._order is None else ids[self._order]

    def rows(self, query) -> np.ndarray:
        """Row of each ``query`` id, -1 where the id is absent."""
        query = np.asarray(query, dtype=np.int64)
        out = np.full(len(query), -1, dtype=np.int64)
        if self.n == 0 or len(query) == 0:
            return out
        if self._table is not None:
            ok = (query >= 0) & (query < len(self._table))
            out[ok] = self._table[query[ok]]
            return out
        assert self._sorted is not None  # n > 0 without a lookup table: the sparse path
        pos = np.searchsorted(self._sorted, query).clip(0, self.n - 1)
        found = self._sorted[pos] == query
        out[found] = pos[found] if self._order is None else self._order[pos[found]]
        return out

    def __call__(self, *queries) -> tuple[np.ndarray, ...]:
        """:meth:`rows` of each query."""
        return tuple(self.rows(q) for q in queries)


def id_rows(ids, query, *, ids_sorted: bool = False) -> np.ndarray:
    """Row of each ``query`` id in ``ids``, -1 where absent (see :class:`IdLookup`)."""
    return IdLookup(ids, ids_sorted=ids_sorted).rows(query)
