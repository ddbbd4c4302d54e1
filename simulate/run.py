"""A drop run: the projectile released just above a prepared bed.

The projectile is centred over the bed and released so that it reaches the
bed at exactly ``v0`` at t = 0 (first contact): the free fall before contact
lasts ``lead_time_s`` and is integrated exactly by velocity Verlet. Recorders
(all optional): the projectile's trajectory, every grain-projectile contact
force over chosen windows, and bed snapshots at chosen times.
"""

from __future__ import annotations

import math
import os
import sys
import time
import warnings
from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd

from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError, Note
from granimpact.formats import Run, Trajectory, check_out_dir, memory_run, write_run
from granimpact.validation import positive
from simulate.bed import Bed, check_bed, prepare_bed
from simulate.config import Preset, _check, get_preset
from simulate.simulation import CONTACT_COLUMNS, PARALLEL_MIN_BODIES, Simulation, check_dt

V0_AT = ("contact", "surface")
"""Where a drop's v0 holds: its first contact, or its free fall's mean-surface crossing."""


@dataclass(frozen=True)
class DropConfig:
    """What to run and record.

    Parameters
    ----------
    v0_m_s : float
        Impact speed, m/s, downward (>= 0), where ``v0_at`` says.
    duration_s : float
        Simulated time after impact, s.
    dt_s : float
        Time step, s (paper: 1e-6).
    record_interval_s : float
        Trajectory sampling interval, s (a multiple of ``dt_s``).
    snapshot_times_s : tuple of float
        Times after impact of bed snapshots, s (each within the duration).
    contact_windows_s : tuple of (float, float)
        Windows in which every grain-projectile contact is recorded at each
        record time (paper Fig. 4: 0.100-0.108 s), each starting within the
        duration; one that ends past it is cut at it.
    skin_m : float
        Neighbour-list skin, m.
    frame_interval_s : float
        Keep every grain's position every this many seconds, for footage
        (:func:`simulate.footage.render_footage`); 0: none.
    lead_time_s : float
        Free fall from release to first contact, s, or from where the
        projectile's bottom crosses the mean surface where the first contact
        lies below it (so that the record holds that crossing). Short, because the bed
        at rest still creeps at millimetres per second (see
        :class:`SettleConfig`): over 20 us a grain moves a few hundredths of
        a micrometre, so the first contact happens within one step of t = 0.
    v0_at : {"contact", "surface"}
        Where the projectile moves at ``v0_m_s``: at its first contact with
        a grain (``"contact"``, the simulator's own definition), or where its
        free fall would bring its bottom to the bed's mean surface
        (``"surface"``: what :mod:`tracking` measures, the free-fall fit's
        speed at the surface crossing). On a rough bed the first contact's
        bottom lies a few millimetres above or below the mean surface (the
        paper's bed seeds 0-3 and 100: -2.9 to 3.1 mm), so the two differ by
        up to 0.5% at 2.38 m/s; the contact speed is then ``sqrt(v0^2 - 2 g
        h)``, h the height of the first contact's bottom above the mean
        surface.
    """

    v0_m_s: float
    duration_s: float = C.DURATION_S
    dt_s: float = C.DT_S
    record_interval_s: float = C.RECORD_INTERVAL_S
    snapshot_times_s: tuple = ()
    contact_windows_s: tuple = (C.FORCE_WINDOW_S,)
    skin_m: float = C.SKIN_M
    frame_interval_s: float = 0.0
    lead_time_s: float = 2e-5
    v0_at: str = "contact"

    def __post_init__(self):
        if self.v0_at not in V0_AT:
            raise InputError(f"`v0_at` = {self.v0_at!r}: give one of {', '.join(V0_AT)} "
                             "(where the projectile moves at v0; tracked drops are "
                             "'surface').")
        _check(self, "v0_m_s", V.positive, "Give the downward impact speed in m/s; the "
               "paper's runs use 1 to 4 m/s.", allow_zero=True)
        _check(self, "duration_s", V.positive, "Give the simulated time after impact in s.")
        _check(self, "dt_s", V.positive, f"The paper uses {C.DT_S:g} s.")
        _check(self, "record_interval_s", V.positive,
               f"The default is {C.RECORD_INTERVAL_S:g} s.")
        _check(self, "skin_m", V.positive, f"The default is {C.SKIN_M:g} m.")
        _check(self, "frame_interval_s", V.positive, "Give an interval in s, or 0 for none.",
               allow_zero=True)
        _check(self, "lead_time_s", V.positive, "The default is 2e-5 s.", allow_zero=True)
        for name in ("record_interval_s", "frame_interval_s"):
            value = getattr(self, name)
            if name == "frame_interval_s" and value == 0:
                continue
            ratio = value / self.dt_s
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise InputError(
                    f"`{name}` = {value:g} s must be a whole multiple of `dt` = {self.dt_s:g} s."
                )
        times = V.numbers("snapshot_times_s", self.snapshot_times_s,
                          "Give times after impact in s, like 0.02,0.05.")
        for t in times:
            if t > self.duration_s:
                raise InputError(
                    f"snapshot time {t:g} s lies beyond the run (0 to {self.duration_s:g} s); "
                    "drop it or raise the duration (duration_s, --duration)."
                )
        object.__setattr__(self, "snapshot_times_s", tuple(sorted(set(times))))
        try:
            windows = list(self.contact_windows_s)
        except TypeError:
            raise InputError(f"`contact_windows_s` must be a list of (start, end) pairs in s, "
                             f"got {self.contact_windows_s!r}.") from None
        wins = []
        for w in windows:
            pair = V.numbers("contact_windows_s", w, "A contact window is a pair (start, end) "
                             "in s, like 0.1,0.108.")
            if len(pair) != 2:
                raise InputError(f"a contact window is a pair (start, end) in s, got {w!r}.")
            a, b = pair
            if not a < b:
                raise InputError(f"contact window {w!r} must satisfy 0 <= start < end, in s.")
            if a >= self.duration_s:
                raise InputError(
                    f"contact window {a:g}-{b:g} s starts beyond the run (0 to "
                    f"{self.duration_s:g} s); drop it or raise the duration (--duration)."
                )
            wins.append((a, min(b, self.duration_s)))
        object.__setattr__(self, "contact_windows_s", tuple(wins))

    @property
    def record_every(self) -> int:
        return int(round(self.record_interval_s / self.dt_s))

    def step_of(self, t_s: float) -> int:
        """The step index (0 at impact) nearest to time ``t_s``."""
        return int(round(t_s / self.dt_s))


def first_contact(bed: Bed, preset: Preset) -> tuple[float, float]:
    """Where the projectile, centred over the bed and falling straight, first touches it.

    Returns
    -------
    (float, float)
        Its centre's x and height at that moment, m.
    """
    radius = preset.projectile.radius_m
    xp = 0.5 * bed.config.width_m
    dx = bed.x_m - xp
    reach = radius + bed.r_m
    under = np.abs(dx) < reach
    if not np.any(under):
        raise InputError("no grain lies under the projectile; the bed is empty in the middle.")
    return xp, float(np.max(bed.y_m[under] + np.sqrt(reach[under] ** 2 - dx[under] ** 2)))


def contact_speeds(bed: Bed, preset: Preset, v0_m_s: float, v0_at: str = "contact"):
    """The projectile's speed at first contact and at the mean surface, m/s.

    The free fall links them: ``v_surface^2 = v_contact^2 + 2 g h``, h the height of
    the projectile's bottom at first contact above the mean surface (negative where
    the grains under it lie below the mean). ``v0_m_s`` is the one ``v0_at`` names.

    Returns
    -------
    (float, float, float)
        ``v_contact``, ``v_surface`` and h (m).

    Raises
    ------
    InputError
        For a surface speed too slow to reach a first contact above the surface.
    """
    _, y_touch = first_contact(bed, preset)
    h = y_touch - preset.projectile.radius_m - bed.surface_y_m
    g = bed.config.g_m_s2
    v0 = float(v0_m_s)
    if v0_at == "contact":
        return v0, math.sqrt(v0 * v0 + 2 * g * h) if v0 * v0 + 2 * g * h > 0 else 0.0, h
    sq = v0 * v0 - 2 * g * h
    if sq < 0:
        raise InputError(f"v0 = {v0:g} m/s at the mean surface: the free fall would not "
                         f"reach the grain {h * 1e3:.3g} mm above it that the projectile "
                         "touches first; give a larger v0, or v0 at first contact.")
    return math.sqrt(sq), v0, h


def _projectile_start(bed: Bed, preset: Preset, drop: DropConfig):
    """Centre x, release height and speed so that contact is at t = 0 at the contact
    speed (``drop.v0_m_s`` itself, or the one that gives it at the mean surface)."""
    xp, y_touch = first_contact(bed, preset)
    g = bed.config.g_m_s2
    v0, _, h = contact_speeds(bed, preset, drop.v0_m_s, drop.v0_at)
    n_lead = int(round(drop.lead_time_s / drop.dt_s))
    if h < 0 and v0 > 0:  # the first contact lies below the mean surface: start above it,
        # so that the record holds the surface crossing the trajectories are put on
        below = (v0 - math.sqrt(max(v0 * v0 + 2 * g * h, 0.0))) / g if g > 0 else -h / v0
        n_lead += int(math.ceil(below / drop.dt_s))
    if g > 0 and v0 < g * n_lead * drop.dt_s:
        n_lead = int(v0 / (g * drop.dt_s))
    if v0 == 0:
        n_lead = 0
    tc = n_lead * drop.dt_s
    v_release = v0 - g * tc
    height = v0 * tc - 0.5 * g * tc * tc
    return xp, y_touch + height, v_release, n_lead


def run_drop(v0_m_s: float, *, out=None, preset: str | Preset = "paper",
             duration_s: float = C.DURATION_S, dt_s: float = C.DT_S, seed: int = 0,
             snapshot_times_s=C.RUN_SNAPSHOT_TIMES_S, contact_windows_s=(C.FORCE_WINDOW_S,),
             record_interval_s: float = C.RECORD_INTERVAL_S,
             damping: str | None = None, tangential: str | None = None,
             k_N_per_m: float | None = None, gamma_n_per_s: float | None = None,
             gamma_s_per_s: float | None = None, mu: float | None = None,
             bed: Bed | str | os.PathLike | None = None,
             frame_interval_s: float = 0.0, v0_at: str = "contact", progress: bool = True,
             cache: bool = True) -> Run:
    """Drop the projectile into a prepared bed and record the run.

    Parameters
    ----------
    v0_m_s : float
        Impact speed, m/s, downward: at first contact, or at the mean surface
        (``v0_at``).
    out : path, optional
        Run folder to write (``trajectory.csv``, ``trajectory.json``,
        ``snapshots/``, ``projectile_contacts.csv``; docs/formats.md). It is
        written complete or not at all.
    preset : str or Preset
        ``"paper"`` (default), ``"small"``, ``"tiny"`` or a :class:`Preset`.
    duration_s, dt_s, record_interval_s
        See :class:`DropConfig`.
    snapshot_times_s : sequence of float
        Bed snapshot times after impact, s (default: those of the paper's
        figures, Fig. 1's 0.016, 0.08 and 0.15 s and Fig. 5's 0.02, 0.05,
        0.12 and 0.20 s). Default times beyond ``duration_s`` are dropped
        with a :class:`~granimpact.errors.Note`; times given beyond it are an
        error.
    contact_windows_s : sequence of (float, float)
        Windows of every grain-projectile contact (default: the paper's
        0.100-0.108 s), dropped with a note, like the snapshot times, when
        the default starts beyond ``duration_s``.
    seed : int
        Seed of the bed preparation.
    damping : {"heaviside", "symmetric"}, optional
        Override the preset's damping mode.
    tangential : {"viscous", "spring"}, optional
        Override the preset's tangential law for the run: ``"spring"`` is
        the Cundall-Strack form the paper reports "not significantly
        different" (the bed is the same either way).
    k_N_per_m, gamma_n_per_s, gamma_s_per_s, mu : float, optional
        Override the preset's contact parameters for the drop (the fields of
        :class:`ContactModel`: k in kg/s^2, gamma_n and gamma_s in 1/s, mu),
        as a calibration varies them. The bed is still the preset's,
        prepared with the preset's law, so runs that differ only in these
        share their beds; the values used are recorded in the run's JSON
        (``config.model``, and ``contact_overrides`` for those given).
    bed : Bed or path, optional
        A prepared bed to use instead of preparing (or loading from the
        cache) the preset's.
    frame_interval_s : float
        Keep every grain's position at this interval for footage
        (``frames.npz``); 0 (default) for none.
    v0_at : {"contact", "surface"}
        Where the projectile moves at ``v0_m_s`` (:class:`DropConfig`):
        ``"surface"`` for a drop matched to a tracked one, whose v0 is the
        free fall's speed at the mean surface.
    progress : bool
        Show a progress bar with simulated time and ETA.
    cache : bool
        Use the bed cache.

    Returns
    -------
    Run

    Raises
    ------
    InputError
        For a negative v0, an unstable time step, an unknown preset, a bed
        with overlapping or out-of-box grains, or a snapshot time beyond
        the duration.

    Examples
    --------
    >>> run = run_drop(2.0, preset="tiny", duration_s=0.03, progress=False)
    >>> run.snapshot_times_s  # the paper's 0.05 s and later lie beyond 0.03 s
    (0.016, 0.02)
    """
    seed = V.whole("seed", seed, "Give the bed's placement seed, like 0.", minimum=0)
    pre = get_preset(preset) if isinstance(preset, str) else preset
    if not isinstance(pre, Preset):
        raise InputError(f"`preset` must be a preset name or simulate.Preset, got {preset!r}.")
    if damping is not None:
        pre = replace(pre, model=replace(pre.model, damping=damping))
    if tangential is not None:
        pre = replace(pre, model=replace(pre.model, tangential=tangential))
    bed_model = pre.model  # the bed is prepared with the preset's law, whatever the drop's
    overrides = {name: positive(name, value, fix, allow_zero=name != "k_N_per_m")
                 for name, value, fix in (
                     ("k_N_per_m", k_N_per_m, "The paper's k is 3.2e3 kg/s^2."),
                     ("gamma_n_per_s", gamma_n_per_s, "The paper's gamma_n is 1e4 1/s."),
                     ("gamma_s_per_s", gamma_s_per_s, "The paper's gamma_s is 8e3 1/s."),
                     ("mu", mu, "The paper's mu is 0.28."))
                 if value is not None}
    if overrides:
        pre = replace(pre, model=replace(pre.model, **overrides))
    m_min = min(pre.bed.m_small_kg if pre.bed.n_small else np.inf,
                pre.bed.m_large_kg if pre.bed.n_large else np.inf)
    check_dt(dt_s, pre.model, m_min)
    snapshot_times_s, note_s = _within(snapshot_times_s, C.RUN_SNAPSHOT_TIMES_S, duration_s,
                                       "snapshot time")
    contact_windows_s, note_w = _within(contact_windows_s, (C.FORCE_WINDOW_S,), duration_s,
                                        "contact window")
    drop = DropConfig(v0_m_s=v0_m_s, duration_s=duration_s, dt_s=dt_s,
                      record_interval_s=record_interval_s, snapshot_times_s=snapshot_times_s,
                      contact_windows_s=contact_windows_s, frame_interval_s=frame_interval_s,
                      v0_at=v0_at)
    for note in (note_s, note_w):  # only for a run that will be made
        if note:
            warnings.warn(note, Note, stacklevel=2)
    out = check_out_dir(out) if out is not None else None

    if bed is None:
        bed = prepare_bed(pre.bed, model=bed_model, settle_cfg=pre.settle, seed=seed,
                          cache=cache, progress=progress)
    elif not isinstance(bed, Bed):
        bed = Bed.load(bed)
    else:
        check_bed(bed)
    if bed.config.width_m != pre.bed.width_m:
        pre = replace(pre, bed=bed.config)

    v_contact, v_surface, h_contact = contact_speeds(bed, pre, drop.v0_m_s, drop.v0_at)
    t_wall = time.perf_counter()
    xp, yp, v_release, n_lead = _projectile_start(bed, pre, drop)
    proj = pre.projectile
    sim = Simulation(
        np.append(bed.x_m, xp), np.append(bed.y_m, yp), np.append(bed.r_m, proj.radius_m),
        np.append(bed.m_kg, proj.mass_kg), vy=np.append(np.zeros(bed.n), -v_release),
        width_m=bed.config.width_m, model=pre.model, g_m_s2=bed.config.g_m_s2, dt_s=drop.dt_s,
        skin_m=drop.skin_m, projectile=True, t0_s=-n_lead * drop.dt_s,
    )
    records, contacts, snaps, frames = _integrate(sim, drop, n_lead, bed, progress)
    wall = time.perf_counter() - t_wall

    surface = bed.surface_y_m
    t = np.concatenate([r["t_s"] for r in records])
    rec = np.concatenate([r["rec"] for r in records])
    m_p = proj.mass_kg
    g = bed.config.g_m_s2
    data = pd.DataFrame({
        "t_s": t,
        "y_m": surface - (rec[:, 1] - proj.radius_m),
        "v_m_s": -rec[:, 3],
        "a_m_s2": g - rec[:, 5] / m_p,
        "F_N": rec[:, 5],
        "x_m": rec[:, 0],
        "n_contacts": rec[:, 6].astype(np.int64),
    })
    threads = _threads(sim.n)
    meta = {
        "source": "simulation",
        "v0_m_s": float(drop.v0_m_s),
        "v0_at": drop.v0_at,
        "v_contact_m_s": v_contact,
        "v_surface_m_s": v_surface,
        "first_contact_height_m": h_contact,
        "t_impact": "t = 0 at the projectile's first contact with a grain; released "
                    f"{n_lead * drop.dt_s:g} s before at {v_release:.6g} m/s",
        "seed": seed,
        "contact_overrides": overrides,
        "config": {"preset": pre.name, "model": asdict(pre.model), "bed": asdict(bed.config),
                   "projectile": asdict(proj), "settle": asdict(pre.settle),
                   "run": {**asdict(drop), "contact_windows_s": list(drop.contact_windows_s)}},
        "wall_s": wall,
        "steps": int(sim.step),
        "threads": threads,
        "neighbor_rebuilds": {"grains": int(sim.stats[0]), "projectile": int(sim.stats[1]),
                              "reallocations": int(sim.stats[2])},
        "surface_y_m": surface,
        "bed": {k: v for k, v in bed.info.items() if k != "settle"},
        "bed_height_m": bed.info.get("height_m"),
        "area_fraction": bed.info.get("area_fraction"),
        "projectile_radius_m": proj.radius_m,
        "projectile_mass_kg": proj.mass_kg,
        "container_width_m": bed.config.width_m,
        "grain_d_small_m": bed.config.d_small_m,
        "grain_d_large_m": bed.config.d_large_m,
        "g_m_s2": g,
        "contact_windows_s": [list(w) for w in drop.contact_windows_s],
    }
    traj = Trajectory(data=data, meta=meta, name=out.name if out is not None else "simulation")
    run = memory_run(traj, snapshots=snaps, contacts=contacts, frames=frames)
    if out is not None:
        run = write_run(out, run)
    return run


#: Steps timed before a run says how long it will take (a few seconds on the paper bed).
_TIMED_START_STEPS = 2000


def _say_size(bar, sim: Simulation, steps_left: int, wall_s: float, steps_done: int) -> None:
    """One line: the run's size and its duration estimated from the steps timed so far."""
    per_step = wall_s / max(steps_done, 1)
    left = per_step * steps_left
    hint = "; --preset small (or tiny) for a quick look" if left > 60 else ""
    bar.write(f"simulate: {sim.n:,} bodies, {steps_left + steps_done:,} steps after impact, "
              f"{_threads(sim.n)} thread(s): about {_duration(left + wall_s)} in all "
              f"(timed over the first {steps_done:,} steps){hint}", file=sys.stderr)


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def _within(given, default, duration_s, what: str) -> tuple:
    """``(given, "")``; if it is the default, without the times beyond ``duration_s``, and
    the note that says which were dropped."""
    try:
        if tuple(map(_tupled, given)) != tuple(map(_tupled, default)):
            return given, ""
    except TypeError:
        return given, ""  # not a sequence: DropConfig says what is wrong with it
    try:
        duration = float(duration_s)
    except (TypeError, ValueError):
        return tuple(given), ""  # DropConfig says what is wrong with it
    if what == "contact window":  # a window must start within the run
        keep = tuple(v for v in default if v[0] < duration)
    else:
        keep = tuple(v for v in default if v <= duration)
    dropped = [v for v in default if v not in keep]
    if not dropped:
        return keep, ""
    shown = ", ".join("-".join(f"{x:g}" for x in v) if isinstance(v, tuple) else f"{v:g}"
                      for v in dropped)
    return keep, (f"the default {what}(s) {shown} s lie beyond the {duration:g} s run and "
                  "were dropped")


def _tupled(v):
    return tuple(v) if isinstance(v, (list, tuple)) else v


def _threads(n_bodies: int) -> int:
    """The threads a run of ``n_bodies`` uses (small systems run on one)."""
    import numba

    return 1 if n_bodies < PARALLEL_MIN_BODIES else int(numba.get_num_threads())


def _integrate(sim: Simulation, drop: DropConfig, n_lead: int, bed: Bed, progress: bool):
    """Advance the run in chunks that end at snapshots and window edges."""
    rec_every = drop.record_every
    end = drop.step_of(drop.duration_s)
    marks = {end, 0}
    marks.update(drop.step_of(t) for t in drop.snapshot_times_s)
    windows = [(drop.step_of(a), drop.step_of(b)) for a, b in drop.contact_windows_s]
    for a, b in windows:
        marks.update((a, b))
    chunk = max(rec_every, int(round(1e-3 / drop.dt_s)))
    marks.update(range(0, end, chunk))
    frame_steps = set()
    if drop.frame_interval_s > 0:
        frame_steps = set(range(0, end + 1, drop.step_of(drop.frame_interval_s)))
        marks.update(frame_steps)
    marks = sorted(m for m in marks if 0 <= m <= end)
    snap_steps = {drop.step_of(t): t for t in drop.snapshot_times_s}

    def now():  # step index relative to impact
        return sim.step - n_lead

    records, contact_rows, snaps, shots = [], [], [], []
    bar = None
    timed = {}
    if progress:
        from tqdm.auto import tqdm

        # smoothing=0: the ETA is the average rate since the start, not the last chunk's
        bar = tqdm(total=drop.duration_s, desc=f"drop v0={drop.v0_m_s:g} m/s", unit="s",
                   bar_format="{desc}: {n:.4f}/{total:.4f} s simulated "
                              "[{elapsed}<{remaining}]", file=sys.stderr, disable=None,
                   smoothing=0)
    try:
        for target in marks:
            if bar is not None and "said" not in timed and now() >= _TIMED_START_STEPS:
                timed["said"] = True
                _say_size(bar, sim, end - now(), time.perf_counter() - timed["t0"],
                          now() - timed["s0"])
            if "t0" not in timed and now() >= 0:
                timed.update(t0=time.perf_counter(), s0=now())
            n = target - now()
            if n > 0:
                in_window = any(a <= now() and target <= b for a, b in windows)
                res = sim.advance(n, record_every=rec_every, record_contacts=in_window,
                                  record_phase=n_lead % rec_every)
                records.append(res)
                if in_window:
                    for t, c in zip(res["t_s"], res["contacts"]):
                        if len(c):
                            contact_rows.append(np.column_stack([np.full(len(c), t), c]))
                if bar is not None:
                    bar.update(now() * drop.dt_s - bar.n)
            if target in snap_steps:
                snaps.append(_snapshot(sim, snap_steps.pop(target), bed.surface_y_m))
            if target in frame_steps:
                shots.append((target * drop.dt_s, sim.x.astype(np.float32),
                              sim.y.astype(np.float32)))
    finally:
        if bar is not None:
            bar.close()
    contacts = None
    if drop.contact_windows_s:
        cols = ["t_s", *CONTACT_COLUMNS]
        arr = np.concatenate(contact_rows) if contact_rows else np.empty((0, len(cols)))
        contacts = pd.DataFrame(arr, columns=cols)
        contacts["grain"] = contacts["grain"].astype(np.int64)
    frames = None
    if shots:
        n = sim.n_grains
        frames = {
            "t_s": np.array([s[0] for s in shots]),
            "x_m": np.stack([s[1][:n] for s in shots]),
            "y_m": np.stack([s[2][:n] for s in shots]),
            "proj_x_m": np.array([float(s[1][n]) for s in shots]),
            "proj_y_m": np.array([float(s[2][n]) for s in shots]),
            "r_m": sim.r[:n].copy(),
        }
    return records, contacts, snaps, frames


def _snapshot(sim: Simulation, t_s: float, surface_y_m: float) -> dict:
    """The bed at one instant: positions, per-grain force sums, every contact."""
    c, fsum = sim.contacts()
    n, ip = sim.n_grains, sim.ip
    return {
        "t_s": np.float64(t_s),
        "x_m": sim.x[:n].copy(), "y_m": sim.y[:n].copy(), "r_m": sim.r[:n].copy(),
        "vx_m_s": sim.vx[:n].copy(), "vy_m_s": sim.vy[:n].copy(),
        "fsum_N": fsum,
        "contact_i": c[:, 0].astype(np.int64), "contact_j": c[:, 1].astype(np.int64),
        "contact_fn_N": c[:, 2], "contact_ft_N": c[:, 3],
        "contact_x_m": c[:, 4], "contact_y_m": c[:, 5],
        "proj_x_m": np.float64(sim.x[ip]), "proj_y_m": np.float64(sim.y[ip]),
        "proj_vx_m_s": np.float64(sim.vx[ip]), "proj_vy_m_s": np.float64(sim.vy[ip]),
        "proj_r_m": np.float64(sim.r[ip]),
        "surface_y_m": np.float64(surface_y_m),
    }
