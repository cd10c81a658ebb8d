import meshio
import numpy as np

import contactnet as cn
from contactnet._export import to_vtk


def test_vtk_files_read_back_with_counts_and_data(tmp_path):
    snap = cn.datasets.load("lattice-2d")[1]
    fp, fc = to_vtk(snap, tmp_path / "frame")
    assert fp.name == "frame.particles.vtu" and fc.name == "frame.contacts.vtu"
    part = meshio.read(fp)
    cont = meshio.read(fc)
    assert len(part.points) == snap.n_particles
    np.testing.assert_allclose(part.point_data["radius"], snap.particles.radius)
    np.testing.assert_allclose(part.points[:, :2], snap.positions)
    assert cont.cells[0].type == "line" and len(cont.cells[0].data) == snap.n_contacts
    np.testing.assert_allclose(cont.cell_data["fn"][0], snap.contacts.fn)
    # each line joins particle i to particle j (no periodic axes here)
    ci, cj = snap.contact_index()
    seg = cont.points[cont.cells[0].data]
    np.testing.assert_allclose(seg[:, 0, :2], snap.positions[ci])
    np.testing.assert_allclose(seg[:, 1, :2], snap.positions[cj])


def test_legacy_vtk_suffix(tmp_path):
    snap = cn.datasets.load("lattice-2d")[0]
    fp, fc = to_vtk(snap, tmp_path / "f.vtk", binary=False)
    assert fp.suffix == ".vtk" and meshio.read(fc).cells[0].data.shape == (snap.n_contacts, 2)
