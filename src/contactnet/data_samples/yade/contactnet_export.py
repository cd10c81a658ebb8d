# contactnet export snippet for YADE (docs/reading.md). Copy it into your
# script, or exec() it, and call export_contactnet(prefix) whenever you want a
# frame: it writes <prefix>.spheres.txt (yade.export.textExt) and
# <prefix>.intrs.csv (one row per real interaction, full precision).
from yade import export


def export_contactnet(prefix):
    """Write one frame for contactnet: spheres (textExt) + interactions (CSV).

    Interaction rows: id1, id2, the normal (ScGeom.normal, from id1 to id2),
    the contact point, penetrationDepth, normalForce and shearForce (the
    force on id2; id1 gets the opposite), and cellDist (the periodic image of
    id2). The header records the iteration, the time, the number of rows
    (so a file cut at a row boundary is detected), the cell and the ids of
    the bodies that are not spheres (facets, boxes, walls).
    """
    export.textExt(
        prefix + ".spheres.txt",
        format="x_y_z_r_attrs",
        attrs=["b.id", "b.dynamic", "b.state.vel"],
        comment="id dynamic vx vy vz",
    )
    real = [i for i in O.interactions if i.isReal]
    with open(prefix + ".intrs.csv", "w") as f:
        f.write("# contactnet-yade-interactions 1\n")
        f.write("# iter=%d time=%.17g periodic=%d\n" % (O.iter, O.time, int(O.periodic)))
        f.write("# rows=%d\n" % len(real))
        others = [b.id for b in O.bodies if b is not None and not isinstance(b.shape, Sphere)]
        if others:  # facets, boxes, walls: contactnet makes them virtual wall particles
            f.write("# nonspheres=" + " ".join("%d" % k for k in others) + "\n")
        if O.periodic:
            h = O.cell.hSize
            f.write(
                "# hSize=" + " ".join("%.17g" % h[r, c] for r in range(3) for c in range(3)) + "\n"
            )
        f.write("id1,id2,nx,ny,nz,cx,cy,cz,penetrationDepth,fnx,fny,fnz,fsx,fsy,fsz,cdx,cdy,cdz\n")
        for i in real:
            g, p = i.geom, i.phys
            vals = [g.normal[k] for k in range(3)] + [g.contactPoint[k] for k in range(3)]
            vals += (
                [g.penetrationDepth]
                + [p.normalForce[k] for k in range(3)]
                + [p.shearForce[k] for k in range(3)]
            )
            f.write(
                "%d,%d," % (i.id1, i.id2)
                + ",".join("%.17g" % v for v in vals)
                + ",%d,%d,%d\n" % tuple(i.cellDist)
            )
