"""percolation(): exact P(r) from thresholds; sampled statistics against the plain BFS reference."""

import functools
import pathlib
import sys

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "graph"))
from _cn_graph_helpers import packing_snapshot, rgg_snapshot

from contactnet import DataError, NoWallsWarning, percolation
from contactnet.graph import LinearityNetwork
from contactnet.graph._reference import reference_cluster
from contactnet.tables import Dataset

R = np.linspace(0, 1, 21)


def configs(n=4, size=60):
    return [rgg_snapshot(size, seed=100 + k, frame=k) for k in range(n)]


def random_seed_rows(net, seed, index, fraction=0.1):
    """The documented seed rule: SeedSequence([seed, index]) draws round(f * m) of the m contacts."""
    m = net.contact_rows.size
    rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
    k = min(m, max(1, round(fraction * m)))
    return net.contact_rows[np.sort(rng.choice(m, size=k, replace=False))]


def reference_stats(snap, seed_rows, r, axes):
    """Per-r statistics from reference BFS clusters, written out plainly."""
    net = LinearityNetwork(snap)
    fn = snap.contacts["fn"].to_numpy()
    out = []
    for rv in r:
        sizes, rgs, union_c, union_p, n_span = [], [], set(), set(), 0
        for row in seed_rows:
            cl = reference_cluster(net, int(row), float(rv))
            if cl is None:
                continue
            union_c |= set(cl["contacts"].tolist())
            union_p |= set(cl["particles"].tolist())
            if any(cl["spans"][a] for a in axes):
                n_span += 1
                continue
            sizes.append(cl["size"])
            rgs.append(cl["rg"])
        s = np.array(sizes, dtype=float)
        out.append(
            {
                "n_clusters": len(sizes),
                "n_spanning": n_span,
                "sum_s": s.sum(),
                "sum_s2": (s**2).sum(),
                "sum_rg": float(np.sum(rgs)),
                "N": len(union_p),
                "fn_sum": fn[sorted(union_c)].sum() if union_c else 0.0,
                "fn_count": len(union_c),
            }
        )
    return out


def test_P_is_exact_from_thresholds():
    snaps = configs(6)
    res = percolation(snaps, r=R)
    want = np.array([LinearityNetwork(s).threshold() for s in snaps])
    assert np.array_equal(res.thresholds, want)
    df = res.to_frame()
    for k, rv in enumerate(R):
        assert df["P"].iloc[k] == pytest.approx(np.mean(want >= rv))
    # P at the thresholds themselves (inclusive) and just above
    res2 = percolation(snaps, r=np.sort(np.concatenate([want, np.nextafter(want, 2)])))
    df2 = res2.to_frame().set_index("r")
    for t in want:
        assert df2.loc[t, "P"] == pytest.approx(np.mean(want >= t))
        assert df2.loc[np.nextafter(t, 2), "P"] == pytest.approx(np.mean(want > t))
    assert res.threshold_table["r_star_x"].tolist() == [
        LinearityNetwork(s).threshold("x") for s in snaps
    ]


@pytest.mark.parametrize("axis", [None, "y"])
def test_sampled_statistics_equal_reference(axis):
    snaps = [*configs(3), packing_snapshot(5, 6, seed=3)]
    res = percolation(snaps, r=R, seed=5, seed_fraction=0.3, axis=axis)
    pc = res.per_config
    axes = [1] if axis == "y" else [0, 1]
    A = {k: [] for k in ("sum_s", "sum_s2", "n_clusters", "sum_rg", "fn_sum", "fn_count")}
    for k, snap in enumerate(snaps):
        net = LinearityNetwork(snap)
        ref = reference_stats(snap, random_seed_rows(net, 5, k, 0.3), R, axes)
        got = pc[pc["config"] == k].reset_index(drop=True)
        for i, row in enumerate(ref):
            # the reference's fn_sum / fn_count are over the union of the clusters
            for key, col in (
                ("n_clusters",) * 2,
                ("n_spanning",) * 2,
                ("N",) * 2,
                ("fn_count", "fn_union_count"),
            ):
                assert got[col].iloc[i] == row[key], (k, i, key)
            for key, col in (
                ("sum_s",) * 2,
                ("sum_s2",) * 2,
                ("sum_rg",) * 2,
                ("fn_sum", "fn_union_sum"),
            ):
                assert got[col].iloc[i] == pytest.approx(row[key], rel=1e-9, abs=1e-9), (k, i, key)
            if row["sum_s"] > 0:
                assert got["S"].iloc[i] == pytest.approx(row["sum_s2"] / row["sum_s"])
                assert got["S_site"].iloc[i] == pytest.approx(row["sum_s"] / row["n_clusters"])
        for key in A:
            A[key].append([row[key] for row in ref])
    A = {k: np.array(v, dtype=float) for k, v in A.items()}
    df = res.to_frame()
    with np.errstate(invalid="ignore", divide="ignore"):
        S = A["sum_s2"].sum(0) / A["sum_s"].sum(0)
        S_site = A["sum_s"].sum(0) / A["n_clusters"].sum(0)
        Rg = A["sum_rg"].sum(0) / A["n_clusters"].sum(0)
        fn_mean = A["fn_sum"].sum(0) / A["fn_count"].sum(0)
    assert np.allclose(df["S"], S, equal_nan=True)
    assert np.allclose(df["S_site"], S_site, equal_nan=True)
    assert np.allclose(df["Rg"], Rg, equal_nan=True)
    assert np.allclose(df["fn_mean_union"], fn_mean, equal_nan=True)
    assert np.allclose(df["n_clusters"], A["n_clusters"].mean(0))
    # the standard error of a pooled ratio, written out (delta method over configurations)
    n = len(snaps)
    i = 8
    resid = A["sum_s2"][:, i] - S[i] * A["sum_s"][:, i]
    se = np.sqrt((resid**2).sum() / (n * (n - 1))) / A["sum_s"][:, i].mean()
    assert df["S_err"].iloc[i] == pytest.approx(se)


def test_strong_seed_forces():
    snaps = configs(2)
    # by default the strong-seed columns are only computed for seeds="strong"
    lazy = percolation(snaps, r=R, seed=1).to_frame()
    assert (
        lazy["fn_mean_strong_union"].isna().all()
        and (lazy.filter(like="fn_mean_strong").isna()).all().all()
    )
    res = percolation(snaps, r=R, seed=1, strong=True)
    assert (
        res.params["strong"] and not percolation(snaps, r=R, seed=1, strong=False).params["strong"]
    )
    pd.testing.assert_frame_equal(
        res.to_frame().drop(columns=list(lazy.filter(like="fn_mean_strong"))),
        lazy.drop(columns=list(lazy.filter(like="fn_mean_strong"))),
    )
    same = percolation(snaps, r=R, seed=1, seeds="strong").to_frame()
    for avg in ("", "_pooled", "_union"):
        np.testing.assert_array_equal(same[f"fn_mean_strong{avg}"], same[f"fn_mean{avg}"])
        np.testing.assert_array_equal(
            same[f"fn_mean_strong{avg}"], res.to_frame()[f"fn_mean_strong{avg}"]
        )
    fn_sum, fn_cnt = np.zeros(R.size), np.zeros(R.size)
    for snap in snaps:
        net = LinearityNetwork(snap)
        fn = snap.contacts["fn"].to_numpy()
        strong = net.contact_rows[fn[net.contact_rows] >= fn[net.contact_rows].mean()]
        ref = reference_stats(snap, strong, R, [0, 1])
        fn_sum += [x["fn_sum"] for x in ref]
        fn_cnt += [x["fn_count"] for x in ref]
    with np.errstate(invalid="ignore"):
        assert np.allclose(res.to_frame()["fn_mean_strong_union"], fn_sum / fn_cnt, equal_nan=True)
    # no forces: the force columns are NaN, the rest is unchanged
    nof = [rgg_snapshot(60, seed=100 + k, forces=False) for k in range(2)]
    df = percolation(nof, r=R, seed=1).to_frame()
    force_cols = [c for c in df.columns if c.startswith("fn_mean") and not c.endswith("_err")]
    assert len(force_cols) == 6 and df[force_cols].isna().all().all()
    assert np.allclose(df["S"], res.to_frame()["S"], equal_nan=True)


def test_inputs_seeds_and_determinism():
    snaps = configs(3, 40)
    base = percolation(snaps, r=R, seed=3)
    same = [
        percolation(Dataset(snaps), r=R, seed=3),
        percolation(iter(snaps), r=R, seed=3),
        percolation(
            [functools.partial(rgg_snapshot, 40, seed=100 + k, frame=k) for k in range(3)],
            r=R,
            seed=3,
        ),
        percolation(snaps, r=R[::-1], seed=3),  # r is sorted
    ]
    for other in same:
        assert other.per_config.equals(base.per_config)
    assert not percolation(snaps, r=R, seed=4).per_config.equals(base.per_config)
    one = percolation(snaps[0], r=R, seed=3)
    assert one.n_configs == 1 and one.to_frame()["S_err"].isna().all()
    assert len(percolation(snaps[0]).to_frame()) == 101  # default r grid
    with pytest.raises(ValueError, match="seed_fraction"):
        percolation(snaps, seed_fraction=1.5)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        percolation(snaps, r=[0.5, 1.5])


def test_empty_network_and_no_walls():
    import pandas as pd

    from contactnet.tables import Box, Snapshot

    parts = pd.DataFrame(
        {
            "id": [1, 2, 3],
            "x": [0.5, 1.5, 2.5],
            "y": [0.5, 0.5, 0.5],
            "radius": 0.5,
            "wall": [True, True, False],
        }
    )
    # the only contact is wall-wall: the network is empty (no vertex, no seed)
    only_ww = Snapshot.from_pandas(
        parts, pd.DataFrame({"i": [1], "j": [2], "fn": [1.0]}), Box([0, 0], [3, 1])
    )
    # nothing to estimate from: the frame is skipped, and no frame is left
    with pytest.raises(DataError, match=r"no frame to use: no grain contacts \(frame 0\)"):
        percolation(only_ww, r=[0.0, 0.5])
    # a straight chain without walls: clusters but no threshold (and a warning saying why)
    free = Snapshot.from_pandas(
        parts.assign(wall=False), pd.DataFrame({"i": [1, 2], "j": [2, 3]}), Box([0, 0], [3, 1])
    )
    with pytest.warns(NoWallsWarning, match="either side of x and either side of y"):
        res = percolation(free, r=[0.5], seed_fraction=1.0)
    assert res.thresholds.tolist() == [-np.inf]
    assert res.to_frame()["S"].tolist() == [2.0]  # both seeds see the 2-contact chain


def test_results_carry_dimension_and_grain_counts():
    # finite_size_scaling reads N and d off the result: N counts the grains, not the walls
    import contactnet as cn

    ds = cn.datasets.load("lammps-compress-2d")
    res = percolation(ds, R)
    for k, snap in enumerate(ds):
        grains = len(snap.particles) - int(snap.particles["wall"].sum())
        rows = res.per_config[res.per_config["config"] == k]
        assert (rows["n_particles"] == grains).all() and (rows["dim"] == 2).all()
        assert res.threshold_table.loc[k, "n_particles"] == grains
    assert grains == 280  # the sample's README: 280 discs between 92 wall discs


def test_result_is_a_Result_with_summary_params_and_plot():
    import inspect

    from contactnet.analysis._result import Result

    snaps = configs(2, 40)
    res = percolation(snaps, r=R, seed=3, axis="y")
    assert isinstance(res, Result)
    s = res.summary()
    assert (
        s["configs"] == 2 and s["r values"] == R.size and s["r min"] == 0.0 and s["r max"] == 1.0
    )
    assert s["mean r*"] == pytest.approx(np.mean(res.thresholds[np.isfinite(res.thresholds)]))
    assert (
        res.params["seeds"] == "random" and res.params["seed"] == 3 and res.params["axis"] == "y"
    )
    assert np.array_equal(res.params["r"], R)
    assert repr(res).startswith("<PercolationResult configs=2 r_values=21")
    assert "PercolationResult" in res._repr_html_()
    ax = res.plot(kind="S")
    assert ax is not None
    with pytest.raises(ValueError, match="'kind' parameter"):
        res.plot(kind="Q")
    # seeds and everything after r are keyword-only
    params = inspect.signature(percolation).parameters
    assert all(
        params[k].kind is inspect.Parameter.KEYWORD_ONLY
        for k in ("seeds", "seed_fraction", "seed", "axis")
    )


def test_percolation_arguments_through_args():
    from contactnet.errors import ParameterError

    snaps = configs(1, 40)
    with pytest.raises(ParameterError, match="'r' parameter of percolation"):
        percolation(snaps, r=[0.2, 1.5])
    with pytest.raises(TypeError, match="'seeds' parameter of percolation"):
        percolation(snaps, r=R, seeds=np.array([0.0, 1.0]))
    with pytest.raises(ParameterError, match="'axis' parameter of percolation"):
        percolation(snaps, r=R, axis="w")
    with pytest.raises(ParameterError, match="'axis' parameter of percolation"):
        percolation(snaps, r=R, axis="z")  # 2-D configurations
    with pytest.raises(TypeError, match="'seed' parameter of percolation"):
        percolation(snaps, r=R, seed=np.random.default_rng(0))
    # explicit seeds: a boolean mask and the equivalent rows give the same statistics
    net = LinearityNetwork(snaps[0])
    rows = net.contact_rows[::5]
    mask = np.zeros(snaps[0].n_contacts, bool)
    mask[rows] = True
    a = percolation(snaps, r=R, seeds=rows).per_config
    b = percolation(snaps, r=R, seeds=mask).per_config
    assert a.equals(b) and a["n_seeds"].iloc[0] == rows.size
