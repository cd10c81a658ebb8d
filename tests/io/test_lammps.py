"""LAMMPS reader: expectations computed independently from the raw text of the real dumps."""

from __future__ import annotations

import numpy as np
import pytest

import contactnet as cn
from contactnet.errors import DumpParseError
from contactnet.io._scan import expand_paths

from ._independent import SAMPLES, col, force_sums, frames_of, touching_pairs

D = SAMPLES / "lammps"


@pytest.fixture(scope="module")
def ds2d():
    return cn.datasets.load("lammps-compress-2d")


@pytest.fixture(scope="module")
def ds3d():
    return cn.datasets.load("lammps-settle-3d")


def _pairs(snap) -> set:
    return set(zip(snap.contacts["i"].tolist(), snap.contacts["j"].tolist(), strict=True))


def test_contacts_are_the_overlapping_pairs_2d(ds2d):
    for fr, snap in zip(frames_of(D / "particles2d.dump"), ds2d, strict=True):
        ids, r = col(fr, "id"), col(fr, "radius")
        x = np.column_stack([col(fr, "x"), col(fr, "y")])
        sure = touching_pairs(
            ids, x, r, fr["lo"][:2], fr["hi"][:2], fr["periodic"][:2], slack=1e-4
        )
        maybe = touching_pairs(
            ids, x, r, fr["lo"][:2], fr["hi"][:2], fr["periodic"][:2], slack=-1e-4
        )
        got = _pairs(snap)
        # 6-digit positions decide only pairs within 1e-4 of touching
        assert sure <= got <= maybe
        assert len(got) > 600


def test_contacts_are_the_overlapping_pairs_3d_periodic(ds3d):
    parts = [f for p in expand_paths(str(D / "particles3d.*.dump")) for f in frames_of(p)]
    for fr, snap in zip(parts, ds3d, strict=True):
        assert fr["timestep"] == snap.frame
        lo, hi = fr["lo"], fr["hi"]
        s = np.column_stack([col(fr, a) for a in ("xs", "ys", "zs")])
        x = lo + s * (hi - lo)
        r = col(fr, "diameter") / 2
        ids = col(fr, "id")
        sure = touching_pairs(ids, x, r, lo, hi, fr["periodic"], slack=1e-4)
        maybe = touching_pairs(ids, x, r, lo, hi, fr["periodic"], slack=-1e-4)
        got = _pairs(snap)
        assert sure <= got <= maybe
    # the packing has pairs across the periodic boundaries
    last = ds3d[-1]
    ci, cj = last.contact_index()
    raw = last.positions[cj] - last.positions[ci]
    assert np.any(np.abs(raw[:, :2]) > 3.0)


def test_non_touching_neighbour_rows_are_dropped(ds2d):
    fr = frames_of(D / "contacts2d.dump")[0]
    forces = fr["rows"][:, 4:]  # c_pl[2..9]: force fx fy fz p1..p4
    zero = np.all(forces == 0, axis=1)
    assert zero.sum() > 0.1 * len(zero)  # the default cutoff lists many non-touching pairs
    assert ds2d[0].n_contacts == int((~zero).sum())


def test_contact_forces_sum_to_the_engine_per_atom_force(ds2d):
    # the dump custom fx fy of every atom (walls included) is LAMMPS's own sum of pair forces:
    # it checks direction, which atom a force acts on, and Newton's third law at once
    for fr, snap in zip(frames_of(D / "particles2d.dump"), ds2d, strict=True):
        order = np.argsort(col(fr, "id"))
        engine = np.column_stack([col(fr, "fx"), col(fr, "fy")])[order]
        mine = force_sums(snap)
        scale = snap.contacts["fn"].mean()
        assert np.abs(mine - engine).max() < 1e-4 * scale


def test_force_balance_with_gravity_3d(ds3d):
    snap = ds3d[-1]
    tot = force_sums(snap)
    r = snap.particles["radius"].to_numpy()
    tot[:, 2] -= 4 / 3 * np.pi * r**3 * 1.0 * 1.0  # density 1, g = 1 (in.settle3d)
    mobile = ~snap.particles["wall"].to_numpy()
    assert np.abs(tot[mobile]).max() < 1e-3 * snap.contacts["fn"].mean()


def test_wall_wall_contacts_are_kept(ds3d):
    snap = ds3d[0]  # everything still in the air: the floor spheres overlap each other only
    w = set(snap.particles.loc[snap.particles["wall"], "id"].tolist())
    assert snap.n_contacts == 72
    assert all(i in w and j in w for i, j in _pairs(snap))


def test_walls_auto_equals_the_fixed_type(ds2d):
    auto = cn.read(
        D / "contacts2d.dump",
        particles=D / "particles2d.dump",
        input_script=D / "in.compress2d",
        walls="auto",
    )
    for a, b in zip(auto, ds2d, strict=True):
        assert np.array_equal(a.particles["wall"].to_numpy(), b.particles["wall"].to_numpy())
    assert int(ds2d[0].particles["wall"].sum()) == 92


def test_columns_option_equals_input_script(ds2d):
    kw = ["index", "patom1", "patom2", "dist", "force", "fx", "fy", "fz", "p1", "p2", "p3", "p4"]
    by_cols = cn.read(
        D / "contacts2d.dump",
        format="lammps",
        particles=D / "particles2d.dump",
        columns=kw,
        walls={"types": [2]},
    )
    assert by_cols[0].dim == 2  # all z equal
    assert by_cols[0].equals(ds2d[0])
    by_log = cn.read(
        D / "contacts2d.dump",
        particles=D / "particles2d.dump",
        input_script=D / "log.compress2d",
        walls={"types": [2]},
    )
    assert by_log[-1].equals(ds2d[-1])


def test_unknown_columns_need_a_script():
    with pytest.raises(DumpParseError, match="input_script=") as e:
        cn.read(D / "contacts2d.dump", format="lammps", particles=D / "particles2d.dump")
    assert e.value.timestep == 176000


def test_dump_series_sorted_numerically():
    files = expand_paths(str(D / "particles3d.*.dump"))
    steps = [int(f.split(".")[-2]) for f in files]
    assert steps == [0, 50000, 100000, 150000, 200000]


def test_write_lammps_round_trip(ds2d, ds3d, tmp_path):
    for ds in (ds2d, ds3d):
        pp, cp = tmp_path / "p.dump", tmp_path / "c.dump.gz"
        cn.io.write_lammps(ds, pp, cp, overwrite=True)
        wall_ids = ds[0].particles.loc[ds[0].particles["wall"], "id"].tolist()
        back = cn.read(cp, particles=pp, walls={"ids": wall_ids})
        assert len(back) == len(ds)
        for a, b in zip(back, ds, strict=True):
            assert a.frame == b.frame and a.box == b.box and a.dim == b.dim
            assert a.particles[["id", "type", "wall"]].equals(b.particles[["id", "type", "wall"]])
            # 17 digits are exact; Box.wrap's (x - lo) / L * L + lo on periodic axes is not
            assert np.allclose(
                a.particles[["x", "y", "z", "radius"]].to_numpy(),
                b.particles[["x", "y", "z", "radius"]].to_numpy(),
                rtol=1e-14,
                atol=1e-14,
            )
            assert a.contacts[["i", "j"]].equals(b.contacts[["i", "j"]])
            for k in ("nx", "ny", "fn", "ft", "fx", "fy", "fz", "overlap"):
                assert np.allclose(a.contacts[k], b.contacts[k], rtol=1e-12, atol=1e-12), k


def test_write_refuses_to_overwrite(ds2d, tmp_path):
    (tmp_path / "p.dump").write_text("x")
    with pytest.raises(FileExistsError):
        cn.io.write_lammps(ds2d[0], tmp_path / "p.dump", tmp_path / "c.dump")


TRICLINIC = """ITEM: TIMESTEP
5
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS xy xz yz pp pp pp
0.0 11.0 1.0
0.0 10.0 0.0
0.0 10.0 0.0
ITEM: ATOMS id type xs ys zs radius
1 1 0.5 0.5 0.5 0.6
2 1 0.6 0.5 0.5 0.6
3 1 0.1 0.1 0.1 0.6
"""
TRICLINIC_LOCAL = """ITEM: TIMESTEP
5
ITEM: NUMBER OF ENTRIES
1
ITEM: BOX BOUNDS xy xz yz pp pp pp
0.0 11.0 1.0
0.0 10.0 0.0
0.0 10.0 0.0
ITEM: ENTRIES patom1 patom2 dist force fx fy fz
2 1 1 2 2 0 0
"""


def test_triclinic_box_and_scaled_coordinates(tmp_path):
    (tmp_path / "p").write_text(TRICLINIC)
    (tmp_path / "c").write_text(TRICLINIC_LOCAL)
    s = cn.read(tmp_path / "c", particles=tmp_path / "p")[0]
    assert s.box.triclinic and s.box.tilt.tolist() == [1.0, 0.0, 0.0]
    assert s.box.lo.tolist() == [0.0, 0.0, 0.0] and s.box.hi.tolist() == [10.0, 10.0, 10.0]
    # x = xlo + xs*Lx + ys*xy
    assert s.particles["x"].tolist()[:2] == [5.5, 6.5]
    c = s.contacts.iloc[0]
    assert (c["i"], c["j"]) == (1, 2)
    assert c["nx"] == pytest.approx(1.0) and c["fn"] == 2.0
    assert c["overlap"] == pytest.approx(0.2)


def test_ids_written_with_6_digits_are_refused(tmp_path):
    p = TRICLINIC.replace("1 1 0.5", "1234567 1 0.5")
    c = TRICLINIC_LOCAL.replace("2 1 1 2", "2 1.23457e+06 1 2")
    (tmp_path / "p").write_text(p)
    (tmp_path / "c").write_text(c)
    with pytest.raises(DumpParseError, match="dump_modify"):
        cn.read(tmp_path / "c", particles=tmp_path / "p")


def test_particle_and_contact_timesteps_must_match(tmp_path):
    (tmp_path / "p").write_text(TRICLINIC.replace("TIMESTEP\n5", "TIMESTEP\n6"))
    (tmp_path / "c").write_text(TRICLINIC_LOCAL)
    with pytest.raises(DumpParseError, match="timestep 5") as e:
        cn.read(tmp_path / "c", particles=tmp_path / "p")
    assert e.value.timestep == 5 and "'" + str(tmp_path / "c") + "'" in str(e.value)


def test_write_lammps_without_forces_and_empty_frames(tmp_path):
    # a geometric snapshot (no forces) and a frame with no contacts, built by hand
    import pandas as pd

    parts = pd.DataFrame(
        {
            "id": [1, 2, 3],
            "x": [0.0, 0.9, 5.0],
            "y": [0.0, 0.0, 5.0],
            "z": [0.0, 0.1, 0.0],
            "radius": [0.5, 0.5, 0.5],
        }
    )
    box = cn.Box([-1, -1, -1], [9, 9, 9], [True, False, False])
    geo = cn.Snapshot.from_pandas(parts, pd.DataFrame({"i": [2], "j": [1]}), box, frame=10)
    empty = cn.Snapshot.from_pandas(parts, None, box, frame=20)
    cn.io.write_lammps(cn.Dataset([geo, empty]), tmp_path / "p.dump", tmp_path / "c.dump")
    back = cn.read(tmp_path / "c.dump", particles=tmp_path / "p.dump")
    assert back.frames.tolist() == [10, 20]
    a = back[0].contacts.iloc[0]
    assert (a["i"], a["j"]) == (1, 2) and np.isnan(a["fn"]) and np.isnan(a["ft"])
    assert a["overlap"] == pytest.approx(1.0 - np.sqrt(0.82))
    assert back[1].n_contacts == 0


def test_time_units_and_label_items(tmp_path):
    p = TRICLINIC.replace(
        "ITEM: TIMESTEP\n5\n", "ITEM: TIMESTEP\n5\nITEM: UNITS\nlj\nITEM: TIME\n0.5\n", 1
    )
    c = TRICLINIC_LOCAL.replace("NUMBER OF ENTRIES", "NUMBER OF PAIRS").replace(
        "ITEM: ENTRIES", "ITEM: PAIRS"
    )
    (tmp_path / "p").write_text(p)
    (tmp_path / "c").write_text(c)
    s = cn.read(tmp_path / "c", particles=tmp_path / "p")[0]
    assert s.n_contacts == 1 and s.time == 0.5


ORTHO_P = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp pp pp
0.0 10.0
0.0 10.0
0.0 10.0
ITEM: ATOMS id type x y z radius
1 1 10.02 5 5 0.6
2 1 0.8 5 5 0.6
3 1 5 5 1 0.6
"""
ORTHO_C = """ITEM: TIMESTEP
{step}
ITEM: NUMBER OF ENTRIES
{n}
ITEM: BOX BOUNDS pp pp pp
0.0 10.0
0.0 10.0
0.0 10.0
ITEM: ENTRIES patom1 patom2 dist force fx fy fz
"""


def test_empty_frame_and_positions_outside_the_box(tmp_path):
    # LAMMPS re-wraps atoms only at re-neighbouring: x may exceed xhi by a little
    (tmp_path / "p").write_text(ORTHO_P.format(step=5) + ORTHO_P.format(step=6))
    c = ORTHO_C.format(step=5, n=1) + "2 1 0.78 1 -1 0 0\n" + ORTHO_C.format(step=6, n=0)
    (tmp_path / "c").write_text(c)
    s, e = cn.read(tmp_path / "c", particles=tmp_path / "p")
    assert s.particles["x"].tolist()[0] == pytest.approx(0.02)
    c0 = s.contacts.iloc[0]
    # the pair joins 1 (x = 0.02 once wrapped) and 2 (x = 0.8): normal +x
    assert (c0["i"], c0["j"], c0["nx"], c0["fn"]) == (1, 2, pytest.approx(1.0), 1.0)
    assert e.n_contacts == 0 and e.frame == 6
    assert list(e.contacts.columns) == list(s.contacts.columns)


def test_byte_offset_index_and_random_access():
    from contactnet.io._scan import index_frames, iter_blocks, parse_numeric

    for name in ("contacts2d.dump", "contacts3d.dump.gz"):
        path = str(D / name)
        idx = index_frames(path)
        frames = frames_of(D / name)
        assert [t for t, _, _ in idx] == [f["timestep"] for f in frames]
        import gzip

        with gzip.open(path) if name.endswith(".gz") else open(path, "rb") as f:
            raw = f.read()
        for t, off, line in idx:
            assert raw[off:].startswith(b"ITEM: TIMESTEP\n%d\n" % t)
            assert raw[:off].count(b"\n") + 1 == line
        # start at the last frame: same block as reading from the beginning
        k = len(idx) - 1
        it = iter_blocks(path, start=(idx[k][1], idx[k][2], k))
        last = next(it)
        it.close()
        assert last.timestep == frames[-1]["timestep"] and last.index == k
        assert np.array_equal(parse_numeric(last), frames[-1]["rows"])


def test_triclinic_real_dump():
    ds = cn.datasets.load("lammps-triclinic-2d")
    for fr, snap in zip(frames_of(D / "particles_tri.dump"), ds, strict=True):
        # by hand: bounding box -> cell, then the minimum image in fractional coordinates
        text = (D / "particles_tri.dump").read_text().splitlines()
        k = text.index(f"{fr['timestep']}") + 3
        xlo_b, xhi_b, xy = map(float, text[k + 1].split())
        ylo, yhi, _ = map(float, text[k + 2].split())
        xlo, xhi = xlo_b - min(0.0, xy), xhi_b - max(0.0, xy)
        assert snap.box.triclinic and snap.box.tilt.tolist() == [xy]
        assert snap.box.lo.tolist() == [xlo, ylo] and snap.box.hi.tolist() == [xhi, yhi]
        H = np.array([[xhi - xlo, xy], [0.0, yhi - ylo]])
        ids, r = col(fr, "id").astype(int), col(fr, "radius")
        x = np.column_stack([col(fr, "x"), col(fr, "y")])
        pairs = set()
        for a in range(len(ids)):
            d = x[a + 1 :] - x[a]
            s = np.linalg.solve(H, d.T).T
            s -= np.round(s)
            dist = np.linalg.norm(s @ H.T, axis=1)
            for b in np.flatnonzero(dist < r[a] + r[a + 1 :] - 1e-4):
                p, q = ids[a], ids[a + 1 + b]
                pairs.add((min(p, q), max(p, q)))
        got = set(zip(snap.contacts["i"].tolist(), snap.contacts["j"].tolist(), strict=True))
        assert pairs <= got and len(got - pairs) <= 2
        assert snap.n_contacts > 300
        # every disc in balance (fully periodic, no walls, at rest)
        tot = force_sums(snap)
        rattler = np.abs(tot).max(axis=1) < 1e-12
        assert np.abs(tot).max() < 1e-4 * snap.contacts["fn"].mean() and not rattler.all()
