"""The paper's figures, from a :class:`compare.analysis.Comparison`.

Pica Ciamarra et al. (PRL 92, 194301, 2004):

- Fig. 1 snapshots of the bed, each grain shaded by its summed normal force,
  with a colour bar;
- Fig. 2 (a) y(t) and (b) v(t), experiment as points and simulation as lines,
  velocities shifted 30 cm/s per run, (c) a/g against v0 with the alpha line
  of each source;
- Fig. 3 (a) the force on the projectile against time with the regime lines,
  the experiment's m (g - a) beside the simulation's when its mass is known,
  (b) the acceleration spectrum with its power-law fit;
- Fig. 4 the vertical force of every grain in contact with the projectile
  against the projectile's depth, the time on the top axis;
- Fig. 5 (a) P(F) at four times, (b) F* against v0.

The paper draws (c) of Figs. 2, 3 and 5 as insets; here they are panels of
their own, so that nothing covers the data. Each figure is written as PNG
and SVG in the paper's units (cm, cm/s, mN), sized to be shown at its
natural size in the report with no text below 8 pt, and checked for text
that overlaps other text or other panels (:func:`layout_overlaps`). A figure
that cannot be drawn is a :class:`Figure` that is false with the reason.

Figures are drawn on :class:`matplotlib.figure.Figure` objects, not through
pyplot: importing this module changes no backend and no global setting.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import EllipseCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure as MplFigure
from matplotlib.patches import Circle
from matplotlib.text import Text

from granimpact import constants as C
from granimpact.formats import atomic_path

#: Matplotlib settings of every figure (applied while it is drawn, then restored).
STYLE = {"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "xtick.labelsize": 8,
         "ytick.labelsize": 8, "legend.fontsize": 8, "figure.dpi": 120, "savefig.dpi": 120}

#: Widest figure, in: at 120 dpi it fits the report's column (62rem) unscaled.
MAX_WIDTH_IN = 8.0

_SIM_STYLE = {"lw": 1.2}
_EXP_STYLE = {"marker": "o", "ms": 3, "mfc": "none", "ls": "none"}


@dataclass(frozen=True)
class Figure:
    """A drawn figure (``paths``: PNG then SVG) or the reason it was not drawn.

    ``figure`` is the drawn :class:`matplotlib.figure.Figure`, kept for
    inspection (tests check its layout).
    """

    name: str
    ok: bool
    paths: tuple = field(default_factory=tuple)
    caption: str = ""
    reason: str = ""
    figure: MplFigure | None = field(default=None, repr=False, compare=False)

    def __bool__(self) -> bool:
        return self.ok

    @property
    def png(self) -> Path | None:
        return self.paths[0] if self.paths else None


def new_figure(width_in: float, height_in: float) -> MplFigure:
    """A constrained-layout figure on its own Agg canvas (no pyplot), at most
    :data:`MAX_WIDTH_IN` wide."""
    fig = MplFigure(figsize=(min(width_in, MAX_WIDTH_IN), height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: MplFigure, folder: Path, name: str) -> tuple:
    """Write ``fig`` as ``FOLDER/NAME.png`` and ``.svg``, each atomically; the two paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        p = folder / f"{name}.{ext}"
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format=ext)
        paths.append(p)
    return tuple(paths)


_new = new_figure


def _save(fig: MplFigure, folder: Path, name: str, caption: str) -> Figure:
    return Figure(name, True, save_figure(fig, folder, name), caption, figure=fig)


def _thin(*arrays, n=3000):
    """Every k-th sample so a line has at most about ``n`` points (figures stay light)."""
    step = max(1, len(arrays[0]) // n)
    return [a[::step] for a in arrays]


def _regime_lines(ax, window):
    if window:
        for t in window:
            ax.axvline(t, color="0.3", ls="-.", lw=0.8)


def _sim_runs(comp, *, need=None):
    runs = [r for r in comp.runs if r.run.is_run_folder]
    if need == "snapshots":
        runs = [r for r in runs if r.run.snapshots]
    if need == "contacts":
        runs = [r for r in runs if r.run.has_contacts]
    return runs


def _nearest(runs, v0):
    return min(runs, key=lambda r: abs(r.run.v0_m_s - v0)) if runs else None


def _force_series(ra):
    """(t, F) of the force of the grains on the projectile, N, or None.

    The simulation's ``F_N``; for a trajectory without it whose projectile
    mass is known (tracked footage with ``projectile_mass_kg``), m (g - a).
    """
    d = ra.run.trajectory.data
    t = d["t_s"].to_numpy()
    if "F_N" in d.columns:
        return t, d["F_N"].to_numpy()
    mass = ra.run.meta.get("projectile_mass_kg")
    if mass:
        return t, float(mass) * (C.G_M_S2 - d["a_m_s2"].to_numpy())
    return None


# --------------------------------------------------------------------------- Fig. 1
def fig1_snapshot(comp, folder, *, times_s=C.FIG1_TIMES_S) -> Figure:
    """Fig. 1: the bed around the projectile at ``times_s``, grains shaded by ``fsum_N``.

    The run nearest the paper's 1.12 m/s with snapshots is drawn, at the
    paper's three times by default (one in each regime). Each time asked is
    shown by the run's snapshot for it (within 2 ms, on the simulation's
    clock or the common one) or, when it has none there, by its nearest
    snapshot, and the panel says so.
    """
    runs = _sim_runs(comp, need="snapshots")
    if not runs:
        return Figure("fig1", False, reason="no simulation run with snapshots among the inputs")
    ra = _nearest(runs, C.FIG5_V0_M_S)
    run = ra.run
    picks = []
    for t in times_s:
        k = run.snapshot_index(t)
        if k is None:  # snap to the nearest recorded snapshot, on the run's own clock
            own = np.array(run.snapshot_times_s) + run.t_shift_s
            k = int(np.argmin(np.abs(own - t)))
        if k not in (p[1] for p in picks):
            picks.append((t, k))
    snaps = [(t, run.snapshots[k].t_s, run.snapshots[k].load()) for t, k in picks]
    ncol = 2 if len(snaps) == 4 else len(snaps)
    nrow = -(-len(snaps) // ncol)
    # one colour scale for every panel: the 98th percentile of the grains drawn
    windows, vmax = [], 0.0
    for _, _, s in snaps:
        half = 6 * 2 * s["proj_r_m"]
        m = np.abs(s["x_m"] - s["proj_x_m"]) < half
        windows.append((half, m))
        if np.any(m):
            vmax = max(vmax, float(np.quantile(s["fsum_N"][m], 0.98)))
    vmax = vmax or 1.0
    norm = Normalize(0, vmax * 1e3)
    cmap = colormaps["Greys"]
    panel = 2.9
    fig = _new(panel * ncol + 1.0, panel * nrow * 0.75 + 0.6)
    axes = fig.subplots(nrow, ncol, squeeze=False).ravel()
    for ax in axes[len(snaps):]:
        ax.set_visible(False)
    for ax, (asked, at, s), (half, m) in zip(axes, snaps, windows, strict=False):
        px, py, pr = s["proj_x_m"], s["proj_y_m"], s["proj_r_m"]
        ec = EllipseCollection(2 * s["r_m"][m] * 100, 2 * s["r_m"][m] * 100, 0, units="xy",
                               offsets=np.column_stack([s["x_m"][m], s["y_m"][m]]) * 100,
                               offset_transform=ax.transData, cmap=cmap, norm=norm,
                               edgecolors="none")
        ec.set_array(np.clip(s["fsum_N"][m], 0, vmax) * 1e3)
        ax.add_collection(ec)
        ax.add_patch(Circle((px * 100, py * 100), pr * 100, color="tab:red", zorder=3))
        ax.set_xlim((px - half) * 100, (px + half) * 100)
        top = max(float(s.get("surface_y_m", py)), py + pr) * 100 + 2
        bottom = max(top - 1.5 * half * 100, -0.5)  # no empty box below the floor
        ax.set_ylim(bottom, top)
        ax.set_aspect("equal")
        own = at + run.t_shift_s  # the snapshot's time on the simulation's clock
        if abs(own - asked) > 2e-3:
            shown = f"asked {asked:g} s:\nnearest snapshot {own:.3g} s"
        elif abs(at - asked) < 1e-6:
            shown = f"t = {asked:g} s"
        else:
            shown = f"t = {asked:g} s ({at:.4f} s from the surface crossing)"
        ax.set_title(shown)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(ScalarMappable(norm, cmap), ax=list(axes[:len(snaps)]), shrink=0.8,
                 label="sum of normal forces on a grain (mN)")
    fig.suptitle(f"{ra.label}")
    return _save(fig, Path(folder), "fig1",
                 f"Fig. 1: snapshots of {ra.label} at the paper's times (or the nearest the run "
                 "took, as the panel says), on the simulation's own clock (t = 0 at first "
                 "contact; in brackets the time from the mean-surface crossing where the two "
                 "differ), each grain shaded by the sum of the normal forces on it (force "
                 "chains); the projectile in red.")


# --------------------------------------------------------------------------- Fig. 2
def fig2_trajectories(comp, folder) -> Figure:
    """Fig. 2: (a) y(t), (b) v(t) of every run with parabola fits, (c) a/g against v0."""
    if not comp.runs:
        return Figure("fig2", False, reason="no run")
    fig = _new(8.0, 6.2)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.7, 1.0))
    ax1 = fig.add_subplot(gs[0, 0])
    ax2 = fig.add_subplot(gs[1, 0], sharex=ax1)
    ax3 = fig.add_subplot(gs[0, 1])
    leg_ax = fig.add_subplot(gs[1, 1])
    leg_ax.axis("off")
    order = sorted(comp.runs, key=lambda r: -r.run.v0_m_s)
    colors = colormaps["viridis"](np.linspace(0, 0.9, len(order)))
    window = None
    handles = []
    for k, (ra, c) in enumerate(zip(order, colors, strict=True)):
        d = ra.run.trajectory.data
        t = d["t_s"].to_numpy()
        y = d["y_m"].to_numpy() * 100
        v = d["v_m_s"].to_numpy() * 100 + 30 * k
        if ra.run.source == "tracking":
            step = max(1, len(t) // 150)
            (h,) = ax1.plot(t[::step], y[::step], color=c, label=ra.label, **_EXP_STYLE)
            ax2.plot(t[::step], v[::step], color=c, **_EXP_STYLE)
        else:
            tt_, y_, v_ = _thin(t, y, v)
            (h,) = ax1.plot(tt_, y_, color=c, label=ra.label, **_SIM_STYLE)
            ax2.plot(tt_, v_, color=c, **_SIM_STYLE)
        handles.append(h)
        pb = ra.penetration.parabola
        if pb:
            window = pb.window
            tt = np.linspace(*pb.window, 100)
            tau = tt - pb["t_c_s"]
            ax1.plot(tt, (pb["y_c_m"] + pb["v_c_m_s"] * tau - 0.5 * pb["decel_m_s2"] * tau**2)
                     * 100, "k--", lw=0.8)
    _regime_lines(ax1, window)
    _regime_lines(ax2, window)
    ax1.invert_yaxis()
    ax1.tick_params(labelbottom=False)
    ax1.set_ylabel("y (cm)")
    ax2.set_ylabel("v + 30 k (cm/s)")
    ax2.set_xlabel("t (s)")
    ax1.set_title("(a) depth", loc="left")
    ax2.set_title("(b) velocity, shifted 30 cm/s per run", loc="left")
    leg_ax.legend(handles=handles, loc="upper left", frameon=False,
                  title="runs (points: experiment)")
    marks = {"tracking": ("o", "k", "experiment"), "simulation": ("D", "none", "simulation")}
    for ra in comp.runs:
        a = ra.penetration.decel_m_s2
        if np.isfinite(a):
            mk, face, _ = marks.get(ra.run.source, ("s", "none", ""))
            ax3.errorbar(ra.run.v0_m_s * 100, a / C.G_M_S2,
                         yerr=ra.penetration.decel_err_m_s2 / C.G_M_S2, fmt=mk, color="k",
                         mfc=face, ms=4)
    vmax = max(r.run.v0_m_s for r in comp.runs) * 110
    lines = []
    for src, fit in comp.alpha_by_source.items():
        if not fit:
            continue
        vv = np.linspace(0, vmax, 10)
        ls = "-" if src == "tracking" else "--"
        ax3.plot(vv, fit["alpha_s_per_cm"] * vv, "k", ls=ls, lw=0.8)
        lines.append(f"{marks.get(src, ('', '', src))[2]} ({ls}): alpha = "
                     f"{fit['alpha_s_per_cm']:.5f} +- {fit.err('alpha_s_per_cm'):.5f} s/cm")
    ax3.set_xlabel("v0 (cm/s)")
    ax3.set_ylabel("a / g")
    ax3.set_title("(c) deceleration against v0", loc="left")
    if lines:
        leg_ax.text(0.0, 0.0, "\n".join(lines), transform=leg_ax.transAxes, va="bottom")
    return _save(fig, Path(folder), "fig2",
                 "Fig. 2: (a) depth y(t), experiment as points and simulation as lines, all "
                 "with t = 0 where the projectile's bottom reaches the mean surface, with "
                 "parabola fits (dashed) over the penetration window (dot-dashed lines); (b) "
                 "velocity, each run shifted by 30 cm/s; (c) a/g against v0 (experiment "
                 "filled circles, simulation open diamonds) with a = alpha v0 g fitted for "
                 "each source apart.")


# --------------------------------------------------------------------------- Fig. 3
def fig3_force(comp, folder) -> Figure:
    """Fig. 3: (a) force on the projectile against time, (b) its acceleration spectrum.

    The simulation nearest 2.38 m/s is drawn as a line and, when a tracked
    run's projectile mass is known, the experiment nearest 2.38 m/s as points,
    m (g - a). The spectrum is that of the simulation if there is one.
    """
    by_source = {}
    for src in ("simulation", "tracking"):
        cands = [r for r in comp.runs if r.run.source == src and _force_series(r) is not None]
        if cands:
            by_source[src] = _nearest(cands, C.BETA_V0_M_S)
    if not by_source:
        return Figure("fig3", False, reason="no run has the force on the projectile (F_N) "
                      "or the projectile's mass (--projectile-mass-g)")
    fig = _new(8.0, 3.6)
    ax, axs = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    window = None
    for src, ra in by_source.items():
        t, f = _force_series(ra)
        if src == "simulation":
            ax.plot(*_thin(t, f, n=6000), lw=0.5, color="k", label=ra.label)
        else:
            step = max(1, len(t) // 400)
            ax.plot(t[::step], f[::step], color="tab:orange", label=f"{ra.label}, m (g - a)",
                    **_EXP_STYLE)
        if ra.regimes.ok and window is None:
            window = ra.regimes.penetration_window_s
    _regime_lines(ax, window)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("F (N)")
    ax.set_title("(a) force of the grains on the projectile", loc="left")
    ax.legend(loc="upper right")
    ra = by_source.get("simulation") or by_source["tracking"]
    _spectrum_panel(axs, ra)
    return _save(fig, Path(folder), "fig3",
                 f"Fig. 3: (a) force on the projectile, {ra.label}"
                 + (" and the experiment's m (g - a)" if "tracking" in by_source else "")
                 + "; dot-dashed lines bound the penetration window. (b) multitaper spectrum "
                 "of the acceleration in the window at the runs' common rate (grey) and, for a "
                 "run sampled faster, at its own rate (black), each with its Whittle fit of "
                 "A f^-beta + C over its band (red, blue) where one could be made.")


def _spectrum_panel(ax, ra) -> None:
    spec = ra.spectrum.get("spectrum")
    ax.set_title(f"(b) spectrum of a, {ra.name}", loc="left")
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("PSD of a ((m/s$^2$)$^2$/Hz)")
    if spec is None:
        ax.text(0.5, 0.5, "no spectrum:\n" + str(ra.spectrum["whittle"].reason)[:80],
                transform=ax.transAxes, ha="center", va="center", wrap=True)
        return
    native = ra.spectrum_native
    ax.loglog(spec.f_hz, spec.psd, lw=0.6, color="0.6", label=f"{spec.rate_hz:.0f} Hz")
    for sp, w, color in ((spec, ra.spectrum["whittle"], "r"),
                         (native and native["spectrum"], native and native["whittle"], "b")):
        if sp is None or not w:
            continue
        if sp is not spec:
            keep = sp.f_hz <= 5 * w.window[1]
            ax.loglog(sp.f_hz[keep], sp.psd[keep], lw=0.6, color="k",
                      label=f"{sp.rate_hz:.0f} Hz")
        lo, hi = w.window
        ff = np.geomspace(lo, hi, 50)
        ax.loglog(ff, w["A"] * ff ** -w["beta"] + w["C"], "-", color=color, lw=1,
                  label=f"beta = {w['beta']:.2f} [{w.stats['beta_lo']:.2f}, "
                        f"{w.stats['beta_hi']:.2f}]")
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.legend(loc="lower left")


# --------------------------------------------------------------------------- Fig. 4
def fig4_contacts(comp, folder) -> Figure:
    """Fig. 4: vertical force of each grain touching the projectile against the depth.

    As the paper draws it: against the projectile's depth y (bottom axis),
    with the time of the same instants on the top axis.
    """
    runs = _sim_runs(comp, need="contacts")
    if not runs:
        return Figure("fig4", False, reason="no simulation run with projectile_contacts.csv")
    ra = _nearest(runs, C.BETA_V0_M_S)
    c = ra.run.contacts()
    d = ra.run.trajectory.data
    fig = _new(6.5, 4.2)
    ax = fig.subplots()
    # every record time of the window; a grain absent from a record is not touching: 0 N
    times = np.unique(c["t_s"].to_numpy())
    depth = np.interp(times, d["t_s"], d["y_m"]) * 100
    for _grain, sub in c.groupby("grain"):
        k = np.searchsorted(times, sub["t_s"].to_numpy())
        f = np.zeros(times.size)
        f[k] = sub["fy_N"].to_numpy()
        span = slice(max(k.min() - 1, 0), min(k.max() + 2, times.size))  # from 0 back to 0
        ax.plot(depth[span], f[span], lw=1)
    ax.set_xlabel("projectile depth y (cm)")
    ax.set_ylabel("vertical force of one grain (N)")
    lo, hi = float(c["t_s"].min()), float(c["t_s"].max())
    if np.all(np.diff(depth) > 0):  # the time of each depth on the top axis
        top = ax.secondary_xaxis("top", functions=(
            lambda y: np.interp(y, depth, times), lambda t: np.interp(t, times, depth)))
        top.set_xlabel("t (s)")
    ax.set_title(f"{ra.label}: y = {depth.min():.2f}-{depth.max():.2f} cm "
                 f"({lo:.3f}-{hi:.3f} s), {c['grain'].nunique()} grains")
    return _save(fig, Path(folder), "fig4",
                 f"Fig. 4: vertical force of every grain in contact with the projectile, "
                 f"{ra.label}, against the projectile's depth over {lo:.3f}-{hi:.3f} s (time "
                 "on the top axis); one line per grain, zero while it does not touch the "
                 "projectile.")


# --------------------------------------------------------------------------- Fig. 5
def fig5_distributions(comp, folder) -> Figure:
    """Fig. 5: (a) P(F) at four times (semi-log, mN), (b) F* against v0."""
    fa = comp.forces
    if not fa:
        return Figure("fig5", False, reason=f"no force distributions: {fa.reason}")
    v5 = fa.fig5_group()
    dist = fa.groups[v5]
    fig = _new(8.0, 3.6)
    ax, ins = fig.subplots(1, 2, width_ratios=(1.5, 1.0))
    marks = ["o", "s", "+", "^", "x", "v"]
    for k, (t, sub) in enumerate(dist.table.groupby("t_s")):
        m = sub["P_per_N"] > 0
        ax.semilogy(sub["F_N"][m] * 1e3, sub["P_per_N"][m] / 1e3, marker=marks[k % 6], ls="-",
                    lw=0.6, ms=4, label=f"t = {t:g} s")
    fs = fa.fstar[v5]["inflection"]
    if fs:
        ax.axvline(fs["F_star_N"] * 1e3, color="0.4", ls=":", lw=1, label="F* (inflection)")
    ax.set_xlabel("F (mN)")
    ax.set_ylabel("P(F) (1/mN)")
    ax.legend(loc="upper right")
    ax.set_title(f"(a) P(F), v0 = {v5 * 100:.0f} cm/s, {len(dist.runs)} run(s)", loc="left")
    v0s = np.array(list(fa.fstar))
    for key, mk in (("inflection", "o"), ("tail", "s")):
        val = [fa.fstar[v][key].get("F_star_N" if key == "inflection" else "F_min_N")
               for v in v0s]
        ins.plot(v0s * 100, np.array(val, float) * 1e3, mk, ms=4, mfc="none",
                 label="inflection" if key == "inflection" else "KS threshold")
    sl = fa.slope["inflection"]
    title = "(b) F* against v0"
    if sl:
        vv = np.linspace(0, v0s.max() * 110, 10)
        ins.plot(vv, (sl["intercept_N"] + sl["slope_N_s_per_m"] * vv / 100) * 1e3, "k-", lw=0.8,
                 label=f"slope {sl['slope_mN_s_per_cm']:.3f} +- "
                       f"{sl.err('slope_mN_s_per_cm'):.3f} mN s/cm")
    ins.set_title(title, loc="left")
    ins.set_xlabel("v0 (cm/s)")
    ins.set_ylabel("F* (mN)")
    ins.legend(loc="upper left")
    return _save(fig, Path(folder), "fig5",
                 "Fig. 5: (a) P(F) of the normal forces between grains in the semicircle of "
                 "radius 1.5 D below the projectile, averaged over runs, at four times; dotted "
                 "line: F* (inflection). (b) F* against v0 with the fitted line.")


# --------------------------------------------------------------------------- all, and checks
def draw_all(comp, folder) -> dict[str, Figure]:
    """Draw Figs. 1-5 into ``folder``; returns name -> :class:`Figure`."""
    folder = Path(folder)
    out = {}
    with matplotlib.rc_context(STYLE):
        for fn in (fig1_snapshot, fig2_trajectories, fig3_force, fig4_contacts,
                   fig5_distributions):
            fig = fn(comp, folder)
            out[fig.name] = fig
    return out


def _family(ax):
    """The axes an axes belongs to: a secondary axis or colour bar counts as its parent's."""
    return getattr(ax, "_parent", None) or ax


def layout_overlaps(fig: MplFigure, *, min_font_pt: float = 8.0, tol_px: float = 1.0) -> list:
    """What in a drawn figure overlaps, or is too small to read.

    Checked: every visible text against every other (titles, labels, tick
    labels, legends, annotations); every text and legend against the axes
    it does not belong to (an inset or a neighbouring panel over a title);
    every font at least ``min_font_pt``.

    Returns
    -------
    list of str
        One line per problem; empty when there is none.
    """
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    tick_texts, drawn_ticks = set(), set()
    every = _all_axes(fig)
    for ax in every:
        for axis in ax._axis_map.values():
            for tick in (*axis.majorTicks, *axis.minorTicks):
                tick_texts.update((id(tick.label1), id(tick.label2)))
            if ax.get_visible() and ax.axison:  # the ticks drawn: those in the view
                for tick in axis._update_ticks():
                    drawn_ticks.update(id(t) for t in (tick.label1, tick.label2)
                                       if t.get_visible())
    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()
             and _shown(t) and (id(t) not in tick_texts or id(t) in drawn_ticks)]
    problems = []
    for t in texts:
        if t.get_fontsize() < min_font_pt:
            problems.append(f"{t.get_text()!r} is {t.get_fontsize():g} pt")
    boxes = [t.get_window_extent(renderer).padded(-tol_px) for t in texts]
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            if boxes[i].overlaps(boxes[j]):
                problems.append(f"{texts[i].get_text()!r} overlaps {texts[j].get_text()!r}")
    axes = [a for a in every if a.get_visible() and a.axison]
    for t, box in zip(texts, boxes, strict=True):
        own = _family(t.axes) if t.axes is not None else None
        for ax in axes:
            if _family(ax) is own:
                continue
            if box.overlaps(ax.get_window_extent(renderer).padded(-tol_px)):
                problems.append(f"{t.get_text()!r} overlaps the panel "
                                f"{ax.get_title(loc='left') or ax.get_title() or ax}")
    return problems


def _all_axes(fig) -> list:
    """The figure's axes with their insets and secondary axes."""
    out, todo = [], list(fig.axes)
    while todo:
        a = todo.pop()
        todo += a.child_axes
        out.append(a)
    return out


def _shown(t) -> bool:
    """Whether a text is drawn: inside a visible parent and inside the figure."""
    ax = t.axes
    return ax is None or (ax.get_visible() and (ax.axison or t in ax.texts
                                               or t is ax.title or t is ax._left_title))
