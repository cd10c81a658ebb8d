"""Export to VTK for ParaView and OVITO, through meshio.

meshio is used because it is maintained, pure Python on top of NumPy, writes
both the XML ``.vtu`` format ParaView and OVITO open and the legacy ``.vtk``
format, and reads its own output back (which the tests use). pyevtk writes
VTK too but cannot read, and hand-written VTK is what this avoids.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["to_vtk"]


def to_vtk(snapshot, path, *, r: float | None = None, binary: bool = True) -> tuple[Path, Path]:
    """Write a snapshot as two VTK unstructured grids: particles and contacts.

    Parameters
    ----------
    snapshot : Snapshot
        The frame to export.
    path : str or path-like
        Base name; writes ``<base>.particles.vtu`` and ``<base>.contacts.vtu``
        (``.vtk`` legacy files when ``path`` ends in ``.vtk``).
    r : float, optional
        Linearity at which to label contacts with ``cluster`` (docs/definitions.md
        §4): each contact of the subnetwork of linearity ``r`` gets the id of
        the weakly connected piece of that subnetwork it belongs to (directed
        clusters overlap and cannot be a single label per contact; two
        contacts are in one piece when a chain of kept triplets joins them), and -1
        when it is in no kept triplet. Also writes ``linearity_subnetwork``
        (1/0).
    binary : bool
        Binary (compact) or ASCII data arrays.

    Returns
    -------
    (Path, Path)
        The particle and contact file paths.

    Notes
    -----
    Particles are points (``vertex`` cells) with point data ``radius``,
    ``id``, ``type``, ``wall`` and any velocities and forces. Contacts are
    ``line`` cells with cell data ``fn``, ``ft``, ``i``, ``j``. Each line
    runs from particle i to the nearest image of particle j, so its own
    second point may lie outside the box for a contact across a periodic
    boundary; the contact file therefore carries its own points. In ParaView
    use a *Glyph* filter (sphere, scale by ``radius``, factor 2) on the
    particles and *Tube* (scaled by ``fn``) on the contacts.
    """
    import meshio

    path = Path(path)
    ext = ".vtk" if path.suffix == ".vtk" else ".vtu"
    base = path.with_suffix("") if path.suffix in (".vtk", ".vtu") else path
    p = snapshot.particles
    dim = snapshot.dim
    x = snapshot.positions
    pts = np.zeros((len(p), 3))
    pts[:, :dim] = x
    pdata = {
        "radius": p["radius"].to_numpy(),
        "id": p["id"].to_numpy(np.int64),
        "type": p["type"].to_numpy(np.int32),
        "wall": p["wall"].to_numpy().astype(np.int8),
    }
    for col in ("vx", "vy", "vz", "fx", "fy", "fz"):
        if col in p.columns:
            pdata[col] = p[col].to_numpy()
    part = meshio.Mesh(pts, [("vertex", np.arange(len(p)).reshape(-1, 1))], point_data=pdata)

    c = snapshot.contacts
    ci, cj = snapshot.contact_index()
    m = len(c)
    d = snapshot.box.minimum_image(x[cj] - x[ci]) if m else np.zeros((0, dim))
    cpts = np.zeros((2 * m, 3))
    cpts[0::2, :dim] = x[ci]
    cpts[1::2, :dim] = x[ci] + d
    cdata = {
        "fn": c["fn"].to_numpy(),
        "ft": c["ft"].to_numpy(),
        "i": c["i"].to_numpy(np.int64),
        "j": c["j"].to_numpy(np.int64),
    }
    if r is not None:
        from .graph import LinearityNetwork

        labels = np.full(m, -1, dtype=np.int64)
        net = LinearityNetwork(snapshot)
        rows = net.subnetwork_contacts(r)
        labels[rows] = _weak_labels(net, rows, r)
        cdata["cluster"] = labels
        cdata["linearity_subnetwork"] = (labels >= 0).astype(np.int8)
    lines = meshio.Mesh(
        cpts,
        [("line", np.arange(2 * m).reshape(-1, 2))],
        cell_data={k: [v] for k, v in cdata.items()},
    )
    out_p = base.with_name(base.name + ".particles" + ext)
    out_c = base.with_name(base.name + ".contacts" + ext)
    fmt = "vtu" if ext == ".vtu" else "vtk"
    kw = {"binary": binary}
    meshio.write(out_p, part, file_format=fmt, **kw)
    meshio.write(out_c, lines, file_format=fmt, **kw)
    return out_p, out_c


def _weak_labels(net, rows: np.ndarray, r: float) -> np.ndarray:
    """Label subnetwork contacts by the connected piece of kept triplets they belong to.

    Two contacts are joined when some kept triplet (r_t >= r) contains both;
    the pieces are the connected components of that undirected contact graph.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = net.graph
    w = np.asarray(g.es["weight"], dtype=np.float64)
    edges = np.asarray(g.get_edgelist(), dtype=np.int64).reshape(-1, 2)[w >= r]
    vc = np.asarray(net.vertex_contact, dtype=np.int64)
    m = net.snapshot.n_contacts
    a, b = vc[edges[:, 0]], vc[edges[:, 1]]
    adj = coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
    _, comp = connected_components(adj, directed=False)
    _, dense = np.unique(comp[rows], return_inverse=True)
    return dense
