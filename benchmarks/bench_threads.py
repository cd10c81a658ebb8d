"""Seeds of one configuration in parallel: threads, numba prange and Dask (the "Scale" issue, part 3).

For 2-D RGGs with normal forces (``bench_scale.py``'s: density 0.6363, mean
degree 6, exponential fn) of 12,500 and 50,000 points, 101 r, 10 % random
seeds, in this process:

* ``accumulate``: ``net.accumulate`` of the random seeds with
  ``n_threads=1`` (the baseline) against ``n_threads=2`` (seed blocks on a
  Python thread pool, the kernel releasing the GIL);
* ``prange``: the alternative, one kernel call per block of 2048 seeds
  whose seeds are cut into 8 chunks run by ``numba.prange`` (a parallel
  wrapper around the same compiled ``cluster_levels``; everything else
  serial), 2 numba threads;
* ``Dask``: ``net.accumulate(..., client=)`` on a
  2-worker LocalCluster of one thread each, in-process workers or worker
  processes (cluster start-up not timed, the Sweep's scatter timed);
* ``percolation``: ``percolation(snap)`` with its defaults, ``n_threads=1``
  against ``2`` (network build, r*, the sweep);
* ``spin``: before and after each pair, the speed-up two threads of a compute-only
  numba loop get over one, i.e. the parallelism the shared machine gives
  right now (2.0 on two idle cores): the ceiling of every speed-up;
* ``CPU vs serial``: the CPU time (all threads) over the serial run's,
  the work a variant adds whatever the load;
* ``kernel share``: the fraction of the serial ``accumulate`` time spent
  inside ``cluster_levels`` (the part prange can run in parallel; threads
  also overlap the NumPy work between kernel calls and the fold).

Each variant runs ``--repeat`` times as a pair with its serial baseline
(``n_threads=1``), back to back; before each pair the script waits (up to
``--max-wait`` s) until the spin ratio reaches ``--quiet``, and the table
shows, per variant, the pair with the most spare parallelism (the lower of
the spin ratios before and after it) and the speed-ups of every pair. Every
parallel result is checked to be bit-identical to the serial one
(``identical`` column). The machine is shared: compare within one pair.

Usage::

    python benchmarks/bench_threads.py [--sizes 12500 50000] [--repeat 2] [--max-wait 60] [--no-dask] [--json out.json]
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


def spin_ratio(n: int = 100_000_000) -> float:
    """The parallelism the machine gives this process right now: the speed-up of two threads
    running a compute-only, GIL-free numba loop over one thread running both (2.0 on two idle
    cores; about 1.0 when other jobs take the second core). The ceiling of every variant."""
    from concurrent.futures import ThreadPoolExecutor

    import numba as nb

    @nb.njit(nogil=True, cache=False)
    def spin(m):
        s = 0.0
        for i in range(m):
            s += np.sqrt(i * 1.0)
        return s

    spin(10)
    t = time.perf_counter()
    spin(n)
    spin(n)
    serial = time.perf_counter() - t
    t = time.perf_counter()
    with ThreadPoolExecutor(2) as ex:
        list(ex.map(spin, [n, n]))
    return serial / (time.perf_counter() - t)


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
        hubg,
        hubid,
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
        o_hub,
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
                hubg,
                hubid,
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
                o_hub[a:b],
                cmax2[c],
                pmax2[c],
            )

    def run_kernel(sw, seed_q, union):
        S, K, dim = seed_q.size, sw.lg.n_levels, sw.dim
        out = _sweep.empty_sums(S, K, dim)
        if S:
            bounds = np.linspace(0, S, min(n_chunks, S) + 1).astype(np.int64)
            nc = bounds.size - 1
            cmax2 = np.zeros((nc, union.contact.size), np.int32)
            pmax2 = np.zeros((nc, union.particle.size), np.int32)
            par(
                *_sweep.kernel_inputs(sw, seed_q),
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


def one_size(n: int, repeat: int, use_dask: bool, quiet: float, max_wait: float) -> dict:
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

    variants = {"accumulate 2 threads": lambda: net.accumulate(R, seeds, n_threads=2)}

    def prange_acc():
        with patched(_sweep, "run_kernel", prange_run):
            return net.accumulate(R, seeds)

    variants["accumulate prange (2)"] = prange_acc
    stack = contextlib.ExitStack()
    if use_dask:
        for procs in (False, True):
            key = f"accumulate Dask 2 workers ({'processes' if procs else 'in-process'})"
            c = stack.enter_context(dask_client(procs))
            variants[key] = lambda c=c: net.accumulate(R, seeds, client=c)
            net.accumulate(R, seeds[:50], client=c)  # workers load the kernels
    pbase = percolation(snap, progress=False)
    jobs = [
        (name, lambda: net.accumulate(R, seeds), f, lambda v: identical(v, base))
        for name, f in variants.items()
    ]
    jobs.append(
        (
            "percolation() 2 threads",
            lambda: percolation(snap, progress=False),
            lambda: percolation(snap, progress=False, n_threads=2),
            lambda v: same_frames(v, pbase),
        )
    )
    out["pairs"] = {name: [] for name, *_ in jobs}
    with stack:
        for _ in range(repeat):
            for name, f_base, f_var, check in jobs:
                s0 = wait_quiet(quiet, max_wait)
                _, b_wall, b_cpu = timed(f_base)
                val, v_wall, v_cpu = timed(f_var)
                s1 = spin_ratio()
                out["pairs"][name].append(
                    {
                        "base_wall": b_wall,
                        "base_cpu": b_cpu,
                        "wall": v_wall,
                        "cpu": v_cpu,
                        "spin": (s0, s1),
                        "identical": bool(check(val)),
                    }
                )
    out["load"] = os.getloadavg()
    return out


def wait_quiet(threshold: float, max_wait: float) -> float:
    """:func:`spin_ratio`, waiting (up to ``max_wait`` s) until it reaches ``threshold``."""
    t0 = time.perf_counter()
    while True:
        s = spin_ratio()
        if s >= threshold or time.perf_counter() - t0 >= max_wait:
            return s
        time.sleep(10)


def report(results: list[dict]) -> None:
    import platform

    print(
        f"machine: {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), "
        f"load average at the end {os.getloadavg()[0]:.1f}"
    )
    print(
        "Each row: the pair (serial baseline, then the variant, back to back) run with the most spare "
        "parallelism (the lower spin ratio before / after it); CPU is this process's, all threads."
    )
    print(
        "| points | seeds | variant | serial wall s | variant wall s | speed-up | CPU vs serial "
        "| spin before / after | identical | speed-ups of every pair |"
    )
    print("|---:|---:|---|---:|---:|---:|---:|---|---|---|")
    for res in results:
        for name, pairs in res["pairs"].items():
            best = max(pairs, key=lambda p: min(p["spin"]))
            every = ", ".join(
                f"{p['base_wall'] / p['wall']:.2f} ({min(p['spin']):.1f})" for p in pairs
            )
            print(
                f"| {res['n']:,} | {res['seeds']:,} | {name} | {best['base_wall']:.2f} "
                f"| {best['wall']:.2f} | {best['base_wall'] / best['wall']:.2f}x "
                f"| {best['cpu'] / best['base_cpu']:.2f} "
                f"| {best['spin'][0]:.2f} / {best['spin'][1]:.2f} "
                f"| {'yes' if all(p['identical'] for p in pairs) else 'NO'} | {every} |"
            )
    for res in results:
        print(
            f"{res['n']:,} points, {res['contacts']:,} contacts: {100 * res['kernel_share']:.0f} % of the "
            "serial accumulate's wall time is inside cluster_levels"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="*", default=[12_500, 50_000])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument(
        "--quiet",
        type=float,
        default=1.7,
        help="before each pair, wait until two threads of a compute-only loop run this many "
        "times as fast as one (the machine is shared) ...",
    )
    ap.add_argument("--max-wait", type=float, default=120.0, help="... for at most this many s")
    ap.add_argument("--json", help="also write the measurements here")
    args = ap.parse_args()
    results = []
    for n in args.sizes:
        results.append(one_size(n, args.repeat, not args.no_dask, args.quiet, args.max_wait))
        print(f"  done {n} points", file=sys.stderr, flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    report(results)


if __name__ == "__main__":
    main()
