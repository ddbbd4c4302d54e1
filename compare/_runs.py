"""What :mod:`compare` takes in: trajectories and run folders, on one clock.

Files are read by :mod:`granimpact.formats` (the one reader of each format);
this module selects them (a folder of runs, a list of files), catches
trajectories written in other units, and puts every run on the common clock
(:func:`on_surface_clock`). Bad input raises
:class:`~granimpact.errors.InputError` with one line naming the file.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from granimpact.errors import InputError
from granimpact.formats import (
    REQUIRED,
    Run,
    Trajectory,
    bare_run,
    read_run,
    read_trajectory,
    sidecar_path,
    surface_crossing_s,
)
from granimpact.kinematics import read_measurement
from granimpact.validation import positive

# Beyond these a number in SI units is implausible for this experiment: the
# usual cause is a file written in cm, cm/s or mm.
_MAX_V0_M_S = 20.0
_MAX_DEPTH_M = 5.0


def on_surface_clock(run: Run) -> Run:
    """The run with every time on the common clock: ``t = 0`` where ``y_m`` first reaches 0.

    Tracking puts ``t = 0`` where the projectile's bottom crosses the mean bed
    surface; the simulator at its first contact with a grain, which on a rough
    bed is 1-3 ms earlier. Shifting each run by its own crossing time
    (:func:`granimpact.formats.surface_crossing_s`) makes the regime windows
    (0.02, 0.15 s), the figures' overlays and the P(F) times mean the same
    physical moments for both. The files are not changed; the shift is
    :attr:`Run.t_shift_s` (``t_shift_s`` in ``runs.csv`` and ``summary.json``).
    A run whose record never reaches the surface keeps its own clock, with the
    reason in :attr:`Run.clock_reason`. A run already on the clock is returned as is.
    """
    if run.clock == "surface":
        return run
    shift, why = surface_crossing_s(run.trajectory.data)
    if not np.isfinite(shift):
        return dataclasses.replace(run, clock="surface",
                                   clock_reason=f"{why}; its own t = 0 is kept")
    return run.shifted(shift, clock="surface")


def _read_traj(path: Path) -> Trajectory:
    """:func:`read_trajectory`, with the file's path at the head of every message."""
    try:
        return read_trajectory(path)
    except InputError as exc:
        msg = str(exc)
        if str(path) in msg:
            raise
        for label in (path.stem, path.parent.name, path.name):
            if msg.startswith(f"{label}: "):
                msg = msg[len(label) + 2:]
                break
        raise InputError(f"{path}: {msg}") from None


def check_units(traj: Trajectory, *, where: str) -> None:
    """Catch a trajectory written in cm or mm under SI column names.

    Raises
    ------
    InputError
        When ``v0_m_s`` or the depths are implausible in SI units, or when the
        sidecar's ``v0_m_s`` and the table's ``v_m_s`` at impact differ by a
        factor near 100 or 1000 (one of them in other units).
    """
    v0 = traj.v0_m_s
    if not 0 < v0 <= _MAX_V0_M_S:
        raise InputError(
            f"{where}: sidecar v0_m_s = {v0:g} is not a plausible impact speed in m/s "
            f"(expected 0 < v0 <= {_MAX_V0_M_S:g}); convert cm/s to m/s (divide by 100)."
        )
    d = traj.data
    y = d["y_m"].to_numpy(float)
    if np.nanmax(np.abs(y)) > _MAX_DEPTH_M:
        raise InputError(
            f"{where}: column 'y_m' reaches {np.nanmax(np.abs(y)):g}, not plausible in metres; "
            "convert the depths to m (from cm divide by 100, from mm by 1000)."
        )
    t = d["t_s"].to_numpy(float)
    v = d["v_m_s"].to_numpy(float)
    near = (t >= 0) & (t <= t[t >= 0].min() + 2e-3) if np.any(t >= 0) else np.zeros_like(t, bool)
    if np.any(near) and np.all(np.isfinite(v[near])):
        v_imp = float(np.median(v[near]))
        if v_imp > 0:
            ratio = v_imp / v0
            for factor, unit in ((100.0, "cm/s"), (1000.0, "mm/s")):
                for r, which in ((ratio, "'v_m_s'"), (1 / ratio, "sidecar v0_m_s")):
                    if 0.5 * factor < r < 2 * factor:
                        raise InputError(
                            f"{where}: mixed units: {which} is about {factor:g} times the "
                            f"other (v at impact {v_imp:g}, v0_m_s {v0:g}); it looks like "
                            f"{unit}: write both in m/s."
                        )


def _is_complete(csv: Path) -> bool:
    """A trajectory file of the schema: a sidecar with v0, and every required column."""
    import json

    side = sidecar_path(csv)
    if not (csv.exists() and side.exists()):
        return False
    try:
        meta = json.loads(side.read_text())
        with csv.open() as f:
            header = f.readline().strip().split(",")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return True  # the strict reader says what is wrong
    return isinstance(meta, dict) and "v0_m_s" in meta and all(c in header for c in REQUIRED)


def read_trajectory_input(path, *, units=None, v0_m_s=None) -> Run:
    """Read a trajectory CSV as a :class:`Run` without a run folder, on the common clock
    (:func:`on_surface_clock`).

    A file of the schema (a sidecar with v0, every required column) is read as it
    is (``units`` is for bare columns, which it has none of); any other table of
    depths, or one given a ``v0_m_s``, is a lab's own measurement
    (:func:`granimpact.kinematics.read_measurement`: v and a derived, v0 fitted
    from the free fall unless given).
    """
    path = Path(path)
    csv = path.with_suffix(".csv") if path.suffix == ".json" else path
    if v0_m_s is None and _is_complete(csv):
        traj = _read_traj(csv)
    else:
        traj = read_measurement(csv, units=units, v0_m_s=v0_m_s)
    check_units(traj, where=str(csv))
    return on_surface_clock(bare_run(traj, csv))


def read_run_input(path) -> Run:
    """Read a simulation run folder (:func:`granimpact.formats.read_run`), check its units and
    put it on the common clock (:func:`on_surface_clock`)."""
    path = Path(path)
    try:
        run = read_run(path)
    except InputError as exc:
        msg = str(exc)
        if str(path) in msg:
            raise
        raise InputError(f"{path}: {msg}") from None
    check_units(run.trajectory, where=str(path / "trajectory.csv"))
    return on_surface_clock(run)


def check_speeds(v0_m_s) -> list | None:
    """``v0_m_s`` (a number, a sequence, or the command line's ``"1.12,2.38"``) as floats > 0."""
    if v0_m_s is None:
        return None
    if isinstance(v0_m_s, str):
        v0_m_s = [v for v in v0_m_s.split(",") if v.strip()] or [v0_m_s]
    elif not isinstance(v0_m_s, (list, tuple)):
        v0_m_s = [v0_m_s]
    return [positive("v0_m_s", v, "Give the impact speed in m/s, like --v0 2.38.")
            for v in v0_m_s]


def _speeds(v0_m_s, n_own: int) -> list:
    """One impact speed per own measurement (a number serves them all)."""
    speeds = check_speeds(v0_m_s)
    if speeds is None:
        return [None] * n_own
    if len(speeds) == 1:
        return speeds * n_own
    if len(speeds) != n_own:
        raise InputError(
            f"--v0 gives {len(speeds)} speeds for {n_own} table(s) of depths without a v0 of "
            "their own; give one speed for all, or one each in the order named.")
    return speeds


def load_inputs(paths, *, units=None, v0_m_s=None) -> list[Run]:
    """Read every trajectory CSV and run folder named in ``paths``.

    A folder that is not itself a run is searched one level deep for run
    folders and trajectory CSVs with sidecars. A CSV that is not a file of the
    schema (no sidecar, or one without v0, or columns in other units) is read
    as a lab's own measurement (:func:`read_trajectory_input`). :class:`Run`
    objects pass through, on the common clock.

    Parameters
    ----------
    paths : sequence of str, Path or Run
    units : str, optional
        Units of the own measurements' bare ``t, y`` columns, like ``"cm,ms"``.
    v0_m_s : float or sequence of float, optional
        Impact speed of the own measurements without a v0 of their own: one for
        all, or one each in the order named.

    Raises
    ------
    InputError
        If ``paths`` is empty, or a folder holds nothing to read ("empty
        selection"), or any file does not follow the formats.
    """
    if isinstance(paths, (str, Path, Run)):
        paths = [paths]
    paths = [p if isinstance(p, Run) else Path(p) for p in paths]
    if not paths:
        raise InputError(
            "empty selection: no trajectory or run folder was given; pass trajectory CSVs "
            "or simulation run folders."
        )
    own = [p for p in paths if not isinstance(p, Run) and not p.is_dir()
           and not _is_complete(p.with_suffix(".csv") if p.suffix == ".json" else p)]
    speed = dict(zip(own, _speeds(v0_m_s, len(own)), strict=True))
    runs = []
    for p in paths:
        if isinstance(p, Run):
            runs.append(on_surface_clock(p))
        elif p.is_dir() and not (p / "trajectory.csv").exists():
            found = sorted(q for q in p.iterdir()
                           if q.is_dir() and (q / "trajectory.csv").exists())
            found += sorted(q for q in p.glob("*.csv") if q.with_suffix(".json").exists())
            if not found:
                raise InputError(
                    f"{p}: empty selection: the folder holds no run folder and no trajectory "
                    "CSV with a JSON sidecar."
                )
            runs += [read_run_input(q) if q.is_dir() else read_trajectory_input(q) for q in found]
        elif p.is_dir():
            runs.append(read_run_input(p))
        else:
            runs.append(read_trajectory_input(p, units=units, v0_m_s=speed.get(p)))
    names = [r.name for r in runs]
    seen: dict[str, int] = {}
    out = []
    for r, n in zip(runs, names, strict=True):
        if names.count(n) > 1:  # keep labels unique in tables and figures
            seen[n] = seen.get(n, 0) + 1
            r = dataclasses.replace(r, name=f"{n}#{seen[n]}")
        out.append(r)
    return out

