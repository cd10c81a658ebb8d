"""Compute the numbers of docs/reproducing.md: the paper's results beside contactnet's.

Sections (``--section NAME``, repeatable; default all):

* ``rgg``          r_c, nu, phi of random geometric graphs (Supplement 4, Fig. S4)
* ``dem-fss``      r_c, nu of built-in 2-D isotropic compressions (Fig. 2a), finite-size scaling
* ``mean-force``   F̄n(r) with random and strong seeds, r_c from its peak (Fig. 3b), bundled data
* ``correlation``  C_F(l) below, at and above r_c, power-law exponent b (Fig. 3a)
* ``point-force``  P(ΔFn, r) for a point force on a bed, P(½F_L, r_c) / P(½F_L, 0) (Fig. 3c)
* ``orientation``  P_cl(θ, r): isotropic / uniaxial compression (Fig. 4a,b)
* ``force-paths``  r_m(F) and P_F(F), the critical force F*_n (Fig. S2.2)

Every section prints a few lines and writes ``<out>/<section>.json``; with
``--figures DIR`` it also saves a PNG per section there.

Run::

    python examples/reproduce_paper.py --quick                 # ~20 min (busy 2-core machine)
    python examples/reproduce_paper.py --quick --section rgg   # one section
    python examples/reproduce_paper.py                         # hours: larger ensembles

The DEM packings are written to ``<out>/packings`` as they are made and a
rerun reuses them.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import contactnet as cn
from contactnet.dem import isotropic_compression, point_force

ISO = dict(dim=2, stress=2.45, ramp_time=40.0, max_time=200.0, ke_threshold=1e-12, settle_drag=2.0)
SECTIONS = [
    "rgg",
    "dem-fss",
    "mean-force",
    "correlation",
    "point-force",
    "orientation",
    "force-paths",
]


def _packing(out: Path, name: str, make):
    """A Dataset from ``out/packings/name`` or, made by ``make()``, written there."""
    path = out / "packings" / name
    if not path.exists():
        ds = make()
        path.parent.mkdir(parents=True, exist_ok=True)
        cn.Dataset(list(ds), provenance=ds.provenance).to_parquet(path)
    return cn.open(path)


def _iso(out, n, seed):
    return _packing(
        out,
        f"iso2d-n{n}-s{seed}",
        lambda: _last(isotropic_compression(n, seed=seed, progress=False, **ISO)),
    )


def _last(ds):
    return cn.Dataset([ds[len(ds) - 1]], provenance=ds.provenance)


def _ci(res, q):
    lo, hi = res.ci(q)
    return [float(res[q]), float(lo), float(hi)]


def section_rgg(args):
    sizes = [10, 20, 40, 80]
    if args.quick:
        configs, stats = dict(zip(sizes, (400, 200, 100, 40))), dict(zip(sizes, (100, 50, 20, 6)))
    else:
        configs, stats = (
            dict(zip(sizes, (10000, 6000, 3000, 1200))),
            dict(zip(sizes, (1500, 800, 400, 150))),
        )
    r = np.round(np.arange(0.60, 0.70 + 1e-9, 0.0025), 6)
    ens = cn.rgg_ensemble(
        sizes, configs, n_stats=stats, r=r, seed=0, n_jobs=args.n_jobs, progress=False
    )
    res = cn.finite_size_scaling(ens.to_frame(), n_boot=args.boot, seed=0, progress=False)
    out = {
        "configs": configs,
        "r_c": _ci(res, "r_c"),
        "nu": _ci(res, "nu"),
        "phi": _ci(res, "phi"),
        "paper": {"r_c": "0.646 ± 0.0009", "nu": "0.98 ± 0.034", "phi": "1.42 ± 0.037"},
    }
    if args.figures:
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
        res.plot("P", ax=axes[0])
        res.plot("collapse", ax=axes[1])
        fig.tight_layout()
        fig.savefig(Path(args.figures) / "repro_rgg_fss.png", dpi=110)
        plt.close(fig)
    return out


def dem_sizes(args):
    return (
        {100: 6, 200: 6, 400: 4} if args.quick else {150: 16, 300: 16, 1000: 12, 2000: 8, 4000: 6}
    )


def section_dem_fss(args):
    results, rows = {}, []
    for n, m in dem_sizes(args).items():
        dss = [_iso(args.out_path, n, 100 + k) for k in range(m)]
        snaps = [d[0] for d in dss]
        res = cn.percolation(snaps, seeds="walls", progress=False)
        L = float(np.mean([math.sqrt(float(np.prod(d.provenance["spans"]))) for d in dss]))
        phi = np.array([d.provenance["packing_fraction"] for d in dss])
        results[L] = res
        rows.append(
            {
                "N": n,
                "L": round(L, 1),
                "configs": m,
                "area_fraction": round(float(phi.mean()), 4),
                "median_r_star": round(float(np.median(res.thresholds)), 3),
                "static": int(sum(bool(d.provenance["static"]) for d in dss)),
            }
        )
    fss = cn.finite_size_scaling(results, n_boot=args.boot, seed=0, progress=False)
    fixed = cn.finite_size_scaling(results, nu=4.0 / 3.0, n_boot=args.boot, seed=0, progress=False)
    out = {
        "sizes": rows,
        "r_c": _ci(fss, "r_c"),
        "nu": _ci(fss, "nu"),
        "r_c_at_nu_4/3": _ci(fixed, "r_c"),
        "paper": {"r_c": 0.609, "nu": "1.15 ± 0.35", "area_fraction": 0.8132},
    }
    if args.figures:
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
        fss.plot("P", ax=axes[0])
        fss.plot("r_eff", ax=axes[1])
        fig.tight_layout()
        fig.savefig(Path(args.figures) / "repro_dem_fss.png", dpi=110)
        plt.close(fig)
    return out


def _iso_ensemble(args):
    """The frames the force sections use: the bundled 2-D isotropic sample (also without --quick)."""
    ds = cn.datasets.load("dem-isotropic-2d")
    return ds, "dem-isotropic-2d (8 x 300 grains)"


def section_mean_force(args):
    out = {}
    for name in ("dem-isotropic-2d", "lammps-compress-2d"):
        ds = cn.datasets.load(name)
        mf = cn.mean_force(ds, seed=0, progress=False)
        st = cn.mean_force(ds, seeds="strong", seed=0, progress=False)
        out[name] = {
            "r_c": float(mf.r_c),
            "r_c_interval": [float(v) for v in mf.r_c_interval],
            "peak": mf.peak,
            "reason": mf.r_c_reason,
            "strong_r_c": float(st.r_c),
        }
    return out


def section_correlation(args):
    ds, label = _iso_ensemble(args)
    rc = 0.609
    cf = cn.force_correlation(ds, r=[0.3, rc, 0.8], seed=0, progress=False)
    fits = cf.fits.to_frame() if hasattr(cf.fits, "to_frame") else cf.fits
    out = {
        "data": label,
        "r": [0.3, rc, 0.8],
        "fits": json.loads(fits.to_json(orient="records")),
        "paper": "power law a l^b at r_c, a = 0.11, b = -0.65; exponential away from r_c",
    }
    if args.figures:
        fig, ax = plt.subplots(figsize=(4.8, 3.8))
        cf.plot(ax=ax)
        fig.tight_layout()
        fig.savefig(Path(args.figures) / "repro_cf.png", dpi=110)
        plt.close(fig)
    return out


def _density_at(frame, r, x):
    d = frame[np.isclose(frame["r"], r)] if np.isfinite(r) else frame[frame["r"].isna()]
    lo, hi = d["x_lo"].to_numpy(), d["x_hi"].to_numpy()
    k = np.flatnonzero((lo <= x) & (x < hi))
    if not len(k):
        return [float("nan"), 0, 0]
    return [
        float(d["P"].to_numpy()[k[0]]),
        int(d["count"].to_numpy()[k[0]]),
        int(d["n"].to_numpy()[k[0]]),
    ]


PF = dict(
    width=20.0,
    pour_fraction=0.3,
    pour_height=8.0,
    gap=4.0,
    max_time=60.0,
    ke_threshold=1e-12,
    settle_drag=2.0,
    load_time=30.0,
)  # the parameters of the bundled dem-point-force-2d


def section_point_force(args):
    m = 6 if args.quick else 40
    sample = cn.datasets.load("dem-point-force-2d")  # seed 0, 300 grains
    befores, afters = [sample[0]], [sample[1]]
    for k in range(1, m):
        ds = _packing(
            args.out_path,
            f"pf-n300-s{k}",
            lambda k=k: point_force(300, seed=k, progress=False, **PF),
        )
        befores.append(ds[0])
        afters.append(ds[1])
    rs = [0.0, 0.3, 0.5, 0.66, 0.8, 0.9]
    bins = np.linspace(0.0, 1.0, 11)  # in units of F_L; the bin [0.5, 0.6) is "P(F_L/2)"
    out = {
        "configs": m,
        "data": "dem-point-force-2d + point_force(300, seed=1..) with its parameters",
        "r": rs,
    }
    for label, seeds in {"subnetwork": None, "random-seed clusters": "random"}.items():
        fr = cn.force_response(
            befores, afters, r=rs, bins=bins, scale=1.0, seeds=seeds, seed=0, progress=False
        )
        f = fr.to_frame()
        p_half = {r: _density_at(f, r, 0.5) for r in rs}
        out[label] = {
            "P_half_FL [P, count, n]": p_half,
            "ratio_rc_over_0": p_half[0.66][0] / p_half[0.0][0]
            if p_half[0.0][0] > 0
            else float("inf"),
            "mean_dfn_by_r": {
                r: float(
                    f[np.isclose(f["r"], r)].eval("x * count").sum()
                    / max(f[np.isclose(f["r"], r)]["count"].sum(), 1)
                )
                for r in rs
            },
        }
        out[label]["n_at_least_0.4_FL"] = {
            r: int(f[np.isclose(f["r"], r) & (f["x_lo"] >= 0.4 - 1e-9)]["count"].sum()) for r in rs
        }
        if args.figures and seeds is None:
            fig, ax = plt.subplots(figsize=(4.8, 3.8))
            fr.plot(ax=ax)
            ax.set_yscale("log")
            fig.tight_layout()
            fig.savefig(Path(args.figures) / "repro_point_force.png", dpi=110)
            plt.close(fig)
    out["paper"] = (
        "P(F_L/2, r_c) more than 100 x P(F_L/2, 0), r_c = 0.66 (2000 configurations, 2W = 100, H = 50)"
    )
    return out


def _anisotropy(frame, kind, r=None):
    d = frame[(frame["kind"] == kind) & (frame["angle"] == "theta")]
    if r is not None:
        d = d[np.isclose(d["r"], r)]
    th = 0.5 * (d["lo"].to_numpy() + d["hi"].to_numpy())
    w = d["count"].to_numpy(dtype=float)
    # second-moment order parameter <cos 2θ>, <sin 2θ> of undirected directions: 0 isotropic, 1 aligned
    c, s = (w * np.cos(2 * th)).sum() / w.sum(), (w * np.sin(2 * th)).sum() / w.sum()
    return {
        "order": float(np.hypot(c, s)),
        "direction_deg": float(np.degrees(0.5 * np.arctan2(s, c)) % 180),
        "P_max_over_iso": float((d["P"] / d["P_iso"]).max()),
    }


def section_orientation(args):
    out = {}
    for name, rc in (
        ("dem-isotropic-2d", 0.609),
        ("dem-uniaxial-2d", 0.63),
        ("dem-shear-2d", 0.62),
    ):
        ds = cn.datasets.load(name)
        o = cn.cluster_orientation(ds, r=[0.3, rc], seed=0, progress=False)
        f = o.to_frame()
        out[name] = {
            "contacts": _anisotropy(f, "contacts"),
            "r=0.3": _anisotropy(f, "cluster", 0.3),
            f"r={rc}": _anisotropy(f, "cluster", rc),
            "frames": len(ds),
        }
        if args.figures:
            fig, ax = plt.subplots(figsize=(4.8, 4.8), subplot_kw={"projection": "polar"})
            o.plot(ax=ax)
            fig.tight_layout()
            fig.savefig(Path(args.figures) / f"repro_orientation_{name}.png", dpi=110)
            plt.close(fig)
    out["paper"] = (
        "isotropic compression: isotropic at every r; uniaxial / shear: sharp peaks along the major principal stress at r_c, nearly isotropic below"
    )
    return out


def section_force_paths(args):
    ds, label = _iso_ensemble(args)
    mp = cn.max_linearity_path(
        ds, fn_thresholds=np.round(np.arange(0.0, 3.0001, 0.01), 3), progress=False
    )
    star = mp.frame_thresholds["F_star_rel"].to_numpy(dtype=float)
    f = mp.to_frame()
    pf = mp.per_frame.dropna(subset=["r_m"]).sort_values("F_rel")
    at_star = pf.groupby("frame").tail(
        1
    )  # r_m at the largest threshold of the grid below each frame's F*
    out = {
        "data": label,
        "F_star_rel": sorted(round(float(v), 3) for v in star),
        "F_star_rel_median": float(np.median(star)),
        "F_at_PF_half": float(f.loc[f["P_F"] <= 0.5, "F_rel"].iloc[0]),
        "r_m_at_0": float(f["r_m"].iloc[0]),
        "r_m_at_1.0": float(f.loc[np.isclose(f["F_rel"], 1.0), "r_m"].iloc[0]),
        "r_m_at_F_star": sorted(round(float(v), 3) for v in at_star["r_m"]),
        "r_m_at_F_star_median": float(np.median(at_star["r_m"])),
        "paper": "F*_n in 1.2-1.5 <Fn>, where r_m < 0.1; r_m decreases monotonically",
    }
    if args.figures:
        fig, ax = plt.subplots(figsize=(4.8, 3.8))
        mp.plot(ax=ax)
        fig.tight_layout()
        fig.savefig(Path(args.figures) / "repro_force_paths.png", dpi=110)
        plt.close(fig)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="small ensembles (the sizes docs/reproducing.md quotes)",
    )
    ap.add_argument("--section", action="append", choices=SECTIONS, help="run only these sections")
    ap.add_argument(
        "--out", default="reproduce-out", help="directory of the JSON results and packings"
    )
    ap.add_argument("--figures", default=None, help="directory for PNG figures")
    ap.add_argument("--n-jobs", type=int, default=1)
    ap.add_argument(
        "--boot", type=int, default=200, help="bootstrap replicates of the scaling fits"
    )
    args = ap.parse_args()
    args.out_path = Path(args.out)
    args.out_path.mkdir(parents=True, exist_ok=True)
    if args.figures:
        Path(args.figures).mkdir(parents=True, exist_ok=True)
    for name in args.section or SECTIONS:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res = globals()["section_" + name.replace("-", "_")](args)
        res["seconds"] = round(time.perf_counter() - t0, 1)
        res["quick"] = bool(args.quick)
        (args.out_path / f"{name}.json").write_text(json.dumps(res, indent=1, default=str))
        print(f"== {name} ({res['seconds']} s)")
        print(json.dumps(res, indent=1, default=str))


if __name__ == "__main__":
    main()
