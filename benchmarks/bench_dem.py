"""Speed of the built-in DEM beside LAMMPS (gran/hooke/history, one core) on the same problem.

Problem: ``N`` polydisperse grains (diameters uniform in [0.8, 1.2] d_p),
jammed by a quick :func:`~contactnet.dem.isotropic_compression`, at rest
between its walls of unit wall particles, compressed further by the walls
moving inward at 0.05 d_p/sqrt(d_p/g); the paper's contact parameters and
time step t_coll/50. Both codes start from the same
positions and velocities and run the same number of steps; we report
particle-steps per second (grains + wall particles) and the ratio.

Run: ``python benchmarks/bench_dem.py [--steps 2000] [--only 2d-1000]``.
LAMMPS is run when ``lmp`` is on the PATH (``--lmp`` to name it), with
``-sf`` none, one MPI rank, no OpenMP.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from contactnet.dem import ContactModel, System, isotropic_compression

CASES = {"2d-1000": (2, 1000), "2d-10000": (2, 10000), "3d-10000": (3, 10000)}
WALL_SPEED = 0.05


def make_problem(dim, n, seed=0):
    """A jammed packing from a quick isotropic compression, as (box side, grains, walls).

    The compression is the protocol's (sigma = 2.45, short ramp); the benchmark
    then pushes the walls on from that dense, contact-rich state.
    """
    # start denser than the protocol's 0.1 and stop once jammed (KE/grain < 1e-5)
    ds = isotropic_compression(
        n,
        dim,
        seed=seed,
        ramp_time=3.0,
        max_time=80.0,
        ke_threshold=1e-5,
        initial_fraction=0.3 if dim == 2 else 0.15,
        progress=True,
    )
    snap = ds[len(ds) - 1]
    p = snap.particles
    axes = list("xyz"[:dim])
    wall = p["wall"].to_numpy()
    x = p[axes].to_numpy()[~wall]
    r = p["radius"].to_numpy()[~wall]
    bits = p["wall_side"].to_numpy()[wall]
    xw = p[axes].to_numpy()[wall]
    walls = []
    for ax in range(dim):
        for sd in (0, 1):
            # a corner particle belongs to one group only: the first side it is on
            mine = (bits >> (2 * ax + sd)) & 1 == 1
            walls.append((ax, sd, xw[mine]))
    lo = p[axes].to_numpy().min() - 3.0
    hi = p[axes].to_numpy().max() + 3.0
    v = np.zeros_like(x)
    return (lo, hi), x, r, v, walls


def run_contactnet(problem, dim, steps):
    (lo, hi), x, r, v, walls = problem
    s = System(dim, np.full(dim, lo), np.full(dim, hi), model=ContactModel())
    for ax, sd, pts in walls:
        g = s.add_wall_group()
        g.velocity[ax] = WALL_SPEED if sd == 0 else -WALL_SPEED
        s.add_particles(pts, 0.5, wall=g)
    s.add_particles(x, r, v=v)
    s.run(10)  # compile (cached) and build lists outside the timing
    t = time.perf_counter()
    s.run(steps)
    el = time.perf_counter() - t
    return s.n * steps / el, el, s


def _lammps_input(problem, dim, steps, folder: Path, dt):
    (lo, hi), x, r, _v, walls = problem
    m = ContactModel()
    n_grain = len(x)
    lines = ["LAMMPS data file from contactnet bench_dem", ""]
    allw = [(ax, sd, p) for ax, sd, p in walls]
    n_wall = sum(len(p) for _, _, p in allw)
    lines += [f"{n_grain + n_wall} atoms", "2 atom types", ""]
    lines += [f"{lo} {hi} xlo xhi", f"{lo} {hi} ylo yhi"]
    lines += [
        f"{lo if dim == 3 else -0.5} {hi if dim == 3 else 0.5} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    k = 1
    rho = 6 / math.pi  # mass of a sphere of diameter d: d^3
    for i in range(n_grain):
        p = list(x[i]) + [0.0] * (3 - dim)
        lines.append(f"{k} 1 {2 * r[i]:.17g} {rho:.17g} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}")
        k += 1
    groups = []
    for ax, sd, pts in allw:
        ids0 = k
        for q in pts:
            p = list(q) + [0.0] * (3 - dim)
            lines.append(f"{k} 2 1.0 {rho:.17g} {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}")
            k += 1
        groups.append((ax, sd, ids0, k - 1))
    (folder / "data.bench").write_text("\n".join(lines) + "\n")
    inp = [
        "units lj",
        "atom_style sphere",
        f"dimension {dim}",
        "boundary f f f" if dim == 3 else "boundary f f p",
        "newton off",
        "comm_modify vel yes",
        "read_data data.bench",
        # `set density` gives finite-size spheres m = rho 4/3 pi r^3 also in 2-D (sphere masses d^3)
        f"set group all density {6 / math.pi:.17g}",
        "neighbor 0.2 bin",
        "neigh_modify delay 0 every 1 check yes exclude type 2 2",
        f"pair_style gran/hooke/history {m.kn} {m.k_t} {m.gamma_n} {m.g_t} {m.mu} 1",
        "pair_coeff * *",
        f"timestep {dt:.17g}",
        "group grains type 1",
        "fix 1 grains nve/sphere",
    ]
    for gi, (ax, sd, a, b) in enumerate(groups):
        vel = [0.0, 0.0, 0.0]
        vel[ax] = WALL_SPEED if sd == 0 else -WALL_SPEED
        inp.append(f"group w{gi} id {a}:{b}")
        inp.append(
            f"fix m{gi} w{gi} move linear {vel[0]} {vel[1]} {vel[2] if dim == 3 else 'NULL'}"
        )
    if dim == 2:
        inp.append("fix 2d all enforce2d")
    inp += ["thermo 1000", "run 10", "reset_timestep 0", f"run {steps}"]
    (folder / "in.bench").write_text("\n".join(i for i in inp if i) + "\n")


def run_lammps(problem, dim, steps, lmp, dt):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _lammps_input(problem, dim, steps, folder, dt)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        out = subprocess.run(
            [lmp, "-in", "in.bench", "-log", "log.lammps", "-screen", "none"],
            cwd=folder,
            env=env,
            capture_output=True,
            text=True,
        )
        log = (folder / "log.lammps").read_text() if (folder / "log.lammps").exists() else ""
        if out.returncode != 0:
            raise RuntimeError(f"lmp failed: {out.stderr[-2000:]} {log[-2000:]}")
        # the last "Loop time of T on 1 procs for N steps with A atoms"
        loops = [ln for ln in log.splitlines() if ln.startswith("Loop time of")]
        words = loops[-1].split()
        el = float(words[3])
        natoms = int(words[-2])
        return natoms * steps / el, el


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--only", choices=list(CASES), action="append")
    ap.add_argument("--lmp", default=shutil.which("lmp"))
    args = ap.parse_args(argv)
    dt = ContactModel().time_step()
    rows = []
    print(
        f"{'case':10s} {'atoms':>7s} {'contacts/grain':>14s} {'steps':>6s} {'contactnet p-steps/s':>21s} "
        f"{'LAMMPS p-steps/s':>17s} {'LAMMPS/contactnet':>17s}"
    )
    for name in args.only or CASES:
        dim, n = CASES[name]
        prob = make_problem(dim, n)
        rate, _, s = run_contactnet(prob, dim, args.steps)
        cpg = 2 * len(s.contact_arrays()["i"]) / len(prob[1])
        lrate = float("nan")
        if args.lmp:
            lrate, _ = run_lammps(prob, dim, args.steps, args.lmp, dt)
        ratio = lrate / rate
        rows.append((name, s.n, cpg, args.steps, rate, lrate, ratio))
        print(
            f"{name:10s} {s.n:7d} {cpg:14.2f} {args.steps:6d} {rate:21.3e} {lrate:17.3e} {ratio:17.2f}",
            flush=True,
        )
    return rows


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
