"""Walls and free surfaces through the Python API and the CLI: one rule (docs/definitions.md §5)."""

import json
import warnings

import numpy as np
import pytest

import contactnet as cn
from contactnet._cli._common import parse_walls
from contactnet._frames import parse_id_list, select_frames, static_frames
from contactnet.cli import main


def _opts(name):
    return dict(cn.datasets.options(name))


def test_default_walls_are_auto_and_false_means_none():
    name = "lammps-settle-3d"
    o = _opts(name)
    o.pop("walls")
    path = cn.datasets.path(name)
    default = cn.read(path, **o)
    auto = cn.read(path, walls="auto", **o)
    assert [int(s.particles.wall.sum()) for s in default] == [
        int(s.particles.wall.sum()) for s in auto
    ]
    assert int(default[-1].particles.wall.sum()) == 36
    assert not any(s.particles.wall.any() for s in cn.read(path, walls=False, **o))
    assert not any(s.particles.wall.any() for s in cn.read(path, walls=None, **o))


@pytest.mark.parametrize("name", ["lammps-settle-3d", "liggghts-settle-3d", "dem-silo-3d"])
def test_free_surface_gives_the_thresholds_of_analyze(tmp_path, name):
    ds = cn.read(cn.datasets.path(name), free_surface="auto", **_opts(name))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cn.NoWallsWarning)
        api = np.array([cn.LinearityNetwork(s).threshold() for s in ds])
    assert np.isfinite(api[-1])
    top = cn.read(cn.datasets.path(name), free_surface="top", **_opts(name))
    with warnings.catch_warnings():
        warnings.simplefilter("error", cn.NoWallsWarning)
        assert cn.LinearityNetwork(top[-1]).threshold() == pytest.approx(api[-1])
    out = tmp_path / "rep"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cn.ContactnetWarning)
        assert (
            main(
                [
                    "analyze",
                    str(cn.datasets.path(name)),
                    *_cli_opts(name),
                    "-o",
                    str(out),
                    "--no-progress",
                ]
            )
            == 0
        )
    import pandas as pd

    cli = pd.read_parquet(out / "thresholds.parquet").set_index("frame")[
        "r_star"
    ]  # frames with grain contacts
    assert len(cli) >= 1
    np.testing.assert_allclose(
        cli.to_numpy(), pd.Series(api, index=ds.frames).loc[cli.index].to_numpy()
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["free_surface_axes"] == ["z"] and summary["frames_used"] == ds.frames.tolist()


def _cli_opts(name):
    o = _opts(name)
    args = []
    for k in ("format", "particles", "input_script"):
        if o.get(k):
            args += [f"--{k.replace('_', '-')}", str(o[k])]
    if isinstance(o.get("walls"), dict):
        args += [
            "--walls",
            ";".join(f"{k}:{','.join(map(str, v))}" for k, v in o["walls"].items()),
        ]
    elif o.get("walls"):
        args += ["--walls", o["walls"]]
    if o.get("wall_contacts"):
        wc = o["wall_contacts"]
        args += ["--wall-contacts", *(map(str, wc) if isinstance(wc, list | tuple) else [str(wc)])]
    return args


def test_no_free_surface_still_warns():
    snap = cn.datasets.load("lammps-settle-3d")[-1]
    assert snap.free_surfaces("auto") == {"z": "high"}
    assert snap.free_surfaces(None) == {}
    with pytest.warns(cn.NoWallsWarning, match="free_surface"):
        assert cn.LinearityNetwork(snap).threshold() == -np.inf
    with pytest.raises(ValueError, match="free_surface"):
        snap.free_surfaces("sideways")
    with pytest.raises(cn.ParameterError, match="free_surface"):
        cn.read(cn.datasets.path("lattice-2d"), free_surface={"q": "high"})


def test_free_side_in_with_wall_sides():
    snap = cn.datasets.load("lammps-settle-3d")[-1]
    lo, _ = snap.wall_sides()[2]
    a = snap.with_wall_sides({"z": (lo, "free")})
    b = snap.with_free_surface("top")
    for x, y in zip(a.wall_sides()[2], b.wall_sides()[2], strict=True):
        np.testing.assert_array_equal(np.sort(x), np.sort(y))


def test_id_ranges():
    assert parse_id_list("3,5-8", "--frames") == [3, 5, 6, 7, 8]
    assert parse_walls("ids:1000-1003,7;types:2") == {
        "ids": [1000, 1001, 1002, 1003, 7],
        "types": [2],
    }
    assert parse_walls("none") is False and parse_walls("auto") == "auto"
    for bad in ("8-5", "a-b", ","):
        with pytest.raises(cn.ParameterError):
            parse_id_list(bad, "--frames")


def test_info_walls_prints_the_wall_sides(capsys):
    name = "dem-silo-3d"
    assert main(["info", str(cn.datasets.path(name)), "--walls"]) == 0
    out = capsys.readouterr().out
    snap = cn.datasets.load(name)[0]
    done = snap.with_free_surface("auto")
    p = done.particles.set_index("id")
    for ax, (lo, hi) in done.wall_sides().items():
        a = "xyz"[ax]
        c = p.loc[lo, a].to_numpy()
        assert f"low: {len(lo)} wall particles, {a} {c.min():.4g} to {c.max():.4g}" in out
        kind = "free surface" if a == "z" else "wall"
        c = p.loc[hi, a].to_numpy()
        assert f"high: {len(hi)} {kind} particles, {a} {c.min():.4g} to {c.max():.4g}" in out


def test_static_frames_and_selection():
    ds = cn.datasets.load("liggghts-settle-3d")
    st = static_frames(ds)
    assert st["criterion"].iloc[0] == "force"
    assert st["static"].tolist() == [False, False, False, True, True]
    sub, rec = select_frames(ds, static=True)
    assert rec["frames_used"] == [90000, 120000] and len(sub) == 2
    assert rec["frames_left_out"][0] == {"frame": 0, "reason": "no grain contacts"}
    sub, rec = select_frames(ds, frames=[30000, 60000, 90000], last=2)
    assert rec["frames_used"] == [60000, 90000]
    st = static_frames(cn.datasets.load("lammps-settle-3d"))
    assert st["criterion"].iloc[0] == "velocity" and st["static"].tolist() == [
        False,
        False,
        False,
        True,
        True,
    ]


def test_analyze_static_records_the_frames(tmp_path):
    out = tmp_path / "rep"
    name = "lammps-settle-3d"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cn.ContactnetWarning)
        assert (
            main(
                [
                    "analyze",
                    str(cn.datasets.path(name)),
                    *_cli_opts(name),
                    "--static",
                    "-o",
                    str(out),
                    "--no-progress",
                ]
            )
            == 0
        )
    s = json.loads((out / "summary.json").read_text())
    assert s["frames_used"] == [150000, 200000] and s["frames"] == 2
    assert [g["frame"] for g in s["frames_left_out"]] == [0, 50000, 100000]
    md = (out / "summary.md").read_text()
    assert "Frames used (2 of 5" in md and "frame 0 left out: no grain contacts" in md
