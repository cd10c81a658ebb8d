"""The shared reader core: one error template, frame header lines, compression sniffing."""

from __future__ import annotations

import gzip

import pytest

import contactnet as cn
from contactnet.errors import DumpParseError
from contactnet.io._core import Where, compression

# A triclinic box (xy = 0.1): BOX BOUNDS holds the bounding box, 3 numbers a line.
BOX = "ITEM: BOX BOUNDS xy xz yz pp pp pp\n0 1.1 0.1\n0 1 0\n0 1 0\n"
ATOMS = "ITEM: ATOMS id type x y z radius\n1 1 0.4 0.5 0.5 0.11\n2 1 0.6 0.5 0.5 0.11\n"
ENTRIES = "ITEM: ENTRIES index patom1 patom2 dist force fx fy fz\n1 1 2 0.2 1 -1 0 0\n"


def _frame(t: float, step: int, body: str, what: str, n: int, layout: str, first: bool) -> str:
    units = "ITEM: UNITS\nsi\n" if first else ""  # LAMMPS writes the units once
    timestep = f"ITEM: TIMESTEP\n{step}\n"
    time = f"ITEM: TIME\n{t}\n"
    count = f"ITEM: NUMBER OF {what}\n{n}\n"
    if layout == "lammps":  # dump_modify units yes time yes, as LAMMPS writes it
        return units + time + timestep + count + BOX + body
    return timestep + units + time + count + BOX + body  # the items after the timestep


def _write(tmp_path, layout, particle_steps=(0, 100), contact_rows=None):
    c = "".join(
        _frame(
            0.1 * (k + 1),
            s,
            contact_rows(k) if contact_rows else ENTRIES,
            "ENTRIES",
            1,
            layout,
            k == 0,
        )
        for k, s in enumerate((0, 100))
    )
    p = "".join(
        _frame(0.1 * (k + 1), s, ATOMS, "ATOMS", 2, layout, k == 0)
        for k, s in enumerate(particle_steps)
    )
    (tmp_path / "c.dump").write_text(c)
    (tmp_path / "p.dump").write_text(p)
    return tmp_path / "c.dump", tmp_path / "p.dump", c


@pytest.mark.parametrize("layout", ["lammps", "after-timestep"])
def test_unmatched_frame_names_the_first_header_line(tmp_path, layout):
    # Frame 1 of the contacts (timestep 100) has no particle frame: the error points at
    # the frame's first header line, which the old `data_line - 9` missed whenever
    # ITEM: TIME / UNITS lines were in the header.
    c, p, text = _write(tmp_path, layout, particle_steps=(0, 200))
    second = (
        text.index("ITEM: TIME\n0.2") if layout == "lammps" else text.index("ITEM: TIMESTEP\n100")
    )
    want = text[:second].count("\n") + 1
    # by hand: frame 0 is units 2 + time 2 + timestep 2 + count 2 + box 4 + columns 1 + row 1
    # = 14 lines; `data_line - 9` said 17 (frame 1's rows start at line 26)
    assert want == 15 and text.splitlines()[25] == "1 1 2 0.2 1 -1 0 0"
    it = cn.iter_read(c, format="lammps", particles=p)
    first = next(it)
    assert first.frame == 0 and first.n_contacts == 1 and first.box.triclinic
    with pytest.raises(DumpParseError) as e:
        next(it)
    assert e.value.line == want and e.value.timestep == 100 and e.value.path == str(c)
    assert str(e.value).startswith(
        f"lammps dump local '{c}', frame 1 (timestep 100), line {want}: "
    )
    assert "timestep 100" in str(e.value) and "next particle timestep 200" in str(e.value)


def test_units_and_time_before_the_timestep_are_read(tmp_path):
    c, p, _ = _write(tmp_path, "lammps")
    ds = cn.read(c, particles=p)  # detected as lammps though the file starts with ITEM: UNITS
    assert [s.frame for s in ds] == [0, 100]
    assert [s.n_contacts for s in ds] == [1, 1]
    assert [s.time for s in ds] == [pytest.approx(0.1), pytest.approx(0.2)]


def test_one_message_template(tmp_path):
    def rows(k):
        return ENTRIES if k == 0 else ENTRIES.replace(" -1 0 0\n", " -1 0\n")

    c, p, text = _write(tmp_path, "lammps", contact_rows=rows)
    want = text.rindex("1 1 2 0.2 1 -1 0\n")
    want = text[:want].count("\n") + 1
    with pytest.raises(DumpParseError) as e:
        cn.read(c, format="lammps", particles=p)
    assert str(e.value) == (
        f"lammps dump local '{c}', frame 1 (timestep 100), line {want}: "
        "expected 8 columns (index patom1 patom2 dist force fx fy fz), found 7"
    )
    assert (e.value.path, e.value.line, e.value.timestep) == (str(c), want, 100)


def test_where_formats_every_part():
    w = Where("contacts.dump", "lammps dump local", 3, 30000)
    e = w.error("expected 9 columns, found 8", 4821)
    assert str(e) == (
        "lammps dump local 'contacts.dump', frame 3 (timestep 30000), line 4821: "
        "expected 9 columns, found 8"
    )
    assert (e.path, e.line, e.timestep) == ("contacts.dump", 4821, 30000)
    assert str(Where("a.csv", "yade export", timestep=5, step="iteration").at(7, "fx")) == (
        "yade export 'a.csv', iteration 5, line 7, column 'fx'"
    )
    assert str(Where("d", "dump", 0).at(2)) == "dump 'd', frame 0, line 2"
    assert w.at(1).line == 1 and w.line is None  # frozen: at() returns a new place


def test_compression_sniffing(tmp_path):
    assert compression(gzip.compress(b"ITEM: TIMESTEP\n")) == "gzip"
    assert compression(b"ITEM: TIMESTEP\n") is None and compression(b"") is None
