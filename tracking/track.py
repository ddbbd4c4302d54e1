"""Footage -> trajectory: the public functions for one recording.

:func:`track_video` (a file or a folder of frames) and :func:`track_frames`
(an array) read the frames in order (:mod:`tracking.frames`), follow the
projectile frame by frame (:mod:`tracking._tracker`), then calibrate, fit the
free fall, find the impact, check the result and build the trajectory in the
schema of :mod:`granimpact.formats` (:mod:`tracking._analysis`). Several
videos in parallel: :func:`tracking.track_videos`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from granimpact.errors import InputError
from granimpact.validation import positive
from tracking._analysis import analyse
from tracking._tracker import run_pass
from tracking.frames import FrameSource, TrackingWarning, open_frames
from tracking.options import TrackOptions, with_overrides
from tracking.overlay import write_overlay
from tracking.result import TrackResult, write_result

FPS_AGREEMENT = 0.005
"""Largest relative difference between ``fps`` and a camera file's own rate."""


def recording_rate(fps, source: FrameSource) -> tuple[float, str]:
    """The recording rate to use, and where it came from (``"option"`` or ``"file"``).

    Raises
    ------
    InputError
        No rate at all (the message says what the file holds), a rate that is
        not a positive number, or one that contradicts the camera file's own.
    """
    if fps is None:
        if source.recording_fps:
            return float(source.recording_fps), "file"
        if source.container_fps:
            said = (f"its file says {source.container_fps:g} fps, which is the playback rate "
                    "written by the camera software, not the rate it recorded at")
        else:
            said = "it carries no frame rate" if source.kind != "video" else (
                "its file gives no frame rate")
        raise InputError(
            f"{source.path.name}: `fps` (--fps) is required: {said}. Pass the camera's "
            "recording rate, e.g. --fps 2000."
        )
    fps = positive("fps", fps, "Pass the camera's recording rate in frames per second.")
    if source.recording_fps and abs(fps / source.recording_fps - 1) > FPS_AGREEMENT:
        raise InputError(
            f"{source.path.name}: --fps {fps:g} contradicts the recording rate the camera "
            f"wrote into the file, {source.recording_fps:g} fps; leave --fps out to use the "
            "file's, or correct it.")
    return fps, "option"


def _track(source, opts, *, name, progress, emit):
    fps, fps_source = recording_rate(opts.fps, source)
    collected = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackingWarning)
        tracker = run_pass(source, opts, fps, progress=progress, desc=name)
    collected += [str(w.message) for w in caught if issubclass(w.category, TrackingWarning)]
    pos, meta, traj, reason = analyse(tracker, source, opts, fps, fps_source, name, collected)
    meta["warnings"] = list(collected)
    if traj is not None:
        traj.meta["warnings"] = list(collected)
    if emit:
        for msg in collected:
            warnings.warn(msg, TrackingWarning, stacklevel=3)
    return TrackResult(name=name, ok=traj is not None, reason=reason, trajectory=traj,
                       positions=pos, meta=meta, warnings=collected)


def track_frames(frames, options: TrackOptions | None = None, *, name="frames", progress=False,
                 **overrides):
    """Track the projectile in an array of frames; see :func:`track_video`.

    Parameters
    ----------
    frames : ndarray, shape (n_frames, height, width)
        Grey frames (8-bit levels; other depths scaled to 0-255 first).
    options : TrackOptions, optional
        How to track; ``fps`` is required (an array carries no rate).
    name : str
        Label of the result.
    progress : bool
        Show a progress bar on stderr (when it is a terminal).
    **overrides
        Fields of :class:`TrackOptions` (``fps=1000``), applied to ``options``.

    Returns
    -------
    TrackResult

    Raises
    ------
    InputError
        As :func:`track_video`.

    Examples
    --------
    >>> from tracking import render_drop
    >>> frames, truth = render_drop(n_frames=60, width_px=200, height_px=260, px_per_cm=10,
    ...                             t_first_s=-0.03, surface_y_px=150, x_px=100.3)
    >>> r = track_frames(frames, fps=1000)
    >>> bool(r), round(r.meta["v0_m_s"], 2)
    (True, 2.38)
    """
    opts = with_overrides(options, overrides)
    source = open_frames(np.asarray(frames))
    return _track(source, opts, name=name, progress=progress, emit=True)


def track_video(path, options: TrackOptions | None = None, *, out=None, overlay=False,
                progress=False, **overrides):
    """Track the projectile in one recording and build its trajectory.

    Parameters
    ----------
    path : str or Path
        A camera file (Photron ``.mraw``/``.cih``/``.cihx``, Phantom
        ``.cine``), a video (AVI, MP4, MOV), a folder of numbered TIFF/PNG
        frames or a multi-page TIFF.
    options : TrackOptions, optional
        How to track (see :class:`TrackOptions`). ``fps`` may be left out for
        a camera file, which holds its recording rate; given, it must agree
        with it.
    out : str or Path, optional
        Folder to write ``<stem>.csv`` and ``<stem>.json`` into (or, when no
        trajectory can be made or trusted, ``<stem>.positions.csv``,
        ``<stem>.failed.json`` and ``<stem>.failing.png``).
    overlay : bool
        Also write ``<stem>_overlay.avi``, the footage annotated with the
        detected circle, centre, surface line and depth (needs ``out``).
    progress : bool
        Show a progress bar on stderr (when it is a terminal).
    **overrides
        Fields of :class:`TrackOptions` (``fps=2000, px_per_cm=12``), applied to
        ``options``.

    Returns
    -------
    TrackResult
        ``result.trajectory`` has the columns ``frame`` (index), ``t_s`` (s
        since impact), ``x_px``, ``y_px`` (centre, px; pixel (row i, column j)
        has its centre at x = j, y = i), ``y_m`` (depth of the projectile's
        bottom below the initial surface along gravity, m, down positive),
        ``v_m_s``, ``a_m_s2`` (Savitzky-Golay, downward) and the quality
        columns ``found``, ``flag`` (one of :data:`FLAGS`), ``score``,
        ``contrast``, ``radius_px``. Frames where the projectile was not found
        or was flagged have NaN depths. ``result.meta`` is the sidecar:
        ``fps`` and ``fps_source``, ``m_per_px``, ``surface_y_px`` and the
        surface's tilt and confidence, ``rotation`` (gravity's angle in the
        image and how it was measured), ``impact_frame`` (fractional),
        ``v0_m_s``, ``v0_err_m_s``, ``g_fit_m_s2``, ``checks``,
        ``column_from_path_frames`` (frames of a disk cut by the frame's edge
        whose row was measured but whose column is carried along the path's
        line), ``column_fitted_frames`` (frames whose column the edge hardly
        held, under 30% of a whole edge's hold, fitted with their neighbours'
        columns, each weighted by its hold; their rows are as measured) and
        the options.

    Raises
    ------
    InputError
        Unreadable, truncated or empty input, no ``fps`` (or one contradicting
        the file's), a hint outside the frame, or a projectile never found.
        A video in which the projectile is found but no trajectory can be made
        or trusted (it never reaches the bed, too little free fall, g off
        9.81 m/s^2, too many frames failing the checks) returns a false result
        with the reason instead.

    Notes
    -----
    See :mod:`tracking.detect` for how the projectile is found,
    :mod:`tracking.refine` for the sub-pixel centre, :mod:`tracking.calibrate`
    for the scale and surface, :mod:`tracking.kinematics` for gravity's
    direction, the free fall, impact and v0, and :mod:`tracking._analysis` for
    the checks. The trajectory follows Pica Ciamarra et al., PRL 92, 194301
    (2004): ``y`` is the distance between the projectile's bottom and the
    bed's initial height.

    Examples
    --------
    >>> r = track_video("sample_data/drop_v238.avi", fps=1000)
    >>> round(r.meta["v0_m_s"], 2)
    2.38
    """
    opts = with_overrides(options, overrides)
    source = open_frames(path)
    recording_rate(opts.fps, source)
    result = _track(source, opts, name=Path(path).stem, progress=progress, emit=True)
    if out is not None:
        write_result(result, out, source=path)
        if overlay:
            ov = Path(out) / f"{result.name}_overlay.avi"
            write_overlay(path, result, ov)
            result.files.append(str(ov))
    return result
