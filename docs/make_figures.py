"""Make the small PNGs the docs use, from the bundled samples: ``python docs/make_figures.py``."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import contactnet as cn

OUT = Path(__file__).resolve().parent / "img"


def save(ax, name):
    with cn.plot.style():  # tight margins
        ax.figure.savefig(OUT / f"{name}.png", dpi=100)
    plt.close(ax.figure)


def main():
    OUT.mkdir(exist_ok=True)
    ds = cn.datasets.load("lammps-compress-2d")
    snap = ds[-1]
    res = cn.percolation(ds, seed=0)
    r_star = float(res.thresholds.mean())
    save(cn.plot.packing(snap, r=r_star), "force_chains")
    save(res.plot(), "percolation_probability")
    mf = cn.mean_force(ds, seed=0)
    save(mf.plot(), "mean_force")
    save(cn.force_correlation(ds, r_star, seed=0).plot(), "force_correlation")
    save(
        cn.plot.cluster_orientation(cn.cluster_orientation(ds, [r_star - 0.1, r_star], seed=0)),
        "orientation",
    )
    save(cn.max_linearity_path(ds).plot(), "max_linearity_path")

    # finite-size scaling of a small RGG ensemble (the full run: examples/rgg_critical_linearity.py)
    ens = cn.rgg_ensemble(
        [10, 20, 40], {10: 400, 20: 200, 40: 100}, n_stats=20, seed=0, progress=False
    )
    fss = cn.finite_size_scaling(ens, n_boot=100)
    ax = cn.plot.scaling(fss, "P")
    ax.legend(loc="lower left")  # the inset takes the upper right
    ax.axvline(fss["r_c"], ls="--", c="k", lw=0.8)
    inset = ax.inset_axes([0.6, 0.5, 0.37, 0.4])
    cn.plot.scaling(fss, "collapse", ax=inset, legend=False)
    inset.tick_params(labelsize=6)
    inset.xaxis.label.set_size(6)
    inset.yaxis.label.set_size(6)
    save(ax, "rgg_percolation")
    save(fss.plot("r_eff"), "rgg_r_eff")

    # a built-in DEM packing
    dem = cn.datasets.load("dem-isotropic-2d")[0]
    save(cn.plot.packing(dem, r=0.61), "dem_packing")


if __name__ == "__main__":
    main()
