"""The sweep's report page: the paper's table beside the ensemble's, every run's alpha.

:func:`write_ensemble_report` (the ``granimpact reproduce`` command's output)
analyses a sweep (:func:`compare.ensemble.analyse_sweep`) and writes, into one
folder, ``index.html`` (self-contained: figures embedded), ``ensemble.json``,
``runs.csv`` (one row per run) and ``figures/``: the paper's figures drawn
from the whole ensemble (:func:`compare.figures.draw_all`) and the run-to-run
spread (each run's alpha against v0, and a against v0 with the fitted line).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np

from compare.analysis import PAPER
from compare.ensemble import Ensemble, analyse_sweep
from compare.figures import STYLE, Figure, _new, _save, draw_all
from compare.report import _e, _figures, _fmt, _pm, _table, html_page
from granimpact.formats import atomic_path, check_out_dir, write_json


def _spread_figure(ens: Ensemble, folder: Path) -> Figure:
    """Each run's a / (v0 g) and deceleration against v0, drawn as the paper's figures are."""
    runs = ens.runs
    if runs.empty:
        return Figure("spread", False, reason="no finished run")
    with matplotlib.rc_context(STYLE):
        return _draw_spread(ens, runs, folder)


def _draw_spread(ens: Ensemble, runs, folder: Path) -> Figure:
    fig = _new(8.0, 3.4)
    ax1, ax2 = fig.subplots(1, 2)
    v = runs["v0_m_s"].to_numpy(float) * 100
    ax1.plot(v, runs["alpha_s_per_cm"] * 1e3, "o", mfc="none", label="each run")
    pv = ens.per_v0
    ax1.errorbar(pv["v0_m_s"] * 100, pv["alpha_s_per_cm_mean"] * 1e3,
                 yerr=pv["alpha_s_per_cm_sem"] * 1e3, fmt="s", color="k", capsize=3,
                 label="mean +- s.e.")
    pa, pe = PAPER["alpha_s_per_cm"]
    ax1.axhspan((pa - pe) * 1e3, (pa + pe) * 1e3, color="0.8", label="paper")
    if ens.alpha:
        a, ae = ens.alpha["alpha_s_per_cm"], ens.alpha.err("alpha_s_per_cm")
        ax1.axhline(a * 1e3, color="C1", label="fit over runs")
        ax1.axhspan((a - ae) * 1e3, (a + ae) * 1e3, color="C1", alpha=0.2)
    ax1.set(xlabel="v0 (cm/s)", ylabel="a / (v0 g)  (10$^{-3}$ s/cm)",
            title="each run's alpha")
    ax1.legend(fontsize=8)
    ax2.plot(v, runs["a_m_s2"] * 100, "o", mfc="none", label="each run")
    x = np.linspace(0, v.max() * 1.05, 50)
    ax2.plot(x, pa * x * 981, "k--", lw=1, label="paper: alpha v0 g")
    if ens.alpha:
        ax2.plot(x, ens.alpha["alpha_s_per_cm"] * x * 981, color="C1", label="fit over runs")
    ax2.set(xlabel="v0 (cm/s)", ylabel="a (cm/s$^2$)", title="deceleration in 0.02-0.15 s")
    ax2.legend(fontsize=8)
    return _save(fig, folder, "spread", "The run-to-run spread: each run's a / (v0 g), the "
                 "mean per speed with its standard error, the fit a = alpha v0 g over every "
                 "run (band: its error) and the paper's alpha (grey band); right, each run's "
                 "deceleration against v0.")


def _value(row) -> str:
    v, e = row["sweep"], row["sweep_err"]
    if v is None or not np.isfinite(v):
        return f'<span class="fail">not made: {_e(row["note"])}</span>' if row["note"] else "-"
    return _pm(v, e, 3)


def _paper(row) -> str:
    if row["paper"] is None:
        return "time invariant" if row["key"] == "same_distribution" else "-"
    return _pm(row["paper"], row["paper_err"], 3) if row["paper_err"] else _fmt(row["paper"])


def _headline(ens: Ensemble) -> str:
    rows = []
    for r in ens.table():
        dev = r["sigma_from_paper"]
        rel = r["relative_to_paper"]
        off = "-"
        if r["paper"] and np.isfinite(rel):
            off = f"{rel * 100:+.0f}%" + (f" ({dev:+.1f} &sigma;)" if np.isfinite(dev) else "")
        rows.append([_e(r["quantity"]), _paper(r), _value(r), str(r["runs"]), off,
                     _e(r["note"])])
    return _table(["quantity", "paper", "this sweep (&plusmn; s.e. from the runs)", "runs",
                   "sweep against paper", "note"], rows)


_PER_V0_COLS = (("a_m_s2", "a (cm/s&sup2;)", 100), ("alpha_s_per_cm", "a/(v0 g) (s/cm)", 1),
                ("t_stop_s", "stopping time (s)", 1), ("depth_m", "depth at stop (cm)", 100),
                ("final_depth_m", "final depth (cm)", 100), ("beta", "beta", 1),
                ("mean_force_N", "force, 0.100&ndash;0.108 s (N)", 1),
                ("relative_change", "relative change of a", 1))


def _per_v0(ens: Ensemble) -> str:
    rows = []
    for _, r in ens.per_v0.iterrows():
        rows.append([_fmt(r["v0_m_s"] * 100, 4), str(int(r["runs"]))]
                    + [_pm(r[f"{c}_mean"], r[f"{c}_sem"], 3, k) for c, _, k in _PER_V0_COLS])
    return _table(["v0 (cm/s)", "runs"] + [h for _, h, _ in _PER_V0_COLS], rows)


def _fstar(ens: Ensemble) -> str:
    fa = ens.comparison.forces
    if not fa:
        return f'<p class="fail">No force distributions: {_e(fa.reason)}</p>'
    rows = []
    for v, d in fa.fstar.items():
        f, t = d["inflection"], d["tail"]
        rows.append([_fmt(v * 100, 4), str(len(fa.groups[v].runs)),
                     _pm(f.get("F_star_N"), f.err("F_star_N"), 3, 1e3) if f else
                     f'<span class="fail">{_e(f.reason)}</span>',
                     _fmt(t.get("F_min_N") * 1e3) if t else "-",
                     _fmt(t.get("F0_N") * 1e3) if t else "-"])
    return _table(["v0 (cm/s)", "runs pooled", "F* inflection (mN)", "KS tail start (mN)",
                   "tail scale F0 (mN)"], rows)


def _runs(ens: Ensemble) -> str:
    rows = []
    for _, r in ens.runs.sort_values(["v0_m_s", "seed"]).iterrows():
        rows.append([_e(r["name"]), _fmt(r["v0_m_s"] * 100, 4), str(r["seed"]),
                     _pm(r["a_m_s2"], r["a_err_m_s2"], 3, 100), _fmt(r["alpha_s_per_cm"], 3),
                     _fmt(r["t_stop_s"], 3), _fmt(r["depth_m"] * 100, 3),
                     _fmt(r["final_depth_m"] * 100, 3), _fmt(r["beta"], 3),
                     _fmt(r["mean_force_N"], 3), _fmt(r["flat_p"], 2),
                     _fmt(r["wall_s"], 3)])
    return _table(["run", "v0 (cm/s)", "seed", "a (cm/s&sup2;)", "a/(v0 g) (s/cm)",
                   "stopping time (s)", "depth (cm)", "final depth (cm)", "beta",
                   "force (N)", "flatness p", "wall (s)"], rows)


def render_ensemble_html(ens: Ensemble, *, title: str = "The paper's table from a sweep"
                         ) -> str:
    """The report page of an :class:`~compare.ensemble.Ensemble` with its figures drawn
    (``ens.comparison.figures``)."""
    s = ens.sweep
    st = s.get("settings", {})
    sp = ens.spread
    c = s.get("counts", {})
    missing = "".join(f"<li>{_e(e['key'])} (v0 = {_fmt(e['v0_m_s'])} m/s, seed {e['seed']}): "
                      f"{_e(e['state'])}{': ' + _e(e['error']) if e.get('error') else ''}</li>"
                      for e in s.get("not_finished", []))
    contact = ", ".join(f"{k} = {_fmt(st[k])}" for k in ("k_N_per_m", "gamma_n_per_s",
                                                          "gamma_s_per_s", "mu")
                        if st.get(k) is not None) or "the preset's (the paper's)"
    spread = (f"Each run's own a/(v0 g): {_pm(sp['mean'], sp['sem'], 3)} s/cm (mean &plusmn; "
              f"s.e. of {sp['n']} runs), run-to-run standard deviation "
              f"{_fmt(sp['sd'], 3)} s/cm ({_fmt(sp['cv'] * 100, 2)}%): a 5% alpha needs "
              f"about {sp['runs_for_5pct']} runs." if sp["n"] > 1 and math.isfinite(sp["cv"])
              else "One run: no spread.")
    return html_page(title, f"""<p class="muted">Sweep <code>{_e(s.get('folder'))}</code>:
{c.get('finished', 0)} run(s) finished of {sum(c.values()) if c else 0}; preset
{_e(st.get('preset'))}, {_fmt(st.get('duration_s'))} s after impact, time step
{_fmt(st.get('dt_s'))} s, contact parameters {_e(contact)}; run on {_e(s.get('scheduler'))}.
</p>
{'<h2>Runs not finished</h2><ul>' + missing + '</ul>' if missing else ''}
<h2>The paper's table beside the sweep's</h2>
<p class="muted">Each sweep value is a statistic over runs, with its standard error from the
run-to-run spread and the number of runs behind it. alpha is the slope of a = alpha v0 g
through the origin over every run, unweighted, so that its error comes from the runs' scatter
about the line. Forces and P(F) are taken on each run's own clock shifted to t = 0 where the
projectile's bottom reaches the mean bed surface.</p>
{_headline(ens)}
<h2>Run-to-run spread</h2><p>{spread}</p>
<h2>Per impact speed (mean &plusmn; s.e. over runs)</h2>{_per_v0(ens)}
<h2>Force distributions: F* per impact speed</h2>{_fstar(ens)}
<h2>Every run</h2>{_runs(ens)}
<h2>Figures</h2>{_figures(ens.comparison)}""")


def write_ensemble_report(sweep_dir, *, out, progress: bool | None = None,
                          **options) -> Path:
    """Analyse a sweep and write ``OUT/index.html``, ``ensemble.json``, ``runs.csv``, figures.

    Parameters
    ----------
    sweep_dir : path
        A sweep folder.
    out : path
        Output folder.
    progress : bool, optional
    **options
        As :func:`compare.analysis.analyse`.

    Returns
    -------
    Path
        ``OUT/index.html``.
    """
    out = check_out_dir(out)
    ens = analyse_sweep(sweep_dir, progress=progress, **options)
    out.mkdir(parents=True, exist_ok=True)
    figs = {"spread": _spread_figure(ens, out / "figures")}
    figs.update(draw_all(ens.comparison, out / "figures"))
    ens.comparison.figures = figs
    with atomic_path(out / "runs.csv") as tmp:
        ens.runs.to_csv(tmp, index=False, float_format="%.8g")
    write_json(out / "ensemble.json", ens.summary())
    page = out / "index.html"
    with atomic_path(page) as tmp:
        tmp.write_text(render_ensemble_html(ens), encoding="utf-8")
    return page
