# Shared set-up of the contactnet YADE samples (exec()'d by compress2d.py,
# settle3d.py, idless2d.py, idless3dp.py): FrictMat (Young 5e7, Poisson 0.3,
# friction atan 0.5, density 2500), Cundall-Strack contacts, damping 0.4, and
# the LAMMPS samples' initial positions.
import math


def frict_material():
    O.materials.append(
        FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500)
    )


def lammps_atoms(path):
    """Rows 'id type diameter density x y z' of a LAMMPS data file's 'Atoms # sphere' section."""
    lines = open(path).read().splitlines()
    return [l.split() for l in lines[lines.index("Atoms # sphere") + 2 :] if l.strip()]


def frict_engines(gravity=(0, 0, 0)):
    """The engines, and the time step (call after the bodies are appended)."""
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom()],
            [Ip2_FrictMat_FrictMat_FrictPhys()],
            [Law2_ScGeom_FrictPhys_CundallStrack()],
        ),
        NewtonIntegrator(damping=0.4, gravity=gravity),
    ]
    O.dt = 0.5 * PWaveTimeStep()


def compressed_2d(relax):
    """The 2-D packing of init2d.data: discs (blockedDOFs 'zXY') compressed in y by the top
    wall of fixed spheres moving down 11.4 at speed 1, then ``relax`` iterations at rest."""
    frict_material()
    top = []
    for a in lammps_atoms("init2d.data"):
        t, d, x, y = int(a[1]), float(a[2]), float(a[4]), float(a[5])
        b = sphere((x, y, 0.0), d / 2, fixed=(t == 2))
        if t == 1:
            b.state.blockedDOFs = "zXY"
        bid = O.bodies.append(b)
        if t == 2 and y > 23.5:
            top.append(bid)
    frict_engines()
    for b in top:
        O.bodies[b].state.vel = Vector3(0, -1.0, 0)
    O.run(int(11.4 / 1.0 / O.dt), True)
    for b in top:
        O.bodies[b].state.vel = Vector3.Zero
    O.run(relax, True)
