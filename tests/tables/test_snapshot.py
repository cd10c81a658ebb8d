import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, Snapshot, ValidationError
from contactnet.tables import CONTACTS, PARTICLES


def chain(n=4, periodic=False):
    """n discs of radius 0.5 in a row along x with spacing 0.9 (each overlaps the next)."""
    x = 0.9 * np.arange(n) + 0.5
    p = pd.DataFrame({"id": np.arange(10, 10 + n), "x": x, "y": np.full(n, 1.0), "radius": 0.5})
    c = pd.DataFrame({"i": p.id[:-1].to_numpy(), "j": p.id[1:].to_numpy(), "fn": 1.0, "ft": 0.0})
    box = Box([0, 0], [0.9 * n, 2.0], [periodic, False])
    return p, c, box


def test_from_pandas_computes_normals_and_keeps_schema():
    p, c, box = chain()
    s = Snapshot.from_pandas(p, c, box, frame=7)
    assert s.dim == 2 and s.frame == 7
    np.testing.assert_allclose(s.contacts[["nx", "ny", "nz"]].to_numpy(), [[1, 0, 0]] * 3)
    assert list(s.particles.columns) == list(PARTICLES.required)
    assert list(s.contacts.columns) == list(CONTACTS.required)
    for col, t in PARTICLES.required.items():
        assert s.particles[col].dtype == t.to_pandas_dtype(), col
    assert (s.particles["frame"] == 7).all() and (s.contacts["frame"] == 7).all()
    assert (s.particles["type"] == 1).all() and not s.particles["wall"].any()


def test_pairs_are_ordered_and_vectors_flipped():
    p, c, box = chain()
    c = c.assign(nx=1.0, ny=0.0, fx=-2.0, fy=0.5)
    swapped = c.rename(columns={"i": "j", "j": "i"}).assign(nx=-1.0, fx=2.0, fy=-0.5)
    a = Snapshot.from_pandas(p, c, box)
    b = Snapshot.from_pandas(p, swapped, box)
    assert (b.contacts["i"] < b.contacts["j"]).all()
    pd.testing.assert_frame_equal(a.contacts, b.contacts)
    np.testing.assert_allclose(b.contacts["fx"], -2.0)


def test_minimum_image_normal_across_periodic_boundary():
    p = pd.DataFrame({"id": [1, 2], "x": [0.2, 3.8], "y": [1.0, 1.0], "radius": [0.5, 0.5]})
    c = pd.DataFrame({"i": [1], "j": [2], "fn": [1.0], "ft": [0.0]})
    s = Snapshot.from_pandas(p, c, Box([0, 0], [4, 2], [True, False]))
    np.testing.assert_allclose(s.normals, [[-1.0, 0.0]])


def test_positions_wrapped_along_periodic_axes_only():
    p = pd.DataFrame({"id": [1], "x": [4.5], "y": [2.5], "radius": [0.5]})
    s = Snapshot.from_pandas(p, None, Box([0, 0], [4, 2], [True, False]))
    assert s.particles.loc[0, "x"] == pytest.approx(0.5)
    assert s.particles.loc[0, "y"] == pytest.approx(2.5)


def test_empty_contacts_keep_full_schema():
    p, _, box = chain()
    for contacts in (None, pd.DataFrame({"i": [], "j": []})):
        s = Snapshot.from_pandas(p, contacts, box)
        assert len(s.contacts) == 0
        assert list(s.contacts.columns) == list(CONTACTS.required)
        for col, t in CONTACTS.required.items():
            assert s.contacts[col].dtype == t.to_pandas_dtype(), col


def test_contacts_without_forces_are_nan_and_flagged():
    p, c, box = chain()
    s = Snapshot.from_pandas(p, c[["i", "j"]], box)
    assert np.isnan(s.contacts["fn"]).all() and not s.has_forces
    assert Snapshot.from_pandas(p, c, box).has_forces


@pytest.mark.parametrize(
    "mutate, problem, match",
    [
        (
            lambda p, c: (pd.concat([p, p.iloc[[1]]]), c),
            "duplicate_ids",
            r"duplicate ids: 1 offending row\(s\), first: \[11\]",
        ),
        (
            lambda p, c: (
                p,
                pd.concat([c, pd.DataFrame({"i": [10], "j": [99], "fn": [1.0], "ft": [0.0]})]),
            ),
            "unknown_particles",
            r"do not exist.*1 offending row\(s\), first: \[\(10, 99\)\]",
        ),
        (
            lambda p, c: (
                p,
                pd.concat([c, pd.DataFrame({"i": [11], "j": [11], "fn": [1.0], "ft": [0.0]})]),
            ),
            "self_contacts",
            r"self-contacts.*\(11, 11\)",
        ),
        (
            lambda p, c: (
                p,
                pd.concat([c, pd.DataFrame({"i": [11], "j": [10], "fn": [1.0], "ft": [0.0]})]),
            ),
            "duplicate_pairs",
            r"same pair more than once.*\(10, 11\)",
        ),
        (
            lambda p, c: (p.assign(x=p.x.where(p.id != 12, np.nan)), c),
            "non_finite",
            r"non-finite values in column 'x'.*\[12\]",
        ),
        (
            lambda p, c: (p, c.assign(fn=[1.0, np.inf, 1.0])),
            "non_finite",
            r"column 'fn'.*\(11, 12\)",
        ),
        (lambda p, c: (p, c.assign(fn=[1.0, np.nan, 1.0])), "non_finite", r"NaN in every row"),
        (
            lambda p, c: (p.assign(radius=[0.5, 0.0, -1.0, 0.5]), c),
            "radius",
            r"non-positive radii: 2 offending row\(s\), first: \[11, 12\]",
        ),
        (
            lambda p, c: (p, c.assign(nx=1.01, ny=0.0)),
            "normal_length",
            r"length is not 1 within 1e-6 \(i, j\): 3 offending",
        ),
        (
            lambda p, c: (p, c.assign(nx=np.cos(0.01), ny=np.sin(0.01))),
            "normal_direction",
            r"disagree with the particle positions.*3 offending",
        ),
        (
            lambda p, c: (p, c.assign(fn=[1.0, -0.5, 1.0])),
            "negative_force",
            r"negative 'fn'.*\(11, 12\)",
        ),
        (
            lambda p, c: (p.drop(columns="radius"), c),
            "missing_columns",
            r"missing required column",
        ),
    ],
)
def test_validation_errors_name_problem_rows_and_count(mutate, problem, match):
    p, c, box = chain()
    p2, c2 = mutate(p, c)
    with pytest.raises(ValidationError, match=match) as info:
        Snapshot.from_pandas(p2, c2, box)
    assert info.value.problem == problem
    assert info.value.count >= 1
    assert isinstance(info.value, cn.ContactnetError) and isinstance(info.value, ValueError)


def test_small_normal_error_within_tolerance_is_accepted():
    p, c, box = chain()
    tiny = 5e-4  # rad, below the 1e-3 tolerance
    s = Snapshot.from_pandas(p, c.assign(nx=np.cos(tiny), ny=np.sin(tiny)), box)
    assert len(s.contacts) == 3


def test_dimension_must_be_2_or_3():
    p, c, _ = chain()
    with pytest.raises(ValidationError, match="2 or 3"):
        Snapshot.from_pandas(p, c, ([0], [5]))
    with pytest.raises(ValidationError, match="2 or 3"):
        Snapshot.from_pandas(p, c, ([0, 0, 0, 0], [5, 5, 5, 5]))


def test_wall_sides_on_lattice_sample_closed_box():
    snap = cn.datasets.load("lattice-2d")[0]
    sides = snap.wall_sides()
    p = snap.particles.set_index("id")
    c = snap.contacts
    wall = p["wall"]
    # independent restatement: wall particles touching a grain, within their radius of the extreme
    touching = set(c.i[wall[c.i].to_numpy() & ~wall[c.j].to_numpy()]) | set(
        c.j[wall[c.j].to_numpy() & ~wall[c.i].to_numpy()]
    )
    w = p.loc[sorted(touching)]
    for ax, col in enumerate("xy"):
        lo, hi = sides[ax]
        want_lo = w.index[w[col] <= w[col].min() + w.radius]
        want_hi = w.index[w[col] >= w[col].max() - w.radius]
        assert sorted(lo) == sorted(want_lo) and sorted(hi) == sorted(want_hi)
        assert len(lo) >= 9 and len(hi) >= 9
    # a wall particle in the middle of the bottom row is on the low y wall only
    bottom = w[w.y == w.y.min()].index[len(w[w.y == w.y.min()]) // 2]
    assert bottom in sides[1][0] and bottom not in sides[0][0] and bottom not in sides[0][1]
    # the corner discs touch only wall discs: on no side
    corner = int(snap.particles.id.iloc[0])
    assert all(corner not in a for pair in sides.values() for a in pair)


def column(floor_only):
    """Discs stacked in y on a floor of 3 wall discs; a lid of 3 wall discs unless floor_only."""
    rows = [{"id": k + 1, "x": float(k), "y": 0.0, "wall": True} for k in range(3)]
    rows += [{"id": 10 + k, "x": 1.0, "y": 0.95 * (k + 1), "wall": False} for k in range(3)]
    if not floor_only:
        rows += [{"id": 20 + k, "x": float(k), "y": 3.8, "wall": True} for k in range(3)]
    p = pd.DataFrame(rows).assign(radius=0.5)
    c = pd.DataFrame(
        {
            "i": [2, 10, 11] + ([] if floor_only else [12]),
            "j": [10, 11, 12] + ([] if floor_only else [21]),
        }
    )
    return Snapshot.from_pandas(p, c.assign(fn=1.0, ft=0.0), Box([-1, -1], [3, 5], [False, False]))


def test_lone_floor_is_a_low_wall_only_and_a_lid_is_the_high_wall():
    lo, hi = column(floor_only=True).wall_sides()[1]
    assert lo.tolist() == [2] and hi.tolist() == []
    lo, hi = column(floor_only=False).wall_sides()[1]
    assert lo.tolist() == [2] and hi.tolist() == [21]
    # x: the floor and lid discs touch grains from below/above only, never sideways
    assert column(floor_only=False).wall_sides()[0][0].tolist() == []


def test_rule_sentinel_mixes_particle_floor_and_explicit_lid(tmp_path):
    # A LIGGGHTS/YADE frame: a floor of fixed particles (sides by the rule) and a
    # virtual mesh lid with explicit bits. The floor must stay a low wall only:
    # the lone-floor rule, not the literal DESIGN 3.5 extremes (which put all three
    # floor discs, at one y, on both the low and the high side).
    from contactnet.tables import WALL_SIDE_RULE

    snap = column(floor_only=False)
    p = snap.particles
    side = np.where(p["id"].between(1, 3), WALL_SIDE_RULE, 0)
    side = np.where(p["id"] == 21, 1 << 3, side)  # the lid disc in contact: y high (bit 2*1+1)
    mixed = Snapshot(p.assign(wall_side=side.astype(np.int8)), snap.contacts, snap.box)
    lo, hi = mixed.wall_sides()[1]
    assert lo.tolist() == [2] and hi.tolist() == [21]
    # the rule's part is what the rule gives for the floor alone
    assert lo.tolist() == column(floor_only=True).wall_sides()[1][0].tolist()
    # explicit bits are taken as they are, even where the rule would say otherwise
    only_bits = Snapshot(
        p.assign(wall_side=np.where(p["id"] == 21, 1 << 3, 0).astype(np.int8)),
        snap.contacts,
        snap.box,
    )
    assert only_bits.wall_sides()[1][0].tolist() == [] and only_bits.wall_sides()[1][
        1
    ].tolist() == [21]
    # and it round-trips through the store as the value -1
    back = cn.Dataset([mixed]).to_parquet(tmp_path / "ds")[0]
    assert (back.particles["wall_side"] == mixed.particles["wall_side"]).all()
    assert [a.tolist() for a in back.wall_sides()[1]] == [[2], [21]]


def test_with_wall_sides_slab_and_ids():
    p, c, box = chain(5)
    s = Snapshot.from_pandas(p.assign(wall=[True, False, False, False, True]), c, box)
    assert s.wall_sides()[0][0].tolist() == [10] and s.wall_sides()[0][1].tolist() == [14]
    assert all(len(a) == 0 for a in s.wall_sides()[1])
    s2 = s.with_wall_sides({"x": ([11], ("slab", 3.0, 10.0))})
    lo, hi = s2.wall_sides()[0]
    assert lo.tolist() == [11]
    assert hi.tolist() == [13, 14]  # x = 3.2 and 4.1 lie in the slab [3, 10]


def test_contact_points_midway_through_overlap():
    p, c, box = chain()
    s = Snapshot.from_pandas(p, c, box)
    # overlap 0.1 between centres 0.9 apart: point at x_i + (0.5 - 0.05)
    np.testing.assert_allclose(s.contact_points()[:, 0], p.x[:-1].to_numpy() + 0.45)


def test_from_arrow_tables_are_editable_copies_of_the_arrow_tables():
    p, c, box = chain()
    s = Snapshot.from_pandas(p, c, box, frame=3)
    pt, ct = s.to_arrow()
    back = Snapshot.from_arrow(s.frame_row(), pt, ct)
    pd.testing.assert_frame_equal(back.contacts, s.contacts, check_exact=True)
    pd.testing.assert_frame_equal(back.particles, s.particles, check_exact=True)
    back.contacts.loc[0, "fn"] = -5.0  # read-only zero-copy arrays refused this
    back.particles.loc[1, "x"] = -7.0
    # the Arrow tables, which belong to the caller, are unchanged
    assert ct.column("fn").to_pylist() == s.contacts["fn"].tolist()
    assert pt.column("x").to_pylist() == s.particles["x"].tolist()
