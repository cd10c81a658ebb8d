"""YADE files as users have them: VTKExporter without body ids, textExt x_y_z_r, own CSVs.

The samples are real YADE 2023.02a output (``idless2d.py``: 2-D, non-periodic;
``idless3dp.py``: 3-D periodic cell), each with a reference export of the same
iteration that carries the ids (the contactnet snippet's CSV; a VTK export
with ``id1``/``id2``). Expectations are computed here from the files by hand.
"""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

import contactnet as cn
from contactnet.errors import DumpParseError

from ._independent import SAMPLES

D = SAMPLES / "yade"
IT2, IT3 = 14210, 7046
CELL = D / f"idless3dp-periCell-{IT3:08d}.vtk"


def _vtk(path):
    """POINTS, the line of the first point, the line of the first LINES entry and the arrays."""
    lines = path.read_text().splitlines()
    out = {"arrays": {}}
    count = None
    for k, ln in enumerate(lines):
        w = ln.split()
        if w[:1] == ["POINTS"]:
            n = int(w[1])
            out["points"] = np.loadtxt(lines[k + 1 : k + 1 + n]).reshape(n, 3)
            out["points_line"] = k + 2
        if w[:1] == ["LINES"]:
            out["lines_line"] = k + 2
            count = int(w[1])
        if w[:1] in (["CELL_DATA"], ["POINT_DATA"]):
            count = int(w[1])
        if len(w) > 1 and w[0] in ("SCALARS", "VECTORS") and w[1] != "radius":
            start = k + 2 if lines[k + 1].startswith("LOOKUP_TABLE") else k + 1
            out["arrays"][w[1]] = np.loadtxt(lines[start : start + count])
    return out


def _snippet_csv(path):
    lines = path.read_text().splitlines()
    start = next(k for k, ln in enumerate(lines) if ln.startswith("id1,"))
    head = lines[start].split(",")
    rows = np.loadtxt(lines[start + 1 :], delimiter=",")
    return {h: rows[:, k] for k, h in enumerate(head)}


def _user_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _canonical_by_hand(id1, id2, n, fn_vec, fs_vec):
    """Pairs i < j, fn, and the force on i, from YADE's id1/id2 rows (force on id2)."""
    flip = id1 > id2
    i, j = np.where(flip, id2, id1).astype(int), np.where(flip, id1, id2).astype(int)
    on_id1 = -(fn_vec + fs_vec)
    f_i = np.where(flip[:, None], -on_id1, on_id1)
    fn = np.maximum(np.einsum("ij,ij->i", fn_vec, n), 0)
    order = np.lexsort((j, i))
    return i[order], j[order], fn[order], f_i[order]


def _pairs(s):
    return s.contacts["i"].to_numpy(), s.contacts["j"].to_numpy()


@pytest.fixture(scope="module")
def ref2():
    c = _snippet_csv(D / f"idless2d.{IT2}.intrs.csv")
    vec = lambda p: np.column_stack([c[p + a] for a in "xyz"])  # noqa: E731
    return _canonical_by_hand(
        c["id1"], c["id2"], np.column_stack([c["nx"], c["ny"], c["nz"]]), vec("fn"), vec("fs")
    )


@pytest.fixture(scope="module")
def ref3():
    a = _vtk(D / f"idless3dpref-intrs-{IT3:08d}.vtk")["arrays"]
    return _canonical_by_hand(a["id1"], a["id2"], a["normal"], a["normalForce"], a["shearForce"])


def _read(intrs, spheres, **kw):
    return cn.read(D / intrs, particles=D / spheres, format="yade", **kw)[0]


# ------------------------------------------------------------- VTK without ids
def test_default_vtk_export_has_end_points_only():
    v = _vtk(D / f"idless2d-intrs-{IT2:08d}.vtk")
    assert v["arrays"] == {} and len(v["points"]) == 2 * 664
    assert "id" not in _vtk(D / f"idless2d-spheres-{IT2:08d}.vtk")["arrays"]


@pytest.mark.parametrize(
    "spheres", [f"idless2d-spheres-{IT2:08d}.vtk", f"idless2d.{IT2}.xyzr.txt"]
)
def test_2d_pairs_and_forces_without_ids_equal_the_reference(ref2, spheres):
    i, j, fn, f_i = ref2
    plain = _read(f"idless2d-intrs-{IT2:08d}.vtk", spheres)
    assert (_pairs(plain)[0] == i).all() and (_pairs(plain)[1] == j).all()
    assert not plain.has_forces
    s = _read(f"idless2dforces-intrs-{IT2:08d}.vtk", spheres)
    si, sj = _pairs(s)
    assert (si == i).all() and (sj == j).all()
    # %g: 6 significant digits of every component
    scale = np.abs(f_i).max()
    assert np.allclose(s.contacts["fn"], fn, rtol=1e-5, atol=1e-5 * scale)
    assert np.allclose(
        s.contacts[["fx", "fy"]].to_numpy(), f_i[:, :2], rtol=1e-5, atol=1e-5 * scale
    )


def test_textext_x_y_z_r_is_read_as_written():
    raw = (D / f"idless2d.{IT2}.xyzr.txt").read_bytes()
    head = raw.split(b"\n")[:3]
    assert head[0] == b"#format x_y_z_r" and head[1].startswith(b"# ") and b"\t" in head[2]
    rows = np.loadtxt(D / f"idless2d.{IT2}.xyzr.txt", comments="#")
    p = _read(f"idless2d-intrs-{IT2:08d}.vtk", f"idless2d.{IT2}.xyzr.txt").particles
    assert p["id"].tolist() == list(range(len(rows)))
    assert np.array_equal(p[["x", "y", "radius"]].to_numpy(), rows[:, [0, 1, 3]])


@pytest.mark.parametrize(
    "spheres", [f"idless3dp-spheres-{IT3:08d}.vtk", f"idless3dp.{IT3}.xyzr.txt"]
)
def test_3d_periodic_without_ids_equals_the_reference_with_ids(ref3, spheres):
    i, j, fn, f_i = ref3
    s = _read(f"idless3dpforces-intrs-{IT3:08d}.vtk", spheres, cell=CELL)
    assert s.box.periodic.tolist() == [True] * 3 and s.box.hi.tolist() == [6.0, 6.0, 34.0]
    si, sj = _pairs(s)
    assert (si == i).all() and (sj == j).all()
    # the same %g strings on both sides (fn from the renormalised normal)
    assert np.allclose(s.contacts["fn"], fn, rtol=1e-5)
    assert np.allclose(s.contacts[["fx", "fy", "fz"]].to_numpy(), f_i, rtol=1e-12, atol=0)


def test_3d_periodic_samples_find_their_cell_and_cross_the_boundary(ref3):
    for s in (
        cn.datasets.load("yade-vtk-noids-3d-periodic")[0],
        _read(f"idless3dp-intrs-{IT3:08d}.vtk", f"idless3dp-spheres-{IT3:08d}.vtk"),
    ):
        assert s.box.periodic.tolist() == [True] * 3
        si, sj = _pairs(s)
        assert (si == ref3[0]).all() and (sj == ref3[1]).all()
    # the sample matters: pairs across the cell boundary, and unwrapped positions out of the cell
    sph = _vtk(D / f"idless3dpref-spheres-{IT3:08d}.vtk")  # wrapped positions
    pos = dict(zip(sph["arrays"]["id"].astype(int), sph["points"], strict=True))
    d = np.array([pos[a] - pos[b] for a, b in zip(ref3[0], ref3[1], strict=True)])
    assert (np.abs(d[:, :2]) > 3).sum() > 20
    x = np.loadtxt(D / f"idless3dp.{IT3}.xyzr.txt", comments="#")[:, 0]
    assert ((x < 0) | (x >= 6)).sum() > 100


def test_periodic_without_the_cell_is_refused_with_a_hint(tmp_path):
    # no '-periCell-' file beside this copy
    src = D / f"idless3dpforces-intrs-{IT3:08d}.vtk"
    (tmp_path / src.name).write_bytes(src.read_bytes())
    with pytest.raises(DumpParseError, match="exportPeriodicCell") as e:
        cn.read(
            tmp_path / src.name, particles=D / f"idless3dp-spheres-{IT3:08d}.vtk", format="yade"
        )
    assert "idless3dpforces-intrs" in str(e.value) and "iteration 7046" in str(e.value)


def _shifted(tmp_path, src, point, delta):
    """``src`` with the ``point``-th POINTS row moved by ``delta`` in x."""
    lines = src.read_text().split("\n")
    v = _vtk(src)
    k = v["points_line"] - 1 + point
    x = [float(t) for t in lines[k].split()]
    x[0] += delta
    lines[k] = " ".join(f"{v:g}" for v in x)
    out = tmp_path / src.name
    out.write_text("\n".join(lines))
    return out, v


def test_unmatched_end_point_names_file_and_interaction_line(tmp_path):
    out, v = _shifted(tmp_path, D / f"idless2d-intrs-{IT2:08d}.vtk", 2 * 40 + 1, 0.3)
    with pytest.raises(DumpParseError, match="end point 2 of interaction 40") as e:
        cn.read(out, particles=D / f"idless2d-spheres-{IT2:08d}.vtk", format="yade")
    assert e.value.line == v["lines_line"] + 40 and e.value.path == str(out)
    assert f"line {v['points_line'] + 81}" in str(e.value) and "nearest sphere" in str(e.value)


def test_ambiguous_end_point_is_refused(tmp_path):
    src = (D / f"idless2d.{IT2}.xyzr.txt").read_text().split("\n")
    x, y, z, r = (float(t) for t in src[2].split("\t"))
    src.append(f"{x + 1e-6:g}\t{y:g}\t{z:g}\t{r:g}")  # a second sphere on the first one
    sph = tmp_path / "s.txt"
    sph.write_text("\n".join(src) + "\n")
    with pytest.raises(
        DumpParseError, match=r"within the tolerance .* of two spheres, (0 and 372|372 and 0)"
    ):
        cn.read(D / f"idless2d-intrs-{IT2:08d}.vtk", particles=sph, format="yade")


def test_sheared_cell_and_bad_cell_are_refused(tmp_path):
    text = CELL.read_text().replace("6 6 34\n", "7 6 34\n", 1)
    bad = tmp_path / "c.vtk"
    bad.write_text(text)
    with pytest.raises(DumpParseError, match="not the vertices of a periodic cell"):
        _read(f"idless3dp-intrs-{IT3:08d}.vtk", f"idless3dp-spheres-{IT3:08d}.vtk", cell=bad)
    lines = CELL.read_text().split("\n")
    pts = [[float(t) for t in ln.split()] for ln in lines[6:14]]
    for p in pts:  # shear: x += 0.5 z / 34
        p[0] += 0.5 * p[2] / 34
    sheared = tmp_path / "s.vtk"
    sheared.write_text(
        "\n".join(lines[:6] + [" ".join(f"{v:g}" for v in p) for p in pts] + lines[14:])
    )
    with pytest.raises(DumpParseError, match="sheared"):
        _read(f"idless3dp-intrs-{IT3:08d}.vtk", f"idless3dp-spheres-{IT3:08d}.vtk", cell=sheared)


# --------------------------------------------------------------- users' CSVs
def test_user_csv_reads_as_written(ref2):
    head, rows = _user_csv(D / f"user2d.{IT2}.intrs.csv")
    assert head == ["id1", "id2", "nx", "ny", "nz", "fnx", "fny", "fnz", "fsx", "fsy", "fsz"]
    i, j, fn, f_i = _canonical_by_hand(
        rows[:, 0], rows[:, 1], rows[:, 2:5], rows[:, 5:8], rows[:, 8:11]
    )
    s = _read(f"user2d.{IT2}.intrs.csv", f"user2d.{IT2}.bodies.csv")
    assert (
        cn.datasets.load("yade-vtk-noids-2d")[0]
        .contacts[["i", "j"]]
        .equals(s.contacts[["i", "j"]])
    )
    si, sj = _pairs(s)
    assert (si == i).all() and (sj == j).all()
    assert (si == ref2[0]).all() and (sj == ref2[1]).all()  # the snippet's pairs, same run
    assert np.allclose(s.contacts["fn"], fn, rtol=1e-12)
    assert np.allclose(s.contacts[["fx", "fy"]].to_numpy(), f_i[:, :2], rtol=1e-12, atol=1e-9)
    bhead, b = _user_csv(D / f"user2d.{IT2}.bodies.csv")
    assert bhead == ["id", "x", "y", "z", "r", "fixed"]
    p = s.particles.set_index("id").loc[b[:, 0].astype(int)]
    assert np.array_equal(p["radius"].to_numpy(), b[:, 4])
    assert np.allclose(p[["x", "y"]].to_numpy(), b[:, 1:3], rtol=0, atol=1e-12)
    assert (p["wall"].to_numpy() == (b[:, 5] == 1)).all() and b[:, 5].sum() == 92


def _rewrite(tmp_path, name, head, rows, sep=",", fmt=lambda v: repr(float(v)), hash_header=False):
    p = tmp_path / name
    text = ("# " if hash_header else "") + sep.join(head) + "\n"
    text += "".join(
        sep.join(fmt(v) if not isinstance(v, str) else v for v in r) + "\n" for r in rows
    )
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def user_rows():
    return _user_csv(D / f"user2d.{IT2}.intrs.csv")[1], _user_csv(D / f"user2d.{IT2}.bodies.csv")[
        1
    ]


def _same_as_sample(s):
    ref = _read(f"user2d.{IT2}.intrs.csv", f"user2d.{IT2}.bodies.csv")
    assert s.contacts[["i", "j"]].equals(ref.contacts[["i", "j"]])
    assert np.allclose(s.contacts["fn"], ref.contacts["fn"], rtol=1e-12)
    assert (s.particles["wall"].to_numpy() == ref.particles["wall"].to_numpy()).all()


def test_user_files_other_spellings(tmp_path, user_rows):
    """Tabs, a numpy.savetxt '#' header, vector cells, a vector named once over three fields,
    other YADE names (pos, blockedDOFs, dynamic) and columns= for the user's own names."""
    it, bo = user_rows
    vec = lambda r, a: "Vector3({!r},{!r},{!r})".format(*(float(v) for v in r[a : a + 3]))  # noqa: E731
    # tab-separated, numpy.savetxt header, vectors as one cell each
    i1 = _rewrite(
        tmp_path,
        "a.txt",
        ["id1", "id2", "normal", "normalForce", "shearForce"],
        [[repr(int(r[0])), repr(int(r[1])), vec(r, 2), vec(r, 5), vec(r, 8)] for r in it],
        sep="\t",
        hash_header=True,
    )
    b1 = _rewrite(
        tmp_path,
        "b.txt",
        ["id", "x", "y", "z", "radius", "dynamic"],
        [[*r[:5], 1 - r[5]] for r in bo],
        sep=" ",
        hash_header=True,
    )
    _same_as_sample(cn.read(i1, particles=b1, format="yade")[0])
    # a vector named once, written as three fields; blockedDOFs for the walls
    i2 = _rewrite(tmp_path, "a.csv", ["id1", "id2", "normal", "normalForce", "shearForce"], it)
    b2 = _rewrite(
        tmp_path,
        "b.csv",
        ["id", "pos", "r", "blockedDOFs"],
        [[*r[:5], "xyzXYZ" if r[5] else "zXY"] for r in bo],
    )
    _same_as_sample(cn.read(i2, particles=b2, format="yade")[0])
    # the user's own names through columns=
    i3 = _rewrite(
        tmp_path, "c.csv", ["a", "b", "n1", "n2", "n3", "F1", "F2", "F3", "S1", "S2", "S3"], it
    )
    b3 = _rewrite(tmp_path, "d.csv", ["body", "X", "Y", "Z", "size", "wall"], bo)
    cols = {
        "a": "id1",
        "b": "id2",
        "n1": "nx",
        "n2": "ny",
        "n3": "nz",
        "F1": "fnx",
        "F2": "fny",
        "F3": "fnz",
        "S1": "fsx",
        "S2": "fsy",
        "S3": "fsz",
        "size": "radius",
    }
    _same_as_sample(cn.read(i3, particles=b3, format="yade", columns=cols)[0])


def test_user_csv_missing_column_lists_header_and_names(tmp_path, user_rows):
    it, bo = user_rows
    i1 = _rewrite(
        tmp_path,
        "a.csv",
        ["id1", "other", "nx", "ny", "nz", "fnx", "fny", "fnz", "fsx", "fsy", "fsz"],
        it,
    )
    b = D / f"user2d.{IT2}.bodies.csv"
    with pytest.raises(DumpParseError, match="has no column for id2") as e:
        cn.read(i1, particles=b, format="yade")
    msg = str(e.value)
    assert (
        "id1,other,nx" in msg
        and "penetrationDepth" in msg
        and "columns=" in msg
        and e.value.line == 1
    )
    b1 = _rewrite(tmp_path, "b.csv", ["id", "x", "y", "z", "size", "fixed"], bo)
    with pytest.raises(DumpParseError, match="bodies file has no column for radius"):
        cn.read(D / f"user2d.{IT2}.intrs.csv", particles=b1, format="yade")
    with pytest.raises(ValueError, match="not a name the yade reader knows"):
        cn.read(i1, particles=b, format="yade", columns={"other": "idTwo"})
    i2 = _rewrite(tmp_path, "c.csv", ["id1", "id2", "nx", "nz", "fnx", "fny"], it[:, :6])
    with pytest.raises(DumpParseError, match="has nx, nz but not ny"):
        cn.read(i2, particles=b, format="yade")


def test_user_csv_bad_cells_are_located(tmp_path):
    text = (D / f"user2d.{IT2}.intrs.csv").read_text().split("\n")
    w = text[10].split(",")
    w[6] = "oops"
    text[10] = ",".join(w)
    p = tmp_path / "a.csv"
    p.write_text("\n".join(text))
    b = D / f"user2d.{IT2}.bodies.csv"
    with pytest.raises(
        DumpParseError, match=re.escape("line 11, column 'fny': expected a number, found 'oops'")
    ):
        cn.read(p, particles=b, format="yade")
    text[10] = ",".join(w[:-1])
    p.write_text("\n".join(text))
    with pytest.raises(DumpParseError, match=re.escape("line 11: expected 11 fields")):
        cn.read(p, particles=b, format="yade")
    q = tmp_path / "n.csv"
    q.write_text("1,2,3\n4,5,6\n")
    with pytest.raises(DumpParseError, match="header line naming the columns"):
        cn.read(q, particles=b, format="yade")
