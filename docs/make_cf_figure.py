"""The C_F figure of docs/forces.md: C_F(l)/<fn>^2 per subnetwork option on built-in DEM packings.


``python docs/make_cf_figure.py [--n 4096] [--configs 2] [--cache DIR]`` builds
``--configs`` isotropic 2-D packings of ``--n`` disks
(``cn.dem.isotropic_compression``, seeds 0, 1, ...; about 2-4 min each at
n = 4096 on one core), pickles them into ``--cache`` when given (and reuses
them), and draws one panel per option of ``force_correlation(subnetwork=)``
with the power-law fit, to ``docs/img/force_correlation_options.png``; the
comparison tables (exponents, xi, best model per r) are printed.
"""

import argparse
import pickle
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

import contactnet as cn

OUT = Path(__file__).resolve().parent / "img"
R = {
    "triplets": [0.5, 0.6, 0.7, 0.8],
    "clusters": [0.5, 0.6, 0.7, 0.8],
    # "within" below r_c costs one k-d tree per distinct large cluster (minutes per frame at n = 4096).
    "within": [0.6, 0.7, 0.8],
}


def packings(n, k, cache):
    out = []
    for seed in range(k):
        f = None if cache is None else Path(cache) / f"dem{n}_{seed}.pkl"
        if f is not None and f.exists():
            out.append(pickle.loads(f.read_bytes()))
            continue
        snap = cn.dem.isotropic_compression(n_particles=n, dim=2, seed=seed, progress=False)[-1]
        if f is not None:
            f.write_bytes(pickle.dumps(snap))
        out.append(snap)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--configs", type=int, default=2)
    ap.add_argument("--cache", default=None)
    a = ap.parse_args()
    frames = packings(a.n, a.configs, a.cache)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True, layout="constrained")
    tables = []
    for ax, sub in zip(axes, ("triplets", "clusters", "within"), strict=True):
        fc = cn.force_correlation(frames, R[sub], subnetwork=sub, seed=0, progress=False)
        fc.plot(ax=ax)
        ax.set_title(f'subnetwork="{sub}"')
        tables.append(fc.comparison.assign(subnetwork=sub))
    OUT.mkdir(exist_ok=True)
    fig.savefig(OUT / "force_correlation_options.png", dpi=70)
    with pd.option_context("display.width", 200):
        print(
            pd.concat(tables)[
                [
                    "subnetwork",
                    "r",
                    "n_points",
                    "b",
                    "b_err",
                    "xi",
                    "xi_err",
                    "rss_power",
                    "rss_exponential",
                    "best",
                ]
            ].to_string(index=False)
        )


if __name__ == "__main__":
    main()
