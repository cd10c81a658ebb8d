"""No contactnet command or writer loses a user's file, and concurrent writers never mix.

docs/safety.md describes the rules these tests hold the package to.
"""

import glob
import json
import logging
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import _report
from contactnet._atomic import MARKER, atomic_directory, check_output, clean_stale
from contactnet.cli import main
from contactnet.errors import OutputError, OutputLockedError

SAMPLE = Path(cn.datasets.path("lammps-compress-2d"))
OPTS = cn.datasets.options("lammps-compress-2d")
ENV = {**os.environ, "PYTHONPATH": str(Path(cn.__file__).parents[1])}


@pytest.fixture
def run_dir(tmp_path):
    """A user's run folder: the dumps, the input script and a thesis beside them."""
    d = tmp_path / "run"
    d.mkdir()
    for f in (SAMPLE, Path(OPTS["particles"]), Path(OPTS["input_script"])):
        shutil.copy(f, d / f.name)
    (d / "thesis.tex").write_bytes(b"\\chapter{Results}\n" * 100)
    return d


def _inputs(d):
    return [
        str(d / SAMPLE.name),
        "--particles",
        str(d / Path(OPTS["particles"]).name),
        "--input-script",
        str(d / Path(OPTS["input_script"]).name),
        "--walls",
        "types:2",
    ]


def _snapshot(d: Path):
    return {p.relative_to(d): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture
def no_analysis(monkeypatch):
    """Fail the test if the analysis starts: refusals must come before any work."""

    def boom(*a, **k):
        raise AssertionError("the analysis ran before the output was checked")

    monkeypatch.setattr(_report, "build_report", boom)


# ------------------------------------------------------------ the output rule
@pytest.mark.parametrize("flag", [[], ["--overwrite"]])
def test_analyze_never_deletes_a_foreign_directory(tmp_path, capsys, no_analysis, flag):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_bytes(b"three years of work\x00\xff")
    assert main(["analyze", str(SAMPLE), "-o", str(out), "--no-progress", *flag]) == 1
    err = capsys.readouterr().err
    assert "not a contactnet" in err and "never deletes" in err
    assert "overwrite=True" not in err
    assert (out / "thesis.tex").read_bytes() == b"three years of work\x00\xff"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


@pytest.mark.parametrize("command", ["analyze", "export-vtk", "ingest"])
@pytest.mark.parametrize("where", ["input folder", "parent of inputs", ".", "..", "an input"])
def test_output_naming_the_inputs_or_cwd_is_refused_before_work(
    run_dir, monkeypatch, capsys, no_analysis, command, where
):
    out = {
        "input folder": str(run_dir),
        "parent of inputs": str(run_dir.parent),
        ".": ".",
        "..": "..",
        "an input": str(run_dir / SAMPLE.name),
    }[where]
    monkeypatch.chdir(run_dir)
    before = _snapshot(run_dir.parent)
    argv = [command, *_inputs(run_dir), "-o", out, "--overwrite"]
    if command == "analyze":
        argv.append("--no-progress")
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert f"contactnet {command}: error: Cannot write" in err
    assert _snapshot(run_dir.parent) == before


def test_the_same_rule_holds_for_ingest_export_and_to_parquet(tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    for argv in (
        [
            "ingest",
            str(SAMPLE),
            "--particles",
            OPTS["particles"],
            "--input-script",
            OPTS["input_script"],
            "-o",
            str(foreign),
            "--overwrite",
            "--no-progress",
        ],
        [
            "export-vtk",
            str(SAMPLE),
            "--particles",
            OPTS["particles"],
            "--input-script",
            OPTS["input_script"],
            "-o",
            str(foreign),
            "--overwrite",
        ],
    ):
        assert main(argv) == 1
        assert "not a contactnet" in capsys.readouterr().err
    with pytest.raises(OutputError, match="never deletes") as e:
        cn.datasets.load("lattice-2d").to_parquet(foreign, overwrite=True)
    assert isinstance(e.value, FileExistsError)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    assert (foreign / "notes.txt").read_text() == "keep me"


def test_rgg_scaling_follows_the_output_rule(tmp_path, capsys):
    argv = [
        "rgg-scaling",
        "--sizes",
        "8",
        "10",
        "12",
        "--configs",
        "6",
        "--stats",
        "3",
        "--n-boot",
        "20",
    ]
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "estimates.csv").write_text("my own table")
    assert main([*argv, "--out", str(foreign), "--overwrite"]) == 1
    assert "never deletes or replaces" in capsys.readouterr().err
    assert (foreign / "estimates.csv").read_text() == "my own table"
    out = tmp_path / "fss"
    assert main([*argv, "--out", str(out)]) == 0
    written = sorted(p.name for p in out.iterdir())
    assert {"estimates.csv", "sizes.csv", "collapse.parquet", "per_config.parquet", MARKER} <= set(
        written
    )
    first = _snapshot(out)
    assert main([*argv, "--out", str(out)]) == 1  # no silent overwrite
    assert "Pass --overwrite" in capsys.readouterr().err and _snapshot(out) == first
    assert main([*argv, "--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fss",
        "mine",
    ]  # no temporary, no lock left


def test_a_previous_output_is_replaced_only_with_overwrite(tmp_path, capsys):
    out = tmp_path / "vtk"
    argv = [
        "export-vtk",
        str(SAMPLE),
        "--particles",
        OPTS["particles"],
        "--input-script",
        OPTS["input_script"],
        "-o",
        str(out),
        "--frames",
        str(cn.read(SAMPLE, **OPTS).frames[0]),
    ]
    assert main(argv) == 0
    assert json.loads((out / MARKER).read_text())["kind"] == "vtk"
    first = _snapshot(out)
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Pass --overwrite to replace it" in err and "overwrite=True" not in err
    assert _snapshot(out) == first
    assert main([*argv, "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "vtk"
    ]  # no temporary, no old copy, no lock
    # a contactnet output of another kind is not replaced either
    ds_dir = tmp_path / "ds"
    cn.datasets.load("lattice-2d").to_parquet(ds_dir)
    assert main([*argv[:-4], "-o", str(ds_dir), "--overwrite"]) == 1
    assert "holds a contactnet dataset" in capsys.readouterr().err


def test_failed_replacement_keeps_the_old_output(tmp_path, monkeypatch):
    out = tmp_path / "o"
    with atomic_directory(out, kind="report") as d:
        (d / "a.txt").write_text("old")
    real = os.rename
    calls = []

    def flaky(a, b):
        calls.append((a, b))
        if len(calls) == 2:  # the new directory into place
            raise OSError("injected")
        return real(a, b)

    monkeypatch.setattr(os, "rename", flaky)
    with (
        pytest.raises(OSError, match="injected"),
        atomic_directory(out, kind="report", overwrite=True) as d,
    ):
        (d / "a.txt").write_text("new")
    monkeypatch.undo()
    assert (out / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_symlink_and_file_outputs_are_refused(tmp_path):
    (tmp_path / "target").mkdir()
    (tmp_path / "target" / "x").write_text("x")
    (tmp_path / "link").symlink_to(tmp_path / "target")
    (tmp_path / "file").write_text("f")
    for name in ("link", "file"):
        with (
            pytest.raises(OutputError),
            atomic_directory(tmp_path / name, kind="report", overwrite=True),
        ):
            pass
    assert (tmp_path / "target" / "x").read_text() == "x" and (
        tmp_path / "file"
    ).read_text() == "f"


# ------------------------------------------------------ files given as flags
@pytest.mark.parametrize("command", ["analyze", "export-vtk", "ingest", "info"])
@pytest.mark.parametrize("flag", ["--particles", "--input-script"])
def test_a_directory_as_a_file_flag_is_a_clear_error(tmp_path, capsys, no_analysis, command, flag):
    argv = [command, str(SAMPLE), flag, str(tmp_path)]
    if command != "info":
        argv += ["-o", str(tmp_path / "out")]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert f"{flag} must name a file" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------- locking
def _slow_writer(path, n_frames, ready, extra=""):
    return textwrap.dedent(f"""
        import time, pandas as pd, contactnet as cn
        from pathlib import Path
        def frames():
            for f in range({n_frames}):
                p = pd.DataFrame({{"id": [1, 2], "x": [0.0, 0.9], "y": [0.0, 0.0], "radius": [0.5, 0.5]}})
                yield cn.Snapshot.from_pandas(p, pd.DataFrame({{"i": [1], "j": [2]}}), cn.Box([-1, -1], [2, 2]),
                                              frame=f)
                if f == 2:
                    Path({str(ready)!r}).write_text("go")
                time.sleep(0.02)
        cn.Dataset.from_snapshots(frames(), path={str(path)!r}, overwrite=True{extra})
    """)


def _wait_for(path, proc, seconds=60):
    t0 = time.monotonic()
    while not path.exists() and proc.poll() is None and time.monotonic() - t0 < seconds:
        time.sleep(0.02)
    assert path.exists(), "writer did not start"


@pytest.mark.parametrize("existing", [False, True])
def test_second_writer_fails_clearly_and_the_dataset_is_one_complete_write(tmp_path, existing):
    path = tmp_path / "d"
    if existing:
        cn.datasets.load("lattice-2d").to_parquet(path)
    ready = tmp_path / "ready"
    proc = subprocess.Popen([sys.executable, "-c", _slow_writer(path, 60, ready)], env=ENV)
    try:
        _wait_for(ready, proc)
        with pytest.raises(OutputLockedError, match=rf"pid {proc.pid}") as e:
            cn.datasets.load("lattice-2d").to_parquet(path, overwrite=True)
        assert isinstance(e.value, BlockingIOError)
        if existing:
            with pytest.raises(OutputLockedError):
                p = pd.DataFrame(
                    {"id": [1, 2], "x": [0.0, 0.9], "y": [0.0, 0.0], "radius": [0.5, 0.5]}
                )
                cn.open(path).append(
                    cn.Snapshot.from_pandas(p, None, cn.Box([-1, -1], [2, 2]), frame=99)
                )
    finally:
        assert proc.wait(timeout=120) == 0
    ds = cn.open(path).validate()
    assert ds.frames.tolist() == list(range(60))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "ready"]


def test_concurrent_cli_ingests_leave_exactly_one_complete_dataset(tmp_path):
    out = tmp_path / "ds"
    argv = [
        sys.executable,
        "-m",
        "contactnet",
        "ingest",
        str(SAMPLE),
        "--particles",
        OPTS["particles"],
        "--input-script",
        OPTS["input_script"],
        "-o",
        str(out),
        "--no-progress",
    ]
    n_frames = len(cn.read(SAMPLE, **OPTS))
    for overwrite in ([], ["--overwrite"], ["--overwrite"]):
        procs = [
            subprocess.Popen(
                argv + overwrite,
                env=ENV,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for _ in range(2)
        ]
        results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
        for p in procs:
            p.stdout.close()
            p.stderr.close()
        for rc, err in results:
            assert rc in (0, 1), err
            if rc:
                assert "is writing" in err or "already exists" in err, err
                assert "Traceback" not in err and "OSError" not in err, err
        assert any(rc == 0 for rc, _ in results) or overwrite == []
        ds = cn.open(out).validate()
        assert len(ds) == n_frames
        parts = [p for p in out.iterdir() if p.name.startswith("part-")]
        assert len(parts) == 2  # only the parts of the one write the manifest names
        assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


# ------------------------------------------------- temporaries of dead writers
def _dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _fake_temporary(out: Path, pid: int, host=None):
    import socket

    tmp = out.parent / f".{out.name}.tmp-0123456789abcdef"
    tmp.mkdir()
    (tmp / MARKER).write_text(
        json.dumps({"kind": "dataset", "pid": pid, "host": host or socket.gethostname()})
    )
    (tmp / "part-x.particles.parquet").write_bytes(b"half written")
    return tmp


def test_temporary_of_a_dead_writer_is_removed_by_the_next_write(tmp_path):
    out = tmp_path / "d"
    tmp = _fake_temporary(out, _dead_pid())
    cn.datasets.load("lattice-2d").to_parquet(out)
    assert not tmp.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_temporary_of_a_live_or_unknown_writer_is_left_and_reported(tmp_path, caplog):
    out = tmp_path / "d"
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        tmp = _fake_temporary(out, live.pid)
        with caplog.at_level(logging.WARNING, logger="contactnet._atomic"):
            cn.datasets.load("lattice-2d").to_parquet(out)
        assert tmp.exists() and "may still be running" in caplog.text
        shutil.rmtree(tmp)
        tmp = _fake_temporary(out, _dead_pid(), host="another-host")
        assert clean_stale(out) == [] and tmp.exists()
    finally:
        live.kill()
        live.wait()


def test_kill_9_during_a_new_ingest_leaves_nothing_after_the_next_write(tmp_path):
    import signal

    path = tmp_path / "d"
    ready = tmp_path / "ready"
    proc = subprocess.Popen([sys.executable, "-c", _slow_writer(path, 10**6, ready)], env=ENV)
    try:
        _wait_for(ready, proc)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    ready.unlink()
    left = [p.name for p in tmp_path.iterdir()]
    assert not path.exists() and any(n.startswith(".d.tmp-") for n in left)
    cn.datasets.load("lattice-2d").to_parquet(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]
    assert len(cn.open(path).validate()) == 3


def test_writer_killed_between_its_renames_gets_the_old_output_back(tmp_path):
    out = tmp_path / "d"
    cn.datasets.load("lattice-2d").to_parquet(out)
    os.rename(out, tmp_path / ".d.old-0123")  # as if killed after the first rename
    clean_stale(out)
    assert len(cn.open(out)) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


# ------------------------------------------------------------ report content
def _fake_report():
    nan = float("nan")
    summary = {
        "contactnet_version": cn.__version__,
        "frames": 2,
        "frames_in_input": 2,
        "frames_used": [0, 1],
        "frames_left_out": [],
        "frame_selection": "all frames",
        "dim": 2,
        "particles_per_frame": 10,
        "contacts_first_frame": 5,
        "seed": 0,
        "seed_fraction": 0.1,
        "free_surface_axes": [],
        "r_star_mean": nan,
        "r_star_median": nan,
        "r_star_std": np.float64("nan"),
        "frames_spanning_at_r0": 0,
        "r_c": nan,
        "r_c_method": "test",
        "r_c_bootstrap_std": nan,
        "r_c_ci95": [nan, float("inf")],
        "r_analysis": 0.6,
        "P_at_r_analysis": 0.0,
        "fn_mean_all": 1.0,
        "C_F_power_a": nan,
        "C_F_power_b": nan,
        "spanning_axes": [],
        "F_star_rel_mean": nan,
        "r_m_at_F_star": nan,
    }
    return _report.Report(summary, {"percolation": pd.DataFrame({"r": [0.5], "P": [nan]})})


def _strict(text):
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_summary_json_and_cli_line_are_strict_json(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(_report, "_figures", lambda report, out, *args, **kwargs: ([], {}))
    monkeypatch.setattr(_report, "build_report", lambda ds, **kw: _fake_report())
    out = tmp_path / "rep"
    assert main(["analyze", "-o", str(out), "--no-progress"]) == 0
    s = _strict((out / "summary.json").read_text())
    assert s["r_c"] is None and s["r_c_ci95"] == [None, None] and s["r_analysis"] == 0.6
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert _strict(line)["r_c"] is None
    # and a second analyze replaces the report only with --overwrite
    assert main(["analyze", "-o", str(out), "--no-progress"]) == 1
    assert "Pass --overwrite" in capsys.readouterr().err
    assert main(["analyze", "-o", str(out), "--no-progress", "--overwrite"]) == 0


def test_input_names_are_escaped_in_summary_md(tmp_path, monkeypatch):
    monkeypatch.setattr(_report, "_figures", lambda report, out, *args, **kwargs: ([], {}))
    evil = "run_<img src=x onerror=alert(1)>`|*.dump"
    out = _report.write_report(_fake_report(), tmp_path / "rep", source=evil)
    md = (out / "summary.md").read_text()
    assert "<img" not in md and "&lt;img" in md
    assert "`|" not in md
    line = next(ln for ln in md.splitlines() if ln.startswith("Input:"))
    assert line.count("|") == line.count("\\|")  # no table cell opened by the name
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<img" not in page and "run_&lt;img src=x onerror=alert(1)&gt;`|*.dump" in page


def _yade_exports(d):
    """The bundled YADE sample's per-frame exports (two frames), copied into ``d``: the
    layout YADE writes, every frame's files side by side in one folder."""
    opts = cn.datasets.options("yade-compress-2d")
    for pattern in (str(cn.datasets.path("yade-compress-2d")), opts["particles"]):
        for f in glob.glob(pattern):
            shutil.copy(f, d)
    return ["yade2d.*.intrs.csv", "--particles", "yade2d.*.spheres.txt"]


def test_glob_inputs_are_their_files_so_an_output_beside_them_is_written(
    tmp_path, monkeypatch, capsys
):
    """`contactnet ingest 'yade2d.*.intrs.csv' --particles 'yade2d.*.spheres.txt' -o run.cnet`
    in the export folder: the patterns name files, so a new folder beside them is safe
    (it was refused as "inside the input directory"); the frames are those of cn.read."""
    monkeypatch.chdir(tmp_path)
    args = _yade_exports(tmp_path)
    before = _snapshot(tmp_path)
    assert main(["ingest", *args, "-o", "run.cnet", "--no-progress"]) == 0
    capsys.readouterr()
    assert {p for p in _snapshot(tmp_path) if p.parts[0] != "run.cnet"} == set(before)
    assert all(_snapshot(tmp_path)[p] == b for p, b in before.items())  # inputs untouched
    got, want = list(cn.open("run.cnet")), list(cn.read(args[0], particles=args[2]))
    assert [s.frame for s in got] == [s.frame for s in want] and len(got) == 2
    for a, b in zip(got, want):
        pd.testing.assert_frame_equal(a.contacts, b.contacts)


@pytest.mark.parametrize(
    "out, message",
    [
        (".", "current directory"),  # the folder of the matched files
        ("yade2d.1.intrs.csv", "matches it"),  # the next run's glob would read it
    ],
)
def test_glob_inputs_still_refuse_their_folder_and_what_they_match(
    tmp_path, monkeypatch, capsys, out, message
):
    monkeypatch.chdir(tmp_path)
    args = _yade_exports(tmp_path)
    before = _snapshot(tmp_path)
    assert main(["ingest", *args, "-o", out, "--no-progress"]) == 1
    assert message in capsys.readouterr().err
    assert _snapshot(tmp_path) == before


def test_a_recursive_glob_input_is_its_whole_folder(tmp_path):
    (tmp_path / "runs").mkdir()
    with pytest.raises(OutputError, match="inside the input directory"):
        check_output(
            tmp_path / "runs" / "out", kind="dataset", inputs=[f"{tmp_path}/runs/**/*.csv"]
        )
    assert check_output(tmp_path / "out", kind="dataset", inputs=[f"{tmp_path}/runs/**/*.csv"])
