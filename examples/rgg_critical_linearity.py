"""Critical linearity of random geometric graphs (the paper's Supplement section 4, Fig. S4).

Random geometric graphs with density 0.6363 and mean degree 6 at sizes
L = 10, 20, 40, 80 (in units of the connection distance): exact percolation
thresholds of every configuration, sampled cluster sizes for a subset, and
finite-size scaling for r_c, nu and phi with bootstrap confidence intervals,
printed beside the paper's r_c = 0.646 +- 0.0009, nu = 0.98 +- 0.034,
phi = 1.42 +- 0.037, and the collapse plots written to PNG files.

Run::

    python examples/rgg_critical_linearity.py            # about 10 min on 2 free cores
    python examples/rgg_critical_linearity.py --quick    # a minute, wide intervals

The same computation, with more options, is ``contactnet rgg-scaling``.
"""

from __future__ import annotations

import argparse
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from contactnet import finite_size_scaling
from contactnet._cli.rgg_scaling import paper_table
from contactnet._rgg import rgg_ensemble


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few configurations (a smoke run)")
    ap.add_argument("--n-jobs", type=int, default=2, help="local worker processes (default 2)")
    ap.add_argument("--prefix", default="rgg", help="prefix of the PNG files")
    args = ap.parse_args()

    sizes = [10, 20, 40, 80]
    if args.quick:
        configs, stats = (
            dict(zip(sizes, (400, 200, 100, 40), strict=True)),
            dict(zip(sizes, (100, 50, 20, 6), strict=True)),
        )
    else:
        configs, stats = (
            dict(zip(sizes, (10000, 6000, 3000, 1200), strict=True)),
            dict(zip(sizes, (1500, 800, 400, 150), strict=True)),
        )
    # Sampled statistics on a fine grid around the critical linearity (for phi);
    # the percolation probability is exact at every r whatever the grid.
    r = np.round(np.arange(0.60, 0.70 + 1e-9, 0.0025), 6)

    t0 = time.perf_counter()
    ens = rgg_ensemble(sizes, configs, n_stats=stats, r=r, seed=0, n_jobs=args.n_jobs)
    t1 = time.perf_counter()
    res = finite_size_scaling(ens.to_frame(), n_boot=1000, seed=0)
    t2 = time.perf_counter()

    print(f"ensembles: {t1 - t0:.0f} s, finite-size scaling: {t2 - t1:.0f} s")
    print(res.sizes.to_string(index=False))
    print(paper_table(res).to_string(index=False))

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    res.plot("P", ax=axes[0])
    res.plot("collapse", ax=axes[1])
    res.plot("S", ax=axes[2])
    fig.tight_layout()
    fig.savefig(f"{args.prefix}_fss.png", dpi=120)
    fig, ax = plt.subplots(figsize=(4.5, 4))
    res.plot("r_eff", ax=ax)
    fig.tight_layout()
    fig.savefig(f"{args.prefix}_r_eff.png", dpi=120)
    print(f"plots: {args.prefix}_fss.png, {args.prefix}_r_eff.png")


if __name__ == "__main__":
    main()
