# contactnet sample: 3-D polydisperse frictional spheres (YADE) settled under
# gravity (-z) onto a floor of fixed spheres (type 2 of init3d.data) in a
# periodic cell 6 x 6 x 34 (the tall z period keeps the free surface apart
# from the floor's image).
# Run: yade -n -x settle3d.py
import math

exec(open("contactnet_export.py").read())

O.periodic = True
O.cell.setBox(6, 6, 34)
O.materials.append(FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500))
lines = open("init3d.data").read().splitlines()
atoms = [l.split() for l in lines[lines.index("Atoms # sphere") + 2:] if l.strip()]
for a in atoms:
    t, d, x, y, z = int(a[1]), float(a[2]), float(a[4]), float(a[5]), float(a[6])
    O.bodies.append(sphere((x, y, z), d / 2, fixed=(t == 2)))

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.4, gravity=(0, 0, -9.81)),
]
O.dt = 0.5 * PWaveTimeStep()
O.run(int(6.0 / O.dt), True)
for k in range(3):
    O.run(1000, True)
    export_contactnet("yade3d.%d" % O.iter)
print("unbalanced force", unbalancedForce())
