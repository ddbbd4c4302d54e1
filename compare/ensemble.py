"""A whole sweep against the paper's table: statistics over runs, not over one run.

:func:`analyse_sweep` reads a sweep folder (its manifest and finished run
folders, through :mod:`granimpact.formats`), makes every fit of
:func:`compare.analysis.analyse` for each run, and then the ensemble's own
numbers, each with its uncertainty from the run-to-run spread and the number
of runs behind it:

- alpha: ``a = alpha v0 g`` through the origin over every run, unweighted,
  so that its error comes from the scatter of the runs about the line (not
  from each run's own, much smaller, fit error); beside it each run's own
  ``a / (v0 g)``, their spread, and the runs a 5% alpha would need;
- per impact speed: deceleration, stopping time, depth, final depth, the
  drag spectrum's beta and the mean force in 0.100-0.108 s (mean, standard
  error, number of runs);
- the flatness of the deceleration over the penetration window, tested at each
  speed over its runs (a one-sample t-test of each run's relative change across it);
- the force on the projectile at 2.38 m/s both as the grains' push (the
  ``F_N`` column) and as the net force ``F - m g``;
- P(F, t) at the paper's four times pooled over the runs at each speed, F*
  per speed and its slope against v0 (:func:`compare.analysis.analyse_forces`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from compare import fits
from compare.analysis import PAPER, Comparison, analyse
from granimpact import constants as C
from granimpact.errors import InputError
from granimpact.formats import read_sweep, sweep_runs, to_jsonable, tool_version

TARGET_REL_ERR = 0.05
"""The relative error of alpha the sweep is asked how many runs it needs for."""


def mean_sem(values) -> dict:
    """Mean, standard deviation, standard error and count of the finite ``values``."""
    v = np.array([x for x in values if x is not None and np.isfinite(x)], float)
    n = len(v)
    if n == 0:
        return {"mean": math.nan, "sd": math.nan, "sem": math.nan, "n": 0}
    sd = float(v.std(ddof=1)) if n > 1 else math.nan
    return {"mean": float(v.mean()), "sd": sd, "sem": sd / math.sqrt(n) if n > 1 else math.nan,
            "n": n}


@dataclass
class Ensemble:
    """The analysis of a sweep.

    Attributes
    ----------
    comparison : Comparison
        Every run's fits and the force distributions (:func:`compare.analysis.analyse`).
    runs : pandas.DataFrame
        One row per finished run: ``name``, ``v0_m_s``, ``seed``, ``key``,
        ``a_m_s2``, ``alpha_s_per_cm`` (its own a / (v0 g)), ``t_stop_s``,
        ``depth_m``, ``final_depth_m``, ``beta``, ``mean_force_N``,
        ``net_force_N``, ``flat_p``, ``relative_change``, ``wall_s``.
    alpha : FitResult
        a = alpha v0 g over every run, unweighted (error from the scatter).
    per_v0 : pandas.DataFrame
        Per impact speed: mean, standard error and runs of each quantity.
    flatness : dict
        The ensemble's test of a constant deceleration.
    spread : dict
        The per-run alpha's spread and the runs a 5% alpha needs.
    sweep : dict
        The manifest's settings, counts, and the runs not finished.
    """

    comparison: Comparison
    runs: pd.DataFrame
    alpha: fits.FitResult
    per_v0: pd.DataFrame
    flatness: dict
    spread: dict
    sweep: dict = field(default_factory=dict)

    def nearest_v0(self, v0_m_s: float) -> float:
        v = self.per_v0["v0_m_s"].to_numpy(float)
        return float(v[np.argmin(np.abs(v - v0_m_s))])

    def at(self, v0_m_s: float) -> pd.Series:
        """The per-v0 row of the speed nearest ``v0_m_s``."""
        return self.per_v0.loc[self.per_v0["v0_m_s"] == self.nearest_v0(v0_m_s)].iloc[0]

    def table(self) -> list[dict]:
        """The paper's table beside the sweep's: quantity, paper, sweep, error, runs."""
        a, fa = self.alpha, self.comparison.forces
        rows = [
            _row("alpha_s_per_cm", "alpha, s/cm (a = alpha v0 g)", PAPER["alpha_s_per_cm"],
                 a.get("alpha_s_per_cm"), a.err("alpha_s_per_cm"), a.n),
            _row("t_stop_s", "stopping time 1/(alpha g), s", PAPER["t_stop_s"],
                 a.get("t_stop_s"), a.err("t_stop_s"), a.n),
        ]
        for v in self.per_v0["v0_m_s"]:
            r = self.at(v)
            rows.append(_row(f"t_stop_s@{v:g}", f"measured stopping time at {v * 100:.0f} "
                             "cm/s, s", PAPER["t_stop_s"], r["t_stop_s_mean"],
                             r["t_stop_s_sem"], r["t_stop_s_n"]))
        for v, fl in self.flatness["by_v0"].items():
            rows.append(_row(f"relative_change@{v:g}", "relative change of the deceleration "
                             f"across 0.02-0.15 s at {v * 100:.0f} cm/s (0: constant)",
                             (0.0, None), fl["mean"], fl["sem"], fl["n"],
                             note=f"t-test over runs p = {fl['p_value']:.3g}"))
        b = self.at(PAPER["beta_v0_m_s"])
        rows.append(_row("beta", f"drag spectrum exponent beta at {b['v0_m_s'] * 100:.0f} "
                         "cm/s", PAPER["beta"], b["beta_mean"], b["beta_sem"], b["beta_n"]))
        rows.append(_row("mean_force_N", "grains' force on the projectile, 0.100-0.108 s, at "
                         f"{b['v0_m_s'] * 100:.0f} cm/s, N", PAPER["mean_force_N"],
                         b["mean_force_N_mean"], b["mean_force_N_sem"],
                         b["mean_force_N_n"]))
        rows.append(_row("net_force_N", "net force F - m g over the same window, N",
                         PAPER["mean_force_N"], b["net_force_N_mean"], b["net_force_N_sem"],
                         b["net_force_N_n"]))
        if fa:
            same = fa.same_distribution
            g5 = fa.fig5_group()
            n5 = len(fa.groups[g5].runs) if g5 is not None else 0
            rows.append(_row("same_distribution", f"{same.name}, {g5 * 100:.0f} cm/s "
                             "(time invariant?)", (None, None), same.stats.get("ks_p")
                             if same else math.nan, math.nan, n5,
                             note=(("same distribution" if same.stats["same"] else
                                    "different") + f" (KS p = {same.stats['ks_p']:.3g}, AD p "
                                   f"= {same.stats['ad_p']:.3g})")
                             if same else same.reason))
            sl = fa.slope["inflection"]
            rows.append(_row("fstar_slope_mN_s_per_cm", "F* against v0, slope, mN s/cm "
                             "(inflection)", PAPER["fstar_slope_mN_s_per_cm"],
                             sl.get("slope_mN_s_per_cm"), sl.err("slope_mN_s_per_cm"),
                             int(self.runs.shape[0]), note="" if sl else sl.reason))
        else:
            rows.append(_row("fstar_slope_mN_s_per_cm", "F* against v0, slope, mN s/cm",
                             PAPER["fstar_slope_mN_s_per_cm"], math.nan, math.nan, 0,
                             note=fa.reason))
        return rows

    def summary(self) -> dict:
        """``ensemble.json``."""
        fa = self.comparison.forces
        fstar = {}
        if fa:
            for v, d in fa.fstar.items():
                fstar[str(v)] = {"runs": len(fa.groups[v].runs),
                                 **{k: f.to_dict() for k, f in d.items()}}
        return to_jsonable({
            "schema": 1, "version": tool_version(),
            "conventions": "SI units except *_per_cm (the paper's). Each mean comes with "
                           "its standard error over runs (sem) and the number of runs (n). "
                           "alpha: a = alpha v0 g through the origin over every run, "
                           "unweighted, its error from the runs' scatter.",
            "sweep": self.sweep,
            "table": self.table(),
            "alpha_fit": self.alpha.to_dict(),
            "alpha_per_run": self.spread,
            "flatness": self.flatness,
            "per_v0": self.per_v0.to_dict(orient="records"),
            "fstar": fstar,
            "fstar_slope": {k: f.to_dict() for k, f in fa.slope.items()} if fa else None,
            "same_distribution": fa.same_distribution.to_dict() if fa else None,
            "runs": self.runs.to_dict(orient="records"),
        })


def _row(key, label, paper, value, err, n, note="") -> dict:
    p, pe = paper if isinstance(paper, tuple) else (paper, None)
    dev = math.nan
    if p is not None and value is not None and np.isfinite(value):
        scale = math.hypot(err if err is not None and np.isfinite(err) else 0.0,
                           pe if pe is not None else 0.0)
        dev = (value - p) / scale if scale > 0 else math.nan
    return {"key": key, "quantity": label, "paper": p, "paper_err": pe, "sweep": value,
            "sweep_err": err, "runs": int(n), "sigma_from_paper": dev,
            "relative_to_paper": (value / p - 1) if p and value is not None else math.nan,
            "note": note}


def _run_rows(comp: Comparison, entries: dict) -> pd.DataFrame:
    rows = []
    for r in comp.runs:
        pen, m = r.penetration, r.run.meta
        sweep = m.get("sweep", {})
        mass = m.get("projectile_mass_kg", math.nan)
        f = r.mean_force.get("F_N")
        v0 = r.run.v0_m_s
        fl = pen.flatness
        rows.append({
            "name": r.name, "v0_m_s": v0, "seed": m.get("seed"), "key": sweep.get("key"),
            "a_m_s2": pen.decel_m_s2, "a_err_m_s2": pen.decel_err_m_s2,
            "alpha_s_per_cm": pen.decel_m_s2 / (v0 * C.G_M_S2) / 100 if v0 > 0 else math.nan,
            "t_stop_s": r.stopping.get("t_stop_s"), "depth_m": r.stopping.get("depth_m"),
            "final_depth_m": (r.stopping.stats.get("final_depth_m", math.nan)
                              if r.stopping else float(r.run.trajectory.data["y_m"].iloc[-1])),
            "beta": r.spectrum["whittle"].get("beta"),
            "mean_force_N": f, "net_force_N": f - mass * C.G_M_S2,
            "flat_p": fl.stats.get("p_value", math.nan) if fl else math.nan,
            "relative_change": fl.get("relative_change"),
            "wall_s": entries.get(sweep.get("key"), {}).get("wall_s"),
        })
    return pd.DataFrame(rows)


_PER_V0 = ("a_m_s2", "alpha_s_per_cm", "t_stop_s", "depth_m", "final_depth_m", "beta",
           "mean_force_N", "net_force_N", "relative_change")


def _per_v0(runs: pd.DataFrame) -> pd.DataFrame:
    out = []
    for v, g in runs.groupby(runs["v0_m_s"].round(3)):
        row = {"v0_m_s": float(v), "runs": len(g)}
        for col in _PER_V0:
            s = mean_sem(g[col])
            row.update({f"{col}_mean": s["mean"], f"{col}_sd": s["sd"],
                        f"{col}_sem": s["sem"], f"{col}_n": s["n"]})
        out.append(row)
    return pd.DataFrame(out)


def _flatness(runs: pd.DataFrame) -> dict:
    """The constant-deceleration test at each impact speed, over its runs."""
    by_v0 = {}
    for v, g in runs.groupby(runs["v0_m_s"].round(3)):
        s = mean_sem(g["relative_change"])
        p = math.nan
        if s["n"] > 1 and s["sd"] > 0:
            p = float(stats.ttest_1samp(g["relative_change"].dropna(), 0.0).pvalue)
        by_v0[float(v)] = {**s, "p_value": p,
                           "runs_not_flat_at_5pct": int(np.sum(g["flat_p"].to_numpy(float)
                                                               < 0.05)),
                           "constant": bool(p > 0.05) if np.isfinite(p) else None}
    verdicts = [f["constant"] for f in by_v0.values()]
    return {"by_v0": by_v0,
            "constant": None if None in verdicts else all(verdicts),
            "test": "at each v0, a one-sample t-test over its runs of each run's relative "
                    "change of the deceleration across the penetration window (block slope "
                    "x span / mean, fits.fit_penetration's flatness); 0 means constant"}


def _spread(runs: pd.DataFrame) -> dict:
    s = mean_sem(runs["alpha_s_per_cm"])
    cv = s["sd"] / s["mean"] if s["n"] > 1 and s["mean"] else math.nan
    by_v0 = {}
    for v, g in runs.groupby(runs["v0_m_s"].round(3)):
        by_v0[f"{v:g}"] = mean_sem(g["alpha_s_per_cm"])
    return {**s, "cv": cv, "by_v0": by_v0,
            "runs_for_5pct": math.ceil((cv / TARGET_REL_ERR) ** 2) if np.isfinite(cv) else None,
            "note": "each run's own a / (v0 g); runs_for_5pct: runs whose mean alpha has a "
                    "5% standard error, (sd / mean / 0.05)^2"}


def analyse_sweep(sweep_dir, *, progress: bool | None = None, **options) -> Ensemble:
    """Analyse every finished run of a sweep folder, and the ensemble.

    Parameters
    ----------
    sweep_dir : path
        A sweep folder (``granimpact sweep --out``).
    progress : bool, optional
        Progress bar over the runs.
    **options
        As :func:`compare.analysis.analyse` (regime windows, spectrum settings).

    Returns
    -------
    Ensemble

    Raises
    ------
    InputError
        If the folder is not a sweep, or holds no finished run.
    """
    sweep_dir = Path(sweep_dir)
    manifest = read_sweep(sweep_dir)
    done = sweep_runs(sweep_dir)
    if not done:
        c = manifest.get("counts", {})
        raise InputError(f"{sweep_dir}: the sweep has no finished run yet ({c}); run "
                         "`granimpact sweep` with the same --out to finish it.")
    comp = analyse([p for _, p in done], progress=progress, **options)
    entries = {e["key"]: e for e in manifest["runs"]}
    runs = _run_rows(comp, entries)
    alpha = fits.fit_alpha(runs["v0_m_s"], runs["a_m_s2"])
    alpha = dataclasses.replace(alpha, name="alpha over runs: a = alpha v0 g, unweighted "
                                             "(error from the scatter)")
    info = {"folder": str(sweep_dir), "settings": manifest.get("settings", {}),
            "scheduler": manifest.get("scheduler"), "counts": manifest.get("counts", {}),
            "not_finished": [{k: e.get(k) for k in ("key", "v0_m_s", "seed", "state",
                                                    "error")}
                             for e in manifest["runs"] if e["state"] != "finished"]}
    return Ensemble(comp, runs, alpha, _per_v0(runs), _flatness(runs), _spread(runs), info)
