"""Imports go one way only (DESIGN.md section 1, STYLE.md 'Shape of the house').

Order: tables -> io -> graph -> analysis -> plot. A module may import its own
layer and layers to its left, never to its right; ``dem`` and the RGG
generator produce tables and are imported by nothing in those layers. The
check reads the source with ``ast`` (static), so it also sees imports inside
functions. One sanctioned exception (STYLE.md, Plots): a result object's thin
``.plot()`` / ``_repr_png_`` in ``analysis`` may import ``contactnet.plot``
inside the method body, to delegate to the plot function.
"""

import ast
from pathlib import Path

import contactnet

PKG = Path(contactnet.__file__).resolve().parent
ORDER = ["tables", "io", "graph", "analysis", "plot"]
PRODUCERS = {"dem", "_rgg"}
# Helper modules every layer may use.
SHARED = {"errors", "_version", "_progress", "_args", "_repr"}


def _layer_of(module: str):
    parts = module.split(".")
    if parts[0] != "contactnet" or len(parts) < 2:
        return None
    return parts[1]


_DELEGATORS = {"plot", "_repr_png_", "_repr_html_"}


def _delegation_imports(tree) -> set:
    """Import nodes that sit inside a method named plot / _repr_png_ / _repr_html_."""
    out = set()
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef) and fn.name in _DELEGATORS:
            out |= {id(n) for n in ast.walk(fn) if isinstance(n, ast.Import | ast.ImportFrom)}
    return out


def _imports(path: Path, modname: str, *, with_delegation=False):
    tree = ast.parse(path.read_text())
    pkg_parts = modname.split(".")
    if path.name != "__init__.py":
        pkg_parts = pkg_parts[:-1]
    skip = set() if with_delegation else _delegation_imports(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg_parts[: len(pkg_parts) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:
                    for a in node.names:
                        yield f"{mod}.{a.name}"
                    continue
                yield mod
            else:
                yield node.module


def _modules():
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if "data_samples" in parts:
            continue
        yield path, ".".join(parts)


def test_layers_import_only_to_their_left():
    bad = []
    for path, mod in _modules():
        layer = _layer_of(mod)
        if layer not in ORDER:
            continue
        allowed = set(ORDER[: ORDER.index(layer) + 1]) | SHARED
        for imp in _imports(path, mod, with_delegation=layer != "analysis"):
            target = _layer_of(imp)
            if target is None:
                continue
            if target in PRODUCERS or (target in ORDER and target not in allowed) or target in {"cli", "_cli", "datasets"}:
                bad.append(f"{mod} imports {imp}")
    assert not bad, "\n".join(bad)


def test_the_check_sees_a_violation(tmp_path):
    # guard against a checker that can never fail
    src = tmp_path / "x.py"
    src.write_text("from ..analysis import foo\nimport contactnet.plot\n")
    found = list(_imports(src, "contactnet.tables.x"))
    assert "contactnet.analysis" in found and "contactnet.plot" in found


def test_plot_delegation_is_the_only_exception(tmp_path):
    src = tmp_path / "y.py"
    src.write_text("class R:\n    def plot(self):\n        from ..plot import f\n\ndef g():\n    from ..plot import h\n")
    found = list(_imports(src, "contactnet.analysis.y"))
    assert found == ["contactnet.plot"]  # g's import counts; R.plot's does not
    assert len(list(_imports(src, "contactnet.analysis.y", with_delegation=True))) == 2
