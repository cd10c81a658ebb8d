"""YADE exports: the CSV snippet, textExt and VTKExporter files of the real runs."""

from __future__ import annotations

import re

import numpy as np
import pytest

import contactnet as cn
from contactnet.errors import DumpParseError

from ._independent import SAMPLES, force_sums, touching_pairs

D = SAMPLES / "yade"


@pytest.fixture(scope="module")
def csv2d():
    return cn.datasets.load("yade-compress-2d")


def _csv(path):
    lines = path.read_text().splitlines()
    start = next(k for k, ln in enumerate(lines) if ln.startswith("id1,"))
    return np.loadtxt(lines[start + 1 :], delimiter=",")


def test_csv_and_vtk_exports_agree(csv2d):
    vtk = cn.datasets.load("yade-compress-2d-vtk")
    for a, b in zip(csv2d, vtk, strict=True):
        assert a.frame == b.frame
        assert a.contacts[["i", "j"]].equals(b.contacts[["i", "j"]])
        assert np.allclose(a.contacts["fn"], b.contacts["fn"], rtol=1e-5)
        assert np.allclose(a.normals, b.normals, atol=2e-6)


def test_every_interaction_row_is_a_contact_and_fixed_bodies_are_walls(csv2d):
    for s, f in zip(csv2d, sorted(D.glob("yade2d.*.intrs.csv")), strict=True):
        rows = _csv(f)
        assert s.n_contacts == len(rows)
        sph = np.loadtxt(str(f).replace("intrs.csv", "spheres.txt"), comments="#")
        fixed = set(sph[sph[:, 5] == 0, 4].astype(int).tolist())
        assert (
            set(s.particles.loc[s.particles["wall"], "id"].tolist()) == fixed and len(fixed) == 92
        )
        both = [(int(a) in fixed and int(b) in fixed) for a, b in rows[:, :2]]
        assert sum(both) > 0  # fixed bodies interact among themselves


def test_normal_from_id1_to_id2_and_force_on_id2(csv2d):
    f = sorted(D.glob("yade2d.*.intrs.csv"))[0]
    rows = _csv(f)
    sph = np.loadtxt(str(f).replace("intrs.csv", "spheres.txt"), comments="#")
    pos = {int(r[4]): r[:3] for r in sph}
    d = np.array([pos[int(b)] - pos[int(a)] for a, b in rows[:, :2]])
    n = rows[:, 2:5]
    assert np.all(np.sum(n * d, axis=1) > 0)  # normal: id1 -> id2
    assert np.all(np.sum(rows[:, 9:12] * n, axis=1) >= 0)  # normalForce pushes id2 away
    s = csv2d[0]
    assert (
        np.abs(force_sums(s)[~s.particles["wall"].to_numpy()]).max()
        < 1e-6 * s.contacts["fn"].mean()
    )


def test_contacts_are_the_overlapping_pairs(csv2d):
    s = csv2d[0]
    f = sorted(D.glob("yade2d.*.spheres.txt"))[0]
    sph = np.loadtxt(f, comments="#")
    args = (sph[:, 4], sph[:, :2], sph[:, 3], s.box.lo, s.box.hi, [False, False])
    got = set(zip(s.contacts["i"].tolist(), s.contacts["j"].tolist(), strict=True))
    assert touching_pairs(*args, slack=1e-4) <= got <= touching_pairs(*args, slack=-1e-4)


def test_periodic_cell_and_static_force_balance_3d():
    ds = cn.datasets.load("yade-settle-3d")
    s = ds[-1]
    assert s.box.periodic.tolist() == [True, True, True]
    assert s.box.hi.tolist() == [6.0, 6.0, 34.0]
    tot = force_sums(s)
    r = s.particles["radius"].to_numpy()
    tot[:, 2] -= 4 / 3 * np.pi * r**3 * 2500 * 9.81
    mobile = ~s.particles["wall"].to_numpy()
    assert np.abs(tot[mobile]).max() < 1e-3 * s.contacts["fn"].mean()


def test_vtk_interactions_need_ids(tmp_path):
    # an export without both ids is matched by its end points
    # (test_yade_user_exports.py); one with only id2 is refused
    src = sorted(D.glob("yade2d-intrs-*.vtk"))[0].read_text()
    cut = src.index("SCALARS id1")
    end = src.index("SCALARS id2")
    (tmp_path / "x-intrs-1.vtk").write_text(src[:cut] + src[end:])
    sph = sorted(D.glob("yade2d-spheres-*.vtk"))[0]
    with pytest.raises(DumpParseError, match=re.escape("id1='i.id1'")):
        cn.read(tmp_path / "x-intrs-1.vtk", particles=sph)


def test_facets_become_virtual_walls_in_balance():
    s = cn.datasets.load("yade-facets-3d")[0]
    f = sorted(D.glob("yadefacets.*.intrs.csv"))[0]
    rows = _csv(f)
    facets = set(range(10))  # the header's nonspheres
    with_facet = np.isin(rows[:, 0], list(facets)) | np.isin(rows[:, 1], list(facets))
    virtual = s.particles[s.particles["type"] == 0]
    wc = s.contacts[s.contacts["j"].isin(virtual["id"])]
    assert len(wc) == int(with_facet.sum()) and len(s.contacts) == len(rows)
    # by hand: spheres touching the floor plane z = 0 are the floor's contacts
    sph = np.loadtxt(str(f).replace("intrs.csv", "spheres.txt"), comments="#")
    on_floor = set(sph[sph[:, 2] - sph[:, 3] < 0, 4].astype(int).tolist())
    low_z = s.wall_sides()[2][0]
    assert set(wc[wc["j"].isin(low_z)]["i"].tolist()) == on_floor
    tot = force_sums(s)
    real = s.particles["type"].to_numpy() != 0
    r = s.particles["radius"].to_numpy()
    tot[:, 2] -= 4 / 3 * np.pi * r**3 * 2500 * 9.81 * real
    assert np.abs(tot[real]).max() < 1e-4 * s.contacts["fn"].mean()
    weight = (4 / 3 * np.pi * r[real] ** 3 * 2500 * 9.81).sum()
    # the walls carry the packing's weight (the force on i = sphere from j = wall)
    assert wc["fz"].sum() == pytest.approx(weight, rel=1e-3)
