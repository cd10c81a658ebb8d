"""Critical linearity of built-in 2-D isotropic compressions, beside the paper's r_c = 0.609.

Ensembles of ``contactnet.dem.isotropic_compression`` at the paper's wall
stress sigma = 2.45 m_p g/d_p^2 (N grains per configuration, seeds 100,
101, ...), each analysed with wall-seeded linearity percolation; the exact
spanning threshold r* of every configuration goes into
``contactnet.finite_size_scaling`` (box side L from the final wall spans).
Prints per-size area fractions and effective thresholds, then r_c and nu
with bootstrap intervals, beside the paper's r_c = 0.609 at area fraction
0.8132.

Every final packing is written to ``--out`` (one Parquet dataset per
configuration) as soon as it is made, and a rerun skips the ones already
there, so a long run can be interrupted and resumed.

Run::

    python examples/dem_critical_linearity.py                 # ~75 min on one core
    python examples/dem_critical_linearity.py --quick         # minutes, wide intervals
    python examples/dem_critical_linearity.py --n-jobs 2      # two local processes
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

import contactnet as cn
from contactnet.dem import isotropic_compression

#: The protocol of docs/dem.md ("Linearity percolation of built-in packings").
PROTOCOL = dict(
    dim=2, stress=2.45, ramp_time=40.0, max_time=200.0, ke_threshold=1e-12, settle_drag=2.0
)


def make(n: int, seed: int, out: str) -> str:
    """Compress one configuration (unless it is on disk already); returns its dataset path."""
    path = Path(out) / f"iso2d-n{n}-s{seed}"
    if not path.exists():
        ds = isotropic_compression(n, seed=seed, progress=False, **PROTOCOL)
        cn.Dataset([ds[len(ds) - 1]], provenance=ds.provenance).to_parquet(path)
    return str(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few small configurations (a smoke run)")
    ap.add_argument("--n-jobs", type=int, default=1, help="local worker processes")
    ap.add_argument("--out", default="dem-ensembles", help="directory of the packings")
    ap.add_argument("--boot", type=int, default=200, help="bootstrap replicates")
    ap.add_argument(
        "--sizes",
        default="150:16,300:16,1000:12,2000:8,4000:6,8000:4",
        help="N:configurations,... (default %(default)s)",
    )
    args = ap.parse_args()

    sizes = "100:6,200:6,400:4" if args.quick else args.sizes
    configs = {int(n): int(m) for n, m in (item.split(":") for item in sizes.split(","))}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    jobs = [(n, 100 + k) for n, m in configs.items() for k in range(m)]
    t0 = time.perf_counter()
    # largest first, so that the pool does not end on one long run
    order = sorted(range(len(jobs)), key=lambda k: -jobs[k][0])
    with ProcessPoolExecutor(args.n_jobs) as pool:
        futs = {k: pool.submit(make, *jobs[k], args.out) for k in order}
        for _ in tqdm(as_completed(futs.values()), total=len(futs), desc="compressions"):
            pass
    paths = [futs[k].result() for k in range(len(jobs))]
    t1 = time.perf_counter()

    rows, results = [], {}
    for n in configs:
        snaps, meta = [], []
        for (m, seed), p in zip(jobs, paths, strict=True):
            if m != n:
                continue
            ds = cn.open(p)
            prov = ds.provenance
            snaps.append(ds[0])
            meta.append(
                (
                    seed,
                    prov["packing_fraction"],
                    prov["static"],
                    prov["grain_coordination"],
                    math.sqrt(float(np.prod(prov["spans"]))),
                )
            )
        res = cn.percolation(snaps, seeds="walls", progress=False)
        L = float(np.mean([m[4] for m in meta]))
        results[L] = res
        phi = np.array([m[1] for m in meta])
        rows.append(
            {
                "N": n,
                "L": round(L, 1),
                "configurations": len(snaps),
                "area fraction": f"{phi.mean():.3f} ± {phi.std(ddof=1) / math.sqrt(len(phi)):.3f}",
                "static": sum(m[2] for m in meta),
                "grain coordination (min)": round(min(m[3] for m in meta), 2),
                "median r*": round(float(np.median(res.thresholds)), 3),
                "width of r*": round(float(np.std(res.thresholds, ddof=1)), 3),
            }
        )
    print(f"compressions: {t1 - t0:.0f} s")
    print(pd.DataFrame(rows).to_string(index=False))
    fss = cn.finite_size_scaling(
        results, n_boot=args.boot, seed=0
    )  # N and d come with the results
    print(fss.estimates.to_string(index=False))
    print("paper: r_c = 0.609 at area fraction 0.8132 (L up to 100 d_p)")


if __name__ == "__main__":
    main()
