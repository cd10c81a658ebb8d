"""Stages of ``contactnet analyze`` on a bundled sample: load, analyses, figures, tables.

    PYTHONPATH=src python benchmarks/bench_analyze.py [SAMPLE] [--repeat N]

Prints one table of wall times (best of ``--repeat`` runs after a warm-up
run, which pays the one-off imports and caches). The figure stage is timed
for PNG only (the default of ``contactnet analyze``) and for PNG + PDF (the
old default, ``--formats png,pdf``), so before and after are in one run.
"""

from __future__ import annotations

import argparse
import inspect
import tempfile
import time
import warnings
from pathlib import Path


def _best(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sample", nargs="?", default="lammps-compress-2d")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")

    import matplotlib

    matplotlib.use("Agg")
    import contactnet as cn
    from contactnet import _report

    def load():
        ds = cn.datasets.load(args.sample)
        return [s for s in ds]  # read every frame

    def analyses():
        return _report.build_report(cn.datasets.load(args.sample), progress=False)

    rows = []
    load()  # warm-up: imports, caches
    rows.append(("load", *_best(load, args.repeat)[:1]))
    analyses()
    t, report = _best(analyses, args.repeat)
    rows.append(("analyses (build_report)", t))
    has_formats = "formats" in inspect.signature(_report._figures).parameters
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        variants = (
            [("figures, png + pdf", ("png", "pdf")), ("figures, png", ("png",))]
            if has_formats
            else [("figures (this version's default)", None)]
        )
        for label, formats in variants:
            kw = {} if formats is None else {"formats": formats}
            _report._figures(report, out, **kw)  # warm-up: font cache, mathtext
            rows.append(
                (label, _best(lambda kw=kw: _report._figures(report, out, **kw), args.repeat)[0])
            )

        def tables():
            for name, table in report.tables.items():
                t = table.reset_index(drop=True)
                t.to_parquet(out / f"{name}.parquet", index=False)
                t.to_csv(out / f"{name}.csv", index=False)

        rows.append(("tables (parquet + csv)", _best(tables, args.repeat)[0]))
    w = max(len(r[0]) for r in rows)
    print(
        f"contactnet analyze stages on {args.sample!r}, best of {args.repeat} after a warm-up (wall s)"
    )
    print(f"{'stage':<{w}}  seconds")
    print(f"{'-' * w}  -------")
    for name, t in rows:
        print(f"{name:<{w}}  {t:7.3f}")


if __name__ == "__main__":
    main()
