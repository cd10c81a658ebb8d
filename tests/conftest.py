import os

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    # the default run deselects the slow validation tests (pyproject.toml addopts): say how to run them
    deselected = terminalreporter.stats.get("deselected", [])
    slow = [item for item in deselected if item.get_closest_marker("slow") is not None]
    if slow and "slow" in (config.getoption("markexpr") or ""):
        terminalreporter.write_line(
            f"{len(slow)} slow validation tests deselected; "
            "run them with benchmarks/run_slow_tests.sh"
        )
