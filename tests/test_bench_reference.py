"""The benchmark's independent reference (benchmarks/reference_percolation.py) against contactnet.

The reference is the baseline of docs/performance.md, "Against an
independent reference"; a baseline that computed something else would make
the ratio meaningless, so its per-r sums are checked against
``percolation``'s, its giant-SCC shortcut against full searches, its strongly
connected components against SciPy's and its seeds against ``seed_rows``.
"""

from __future__ import annotations

import importlib.util
import pathlib
import sys

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

import contactnet as cn
from contactnet.tables import Snapshot

BENCH = pathlib.Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name: str):
    if name in sys.modules:
        return sys.modules[name]
    sys.path.insert(0, str(BENCH))
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


ref = _load("reference_percolation")
rgg = _load("bench_percolation").rgg


def _with_forces(snap, seed: int):
    con = snap.contacts.copy()
    con["fn"] = np.random.default_rng(seed).exponential(1.0, len(con))
    return Snapshot.from_pandas(snap.particles, con, snap.box)


@pytest.mark.parametrize(("n", "seed", "forces"), [(600, 2, False), (900, 3, True)])
def test_reference_equals_percolation(n, seed, forces):
    snap = rgg(n, 2, 0.6363, 6.0, seed)
    if forces:
        snap = _with_forces(snap, seed)
    net = cn.LinearityNetwork(snap)
    got = ref.reference_percolation(net, ref.R_GRID, seed=5)
    res = cn.percolation(snap, r=ref.R_GRID, seed=5, progress=False)
    assert ref.compare(got, res.per_config) == []
    # the grid crosses the transition: spanning and non-spanning clusters, P from 1 to 0
    assert got["n_spanning"].max() > 0 and got["n_clusters"].max() > 0
    assert got["P"][0] == 1.0 and got["P"][-1] == 0.0


def test_shortcut_is_exact_and_seeds_match_seed_rows():
    snap = rgg(600, 2, 0.6363, 6.0, 4)
    net = cn.LinearityNetwork(snap)
    r = ref.R_GRID[::4]
    fast = ref.reference_percolation(net, r, seed=1)
    full = ref.reference_percolation(net, r, seed=1, shortcut=False)
    for k in ref.COLUMNS:
        np.testing.assert_allclose(fast[k], full[k], rtol=1e-12, err_msg=k)
    rng = np.random.default_rng(np.random.SeedSequence([1, 0]))
    pos = ref.random_seed_positions(net.contact_rows.size, 1)
    np.testing.assert_array_equal(net.contact_rows[pos], net.seed_rows("random", seed=rng))


def test_largest_scc_matches_scipy():
    net = cn.LinearityNetwork(rgg(900, 2, 0.6363, 6.0, 6))
    a = ref.network_arrays(net)
    n = net.n_vertices
    src = np.repeat(np.arange(n), np.diff(a["indptr"]))
    for r in (0.0, 0.55, 0.7, 0.95):
        mask = ref.largest_scc(a["indptr"], a["dst"], a["w"], r, n)
        keep = a["w"] >= r
        g = csr_matrix((np.ones(keep.sum()), (src[keep], a["dst"][keep])), shape=(n, n))
        _, lab = connected_components(g, directed=True, connection="strong")
        sizes = np.bincount(lab)
        assert mask.sum() == sizes.max()
        assert np.unique(lab[mask]).size == 1 and sizes[lab[mask][0]] == sizes.max()
