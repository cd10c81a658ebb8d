# contactnet sample: VTKExporter files as YADE writes them by default (no body
# ids) in a periodic 3-D cell, with exportPeriodicCell and a textExt x_y_z_r
# spheres file (unwrapped positions), and an interactions export with the ids
# (same iteration) as the reference. The settle3d.py packing, with its first
# 150 mobile spheres only (small files), and the mobile spheres started one
# period (+6 in x) away: the same physical state, but their unwrapped positions
# (textExt, the interaction end points) are outside the cell, as after a
# particle crossed the boundary, while exportSpheres writes them wrapped.
# Run: yade -n -x idless3dp.py
from yade import export

O.periodic = True
O.cell.setBox(6, 6, 34)
exec(open("packings.py").read())
frict_material()
mobile = 0
for a in lammps_atoms("init3d.data"):
    t, d, x, y, z = int(a[1]), float(a[2]), float(a[4]), float(a[5]), float(a[6])
    if t == 1:
        mobile += 1
        if mobile > 150:
            continue
        x += 6.0
    O.bodies.append(sphere((x, y, z), d / 2, fixed=(t == 2)))

frict_engines(gravity=(0, 0, -9.81))
O.run(int(10.0 / O.dt), True)

forces = dict(
    normal="i.geom.normal",
    normalForce="i.phys.normalForce",
    shearForce="i.phys.shearForce",
    penetrationDepth="i.geom.penetrationDepth",
)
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
export.textExt(
    "idless3dp.%d.xyzr.txt" % O.iter,
    format="x_y_z_r",
    comment="idless3dp.py, iteration %d" % O.iter,
)
print("iteration", O.iter, "unbalanced force", unbalancedForce(), "bodies", len(O.bodies))
