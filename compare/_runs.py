"""Read what :mod:`compare` consumes: trajectories and simulation run folders.

A trajectory is read through :func:`compare.schema.read_trajectory`; a run
folder (``docs/formats.md``) is read here without importing :mod:`simulate`.
Everything read is checked, and bad input raises
:class:`~granimpact.errors.InputError` with one line naming the file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from compare.schema import Trajectory, read_trajectory, surface_crossing_s
from granimpact.errors import InputError

SNAPSHOT_KEYS = (
    "t_s", "x_m", "y_m", "r_m", "fsum_N", "contact_i", "contact_j", "contact_fn_N",
    "contact_x_m", "contact_y_m", "proj_x_m", "proj_y_m", "proj_r_m",
)
"""Snapshot NPZ keys :mod:`compare` needs (``docs/formats.md`` lists them all)."""

CONTACT_COLUMNS = ("t_s", "grain", "fx_N", "fy_N", "fn_N")
"""``projectile_contacts.csv`` columns :mod:`compare` needs."""

# Beyond these a number in SI units is implausible for this experiment: the
# usual cause is a file written in cm, cm/s or mm.
_MAX_V0_M_S = 20.0
_MAX_DEPTH_M = 5.0


@dataclass(frozen=True)
class Run:
    """One input: a trajectory, with the simulation run folder it came from if any.

    Attributes
    ----------
    name : str
        Short label: the CSV's stem, or the run folder's name.
    trajectory : compare.schema.Trajectory
        The projectile's trajectory (SI units).
    path : Path
        The trajectory CSV, or the run folder.
    snapshots : tuple of (float, Path)
        ``(t_s, npz_path)`` of each snapshot, sorted by time; empty for a
        trajectory without a run folder.
    contacts_path : Path or None
        ``projectile_contacts.csv`` when the run wrote one.
    t_shift_s : float or None
        The time on the producer's own clock that :mod:`compare` calls
        ``t = 0``: where the projectile's bottom first reaches the mean bed
        surface (``y_m = 0``). Every time of the run (trajectory, snapshots,
        contacts) has had it subtracted. ``None`` until :func:`on_surface_clock`
        has put the run on that clock (the readers here always do); 0 when
        the crossing is not in the record.
    clock_reason : str
        Why the run keeps its own ``t = 0`` ("" when it is on the common clock).
    """

    name: str
    trajectory: Trajectory
    path: Path
    snapshots: tuple = field(default_factory=tuple)
    contacts_path: Path | None = None
    t_shift_s: float | None = None
    clock_reason: str = ""

    @property
    def source(self) -> str:
        return self.trajectory.source

    @property
    def v0_m_s(self) -> float:
        return self.trajectory.v0_m_s

    @property
    def meta(self) -> dict:
        return self.trajectory.meta

    @property
    def is_run_folder(self) -> bool:
        return self.path.is_dir()

    def snapshot_index(self, t_s: float, *, tol_s: float = 2e-3) -> int | None:
        """Index in :attr:`snapshots` of the snapshot for time ``t_s``, or None.

        The closest one within ``tol_s`` of ``t_s`` on the common clock; else
        the one the producer took within ``tol_s`` of ``t_s`` on its own clock
        (a run simulated with snapshots at the paper's times keeps them, each
        labelled with its time on the common clock).
        """
        if not self.snapshots:
            return None
        times = np.array([s[0] for s in self.snapshots])
        for cand in (times, times + (self.t_shift_s or 0.0)):
            k = int(np.argmin(np.abs(cand - t_s)))
            if abs(cand[k] - t_s) <= tol_s:
                return k
        return None

    def snapshot_near(self, t_s: float, *, tol_s: float = 2e-3) -> dict:
        """The snapshot for ``t_s`` (:meth:`snapshot_index`), its ``t_s`` on the common clock;
        :class:`InputError` if there is none."""
        if not self.snapshots:
            raise InputError(
                f"{self.path}: this run has no snapshots, so force distributions cannot be "
                "computed; simulate it again with snapshot times (snapshot_times_s)."
            )
        k = self.snapshot_index(t_s, tol_s=tol_s)
        if k is None:
            have = ", ".join(f"{x:.4g}" for x, _ in self.snapshots)
            raise InputError(
                f"{self.path}: no snapshot within {tol_s:g} s of t = {t_s:g} s (it has "
                f"t_s = {have}, t = 0 at the mean-surface crossing); ask for one of those "
                "times or simulate with this one."
            )
        snap = read_snapshot(self.snapshots[k][1])
        snap["t_s"] = float(self.snapshots[k][0])
        return snap

    def contacts(self) -> pd.DataFrame:
        """The table ``projectile_contacts.csv``; :class:`InputError` if the run has none."""
        if self.contacts_path is None:
            raise InputError(
                f"{self.path}: this run wrote no projectile_contacts.csv; simulate it with "
                "contact windows to get the per-grain forces on the projectile."
            )
        table = read_projectile_contacts(self.contacts_path)
        table["t_s"] = table["t_s"] - (self.t_shift_s or 0.0)
        return table


def on_surface_clock(run: Run) -> Run:
    """The run with every time on the common clock: ``t = 0`` where ``y_m`` first reaches 0.

    Tracking puts ``t = 0`` where the projectile's bottom crosses the mean bed
    surface; the simulator at its first contact with a grain, which on a rough
    bed is 1-3 ms earlier. Shifting each run by its own crossing time
    (:func:`compare.schema.surface_crossing_s`) makes the regime windows
    (0.02, 0.15 s), the figures' overlays and the P(F) times mean the same
    physical moments for both. The files are not changed; the shift is
    :attr:`Run.t_shift_s` (``t_shift_s`` in ``runs.csv`` and ``summary.json``).
    A run whose record never reaches the surface keeps its own clock, with the
    reason in :attr:`Run.clock_reason`. A run already on the clock is returned as is.
    """
    if run.t_shift_s is not None:
        return run
    shift, why = surface_crossing_s(run.trajectory.data)
    if not np.isfinite(shift):
        return dataclasses.replace(run, t_shift_s=0.0,
                                   clock_reason=f"{why}; its own t = 0 is kept")
    traj = run.trajectory
    data = traj.data.copy()
    data["t_s"] = data["t_s"] - shift
    return dataclasses.replace(
        run, trajectory=Trajectory(data=data, meta=traj.meta, name=traj.name),
        snapshots=tuple((t - shift, f) for t, f in run.snapshots), t_shift_s=float(shift),
        clock_reason="")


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


def read_trajectory_input(path) -> Run:
    """Read a trajectory CSV (with its JSON sidecar) as a :class:`Run` without a run folder,
    on the common clock (:func:`on_surface_clock`)."""
    path = Path(path)
    csv = path.with_suffix(".csv") if path.suffix == ".json" else path
    traj = _read_traj(csv)
    check_units(traj, where=str(csv))
    return on_surface_clock(Run(name=traj.name, trajectory=traj, path=csv))


def read_run(path) -> Run:
    """Read a simulation run folder (``docs/formats.md``).

    Parameters
    ----------
    path : str or Path
        A folder holding ``trajectory.csv``, ``trajectory.json`` and, when the
        run took them, ``snapshots/snap_NNNN.npz`` and ``projectile_contacts.csv``.

    Returns
    -------
    Run
        The trajectory, the snapshot list ``(t_s, path)`` sorted by time, and
        the contacts file, all on the common clock (:func:`on_surface_clock`).

    Raises
    ------
    InputError
        If the folder, the trajectory or a listed snapshot is missing or does
        not follow the format.
    """
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path}: not a folder; pass a simulation run folder.")
    csv = path / "trajectory.csv"
    if not csv.exists():
        raise InputError(f"{path}: not a run folder: it holds no trajectory.csv.")
    traj = _read_traj(csv)
    check_units(traj, where=str(csv))
    meta = traj.meta
    snaps = []
    listed = meta.get("snapshots") or []
    if not isinstance(listed, list):
        raise InputError(f"{path / 'trajectory.json'}: 'snapshots' must be a list, got "
                         f"{type(listed).__name__}.")
    for entry in listed:
        if not isinstance(entry, dict) or "t_s" not in entry or "file" not in entry:
            raise InputError(
                f"{path / 'trajectory.json'}: each 'snapshots' entry needs 't_s' and 'file', "
                f"got {entry!r}."
            )
        f = path / entry["file"]
        if not f.exists():
            raise InputError(f"{f}: snapshot listed in trajectory.json is missing.")
        snaps.append((float(entry["t_s"]), f))
    snaps.sort(key=lambda s: s[0])
    contacts = meta.get("projectile_contacts")
    contacts_path = None
    if contacts:
        contacts_path = path / contacts
        if not contacts_path.exists():
            raise InputError(f"{contacts_path}: listed in trajectory.json but missing.")
    name = traj.name if traj.name != "trajectory" else path.name
    return on_surface_clock(Run(name=name, trajectory=traj, path=path, snapshots=tuple(snaps),
                                contacts_path=contacts_path))


def read_snapshot(path) -> dict:
    """Read one snapshot NPZ (``allow_pickle=False``) and check its keys and shapes.

    Returns
    -------
    dict
        Key -> numpy array (0-d arrays become floats for scalars).

    Raises
    ------
    InputError
        If the file is unreadable, a key is missing or the arrays disagree in length.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable snapshot NPZ ({exc}).") from None
    missing = [k for k in SNAPSHOT_KEYS if k not in data]
    if missing:
        raise InputError(f"{path}: snapshot lacks key(s) {', '.join(missing)}; "
                         "see docs/formats.md.")
    n = data["x_m"].shape
    for k in ("y_m", "r_m", "fsum_N"):
        if data[k].shape != n:
            raise InputError(f"{path}: key {k!r} has shape {data[k].shape}, x_m has {n}.")
    c = data["contact_i"].shape
    for k in ("contact_j", "contact_fn_N", "contact_x_m", "contact_y_m"):
        if data[k].shape != c:
            raise InputError(f"{path}: key {k!r} has shape {data[k].shape}, contact_i has {c}.")
    for k, v in data.items():
        if v.ndim == 0:
            data[k] = v.item()
    return data


def read_projectile_contacts(path) -> pd.DataFrame:
    """Read ``projectile_contacts.csv``; :class:`InputError` if columns are missing."""
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV table ({exc}).") from None
    missing = [c for c in CONTACT_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}; see docs/formats.md.")
    return df


def load_inputs(paths) -> list[Run]:
    """Read every trajectory CSV and run folder named in ``paths``.

    A folder that is not itself a run is searched one level deep for run
    folders and trajectory CSVs with sidecars.

    Raises
    ------
    InputError
        If ``paths`` is empty, or a folder holds nothing to read ("empty
        selection"), or any file does not follow the formats.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError(
            "empty selection: no trajectory or run folder was given; pass trajectory CSVs "
            "or simulation run folders."
        )
    runs = []
    for p in paths:
        if p.is_dir() and not (p / "trajectory.csv").exists():
            found = sorted(q for q in p.iterdir()
                           if q.is_dir() and (q / "trajectory.csv").exists())
            found += sorted(q for q in p.glob("*.csv") if q.with_suffix(".json").exists())
            if not found:
                raise InputError(
                    f"{p}: empty selection: the folder holds no run folder and no trajectory "
                    "CSV with a JSON sidecar."
                )
            runs += [read_run(q) if q.is_dir() else read_trajectory_input(q) for q in found]
        elif p.is_dir():
            runs.append(read_run(p))
        else:
            runs.append(read_trajectory_input(p))
    names = [r.name for r in runs]
    seen: dict[str, int] = {}
    out = []
    for r, n in zip(runs, names, strict=True):
        if names.count(n) > 1:  # keep labels unique in tables and figures
            seen[n] = seen.get(n, 0) + 1
            r = dataclasses.replace(r, name=f"{n}#{seen[n]}")
        out.append(r)
    return out

