"""YADE VTKExporter exports with facets: bodies missing from the spheres export are walls.

The sample ``yade-facets-3d-vtk`` is the frame of ``yade-facets-3d`` (same run,
same iteration, ``facets3d.py``) written by ``VTKExporter`` at ``%g``.
Expectations are computed here from the files by hand.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import contactnet as cn
from contactnet.errors import DumpParseError

from ._independent import SAMPLES, force_sums

D = SAMPLES / "yade"
INTRS = D / "yadefacets-intrs-00008479.vtk"
SPHERES = D / "yadefacets-spheres-00008479.vtk"
RHO, G = 2500.0, 9.81  # facets3d.py: FrictMat density, gravity -z


def _vtk_array(path, name):
    """Values of the SCALARS/VECTORS array ``name`` and the 1-based line of its first value."""
    lines = path.read_text().splitlines()
    count = None
    for k, ln in enumerate(lines):
        w = ln.split()
        if w[:1] in (["POINT_DATA"], ["CELL_DATA"]):
            count = int(w[1])
        if len(w) > 1 and w[0] in ("SCALARS", "VECTORS") and w[1] == name:
            start = k + 2 if lines[k + 1].startswith("LOOKUP_TABLE") else k + 1
            return np.loadtxt(lines[start : start + count]), start + 1
    raise KeyError(name)


@pytest.fixture(scope="module")
def by_hand():
    """The VTK interactions and spheres, the facet rows and the sphere of each facet row."""
    sid = _vtk_array(SPHERES, "id")[0].astype(int)
    i1 = _vtk_array(INTRS, "id1")[0].astype(int)
    i2 = _vtk_array(INTRS, "id2")[0].astype(int)
    out = {
        "sid": sid,
        "x": np.loadtxt(SPHERES.read_text().splitlines()[6 : 6 + len(sid)]),
        "r": _vtk_array(SPHERES, "radius")[0],
        "id1": i1,
        "id2": i2,
        "cp": _vtk_array(INTRS, "contactPoint")[0],
        "F": _vtk_array(INTRS, "normalForce")[0] + _vtk_array(INTRS, "shearForce")[0],
    }
    absent1, absent2 = ~np.isin(i1, sid), ~np.isin(i2, sid)
    assert not (absent1 & absent2).any()
    out["wall"] = absent1 | absent2
    out["facet"] = np.where(absent1, i1, i2)
    out["sphere"] = np.where(absent1, i2, i1)
    return out


def test_the_facets_are_the_absent_ids_and_id1(by_hand):
    h = by_hand
    # facetBox(wallMask=31) makes bodies 0..9 before the spheres; facet 7 touches nothing
    assert sorted(set(h["facet"][h["wall"]].tolist())) == [0, 1, 2, 3, 4, 5, 6, 8, 9]
    assert set(h["sid"].tolist()) == set(range(10, 136))
    assert (h["id1"][h["wall"]] < 10).all()  # Ig2_Facet_Sphere_ScGeom: the facet is id1


def test_facet_contacts_become_virtual_walls_by_hand(by_hand):
    h = by_hand
    s = cn.datasets.load("yade-facets-3d-vtk")[0]
    w = np.flatnonzero(h["wall"])
    pos = {b: h["x"][k] for k, b in enumerate(h["sid"])}
    d = h["cp"][w] - np.array([pos[b] for b in h["sphere"][w]])
    axis = np.abs(d).argmax(axis=1)
    side = (d[np.arange(len(d)), axis] > 0).astype(int)
    # id max id + 1 + 6 * rank + 2 * axis + (dir > 0); the rank of facet k among the
    # non-sphere ids 0..9 is k
    wid = 136 + 6 * h["facet"][w] + 2 * axis + side
    want = {(int(a), int(b)): h["F"][k] for a, b, k in zip(h["sphere"][w], wid, w, strict=True)}
    virtual = s.particles[s.particles["type"] == 0]
    assert set(virtual["id"].tolist()) == set(wid.tolist())
    wc = s.contacts[s.contacts["j"].isin(virtual["id"])]
    got = {
        (int(a), int(b)): r
        for a, b, r in zip(wc["i"], wc["j"], wc[["fx", "fy", "fz"]].to_numpy(), strict=True)
    }
    assert got.keys() == want.keys() and len(wc) == len(w)
    scale = np.abs(h["F"]).max()
    for key, f in want.items():
        # the stored force acts on the sphere (id2), the canonical force is the one on i
        assert np.allclose(got[key], f, rtol=0, atol=1e-9 * scale)
    # wall_side: low side (bit 2 axis) when the wall lies below its spheres
    sides = dict(zip(virtual["id"].tolist(), virtual["wall_side"].tolist(), strict=True))
    for b, a, sd in zip(wid, axis, side, strict=True):
        assert sides[int(b)] == 1 << (2 * a + sd)
    # the virtual wall sits at the mean contact point of its contacts
    for b in np.unique(wid):
        row = virtual[virtual["id"] == b]
        assert np.allclose(row[["x", "y", "z"]].to_numpy()[0], h["cp"][w][wid == b].mean(axis=0))


def test_vtk_facet_walls_carry_the_weight_in_balance(by_hand):
    h = by_hand
    weight = (4 / 3 * np.pi * h["r"] ** 3 * RHO * G).sum()
    # straight from the file: the vertical force of the facets on the spheres
    assert h["F"][h["wall"], 2].sum() == pytest.approx(weight, rel=1e-3)
    s = cn.datasets.load("yade-facets-3d-vtk")[0]
    tot = force_sums(s)
    real = s.particles["type"].to_numpy() != 0
    r = s.particles["radius"].to_numpy()
    tot[:, 2] -= 4 / 3 * np.pi * r**3 * RHO * G * real
    assert np.abs(tot[real]).max() < 1e-4 * s.contacts["fn"].mean()
    wc = s.contacts[~s.contacts["j"].isin(s.particles.loc[real, "id"])]
    assert wc["fz"].sum() == pytest.approx(weight, rel=1e-3)


def test_vtk_and_csv_facet_frames_agree():
    (a,) = cn.datasets.load("yade-facets-3d")
    (b,) = cn.datasets.load("yade-facets-3d-vtk")
    assert a.frame == b.frame == 8479
    pa = a.particles.sort_values("id").reset_index(drop=True)
    pb = b.particles.sort_values("id").reset_index(drop=True)
    for c in ("id", "type", "wall", "wall_side"):
        assert pa[c].tolist() == pb[c].tolist(), c
    # %g: 6 significant digits of coordinates of order 1..16
    assert np.allclose(
        pa[["x", "y", "z", "radius"]], pb[["x", "y", "z", "radius"]], rtol=0, atol=1e-4
    )
    ca = a.contacts.sort_values(["i", "j"]).reset_index(drop=True)
    cb = b.contacts.sort_values(["i", "j"]).reset_index(drop=True)
    assert ca[["i", "j"]].equals(cb[["i", "j"]]) and len(ca) == 294
    scale = ca["fn"].abs().max()
    for c in ("fn", "ft", "fx", "fy", "fz"):
        assert np.allclose(ca[c], cb[c], rtol=0, atol=1e-5 * scale), c
    assert np.allclose(ca[["nx", "ny", "nz"]], cb[["nx", "ny", "nz"]], rtol=0, atol=2e-6)


def _mutate(tmp_path, name, row, value):
    """A copy of the VTK interactions file with array ``name`` set to ``value`` at ``row``."""
    lines = INTRS.read_text().splitlines()
    _, first = _vtk_array(INTRS, name)
    lines[first - 1 + row] = value
    out = tmp_path / "mut-intrs-00008479.vtk"
    out.write_text("\n".join(lines) + "\n")
    return out, first + row


def test_two_unknown_ids_raise_with_file_and_line(tmp_path, by_hand):
    row = int(np.flatnonzero(by_hand["wall"])[3])  # a facet-sphere interaction
    bad, line = _mutate(tmp_path, "id2", row, "500")  # neither 500 nor the facet is a sphere
    _, id1_line = _vtk_array(INTRS, "id1")
    with pytest.raises(DumpParseError, match="neither body is in the spheres export") as e:
        cn.read(bad, particles=SPHERES)
    msg = str(e.value)
    assert "mut-intrs-00008479.vtk" in msg and "iteration 8479" in msg
    # the row's line: that of its id1 value
    assert f"line {id1_line + row}" in msg and e.value.line == id1_line + row
    assert line == _vtk_array(INTRS, "id2")[1] + row


def test_unknown_id_without_contact_point_raises(tmp_path, by_hand):
    src = INTRS.read_text()
    cut = src.index("\nVECTORS contactPoint")
    end = src.index("\nVECTORS normalForce")
    bad = tmp_path / "nocp-intrs-00008479.vtk"
    bad.write_text(src[:cut] + src[end:])
    first = int(np.flatnonzero(by_hand["wall"])[0])
    _, id1_line = _vtk_array(INTRS, "id1")
    with pytest.raises(DumpParseError, match=re.escape("contactPoint='i.geom.contactPoint'")) as e:
        cn.read(bad, particles=SPHERES)
    assert "nocp-intrs-00008479.vtk" in str(e.value) and e.value.line == id1_line + first


def test_a_sphere_missing_from_a_vtk_export_without_facets_still_raises(tmp_path):
    # yade-compress-2d-vtk has no facets: renumber both spheres of interaction 0 in the
    # spheres export, and that interaction names two bodies the export lacks
    src = sorted(D.glob("yade2d-intrs-*.vtk"))[0]
    i1 = _vtk_array(src, "id1")[0].astype(int)
    i2 = _vtk_array(src, "id2")[0].astype(int)
    sph = sorted(D.glob("yade2d-spheres-*.vtk"))[0]
    text = sph.read_text().splitlines()
    _, first = _vtk_array(sph, "id")
    ids = _vtk_array(sph, "id")[0].astype(int)
    for b in (i1[0], i2[0]):
        text[first - 1 + int(np.flatnonzero(ids == b)[0])] = str(10_000 + b)
    out = tmp_path / "cut-spheres-00029710.vtk"
    out.write_text("\n".join(text) + "\n")
    _, id1_line = _vtk_array(src, "id1")
    with pytest.raises(DumpParseError, match="neither body is in the spheres export") as e:
        cn.read(src, particles=out)
    assert e.value.line == id1_line
