"""Seeds of one configuration in parallel: threads, numba prange and Dask (the "Scale" issue, part 3).

For 2-D RGGs with normal forces (``bench_scale.py``'s: density 0.6363, mean
degree 6, exponential fn) of 12,500 and 50,000 points, 101 r, 10 % random
seeds, in this process:

* ``accumulate``: ``net.accumulate`` of the random seeds with
  ``n_threads=1`` (the baseline) and ``n_threads=2`` (seed blocks on a
  Python thread pool, the kernel releasing the GIL);
* ``prange``: the alternative, one kernel call per block of 2048 seeds
  whose seeds are cut into 8 chunks run by ``numba.prange`` (a parallel
  wrapper around the same compiled ``cluster_levels``; everything else
  serial), 2 numba threads;
* ``dask-thr`` / ``dask-proc``: ``net.accumulate(..., client=)`` on a
  2-worker LocalCluster of one thread each, in-process workers or worker
  processes (cluster start-up not timed, the Sweep's scatter timed);
* ``percolation``: ``percolation(snap)`` with its defaults and
  ``n_threads=1`` / ``2`` (graph build, r*, the sweep);
* ``kernel share``: the fraction of the serial ``accumulate`` time spent
  inside ``cluster_levels`` (the part prange can run in parallel; threads
  also overlap the NumPy work between kernel calls and the fold).

Each variant runs ``--repeat`` times, interleaved with the baseline, and
the table gives the best wall time and its ratio to the best baseline of
the same run. Every parallel result is checked to be bit-identical to the
serial one (``identical`` column). The machine is shared: compare within one
run. Usage::

    python benchmarks/bench_threads.py [--sizes 12500 50000] [--repeat 2] [--no-dask] [--json out.json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_scale import rgg

R = np.linspace(0, 1, 101)


def identical(a, b) -> bool:
    for name in type(a).__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        same = (
            np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
            if isinstance(x, np.ndarray)
            else x == y
        )
        if not same:
            return False
    return True


def same_frames(a, b) -> bool:
    import pandas as pd

    try:
        pd.testing.assert_frame_equal(a.per_config, b.per_config, check_exact=True)
    except AssertionError:
        return False
    return True


def timed(f):
    t, c = time.perf_counter(), time.process_time()
    val = f()
    return val, time.perf_counter() - t, time.process_time() - c


# ------------------------------------------------ the prange alternative
def prange_kernel(n_chunks: int):
    """``run_kernel`` with the seeds of a call cut into ``n_chunks`` chunks run by ``numba.prange``.

    A wrapper around the unchanged compiled ``cluster_levels`` (its argument
    list as of this benchmark): each chunk writes its rows of the outputs and
    its own union levels, merged by maximum afterwards.
    """
    import numba as nb

    from contactnet.graph import _sweep
    from contactnet.graph._kernels import cluster_levels

    @nb.njit(parallel=True, cache=False)
    def par(
        indptr,
        dst,
        level,
        K,
        seeds,
        head,
        disp,
        pos,
        unwrap,
        fn,
        wallbits,
        n_axes,
        fz,
        glevel,
        rc,
        pr,
        use_giant,
        o_size,
        o_np,
        o_fn,
        o_sx,
        o_sxx,
        o_span,
        o_seedlev,
        o_hit,
        o_hitv,
        o_hitpos,
        cmax2,
        pmax2,
        bounds,
    ):
        for c in nb.prange(bounds.size - 1):
            a, b = bounds[c], bounds[c + 1]
            cluster_levels(
                indptr,
                dst,
                level,
                K,
                seeds[a:b],
                head,
                disp,
                pos,
                unwrap,
                fn,
                wallbits,
                n_axes,
                fz,
                glevel,
                rc,
                pr,
                use_giant,
                o_size[a:b],
                o_np[a:b],
                o_fn[a:b],
                o_sx[a:b],
                o_sxx[a:b],
                o_span[a:b],
                o_seedlev[a:b],
                o_hit[a:b],
                o_hitv[a:b],
                o_hitpos[a:b],
                cmax2[c],
                pmax2[c],
            )

    def run_kernel(sw, seed_q, union):
        S, K, dim = seed_q.size, sw.lg.n_levels, sw.dim
        out = _sweep.SeedSums(
            np.zeros((S, K + 1), np.int64),
            np.zeros((S, K + 1), np.int64),
            np.zeros((S, K + 1)),
            np.zeros((S, K + 1, dim)),
            np.zeros((S, K + 1)),
            np.zeros((S, 2 * dim), np.int32),
            np.zeros(S, np.int32),
            np.zeros(S, np.int32),
            np.zeros(S, np.int64),
            np.zeros((S, dim)),
        )
        if S:
            sh, bg = sw.shared, sw.built
            bounds = np.linspace(0, S, min(n_chunks, S) + 1).astype(np.int64)
            nc = bounds.size - 1
            cmax2 = np.zeros((nc, union.contact.size), np.int32)
            pmax2 = np.zeros((nc, union.particle.size), np.int32)
            par(
                *sw.lg,
                seed_q,
                bg.head,
                bg.disp,
                sw.pos,
                sw.unwrap,
                sw.fn_k,
                sw.wallbits,
                dim,
                sh.fz,
                sh.glevel,
                sh.rc,
                sh.pr,
                sh.used,
                *out,
                cmax2,
                pmax2,
                bounds,
            )
            np.maximum(union.contact, cmax2.max(axis=0), out=union.contact)
            np.maximum(union.particle, pmax2.max(axis=0), out=union.particle)
        return out

    return run_kernel


@contextlib.contextmanager
def patched(module, name, value):
    old = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, old)


def kernel_share(net, seeds) -> float:
    """Fraction of one serial accumulate's wall time inside ``cluster_levels``."""
    from contactnet.graph import _sweep

    real = _sweep.cluster_levels
    spent = [0.0]

    def timing(*args):
        t = time.perf_counter()
        real(*args)
        spent[0] += time.perf_counter() - t

    with patched(_sweep, "cluster_levels", timing):
        _, wall, _ = timed(lambda: net.accumulate(R, seeds))
    return spent[0] / wall


@contextlib.contextmanager
def dask_client(processes: bool):
    import dask.distributed as distributed

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=processes, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client


def one_size(n: int, repeat: int, use_dask: bool) -> dict:
    import numba as nb

    from contactnet import LinearityNetwork, percolation
    from contactnet.graph import _sweep

    warm = rgg(600, 2, 0.6363, 6.0, seed=2)
    wnet = LinearityNetwork(warm)
    percolation(warm, progress=False)
    wnet.accumulate(R, n_threads=2, seed_block=50)
    nb.set_num_threads(2)
    prange_run = prange_kernel(8)
    with patched(_sweep, "run_kernel", prange_run):
        wnet.accumulate(R)  # compile the parallel wrapper outside the timings

    snap = rgg(n, 2, 0.6363, 6.0, seed=1)
    net = LinearityNetwork(snap)
    seeds = net.seed_rows("random", seed=np.random.default_rng(np.random.SeedSequence([0, 0])))
    out: dict = {"n": n, "contacts": int(net.contact_rows.size), "seeds": int(seeds.size)}
    base, _, _ = timed(lambda: net.accumulate(R, seeds))
    out["kernel_share"] = kernel_share(net, seeds)

    variants = {
        "accumulate 1 thread": lambda: net.accumulate(R, seeds),
        "accumulate 2 threads": lambda: net.accumulate(R, seeds, n_threads=2),
    }

    def prange_acc():
        with patched(_sweep, "run_kernel", prange_run):
            return net.accumulate(R, seeds)

    variants["accumulate prange (2)"] = prange_acc
    rows: dict = {k: {"wall": [], "cpu": [], "identical": True} for k in variants}
    clients = {}
    stack = contextlib.ExitStack()
    if use_dask:
        for procs in (False, True):
            key = f"accumulate Dask 2 workers ({'processes' if procs else 'in-process'})"
            clients[key] = stack.enter_context(dask_client(procs))
            c = clients[key]
            variants[key] = lambda c=c: net.accumulate(R, seeds, client=c)
            rows[key] = {"wall": [], "cpu": [], "identical": True}
            net.accumulate(R, seeds[:50], client=c)  # workers load the kernels
    with stack:
        for _ in range(repeat):
            for name, f in variants.items():
                val, wall, cpu = timed(f)
                rows[name]["wall"].append(wall)
                rows[name]["cpu"].append(cpu)
                rows[name]["identical"] &= identical(val, base)
    pbase = percolation(snap, progress=False)
    perc = {"percolation() 1 thread": {}, "percolation() 2 threads": {"n_threads": 2}}
    for name in perc:
        rows[name] = {"wall": [], "cpu": [], "identical": True}
    for _ in range(repeat):
        for name, kw in perc.items():
            val, wall, cpu = timed(lambda kw=kw: percolation(snap, progress=False, **kw))
            rows[name]["wall"].append(wall)
            rows[name]["cpu"].append(cpu)
            rows[name]["identical"] &= same_frames(val, pbase)
    out["rows"] = rows
    out["load"] = os.getloadavg()
    return out


def report(results: list[dict]) -> None:
    import platform

    print(
        f"machine: {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), "
        f"load average at the end {os.getloadavg()[0]:.1f}"
    )
    print(
        "| points | contacts | seeds | variant | best wall s | CPU s (this process, all threads) | vs 1 thread | identical |"
    )
    print("|---:|---:|---:|---|---:|---:|---:|---|")
    for res in results:
        rows = res["rows"]
        for name, row in rows.items():
            family = (
                "percolation() 1 thread"
                if name.startswith("percolation")
                else "accumulate 1 thread"
            )
            best = min(row["wall"])
            base = min(rows[family]["wall"])
            cpu = row["cpu"][int(np.argmin(row["wall"]))]
            print(
                f"| {res['n']:,} | {res['contacts']:,} | {res['seeds']:,} | {name} | {best:.2f} "
                f"| {cpu:.2f} | {base / best:.2f}x | {'yes' if row['identical'] else 'NO'} |"
            )
    for res in results:
        print(
            f"{res['n']:,} points: {100 * res['kernel_share']:.0f} % of the serial accumulate's wall time "
            f"is inside cluster_levels; wall times of every repeat: "
            + "; ".join(
                f"{k}: {', '.join(f'{w:.2f}' for w in r['wall'])}" for k, r in res["rows"].items()
            )
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[12_500, 50_000])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--json", help="also write the measurements here")
    args = ap.parse_args()
    results = []
    for n in args.sizes:
        results.append(one_size(n, args.repeat, not args.no_dask))
        print(f"  done {n} points", file=sys.stderr, flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    report(results)


if __name__ == "__main__":
    main()
