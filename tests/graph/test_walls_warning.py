"""No walls on a side of an axis: r* stays -inf, but never silently (issue item 15)."""

import warnings

import numpy as np
import pytest

import contactnet as cn
from contactnet._report import complete_free_surface


def _no_walls(snap):
    """The frame as read without walls=: every particle a grain."""
    return cn.Snapshot(snap.particles.assign(wall=False), snap.contacts, snap.box, snap.frame)


@pytest.fixture(scope="module")
def walled():
    return list(cn.datasets.load("lammps-compress-2d"))


def test_forgotten_walls_warn_once_per_call(walled):
    net = cn.LinearityNetwork(_no_walls(walled[0]))
    with pytest.warns(cn.NoWallsWarning) as rec:
        assert net.threshold() == -np.inf
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert "frame 176000 has no wall particles on either side of x and either side of y" in msg
    assert 'walls="auto"' in msg and "walls={" in msg and "with_wall_sides" in msg
    assert rec[0].message.frame == 176000 and rec[0].message.missing == {"x": "both", "y": "both"}
    with pytest.warns(cn.NoWallsWarning, match="either side of y") as rec:
        assert net.threshold("y") == -np.inf
    assert len(rec) == 1 and "side of x" not in str(rec[0].message)
    with pytest.warns(cn.NoWallsWarning) as rec:
        assert net.thresholds() == {0: -np.inf, 1: -np.inf}
    assert len(rec) == 1
    with pytest.warns(cn.NoWallsWarning):
        assert net.threshold(criterion="cluster") == -np.inf


def test_walled_frames_do_not_warn(walled):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        net = cn.LinearityNetwork(walled[0])
        assert np.isfinite(net.threshold()) and all(
            np.isfinite(v) for v in net.thresholds().values()
        )


def test_floor_only_silo():
    snap = cn.datasets.load("lammps-settle-3d")[-1]
    net = cn.LinearityNetwork(snap)
    with pytest.warns(cn.NoWallsWarning, match="no wall particles on the high side of z") as rec:
        assert net.threshold() == -np.inf
    assert len(rec) == 1 and rec[0].message.missing == {"z": "high"}
    # the free-surface option of contactnet analyze gives it a top: a value, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(cn.LinearityNetwork(complete_free_surface(snap)[0]).threshold())


def test_silo_with_side_walls_warns_only_for_the_axis_asked():
    snap = cn.datasets.load("dem-silo-2d")[0]  # side walls on x, a floor on y
    net = cn.LinearityNetwork(snap)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.isfinite(
            net.threshold()
        )  # spanning x counts (axis=None): the -inf of y does not matter
    with pytest.warns(cn.NoWallsWarning, match="the high side of y"):
        assert net.threshold("y") == -np.inf


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_ensemble_warns_once_naming_the_frames(walled, n_jobs):
    data = [_no_walls(s) for s in walled] + walled[:1]
    with pytest.warns(cn.NoWallsWarning) as rec:
        res = cn.percolation(data, r=[0.3, 0.6], n_jobs=n_jobs, progress=False)
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert msg.startswith("percolation: 2 of 3 frames have no wall particles")
    assert "either side of x in frames 176000, 180000" in msg
    assert res.thresholds[:2].tolist() == [-np.inf, -np.inf] and np.isfinite(res.thresholds[2])
