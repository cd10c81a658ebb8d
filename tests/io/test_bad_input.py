"""Bad input: a DumpParseError naming file, frame (timestep), line and what was expected;
no absurd allocation; no dataset left behind by ``contactnet ingest``."""

from __future__ import annotations

import gzip
import tracemalloc

import pytest

import contactnet as cn
from contactnet.cli import main
from contactnet.errors import DumpParseError

from ._independent import SAMPLES

D = SAMPLES / "lammps"
SCRIPT = D / "in.compress2d"


def _first_frame(path) -> str:
    text = path.read_text()
    k = text.index("ITEM: TIMESTEP", 10)
    return text[:k]


@pytest.fixture(scope="module")
def texts():
    return _first_frame(D / "contacts2d.dump"), _first_frame(D / "particles2d.dump")


def _write(tmp_path, contacts, particles):
    c, p = tmp_path / "c.dump", tmp_path / "p.dump"
    c.write_text(contacts) if isinstance(contacts, str) else c.write_bytes(contacts)
    p.write_text(particles) if isinstance(particles, str) else p.write_bytes(particles)
    return c, p


def _read(c, p):
    return cn.read(c, format="lammps", particles=p, input_script=SCRIPT)


def _line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


def _mutations(contacts: str, particles: str):
    lines = contacts.splitlines(keepends=True)
    row = 20  # a data row (0-based line index) of the contact frame
    plines = particles.splitlines(keepends=True)
    yield "truncated", contacts[: len(contacts) // 2], particles, "truncated", None
    yield (
        "count",
        contacts.replace("ITEM: NUMBER OF ENTRIES\n853", "ITEM: NUMBER OF ENTRIES\n860"),
        particles,
        "860 rows",
        None,
    )
    bad = lines[row].split()
    bad[4] = "abc"
    yield (
        "non-numeric",
        "".join([*lines[:row], " ".join(bad) + " \n", *lines[row + 1 :]]),
        particles,
        "expected a number",
        row + 1,
    )
    bad = lines[row].split()
    bad[5] = "nan"
    yield (
        "nan",
        "".join([*lines[:row], " ".join(bad) + " \n", *lines[row + 1 :]]),
        particles,
        "finite",
        row + 1,
    )
    bad = lines[row].split()
    bad[6] = "inf"
    yield (
        "inf",
        "".join([*lines[:row], " ".join(bad) + " \n", *lines[row + 1 :]]),
        particles,
        "finite",
        row + 1,
    )
    bad = lines[row].split()
    bad[1] = "99999"
    yield (
        "unknown",
        "".join([*lines[:row], " ".join(bad) + " \n", *lines[row + 1 :]]),
        particles,
        "not in the particles frame",
        row + 1,
    )
    yield "columns", contacts, particles.replace(" radius ", " rad "), "radius (or diameter)", 9
    short = lines[row].split()[:-2]
    yield (
        "short-row",
        "".join([*lines[:row], " ".join(short) + "\n", *lines[row + 1 :]]),
        particles,
        "expected 12 columns",
        row + 1,
    )
    yield "empty", "", particles, "empty", 1
    yield "binary", bytes(range(256)) * 40, particles, "ITEM: TIMESTEP", 1
    huge = contacts.replace(
        "ITEM: NUMBER OF ENTRIES\n853", "ITEM: NUMBER OF ENTRIES\n1000000000000"
    )
    yield "huge", huge, particles, "1000000000000 rows", None
    yield "particles-truncated", contacts, "".join(plines[:40]), "truncated", None


CASES = [
    "truncated",
    "count",
    "non-numeric",
    "nan",
    "inf",
    "unknown",
    "columns",
    "short-row",
    "empty",
    "binary",
    "huge",
    "particles-truncated",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_raises_dump_parse_error(case, texts, tmp_path):
    contacts, particles = texts
    cases = {m[0]: m[1:] for m in _mutations(contacts, particles)}
    ctext, ptext, expect, line = cases[case]
    c, p = _write(tmp_path, ctext, ptext)
    tracemalloc.start()
    try:
        with pytest.raises(DumpParseError) as e:
            _read(c, p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(e.value)
    assert expect in msg
    assert peak < 50e6  # a header claiming 10^12 rows allocates nothing of that size
    assert e.value.path is not None and str(e.value.path) in msg
    if case not in ("empty", "binary", "columns", "particles-truncated"):
        assert e.value.timestep == 176000 and "timestep 176000" in msg
    if line is not None:
        assert e.value.line == line and f"line {line}" in msg
    else:
        assert e.value.line is not None and "line " in msg


def test_truncated_gzip(texts, tmp_path):
    contacts, particles = texts
    data = gzip.compress(contacts.encode())
    c, p = _write(tmp_path, data[: len(data) // 2], particles)
    c = c.rename(tmp_path / "c.dump.gz")
    with pytest.raises(DumpParseError, match=r"gzip|truncated"):
        _read(c, p)


def test_ingest_leaves_no_dataset_behind(texts, tmp_path, capsys):
    contacts, particles = texts
    two = contacts + contacts.replace("TIMESTEP\n176000", "TIMESTEP\n180000")[:-200]
    c, p = _write(
        tmp_path, two, particles + particles.replace("TIMESTEP\n176000", "TIMESTEP\n180000")
    )
    out = tmp_path / "out"
    rc = main(
        [
            "ingest",
            str(c),
            "--particles",
            str(p),
            "--input-script",
            str(SCRIPT),
            "-o",
            str(out),
            "--no-progress",
        ]
    )
    assert rc == 1
    assert "timestep 180000" in capsys.readouterr().err
    assert not out.exists()
    assert [q.name for q in tmp_path.iterdir()] == sorted(["c.dump", "p.dump"]) or sorted(
        q.name for q in tmp_path.iterdir()
    ) == ["c.dump", "p.dump"]


def test_ingest_writes_a_dataset_equal_to_read(tmp_path, capsys):
    out = tmp_path / "ds"
    rc = main(
        [
            "ingest",
            str(D / "contacts2d.dump"),
            "--particles",
            str(D / "particles2d.dump"),
            "--input-script",
            str(SCRIPT),
            "--walls",
            "types:2",
            "-o",
            str(out),
            "--no-progress",
        ]
    )
    assert rc == 0 and "wrote 2 frame(s)" in capsys.readouterr().out
    ds = cn.open(out)
    ref = cn.datasets.load("lammps-compress-2d")
    assert len(ds) == 2
    for a, b in zip(ds, ref, strict=True):
        assert a.particles.equals(b.particles) and a.contacts.equals(b.contacts)
    assert ds.provenance["engine"] == "lammps"


@pytest.mark.parametrize("case", ["truncated", "count", "nan", "unknown", "huge"])
def test_streaming_write_leaves_nothing_on_bad_input(case, texts, tmp_path):
    contacts, particles = texts
    cases = {m[0]: m[1:] for m in _mutations(contacts, particles)}
    ctext, ptext, _, _ = cases[case]
    # a good first frame, then the bad one: the write has started when the error comes
    good_c = contacts.replace("TIMESTEP\n176000", "TIMESTEP\n1")
    good_p = particles.replace("TIMESTEP\n176000", "TIMESTEP\n1")
    c, p = _write(tmp_path, good_c + ctext, good_p + ptext)
    out = tmp_path / "ds"
    with pytest.raises(DumpParseError):
        cn.Dataset.from_snapshots(
            cn.iter_read(c, format="lammps", particles=p, input_script=SCRIPT), path=out
        )
    assert sorted(q.name for q in tmp_path.iterdir()) == ["c.dump", "p.dump"]


@pytest.mark.parametrize("gz", [False, True])
def test_line_numbers_in_a_later_frame(texts, tmp_path, gz):
    # Plain files are scanned without counting newlines (line numbers are counted
    # only for a message); the line of an error deep in the file is still exact.
    contacts, particles = texts
    frames_c = [contacts.replace("TIMESTEP\n176000", f"TIMESTEP\n{t}") for t in (1, 2, 3)]
    frames_p = [particles.replace("TIMESTEP\n176000", f"TIMESTEP\n{t}") for t in (1, 2, 3)]
    lines = frames_c[2].splitlines(keepends=True)
    bad = lines[30].split()
    bad[3] = "x1.5"
    frames_c[2] = "".join([*lines[:30], " ".join(bad) + " \n", *lines[31:]])
    text = "".join(frames_c)
    want = text[: text.index(" ".join(bad))].count("\n") + 1
    c, p = _write(tmp_path, text, "".join(frames_p))
    if gz:
        c = c.rename(tmp_path / "c.dump.gz")
        c.write_bytes(gzip.compress(text.encode()))
    with pytest.raises(DumpParseError) as e:
        _read(c, p)
    assert e.value.line == want and f"line {want}" in str(e.value)
    assert e.value.timestep == 3 and "expected a number" in str(e.value)
