"""The documentation holds up on its own.

(a) every ``cn.<name>`` / ``contactnet.<name>`` used in the code blocks of
    README.md and docs/*.md (and the tutorial notebook) exists and is public;
(b) nothing users get (docs/, README.md, src/contactnet) cites the team's
    internal files (DESIGN.md, STYLE.md, ../shared), which users do not have;
(c) the Python blocks of README.md "Using it" run on the bundled sample
    (those that need the user's own files only compile), and every Python
    block of the docs compiles;
(d) docs/definitions.md has the sections §1-§12 that the docstrings cite.

A block preceded by an HTML comment ``<!-- docs-test: not run ... -->`` is
compiled and name-checked but never executed.
"""

from __future__ import annotations

import ast
import importlib
import json
import re
from pathlib import Path

import pytest

import contactnet as cn

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
DOC_PAGES = sorted(DOCS.glob("*.md"))
NOTEBOOK = DOCS / "tutorial.ipynb"
SRC = ROOT / "src" / "contactnet"

FENCE = re.compile(r"^```[ \t]*([\w+-]*)[^\n]*\n(.*?)^```[ \t]*$", re.M | re.S)
NOT_RUN = re.compile(r"<!--\s*docs-test:\s*not run", re.I)
# string literals naming a file the reader has to supply
USER_FILE = re.compile(
    r"""["'][^"'\n]*\.(?:dump|cnet|run|in|data|vtk|vtu|csv|parquet|xyz|txt|h5)["']"""
)
# public names used in the docs that do not exist yet on this branch (none today)
NOT_YET = set()


def _blocks(path: Path):
    """(language, code, not_run) of every fenced block of a Markdown file."""
    text = path.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        before = text[: m.start()].rstrip().splitlines()
        out.append(
            (m.group(1).lower(), m.group(2), bool(before) and bool(NOT_RUN.search(before[-1])))
        )
    return out


def _python_blocks(path: Path):
    return [(code, not_run) for lang, code, not_run in _blocks(path) if lang in ("python", "py")]


def _notebook_cells():
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    return ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]


def _code_sources():
    """(label, code) of every Python snippet users read."""
    out = []
    for path in [README, *DOC_PAGES]:
        for k, (code, _) in enumerate(_python_blocks(path)):
            out.append((f"{path.relative_to(ROOT)}#{k}", code))
    for k, code in enumerate(_notebook_cells()):
        out.append((f"docs/tutorial.ipynb#cell{k}", code))
    return out


def _chain(node):
    """['cn', 'plot', 'packing'] for the expression cn.plot.packing, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return parts[::-1]
    return None


def _used(code: str):
    """{dotted name: how it is used} for the package names of a snippet.

    ``"attr"``: an attribute chain such as ``cn.plot.packing``, which must work
    by attribute access right after ``import contactnet as cn``; ``"import"``:
    a name imported with ``import contactnet.x`` or ``from contactnet.x import y``.
    """
    tree = ast.parse(code)
    aliases = {"cn": "contactnet", "contactnet": "contactnet"}
    names: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "contactnet":
                    names[a.name] = "import"
                    if a.asname:
                        aliases[a.asname] = a.name
        elif (
            isinstance(node, ast.ImportFrom)
            and node.module
            and node.module.split(".")[0] == "contactnet"
        ):
            names[node.module] = "import"
            for a in node.names:
                names[f"{node.module}.{a.name}"] = "import"
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            parts = _chain(node)
            if parts and parts[0] in aliases:
                names.setdefault(".".join([aliases[parts[0]], *parts[1:]]), "attr")
    # keep the maximal chains only (cn.plot.packing covers cn.plot)
    return {n: k for n, k in names.items() if not any(o.startswith(n + ".") for o in names)}


def package_names(code: str) -> set:
    return set(_used(code))


def _resolve(dotted: str, how: str = "attr"):
    parts = dotted.split(".")
    obj = importlib.import_module(parts[0])
    for k, part in enumerate(parts[1:], start=1):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            if how != "import":
                raise
            obj = importlib.import_module(".".join(parts[: k + 1]))  # an imported submodule
    return obj


SOURCES = _code_sources()


def test_the_docs_have_code():
    # guard against a parser that finds nothing
    assert len(SOURCES) >= 20
    assert "contactnet.plot.packing" in set().union(*(package_names(c) for _, c in SOURCES))


@pytest.mark.parametrize("label,code", SOURCES, ids=[s[0] for s in SOURCES])
def test_public_names_resolve(label, code):
    for name, how in sorted(_used(code).items()):
        if name in NOT_YET:
            continue
        private = [p for p in name.split(".")[1:] if p.startswith("_") and not p.startswith("__")]
        assert not private, f"{label} uses the private name {name}; use the public one"
        try:
            _resolve(name, how)
        except (AttributeError, ImportError) as err:
            pytest.fail(
                f"{label} uses {name}, which does not exist after `import contactnet as cn`: {err}"
            )


def test_name_collection():
    code = (
        "import contactnet as cn\nfrom contactnet.dem import silo\n"
        "cn.plot.packing(s)\ncn.dem.isotropic_compression(10)\nres.to_frame()\ncn.mean_force(ds).r_c\n"
    )
    assert package_names(code) == {
        "contactnet.plot.packing",
        "contactnet.dem.isotropic_compression",
        "contactnet.dem.silo",
        "contactnet.mean_force",
    }
    assert _resolve("contactnet.dem.isotropic_compression") is cn.dem.isotropic_compression
    with pytest.raises(AttributeError):
        _resolve("contactnet.no_such_thing")
    with pytest.raises(ImportError):
        _resolve("contactnet.no_such_module.x", "import")
    assert _used("import contactnet.plot as p\np.packing(s)") == {
        "contactnet.plot.packing": "attr"
    }


# --------------------------------------------------------------- (b) citations
INTERNAL = re.compile(r"\bDESIGN\b|\bSTYLE\.md\b|\.\./shared\b|/work/shared\b")
TEXT_SUFFIXES = {
    ".md",
    ".py",
    ".ipynb",
    ".txt",
    ".rst",
    ".toml",
    ".cfg",
    ".json",
    ".in",
    ".sh",
    "",
}


def _user_files():
    files = [README, *sorted(p for p in DOCS.rglob("*") if p.is_file())]
    files += sorted(p for p in SRC.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    return [p for p in files if p.suffix in TEXT_SUFFIXES and p.stat().st_size < 5_000_000]


USER_FILES = _user_files()


@pytest.mark.parametrize("path", USER_FILES, ids=[str(p.relative_to(ROOT)) for p in USER_FILES])
def test_no_internal_citations(path):
    text = path.read_text(encoding="utf-8", errors="replace")
    hits = [
        f"line {text.count(chr(10), 0, m.start()) + 1}: {m.group(0)}"
        for m in INTERNAL.finditer(text)
    ]
    rel = str(path.relative_to(ROOT))
    assert not hits, f"{rel} cites files users do not have (cite docs/definitions.md §N): {hits}"


def test_internal_pattern():
    assert INTERNAL.search("see DESIGN.md 3.5") and INTERNAL.search("(DESIGN 3.3)")
    assert INTERNAL.search("`../shared/DESIGN.md`") and INTERNAL.search("STYLE.md lists")
    assert not INTERNAL.search("the design left open; GRANULAR_STYLES; /nfs/shared_runs")


# ------------------------------------------------------------- (c) examples run
def _section(text: str, title: str) -> str:
    start = text.index(f"## {title}")
    nxt = text.find("\n## ", start + 3)
    return text[start : nxt if nxt >= 0 else len(text)]


def _readme_using_it():
    text = _section(README.read_text(encoding="utf-8"), "Using it")
    out = []
    for m in FENCE.finditer(text):
        if m.group(1).lower() in ("python", "py"):
            before = text[: m.start()].rstrip().splitlines()
            out.append((m.group(2), bool(before) and bool(NOT_RUN.search(before[-1]))))
    return out


def test_readme_examples_run(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    blocks = _readme_using_it()
    assert blocks, "README.md 'Using it' has no Python example"
    monkeypatch.chdir(tmp_path)  # anything an example writes lands here
    namespace: dict = {}
    ran = 0
    for k, (code, not_run) in enumerate(blocks):
        compiled = compile(code, f"README.md 'Using it' block {k}", "exec")
        if not_run or USER_FILE.search(code):
            continue  # needs the user's own files: compiling is all we can do
        exec(compiled, namespace)
        ran += 1
    plt.close("all")
    assert ran >= 1, "no README example runs on the bundled data"
    # the main example really analysed the sample
    assert namespace["res"].to_frame()["P"].between(0, 1).all()


DOC_BLOCKS = [
    (f"{p.relative_to(ROOT)}#{k}", code)
    for p in [README, *DOC_PAGES]
    for k, (code, _) in enumerate(_python_blocks(p))
]


@pytest.mark.parametrize("label,code", DOC_BLOCKS, ids=[b[0] for b in DOC_BLOCKS])
def test_doc_blocks_compile(label, code):
    compile(code, label, "exec")


# --------------------------------------------------------- (d) the §N numbering
def test_definitions_sections_match_the_citations():
    text = (DOCS / "definitions.md").read_text(encoding="utf-8")
    sections = [int(n) for n in re.findall(r"^## §(\d+) ", text, re.M)]
    assert sections == list(range(1, 13))
    cited = set()
    for path in SRC.rglob("*.py"):
        src = path.read_text(encoding="utf-8")
        for m in re.finditer(r"definitions\.md\s*§(\d+)(?:\s*[-–]\s*(\d+))?", src):
            cited.update(range(int(m.group(1)), int(m.group(2) or m.group(1)) + 1))
    assert cited, "the docstrings no longer cite docs/definitions.md"
    assert cited <= set(sections), (
        f"docstrings cite sections that do not exist: {sorted(cited - set(sections))}"
    )
