"""Make the small PNGs the docs use, from the bundled samples: ``python docs/make_figures.py``."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import contactnet as cn

OUT = Path(__file__).resolve().parent / "img"


def save(ax, name):
    ax.figure.savefig(OUT / f"{name}.png", dpi=70)
    plt.close(ax.figure)


def main():
    OUT.mkdir(exist_ok=True)
    ds = cn.datasets.load("lammps-compress-2d")
    snap = ds[-1]
    res = cn.percolation(ds, seed=0)
    r_star = float(res.thresholds.mean())
    fig, ax = plt.subplots(figsize=(5, 5), layout="constrained")
    save(cn.plot.packing(snap, ax=ax, r=r_star), "force_chains")
    save(res.plot(), "percolation_probability")
    mf = cn.mean_force(ds, seed=0)
    save(mf.plot(), "mean_force")
    save(cn.force_correlation(ds, r_star, seed=0).plot(), "force_correlation")
    save(cn.plot.cluster_orientation(cn.cluster_orientation(ds, [r_star - 0.1, r_star], seed=0)), "orientation")
    save(cn.max_linearity_path(ds).plot(), "max_linearity_path")


if __name__ == "__main__":
    main()
