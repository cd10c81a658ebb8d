"""docs/img/mean_force_averages.png: the three averages of F̄n(r) side by side, with the null band.

Run from the repository root: ``python docs/make_mean_force_figure.py``.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import contactnet as cn

ds = cn.datasets.load("dem-isotropic-2d")
fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True, layout="constrained")
for ax, average in zip(axes, ("cluster", "pooled", "union"), strict=True):
    mf = cn.mean_force(ds, average=average, seed=0, null=20, n_boot=100, progress=False)
    t = mf.to_frame()
    ax.fill_between(t.r, t.null_lo, t.null_hi, color="0.85", label="shuffled forces, 95 %")
    ax.plot(t.r, t.fn_mean_scaled, "s-", ms=3, label="random seeds")
    ax.plot(
        t.r, t.fn_mean_strong_scaled, "o-", ms=3, label=r"seeds with $F_n \geq \langle F_n\rangle$"
    )
    if mf.r_c == mf.r_c:
        ax.axvline(mf.r_c, color="k", ls="--", lw=0.8, label=f"$r_c$ = {mf.r_c:.3f}")
    ax.set_title(f'average="{average}"', fontsize=10)
    ax.set_xlabel("linearity r")
axes[0].set_ylabel(r"$\bar F_n / \langle F_n \rangle$")
axes[0].legend(fontsize=7, loc="upper left")
fig.savefig(Path(__file__).parent / "img" / "mean_force_averages.png", dpi=120)
