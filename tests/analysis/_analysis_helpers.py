"""Shared test inputs of the analysis tests (imported through sys.path, as tests/graph's helpers)."""

import contextlib
import warnings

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


@contextlib.contextmanager
def dask_client():
    """A two-worker local Dask cluster, its known-benign start-up noise silenced."""
    import dask
    import dask.distributed as distributed

    with warnings.catch_warnings():
        # Port in use -> random port, and the event loop's resource warnings at shutdown.
        warnings.filterwarnings("ignore", category=UserWarning, module="distributed")
        warnings.filterwarnings("ignore", category=ResourceWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        with (
            # started the way docs/dask.md recommends (no nanny MALLOC_TRIM_THRESHOLD_)
            dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}),
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client
