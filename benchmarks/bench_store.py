"""Benchmark the Parquet store: write, read one frame by id, read all frames.

Dataset: 1,000 frames of 2,000 particles and ~4,000 contacts each (a random
2-D disc packing whose positions and forces are perturbed per frame).
Baseline, measured in the same run: the same rows written by
``pyarrow.parquet.write_table`` as one table per kind (frames concatenated)
and one frame read back with a ``frame == f`` filter — what a user would
script with pyarrow alone.

Also printed: the store's row groups (frames per row group) and, with
``--columns``, each column's compressed bytes in both stores, which is where
the sizes differ.

``--sweep`` instead writes the store with several row-group sizes (the
writer's cap on rows per row group; 1 is one row group per frame, the layout
of schema version 1) and prints size, write, read-one and read-all times for
each, beside plain pyarrow: the measurement behind the default cap.

Reading all frames is timed three ways: streaming Snapshots (``for snap in
ds``), all frames as two tables (``ds.particles_table()``,
``ds.contacts_table()``: what the baseline does, every frame in memory at
once), and one column of all frames (``ds.contacts_table(["fn"])`` against
pyarrow reading the ``frame`` and ``fn`` columns).

``--memory`` also prints the peak RSS of one pass over all frames with
contactnet, and of plain pyarrow's read-all, each in a fresh process.

Run: ``python benchmarks/bench_store.py [--frames 1000] [--columns] [--sweep] [--memory]``.
Timings on a shared machine are noisy; take the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from scipy.spatial import cKDTree

import contactnet as cn


def base_snapshot(n=2000, seed=0) -> cn.Snapshot:
    rng = np.random.default_rng(seed)
    L = np.sqrt(n / 0.9)
    x = rng.uniform(0, L, size=(n, 2))
    r = rng.uniform(0.4, 0.6, n)
    pairs = cKDTree(x).query_pairs(1.05, output_type="ndarray")
    keep = pairs[np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) < 1.05]
    # thin to ~2 contacts per particle (z = 4)
    keep = keep[rng.permutation(len(keep))[: 2 * n]]
    p = pd.DataFrame(
        {
            "id": np.arange(1, n + 1),
            "x": x[:, 0],
            "y": x[:, 1],
            "radius": r,
            "vx": rng.normal(size=n),
            "vy": rng.normal(size=n),
        }
    )
    c = pd.DataFrame(
        {
            "i": keep[:, 0] + 1,
            "j": keep[:, 1] + 1,
            "fn": rng.exponential(1.0, len(keep)),
            "ft": rng.exponential(0.2, len(keep)),
        }
    )
    return cn.Snapshot.from_pandas(p, c, cn.Box([0, 0], [L, L], [True, True]))


def frames(base: cn.Snapshot, n_frames: int):
    rng = np.random.default_rng(1)
    p0, c0 = base.particles, base.contacts
    for f in range(n_frames):
        # every float column changes from frame to frame, as in a real run
        n, m = len(p0), len(c0)
        p = p0.assign(
            frame=f,
            x=p0.x + rng.normal(0, 1e-3, n),
            y=p0.y + rng.normal(0, 1e-3, n),
            vx=rng.normal(size=n),
            vy=rng.normal(size=n),
        )
        c = c0.assign(frame=f, fn=rng.exponential(1.0, m), ft=rng.exponential(0.2, m))
        yield cn.Snapshot(p, c, base.box, frame=f)


def dir_size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def column_bytes(files) -> dict:
    """Compressed bytes per column, summed over the row groups of these Parquet files."""
    out: dict = {}
    for f in files:
        md = pq.ParquetFile(f).metadata
        kind = "contacts" if "contacts" in f.name else "particles"
        for r in range(md.num_row_groups):
            rg = md.row_group(r)
            for c in range(rg.num_columns):
                col = rg.column(c)
                key = f"{kind}.{col.path_in_schema}"
                out[key] = out.get(key, 0) + col.total_compressed_size
    return out


_PEAK = """
import sys
from pathlib import Path
import contactnet as cn, pyarrow.parquet as pq
tmp = Path(sys.argv[2])
if sys.argv[1] == "store":
    for s in cn.open(tmp / "ds"):
        s.particles, s.contacts
elif sys.argv[1] == "tables":
    ds = cn.open(tmp / "ds")
    ds.particles_table(), ds.contacts_table()
else:
    pq.read_table(tmp / "plain_particles.parquet").to_pandas()
    pq.read_table(tmp / "plain_contacts.parquet").to_pandas()
# VmHWM, not ru_maxrss: a child's ru_maxrss starts at its parent's (Linux keeps it over exec)
print(next(ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")).split()[1])
"""


def peak_rss_mb(which: str, tmp: Path) -> float:
    """Peak RSS (MB) of a fresh process reading all frames: ``which`` is "store", "tables" or "plain"."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _PEAK, which, str(tmp)], check=True, capture_output=True, text=True
    )
    return int(out.stdout.split()[-1]) / 1024  # kB


def best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def sweep(args) -> None:
    from contactnet.tables import _dataset

    base = base_snapshot()
    nf = args.frames
    tmp = Path(tempfile.mkdtemp(prefix="cn-bench-store-"))
    default = _dataset._RG_ROWS
    rows = []
    try:
        for cap in (1, 1 << 14, 1 << 15, 1 << 16, 1 << 17, 1 << 18):
            _dataset._RG_ROWS = cap
            t_write, _ = best(
                lambda: cn.Dataset.from_snapshots(
                    frames(base, nf), path=tmp / "ds", overwrite=True
                ),
                1,
            )
            parts = sorted((tmp / "ds").glob("part-*.parquet"))
            n_rg = pq.ParquetFile(parts[0]).num_row_groups
            t_one, _ = best(lambda: cn.open(tmp / "ds").frame(nf // 2), args.repeat)
            ds = cn.open(tmp / "ds")
            t_all, _ = best(lambda ds=ds: sum(1 for _ in ds), args.repeat)
            rows.append((cap, nf / n_rg, dir_size(tmp / "ds") / 1e6, t_write, t_one, t_all))
    finally:
        _dataset._RG_ROWS = default
        shutil.rmtree(tmp, ignore_errors=True)
    print(
        f"row-group size sweep: {nf} frames x {base.n_particles} particles, {base.n_contacts} "
        f"contacts; best of {args.repeat} for reads; the default cap is {default} rows"
    )
    print("| rows cap | frames / row group | size MB | write s | read one ms | read all s |")
    print("|---:|---:|---:|---:|---:|---:|")
    for cap, fpr, size, tw, t1, ta in rows:
        print(f"| {cap} | {fpr:.1f} | {size:.2f} | {tw:.2f} | {1e3 * t1:.1f} | {ta:.3f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--columns", action="store_true", help="print per-column sizes")
    ap.add_argument(
        "--sweep", action="store_true", help="compare row-group sizes instead (see above)"
    )
    ap.add_argument("--memory", action="store_true", help="print the peak RSS of read-all")
    args = ap.parse_args()
    if args.sweep:
        sweep(args)
        return
    base = base_snapshot()
    nf = args.frames
    tmp = Path(tempfile.mkdtemp(prefix="cn-bench-store-"))
    try:
        t_write, _ = best(
            lambda: cn.Dataset.from_snapshots(frames(base, nf), path=tmp / "ds", overwrite=True), 1
        )
        size = dir_size(tmp / "ds")
        parts = sorted((tmp / "ds").glob("part-*.parquet"))
        n_rg = pq.ParquetFile(parts[0]).num_row_groups
        cols = column_bytes(parts)
        ds = cn.open(tmp / "ds")
        target = nf // 2
        t_one, snap = best(lambda: cn.open(tmp / "ds").frame(target), args.repeat)
        assert snap.frame == target
        assert sum(1 for _ in ds) == nf

        # baseline: plain pyarrow, all frames in one table per kind
        def write_plain():
            ps, cs = [], []
            for s in frames(base, nf):
                pt, ct = s.to_arrow()
                ps.append(pt)
                cs.append(ct)
            pq.write_table(
                pa.concat_tables(ps), tmp / "plain_particles.parquet", compression="zstd"
            )
            pq.write_table(
                pa.concat_tables(cs), tmp / "plain_contacts.parquet", compression="zstd"
            )

        t_write_plain, _ = best(write_plain, 1)
        size_plain = (tmp / "plain_particles.parquet").stat().st_size + (
            tmp / "plain_contacts.parquet"
        ).stat().st_size
        cols_plain = column_bytes(
            [tmp / "plain_particles.parquet", tmp / "plain_contacts.parquet"]
        )

        def read_plain_one():
            a = pq.read_table(tmp / "plain_particles.parquet", filters=[("frame", "=", target)])
            b = pq.read_table(tmp / "plain_contacts.parquet", filters=[("frame", "=", target)])
            return a.num_rows + b.num_rows

        t_one_plain, _ = best(read_plain_one, args.repeat)

        def read_plain_all():
            a = pq.read_table(tmp / "plain_particles.parquet").to_pandas()
            b = pq.read_table(tmp / "plain_contacts.parquet").to_pandas()
            return len(a) + len(b)

        # read-all timed alternately, contactnet then plain, so that a change of the machine's
        # load falls on both (best and median of --repeat pairs)
        def read_tables():
            a = ds.particles_table()
            b = ds.contacts_table()
            return len(a) + len(b)

        def read_fn():
            return len(ds.contacts_table(["fn"]))

        def read_plain_fn():
            return len(
                pq.read_table(tmp / "plain_contacts.parquet", columns=["frame", "fn"]).to_pandas()
            )

        assert read_tables() == read_plain_all() and read_fn() == read_plain_fn()
        alls: list[float] = []
        alls_plain: list[float] = []
        tables: list[float] = []
        fns: list[float] = []
        fns_plain: list[float] = []
        for _ in range(args.repeat):
            alls.append(best(lambda: sum(1 for _ in ds), 1)[0])
            alls_plain.append(best(read_plain_all, 1)[0])
            tables.append(best(read_tables, 1)[0])
            fns.append(best(read_fn, 1)[0])
            fns_plain.append(best(read_plain_fn, 1)[0])
        t_all, t_all_plain = min(alls), min(alls_plain)
        med, med_plain = float(np.median(alls)), float(np.median(alls_plain))
        t_tables, med_tables = min(tables), float(np.median(tables))
        t_fn, t_fn_plain = min(fns), min(fns_plain)
        peaks = (
            (peak_rss_mb("store", tmp), peak_rss_mb("tables", tmp), peak_rss_mb("plain", tmp))
            if args.memory
            else None
        )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print(
        f"contactnet store benchmark: {nf} frames x {base.n_particles} particles, {base.n_contacts} contacts "
        f"(shared 2-core machine; best of {args.repeat} for reads)"
    )
    rows = [
        ("size on disk (MB)", size / 1e6, size_plain / 1e6),
        ("write all frames (s)", t_write, t_write_plain),
        ("read one frame by id (ms)", 1e3 * t_one, 1e3 * t_one_plain),
        ("read all frames (s)", t_all, t_all_plain),
        ("read all, median (s)", med, med_plain),
        ("all frames as tables (s)", t_tables, t_all_plain),
        ("as tables, median (s)", med_tables, med_plain),
        ("all frames' fn (ms)", 1e3 * t_fn, 1e3 * t_fn_plain),
    ]
    if peaks is not None:
        rows.append(("read all, peak RSS (MB)", peaks[0], peaks[2]))
        rows.append(("as tables, peak RSS (MB)", peaks[1], peaks[2]))
    print(f"{'':28} {'contactnet':>12} {'pyarrow plain':>14} {'ratio':>8}")
    for name, a, b in rows:
        ratio = b / a if np.isfinite(b) and a > 0 else float("nan")
        print(f"{name:28} {a:12.3f} {b:14.3f} {ratio:8.2f}")
    print(
        "ratio = baseline / contactnet (> 1: contactnet faster or smaller). The baseline reads all frames"
    )
    print(
        "into memory at once; 'read all' streams Snapshots one frame at a time, 'as tables' reads\n"
        "Dataset.particles_table() and contacts_table() (all frames at once, as the baseline);\n"
        "'fn' is contacts_table(['fn']) against pyarrow's read of the frame and fn columns."
    )
    print(f"store: {n_rg} row groups per part file, {nf / n_rg:.1f} frames per row group")
    if args.columns:
        print(f"\n{'column (kB)':28} {'contactnet':>12} {'pyarrow plain':>14} {'ratio':>8}")
        for k in sorted(cols, key=lambda k: -cols_plain.get(k, 0)):
            a, b = cols[k] / 1e3, cols_plain.get(k, float("nan")) / 1e3
            print(f"{k:28} {a:12.0f} {b:14.0f} {b / a if a else float('nan'):8.2f}")
    print(
        f"read all: {nf / t_all:.0f} frames/s, {(base.n_particles + base.n_contacts) * nf / t_all / 1e6:.2f} M rows/s"
    )


if __name__ == "__main__":
    main()
