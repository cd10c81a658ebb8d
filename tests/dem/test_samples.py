"""The bundled DEM samples are registered, load, and are what their descriptions say."""

import json
from pathlib import Path

import numpy as np
import pytest

import contactnet as cn

FOLDER = Path(cn.__file__).resolve().parent / "data_samples" / "dem"
NAMES = [e["name"] for e in json.loads((FOLDER / "samples.json").read_text())]


def test_samples_small():
    total = sum(f.stat().st_size for f in FOLDER.rglob("*") if f.is_file())
    assert total < 2_000_000


@pytest.mark.parametrize("name", NAMES)
def test_sample_loads_and_is_canonical(name):
    assert name in cn.datasets.names()
    ds = cn.datasets.load(name)
    assert len(ds) >= 1
    prov = ds.provenance
    assert prov["engine"] == "contactnet.dem"
    assert "make_samples.py" in prov["source_files"]
    for snap in ds:
        c = snap.contacts
        assert {"fx", "fy", "fz", "fn", "ft"} <= set(c.columns)
        assert len(c) > 0 and snap.particles["wall"].any()
        assert snap.wall_sides()  # walls sides are explicit (wall_side bits)
        snap.validate()


def test_isotropic_sample_is_static_at_paper_stress():
    ds = cn.datasets.load("dem-isotropic-2d")
    runs = ds.provenance["runs"]
    assert len(runs) == len(ds) == 8
    assert all(r["static"] for r in runs)
    assert all(r["parameters"]["stress"] == 2.45 for r in runs)
    phi = np.array([r["packing_fraction"] for r in runs])
    assert np.all((phi > 0.77) & (phi < 0.83))


@pytest.mark.parametrize("name", ["dem-isotropic-2d", "dem-isotropic-3d", "dem-uniaxial-2d"])
def test_compression_samples_are_loaded_in_the_bulk(name):
    # a corner-jammed run (walls held by grains wedged at the edges) has almost no
    # grain-grain contacts; a real jammed packing has about two or more per grain
    for snap in cn.datasets.load(name):
        p, c = snap.particles, snap.contacts
        walls = p.loc[p["wall"], "id"].to_numpy()
        gg = ~c["i"].isin(walls) & ~c["j"].isin(walls)
        assert 2 * gg.sum() / (~p["wall"]).sum() > 1.5
