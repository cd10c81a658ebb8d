"""Ensembles on Dask from disk (issue 16, part 4): serial vs n_jobs vs a LocalCluster.

Sixteen 2-D random geometric graphs (``cn.rgg(L, seed=k)``, L = 62 R: about
7,300 points and 21,800 contacts each, ~0.5 s of ``cn.percolation`` apiece
on one core) are written to a Parquet dataset on disk first. Then
``cn.percolation`` runs on that dataset's path:

  serial        in this process (the baseline of every ratio);
  n_jobs=2      two local processes, sent (path, frame id) descriptors;
  dask 1/2/4    a LocalCluster of 1, 2, 4 single-threaded worker processes,
                each worker reading its own frames, started as contactnet's CLI
                and docs/dask.md do (without the MALLOC_TRIM_THRESHOLD_ Dask's
                nanny sets), and 2 of them with Dask's default environment;

and two unrelated processes started together, each analysing half of the
frames (no pool, no scheduler: what this machine gives any two-way split),
and, for comparison on 2 workers, the same 16 snapshots held in memory: once
scattered (``client.scatter``, what in-memory data does now) and once inside
the task graph (what every ensemble did before). Every run's result is
checked equal to the serial one.

Bytes are counted on the wire: every TCP write of this process (the client,
and the scheduler, which a LocalCluster runs here) is summed by route:
client -> scheduler (the task graph, and scattered data), scheduler ->
workers (tasks and scattered data forwarded), scheduler -> client (the
gathered results). Cluster start-up and the
workers' first import / kernel load are outside the timed region (a warm-up:
two runs over another dataset on disk of 8 configurations of the benchmark's
size), and so is writing the datasets. Each cluster then analyses the dataset
twice: the first run is its first on these frames, the second is as warm as
the serial baseline's process (which analysed them in earlier rounds); both
are printed.

The machine is shared: timings are noisy, compare ratios within one run.
Usage: python benchmarks/bench_dask.py [--quick] [--repeat N]
"""

from __future__ import annotations

import argparse
import atexit
import functools
import os
import pickle
import resource
import shutil
import tempfile
import time
import warnings

import contactnet as cn

#: How the workers are started: as contactnet's CLI and docs/dask.md do (the nanny's
#: MALLOC_TRIM_THRESHOLD_ removed), or with Dask's default environment (it sets 65536).
TUNED, DEFAULT = "no MALLOC_TRIM_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_=65536 (Dask's default)"
ENV = {TUNED: {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}, DEFAULT: {}}


def _same(snap):
    """A configuration that is a callable holding its snapshot: the previous behaviour,
    where the snapshot travels inside the task graph."""
    return snap


class WireBytes:
    """Sums the bytes of every TCP write of this process (client and scheduler) by route."""

    def __init__(self):
        from distributed.comm.tcp import TCP

        self.TCP, self.orig, self.counts = TCP, TCP.write, {}
        self.scheduler, self.workers = None, set()
        meter = self

        async def write(comm, msg, serializers=None, on_error="message"):
            n = await meter.orig(comm, msg, serializers, on_error)
            meter.add(comm, n)
            return n

        TCP.write = write

    def add(self, comm, n):
        if self.scheduler is None:
            return
        if comm.peer_address == self.scheduler:  # the client's connections
            kind = "client->scheduler"
        elif comm.peer_address in self.workers or comm.name == "Scheduler connection to worker":
            kind = "scheduler->workers"
        else:  # the scheduler's answers to the client (gathered results)
            kind = "scheduler->client"
        self.counts[kind] = self.counts.get(kind, 0) + n

    def reset(self, cluster):
        self.scheduler, self.workers = cluster.scheduler_address, set(cluster.scheduler.workers)
        self.counts = {}

    def close(self):
        self.TCP.write = self.orig


_CHILD = """
import json, sys, time
import contactnet as cn
path, lo, hi = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
cn.percolation(cn.rgg(10, seed=0), progress=False)
part = cn.open(path).take(range(lo, hi))
print("ready", flush=True)
sys.stdin.readline()
t, c = time.perf_counter(), time.process_time()
cn.percolation(part, seed=0, progress=False)
print(json.dumps({"wall": time.perf_counter() - t, "cpu": time.process_time() - c}), flush=True)
"""


def independent_halves(path: str, n: int) -> tuple[float, float]:
    """Wall and CPU time of two unrelated processes, each analysing half of the configurations,
    started together: what this machine gives any two-way split, without any coordination."""
    import json
    import subprocess
    import sys

    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _CHILD, path, str(lo), str(hi)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for lo, hi in ((0, n // 2), (n // 2, n))
    ]
    for p in procs:
        assert p.stdout.readline().strip() == "ready"
    t = time.perf_counter()
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    outs = [json.loads(p.stdout.readline()) for p in procs]
    wall = time.perf_counter() - t
    for p in procs:
        p.wait()
    return wall, sum(o["cpu"] for o in outs)


def quiet_threads(timeout: float = 10.0) -> None:
    """Wait for a closed cluster's threads to end."""
    import threading

    t0 = time.perf_counter()
    while threading.active_count() > 1 and time.perf_counter() - t0 < timeout:
        time.sleep(0.1)


def timed(f, client=None):
    """``(wall s, CPU s, result)`` of one run. The CPU time is that of every process
    of the run: this one (client, scheduler), the pool's children, the Dask workers."""

    def worker_cpu():
        return sum(client.run(time.process_time).values()) if client is not None else 0.0

    w0, c0 = worker_cpu(), time.process_time()
    k0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = f()
    wall = time.perf_counter() - t
    k1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (
        time.process_time()
        - c0
        + (k1.ru_utime + k1.ru_stime - k0.ru_utime - k0.ru_stime)
        + worker_cpu()
        - w0
    )
    return wall, cpu, out


def mib(n) -> str:
    return f"{n / 2**20:.3f}" if n else "0"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="small graphs (a smoke run)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds (best of N per row)")
    ap.add_argument("--configs", type=int, default=16)
    args = ap.parse_args()
    import dask
    import tqdm
    from dask.distributed import Client, LocalCluster

    # Writing the dataset shows a (disabled) progress bar, whose monitor thread would
    # make the n_jobs pool spawn rather than fork; a user's analysis session does not
    # write a dataset first.
    tqdm.tqdm.monitor_interval = 0

    L = 20 if args.quick else 62
    n = args.configs
    tmp = tempfile.mkdtemp(prefix="bench-dask-")  # removed at exit (the benchmark's own files)
    atexit.register(shutil.rmtree, tmp, True)
    path = os.path.join(tmp, "rgg.cn")
    t0 = time.perf_counter()
    ds = cn.Dataset.from_snapshots(
        (cn.rgg(L, seed=k, frame=k) for k in range(n)), path, progress=False
    )
    t_write = time.perf_counter() - t0
    warm = os.path.join(tmp, "warm-up.cn")  # 8 other configurations, for the workers' warm-up
    cn.Dataset.from_snapshots(
        (cn.rgg(L, seed=1000 + k, frame=k) for k in range(8)), warm, progress=False
    )
    first = ds[0]
    size = sum(os.path.getsize(os.path.join(path, f)) for f in os.listdir(path))
    print(
        f"{n} configurations: 2-D RGG L={L} R ({first.n_particles} points, ~{first.n_contacts} "
        f"contacts each), dataset {size / 2**20:.1f} MiB on disk, written in {t_write:.1f} s"
    )
    cn.percolation(cn.rgg(10, seed=0), progress=False)  # compiled kernels loaded here

    def run(**kw):
        return cn.percolation(path, seed=0, progress=False, **kw)

    snaps = list(ds)
    in_memory = {
        "in memory, scattered": snaps,
        "in memory, inside the graph (before)": [functools.partial(_same, s) for s in snaps],
    }
    # Rows are measured in rounds, each row once per round, and each row keeps its best
    # round: the machine is shared, and a load that comes and goes then hits every row.
    best: dict = {}
    ref = None

    def record(key, t, cpu, res, nbytes=None, note=""):
        nonlocal ref
        if ref is None:
            ref = res
        assert res.per_config.equals(ref.per_config), key  # the same numbers everywhere
        if key not in best or t < best[key][0]:
            best[key] = (t, cpu, nbytes, note)

    meter = WireBytes()
    try:
        for _ in range(args.repeat):
            t, cpu, res = timed(run)
            record(("serial", ""), t, cpu, res)
            wall, cpu = independent_halves(path, n)
            if ("2 processes", "") not in best or wall < best[("2 processes", "")][0]:
                best[("2 processes", "")] = (
                    wall,
                    cpu,
                    None,
                    "the machine's limit: 2 unrelated processes, half the frames each",
                )
            quiet_threads()  # a process pool forks only from a single-threaded process
            t, cpu, res = timed(lambda: run(n_jobs=2))
            record(("n_jobs=2", ""), t, cpu, res, note="(path, frame id) descriptors")
            for workers, env in ((1, TUNED), (2, TUNED), (2, DEFAULT), (4, TUNED)):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    t0 = time.perf_counter()
                    with dask.config.set(ENV[env]):
                        cluster = LocalCluster(
                            n_workers=workers,
                            threads_per_worker=1,
                            processes=True,
                            dashboard_address=None,
                        )
                    client = Client(cluster)
                    start = time.perf_counter() - t0
                    # warm-up: import contactnet and pyarrow, load the kernels and grow the
                    # heaps of every worker on other configurations of the benchmark's size,
                    # read from another dataset on disk (the serial baseline's process is
                    # warm from its earlier rounds); run twice, the first run of a new
                    # worker reading a dataset costs up to 1 s more (system time)
                    for _ in range(2):
                        cn.percolation(warm, seed=0, progress=False, client=client)
                    name = f"dask, {workers} worker{'s' * (workers > 1)}" + (
                        "" if env == TUNED else ", Dask's env"
                    )
                    # the first run on this dataset, and a second one: the serial baseline's
                    # process has analysed it in earlier rounds, a new cluster's workers not
                    for again in (False, True):
                        meter.reset(cluster)
                        t, cpu, res = timed(lambda c=client: run(client=c), client)
                        key = (name, "dataset path, again" if again else "dataset path")
                        record(
                            key,
                            t,
                            cpu,
                            res,
                            dict(meter.counts),
                            f"dataset path, {env}"
                            + (
                                ", its second run on the cluster"
                                if again
                                else f" (cluster start {start:.1f} s)"
                            ),
                        )
                    if workers == 2 and env == TUNED:
                        for label, data in in_memory.items():
                            meter.reset(cluster)
                            t, cpu, res = timed(
                                lambda c=client, d=data: cn.percolation(
                                    d, seed=0, progress=False, client=c
                                ),
                                client,
                            )
                            record((name, label), t, cpu, res, dict(meter.counts), label)
                    client.close()
                    cluster.close()
    finally:
        meter.close()
    t_serial = best[("serial", "")][0]
    rows = [(key[0], *val) for key, val in best.items()]

    print(
        f"\nbest of {args.repeat} rounds; speed-up = serial time / time; CPU = the run's CPU "
        "seconds in all its processes, cores = CPU / time (what the shared machine gave); "
        f"bytes of the best run, MiB (the 16 snapshots pickle to "
        f"{len(pickle.dumps(snaps)) / 2**20:.1f} MiB)"
    )
    head = (
        f"| {'backend':<27} | {'time (s)':>8} | {'speed-up':>8} | {'CPU (s)':>7} | {'cores':>5} "
        f"| {'client->sched':>13} | {'sched->workers':>14} | {'sched->client':>13} | data |"
    )
    print(head)
    print("|" + "|".join("-" * (len(c)) for c in head.split("|")[1:-1]) + "|")
    for name, t, cpu, nbytes, note in rows:
        b = nbytes or {}
        cols = (
            ("-", "-", "-")
            if nbytes is None
            else tuple(
                mib(b.get(k, 0))
                for k in ("client->scheduler", "scheduler->workers", "scheduler->client")
            )
        )
        print(
            f"| {name:<27} | {t:8.2f} | {t_serial / t:7.2f}x | {cpu:7.2f} | {cpu / t:5.2f} "
            f"| {cols[0]:>13} | {cols[1]:>14} | {cols[2]:>13} | {note} |"
        )
    print(
        f"\nload average at the end: {os.getloadavg()[0]:.1f} (1 min), {os.getloadavg()[1]:.1f} (5 min)"
    )


if __name__ == "__main__":
    main()
