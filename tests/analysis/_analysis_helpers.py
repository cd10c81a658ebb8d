"""Shared test inputs of the analysis tests (imported through sys.path, as tests/graph's helpers)."""

import numpy as np

import contactnet as cn
from contactnet import Snapshot


def jittered_lattice(seed=0):
    """The bundled 2-D lattice with grains jittered and exponential forces (walls kept)."""
    base = cn.datasets.load("lattice-2d")[0]
    rng = np.random.default_rng(seed)
    p = base.particles.copy()
    g = ~p["wall"].to_numpy()
    p.loc[g, "x"] += rng.normal(scale=0.04, size=g.sum())
    p.loc[g, "y"] += rng.normal(scale=0.04, size=g.sum())
    c = base.contacts[["i", "j"]].copy()
    c["fn"] = rng.exponential(size=len(c))
    return Snapshot.from_pandas(p, c, base.box)


def dask_client():
    """A client of two single-threaded local worker processes (tests/dask_helpers.py)."""
    from dask_helpers import local_dask

    return local_dask(processes=True)
