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


def test_export_vtk_command_labels_clusters(tmp_path, capsys):
    from contactnet.cli import main

    path = cn.datasets.path("lammps-compress-2d")
    opts = cn.datasets.options("lammps-compress-2d")
    out = tmp_path / "vtk"
    argv = [
        "export-vtk",
        str(path),
        "-o",
        str(out),
        "--particles",
        opts["particles"],
        "--input-script",
        opts["input_script"],
        "--walls",
        "types:2",
        "--r",
        "0.6",
    ]
    assert main(argv) == 0
    ds = cn.read(path, **opts)
    files = sorted(
        p.name for p in out.iterdir() if not p.name.startswith(".")
    )  # not the output marker
    assert len(files) == 2 * len(ds)
    snap = ds[0]
    cont = meshio.read(out / f"frame_{snap.frame}.contacts.vtu")
    labels = cont.cell_data["cluster"][0]
    assert len(labels) == snap.n_contacts
    # labelled contacts are exactly the subnetwork of linearity 0.6
    sub = cn.LinearityNetwork(snap).subnetwork_contacts(0.6)
    np.testing.assert_array_equal(np.flatnonzero(labels >= 0), np.sort(sub))


def test_cluster_labels_join_contacts_sharing_a_kept_triplet():
    # a straight chain of 4 discs and a separate pair: one piece of 3 contacts at r = 0.9
    import pandas as pd

    p = pd.DataFrame(
        {
            "id": [1, 2, 3, 4, 5, 6],
            "x": [0, 0.9, 1.8, 2.7, 0.0, 0.9],
            "y": [0, 0, 0, 0, 3, 3],
            "radius": 0.5,
        }
    )
    c = pd.DataFrame({"i": [1, 2, 3, 5], "j": [2, 3, 4, 6], "fn": 1.0, "ft": 0.0})
    snap = cn.Snapshot.from_pandas(p, c, cn.Box([-1, -1], [4, 4]))
    from contactnet._export import _weak_labels

    net = cn.LinearityNetwork(snap)
    rows = net.subnetwork_contacts(0.9)
    assert sorted(rows.tolist()) == [0, 1, 2]
    assert len(set(_weak_labels(net, rows, 0.9).tolist())) == 1
