import os
import pathlib
import sys

os.environ.setdefault("MPLBACKEND", "Agg")
# importlib import mode puts no test directory on sys.path: the shared helpers of the whole
# suite (dask_helpers.py) are imported from here
_here = str(pathlib.Path(__file__).parent)
if _here not in sys.path:
    sys.path.insert(0, _here)


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    # the default run deselects the slow validation tests (pyproject.toml addopts): say how to run them
    if "not slow" not in (config.getoption("markexpr") or ""):
        return
    deselected = terminalreporter.stats.get("deselected", [])
    slow = [item for item in deselected if item.get_closest_marker("slow") is not None]
    if slow:
        terminalreporter.write_line(
            f"{len(slow)} slow validation tests deselected; "
            "run them with benchmarks/run_slow_tests.sh"
        )
    elif getattr(config.option, "numprocesses", None):
        # with pytest-xdist the workers collect, so this process saw no deselection to count
        terminalreporter.write_line(
            "slow validation tests deselected; run them with benchmarks/run_slow_tests.sh"
        )
