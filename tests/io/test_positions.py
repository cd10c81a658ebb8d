"""cn.read(particles_dump, contacts="overlap"): position-only dump custom trajectories."""

from pathlib import Path

import numpy as np
import pytest

import contactnet as cn
from contactnet import DumpParseError, ParameterError


def _dir(engine):
    return Path(cn.__file__).parent / "data_samples" / engine


def test_read_positions_only_matches_find_contacts_on_the_engine_read():
    d = _dir("lammps")
    ds = cn.read(
        d / "particles2d.dump",
        contacts="overlap",
        input_script=d / "in.compress2d",
        walls={"types": [2]},
    )
    engine = cn.datasets.load("lammps-compress-2d")
    assert len(ds) == len(engine)
    for s, e in zip(ds, engine):
        assert s.frame == e.frame and s.box == e.box and s.particles.equals(e.particles)
        f = cn.find_contacts(e)
        assert s.contacts.equals(f.contacts)
        assert not s.has_forces and "contacts from overlaps" in s.source
    assert ds.provenance["engine"] == "lammps"


def test_iter_read_series_with_auto_walls_and_frames():
    d = _dir("lammps")
    snaps = list(
        cn.iter_read(
            str(d / "particles3d.*.dump"),
            contacts="overlap",
            walls="auto",
            frames=[100000, 200000],
        )
    )
    engine = {s.frame: s for s in cn.datasets.load("lammps-settle-3d")}
    assert [s.frame for s in snaps] == [100000, 200000]
    for s in snaps:
        e = engine[s.frame]
        assert s.box == e.box and s.dim == 3
        np.testing.assert_array_equal(s.particles["wall"], e.particles["wall"])
        assert s.contacts.equals(cn.find_contacts(e).contacts)


def test_liggghts_dump_custom_and_tolerance():
    d = _dir("liggghts")
    a = cn.read(
        d / "particles2d.dump", format="liggghts", contacts="overlap", walls={"types": [2]}
    )
    b = cn.read(
        d / "particles2d.dump",
        format="liggghts",
        contacts="overlap",
        walls={"types": [2]},
        tolerance=0.05,
    )
    assert a.provenance["engine"] == "liggghts"
    assert all(y.n_contacts >= x.n_contacts for x, y in zip(a, b))
    assert any(y.n_contacts > x.n_contacts for x, y in zip(a, b))


def test_position_only_refusals():
    d = _dir("lammps")
    with pytest.raises(ParameterError, match="'contacts' parameter of read"):
        cn.read(d / "particles2d.dump", contacts="pairs")
    with pytest.raises(ParameterError, match="'particles' parameter of read must be None"):
        cn.read(d / "contacts2d.dump", contacts="overlap", particles=d / "particles2d.dump")
    with pytest.raises(ParameterError, match="format 'yade'"):
        cn.read(_dir("yade") / "yade2d.29710.spheres.txt", format="yade", contacts="overlap")
    with pytest.raises(DumpParseError, match="expected ITEM: ATOMS"):
        cn.read(d / "contacts2d.dump", contacts="overlap")
    with pytest.raises(
        ParameterError, match="'tolerance' parameter of find_contacts must be >= 0"
    ):
        cn.read(d / "particles2d.dump", contacts="overlap", tolerance=-1)
