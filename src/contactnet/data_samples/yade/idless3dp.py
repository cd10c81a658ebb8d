# contactnet sample: VTKExporter files as YADE writes them by default (no body
# ids) in a periodic 3-D cell, with exportPeriodicCell and a textExt x_y_z_r
# spheres file (unwrapped positions), and an interactions export with the ids
# (same iteration) as the reference. The settle3d.py packing, with its first
# 150 mobile spheres only (small files), and the mobile spheres started one
# period (+6 in x) away: the same physical state, but their unwrapped positions
# (textExt, the interaction end points) are outside the cell, as after a
# particle crossed the boundary, while exportSpheres writes them wrapped.
# Run: yade -n -x idless3dp.py
import math
from yade import export

O.periodic = True
O.cell.setBox(6, 6, 34)
O.materials.append(FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500))
lines = open("init3d.data").read().splitlines()
atoms = [l.split() for l in lines[lines.index("Atoms # sphere") + 2:] if l.strip()]
mobile = 0
for a in atoms:
    t, d, x, y, z = int(a[1]), float(a[2]), float(a[4]), float(a[5]), float(a[6])
    if t == 1:
        mobile += 1
        if mobile > 150:
            continue
        x += 6.0
    O.bodies.append(sphere((x, y, z), d / 2, fixed=(t == 2)))

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.4, gravity=(0, 0, -9.81)),
]
O.dt = 0.5 * PWaveTimeStep()
O.run(int(10.0 / O.dt), True)

forces = dict(normal="i.geom.normal", normalForce="i.phys.normalForce",
              shearForce="i.phys.shearForce", penetrationDepth="i.geom.penetrationDepth")
vtk = export.VTKExporter("idless3dp")
vtk.exportSpheres(numLabel=O.iter)
vtk.exportInteractions(numLabel=O.iter)
vtk.exportPeriodicCell(numLabel=O.iter)
withforces = export.VTKExporter("idless3dpforces")
withforces.exportInteractions(what=forces, numLabel=O.iter)
withforces.exportPeriodicCell(numLabel=O.iter)
# the reference: the same with the ids (and the spheres with theirs)
ref = export.VTKExporter("idless3dpref")
ref.exportSpheres(what=dict(id="b.id", dynamic="b.dynamic"), numLabel=O.iter)
ref.exportInteractions(what=dict(id1="i.id1", id2="i.id2", **forces), numLabel=O.iter)
export.textExt("idless3dp.%d.xyzr.txt" % O.iter, format="x_y_z_r", comment="idless3dp.py, iteration %d" % O.iter)
print("iteration", O.iter, "unbalanced force", unbalancedForce(), "bodies", len(O.bodies))
