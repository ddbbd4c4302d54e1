"""The paper's figures, from a :class:`compare.analysis.Comparison`.

Pica Ciamarra et al. (PRL 92, 194301, 2004):

- Fig. 1 a snapshot of the bed, each grain shaded by its summed normal force;
- Fig. 2 y(t) and v(t), experiment as points and simulation as lines,
  velocities shifted 30 cm/s per run, with the inset a/g against v0;
- Fig. 3 the force on the projectile against time with the regime lines and
  the spectrum inset;
- Fig. 4 the vertical force of every grain in contact with the projectile
  over a window;
- Fig. 5 P(F) at four times with the F* inset.

Each is written as PNG and SVG in the paper's units (cm, cm/s, mN). A figure
that cannot be drawn (no simulation run, no snapshots) is a :class:`Figure`
that is false with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from granimpact.formats import atomic_path  # noqa: E402

_FIG1_TIMES_S = (0.016, 0.08, 0.15)
_SIM_STYLE = {"lw": 1.2}
_EXP_STYLE = {"marker": "o", "ms": 3, "mfc": "none", "ls": "none"}


@dataclass(frozen=True)
class Figure:
    """A drawn figure (``paths``: PNG then SVG) or the reason it was not drawn."""

    name: str
    ok: bool
    paths: tuple = field(default_factory=tuple)
    caption: str = ""
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok

    @property
    def png(self) -> Path | None:
        return self.paths[0] if self.paths else None


def _save(fig, folder: Path, name: str, caption: str) -> Figure:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        p = folder / f"{name}.{ext}"
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format=ext, dpi=120, bbox_inches="tight")
        paths.append(p)
    plt.close(fig)
    return Figure(name, True, tuple(paths), caption)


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


def fig1_snapshot(comp, folder) -> Figure:
    """Fig. 1: the bed around the projectile at three times, grains shaded by ``fsum_N``."""
    runs = _sim_runs(comp, need="snapshots")
    if not runs:
        return Figure("fig1", False, reason="no simulation run with snapshots among the inputs")
    ra = _nearest(runs, 1.12)
    snaps = ra.run.snapshots
    picks = []
    for t in _FIG1_TIMES_S:
        k = int(np.argmin([abs(s.t_s - t) for s in snaps]))
        if k not in picks:
            picks.append(k)
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.4), squeeze=False)
    for ax, k in zip(axes[0], picks, strict=True):
        s = snaps[k].load()
        px, py, pr = s["proj_x_m"], s["proj_y_m"], s["proj_r_m"]
        half = 6 * 2 * pr
        m = np.abs(s["x_m"] - px) < half
        f = s["fsum_N"][m]
        vmax = np.quantile(f, 0.98) if f.size else 1.0
        ec = EllipseCollection(2 * s["r_m"][m] * 100, 2 * s["r_m"][m] * 100, 0, units="xy",
                               offsets=np.column_stack([s["x_m"][m], s["y_m"][m]]) * 100,
                               offset_transform=ax.transData, cmap="Greys",
                               edgecolors="none")
        ec.set_array(np.clip(f, 0, vmax))
        ec.set_clim(0, vmax)
        ax.add_collection(ec)
        ax.add_patch(plt.Circle((px * 100, py * 100), pr * 100, color="tab:red", zorder=3))
        ax.set_xlim((px - half) * 100, (px + half) * 100)
        top = max(float(s.get("surface_y_m", py)), py + pr) * 100 + 2
        bottom = max(top - 2 * half * 100, -0.5)  # no empty box below the floor
        ax.set_ylim(bottom, top)
        ratio = (top - bottom) / (2 * half * 100)
        ax.set_aspect("equal")
        ax.set_title(f"{snaps[k].t_s:.3g} s", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.set_size_inches(3.2 * len(picks), 3.2 * ratio + 0.8)
    fig.suptitle(f"{ra.name}: v0 = {ra.run.v0_m_s * 100:.0f} cm/s; shading: sum of normal "
                 "forces on each grain", fontsize=9)
    return _save(fig, Path(folder), "fig1",
                 f"Fig. 1: snapshots of run {ra.name}, each grain shaded by the sum of the "
                 "normal forces on it (force chains).")


def fig2_trajectories(comp, folder) -> Figure:
    """Fig. 2: y(t) and v(t) of every run, parabola fits dashed, with the alpha inset."""
    if not comp.runs:
        return Figure("fig2", False, reason="no run")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(5.5, 7.5), sharex=True)
    order = sorted(comp.runs, key=lambda r: -r.run.v0_m_s)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(order)))
    window = None
    for k, (ra, c) in enumerate(zip(order, colors, strict=True)):
        d = ra.run.trajectory.data
        t = d["t_s"].to_numpy()
        y = d["y_m"].to_numpy() * 100
        v = d["v_m_s"].to_numpy() * 100 + 30 * k
        label = f"{ra.name}, {ra.run.source} ({ra.run.v0_m_s * 100:.0f} cm/s)"
        if ra.run.source == "tracking":
            step = max(1, len(t) // 150)
            ax1.plot(t[::step], y[::step], color=c, label=label, **_EXP_STYLE)
            ax2.plot(t[::step], v[::step], color=c, **_EXP_STYLE)
        else:
            tt_, y_, v_ = _thin(t, y, v)
            ax1.plot(tt_, y_, color=c, label=label, **_SIM_STYLE)
            ax2.plot(tt_, v_, color=c, **_SIM_STYLE)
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
    ax1.set_ylabel("y (cm)")
    ax2.set_ylabel("v + 30 k (cm/s)")
    ax2.set_xlabel("t (s)")
    ax1.legend(fontsize=7, loc="lower left")
    ax1.set_title("(a) depth", fontsize=9, loc="left")
    ax2.set_title("(b) velocity, shifted 30 cm/s per run", fontsize=9, loc="left")
    ins = ax2.inset_axes([0.6, 0.55, 0.37, 0.4])
    for ra in comp.runs:
        a = ra.penetration.decel_m_s2
        if np.isfinite(a):
            mk = "o" if ra.run.source == "tracking" else "D"
            ins.errorbar(ra.run.v0_m_s * 100, a / 9.81, yerr=ra.penetration.decel_err_m_s2 / 9.81,
                         fmt=mk, color="k", mfc="k" if mk == "o" else "none", ms=4)
    if comp.alpha:
        vv = np.linspace(0, max(r.run.v0_m_s for r in comp.runs) * 110, 10)
        ins.plot(vv, comp.alpha["alpha_s_per_cm"] * vv, "k-", lw=0.8)
        ins.text(0.04, 0.95, f"alpha = {comp.alpha['alpha_s_per_cm']:.5f}\n+- "
                 f"{comp.alpha.err('alpha_s_per_cm'):.5f} s/cm", fontsize=6,
                 transform=ins.transAxes, va="top")
    ins.set_xlabel("v0 (cm/s)", fontsize=7)
    ins.set_ylabel("a / g", fontsize=7)
    ins.tick_params(labelsize=6)
    return _save(fig, Path(folder), "fig2",
                 "Fig. 2: (a) depth y(t), experiment as points and simulation as lines, all "
                 "with t = 0 where the projectile's bottom reaches the mean surface, with "
                 "parabola fits (dashed) over the penetration window (dot-dashed lines); (b) "
                 "velocity, each run shifted by 30 cm/s. Inset: a/g against v0 "
                 "(experiment filled circles, simulation open diamonds), line a = alpha v0 g.")


def fig3_force(comp, folder) -> Figure:
    """Fig. 3: the force on the projectile against time (run nearest 238 cm/s), spectrum inset."""
    cands = [r for r in comp.runs if "F_N" in r.run.trajectory.data.columns]
    if not cands:
        cands = [r for r in comp.runs if r.run.meta.get("projectile_mass_kg")]
    if not cands:
        return Figure("fig3", False, reason="no run has the force on the projectile (F_N) "
                      "or the projectile's mass")
    ra = _nearest(cands, 2.38)
    d = ra.run.trajectory.data
    t = d["t_s"].to_numpy()
    if "F_N" in d.columns:
        f = d["F_N"].to_numpy()
    else:
        f = float(ra.run.meta["projectile_mass_kg"]) * (9.81 - d["a_m_s2"].to_numpy())
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(*_thin(t, f, n=6000), lw=0.5, color="k")
    _regime_lines(ax, ra.regimes.penetration_window_s if ra.regimes.ok else None)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("F (N)")
    ax.set_title(f"{ra.name}: v0 = {ra.run.v0_m_s * 100:.0f} cm/s", fontsize=9)
    spec = ra.spectrum.get("spectrum")
    native = ra.spectrum_native
    if spec is not None:
        ins = ax.inset_axes([0.5, 0.5, 0.47, 0.45], zorder=5)
        ins.set_facecolor("white")
        ins.loglog(spec.f_hz, spec.psd, lw=0.6, color="0.6",
                   label=f"at the common {spec.rate_hz:.0f} Hz")
        titles = []
        for sp, w, color in ((spec, ra.spectrum["whittle"], "r"),
                             (native and native["spectrum"], native and native["whittle"], "b")):
            if sp is None or not w:
                continue
            if sp is not spec:
                keep = sp.f_hz <= 5 * w.window[1]
                ins.loglog(sp.f_hz[keep], sp.psd[keep], lw=0.6, color="k",
                           label=f"at its own {sp.rate_hz:.0f} Hz")
            lo, hi = w.window
            ff = np.geomspace(lo, hi, 50)
            ins.loglog(ff, w["A"] * ff ** -w["beta"] + w["C"], "-", color=color, lw=1)
            titles.append(f"beta = {w['beta']:.2f} [{w.stats['beta_lo']:.2f}, "
                          f"{w.stats['beta_hi']:.2f}] at {sp.rate_hz:.0f} Hz, "
                          f"{lo:.0f}-{hi:.0f} Hz")
        if titles:
            ins.set_title("\n".join(titles), fontsize=6)
        if native is not None:
            ins.legend(fontsize=5, loc="lower left")
        ins.yaxis.set_minor_formatter(mticker.NullFormatter())
        ins.set_xlabel("f (Hz)", fontsize=7)
        ins.set_ylabel("PSD of a", fontsize=7)
        ins.tick_params(labelsize=6)
    return _save(fig, Path(folder), "fig3",
                 f"Fig. 3: force on the projectile, run {ra.name}; dot-dashed lines bound the "
                 "penetration window. Inset: multitaper spectrum of the acceleration in the "
                 "window at the runs' common rate (grey) and, for a run sampled faster, at its "
                 "own rate (black), each with its Whittle fit of A f^-beta + C over its band "
                 "(red, blue) where one could be made.")


def fig4_contacts(comp, folder) -> Figure:
    """Fig. 4: vertical force of each grain touching the projectile, against its depth."""
    runs = _sim_runs(comp, need="contacts")
    if not runs:
        return Figure("fig4", False, reason="no simulation run with projectile_contacts.csv")
    ra = _nearest(runs, 2.38)
    c = ra.run.contacts()
    d = ra.run.trajectory.data
    fig, ax = plt.subplots(figsize=(6, 4))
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
    lo, hi = c["t_s"].min(), c["t_s"].max()
    ax.set_title(f"{ra.name}: {lo:.3f}-{hi:.3f} s, {c['grain'].nunique()} grains",
                 fontsize=9)
    return _save(fig, Path(folder), "fig4",
                 f"Fig. 4: vertical force of every grain in contact with the projectile, run "
                 f"{ra.name}, {lo:.3f}-{hi:.3f} s; one line per grain, zero while it does "
                 "not touch the projectile.")


def fig5_distributions(comp, folder) -> Figure:
    """Fig. 5: P(F) at four times (semi-log, mN) with the F* against v0 inset."""
    fa = comp.forces
    if not fa:
        return Figure("fig5", False, reason=f"no force distributions: {fa.reason}")
    v5 = fa.fig5_group()
    dist = fa.groups[v5]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    marks = ["o", "s", "+", "^", "x", "v"]
    for k, (t, sub) in enumerate(dist.table.groupby("t_s")):
        m = sub["P_per_N"] > 0
        ax.semilogy(sub["F_N"][m] * 1e3, sub["P_per_N"][m] / 1e3, marker=marks[k % 6], ls="-",
                    lw=0.6, ms=4, label=f"t = {t:g} s")
    fs = fa.fstar[v5]["inflection"]
    if fs:
        ax.axvline(fs["F_star_N"] * 1e3, color="0.4", ls=":", lw=1)
        ax.text(fs["F_star_N"] * 1e3, ax.get_ylim()[1], " F*", va="top", fontsize=8)
    ax.set_xlabel("F (mN)")
    ax.set_ylabel("P(F) (1/mN)")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(f"v0 = {v5 * 100:.0f} cm/s, {len(dist.runs)} run(s)", fontsize=9)
    ins = ax.inset_axes([0.6, 0.55, 0.37, 0.4])
    v0s = np.array(list(fa.fstar))
    for key, mk in (("inflection", "o"), ("tail", "s")):
        val = [fa.fstar[v][key].get("F_star_N" if key == "inflection" else "F_min_N")
               for v in v0s]
        ins.plot(v0s * 100, np.array(val) * 1e3, mk, ms=4, mfc="none",
                 label="inflection" if key == "inflection" else "KS threshold")
    sl = fa.slope["inflection"]
    if sl:
        vv = np.linspace(0, v0s.max() * 110, 10)
        ins.plot(vv, (sl["intercept_N"] + sl["slope_N_s_per_m"] * vv / 100) * 1e3, "k-", lw=0.8)
        ins.set_title(f"slope {sl['slope_mN_s_per_cm']:.3f} +- "
                      f"{sl.err('slope_mN_s_per_cm'):.3f} mN s/cm", fontsize=7)
    ins.set_xlabel("v0 (cm/s)", fontsize=7)
    ins.set_ylabel("F* (mN)", fontsize=7)
    ins.tick_params(labelsize=6)
    ins.legend(fontsize=5)
    return _save(fig, Path(folder), "fig5",
                 "Fig. 5: P(F) of the normal forces between grains in the semicircle of radius "
                 "1.5 D below the projectile, averaged over runs, at four times; dotted line: "
                 "F* (inflection). Inset: F* against v0 with the fitted line.")


def draw_all(comp, folder) -> dict[str, Figure]:
    """Draw Figs. 1-5 into ``folder``; returns name -> :class:`Figure`."""
    folder = Path(folder)
    out = {}
    for fn in (fig1_snapshot, fig2_trajectories, fig3_force, fig4_contacts,
               fig5_distributions):
        fig = fn(comp, folder)
        out[fig.name] = fig
    return out
