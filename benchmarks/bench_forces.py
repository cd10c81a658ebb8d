"""Benchmark the force analyses: C_F pair sums and r_m(F) over 50 thresholds.

Configuration: a 2-D random geometric graph of ~12,500 points (the paper's
density 0.6363 and mean degree 6, ``contactnet._rgg.rgg``), with normal
forces drawn from an exponential law (an RGG has none; the timings do not
depend on the force values). Two boxes:

* periodic in x and y, for C_F (minimum image through the tree's boxsize);
* periodic in x with boundary layers on the y faces as walls, for r_m(F) and
  P_F (spanning needs two walls).

C_F: ``weighted_pair_sums`` (default bins of ``force_correlation``) on the contact points of the subnetwork at
linearity r (three dual-tree traversals: pair counts, Σ F'F', Σ (F'F')²),
against the brute-force pair loop (a pure-Python double loop over pairs with
the minimum image, and a NumPy loop over rows, O(M²) work) timed on a random
subset of the subnetwork and extrapolated by (M / m)² — labelled as such; and
an O(M²) numba pair loop over the whole subnetwork (measured, benchmark only)
to show what a compiled kernel would give when the bins reach L/2.

r_m(F): ``max_linearity_path`` with 50 thresholds F / <fn> in [0, 2.45]; the
network is rebuilt per threshold only up to the frame's spanning force F*.

Run: ``python benchmarks/bench_forces.py [--L 81] [--subset 1500] [--repeat 3]``.
Timings on a shared machine are noisy; the best of ``--repeat`` runs is shown.
"""

from __future__ import annotations

import argparse
import time
from bisect import bisect_left

import numpy as np

from contactnet import Snapshot
from contactnet._rgg import rgg
from contactnet.analysis._forces import _default_edges, weighted_pair_sums
from contactnet.analysis._paths import force_percolation, max_linearity_path
from contactnet.graph import LinearityNetwork


def with_forces(snap: Snapshot, seed: int) -> Snapshot:
    c = snap.contacts.copy()
    c["fn"] = np.random.default_rng(seed).exponential(size=len(c))
    return Snapshot(snap.particles, c, snap.box, snap.frame, source=snap.source)


def best(f, repeat):
    t = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t.append(time.perf_counter() - t0)
    return min(t), out


def brute_python(x, w, edges, L, per):
    nb = len(edges) - 1
    s = [0.0] * nb
    n = [0] * nb
    xs = x.tolist()
    ws = w.tolist()
    e = edges.tolist()
    m = len(xs)
    for i in range(m):
        xi, yi = xs[i]
        for j in range(i + 1, m):
            dx = xs[j][0] - xi
            dy = xs[j][1] - yi
            if per[0]:
                dx -= L[0] * round(dx / L[0])
            if per[1]:
                dy -= L[1] * round(dy / L[1])
            d = (dx * dx + dy * dy) ** 0.5
            if e[0] < d <= e[-1]:
                k = bisect_left(e, d) - 1  # bins are (e[k], e[k+1]]
                n[k] += 1
                s[k] += ws[i] * ws[j]
    return np.array(n), np.array(s)


def brute_numpy(x, w, edges, box):
    nb = len(edges) - 1
    n = np.zeros(nb)
    s = np.zeros(nb)
    for i in range(len(x) - 1):
        d = np.linalg.norm(box.minimum_image(x[i + 1 :] - x[i]), axis=1)
        k = np.searchsorted(edges, d, side="left") - 1
        ok = (k >= 0) & (k < nb)
        n += np.bincount(k[ok], minlength=nb)
        s += np.bincount(k[ok], weights=w[i] * w[i + 1 :][ok], minlength=nb)
    return n, s


def numba_pairs():
    """An O(M^2) compiled pair loop (benchmark only: is the tree worth it at l_max = L/2?)."""
    import numba

    @numba.njit(cache=False, fastmath=False)
    def kernel(x, w, edges, L, per):
        m = x.shape[0]
        nb = edges.size - 1
        n = np.zeros(nb)
        s1 = np.zeros(nb)
        s2 = np.zeros(nb)
        lo, hi = edges[0], edges[-1]
        for i in range(m - 1):
            for j in range(i + 1, m):
                dx = x[j, 0] - x[i, 0]
                dy = x[j, 1] - x[i, 1]
                if per[0]:
                    dx -= L[0] * np.rint(dx / L[0])
                if per[1]:
                    dy -= L[1] * np.rint(dy / L[1])
                d = np.sqrt(dx * dx + dy * dy)
                if d > lo and d <= hi:
                    k = np.searchsorted(edges, d) - 1
                    p = w[i] * w[j]
                    n[k] += 1
                    s1[k] += p
                    s2[k] += p * p
        return n, s1, s2

    return kernel


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--L", type=float, default=81.0, help="box side in units of the connection distance"
    )
    ap.add_argument("--r", type=float, default=0.65, help="linearity of the C_F subnetwork")
    ap.add_argument("--subset", type=int, default=1500, help="contacts in the brute-force subset")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()

    per = with_forces(rgg(a.L, periodic=True, seed=1), 1)
    net = LinearityNetwork(per)
    rows = net.subnetwork_contacts(a.r)
    pts = per.contact_points()[rows]
    fn = per.contacts["fn"].to_numpy()
    w = fn[rows] - fn.mean()
    edges = _default_edges(
        per, None
    )  # force_correlation's default: 0, then 20 log-spaced edges to L/2
    lin = np.linspace(0, 0.5 * per.box.lengths.min(), 31)
    M = rows.size
    t_tree, res = best(lambda: weighted_pair_sums(pts, w, edges, per.box), a.repeat)
    t_tree2, _ = best(lambda: weighted_pair_sums(pts, w, edges, per.box, errors=False), a.repeat)
    t_lin, _ = best(lambda: weighted_pair_sums(pts, w, lin, per.box), 1)

    rng = np.random.default_rng(0)
    sub = rng.choice(M, size=min(a.subset, M), replace=False)
    m = sub.size
    t_py, (n_py, s_py) = best(
        lambda: brute_python(pts[sub], w[sub], edges, per.box.lengths, per.box.periodic), 1
    )
    t_np, (n_np, s_np) = best(lambda: brute_numpy(pts[sub], w[sub], edges, per.box), 1)
    n_t, s_t, _ = weighted_pair_sums(pts[sub], w[sub], edges, per.box)
    assert np.array_equal(n_t, n_np) and np.allclose(s_t, s_np), "tree and brute force disagree"
    assert np.array_equal(n_t, n_py) and np.allclose(s_t, s_py), "tree and python loop disagree"
    scale = (M / m) ** 2
    kern = numba_pairs()
    kern(pts[sub], w[sub], edges, per.box.lengths, per.box.periodic)  # compile
    t_nb, (n_nb, s_nb, _) = best(lambda: kern(pts, w, edges, per.box.lengths, per.box.periodic), 1)
    n_full, s_full, _ = res
    assert np.array_equal(n_nb, n_full) and np.allclose(s_nb, s_full), (
        "tree and numba kernel disagree"
    )

    walled = with_forces(rgg(a.L, periodic=(True, False), seed=2), 2)
    thr = np.arange(50) * 0.05
    t_rm, rm = best(lambda: max_linearity_path(walled, thr, axis="y"), 1)
    t_pf, _ = best(lambda: force_percolation(walled, thr, axis="y"), a.repeat)
    t_net, _ = best(
        lambda: LinearityNetwork(walled, keep_nonpositive=True).threshold("y"), a.repeat
    )
    built = int(rm.per_frame["spans"].sum())

    print(
        f"C_F configuration: {per.n_particles} points, {per.n_contacts} contacts, periodic RGG; "
        f"subnetwork r = {a.r}: M = {M} contacts; default bins (first bin from 0, then 20 log-spaced edges to L/2)"
    )
    print(
        f"r_m configuration: {walled.n_particles} points, {walled.n_contacts} contacts, x periodic, y walls; "
        f"F* = {rm.frame_thresholds['F_star_rel'].iloc[0]:.3f} <fn>\n"
    )
    print("| task | method | time (s) | note |")
    print("|---|---|---:|---|")
    print(
        f"| C_F, M = {M} | cKDTree weighted count_neighbors, 3 traversals (with C_err) | {t_tree:.2f} | measured, best of {a.repeat} |"
    )
    print(
        f"| C_F, M = {M} | cKDTree, 2 traversals (errors=False) | {t_tree2:.2f} | measured, best of {a.repeat} |"
    )
    print(
        f"| C_F, M = {M}, 30 linear bins to L/2 | cKDTree, 3 traversals | {t_lin:.2f} | measured, 1 run |"
    )
    print(f"| C_F, m = {m} subset | pure-Python pair loop | {t_py:.2f} | measured |")
    print(
        f"| C_F, M = {M} | pure-Python pair loop | {t_py * scale:.0f} | extrapolated x (M/m)^2 = {scale:.0f} |"
    )
    print(f"| C_F, m = {m} subset | NumPy row loop (O(M^2)) | {t_np:.2f} | measured |")
    print(
        f"| C_F, M = {M} | NumPy row loop (O(M^2)) | {t_np * scale:.1f} | extrapolated x (M/m)^2 |"
    )
    print(
        f"| C_F, M = {M} | numba O(M^2) pair loop (benchmark only, not in the library) | {t_nb:.2f} | measured, 1 run, after compiling |"
    )
    print(
        f"| r_m(F), 50 thresholds | max_linearity_path | {t_rm:.2f} | {built} networks built (F <= F*), 1 run |"
    )
    print(
        f"| one threshold | LinearityNetwork build + widest path | {t_net:.3f} | best of {a.repeat} |"
    )
    print(
        f"| P_F(F), 50 thresholds | force_percolation (maximum spanning tree) | {t_pf:.3f} | best of {a.repeat} |"
    )
    rmv = rm.to_frame()
    print(
        "\nr_m(F) (first rows): "
        + ", ".join(f"{f:.2f}:{v:.3f}" for f, v in zip(rmv.F_rel[:8], rmv.r_m[:8], strict=True))
    )


if __name__ == "__main__":
    main()
