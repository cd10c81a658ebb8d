# contactnet sample: 3-D polydisperse frictional spheres (YADE) settled under
# gravity (-z) onto a floor of fixed spheres (type 2 of init3d.data) in a
# periodic cell 6 x 6 x 34 (the tall z period keeps the free surface apart
# from the floor's image).
# Run: yade -n -x settle3d.py

exec(open("contactnet_export.py").read())

O.periodic = True
O.cell.setBox(6, 6, 34)
exec(open("packings.py").read())
frict_material()
for a in lammps_atoms("init3d.data"):
    t, d, x, y, z = int(a[1]), float(a[2]), float(a[4]), float(a[5]), float(a[6])
    O.bodies.append(sphere((x, y, z), d / 2, fixed=(t == 2)))

frict_engines(gravity=(0, 0, -9.81))
O.run(int(6.0 / O.dt), True)
for k in range(3):
    O.run(1000, True)
    export_contactnet("yade3d.%d" % O.iter)
print("unbalanced force", unbalancedForce())
