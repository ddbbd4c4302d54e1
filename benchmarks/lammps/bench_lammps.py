"""LAMMPS (gran/hooke) against `granimpact bench` on the paper bed, same steps.

Runs the bed of ``sample_data/paper_bed.npz`` (15000 grains) with the
projectile moving into it at 2.38 m/s, the set-up of :func:`simulate.bench`,
in LAMMPS with 1 and 2 MPI ranks (``mpirun -np N lmp -in in.gran_hooke.lmp``)
and in the simulator with 1 and 2 threads, over the same steps after the
same untimed warm-up; prints a table and one JSON line with the ratio of the
best of each (LAMMPS ns per particle-step over granimpact's).

Usage::

    python benchmarks/lammps/bench_lammps.py [--steps 2000] [--bed PATH] [--ranks 1,2]
                                             [--threads 1,2] [--out FILE.json]

LAMMPS comes from ``.lammps-venv`` (``pip install "lammps[mpi]"``; the
cross-check tier installs it on first use) or ``--lammps-bin``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
TEMPLATE = HERE / "in.gran_hooke.lmp"
VENV_BIN = ROOT / ".lammps-venv" / "bin"
DEFAULT_BED = ROOT / "sample_data" / "paper_bed.npz"
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def write_data(path: Path, bed_path: Path, *, v0: float = 2.38) -> tuple[int, float]:
    """Data file of the bed plus the projectile placed as :func:`simulate.bench` places it.

    Returns (number of atoms, box width in m). Densities are mass over the
    sphere's volume: LAMMPS' read_data computes mass = density (4/3) pi r^3
    even with ``dimension 2``.
    """
    from simulate import Bed, get_preset

    bed = Bed.load(bed_path)
    pre = get_preset("paper")
    width = float(bed.config.width_m)
    rp, mp = pre.projectile.radius_m, pre.projectile.mass_kg
    x = np.append(bed.x_m, 0.5 * width)
    y = np.append(bed.y_m, bed.surface_y_m + rp - 0.002)
    r = np.append(bed.r_m, rp)
    m = np.append(bed.m_kg, mp)
    vy = np.append(np.zeros(bed.n), -v0)
    dens = m / (4.0 / 3.0 * np.pi * r**3)
    n = x.size
    pad = 4 * rp
    with open(path, "w") as fh:
        fh.write(f"paper bed for the LAMMPS benchmark\n\n{n} atoms\n1 atom types\n\n"
                 f"{-pad:.17g} {width + pad:.17g} xlo xhi\n"
                 f"{-pad:.17g} {y.max() + pad:.17g} ylo yhi\n"
                 "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n")
        for i in range(n):
            fh.write(f"{i + 1} 1 {2 * r[i]:.17g} {dens[i]:.17g} {x[i]:.17g} {y[i]:.17g} 0\n")
        fh.write("\nVelocities\n\n")
        for i in range(n):
            fh.write(f"{i + 1} 0 {vy[i]:.17g} 0 0 0 0\n")
    return n, width


def run_lammps(ranks: int, data: Path, width: float, steps: int, *, warmup: int, lmp: str,
               mpirun: str) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [mpirun, "-np", str(ranks), lmp, "-in", str(TEMPLATE), "-log", "none",
           "-var", "data", str(data), "-var", "width", repr(width), "-var", "steps", str(steps),
           "-var", "warmup", str(warmup), "-var", "skin", "5e-4"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=3600)
    if res.returncode != 0:
        raise RuntimeError(f"LAMMPS failed ({' '.join(cmd)}):\n{res.stdout[-3000:]}"
                           f"\n{res.stderr[-2000:]}")
    loops = LOOP.findall(res.stdout)
    wall, procs, nsteps, atoms = loops[-1]  # the timed run
    wall, nsteps, atoms = float(wall), int(nsteps), int(atoms)
    if atoms != int(LOOP.findall(res.stdout)[0][3]):
        raise RuntimeError("LAMMPS lost atoms during the benchmark")
    return {"code": "LAMMPS gran/hooke", "ranks": int(procs), "threads": 1, "particles": atoms,
            "steps": nsteps, "wall_s": wall,
            "ns_per_particle_step": round(wall / nsteps / atoms * 1e9, 3)}


def run_granimpact(threads: int, steps: int) -> dict:
    cmd = [sys.executable, "-m", "granimpact", "bench", "--steps", str(steps),
           "--threads", str(threads)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    if res.returncode != 0:
        raise RuntimeError(f"granimpact bench failed:\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}")
    out = json.loads(res.stdout.strip().splitlines()[-1])
    return {"code": "granimpact", "ranks": 1, "threads": out["threads"],
            "particles": out["particles"], "steps": out["steps"], "wall_s": out["wall_s"],
            "ns_per_particle_step": out["ns_per_particle_step"]}


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--bed", type=Path, default=DEFAULT_BED)
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--lammps-bin", default=str(VENV_BIN / "lmp"))
    ap.add_argument("--mpirun", default=str(VENV_BIN / "mpirun"))
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = ap.parse_args(argv)
    if not args.bed.exists():
        print(f"bench-lammps: no bed at {args.bed}; prepare it with "
              f"`granimpact bed --preset paper --out {args.bed}` or pass --bed.", file=sys.stderr)
        return 2
    for tool in (args.lammps_bin, args.mpirun):
        if not Path(tool).exists():
            print(f"bench-lammps: {tool} not found; install LAMMPS with "
                  f"`python3 -m venv .lammps-venv && .lammps-venv/bin/pip install "
                  f"\"lammps[mpi]\"` (or run `make crosscheck` once).", file=sys.stderr)
            return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "paper_bed.data"
        n, width = write_data(data, args.bed)
        for nr in (int(v) for v in args.ranks.split(",")):
            rows.append(run_lammps(nr, data, width, args.steps, warmup=args.warmup,
                                   lmp=args.lammps_bin, mpirun=args.mpirun))
    for nt in (int(v) for v in args.threads.split(",")):
        rows.append(run_granimpact(nt, args.steps))
    best_l = min((r for r in rows if r["code"] != "granimpact"),
                 key=lambda r: r["ns_per_particle_step"])
    best_g = min((r for r in rows if r["code"] == "granimpact"),
                 key=lambda r: r["ns_per_particle_step"])
    ratio = best_l["ns_per_particle_step"] / best_g["ns_per_particle_step"]
    print(f"{'code':20s} {'ranks':>5s} {'threads':>7s} {'particles':>9s} {'steps':>6s} "
          f"{'wall s':>8s} {'ns/particle-step':>17s}")
    for r in rows:
        print(f"{r['code']:20s} {r['ranks']:5d} {r['threads']:7d} {r['particles']:9d} "
              f"{r['steps']:6d} {r['wall_s']:8.3f} {r['ns_per_particle_step']:17.1f}")
    print(f"LAMMPS best / granimpact best = {ratio:.2f} "
          f"(> 1: granimpact is faster)")
    result = {"machine": {"cpu": _cpu(),
                          "cores": os.cpu_count(), "python": platform.python_version()},
              "bed": str(args.bed), "steps": args.steps, "warmup": args.warmup, "runs": rows,
              "best_lammps": best_l, "best_granimpact": best_g,
              "lammps_over_granimpact": round(ratio, 3)}
    print(json.dumps(result))
    if args.out:
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
