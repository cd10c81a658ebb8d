"""Hypothesis fuzz on the bundled real dumps: valid tables or a ContactnetError, nothing else."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contactnet as cn
from contactnet.errors import ContactnetError

from ._independent import SAMPLES

L = SAMPLES / "lammps"
G = SAMPLES / "liggghts"
Y = SAMPLES / "yade"


def _head(path, n_frames=1) -> bytes:
    data = path.read_bytes()
    k = 0
    for _ in range(n_frames):
        k = data.find(b"ITEM: TIMESTEP", k + 1)
    return data if k < 0 else data[:k]


SOURCES = {
    "lammps-c": (_head(L / "contacts2d.dump"), "contacts"),
    "lammps-p": (_head(L / "particles2d.dump"), "particles"),
    "liggghts-c": (_head(G / "contacts2d.dump"), "contacts"),
    "yade-c": (sorted(Y.glob("yade2d.*.intrs.csv"))[0].read_bytes(), "contacts"),
    "yade-p": (sorted(Y.glob("yade2d.*.spheres.txt"))[0].read_bytes(), "particles"),
}
PARTNER = {
    "lammps": (
        _head(L / "contacts2d.dump"),
        _head(L / "particles2d.dump"),
        {"format": "lammps", "input_script": str(L / "in.compress2d"), "walls": {"types": [2]}},
    ),
    "liggghts": (
        _head(G / "contacts2d.dump"),
        _head(G / "particles2d.dump"),
        {"format": "liggghts", "input_script": str(G / "in.compress2d")},
    ),
    "yade": (SOURCES["yade-c"][0], SOURCES["yade-p"][0], {"format": "yade"}),
}


def _check(snaps):
    for s in snaps:
        c = s.contacts
        assert np.all(c["i"].to_numpy() < c["j"].to_numpy())
        assert np.all(c["fn"].to_numpy() >= 0) or np.isnan(c["fn"].to_numpy()).all()
        assert s.particles["id"].is_unique
        s.to_arrow()


def _run(tmp_path, key, mutated):
    engine, which = key.split("-")
    cdata, pdata, opts = PARTNER[engine]
    if which == "c":
        cdata = mutated
    else:
        pdata = mutated
    c, p = tmp_path / "c.dat", tmp_path / "p.dat"
    c.write_bytes(cdata)
    p.write_bytes(pdata)
    try:
        snaps = list(cn.iter_read(c, particles=p, **opts))
    except ContactnetError:
        return
    _check(snaps)


byte_edits = st.lists(
    st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=8
)


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(key=st.sampled_from(sorted(SOURCES)), edits=byte_edits)
def test_byte_mutations(tmp_path, key, edits):
    data = bytearray(SOURCES[key][0])
    for pos, val in edits:
        data[int(pos * len(data))] = val
    _run(tmp_path, key, bytes(data))


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    key=st.sampled_from(sorted(SOURCES)),
    op=st.sampled_from(["drop", "dup", "swap", "cut", "blank"]),
    where=st.floats(0, 1, exclude_max=True),
    other=st.floats(0, 1, exclude_max=True),
)
def test_line_mutations(tmp_path, key, op, where, other):
    lines = SOURCES[key][0].split(b"\n")
    a, b = int(where * len(lines)), int(other * len(lines))
    if op == "drop":
        del lines[a]
    elif op == "dup":
        lines.insert(a, lines[a])
    elif op == "swap":
        lines[a], lines[b] = lines[b], lines[a]
    elif op == "cut":
        lines[a] = lines[a][: len(lines[a]) // 2]
    else:
        lines[a] = b""
    _run(tmp_path, key, b"\n".join(lines))


def test_unmutated_sources_read(tmp_path):
    for key in SOURCES:
        engine = key.split("-")[0]
        cdata, pdata, opts = PARTNER[engine]
        (tmp_path / "c.dat").write_bytes(cdata)
        (tmp_path / "p.dat").write_bytes(pdata)
        snaps = list(cn.iter_read(tmp_path / "c.dat", particles=tmp_path / "p.dat", **opts))
        assert len(snaps) == 1 and snaps[0].n_contacts > 500
        _check(snaps)
