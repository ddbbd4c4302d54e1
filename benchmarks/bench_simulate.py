"""Simulator speed: ns per particle-step against threads and bed size.

Usage::

    .venv/bin/python benchmarks/bench_simulate.py [--steps 2000] [--out FILE.json]

Runs ``simulate.bench`` (the paper bed with the projectile moving through it)
on 1 and 2 threads, and on beds of 2,000 to 60,000 grains (the shipped paper
bed cut, or tiled side by side). Each configuration runs in a fresh process
so thread settings and caches do not leak between them. Prints one JSON line
per configuration and a table; record the table in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CODE = ("import json, simulate; print(json.dumps(simulate.bench(steps={steps}, threads={threads}, "
        "grains={grains})))")


def one(steps, threads, grains):
    out = subprocess.run([sys.executable, "-c", CODE.format(steps=steps, threads=threads,
                                                            grains=grains)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--sizes", default="2000,7500,15000,30000,60000")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rows = []
    for threads in (1, 2):
        for grains in (int(g) for g in args.sizes.split(",")):
            res = one(args.steps, threads, None if grains == 15000 else grains)
            res["grains_requested"] = grains
            print(json.dumps(res), flush=True)
            rows.append(res)
    print("\n| threads | particles | ns / particle-step | wall s |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['threads']} | {r['particles']} | {r['ns_per_particle_step']:.1f} | "
              f"{r['wall_s']:.2f} |")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
