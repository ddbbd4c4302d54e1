"""Everything the paper reports, for a set of runs: the ``compare`` command as a function.

:func:`analyse` reads trajectories and simulation run folders and makes every
fit (regimes, penetration, flatness, stopping time, drag spectrum, force laws,
mean force; across runs alpha, depth and F* against v0; force distributions
from snapshots). :func:`compare_runs` also writes ``summary.json``,
``runs.csv`` and the figures to a folder.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from compare import _checks as chk
from compare import fits, forces, spectra
from compare._result import FitResult
from compare._runs import Run, check_speeds, load_inputs
from compare.regimes import Regimes, find_regimes, regime_time
from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from granimpact.formats import atomic_path, check_out_dir, to_jsonable, tool_version, write_json
from granimpact.kinematics import parse_units

PAPER = {
    "alpha_s_per_cm": C.ALPHA_S_PER_CM,
    "t_stop_s": (C.STOPPING_TIME_S, None),
    "impact_end_s": (C.IMPACT_END_S, None),
    "collapse_s": (C.COLLAPSE_S, None),
    "beta": C.BETA,
    "beta_v0_m_s": C.BETA_V0_M_S,
    "mean_force_N": (C.MEAN_FORCE_N, None),
    "mean_force_window_s": C.FORCE_WINDOW_S,
    "fstar_slope_mN_s_per_cm": C.FSTAR_SLOPE_MN_S_PER_CM,
    "fig5_v0_m_s": C.FIG5_V0_M_S,
    "fig5_times_s": C.SNAPSHOT_TIMES_S,
}
"""The paper's numbers (:mod:`granimpact.constants`) as the report and ``summary.json``
quote them: value and error where it gives one."""


@dataclass
class RunAnalysis:
    """Every fit of one run.

    Attributes
    ----------
    run : Run
    regimes : Regimes
    penetration : fits.PenetrationFit
    stopping : FitResult
    spectrum : dict
        From :func:`compare.spectra.drag_spectrum`.
    force_laws : dict of str -> FitResult
    mean_force : FitResult
    """

    run: Run
    regimes: Regimes
    penetration: fits.PenetrationFit
    stopping: FitResult
    spectrum: dict
    force_laws: dict
    mean_force: FitResult
    #: The same spectrum at the run's own sampling rate, when that is well above
    #: the common rate (a 100 kHz simulation beside 1-2 kHz footage); else None.
    spectrum_native: dict | None = None

    @property
    def name(self) -> str:
        return self.run.name

    @property
    def label(self) -> str:
        """The run named by its source, as every table and legend shows it.

        ``"drop1 (tracking)"``, ``"drop1 (simulation, paper bed, v0 = 2.379 m/s)"``.
        """
        run = self.run
        if run.source != "simulation":
            return f"{run.name} ({run.source})"
        preset = (run.meta.get("config") or {}).get("preset")
        bed = f"{preset} bed, " if preset else ""
        return f"{run.name} (simulation, {bed}v0 = {run.v0_m_s:.4g} m/s)"

    def row(self) -> dict:
        """One flat row of ``runs.csv`` (SI units in the names)."""
        pen, w = self.penetration, self.spectrum["whittle"]
        nat = self.spectrum_native["whittle"] if self.spectrum_native else None
        fl = self.force_laws
        best = min((k for k, f in fl.items() if f.ok), key=lambda k: fl[k].stats["aic"],
                   default="")
        return {
            "name": self.name, "label": self.label, "source": self.run.source,
            "v0_m_s": self.run.v0_m_s,
            "t_shift_s": self.run.t_shift_s, "clock_reason": self.run.clock_reason,
            "a_m_s2": pen.decel_m_s2, "a_err_m_s2": pen.decel_err_m_s2,
            "a_line_m_s2": pen.line.get("decel_m_s2"),
            "a_line_err_m_s2": pen.line.err("decel_m_s2"),
            "window_start_s": pen.window_s[0] if pen.window_s else math.nan,
            "window_end_s": pen.window_s[1] if pen.window_s else math.nan,
            "detected_impact_end_s": self.regimes.detected_impact_end_s,
            "detected_collapse_s": self.regimes.detected_collapse_s,
            "flat_slope_m_s3": pen.flatness.get("slope_m_s3"),
            "flat_p": pen.flatness.stats.get("p_value", math.nan) if pen.flatness else math.nan,
            "beta": w.get("beta"), "beta_err": w.err("beta"),
            "beta_lo": w.stats.get("beta_lo", math.nan) if w else math.nan,
            "beta_hi": w.stats.get("beta_hi", math.nan) if w else math.nan,
            "beta_binned": self.spectrum["binned"].get("beta"),
            "beta_binned_err": self.spectrum["binned"].err("beta"),
            "beta_native": nat.get("beta") if nat else math.nan,
            "beta_native_err": nat.err("beta") if nat else math.nan,
            "native_rate_hz": (self.spectrum_native["rate_hz"] if self.spectrum_native
                               else math.nan),
            "t_stop_s": self.stopping.get("t_stop_s"), "depth_m": self.stopping.get("depth_m"),
            "mean_force_N": self.mean_force.get("F_N"),
            "mean_force_err_N": self.mean_force.err("F_N"),
            "best_force_law": best,
        }

    def fit_results(self) -> list[FitResult]:
        """Every fit of the run, for the report."""
        out = [self.penetration.parabola, self.penetration.line, self.penetration.flatness,
               self.stopping, self.spectrum["whittle"], self.spectrum["binned"],
               self.mean_force]
        if self.spectrum_native:
            out += [self.spectrum_native["whittle"], self.spectrum_native["binned"]]
        return out + list(self.force_laws.values())


@dataclass
class ForceAnalysis:
    """Force distributions and F* across impact speeds.

    Attributes
    ----------
    groups : dict of float -> forces.ForceDistributions
        Runs grouped by v0 (m/s, rounded to 1 mm/s).
    fstar : dict of float -> dict of str -> FitResult
        Per v0: ``"inflection"``, ``"tail"`` (its ``F_min_N`` is the KS estimator)
        from the forces pooled over the penetration times.
    slope : dict of str -> FitResult
        F* against v0, for each estimator.
    same_distribution : FitResult
        The two-sample test between the first two penetration times.
    penetration_times_s : list of float
    ok : bool
    reason : str
    """

    groups: dict = field(default_factory=dict)
    fstar: dict = field(default_factory=dict)
    slope: dict = field(default_factory=dict)
    same_distribution: FitResult | None = None
    penetration_times_s: list = field(default_factory=list)
    ok: bool = True
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok

    def fig5_group(self) -> float | None:
        """The v0 closest to the paper's Fig. 5 (112 cm/s)."""
        if not self.groups:
            return None
        return min(self.groups, key=lambda v: abs(v - PAPER["fig5_v0_m_s"]))


@dataclass
class Comparison:
    """The analysis of a set of runs.

    Attributes
    ----------
    runs : list of RunAnalysis
    alpha_by_source : dict of str -> FitResult
        ``a = alpha v0 g`` over the runs of each source (``"tracking"``,
        ``"simulation"``); experiment and simulation are never pooled.
    depth_by_source : dict of str -> FitResult
        Penetration depth against v0, per source.
    forces : ForceAnalysis
    settings : dict
    files : list of str
        Files written, relative to the output folder.
    figures : dict of str -> compare.figures.Figure
        Figures drawn by :func:`write_outputs`.
    """

    runs: list
    alpha_by_source: dict
    depth_by_source: dict
    forces: ForceAnalysis
    settings: dict
    files: list = field(default_factory=list)
    figures: dict = field(default_factory=dict)

    def table(self) -> pd.DataFrame:
        """``runs.csv``: one row per run."""
        return pd.DataFrame([r.row() for r in self.runs])

    def run_nearest(self, v0_m_s: float, source: str | None = None) -> RunAnalysis | None:
        cand = [r for r in self.runs if source is None or r.run.source == source]
        return min(cand, key=lambda r: abs(r.run.v0_m_s - v0_m_s)) if cand else None

    def summary(self) -> dict:
        """``summary.json`` as a dict (SI units; ``*_s_per_cm`` where the paper's unit)."""
        rows = []
        for r in self.runs:
            row = r.row()
            row["window_s"] = [row.pop("window_start_s"), row.pop("window_end_s")]
            row["path"] = str(r.run.path)
            if "measurement" in r.run.trajectory.meta:  # a lab's own table: what was derived
                row["measurement"] = r.run.trajectory.meta["measurement"]
            row["fits"] = [f.to_dict() for f in r.fit_results()]
            rows.append(row)
        fa = self.forces
        force_block = {"ok": fa.ok, "reason": fa.reason}
        if fa.ok:
            force_block.update({
                "penetration_times_s": fa.penetration_times_s,
                "v0_m_s": list(fa.fstar),
                "F_star_inflection_N": [fa.fstar[v]["inflection"].get("F_star_N")
                                        for v in fa.fstar],
                "F_star_ks_N": [fa.fstar[v]["tail"].get("F_min_N") for v in fa.fstar],
                "tail_F0_N": [fa.fstar[v]["tail"].get("F0_N") for v in fa.fstar],
                "slope": {k: f.to_dict() for k, f in fa.slope.items()},
                "same_distribution": fa.same_distribution.to_dict()
                if fa.same_distribution else None,
                "fits": {str(v): {k: f.to_dict() for k, f in d.items()}
                         for v, d in fa.fstar.items()},
            })
        out = {
            "schema": 1, "version": tool_version(),
            "conventions": (
                "SI units. t = 0 where the projectile's bottom first reaches the mean bed "
                "surface (y_m = 0) for every run: t_shift_s is the time of that crossing on "
                "the run's own clock (tracking ~0; simulation: after the first contact), "
                "subtracted from all its times; a run that never reaches it keeps its own "
                "clock (clock_reason). a_m_s2 is the mean deceleration in the penetration "
                "window (positive when the projectile slows: the paper's a_y), from a "
                "parabola fit of y(t); a_err_m_s2 its error for white noise in y plus drag "
                "fluctuations, from the window's higher polynomial modes (fit_penetration). "
                "beta is the Whittle fit of the acceleration spectrum A f^-beta + C."),
            "alpha_by_source": {k: f.to_dict() for k, f in self.alpha_by_source.items()},
            "alpha_s_per_cm_by_source": {
                k: {"value": f.get("alpha_s_per_cm"), "err": f.err("alpha_s_per_cm"),
                    "t_stop_s": f.get("t_stop_s"), "t_stop_err_s": f.err("t_stop_s"),
                    "runs": f.n}
                for k, f in self.alpha_by_source.items()},
            "depth_by_source": {k: f.to_dict() for k, f in self.depth_by_source.items()},
            "forces": force_block,
            "paper": {k: list(v) if isinstance(v, tuple) else v for k, v in PAPER.items()},
            "settings": self.settings,
            "runs": rows,
            "files": self.files,
        }
        return to_jsonable(out)


def _spectrum_rate(runs: list[Run], rate_hz):
    if rate_hz is not None:
        return _rate(rate_hz)
    return min(spectra.native_rate_hz(r.trajectory) for r in runs)


def _rate(rate_hz) -> float:
    return V.positive("rate_hz", rate_hz, "Give the spectra's common sampling rate in Hz, or "
                      "None for the lowest among the inputs.")


def _run_options(impact_end_s, collapse_s, spectrum_quantity, rate_hz, band_hz):
    """The options of every single-run fit, checked before any file is read."""
    V.one_of("spectrum_quantity", spectrum_quantity, spectra.QUANTITIES)
    return (regime_time("impact_end_s", impact_end_s), regime_time("collapse_s", collapse_s),
            None if rate_hz is None else _rate(rate_hz),
            None if band_hz is None else chk.band_hz(band_hz))


def analyse_run(run: Run, *, impact_end_s=C.IMPACT_END_S, collapse_s=C.COLLAPSE_S,
                spectrum_quantity: str = "a_from_y", rate_hz: float | None = None,
                band_hz=None, force_laws: bool = True) -> RunAnalysis:
    """Every single-run fit of :func:`analyse`; same options."""
    impact_end_s, collapse_s, rate_hz, band_hz = _run_options(
        impact_end_s, collapse_s, spectrum_quantity, rate_hz, band_hz)
    reg = find_regimes(run.trajectory, impact_end_s=impact_end_s, collapse_s=collapse_s)
    pen = fits.fit_penetration(run.trajectory, regimes=reg)
    stop = fits.stopping_time(run.trajectory)
    if reg.ok:
        spec = spectra.drag_spectrum(run.trajectory, window_s=reg.penetration_window_s,
                                     quantity=spectrum_quantity, rate_hz=rate_hz,
                                     band_hz=band_hz)
    else:
        spec = {"spectrum": None, "window_s": None, "quantity": spectrum_quantity,
                "whittle": FitResult.failed("Whittle A f^-beta + C", reg.reason,
                                            window_unit="Hz"),
                "binned": FitResult.failed("log-binned least squares", reg.reason,
                                           window_unit="Hz")}
    laws = (fits.fit_force_laws(run.trajectory, regimes=reg) if force_laws else
            {k: FitResult.failed(k, "force-law fits were not asked for")
             for k in ("constant", "Katsuragi-Durian", "Poncelet")})
    mf = fits.mean_force(run)
    native = None
    own = spectra.native_rate_hz(run.trajectory)
    if reg.ok and rate_hz is not None and own > 1.5 * rate_hz:
        native = spectra.drag_spectrum(run.trajectory, window_s=reg.penetration_window_s,
                                       quantity=spectrum_quantity, rate_hz=own,
                                       band_hz=band_hz)
        native["rate_hz"] = own
        for key in ("whittle", "binned"):
            native[key] = dataclasses.replace(
                native[key], name=f"{native[key].name}, at the run's own {own:.0f} Hz")
    return RunAnalysis(run, reg, pen, stop, spec, laws, mf, native)


def analyse_forces(runs: list[Run], *, times_s=None, tol_s: float = 2e-3,
                   penetration_s=(C.IMPACT_END_S, C.COLLAPSE_S)) -> ForceAnalysis:
    """Force distributions, F* and its slope against v0 for the runs with snapshots.

    With ``times_s=None`` the paper's times are used and runs without
    snapshots are left out (the result is false with the reason when none has
    any); with explicit ``times_s`` every simulation run must have them.

    Raises
    ------
    InputError
        With explicit ``times_s``: no simulation run, or one without snapshots
        near a requested time.
    """
    times = (list(C.SNAPSHOT_TIMES_S) if times_s is None else
             list(_force_times(times_s, "times_s")))
    tol_s = V.positive("tol_s", tol_s, "Give the tolerance in s.", allow_zero=True)
    penetration_s = chk.window("penetration_s", penetration_s, "Give the penetration window "
                               "in s, like (0.02, 0.15).")
    sims = [r for r in runs if r.is_run_folder]
    explicit = times_s is not None
    if explicit:
        if not sims:
            raise InputError(
                "empty selection: force distributions were asked for, but no input is a "
                "simulation run folder with snapshots (trajectory CSVs have none).")
        use = sims
    else:
        use = [r for r in sims if r.snapshots and all(
            r.snapshot_index(t, tol_s=tol_s) is not None for t in times)]
        if not use:
            why = ("no simulation run folder among the inputs" if not sims else
                   "no run has snapshots at the paper's times "
                   + ", ".join(f"{t:g}" for t in times) + " s")
            return ForceAnalysis(ok=False, reason=why)
    groups: dict[float, list[Run]] = {}
    for r in use:
        groups.setdefault(round(r.v0_m_s, 3), []).append(r)
    dists = {v: forces.force_distribution(g, times_s=times, tol_s=tol_s)
             for v, g in sorted(groups.items())}
    pen_times = [t for t in times if penetration_s[0] < t < penetration_s[1]]
    fstar = {}
    for v, dist in dists.items():
        pooled = (np.concatenate([dist.forces[t] for t in pen_times]) if pen_times
                  else np.array([]))
        if len(pooled) == 0:
            why = "no requested time lies in the penetration window"
            fstar[v] = {"inflection": FitResult.failed("inflection F*", why, window_unit="N"),
                        "tail": FitResult.failed("exponential tail", why, window_unit="N")}
        else:
            fstar[v] = {"inflection": forces.inflection_force(pooled),
                        "tail": forces.fit_exponential_tail(pooled)}
    v0s = list(fstar)
    slope = {
        "inflection": forces.fit_fstar_slope(
            v0s, [fstar[v]["inflection"].get("F_star_N") for v in v0s],
            [fstar[v]["inflection"].err("F_star_N") for v in v0s]),
        "ks": forces.fit_fstar_slope(v0s, [fstar[v]["tail"].get("F_min_N") for v in v0s]),
    }
    g5 = min(dists, key=lambda v: abs(v - PAPER["fig5_v0_m_s"]))
    if len(pen_times) >= 2:
        t_a, t_b = pen_times[0], pen_times[-1]
        same = forces.compare_distributions(dists[g5].forces[t_a], dists[g5].forces[t_b],
                                            label_a=f"{t_a:g} s", label_b=f"{t_b:g} s")
    else:
        same = FitResult.failed("P(F) at two penetration times", "fewer than two requested "
                                "times lie in the penetration window", window_unit="N")
    return ForceAnalysis(groups=dists, fstar=fstar, slope=slope, same_distribution=same,
                         penetration_times_s=pen_times)


def _force_times(times_s, name: str = "force_times_s") -> tuple:
    return V.numbers(name, times_s, "Give times after impact in s, like 0.02,0.05.")


def _mass(mass_kg) -> float:
    """A projectile's mass in kg, checked for its unit."""
    paper = (f"the paper's is {C.PROJECTILE_MASS_KG:g} kg, i.e. --projectile-mass-g "
             f"{C.PROJECTILE_MASS_KG * 1e3:g}")
    mass_kg = V.number("projectile_mass_kg", mass_kg, f"Give it in kg; {paper}.")
    if not 1e-5 < mass_kg < 100:
        raise InputError(f"`projectile_mass_kg` = {mass_kg:g} kg is not a projectile's mass; "
                         f"give it in kg ({paper}).")
    return mass_kg


def _with_mass(run: Run, mass_kg) -> Run:
    """The run with ``projectile_mass_kg`` in its sidecar if it had none."""
    mass_kg = _mass(mass_kg)
    meta = dict(run.trajectory.meta)
    if meta.get("projectile_mass_kg"):
        meta["projectile_mass_source"] = "the run's own"
    else:
        meta.update(projectile_mass_kg=mass_kg, projectile_mass_source="given")
    return dataclasses.replace(run, trajectory=dataclasses.replace(run.trajectory, meta=meta))


def analyse(inputs, *, impact_end_s=C.IMPACT_END_S, collapse_s=C.COLLAPSE_S,
            spectrum_quantity: str = "a_from_y", rate_hz: float | None = None, band_hz=None,
            force_times_s=None, force_laws: bool = True, projectile_mass_kg: float | None = None,
            units: str | None = None, v0_m_s=None,
            progress: bool | None = None) -> Comparison:
    """Analyse trajectories and simulation runs side by side.

    Parameters
    ----------
    inputs : sequence of str, Path or Run
        Trajectory CSVs (JSON sidecar beside each), run folders, and a lab's
        own tables of depths (:func:`granimpact.kinematics.read_measurement`).
    impact_end_s, collapse_s : float or None, keyword-only
        Regime boundaries for every fit; ``None`` detects them per run
        (:func:`compare.regimes.find_regimes`). Default the paper's 0.02, 0.15 s.
    spectrum_quantity : {"a_from_y", "a", "F"}, keyword-only
        What the spectrum is taken of (:func:`compare.spectra.acceleration_series`).
    rate_hz : float, optional, keyword-only
        Common sampling rate of the spectra; default the lowest rate among the
        inputs, so experiment and simulation pass the same sampling and differentiation.
    band_hz : (float, float), optional, keyword-only
        Band of the power-law fits; default ``(2 NW/T, min(rate/4, 1 kHz))``.
    force_times_s : sequence of float, optional, keyword-only
        Times of P(F, t). Default: the paper's, for runs that have them.
    force_laws : bool, keyword-only
        Fit Katsuragi-Durian and Poncelet laws.
    projectile_mass_kg : float, optional, keyword-only
        The projectile's mass, for runs whose sidecar does not state one (a
        camera measures no mass): their force on the projectile is then
        ``m (g - a)``, for the mean force and Fig. 3. A run that states its
        mass keeps it. Recorded per run as ``projectile_mass_source``.
    progress : bool, optional, keyword-only
        Progress bar on stderr; default when stderr is a terminal.

    Returns
    -------
    Comparison

    Raises
    ------
    InputError
        For bad input (see :func:`compare._runs.load_inputs`) and for force
        distributions asked of runs without snapshots.
    """
    impact_end_s, collapse_s, rate_hz, band_hz = _run_options(
        impact_end_s, collapse_s, spectrum_quantity, rate_hz, band_hz)
    if force_times_s is not None:
        force_times_s = _force_times(force_times_s)
    if projectile_mass_kg is not None:
        projectile_mass_kg = _mass(projectile_mass_kg)
    v0_m_s = check_speeds(v0_m_s)
    parse_units(units)
    if isinstance(inputs, (str, Path, Run)):
        inputs = [inputs]
    inputs = list(inputs)
    runs = load_inputs(inputs, units=units, v0_m_s=v0_m_s) if inputs else []
    if not runs:
        raise InputError("empty selection: no trajectory or run folder was given.")
    if projectile_mass_kg is not None:
        runs = [_with_mass(r, projectile_mass_kg) for r in runs]
    rate = _spectrum_rate(runs, rate_hz)
    import sys

    from tqdm.auto import tqdm

    disable = (not sys.stderr.isatty()) if progress is None else not progress
    done = [analyse_run(r, impact_end_s=impact_end_s, collapse_s=collapse_s,
                        spectrum_quantity=spectrum_quantity, rate_hz=rate, band_hz=band_hz,
                        force_laws=force_laws)
            for r in tqdm(runs, desc="compare", unit="run", disable=disable, file=sys.stderr)]
    by_source, depth = {}, {}
    for src in sorted({r.run.source for r in done}):
        sel = [r for r in done if r.run.source == src]
        by_source[src] = fits.fit_alpha([r.run.v0_m_s for r in sel],
                                        [r.penetration.decel_m_s2 for r in sel],
                                        [r.penetration.decel_err_m_s2 for r in sel])
        depth[src] = fits.fit_depth_vs_v0([r.run.v0_m_s for r in sel],
                                          [r.stopping.get("depth_m") for r in sel])
    fa = analyse_forces(runs, times_s=force_times_s)
    settings = {"clock": "t = 0 at the mean-surface crossing (y_m = 0)",
                "impact_end_s": impact_end_s, "collapse_s": collapse_s,
                "spectrum_quantity": spectrum_quantity, "spectrum_rate_hz": rate,
                "band_hz": list(band_hz) if band_hz is not None else None,
                "force_times_s": list(force_times_s) if force_times_s is not None else None,
                "force_laws": force_laws, "g_m_s2": C.G_M_S2,
                "projectile_mass_kg": projectile_mass_kg}
    return Comparison(done, by_source, depth, fa, settings)


def write_outputs(comp: Comparison, out, *, figures: bool = True) -> Comparison:
    """Write ``summary.json``, ``runs.csv`` and (``figures``) the figures into ``out``."""
    out = check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    if figures:
        from compare import figures as figs

        comp.figures = figs.draw_all(comp, out / "figures")
        files += [str(p.relative_to(out)) for f in comp.figures.values() if f.ok
                  for p in f.paths]
    with atomic_path(out / "runs.csv") as tmp:
        comp.table().to_csv(tmp, index=False, float_format="%.8g")
    files += ["runs.csv", "summary.json"]
    comp.files = files
    write_json(out / "summary.json", comp.summary())
    return comp


def compare_runs(inputs, *, out, figures: bool = True, export=(), **options) -> Comparison:
    """The ``granimpact compare`` command: analyse, then write the results.

    Parameters
    ----------
    inputs : sequence of str or Path
        Trajectory CSVs and run folders.
    out : str or Path, keyword-only
        Output folder: ``summary.json``, ``runs.csv``, ``figures/figN.png|svg``.
    figures : bool, keyword-only
    export : sequence of {"mat", "xlsx"}, keyword-only
        Also write ``results.mat`` (MATLAB) and/or ``results.xlsx``
        (:func:`compare.export.export`).
    **options
        As :func:`analyse`.

    Returns
    -------
    Comparison

    Examples
    --------
    Two tracked drops that slow at the paper's ``alpha v0 g`` and stop at
    ``1/(alpha g)``, written as trajectory files and compared:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np, pandas as pd
    >>> from granimpact import constants as C
    >>> from granimpact.formats import write_trajectory
    >>> folder = Path(tempfile.mkdtemp())
    >>> g, alpha = C.G_M_S2, C.ALPHA_S_PER_CM[0] * 100          # alpha in s/m
    >>> t = np.arange(-0.01, 0.25, 1e-3)
    >>> for v0 in (1.12, 2.38):
    ...     tau = np.clip(t, 0, 1 / (alpha * g))
    ...     y = np.where(t < 0, v0 * t + g * t**2 / 2, v0 * tau - alpha * v0 * g * tau**2 / 2)
    ...     v = np.gradient(y, t)
    ...     data = pd.DataFrame({"t_s": t, "y_m": y, "v_m_s": v, "a_m_s2": np.gradient(v, t)})
    ...     _ = write_trajectory(folder / f"drop{v0 * 100:.0f}", data,
    ...                          {"source": "tracking", "v0_m_s": v0})
    >>> comp = compare_runs(sorted(folder.glob("*.csv")), out=folder / "cmp", figures=False)
    >>> fit = comp.alpha_by_source["tracking"]
    >>> round(fit["alpha_s_per_cm"], 4), len(comp.runs), comp.files
    (0.0064, 2, ['runs.csv', 'summary.json'])
    """
    check_out_dir(out)  # before the work, not after
    from compare.export import FORMATS
    from compare.export import export as export_to

    bad = [f for f in export if f not in FORMATS]
    if bad:
        raise InputError(f"unknown export format {bad[0]!r}; choose from {', '.join(FORMATS)}.")
    comp = analyse(inputs, **options)
    write_outputs(comp, out, figures=figures)
    if export:
        comp.files += [str(p.relative_to(Path(out))) for p in export_to(comp, out, export)]
    return comp
