"""Run the real engines on tiny inputs and read what they write (skipped without them).

CI has no engines: the bundled samples carry the real-engine checks there. These
tests re-derive the conventions from fresh output wherever an engine is installed.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import contactnet as cn

pytestmark = pytest.mark.engine

TWO = """two overlapping spheres

2 atoms
1 atom types

0 10 xlo xhi
0 10 ylo yhi
0 10 zlo zhi

Atoms # sphere

1 1 1.0 1.0 4.0 5.0 5.0
2 1 1.0 1.0 4.9 5.2 5.1
"""

LMP = """units lj
atom_style sphere
boundary p p p
newton off
comm_modify vel yes
read_data two.data
pair_style gran/hooke/history 2000.0 NULL 50.0 NULL 0.5 1
pair_coeff * *
timestep 0.0001
velocity all set 0 0 0
fix 1 all nve/sphere
compute pl all pair/local dist force fx fy fz p1 p2 p3 p4
compute prop all property/local patom1 patom2
dump p all custom 1 p.dump id type x y z radius fx fy fz
dump c all local 1 c.dump c_prop[1] c_prop[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] c_pl[6] c_pl[7] c_pl[8] c_pl[9]
run 2
"""


def _run(cmd, cwd):
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed")
def test_lammps_two_spheres(tmp_path):
    (tmp_path / "two.data").write_text(TWO)
    (tmp_path / "in.two").write_text(LMP)
    _run(["lmp", "-in", "in.two", "-log", "log.lammps"], tmp_path)
    ds = cn.read(
        tmp_path / "c.dump", particles=tmp_path / "p.dump", input_script=tmp_path / "log.lammps"
    )
    for s in ds:
        assert s.n_contacts == 1
        c = s.contacts.iloc[0]
        x = s.positions
        d = x[1] - x[0]
        assert np.allclose([c["nx"], c["ny"], c["nz"]], d / np.linalg.norm(d), atol=1e-5)
        assert c["fn"] == pytest.approx(2000.0 * (1.0 - np.linalg.norm(d)), rel=2e-2)  # + damping
        # the engine's per-atom force on atom 1 is the contact force on i (to the damping term,
        # which pair/local re-evaluates with the end-of-step velocities)
        assert np.allclose(
            s.contacts[["fx", "fy", "fz"]].to_numpy()[0],
            s.particles[["fx", "fy", "fz"]].to_numpy()[0],
            rtol=1e-2,
            atol=1e-6,
        )


LIG = """atom_style granular
atom_modify map array
boundary p p p
newton off
communicate single vel yes
units si
read_data two.data
fix m1 all property/global youngsModulus peratomtype 5.e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 0.00001
fix 1 all nve/sphere
compute c all pair/gran/local delta id force pos
dump p all custom 1 p.dump id type x y z radius fx fy fz
dump c all local 1 c.dump c_c[1] c_c[2] c_c[3] c_c[4] c_c[5] c_c[6] c_c[7] c_c[8] c_c[9] c_c[10] c_c[11] c_c[12] c_c[13]
run 2
"""


GRANULAR = (
    LMP.replace(
        "pair_style gran/hooke/history 2000.0 NULL 50.0 NULL 0.5 1\npair_coeff * *",
        "pair_style granular\npair_coeff * * hooke 2000.0 0.5 tangential linear_history 571.4 1.0 0.5",
    )
    .replace("velocity all set 0 0 0", "group a1 id 1\nvelocity a1 set 0.0 0.5 0.3")
    .replace("run 2", "run 20")
)


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed")
def test_lammps_pair_style_granular_tangential_force(tmp_path):
    # p1 p2 p3 are the tangential force on patom1 for pair_style granular too
    (tmp_path / "two.data").write_text(TWO)
    (tmp_path / "in.two").write_text(GRANULAR)
    _run(["lmp", "-in", "in.two", "-log", "log.lammps"], tmp_path)
    s = cn.read(
        tmp_path / "c.dump", particles=tmp_path / "p.dump", input_script=tmp_path / "log.lammps"
    )[-1]
    assert s.contacts["ft"].iloc[0] > 0.1
    assert np.allclose(
        s.contacts[["fx", "fy", "fz"]].to_numpy()[0],
        s.particles[["fx", "fy", "fz"]].to_numpy()[0],
        rtol=1e-4,
        atol=1e-4,
    )


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS not installed")
def test_liggghts_two_spheres(tmp_path):
    (tmp_path / "two.data").write_text(TWO.replace("1.0 1.0 4", "1.0 2500 4"))
    (tmp_path / "in.two").write_text(LIG)
    _run(["liggghts", "-in", "in.two", "-log", "log.liggghts"], tmp_path)
    ds = cn.read(
        tmp_path / "c.dump", particles=tmp_path / "p.dump", input_script=tmp_path / "log.liggghts"
    )
    assert ds.provenance["format"] == "liggghts"
    for s in ds:
        assert s.n_contacts == 1
        c = s.contacts.iloc[0]
        d = s.positions[1] - s.positions[0]
        assert c["overlap"] == pytest.approx(1.0 - np.linalg.norm(d), rel=1e-4)
        assert np.allclose(
            s.contacts[["fx", "fy", "fz"]].to_numpy()[0],
            s.particles[["fx", "fy", "fz"]].to_numpy()[0],
            rtol=1e-2,
            atol=1e-6,
        )


YADE = """
from yade import export
exec(open('contactnet_export.py').read())
O.bodies.append([sphere((4.0, 5.0, 5.0), 0.5), sphere((4.9, 5.2, 5.1), 0.5)])
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]), NewtonIntegrator(damping=0.0)]
O.dt = 1e-6
O.run(2, True)
export_contactnet('two')
"""


@pytest.mark.skipif(shutil.which("yade") is None, reason="YADE not installed")
def test_yade_two_spheres(tmp_path):
    from ._independent import SAMPLES

    shutil.copy(SAMPLES / "yade" / "contactnet_export.py", tmp_path)
    (tmp_path / "two.py").write_text(YADE)
    _run(["yade", "-n", "-x", "two.py"], tmp_path)
    s = cn.read(tmp_path / "two.intrs.csv", particles=tmp_path / "two.spheres.txt")[0]
    assert s.n_contacts == 1
    c = s.contacts.iloc[0]
    d = s.positions[1] - s.positions[0]
    assert c["overlap"] == pytest.approx(1.0 - np.linalg.norm(d), rel=1e-3)
    # the force on body 0 (= i) points away from body 1
    F = s.contacts[["fx", "fy", "fz"]].to_numpy()[0]
    assert np.dot(F, d) < 0 and np.linalg.norm(F) == pytest.approx(
        np.hypot(c["fn"], c["ft"]), rel=1e-9
    )
