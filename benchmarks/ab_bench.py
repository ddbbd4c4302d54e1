"""Time two versions of the simulator alternately on the same bed.

Usage::

    .venv/bin/python benchmarks/ab_bench.py OLD_TREE NEW_TREE [--threads 1 2] [--runs 5]
        [--steps 2000] [--tangential viscous|spring] [--clock wall|cpu]

Each tree is a folder holding a copy of the ``simulate`` package (a second
checkout, or ``git worktree add /tmp/old HEAD~1``). Each run is a fresh
process with that tree first on ``sys.path``, timing ``simulate.bench.bench``
on the paper bed read straight from this checkout's sample_data/paper_bed.npz,
so both versions step the very same grains even where a kernel change has
re-keyed the bed cache. Runs alternate old, new, old, new, ... because on
this shared, virtualised machine the same code varies by up to 10% between
processes and over an hour; only alternating runs compare. Prints each pair
of runs and the medians as ns per particle-step.

``--clock cpu`` times the steps by the process's CPU time instead of the
wall clock: on a machine other jobs share, the wall clock counts the time
the process waited for a core, the CPU time does not (on one thread it is
the stable figure; on two it adds both threads' time, waits included).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

BED = Path(__file__).resolve().parent.parent / "sample_data" / "paper_bed.npz"

_CHILD = """
import dataclasses, importlib, json, sys
sys.path.insert(0, {tree!r})
B = importlib.import_module("simulate.bench")  # the package exports a function `bench`
from simulate import Bed
from simulate.config import get_preset
bed = Bed.load({bed!r})
B._bed_arrays = lambda pre, grains: (bed.x_m, bed.y_m, bed.r_m, bed.m_kg,
                                     bed.config.width_m, float(bed.surface_y_m))
if {clock!r} == "cpu":  # bench() times its steps with perf_counter
    import time, types
    B.time = types.SimpleNamespace(perf_counter=time.process_time)
pre = get_preset("paper")
pre = dataclasses.replace(pre, model=dataclasses.replace(pre.model, tangential={tang!r}))
print(json.dumps(B.bench(steps={steps}, threads={threads}, preset=pre)))
"""


def _run(tree: Path, threads: int, steps: int, tangential: str, clock: str) -> dict:
    code = _CHILD.format(tree=str(tree), bed=str(BED), tang=tangential, steps=steps,
                         threads=threads, clock=clock)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tree)
    if out.returncode != 0:
        raise SystemExit(f"ab_bench: the run in {tree} failed: "
                         f"{out.stderr.strip().splitlines()[-1]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--tangential", choices=("viscous", "spring"), default="viscous")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    args = ap.parse_args(argv)
    for tree in (args.old, args.new):
        if not (tree / "simulate" / "__init__.py").is_file():
            print(f"ab_bench: {tree} holds no simulate package; give a checkout's root.",
                  file=sys.stderr)
            return 2
    for t in args.threads:
        old, new = [], []
        for k in range(args.runs):
            a = _run(args.old.resolve(), t, args.steps, args.tangential, args.clock)
            b = _run(args.new.resolve(), t, args.steps, args.tangential, args.clock)
            old.append(a["ns_per_particle_step"])
            new.append(b["ns_per_particle_step"])
            print(f"threads {t} run {k + 1}: old {old[-1]:7.1f}  new {new[-1]:7.1f} ns "
                  f"(rebuilds {a['neighbor_rebuilds']} / {b['neighbor_rebuilds']})")
        mo, mn = statistics.median(old), statistics.median(new)
        ratios = sorted(b / a for a, b in zip(old, new, strict=True))
        print(f"threads {t} median: old {mo:.1f}  new {mn:.1f} ns per particle-step "
              f"({args.clock} clock), new / old = {mn / mo:.3f}; alternate pairs "
              f"{ratios[0]:.3f}-{ratios[-1]:.3f}, median {statistics.median(ratios):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
