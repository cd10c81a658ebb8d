"""`contactnet analyze` end to end: files written, numbers equal to the Python API."""

import json
import math
import os
import warnings

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet._report import build_report, complete_free_surface, write_report
from contactnet.cli import main

FIGURES = [
    "percolation_probability",
    "cluster_size",
    "mean_force",
    "force_correlation",
    "force_distribution",
    "orientation",
    "force_chains",
]
TABLES = [
    "percolation",
    "thresholds",
    "mean_force",
    "force_correlation",
    "force_correlation_fits",
    "force_distribution",
    "orientation",
    "max_linearity_path",
]


def test_default_run_on_bundled_sample_matches_api(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["analyze", "-o", str(out), "--no-progress"]) == 0
    for f in FIGURES + ["max_linearity_path"]:
        assert (out / f"{f}.png").stat().st_size > 1000 and not (out / f"{f}.pdf").exists(), (
            f
        )  # PNG by default
    for t in TABLES:
        assert (out / f"{t}.parquet").exists() and (out / f"{t}.csv").exists(), t
    summary = json.loads((out / "summary.json").read_text())
    md = (out / "summary.md").read_text()

    ds = cn.datasets.load("lammps-compress-2d")
    mf = cn.mean_force(ds, seed=0)
    assert summary["r_c"] == pytest.approx(mf.r_c, abs=1e-12, nan_ok=True)
    assert summary["r_c_reason"] == mf.r_c_reason
    perc = cn.percolation(ds, seed=0)
    np.testing.assert_allclose(summary["r_star_mean"], perc.thresholds.mean())
    # the exact threshold of each frame, recomputed from the network directly
    direct = [cn.LinearityNetwork(s).threshold() for s in ds]
    np.testing.assert_allclose(summary["r_star_mean"], np.mean(direct))
    assert f"| critical linearity r_c | {mf.r_c:.4g} |" in md or not np.isfinite(mf.r_c)
    # the force statistics are computed where the frames percolate, and the report says where
    assert summary["P_at_r_analysis"] > 0
    assert f"r = {summary['r_analysis']:.4g}" in summary["r_c_method"] and "where P =" in md
    assert (
        f"| exact percolation threshold r*, mean over the frames that span | {np.mean(direct):.4g} |"
        in md
    )
    assert (
        f"| frames that span at some r (the others never do: r* = -inf, P = 0) | {len(direct)} |"
        in md
    )
    fc = cn.force_correlation(ds, summary["r_analysis"], seed=0)
    b = fc.fits[(fc.fits.model == "power") & (fc.fits.parameter == "b")].value.iloc[0]
    # summary.json writes null for an undefined fit (too few positive bins on this small sample)
    assert summary["C_F_power_b"] == (pytest.approx(b) if np.isfinite(b) else None)
    assert not list(tmp_path.glob(".report.tmp-*"))


@pytest.mark.parametrize(
    "name",
    [
        "liggghts-compress-2d",
        "yade-compress-2d",
        "lammps-settle-3d",
        "liggghts-settle-3d",
        "yade-settle-3d",
    ],
)
def test_report_on_each_engine_sample(tmp_path, name):
    ds = cn.datasets.load(name)
    if name in (
        "lammps-settle-3d",
        "liggghts-settle-3d",
    ):  # frame 0: no grain contacts yet, skipped
        with pytest.warns(cn.SkippedFramesWarning, match=r"frame 0\); 4 frames remain"):
            rep = build_report(ds, progress=False, n_boot=20)
    else:
        rep = build_report(ds, progress=False, n_boot=20)
    out = write_report(rep, tmp_path / name, source=name)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == len(ds)
    # thresholds computed independently, on the same completed wall sides (-inf, and a warning,
    # for a frame whose grains touch no wall)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cn.NoWallsWarning)
        direct = np.array(
            [cn.LinearityNetwork(complete_free_surface(s)[0]).threshold() for s in ds]
        )
    finite = direct[np.isfinite(direct)]
    if finite.size:
        assert summary["r_star_mean"] == pytest.approx(finite.mean())
    else:
        assert summary["r_star_mean"] is None  # strict JSON: NaN is written as null
    for f in FIGURES:
        assert (out / f"{f}.png").exists(), f
    assert "summary" not in {p.name for p in tmp_path.glob(".*")}


def test_r_c_falls_back_to_the_median_threshold_without_a_peak():
    from types import SimpleNamespace

    from contactnet._report import choose_r_c

    ds = cn.datasets.load("dem-isotropic-2d")
    perc = cn.percolation(ds, r=[0.5, 0.6, 0.7])
    no_peak = SimpleNamespace(
        r_c=float("nan"),
        r_c_reason="no local maximum stands out of the noise",
        r_c_interval=(float("nan"), float("nan")),
    )
    rc = choose_r_c(no_peak, perc)
    med = float(np.median(perc.thresholds[np.isfinite(perc.thresholds)]))
    assert math.isnan(rc["r_c"]) and med - 1e-4 < rc["r_analysis"] <= med
    assert "median threshold" in rc["r_c_method"] and "no local maximum" in rc["r_c_method"]
    assert rc["P_at_r_analysis"] >= 0.5


@pytest.mark.parametrize("r_star", [0.8682982376816323, 0.12345678, 0.5, 0.99999])
def test_the_median_threshold_is_rounded_down_so_that_half_the_frames_still_percolate(r_star):
    """Two identical static frames (a relaxed packing dumped twice, as a fresh LAMMPS run
    gave: r* = 0.8682982376816323 in both): rounding the median r* to 4 decimals up put the
    force statistics at 0.8683, above every r*, where P = 0."""
    from types import SimpleNamespace

    from contactnet._report import choose_r_c

    no_peak = SimpleNamespace(
        r_c=float("nan"), r_c_reason="no peak", r_c_interval=(float("nan"), float("nan"))
    )
    thr = np.array([r_star, r_star, -np.inf])
    perc = SimpleNamespace(
        thresholds=thr, threshold_table=pd.DataFrame({"n_particles": [280, 280, 280]})
    )
    rc = choose_r_c(no_peak, perc)
    assert r_star - 1e-4 < rc["r_analysis"] <= r_star
    assert rc["P_at_r_analysis"] == np.mean(thr >= rc["r_analysis"]) == pytest.approx(2 / 3)
    assert "no frame percolates" not in rc["r_c_method"]


def test_settled_bed_gets_a_free_surface():
    snap = cn.datasets.load("lammps-settle-3d")[-1]
    lo, hi = snap.wall_sides()[2]
    assert len(lo) > 0 and len(hi) == 0  # a floor only
    done, axes = complete_free_surface(snap)
    assert axes == ["z"]
    lo2, hi2 = done.wall_sides()[2]
    np.testing.assert_array_equal(np.sort(lo2), np.sort(lo))
    p = snap.particles
    grains = p[~p.wall]
    d = 2 * grains.radius.mean()
    want = grains.id[grains.z >= grains.z.max() - d].to_numpy()
    np.testing.assert_array_equal(np.sort(hi2), np.sort(want))


def test_bad_input_exits_nonzero_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "broken.dump"
    bad.write_text(
        "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n5\nITEM: BOX BOUNDS pp pp pp\n0 1\n"
    )
    out = tmp_path / "rep"
    assert main(["analyze", str(bad), "-o", str(out), "--no-progress"]) == 1
    assert "error" in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.glob(".rep*"))


def test_formats_option_writes_pdf_and_svg_too(tmp_path):
    out = tmp_path / "report"
    assert main(["analyze", "-o", str(out), "--no-progress", "--formats", "png,pdf,svg"]) == 0
    for f in FIGURES:
        for ext in ("png", "pdf", "svg"):
            assert (out / f"{f}.{ext}").stat().st_size > 1000, (f, ext)


def test_unknown_format_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["analyze", "-o", str(out), "--no-progress", "--formats", "png,gif"]) != 0
    assert "formats" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize(
    "name", ["lammps-settle-3d", "liggghts-settle-3d", "yade-settle-3d", "dem-silo-3d"]
)
def test_3d_report_figures_have_data_or_a_reason(tmp_path, name):
    import matplotlib

    matplotlib.use("Agg")
    from contactnet._report import _figure_specs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cn.ContactnetWarning)
        rep = build_report(cn.datasets.load(name), progress=False, n_boot=20)
    md = None
    for fname, _caption, draw in _figure_specs(rep):
        ax = draw()
        if isinstance(
            ax, str
        ):  # no data: the reason goes into summary.md instead of a blank figure
            md = md or (write_report(rep, tmp_path / name) / "summary.md").read_text()
            assert f"No {fname} figure: {ax}" in md
            continue
        drawn = [a for a in ax.figure.axes if a.lines or a.collections or a.containers]
        assert drawn, fname
        data = [np.asarray(ln.get_ydata(), float) for a in ax.figure.axes for ln in a.lines]
        assert any(np.isfinite(y).sum() >= 2 for y in data) or fname == "force_chains", fname
        matplotlib.pyplot.close(ax.figure)


def test_formats_none_writes_tables_now_and_figures_later(tmp_path):
    # lazily: no figure is drawn now; each figure can be drawn later from its table
    out = tmp_path / "rep"
    assert main(["analyze", "-o", str(out), "--no-progress", "--formats", "none"]) == 0
    assert not [p for p in out.iterdir() if p.suffix in (".png", ".pdf", ".svg")]
    md = (out / "summary.md").read_text()
    assert "No percolation_probability figure: not drawn (--formats none)" in md
    assert "<img" not in (out / "report.html").read_text()
    perc = pd.read_parquet(out / "percolation.parquet")
    ax = cn.plot.percolation_probability(perc)
    drawn = [np.asarray(line.get_ydata(), dtype=float) for line in ax.lines]
    assert any(y.shape == perc["P"].shape and np.allclose(y, perc["P"]) for y in drawn)


def _tables(out):
    return {f.name: pd.read_parquet(f) for f in sorted(out.glob("*.parquet"))}


def test_scheduler_and_n_jobs_give_the_serial_report(tmp_path, monkeypatch):
    """``--n-jobs 2``, ``--n-threads 2`` and ``--scheduler ADDRESS`` (a cluster started here) write the serial
    run's numbers, and the Dask workers read the dataset's frames themselves: no Snapshot is
    pickled in this process (client, scheduler and workers all live here)."""
    from dask_helpers import local_dask

    data = cn.datasets.load("lammps-settle-3d").to_parquet(tmp_path / "settle.cn", progress=False)
    base = [str(data.path), "--formats", "none", "--no-progress"]

    def run(name, *extra):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", cn.SkippedFramesWarning)  # frame 0: no contacts
            assert main(["analyze", *base, "-o", str(tmp_path / name), *extra]) == 0
        return json.loads((tmp_path / name / "summary.json").read_text()), _tables(tmp_path / name)

    serial, serial_tables = run("serial")
    assert serial["frames"] == 5 and serial["free_surface_axes"]  # the free-surface view

    def refuse(self, protocol):
        raise AssertionError("a Snapshot was pickled")

    monkeypatch.setattr(cn.Snapshot, "__reduce_ex__", refuse, raising=False)
    runs = {"n_jobs": run("n_jobs", "--n-jobs", "2"), "n_threads": run("t", "--n-threads", "2")}
    with local_dask(processes=False, protocol="tcp") as client:
        runs["dask"] = run("dask", "--scheduler", client.scheduler.address)
    for name, (summary, tables) in runs.items():
        assert summary == serial, name
        assert tables.keys() == serial_tables.keys()
        for t, table in tables.items():
            pd.testing.assert_frame_equal(table, serial_tables[t], obj=f"{name}: {t}")


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--scheduler", "local:0"], "local:N needs a number of workers"),
        (["--scheduler", "local:2", "--n-jobs", "2"], "exclude each other"),
    ],
)
def test_bad_scheduler_is_refused_before_any_work(tmp_path, capsys, flags, message):
    out = tmp_path / "report"
    assert main(["analyze", "-o", str(out), "--no-progress", *flags]) == 1
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_scheduler_local_n_starts_and_stops_a_cluster_of_n_workers():
    pytest.importorskip("dask.distributed")
    from contactnet._cli._common import dask_client, parse_scheduler

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=UserWarning, module="distributed")
        warnings.filterwarnings("ignore", category=ResourceWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        with dask_client(parse_scheduler("local:2")) as client:
            workers = client.scheduler_info()["workers"]
            assert len(workers) == 2
            assert all(w["nthreads"] == 1 for w in workers.values())
            # started without the nanny's MALLOC_TRIM_THRESHOLD_ (docs/dask.md), which the
            # nanny sets by default: a ContactnetWarning below would fail the test
            env = client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_")
            assert len(env) == 2 and set(env.values()) == {None}
            # the workers run the analyses: the counts are those of the frames
            ds = cn.datasets.load("lattice-2d")
            got = cn.map_configs(_contacts, ds, client=client)
        assert client.status == "closed"
    assert got == [s.n_contacts for s in ds]


def _contacts(index, snap):
    return snap.n_contacts
