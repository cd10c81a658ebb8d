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
SHARED = {"errors", "_version", "_progress", "_args", "_repr", "_messages"}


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
            if (
                target in PRODUCERS
                or (target in ORDER and target not in allowed)
                or target in {"cli", "_cli", "datasets"}
            ):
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
    src.write_text(
        "class R:\n    def plot(self):\n        from ..plot import f\n\ndef g():\n    from ..plot import h\n"
    )
    found = list(_imports(src, "contactnet.analysis.y"))
    assert found == ["contactnet.plot"]  # g's import counts; R.plot's does not
    assert len(list(_imports(src, "contactnet.analysis.y", with_delegation=True))) == 2


# ------------------------------------------------------------ private names
# A module may use an underscore name (``x._name``, ``from m import _name``,
# ``import m._mod``) only when it is defined in its own scope: its module, or
# a module of the same subpackage (``contactnet.graph`` and everything under
# it; the top-level modules of ``contactnet`` form one scope of their own).
# The top-level private modules (``contactnet._report``, ``_atomic``,
# ``_export``, ``_rgg``) are the package's internal application layer: any
# module of the package may import their public names, never their
# underscore names.
# ``self._x`` / ``cls._x``, dunders and the shared helpers below are fine.
SHARED_HELPERS = {
    "contactnet._args",
    "contactnet._messages",
    "contactnet._progress",
    "contactnet._repr",
    "contactnet._version",
    "contactnet.errors",
}
# Underscore names that are public API of the standard library / IPython, not ours.
LIBRARY_NAMES = {
    "_replace",
    "_asdict",
    "_fields",
    "_make",
    "_field_defaults",
    "_getframe",
    "_exit",
    "_repr_html_",
    "_repr_png_",
    "_repr_svg_",
    "_ipython_display_",
    "_missing_",
    "_value_",
    "_name_",
    "_generate_next_value_",
}
# Known violations in modules this change does not own, for the integrator to
# fix after merging (each: "<module> uses <name>"). Entries that no longer
# occur fail the test too, so the list only shrinks.
ALLOWED_VIOLATIONS: set[str] = set()


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _scope(mod: str, is_package: bool) -> str:
    """``contactnet.<sub>`` for modules inside subpackage ``sub``, ``contactnet`` for the top-level ones."""
    parts = mod.split(".")
    return ".".join((parts if is_package else parts[:-1])[:2])


def _in_scope(owner: str, scope: str) -> bool:
    return (
        owner == scope
        if scope == "contactnet"
        else owner == scope or owner.startswith(scope + ".")
    )


def _private_owner(path: str):
    """The package holding the first private component of a dotted path (None: nothing private)."""
    parts = path.split(".")
    for k, p in enumerate(parts):
        if _private(p):
            return ".".join(parts[:k])
    return None


def _defined_names(tree) -> set:
    """Names a module defines: functions, classes, arguments, assigned names and attributes, aliases."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            out.add(node.name)
        elif isinstance(node, ast.arg):
            out.add(node.arg)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            out.add(node.attr)
        elif isinstance(node, ast.alias):
            out.add((node.asname or node.name).split(".")[0])
    return out


def _private_uses(tree, mod: str, is_package: bool):
    """``(kind, used name, owner package or None)`` for every underscore name the module uses."""
    pkg_parts = mod.split(".") if is_package else mod.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("contactnet"):
                    yield "import", a.name, _private_owner(a.name)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    pkg_parts[: len(pkg_parts) - node.level + 1]
                    + ([node.module] if node.module else [])
                )
            if not base.startswith("contactnet"):
                continue
            for a in node.names:
                full = f"{base}.{a.name}"
                yield "import", full, _private_owner(full)
        elif isinstance(node, ast.Attribute) and _private(node.attr):
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                continue
            yield "attribute", node.attr, None


def _violations(sources):
    """``sources``: {module: (path, is_package)}; returns sorted "<module> uses <name>" strings."""
    trees = {mod: ast.parse(Path(path).read_text()) for mod, (path, _) in sources.items()}
    scope = {mod: _scope(mod, pkg) for mod, (_, pkg) in sources.items()}
    defined = {}
    for mod, tree in trees.items():
        defined.setdefault(scope[mod], set()).update(_defined_names(tree))
    bad = set()
    for mod, tree in trees.items():
        sc = scope[mod]
        for kind, name, owner in _private_uses(tree, mod, sources[mod][1]):
            if kind == "import":
                if owner is None or any(
                    name == h or name.startswith(h + ".") for h in SHARED_HELPERS
                ):
                    continue
                if sc != "contactnet" and name.startswith(sc + "."):
                    continue  # inside the module's own subpackage (which may be private itself, _cli)
                if owner == "contactnet" and not _private(name.rsplit(".", 1)[-1]):
                    continue  # a public name of a top-level private module
                if not _in_scope(owner, sc):
                    bad.add(f"{mod} uses {name}")
            elif name not in LIBRARY_NAMES and name not in defined[sc]:
                bad.add(f"{mod} uses .{name}")
    return sorted(bad)


def test_no_module_reaches_into_another_subpackages_private_names():
    sources = {mod: (path, path.name == "__init__.py") for path, mod in _modules()}
    found = set(_violations(sources))
    new = sorted(found - ALLOWED_VIOLATIONS)
    stale = sorted(ALLOWED_VIOLATIONS - found)
    assert not new, "underscore names used outside their scope:\n" + "\n".join(new)
    assert not stale, "fixed: remove from ALLOWED_VIOLATIONS:\n" + "\n".join(stale)


def test_the_private_name_check_sees_violations(tmp_path):
    pkg = tmp_path / "contactnet"
    (pkg / "graph").mkdir(parents=True)
    (pkg / "analysis").mkdir()
    (pkg / "graph" / "_net.py").write_text("class N:\n    def f(self):\n        self._seeds = 1\n")
    (pkg / "graph" / "_other.py").write_text(
        "from ._net import N\n\ndef g(n):\n    return n._seeds\n"
    )
    (pkg / "analysis" / "_a.py").write_text(
        "from ..graph._net import N\nfrom .._args import check_r\nfrom ._b import _h\n\n"
        "def f(n, s):\n    return n._seeds, s._private_thing, s.__len__, n._replace\n"
    )
    (pkg / "analysis" / "_b.py").write_text("def _h():\n    pass\n")
    (pkg / "cli.py").write_text("from ._cli import run\nfrom .graph._net import N\n")
    (pkg / "_cli").mkdir()
    (pkg / "_cli" / "a.py").write_text(
        "from ._common import x\nfrom .._rgg import rgg, _helper\nfrom .. import rgg_ensemble\n"
    )
    sources = {
        "contactnet.graph._net": (pkg / "graph" / "_net.py", False),
        "contactnet.graph._other": (pkg / "graph" / "_other.py", False),
        "contactnet.analysis._a": (pkg / "analysis" / "_a.py", False),
        "contactnet.analysis._b": (pkg / "analysis" / "_b.py", False),
        "contactnet.cli": (pkg / "cli.py", False),
        "contactnet._cli.a": (pkg / "_cli" / "a.py", False),
    }
    assert _violations(sources) == [
        "contactnet._cli.a uses contactnet._rgg._helper",
        "contactnet.analysis._a uses ._private_thing",
        "contactnet.analysis._a uses ._seeds",
        "contactnet.analysis._a uses contactnet.graph._net.N",
        "contactnet.cli uses contactnet.graph._net.N",
    ]


# ------------------------------------------------------------ exception classes
# errors.py: every error contactnet raises about its inputs (arguments, files, data) is a
# ContactnetError that is also the builtin that fits it, so that `except cn.ContactnetError`
# catches them all and `except ValueError` keeps working. A bare `raise ValueError(...)`
# in the package breaks the first.
def _bare_value_errors(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id == "ValueError":
                yield node.lineno


def test_the_package_raises_no_bare_value_error():
    bad = [
        f"{path.relative_to(PKG.parent)}:{line}"
        for path, _ in _modules()
        for line in _bare_value_errors(ast.parse(path.read_text()))
    ]
    assert not bad, "raise a class of contactnet.errors instead:\n" + "\n".join(bad)


def test_the_bare_value_error_check_sees_one():
    src = "def f(x):\n    if x:\n        raise ValueError('no')\n    raise KeyError(x)\n"
    assert list(_bare_value_errors(ast.parse(src))) == [3]
