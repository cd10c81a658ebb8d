import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import EllipseCollection, LineCollection

import contactnet as cn
from contactnet.plot import packing


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def periodic_pair():
    # particle 2 sits across the periodic x boundary from particle 1
    p = pd.DataFrame({"id": [1, 2, 3], "x": [0.2, 3.7, 1.1], "y": [1.0, 1.0, 1.0], "radius": 0.5})
    c = pd.DataFrame({"i": [1, 1], "j": [2, 3], "fn": [2.0, 4.0], "ft": [0.0, 0.0]})
    return cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [4, 2], [True, False]))


def test_discs_to_scale_and_lines_follow_fn():
    snap = cn.datasets.load("lattice-2d")[0]
    ax = packing(snap)
    discs = [a for a in ax.collections if isinstance(a, EllipseCollection)]
    lines = [a for a in ax.collections if isinstance(a, LineCollection)]
    assert len(discs) == 1 and len(lines) == 1
    np.testing.assert_allclose(discs[0].get_offsets(), snap.positions)
    # colour array is fn of every contact, segments join the centres
    np.testing.assert_allclose(np.sort(lines[0].get_array()), np.sort(snap.contacts.fn.to_numpy()))
    seg = lines[0].get_segments()
    ci, cj = snap.contact_index()
    np.testing.assert_allclose(np.asarray(seg)[:, 0], snap.positions[ci])
    np.testing.assert_allclose(np.asarray(seg)[:, 1], snap.positions[cj])
    w = np.asarray(lines[0].get_linewidths())
    fn = snap.contacts.fn.to_numpy()
    assert np.corrcoef(w, fn)[0, 1] > 0.999  # widths are linear in fn


def test_periodic_contact_is_drawn_as_two_stubs_inside_the_box():
    snap = periodic_pair()
    ax = packing(snap, colorbar=False)
    lines = next(a for a in ax.collections if isinstance(a, LineCollection))
    segs = np.asarray(lines.get_segments())
    assert len(segs) == 3  # one ordinary contact, two stubs for the periodic one
    lengths = np.linalg.norm(segs[:, 1] - segs[:, 0], axis=1)
    np.testing.assert_allclose(sorted(lengths), [0.25, 0.25, 0.9])


def test_highlight_splits_background_and_chosen_contacts():
    snap = periodic_pair()
    ax = packing(snap, highlight=[1], colorbar=False)
    lines = [a for a in ax.collections if isinstance(a, LineCollection)]
    assert len(lines) == 2
    assert len(lines[0].get_segments()) == 2 and len(lines[1].get_segments()) == 1
    np.testing.assert_allclose(lines[1].get_array(), [4.0])


def test_3d_slab_projection_keeps_only_the_slab():
    p = pd.DataFrame(
        {
            "id": [1, 2, 3],
            "x": [1.0, 1.9, 1.0],
            "y": [1.0, 1.0, 1.0],
            "z": [2.0, 2.0, 3.5],
            "radius": 0.5,
        }
    )
    c = pd.DataFrame({"i": [1], "j": [2], "fn": [1.0], "ft": [0.0]})
    snap = cn.Snapshot.from_pandas(p, c, cn.Box([0, 0, 0], [4, 4, 4]))
    ax = packing(snap, slab=(1.5, 2.5), normal_axis=2)
    discs = next(a for a in ax.collections if isinstance(a, EllipseCollection))
    np.testing.assert_allclose(discs.get_offsets(), [[1.0, 1.0], [1.9, 1.0]])


@pytest.mark.parametrize(
    "name", ["lammps-settle-3d", "liggghts-settle-3d", "yade-settle-3d", "dem-silo-3d"]
)
def test_3d_default_slab_goes_through_the_grains_and_says_so(name):
    snap = cn.datasets.load(name)[-1]
    ax = packing(snap)
    discs = next(a for a in ax.collections if isinstance(a, EllipseCollection))
    p = snap.particles
    grains = p[~p.wall]
    n_grains = int(
        np.isin(np.asarray(discs.get_offsets())[:, 1], grains.z.to_numpy()).sum()
    )  # 2nd column: z
    assert len(discs.get_offsets()) >= 10 and n_grains > 0
    assert "slab" in ax.get_xlabel()
    # a vertical section: z is on the picture's vertical axis
    assert ax.get_ylabel() == "$z$"
    lines = [a for a in ax.collections if isinstance(a, LineCollection)]
    assert sum(len(ln.get_segments()) for ln in lines) > 0


def test_colorbar_is_as_tall_as_the_axes():
    snap = cn.datasets.load("lammps-compress-2d")[-1]
    ax = packing(snap)
    fig = ax.figure
    fig.canvas.draw()
    cax = ax.child_axes[0]
    a, c = ax.get_position(), cax.get_position()
    assert c.height == pytest.approx(a.height, rel=1e-6)
    assert ax.get_title() == ""
