"""Degenerate frames in ensembles: empty frames are skipped with one warning, never a silent NaN.

Issue "Nothing lost, nothing silently wrong", items 12 and 13.
"""

import functools
import warnings

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet._report import Report, _summary_md, build_report
from contactnet.analysis._ensemble import run_ensemble, skip

R = np.round(np.arange(1, 50) * 0.02, 10)


def _empty(snap, frame):
    """The frame's particles with no contacts at all (grains not yet settled)."""
    return cn.Snapshot(snap.particles, snap.contacts.iloc[:0], snap.box, frame)


def _zero_forces(snap):
    return cn.Snapshot(snap.particles, snap.contacts.assign(fn=0.0), snap.box, snap.frame)


@pytest.fixture(scope="module")
def frames():
    return list(cn.datasets.load("lammps-compress-2d"))


def _caught(call):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        out = call()
    return out, rec


def test_an_empty_frame_does_not_turn_r_c_into_nan(frames):
    clean = cn.mean_force(frames, r=R)
    # at the end, so that the other frames keep their index (frame k draws from SeedSequence([seed, k]))
    mixed, rec = _caught(lambda: cn.mean_force(frames + [_empty(frames[0], 7)], r=R))
    assert np.isfinite(clean.r_c)
    assert mixed.r_c == clean.r_c  # the empty frame is left out, not averaged in as NaN
    pd.testing.assert_frame_equal(mixed.to_frame(), clean.to_frame())
    # exactly one warning, naming the frame and how many frames remain
    assert [w.category for w in rec] == [cn.SkippedFramesWarning]
    msg = str(rec[0].message)
    assert (
        "1 of 3 frames" in msg
        and "no grain contacts (frame 7)" in msg
        and "2 frames remain" in msg
    )
    assert issubclass(cn.SkippedFramesWarning, cn.ContactnetWarning)
    assert issubclass(cn.ContactnetWarning, UserWarning)


def test_bundled_sample_with_an_empty_first_frame():
    ds = cn.datasets.load("liggghts-settle-3d")
    assert ds[0].n_contacts == 0
    res, rec = _caught(lambda: cn.percolation(ds, r=[0.2, 0.6]))
    skipped = [w for w in rec if w.category is cn.SkippedFramesWarning]
    assert len(skipped) == 1 and "frame 0)" in str(skipped[0].message)
    assert "4 frames remain" in str(skipped[0].message)
    assert res.n_configs == len(ds) - 1 and 0 not in res.threshold_table["frame"].tolist()
    # the other frames have a floor but no lid: one NoWallsWarning for all of them
    nowalls = [w for w in rec if w.category is cn.NoWallsWarning]
    assert len(nowalls) == 1 and "4 of 5 frames have" in str(nowalls[0].message)
    assert len(rec) == 2


def _frame_or_skip(index, snap):
    return skip(snap, "odd") if index % 2 else snap.frame


def test_runner_skips_once_on_every_backend(frames):
    data = frames + frames
    for n_jobs in (None, 2):
        with pytest.warns(
            cn.SkippedFramesWarning,
            match=r"left 2 of 4 frames .*odd \(frames 180000, 180000\); "
            r"2 frames remain",
        ) as rec:
            out = run_ensemble(
                _frame_or_skip, data, list, who="test", n_jobs=n_jobs, progress=False
            )
        assert len(rec) == 1
        assert out == [176000, 176000]


def test_runner_with_every_frame_skipped(frames):
    func = functools.partial(lambda k, s: skip(s, "no use"))
    with pytest.raises(
        cn.DataError, match=r"test has no frame to use: no use \(frames 176000, 180000\)"
    ):
        run_ensemble(func, frames, list, who="test", progress=False)
    with pytest.warns(cn.SkippedFramesWarning, match="0 frames remain"):
        assert run_ensemble(func, frames, list, who="test", progress=False, on_empty=len) == 2


# force_distribution (analysis/_distributions.py, not this item) still divides fn by <fn> = 0 with NumPy
@pytest.mark.filterwarnings("ignore:invalid value encountered in divide:RuntimeWarning")
def test_all_zero_forces_report_runs_the_geometric_statistics(frames):
    # item 13: was a ZeroDivisionError in the force paths
    zero = [_zero_forces(s) for s in frames]
    with pytest.warns(
        cn.SkippedFramesWarning,
        match=r"all fn = 0 \(<fn> = 0: F / <fn> undefined\) "
        r"\(frames 176000, 180000\); 0 frames remain",
    ):
        rep = build_report(zero, progress=False, n_boot=5)
    s = rep.summary
    r_star = [cn.LinearityNetwork(f).threshold() for f in frames]
    assert s["r_star_mean"] == pytest.approx(
        np.mean(r_star)
    )  # geometric: the forces do not matter
    assert np.isnan(s["F_star_rel_mean"]) and np.isnan(s["r_m_at_F_star"])
    assert len(rep.tables["max_linearity_path"]) == 0
    pd.testing.assert_frame_equal(
        rep.tables["percolation"][["r", "P", "S", "S_site", "N"]],
        cn.percolation(frames, r=rep.tables["percolation"]["r"]).to_frame()[
            ["r", "P", "S", "S_site", "N"]
        ],
    )


def _summary(**kw):
    s = {
        "contactnet_version": "0",
        "frames": 9,
        "dim": 3,
        "particles_per_frame": 100,
        "seed": 0,
        "seed_fraction": 0.1,
        "r_star_mean": 0.9,
        "r_star_median": 0.9,
        "r_star_std": 0.01,
        "r_c": 0.907,
        "r_c_method": "m",
        "r_c_bootstrap_std": 0.01,
        "r_c_ci95": [0.93, 0.98],
        "r_analysis": 0.9,
        "P_at_r_analysis": 0.5,
        "fn_mean_all": 1.0,
        "C_F_power_a": 1.0,
        "C_F_power_b": -1.0,
        "spanning_axes": ["z"],
        "free_surface_axes": [],
        "F_star_rel_mean": 1.0,
        "r_m_at_F_star": 0.1,
        "frames_used": list(range(9)),
        "frames_spanning_at_r0": 9,
        "frames_in_input": 9,
        "frame_selection": "all frames",
        "frames_left_out": [],
    }
    s.update(kw)
    return Report(s)


def test_report_prints_no_interval_beside_n_a():
    ok = _summary_md(_summary(), [], "x")
    assert (
        "| critical linearity r_c | 0.907 |" in ok
        and "| r_c 95 % bootstrap interval | [0.93, 0.98] |" in ok
    )
    na = _summary_md(_summary(r_c=float("nan")), [], "x")
    assert "| critical linearity r_c | n/a |" in na
    assert "| r_c 95 % bootstrap interval | n/a |" in na
    assert "| r_c bootstrap standard error (over frames) | n/a |" in na
    assert "0.93" not in na


def test_mean_force_says_why_with_all_forces_zero():
    # every fn = 0: F̄n/<Fn> is 0/0 at every r, so r_c is undefined, and the reason says so
    # (it used to name R_g, which does not depend on the forces)
    snaps = []
    for s in cn.datasets.load("lammps-compress-2d"):
        c = s.contacts.copy()
        c[["fn", "ft"]] = 0.0
        snaps.append(
            cn.Snapshot(
                s.particles,
                c.drop(columns=["fx", "fy", "fz"], errors="ignore"),
                s.box,
                frame=s.frame,
            )
        )
    mf = cn.mean_force(snaps, null=2, n_boot=5)
    assert np.isnan(mf.r_c)
    assert "every normal force is zero" in mf.r_c_reason
