"""cn.from_mdanalysis and Snapshot.to_mdanalysis against the package's own readers."""

import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import DataError, ParameterError

mda = pytest.importorskip("MDAnalysis")

LAMMPS = Path(cn.__file__).parent / "data_samples" / "lammps"
F32 = 2e-6  # MDAnalysis keeps positions and box in float32


def universe(*args, **kwargs):
    # MDAnalysis warns about guessed masses and a missing dt: not ours to fix
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mda.Universe(*args, **kwargs)


def dump(name, column="radius"):
    # dt= spares MDAnalysis's warning on every frame read that it made dt up
    return universe(str(LAMMPS / name), format="LAMMPSDUMP", additional_columns=[column], dt=1.0)


def pairs_of(s):
    return set(zip(s.contacts["i"].tolist(), s.contacts["j"].tolist()))


def assert_same_particles(s, e, shift, atol=F32):
    """Same ids, types, radii, box edges and positions up to MDAnalysis's shift of the box corner."""
    np.testing.assert_array_equal(s.particles["id"], e.particles["id"])
    np.testing.assert_array_equal(s.particles["type"], e.particles["type"])
    np.testing.assert_allclose(s.particles["radius"], e.particles["radius"], rtol=1e-6)
    np.testing.assert_allclose(s.positions + shift, e.positions, atol=atol, rtol=0)
    np.testing.assert_allclose(s.box.lengths, e.box.lengths, rtol=1e-6)
    assert s.dim == e.dim and s.frame == e.frame


@pytest.mark.parametrize("frame", [0, 1])
def test_lammps_dump_2d_equals_the_package_reader(frame):
    u = dump("particles2d.dump")
    e = cn.datasets.load("lammps-compress-2d")[frame]
    s = cn.from_mdanalysis(u, frame, radius="radius", walls={"types": [2]}, contacts="overlap")
    assert s.box.lo.tolist() == [0.0, 0.0]  # MDAnalysis moves the box corner to the origin
    assert_same_particles(s, e, e.box.lo)
    np.testing.assert_array_equal(s.particles["wall"], e.particles["wall"])
    np.testing.assert_allclose(
        s.particles[["vx", "vy"]], e.particles[["vx", "vy"]], rtol=1e-6, atol=1e-12
    )
    # the overlaps of the float32 positions are the engine's contacts
    assert pairs_of(s) == pairs_of(e)
    assert cn.LinearityNetwork(s).threshold() == pytest.approx(
        cn.LinearityNetwork(e).threshold(), abs=1e-5
    )
    # with origin= the snapshot is in the engine's coordinates
    o = cn.from_mdanalysis(u, frame, radius="radius", origin=e.box.lo.tolist() + [-0.5])
    assert o.box.lo.tolist() == [-1.0, -1.0]
    np.testing.assert_allclose(o.positions, s.positions)


def test_scaled_dump_coordinates_are_refused():
    # MDAnalysis returns xs*L - lo for scaled coordinates (its issue #4788) instead of the
    # corner-relative xs*L = z - lo: with zlo = -0.5 it gives z + 1, not z + 0.5
    u = dump("particles3d.0.dump", "diameter")
    e = cn.read(LAMMPS / "particles3d.0.dump", contacts="overlap")[0]
    np.testing.assert_allclose(u.atoms.positions[:, 2], e.positions[:, 2] + 1.0, atol=1e-4)
    with pytest.raises(DataError, match="#4788"):
        cn.from_mdanalysis(u, radius="diameter")


def test_lammps_data_file_equals_the_first_dump_frame():
    # init3d.data is read_data'd by in.settle3d; particles3d.0.dump is its timestep 0
    u = universe(str(LAMMPS / "init3d.data"), atom_style="id type diameter density x y z")
    e = cn.read(LAMMPS / "particles3d.0.dump", contacts="overlap")[0]
    # MDAnalysis does not read the data file's diameter column: give the radii
    s = cn.from_mdanalysis(
        u,
        radius=e.particles["radius"].to_numpy(),
        periodic=[True, True, False],
        origin=[0.0, 0.0, -0.5],
        contacts="overlap",
    )
    assert_same_particles(s, e, 0.0, atol=5e-5)  # data file %f, dump xs %g
    assert s.box == e.box
    assert pairs_of(s) == pairs_of(e)


def test_lammps_data_file_2d():
    u = universe(str(LAMMPS / "init2d.data"), atom_style="id type diameter density x y z")
    s = cn.from_mdanalysis(u, radius=0.5, origin=[-1.0, -1.0, -0.5], walls={"types": [2]})
    assert s.dim == 2 and s.n_contacts == 0 and s.box.lo.tolist() == [-1.0, -1.0]
    assert s.box.hi.tolist() == [21.0, 27.0]
    assert s.particles["wall"].sum() == 92 and (s.particles["z"] == 0).all()


def test_triclinic_dump_maps_the_angles_to_the_tilt():
    u = dump("particles_tri.dump")
    e = cn.datasets.load("lammps-triclinic-2d")[0]
    s = cn.from_mdanalysis(u, radius="radius", periodic=True, contacts="overlap")
    assert s.box.triclinic
    np.testing.assert_allclose(s.box.tilt, e.box.tilt, rtol=1e-6)
    np.testing.assert_allclose(s.box.lengths, e.box.lengths, rtol=1e-6)
    assert pairs_of(s) == pairs_of(e)


def test_contacts_from_the_dump_local_of_the_same_run():
    u = dump("particles2d.dump")
    e = cn.datasets.load("lammps-compress-2d")[1]
    s = cn.from_mdanalysis(
        u,
        1,
        radius="radius",
        walls={"types": [2]},
        contacts=LAMMPS / "contacts2d.dump",
        input_script=LAMMPS / "in.compress2d",
        origin=[-1.0, -1.0, -0.5],
    )
    assert s.has_forces and pairs_of(s) == pairs_of(e)
    for c in ("fn", "ft", "fx", "fy", "overlap"):
        np.testing.assert_allclose(s.contacts[c], e.contacts[c], rtol=1e-12, err_msg=c)
    with pytest.raises(DataError, match="no frame of timestep 176000"):
        cn.from_mdanalysis(u, 0, radius="radius", contacts=LAMMPS / "contacts_tri.dump")


def test_contacts_table_of_your_own():
    u = dump("particles2d.dump")
    s = cn.from_mdanalysis(u, radius="radius", contacts=pd.DataFrame({"i": [1], "j": [2]}))
    assert pairs_of(s) == {(1, 2)} and not s.has_forces


def test_to_mdanalysis_round_trip():
    e = cn.datasets.load("lammps-compress-2d")[0]
    u = e.to_mdanalysis()
    assert isinstance(u, mda.Universe) and u.atoms.n_atoms == e.n_particles
    np.testing.assert_array_equal(u.atoms.ids, e.particles["id"])
    np.testing.assert_array_equal(u.atoms.types, e.particles["type"].astype(str))
    np.testing.assert_allclose(u.atoms.radii, e.particles["radius"])
    np.testing.assert_allclose(u.atoms.positions[:, :2], e.positions, atol=F32)
    np.testing.assert_allclose(u.dimensions[:2], e.box.lengths, rtol=1e-6)
    assert u.trajectory.ts.data["step"] == e.frame
    back = cn.from_mdanalysis(
        u,
        radius="radii",
        origin=e.box.lo.tolist() + [0.0],
        walls={"types": [2]},
        contacts="overlap",
    )
    assert_same_particles(back, e, 0.0)
    assert back.box == e.box and pairs_of(back) == pairs_of(e)


def test_to_mdanalysis_3d_triclinic_box():
    rng = np.random.default_rng(0)
    box = cn.Box([0, 0, 0], [6, 5, 4], True, tilt=[1.0, -0.5, 0.8])
    p = pd.DataFrame(
        {
            "id": np.arange(1, 51),
            "x": rng.random(50) * 6,
            "y": rng.random(50) * 5,
            "z": rng.random(50) * 4,
            "radius": 0.3,
        }
    )
    s = cn.Snapshot.from_pandas(p, None, box)
    back = cn.from_mdanalysis(s.to_mdanalysis(), radius="radii", periodic=True)
    np.testing.assert_allclose(back.box.tilt, box.tilt, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(back.box.lengths, box.lengths, rtol=1e-6)
    np.testing.assert_allclose(back.positions, s.positions, atol=1e-5)


def test_bad_arguments():
    u = dump("particles2d.dump")
    with pytest.raises(DataError, match=r"no per-atom attribute or frame data 'radii'.*radius"):
        cn.from_mdanalysis(u, radius="radii")
    with pytest.raises(ParameterError, match="one value per atom"):
        cn.from_mdanalysis(u, radius=[0.5, 0.5])
    with pytest.raises(
        ParameterError,
        match=r"'frame' parameter of from_mdanalysis must be a frame index in \[0, 1\]",
    ):
        cn.from_mdanalysis(u, 5, radius=0.5)
    with pytest.raises(TypeError, match="'universe' parameter"):
        cn.from_mdanalysis("particles2d.dump", radius=0.5)
    with pytest.raises(ValueError, match="walls"):
        cn.from_mdanalysis(u, radius=0.5, walls="fixed")


def test_missing_mdanalysis_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "MDAnalysis", None)
    e = cn.datasets.load("lammps-compress-2d")[0]
    with pytest.raises(ImportError, match=r'pip install "contactnet\[mdanalysis\]"'):
        e.to_mdanalysis()
    with pytest.raises(ImportError, match="from_mdanalysis needs MDAnalysis"):
        cn.from_mdanalysis(object(), radius=0.5)
