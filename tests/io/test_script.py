"""Input scripts followed through variables, include and if; compared with the run's log."""

from __future__ import annotations

import shutil
import subprocess

import pytest

import contactnet as cn
from contactnet.errors import DumpParseError
from contactnet.io._script import evaluate, parse_script

from ._independent import SAMPLES

D = SAMPLES / "lammps"
KW = ["dist", "force", "fx", "fy", "p1", "p2"]


def test_variables_include_and_if_in_the_real_sample():
    # in.pairs_cutoffradius: compute IDs from string/index variables, the property/local compute in
    # an include file, the pair/local one inside `if "${tangential} > 0" then ... else ...`
    info = parse_script(D / "in.pairs_cutoffradius")
    assert info.computes == {
        "prop": ("property/local", ["patom1", "patom2"]),
        "pl": ("pair/local", KW),
    }
    assert info.is_2d and not info.is_log and not info.ambiguous
    log = parse_script(D / "log.pairs_cutoffradius")
    assert log.is_log and log.computes == info.computes


def test_the_script_reads_as_the_log():
    kw = dict(particles=D / "particles_cutoffradius.dump")
    a = cn.read(D / "contacts_cutoffradius.dump", input_script=D / "in.pairs_cutoffradius", **kw)
    b = cn.read(D / "contacts_cutoffradius.dump", input_script=D / "log.pairs_cutoffradius", **kw)
    assert [s.n_contacts for s in a] == [459, 541] and a[0].dim == 2
    assert all(x.equals(y) for x, y in zip(a, b, strict=True))
    assert a[-1].contacts["ft"].max() > 0  # p1 p2 (the `then` branch) were understood


def test_equal_style_arithmetic_without_eval():
    assert evaluate("2*3^2+1") == 19.0
    assert evaluate("(1+2)*4 > 11 && !0") == 1.0
    assert evaluate("sqrt(16) + 7 % 4") == 7.0
    assert evaluate("hertz == hertz") == 1.0 and evaluate("hertz != hooke") == 1.0
    for text in ("step > 100", "__import__('os')", "c_pl[1] > 0", "1/0", "2 +"):
        with pytest.raises(LookupError):
            evaluate(text)


def _script(tmp_path, text, name="in.run"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_variables_are_substituted(tmp_path):
    p = _script(
        tmp_path,
        "variable a index 5\nvariable a index 7\n"  # index: the first definition wins
        "variable b equal ${a}*2\nvariable c equal v_b+1\nvariable id string pl\n"
        "compute ${id}$a all pair/local dist force\n"
        "compute c$(v_c) all property/local patom1 patom2\n",
    )
    info = parse_script(p)
    assert set(info.computes) == {"pl5", "c11"}


def test_if_branch_chosen_when_the_condition_evaluates(tmp_path):
    p = _script(
        tmp_path,
        'variable n equal 3\nif "${n} > 5" then "compute pl all pair/local dist" '
        'elif "${n} == 3" "compute pl all pair/local dist force fx fy fz" '
        'else "compute pl all pair/local force"\n',
    )
    assert parse_script(p).computes["pl"] == ("pair/local", ["dist", "force", "fx", "fy", "fz"])


def test_undecidable_if_same_definition_in_both_branches(tmp_path):
    p = _script(
        tmp_path,
        'if "$(step) > 10" then "compute pl all pair/local dist force" &\n'
        '   "print hello" else "compute pl all pair/local dist force"\n',
    )
    assert parse_script(p).computes["pl"] == ("pair/local", ["dist", "force"])


def test_undecidable_if_with_different_definitions_is_reported(tmp_path):
    p = _script(
        tmp_path,
        "compute prop all property/local patom1 patom2\n"
        'if "${undefined} > 0" then "compute pl all pair/local dist force" '
        'else "compute pl all pair/local force dist"\n'
        "dump d all local 10 c.dump c_prop[1] c_prop[2] c_pl[1] c_pl[2]\n",
    )
    info = parse_script(p)
    assert "pl" not in info.computes and "line 2" in info.ambiguous["pl"]
    dump = tmp_path / "c.dump"
    dump.write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n"
        "0 10\nITEM: ENTRIES c_prop[1] c_prop[2] c_pl[1] c_pl[2]\n1 2 0.9 1.0\n"
    )
    parts = tmp_path / "p.dump"
    parts.write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n"
        "0 10\nITEM: ATOMS id type x y z radius\n1 1 4 5 5 0.5\n2 1 4.9 5 5 0.5\n"
    )
    with pytest.raises(
        DumpParseError, match="defined differently in the branches of the if at"
    ) as e:
        cn.read(dump, particles=parts, input_script=p)
    assert "pass the log.lammps of the run instead" in str(e.value)


def test_compute_missing_from_the_script_says_to_pass_the_log(tmp_path):
    p = _script(tmp_path, "compute prop all property/local patom1 patom2\ninclude nowhere.in\n")
    with pytest.raises(DumpParseError) as e:
        cn.read(
            D / "contacts_cutoffradius.dump",
            particles=D / "particles_cutoffradius.dump",
            input_script=p,
        )
    msg = str(e.value)
    assert "compute 'pl' is not found in in.run" in msg
    assert "include nowhere.in at in.run line 2: no file" in msg
    assert "pass the log.lammps of the run instead, which lists the executed commands" in msg
    assert "line 9" in msg  # the dump's ITEM: ENTRIES line


def test_include_relative_to_the_script_folder(tmp_path):
    sub = tmp_path / "run"
    sub.mkdir()
    (sub / "defs.in").write_text("variable k string pl\n")
    (sub / "more.in").write_text("include defs.in\ncompute ${k} all pair/local dist\n")
    p = _script(sub, "include more.in\n")
    assert parse_script(p).computes == {"pl": ("pair/local", ["dist"])}


@pytest.mark.parametrize(
    ("text", "match", "line"),
    [
        ('if "1 > 0" then "compute pl all pair/local dist\n', 'unterminated " quote', 1),
        ("\n\nif 1 > 0 compute pl all pair/local dist\n", 'expected \'if "condition" then', 3),
        ("include in.run\n", "more than 16 nested includes", 1),
    ],
)
def test_bad_scripts_are_named_errors_with_file_and_line(tmp_path, text, match, line):
    p = _script(tmp_path, text)
    with pytest.raises(DumpParseError, match=match) as e:
        parse_script(p)
    assert e.value.line == line and "in.run" in str(e.value)


@pytest.mark.engine
@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed")
def test_real_run_script_equals_log(tmp_path):
    for f in ("computes.inc", "init2d.data"):
        shutil.copy(D / f, tmp_path)
    text = (D / "in.pairs_cutoffradius").read_text()
    (tmp_path / "in.pairs_cutoffradius").write_text(text.replace(" c_${cid}[5] c_${cid}[6]", ""))
    # the else branch this time, chosen by a command-line index variable
    r = subprocess.run(
        ["lmp", "-var", "tangential", "0", "-in", "in.pairs_cutoffradius", "-log", "log.lammps"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout[-2000:]
    kw = dict(particles=tmp_path / "particles_cutoffradius.dump")
    c = tmp_path / "contacts_cutoffradius.dump"
    by_log = cn.read(c, input_script=tmp_path / "log.lammps", **kw)
    by_script = cn.read(c, input_script=tmp_path / "in.pairs_cutoffradius", **kw)
    assert all(x.equals(y) for x, y in zip(by_script, by_log, strict=True))
    assert by_log[0].n_contacts > 400 and by_log[0].contacts["ft"].isna().all()
    # the script alone cannot know -var tangential 0 (it takes the index default, 1, and the
    # then branch's 6 keywords; the 4 dumped columns are the same in both): the log can
    script = parse_script(tmp_path / "in.pairs_cutoffradius")
    assert script.computes["pl"][1] == KW
    log = parse_script(tmp_path / "log.lammps")
    assert log.computes["pl"][1] == ["dist", "force", "fx", "fy"]
