"""Force statistics: C_F pair sums against a plain double loop, fits, ΔF_n matching, F̄n maximum."""

import pathlib
import sys

import numpy as np
import pandas as pd
import pytest

from contactnet import Box, Snapshot
from contactnet.analysis._distributions import force_response, match_contacts
from contactnet.analysis._forces import fit_correlation, weighted_pair_sums
from contactnet.analysis._mean_force import smoothed_maximum


def _brute_pairs(x, w, edges, box):
    """Every unordered pair i < j, minimum image written out per axis."""
    m = len(w)
    nb = len(edges) - 1
    n, s1, s2 = np.zeros(nb), np.zeros(nb), np.zeros(nb)
    L = box.lengths
    for i in range(m):
        for j in range(i + 1, m):
            d = x[j] - x[i]
            for a in range(box.dim):
                if box.periodic[a]:
                    d[a] -= L[a] * round(d[a] / L[a])
            dist = float(np.sqrt((d**2).sum()))
            for k in range(nb):
                if edges[k] < dist <= edges[k + 1]:
                    n[k] += 1
                    s1[k] += w[i] * w[j]
                    s2[k] += (w[i] * w[j]) ** 2
    return n, s1, s2


@pytest.mark.parametrize(
    "periodic", [[False, False], [True, True], [True, False], [False, True, True]]
)
def test_pair_sums_match_double_loop(periodic):
    rng = np.random.default_rng(len(periodic) * 10 + sum(periodic))
    dim = len(periodic)
    lo, hi = np.full(dim, -1.0), np.array([6.0, 5.0, 4.0][:dim])
    box = Box(lo, hi, periodic)
    x = lo + rng.random((120, dim)) * (hi - lo)
    w = rng.normal(size=120)
    edges = np.linspace(0, 2.4, 13)
    got = weighted_pair_sums(x, w, edges, box)
    want = _brute_pairs(x, w, edges, box)
    for g, e in zip(got, want, strict=True):
        np.testing.assert_allclose(g, e, rtol=1e-10, atol=1e-10)


def test_pair_sums_points_on_the_periodic_face():
    # A point exactly on hi wraps to lo; the tree must accept it and still pair it.
    box = Box([0, 0], [6, 6], [True, True])
    x = np.array([[0.0, 1.0], [6.0 - 1e-15, 1.0], [2.0, 2.0]])
    n, s1, _ = weighted_pair_sums(x, np.array([1.0, 2.0, 3.0]), [0, 0.5, 3], box)
    np.testing.assert_array_equal(n, [1, 2])
    np.testing.assert_allclose(s1, [2.0, 3.0 + 6.0])


def test_pair_sums_warns_past_half_box():
    box = Box([0, 0], [4, 4], [True, True])
    with pytest.warns(RuntimeWarning, match="half the shortest periodic length"):
        weighted_pair_sums(np.random.default_rng(0).random((5, 2)), np.ones(5), [0, 3], box)


def test_fits_recover_power_and_exponential():
    ell = np.linspace(1, 20, 25)
    f = fit_correlation(ell, 0.11 * ell**-0.65)
    p = dict(zip(f[f.model == "power"].parameter, f[f.model == "power"].value, strict=True))
    assert p["a"] == pytest.approx(0.11, rel=1e-6) and p["b"] == pytest.approx(-0.65, rel=1e-6)
    f = fit_correlation(ell, 2.0 * np.exp(-ell / 3.0), C_err=np.full(ell.size, 1e-3))
    p = dict(
        zip(f[f.model == "exponential"].parameter, f[f.model == "exponential"].value, strict=True)
    )
    assert p["a"] == pytest.approx(2.0, rel=1e-6) and p["xi"] == pytest.approx(3.0, rel=1e-6)
    # Non-positive C cannot enter either model; too few points give NaN.
    f = fit_correlation([1, 2, 3], [-1, 0.5, -2])
    assert f["value"].isna().all() and (f["n_points"] == 1).all()


def test_smoothed_maximum_of_noisy_parabola():
    r = np.linspace(0.3, 0.9, 31)
    rng = np.random.default_rng(1)
    y = 1 - 20 * (r - 0.61) ** 2 + rng.normal(scale=0.002, size=r.size)
    rc, sm = smoothed_maximum(r, y, window=7)
    assert rc == pytest.approx(0.61, abs=0.01)
    assert np.all(np.isfinite(sm))
    # Maximum at the end of the range: no refinement outside the data.
    rc, _ = smoothed_maximum(r, r)
    assert rc == pytest.approx(0.9)


def _pair_of_snapshots():
    """Four discs in a row plus one above; the 'after' state adds a load on top."""
    parts = pd.DataFrame(
        {
            "id": [1, 2, 3, 4, 5],
            "x": [0.0, 1.0, 2.0, 3.0, 1.5],
            "y": [0.0, 0.0, 0.0, 0.0, 0.866],
            "radius": 0.5,
        }
    )
    box = Box([-1, -1], [5, 3], False)
    before = Snapshot.from_pandas(
        parts,
        pd.DataFrame(
            {"i": [1, 2, 3, 2, 3], "j": [2, 3, 4, 5, 5], "fn": [1.0, 2.0, 1.0, 0.5, 0.5]}
        ),
        box,
    )
    # Contact (3, 4) listed as (4, 3): matching must use the canonical pair.
    # (1, 2) loses force, (2, 3) gains 1.5, (3, 4) gains 0.25, (2, 5) unchanged,
    # (3, 5) gains 2, (1, 5) is new... not touching: it is absent, (4, 5) absent.
    after = Snapshot.from_pandas(
        parts,
        pd.DataFrame(
            {"i": [1, 2, 4, 2, 5], "j": [2, 3, 3, 5, 3], "fn": [0.5, 3.5, 1.25, 0.5, 2.5]}
        ),
        box,
    )
    return before, after


def test_match_contacts_by_pair():
    before, after = _pair_of_snapshots()
    m = match_contacts(before, after)
    got = {(int(a), int(b)): d for a, b, d in zip(m.i, m.j, m.dfn, strict=True)}
    assert got == {(1, 2): -0.5, (2, 3): 1.5, (2, 5): 0.0, (3, 4): 0.25, (3, 5): 2.0}


def test_force_response_keeps_only_positive_increments():
    before, after = _pair_of_snapshots()
    res = force_response(before, after, bins=[0, 1, 2, 3])
    kept = sorted(zip(res.contacts.i, res.contacts.j, res.contacts.dfn, strict=True))
    assert kept == [(2, 3, 1.5), (3, 4, 0.25), (3, 5, 2.0)]
    d = res.to_frame()
    np.testing.assert_array_equal(d["count"], [1, 1, 1])
    np.testing.assert_allclose(d["P"], [1 / 3, 1 / 3, 1 / 3])
    assert d["r"].isna().all() and (d["n"] == 3).all()
    # Scaling by F_L = 2 halves every increment.
    d2 = force_response(before, after, bins=[0, 0.2, 1.5], scale=2.0).to_frame()
    np.testing.assert_array_equal(d2["count"], [1, 2])
    # Paired Datasets (sequences) pool the two pairs.
    d3 = force_response([before, before], [after, after], bins=[0, 1, 2, 3]).to_frame()
    np.testing.assert_array_equal(d3["count"], [2, 2, 2])


def test_force_response_new_contacts():
    before, after = _pair_of_snapshots()
    b2 = Snapshot.from_pandas(
        before.particles, before.contacts[before.contacts.j != 5], before.box
    )
    m = match_contacts(b2, after, include_new=True)
    new = m[m.new]
    assert sorted(zip(new.i, new.j, new.dfn, strict=True)) == [(2, 5, 0.5), (3, 5, 2.5)]
    assert len(match_contacts(b2, after)) == 3


# ------------------------------------------------- with the linearity network

from contactnet._rgg import rgg  # noqa: E402
from contactnet.analysis._distributions import force_distribution  # noqa: E402
from contactnet.analysis._forces import force_correlation  # noqa: E402
from contactnet.analysis._mean_force import mean_force  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from _analysis_helpers import jittered_lattice  # noqa: E402


def _brute_subnetwork(snap, r):
    """Contacts in at least one triplet a->m->b (b != a) with n(a->m).n(m->b) >= r; plain loops.

    Returns the subnetwork rows and the network rows (wall-wall contacts excluded).
    """
    p = snap.particles
    wall = dict(zip(p.id, p.wall, strict=True))
    c = snap.contacts
    pos = {
        int(i): np.array(row)
        for i, row in zip(p.id, p[["x", "y", "z"][: snap.dim]].to_numpy(), strict=True)
    }
    net = [k for k in range(len(c)) if not (wall[c.i[k]] and wall[c.j[k]])]
    unit, at = {}, {}
    for k in net:
        i, j = int(c.i[k]), int(c.j[k])
        d = snap.box.minimum_image(pos[j] - pos[i])
        unit[k] = d / np.linalg.norm(d)
        at.setdefault(i, []).append(k)
        at.setdefault(j, []).append(k)
    keep = set()
    for m, ks in at.items():
        for a in ks:
            into = unit[a] if int(c.j[a]) == m else -unit[a]
            for b in ks:
                out = unit[b] if int(c.i[b]) == m else -unit[b]
                if a != b and into @ out >= r:
                    keep.update((a, b))
    return np.array(sorted(keep), dtype=np.int64), np.array(net)


def _with_random_forces(snap, seed):
    c = snap.contacts.copy()
    c["fn"] = np.random.default_rng(seed).exponential(size=len(c))
    return Snapshot.from_pandas(snap.particles, c, snap.box)


_jittered_lattice = jittered_lattice


@pytest.mark.parametrize("which", ["lattice", "periodic_rgg"])
def test_force_correlation_matches_double_loop(which):
    snap = (
        _jittered_lattice(1)
        if which == "lattice"
        else _with_random_forces(rgg(6, periodic=True, seed=2), 2)
    )
    r = 0.7
    edges = np.linspace(0, 0.5 * snap.box.lengths.min(), 7)
    res = force_correlation(snap, r, bins=edges, subnetwork="triplets")
    rows, net = _brute_subnetwork(snap, r)
    fn = snap.contacts.fn.to_numpy()
    w = fn - fn[net].mean()
    n, s1, s2 = _brute_pairs(snap.contact_points()[rows], w[rows], edges, snap.box)
    t = res.to_frame()
    np.testing.assert_array_equal(t["pairs"], n)
    C = s1 / n
    np.testing.assert_allclose(t["C"], C, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(t["C_err"], np.sqrt((s2 / n - C**2) / n), rtol=1e-8)
    assert (t["n_contacts"] == rows.size).all()
    assert set(res.fits["model"]) == {"power", "exponential"}


def test_force_distribution_in_subnetworks():
    snap = _jittered_lattice(2)
    edges = np.linspace(0, 5, 11)
    d = force_distribution(snap, [None, 0.8], bins=edges).to_frame()
    fn = snap.contacts.fn.to_numpy()
    rows, net = _brute_subnetwork(snap, 0.8)
    mean = fn[net].mean()
    for r, sel in ((np.nan, net), (0.8, rows)):
        g = d[d.r.isna()] if np.isnan(r) else d[d.r == r]
        np.testing.assert_array_equal(g["count"], np.histogram(fn[sel] / mean, bins=edges)[0])
        assert (g["n"] == sel.size).all()
    # Density over all counted contacts, including those past the last edge.
    g = d[d.r.isna()]
    assert (g["P"] * 0.5).sum() == pytest.approx((fn[net] / mean <= 5).mean())


def test_force_response_by_linearity():
    before = _jittered_lattice(3)
    c = before.contacts.copy()
    c["fn"] = c["fn"] + np.random.default_rng(4).normal(scale=0.5, size=len(c))
    c["fn"] = c["fn"].clip(lower=0)
    after = Snapshot.from_pandas(before.particles, c, before.box)
    res = force_response(before, after, r=[0.8], bins=[0, 0.5, 1, 2])
    rows, _ = _brute_subnetwork(after, 0.8)
    dfn = c.fn.to_numpy() - before.contacts.fn.to_numpy()
    keep = np.flatnonzero(dfn > 0)
    assert len(res.contacts) == keep.size
    want_in = np.isin(keep, rows)
    # Membership is a long table (one row per matched contact and r), in the order of .contacts.
    m = res.membership
    assert set(m.columns) == {"pair", "i", "j", "r", "in_subnetwork"}
    np.testing.assert_array_equal(m.loc[m.r == 0.8, "in_subnetwork"].to_numpy(), want_in)
    np.testing.assert_array_equal(m.loc[m.r == 0.8, "i"].to_numpy(), res.contacts["i"].to_numpy())
    g = res.to_frame()
    np.testing.assert_array_equal(
        g[g.r == 0.8]["count"], np.histogram(dfn[keep][want_in], bins=[0, 0.5, 1, 2])[0]
    )


def test_mean_force_is_percolation_fn_mean():
    from contactnet.analysis._percolation import percolation

    frames = [_jittered_lattice(s) for s in range(3)]
    r = np.linspace(0.1, 0.9, 9)
    p = percolation(frames, r, seed=4, strong=True).to_frame()
    for average, col in (
        ("cluster", "fn_mean"),
        ("union", "fn_mean_union"),
        ("pooled", "fn_mean_pooled"),
    ):
        t = mean_force(frames, r, seed=4, average=average, null=0, n_boot=0).to_frame()
        np.testing.assert_allclose(t["fn_mean"], p[col])
        np.testing.assert_allclose(
            t["fn_mean_strong"], p[col.replace("fn_mean", "fn_mean_strong")]
        )
    mf = mean_force(frames, r, seed=4, null=0, n_boot=0)
    wall = [f.particles.set_index("id").wall for f in frames]
    allfn = np.concatenate(
        [
            f.contacts.fn.to_numpy()[~(w[f.contacts.i].to_numpy() & w[f.contacts.j].to_numpy())]
            for f, w in zip(frames, wall, strict=True)
        ]
    )
    assert mf.fn_all == pytest.approx(allfn.mean())
    assert "null=0" in mf.r_c_reason or np.isnan(mf.r_c)


def test_force_correlation_default_bins_and_no_errors():
    snap = _jittered_lattice(5)
    a = force_correlation(snap, 0.6).to_frame()
    b = force_correlation(snap, 0.6, errors=False).to_frame()
    assert len(a) == 20 and a["l_lo"].iloc[0] == 0.0
    assert a["l_hi"].iloc[0] == pytest.approx(snap.particles.radius.mean())
    assert a["l_hi"].iloc[-1] == pytest.approx(snap.box.lengths.min() / 2)
    np.testing.assert_allclose(
        np.diff(np.log(a["l_hi"])), np.log(a["l_hi"]).diff().iloc[1], rtol=1e-9
    )
    np.testing.assert_array_equal(a["C"], b["C"])
    assert b["C_err"].isna().all() and a["C_err"].notna().any()


def test_result_plots_return_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from contactnet.analysis._paths import max_linearity_path

    snap = _jittered_lattice(6)
    c = snap.contacts.copy()
    c["fn"] = c["fn"] * 1.5
    after = Snapshot.from_pandas(snap.particles, c, snap.box)
    for res in (
        force_correlation(snap, [0.5, 0.8]),
        mean_force(snap, np.linspace(0.2, 0.9, 8)),
        force_response(snap, after, r=[0.6]),
        max_linearity_path(snap, [0.0, 0.5, 1.0]),
    ):
        ax = res.plot()
        assert ax.figure is not None
        plt.close(ax.figure)
    assert "ForceCorrelation" in repr(force_correlation(snap, 0.5))


def test_all_seeds_cover_the_subnetwork():
    # Every contact of the subnetwork seeds a cluster, and every cluster lies in the
    # subnetwork: with seed_fraction = 1 the union of the clusters is the subnetwork.
    snap = _jittered_lattice(8)
    a = force_correlation(snap, 0.75, bins=[0, 2, 5], subnetwork="triplets").to_frame()
    b = force_correlation(
        snap, 0.75, bins=[0, 2, 5], subnetwork="clusters", seed_fraction=1.0
    ).to_frame()
    assert (a["n_clusters"] == 0).all() and (b["n_clusters"] > 0).all()
    pd.testing.assert_frame_equal(a.drop(columns="n_clusters"), b.drop(columns="n_clusters"))
    c = force_correlation(
        snap, 0.75, bins=[0, 2, 5], subnetwork="clusters", seed_fraction=0.2, seed=1
    ).to_frame()
    assert (c["n_contacts"] <= a["n_contacts"]).all()
