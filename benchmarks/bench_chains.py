"""Cost of force_chains, shuffle_forces and chain_overlap on a large random network.

A 2-D random geometric graph (``contactnet._rgg.rgg``, density 0.6363, mean
degree 6, periodic) with normal forces drawn from an exponential law (an RGG
has none; the timings do not depend on the values). Best of ``--repeat``.

    python benchmarks/bench_chains.py --L 140 --repeat 3
"""

import argparse
import time

import numpy as np

import contactnet as cn
from contactnet import Snapshot
from contactnet._rgg import rgg


def with_forces(snap: Snapshot, seed: int) -> Snapshot:
    c = snap.contacts.copy()
    c["fn"] = np.random.default_rng(seed).exponential(size=len(c))
    c["ft"] = 0.0
    return Snapshot(snap.particles, c, snap.box, snap.frame, source=snap.source)


def best(f, repeat):
    t, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        t.append(time.perf_counter() - t0)
    return min(t), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--L", type=float, default=140.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--n-null", type=int, default=10)
    a = ap.parse_args()
    snap = with_forces(rgg(a.L, periodic=True, seed=1), 1)
    print(f"{snap.n_particles} particles, {snap.n_contacts} contacts")
    t, fc = best(lambda: cn.force_chains(snap), a.repeat)
    print(f"force_chains: {t:.3f} s, {fc.n_chains} chains")
    t, _ = best(lambda: cn.shuffle_forces(snap, seed=0), a.repeat)
    print(f"shuffle_forces: {t:.3f} s")
    t, ov = best(lambda: cn.chain_overlap(snap, 0.6, n_null=a.n_null), 1)
    print(f"chain_overlap (n_null={a.n_null}): {t:.3f} s, fraction {ov.fraction:.3f}")


if __name__ == "__main__":
    main()
