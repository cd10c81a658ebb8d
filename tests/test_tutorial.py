"""The tutorial notebook runs from top to bottom on the bundled data, as a user's own LAMMPS run."""

import json
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"


def _text(cell) -> str:
    """Everything a code cell printed or returned as text."""
    parts = []
    for o in cell.get("outputs", []):
        if o.get("output_type") == "stream":
            parts.append(o.get("text", ""))
        parts.append(o.get("data", {}).get("text/plain", ""))
    return "".join(parts)


def _cell(nb, needle: str):
    found = [c for c in nb.cells if c.cell_type == "code" and needle in c.source]
    assert len(found) == 1, f"one code cell with {needle!r}, found {len(found)}"
    return found[0]


def test_tutorial_committed_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code
    assert not [c for c in code if c.get("outputs")], (
        "clear the notebook's outputs before committing"
    )
    assert NOTEBOOK.stat().st_size < 50_000


def test_tutorial_notebook_executes(tmp_path, monkeypatch):
    import contactnet as cn

    # the suite sets MPLBACKEND=Agg; a notebook kernel should use its inline backend
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    outputs = [o for c in code for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert all(c.get("execution_count") for c in code), "every code cell ran"
    # every figure was drawn: percolation, mean force, force correlation, packing
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 4

    # the user's file names, in a folder of their own
    assert "'atoms.dump', 'contacts.dump', 'in.run'" in _text(code[0])

    # the walls of the sample: walls="auto" finds the discs of type 2
    assert "walls='auto' finds the same wall discs: True" in _text(_cell(nb, 'walls="auto"'))

    # the exact threshold printed by the notebook is the library's on the same frame
    m = re.search(r"r\* = (\S+)", _text(_cell(nb, "net.threshold()")))
    assert m, "the notebook prints r*"
    expected = cn.LinearityNetwork(cn.datasets.load("lammps-compress-2d")[0]).threshold()
    assert float(m.group(1)) == expected

    # results end their cells and show their HTML repr
    for needle in ("res = cn.percolation", "mf = cn.mean_force", "fc = cn.force_correlation"):
        assert any("text/html" in o.get("data", {}) for o in _cell(nb, needle).outputs), needle
    assert "r_c =" in _text(_cell(nb, "mf = cn.mean_force"))
    assert "<ClusterSweep seeds=" in _text(next(c for c in code if c.source.strip() == "sw"))

    # the report was written by `contactnet analyze` in the user's folder
    report = _text(_cell(nb, 'main(["analyze"'))
    summary = json.loads(report[report.index("{") : report.rindex("}") + 1])
    assert summary["frames"] == 2
    assert summary["r_star_mean"] == pytest.approx(expected)
    assert "exact percolation threshold r*" in str(
        _cell(nb, "summary.md").outputs[0]["data"]["text/markdown"]
    )
