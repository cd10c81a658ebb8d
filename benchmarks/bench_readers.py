"""Reader throughput: contactnet vs pyarrow.csv vs a line-by-line parser, and streaming memory.

Builds (in a temporary directory, deleted at the end) a multi-frame LAMMPS
``dump local`` of at least ``--mb`` MB from the bundled real 2-D sample: each
frame tiles the 372-disc packing ``--tile`` x ``--tile`` times (ids offset per
copy) and perturbs every float by a relative 1e-6 so no two frames are equal;
a matching ``dump custom`` particles file is written beside it.

Reports MB/s for ``contactnet.read``, ``contactnet.iter_read`` (streaming,
nothing kept), ingest (``iter_read`` streamed into a Parquet dataset, what
``contactnet ingest`` does; its ratio to ``iter_read`` is printed), ``pyarrow.csv.read_csv`` of exactly the same numeric rows
(headers stripped; the practical limit for text parsing), and a plain Python
line parser (timed on the first 20 MB of each file), plus the peak RSS of a
streaming pass in a fresh process, and of an ingest in a fresh process over the
first quarter, the first half and all of the frames (bounded memory: the
peaks should be the same), and the size of the ingested store beside the same
frames written by plain ``pyarrow.parquet.write_table`` (one table per kind).

A reader must parse both files, the contacts and the particles (radii and
positions decide which neighbour rows touch), so the ratios compare like with
like: all input bytes through contactnet against pyarrow.csv (and the line
parser) on the rows of both files. The contact file alone against pyarrow on
the contact rows alone is printed too, for reference.

Run: ``python benchmarks/bench_readers.py [--mb 200] [--tile 12]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import contactnet as cn
from contactnet.io._scan import iter_blocks, parse_numeric

SAMPLE = Path(cn.datasets.path("lammps-compress-2d")).parent


def _fmt(a: np.ndarray, int_cols) -> list[str]:
    cols = []
    for k in range(a.shape[1]):
        cols.append(
            a[:, k].astype(np.int64).astype(str) if k in int_cols else np.char.mod("%g", a[:, k])
        )
    return [" ".join(r) for r in zip(*cols, strict=True)]


def build(tmp: Path, target_mb: float, tile: int, seed: int = 0) -> tuple[Path, Path, Path, Path]:
    """Write contacts.dump, particles.dump, and their numeric rows alone: rows.csv, prows.csv."""
    rng = np.random.default_rng(seed)
    cb = next(iter_blocks(str(SAMPLE / "contacts2d.dump")))
    pb = next(iter_blocks(str(SAMPLE / "particles2d.dump")))
    c0, p0 = parse_numeric(cb), parse_numeric(pb)
    n_atoms = len(p0)
    W = pb.box.hi - pb.box.lo
    cpath, ppath = tmp / "contacts.dump", tmp / "particles.dump"
    rpath, qpath = tmp / "rows.csv", tmp / "prows.csv"
    with (
        open(cpath, "w") as fc,
        open(ppath, "w") as fp,
        open(rpath, "w") as fr,
        open(qpath, "w") as fq,
    ):
        step = 0
        while cpath.stat().st_size < target_mb * 1e6 if cpath.exists() else True:
            step += 1000
            crow, prow = [], []
            for a in range(tile):
                for b in range(tile):
                    k = a * tile + b
                    c = c0.copy()
                    c[:, 1:3] += k * n_atoms
                    c[:, 3:] *= 1 + 1e-6 * rng.standard_normal(c[:, 3:].shape)
                    c[:, 0] = np.arange(1, len(c) + 1) + k * len(c)
                    crow.append(c)
                    p = p0.copy()
                    p[:, 0] += k * n_atoms
                    p[:, 2] += a * W[0]
                    p[:, 3] += b * W[1]
                    prow.append(p)
            C, P = np.vstack(crow), np.vstack(prow)
            lo, hi = pb.box.lo, pb.box.lo + np.array([tile * W[0], tile * W[1], W[2]])
            box = "".join(f"{lo[q]:.16e} {hi[q]:.16e}\n" for q in range(3))
            lines = _fmt(C, {0, 1, 2})
            fc.write(
                f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(C)}\nITEM: BOX BOUNDS ff ff pp\n{box}"
                f"ITEM: ENTRIES {' '.join(cb.columns)} \n"
            )
            body = " \n".join(lines) + " \n"
            fc.write(body)
            fr.write(body)
            fp.write(
                f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(P)}\nITEM: BOX BOUNDS ff ff pp\n{box}"
                f"ITEM: ATOMS {' '.join(pb.columns)}\n"
            )
            pbody = "\n".join(_fmt(P, {0, 1})) + "\n"
            fp.write(pbody)
            fq.write(pbody)
            fc.flush()
    return cpath, ppath, rpath, qpath


def line_parser(path: Path, limit: int) -> tuple[int, tuple[float, float]]:
    """A straightforward reader: one Python split and float() per line."""
    t, c = time.perf_counter(), time.process_time()
    n = 0
    rows = []
    with open(path) as f:
        for line in f:
            n += len(line)
            if line.startswith("ITEM:"):
                continue
            w = line.split()
            if len(w) > 3:
                rows.append([float(x) for x in w])
            if n > limit:
                break
    return n, (time.perf_counter() - t, time.process_time() - c)


STREAM = """
import sys, contactnet as cn
def hwm():  # peak RSS of this process (VmHWM is reset by exec, unlike ru_maxrss)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
base = hwm()
n = 0
first = None
for s in cn.iter_read(sys.argv[1], particles=sys.argv[2], input_script=sys.argv[3], walls={'types': [2]}):
    n += s.n_contacts
    if first is None:
        first = hwm()  # the first frame also loads the reader modules
print(n, hwm(), base, first)
"""

INGEST = """
import itertools, sys, time, contactnet as cn
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
base = hwm()
snaps = cn.iter_read(sys.argv[1], particles=sys.argv[2], input_script=sys.argv[3], walls={'types': [2]})
t = time.perf_counter()
ds = cn.Dataset.from_snapshots(itertools.islice(snaps, int(sys.argv[5])), path=sys.argv[4], overwrite=True)
print(len(ds), hwm(), base, time.perf_counter() - t)
"""


def _plain_size(snaps, tmp: Path) -> int:
    """Bytes of the same frames written by plain pyarrow: one zstd table per kind."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    ps, cs = [], []
    for s in snaps:
        pt, ct = s.to_arrow()
        ps.append(pt)
        cs.append(ct)
    pq.write_table(pa.concat_tables(ps), tmp / "plain_p.parquet", compression="zstd")
    pq.write_table(pa.concat_tables(cs), tmp / "plain_c.parquet", compression="zstd")
    return sum((tmp / f).stat().st_size for f in ("plain_p.parquet", "plain_c.parquet"))


def _best(f, repeat: int) -> tuple[float, float]:
    """Best wall and CPU (all threads) time of ``repeat`` runs: the machine may be shared."""
    out = (float("inf"), float("inf"))
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        f()
        out = (min(out[0], time.perf_counter() - t), min(out[1], time.process_time() - c))
    return out


def _arrow_rows(path: Path, ncols: int, trailing: bool) -> None:
    import pyarrow as pa
    import pyarrow.csv as pcsv

    names = [f"c{k}" for k in range(ncols)] + (["_"] if trailing else [])
    pcsv.read_csv(
        path,
        read_options=pcsv.ReadOptions(column_names=names),
        parse_options=pcsv.ParseOptions(delimiter=" "),
        convert_options=pcsv.ConvertOptions(column_types={n: pa.float64() for n in names[:ncols]}),
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=200.0)
    ap.add_argument("--tile", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=3, help="runs per reader; the best is kept")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        t = time.perf_counter()
        cpath, ppath, rpath, qpath = build(tmp, args.mb, args.tile)
        cmb, pmb = cpath.stat().st_size / 1e6, ppath.stat().st_size / 1e6
        rmb, qmb = rpath.stat().st_size / 1e6, qpath.stat().st_size / 1e6
        print(
            f"built {cmb:.0f} MB contacts + {pmb:.0f} MB particles in {time.perf_counter() - t:.0f} s"
        )
        script = SAMPLE / "in.compress2d"
        kw = dict(particles=ppath, input_script=script, walls={"types": [2]})
        ds = cn.read(cpath, **kw)
        frames, contacts = len(ds), sum(s.n_contacts for s in ds)
        del ds

        def stream():
            for _s in cn.iter_read(cpath, **kw):
                pass

        def ingest():
            # what `contactnet ingest` does: stream the frames into a Parquet dataset
            cn.Dataset.from_snapshots(
                cn.iter_read(cpath, **kw), path=tmp / "store", overwrite=True
            )

        def scan_parse():
            for b in iter_blocks(str(cpath)):
                parse_numeric(b)

        res = {
            "contactnet.read": _best(lambda: cn.read(cpath, **kw), args.repeat),
            "contactnet.iter_read": _best(stream, args.repeat),
            "contactnet ingest (iter_read -> Parquet dataset)": _best(ingest, args.repeat),
            "scanner + parse_numeric (contacts only)": _best(scan_parse, args.repeat),
            "pyarrow contact rows": _best(lambda: _arrow_rows(rpath, 12, True), args.repeat),
            "pyarrow particle rows": _best(lambda: _arrow_rows(qpath, 12, False), args.repeat),
        }
        arrow = tuple(
            a + b
            for a, b in zip(res["pyarrow contact rows"], res["pyarrow particle rows"], strict=True)
        )
        nc, tc = line_parser(cpath, 20_000_000)
        npp, tp = line_parser(ppath, 20_000_000)
        line = ((nc + npp) / 1e6 / (tc[0] + tp[0]), (nc + npp) / 1e6 / (tc[1] + tp[1]))

        out = subprocess.run(
            [sys.executable, "-c", STREAM, str(cpath), str(ppath), str(script)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        peak, base, first = float(out[1]), float(out[2]), float(out[3])
        ingest_rss = {}
        for n in sorted({max(frames // 4, 1), max(frames // 2, 1), frames}):
            out = subprocess.run(
                [
                    sys.executable,
                    "-c",
                    INGEST,
                    str(cpath),
                    str(ppath),
                    str(script),
                    str(tmp / "store_rss"),
                    str(n),
                ],
                capture_output=True,
                text=True,
                check=True,
            ).stdout.split()
            ingest_rss[n] = float(out[1])
        store = sum(f.stat().st_size for f in (tmp / "store").rglob("*") if f.is_file())
        plain = _plain_size(cn.iter_read(cpath, **kw), tmp)

    total, rows = cmb + pmb, rmb + qmb
    print(
        f"{frames} frames, {contacts} contacts; per frame {cmb / frames:.1f} MB contacts + "
        f"{pmb / frames:.1f} MB particles\n"
    )
    # wall time is what a user waits; CPU time (all threads) is steadier on a shared machine
    print("| reader | input | MB/s wall | MB/s CPU |")
    print("|---|---|---|---|")
    for k in (
        "contactnet.read",
        "contactnet.iter_read",
        "contactnet ingest (iter_read -> Parquet dataset)",
    ):
        w, c = res[k]
        print(
            f"| {k} | contacts + particles, {total:.0f} MB | {total / w:.0f} | {total / c:.0f} |"
        )
    print(
        f"| pyarrow.csv.read_csv | the same rows of both files, {rows:.0f} MB | {rows / arrow[0]:.0f} "
        f"| {rows / arrow[1]:.0f} |"
    )
    print(f"| line-by-line Python | first 20 MB of each file | {line[0]:.1f} | {line[1]:.1f} |")
    w, c = res["contactnet.iter_read"]
    print(
        f"| contactnet.iter_read, counting the contact file only | {cmb:.0f} MB | {cmb / w:.0f} | {cmb / c:.0f} |"
    )
    for k, size in (
        ("scanner + parse_numeric (contacts only)", cmb),
        ("pyarrow contact rows", rmb),
    ):
        w, c = res[k]
        print(f"| {k} | {size:.0f} MB | {size / w:.0f} | {size / c:.0f} |")
    print()
    for q, name in ((0, "wall"), (1, "CPU")):
        it = total / res["contactnet.iter_read"][q]
        print(
            f"{name}: iter_read / pyarrow.csv = {it / (rows / arrow[q]):.2f} (contact file alone: "
            f"{cmb / res['contactnet.iter_read'][q] / (rmb / res['pyarrow contact rows'][q]):.2f}), "
            f"iter_read / line parser = {it / line[q]:.0f}x"
        )
    ing = res["contactnet ingest (iter_read -> Parquet dataset)"]
    print(
        "ingest / iter_read throughput: wall {:.2f}, CPU {:.2f} (same file, same run)".format(
            res["contactnet.iter_read"][0] / ing[0], res["contactnet.iter_read"][1] / ing[1]
        )
    )
    print(
        f"streaming peak RSS: {peak:.0f} MB; {base:.0f} MB after `import contactnet`, {first:.0f} MB "
        f"after the first frame (reader modules loaded), so {peak - first:.0f} MB more over the other "
        f"{frames - 1} frames (one contact frame is {cmb / frames:.1f} MB of text, its particles frame "
        f"{pmb / frames:.1f} MB)"
    )
    (n1, r1), (n2, r2) = min(ingest_rss.items()), max(ingest_rss.items())
    shown = ", ".join(f"{r:.0f} MB over {n} frames" for n, r in ingest_rss.items())
    print(
        f"ingest peak RSS (fresh process each): {shown} ({r2 / r1:.2f}x for {n2 / n1:.1f}x the input)"
    )
    print(
        f"store size: {store / 1e6:.1f} MB; plain pyarrow (zstd, one table per kind) "
        f"{plain / 1e6:.1f} MB; plain / store = {plain / store:.2f}"
    )
    print("note: contactnet times include validating every frame and building its DataFrames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
