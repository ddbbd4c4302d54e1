"""The alpha investigation's experiments (docs/reproduction.md): sweeps that change one thing.

Each experiment is the quick profile's runs (paper bed, 5 us, 0.3 s) at v0 = 1.12, 2.38 and
3.63 m/s on the bed of seed 0 (``SEEDS``; one seed for the CPU time the measurements had),
the same seed as runs of the baseline (the quick sweep), with one change:

- ``symmetric``: normal damping in both phases of a contact (no Heaviside factor), bed and drop;
- ``spring``: the Cundall-Strack tangential spring during the drop (the bed then does not
  creep under the paper's law);
- ``h65``: a bed of the paper's quoted height, 65 d1 at the same area fraction, with fewer
  grains (13,283: 15,000 x 65 / 73.4, in the paper's 84:16 mix) in the paper's 225 d1 box;
- ``wide``: 15,000 grains in a box 254 d1 wide, which stand 65 d1 tall (and put the walls
  further from the projectile).

Usage: ``python benchmarks/alpha_experiments.py [--workers N] OUT NAME [NAME ...]``; each
writes the sweep
folder ``OUT/NAME`` (resumed if there), to be read with ``granimpact reproduce OUT/NAME``.
``python benchmarks/alpha_experiments.py table OUT BASELINE_SWEEP`` prints each experiment's
alpha, per-run a / (v0 g), stopping time, bed height and force at 2.38 m/s beside the
baseline's runs on the same seeds and speeds.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import simulate
from granimpact import constants as C
from granimpact.sweep import execute, run_config, settings_of

V0 = (1.12, 2.38, 3.63)
SEEDS = (0,)
COMMON = dict(duration_s=0.3, dt_s=5e-6)
PAPER = simulate.get_preset("paper")
HEIGHT_D1 = 73.4  # the shipped paper bed's height in d1 (docs/simulation.md)


def _preset(name: str, **bed):
    return dataclasses.replace(PAPER, name=name, bed=dataclasses.replace(PAPER.bed, **bed),
                               description=f"alpha experiment {name}")


N = round((C.N_SMALL + C.N_LARGE) * 65 / HEIGHT_D1)
EXPERIMENTS = {
    "symmetric": dict(damping="symmetric"),
    "spring": dict(tangential="spring"),
    "h65": dict(preset=_preset("h65", n_small=round(N * 0.84), n_large=N - round(N * 0.84))),
    "wide": dict(preset=_preset("wide", width_m=round(225 * HEIGHT_D1 / 65) * C.D_SMALL_M)),
}


def main(out, *names, workers=None):
    for name in names:
        kw = {"preset": "paper", **COMMON, **EXPERIMENTS[name]}
        configs = [run_config(v, s, **kw) for v in V0 for s in SEEDS]
        print(f"=== {name}: {len(configs)} runs into {Path(out) / name}", flush=True)
        m = execute(configs, out=Path(out) / name, settings=settings_of(configs[0]),
                    workers=workers, threads=1 if workers else None, progress=False)
        print(f"=== {name}: {m['counts']}", flush=True)


def _runs(folder):
    """Per-run fits (no force distributions: with symmetric damping the grains attract while
    they separate, and P(F) of magnitudes does not exist) of the seeds and speeds here."""
    import pandas as pd

    from compare import load_inputs
    from compare.analysis import analyse_run
    from granimpact.formats import sweep_runs

    paths = [p for e, p in sweep_runs(folder) if e["seed"] in SEEDS
             and round(e["v0_m_s"], 3) in V0]
    rows = []
    for run in load_inputs(paths):
        r = analyse_run(run, force_laws=False)
        v0 = run.v0_m_s
        rows.append({"v0_m_s": v0, "a_m_s2": r.penetration.decel_m_s2,
                     "alpha_s_per_cm": r.penetration.decel_m_s2 / (v0 * 9.81) / 100,
                     "t_stop_s": r.stopping.get("t_stop_s"),
                     "mean_force_N": r.mean_force.get("F_N"),
                     "bed_height_m": run.meta["bed_height_m"],
                     "area_fraction": run.meta["area_fraction"],
                     "width_m": run.meta["container_width_m"]})
    return pd.DataFrame(rows).sort_values("v0_m_s")


def table(out, baseline):
    from compare.fits import fit_alpha

    def line(name, r):
        fit = fit_alpha(r["v0_m_s"], r["a_m_s2"])
        per = "  ".join(f"{v:.2f}: {a:.5f}" for v, a in zip(r["v0_m_s"], r["alpha_s_per_cm"]))
        f238 = r.loc[r["v0_m_s"].round(2) == 2.38, "mean_force_N"]
        stop = "/".join(f"{t:.3f}" for t in r["t_stop_s"])
        print(f"{name:>9}: alpha {fit['alpha_s_per_cm']:.5f} +- "
              f"{fit.err('alpha_s_per_cm'):.5f} s/cm ({fit.n} runs); a/(v0 g) {per}; stop "
              f"{stop} s; F(2.38) {float(f238.mean()):.3f} N; bed "
              f"{r['bed_height_m'].iloc[0] * 100:.1f} cm, phi {r['area_fraction'].iloc[0]:.3f}, "
              f"width {r['width_m'].iloc[0] * 100:.1f} cm", flush=True)

    line("baseline", _runs(baseline))
    for name in EXPERIMENTS:
        folder = Path(out) / name
        from granimpact.formats import sweep_runs

        if not (folder / "sweep.json").exists() or not sweep_runs(folder):
            print(f"{name:>9}: not run (yet)")
            continue
        line(name, _runs(folder))


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[0] == "table":
        table(*args[1:])
    elif args[0] == "--workers":  # --workers N OUT NAME ...: runs at a time, one thread each
        main(*args[2:], workers=int(args[1]))
    else:
        main(*args)
