"""Footage -> trajectory: the tracking pipeline and its public functions.

For each frame, in order: predict the projectile's position from the previous
frames, find it to a pixel by template matching in a window around the
prediction (:mod:`tracking.detect`), then refine its centre to a fraction of a
pixel with trackpy on a coverage map (:mod:`tracking.refine`). Once every
frame is read, calibrate (:mod:`tracking.calibrate`), fit the free fall and
find the impact (:mod:`tracking.kinematics`), and build the trajectory in the
schema of :mod:`granimpact.formats`.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from granimpact.errors import InputError
from tracking.frames import FrameSource, TrackingWarning, open_frames

DIAMETER_M = 0.0446
"""The paper's projectile diameter, m."""

FLAGS = ("ok", "edge", "low_contrast", "not_found", "out_of_view")
"""Values of the ``flag`` column: ``ok``; ``edge`` (found, touching the frame's
edge); ``low_contrast`` (found, but less than half its edge stands out from
the surroundings); ``not_found``; ``out_of_view`` (predicted outside the
frame)."""


@dataclass(frozen=True)
class TrackOptions:
    """Everything that decides how a video is tracked, validated on construction.

    Parameters
    ----------
    fps : float
        Recording rate, frames per second.
    diameter_m : float
        Projectile diameter, m.
    px_per_cm : float or None
        Scale, px per cm; None to measure it from the projectile's diameter.
    surface_y_px : float or None
        Image row of the initial bed surface, px; None to find it in the
        first frame.
    polarity : {"auto", "dark", "bright"}
        Projectile darker or brighter than its surroundings.
    savgol_window : int or None
        Savitzky-Golay window, frames (odd); None for about 10 ms.
    min_score : float
        Least normalised correlation of the coarse match that counts as found.
    """

    fps: float
    diameter_m: float = DIAMETER_M
    px_per_cm: float | None = None
    surface_y_px: float | None = None
    polarity: str = "auto"
    savgol_window: int | None = None
    min_score: float = 0.3

    def __post_init__(self):
        _positive("fps", self.fps, "Pass the camera's recording rate in frames per second.")
        _positive("diameter_m", self.diameter_m,
                  "Pass the projectile's diameter in metres (the paper's is 0.0446).")
        if self.px_per_cm is not None:
            _positive("px_per_cm", self.px_per_cm,
                      "Pass the image scale in pixels per centimetre, or leave it out to "
                      "measure it from the projectile.")
        if self.surface_y_px is not None and not (
                isinstance(self.surface_y_px, (int, float)) and math.isfinite(self.surface_y_px)):
            raise InputError(
                f"`surface_y_px` must be a number (image row of the bed surface), "
                f"got {self.surface_y_px!r}."
            )
        if self.polarity not in ("auto", "dark", "bright"):
            raise InputError(
                f"`polarity` must be 'auto', 'dark' or 'bright', got {self.polarity!r}."
            )
        if self.savgol_window is not None:
            w = self.savgol_window
            if not isinstance(w, (int, np.integer)) or w < 5 or w % 2 == 0:
                raise InputError(
                    f"`savgol_window` must be an odd whole number of frames >= 5, got {w!r}."
                )
        if not 0 < self.min_score < 1:
            raise InputError(f"`min_score` must be between 0 and 1, got {self.min_score!r}.")


def _positive(name, value, fix):
    try:
        ok = value is not None and math.isfinite(float(value)) and float(value) > 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"`{name}` must be > 0, got {value!r}. {fix}")


@dataclass
class TrackResult:
    """What tracking one video gave.

    ``bool(result)`` is False when no trajectory could be made; ``reason``
    says why, and ``positions`` still holds what was measured.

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
        The sidecar (also when ``ok`` is False).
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


def check_fps(fps, source: FrameSource):
    """Raise :class:`InputError` unless ``fps`` is a usable recording rate."""
    if fps is None:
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
    _positive("fps", fps, "Pass the camera's recording rate in frames per second.")


_SETTLE = 5  # clean frames after which the measured radius is trusted


class _Tracker:
    """Per-frame state of the tracking pass."""

    def __init__(self, opts: TrackOptions, shape):
        from tracking.detect import disk_template

        self._disk_template = disk_template
        self.opts = opts
        self.h, self.w = shape
        self.surface = None
        self.radius = None
        self.radius_given = None
        if opts.px_per_cm is not None:
            self.radius_given = 0.5 * opts.diameter_m * 100.0 * opts.px_per_cm
            self.radius = self.radius_given
        self.polarity = {"auto": 0, "dark": -1, "bright": 1}[opts.polarity]
        self.template = None
        self.template_radius = None
        self.min_contrast = 10.0
        self.history = []  # (k, x, y) of found frames
        self.clean_radii = []
        self.misses = 0
        self.rows = []
        self.pending = []
        self.blob_radius = None

    # -- helpers -------------------------------------------------------------
    def _set_template(self):
        if self.template is None or abs(self.template_radius - self.radius) > 0.3:
            self.template = self._disk_template(self.radius, self.polarity or -1)
            self.template_radius = self.radius

    def _velocity(self):
        if len(self.history) >= 2:
            (k1, x1, y1), (k2, x2, y2) = self.history[-2], self.history[-1]
            dk = k2 - k1
            return (x2 - x1) / dk, (y2 - y1) / dk
        return 0.0, 0.0

    def _record(self, k, flag, x=np.nan, y=np.nan, score=np.nan, contrast=np.nan,
                radius=np.nan):
        self.rows.append((k, x, y, flag in ("ok", "edge", "low_contrast"), flag, score,
                          contrast, radius))

    def _refine(self, frame, x, y, blur):
        from tracking.refine import refine_disk

        return refine_disk(frame, x, y, self.radius, blur=blur,
                           min_contrast=self.min_contrast)

    def _accept(self, k, frame, ref, score):
        R = self.radius
        flag = "ok"
        if ref.in_frame_frac < 0.999:
            flag = "edge"
        elif ref.contrast_frac < 0.5:
            flag = "low_contrast"
        self._record(k, flag, ref.x, ref.y, score, ref.contrast_frac, ref.radius)
        self.history.append((k, ref.x, ref.y))
        self.misses = 0
        settled = self.radius_given is not None or len(self.clean_radii) >= _SETTLE
        if not settled:
            # refined with a provisional radius: keep the frame to redo it once settled
            self.pending.append((len(self.rows) - 1, frame.copy(), ref.x, ref.y, score))
        clear = self.surface is None or ref.y + R < self.surface - 2.0
        if flag == "ok" and ref.contrast_frac > 0.98 and clear:
            self.clean_radii.append(ref.radius)
            if self.radius_given is None and len(self.clean_radii) >= 3:
                self.radius = float(np.median(self.clean_radii[-15:]))
                self._set_template()
            if not settled and len(self.clean_radii) >= _SETTLE:
                self._redo_pending()

    def _redo_pending(self):
        """Refine again, with the settled radius, the frames refined before it was known."""
        for i, frame, x, y, score in self.pending:
            ref = self._refine(frame, x, y, blur=0.0)
            if ref is None:
                continue
            k, _, _, _, flag, _, _, _ = self.rows[i]
            self.rows[i] = (k, ref.x, ref.y, True, flag, score, ref.contrast_frac, ref.radius)
        self.pending = []

    # -- the pass --------------------------------------------------------------
    def start(self, frame):
        from tracking.calibrate import Surface, find_surface

        if self.opts.surface_y_px is None:
            s = find_surface(frame)
            if s.ok:
                # leave out the projectile's columns if it is already in view
                blob = self._blob(frame, s)
                if blob is not None:
                    s2 = find_surface(frame, exclude_x=(blob.x - blob.radius - 3,
                                                        blob.x + blob.radius + 3))
                    s = s2 if s2.ok else s
            self.surface_info = s
            if not s.ok:
                raise InputError(f"bed surface not found in the first frame: {s.reason}.")
            self.surface = s.y_px
        else:
            y = float(self.opts.surface_y_px)
            if not 0 <= y < self.h:
                raise InputError(
                    f"`surface_y_px` is {y:g} but the frame has rows 0-{self.h - 1}; pass the "
                    "image row of the bed's surface."
                )
            top = frame[:max(3, int(0.08 * self.h))]
            bg = float(np.median(top))
            noise = 1.4826 * float(np.median(np.abs(top - bg)))
            self.surface_info = Surface(ok=True, y_px=y, roughness_px=0.0, n_columns=0,
                                        background=bg, noise=noise)
            self.surface = y

    def _blob(self, frame, surface):
        from tracking.detect import find_blob

        # stay clear of the grains that stand proud of the mean surface
        clear = max(4.0, 3.0 * (surface.roughness_px or 0.0))
        return find_blob(frame, background=surface.background,
                         bottom_row=int(surface.y_px - clear), noise=surface.noise)

    def step(self, k, frame):
        if not self.history or self.misses > 12:
            return self._acquire(k, frame)
        R = self.radius
        kl, xl, yl = self.history[-1]
        vx, vy = self._velocity()
        dk = k - kl
        px, py = xl + vx * dk, yl + vy * dk
        if not (-0.5 * R <= px <= self.w - 1 + 0.5 * R and -0.5 * R <= py <= self.h - 1 + 0.5 * R):
            self.misses += 1
            return self._record(k, "out_of_view")
        from tracking.detect import match_disk

        speed = math.hypot(vx, vy)
        search = min(3.0 + 0.5 * speed + 4.0 * self.misses, 2.0 * R)
        cx, cy, score = match_disk(frame, self.template, x=px, y=py, search=search)
        if not np.isfinite(score) or score < self.opts.min_score:
            self.misses += 1
            return self._record(k, "not_found", score=score)
        ref = self._refine(frame, cx, cy, blur=0.5 * speed)
        if ref is None or math.hypot(ref.x - cx, ref.y - cy) > 3.0 or not (
                0.75 * R < ref.radius < 1.25 * R):
            self.misses += 1
            return self._record(k, "not_found", score=score)
        self._accept(k, frame, ref, score)

    def _acquire(self, k, frame):
        from tracking.detect import match_disk

        blob = self._blob(frame, self.surface_info) if self.surface_info.ok else None
        if blob is not None:
            if self.polarity == 0:
                self.polarity = blob.polarity
            if blob.polarity != self.polarity:
                blob = None
        if blob is not None and self.radius_given is not None and self.blob_radius is None:
            self.blob_radius = blob.radius
        if blob is not None:
            if self.radius_given is None and not self.clean_radii:
                self.radius = blob.radius
            self.min_contrast = max(0.2 * blob.contrast, 4.0 * self.surface_info.noise, 5.0)
            self._set_template()
            ref = self._refine(frame, blob.x, blob.y, blur=0.0)
            if ref is not None and 0.75 * self.radius < ref.radius < 1.25 * self.radius:
                return self._accept(k, frame, ref, np.nan)
            return self._record(k, "not_found")
        if self.radius is None:
            return self._record(k, "not_found")
        # the radius is known: search the whole frame with the template
        best = None
        for pol in ([self.polarity] if self.polarity else [-1, 1]):
            saved = self.polarity
            self.polarity = pol
            self.template = None
            self._set_template()
            cx, cy, score = match_disk(frame, self.template)
            if best is None or score > best[2]:
                best = (cx, cy, score, pol)
            self.polarity = saved
        cx, cy, score, pol = best
        self.template = None
        if score < max(0.5, self.opts.min_score):
            self.polarity, self.template = self.polarity, None
            if self.polarity:
                self._set_template()
            self.misses += 1
            return self._record(k, "not_found", score=score)
        self.polarity = pol
        self._set_template()
        if self.min_contrast == 10.0 and self.surface_info.ok:
            self.min_contrast = max(4.0 * self.surface_info.noise, 5.0)
        ref = self._refine(frame, cx, cy, blur=0.0)
        if ref is None or not (0.75 * self.radius < ref.radius < 1.25 * self.radius):
            self.misses += 1
            return self._record(k, "not_found", score=score)
        self._accept(k, frame, ref, score)

    def positions(self):
        return pd.DataFrame(self.rows, columns=["frame", "x_px", "y_px", "found", "flag",
                                                "score", "contrast", "radius_px"])


def _run_pass(source: FrameSource, opts: TrackOptions, *, progress=False, desc=None):
    from tqdm import tqdm

    tracker = _Tracker(opts, source.shape)
    total = source.n_frames_declared
    bar = tqdm(total=total, desc=desc or source.path.name, unit="frame", file=sys.stderr,
               disable=not (progress and sys.stderr.isatty()), leave=False)
    try:
        for k, frame in source:
            if frame.shape != tuple(source.shape):
                raise InputError(
                    f"{source.path.name}: frame {k} is {frame.shape[1]}x{frame.shape[0]} px, "
                    f"the first is {source.shape[1]}x{source.shape[0]}."
                )
            if k == 0:
                tracker.start(frame)
            tracker.step(k, frame)
            bar.update(1)
    finally:
        bar.close()
    if not tracker.rows:
        raise InputError(f"{source.path.name}: no frame could be decoded.")
    return tracker


def _analyse(tracker: _Tracker, source: FrameSource, opts: TrackOptions, name: str,
             warn: list):
    from granimpact.formats import Trajectory
    from tracking.calibrate import scale_from_radii
    from tracking.kinematics import (
        G_STANDARD,
        default_savgol_window,
        fit_free_fall,
        savgol_derivatives,
    )

    pos = tracker.positions()
    surf = tracker.surface_info
    n = len(pos)
    found = pos["found"].to_numpy()
    meta = {
        "source": "tracking",
        "video": str(source.path),
        "fps": float(opts.fps),
        "container_fps": source.container_fps,
        "frames_read": int(n),
        "frames_declared": source.n_frames_declared,
        "truncated": bool(source.truncated),
        "frames_found": int(found.sum()),
        "surface_y_px": float(tracker.surface),
        "surface_given": opts.surface_y_px is not None,
        "surface_roughness_px": float(surf.roughness_px),
        "polarity": {-1: "dark", 1: "bright", 0: "unknown"}[tracker.polarity],
        "options": asdict(opts),
        "pixel_convention": "centre of pixel (row i, column j) at x = j, y = i",
    }
    if not found.any():
        expect = (f"a disk about {2 * tracker.radius_given:.0f} px across "
                  f"(--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g})"
                  if tracker.radius_given else "a round dark or bright disk above the bed")
        raise InputError(
            f"{name}: the projectile was not found in any of the {n} frames; the detector "
            f"looked for {expect}. Check --px-per-cm and --diameter-cm, or that the "
            "projectile is in view."
        )
    if tracker.blob_radius is not None and abs(tracker.blob_radius / tracker.radius_given - 1
                                               ) > 0.15:
        return pos, meta, None, (
            f"--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g} "
            f"means a disk {2 * tracker.radius_given:.1f} px across, but the projectile "
            f"measures about {2 * tracker.blob_radius:.1f} px; correct one of the two options")
    scale = scale_from_radii(tracker.clean_radii, diameter_m=opts.diameter_m,
                             px_per_cm=opts.px_per_cm)
    if opts.px_per_cm is None and not np.isfinite(scale.diameter_px):
        return pos, meta, None, (
            "the projectile was never seen whole above the bed, so its diameter in pixels "
            "(the scale) could not be measured; pass --px-per-cm")
    if tracker.radius_given is not None and np.isfinite(scale.diameter_px):
        ratio = scale.diameter_px / (2 * tracker.radius_given)
        if abs(ratio - 1) > 0.1:
            return pos, meta, None, (
                f"--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g} "
                f"means a disk {2 * tracker.radius_given:.1f} px across, but the projectile "
                f"measures {scale.diameter_px:.1f} px; correct one of the two options")
    radius = scale.diameter_px / 2 if np.isfinite(scale.diameter_px) else tracker.radius
    mpp = scale.m_per_px
    meta.update(m_per_px=mpp, m_per_px_err=scale.m_per_px_err, scale_source=scale.source,
                diameter_px=scale.diameter_px, diameter_px_err=scale.diameter_px_err,
                diameter_frames=scale.n_frames, diameter_m=opts.diameter_m,
                radius_px=radius)
    frames = pos["frame"].to_numpy()
    bottom = pos["y_px"].to_numpy() + radius
    fit_rows = pos["flag"].isin(["ok", "low_contrast"]).to_numpy()
    # statistical error of the mean column top, and the definition's own uncertainty
    # (the half-level crossing of a grain edge: about 0.5 px on rendered footage)
    surf_err = math.hypot(surf.roughness_px / math.sqrt(max(surf.n_columns / 6.0, 1.0)), 0.5
                          ) if surf.n_columns else 0.0
    ff = fit_free_fall(frames[fit_rows], bottom[fit_rows], surface_y_px=tracker.surface,
                       surface_err_px=surf_err, guard_px=max(2.0, 2 * surf.roughness_px))
    if not ff:
        # a projectile that never reaches the bed can only be judged on all its frames
        if "never reaches" in ff.reason:
            ff_all = fit_free_fall(frames[found], bottom[found], surface_y_px=tracker.surface)
            if not ff_all and "never reaches" not in ff_all.reason:
                ff = ff_all
        return pos, meta, None, ff.reason
    fps = float(opts.fps)
    g_fit = ff.g_px_per_frame2 * mpp * fps**2
    g_err = ff.g_px_per_frame2_err * mpp * fps**2
    v0 = ff.v0_px_per_frame * mpp * fps
    v0_fit_err = ff.v0_px_per_frame_err * mpp * fps
    rel_scale = scale.m_per_px_err / mpp if mpp else 0.0
    v0_err = math.hypot(v0_fit_err, v0 * rel_scale)
    if abs(g_fit / G_STANDARD - 1) > 0.05:
        warn.append(
            f"{name}: the free fall gives g = {g_fit:.2f} m/s^2, "
            f"{100 * (g_fit / G_STANDARD - 1):+.0f}% "
            f"from 9.81: the recording rate (--fps {fps:g}) or the scale "
            f"({1 / (100 * mpp):.3f} px/cm) is probably wrong."
        )
    k0 = ff.impact_frame
    t = (frames - k0) / fps
    y_m = np.where(found, (bottom - tracker.surface) * mpp, np.nan)
    window = opts.savgol_window or default_savgol_window(fps)
    v, a = savgol_derivatives(t, y_m, window=window, split_at=0.0)
    data = pd.DataFrame({
        "frame": frames, "t_s": t,
        "x_px": pos["x_px"].to_numpy(), "y_px": pos["y_px"].to_numpy(),
        "y_m": y_m, "v_m_s": v, "a_m_s2": a,
        "found": found, "flag": pos["flag"].to_numpy(), "score": pos["score"].to_numpy(),
        "contrast": pos["contrast"].to_numpy(), "radius_px": pos["radius_px"].to_numpy(),
    })
    meta.update(
        v0_m_s=v0, v0_err_m_s=v0_err, v0_fit_err_m_s=v0_fit_err,
        impact_frame=k0, impact_frame_err=ff.impact_frame_err,
        t_impact={"frame": k0, "frame_err": ff.impact_frame_err,
                  "definition": "the fitted free fall's bottom reaches surface_y_px"},
        g_fit_m_s2=g_fit, g_fit_err_m_s2=g_err,
        free_fall_frames=[int(ff.frames[0]), int(ff.frames[-1])],
        free_fall_rms_px=ff.rms_px,
        savgol_window=int(window), savgol_polyorder=2,
        columns={"found": "projectile located in this frame",
                 "flag": "|".join(FLAGS),
                 "score": "normalised correlation of the coarse match (NaN: found by blob)",
                 "contrast": "fraction of the edge with usable contrast",
                 "radius_px": "radius from the coverage map's area, px"},
    )
    return pos, meta, Trajectory(data=data, meta=meta, name=name), ""


def track_frames(frames, *, fps, diameter_m=DIAMETER_M, px_per_cm=None, surface_y_px=None,
                 polarity="auto", savgol_window=None, name="frames", progress=False):
    """Track the projectile in an array of frames; see :func:`track_video`.

    Parameters
    ----------
    frames : ndarray, shape (n_frames, height, width)
        Grey frames.
    name : str
        Label of the result.

    Returns
    -------
    TrackResult
    """
    source = open_frames(np.asarray(frames))
    return _track(source, name=name, progress=progress, emit=True, fps=fps,
                  diameter_m=diameter_m, px_per_cm=px_per_cm, surface_y_px=surface_y_px,
                  polarity=polarity, savgol_window=savgol_window)


def track_video(path, *, fps=None, diameter_m=DIAMETER_M, px_per_cm=None, surface_y_px=None,
                polarity="auto", savgol_window=None, out=None, overlay=False,
                progress=False):
    """Track the projectile in one video and build its trajectory.

    Parameters
    ----------
    path : str or Path
        A video (AVI, MP4, MOV) or a folder of numbered TIFF/PNG frames.
    fps : float
        The camera's recording rate, frames per second (not the container's
        playback rate). Required.
    diameter_m : float
        Projectile diameter, m (default the paper's 0.0446).
    px_per_cm : float, optional
        Image scale, px/cm; by default measured from the projectile's diameter
        in the free-fall frames.
    surface_y_px : float, optional
        Image row of the initial bed surface, px; by default found in the
        first frame.
    polarity : {"auto", "dark", "bright"}
        Whether the projectile is darker or brighter than its surroundings.
    savgol_window : int, optional
        Savitzky-Golay window for v and a, frames (odd; default about 10 ms).
    out : str or Path, optional
        Folder to write ``<stem>.csv`` and ``<stem>.json`` into (or, when no
        trajectory can be made, ``<stem>.positions.csv`` and
        ``<stem>.failed.json``).
    overlay : bool
        Also write ``<stem>_overlay.avi``, the footage annotated with the
        detected circle, centre, surface line and depth (needs ``out``).
    progress : bool
        Show a progress bar on stderr (when it is a terminal).

    Returns
    -------
    TrackResult
        ``result.trajectory`` has the columns ``frame`` (index), ``t_s`` (s
        since impact), ``x_px``, ``y_px`` (centre, px; pixel (row i, column j)
        has its centre at x = j, y = i), ``y_m`` (depth of the projectile's
        bottom below the initial surface, m, down positive), ``v_m_s``,
        ``a_m_s2`` (Savitzky-Golay, downward) and the quality columns
        ``found``, ``flag`` (one of :data:`FLAGS`), ``score``, ``contrast``,
        ``radius_px``. Frames where the projectile was not found have NaN
        positions. ``result.meta`` is the sidecar: ``fps``, ``m_per_px``,
        ``surface_y_px``, ``impact_frame`` (fractional), ``v0_m_s``,
        ``v0_err_m_s``, ``g_fit_m_s2`` and the options.

    Raises
    ------
    InputError
        Unreadable or empty input, no ``fps``, or a projectile never found.
        A video in which the projectile is found but no trajectory can be made
        (it never reaches the bed, too little free fall, a diameter that
        matches nothing) returns a false result with the reason instead.

    Notes
    -----
    See :mod:`tracking.refine` for the sub-pixel centre,
    :mod:`tracking.calibrate` for the scale and surface and
    :mod:`tracking.kinematics` for the free fall, impact and v0. The
    trajectory follows Pica Ciamarra et al., PRL 92, 194301 (2004): ``y`` is
    the distance between the projectile's bottom and the bed's initial
    height.

    Example
    -------
    >>> r = track_video("sample_data/drop_v238.avi", fps=1000)  # doctest: +SKIP
    >>> r.meta["v0_m_s"]                                         # doctest: +SKIP
    2.38...
    """
    source = open_frames(path)
    check_fps(fps, source)
    result = _track(source, name=Path(path).stem, progress=progress, emit=True, fps=fps,
                    diameter_m=diameter_m, px_per_cm=px_per_cm, surface_y_px=surface_y_px,
                    polarity=polarity, savgol_window=savgol_window)
    if out is not None:
        write_result(result, out)
        if overlay:
            from tracking.overlay import write_overlay

            ov = Path(out) / f"{result.name}_overlay.avi"
            write_overlay(path, result, ov)
            result.files.append(str(ov))
    return result


def _track(source, *, name, progress, emit, **options):
    opts = TrackOptions(**options)
    collected = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackingWarning)
        tracker = _run_pass(source, opts, progress=progress, desc=name)
    collected += [str(w.message) for w in caught if issubclass(w.category, TrackingWarning)]
    pos, meta, traj, reason = _analyse(tracker, source, opts, name, collected)
    meta["warnings"] = list(collected)
    if traj is not None:
        traj.meta["warnings"] = list(collected)
    if emit:
        for msg in collected:
            warnings.warn(msg, TrackingWarning, stacklevel=3)
    return TrackResult(name=name, ok=traj is not None, reason=reason, trajectory=traj,
                       positions=pos, meta=meta, warnings=collected)


def write_result(result: TrackResult, out):
    """Write a result into folder ``out``; returns the paths written.

    A trajectory goes to ``<name>.csv`` and ``<name>.json`` through
    :func:`granimpact.formats.write_trajectory`; a false result to
    ``<name>.positions.csv`` (what was measured) and ``<name>.failed.json``
    (the reason and the parameters).
    """
    from granimpact.formats import atomic_path, write_json, write_trajectory

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if result.ok:
        csv, side = write_trajectory(out / result.name, result.trajectory.data,
                                     result.trajectory.meta)
        files = [str(csv), str(side)]
    else:
        csv = out / f"{result.name}.positions.csv"
        with atomic_path(csv) as tmp:
            result.positions.to_csv(tmp, index=False, float_format="%.10g")
        side = out / f"{result.name}.failed.json"
        write_json(side, {**result.meta, "ok": False, "reason": result.reason,
                          "positions": csv.name})
        files = [str(csv), str(side)]
    result.files.extend(files)
    return files


def _worker(path, out, overlay, options):
    """Track one video in a worker; never raises (errors become false results)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TrackingWarning)
            return track_video(path, out=out, overlay=overlay, **options)
    except InputError as exc:
        return TrackResult(name=Path(path).stem, ok=False, reason=str(exc))


def track_videos(paths, *, fps=None, out, diameter_m=DIAMETER_M, px_per_cm=None,
                 surface_y_px=None, polarity="auto", savgol_window=None, overlay=False,
                 workers=2, progress=True):
    """Track several videos in parallel and write each one's trajectory into ``out``.

    Parameters
    ----------
    paths : sequence of str or Path
        Videos or folders of frames.
    fps, diameter_m, px_per_cm, surface_y_px, polarity, savgol_window, overlay
        As for :func:`track_video` (the same for every video).
    out : str or Path
        Output folder; ``manifest.json`` there lists every file written.
    workers : int
        Processes to use (at most one per video).
    progress : bool
        Progress bar over the videos on stderr (when it is a terminal).

    Returns
    -------
    list of TrackResult
        In the order of ``paths``; a video that could not be tracked gives a
        false result whose ``reason`` is the one-line error.

    Raises
    ------
    InputError
        No paths, no ``fps`` (the message shows the first video's container
        rate), or bad options.
    """
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    from granimpact.formats import write_json

    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("no video given; pass one or more videos or folders of frames.")
    if fps is None:
        check_fps(None, open_frames(paths[0]))
    options = dict(fps=fps, diameter_m=diameter_m, px_per_cm=px_per_cm,
                   surface_y_px=surface_y_px, polarity=polarity, savgol_window=savgol_window)
    TrackOptions(**options)  # validate once, before any work
    stems = [p.stem for p in paths]
    if len(set(stems)) != len(stems):
        dup = sorted({s for s in stems if stems.count(s) > 1})
        raise InputError(
            f"two inputs share the name {dup[0]!r}; their outputs would overwrite each other. "
            "Rename one or track them into different --out folders."
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    n_workers = max(1, min(int(workers), len(paths), os.cpu_count() or 1))
    bar = tqdm(total=len(paths), desc="track", unit="video", file=sys.stderr,
               disable=not (progress and sys.stderr.isatty()))
    results = [None] * len(paths)
    try:
        if n_workers == 1:
            for i, p in enumerate(paths):
                results[i] = _worker(p, out, overlay, options)
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=n_workers) as ex:
                futs = {ex.submit(_worker, p, out, overlay, options): i
                        for i, p in enumerate(paths)}
                from concurrent.futures import as_completed

                for fut in as_completed(futs):
                    results[futs[fut]] = fut.result()
                    bar.update(1)
    finally:
        bar.close()
    manifest = {
        "command": "track",
        "options": {**options, "overlay": overlay},
        "videos": [
            {"input": str(p), "name": r.name, "ok": r.ok, "reason": r.reason,
             "files": [Path(f).name for f in r.files], "warnings": r.warnings}
            for p, r in zip(paths, results, strict=False)
        ],
    }
    write_json(out / "manifest.json", manifest)
    return results
