# contactnet sample: VTKExporter files as YADE writes them by default (no body
# ids), a textExt x_y_z_r spheres file, and a user's own CSV export, all of one
# non-periodic 2-D run (the compress2d.py packing), with the contactnet snippet's
# CSV of the same iteration as the reference.
# Run: yade -n -x idless2d.py
import csv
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
O.run(int(11.4 / O.dt), True)
for b in top:
    O.bodies[b].state.vel = Vector3.Zero
O.run(5000, True)

# the reference: the contactnet snippet (ids, full precision)
export_contactnet("idless2d.%d" % O.iter)
# what a user has who exported with the defaults: no ids anywhere
vtk = export.VTKExporter("idless2d")
vtk.exportSpheres(numLabel=O.iter)
vtk.exportInteractions(numLabel=O.iter)
# ... or with forces but still without ids
export.VTKExporter("idless2dforces").exportInteractions(
    what=dict(normal="i.geom.normal", normalForce="i.phys.normalForce",
              shearForce="i.phys.shearForce", penetrationDepth="i.geom.penetrationDepth"),
    numLabel=O.iter)
export.textExt("idless2d.%d.xyzr.txt" % O.iter, format="x_y_z_r", comment="idless2d.py, iteration %d" % O.iter)

# a user's own CSV export, as one would write it
with open("user2d.%d.intrs.csv" % O.iter, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["id1", "id2", "nx", "ny", "nz", "fnx", "fny", "fnz", "fsx", "fsy", "fsz"])
    for i in O.interactions:
        if not i.isReal:
            continue
        n, fn, fs = i.geom.normal, i.phys.normalForce, i.phys.shearForce
        w.writerow([i.id1, i.id2, n[0], n[1], n[2], fn[0], fn[1], fn[2], fs[0], fs[1], fs[2]])
with open("user2d.%d.bodies.csv" % O.iter, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["id", "x", "y", "z", "r", "fixed"])
    for b in O.bodies:
        p = b.state.pos
        w.writerow([b.id, p[0], p[1], p[2], b.shape.radius, int(not b.dynamic)])
print("iteration", O.iter, "unbalanced force", unbalancedForce())
