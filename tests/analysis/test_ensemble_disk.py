"""Ensembles on disk: workers read their own frames (a Parquet dataset, dump files).

Serial, ``n_jobs=2`` and a Dask cluster give the numbers of the same analysis
run on the snapshots read into memory (the way every ensemble ran before),
and no Snapshot is ever pickled in this process: only descriptors travel.
"""

import pathlib
import pickle
import sys

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Snapshot
from contactnet.analysis._ensemble import DumpFiles, iter_configs, lazy_configs, map_configs

sys.path.insert(0, str(pathlib.Path(__file__).parent))

R = np.round(np.linspace(0.3, 0.95, 14), 6)
DATASET = "dem-shear-2d"  # 3 frames with forces, a dataset directory in data_samples
DUMPS = "lammps-compress-2d"  # 2 frames of a LAMMPS dump local + dump custom


def _cluster(protocol=None):
    """Two single-threaded Dask workers in this process (fast to start); ``protocol="tcp"``
    makes every message between client, scheduler and workers go through serialization."""
    from dask_helpers import local_dask

    return local_dask(processes=False, **({} if protocol is None else {"protocol": protocol}))


def _dump_files():
    return DumpFiles(cn.datasets.path(DUMPS), **cn.datasets.options(DUMPS))


def _assert_same(a, b):
    pd.testing.assert_frame_equal(a.per_config, b.per_config)
    pd.testing.assert_frame_equal(a.to_frame(), b.to_frame())
    assert np.array_equal(a.thresholds, b.thresholds)


def _percolation(data, **kw):
    return cn.percolation(data, r=R, seed=5, progress=False, **kw)


def test_dataset_path_serial_and_processes_match_in_memory():
    path = cn.datasets.path(DATASET)
    snaps = list(cn.open(path))  # the old way: snapshots in memory
    reference = _percolation(snaps)
    # the exact thresholds, straight from each frame's network
    direct = np.array([cn.LinearityNetwork(s).threshold() for s in snaps])
    np.testing.assert_array_equal(reference.thresholds, direct)
    _assert_same(_percolation(str(path)), reference)
    _assert_same(_percolation(cn.open(path), n_jobs=2), reference)
    _assert_same(_percolation(path, n_jobs=2), reference)


def test_a_view_of_a_dataset_reads_its_own_frames():
    ds = cn.open(cn.datasets.path("dem-isotropic-2d"))
    view = ds.take([5, 1, 6])
    reference = _percolation([ds[5], ds[1], ds[6]])
    _assert_same(_percolation(view, n_jobs=2), reference)
    assert [d.frame for d in lazy_configs(view)] == ds.frames[[5, 1, 6]].tolist()


def test_dump_files_serial_and_processes_match_in_memory():
    opts = cn.datasets.options(DUMPS)
    path = cn.datasets.path(DUMPS)
    # the same file twice: configurations 2 and 3 are seeded as 2 and 3, not as 0 and 1
    snaps = list(cn.read(path, **opts)) * 2
    reference = _percolation(snaps)
    pc = reference.per_config
    assert pc["config"].max() == 3
    seeded = ["n_seeds", "sum_s", "sum_rg"]  # random seeds: index 2 is not index 0
    first = pc[pc["config"] == 0][seeded].to_numpy()
    third = pc[pc["config"] == 2][seeded].to_numpy()
    assert not np.array_equal(first, third)
    files = DumpFiles([path, path], **opts)
    assert [s.frame for s in files] == [s.frame for s in snaps]
    _assert_same(_percolation(files), reference)
    _assert_same(_percolation(DumpFiles([path, path], **opts), n_jobs=2), reference)


def test_a_list_of_paths_is_read_lazily_in_order():
    # dataset directories and a file, mixed: the frames in the order of the paths
    a, b = cn.datasets.path("dem-shear-2d"), cn.datasets.path("dem-uniaxial-2d")
    data = iter_configs([str(a), b])
    assert isinstance(data, DumpFiles)
    frames = [s.frame for s in data]
    assert frames == [*cn.open(a).frames.tolist(), *cn.open(b).frames.tolist()]
    reference = _percolation([*cn.open(a), *cn.open(b)])
    _assert_same(_percolation([str(a), b], n_jobs=2), reference)


def test_analyses_that_plan_from_the_first_frame_keep_files_on_disk():
    """force_correlation and wall_profile look at the first frame before the run; dump
    files stay DumpFiles (read by the workers), and the numbers are the in-memory ones."""
    from contactnet.analysis._forces import _indexable

    opts, path = cn.datasets.options(DUMPS), cn.datasets.path(DUMPS)
    snaps = list(cn.read(path, **opts))
    fc_ref = cn.force_correlation(snaps, 0.6, seed=2, progress=False)
    wp_ref = cn.wall_profile(snaps, "y-low", vertical="x", r=0.6, progress=False)
    fc = cn.force_correlation(_dump_files(), 0.6, seed=2, progress=False, n_jobs=2)
    wp = cn.wall_profile(_dump_files(), "y-low", vertical="x", r=0.6, progress=False, n_jobs=2)
    pd.testing.assert_frame_equal(fc.to_frame(), fc_ref.to_frame())
    pd.testing.assert_frame_equal(wp.to_frame(), wp_ref.to_frame())
    files = _dump_files()
    assert _indexable(files) is files
    # a dataset directory given as a path is opened lazily, indexable
    assert isinstance(iter_configs(str(cn.datasets.path(DATASET))), cn.Dataset)


def test_force_response_pairs_frames_on_disk():
    ds = cn.open(cn.datasets.path("dem-isotropic-2d"))
    before, after = ds[0:3], ds[3:6]
    reference = cn.force_response(list(before), list(after), r=[0.5], progress=False)
    got = cn.force_response(before, after, r=[0.5], progress=False, n_jobs=2)
    pd.testing.assert_frame_equal(got.to_frame(), reference.to_frame())


def test_dump_descriptors_read_each_file_once_in_order(monkeypatch):
    import contactnet.analysis._ensemble as ens

    files = _dump_files()
    expected = [s.frame for s in files]
    descs = lazy_configs(files, token="t-once")
    assert [type(d).__name__ for d in descs] == ["_DumpFrame", "_DumpFrame"]
    reads = []
    real = ens.DumpFiles._read

    def counting(self, k):
        reads.append(self.paths[k])
        return real(self, k)

    monkeypatch.setattr(ens.DumpFiles, "_read", counting)
    got = [d() for d in descs]
    assert len(reads) == 1  # positions 0, 1 from one open reader
    assert [s.frame for s in got] == expected
    descs[0]()  # going back restarts the file
    assert len(reads) == 2
    ens._release("t-once")


# The tests with a Dask cluster come last: the threads an in-process cluster leaves
# behind make later process pools spawn rather than fork (slower to start).
def test_dataset_path_on_dask_matches_in_memory():
    path = cn.datasets.path(DATASET)
    snaps = list(cn.open(path))
    reference = _percolation(snaps)
    with _cluster() as client:
        _assert_same(_percolation(str(path), client=client), reference)
        _assert_same(_percolation(cn.open(path), client=client), reference)
        # in memory: scattered once, same numbers
        _assert_same(_percolation(snaps, client=client), reference)


def test_dump_files_on_dask_match_in_memory():
    opts = cn.datasets.options(DUMPS)
    path = cn.datasets.path(DUMPS)
    reference = _percolation(list(cn.read(path, **opts)) * 2)
    with _cluster() as client:
        _assert_same(_percolation(DumpFiles([path, path], **opts), client=client), reference)


def test_mean_force_on_dask_from_disk_matches_serial():
    path = cn.datasets.path(DATASET)
    serial = cn.mean_force(cn.open(path), seed=3, n_boot=20, progress=False)
    with _cluster() as client:
        dask = cn.mean_force(str(path), seed=3, n_boot=20, progress=False, client=client)
    pd.testing.assert_frame_equal(dask.to_frame(), serial.to_frame())
    assert dask.r_c == serial.r_c or (np.isnan(dask.r_c) and np.isnan(serial.r_c))


@pytest.fixture
def no_snapshot_pickling(monkeypatch):
    """Any pickling of a Snapshot in this process raises (Dask, multiprocessing and
    cloudpickle all go through ``__reduce_ex__``)."""

    def refuse(self, protocol):
        raise AssertionError("a Snapshot was pickled")

    monkeypatch.setattr(Snapshot, "__reduce_ex__", refuse, raising=False)
    snap = cn.open(cn.datasets.path(DATASET))[0]
    with pytest.raises(AssertionError, match="Snapshot was pickled"):
        pickle.dumps(snap)  # the guard works


def test_no_snapshot_travels_from_disk_data(no_snapshot_pickling):
    path = cn.datasets.path(DATASET)
    n = len(cn.open(path))
    expected = [(k, s.n_contacts) for k, s in enumerate(_dump_files())]
    # the process pool is sent descriptors
    assert _percolation(cn.open(path), n_jobs=2).n_configs == n
    assert map_configs(_n_contacts, _dump_files(), n_jobs=2) == expected
    # tcp: the graph, the tasks and the results are serialized even within this process
    with _cluster("tcp") as client:
        res = _percolation(str(path), client=client)
        counts = map_configs(_n_contacts, _dump_files(), client=client)
    assert res.n_configs == n
    assert counts == expected


def test_in_memory_snapshots_are_scattered_not_put_in_the_graph():
    snaps = list(cn.open(cn.datasets.path(DATASET)))
    with _cluster() as client:
        seen = []
        real_map = client.map

        def spy(func, *iterables, **kw):
            seen.extend(x for it in iterables for x in it)
            return real_map(func, *iterables, **kw)

        client.map = spy
        out = map_configs(_n_contacts, snaps, client=client)
    assert out == [(k, s.n_contacts) for k, s in enumerate(snaps)]
    assert seen and not any(isinstance(x, Snapshot) for x in seen)


def _n_contacts(index, snap):
    return index, snap.n_contacts


def test_workers_with_dask_s_malloc_trim_threshold_are_warned_about_once(monkeypatch):
    """In-process workers share this process's environment: with the variable Dask's
    nanny sets, the first analysis on the cluster warns (naming the variable and the
    setting that removes it), the second on the same cluster does not; without it,
    nothing is said."""
    path = cn.datasets.path(DATASET)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    with _cluster() as client:
        with pytest.warns(cn.ContactnetWarning, match="MALLOC_TRIM_THRESHOLD_=65536") as rec:
            first = map_configs(_contacts, path, client=client)
        assert "pre-spawn-environ.MALLOC_TRIM_THRESHOLD_" in str(rec[0].message)
        assert rec[0].filename == __file__  # it points at the caller's line, not contactnet's
        assert len([w for w in rec if issubclass(w.category, cn.ContactnetWarning)]) == 1
        again = map_configs(_contacts, path, client=client)  # no warning: error otherwise
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_")
    with _cluster() as client:
        quiet = map_configs(_contacts, path, client=client)
    assert first == again == quiet == [s.n_contacts for s in cn.open(path)]


def _contacts(index, snap):
    return snap.n_contacts
