"""Tracking scored on footage drawn by a third party's rasteriser (matplotlib's Agg).

Every other whole-pipeline figure of the tracker was measured on footage drawn by the
project's own renderers. This benchmark draws its own drops, written apart from them
(none of their code or parameters read or used), and leaves the rasterisation to
matplotlib: every disk, grain or projectile, is a :class:`matplotlib.patches.CirclePolygon`
or a regular polygon of a :class:`matplotlib.collections.PathCollection`, filled with
antialiasing by :class:`matplotlib.backends.backend_agg.FigureCanvasAgg`; the grey levels
are laid on the coverage Agg gives. Only the scoring is shared with
benchmarks/robustness_tracking.py (:func:`judge`, :data:`TARGET_RMS`, :func:`outcome`), so
the targets are the same.

Each draw (:func:`draw`, numpy's ``default_rng(seed)``) is one drop: frames of 320 x 240
to 1280 x 1024 px, 6 to 30 px/cm, 500 to 10,000 frames/s (log-uniform), v0 0.5 to 4 m/s,
the projectile (4.46 cm) released from rest in view or entering through the top edge, the
camera turned by up to 3 degrees in some draws, the bed's surface 35 to 75% down the
frame, grey levels of the backdrop, the two grain kinds and the projectile in any order;
about one draw in six has no bed (a plain backdrop, the surface row given to the tracker
as a user would give it). A bed is a random deposition of bidisperse grains (radius ratio
1.2-1.5, grains a tenth to a third of the projectile across) poured grain by grain onto a
floor below the frame, each rolling downhill from where it lands into a hollow held by two
grains (Visscher and Bolsterli's sequential deposition), then scraped level: the grains
whose centre lies above the surface line removed. Free fall with g = 9.81 m/s^2 to the
impact (the projectile's bottom at the surface row), then the constant deceleration to
rest of Pica Ciamarra et al. (PRL 92, 194301, 2004) over a stopping time of 20-60 ms, with
a small sideways drift; grains the projectile meets are pushed radially out of it. Light
and camera: vignetting, gradients, flicker, Gaussian noise, JPEG (cv2, quality 40-95),
motion blur (sub-exposures averaged), 8 or 12 bits. The parameters are drawn together and
drawn again until the drop can be filmed in at most 500 frames (the projectile whole in
view for 8 frames of free fall with its bottom above the scrape's line, which grains
stand above by up to a large grain's radius; whole in view at rest; the impact with 10
frames after it), which thins the fastest rates: over seeds 0-299, 11% of the draws are
above 5000 frames/s.

    .venv/bin/python benchmarks/agg_footage.py --draws 120 [--seed0 0] [--workers 2]
        [--out /tmp/agg/agg.csv]

Each draw is tracked with ``TrackOptions(fps=..., diameter_m=0.0446)`` (and
``surface_y_px`` without a bed), judged, and printed on one line; a table by outcome
(meets all / flagged / stopped / wrong, unflagged) ends the run, with the share meeting
all targets and its 95% Wilson interval.

Truth conventions (:func:`render_drop`): the centre of pixel (row i, column j) is at
x = j, y = i; a frame's centre is the projectile's at mid-exposure; the surface row is the
mean over the image's columns of the top of the union of the first frame's grain disks
(in each column ``x = j``, the highest point of any grain, a continuous row); where the
camera is turned the same mean is taken over the turned image's columns, and the impact
is the instant the projectile's bottom along gravity reaches that row's point at the
middle column (the tracker's reading: its surface point projected on gravity).
"""

from __future__ import annotations

import argparse
import hashlib
import math
import multiprocessing
import pathlib
import platform
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace

import cv2
import numba
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
from matplotlib.patches import CirclePolygon
from matplotlib.path import Path
from matplotlib.transforms import Affine2D, IdentityTransform
from robustness_tracking import TARGET_RMS, judge, outcome

import tracking
from granimpact.errors import InputError
from tracking import TrackOptions, track_frames

G_M_S2 = 9.81
DIAMETER_M = 0.0446
MAX_FRAMES = 500
REST_AFTER_S = 0.02
"""The clip ends this long after the projectile stops (or at :data:`MAX_FRAMES`)."""
LEVEL_MODES = ("dark", "bright", "between", "near grain", "any")
"""How the projectile's grey level is drawn against the backdrop's and the grains'."""
MIN_CONTRAST = 15.0
"""Least difference of the projectile and of each grain kind from the backdrop, 8-bit
grey levels (before vignetting and gradients)."""

_DPI = 72.0  # one point per pixel: a PathCollection's sizes are then radii squared


# --------------------------------------------------------------------------------------
# the draw
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Drop:
    """The parameters of one drop (:func:`draw`); :func:`render_drop` films it.

    Lengths are in pixels, times in seconds, grey levels on the 8-bit scale (a 12-bit
    draw multiplies them by 4095 / 255).

    Attributes
    ----------
    seed : int
        The seed the bed's pour and the noise are drawn from.
    width, height : int
        Frame size, px.
    px_per_cm : float
    fps : float
    v0_m_s : float
        Speed at impact.
    rotation_deg : float
        Gravity's angle in the image (the tracker's convention: gravity along
        ``(sin, cos)`` of it in image ``(x, y)``, y down).
    surface_row : float
        Nominal surface row at the middle column: the scrape's line with a bed, the
        true row without one.
    x_drop : float
        Column of the drop's line in the world frame (the image's when not turned).
    bed : bool
    backdrop, small_level, large_level, projectile_level : float
        Grey levels.
    level_mode : str
        One of :data:`LEVEL_MODES`.
    r_small, r_large : float
        Grain radii, px.
    large_share : float
        Share of the grains poured that are large.
    stop_s : float
        Stopping time after impact (constant deceleration v0 / stop_s).
    drift : float
        Sideways displacement per px of depth after impact.
    t_first_s : float
        Time of frame 0's mid-exposure, s from impact (negative).
    n_frames : int
    start : {"rest", "enter"}
        Released from rest in view, or entering through the top edge.
    exposure : float
        Shutter open share of the frame interval (0: a single instantaneous render).
    n_sub : int
        Sub-exposures averaged for the motion blur.
    noise : float
        Gaussian noise standard deviation, 8-bit grey levels.
    jpeg_quality : int or None
    bit_depth : {8, 12}
    vignetting : float
        Corners darker by this share.
    gradient_x, gradient_y : float
        Relative change of the light across the frame, left to right and top to bottom.
    flicker : float
        Amplitude of the light's relative oscillation.
    flicker_hz, flicker_phase : float
    """

    seed: int
    width: int
    height: int
    px_per_cm: float
    fps: float
    v0_m_s: float
    rotation_deg: float
    surface_row: float
    x_drop: float
    bed: bool
    backdrop: float
    small_level: float
    large_level: float
    projectile_level: float
    level_mode: str
    r_small: float
    r_large: float
    large_share: float
    stop_s: float
    drift: float
    t_first_s: float
    n_frames: int
    start: str
    exposure: float
    n_sub: int
    noise: float
    jpeg_quality: int | None
    bit_depth: int
    vignetting: float
    gradient_x: float
    gradient_y: float
    flicker: float
    flicker_hz: float
    flicker_phase: float

    @property
    def m_per_px(self) -> float:
        return 0.01 / self.px_per_cm

    @property
    def radius(self) -> float:
        """The projectile's radius, px."""
        return 0.5 * DIAMETER_M / self.m_per_px

    @property
    def ordering(self) -> str:
        """The grey levels in increasing order: b backdrop, s and l the small and large
        grains, p the projectile (``p<b`` without a bed)."""
        lv = {"b": self.backdrop, "p": self.projectile_level}
        if self.bed:
            lv.update(s=self.small_level, l=self.large_level)
        return "<".join(sorted(lv, key=lv.get))

    @property
    def defects(self) -> bool:
        """Noise, blur or compression: the draw is held to the defects' target."""
        return self.noise > 0 or self.exposure > 0 or self.jpeg_quality is not None

    @property
    def target(self) -> float:
        """The centre RMS target of :data:`TARGET_RMS` this draw is held to."""
        if self.defects:
            return TARGET_RMS["defects"]
        return TARGET_RMS["grains"] if self.bed else TARGET_RMS["clean"]


def _rotation(theta_deg):
    t = math.radians(theta_deg)
    return math.cos(t), math.sin(t)


def to_image(x, y, width, height, rotation_deg):
    """World (gravity straight down) to image coordinates, px; turned about the centre.

    Gravity ``(0, 1)`` in the world is ``(sin, cos)`` of ``rotation_deg`` in the image.
    """
    c, s = _rotation(rotation_deg)
    cx, cy = 0.5 * (width - 1), 0.5 * (height - 1)
    dx, dy = np.asarray(x, float) - cx, np.asarray(y, float) - cy
    return cx + c * dx + s * dy, cy - s * dx + c * dy


def to_world(x, y, width, height, rotation_deg):
    """Inverse of :func:`to_image`."""
    c, s = _rotation(rotation_deg)
    cx, cy = 0.5 * (width - 1), 0.5 * (height - 1)
    dx, dy = np.asarray(x, float) - cx, np.asarray(y, float) - cy
    return cx + c * dx - s * dy, cy + s * dx + c * dy


def path_world(drop, t, y_impact):
    """The projectile's centre in the world frame at times ``t`` (s from impact), px.

    Held at rest until its release (``-v0 / g``), free fall to the impact (centre row
    ``y_impact``), then a constant deceleration ``v0 / stop_s`` to rest, drifting
    sideways by ``drift`` px per px of depth.
    """
    t = np.asarray(t, float)
    mpp = drop.m_per_px
    v0, g = drop.v0_m_s / mpp, G_M_S2 / mpp
    tf = np.maximum(t, -drop.v0_m_s / G_M_S2)
    fall = v0 * tf + 0.5 * g * tf * tf
    ts = np.clip(t, 0.0, drop.stop_s)
    depth = v0 * ts - 0.5 * (v0 / drop.stop_s) * ts * ts
    y = y_impact + np.where(t < 0, fall, depth)
    x = drop.x_drop + drop.drift * np.where(t < 0, 0.0, depth)
    return x, y


def _levels(rng, mode):
    """Backdrop, small grain, large grain and projectile grey levels for ``mode``."""
    for _ in range(10000):
        b, gs, gl = rng.uniform(15, 240, 3)
        if min(abs(gs - b), abs(gl - b)) < MIN_CONTRAST or abs(gs - gl) < 10:
            continue
        lo, hi = min(b, gs, gl), max(b, gs, gl)
        if mode == "dark":
            p = rng.uniform(5, lo)
        elif mode == "bright":
            p = rng.uniform(hi, 245)
        elif mode == "between":
            if (gs - b) * (gl - b) < 0:
                continue  # the grains either side of the backdrop: nothing between
            near = min(gs, gl) if gs > b else max(gs, gl)
            p = rng.uniform(min(b, near), max(b, near))
        elif mode == "near grain":
            p = (gs if rng.random() < 0.5 else gl) + rng.uniform(-5, 5)
        else:
            p = rng.uniform(5, 245)
        if abs(p - b) >= MIN_CONTRAST and 5 <= p <= 245:
            return float(b), float(gs), float(gl), float(p)
    raise RuntimeError(f"no levels for mode {mode!r}")  # pragma: no cover


def _timeline(drop, rng=None):
    """``(t_first_s, n_frames, start)`` of a drop from its geometry, or None if it cannot
    be filmed as drawn (the projectile not whole above the bed for enough frames, or
    not in view at rest, or the impact too late for the clip)."""
    mpp, fps, R = drop.m_per_px, drop.fps, drop.radius
    h, w = drop.height, drop.width
    c, s = _rotation(drop.rotation_deg)
    cx, cy = 0.5 * (w - 1), 0.5 * (h - 1)
    # the surface's level in the world, and the centre's row at impact
    y_surf = cy + (drop.surface_row - cy) * c
    y_imp = y_surf - R
    t_rel = -drop.v0_m_s / G_M_S2
    y_rel = path_world(drop, [t_rel], y_imp)[1][0]
    phase = rng.uniform() if rng is not None else 0.5
    # whole in view at rest: its top 2 px (and 5% of its radius) below the frame's top
    _, yr = to_image(drop.x_drop, y_rel, w, h, drop.rotation_deg)
    if yr >= R + 2 + 0.05 * R:
        start = "rest"
        hold = int(rng.integers(1, 16)) if rng is not None and rng.random() < 0.5 else 0
        t_first = t_rel - (hold + phase) / fps
    else:
        start = "enter"
        y0 = -R * (rng.uniform(0.2, 1.2) if rng is not None else 0.7)
        # the time the centre crosses image row y0 while falling (world: nearly the same)
        v0, g = drop.v0_m_s / mpp, G_M_S2 / mpp
        d = y_imp - (cy + (y0 - cy) * c)
        if v0 * v0 - 2 * g * d <= 0:
            t_first = t_rel - phase / fps  # held cut by the top edge, then released
        else:
            t_first = (-v0 + math.sqrt(v0 * v0 - 2 * g * d)) / g - phase / fps
    n_stop = int(math.floor((drop.stop_s + REST_AFTER_S - t_first) * fps)) + 1
    n = min(MAX_FRAMES, n_stop)
    k = np.arange(n)
    t = t_first + k / fps
    x, y = to_image(*path_world(drop, t, y_imp), w, h, drop.rotation_deg)
    n_pre = int(np.sum(t < 0))
    # frames of free fall with the disk whole in view and its bottom clear of the bed
    along = x * s + y * c
    surf_v = cx * s + drop.surface_row * c
    whole = (t < 0) & (y >= R + 1) & (along + R < surf_v - 3) & (t > t_rel)
    if n_pre > n - 10 or whole.sum() < 8:
        return None
    if np.any((x < R + 3) | (x > w - 4 - R)) or np.any(y[t >= 0] > h - 4 - R):
        return None
    return float(t_first), int(n), start


def draw(seed) -> Drop:
    """One random drop: every parameter from ``numpy.random.default_rng(seed)``.

    Parameters are drawn together and drawn again (from the same generator) until the
    drop can be filmed: the projectile whole in view above the bed for at least 8
    frames of free fall, whole in view at rest, the impact within the clip of at most
    :data:`MAX_FRAMES` frames with at least 10 frames after it.
    """
    rng = np.random.default_rng(seed)
    for _ in range(100000):
        width = int(rng.integers(40, 161)) * 8
        height = int(rng.integers(30, 129)) * 8
        ppc = float(rng.uniform(6, 30))
        fps = float(math.exp(rng.uniform(math.log(500), math.log(10000))))
        v0 = float(rng.uniform(0.5, 4.0))
        bed = bool(rng.random() >= 1 / 6)
        rotation = float(rng.uniform(-3, 3)) if rng.random() < 0.35 else 0.0
        surface = float(rng.uniform(0.35, 0.75)) * height
        mode = LEVEL_MODES[int(rng.integers(len(LEVEL_MODES)))]
        b, gs, gl, p = _levels(rng, mode)
        ratio = float(rng.uniform(1.2, 1.5))
        d_proj = DIAMETER_M * 100 * ppc
        d_small = float(rng.uniform(0.1, 0.33 / ratio)) * d_proj
        blur = rng.random() < 0.4
        exposure = float(rng.uniform(0.2, 1.0)) if blur else 0.0
        bits = 12 if rng.random() < 0.3 else 8
        light = rng.random() < 0.7
        drop = Drop(
            seed=int(seed), width=width, height=height, px_per_cm=ppc, fps=fps, v0_m_s=v0,
            rotation_deg=rotation, surface_row=surface,
            x_drop=float(rng.uniform(0.3, 0.7)) * (width - 1), bed=bed,
            backdrop=b, small_level=gs, large_level=gl, projectile_level=p, level_mode=mode,
            r_small=0.5 * d_small, r_large=0.5 * d_small * ratio,
            large_share=float(rng.uniform(0.3, 0.7)), stop_s=float(rng.uniform(0.02, 0.06)),
            drift=float(rng.uniform(-0.08, 0.08)), t_first_s=0.0, n_frames=0, start="",
            exposure=exposure, n_sub=1,
            noise=float(rng.uniform(0.5, 4.0)) if rng.random() < 0.5 else 0.0,
            jpeg_quality=int(rng.integers(40, 96)) if bits == 8 and rng.random() < 0.35
            else None,
            bit_depth=bits,
            vignetting=float(rng.uniform(0, 0.3)) if light else 0.0,
            gradient_x=float(rng.uniform(-0.15, 0.15)) if light else 0.0,
            gradient_y=float(rng.uniform(-0.15, 0.15)) if light else 0.0,
            flicker=float(rng.uniform(0, 0.05)) if light and rng.random() < 0.5 else 0.0,
            flicker_hz=float(rng.choice([100.0, 120.0])),
            flicker_phase=float(rng.uniform(0, 2 * np.pi)),
        )
        tl = _timeline(drop, rng)
        if tl is None:
            continue
        t_first, n, start = tl
        v_px = drop.v0_m_s / drop.m_per_px / fps  # px per frame at impact, the fastest
        n_sub = int(np.clip(math.ceil(v_px * exposure / 0.5), 3, 24)) if blur else 1
        return replace(drop, t_first_s=t_first, n_frames=n, start=start, n_sub=n_sub)
    raise RuntimeError(f"seed {seed}: no drop could be filmed")  # pragma: no cover


# --------------------------------------------------------------------------------------
# the bed: a random deposition, scraped level
# --------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _rest_height(z, i, nr, prof):  # pragma: no cover
    """Height of a grain's centre resting on the profile ``z`` above cell ``i``: its
    highest contact, ``max_k z[i + k] + sqrt(r^2 - (k dx)^2)``."""
    zc = -np.inf
    for k in range(-nr, nr + 1):
        v = z[i + k] + prof[k + nr]
        if v > zc:
            zc = v
    return zc


@numba.njit(cache=True)
def _deposit(z, dx, radii, x_drop, i_lo, i_hi, z_goal, check_every):  # pragma: no cover
    """Pour grains one by one onto the height profile ``z`` (cells of ``dx`` px).

    Each grain lands above ``x_drop`` on the profile and rolls downhill (its centre's
    resting height, the highest contact with the profile beneath it, falling) until it
    can sink no lower: in a hollow, held by two grains (or on the floor), the
    sequential deposition of Visscher and Bolsterli (Nature 239, 504, 1972). The profile
    is raised by its top.
    Stops once ``z[i_lo:i_hi]`` is everywhere at least ``z_goal`` (checked every
    ``check_every`` grains). Returns the grains' centres (px along the profile, height
    above the floor) and how many were poured.
    """
    n = z.size
    m = radii.size
    xs = np.empty(m)
    zs = np.empty(m)
    for g in range(m):
        r = radii[g]
        nr = int(r / dx)
        prof = np.empty(2 * nr + 1)
        for k in range(-nr, nr + 1):
            u = k * dx
            prof[k + nr] = math.sqrt(max(r * r - u * u, 0.0))
        # roll downhill, a cell at a time, to where the centre can sink no lower
        i = min(max(int(x_drop[g] / dx), nr), n - 1 - nr)
        best = _rest_height(z, i, nr, prof)
        while True:
            left = _rest_height(z, i - 1, nr, prof) if i - 1 >= nr else np.inf
            right = _rest_height(z, i + 1, nr, prof) if i + 1 <= n - 1 - nr else np.inf
            if left < best and left <= right:
                i, best = i - 1, left
            elif right < best:
                i, best = i + 1, right
            else:
                break
        best_i = i
        for k in range(-nr, nr + 1):
            top = best + prof[k + nr]
            if top > z[best_i + k]:
                z[best_i + k] = top
        xs[g] = best_i * dx
        zs[g] = best
        if (g + 1) % check_every == 0:
            if z[i_lo:i_hi].min() >= z_goal:
                return xs[: g + 1], zs[: g + 1], g + 1
    return xs, zs, m


@dataclass
class Bed:
    """Grains in the world frame: centres ``xy`` (px, y down), ``radius``, ``large``."""

    xy: np.ndarray
    radius: np.ndarray
    large: np.ndarray


def pour_bed(drop, rng) -> Bed:
    """A random deposition of the drop's two grain kinds, scraped at its surface row.

    The grains are poured over the world columns the (turned) frame sees, with a margin,
    onto a floor below its lowest point, until the pile is everywhere two large radii
    above the scrape's line; the grains whose centre lies above the line are then
    removed (an experimenter levelling the bed with a blade).
    """
    w, h, rot = drop.width, drop.height, drop.rotation_deg
    cx, cy = to_world([0, w - 1, 0, w - 1], [0, 0, h - 1, h - 1], w, h, rot)
    margin = 4 * drop.r_large + 4
    x_lo, x_hi = float(cx.min()) - margin, float(cx.max()) + margin
    floor = float(cy.max()) + 2 * drop.r_large + 2
    c = _rotation(rot)[0]
    y_cut = 0.5 * (h - 1) + (drop.surface_row - 0.5 * (h - 1)) * c
    dx = min(0.2, drop.r_small / 8)
    n_cells = int(math.ceil((x_hi - x_lo) / dx)) + 1
    z = np.zeros(n_cells)
    z_goal = floor - y_cut + 2 * drop.r_large
    r_mean = (1 - drop.large_share) * drop.r_small + drop.large_share * drop.r_large
    chunk = int(1.6 * (x_hi - x_lo) * (z_goal + drop.r_large) / (math.pi * r_mean**2)) + 1000
    edge = int(math.ceil((2 * drop.r_large + 2) / dx))
    i_lo, i_hi = edge, n_cells - edge
    xs, zs, kinds = [], [], []
    while True:
        large = rng.random(chunk) < drop.large_share
        radii = np.where(large, drop.r_large, drop.r_small)
        x = rng.uniform(0, (n_cells - 1) * dx, chunk)
        gx, gz, n = _deposit(z, dx, radii, x, i_lo, i_hi, z_goal, 200)
        xs.append(gx[:n].copy())
        zs.append(gz[:n].copy())
        kinds.append(large[:n])
        if z[i_lo:i_hi].min() >= z_goal:
            break
    gx = np.concatenate(xs) + x_lo
    gy = floor - np.concatenate(zs)
    large = np.concatenate(kinds)
    keep = gy >= y_cut
    return Bed(np.column_stack([gx[keep], gy[keep]]),
               np.where(large[keep], drop.r_large, drop.r_small), large[keep])


def surface_row(xy_image, radius, width):
    """Mean over the image's columns of the top of the union of the disks, px.

    In each column ``x = j`` (j = 0 .. width - 1) the top is the least ``y`` of any disk
    there, ``y_c - sqrt(r^2 - (j - x_c)^2)``: the row where the column's centre line meets
    the first grain's edge, a continuous row (pixel centres at whole rows).

    Returns
    -------
    row : float
    tops : ndarray, shape (width,)
        Each column's top (inf where no disk reaches the column).
    """
    x, y = xy_image[:, 0], xy_image[:, 1]
    lo = np.maximum(np.ceil(x - radius), 0).astype(int)
    hi = np.minimum(np.floor(x + radius), width - 1).astype(int)
    n = np.maximum(hi - lo + 1, 0)
    idx = np.repeat(np.arange(len(x)), n)
    cols = np.repeat(lo, n) + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
    u = cols - x[idx]
    top = y[idx] - np.sqrt(np.maximum(radius[idx] ** 2 - u * u, 0.0))
    tops = np.full(width, np.inf)
    np.minimum.at(tops, cols, top)
    return float(np.mean(tops)), tops


# --------------------------------------------------------------------------------------
# rasterisation: matplotlib's Agg
# --------------------------------------------------------------------------------------


def _sides(r, sagitta):
    """Sides of a regular polygon of circumradius ``r`` whose sides' midpoints lie
    within ``sagitta`` px of the circle."""
    return int(np.clip(math.ceil(math.pi / math.acos(max(1 - sagitta / r, -1.0))), 32, 1024))


def _canvas(width, height):
    """A black figure of exactly ``width`` x ``height`` pixels, and its Agg canvas."""
    fig = Figure(figsize=(width / _DPI, height / _DPI), dpi=_DPI, facecolor="black")
    return fig, FigureCanvasAgg(fig)


def _pixels(x0, y0, height):
    """The transform from image coordinates (offset by ``x0, y0``) to Agg's display
    coordinates: pixel (row i, column j) spans display ``[j, j + 1] x [h - i - 1, h - i]``,
    so its centre, image ``(j, i)``, is display ``(j + 0.5, h - i - 0.5)``."""
    return Affine2D().translate(-x0, -y0).scale(1, -1).translate(0.5, height - 0.5)


def _rgba(canvas, width, height):
    canvas.draw()
    buf = np.asarray(canvas.buffer_rgba())
    if buf.shape[:2] != (height, width):  # pragma: no cover
        raise RuntimeError(f"Agg canvas {buf.shape[:2]} for {height} x {width}")
    return buf


def grain_coverage(x0, y0, width, height, xy, radius, large, sides):
    """Agg's coverage of the small and the large grains over a window of the image.

    Parameters
    ----------
    x0, y0 : int
        The window's top-left pixel in the image.
    width, height : int
        The window's size, px.
    xy : ndarray, shape (n, 2)
        Grain centres in image coordinates, px.
    radius : ndarray, shape (n,)
    large : ndarray of bool, shape (n,)
    sides : (int, int)
        Sides of the polygons drawn for the small and the large grains.

    Returns
    -------
    small, large : ndarray, shape (height, width), float32
        Each pixel's covered share (0 to 1), the large grains drawn over the small.
    """
    fig, canvas = _canvas(width, height)
    tr = _pixels(x0, y0, height)
    for kind, colour, n in ((False, (1.0, 0, 0), sides[0]), (True, (0, 1.0, 0), sides[1])):
        sel = large == kind
        if not sel.any():
            continue
        fig.add_artist(PathCollection(
            [Path.unit_regular_polygon(n)], sizes=radius[sel] ** 2, offsets=xy[sel],
            offset_transform=tr, transform=IdentityTransform(), facecolors=[colour],
            edgecolors="none", linewidths=0, antialiaseds=True))
    buf = _rgba(canvas, width, height)
    return (buf[..., 0].astype(np.float32) / 255, buf[..., 1].astype(np.float32) / 255)


class DiskStamp:
    """The projectile's coverage, drawn by Agg on a small canvas that follows it.

    Parameters
    ----------
    radius : float
        px.
    sagitta : float
        Largest distance of the polygon's sides from the circle, px.

    Notes
    -----
    The disk is a :class:`matplotlib.patches.CirclePolygon` of many sides: matplotlib's
    ``Circle`` is four cubic Bezier arcs that Agg flattens coarsely (its disks measured
    0.012-0.036 px small in radius, 0.1% of a 13 px radius), where a polygon's deficit
    is its sagitta's two thirds.
    """

    def __init__(self, radius, sagitta=0.001):
        self.radius = float(radius)
        self.size = int(math.ceil(2 * radius)) + 6
        self.fig, self.canvas = _canvas(self.size, self.size)
        self.patch = CirclePolygon((0.0, 0.0), radius, resolution=_sides(radius, sagitta),
                                   facecolor="white", edgecolor="none", linewidth=0,
                                   antialiased=True)
        self.fig.add_artist(self.patch)

    def coverage(self, x, y):
        """``(x0, y0, cov)``: the covered share of the pixels of the window whose
        top-left pixel is ``(x0, y0)``, the disk centred at image ``(x, y)``."""
        x0 = int(math.floor(x)) - self.size // 2
        y0 = int(math.floor(y)) - self.size // 2
        self.patch.set_transform(_pixels(x0, y0, self.size))
        self.patch.xy = (float(x), float(y))
        buf = _rgba(self.canvas, self.size, self.size)
        return x0, y0, buf[..., 0].astype(np.float32) / 255


def _add(dst, x0, y0, src, scale=1.0):
    """``dst[y0:, x0:] += scale * src`` where they overlap."""
    h, w = dst.shape
    sh, sw = src.shape
    ya, yb = max(y0, 0), min(y0 + sh, h)
    xa, xb = max(x0, 0), min(x0 + sw, w)
    if ya < yb and xa < xb:
        dst[ya:yb, xa:xb] += scale * src[ya - y0:yb - y0, xa - x0:xb - x0]


# --------------------------------------------------------------------------------------
# filming
# --------------------------------------------------------------------------------------


def _light(drop):
    """The illumination over the frame (vignetting and gradients), at most 1."""
    h, w = drop.height, drop.width
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    cx, cy = 0.5 * (w - 1), 0.5 * (h - 1)
    rho2 = ((xx - cx) ** 2 + (yy - cy) ** 2) / (cx * cx + cy * cy)
    light = (1 - drop.vignetting * rho2) * (1 + drop.gradient_x * (xx / (w - 1) - 0.5)) * (
        1 + drop.gradient_y * (yy / (h - 1) - 0.5))
    return (light / light.max()).astype(np.float32)


def render_drop(drop: Drop):
    """Film a drop: the frames, the truth per frame, and the truth of the whole drop.

    Returns
    -------
    frames : ndarray, shape (n_frames, height, width)
        uint8, or uint16 with values 0-4095 for a 12-bit draw.
    truth : pandas.DataFrame
        ``frame, t_s, x_px, y_px, in_view``: the projectile's centre at each frame's
        mid-exposure in the image (``in_view``: the centre within the frame), and
        ``x_mean_px, y_mean_px``, its mean over the exposure's sub-renders.
    info : dict
        ``v0_m_s``, ``impact_frame`` (fractional frame of the bottom reaching the
        surface), ``m_per_px``, ``fps``, ``surface_y_px`` (the true surface row at the
        middle column: the mean of the columns' grain tops with a bed), ``surface_v_px``
        (that point projected on gravity), ``rotation_deg``, ``n_grains``,
        ``pushed_grains``, ``first_frame_gap_px`` (the projectile's least distance from a
        grain in the first frame: the truth's bed is the first frame's where it is
        positive) and the drop's parameters.
    """
    rng = np.random.default_rng([drop.seed, 1])
    w, h, rot, R = drop.width, drop.height, drop.rotation_deg, drop.radius
    c, s = _rotation(rot)
    cx, cy = 0.5 * (w - 1), 0.5 * (h - 1)
    amp = 4095 / 255 if drop.bit_depth == 12 else 1.0
    b = drop.backdrop
    sides = (_sides(drop.r_small, 0.003), _sides(drop.r_large, 0.003))
    if drop.bed:
        bed = pour_bed(drop, rng)
        gx, gy = to_image(bed.xy[:, 0], bed.xy[:, 1], w, h, rot)
        gimg = np.column_stack([gx, gy])
        seen = (gx + bed.radius > -1) & (gx - bed.radius < w) & (gy + bed.radius > -1) & (
            gy - bed.radius < h)
        s_row, _ = surface_row(gimg[seen], bed.radius[seen], w)
        cs, cl = grain_coverage(0, 0, w, h, gimg[seen], bed.radius[seen], bed.large[seen],
                                sides)
        base = (b + (drop.small_level - b) * cs + (drop.large_level - b) * cl).astype(
            np.float32)
    else:
        bed = None
        s_row = drop.surface_row
        base = np.full((h, w), b, np.float32)
    surf_v = cx * s + s_row * c
    y_imp = surf_v - (cx * s + cy * c) + cy - R  # world row of the centre at impact
    k = np.arange(drop.n_frames)
    t_mid = drop.t_first_s + k / drop.fps
    offs = (np.arange(drop.n_sub) + 0.5) / drop.n_sub - 0.5 if drop.n_sub > 1 else np.zeros(1)
    t_sub = t_mid[:, None] + drop.exposure / drop.fps * offs[None, :]
    xw, yw = path_world(drop, t_mid, y_imp)
    x_mid, y_mid = to_image(xw, yw, w, h, rot)
    xs_w, ys_w = path_world(drop, t_sub, y_imp)
    xs_i, ys_i = to_image(xs_w, ys_w, w, h, rot)

    # the grains the projectile can reach, pushed radially out of it along its path
    if bed is not None:
        reach = R + drop.r_large + 1
        x_path, y_path = path_world(drop, np.linspace(t_sub.min(), t_sub.max(), 2000), y_imp)
        near = ((bed.xy[:, 0] > x_path.min() - reach) & (bed.xy[:, 0] < x_path.max() + reach)
                & (bed.xy[:, 1] < y_path.max() + reach))
        cand = np.flatnonzero(near)
        pos = bed.xy[cand].copy()
        rc = bed.radius[cand] + R
        step = 0.25 * drop.r_small
        moved_ever = np.zeros(len(cand), bool)
        # the first frame must show the bed the truth's surface row is taken on: the
        # projectile clear of every grain (none of seeds 0-239 comes within 2 px)
        x0w, y0w = path_world(drop, t_sub[0], y_imp)
        gap0 = min((float(np.min(np.hypot(pos[:, 0] - a, pos[:, 1] - c) - rc))
                    for a, c in zip(x0w, y0w)), default=np.inf) if len(cand) else np.inf
    stamp = DiskStamp(R)
    light = _light(drop)
    frames = np.empty((drop.n_frames, h, w), np.uint16 if drop.bit_depth == 12 else np.uint8)
    t_pushed = None
    radiance = None
    last_key = None
    for i in range(drop.n_frames):
        changed = False
        if bed is not None:
            # push along the path from the last push to this frame's last sub-exposure,
            # in steps the projectile moves at most a quarter of a small grain's radius
            t_end = t_sub[i, -1]
            t_start = t_sub[i, 0] if t_pushed is None else t_pushed
            px0, py0 = path_world(drop, [t_start, t_end], y_imp)
            if not len(pos) or py0.max() < (pos[:, 1] - rc).min():  # above every grain
                t_pushed = t_end
                px0 = None
        if bed is not None and px0 is not None:
            n_step = max(1, int(math.ceil(math.hypot(px0[1] - px0[0], py0[1] - py0[0]) / step)))
            tt = np.concatenate([t_sub[i], np.linspace(t_start, t_end, n_step + 1)])
            tt = np.unique(tt[tt >= t_start])
            old = pos.copy()
            for px, py in zip(*path_world(drop, tt, y_imp)):
                d = pos - (px, py)
                dist = np.hypot(d[:, 0], d[:, 1])
                hit = dist < rc
                if hit.any():
                    dd = np.maximum(dist[hit], 1e-9)
                    pos[hit] = np.column_stack([px, py]) + d[hit] * (rc[hit] / dd)[:, None]
            t_pushed = t_end
            moved = np.any(pos != old, axis=1)
            if moved.any():
                changed = True
                moved_ever |= moved
                ox, oy = to_image(old[moved, 0], old[moved, 1], w, h, rot)
                nx, ny = to_image(pos[moved, 0], pos[moved, 1], w, h, rot)
                gimg[cand[moved]] = np.column_stack([nx, ny])
                pad = drop.r_large + 2
                x0 = max(int(math.floor(min(ox.min(), nx.min()) - pad)), 0)
                x1 = min(int(math.ceil(max(ox.max(), nx.max()) + pad)) + 1, w)
                y0 = max(int(math.floor(min(oy.min(), ny.min()) - pad)), 0)
                y1 = min(int(math.ceil(max(oy.max(), ny.max()) + pad)) + 1, h)
                if x0 < x1 and y0 < y1:
                    r = bed.radius
                    sel = ((gimg[:, 0] + r > x0 - 1) & (gimg[:, 0] - r < x1)
                           & (gimg[:, 1] + r > y0 - 1) & (gimg[:, 1] - r < y1))
                    ws, wl = grain_coverage(x0, y0, x1 - x0, y1 - y0, gimg[sel], r[sel],
                                            bed.large[sel], sides)
                    base[y0:y1, x0:x1] = (b + (drop.small_level - b) * ws
                                          + (drop.large_level - b) * wl)
        key = (tuple(np.round(xs_i[i], 9)), tuple(np.round(ys_i[i], 9)))
        if changed or key != last_key:
            cover = np.zeros((h, w), np.float32)
            for xj, yj in zip(xs_i[i], ys_i[i]):
                if xj + stamp.size < 0 or yj + stamp.size < 0 or xj > w + stamp.size or (
                        yj > h + stamp.size):
                    continue
                x0, y0, cv = stamp.coverage(xj, yj)
                _add(cover, x0, y0, cv, 1.0 / len(xs_i[i]))
            radiance = base + (drop.projectile_level - base) * cover
            last_key = key
        gain = 1 + drop.flicker * math.sin(2 * math.pi * drop.flicker_hz * t_mid[i]
                                           + drop.flicker_phase)
        img = radiance * light * np.float32(gain * amp)
        if drop.noise > 0:
            img += rng.standard_normal((h, w), dtype=np.float32) * np.float32(drop.noise * amp)
        top = 4095 if drop.bit_depth == 12 else 255
        q = np.clip(np.rint(img), 0, top)
        if drop.bit_depth == 12:
            frames[i] = q.astype(np.uint16)
        else:
            q = q.astype(np.uint8)
            if drop.jpeg_quality is not None:
                ok, enc = cv2.imencode(".jpg", q, [cv2.IMWRITE_JPEG_QUALITY, drop.jpeg_quality])
                q = cv2.imdecode(enc, cv2.IMREAD_GRAYSCALE)
            frames[i] = q
    in_view = (x_mid >= -0.5) & (x_mid <= w - 0.5) & (y_mid >= -0.5) & (y_mid <= h - 0.5)
    truth = pd.DataFrame({"frame": k, "t_s": t_mid, "x_px": x_mid, "y_px": y_mid,
                          "in_view": in_view, "x_mean_px": xs_i.mean(axis=1),
                          "y_mean_px": ys_i.mean(axis=1)})
    info = {
        "v0_m_s": drop.v0_m_s, "impact_frame": -drop.t_first_s * drop.fps,
        "m_per_px": drop.m_per_px, "fps": drop.fps, "surface_y_px": s_row,
        "surface_v_px": surf_v, "rotation_deg": rot,
        "n_grains": int(len(bed.radius)) if bed is not None else 0,
        "pushed_grains": int(moved_ever.sum()) if bed is not None else 0,
        "first_frame_gap_px": gap0 if bed is not None else np.inf,
        **{f"drop_{key}": val for key, val in asdict(drop).items()},
    }
    return frames, truth, info


def render(seed, **overrides):
    """One random drop filmed: ``render_drop(draw(seed))``, with fields of the
    :class:`Drop` replaced by ``overrides`` (the timeline is not drawn again).

    Returns
    -------
    frames, truth, info
        As :func:`render_drop`.
    """
    drop = draw(seed)
    if overrides:
        drop = replace(drop, **overrides)
    return render_drop(drop)


# --------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------


def track_and_judge(drop: Drop):
    """Film a drop, track it as a user would, and judge it; one row (a dict)."""
    t0 = time.perf_counter()
    frames, truth, info = render_drop(drop)
    t_render = time.perf_counter() - t0
    if drop.bit_depth == 12:  # as the camera's file gives it to the tracker
        frames = frames.astype(np.float32) * np.float32(255 / 4095)
    opts = TrackOptions(fps=drop.fps, diameter_m=DIAMETER_M,
                        **({} if drop.bed else {"surface_y_px": info["surface_y_px"]}))
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = track_frames(frames, opts)
    except InputError as exc:
        res = {"ok": False, "flagged": False, "reason": str(exc), "raised": True}
        r = None
    else:
        res = judge(r, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                    v0=drop.v0_m_s, impact_frame=info["impact_frame"],
                    m_per_px=drop.m_per_px, fps=drop.fps, target=drop.target)
    res.update(
        seed=drop.seed, width=drop.width, height=drop.height, px_per_cm=drop.px_per_cm,
        fps=drop.fps, v0=drop.v0_m_s, bed=drop.bed, ordering=drop.ordering,
        level_mode=drop.level_mode, start=drop.start, rotation=drop.rotation_deg,
        bits=drop.bit_depth, noise=drop.noise, exposure=drop.exposure, n_sub=drop.n_sub,
        jpeg=drop.jpeg_quality, vignetting=drop.vignetting, flicker=drop.flicker,
        r_small=drop.r_small, r_large=drop.r_large, target=drop.target, n=drop.n_frames,
        n_grains=info["n_grains"], pushed=info["pushed_grains"],
        gap0_px=info["first_frame_gap_px"],
        surface_true=info["surface_y_px"], render_s=t_render,
        track_s=time.perf_counter() - t0,
        blur_offset_px=float(np.max(np.hypot(truth["x_mean_px"] - truth["x_px"],
                                             truth["y_mean_px"] - truth["y_px"]))),
    )
    if r is not None:
        m = r.meta
        res["surface_found"] = m.get("surface_y_px", np.nan)
        res["surface_row_err"] = m.get("surface_y_px", np.nan) - info["surface_y_px"]
        res["warning_text"] = " | ".join(r.warnings)
    res["outcome"] = outcome(res)
    return res


def _job(seed):
    return track_and_judge(draw(seed))


COLUMNS = ("seed", "outcome", "ok", "flagged", "meets", "gross", "rms_px", "max_px", "target",
           "tracked", "v0_rel", "v0_err_rel", "impact_frames", "impact_tol", "impact_err",
           "scale_rel", "g", "rotation_deg", "rotation_err_deg", "rotation_source",
           "surface_found", "surface_true", "surface_row_err", "flagged_frames", "warnings",
           "width", "height", "px_per_cm",
           "fps", "v0", "bed", "ordering", "level_mode", "start", "rotation", "bits", "noise",
           "exposure", "n_sub", "jpeg", "vignetting", "flicker", "r_small", "r_large", "n",
           "n_grains", "pushed", "gap0_px", "blur_offset_px", "render_s", "track_s", "reason",
           "warning_text")


def tracker_version() -> str:
    """Where the tracker was imported from and a digest of its sources (the code scored)."""
    root = pathlib.Path(tracking.__file__).parent
    digest = hashlib.sha1()
    for f in sorted(root.glob("*.py")):
        digest.update(f.read_bytes())
    return f"{root} sha1:{digest.hexdigest()[:12]}"


def wilson(k, n, z=1.96):
    """The Wilson score interval of a share ``k / n`` (95% for ``z = 1.96``)."""
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return mid - half, mid + half


def table(df):
    """Print the table by outcome of a run's rows, and the share meeting all targets."""
    n = len(df)
    print("| outcome | draws | share |")
    print("|---|---|---|")
    for oc in ("meets all", "flagged", "stopped", "wrong, unflagged"):
        k = int(df["outcome"].eq(oc).sum())
        print(f"| {oc} | {k} | {k / n:.1%} |" if n else f"| {oc} | 0 | - |")
    k = int(df["outcome"].eq("meets all").sum())
    lo, hi = wilson(k, n)
    print(f"\nmeets all: {k} of {n} ({k / max(n, 1):.1%}), 95% Wilson interval "
          f"{lo:.1%} to {hi:.1%}")
    wrong = df[df["outcome"].eq("wrong, unflagged")]
    if len(wrong):
        gross = int(wrong["gross"].astype(str).eq("True").sum())
        print(f"wrong, unflagged: {len(wrong)} ({gross} gross): seeds "
              f"{', '.join(map(str, wrong['seed']))}")


def _line(i, r):
    return (f"{i:4d} seed {r['seed']:5d} {r['width']}x{r['height']} {r['px_per_cm']:5.1f} "
            f"px/cm {r['fps']:6.0f} fps v0 {r['v0']:4.2f} {r['ordering']:9s} "
            f"{r['outcome']:16s} rms {r.get('rms_px', float('nan')):.3f} v0 "
            f"{100 * r.get('v0_rel', float('nan')):+.2f}% imp "
            f"{r.get('impact_frames', float('nan')):+.2f} sc "
            f"{100 * r.get('scale_rel', float('nan')):+.3f}% {str(r['reason'])[:80]}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=120)
    p.add_argument("--seed0", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="draws filmed and tracked at once")
    p.add_argument("--out", default="agg_footage.csv", help="one row per draw")
    p.add_argument("--table-from", metavar="CSV", help="print the table of a run's rows "
                   "and exit")
    args = p.parse_args(argv)
    if args.table_from:
        df = pd.read_csv(args.table_from)
        print(f"{len(df)} draws from {args.table_from}\n")
        return table(df)
    seeds = list(range(args.seed0, args.seed0 + args.draws))
    print(f"tracker {tracker_version()}", flush=True)
    t_all = time.perf_counter()
    pool = (ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("fork"))
            if args.workers > 1 else None)
    done = pool.map(_job, seeds) if pool else map(_job, seeds)
    rows = []
    for i, r in enumerate(done):
        rows.append(r)
        pd.DataFrame([r]).reindex(columns=COLUMNS).to_csv(
            args.out, mode="a" if i else "w", header=not i, index=False)
        print(_line(i + 1, r), flush=True)
    if pool:
        pool.shutdown()
    df = pd.DataFrame(rows).reindex(columns=COLUMNS)
    df.to_csv(args.out, index=False)
    print(f"\nmachine: {platform.processor() or platform.machine()}, {args.workers} "
          f"worker(s), {time.perf_counter() - t_all:.0f} s; one row per draw in {args.out}; "
          f"tracker {tracker_version()}\n")
    table(df)


if __name__ == "__main__":
    main()
