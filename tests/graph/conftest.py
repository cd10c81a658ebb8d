import pathlib
import sys

# importlib import mode does not put test directories on sys.path; the shared
# generators of the graph and percolation tests live beside this file.
_here = str(pathlib.Path(__file__).parent)
if _here not in sys.path:
    sys.path.insert(0, _here)


import pytest  # noqa: E402


@pytest.fixture
def small_giant(monkeypatch):
    """Share the giant component on small graphs too (its totals are added per block, per thread)."""
    from contactnet.graph import _sweep

    monkeypatch.setattr(_sweep, "GIANT_MIN_VERTICES", 16)
