# contactnet sample: 3-D polydisperse frictional spheres (YADE) settled under
# gravity (-z) in an open box of facets (yade.geom.facetBox, no lid): the facets
# are primitive walls, read as virtual wall particles.
# The same frame is also written by yade.export.VTKExporter (spheres +
# interactions, the what= of docs/reading.md): VTK has no list of the
# non-sphere bodies, so the reader takes the body ids missing from the
# spheres export as the facets.
# Run: yade -n -x facets3d.py
import math
from yade import export, geom

exec(open("contactnet_export.py").read())

O.materials.append(FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500))
O.bodies.append(geom.facetBox((3, 3, 8), (3, 3, 8), wallMask=31))  # all faces but the top (+z)
lines = open("init3d.data").read().splitlines()
atoms = [l.split() for l in lines[lines.index("Atoms # sphere") + 2 :] if l.strip()]
for a in atoms:
    t, d, x, y, z = int(a[1]), float(a[2]), float(a[4]), float(a[5]), float(a[6])
    if t == 1 and z < 15.5 and 0.6 < x < 5.4 and 0.6 < y < 5.4:
        O.bodies.append(sphere((x, y, z), d / 2))

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom_FrictPhys_CundallStrack()],
    ),
    NewtonIntegrator(damping=0.4, gravity=(0, 0, -9.81)),
]
O.dt = 0.5 * PWaveTimeStep()
O.run(int(12.0 / O.dt), True)
export_contactnet("yadefacets.%d" % O.iter)
vtk = export.VTKExporter("yadefacets")
vtk.exportSpheres(what=dict(id="b.id", dynamic="b.dynamic", vel="b.state.vel"), numLabel=O.iter)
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
print("bodies", len(O.bodies), "unbalanced force", unbalancedForce())
