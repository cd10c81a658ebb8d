"""LIGGGHTS reader: fixed column order, periodic pairs, mesh walls, against the raw real dumps."""

from __future__ import annotations

import numpy as np
import pytest

import contactnet as cn
from contactnet.errors import DumpParseError

from ._independent import SAMPLES, col, force_sums, frames_of, touching_pairs

D = SAMPLES / "liggghts"


@pytest.fixture(scope="module")
def ds2d():
    return cn.datasets.load("liggghts-compress-2d")


@pytest.fixture(scope="module")
def ds3d():
    return cn.datasets.load("liggghts-settle-3d")


def test_block_order_is_the_codes_not_the_keywords(ds2d):
    # in.compress2d lists "delta force_tangential id pos force force_normal"; the file has
    # pos(6) id(3) force(3) force_normal(3) force_tangential(3) delta(1)
    fr = frames_of(D / "contacts2d.dump")[-1]
    rows = fr["rows"]
    assert rows.shape[1] == 19
    f, fnv, ftv = rows[:, 9:12], rows[:, 12:15], rows[:, 15:18]
    assert np.allclose(f, fnv + ftv, atol=1e-3 * np.abs(f).max())
    same = cn.read(
        D / "contacts2d.dump",
        format="liggghts",
        particles=D / "particles2d.dump",
        columns=["force_normal", "pos", "delta", "id", "force", "force_tangential"],
        walls={"types": [2]},
        dim=2,
    )
    assert same[-1].equals(ds2d[-1])


def test_contacts_are_the_overlapping_pairs(ds2d, ds3d):
    for path, ds, dim in ((D / "particles2d.dump", ds2d, 2), (D / "particles3d.dump", ds3d, 3)):
        for fr, snap in zip(frames_of(path), ds, strict=True):
            ids, r = col(fr, "id"), col(fr, "radius")
            x = np.column_stack([col(fr, a) for a in "xyz"[:dim]])
            args = (ids, x, r, fr["lo"][:dim], fr["hi"][:dim], fr["periodic"][:dim])
            sure, maybe = touching_pairs(*args, slack=1e-4), touching_pairs(*args, slack=-1e-4)
            real = snap.contacts[snap.contacts["j"].isin(ids)]
            got = set(zip(real["i"].tolist(), real["j"].tolist(), strict=True))
            assert sure <= got <= maybe


def test_periodic_pairs_carry_positions_a_box_length_apart(ds3d):
    fr = frames_of(D / "contacts3d.dump")[-1]
    x1, x2 = fr["rows"][:, 0:3], fr["rows"][:, 3:6]
    across = np.abs(x2[:, :2] - x1[:, :2]).max(axis=1) > 3.0
    assert across.sum() > 0
    # ...and the reader's normals still join the nearest images (conformance checks the angle)
    assert ds3d[-1].n_contacts > 800


def test_force_is_on_the_first_particle(ds2d):
    snap = ds2d[-1]
    F = snap.contacts[["fx", "fy"]].to_numpy()
    assert np.all(np.sum(F * snap.normals, axis=1) < 0)  # pushes i away from j
    tot = force_sums(snap)
    mobile = ~snap.particles["wall"].to_numpy()
    assert np.abs(tot[mobile]).max() < 1e-4 * snap.contacts["fn"].mean()
    # the engine's own per-particle force (dump custom fx fy) on the mobile discs
    fr = frames_of(D / "particles2d.dump")[-1]
    engine = np.column_stack([col(fr, "fx"), col(fr, "fy")])[np.argsort(col(fr, "id"))]
    assert np.abs(tot - engine)[mobile].max() < 1e-4 * snap.contacts["fn"].mean()


def test_mesh_floor_is_one_virtual_wall_particle(ds3d):
    for fr, wfr, snap in zip(
        frames_of(D / "particles3d.dump"), frames_of(D / "walls3d.dump"), ds3d, strict=True
    ):
        # by hand: a particle touches the floor plane z = 0 when z < r
        touching = set(col(fr, "id")[col(fr, "z") < col(fr, "radius")].astype(int).tolist())
        virtual = snap.particles[snap.particles["type"] == 0]
        if not touching:
            assert snap.n_contacts == 0 and len(wfr["rows"]) == 0
            continue
        assert len(virtual) == 1 and bool(virtual["wall"].iloc[0])
        vid = int(virtual["id"].iloc[0])
        wc = snap.contacts[snap.contacts["j"] == vid]
        assert set(wc["i"].tolist()) == touching == set(wfr["rows"][:, 8].astype(int).tolist())
        assert np.allclose(wc[["nx", "ny", "nz"]].to_numpy(), [0, 0, -1], atol=1e-5)
        low, high = snap.wall_sides()[2]
        assert low.tolist() == [vid] and high.size == 0


def test_force_balance_with_gravity_and_the_mesh(ds3d):
    snap = ds3d[-1]
    tot = force_sums(snap)
    p = snap.particles
    real = p["type"].to_numpy() != 0
    r = p["radius"].to_numpy()
    tot[:, 2] -= 4 / 3 * np.pi * r**3 * 2500 * 9.81 * real
    assert np.abs(tot[real]).max() < 1e-3 * snap.contacts["fn"].mean()
    # the floor carries the weight of the packing (Newton's third law on the virtual wall)
    weight = (4 / 3 * np.pi * r[real] ** 3 * 2500 * 9.81).sum()
    assert -p.loc[~real, "fz"].sum() == pytest.approx(weight, rel=1e-3)


def test_columns_needed_without_script(tmp_path):
    # the bundled layouts are recognised without a script (test_sniffing.py); one outside the
    # common keyword sets (pos id force force_normal force_tangential: delta cut off) is not
    lines = (D / "contacts2d.dump").read_text().splitlines()
    cut = [" ".join(ln.split()[:-1]) if not ln.startswith("ITEM") and len(ln.split()) == 19
           else ln.replace(" c_cpg[19]", "") for ln in lines]  # fmt: skip
    p = tmp_path / "c.dump"
    p.write_text("\n".join(cut) + "\n")
    with pytest.raises(DumpParseError, match="input_script"):
        cn.read(p, format="liggghts", particles=D / "particles2d.dump")


def test_log_file_selects_the_liggghts_reader():
    ds = cn.read(
        D / "contacts2d.dump", particles=D / "particles2d.dump", input_script=D / "log.compress2d"
    )
    assert ds.provenance["format"] == "liggghts" and ds[0].dim == 2


def test_default_keywords_and_history_width():
    from contactnet.io.liggghts import _NAMES_PAIR, expand_keywords

    # `compute c all pair/gran/local` (no keyword), hertz + tangential history: 25 columns.
    # A row LIGGGHTS 3.8 wrote for two overlapping spheres (ids 1, 2), first 22 columns:
    row = (
        "1 1 1 1.85 1.1 1 -0.00121463 -0.000142898 0 0.00237233 0.000279098 0 1 2 0 "
        "-158909 -18695.2 0 0 0 2.20491e-15 1.22112e-25"
    ).split()
    names = expand_keywords([], 25, _NAMES_PAIR, "test")
    assert names[:6] == ["x1", "y1", "z1", "x2", "y2", "z2"]
    assert names[12:18] == ["id1", "id2", "periodic", "fx", "fy", "fz"]
    assert names[18:21] == ["tx", "ty", "tz"] and names[21:24] == ["h1", "h2", "h3"]
    assert names[24] == "area"
    v = dict(zip(names, map(float, row), strict=False))
    assert (v["id1"], v["id2"], v["x2"]) == (1, 2, 1.85) and v["fx"] < 0  # on 1, away from 2
    # keyword order never matters; delta comes before contactPoint (observed in 3.8.0)
    a = expand_keywords(["contactPoint", "delta", "pos", "id"], 13, _NAMES_PAIR, "test")
    assert a == [
        "x1",
        "y1",
        "z1",
        "x2",
        "y2",
        "z2",
        "id1",
        "id2",
        "periodic",
        "delta",
        "cx",
        "cy",
        "cz",
    ]
