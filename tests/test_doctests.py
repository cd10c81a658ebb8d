"""The examples in the docstrings run and print what they say (STYLE.md, Tests and data)."""

import doctest
import importlib
import pkgutil

import pytest

import contactnet

MODULES = ["contactnet"] + sorted(
    m.name
    for m in pkgutil.walk_packages(contactnet.__path__, prefix="contactnet.")
    if ".data_samples" not in m.name and not m.name.endswith("__main__")
)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(mod, name):
        if test.examples:
            runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} docstring example(s) failed in {name}"


def test_the_examples_are_there():
    # guard against a finder that finds nothing: the package documents itself with examples
    finder = doctest.DocTestFinder(exclude_empty=True)
    total = sum(
        len(t.examples) for n in MODULES for t in finder.find(importlib.import_module(n), n)
    )
    assert total >= 50
