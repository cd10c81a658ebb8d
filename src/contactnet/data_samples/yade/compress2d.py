# contactnet sample: 2-D polydisperse frictional discs (YADE, spheres with
# blocked z translation and x/y rotation) compressed in y between walls of
# fixed spheres (type 2 of init2d.data), then relaxed.
# Run: yade -n -x compress2d.py
import math
from yade import export

exec(open("contactnet_export.py").read())

O.materials.append(FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500))
lines = open("init2d.data").read().splitlines()
atoms = [l.split() for l in lines[lines.index("Atoms # sphere") + 2:] if l.strip()]
top = []
for a in atoms:
    t, d, x, y = int(a[1]), float(a[2]), float(a[4]), float(a[5])
    b = sphere((x, y, 0.0), d / 2, fixed=(t == 2))
    if t == 1:
        b.state.blockedDOFs = "zXY"
    bid = O.bodies.append(b)
    if t == 2 and y > 23.5:
        top.append(bid)

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.4),
]
O.dt = 0.5 * PWaveTimeStep()
for b in top:
    O.bodies[b].state.vel = Vector3(0, -1.0, 0)
t_move = 11.4 / 1.0
O.run(int(t_move / O.dt), True)
for b in top:
    O.bodies[b].state.vel = Vector3.Zero
O.run(20000, True)

vtk = export.VTKExporter("yade2d")
for k in range(2):
    O.run(500, True)
    export_contactnet("yade2d.%d" % O.iter)
    vtk.exportSpheres(what=dict(id="b.id", dynamic="b.dynamic", vel="b.state.vel"), numLabel=O.iter)
    vtk.exportInteractions(what=dict(id1="i.id1", id2="i.id2", normal="i.geom.normal",
                                     penetrationDepth="i.geom.penetrationDepth",
                                     contactPoint="i.geom.contactPoint",
                                     normalForce="i.phys.normalForce", shearForce="i.phys.shearForce"),
                           numLabel=O.iter)
print("unbalanced force", unbalancedForce())
