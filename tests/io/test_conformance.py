"""Reader conformance suite: every bundled real sample, every format, the same promises."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet.tables import CONTACTS, PARTICLES

from ._independent import min_image

ENGINE_SAMPLES = [
    n for n in cn.datasets.names() if n.split("-")[0] in ("lammps", "liggghts", "yade")
]
#: Normal vs centre direction, rad. YADE's exported normal lags the positions by one step.
ANGLE_TOL = {"lammps": 1e-3, "liggghts": 1e-3, "yade": 0.05}


@pytest.fixture(scope="module", params=ENGINE_SAMPLES)
def sample(request):
    name = request.param
    return name, cn.datasets.load(name)


def test_every_engine_has_samples():
    engines = {n.split("-")[0] for n in ENGINE_SAMPLES}
    assert engines == {"lammps", "liggghts", "yade"}
    for n in ENGINE_SAMPLES:
        p = cn.datasets.path(n)
        assert p.parent.is_dir()


def test_canonical_schema_and_dtypes(sample):
    _, ds = sample
    for s in ds:
        pt, ct = s.to_arrow()
        for name, field in zip(pt.schema.names, pt.schema, strict=True):
            assert field.type == PARTICLES.types[name]
        for name, field in zip(ct.schema.names, ct.schema, strict=True):
            assert field.type == CONTACTS.types[name]
        assert set(PARTICLES.required) <= set(pt.schema.names)
        assert set(CONTACTS.required) <= set(ct.schema.names)


def test_pairs_once_with_i_less_than_j_and_known_ids(sample):
    _, ds = sample
    for s in ds:
        c = s.contacts
        i, j = c["i"].to_numpy(), c["j"].to_numpy()
        assert np.all(i < j)
        assert len(set(zip(i.tolist(), j.tolist(), strict=True))) == len(c)
        ids = set(s.particles["id"].tolist())
        assert set(i.tolist()) <= ids and set(j.tolist()) <= ids
        assert s.particles["id"].is_unique


def test_normals_unit_and_from_i_to_j(sample):
    name, ds = sample
    tol = ANGLE_TOL[name.split("-")[0]]
    for s in ds:
        if not s.n_contacts:
            continue
        n = s.normals
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
        p = s.particles
        ci, cj = s.contact_index()
        real = p["type"].to_numpy()[cj] != 0  # virtual mesh walls have type 0
        x = s.positions
        d = min_image(x[cj] - x[ci], s.box)
        cos = np.sum(n * d, axis=1) / np.linalg.norm(d, axis=1)
        assert np.all(cos[real] > np.cos(tol))


def test_forces_are_compressive_magnitudes(sample):
    _, ds = sample
    for s in ds:
        fn, ft = s.contacts["fn"].to_numpy(), s.contacts["ft"].to_numpy()
        assert np.all(np.isfinite(fn)) and np.all(fn >= 0)
        assert np.all(np.isfinite(ft)) and np.all(ft >= 0)
        if {"fx", "fy", "fz"} <= set(s.contacts.columns) and s.n_contacts:
            F = s.contacts[["fx", "fy", "fz"][: s.dim]].to_numpy()
            # the force on i pushes it away from j: F.n = -fn (up to the clipped tensile damping part)
            fdotn = np.sum(F * s.normals, axis=1)
            assert np.allclose(np.maximum(-fdotn, 0), fn, rtol=1e-4, atol=1e-6 * fn.max())
            ftan = np.linalg.norm(F - fdotn[:, None] * s.normals, axis=1)
            # LAMMPS's tangential (shear-history) force lies in the previous step's tangent
            # plane, so it is orthogonal to the current normal only to ~1e-3 of fn (sheared
            # packings: 1e-4 of fn, i.e. a few % of a small ft)
            assert np.allclose(ftan, ft, rtol=1e-2, atol=1e-3 * max(fn.max(), 1e-300))


def test_positions_wrapped_on_periodic_axes(sample):
    _, ds = sample
    for s in ds:
        x = s.positions
        # fractional coordinates in [0, 1) along periodic axes (tilted cells included)
        H = np.diag(s.box.hi - s.box.lo)
        if s.box.tilt is not None:
            H[0, 1] = s.box.tilt[0]
            if s.dim == 3:
                H[0, 2], H[1, 2] = s.box.tilt[1], s.box.tilt[2]
        frac = np.linalg.solve(H, (x - s.box.lo).T).T
        for q in range(s.dim):
            if s.box.periodic[q]:
                assert np.all(frac[:, q] >= -1e-12) and np.all(frac[:, q] < 1 + 1e-12)


def test_iter_read_matches_read_and_frames_select(sample):
    name, ds = sample
    path, opts = cn.datasets.path(name), cn.datasets.options(name)
    lazy = list(cn.iter_read(path, **opts))
    assert len(lazy) == len(ds)
    for a, b in zip(lazy, ds, strict=True):
        assert a.equals(b)
    want = [int(ds.frames[-1])]
    sel = cn.read(path, frames=want, **opts)
    assert sel.frames.tolist() == want
    assert sel[0].equals(ds[-1])


def test_parquet_round_trip(sample, tmp_path):
    _, ds = sample
    out = ds.to_parquet(tmp_path / "ds")
    back = cn.open(tmp_path / "ds")
    assert len(back) == len(ds) == len(out)
    for a, b in zip(back, ds, strict=True):
        pd.testing.assert_frame_equal(a.particles, b.particles)
        pd.testing.assert_frame_equal(a.contacts, b.contacts)
        assert a.box == b.box


def test_format_detected_without_format_argument(sample):
    name, ds = sample
    opts = cn.datasets.options(name)
    fmt = opts.pop("format")
    if fmt == "liggghts" and "input_script" not in opts:
        pytest.skip("LIGGGHTS dumps are told from LAMMPS ones only by their script")
    auto = cn.read(cn.datasets.path(name), **opts)
    assert auto.provenance["format"] == fmt
    assert auto[0].equals(ds[0])


def test_empty_frame_keeps_full_schema():
    ds = cn.datasets.load("liggghts-settle-3d")
    first = ds[0]
    assert first.n_contacts == 0
    assert list(first.contacts.columns)[:8] == list(CONTACTS.required)
    assert first.contacts["i"].dtype == np.int64
