"""A self-contained HTML report: this data against the simulation and the paper.

:func:`write_report` (the ``granimpact report`` command) analyses experiments
and simulations with :func:`compare.analysis.analyse`, writes what
``compare`` writes, and ``index.html`` with the figures embedded (base64
PNG), the headline table against the paper's numbers (Pica Ciamarra et al.,
PRL 92, 194301, 2004), every fit with its window and uncertainty, and the
reason of every fit that could not be made. The page needs no other file.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from pathlib import Path

import numpy as np

from compare._runs import load_inputs
from compare.analysis import PAPER, Comparison, analyse, write_outputs
from granimpact import constants as C
from granimpact.errors import InputError
from granimpact.formats import atomic_path, check_out_dir, tool_version

_CSS = """
body{font-family:Georgia,'DejaVu Serif',serif;max-width:62rem;margin:2rem auto;padding:0 1rem;
color:#222;line-height:1.45}
h1{font-size:1.6rem;margin-bottom:.2rem}h2{font-size:1.2rem;border-bottom:1px solid #ccc;
margin-top:2rem}h3{font-size:1rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.85rem}
th,td{border:1px solid #ccc;padding:.25rem .5rem;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums}
.fail{color:#a00}.ok{color:#060}.muted{color:#666;font-size:.85rem}
figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85rem;color:#444}
"""

# Records script errors and checks every image once the page has loaded; the
# browser test reads the result from #page-status.
_SCRIPT_HEAD = """<script>
window.__errors=[];
window.addEventListener('error',function(e){window.__errors.push(String(e.message||e));
var s=document.getElementById('page-status');if(s){s.setAttribute('data-errors',
window.__errors.join(' | '));}});
</script>"""
_SCRIPT_TAIL = """<script>
window.addEventListener('load',function(){var im=document.images,bad=[];
for(var i=0;i<im.length;i++){if(!im[i].complete||im[i].naturalWidth===0){bad.push(im[i].alt);}}
var s=document.getElementById('page-status');s.setAttribute('data-images',String(im.length));
s.setAttribute('data-broken',bad.join(','));s.setAttribute('data-errors',
window.__errors.join(' | '));s.setAttribute('data-loaded','yes');});
</script>"""


def _e(x) -> str:
    return html.escape(str(x))


def _fmt(x, digits=3) -> str:
    if x is None:
        return "-"
    try:
        x = float(x)
    except (TypeError, ValueError):
        return _e(x)
    if not math.isfinite(x):
        return "-"
    if x == 0:
        return "0"
    if 10**digits <= abs(x) < 1e7:  # 102, not 1e+02: whole numbers in full
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def _pm(v, e, digits=3, scale=1.0) -> str:
    """``v +- e``: the error to two significant digits, the value to the same place."""
    if v is None or not np.isfinite(v):
        return "-"
    if e is None or not np.isfinite(e):
        return _fmt(v * scale, digits)
    v, e = v * scale, e * scale
    if e > 0 and 1e-6 <= abs(e) < 1e7 and abs(v) < 1e7:
        decimals = max(0, 1 - math.floor(math.log10(e)))
        return f"{v:.{decimals}f} &plusmn; {e:.{decimals}f}"
    return f"{_fmt(v, digits)} &plusmn; {_fmt(e, 2)}"


def _table(head, rows) -> str:
    h = "".join(f"<th>{c}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _fit_cell(fit) -> str:
    if not fit:
        return f'<span class="fail">not made: {_e(fit.reason)}</span>'
    parts = []
    for k, v in fit.params.items():
        if isinstance(v, (int, float, np.floating)):
            parts.append(f"{_e(k)} = {_pm(v, fit.errors.get(k), 4)}")
    return "; ".join(parts)


def _window(fit) -> str:
    if fit.window is None:
        return "-"
    return f"{_fmt(fit.window[0], 4)}&ndash;{_fmt(fit.window[1], 4)} {_e(fit.window_unit)}"


def _mean_sd(vals):
    v = np.array([x for x in vals if x is not None and np.isfinite(x)], float)
    if len(v) == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else math.nan


def _paper_pm(value_err) -> str:
    """A paper's value with its error, as the paper prints it."""
    v, e = value_err
    return f"{v:g} &plusmn; {e:g}"


def _headline(comp: Comparison) -> str:
    src = {"tracking": "experiment", "simulation": "simulation"}
    cols = [s for s in ("tracking", "simulation") if any(r.run.source == s for r in comp.runs)]
    rows = []

    def add(label, per_source, paper):
        rows.append([label] + [per_source(s) for s in cols] + [paper])

    def alpha(s):
        f = comp.alpha_by_source.get(s)
        return _pm(f.get("alpha_s_per_cm"), f.err("alpha_s_per_cm"), 3) if f else (
            f'<span class="fail">{_e(f.reason)}</span>' if f is not None else "-")

    add("alpha (s/cm), a = alpha v0 g", alpha, _paper_pm(C.ALPHA_S_PER_CM))

    def tstop(s):
        f = comp.alpha_by_source.get(s)
        return _pm(f.get("t_stop_s"), f.err("t_stop_s"), 3) if f else "-"

    add("1/(alpha g) (s)", tstop, f"&asymp; {C.STOPPING_TIME_S:g}, independent of v0")

    def measured(s):
        m, sd = _mean_sd([r.stopping.get("t_stop_s") for r in comp.runs if r.run.source == s])
        return _pm(m, sd, 3) + " (mean &plusmn; sd of runs)" if np.isfinite(m) else "-"

    add("measured stopping time, v &lt; 0.05 v0 (s)", measured,
        f"&asymp; {C.STOPPING_TIME_S:g}")

    def det(key):
        def f(s):
            m, sd = _mean_sd([getattr(r.regimes, key) for r in comp.runs if r.run.source == s])
            return _pm(m, sd, 3) if np.isfinite(m) else "-"
        return f

    add("end of impact, detected (s)", det("detected_impact_end_s"), f"&asymp; {C.IMPACT_END_S:g}")
    add("start of collapse, detected (s)", det("detected_collapse_s"),
        f"&asymp; {C.COLLAPSE_S:g}")

    def beta(s):
        r = comp.run_nearest(PAPER["beta_v0_m_s"], s)
        if r is None:
            return "-"
        w = r.spectrum["whittle"]
        nat = r.spectrum_native["whittle"] if r.spectrum_native else None
        own = (f"; at its own {r.spectrum_native['rate_hz']:.0f} Hz: "
               f"{_fmt(nat['beta'])} [{_fmt(nat.stats['beta_lo'])}, "
               f"{_fmt(nat.stats['beta_hi'])}], {_window(nat)}" if nat else "")
        if not w:
            return f'<span class="fail">{_e(w.reason)}</span>{own}'
        note = f' <span class="fail">({_e(w.stats["note"])})</span>' if w.stats.get("note") else ""
        return (f"{_fmt(w['beta'])} [{_fmt(w.stats['beta_lo'])}, {_fmt(w.stats['beta_hi'])}] "
                f"({_e(r.label)}, {_window(w)}){note}{own}")

    add("drag spectrum exponent beta, 95% interval", beta,
        f"{_paper_pm(C.BETA)} (v0 = {C.BETA_V0_M_S * 100:g} cm/s, "
        f"{C.IMPACT_END_S:g}&ndash;{C.COLLAPSE_S:g} s)")

    def force(s):
        r = comp.run_nearest(PAPER["beta_v0_m_s"], s)
        if r is None:
            return "-"
        f = r.mean_force
        if not f:
            return f'<span class="fail">{_e(f.reason)}</span>'
        return f"{_pm(f['F_N'], f.err('F_N'))} ({_e(r.label)})"

    add(f"mean force on the projectile, {C.FORCE_WINDOW_S[0]:.3f}&ndash;"
        f"{C.FORCE_WINDOW_S[1]:.3f} s (N)", force,
        f"{C.MEAN_FORCE_N:g} (v0 = {C.BETA_V0_M_S * 100:g} cm/s)")
    fa = comp.forces

    def fstar(s):
        if s != "simulation":
            return "-"
        if not fa:
            return f'<span class="fail">{_e(fa.reason)}</span>'
        out = []
        for key, label in (("inflection", "inflection"), ("ks", "KS threshold")):
            f = fa.slope[key]
            out.append(f"{label}: " + (_pm(f["slope_mN_s_per_cm"], f.err("slope_mN_s_per_cm"))
                                       if f else f'<span class="fail">{_e(f.reason)}</span>'))
        return "; ".join(out)

    add("F* against v0, slope (mN s/cm)", fstar, _paper_pm(C.FSTAR_SLOPE_MN_S_PER_CM))

    def same(s):
        if s != "simulation" or not fa:
            return "-"
        f = fa.same_distribution
        if not f:
            return f'<span class="fail">{_e(f.reason)}</span>'
        verdict = "same distribution" if f.stats["same"] else "different"
        return (f"{_e(f.name)}: KS p = {_fmt(f.stats['ks_p'])}, AD p = "
                f"{_fmt(f.stats['ad_p'])} ({verdict})")

    add("P(F) during penetration", same, "time invariant")
    return _table(["quantity"] + [src[s] for s in cols] + ["paper"], rows)


def _clock_cell(run) -> str:
    """The run's clock shift in ms (its own time of the surface crossing), or why it has none."""
    if run.clock_reason:
        return f'<span class="fail">none: {_e(run.clock_reason)}</span>'
    return f"{run.t_shift_s * 1e3:+.3f}"


def _runs_table(comp: Comparison) -> str:
    rows = []
    for r in comp.runs:
        p = r.penetration
        w = r.spectrum["whittle"]
        fl = p.flatness
        flat = (f"slope {_fmt(fl['slope_m_s3'] * 100)} cm/s&sup3;, p = {_fmt(fl.stats['p_value'])}"
                + (" (flat)" if fl.stats["flat"] else " (not flat)")) if fl else (
            f'<span class="fail">{_e(fl.reason)}</span>')
        rows.append([
            _e(r.label), _e(r.run.source), _fmt(r.run.v0_m_s * 100, 4), _clock_cell(r.run),
            _pm(p.decel_m_s2, p.decel_err_m_s2, 4, 100) if p else
            f'<span class="fail">{_e(p.reason)}</span>',
            _window(p.parabola), flat,
            (f"{_fmt(w['beta'])} [{_fmt(w.stats['beta_lo'])}, {_fmt(w.stats['beta_hi'])}]"
             if w else f'<span class="fail">{_e(w.reason)}</span>'),
            _pm(r.stopping.get("t_stop_s"), None, 3) if r.stopping else
            f'<span class="fail">{_e(r.stopping.reason)}</span>',
            _fmt(r.stopping.get("depth_m") * 100, 3),
        ])
    return _table(["run", "source", "v0 (cm/s)", "t = 0 shift (ms)",
                   "deceleration (cm/s&sup2;)", "window",
                   "flatness of a(t)", "beta [95%]", "stopping time (s)", "depth (cm)"], rows)


def _laws_table(comp: Comparison) -> str:
    rows = []
    for r in comp.runs:
        for k, f in r.force_laws.items():
            rows.append([_e(r.label), _e(k), _window(f), _fit_cell(f),
                         _fmt(f.stats.get("aic"), 6) if f else "-",
                         _fmt(f.stats.get("delta_aic"), 3) if f else "-",
                         _fmt(f.stats.get("rms_m", math.nan) * 100, 3) if f else "-"])
    return _table(["run", "law", "window", "parameters (SI)", "AIC", "&Delta;AIC",
                   "rms residual (cm)"], rows)


def _all_fits(comp: Comparison) -> str:
    parts = []
    rows = []
    for src in comp.alpha_by_source:
        for f in (comp.alpha_by_source[src], comp.depth_by_source[src]):
            rows.append([f"every {_e(src)} run", _e(f.name), _window(f), str(f.n),
                         _fit_cell(f)])
    fa = comp.forces
    if fa:
        for v, d in fa.fstar.items():
            for f in d.values():
                rows.append([f"forces, v0 = {v * 100:.0f} cm/s", _e(f.name), _window(f),
                             str(f.n), _fit_cell(f)])
        for f in fa.slope.values():
            rows.append(["forces", _e(f.name), _window(f), str(f.n), _fit_cell(f)])
        f = fa.same_distribution
        rows.append(["forces", _e(f.name), _window(f), str(f.n), _fit_cell(f)
                     + (f"; KS p = {_fmt(f.stats['ks_p'])}, AD p = {_fmt(f.stats['ad_p'])}"
                        if f else "")])
    else:
        rows.append(["forces", "force distributions", "-", "0",
                     f'<span class="fail">not made: {_e(fa.reason)}</span>'])
    for r in comp.runs:
        for f in r.fit_results():
            rows.append([_e(r.label), _e(f.name), _window(f), str(f.n), _fit_cell(f)])
    parts.append(_table(["data", "fit", "window", "points", "result (one-sigma errors)"], rows))
    return "".join(parts)


def html_page(title: str, body: str) -> str:
    """A self-contained report page: the toolkit's style, ``title`` as heading, then ``body``.

    Every page the toolkit writes (the compare report, a sweep's, a calibration's) goes
    through it, so that they look alike and the browser test's status checks run in each.
    """
    when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(title)}</title><style>{_CSS}</style>{_SCRIPT_HEAD}</head>
<body><div id="page-status" hidden></div>
<h1>{_e(title)}</h1>
<p class="muted">granimpact {_e(tool_version())}, {when}. Reference: M. Pica Ciamarra et al.,
Phys. Rev. Lett. 92, 194301 (2004).</p>
{body}
{_SCRIPT_TAIL}</body></html>
"""


def _figures(comp: Comparison) -> str:
    out = []
    for name, fig in comp.figures.items():
        if fig:
            data = base64.b64encode(Path(fig.png).read_bytes()).decode("ascii")
            out.append(f'<figure><img alt="{_e(name)}" src="data:image/png;base64,{data}">'
                       f"<figcaption>{_e(fig.caption)}</figcaption></figure>")
        else:
            out.append(f'<p class="fail">{_e(name)} not drawn: {_e(fig.reason)}</p>')
    return "".join(out)


def render_html(comp: Comparison, *, title: str = "Projectile impact: data against the paper"
                ) -> str:
    """The report page for a :class:`~compare.analysis.Comparison` with figures drawn."""
    s = comp.settings
    def mass(r):
        if r.run.meta.get("projectile_mass_source") != "given":
            return ""
        return f", projectile mass {r.run.meta['projectile_mass_kg'] * 1e3:.4g} g given"

    inputs = "".join(f"<li>{_e(r.name)} ({_e(r.run.source)}, v0 = {r.run.v0_m_s * 100:.1f} "
                     f"cm/s{_e(mass(r))}): <code>{_e(r.run.path)}</code></li>"
                     for r in comp.runs)
    win = (f"{_fmt(s['impact_end_s']) if s['impact_end_s'] is not None else 'detected'}"
           f"&ndash;{_fmt(s['collapse_s']) if s['collapse_s'] is not None else 'detected'} s")
    return html_page(title, f"""<p class="muted">Files are SI; the page shows the paper's units.</p>
<h2>Inputs</h2><ul>{inputs}</ul>
<p class="muted">Clock: t = 0 where the projectile's bottom first reaches the mean bed
surface (y = 0), for experiment and simulation alike. Tracking puts its t = 0 there already;
the simulator puts it at the first contact with a grain, earlier on a rough bed, so each
run's times (trajectory, snapshots, contacts) are shifted by its own crossing time, listed
under Runs as the t = 0 shift.</p>
<p class="muted">Penetration window for every fit: {win}. Spectra: {_e(s['spectrum_quantity'])}
at a common rate of {_fmt(s['spectrum_rate_hz'], 5)} Hz, multitaper (DPSS, NW = 4), Whittle
fit of A f<sup>-&beta;</sup> + C (the floor only when a likelihood-ratio test asks for it).
Deceleration errors: white noise in y (tracking) plus the drag's fluctuations, both measured
on the polynomial modes of degree 3&ndash;6 that the parabola leaves; right when the drag's
memory is shorter than a sixth of the window.</p>
<h2>Headline: this data against the paper</h2>{_headline(comp)}
<h2>Runs</h2>{_runs_table(comp)}
<h2>Figures</h2>{_figures(comp)}
<h2>Beyond the paper: force laws compared by AIC</h2>
<p class="muted">Constant deceleration z'' = -a; Katsuragi&ndash;Durian m z'' = m g &minus;
m z'&sup2;/d1 &minus; k z; Poncelet m z'' = m g &minus; b z'&sup2; &minus; f0; each integrated
from the window's start with free initial depth and speed and fitted to y(t). Lowest AIC is
best (&Delta;AIC = 0); AIC takes the residuals as independent.</p>{_laws_table(comp)}
<h2>Every fit</h2>{_all_fits(comp)}""")


def write_report(experiments, *, sim=(), out, **options) -> Path:
    """Analyse experiments and simulations, draw the figures, write ``OUT/index.html``.

    Parameters
    ----------
    experiments : sequence of str or Path
        Trajectory CSVs of the experiments, or a lab's own tables of depths
        (``units`` and ``v0_m_s`` among the options, as :func:`compare.analysis.analyse`);
        run folders are accepted too.
    sim : sequence of str or Path, keyword-only
        Simulation run folders to overlay.
    out : str or Path, keyword-only
        Output folder: ``index.html`` plus what :func:`compare.compare_runs` writes.
    **options
        As :func:`compare.analysis.analyse`.

    Returns
    -------
    Path
        ``OUT/index.html``.

    Raises
    ------
    InputError
        Bad input, as :func:`compare.analysis.analyse`; no experiment given.

    See Also
    --------
    granimpact.report : the ``granimpact report`` command, which can also run a
        matching simulation for each experiment first (``simulate=True``).
    """
    experiments = list(experiments) if not isinstance(experiments, (str, Path)) else [
        experiments]
    if not experiments:
        raise InputError("empty selection: name at least one experiment trajectory.")
    out = check_out_dir(out)
    runs = load_inputs(experiments, units=options.pop("units", None),
                       v0_m_s=options.pop("v0_m_s", None))
    sims = load_inputs(list(sim)) if sim else []
    comp = analyse(runs + sims, **options)
    write_outputs(comp, out, figures=True)
    page = out / "index.html"
    with atomic_path(page) as tmp:
        tmp.write_text(render_html(comp), encoding="utf-8")
    return page
