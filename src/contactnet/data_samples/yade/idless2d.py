# contactnet sample: VTKExporter files as YADE writes them by default (no body
# ids), a textExt x_y_z_r spheres file, and a user's own CSV export, all of one
# non-periodic 2-D run (the compress2d.py packing), with the contactnet snippet's
# CSV of the same iteration as the reference.
# Run: yade -n -x idless2d.py
import csv
from yade import export

exec(open("contactnet_export.py").read())

exec(open("packings.py").read())
compressed_2d(relax=5000)

# the reference: the contactnet snippet (ids, full precision)
export_contactnet("idless2d.%d" % O.iter)
# what a user has who exported with the defaults: no ids anywhere
vtk = export.VTKExporter("idless2d")
vtk.exportSpheres(numLabel=O.iter)
vtk.exportInteractions(numLabel=O.iter)
# ... or with forces but still without ids
export.VTKExporter("idless2dforces").exportInteractions(
    what=dict(
        normal="i.geom.normal",
        normalForce="i.phys.normalForce",
        shearForce="i.phys.shearForce",
        penetrationDepth="i.geom.penetrationDepth",
    ),
    numLabel=O.iter,
)
export.textExt(
    "idless2d.%d.xyzr.txt" % O.iter, format="x_y_z_r", comment="idless2d.py, iteration %d" % O.iter
)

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
