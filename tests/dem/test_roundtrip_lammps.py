"""DEM output written as LAMMPS dumps and read back by the LAMMPS reader is the same data."""

import numpy as np
import pytest

import contactnet as cn
from contactnet.dem import uniaxial_compression

io = pytest.importorskip("contactnet.io")


@pytest.fixture(scope="module")
def dem_output():
    return uniaxial_compression(
        60,
        dim=2,
        seed=4,
        ramp_time=3.0,
        max_time=20.0,
        settle_drag=2.0,
        frame_interval=10.0,
        progress=False,
    )


@pytest.mark.filterwarnings(
    "ignore:uniaxial_compression. not at rest:RuntimeWarning"
)  # not needed here
def test_dem_output_round_trips_through_lammps_dumps(dem_output, tmp_path):
    parts, cons = tmp_path / "dump.particles", tmp_path / "dump.contacts"
    io.write_lammps(dem_output, parts, cons)
    walls = dem_output[0].particles.loc[dem_output[0].particles["wall"], "id"].to_numpy()
    back = cn.read(cons, format="lammps", particles=parts, walls={"ids": walls.tolist()})
    assert len(back) == len(dem_output) >= 2
    for a, b in zip(dem_output, back, strict=True):
        assert a.frame == b.frame and a.dim == b.dim == 2
        pa, pb = a.particles, b.particles
        np.testing.assert_array_equal(pa["id"], pb["id"])
        np.testing.assert_array_equal(pa["wall"], pb["wall"])
        for col in ("x", "y", "radius", "vx", "vy", "fx", "fy"):
            np.testing.assert_allclose(pa[col], pb[col], rtol=1e-15, atol=1e-12)
        ca, cb = a.contacts, b.contacts
        assert len(ca) == len(cb) > 0
        np.testing.assert_array_equal(ca[["i", "j"]].to_numpy(), cb[["i", "j"]].to_numpy())
        scale = ca["fn"].mean()
        for col in ("nx", "ny", "fn", "ft", "fx", "fy"):
            np.testing.assert_allclose(ca[col], cb[col], rtol=1e-12, atol=1e-12 * scale)
