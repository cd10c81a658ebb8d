"""Large-budget fuzz of the readers: the mutation strategies of tests/io/test_fuzz.py.

Each mutation (byte edits, line edits, truncation at a random byte, damaged
gzip) of a bundled real dump is read with its partner file. A reader must
return valid snapshots or raise a ContactnetError; anything else is an
"escape". Prints the escape count and examples of each escape kind.

Run: ``python benchmarks/fuzz_readers.py --n 10000 [--seed 0]``.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.io._mutations import (
    GZIP_OPS,
    LINE_OPS,
    SOURCES,
    byte_edit,
    gzip_edit,
    line_edit,
    run,
    truncate,
)


def mutation(rng: random.Random):
    """One drawn mutation: (key, description, bytes, gz, must_fail)."""
    key = rng.choice(sorted(SOURCES))
    data = SOURCES[key][0]
    kind = rng.choice(["byte", "line", "truncate", "gzip"])
    if kind == "byte":
        edits = [(rng.random(), rng.randrange(256)) for _ in range(rng.randint(1, 8))]
        return key, f"byte {edits}", byte_edit(data, edits), False, False
    if kind == "line":
        op, a, b = rng.choice(LINE_OPS), rng.random(), rng.random()
        return key, f"line {op} {a:.4f} {b:.4f}", line_edit(data, op, a, b), False, False
    if kind == "truncate":
        a = rng.random()
        cut = truncate(data, a)
        return key, f"truncate {a:.4f}", cut, False, not cut.endswith(b"\n")
    op, a = rng.choice(GZIP_OPS), rng.random()
    return key, f"{op} {a:.4f}", gzip_edit(data, op, a), True, False


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="mutations to try")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--examples", type=int, default=3, help="examples printed per escape kind")
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    kinds: Counter = Counter()
    examples: dict = {}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.n):
            key, desc, data, gz, must_fail = mutation(rng)
            escape = run(Path(tmp), key, data, gz, must_fail)
            if escape is not None:
                kind = escape.split(": ")[0]
                kinds[kind] += 1
                examples.setdefault(kind, []).append(f"{key} {desc} -> {escape}")
            if (k + 1) % 1000 == 0:
                print(f"  {k + 1} mutations, {sum(kinds.values())} escapes", file=sys.stderr)
    print(f"{args.n} mutations in {time.perf_counter() - t0:.0f} s: {sum(kinds.values())} escapes")
    for kind, cnt in kinds.most_common():
        print(f"\n{cnt:6d}  {kind}")
        for ex in examples[kind][: args.examples]:
            print(f"        {ex[:300]}")
    return 1 if kinds else 0


if __name__ == "__main__":
    sys.exit(main())
