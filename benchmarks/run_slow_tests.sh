#!/usr/bin/env bash
# The slow validation tests (marker `slow`), which the default test command deselects
# (pyproject.toml: addopts ... -m "not slow"). Run from anywhere, after the README's
# install step (python -m pip install -q ".[test]"); extra arguments go to pytest,
# e.g. `benchmarks/run_slow_tests.sh -k janssen` or `... -m "slow or not slow"` (all).
set -uo pipefail
cd "$(dirname "$0")/.."
python -m pytest -q -p no:cacheprovider -m slow "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
    # pytest's "no tests collected/selected": a -k that matches no slow test, say so
    echo "run_slow_tests.sh: no slow test selected (pytest exit code 5)" >&2
fi
exit "$rc"
