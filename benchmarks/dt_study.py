"""The time-step study's table (docs/reproduction.md): each step against the paper's 1 us.

Usage: ``python benchmarks/dt_study.py DT_DIR`` where ``DT_DIR/<dt>/`` are sweep folders
(``granimpact sweep --v0 1.12,2.38 --runs 5 --preset paper --dt <dt> --out DT_DIR/<dt>``),
one of them ``1e-6``. For each step it prints alpha (a = alpha v0 g over its runs), and per
run and speed the stopping time, the final depth (y at 0.22 s, the shortest record), the
mean force in 0.100-0.108 s and beta at 2.38 m/s; F* at 1.12 m/s from the forces pooled over
its runs. Each step is set against 1 us seed by seed (the same beds): the mean of the paired
differences, its standard error, and whether it lies within the 1 us ensemble's own
standard error. Writes ``DT_DIR/dt_study.json``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from compare import analyse_sweep
from compare.ensemble import mean_sem
from granimpact.formats import to_jsonable

T_FINAL_S = 0.22


def _per_run(ens):
    rows = {}
    for r in ens.comparison.runs:
        d = r.run.trajectory.data
        y_final = float(np.interp(T_FINAL_S, d["t_s"], d["y_m"]))
        row = ens.runs.loc[ens.runs["name"] == r.name].iloc[0]
        rows[(round(r.run.v0_m_s, 3), int(row["seed"]))] = {
            "alpha_s_per_cm": row["alpha_s_per_cm"], "t_stop_s": row["t_stop_s"],
            "final_depth_m": y_final, "mean_force_N": row["mean_force_N"],
            "beta": row["beta"], "a_m_s2": row["a_m_s2"]}
    return rows


QUANTITIES = (("alpha_s_per_cm", (1.12, 2.38)), ("t_stop_s", (1.12, 2.38)),
              ("final_depth_m", (1.12, 2.38)), ("mean_force_N", (2.38,)), ("beta", (2.38,)))


def main(root):
    root = Path(root)
    steps = sorted((p for p in root.iterdir() if (p / "sweep.json").exists()),
                   key=lambda p: float(p.name))
    data = {}
    for p in steps:
        ens = analyse_sweep(p, force_laws=False, progress=False)
        fa = ens.comparison.forces
        g = min(fa.groups, key=lambda v: abs(v - 1.12)) if fa else None
        fstar = fa.fstar[g]["inflection"] if fa else None
        data[p.name] = {"runs": _per_run(ens), "alpha_fit": ens.alpha,
                        "fstar": (fstar.get("F_star_N"), fstar.err("F_star_N")) if fstar
                        else (math.nan, math.nan),
                        "wall_s": mean_sem(ens.runs["wall_s"])}
    base = data["1e-6"]
    out = {}
    print(f"{'dt':>6} {'quantity':>16} {'v0':>5} {'mean':>10} {'sem':>9} {'n':>2} "
          f"{'paired diff':>12} {'sem':>9} {'within 1us sem':>14}")
    for dt, d in data.items():
        res = {"alpha_fit": [d["alpha_fit"].get("alpha_s_per_cm"),
                             d["alpha_fit"].err("alpha_s_per_cm"), d["alpha_fit"].n],
               "fstar_1.12_N": list(d["fstar"]), "wall_s": d["wall_s"], "rows": []}
        for q, speeds in QUANTITIES:
            for v in speeds:
                keys = sorted(k for k in d["runs"] if k[0] == v)
                s = mean_sem([d["runs"][k][q] for k in keys])
                b = mean_sem([base["runs"][k][q] for k in base["runs"] if k[0] == v])
                pairs = [d["runs"][k][q] - base["runs"][k][q] for k in keys
                         if k in base["runs"]]
                pd_ = mean_sem(pairs)
                within = bool(abs(pd_["mean"]) <= b["sem"]) if dt != "1e-6" else None
                res["rows"].append({"quantity": q, "v0_m_s": v, **s, "paired_diff": pd_,
                                    "base_sem": b["sem"], "within_base_sem": within})
                print(f"{dt:>6} {q:>16} {v:5.2f} {s['mean']:10.5g} {s['sem']:9.2g} "
                      f"{s['n']:2d} {pd_['mean']:12.3g} {pd_['sem']:9.2g} {str(within):>14}")
        a = res["alpha_fit"]
        print(f"{dt:>6} alpha fit {a[0]:.5f} +- {a[1]:.5f} s/cm ({a[2]} runs); F* at 1.12: "
              f"{d['fstar'][0] * 1e3:.2f} +- {d['fstar'][1] * 1e3:.2f} mN; run wall "
              f"{d['wall_s']['mean']:.0f} s")
        out[dt] = res
    (root / "dt_study.json").write_text(json.dumps(to_jsonable(out), indent=1))


if __name__ == "__main__":
    main(*sys.argv[1:])
