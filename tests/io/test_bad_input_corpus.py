"""A bad-input corpus made by mutating the bundled real dumps of each engine.

Every case asserts the error class, the frame and line it names (computed
here from the text written or the sample mutated) and that nothing was
written: the read goes through ``Dataset.from_snapshots(..., path=)``, and
the directory holds only the input files afterwards.
"""

from __future__ import annotations

import gzip
import re
import zlib

import pytest

import contactnet as cn
from contactnet.errors import DumpParseError, ParameterError

from ._independent import SAMPLES

L = SAMPLES / "lammps"
G = SAMPLES / "liggghts"
Y = SAMPLES / "yade"
STEP = re.compile(rb"ITEM: TIMESTEP\n(\d+)")

ENGINES = {
    # contact file, particle file, options; the file mutated is the first
    "lammps": (
        L / "contacts2d.dump",
        L / "particles2d.dump",
        {"format": "lammps", "input_script": str(L / "in.compress2d")},
    ),
    "lammps-particles": (
        L / "particles2d.dump",
        L / "contacts2d.dump",
        {"format": "lammps", "input_script": str(L / "in.compress2d")},
    ),
    "liggghts": (
        G / "contacts2d.dump",
        G / "particles2d.dump",
        {"format": "liggghts", "input_script": str(G / "in.compress2d")},
    ),
    "liggghts-particles": (
        G / "particles2d.dump",
        G / "contacts2d.dump",
        {"format": "liggghts", "input_script": str(G / "in.compress2d")},
    ),
    "yade": (Y / "yade2d.29710.intrs.csv", Y / "yade2d.29710.spheres.txt", {"format": "yade"}),
    "yade-particles": (
        Y / "yade2d.29710.spheres.txt",
        Y / "yade2d.29710.intrs.csv",
        {"format": "yade"},
    ),
}


def refused(tmp_path, engine, mutated: bytes, exc=DumpParseError, suffix="", **extra):
    """Read ``mutated`` in place of the engine's first file; the error, with nothing written."""
    _first, partner, opts = ENGINES[engine]
    bad = tmp_path / f"bad{suffix}"
    good = tmp_path / "partner"
    bad.write_bytes(mutated)
    good.write_bytes(partner.read_bytes())
    c, p = (good, bad) if engine.endswith("-particles") else (bad, good)
    before = sorted(q.name for q in tmp_path.iterdir())
    out = tmp_path / "out.contactnet"
    with pytest.raises(exc) as e:
        cn.Dataset.from_snapshots(cn.iter_read(c, particles=p, **{**opts, **extra}), path=out)
    assert sorted(q.name for q in tmp_path.iterdir()) == before  # nothing written
    return e.value


def located(err, line, frame=None, timestep=None, path=None):
    msg = str(err)
    assert err.line == line and f"line {line}" in msg, msg
    if frame is not None:
        assert f"frame {frame}" in msg, msg
    if timestep is not None:
        assert err.timestep == timestep and str(timestep) in msg, msg
    if path is not None:
        assert str(path) in msg


def frame_at(text: bytes, k: int):
    """(frame index, timestep) of the frame holding byte ``k`` of a dump."""
    steps = [(m.start(), int(m.group(1))) for m in STEP.finditer(text) if m.start() <= k]
    if not steps:
        return 0, None
    start, step = steps[-1]
    # the timestep counts once its line is complete
    return len(steps) - 1, step if text.find(b"\n", start + 15) < k else None


# ------------------------------------------------- 6: truncations everywhere
def _cut_points(text: bytes):
    """Byte offsets where a cut leaves a last line without its newline."""
    rows = text.index(b"ITEM: ENTRIES" if b"ITEM: ENTRIES" in text else b"ITEM: ATOMS")
    row = text.index(b"\n", rows) + 1 + 200  # inside a data row
    second = text.find(b"ITEM: TIMESTEP", 10)
    return {
        "header-item": text.index(b"NUMBER OF") + 4,
        "header-count": text.index(b"\n", text.index(b"NUMBER OF")) + 2,
        "box-bounds": text.index(b"BOX BOUNDS") + 30,
        "columns-line": rows + 20,
        "mid-row": text.index(b" ", row) + 1,
        "mid-number": len(text) - 10,  # head -c -10
        "second-frame-header": second + 8 if second > 0 else len(text) - 300,
    }


DUMPS = ["lammps", "lammps-particles", "liggghts", "liggghts-particles"]


@pytest.mark.parametrize("engine", DUMPS)
@pytest.mark.parametrize("point", list(_cut_points((L / "contacts2d.dump").read_bytes())))
def test_truncation_is_refused_at_its_line(tmp_path, engine, point):
    text = ENGINES[engine][0].read_bytes()
    k = _cut_points(text)[point]
    cut = text[:k]
    assert not cut.endswith(b"\n")
    err = refused(tmp_path, engine, cut)
    frame, _ = frame_at(text, k)
    located(err, cut.count(b"\n") + 1, frame=frame)


def test_cut_last_number_is_not_read_short(tmp_path):
    # `head -c -10`: the last ft (p4) loses its last digits; before, it was read as a shorter value
    text = (L / "contacts2d.dump").read_bytes()
    err = refused(tmp_path, "lammps", text[:-10])
    frame, step = frame_at(text, len(text) - 10)
    located(err, text.count(b"\n"), frame=frame, timestep=step)
    assert "truncated" in str(err) and "allow_truncated=True" in str(err)


def test_allow_truncated_reads_a_last_line_without_newline(tmp_path):
    text = (L / "contacts2d.dump").read_bytes()
    c, p = tmp_path / "c.dump", tmp_path / "p.dump"
    c.write_bytes(text[:-1])  # only the final newline is missing
    p.write_bytes((L / "particles2d.dump").read_bytes())
    ref = cn.read(L / "contacts2d.dump", particles=L / "particles2d.dump", **ENGINES["lammps"][2])
    with pytest.raises(DumpParseError):
        cn.read(c, particles=p, **ENGINES["lammps"][2])
    ds = cn.read(c, particles=p, allow_truncated=True, **ENGINES["lammps"][2])
    assert ds[-1].contacts.equals(ref[-1].contacts)


@pytest.mark.parametrize("engine", ["yade", "yade-particles"])
@pytest.mark.parametrize("where", ["header", "mid-row", "mid-number"])
def test_yade_truncation_is_refused(tmp_path, engine, where):
    text = ENGINES[engine][0].read_bytes()
    k = {"header": 20, "mid-row": len(text) // 2, "mid-number": len(text) - 10}[where]
    cut = text[:k]
    if cut.endswith(b"\n"):
        cut = cut[:-1]
    err = refused(tmp_path, engine, cut)
    located(err, cut.count(b"\n") + 1, frame=0)


# ------------------------------------------------------------- 7: damaged gzip
def _reached(z: bytes) -> bytes:
    """Everything zlib decodes from ``z`` before it fails (fed byte by byte)."""
    d = zlib.decompressobj(16 + zlib.MAX_WBITS)
    out = bytearray()
    for b in range(len(z)):
        try:
            out += d.decompress(z[b : b + 1])
        except zlib.error:
            break
    return bytes(out)


@pytest.mark.parametrize("damage", ["truncate", "flip"])
@pytest.mark.parametrize("at", [0.3, 0.55, 0.8, 0.97])
def test_damaged_gzip_names_the_frame_and_line_reached(tmp_path, damage, at):
    z = (L / "contacts3d.dump.gz").read_bytes()
    k = int(at * len(z))
    if damage == "truncate":
        bad = z[:k]
    else:
        bad = bytearray(z)
        bad[k] ^= 0x55
        bad = bytes(bad)
    out = _reached(bad)
    c = tmp_path / "c.dump.gz"
    c.write_bytes(bad)
    before = sorted(q.name for q in tmp_path.iterdir())
    with pytest.raises(DumpParseError) as e:
        cn.Dataset.from_snapshots(
            cn.iter_read(
                c, particles=str(L / "particles3d.*.dump"), input_script=str(L / "log.settle3d")
            ),
            path=tmp_path / "out",
        )
    assert sorted(q.name for q in tmp_path.iterdir()) == before
    msg = str(e.value)
    if "gzip data" not in msg:  # the flip decoded to other text, refused by the parser first
        assert damage == "flip"
        return
    frame, step = frame_at(out, len(out))
    located(e.value, out.count(b"\n") + 1, frame=frame, timestep=step)


def test_damaged_gzip_yade(tmp_path):
    text = ENGINES["yade"][0].read_bytes()
    z = gzip.compress(text, mtime=0)
    bad = z[: len(z) // 2]
    err = refused(tmp_path, "yade", bad, suffix=".gz")
    located(err, _reached(bad).count(b"\n") + 1, frame=0)
    assert "truncated .gz" in str(err)


# ------------------------------------------------------- 8: directories as files
@pytest.mark.parametrize("arg", ["particles", "input_script"])
def test_directory_argument(tmp_path, arg):
    opts = {"particles": str(L / "particles2d.dump"), "input_script": str(L / "in.compress2d")}
    opts[arg] = str(tmp_path)
    before = sorted(tmp_path.iterdir())
    with pytest.raises(ParameterError) as e:
        cn.Dataset.from_snapshots(cn.iter_read(L / "contacts2d.dump", **opts), path=tmp_path / "o")
    msg = str(e.value)
    assert f"'{arg}'" in msg and str(tmp_path) in msg and "directory" in msg
    if arg == "particles":
        assert "dump.*" in msg  # how to pass a series
    assert sorted(tmp_path.iterdir()) == before
    with pytest.raises(ParameterError):
        cn.read(L / "contacts2d.dump", **opts)


# ---------------------------------------- 9: contacts and particles of two runs
def _first(path) -> bytes:
    t = path.read_bytes()
    return t[: t.index(b"ITEM: TIMESTEP", 10)]


def test_particles_of_another_run_are_refused(tmp_path):
    # LIGGGHTS's 2-D run has the same 372 ids: its particles, relabelled to the LAMMPS timestep
    contacts = _first(L / "contacts2d.dump")
    other = STEP.sub(b"ITEM: TIMESTEP\n176000", _first(G / "particles2d.dump"))
    c, p = tmp_path / "c.dump", tmp_path / "p.dump"
    c.write_bytes(contacts)
    p.write_bytes(other)
    with pytest.raises(DumpParseError) as e:
        cn.Dataset.from_snapshots(
            cn.iter_read(c, particles=p, **ENGINES["lammps"][2]), path=tmp_path / "out"
        )
    assert sorted(q.name for q in tmp_path.iterdir()) == ["c.dump", "p.dump"]
    first_row = contacts.index(b"\n", contacts.index(b"ITEM: ENTRIES")) + 1
    rows = contacts[first_row:].split(b"\n")
    # the first row whose dist differs from the other run's centre distance
    msg = str(e.value)
    m = re.search(r"\((\d+), (\d+)\) at line (\d+)", msg)
    line = int(m.group(3))
    assert e.value.line == line and e.value.timestep == 176000 and "frame 0" in msg
    w = rows[line - contacts[:first_row].count(b"\n") - 1].split()
    assert {int(w[1]), int(w[2])} == {int(m.group(1)), int(m.group(2))}
    assert "dist column" in msg


def _moved(ptext: bytes, pid: int, dx: float) -> bytes:
    lines = ptext.split(b"\n")
    for k, ln in enumerate(lines):
        w = ln.split()
        if len(w) > 5 and not ln.startswith(b"ITEM") and w[0] == str(pid).encode():
            w[2] = repr(float(w[2]) + dx).encode()
            lines[k] = b" ".join(w)
            return b"\n".join(lines)
    raise AssertionError(pid)


def _first_line_with_id(ctext: bytes, pid: int, cols) -> int:
    start = ctext.index(b"\n", ctext.index(b"ITEM: ENTRIES")) + 1
    for k, ln in enumerate(ctext[start:].split(b"\n")):
        w = ln.split()
        if any(len(w) > q and float(w[q]) == pid for q in cols):
            return ctext[:start].count(b"\n") + 1 + k
    raise AssertionError(pid)


@pytest.mark.parametrize(
    "engine, pid, cols",
    [("lammps", 121, (1, 2)), ("liggghts", 121, (6, 7))],
)
def test_one_particle_moved_is_refused(tmp_path, engine, pid, cols):
    ctext = _first(ENGINES[engine][0])
    ptext = _moved(_first(ENGINES[engine][1]), pid, 5.0)
    c, p = tmp_path / "c.dump", tmp_path / "p.dump"
    c.write_bytes(ctext)
    p.write_bytes(ptext)
    with pytest.raises(DumpParseError) as e:
        cn.Dataset.from_snapshots(
            cn.iter_read(c, particles=p, **ENGINES[engine][2]), path=tmp_path / "out"
        )
    assert sorted(q.name for q in tmp_path.iterdir()) == ["c.dump", "p.dump"]
    located(e.value, _first_line_with_id(ctext, pid, cols), frame=0)
    assert f"{pid})" in str(e.value) or f"({pid}," in str(e.value)


def test_yade_sphere_moved_is_refused(tmp_path):
    spheres = ENGINES["yade"][1].read_bytes().split(b"\n")
    csv = ENGINES["yade"][0].read_bytes()
    pid = 150
    row = next(
        k for k, ln in enumerate(spheres) if not ln.startswith(b"#") and ln.split()[4] == b"150"
    )
    w = spheres[row].split(b"\t")
    w[0] = repr(float(w[0]) + 0.3).encode()  # within the contacts, so the normals still pass
    spheres[row] = b"\t".join(w)
    lines = csv.split(b"\n")
    want = next(
        k + 1 for k, ln in enumerate(lines) if re.match(rb"(%d,|\d+,%d,)" % (pid, pid), ln)
    )
    err = refused(tmp_path, "yade-particles", b"\n".join(spheres))
    assert "penetrationDepth" in str(err) and "(150, " in str(err)
    located(err, want, frame=0, timestep=29710)


def test_unmutated_pairs_pass_the_check():
    for name in (
        "lammps-compress-2d",
        "lammps-settle-3d",
        "lammps-triclinic-2d",
        "liggghts-compress-2d",
        "yade-compress-2d",
        "yade-compress-2d-vtk",
        "yade-settle-3d",
    ):
        assert len(cn.datasets.load(name)) >= 1


# -------------------------------------------- 10: walls by type without types
def test_wall_types_without_type_column(tmp_path):
    text = _first(L / "particles2d.dump")
    lines = text.split(b"\n")
    head = lines.index(next(ln for ln in lines if ln.startswith(b"ITEM: ATOMS")))
    lines[head] = lines[head].replace(b" type", b"")
    for k in range(head + 1, len(lines)):
        w = lines[k].split()
        if w:
            lines[k] = b" ".join(w[:1] + w[2:])
    err = refused(tmp_path, "lammps-particles", b"\n".join(lines), walls={"types": [2]})
    located(err, head + 1, frame=0, timestep=176000)
    assert "'type'" in str(err) and "walls=" in str(err)


def test_yade_wall_types_without_type_column(tmp_path):
    err = refused(
        tmp_path, "yade-particles", ENGINES["yade"][1].read_bytes(), walls={"types": [1]}
    )
    assert "'type'" in str(err)


# ------------------------------------------------------- 11: YADE row count
def _with_rows(csv: bytes, n: int) -> bytes:
    lines = csv.split(b"\n")
    lines.insert(2, b"# rows=%d" % n)
    return b"\n".join(lines)


def test_yade_rows_header_detects_a_cut_at_a_row_boundary(tmp_path):
    csv = ENGINES["yade"][0].read_bytes()
    full = _with_rows(csv, csv.count(b"\n") - 3)  # 3 header lines, one line per interaction
    c, p = tmp_path / "c.csv", tmp_path / "p.txt"
    c.write_bytes(full)
    p.write_bytes(ENGINES["yade"][1].read_bytes())
    assert cn.read(c, particles=p)[0].n_contacts == 664  # the complete file reads
    c.unlink()
    p.unlink()
    lines = full.split(b"\n")
    cut = b"\n".join(lines[:359]) + b"\n"  # 355 of the 664 rows, ending at a row boundary
    err = refused(tmp_path, "yade", cut)
    located(err, 360, frame=0, timestep=29710)
    assert "rows=664" in str(err) and "355" in str(err)


def test_yade_without_rows_header_still_reads_a_cut_file(tmp_path):
    # documented limit (docs/reading.md, YADE): without '# rows=N' a cut at a row
    # boundary cannot be seen; the bundled real exports predate the line
    csv = ENGINES["yade"][0].read_bytes()
    assert b"rows=" not in csv
    c, p = tmp_path / "c.csv", tmp_path / "p.txt"
    c.write_bytes(b"\n".join(csv.split(b"\n")[:358]) + b"\n")
    p.write_bytes(ENGINES["yade"][1].read_bytes())
    assert cn.read(c, particles=p)[0].n_contacts == 355


def test_export_snippet_writes_the_row_count():
    src = (Y / "contactnet_export.py").read_text()
    assert "# rows=%d" in src


# ------------------------------------------ NaN/inf, ids, counts per engine
def _row_edit(text: bytes, row: int, col: int, value: bytes, sep=None):
    """Set field ``col`` of the ``row``-th data row; returns (text, its 1-based line)."""
    lines = text.split(b"\n")
    k = len(lines) // 2 + row  # a data row in the middle of the first frame
    w = lines[k].split(sep) if sep else lines[k].split()
    w[col] = value
    lines[k] = (sep or b" ").join(w)
    return b"\n".join(lines), k + 1


CELL_CASES = [
    ("lammps", 4, b"nan", "finite"),
    ("lammps", 4, b"inf", "finite"),
    ("lammps", 1, b"1.5", "integer"),
    ("lammps", 1, b"99999", "not in the particles"),
    ("lammps-particles", 2, b"nan", "finite"),
    ("lammps-particles", 0, b"2.5", "integer"),
    ("liggghts", 3, b"-inf", "finite"),
    ("liggghts", 6, b"99999", "not in the particles"),
    ("liggghts-particles", 5, b"nan", "finite"),
    ("yade", 8, b"nan", "finite"),
    ("yade", 0, b"99999", "neither a sphere"),
    ("yade-particles", 3, b"inf", "finite"),
]


@pytest.mark.parametrize("engine, col, value, expect", CELL_CASES)
def test_bad_cell(tmp_path, engine, col, value, expect):
    text = ENGINES[engine][0].read_bytes()
    if not engine.startswith("yade"):
        text = _first(ENGINES[engine][0])
    sep = b"," if engine == "yade" else (b"\t" if engine == "yade-particles" else None)
    bad, line = _row_edit(text, 0, col, value, sep)
    err = refused(tmp_path, engine, bad)
    assert expect in str(err)
    located(err, line, frame=0)


@pytest.mark.parametrize("engine", DUMPS)
def test_duplicated_and_missing_rows(tmp_path, engine):
    text = _first(ENGINES[engine][0])
    lines = text.split(b"\n")
    k = len(lines) // 2
    dup = b"\n".join(lines[: k + 1] + [lines[k]] + lines[k + 1 :])
    err = refused(tmp_path, engine, dup)
    n = int(lines[3])
    located(err, 10 + n, frame=0)  # the first row past the header's count
    drop = b"\n".join(lines[:k] + lines[k + 1 :])
    err = refused(tmp_path, engine, drop)
    located(err, 10 + n - 1, frame=0)  # where the missing last row should be


@pytest.mark.parametrize("engine", DUMPS)
def test_wrong_count(tmp_path, engine):
    text = _first(ENGINES[engine][0])
    lines = text.split(b"\n")
    n = int(lines[3])
    lines[3] = b"%d" % (n + 5)
    err = refused(tmp_path, engine, b"\n".join(lines))
    located(err, 10 + n, frame=0, timestep=int(lines[1]))
    assert f"{n + 5} rows" in str(err)


def test_duplicate_particle_id(tmp_path):
    text = _first(L / "particles2d.dump")
    lines = text.split(b"\n")
    w = lines[40].split()
    w[0] = lines[41].split()[0]
    lines[40] = b" ".join(w)
    err = refused(tmp_path, "lammps-particles", b"\n".join(lines))
    # lines[40] is line 41 and now carries the id of line 42: the second one is named
    assert "appears twice" in str(err) and "also at line 41" in str(err)
    located(err, 42, frame=0, timestep=176000)
