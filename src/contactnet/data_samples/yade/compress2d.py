# contactnet sample: 2-D polydisperse frictional discs (YADE, spheres with
# blocked z translation and x/y rotation) compressed in y between walls of
# fixed spheres (type 2 of init2d.data), then relaxed.
# Run: yade -n -x compress2d.py
from yade import export

exec(open("contactnet_export.py").read())

exec(open("packings.py").read())
compressed_2d(relax=20000)

vtk = export.VTKExporter("yade2d")
for k in range(2):
    O.run(500, True)
    export_contactnet("yade2d.%d" % O.iter)
    vtk.exportSpheres(
        what=dict(id="b.id", dynamic="b.dynamic", vel="b.state.vel"), numLabel=O.iter
    )
    vtk.exportInteractions(
        what=dict(
            id1="i.id1",
            id2="i.id2",
            normal="i.geom.normal",
            penetrationDepth="i.geom.penetrationDepth",
            contactPoint="i.geom.contactPoint",
            normalForce="i.phys.normalForce",
            shearForce="i.phys.shearForce",
        ),
        numLabel=O.iter,
    )
print("unbalanced force", unbalancedForce())
