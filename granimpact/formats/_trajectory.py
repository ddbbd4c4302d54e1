"""The trajectory: the one table every part of the toolkit speaks.

A trajectory is a CSV table ``NAME.csv`` with a JSON sidecar ``NAME.json`` of
the same stem. Every reader and writer in the toolkit goes through this
module, which imports only numpy and pandas.

Columns (SI units; the unit is part of the name):

=============== ==============================================================
``t_s``         time since impact, s (negative before impact)
``y_m``         depth of the projectile's bottom below the initial bed surface, m,
                positive downward (the paper's y)
``v_m_s``       downward velocity, m/s
``a_m_s2``      downward acceleration, m/s^2
``F_N``         (simulation) net vertical force of the grains on the projectile,
                N, positive upward (drag)
``frame``       (tracking) frame index
``x_px``        (tracking) projectile centre, image pixels; the centre of pixel
``y_px``        (row i, column j) is at x = j, y = i, y down
``y_err_m``     (tracking) standard error of ``y_m``, m
``v_err_m_s``   (tracking) standard error of ``v_m_s``, m/s
=============== ==============================================================

Other columns (quality flags, for example) may follow; they are kept.

The sidecar holds at least ``source`` (``"tracking"`` or ``"simulation"``),
``v0_m_s`` (impact speed, m/s, downward positive), ``schema`` (this module's
version) and ``version`` (the toolkit's), plus whatever its producer needs to
redo the work.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from granimpact.errors import InputError
from granimpact.formats._atomic import atomic_path, write_json

SCHEMA_VERSION = 1

REQUIRED = ("t_s", "y_m", "v_m_s", "a_m_s2")
"""Columns every trajectory has."""

OPTIONAL = ("F_N", "frame", "x_px", "y_px", "y_err_m", "v_err_m_s")
"""Columns a producer adds when it has them."""

SOURCES = ("tracking", "simulation")

UNITS = {
    "t_s": "s",
    "y_m": "m",
    "v_m_s": "m/s",
    "a_m_s2": "m/s^2",
    "F_N": "N",
    "frame": "1",
    "x_px": "px",
    "y_px": "px",
    "y_err_m": "m",
    "v_err_m_s": "m/s",
}

# Column names a file in other units would use: a clear error beats a silent
# factor of 100.
_FOREIGN_UNITS = {
    "t_ms": "t_s", "y_cm": "y_m", "y_mm": "y_m", "v_cm_s": "v_m_s",
    "a_cm_s2": "a_m_s2", "F_mN": "F_N", "t": "t_s", "y": "y_m", "v": "v_m_s",
}


def tool_version() -> str:
    """The toolkit's version, for sidecars."""
    from granimpact import __version__

    return __version__


@dataclass
class Trajectory:
    """A trajectory table with its sidecar metadata.

    Attributes
    ----------
    data : pandas.DataFrame
        At least the columns :data:`REQUIRED`, in SI units, sorted by ``t_s``.
    meta : dict
        The sidecar: ``source``, ``v0_m_s`` and the producer's parameters.
    name : str
        A short label (the file stem when read from disk).
    """

    data: pd.DataFrame
    meta: dict = field(default_factory=dict)
    name: str = "trajectory"

    def __post_init__(self):
        validate(self.data, self.meta, where=self.name)

    @property
    def source(self) -> str:
        return self.meta["source"]

    @property
    def v0_m_s(self) -> float:
        return float(self.meta["v0_m_s"])

    @property
    def v0_at(self) -> str:
        """Where ``v0_m_s`` holds: ``"surface"`` for a tracked drop (the free fall's
        speed at the mean surface) or a lab's own table, a simulated run's ``v0_at``
        (``"contact"``, its first contact with a grain, unless it says otherwise)."""
        if self.meta.get("source") == "simulation":
            return str(self.meta.get("v0_at", "contact"))
        return "surface"

    def write(self, path) -> tuple[Path, Path]:
        """Write ``PATH.csv`` and ``PATH.json`` atomically; see :func:`write_trajectory`."""
        return write_trajectory(path, self.data, self.meta)


def validate(data: pd.DataFrame, meta: dict, *, where: str = "trajectory") -> None:
    """Check a table and sidecar against the schema; raise :class:`InputError`.

    Parameters
    ----------
    data : pandas.DataFrame
    meta : dict
    where : str
        Named in the message (a file name, usually).
    """
    if not isinstance(data, pd.DataFrame):
        raise InputError(f"{where}: a trajectory is a pandas DataFrame, got {type(data).__name__}.")
    for col in REQUIRED:
        if col not in data.columns:
            foreign = [c for c in data.columns if _FOREIGN_UNITS.get(c) == col]
            hint = (
                f" It has {foreign[0]!r}: convert to SI units and name the column {col!r}."
                if foreign
                else f" Columns found: {', '.join(map(str, data.columns)) or 'none'}."
            )
            raise InputError(f"{where}: missing column {col!r} ({UNITS[col]}).{hint}")
        if not np.issubdtype(data[col].dtype, np.number):
            raise InputError(
                f"{where}: column {col!r} must be numeric, got {data[col].dtype}; "
                "check the file's delimiter and header."
            )
    if len(data) == 0:
        raise InputError(f"{where}: the trajectory has no rows.")
    t = data["t_s"].to_numpy()
    if not np.all(np.isfinite(t)):
        raise InputError(
            f"{where}: column 't_s' has missing or non-finite values; every row needs a time.")
    if np.any(np.diff(t) <= 0):
        raise InputError(f"{where}: column 't_s' must increase strictly; sort the rows by time.")
    source = meta.get("source")
    if source not in SOURCES:
        raise InputError(
            f"{where}: sidecar 'source' must be one of {', '.join(SOURCES)}, got {source!r}."
        )
    v0 = meta.get("v0_m_s")
    try:
        v0 = float(v0)
    except (TypeError, ValueError):
        raise InputError(
            f"{where}: sidecar 'v0_m_s' must be a number (impact speed, m/s), got {v0!r}."
        ) from None
    if not np.isfinite(v0):
        raise InputError(f"{where}: sidecar 'v0_m_s' is {v0}; the impact speed was not measured.")


def surface_crossing_s(data: pd.DataFrame) -> tuple[float, str]:
    """When the projectile's bottom first reaches the mean bed surface, ``y_m = 0``.

    The one clock :mod:`compare` puts every trajectory on. Tracking already
    puts ``t = 0`` there; the simulator puts it at the first contact with a
    grain, which on a rough bed comes 1-3 ms earlier, while ``y_m`` is still
    negative (measured from the mean surface, ``surface_y_m``).

    Parameters
    ----------
    data : pandas.DataFrame
        Columns ``t_s`` and ``y_m`` (rows with NaN depth are skipped).

    Returns
    -------
    (float, str)
        The time on the trajectory's own clock, s, linearly interpolated
        between the last sample above the surface and the first at or below
        it; ``(nan, reason)`` when the record never reaches the surface from
        above (a weak impact stopped above it, or a record that starts below it).
    """
    t = data["t_s"].to_numpy(float)
    y = data["y_m"].to_numpy(float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if len(t) == 0:
        return np.nan, "no sample has a depth y_m"
    below = np.nonzero(y >= 0)[0]
    if len(below) == 0:
        return np.nan, (f"the projectile never reaches the mean surface (y_m = 0): its "
                        f"bottom stays {-y.max() * 1e3:.3g} mm above it")
    i = int(below[0])
    if i == 0:
        if y[0] == 0:
            return float(t[0]), ""
        return np.nan, (f"the record starts below the mean surface (y_m = {y[0] * 1e3:.3g} mm "
                        f"at t = {t[0]:.4g} s), so the crossing is not in it")
    f = -y[i - 1] / (y[i] - y[i - 1])
    return float(t[i - 1] + f * (t[i] - t[i - 1])), ""


def sidecar_path(path) -> Path:
    """The JSON sidecar of a trajectory CSV (same stem)."""
    return Path(path).with_suffix(".json")


def write_trajectory(path, data: pd.DataFrame, meta: dict) -> tuple[Path, Path]:
    """Write a trajectory as ``PATH.csv`` plus ``PATH.json``, atomically.

    Parameters
    ----------
    path : str or Path
        The CSV path (``.csv`` is added if missing).
    data : pandas.DataFrame
        Columns of the schema, SI units.
    meta : dict
        The sidecar; ``schema`` and ``version`` are filled in.

    Returns
    -------
    (Path, Path)
        The CSV and JSON paths written.
    """
    path = Path(path)
    if path.suffix != ".csv":
        path = path.with_name(path.name + ".csv")
    meta = {"schema": SCHEMA_VERSION, "version": tool_version(), **meta}
    validate(data, meta, where=path.name)
    cols = [c for c in (*REQUIRED, *OPTIONAL) if c in data.columns]
    cols += [c for c in data.columns if c not in cols]
    with atomic_path(path) as tmp:
        data[cols].to_csv(tmp, index=False, float_format="%.10g")
    side = sidecar_path(path)
    write_json(side, meta)
    return path, side


def read_sidecar(side) -> dict:
    """A JSON sidecar as a dict; :class:`InputError` naming the file if it is not one."""
    side = Path(side)
    try:
        meta = json.loads(side.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{side}: not valid JSON ({exc.msg} at line {exc.lineno}).") from None
    if not isinstance(meta, dict):
        raise InputError(f"{side}: the sidecar must be a JSON object.")
    return meta


def read_table(path) -> pd.DataFrame:
    """A CSV table; :class:`InputError` naming the file if it cannot be parsed."""
    try:
        return pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV table ({exc}).") from None


def read_trajectory(path) -> Trajectory:
    """Read ``PATH.csv`` and its sidecar ``PATH.json``.

    Raises
    ------
    InputError
        If either file is missing or does not follow the schema.
    """
    path = Path(path)
    if path.is_dir():
        cand = path / "trajectory.csv"
        if not cand.exists():
            raise InputError(f"{path}: a folder given as a trajectory must hold trajectory.csv.")
        path = cand
    if path.suffix == ".json":
        path = path.with_suffix(".csv")
    if not path.exists():
        raise InputError(f"{path}: no such file; pass a trajectory CSV written by the toolkit.")
    side = sidecar_path(path)
    if not side.exists():
        raise InputError(
            f"{path}: its sidecar {side.name} is missing; write it beside the table holding "
            '{"source": "tracking", "v0_m_s": IMPACT_SPEED_M_S} (compare, report and plot '
            "also read a table of t and y alone: v0 from its free fall, or --v0)."
        )
    meta = read_sidecar(side)
    data = read_table(path)
    name = path.stem if path.stem != "trajectory" else path.parent.name
    try:
        return Trajectory(data=data, meta=meta, name=name)
    except InputError as exc:  # name the file, not just the run
        raise InputError(str(exc).replace(f"{name}:", f"{path}:", 1)) from None


def as_table(obj) -> tuple[pd.DataFrame, str]:
    """The trajectory table of a :class:`Trajectory`, a run or a DataFrame, and its name.

    Every analysis function accepts any of the three; this is how it takes
    the table.

    Parameters
    ----------
    obj : Trajectory, Run or pandas.DataFrame
        A run is anything with a ``trajectory`` attribute and a ``name``
        (:class:`granimpact.formats.Run`).

    Returns
    -------
    (pandas.DataFrame, str)

    Raises
    ------
    InputError
        For anything else.
    """
    if isinstance(obj, Trajectory):
        return obj.data, obj.name
    if isinstance(getattr(obj, "trajectory", None), Trajectory):
        return obj.trajectory.data, obj.name
    if isinstance(obj, pd.DataFrame):
        return obj, "trajectory"
    raise InputError(
        f"expected a Trajectory, a Run or a DataFrame, got {type(obj).__name__}; read files "
        "with granimpact.formats.read_trajectory or read_run."
    )
