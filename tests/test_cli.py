import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet.cli import main


def test_info_on_bundled_sample_prints_the_dataset(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    snap = cn.datasets.load("lattice-2d")[0]
    assert "frames: 3" in out
    assert (
        f"particles per frame: {snap.n_particles} (wall particles {int(snap.particles.wall.sum())})"
        in out
    )
    assert f"contacts per frame: {snap.n_contacts}" in out
    assert "dimension: 2" in out and "periodic: none" in out
    assert "engine: contactnet (hand-built)" in out


def test_info_counts_frames_without_particles_or_contacts(capsys, tmp_path):
    # frames of different sizes, one without particles and two without contacts, on disk: the
    # ranges printed are those of the frames, counted here one by one
    rng = np.random.default_rng(4)
    snaps = []
    for f, n in enumerate([30, 0, 12, 45, 20]):
        p = pd.DataFrame(
            {
                "id": np.arange(1, n + 1),
                "x": rng.uniform(0, 10, n),
                "y": rng.uniform(0, 10, n),
                "radius": 0.5,
                "wall": np.arange(n) < f,
            }
        )
        m = 0 if f in (1, 2) else n - 1
        c = pd.DataFrame(
            {"i": np.arange(1, m + 1), "j": np.arange(2, m + 2), "fn": 1.0, "ft": 0.0}
        )
        snaps.append(cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [10, 10]), frame=10 * f))
    cn.Dataset(snaps).to_parquet(tmp_path / "d")
    assert main(["info", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    walls = [int(s.particles["wall"].sum()) for s in snaps]
    assert f"particles per frame: 0-45 (wall particles {min(walls)}-{max(walls)})" in out
    assert "contacts per frame: 0-44" in out


def test_info_on_a_path(capsys):
    assert main(["info", str(cn.datasets.path("lattice-2d"))]) == 0
    assert "frame ids: 0, 1, 2" in capsys.readouterr().out


def test_info_unknown_format_lists_known_formats(capsys, tmp_path):
    f = tmp_path / "x.dat"
    f.write_text("hello\n")
    assert main(["info", str(f)]) == 1
    err = capsys.readouterr().err
    assert "Cannot detect the format" in err and "parquet" in err and "format=" in err
    assert main(["info", str(f), "--format", "nope"]) == 1
    assert "Unknown format 'nope'" in capsys.readouterr().err


def test_missing_file_is_a_clear_error(capsys, tmp_path):
    assert main(["info", str(tmp_path / "missing.dump")]) == 1
    assert "No such file" in capsys.readouterr().err


def test_version_and_console_entry_point():
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    r = subprocess.run(
        [sys.executable, "-m", "contactnet", "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert r.stdout.strip() == f"contactnet {cn.__version__}"
