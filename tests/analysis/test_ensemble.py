"""map_configs: serial, local processes and a Dask cluster give identical numbers."""

import functools
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "graph"))
sys.path.insert(0, str(pathlib.Path(__file__).parent))
from _analysis_helpers import dask_client
from _cn_graph_helpers import rgg_snapshot

from contactnet.analysis._ensemble import map_configs
from contactnet.analysis._percolation import percolation


def _n_contacts(index, snap):
    return index, snap.n_contacts, snap.frame


def test_map_configs_serial_order_and_callables():
    items = [functools.partial(rgg_snapshot, 30 + k, seed=k, frame=k) for k in range(4)]
    out = map_configs(_n_contacts, items)
    assert [o[0] for o in out] == [0, 1, 2, 3]
    assert [o[1] for o in out] == [rgg_snapshot(30 + k, seed=k).n_contacts for k in range(4)]
    assert map_configs(_n_contacts, items[0]) == [out[0]]  # a single callable is one configuration
    with pytest.raises(TypeError, match="Snapshot"):
        map_configs(_n_contacts, [lambda: 3])


def test_serial_processes_and_dask_identical():
    pytest.importorskip("dask.distributed")
    items = [functools.partial(rgg_snapshot, 120, seed=10 + k, frame=k) for k in range(4)]
    r = np.linspace(0, 1, 11)
    serial = percolation(items, r=r, seed=9)
    procs = percolation(items, r=r, seed=9, n_jobs=2)
    assert procs.per_config.equals(serial.per_config)
    assert np.array_equal(procs.thresholds, serial.thresholds)
    with dask_client() as client:
        on_dask = percolation(items, r=r, seed=9, client=client)
    assert on_dask.per_config.equals(serial.per_config)
    assert on_dask.to_frame().equals(serial.to_frame())
