"""What tracking one video gives (:class:`TrackResult`) and how it is written.

A trajectory goes through :func:`granimpact.formats.write_trajectory`; a run
that gave none writes what it did find instead (the positions, the reason,
and a picture of the frames that failed), so a person can see why.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from granimpact.formats import atomic_path, write_json, write_trajectory
from tracking.overlay import write_failing_frames

FLAGS = ("ok", "edge", "low_contrast", "not_found", "edge_lost", "out_of_view", "before_start",
         "jump", "diameter")
"""Values of the ``flag`` column: ``ok``; ``edge`` (found, touching the frame's
edge); ``low_contrast`` (found, but less than half its edge stands out from
the surroundings); ``not_found``; ``edge_lost`` (not placed where the disk is
cut by the frame's edge: too little of its edge in view has contrast);
``out_of_view`` (predicted outside the frame, or less than 40% of the disk in
it); ``before_start`` (before ``start_frame``); ``jump`` (found, but off the
path its neighbours make, so no depth); ``diameter`` (found, but its
apparent diameter is more than 8% off, so no depth)."""


@dataclass
class TrackResult:
    """What tracking one video gave.

    ``bool(result)`` is False when no trajectory could be made or trusted;
    ``reason`` says why, and ``positions`` still holds what was measured.

    Attributes
    ----------
    name : str
        The video's stem.
    ok : bool
    reason : str
    trajectory : granimpact.formats.Trajectory or None
        Columns ``frame, t_s, x_px, y_px, y_m, v_m_s, a_m_s2`` and the quality
        columns ``found, flag, score, contrast, radius_px``.
    positions : pandas.DataFrame
        Per frame: ``frame, x_px, y_px, found, flag, score, contrast,
        radius_px`` (centre in pixels, y down).
    meta : dict
        The sidecar (also when ``ok`` is False): ``checks`` holds each
        consistency check, ``flagged_frames`` how many frames failed one.
    warnings : list of str
    files : list of str
        Files written.
    """

    name: str
    ok: bool
    reason: str = ""
    trajectory: object = None
    positions: pd.DataFrame | None = None
    meta: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    files: list = field(default_factory=list)

    def __bool__(self):
        return self.ok

    @property
    def flagged(self) -> bool:
        """True when a frame failed a check or a warning was raised."""
        return bool(self.meta.get("flagged_frames")) or bool(self.warnings)


def write_result(result: TrackResult, out, *, source=None):
    """Write a result into folder ``out``; returns the paths written.

    Parameters
    ----------
    result : TrackResult
    out : str or Path
        Output folder (created).
    source : str, Path or ndarray, optional
        The footage, to draw the failing frames of a false result on
        (``<name>.failing.png``).

    Returns
    -------
    list of str
        A trajectory: ``<name>.csv`` and ``<name>.json``. A false result:
        ``<name>.positions.csv`` (what was measured), ``<name>.failed.json``
        (the reason and the parameters) and, with ``source``,
        ``<name>.failing.png``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if result.ok:
        csv, side = write_trajectory(out / result.name, result.trajectory.data,
                                     result.trajectory.meta)
        files = [str(csv), str(side)]
    else:
        files = []
        if result.positions is not None:
            csv = out / f"{result.name}.positions.csv"
            with atomic_path(csv) as tmp:
                result.positions.to_csv(tmp, index=False, float_format="%.10g")
            files.append(str(csv))
            if source is not None:
                png = write_failing_frames(source, result, out / f"{result.name}.failing.png")
                if png is not None:
                    files.append(str(png))
        side = out / f"{result.name}.failed.json"
        write_json(side, {**result.meta, "ok": False, "reason": result.reason,
                          "files": [Path(f).name for f in files]})
        files.append(str(side))
    result.files.extend(files)
    return files
