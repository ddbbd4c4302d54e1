"""Calibration: the model's contact parameters fitted to one tracked drop, then predictions.

The paper's four contact parameters "were found empirically for one impact
velocity and the same parameters were used for all other simulations" (Pica
Ciamarra et al., PRL 92, 194301, 2004, Methods). :func:`calibrate` (``granimpact
calibrate``) does that for a lab's own drop; :func:`predict` (``granimpact
predict``) then simulates the lab's other drops with the calibrated values and
compares them with their footage.

How a calibration works (docs/calibration.md has the evidence):

- **Trials.** Optuna's TPE sampler proposes parameter sets through its ask/tell
  interface, :func:`calibrate`'s ``batch`` at a time; each trial is ``seeds``
  keyed sweep runs (:func:`granimpact.sweep.run_config`) at the tracked v0,
  one per bed seed ``seed, seed + 1, ...``, the same beds for every trial, and
  a batch's runs go to Dask together (:func:`granimpact.sweep.execute`). A run
  is named by the hash of its configuration, so a calibration run again finds
  its finished runs and its finished trials (``DIR/trials.json``) and does
  only what is missing. The sampler of each batch is seeded by ``seed`` and
  the number of trials before it, so a calibration stopped mid-batch asks the
  same trials again and finds their finished runs.
- **The loss** (:func:`trial_loss`), over the window (default impact and
  penetration, 0 to 0.15 s on the surface clock)::

      L = < ((y_sim - y_exp) / sigma_y)^2 > + < ((v_sim - v_exp) / sigma_v)^2 >

  with y_sim, v_sim the mean over the trial's seeds interpolated at the
  experiment's samples, and ``sigma^2 = e^2 + (1 + 1/S) s^2``: e the tracking's
  errors (the file's ``y_err_m`` / ``v_err_m_s`` columns, which ``granimpact
  track`` writes), s the bed's randomness (:func:`realization`: the spread
  between bed seeds, measured once at the first trial's values on at least
  :data:`REALIZATION_SEEDS` seeds), since the experiment is one realisation of
  a random bed and a trial's mean another of S. A model that fits within both
  gives L of about 2. A table without error columns is weighed by s alone.
- **Noise.** Each trial's loss is also computed for each seed alone; the
  standard error of those, ``std / sqrt(seeds)``, is the seed-to-seed noise of
  the trial's loss. Its median over the best trials is the calibration's noise
  level near the minimum (:func:`_noise_near_best`).
- **Uncertainty.** The bed's randomness is measured again where the answer is,
  pooled over the best trials' seeds (:func:`_realization_near_best`), and every
  loss weighed by it. A surrogate of the loss (a Gaussian process of log(loss),
  scikit-learn) is fitted to the trials; each parameter's profile (the
  surrogate's minimum over the others) gives its interval: one standard
  deviation where it has risen from the minimum by ``rise = 1/n_eff_y +
  1/n_eff_v + noise`` (the experiment's realisation, n_eff the window's
  independent samples, and the trials' noise). :data:`EDGE_ROUNDS` rounds of
  ``edge`` trials where the surrogate puts the intervals' ends measure them.
  With too few trials the range of the trials within ``rise`` of the best is
  reported instead, and the method says so.
- **The best point** is the surrogate's minimum; it is then run once more on the
  same seeds (the ``check`` trial), so the loss at the best point is measured,
  not inferred.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import html
import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from granimpact import __version__
from granimpact import constants as C
from granimpact import sweep as S
from granimpact.errors import InputError, Note
from granimpact.formats import (
    atomic_path,
    check_out_dir,
    finished_key,
    read_run,
    surface_crossing_s,
    write_json,
)
from granimpact.kinematics import autocorrelation_time
from granimpact.validation import whole

__all__ = ["DEFAULT_BOUNDS", "DEFAULT_PARAMS", "LOG_SCALED", "MARGIN_S", "PARAMETERS",
           "WINDOW_S", "calibrate", "check_same_bed", "contact_from", "draw_calibration",
           "edge_points", "parse_bounds",
           "parse_params", "predict", "read_calibration", "setup_of", "stable_limit",
           "trial_loss", "uncertainty", "with_params_from"]

CALIBRATION_FILE = "calibration.json"
TRIALS_FILE = "trials.json"
PREDICTION_FILE = "prediction.json"
SWEEP_DIR = "sweep"

PARAMETERS = {"k": "k_N_per_m", "gamma_n": "gamma_n_per_s", "gamma_s": "gamma_s_per_s",
              "mu": "mu"}
"""The parameters a calibration may fit: short name (``--params``) -> keyword of
:func:`simulate.run_drop` (the name ``calibration.json`` uses)."""

UNITS = {"k_N_per_m": "kg/s^2", "gamma_n_per_s": "1/s", "gamma_s_per_s": "1/s", "mu": ""}

DEFAULT_PARAMS = ("mu", "gamma_s")
"""Fitted by default: the two that set the drag (friction and its viscous cap)."""

DEFAULT_BOUNDS = {"k_N_per_m": (1e3, 1e4), "gamma_n_per_s": (1e3, 1e5),
                  "gamma_s_per_s": (1e3, 5e4), "mu": (0.1, 1.0)}
"""Search ranges around the paper's values (k 3.2e3, gamma_n 1e4, gamma_s 8e3, mu 0.28)."""

LOG_SCALED = ("k_N_per_m", "gamma_n_per_s", "gamma_s_per_s")
"""Searched on a log scale (rates and stiffnesses spanning decades); mu on a linear one."""

WINDOW_S = (0.0, C.COLLAPSE_S)
"""The loss's window, s after impact: the impact and penetration regimes (to 0.15 s)."""

MARGIN_S = 0.03
"""Simulated beyond the window's end, s: the simulator's t = 0 is its first contact,
before the surface crossing both trajectories are put on (1-3 ms on the paper's bed;
up to 30 ms for the tiny preset's light projectile on a rough surface). A trial whose run still
ends before the window does is recorded as failed, with that reason."""


# ------------------------------------------------------------------ reading the inputs
def parse_params(params) -> tuple:
    """Parameter names as :data:`PARAMETERS`' keywords, from ``"mu,gamma_s"`` or a sequence.

    Examples
    --------
    >>> parse_params("mu,gamma_s")
    ('mu', 'gamma_s_per_s')
    """
    items = params.split(",") if isinstance(params, str) else list(params)
    out = []
    for p in (str(p).strip() for p in items):
        if not p:
            continue
        key = PARAMETERS.get(p, p)
        if key not in PARAMETERS.values():
            raise InputError(f"`--params`: unknown parameter {p!r}; choose from "
                             f"{', '.join(PARAMETERS)} (comma-separated, like mu,gamma_s).")
        if key not in out:
            out.append(key)
    if not out:
        raise InputError(f"`--params` names no parameter ({params!r}); give some of "
                         f"{', '.join(PARAMETERS)}, like mu,gamma_s.")
    return tuple(out)


def _short(key: str) -> str:
    return next(s for s, k in PARAMETERS.items() if k == key)


def parse_bounds(bounds, params) -> dict:
    """``{keyword: (low, high)}`` for ``params``, from ``"mu=0.1:1,gamma_s=1e3:5e4"`` or a dict.

    Parameters not named keep :data:`DEFAULT_BOUNDS`.

    Examples
    --------
    >>> parse_bounds("mu=0.2:0.6", ("mu", "gamma_s_per_s"))
    {'mu': (0.2, 0.6), 'gamma_s_per_s': (1000.0, 50000.0)}
    """
    given = {}
    if isinstance(bounds, str):
        for part in (p.strip() for p in bounds.split(",") if p.strip()):
            name, eq, rng = part.partition("=")
            lo, colon, hi = rng.partition(":")
            if not eq or not colon:
                raise InputError(f"`--bounds`: {part!r} is not NAME=LOW:HIGH; write them like "
                                 "mu=0.1:1.0,gamma_s=1e3:5e4.")
            given[name.strip()] = (lo, hi)
    elif bounds:
        given = dict(bounds)
    out = {k: DEFAULT_BOUNDS[k] for k in params}
    for name, rng in given.items():
        key = PARAMETERS.get(name, name)
        if key not in PARAMETERS.values():
            raise InputError(f"`--bounds`: unknown parameter {name!r}; choose from "
                             f"{', '.join(PARAMETERS)}.")
        if key not in params:
            raise InputError(f"`--bounds` gives {name} but `--params` does not fit it; add it "
                             f"to --params or drop its bounds.")
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError):
            raise InputError(f"`--bounds` {name}={rng!r}: LOW and HIGH must be numbers, like "
                             f"{name}=0.1:1.0.") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
            raise InputError(f"`--bounds` {name}={lo:g}:{hi:g} is empty or inverted; give "
                             f"LOW < HIGH, like {name}={DEFAULT_BOUNDS[key][0]:g}:"
                             f"{DEFAULT_BOUNDS[key][1]:g}.")
        if lo < 0 or (lo == 0 and key in LOG_SCALED):
            raise InputError(f"`--bounds` {name}={lo:g}:{hi:g}: {name} is searched on a log "
                             "scale and must stay > 0." if key in LOG_SCALED else
                             f"`--bounds` {name}={lo:g}:{hi:g}: mu must be >= 0.")
        out[key] = (lo, hi)
    return out


def stable_limit(key: str, model, m_min_kg: float, dt_s: float) -> float:
    """The largest value of parameter ``key`` stable at time step ``dt_s``, with the other
    parameters of ``model`` (:meth:`simulate.ContactModel.stable_dt_s`); inf for mu.

    The explicit scheme needs ``omega dt < 2`` for every mode of the lightest
    contact (reduced mass ``m_min / 2``): ``k < m_r (2 / dt)^2`` (over 3 kt/k
    for the spring law), ``gamma_n < 2 / dt``, ``gamma_s < 2 / (3 dt)``.
    """
    m_r = 0.5 * m_min_kg
    if key == "k_N_per_m":
        spring = 3.0 * model.kt_ratio if model.tangential == "spring" else 0.0
        return m_r * (2.0 / dt_s) ** 2 / max(1.0, spring)
    if key == "gamma_n_per_s":
        return 2.0 / dt_s
    if key == "gamma_s_per_s":
        return 2.0 / (3.0 * dt_s)
    return math.inf


def _check_stable(bounds: dict, pre, dt_s: float) -> None:
    m_min = min(m for m, n in ((pre.bed.m_small_kg, pre.bed.n_small),
                               (pre.bed.m_large_kg, pre.bed.n_large)) if n)
    for key, (_, hi) in bounds.items():
        limit = stable_limit(key, pre.model, m_min, dt_s)
        if hi >= limit:
            raise InputError(
                f"`--bounds` {_short(key)}: {hi:g} {UNITS[key]} is beyond the stable time step: "
                f"at dt = {dt_s:g} s the lightest contact ({m_min:.3g} kg grains) is stable only "
                f"for {_short(key)} < {limit:.3g} {UNITS[key]}; lower the bound or pass a "
                "smaller --dt.")


def setup_of(preset):
    """A :class:`simulate.Preset` from a name, a Preset, its dict, or a JSON file of one.

    A lab describes its own bed and projectile in a JSON file with any of the
    sections ``bed`` (:class:`simulate.BedConfig`'s fields), ``projectile``
    (:class:`simulate.ProjectileConfig`'s), ``model`` and ``settle``; what it
    leaves out is the paper's. ``name`` names it (default the file's stem).
    """
    import simulate

    if isinstance(preset, (str, Path)) and str(preset).endswith(".json"):
        path = Path(preset)
        try:
            spec = json.loads(path.read_text())
        except FileNotFoundError:
            raise InputError(f"`--preset` {path}: no such file; give a preset name "
                             f"({', '.join(simulate.PRESETS)}) or a JSON file of the bed "
                             "and projectile.") from None
        except json.JSONDecodeError as exc:
            raise InputError(f"`--preset` {path}: not valid JSON ({exc.msg} at line "
                             f"{exc.lineno}).") from None
        base = simulate.get_preset("paper").to_dict()
        unknown = sorted(set(spec) - set(base))
        if unknown:
            raise InputError(f"`--preset` {path}: unknown section(s) {', '.join(unknown)}; "
                             "use bed, projectile, model, settle, name, description.")
        for part in ("model", "bed", "projectile", "settle"):
            extra = sorted(set(spec.get(part, {})) - set(base[part]))
            if extra:
                raise InputError(f"`--preset` {path}: {part} has no field(s) "
                                 f"{', '.join(extra)}; it takes {', '.join(base[part])}.")
            base[part] = {**base[part], **spec.get(part, {})}
        base["name"] = spec.get("name", path.stem)
        base["description"] = spec.get("description", f"from {path.name}")
        return S.preset_of(base)
    return S.preset_of(preset)


def _experiment(tracked, window_s, *, units=None, v0_m_s=None):
    """The tracked drop on the surface clock, inside the window: t, y, v, their sigmas.

    Read as :mod:`compare` reads it: a trajectory file, or a lab's own table of
    ``t, y`` (``units``, ``v0_m_s``: :func:`granimpact.kinematics.read_measurement`).
    """
    import compare

    traj = compare.load_inputs([tracked], units=units, v0_m_s=v0_m_s)[0].trajectory
    if traj.meta.get("v0_m_s") is None or not np.isfinite(float(traj.meta["v0_m_s"])):
        raise InputError(f"{tracked}: its sidecar has no v0_m_s; track it with `granimpact "
                         "track`, which measures v0 from the free fall.")
    v0 = float(traj.meta["v0_m_s"])
    if v0 <= 0:
        raise InputError(f"{tracked}: v0_m_s = {v0:g} m/s; a calibration needs a drop moving "
                         "into the bed (v0 > 0).")
    d = traj.data
    shift, _ = surface_crossing_s(d)
    t = d["t_s"].to_numpy(float) - (shift if np.isfinite(shift) else 0.0)
    y, v = d["y_m"].to_numpy(float), d["v_m_s"].to_numpy(float)
    w0, w1 = window_s
    weighted = "y_err_m" in d and "v_err_m_s" in d
    ok = (t >= w0) & (t <= w1) & np.isfinite(y) & np.isfinite(v)
    if weighted:  # a sample without its errors cannot be weighted
        ok &= np.isfinite(d["y_err_m"].to_numpy(float)) & np.isfinite(
            d["v_err_m_s"].to_numpy(float))
    if ok.sum() < 5:
        raise InputError(f"{tracked}: only {int(ok.sum())} sample(s) with y and v"
                         f"{' and their errors' if weighted else ''} lie in the "
                         f"window {w0:g}-{w1:g} s after impact; track more of the drop or "
                         "change --window.")
    if weighted:
        sy, sv = d["y_err_m"].to_numpy(float)[ok], d["v_err_m_s"].to_numpy(float)[ok]
        weighting = "the tracking's errors (columns y_err_m, v_err_m_s)"
    else:
        sy = np.full(ok.sum(), max(float(np.nanmax(np.abs(y[ok]))), 1e-4))
        sv = np.full(ok.sum(), v0)
        weighting = ("the data's scales (no y_err_m / v_err_m_s columns): the largest depth "
                     f"in the window, {sy[0] * 100:.3g} cm, and v0, {v0 * 100:.4g} cm/s")
    if not (np.all(sy > 0) and np.all(sv > 0)):
        raise InputError(f"{tracked}: y_err_m and v_err_m_s must be > 0 in the window.")
    return {"t": t[ok], "y": y[ok], "v": v[ok], "sy": sy, "sv": sv, "sy_track": sy,
            "sv_track": sv, "errors": weighted, "v0": v0, "v0_at": traj.v0_at,
            "filter": _velocity_filter(traj.meta, d, t, ok, shift), "meta": traj.meta,
            "weighting": weighting, "path": str(tracked), "name": traj.name}


def _velocity_filter(meta: dict, d, t, ok, shift) -> dict | None:
    """How the experiment's v was made from its y, to be made so from a run's; or None.

    ``granimpact track`` (and :func:`granimpact.kinematics.read_measurement` for a
    table without a v column) differentiates y by a Savitzky-Golay filter, split at
    impact, over about 10 ms: across the impact's sharp drop in speed that smooths v
    by several cm/s. A run's v is exact, so the loss compares like with like only if
    the run's y, sampled at the experiment's frames (the same gaps), goes through
    the same filter: this holds what that needs.
    """
    how = meta  # granimpact track's sidecar; else a table's note, where v was derived
    if "savgol_window" not in how:
        how = meta.get("measurement", {})
        if "v_m_s" not in how.get("derived", ()):
            return None  # v measured otherwise: compared as it is
    # both split at their own t = 0 (impact), which lies at -shift on the surface clock
    return {"window": int(how["savgol_window"]),
            "polyorder": int(how.get("savgol_polyorder", 2)),
            "split_s": -(shift if np.isfinite(shift) else 0.0),
            "t": t, "tracked": np.isfinite(d["y_m"].to_numpy(float)),
            "index": np.flatnonzero(ok)}


def _weighting(exp: dict, real: dict | None) -> str:
    if real is None:
        return exp["weighting"] + "; the bed's randomness not measured (its runs failed)"
    spread = (f"the bed's randomness (the seeds' spread, {real['y_spread_m'] * 1e3:.3g} mm "
              f"in y and {real['v_spread_m_s'] * 100:.3g} cm/s in v, measured "
              f"{_where(real)})")
    if exp["errors"]:
        return f"{exp['weighting']} and {spread}, in quadrature"
    return f"{spread} alone (the table has no y_err_m / v_err_m_s columns)"


def _where(real: dict) -> str:
    if real.get("where"):
        return f"on {real['measured_on']} seeds each of {real['where']}"
    return f"on {real['measured_on']} seeds at the first trial's values"


def _expected(real: dict | None) -> dict:
    """The loss a model that fits within the weights' errors gives: 1 per term, with
    the scatter of a chi-squared of ``n_eff`` independent samples per term."""
    if not real:
        return {"mean": 2.0, "sd": None}
    return {"mean": 2.0, "sd": math.sqrt(2.0 / real["n_eff_y"] + 2.0 / real["n_eff_v"])}


#: How many of the expected loss's standard deviations above its mean a loss at the best
#: point says the model misses the drop (and the intervals understate).
MISFIT_SD = 3.0


def _caution(result: dict, exp: dict) -> str:
    """Why the intervals may be too narrow; or ''.

    Where the bed's randomness could not be measured it is not weighed: the
    intervals hold the tracking's errors alone (on three known points of the paper's
    bed that left 3 of 6 known values outside them, docs/calibration.md). With it
    measured, a loss at the best point well above what a model fitting within the
    errors gives (:data:`MISFIT_SD`) says the search has not found the minimum or
    the model misses the drop. An interval from the bracket of trials (too few for
    the surrogate) is said to be one.
    """
    real = result["noise"]["realization"]
    if real is None:
        return ("the bed's randomness could not be measured (its runs failed): it is not in "
                "the loss's weights, so the intervals hold only the tracking's errors and may "
                "be far too narrow (a drop is one realisation of a random bed)")
    e = result["loss"]["expected"]
    lim = e["mean"] + MISFIT_SD * e["sd"]
    if result["loss_at_best"] is not None and result["loss_at_best"] > lim:
        return (f"the loss at the best point, {result['loss_at_best']:.3g}, is above the "
                f"{lim:.3g} that a model fitting within the tracking's errors and the bed's "
                f"randomness would give ({e['mean']:g} + {MISFIT_SD:g} x {e['sd']:.2g}): the "
                "search has not found the minimum (a larger --budget), or the model misses "
                "this drop beyond those; the intervals hold neither; look at the overlay and "
                "the landscape")
    if result.get("uncertainty_method") == "bracket":
        return ("too few trials for the surrogate, so each interval is only the range of the "
                "trials within the loss's rise of the best, not a statistical interval: along "
                "a valley where the parameters trade against each other it spans only the "
                "trials run there; read the two-sigma interval and the landscape")
    return ""


def _file_hash(path) -> str:
    p = Path(path)
    p = p / "trajectory.csv" if p.is_dir() else p.with_suffix(".csv")
    return hashlib.sha256(p.read_bytes()).hexdigest()[:16]


# ------------------------------------------------------------------ the loss
def _sim_at(folder: Path, exp: dict):
    """A run's y and v on the surface clock at the experiment's samples, as its camera
    and filter would have measured them: y interpolated at its frames, v from that y
    by the experiment's own Savitzky-Golay filter (``exp["filter"]``, where it has one)."""
    from granimpact.kinematics import savgol_derivatives

    d = read_run(folder).trajectory.data
    shift, _ = surface_crossing_s(d)
    ts = d["t_s"].to_numpy(float) - (shift if np.isfinite(shift) else 0.0)
    f = exp.get("filter")
    if f is None:
        y = np.interp(exp["t"], ts, d["y_m"].to_numpy(float), right=np.nan)
        v = np.interp(exp["t"], ts, d["v_m_s"].to_numpy(float), right=np.nan)
        return y, v
    y = np.interp(f["t"], ts, d["y_m"].to_numpy(float), left=np.nan, right=np.nan)
    y[~f["tracked"]] = np.nan  # the experiment's gaps, where its filter stops too
    v, _ = savgol_derivatives(f["t"], y, window=f["window"], split_at=f["split_s"],
                              polyorder=f["polyorder"])
    return y[f["index"]], v[f["index"]]


def _chi2(exp, y, v) -> float:
    ry = (y - exp["y"]) / exp["sy"]
    rv = (v - exp["v"]) / exp["sv"]
    return float(np.mean(ry ** 2) + np.mean(rv ** 2))


def trial_loss(exp: dict, folders) -> dict:
    """The loss of one trial: its seeds' mean trajectory against the experiment.

    Returns
    -------
    dict
        ``loss`` (of the seed-mean trajectory), ``loss_per_seed``,
        ``loss_noise`` (standard error of the per-seed losses, the seed-to-seed
        noise of ``loss``), ``y_spread_m`` and ``v_spread_m_s`` (RMS over the
        window of the seeds' standard deviation of y and v).
    """
    ys, vs = zip(*(_sim_at(f, exp) for f in folders))
    ys, vs = np.array(ys), np.array(vs)
    if not (np.all(np.isfinite(ys)) and np.all(np.isfinite(vs))):
        raise InputError("a run of this trial ends, on the surface clock, before the "
                         "loss's window does (its first contact came long before the "
                         "surface crossing); shorten --window.")
    per = [_chi2(exp, y, v) for y, v in zip(ys, vs)]
    n = len(per)
    return {"loss": _chi2(exp, ys.mean(0), vs.mean(0)), "loss_per_seed": per,
            "loss_noise": float(np.std(per, ddof=1) / math.sqrt(n)) if n > 1 else None,
            "y_spread_m": float(np.sqrt(np.mean(ys.std(0, ddof=1) ** 2))) if n > 1 else None,
            "v_spread_m_s": float(np.sqrt(np.mean(vs.std(0, ddof=1) ** 2))) if n > 1 else None,
            "y_mean_m": ys.mean(0), "v_mean_m_s": vs.mean(0), "y_m": ys, "v_m_s": vs}


# ------------------------------------------------------------------ the bed's randomness
#: Bed seeds the bed's randomness is measured on, at least (the calibration's seeds and
#: more, at the first trial's values): with two, the variance of a deviation that
#: persists over the window rests on about one number.
REALIZATION_SEEDS = 4


def realization(exp: dict, runs: list, trial_seeds: int) -> dict | None:
    """The bed's randomness, measured on runs: what the loss's weights add.

    ``runs`` holds, per parameter set, its seeds' (y, v) at the experiment's
    samples (arrays of shape (seeds, samples)). The experiment is one realisation
    of a bed the calibration never runs, and a trial's mean another, of its
    ``trial_seeds`` seeds: their difference scatters by ``s^2 (1 + 1/trial_seeds)``
    beyond the tracking's errors, s^2 the variance between seeds (mean over the
    window). Its integrated autocorrelation time over the samples
    (:func:`granimpact.kinematics.autocorrelation_time`, on the seeds' deviations from
    their mean) says how many independent samples the
    window holds: ``n_eff = samples / tau``, with the tracking's white errors
    shortening tau in proportion to their share of the variance.

    Returns
    -------
    dict or None
        ``y_spread_m``, ``v_spread_m_s`` (s of y and v), ``seeds`` (the trials'),
        ``measured_on`` (seeds per set) and ``sets``, ``tau_y``, ``tau_v``
        (samples), ``n_eff_y``, ``n_eff_v`` and ``delta`` (``1/n_eff_y +
        1/n_eff_v``, the rise of the loss one standard deviation from its minimum;
        the sum, not ``2 / (n_eff_y + n_eff_v)``, because v's deviation is y's
        derivative: tests/granimpact/test_calibration.py measures the coverage);
        None with fewer than two seeds.
    """
    runs = [(ys, vs) for ys, vs in runs if len(ys) > 1]
    if not runs:
        return None
    k = 1.0 + 1.0 / trial_seeds
    s2y = float(np.mean([np.mean(ys.var(0, ddof=1)) for ys, _ in runs]))
    s2v = float(np.mean([np.mean(vs.var(0, ddof=1)) for _, vs in runs]))
    n = len(exp["t"])
    out = {"y_spread_m": math.sqrt(s2y), "v_spread_m_s": math.sqrt(s2v),
           "seeds": int(trial_seeds), "measured_on": len(runs[0][0]), "sets": len(runs),
           "samples": n}
    for q, s2, track in (("y", s2y, exp["sy_track"]), ("v", s2v, exp["sv_track"])):
        dev = np.concatenate([(a - a.mean(0)) for a in
                              (ys if q == "y" else vs for ys, vs in runs)])
        tau = autocorrelation_time(dev)
        t2 = float(np.mean(track ** 2)) if exp["errors"] else 0.0  # no errors: none known
        share = k * s2 / (k * s2 + t2) if k * s2 + t2 > 0 else 0.0
        out[f"tau_{q}"] = 1.0 + share * (tau - 1.0)
        out[f"n_eff_{q}"] = n / out[f"tau_{q}"]
    out["delta"] = 1.0 / out["n_eff_y"] + 1.0 / out["n_eff_v"]
    return out


def weigh(exp: dict, real: dict | None) -> dict:
    """The experiment with the loss's weights: the tracking's errors and, where
    measured, the bed's randomness (:func:`realization`) added in quadrature."""
    if not real:
        return dict(exp, sy=exp["sy_track"], sv=exp["sv_track"])
    k = 1.0 + 1.0 / real["seeds"]
    ty, tv = (exp["sy_track"], exp["sv_track"]) if exp["errors"] else (0.0, 0.0)
    ones = np.ones_like(exp["t"])
    return dict(exp, sy=np.sqrt(ty ** 2 + k * real["y_spread_m"] ** 2) * ones,
                sv=np.sqrt(tv ** 2 + k * real["v_spread_m_s"] ** 2) * ones)


# ------------------------------------------------------------------ the search space
def _to_unit(key, value, bounds):
    lo, hi = bounds[key]
    if key in LOG_SCALED:
        return (math.log10(value) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))
    return (value - lo) / (hi - lo)


def _from_unit(key, u, bounds):
    lo, hi = bounds[key]
    if key in LOG_SCALED:
        return 10 ** (math.log10(lo) + u * (math.log10(hi) - math.log10(lo)))
    return lo + u * (hi - lo)


#: Grid points per parameter of the profile over the surrogate (p fitted parameters):
#: the profile's resolution, 0.5% of the range for two.
PROFILE_GRID = {1: 2001, 2: 201, 3: 51, 4: 25}

#: Rounds of ``edge`` trials: after the search, trials where the surrogate puts the
#: ends of each one-sigma interval, so that the ends are measured, not extrapolated.
EDGE_ROUNDS = 3

#: Edge trials closer than this (unit coordinates) to a trial run before are not run.
EDGE_MIN_DISTANCE = 0.02


def _surrogate(U: np.ndarray, L: np.ndarray, noise: np.ndarray):
    """A Gaussian process of log(loss) over the unit-scaled parameters: scikit-learn's
    ``GaussianProcessRegressor``, a Matern-5/2 kernel with one length per parameter and
    a fitted white noise, each trial's own seed noise (``loss_noise / loss``, the
    log's standard error) added to its variance. Its hyperparameters are fitted by
    marginal likelihood (4 restarts, seeded: the same trials give the same surface).
    Returns a function of unit points (n, p) -> predicted loss."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    z = np.log(np.maximum(L, 1e-12))
    mean, scale = float(z.mean()), float(z.std()) or 1.0
    sd = np.minimum(noise / L, 1.0) / scale
    p = U.shape[1]
    kernel = (ConstantKernel(1.0, (1e-2, 1e2))
              * Matern(length_scale=np.full(p, 0.3), length_scale_bounds=(0.02, 10.0), nu=2.5)
              + WhiteKernel(1e-2, (1e-6, 1.0)))
    gp = GaussianProcessRegressor(kernel, alpha=sd ** 2 + 1e-10, n_restarts_optimizer=4,
                                  random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp.fit(U, (z - mean) / scale)
    return lambda X: np.exp(mean + scale * gp.predict(X))


def _profile(done: list, params: tuple, bounds: dict) -> dict:
    """The profile of the surrogate's loss along each parameter: its minimum over the
    others at each value, on a grid (:data:`PROFILE_GRID`)."""
    p = len(params)
    done = sorted(done, key=lambda t: (t["loss"], t["number"]))  # one order, one surface
    U = np.array([[_to_unit(k, t["params"][k], bounds) for k in params] for t in done])
    L = np.array([t["loss"] for t in done])
    noise = np.array([t.get("loss_noise") or 0.0 for t in done])
    f = _surrogate(U, L, noise)
    g = np.linspace(0.0, 1.0, PROFILE_GRID.get(p, 15))
    G = np.stack(np.meshgrid(*([g] * p), indexing="ij"), -1).reshape(-1, p)
    S = np.concatenate([f(G[i:i + 50_000]) for i in range(0, len(G), 50_000)])
    j = int(np.argmin(S))
    return {"grid": g, "points": G, "loss": S, "best": G[j], "min": float(S[j]),
            "surrogate": f}


def _region_ends(prof: dict, level: float, params: tuple) -> tuple:
    """Each parameter's range (unit) where its profile is within ``level`` of the
    surrogate's minimum, and at each end the grid point of least loss there (where
    the valley ends, along that parameter)."""
    inside = prof["loss"] <= prof["min"] + level
    pts, loss = prof["points"][inside], prof["loss"][inside]
    ranges, ends = [], []
    for i in range(len(params)):
        lo, hi = float(pts[:, i].min()), float(pts[:, i].max())
        ranges.append((lo, hi))
        for u in (lo, hi):
            at = np.flatnonzero(pts[:, i] == u)
            ends.append(pts[at[np.argmin(loss[at])]])
    return ranges, ends


def uncertainty(trials: list, params: tuple, bounds: dict, rise: float | None) -> dict:
    """The best point and each parameter's uncertainty from the trials' losses.

    A surrogate of the loss (:func:`_surrogate`, a Gaussian process of log(loss)
    over the unit-scaled parameters, log10 for :data:`LOG_SCALED`) is fitted to
    every finished ``search`` and ``edge`` trial; the best point is its minimum, and
    the loss's profile along each parameter (the surrogate's minimum over the others
    at each value) gives the interval: one standard deviation where the profile has
    risen by ``rise`` from the minimum, two where it has risen by ``4 rise``
    (``method="profile"``). For a quadratic loss that is ``sqrt(2 rise (H^-1)_ii)``;
    along a curved valley of traded parameters it follows the valley. With fewer
    than ``(p + 1)(p + 2) / 2 + 2`` trials (p parameters), or no rise, the range of
    the trials within ``rise`` (and ``4 rise``) of the best is reported instead
    (``method="bracket"``).

    Returns
    -------
    dict
        ``method``, ``best`` {keyword: value}, ``sigma`` {keyword: half the
        one-sigma interval, in the parameter's unit}, ``interval`` {keyword: [low,
        high]: one sigma}, ``interval_2sigma``, ``clipped`` (the parameters whose
        one-sigma interval reaches a bound), ``edges`` (the points that hold the
        one-sigma intervals' ends: where the surrogate says the valley ends),
        ``reason`` (why the profile was not used, or "").
    """
    done = sorted((t for t in trials if t.get("loss") is not None
                   and t["kind"] in ("search", "edge")), key=lambda t: t["loss"])
    if not done:
        raise InputError("no trial finished: every run failed (errors in DIR/sweep/sweep.json).")
    p = len(params)
    need = (p + 1) * (p + 2) // 2
    best_trial = done[0]
    if len(done) >= need + 2 and rise and rise > 0:
        prof = _profile(done, params, bounds)
        one, ends = _region_ends(prof, rise, params)
        two, _ = _region_ends(prof, 4 * rise, params)
        best, sigma, interval, interval2, clipped = {}, {}, {}, {}, []
        for i, k in enumerate(params):
            best[k] = _from_unit(k, float(prof["best"][i]), bounds)
            interval[k] = [_from_unit(k, u, bounds) for u in one[i]]
            interval2[k] = [_from_unit(k, u, bounds) for u in two[i]]
            sigma[k] = 0.5 * (interval[k][1] - interval[k][0])
            if one[i][0] <= 0.0 or one[i][1] >= 1.0:
                clipped.append(k)
        edges = [{k: _from_unit(k, float(u[i]), bounds) for i, k in enumerate(params)}
                 for u in ends]
        return {"method": "profile", "best": best, "sigma": sigma, "interval": interval,
                "interval_2sigma": interval2, "clipped": clipped, "edges": edges,
                "best_from": "the surrogate's minimum", "reason": "",
                "trials_fitted": len(done), "surrogate_min": prof["min"]}
    if not rise:
        reason = ("no rise to measure against (the bed's randomness not measured, and one "
                  "seed per trial)")
    else:
        reason = f"{len(done)} finished trial(s); the profile needs {need + 2} or more"
    near = [t for t in done if t["loss"] <= best_trial["loss"] + (rise or 0.0)]
    near2 = [t for t in done if t["loss"] <= best_trial["loss"] + 4 * (rise or 0.0)]
    best, sigma, interval, two = {}, {}, {}, {}
    for k in params:
        vals = [t["params"][k] for t in near]
        best[k] = best_trial["params"][k]
        interval[k] = [min(vals), max(vals)]
        two[k] = [min(t["params"][k] for t in near2), max(t["params"][k] for t in near2)]
        sigma[k] = 0.5 * (interval[k][1] - interval[k][0]) if len(near) > 1 else None
    return {"method": "bracket", "best": best, "sigma": sigma, "interval": interval,
            "interval_2sigma": two, "clipped": [], "edges": [], "best_from": "the best trial",
            "reason": reason, "trials_fitted": len(near)}


# ------------------------------------------------------------------ one calibration
@dataclasses.dataclass(frozen=True)
class _Plan:
    """What a calibration's trials share: the runs' settings, seeds and space."""

    exp: dict
    preset: object
    params: tuple
    bounds: dict
    seeds: tuple
    dt_s: float
    duration_s: float
    window_s: tuple

    def configs(self, values: dict, seeds=None) -> list:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # said once by calibrate, not once per run
            return [S.run_config(self.exp["v0"], s, preset=self.preset,
                                 duration_s=self.duration_s, dt_s=self.dt_s,
                                 snapshot_times_s=(), contact_windows_s=(),
                                 v0_at=self.exp["v0_at"], **values)
                    for s in (self.seeds if seeds is None else seeds)]


def _folders(out: Path, configs) -> list:
    from granimpact.formats import run_folder_name

    return [out / SWEEP_DIR / "runs" / run_folder_name(c["v0_m_s"], c["seed"], S.run_key(c))
            for c in configs]


def _run_trials(plan: _Plan, trials: list, out: Path, run_kw: _Connection) -> None:
    """Run the trials' configurations in one sweep and put each trial's loss in it."""
    configs = [c for t in trials for c in plan.configs(t["params"])]
    m = run_kw.execute(configs, out, {"calibration": str(out)})
    state = {e["key"]: e for e in m["runs"]}
    for t in trials:
        cfgs = plan.configs(t["params"])
        keys = [S.run_key(c) for c in cfgs]
        t["run_keys"] = keys
        bad = [state[k] for k in keys if state[k]["state"] != "finished"]
        if bad:
            t.update(state="failed", loss=None, error=bad[0].get("error") or bad[0]["state"])
            continue
        try:
            res = trial_loss(plan.exp, _folders(out, cfgs))
        except InputError as exc:
            t.update(state="failed", loss=None, error=str(exc))
            continue
        t.update(state="finished", error=None, **{k: v for k, v in res.items()
                                                  if not isinstance(v, np.ndarray)})


def _measure_realization(plan: _Plan, trials: list, out: Path,
                         run_kw: _Connection) -> dict | None:
    """The bed's randomness at the first finished trial's values, on the calibration's
    seeds and more, to :data:`REALIZATION_SEEDS` (their runs kept with the trials')."""
    done = [t for t in trials if t.get("state") == "finished"]
    if not done:
        return None
    first = plan.seeds[0]
    seeds = tuple(range(first, first + max(len(plan.seeds), REALIZATION_SEEDS)))
    configs = plan.configs(done[0]["params"], seeds)
    m = run_kw.execute(configs, out, {"calibration": str(out)})
    state = {e["key"]: e["state"] for e in m["runs"]}  # the folder's every run: ours only
    if any(state.get(S.run_key(c)) != "finished" for c in configs):
        return None  # measured again after the next batch
    ys, vs = zip(*(_sim_at(f, plan.exp) for f in _folders(out, configs)))
    ys, vs = np.array(ys), np.array(vs)
    if not (np.all(np.isfinite(ys)) and np.all(np.isfinite(vs))):
        return None
    real = realization(plan.exp, [(ys, vs)], len(plan.seeds))
    real["params"] = dict(done[0]["params"])
    return real


def _reweigh(plan: _Plan, trials: list, out: Path, real: dict | None) -> None:
    """Weigh the loss by the tracking's errors and the bed's randomness ``real``, and
    compute the finished trials' losses again with those weights."""
    plan.exp.update(weigh(plan.exp, real))
    for t in trials:
        if t.get("state") == "finished":
            res = trial_loss(plan.exp, _folders(out, plan.configs(t["params"])))
            t.update({k: v for k, v in res.items() if not isinstance(v, np.ndarray)})


def _study(plan: _Plan, done: list, sampler_seed: int):
    import optuna
    from optuna.distributions import FloatDistribution

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    dists = {k: FloatDistribution(*plan.bounds[k], log=k in LOG_SCALED) for k in plan.params}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.TPESampler(seed=sampler_seed, multivariate=True,
                                             constant_liar=True,
                                             n_startup_trials=max(4, 2 * len(plan.params)))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    for t in done:
        if t["kind"] == "search" and t.get("loss") is not None:
            study.add_trial(optuna.trial.create_trial(params=t["params"], distributions=dists,
                                                      value=t["loss"]))
    return study, dists


def _settings(plan: _Plan, tracked, profile: str, units=None) -> dict:
    return {"tracked_sha256": _file_hash(tracked), "units": units,
            "v0_m_s": plan.exp["v0"], "params": list(plan.params),
            "bounds": {k: list(v) for k, v in plan.bounds.items()},
            "seeds": list(plan.seeds), "profile": profile, "dt_s": plan.dt_s,
            "duration_s": plan.duration_s, "window_s": list(plan.window_s),
            "preset": plan.preset.to_dict(), "simulation_code": S._physics_hash()}


def calibrate(tracked, *, out, params=DEFAULT_PARAMS, bounds=None, budget: int = 40,
              seeds: int = 2, seed: int = 0, profile: str = "quick", preset=S.FROM_PROFILE,
              dt_s=S.FROM_PROFILE, window_s=WINDOW_S, batch: int = 2,
              scheduler: str | None = None, workers: int | None = None,
              threads: int | None = None, units: str | None = None, v0_m_s=None,
              progress: bool = True) -> dict:
    """The ``granimpact calibrate`` command: fit contact parameters to one tracked drop.

    Parameters
    ----------
    tracked : path
        A tracked trajectory CSV (``granimpact track``) with ``v0_m_s`` in its
        sidecar, or a lab's own table of ``t, y`` (``units``, ``v0_m_s``).
    out : path
        Output folder: ``calibration.json``, ``trials.json``, ``index.html``,
        ``figures/`` (overlay, loss landscape) and the trials' runs in ``sweep/``.
    params : str or sequence of str
        The fitted parameters, of :data:`PARAMETERS` (``"mu,gamma_s"``); the
        others keep the preset's values.
    bounds : str or dict, optional
        Search ranges, ``"mu=0.1:1.0,gamma_s=1e3:5e4"``; default :data:`DEFAULT_BOUNDS`.
    budget : int
        Search trials (each ``seeds`` runs); the check trial at the best point is one more.
    seeds : int
        Bed seeds per trial, ``seed`` to ``seed + seeds - 1``, the same for every trial.
    seed : int
        The first bed seed, and the sampler's seed.
    profile : {"quick", "paper"}
        Where the preset and time step come from (:data:`granimpact.sweep.PROFILES`).
    preset : str, simulate.Preset or path, optional
        The bed and projectile: a preset name, or a JSON file of the lab's own
        (:func:`setup_of`); default the profile's.
    dt_s : float, optional
        Time step, s; default the profile's.
    window_s : (float, float)
        The loss's window, s after impact (default 0-0.15 s: impact and penetration).
    batch : int
        Trials asked of the sampler and run at once (their runs in one Dask sweep).
    scheduler, workers, threads
        Where the runs go (:func:`granimpact.sweep.execute`).
    units : str, optional
        Units of a lab's own table's bare ``t, y`` columns, like ``"cm,ms"``.
    v0_m_s : float, optional
        The impact speed of a lab's own table without one (else fitted from its
        free fall, :func:`granimpact.kinematics.read_measurement`).
    progress : bool
        A progress bar of trials finished, with the best loss so far.

    Returns
    -------
    dict
        What ``calibration.json`` holds: ``parameters`` (the best values, every
        contact parameter), ``fitted``, ``uncertainty``, ``loss_at_best``,
        ``noise``, ``trials``, ``setup``, ``loss``, ``files``.

    Raises
    ------
    InputError
        An unknown parameter, empty, inverted or unstable bounds (naming the
        limit), a tracked file without v0, a budget below 1, a calibration
        folder made with other settings; trials finished before are kept.

    Examples
    --------
    Bounds are checked against the stable time step before anything is read or run:

    >>> calibrate("drop.csv", out="cal", bounds="gamma_s=1e3:2e5")  # quick: dt = 5 us
    Traceback (most recent call last):
    ...
    granimpact.errors.InputError: `--bounds` gamma_s: 200000 1/s is beyond the stable time \
step: at dt = 5e-06 s the lightest contact (4.9e-05 kg grains) is stable only for gamma_s \
< 1.33e+05 1/s; lower the bound or pass a smaller --dt.
    """
    check_out_dir(out)  # before reading anything
    prof = S.get_profile(profile)
    names = parse_params(params)
    rng = parse_bounds(bounds, names)
    budget = whole("--budget", budget, "Give the number of trials, >= 1 (40 by default).",
                   minimum=1)
    n_seeds = whole("--seeds", seeds, "Give the bed seeds per trial, >= 1 (2 measure the "
                    "noise).", minimum=1)
    first = whole("--seed", seed, "Give the first bed seed, >= 0.", minimum=0)
    n_batch = whole("--batch", batch, "Give the trials run at once, >= 1.", minimum=1)
    pre = setup_of(S._pick(preset, prof.preset))
    dt = float(S._pick(dt_s, prof.dt_s))
    _check_stable(rng, pre, dt)
    w0, w1 = _window(window_s)
    if scheduler:
        scheduler = S.check_scheduler(scheduler)
    exp = _experiment(tracked, (w0, w1), units=units, v0_m_s=v0_m_s)
    d = pre.projectile.diameter_m
    _check_projectile(d, exp, f"the bed {pre.name!r} drops a {d * 100:.3g} cm one: give the "
                              "lab's own (--preset SETUP.json) for a calibration of this drop")
    plan = _Plan(exp=exp, preset=pre, params=names, bounds=rng,
                 seeds=tuple(range(first, first + n_seeds)), dt_s=dt,
                 duration_s=round(w1 + MARGIN_S, 9), window_s=(w0, w1))
    # every run's configuration is valid; a warning (a contact resolved by fewer than 20
    # steps) is said once, for the stiffest trial the bounds allow
    S.run_config(exp["v0"], first, preset=pre, duration_s=plan.duration_s, dt_s=dt,
                 snapshot_times_s=(), contact_windows_s=(), **{k: rng[k][1] for k in names})
    out = check_out_dir(out)
    settings = _settings(plan, tracked, profile, units)
    trials, real = _load_trials(out, settings)
    bar = _bar(budget, trials, progress)
    with contextlib.ExitStack() as stack:
        run_kw = _Connection(stack, scheduler, n_batch * n_seeds, workers, threads)
        if trials:  # every loss computed again from the finished runs, by this code
            real = _measure_realization(plan, trials, out, run_kw)
            _reweigh(plan, trials, out, real)
        try:
            real = _search(plan, trials, out, settings, run_kw, budget, n_batch, first, bar,
                           real)
        finally:
            if bar is not None:
                bar.close()
        return _finish(plan, trials, out, settings, run_kw, real, progress)


class _Connection:
    """The Dask client of a calibration, made on the first batch that has runs to do."""

    def __init__(self, stack, scheduler, runs, workers, threads):
        self.stack, self.args = stack, (scheduler, runs, workers, threads)
        self.conn = None

    def execute(self, configs, out: Path, settings: dict, progress: bool = False) -> dict:
        scheduler, runs, workers, threads = self.args
        if self.conn is None and any(
                finished_key(f) != S.run_key(c) for c, f in zip(configs,
                                                                _folders(out, configs))):
            self.conn = self.stack.enter_context(S.connect(
                scheduler, runs=runs, workers=workers, threads=threads))
        return S.execute(configs, out=out / SWEEP_DIR, merge=True, progress=progress,
                         settings=settings, connection=self.conn)


def _search(plan: _Plan, trials: list, out: Path, settings: dict, run_kw: _Connection,
            budget: int, n_batch: int, first: int, bar, real: dict | None) -> dict | None:
    """Ask the sampler ``n_batch`` trials at a time, run them, tell it, to the budget.

    The first trial is the preset's own values (the paper's), where the bounds hold them.
    The bed's randomness (:func:`realization`) is measured on the first batch with a
    finished trial, and weighs every loss from then on (those before computed again),
    so that the loss does not change during the search; it is returned."""
    names, rng = plan.params, plan.bounds
    while _n_search(trials) < budget:
        done = [t for t in trials if t["state"] == "finished"]
        study, dists = _study(plan, done, first + len(trials))
        if not trials:
            start = {k: getattr(plan.preset.model, k) for k in names}
            if all(rng[k][0] <= start[k] <= rng[k][1] for k in names):
                study.enqueue_trial(start)
        new = []
        for _ in range(min(n_batch, budget - _n_search(trials))):
            ot = study.ask(dists)
            new.append({"number": len(trials) + len(new), "kind": "search",
                        "params": {k: float(ot.params[k]) for k in names},
                        "state": "pending"})
        _run_trials(plan, new, out, run_kw)
        trials += new
        if real is None:
            real = _measure_realization(plan, trials, out, run_kw)
            if real is not None:
                _reweigh(plan, trials, out, real)
        _save_trials(out, settings, trials, real)
        if bar is not None:
            bar.update(len(new))
            bar.set_postfix_str(f"best loss {_best_loss(trials):.4g}")
    return real


def _window(window_s) -> tuple:
    try:
        w0, w1 = (float(v) for v in window_s)
    except (TypeError, ValueError):
        raise InputError(f"`--window` must be START,END in s after impact, got "
                         f"{window_s!r}; the default is 0,0.15.") from None
    if not (math.isfinite(w0) and math.isfinite(w1)) or w0 < 0 or w1 <= w0:
        raise InputError(f"`--window` {w0:g},{w1:g}: give 0 <= START < END, in s after "
                         "impact (default 0,0.15: impact and penetration).")
    return w0, w1


def _n_search(trials) -> int:
    return sum(t["kind"] == "search" for t in trials)


def _best_loss(trials) -> float:
    losses = [t["loss"] for t in trials if t.get("loss") is not None and t["kind"] == "search"]
    return min(losses) if losses else math.nan


def _bar(budget: int, trials: list, progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=budget, initial=_n_search(trials), desc="calibrate", unit="trial",
                file=sys.stderr, disable=None)


def _load_trials(out: Path, settings: dict) -> tuple:
    """The trials a calibration in ``out`` finished before, and the bed's randomness it
    measured (its losses are computed again from the runs); refuse other settings."""
    path = out / TRIALS_FILE
    if not path.exists():
        return [], None
    try:
        old = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return [], None
    before = old.get("settings", {})
    differ = [k for k in sorted(set(before) | set(settings))
              if json.dumps(before.get(k), sort_keys=True) != json.dumps(settings.get(k),
                                                                          sort_keys=True)]
    if differ:
        raise InputError(f"--out {out} holds a calibration made with other settings "
                         f"({', '.join(differ)} differ); choose another --out, or remove "
                         f"{path} to start afresh (the runs in {out / SWEEP_DIR} are "
                         "reused where they match).")
    return ([t for t in old.get("trials", []) if t["kind"] == "search"],
            old.get("realization"))


def _save_trials(out: Path, settings: dict, trials: list, real: dict | None) -> None:
    write_json(out / TRIALS_FILE, {"settings": settings, "trials": trials,
                                   "realization": real})


def _noise_near_best(trials: list, p: int) -> float | None:
    """The seed-to-seed noise of the loss near its minimum: the median of the trials'
    ``loss_noise`` over the best ``(p + 1)(p + 2) / 2 + 2`` (the fewest the surrogate
    is fitted to, for p parameters). The noise grows with the loss (on a known point of
    the paper's bed, a median of 0.20 over the best trials, 1.3 over all of them), and
    it is trials near the minimum that the uncertainty compares."""
    near = _near_best(trials, p)
    return float(np.median([t["loss_noise"] for t in near])) if near else None


def _near_best(trials: list, p: int) -> list:
    """The best ``(p + 1)(p + 2) / 2 + 2`` finished search and edge trials of two or more
    seeds, by loss: the trials near the minimum that the noise and the bed's randomness
    are measured on."""
    done = sorted((t for t in trials if t["kind"] != "check" and t.get("loss") is not None
                   and t.get("loss_noise") is not None), key=lambda t: t["loss"])
    return done[: (p + 1) * (p + 2) // 2 + 2]


def _realization_near_best(plan: _Plan, trials: list, out: Path,
                           real: dict | None) -> dict | None:
    """The bed's randomness where the answer is: the seeds' spread pooled over the best
    ``(p + 1)(p + 2) / 2 + 2`` trials (their own runs: nothing more is run). It is what
    the experiment's own realisation scatters by near the best point, and it can differ
    much from the spread at the first trial's values, which weighs the search (on the
    paper's bed, 0.6 mm and 2.5 cm/s at the paper's values, 1.6-2.0 mm and 3.3-4.6
    cm/s along the valley of good fits: docs/calibration.md). ``real`` (the search's) is kept where
    the best trials hold fewer seeds' differences than it was measured on."""
    near = _near_best(trials, len(plan.params))
    if real is not None and len(near) * (len(plan.seeds) - 1) < real["measured_on"] - 1:
        return real
    runs = []
    for t in near:
        ys, vs = zip(*(_sim_at(f, plan.exp) for f in _folders(out, plan.configs(t["params"]))))
        runs.append((np.array(ys), np.array(vs)))
    new = realization(plan.exp, runs, len(plan.seeds))
    if new is None:
        return real
    new["trials"] = [t["number"] for t in near]
    new["where"] = f"the best {len(near)} trials"
    return new


def edge_points(trials: list, params: tuple, bounds: dict, rise: float | None) -> list:
    """The next edge round's points: those that hold the one-sigma intervals' ends
    (:func:`uncertainty`'s ``edges``), less any within :data:`EDGE_MIN_DISTANCE` (unit
    coordinates) of a trial run before or of another of them; none where the
    uncertainty is a bracket."""
    ran = [np.array([_to_unit(k, t["params"][k], bounds) for k in params])
           for t in trials if t["kind"] != "check"]
    new = []
    for point in uncertainty(trials, params, bounds, rise)["edges"]:
        u = np.array([_to_unit(k, point[k], bounds) for k in params])
        if min(np.linalg.norm(u - r) for r in ran) >= EDGE_MIN_DISTANCE:
            ran.append(u)
            new.append(dict(point))
    return new


def _edge_trials(plan: _Plan, trials: list, out: Path, settings: dict, run_kw: _Connection,
                 rise: float | None, real: dict | None, progress: bool) -> None:
    """:data:`EDGE_ROUNDS` rounds of trials where the surrogate puts the ends of the
    one-sigma intervals (``kind="edge"``, appended to ``trials``): each end is then a
    measured loss, and the surrogate is fitted again with it, so an interval that
    stopped short of a valley's unexplored length grows, and one the surrogate
    stretched shrinks."""
    from tqdm.auto import tqdm

    bar = tqdm(total=EDGE_ROUNDS, desc="edges", unit="round", file=sys.stderr,
               disable=None if progress else True)
    try:
        for _ in range(EDGE_ROUNDS):
            new = [{"number": len(trials) + i, "kind": "edge", "params": point,
                    "state": "pending"}
                   for i, point in enumerate(edge_points(trials, plan.params, plan.bounds,
                                                         rise))]
            if not new:
                break
            _run_trials(plan, new, out, run_kw)
            trials += new
            _save_trials(out, settings, trials, real)
            bar.update(1)
    finally:
        bar.close()


def _finish(plan: _Plan, trials: list, out: Path, settings: dict,
            run_kw: _Connection, real: dict | None, progress: bool = False) -> dict:
    """The bed's randomness near the best trials, the edge trials, the check trial at
    the best point, calibration.json, the figures and the page."""
    searched = real
    near = _realization_near_best(plan, trials, out, real)
    if near is not real:
        _reweigh(plan, trials, out, near)
    real = near

    def rise_now():
        # one standard deviation: the experiment's own realisation (delta) and the
        # trials' seed-to-seed noise, which moves the fitted surface, added
        noise = _noise_near_best(trials, len(plan.params))
        return noise, (noise or 0.0) + (real["delta"] if real else 0.0) or None

    _edge_trials(plan, trials, out, settings, run_kw, rise_now()[1], searched, progress)
    noise, rise = rise_now()
    unc = uncertainty(trials, plan.params, plan.bounds, rise)
    check = {"number": len(trials), "kind": "check", "params": dict(unc["best"]),
             "state": "pending"}
    _run_trials(plan, [check], out, run_kw)
    trials = trials + [check]
    _save_trials(out, settings, trials, searched)
    if check["state"] != "finished":
        raise InputError(f"the check run at the best point failed ({check['error']}); the "
                         f"{_n_search(trials)} trials are kept in {out / TRIALS_FILE}.")
    paper = {k: getattr(plan.preset.model, k) for k in S.CONTACT_PARAMETERS}
    best = {**paper, **unc["best"]}
    spreads = [t["y_spread_m"] for t in trials if t.get("y_spread_m") is not None]
    vspreads = [t["v_spread_m_s"] for t in trials if t.get("v_spread_m_s") is not None]
    exp = plan.exp
    result = {
        "schema": 1, "tool": f"granimpact {__version__}", "kind": "calibration",
        "parameters": best, "fitted": list(plan.params),
        "uncertainty": {k: {"sigma": unc["sigma"][k], "interval": unc["interval"][k],
                            "interval_2sigma": unc.get("interval_2sigma", {}).get(k),
                            "unit": UNITS[k],
                            "interval_reaches_bound": k in unc.get("clipped", ())}
                        for k in plan.params},
        "uncertainty_method": unc["method"], "uncertainty_reason": unc["reason"],
        "best_from": unc["best_from"], "loss_at_best": check["loss"],
        "loss_noise_at_best": check.get("loss_noise"),
        "best_trial": min((t for t in trials if t["kind"] in ("search", "edge")
                           and t.get("loss") is not None), key=lambda t: t["loss"]),
        "noise": {"loss": noise, "how": "median over the best (p + 1)(p + 2)/2 + 2 trials of "
                  "the standard error of their per-seed losses (std / sqrt(seeds))",
                  "y_spread_m": float(np.median(spreads)) if spreads else None,
                  "v_spread_m_s": float(np.median(vspreads)) if vspreads else None,
                  "realization": real, "realization_search": searched, "rise": rise,
                  "rise_how": "the loss's rise one standard deviation from its minimum: "
                              "realization.delta (the experiment's own realisation of the "
                              "bed) + loss (the trials' seed-to-seed noise)"},
        "loss": {"formula": "<((y_sim - y_exp)/sigma_y)^2> + <((v_sim - v_exp)/sigma_v)^2>, "
                            "y_sim and v_sim the mean over the seeds, on the surface clock; "
                            "sigma^2 = the tracking's error^2 + (1 + 1/seeds) the seeds' "
                            "variance (realization)",
                 "window_s": list(plan.window_s), "weighting": _weighting(exp, real),
                 "expected": _expected(real) if real or exp["errors"] else None,
                 "samples": len(exp["t"])},
        "experiment": {"path": exp["path"], "v0_m_s": exp["v0"],
                       "units": settings["units"], "sha256": settings["tracked_sha256"]},
        "setup": {"preset": plan.preset.to_dict(), "seeds": list(plan.seeds),
                  "dt_s": plan.dt_s, "duration_s": plan.duration_s,
                  "profile": settings["profile"], "bounds": settings["bounds"],
                  "sampler": "optuna TPESampler (multivariate, constant liar), ask/tell",
                  "simulation_code": settings["simulation_code"]},
        "trials": trials,
    }
    result["caution"] = _caution(result, exp)
    if result["caution"]:
        warnings.warn(result["caution"], Note, stacklevel=2)
    figs = [p for _, paths in _draw_calibration(plan, result, out).values() for p in paths]
    result["files"] = [CALIBRATION_FILE, TRIALS_FILE, "index.html", *figs]
    write_json(out / CALIBRATION_FILE, result)
    _write_page(out, result, figs)
    return result


# ------------------------------------------------------------------ figures and the page
def _save_figure(fig, folder: Path, name: str) -> list:
    from compare.figures import save_figure

    return [f"{folder.name}/{p.name}" for p in save_figure(fig, folder, name)]


def _overlay_axes(ax_y, ax_v, exp, res, label):
    """Experiment as points, each seed thin, the seed mean thick; paper units (cm, cm/s)."""
    t = exp["t"]
    for ys, vs in zip(res["y_m"], res["v_m_s"]):
        ax_y.plot(t, ys * 100, color="C0", lw=0.6, alpha=0.5)
        ax_v.plot(t, vs * 100, color="C0", lw=0.6, alpha=0.5)
    ax_y.plot(t, res["y_mean_m"] * 100, color="C0", lw=1.4, label=label)
    ax_v.plot(t, res["v_mean_m_s"] * 100, color="C0", lw=1.4, label=label)
    ax_y.plot(t, exp["y"] * 100, "o", ms=2.5, mfc="none", color="k", label="experiment")
    ax_v.plot(t, exp["v"] * 100, "o", ms=2.5, mfc="none", color="k", label="experiment")
    ax_y.set(xlabel="t (s)", ylabel="y (cm)")
    ax_v.set(xlabel="t (s)", ylabel="v (cm/s)")
    ax_y.invert_yaxis()
    ax_y.legend(loc="best")


def _draw_calibration(plan: _Plan, result: dict, out: Path) -> dict:
    """Draw and write the overlay and the loss landscape: {name: (Figure, paths)}."""
    import matplotlib

    from compare.figures import STYLE, new_figure

    check = result["trials"][-1]
    res = trial_loss(plan.exp, _folders(out, plan.configs(check["params"])))
    with matplotlib.rc_context(STYLE):
        fig = new_figure(7.5, 3.0)
        ax_y, ax_v = fig.subplots(1, 2)
        _overlay_axes(ax_y, ax_v, plan.exp, res,
                      f"calibrated ({len(plan.seeds)} seeds, mean thick)")
        fig.suptitle(f"v0 = {plan.exp['v0'] * 100:.1f} cm/s, loss {check['loss']:.3g}")
        land = _landscape(plan, result)
        return {name: (f, _save_figure(f, out / "figures", name))
                for name, f in (("calibration_overlay", fig), ("loss_landscape", land))}


def draw_calibration(folder) -> dict:
    """Draw a finished calibration's figures again from its folder (no run is made).

    Returns
    -------
    dict
        ``{"calibration_overlay": Figure, "loss_landscape": Figure}``, the
        :class:`matplotlib.figure.Figure` objects, also written to ``FOLDER/figures/``.
    """
    out = Path(folder)
    cal = read_calibration(out)
    st = cal["setup"]
    ex = cal["experiment"]
    plan = _Plan(exp=_experiment(ex["path"], tuple(cal["loss"]["window_s"]),
                                 units=ex.get("units"), v0_m_s=ex["v0_m_s"]),
                 preset=S.preset_of(st["preset"]), params=tuple(cal["fitted"]),
                 bounds={k: tuple(v) for k, v in st["bounds"].items()},
                 seeds=tuple(st["seeds"]), dt_s=st["dt_s"], duration_s=st["duration_s"],
                 window_s=tuple(cal["loss"]["window_s"]))
    return {k: f for k, (f, _) in _draw_calibration(plan, cal, out).items()}


def _landscape(plan: _Plan, result: dict):
    """The trials' losses over the fitted parameters, the best point with its interval."""
    from compare.figures import new_figure

    params, trials = plan.params, [t for t in result["trials"]
                                   if t["kind"] in ("search", "edge")
                                   and t.get("loss") is not None]
    L = np.array([t["loss"] for t in trials])
    best = result["parameters"]
    unc = result["uncertainty"]

    def label(k):
        return f"{_short(k)} ({UNITS[k]})" if UNITS[k] else _short(k)

    pairs = [(i, j) for i in range(len(params)) for j in range(i + 1, len(params))]
    if not pairs:
        k = params[0]
        fig = new_figure(4.5, 3.2)
        ax = fig.subplots()
        x = np.array([t["params"][k] for t in trials])
        ax.plot(x, L, "o", ms=4, color="C0", label="trials")
        ax.axvline(best[k], color="C3", lw=1, label="best")
        ax.axvspan(*unc[k]["interval"], color="C3", alpha=0.15, label="uncertainty")
        ax.set(xlabel=label(k), ylabel="loss", xscale="log" if k in LOG_SCALED else "linear",
               xlim=plan.bounds[k])
        ax.legend()
        return fig
    n = len(pairs)
    fig = new_figure(min(3.6 * n + 0.8, 8.0), 3.3)
    axes = np.atleast_1d(fig.subplots(1, n))
    rise = result["noise"].get("rise")
    region = None
    if len(params) == 2 and result["uncertainty_method"] == "profile" and rise:
        region = _profile(trials, params, plan.bounds)  # the same trials: the same surface
    for ax, (i, j) in zip(axes, pairs):
        ki, kj = params[i], params[j]
        x = np.array([t["params"][ki] for t in trials])
        y = np.array([t["params"][kj] for t in trials])
        if region is not None:
            g = region["grid"]
            gx = [_from_unit(ki, u, plan.bounds) for u in g]
            gy = [_from_unit(kj, u, plan.bounds) for u in g]
            Z = region["loss"].reshape(len(g), len(g)).T - region["min"]
            cs = ax.contour(gx, gy, Z, levels=[rise, 4 * rise], colors=["C3", "C3"],
                            linestyles=["-", "--"], linewidths=1)
            ax.clabel(cs, fmt={rise: "1 sigma", 4 * rise: "2 sigma"}, fontsize=7)
        edge = [t for t in trials if t["kind"] == "edge"]
        if edge:
            ax.plot([t["params"][ki] for t in edge], [t["params"][kj] for t in edge], "s",
                    mfc="none", mec="k", ms=6, label="edge trials")
        sc = ax.scatter(x, y, c=np.log10(L), s=18, cmap="viridis")
        ax.errorbar([best[ki]], [best[kj]],
                    xerr=[[best[ki] - unc[ki]["interval"][0]], [unc[ki]["interval"][1] -
                                                               best[ki]]],
                    yerr=[[best[kj] - unc[kj]["interval"][0]], [unc[kj]["interval"][1] -
                                                               best[kj]]],
                    fmt="*", ms=10, color="C3", label="best +- uncertainty")
        ax.set(xlabel=label(ki), ylabel=label(kj),
               xscale="log" if ki in LOG_SCALED else "linear",
               yscale="log" if kj in LOG_SCALED else "linear",
               xlim=plan.bounds[ki], ylim=plan.bounds[kj])
        ax.legend(loc="best")
    fig.colorbar(sc, ax=axes.tolist(), label="log10 loss")
    return fig


def _num(x, d=4) -> str:
    return "&ndash;" if x is None else f"{x:.{d}g}"


def _realization_words(real: dict | None) -> str:
    if not real:
        return ""
    return (f"{_num(real['delta'], 2)} for the experiment's own realisation of the bed "
            f"(n_eff {_num(real['n_eff_y'], 2)} in y and {_num(real['n_eff_v'], 2)} in v, "
            f"measured {_where(real)}) and the rest for ")


def _expected_words(expected: dict | None) -> str:
    if not expected:
        return "(not known: the loss is weighted by the data's scales)"
    sd = expected.get("sd")
    return f"{expected['mean']:g}" + (f" &plusmn; {_num(sd, 2)}" if sd else "")


def _write_page(out: Path, result: dict, figs: list) -> None:
    import base64

    from compare.report import html_page

    e = html.escape
    rows = "".join(
        f"<tr><td>{e(_short(k))}</td><td class=num>{_num(result['parameters'][k])}</td>"
        f"<td class=num>{_num(u['sigma'], 2)}</td><td class=num>{_num(u['interval'][0])}"
        f"&ndash;{_num(u['interval'][1])}</td><td class=num>"
        f"{_num((u.get('interval_2sigma') or [None])[0])}&ndash;"
        f"{_num((u.get('interval_2sigma') or [None, None])[1])}</td><td>{e(u['unit'])}</td></tr>"
        for k, u in result["uncertainty"].items())
    trials = "".join(
        f"<tr><td>{t['number']}</td><td>{t['kind']}</td>"
        + "".join(f"<td class=num>{_num(t['params'][k])}</td>" for k in result["fitted"])
        + f"<td class=num>{_num(t.get('loss'))}</td><td class=num>"
          f"{_num(t.get('loss_noise'), 2)}</td><td>{e(t['state'])}</td></tr>"
        for t in result["trials"])
    imgs = "".join(
        f"<figure><img alt='{e(Path(f).stem)}' src='data:image/png;base64,"
        f"{base64.b64encode((out / f).read_bytes()).decode()}'></figure>"
        for f in figs if f.endswith(".png"))
    n = result["noise"]
    page = html_page("Calibration of the contact parameters", f"""<p class=muted>
Experiment <code>{e(result['experiment']['path'])}</code>,
v0 = {result['experiment']['v0_m_s'] * 100:.2f} cm/s; bed {e(result['setup']['preset']['name'])},
seeds {e(', '.join(map(str, result['setup']['seeds'])))}, dt = {result['setup']['dt_s']:g} s;
{e(result['setup']['sampler'])}.</p>
<h2>Result</h2><table><tr><th>parameter</th><th>best</th><th>sigma</th><th>interval (1 sigma)</th>
<th>2 sigma</th><th>unit</th></tr>{rows}</table>
<p>Loss at the best point (its check run): {_num(result['loss_at_best'])}; seed-to-seed noise
of a trial's loss: {_num(n['loss'], 2)}; the seeds' spread of y and v: {_num(
        None if n['y_spread_m'] is None else n['y_spread_m'] * 100, 2)} cm and {_num(
        None if n['v_spread_m_s'] is None else n['v_spread_m_s'] * 100, 2)} cm/s RMS.
Uncertainty: {e(result['uncertainty_method'])}{e(' (' + result['uncertainty_reason'] + ')'
                                                if result['uncertainty_reason'] else '')};
best point from {e(result['best_from'])}. One sigma is where the loss has risen by
{_num(n.get('rise'), 2)} from its minimum: {_realization_words(n.get('realization'))}the
trials' seed-to-seed noise. A model that fits within the errors gives a loss of about
{_expected_words(result['loss'].get('expected'))}.</p>
{f"<p><b>Caution:</b> {e(result['caution'])}.</p>" if result.get('caution') else ''}
<p class=muted>Loss: {e(result['loss']['formula'])}, over {result['loss']['window_s'][0]:g}&ndash;
{result['loss']['window_s'][1]:g} s ({result['loss']['samples']} samples), weighted by
{e(result['loss']['weighting'])}.</p>
<h2>Figures</h2>{imgs}
<h2>Every trial</h2><table><tr><th>#</th><th>kind</th>{''.join(
        f'<th>{e(_short(k))}</th>' for k in result['fitted'])}<th>loss</th><th>noise</th>
<th>state</th></tr>{trials}</table>""")
    with atomic_path(out / "index.html") as tmp:
        tmp.write_text(page, encoding="utf-8")


# ------------------------------------------------------------------ using a calibration
def read_calibration(path) -> dict:
    """Read ``calibration.json`` (a file, or the folder that holds it)."""
    p = Path(path)
    if p.is_dir():
        p = p / CALIBRATION_FILE
    try:
        cal = json.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"{p}: no such file; give the calibration.json `granimpact "
                         "calibrate` wrote.") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: not a calibration file ({exc}).") from None
    if not isinstance(cal, dict) or cal.get("kind") != "calibration" or \
            not isinstance(cal.get("parameters"), dict):
        raise InputError(f"{p}: not a calibration file (no 'parameters'); give the "
                         "calibration.json `granimpact calibrate` wrote.")
    return cal


def contact_from(params_from=None) -> dict:
    """The four contact parameters of a calibration file (``--params-from``); {} for None."""
    if params_from is None:
        return {}
    cal = read_calibration(params_from)
    return {k: float(cal["parameters"][k]) for k in S.CONTACT_PARAMETERS
            if k in cal["parameters"]}


def with_params_from(keywords: dict) -> dict:
    """``keywords`` of a run or sweep with ``params_from`` replaced by the calibration's four
    contact parameters (a parameter given in ``keywords`` wins) and, when ``keywords``
    names no preset, the calibration's bed and projectile; refused when the preset it
    names is another bed than the calibration's."""
    kw = dict(keywords)
    path = kw.pop("params_from", None)
    if path is None:
        return kw
    cal = read_calibration(path)
    if kw.get("preset") is None:
        kw["preset"] = S.preset_of(cal["setup"]["preset"])
    check_same_bed(cal, kw["preset"], where=f"--params-from {path}: ")
    for k, v in contact_from(path).items():
        if kw.get(k) is None:
            kw[k] = v
    return kw


def check_same_bed(cal: dict, preset, *, where: str = "") -> None:
    """Refuse a calibration made for another bed or projectile, naming what differs."""
    mine = cal["setup"]["preset"]
    other = setup_of(preset).to_dict()
    differ = []
    for part in ("bed", "projectile"):
        for k in sorted(set(mine[part]) | set(other[part])):
            a, b = mine[part].get(k), other[part].get(k)
            if a != b:
                differ.append(f"{part}.{k} {a:g} there, {b:g} here" if isinstance(a, float)
                              and isinstance(b, float) else f"{part}.{k} {a} there, {b} here")
    if differ:
        raise InputError(f"{where}the calibration was made for another bed "
                         f"({mine['name']!r}): {'; '.join(differ)}; calibrate on this "
                         "bed, or run with the calibration's (--preset).")


def _check_projectile(mine: float, exp: dict, what: str) -> None:
    """A note when the tracked drop's sidecar names another projectile diameter than ``mine``."""
    d = (exp["meta"].get("options") or {}).get("diameter_m") or exp["meta"].get("diameter_m")
    if d is not None and abs(float(d) - mine) > 0.01 * mine:
        warnings.warn(f"{exp['path']} was tracked with a {float(d) * 100:.3g} cm projectile; "
                      f"{what}", Note, stacklevel=3)


def predict(calibration, tracked, *, out, preset=None, window_s=None,
            scheduler: str | None = None, workers: int | None = None,
            threads: int | None = None, units: str | None = None, v0_m_s=None,
            progress: bool = True) -> dict:
    """The ``granimpact predict`` command: other drops simulated with calibrated parameters.

    Each tracked drop is simulated at its own measured v0 with the
    calibration's parameters, bed, time step and seeds (the runs in
    ``OUT/sweep``), and compared with its footage: the loss of the calibration
    over its window, the residuals of y and v, and the compare report (alpha
    of experiment and prediction, every fit).

    Parameters
    ----------
    calibration : path
        ``calibration.json`` (or its folder).
    tracked : sequence of path
        Tracked trajectory CSVs of the other drops.
    out : path
        Output folder: ``prediction.json``, ``residuals.csv``,
        ``figures/prediction.png``, ``report/index.html``, ``sweep/``.
    preset : str or path, optional
        The bed these drops were made on; refused when it is not the calibration's.
    window_s : (float, float), optional
        The loss's window; default the calibration's.
    units, v0_m_s
        For a lab's own tables of ``t, y``, as :func:`compare.analyse` (a ``v0_m_s``
        list goes to the tables without a v0 of their own, in order).
    scheduler, workers, threads, progress
        As :func:`calibrate`.

    Returns
    -------
    dict
        What ``prediction.json`` holds: per drop ``v0_m_s``, ``loss``,
        ``rms_y_m``, ``rms_v_m_s``; ``alpha_s_per_cm`` of experiment and
        prediction; ``parameters``.
    """
    check_out_dir(out)  # before reading anything
    import pandas as pd

    import compare

    cal = read_calibration(calibration)
    if preset is not None:
        check_same_bed(cal, preset)
    tracked = [tracked] if isinstance(tracked, (str, Path)) else list(tracked)
    if not tracked:
        raise InputError("predict needs at least one tracked drop (TRACKED.csv).")
    setup = cal["setup"]
    window = _window(window_s if window_s is not None else cal["loss"]["window_s"])
    # every file read and checked at once (a --v0 list goes to the tables in order)
    speeds = compare.load_inputs(tracked, units=units, v0_m_s=v0_m_s)
    # weighed as the calibration's loss was: the tracking's errors and its bed's randomness
    real = cal.get("noise", {}).get("realization")
    exps = [weigh(_experiment(p, window, units=units,
                              v0_m_s=r.v0_m_s if v0_m_s is not None else None), real)
            for p, r in zip(tracked, speeds, strict=True)]
    mine = setup["preset"]["projectile"]["diameter_m"]
    for exp in exps:
        _check_projectile(mine, exp, f"the calibration's is {mine * 100:.3g} cm: the "
                                     "prediction is for the calibration's projectile "
                                     "(calibrate on a drop of this one)")
    if scheduler:
        scheduler = S.check_scheduler(scheduler)
    pre = S.preset_of(setup["preset"])
    out = check_out_dir(out)
    values = {k: cal["parameters"][k] for k in S.CONTACT_PARAMETERS}
    plans = [_Plan(exp=e, preset=pre, params=tuple(cal["fitted"]), bounds={},
                   seeds=tuple(setup["seeds"]), dt_s=setup["dt_s"],
                   duration_s=max(setup["duration_s"], round(window[1] + MARGIN_S, 9)),
                   window_s=window) for e in exps]
    configs = [c for pl in plans for c in pl.configs(values)]
    m = S.execute(configs, out=out / SWEEP_DIR, merge=True, progress=progress,
                  settings={"prediction": str(out)}, scheduler=scheduler, workers=workers,
                  threads=threads)
    failed = [e for e in m["runs"] if e["state"] != "finished"]
    if failed:
        raise InputError(f"{len(failed)} prediction run(s) failed ({failed[0].get('error')}); "
                         f"the finished ones are kept in {out / SWEEP_DIR}: run again.")
    drops, tables, sims = [], [], []
    for pl in plans:
        folders = _folders(out, pl.configs(values))
        sims += folders
        res = trial_loss(pl.exp, folders)
        ry, rv = res["y_mean_m"] - pl.exp["y"], res["v_mean_m_s"] - pl.exp["v"]
        tables.append(pd.DataFrame({"drop": pl.exp["name"], "t_s": pl.exp["t"],
                                    "y_exp_m": pl.exp["y"], "y_sim_m": res["y_mean_m"],
                                    "dy_m": ry, "v_exp_m_s": pl.exp["v"],
                                    "v_sim_m_s": res["v_mean_m_s"], "dv_m_s": rv}))
        drops.append({"name": pl.exp["name"], "path": pl.exp["path"], "v0_m_s": pl.exp["v0"],
                      "loss": res["loss"], "loss_noise": res["loss_noise"],
                      "rms_y_m": float(np.sqrt(np.mean(ry ** 2))),
                      "rms_v_m_s": float(np.sqrt(np.mean(rv ** 2))), "_res": res,
                      "_exp": pl.exp})
    table = pd.concat(tables, ignore_index=True)
    with atomic_path(out / "residuals.csv") as tmp:
        table.to_csv(tmp, index=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", Note)
        page = compare.write_report(speeds, sim=sims, out=out / "report", progress=progress)
    summary = json.loads((out / "report" / "summary.json").read_text())
    alpha = summary.get("alpha_s_per_cm_by_source", {})
    figs = _draw_prediction(drops, out)
    result = {"schema": 1, "tool": f"granimpact {__version__}", "kind": "prediction",
              "calibration": str(calibration), "parameters": values,
              "window_s": list(window), "seeds": setup["seeds"],
              "drops": [{k: v for k, v in d.items() if not k.startswith("_")} for d in drops],
              "alpha_s_per_cm": {"experiment": alpha.get("tracking"),
                                 "prediction": alpha.get("simulation")},
              "calibration_loss_at_best": cal.get("loss_at_best"),
              "files": [PREDICTION_FILE, "residuals.csv", *figs,
                        str(page.relative_to(out))]}
    write_json(out / PREDICTION_FILE, result)
    return result


def _draw_prediction(drops: list, out: Path) -> list:
    import matplotlib

    from compare.figures import STYLE, new_figure

    with matplotlib.rc_context(STYLE):
        fig = new_figure(7.5, 2.6 * len(drops) + 0.4)
        axes = np.atleast_2d(fig.subplots(len(drops), 2))
        for (ax_y, ax_v), d in zip(axes, drops):
            _overlay_axes(ax_y, ax_v, d["_exp"], d["_res"],
                          f"prediction, v0 = {d['v0_m_s'] * 100:.1f} cm/s")
            ax_y.set_title(f"{d['name']}: loss {d['loss']:.3g}")
        return _save_figure(fig, out / "figures", "prediction")
