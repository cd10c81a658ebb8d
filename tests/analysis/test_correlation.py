"""C_F(l) in each subnetwork option against plain loops (BFS clusters, pair loops), and the fit comparison."""

import pathlib
import sys
from collections import deque

import numpy as np
import pandas as pd
import pytest

from contactnet import Snapshot
from contactnet._rgg import rgg
from contactnet.analysis import _forces
from contactnet.analysis._common import frame_rng
from contactnet.analysis._forces import (
    compare_fits,
    fit_correlation,
    force_correlation,
    within_cluster_pair_sums,
)
from contactnet.graph import LinearityNetwork

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from _analysis_helpers import jittered_lattice
from test_forces import _brute_pairs, _brute_subnetwork


def _brute_clusters(snap, r, seed_rows):
    """The cluster of each seed (docs/definitions.md §4) by a plain BFS over directed contacts.

    A vertex is (row, d): d = 0 is i -> j, d = 1 is j -> i. Returns one sorted
    list of contact rows per seed that is a cluster (it has a kept triplet).
    """
    p = snap.particles
    wall = dict(zip(p.id, p.wall, strict=True))
    c = snap.contacts
    ci, cj = c.i.to_numpy(), c.j.to_numpy()
    pos = {
        int(i): np.array(row)
        for i, row in zip(p.id, p[["x", "y", "z"][: snap.dim]].to_numpy(), strict=True)
    }
    unit, at = {}, {}
    for k in range(len(c)):
        if wall[ci[k]] and wall[cj[k]]:
            continue
        d = snap.box.minimum_image(pos[int(cj[k])] - pos[int(ci[k])])
        unit[k] = d / np.linalg.norm(d)
        at.setdefault(int(ci[k]), []).append(k)
        at.setdefault(int(cj[k]), []).append(k)

    def head(v):
        return int(cj[v[0]]) if v[1] == 0 else int(ci[v[0]])

    def vec(v):
        return unit[v[0]] if v[1] == 0 else -unit[v[0]]

    def out(v):
        m = head(v)
        for k2 in at[m]:
            if k2 != v[0]:
                w = (k2, 0 if int(ci[k2]) == m else 1)
                if vec(v) @ vec(w) >= r:
                    yield w

    clusters = []
    for s in seed_rows:
        start = [(int(s), 0), (int(s), 1)]
        if not any(True for v in start for _ in out(v)):
            continue  # no kept triplet: no cluster
        seen, todo = set(start), deque(start)
        while todo:
            for w in out(todo.popleft()):
                if w not in seen:
                    seen.add(w)
                    todo.append(w)
        clusters.append(sorted({k for k, _ in seen}))
    return clusters


def _with_random_forces(snap, seed):
    c = snap.contacts.copy()
    c["fn"] = np.random.default_rng(seed).exponential(size=len(c))
    return Snapshot.from_pandas(snap.particles, c, snap.box)


CASES = {
    "lattice": lambda: jittered_lattice(1),
    "periodic_rgg": lambda: _with_random_forces(rgg(6, periodic=True, seed=2), 2),
}


@pytest.mark.parametrize("which", sorted(CASES))
@pytest.mark.parametrize("subnetwork", ["triplets", "clusters", "within"])
def test_each_option_matches_loops(which, subnetwork):
    snap = CASES[which]()
    r = 0.7
    edges = np.linspace(0, 0.5 * snap.box.lengths.min(), 7)
    res = force_correlation(snap, r, bins=edges, subnetwork=subnetwork, seed_fraction=0.1, seed=0)
    fn = snap.contacts.fn.to_numpy()
    _, net_rows = _brute_subnetwork(snap, r)
    mean = fn[net_rows].mean()
    w = fn - mean
    pts = snap.contact_points()
    seeds = LinearityNetwork(snap).seed_rows("random", seed_fraction=0.1, seed=frame_rng(0, 0))
    clusters = _brute_clusters(snap, r, seeds)
    if subnetwork == "triplets":
        rows = _brute_subnetwork(snap, r)[0]
        n, s1, s2 = _brute_pairs(pts[rows], w[rows], edges, snap.box)
        n_contacts, n_clusters = rows.size, 0
    elif subnetwork == "clusters":
        rows = np.array(sorted(set().union(*clusters)), dtype=np.int64)
        n, s1, s2 = _brute_pairs(pts[rows], w[rows], edges, snap.box)
        n_contacts, n_clusters = rows.size, len(clusters)
    else:
        # Every seed's cluster counts once, so a pair in two clusters counts twice.
        n, s1, s2 = (np.zeros(len(edges) - 1) for _ in range(3))
        for cl in clusters:
            a, b, e = _brute_pairs(pts[cl], w[cl], edges, snap.box)
            n, s1, s2 = n + a, s1 + b, s2 + e
        n_contacts, n_clusters = len(set().union(*clusters)), len(clusters)
    assert len(clusters) >= 3 and max(map(len, clusters)) >= 3
    t = res.to_frame()
    np.testing.assert_array_equal(t["pairs"], n)
    C = s1 / n
    np.testing.assert_allclose(t["C"], C, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(t["C_err"], np.sqrt((s2 / n - C**2) / n), rtol=1e-8)
    np.testing.assert_allclose(t["C_norm"], C / mean**2, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(t["C_norm_err"], np.sqrt((s2 / n - C**2) / n) / mean**2, rtol=1e-8)
    assert (t["n_contacts"] == n_contacts).all()
    assert (t["n_clusters"] == n_clusters).all()
    assert res.params["subnetwork"] == subnetwork


def test_within_pair_sums_small_and_large_paths_agree(monkeypatch):
    # Overlapping clusters with multiplicities, through the pair arrays and through the tree.
    snap = CASES["periodic_rgg"]()
    rng = np.random.default_rng(3)
    m = snap.n_contacts
    pts = snap.contact_points()
    w = rng.normal(size=m)
    clusters = [np.sort(rng.choice(m, size=s, replace=False)) for s in (2, 3, 5, 5, 12, 40, 70)]
    mult = np.array([1, 2, 1, 3, 1, 2, 1])
    edges = np.array([0.0, 0.5, 1.0, 2.0, 4.0, 5.0])
    want = [np.zeros(edges.size - 1) for _ in range(3)]
    for c, k in zip(clusters, mult, strict=True):
        for q, v in enumerate(_brute_pairs(pts[c], w[c], edges, snap.box)):
            want[q] += k * v
    for small in (0, 10, 100):
        monkeypatch.setattr(_forces, "SMALL_CLUSTER", small)
        got = within_cluster_pair_sums(pts, w, clusters, mult, edges, snap.box)
        for g, v in zip(got, want, strict=True):
            np.testing.assert_allclose(g, v, rtol=1e-10, atol=1e-12)
    n, _s1, s2 = within_cluster_pair_sums(pts, w, clusters, mult, edges, snap.box, errors=False)
    assert np.isnan(s2).all() and np.allclose(n, want[0])


def test_option_checked():
    snap = CASES["lattice"]()
    with pytest.raises(ValueError, match="'subnetwork'"):
        force_correlation(snap, 0.6, subnetwork="union")
    assert (
        force_correlation(snap, 0.6, bins=[0, 2, 4]).params["subnetwork"]
        == _forces.DEFAULT_SUBNETWORK
    )


def test_fit_comparison_picks_the_generating_model():
    ell = np.geomspace(1, 30, 15)
    rng = np.random.default_rng(0)
    noise = np.exp(rng.normal(0, 0.05, ell.size))
    fits = []
    for r, C in ((0.5, 0.11 * ell**-0.65 * noise), (0.8, 0.5 * np.exp(-ell / 3.0) * noise)):
        f = fit_correlation(ell, C)
        f.insert(0, "r", r)
        fits.append(f)
    cmp = compare_fits(pd.concat(fits, ignore_index=True))
    assert cmp["best"].tolist() == ["power", "exponential"]
    assert cmp.loc[0, "b"] == pytest.approx(-0.65, abs=0.05)
    assert cmp.loc[0, "a_power"] == pytest.approx(0.11, rel=0.1)
    assert cmp.loc[1, "xi"] == pytest.approx(3.0, rel=0.1)
    # rss_log is the log-space residual sum of squares of the fitted curve; AIC orders as it does.
    f = fits[0]
    a, b = f.loc[(f.model == "power"), "value"].to_numpy()
    C = 0.11 * ell**-0.65 * noise
    assert f.loc[f.model == "power", "rss_log"].iloc[0] == pytest.approx(
        np.sum((np.log(C) - np.log(a * ell**b)) ** 2)
    )
    assert (cmp["aic_power"] < cmp["aic_exponential"]).tolist() == [True, False]


def test_contiguous_fit_stops_at_first_nonpositive_bin():
    ell = np.arange(1.0, 11.0)
    C = 0.3 * ell**-1.0
    C[6] = -0.01  # past it, positive noise must not enter
    C[7:] = [0.5, 0.7, 0.9]
    f = fit_correlation(ell, C, contiguous=True)
    assert (f["n_points"] == 6).all()
    assert f.loc[f.parameter == "b", "value"].iloc[0] == pytest.approx(-1.0, abs=1e-6)
    assert (fit_correlation(ell, C)["n_points"] == 9).all()
