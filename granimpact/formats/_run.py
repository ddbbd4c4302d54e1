"""The simulation run folder: one reader, one writer, one :class:`Run`.

A run folder (docs/formats.md) holds::

    trajectory.csv, trajectory.json   the projectile's trajectory (the schema)
    snapshots/snap_NNNN.npz           bed snapshots (positions, forces, contacts)
    projectile_contacts.csv           every grain-projectile contact in the windows
    frames.npz                        every grain's position at frame times (footage)

The sidecar lists what the folder holds (``snapshots``, ``projectile_contacts``,
``frames``). :func:`write_run` writes the folder complete or not at all;
:func:`read_run` reads and checks it, loading snapshots, contacts and frames
only when asked. A :class:`Run` may also live in memory only (a simulation
run without ``out``): the same object, its arrays held instead of its files.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from granimpact.errors import InputError
from granimpact.formats._atomic import atomic_dir
from granimpact.formats._trajectory import Trajectory, read_trajectory, write_trajectory

TRAJECTORY_FILE = "trajectory.csv"
SNAPSHOT_DIR = "snapshots"
CONTACTS_FILE = "projectile_contacts.csv"
FRAMES_FILE = "frames.npz"

SNAPSHOT_KEYS = (
    "t_s", "x_m", "y_m", "r_m", "fsum_N", "contact_i", "contact_j", "contact_fn_N",
    "contact_x_m", "contact_y_m", "proj_x_m", "proj_y_m", "proj_r_m",
)
"""Keys every snapshot NPZ has (docs/formats.md lists them all)."""

CONTACT_COLUMNS = ("t_s", "grain", "fx_N", "fy_N", "fn_N")
"""Columns every ``projectile_contacts.csv`` has."""

FRAME_KEYS = ("t_s", "x_m", "y_m", "r_m", "proj_x_m", "proj_y_m")
"""Keys of ``frames.npz``."""


@dataclass(frozen=True)
class Snapshot:
    """One bed snapshot of a run: its time, and its file or its arrays.

    Attributes
    ----------
    t_s : float
        Time of the snapshot, s, on the run's clock (:attr:`Run.t_shift_s`
        already subtracted).
    path : Path or None
        The NPZ file, for a run read from disk.
    data : dict or None
        The arrays, for a run held in memory.
    """

    t_s: float
    path: Path | None = None
    data: dict | None = field(default=None, repr=False, compare=False)

    def load(self) -> dict:
        """The snapshot's arrays (:data:`SNAPSHOT_KEYS` and more), ``t_s`` set to :attr:`t_s`."""
        snap = dict(self.data) if self.data is not None else read_snapshot(self.path)
        snap["t_s"] = float(self.t_s)
        return snap


@dataclass(frozen=True)
class Run:
    """A simulation run (or a bare trajectory), as every part of the toolkit sees it.

    Attributes
    ----------
    trajectory : Trajectory
        The projectile's trajectory, SI units.
    path : Path or None
        The run folder, or the trajectory CSV of a bare trajectory; None for
        a run held in memory only.
    name : str
        Short label: the run folder's name or the CSV's stem.
    snapshots : tuple of Snapshot
        Sorted by time.
    contacts_path : Path or None
        ``projectile_contacts.csv``, when the run wrote one.
    frames_path : Path or None
        ``frames.npz``, when the run kept frames.
    t_shift_s : float
        The time on the producer's own clock that this object calls t = 0;
        every time it holds has had it subtracted (0 as written).
    clock : str
        ``"own"`` (the producer's t = 0) or the name of the clock it was put
        on (``"surface"``: compare's common clock).
    clock_reason : str
        Why a run kept its own clock when asked for another ("" otherwise).
    """

    trajectory: Trajectory
    path: Path | None = None
    name: str = ""
    snapshots: tuple = ()
    contacts_path: Path | None = None
    frames_path: Path | None = None
    t_shift_s: float = 0.0
    clock: str = "own"
    clock_reason: str = ""
    _contacts: pd.DataFrame | None = field(default=None, repr=False, compare=False)
    _frames: dict | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if not self.name:
            object.__setattr__(self, "name", self.trajectory.name)

    def __repr__(self) -> str:
        where = str(self.path) if self.path is not None else "in memory"
        extra = []
        if self.snapshots:
            extra.append(f"{len(self.snapshots)} snapshots")
        if self.has_contacts:
            extra.append("projectile contacts")
        if self.has_frames:
            extra.append("frames")
        return (f"Run({self.name!r}, {self.source}, v0 = {self.v0_m_s:.4g} m/s, "
                f"{len(self.trajectory.data)} samples{', ' if extra else ''}"
                f"{', '.join(extra)}; {where})")

    @property
    def meta(self) -> dict:
        """The trajectory's sidecar."""
        return self.trajectory.meta

    @property
    def source(self) -> str:
        return self.trajectory.source

    @property
    def v0_m_s(self) -> float:
        return self.trajectory.v0_m_s

    @property
    def is_run_folder(self) -> bool:
        """Whether this is a simulation run (a run folder, or one held in memory)."""
        if self.path is not None:
            return self.path.is_dir()
        return bool(self.snapshots) or self._contacts is not None or self._frames is not None

    @property
    def snapshot_times_s(self) -> tuple:
        return tuple(s.t_s for s in self.snapshots)

    @property
    def has_contacts(self) -> bool:
        return self.contacts_path is not None or self._contacts is not None

    @property
    def has_frames(self) -> bool:
        return self.frames_path is not None or self._frames is not None

    def snapshot_index(self, t_s: float, *, tol_s: float = 2e-3) -> int | None:
        """Index in :attr:`snapshots` of the snapshot for time ``t_s``, or None.

        The closest within ``tol_s`` of ``t_s`` on this object's clock; else
        the one the producer took within ``tol_s`` of ``t_s`` on its own
        clock (a run simulated with snapshots at the paper's times keeps
        them when put on another clock).
        """
        if not self.snapshots:
            return None
        times = np.array(self.snapshot_times_s)
        for cand in (times, times + self.t_shift_s):
            k = int(np.argmin(np.abs(cand - t_s)))
            if abs(cand[k] - t_s) <= tol_s:
                return k
        return None

    def snapshot_near(self, t_s: float, *, tol_s: float = 2e-3) -> dict:
        """The snapshot for ``t_s`` (:meth:`snapshot_index`), loaded.

        Raises
        ------
        InputError
            If the run has no snapshot there.
        """
        where = self.path if self.path is not None else self.name
        if not self.snapshots:
            raise InputError(
                f"{where}: this run has no snapshots, so force distributions cannot be "
                "computed; simulate it again with snapshot times (--snapshots)."
            )
        k = self.snapshot_index(t_s, tol_s=tol_s)
        if k is None:
            have = ", ".join(f"{x:.4g}" for x in self.snapshot_times_s)
            raise InputError(
                f"{where}: no snapshot within {tol_s:g} s of t = {t_s:g} s (it has "
                f"t_s = {have}); ask for one of those times or simulate with this one."
            )
        return self.snapshots[k].load()

    def contacts(self) -> pd.DataFrame:
        """Every grain-projectile contact in the recorded windows (``t_s`` on this clock).

        Raises
        ------
        InputError
            If the run recorded none.
        """
        if self._contacts is not None:
            table = self._contacts.copy()
        elif self.contacts_path is not None:
            table = read_projectile_contacts(self.contacts_path)
        else:
            raise InputError(
                f"{self.path or self.name}: this run wrote no projectile_contacts.csv; simulate "
                "it with contact windows to get the per-grain forces on the projectile."
            )
        table["t_s"] = table["t_s"] - self.t_shift_s
        return table

    def frames(self) -> dict:
        """Every grain's position at each frame time (:data:`FRAME_KEYS`).

        Raises
        ------
        InputError
            If the run kept no frames.
        """
        if self._frames is not None:
            frames = dict(self._frames)
        elif self.frames_path is not None:
            frames = read_frames(self.frames_path)
        else:
            raise InputError(
                f"{self.path or self.name}: this run kept no frames; simulate it with "
                "--frames INTERVAL_S (for example 0.001) to film it."
            )
        frames["t_s"] = np.asarray(frames["t_s"], float) - self.t_shift_s
        return frames

    def shifted(self, t_shift_s: float, *, clock: str, reason: str = "") -> Run:
        """This run with ``t_shift_s`` more subtracted from every time, on clock ``clock``."""
        traj = self.trajectory
        data = traj.data.copy()
        data["t_s"] = data["t_s"] - t_shift_s
        return dataclasses.replace(
            self, trajectory=Trajectory(data=data, meta=traj.meta, name=traj.name),
            snapshots=tuple(dataclasses.replace(s, t_s=s.t_s - t_shift_s)
                            for s in self.snapshots),
            t_shift_s=self.t_shift_s + float(t_shift_s), clock=clock, clock_reason=reason)


def bare_run(trajectory: Trajectory, path=None) -> Run:
    """A :class:`Run` holding a trajectory only (tracked footage, a lab's CSV)."""
    return Run(trajectory=trajectory, path=Path(path) if path is not None else None)


def memory_run(trajectory: Trajectory, *, snapshots=(), contacts=None, frames=None) -> Run:
    """A simulation :class:`Run` held in memory (before, or instead of, :func:`write_run`).

    Parameters
    ----------
    trajectory : Trajectory
    snapshots : sequence of dict
        Each with :data:`SNAPSHOT_KEYS` (``t_s`` a scalar).
    contacts : pandas.DataFrame, optional
        With :data:`CONTACT_COLUMNS`.
    frames : dict, optional
        With :data:`FRAME_KEYS`.
    """
    snaps = tuple(Snapshot(t_s=float(s["t_s"]), data=s)
                  for s in sorted(snapshots, key=lambda s: float(s["t_s"])))
    return Run(trajectory=trajectory, snapshots=snaps, _contacts=contacts, _frames=frames)


def write_run(path, run: Run) -> Run:
    """Write a run folder, complete or not at all; return it as read back.

    The sidecar's ``snapshots``, ``projectile_contacts`` and ``frames``
    entries are set from what is written. An existing folder at ``path`` is
    replaced only once the new one is complete.

    Raises
    ------
    InputError
        If ``path`` is an existing file.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {path} is a file; give a folder for the run.")
    if run.t_shift_s != 0:
        raise InputError("a run put on another clock is written as the producer gave it; "
                         "write the original run.")
    snaps = [s.load() for s in run.snapshots]
    meta = dict(run.meta)
    meta["snapshots"] = [{"t_s": float(s["t_s"]), "file": f"{SNAPSHOT_DIR}/snap_{i:04d}.npz"}
                         for i, s in enumerate(snaps)]
    meta["projectile_contacts"] = CONTACTS_FILE if run.has_contacts else None
    meta["frames"] = FRAMES_FILE if run.has_frames else None
    with atomic_dir(path) as tmp:
        write_trajectory(tmp / TRAJECTORY_FILE, run.trajectory.data, meta)
        for entry, s in zip(meta["snapshots"], snaps, strict=True):
            (tmp / SNAPSHOT_DIR).mkdir(exist_ok=True)
            with open(tmp / entry["file"], "wb") as fh:
                np.savez_compressed(fh, **s)
        if run.has_contacts:
            run.contacts().to_csv(tmp / CONTACTS_FILE, index=False, float_format="%.10g")
        if run.has_frames:
            with open(tmp / FRAMES_FILE, "wb") as fh:
                np.savez_compressed(fh, **run.frames())
    return read_run(path)


def read_run(path) -> Run:
    """Read a simulation run folder (docs/formats.md).

    Parameters
    ----------
    path : str or Path
        A folder holding ``trajectory.csv``, ``trajectory.json`` and what the
        sidecar lists.

    Returns
    -------
    Run
        Snapshots, contacts and frames are read when asked for.

    Raises
    ------
    InputError
        If the folder, the trajectory or a listed file is missing or does not
        follow the format.
    """
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path}: not a folder; pass a simulation run folder.")
    csv = path / TRAJECTORY_FILE
    if not csv.exists():
        raise InputError(f"{path}: not a run folder: it holds no {TRAJECTORY_FILE}.")
    traj = read_trajectory(csv)
    meta = traj.meta
    side = path / "trajectory.json"
    listed = meta.get("snapshots") or []
    if not isinstance(listed, list):
        raise InputError(f"{side}: 'snapshots' must be a list, got {type(listed).__name__}.")
    snaps = []
    for entry in listed:
        if not isinstance(entry, dict) or "t_s" not in entry or "file" not in entry:
            raise InputError(f"{side}: each 'snapshots' entry needs 't_s' and 'file', "
                             f"got {entry!r}.")
        f = path / entry["file"]
        if not f.exists():
            raise InputError(f"{f}: snapshot listed in trajectory.json is missing.")
        snaps.append(Snapshot(t_s=float(entry["t_s"]), path=f))
    snaps.sort(key=lambda s: s.t_s)
    found = {}
    for key in ("projectile_contacts", "frames"):
        found[key] = None
        if meta.get(key):
            found[key] = path / meta[key]
            if not found[key].exists():
                raise InputError(f"{found[key]}: listed in trajectory.json but missing.")
    return Run(trajectory=traj, path=path, name=path.name, snapshots=tuple(snaps),
               contacts_path=found["projectile_contacts"], frames_path=found["frames"])


def read_snapshot(path) -> dict:
    """Read one snapshot NPZ (``allow_pickle=False``) and check its keys and shapes.

    Returns
    -------
    dict
        Key -> numpy array (0-d arrays become Python scalars).

    Raises
    ------
    InputError
        If the file is unreadable, a key is missing or the arrays disagree in length.
    """
    path = Path(path)
    data = _read_npz(path, "snapshot")
    missing = [k for k in SNAPSHOT_KEYS if k not in data]
    if missing:
        raise InputError(f"{path}: snapshot lacks key(s) {', '.join(missing)}; "
                         "see docs/formats.md.")
    _same_shape(path, data, ("x_m", "y_m", "r_m", "fsum_N"))
    _same_shape(path, data, ("contact_i", "contact_j", "contact_fn_N", "contact_x_m",
                             "contact_y_m"))
    return {k: (v.item() if v.ndim == 0 else v) for k, v in data.items()}


def read_frames(path) -> dict:
    """Read ``frames.npz`` (``allow_pickle=False``) and check its keys and shapes."""
    path = Path(path)
    data = _read_npz(path, "frames")
    missing = [k for k in FRAME_KEYS if k not in data]
    if missing:
        raise InputError(f"{path}: frames file lacks key(s) {', '.join(missing)}; "
                         "see docs/formats.md.")
    _same_shape(path, data, ("x_m", "y_m"))
    if data["x_m"].shape[0] != data["t_s"].shape[0]:
        raise InputError(f"{path}: {data['x_m'].shape[0]} frames of positions for "
                         f"{data['t_s'].shape[0]} frame times.")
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


def _read_npz(path: Path, what: str) -> dict:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable {what} NPZ ({exc}).") from None


def _same_shape(path: Path, data: dict, keys) -> None:
    first = data[keys[0]].shape
    for k in keys[1:]:
        if data[k].shape != first:
            raise InputError(f"{path}: key {k!r} has shape {data[k].shape}, {keys[0]} has "
                             f"{first}.")
