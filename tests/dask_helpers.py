"""One local Dask cluster for the tests (imported through sys.path; tests/conftest.py puts
this directory there)."""

import contextlib
import warnings

import pytest


@contextlib.contextmanager
def local_dask(processes: bool, **kwargs):
    """A client of two single-threaded local workers, its known-benign start-up noise
    silenced. Worker processes are started the way docs/dask.md recommends, without the
    nanny's MALLOC_TRIM_THRESHOLD_ (contactnet warns about it otherwise, which the suite's
    ``filterwarnings = error`` would turn into a failure)."""
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("dask.distributed")
    with warnings.catch_warnings():
        # Port in use -> random port, and the event loop's resource warnings at shutdown.
        warnings.filterwarnings("ignore", category=UserWarning, module="distributed")
        warnings.filterwarnings("ignore", category=ResourceWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        with (
            dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}),
            distributed.LocalCluster(
                n_workers=2,
                threads_per_worker=1,
                processes=processes,
                dashboard_address=None,
                **kwargs,
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client
