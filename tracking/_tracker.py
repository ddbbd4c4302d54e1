"""The frame-by-frame pass: find the projectile in each frame, in order.

For each frame: predict the projectile's position from the previous ones,
find it to a pixel or so by its learned appearance in a window around the
prediction (:class:`tracking.detect.Appearance`), then refine its centre to a
fraction of a pixel with trackpy on a coverage map
(:func:`tracking.refine.refine_disk`). Until the appearance is learned (the
first frame with the disk fully in view), the projectile is found in the
region above the bed by :func:`tracking.detect.find_blob`, or where a person
pointed (``start_xy``). Once every frame is done, the few frames before the
first detection, where a disk entering through the frame's edge shows only in
part, are placed back along the path (``_Tracker._look_back``).

Everything here works in the region of interest's pixels; the positions it
returns are in the frame's.
"""

from __future__ import annotations

import copy
import functools
import math
import sys
from dataclasses import replace

import numpy as np
import pandas as pd
from tqdm import tqdm

from granimpact.errors import InputError
from tracking.calibrate import _GUARD_MARGIN_PX, _TOP_CLIPPED, find_surface, given_surface
from tracking.detect import Appearance, find_blob, radius_at
from tracking.frames import FrameSource
from tracking.options import TrackOptions
from tracking.refine import band_blur, edge_blur, refine_disk

_SETTLE = 5  # clean frames after which the measured radius is trusted
_FOUND = ("ok", "edge", "low_contrast")
# share of the edge with contrast in a frame whose radius measures the scale: a painted
# stripe that reaches the edge takes 2 of the 48 directions in every frame; the directions
# without a measure hold the radius the refinement was given, so the measured radius
# moves to the disk's own as the frames follow one another
_CLEAN_CONTRAST = 0.9
_CLIP_FRAMES = 30  # clean frames whose clipped levels beside the edge are all measured
# share of the edge with contrast in a frame of the free fall the blur is measured from
_BLUR_CONTRAST = 0.5
_MEASURED_X = 0.05  # share of a whole edge's hold on the column below which it is the path's
# the same for a disk the frame's edge cuts: its columns held by 5-9% of an edge, among grains
# of its grey, came out 0.6-1.2 px off where the whole disk's were within 0.05 px
_MEASURED_X_CUT = 0.1
_MIN_HOLD_Y = 0.01  # and on the row, below which a frame placed without a match is not kept
# a cut disk with under a quarter of its edge with contrast is placed only while followed (at
# most _REFIND frames missed before it), where the measured directions hold its row by at least
# _MIN_HOLD_CUT of a whole edge and, refined again from _ROW_PROBE px above and below, it comes
# back to within _ROW_TOL px of it
_MIN_HOLD_CUT, _ROW_PROBE, _ROW_TOL, _REFIND = 0.03, 1.0, 0.25, 2
# measured columns a line is fitted through, for a column not measured: few, because in the
# bed the grains push the projectile aside along a curve, and a longer line reaches back
# toward the free fall; a column held by under _MIN_PATH_WEIGHT of the hold it needs to
# stand alone is not one of them
_PATH_FRAMES, _MIN_PATH_WEIGHT = 10, 0.1
_LOOK_BACK = 4  # frames before the first detection kept, to place the projectile in
# a column held by less than _HOLD_X of a whole edge is fitted with its neighbours' (within
# _NEIGHBOURS frames), each weighted by its hold, where they hold it at least _HOLD_SUM
_HOLD_X, _NEIGHBOURS, _HOLD_SUM = 0.3, 7, 1.5
_FIT_TOL = 0.05  # px: the hold-weighted RMS of the neighbours about their parabola, at most
# in the bed the prediction is the parabola fitted to the found frames there of the last
# _BED_FIT_S seconds (at most _BED_FIT frames, where that is 4 or more), carried on past the
# last of them for at most _COAST frames
_BED_FIT_S, _BED_FIT, _COAST = 0.002, 8, 3
# the share of a frame's interval the shutter is open is measured from the motion blur of
# the last _BLUR_FRAMES clean frames of the free fall moving at least _BLUR_SPEED px a frame
_BLUR_FRAMES, _BLUR_SPEED = 12, 0.5


def check_hints(opts: TrackOptions, shape):
    """The region of interest ``(x0, y0, x1, y1)``; InputError if a hint misses the frame."""
    H, W = shape
    x0, y0, x1, y1 = opts.roi or (0, 0, W, H)
    if x1 > W or y1 > H:
        raise InputError(
            f"--roi {x0},{y0},{x1},{y1} reaches outside the frame, which is {W}x{H} px; "
            f"pass a region within 0,0,{W},{H}.")
    if min(x1 - x0, y1 - y0) < 16:
        raise InputError(f"--roi {x0},{y0},{x1},{y1} is only {x1 - x0}x{y1 - y0} px; pass a "
                         "region that holds the projectile's whole path and the bed's top.")
    if opts.start_xy is not None:
        sx, sy = opts.start_xy
        if not (0 <= sx <= W - 1 and 0 <= sy <= H - 1):
            raise InputError(
                f"--start-xy {sx:g},{sy:g} is outside the frame, which is {W}x{H} px "
                f"(x 0-{W - 1}, y 0-{H - 1}); pass the projectile's centre in frame "
                f"{opts.start_frame or 0} in pixels.")
        if not (x0 <= sx < x1 and y0 <= sy < y1):
            raise InputError(
                f"--start-xy {sx:g},{sy:g} is outside --roi {x0},{y0},{x1},{y1}; widen the "
                "region or correct the point.")
    return x0, y0, x1, y1


class _Tracker:
    """Per-frame state of the tracking pass."""

    def __init__(self, opts: TrackOptions, shape, fps):
        self.opts = opts
        # frames of the bed's prediction fit: a few milliseconds, well inside the tens of
        # milliseconds over which the grains slow the projectile
        self.bed_fit = min(_BED_FIT, int(fps * _BED_FIT_S))
        x0, y0, x1, y1 = check_hints(opts, shape)
        self.ox, self.oy = x0, y0
        self.h, self.w = y1 - y0, x1 - x0
        self.start_frame = opts.start_frame or 0
        self.start_xy = None
        if opts.start_xy is not None:
            self.start_xy = (opts.start_xy[0] - x0, opts.start_xy[1] - y0)
        self.surface = None
        self.radius = None
        self.radius_given = None
        if opts.px_per_cm is not None:
            self.radius_given = 0.5 * opts.diameter_m * 100.0 * opts.px_per_cm
            self.radius = self.radius_given
        self.sign = {"auto": 0, "dark": -1, "bright": 1}[opts.polarity]
        self.appearance = None
        # the appearance as first learned (at each radius), for the look back: the frames
        # before the first detection are matched against the view nearest them, not the
        # one learned at the end of the pass, under other light (vignetting, a gradient)
        self.first_look = None
        self.contrast = None
        self.min_contrast = 5.0
        self.history = []  # (k, x, y) of found frames
        self.columns = []  # (k, y, x, weight) of found frames whose column was measured
        self.column_from_path = []  # frames whose column is the path's, not measured
        self.hold_x = {}  # frame -> share of a whole edge's hold on its column
        self.column_fitted = []  # frames whose column is fitted with its neighbours'
        self.clean_radii = []
        # share of the samples beside the edge at the sensor's full scale or zero, per clean
        # frame (clipped levels make the edge's area, the diameter, read wrong)
        self.clipped = []
        # share of the frame interval the shutter is open (a whole frame until the free
        # fall measures it): the blur is exposure * speed (self._blur)
        self.exposure = 1.0
        self.blur_seen = []  # (speed px/frame, blur length squared px^2) of free-fall frames
        self.misses = 0
        self.rows = []
        self.pending = []
        self.blob_radius = None
        self._ref = None
        self._ref_ok = None
        self.start_failed = None
        self.seen_sign = 0
        self.unseen = []  # (k, frame) of the last frames before the first detection

    # -- helpers -------------------------------------------------------------
    def _gain(self, frame):
        """The frame's illumination relative to the first frame's (flicker)."""
        s = frame[::8, ::8][self._ref_ok]
        if s.size < 16:
            return 1.0
        return float(np.median(s / self._ref[self._ref_ok]))

    def _predict(self, k):
        """Predicted centre at frame k, and the speed, px/frame.

        In the free fall, and in the bed's first frames, the parabola through the last
        three found frames (exact for a free fall, quick to follow the impact's change of
        acceleration). In the bed, at 2000 frames/s or more, the parabola fitted by least
        squares to the last frames found there, as many as span 2 ms (4 to 8): there the
        centre scatters by up to a few tenths of a pixel, and the three-frame parabola,
        extrapolated, takes that scatter about four times over (a disk at rest hugged by
        grains was predicted 3 px away, refined where only the prediction held it, and
        lost); a longer fit lags behind the grains' changing drag where a frame is long
        (at 500 frames/s 8 frames span 16 ms of a penetration that lasts tens). Past the last
        found frame the motion is carried on for at most ``_COAST`` frames in the bed
        (the grains slow it; a disk lost there is searched for where it was lost, not
        where its last speed would take it), linearly elsewhere.
        """
        kl, xl, yl = self.history[-1]
        R = self.radius
        s = self.surface
        in_bed = yl + R > s.row_at(xl)
        dt = min(k - kl, _COAST) if in_bed else k - kl
        n = self.bed_fit
        if in_bed and n >= 4 and len(self.history) >= n and kl - self.history[-n][0] <= 2 * n:
            t, x, y = np.array(self.history[-n:], dtype=np.float64).T
            if np.all(y + R > s.row_at(x)):
                # the least-squares parabolas' value and slope, as weights on the positions
                wp, wv = _fit_weights(tuple((t - kl).astype(int)), dt)
                return float(wp @ x), float(wp @ y), math.hypot(wv @ x, wv @ y)
        if len(self.history) >= 3:
            (k0, x0, y0), (k1, x1, y1) = self.history[-3], self.history[-2]
            if kl - k0 <= 4 and dt <= 3:
                # constant acceleration through the last three found frames
                (px, vx), (py, vy) = (_parabola(k0 - kl, k1 - kl, a, b, c, dt)
                                      for a, b, c in ((x0, x1, xl), (y0, y1, yl)))
                return px, py, math.hypot(vx, vy)
        if len(self.history) >= 2:
            k1, x1, y1 = self.history[-2]
            dk = kl - k1
            vx, vy = (xl - x1) / dk, (yl - y1) / dk
        else:
            vx = vy = 0.0
        return xl + vx * dt, yl + vy * dt, math.hypot(vx, vy)

    def _record(self, k, flag, x=np.nan, y=np.nan, score=np.nan, contrast=np.nan,
                radius=np.nan):
        self.rows.append((k, x + self.ox, y + self.oy, flag in _FOUND, flag, score, contrast,
                          radius))

    def _refine(self, frame, x, y, blur):
        # the edge is held to the circle of the radius once that is measured (3 clean frames)
        return refine_disk(frame, x, y, self.radius, blur=blur, min_contrast=self.min_contrast,
                           known_radius=len(self.clean_radii) >= 3, noise=self.surface.noise)

    def _blur(self, speed):
        """How far the edge band is widened each way for a disk moving ``speed`` px a frame.

        The blur's length is ``exposure * speed`` (:func:`tracking.refine.band_blur`). A
        band wider than the edge takes in more of what surrounds the disk: among grains,
        more levels that are not the edge's two.
        """
        return band_blur(self.exposure * speed)

    def _radius_ok(self, ref):
        return ref is not None and 0.75 * self.radius < ref.radius < 1.25 * self.radius

    def _accept(self, k, frame, ref, score, gain, blur=0.0):
        R = self.radius
        flag = "ok"
        column = ref.x  # as measured, before any carried along the path
        if ref.in_frame_frac < 0.999:
            if self._cut_unplaced(frame, ref, blur):
                self.misses += 1
                return self._record(k, "out_of_view" if ref.in_frame_frac < 0.4
                                    else "edge_lost", score=score)
            flag = "edge"
            if ref.measured_x < _MEASURED_X_CUT:
                # the part in view holds the row but hardly the column: the column is the
                # path's, carried on from the frames that measured it
                ref = replace(ref, x=self._path_column(ref.x, ref.y))
                self.column_from_path.append(k)
        elif ref.contrast_frac < 0.5:
            flag = "low_contrast"
        self._record(k, flag, ref.x, ref.y, score, ref.contrast_frac, ref.radius)
        self.hold_x[k] = ref.measured_x
        self.history.append((k, ref.x, ref.y))
        # each measured column weighs its hold relative to the hold it needs to stand alone
        weight = min(ref.measured_x / (_MEASURED_X if flag != "edge" else _MEASURED_X_CUT), 1.0)
        if weight >= _MIN_PATH_WEIGHT:
            self.columns.append((k, ref.y, column, weight))
        self.misses = 0
        settled = self.radius_given is not None or len(self.clean_radii) >= _SETTLE
        if not settled:
            # refined with a provisional radius: keep the frame to redo it once settled
            self.pending.append((len(self.rows) - 1, frame.copy(), ref.x, ref.y, score))
        clear = ref.y + R < self.surface.row_at(ref.x) - self.surface.guard_at(ref.x, R)
        if flag == "ok" and clear and ref.contrast_frac > _BLUR_CONTRAST:
            # also where under 90% of the edge has contrast: until the blur is measured the
            # band is as wide as a whole frame's motion, and compression's ringing and noise
            # beside the edge set more of such a band's directions aside (a drop at 6 px a
            # frame, JPEG at quality 58: 60-70% of its edge, 92-96% with the band the
            # measured blur gives), so that no frame was clean enough to measure it from
            self._measure_blur(k, frame, ref)
        if flag == "ok" and ref.contrast_frac > _CLEAN_CONTRAST and clear:
            self.clean_radii.append(ref.radius)
            if len(self.clean_radii) <= _CLIP_FRAMES or len(self.clean_radii) % 10 == 0:
                # (0.2 ms a frame: the first frames, then every tenth, are enough for a median)
                self.clipped.append(clipped_share(frame, ref.x, ref.y, ref.radius))
            if len(self.clean_radii) >= 3:
                # the radius the refinement holds the edge to: the image's own, also where
                # the scale is given (a given scale is good to a percent, the image's
                # radius to a hundredth of a pixel)
                self.radius = float(np.median(self.clean_radii[-15:]))
            if not settled and len(self.clean_radii) >= _SETTLE:
                self._redo_pending()
        if self.appearance is None or abs(self.appearance.radius - self.radius) > 0.5:
            if flag != "edge" and ref.contrast_frac > 0.9:
                self._new_appearance(frame, ref, gain)
        else:
            # follow slow changes (illumination across the frame, blur, a turning mark),
            # also in a disk the frame's edge cuts (its part in view): leaving the view
            # through a vignetted corner it darkens by more than the match allows
            self.appearance.learn(frame, ref.x, ref.y, gain=gain)

    def _measure_blur(self, k, frame, ref):
        """Measure the motion blur of a frame of the free fall: the exposure.

        Frames with the disk whole in view, clear of the bed, half its edge or more with a
        measure (``_BLUR_CONTRAST``), moving at least ``_BLUR_SPEED`` px a frame.

        The blur's length along the velocity (:func:`tracking.refine.edge_blur`), over the
        speed, is the share of the frame interval the shutter is open; fitted by least
        squares, as ``L^2 = e^2 v^2``, to the last ``_BLUR_FRAMES`` frames (weighted by
        their speed: a slow frame's blur is too short to measure, and matters little).
        """
        if len(self.history) < 2:
            return
        kp, xp, yp = self.history[-2]
        if not 0 < k - kp <= 2:
            return
        vx, vy = (ref.x - xp) / (k - kp), (ref.y - yp) / (k - kp)
        speed = math.hypot(vx, vy)
        s = self.surface
        if (speed < _BLUR_SPEED or ref.y + self.radius + 5.0 + 0.5 * speed
                >= s.row_at(ref.x) - max(2.0, 2.0 * s.roughness_px)):
            return
        # the frame's own area radius: good to hundredths of a pixel whatever the radius
        # the band was drawn with, and before that radius is settled
        l2 = edge_blur(frame, ref.x, ref.y, ref.radius, vx, vy)
        if l2 is None:
            return
        self.blur_seen = self.blur_seen[-(_BLUR_FRAMES - 1):] + [(speed, l2)]
        v, l2 = np.array(self.blur_seen).T
        e2 = float(np.sum(l2 * v * v) / np.sum(v**4))
        self.exposure = float(np.clip(math.sqrt(max(e2, 0.0)), 0.0, 1.0))

    def _path_column(self, x, y):
        """The projectile's column at row y on the line through the last measured columns
        against their rows (the path, locally: a line in space in the free fall, whatever
        its speed, a curve in the bed), or x.

        Each column weighs the share of a whole edge's hold on it relative to the share
        that lets it stand alone (``_MEASURED_X``, on a cut disk ``_MEASURED_X_CUT``; at
        most 1), and the line goes through as many of the last as weigh ``_PATH_FRAMES``
        (at most three times as many). A cut disk's columns held by 2-8% of an edge
        scatter by 0.1-0.3 px, each too weak to stand alone; left out, the line through
        the last columns that could carried on from tens of frames before and drifted
        0.4 px from a disk the grains pushed aside along a curve (held-out seed 27243).
        Where the rows span under 2 px (the disk at rest), the weighted median.
        """
        if len(self.columns) < 3:
            return x
        cols = np.array(self.columns[-3 * _PATH_FRAMES:], dtype=float)
        n = int(np.searchsorted(np.cumsum(cols[::-1, 3]), _PATH_FRAMES)) + 1
        _, ys, xs, ws = cols[-max(n, 3):].T
        if np.ptp(ys) < 2.0:
            order = np.argsort(xs)
            half = np.searchsorted(np.cumsum(ws[order]), 0.5 * ws.sum())
            return float(xs[order][min(half, len(xs) - 1)])
        slope, icpt = np.polyfit(ys - ys[-1], xs, 1, w=np.sqrt(ws))
        return float(icpt + slope * (y - ys[-1]))

    def _settle_late(self):
        """At the end of the pass, redo the frames still refined with a provisional radius.

        Where fewer than ``_SETTLE`` frames of the whole recording were clean, the radius
        never settled and the frames were kept as first refined, with the size the
        detection guessed (held-out seed 16166: 2.4% large, and the rows of the disk
        entering the view 2 px off): they are refined again with the median area radius
        of the clean frames or, without any, of the frames where the disk was whole in
        view.
        """
        if not self.pending or self.radius_given is not None:
            return
        radii = self.clean_radii or [r[7] for r in self.rows if r[4] == "ok" and r[3]]
        if radii:
            self.radius = float(np.median(radii))
            self._redo_pending()

    def _redo_pending(self):
        """Refine again, with the settled radius, the frames refined before it was known.

        A frame whose disk, as first measured, was not of the settled size (more than 25%
        off: a part of the projectile, or another disk, taken for it while its size was a
        guess; a disk with a stripe of the backdrop's grey entering the view showed its
        larger half as a disk of half its radius), or that does not hold a disk of that
        size (too little of a cut disk's edge), is taken out of the path; those before the
        first frame kept are looked back on, as frames before the first detection are
        (:meth:`_look_back`).
        """
        dropped = []
        at = {h[0]: h[1:] for h in self.history}
        for i, frame, x, y, score in self.pending:
            k, _, _, _, flag, _, _, r_first = self.rows[i]
            blur = self._blur(_speed_near(at, k))
            ref = self._refine(frame, x, y, blur=blur)
            if ref is None:
                continue
            if (abs(r_first / self.radius - 1.0) > 0.25 or not self._radius_ok(ref)
                    or (ref.in_frame_frac < 0.999 and self._cut_unplaced(frame, ref, blur))):
                self.rows[i] = (k, np.nan, np.nan, False, "not_found", score, np.nan, np.nan)
                dropped.append((k, frame))
                continue
            self.rows[i] = (k, ref.x + self.ox, ref.y + self.oy, True, flag, score,
                            ref.contrast_frac, ref.radius)
        self.pending = []
        if dropped:
            gone = {k for k, _ in dropped}
            self.history = [h for h in self.history if h[0] not in gone]
            self.columns = [c for c in self.columns if c[0] not in gone]
            self.column_from_path = [k for k in self.column_from_path if k not in gone]
            for k in gone:
                self.hold_x.pop(k, None)
            first = self.history[0][0] if self.history else len(self.rows)
            self.unseen = sorted([*self.unseen, *((k, f) for k, f in dropped if k < first)],
                                 key=lambda kf: kf[0])[-_LOOK_BACK:]

    # -- the pass --------------------------------------------------------------
    def start(self, frame):
        """Set up on the first frame (of the region): the surface and the illumination."""
        self._ref = frame[::8, ::8].copy()
        self._ref_ok = self._ref > 5.0
        if self.opts.surface_y_px is None:
            # the search is moved up over a coarse bed's highest grains only once a
            # projectile in view is set aside: hanging just above such a bed, its own
            # columns' bottom would count as grains at the search's first row, and moved
            # up for them the search takes it for the bed's top
            s = find_surface(frame, move_up=False)
            if s.ok:
                # leave out the projectile's columns if it is already in view
                blob = self._first_blob(frame, s)
                if blob is not None:
                    s2 = find_surface(frame, exclude_x=(blob.x - blob.radius - 3,
                                                        blob.x + blob.radius + 3),
                                      below_y=blob.y + blob.radius + 4)
                    s = s2 if s2.ok else s
                elif s.top_clipped > _TOP_CLIPPED:
                    s2 = find_surface(frame)
                    s = s2 if s2.ok else s
            if not s.ok:
                roi = f" inside --roi {','.join(map(str, self.opts.roi))}" if self.opts.roi else ""
                raise InputError(f"bed surface not found in the first frame{roi}: {s.reason}.")
            self.surface = s
        else:
            y = float(self.opts.surface_y_px) - self.oy
            if not 0 <= y < self.h:
                raise InputError(
                    f"`surface_y_px` is {self.opts.surface_y_px:g} but the frame"
                    f"{' region' if self.opts.roi else ''} has rows {self.oy}-"
                    f"{self.oy + self.h - 1}; pass the image row of the bed's surface.")
            self.surface = given_surface(frame, y)
        self.min_contrast = max(4.0 * self.surface.noise, 5.0)

    def step(self, k, frame):
        if k < self.start_frame:
            return self._record(k, "before_start")
        if k == self.start_frame and self.start_xy is not None:
            return self._start_at(k, frame)
        if self.appearance is None:
            if self.start_xy is not None and not self.history:
                return self._record(k, "not_found")
            self._acquire(k, frame)
        else:
            self._follow(k, frame)

    def _start_at(self, k, frame):
        """Start where a person pointed: measure the radius there if it is not known."""
        x, y = self.start_xy
        if self.radius is None:
            r = radius_at(frame, x, y, r_max=0.3 * min(self.h, self.w))
            if not np.isfinite(r) or r < 3:
                self.start_failed = "no disk edge around the point"
                return self._record(k, "not_found")
            self.radius = r
        if self.contrast is None:
            self.contrast = _edge_contrast(frame, x, y, self.radius)
            self.min_contrast = max(0.2 * self.contrast, self.min_contrast)
        ref = self._refine(frame, x, y, blur=0.0)
        if ref is not None and self.radius_given is None and abs(ref.radius - self.radius) > 1:
            self.radius = ref.radius
            ref = self._refine(frame, ref.x, ref.y, blur=0.0)
        if not self._radius_ok(ref) or math.hypot(ref.x - x, ref.y - y) > 0.5 * self.radius:
            self.start_failed = ("no disk of radius about "
                                 f"{self.radius:.1f} px is centred there")
            return self._record(k, "not_found")
        self._accept(k, frame, ref, np.nan, self._gain(frame))
        if not self.history:
            self.start_failed = "the disk there is mostly out of view"
        elif self.appearance is None:
            self._new_appearance(frame, ref, self._gain(frame))

    def _new_appearance(self, frame, ref, gain):
        self.appearance = Appearance(frame, ref.x, ref.y, self.radius,
                                     contrast=self.contrast, gain=gain)
        if self.first_look is None or abs(self.first_look.radius - self.radius) > 0.5:
            self.first_look = copy.deepcopy(self.appearance)

    def _clear_of_bed(self, s, n_rough=3.0):
        """Per column, the row above which a first detection is searched: the surface
        line (tilted as found) less three times its roughness, at least 4 px. Column by
        column, so that on a turned camera a slow drop hanging just above the bed's low
        side is searched for where it is."""
        clear = max(4.0, n_rough * s.roughness_px)
        return s.row_at(np.arange(self.w, dtype=np.float64)) - clear

    def _first_blob(self, frame, s, *, tops=False, **kw):
        """A first detection above the bed (:func:`find_blob` above :meth:`_clear_of_bed`);
        on a ragged bed, where none is found there, above twice the roughness
        (:attr:`Surface.guard_px`, the most the free fall's clearance takes): a slow
        drop hanging just above a bed of coarse grains (roughness 11 px) lies within
        three roughnesses of its surface (agg_footage seed 137: 32 px above the line, the
        clearance 33 px). A grain standing that high is joined to the bed below it, and
        passed over.

        With ``tops`` (a disk followed so far only cut by the frame's edge), where
        neither finds one, above the grains' own tops less :data:`_GUARD_MARGIN_PX`,
        column by column: a disk 117 px across entering a frame 256 rows tall over a
        bed 12 px rough is whole in view only within twice the roughness of the line
        (agg_footage seed 1195), and the grains under it lie lower than that
        (:meth:`Surface.guard_at`)."""
        blob = find_blob(frame, bottom_row=self._clear_of_bed(s), polarity=self.sign, **kw)
        if blob is None and s.roughness_px > 2.0:
            low = self._clear_of_bed(s, 2.0)
            blob = find_blob(frame, bottom_row=low, polarity=self.sign, **kw)
            if blob is None and tops and s.tops_x is not None:
                rows = np.full(self.w, np.nan)
                rows[s.tops_x.astype(np.intp)] = s.tops_y - _GUARD_MARGIN_PX
                blob = find_blob(frame, bottom_row=np.fmax(low, rows), polarity=self.sign,
                                 **kw)
        return blob

    def _acquire(self, k, frame):
        s = self.surface
        max_r = 1.25 * self.radius_given if self.radius_given else 0.3 * self.w
        # followed so far only cut by the frame's edge: it may come whole only near the bed
        blob = self._first_blob(frame, s, tops=bool(self.history), max_radius=max_r)
        if blob is None:
            if not self.history:
                # kept to look back once the projectile is found: a disk entering through
                # the frame's edge is in view before it is whole enough to detect
                self.unseen = [*self.unseen[-(_LOOK_BACK - 1):], (k, frame.copy())]
            return self._record(k, "not_found")
        self.seen_sign = blob.polarity
        if self.radius_given is not None and self.blob_radius is None:
            self.blob_radius = blob.radius
        if self.radius_given is None and not self.clean_radii:
            self.radius = blob.radius
        if self.contrast is None or not self.clean_radii:
            self.contrast = blob.contrast
            self.min_contrast = max(0.2 * blob.contrast, 4.0 * s.noise, 5.0)
        # the motion blur from the frames found before (none for the first): a disk entering
        # through the frame's top shows only its lower edge, and refined as if sharp that
        # edge's blur moved it up (a disk at 12.6 px a frame, its shutter open 74% of the
        # frame, placed 1.5-2.4 px high in five frames, on footage drawn by matplotlib's Agg)
        blur = 0.0
        if len(self.history) >= 2:
            (k1, x1, y1), (k2, x2, y2) = self.history[-2:]
            blur = self._blur(math.hypot(x2 - x1, y2 - y1) / max(k2 - k1, 1))
        ref = self._refine(frame, blob.x, blob.y, blur=blur)
        if not self._radius_ok(ref):
            return self._record(k, "not_found")
        self._accept(k, frame, ref, np.nan, self._gain(frame), blur)

    def _look_back(self):
        """Place the projectile in the frames just before the first three found in a row.

        Once the pass is done (the radius settled, those three refined with it): predicted
        back along the parabola through them, and refined there; placed as a frame of the
        pass would be (as a cut disk where the frame's edge cuts it), going back until a
        frame does not hold it.
        """
        if len(self.history) < 3 or self.appearance is None:
            return
        # the three first found as they stand now: refined again with the settled radius
        k0 = self.history[0][0]
        first = [self.rows[k] for k in range(k0, k0 + 3) if k < len(self.rows)]
        if len(first) < 3 or not all(r[3] and r[0] == k0 + i for i, r in enumerate(first)):
            return
        (k0, x0, y0), (k1, x1, y1), (k2, x2, y2) = (
            (r[0], r[1] - self.ox, r[2] - self.oy) for r in first)
        # matched against the view learned nearest these frames (the one the pass ends
        # with, under the light of the frame's other end, scored 0.48 a disk entering a
        # vignetted frame's top that the first view scores 0.89: held-out seed 29015)
        look = self.first_look if self.first_look is not None and abs(
            self.first_look.radius - self.radius) <= 0.5 else self.appearance
        for k, frame in reversed(self.unseen):
            if k != self.history[0][0] - 1 or self.rows[k][0] != k:
                break
            dt = k - k2
            (px, vx), (py, vy) = (_parabola(k0 - k2, k1 - k2, a, b, c, dt)
                                  for a, b, c in ((x0, x1, x2), (y0, y1, y2)))
            blur = self._blur(math.hypot(vx, vy))
            ref = self._refine(frame, px, py, blur=blur)
            if (not self._radius_ok(ref) or math.hypot(ref.x - px, ref.y - py) > 3.0
                    or (ref.in_frame_frac < 0.999 and self._cut_unplaced(frame, ref, blur))):
                break
            score = look.quality_at(frame, ref.x, ref.y, gain=self._gain(frame))
            if not score >= self.opts.min_score:
                break
            flag = "edge" if ref.in_frame_frac < 0.999 else "ok"
            if ref.measured_x < (_MEASURED_X if flag == "ok" else _MEASURED_X_CUT):
                ref = replace(ref, x=px)
                self.column_from_path.append(k)
            self.rows[k] = (k, ref.x + self.ox, ref.y + self.oy, True, flag, score,
                            ref.contrast_frac, ref.radius)
            self.hold_x[k] = ref.measured_x
            self.history.insert(0, (k, ref.x, ref.y))
        self.unseen = []

    def _fit_columns(self):
        """Columns the frame's own edge hardly holds, fitted with their neighbours'.

        Deep in the bed, where little of the edge has contrast (among grains of the
        projectile's grey, or with the backdrop's in the gaps beside it), a frame's
        column rests on a few directions and takes their errors whole (up to a pixel,
        jumping from frame to frame) while its row is still held. Each frame whose
        column is held by under ``_HOLD_X`` of a whole edge gets the value at its frame
        of a parabola in time fitted to the columns of the found frames within
        ``_NEIGHBOURS`` frames (itself included) on its side of the impact and within a
        radius of its row, each weighted by its hold (the inverse
        of its variance, as the share of the edge that measures it), where they hold it
        at least ``_HOLD_SUM`` whole edges together and scatter about that parabola by
        at most ``_FIT_TOL`` (hold-weighted RMS); else it is left as it is. The guard
        matters: where the better-held columns misread grains as edge, they are off by
        up to a pixel while the weakly held ones are right, and the hold is then no
        measure of the error. Rows are never changed: the depth is the measurement.
        """
        ks = np.array(sorted(self.hold_x), dtype=int)
        if len(ks) < 5:
            return
        R = self.radius
        w = np.clip(np.array([self.hold_x[k] for k in ks]), 0.0, 1.0)
        x = np.array([self.rows[k][1] for k in ks])
        y = np.array([self.rows[k][2] for k in ks])
        # the grains push the projectile aside from the impact on: no parabola spans it
        s = self.surface
        in_bed = y - self.oy + R >= s.row_at(x - self.ox) - max(2.0, 2.0 * s.roughness_px)
        fitted = {}
        for i in np.flatnonzero(w < _HOLD_X):
            # neighbours in time, on the same side of the impact, within a radius of depth
            # (a fast projectile's column moves with its depth: few neighbours then)
            near = ((np.abs(ks - ks[i]) <= _NEIGHBOURS) & (in_bed == in_bed[i])
                    & (np.abs(y - y[i]) <= R))
            if w[near].sum() < _HOLD_SUM or near.sum() < 5:
                continue
            t = (ks[near] - ks[i]).astype(float)
            # the weighted parabola's value at t = 0
            a = np.vstack([np.ones_like(t), t, t * t]).T * np.sqrt(w[near])[:, None]
            coef, *_ = np.linalg.lstsq(a, x[near] * np.sqrt(w[near]), rcond=None)
            # the neighbours must agree with the parabola: where the better-held columns
            # scatter about it, the hold is no measure of their error
            resid = x[near] - (coef[0] + coef[1] * t + coef[2] * t * t)
            spread = np.sqrt(np.sum(w[near] * resid**2) / w[near].sum())
            if np.isfinite(coef[0]) and spread <= _FIT_TOL:
                fitted[ks[i]] = float(coef[0])
        for k, xf in fitted.items():
            r = self.rows[k]
            self.rows[k] = (r[0], xf, *r[2:])
            self.column_fitted.append(int(k))

    def _follow(self, k, frame):
        R = self.radius
        px, py, speed = self._predict(k)
        if not (-0.5 * R <= px <= self.w - 1 + 0.5 * R and -0.5 * R <= py <= self.h - 1 + 0.5 * R):
            self.misses += 1
            return self._record(k, "out_of_view")
        search = min(3.0 + 0.5 * speed + 4.0 * self.misses, 3.0 * R)
        gain = self._gain(frame)
        if self.appearance.fits(frame.shape, px, py, search):
            cx, cy, score = self.appearance.find(frame, px, py, search, gain=gain)
            if not score >= self.opts.min_score:
                return self._missed(k, px, py, score)
        else:
            # the disk reaches the frame's edge: the prediction is the coarse position
            cx, cy, score = px, py, np.nan
        blur = self._blur(speed)
        ref = self._refine(frame, cx, cy, blur=blur)
        if not self._radius_ok(ref) or math.hypot(ref.x - cx, ref.y - cy) > 3.0:
            return self._missed(k, px, py, score)
        if not np.isfinite(score) and ref.measured_y < _MIN_HOLD_Y:
            # started from the prediction, and its row held by under 1% of a whole edge: the
            # row is the prediction's, not a depth measured (started from the template's
            # match, it is the match's, which can hold it to a few hundredths of a pixel)
            return self._missed(k, px, py, score)
        if not np.isfinite(score):
            # placed without a match: it must still look like the projectile where in view
            score = self.appearance.quality_at(frame, ref.x, ref.y, gain=gain)
            if not score >= self.opts.min_score:
                return self._missed(k, px, py, score)
        self._accept(k, frame, ref, score, gain, blur)

    def _cut_unplaced(self, frame, ref, blur):
        """Whether a disk cut by the frame's edge shows too little to place.

        Under 40% of its edge in view; or under a quarter of its edge with contrast and
        its row, its depth, not held by the image: found again after more than
        ``_REFIND`` frames missed, held by the measured directions by under
        ``_MIN_HOLD_CUT`` of a whole edge's hold, or not come back to within ``_ROW_TOL``
        px of it when refined again from ``_ROW_PROBE`` px above and below. The hold is a
        share, not an error: leaving the frame's bottom among grains of its grey, the top
        of a disk's edge against the open crater held its row to a few hundredths of a
        pixel with a tenth of a whole edge's hold, while a disk searched for after the
        grains had closed over it, where it was lost, was placed 4-12 px above itself with
        up to a quarter (the grains' edges make circles there, most of which the
        refinement does not come back to from a pixel away, and a search after a gap
        starts where the disk was, not where it is). Where it is placed, its column
        follows the path where the part in view hardly holds it.
        """
        if ref.in_frame_frac < 0.4:
            return True
        if ref.contrast_frac >= 0.25:
            return False
        if self.misses > _REFIND or ref.measured_y < _MIN_HOLD_CUT:
            return True
        for dy in (-_ROW_PROBE, _ROW_PROBE):
            alt = self._refine(frame, ref.x, ref.y + dy, blur=blur)
            if alt is None or not abs(alt.y - ref.y) <= _ROW_TOL:
                return True
        return False

    def _missed(self, k, px, py, score):
        """A frame where the projectile was not placed near its prediction (px, py).

        ``edge_lost`` where the predicted disk is cut by the frame's edge (leaving the
        view, or entering it), where too little of its edge is in view to place it;
        else ``not_found``.
        """
        self.misses += 1
        R = self.radius
        cut = (px - R < -0.5 or py - R < -0.5 or px + R > self.w - 0.5
               or py + R > self.h - 0.5)
        return self._record(k, "edge_lost" if cut else "not_found", score=score)

    def positions(self):
        return pd.DataFrame(self.rows, columns=["frame", "x_px", "y_px", "found", "flag",
                                                "score", "contrast", "radius_px"])


def _speed_near(at, k):
    """Speed at frame ``k``, px a frame, from the found frames beside it (``at``: frame ->
    (x, y)); 0 where fewer than two lie within two frames of it."""
    for a, b in ((k - 1, k + 1), (k + 1, k + 2), (k - 2, k - 1), (k, k + 1), (k - 1, k)):
        if a in at and b in at:
            (xa, ya), (xb, yb) = at[a], at[b]
            return math.hypot(xb - xa, yb - ya) / (b - a)
    return 0.0


@functools.lru_cache(maxsize=256)
def _fit_weights(offsets, dt):
    """Weights on positions at frame ``offsets`` that give the least-squares parabola's
    value and slope ``dt`` frames after the last (one set per spacing of found frames)."""
    a = np.vander(np.array(offsets, dtype=np.float64), 3)
    pinv = np.linalg.solve(a.T @ a, a.T)
    return (np.array([dt * dt, dt, 1.0]) @ pinv, np.array([2.0 * dt, 1.0, 0.0]) @ pinv)


def _parabola(t0, t1, f0, f1, f2, t):
    """Value and slope at ``t`` of the parabola through (t0, f0), (t1, f1), (0, f2)."""
    d0 = (f0 - f2) / t0
    d1 = (f1 - f2) / t1
    a = (d0 - d1) / (t0 - t1)
    b = d0 - a * t0
    return f2 + b * t + a * t * t, b + 2 * a * t


_RING_ANGLES = np.linspace(0, 2 * np.pi, 96, endpoint=False)
_RING_COS, _RING_SIN = np.cos(_RING_ANGLES), np.sin(_RING_ANGLES)
# the levels a frame's pixels cannot go beyond (frames are on the 8-bit scale, whatever
# the depth: 4095 of 12 bits reads 255), less what the depth's rounding leaves
_FULL_SCALE, _ZERO = 255.0 - 1e-3, 1e-3


def clipped_share(frame, x, y, radius):
    """Shares of the samples just outside a disk's edge (1-2.5 px beyond it) and just inside
    it (2.5-5 px) that read the sensor's full scale or zero.

    Where a level beside the edge is clipped (a back-lit backdrop that saturates the
    sensor, a black projectile below its zero), the edge's pixels do not mix the two levels
    linearly: those that would lie beyond the clipped level read it, so their coverage
    reads as none where the surroundings clip (the disk's area, and the scale from its
    diameter, read small) and as whole where the projectile's level does (they read large).
    """
    h, w = frame.shape
    out = []
    for lo, hi in ((radius + 1.0, radius + 2.5), (radius - 5.0, radius - 2.5)):
        r = np.array([lo, 0.5 * (lo + hi), hi])[:, None]
        xi = np.clip(np.rint(x + r * _RING_COS).astype(np.intp), 0, w - 1)
        yi = np.clip(np.rint(y + r * _RING_SIN).astype(np.intp), 0, h - 1)
        v = frame[yi, xi]
        out.append(float(np.mean((v >= _FULL_SCALE) | (v <= _ZERO))))
    return tuple(out)


def _edge_contrast(frame, x, y, radius):
    """Mean |inside - outside| grey level across a disk's edge, px."""
    h, w = frame.shape
    ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    xi = np.clip(np.rint(x + (radius - 2.5) * np.cos(ang)).astype(int), 0, w - 1)
    yi = np.clip(np.rint(y + (radius - 2.5) * np.sin(ang)).astype(int), 0, h - 1)
    xo = np.clip(np.rint(x + (radius + 2.5) * np.cos(ang)).astype(int), 0, w - 1)
    yo = np.clip(np.rint(y + (radius + 2.5) * np.sin(ang)).astype(int), 0, h - 1)
    return float(np.median(np.abs(frame[yi, xi] - frame[yo, xo])))


def run_pass(source: FrameSource, opts: TrackOptions, fps, *, progress=False, desc=None):
    """Track every frame of ``source``, recorded at ``fps`` frames/s, in order; returns the
    tracker with its rows."""
    tracker = _Tracker(opts, source.shape, fps)
    x0, y0 = tracker.ox, tracker.oy
    x1, y1 = x0 + tracker.w, y0 + tracker.h
    bar = tqdm(total=source.n_frames_declared, desc=desc or source.path.name, unit="frame",
               file=sys.stderr, disable=not (progress and sys.stderr.isatty()), leave=False)
    try:
        for k, frame in source:
            if frame.shape != tuple(source.shape):
                raise InputError(
                    f"{source.path.name}: frame {k} is {frame.shape[1]}x{frame.shape[0]} px, "
                    f"the first is {source.shape[1]}x{source.shape[0]}."
                )
            view = frame[y0:y1, x0:x1]
            if k == 0:
                tracker.start(view)
            tracker.step(k, view)
            bar.update(1)
    finally:
        bar.close()
    tracker._settle_late()
    tracker._look_back()
    tracker._fit_columns()
    if not tracker.rows:
        raise InputError(f"{source.path.name}: no frame could be decoded.")
    if tracker.start_frame >= len(tracker.rows):
        raise InputError(f"--start-frame {tracker.start_frame} but {source.path.name} has "
                         f"{len(tracker.rows)} frames (0-{len(tracker.rows) - 1}); pass one of "
                         "them.")
    return tracker
