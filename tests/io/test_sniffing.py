"""Engine detection: LIGGGHTS pair/gran/local dumps read with no script and no format."""

from __future__ import annotations

import pytest

import contactnet as cn
from contactnet.errors import DumpParseError
from contactnet.io import resolve_format

from ._independent import SAMPLES

L = SAMPLES / "liggghts"
M = SAMPLES / "lammps"

KW_SAMPLES = [  # real LIGGGHTS 3.8.0 dumps, in.kw_* beside them
    ("contacts3d_default.dump", "in.kw_default"),
    ("contacts3d_id_force_contactArea.dump", "in.kw_id_force_contactArea"),
    ("contacts3d_pos_id_force_contactArea.dump", "in.kw_pos_id_force_contactArea"),
]


@pytest.mark.parametrize(("dump", "script"), KW_SAMPLES)
def test_liggghts_keyword_sets_read_without_script_or_format(dump, script):
    assert resolve_format(L / dump).name == "liggghts"
    bare = cn.read(L / dump, particles=L / "particles3d_kw.dump")
    assert bare.provenance["format"] == "liggghts"
    ref = cn.read(L / dump, particles=L / "particles3d_kw.dump", input_script=L / script)
    assert [s.n_contacts for s in bare] == [0, 427]  # the empty first frame waits for the layout
    assert all(a.equals(b) for a, b in zip(bare, ref, strict=True))


def test_bundled_liggghts_samples_read_without_script():
    a = cn.read(L / "contacts2d.dump", particles=L / "particles2d.dump", walls={"types": [2]})
    b = cn.datasets.load("liggghts-compress-2d")
    assert a.provenance["format"] == "liggghts"
    assert all(x.equals(y) for x, y in zip(a, b, strict=True))
    # pos id force delta: its 13 columns also fit pos id force contactArea; delta is the overlap
    c = cn.read(L / "contacts3d.dump", particles=L / "particles3d.dump")
    d = cn.read(
        L / "contacts3d.dump", particles=L / "particles3d.dump", input_script=L / "in.settle3d"
    )
    assert all(x.equals(y) for x, y in zip(c, d, strict=True))


def test_lammps_dumps_still_sniff_as_lammps():
    for name in ("contacts2d.dump", "contacts3d.dump.gz", "contacts_cutoffradius.dump"):
        assert resolve_format(M / name).name == "lammps"
    assert resolve_format(M / "particles2d.dump").name == "lammps"


def test_a_lammps_script_overrides_the_rows(tmp_path):
    # a LIGGGHTS-looking file with a LAMMPS script is read as LAMMPS
    assert resolve_format(L / "contacts3d.dump", input_script=M / "in.compress2d").name == "lammps"


def _one_compute_dump(tmp_path, rows, ncols):
    cols = " ".join(f"c_x[{k}]" for k in range(1, ncols + 1))
    body = "".join(" ".join(map(str, r)) + "\n" for r in rows)
    p = tmp_path / "c.dump"
    p.write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n{len(rows)}\nITEM: BOX BOUNDS pp pp pp\n"
        f"0 10\n0 10\n0 10\nITEM: ENTRIES {cols}\n{body}"
    )
    return p


def test_one_compute_dump_of_no_known_layout_says_it_may_be_either(tmp_path):
    # 5 columns, no id pattern: sniffed as LAMMPS, whose error names both ways to choose
    p = _one_compute_dump(tmp_path, [[0.5, 1.5, 2.5, 3.5, 4.5]], 5)
    parts = L / "particles3d_kw.dump"
    assert resolve_format(p).name == "lammps"
    with pytest.raises(DumpParseError, match="may be a LIGGGHTS pair/gran/local dump") as e:
        cn.read(p, particles=parts)
    assert "format='liggghts'" in str(e.value) and "input_script=" in str(e.value)
    assert e.value.line == 9


def test_liggghts_layout_that_fits_none_is_a_named_error(tmp_path):
    p = _one_compute_dump(tmp_path, [[1, 2, 0, 1.0, 2.0]], 5)
    with pytest.raises(DumpParseError, match="fit none of the common pair/gran/local") as e:
        cn.read(p, format="liggghts", particles=L / "particles3d_kw.dump")
    assert "format='lammps'" in str(e.value) and e.value.line == 9


def test_liggghts_compute_missing_from_script(tmp_path):
    s = tmp_path / "in.run"
    s.write_text("compute other all pair/gran/local pos id force\n")
    with pytest.raises(DumpParseError, match=r"compute 'cdef' is not found in in\.run"):
        cn.read(
            L / "contacts3d_default.dump",
            particles=L / "particles3d_kw.dump",
            input_script=s,
        )
