"""Synthetic footage of a drop, with a known path: the ground truth for tests.

Like trackpy's ``artificial`` module, this renders images whose answer is
known. A bed of two sizes of grains (0.635 and 0.456 cm, as in Pica Ciamarra
et al., PRL 92, 194301 (2004)) fills the lower part of the frame; a disk of
known diameter, released from rest, falls freely, hits the surface at
``t = 0`` with speed ``v0`` and then decelerates at the paper's constant rate
``a = alpha v0 g`` until it stops after ``1 / (alpha g)``. Grains in its way
are pushed aside, ejecta fly out of the surface at impact, and the crater
closes behind the projectile.

:class:`DropScene` holds everything that is drawn: any grey levels for the
backdrop, the two grain kinds and the projectile (in any order), a marker or
a highlight on the projectile, a lattice or a disordered packing, a camera
rotated by a few degrees, and the camera's defects (motion blur, noise,
flicker, vignetting, an illumination gradient, JPEG compression, 12-bit
output). :func:`random_scene` draws scenes at random over that space, by
category, for the robustness benchmark and its tests. Every disk is drawn
by :mod:`granimpact.drawing`.

The path is exact: :func:`render_drop` returns the true centre of the
projectile at each frame time (the middle of the exposure), the true mean
height of the bed surface, the true impact frame and the scale.

Notes
-----
Kinematics of the bottom of the projectile, depth ``y`` below the surface
(positive downward, along gravity), time ``t`` since impact:

.. math::

    y(t) = v_0 t + g t^2 / 2 \\quad (-v_0/g \\le t < 0), \\qquad
    y(t) = v_0 t - a t^2 / 2 \\quad (0 \\le t \\le v_0 / a),

with :math:`a = \\alpha v_0 g`; before its release at :math:`t = -v_0/g`
and after it stops the projectile is at rest.

The bed's true surface is the mean over the (unrotated) columns of the top
of the union of the grains (the first grain pixel from above, at half
coverage), the same quantity :func:`tracking.calibrate.find_surface`
measures. A rotated camera sees the scene turned by ``rotation_deg`` about
the frame's centre: gravity points along ``(sin, cos)`` of the angle in the
image, and depths are along it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from granimpact.constants import ALPHA_S_PER_CM, D_LARGE_M, D_SMALL_M, G_M_S2
from granimpact.constants import PROJECTILE_DIAMETER_M as _D_PROJ
from granimpact.drawing import draw_disk, draw_disks
from granimpact.errors import InputError
from granimpact.formats import atomic_path
from granimpact.validation import in_range, one_of, positive, whole

_PALETTES = {
    # backdrop (also the gaps between grains), small (grey) grains, large (black) grains,
    # projectile
    "dark": (205.0, 125.0, 30.0, 55.0),
    "bright": (45.0, 120.0, 15.0, 235.0),
}

MARKERS = (None, "dot", "stripe", "highlight")
"""What :attr:`DropScene.marker` can put on the projectile."""


@dataclass(frozen=True)
class DropScene:
    """What :func:`render_drop` draws; every length in pixels unless named.

    Parameters
    ----------
    width_px, height_px : int
        Frame size.
    px_per_cm : float
        Scale, px per cm.
    fps : float
        Recording rate, frames per second.
    v0_m_s : float
        Impact speed, m/s.
    alpha_s_cm : float
        The paper's drag constant, s/cm: deceleration ``a = alpha v0 g``.
    g_m_s2 : float
        Gravity during the free fall, m/s^2.
    diameter_m : float
        Projectile diameter, m (the paper's 4.46 cm).
    t_first_s : float
        Time of frame 0 since impact, s (negative: free fall first).
    n_frames : int
        Number of frames.
    surface_y_px : float
        Nominal bed surface (top of the first grain row), px from the top.
    x_px : float
        Projectile centre x, px.
    drift_px_per_s : float
        Horizontal drift of the projectile, px/s.
    sideways : (float, float)
        The projectile's sideways motion in the bed, as grains push it aside:
        at penetration ``d`` (px, of its bottom below the surface) its centre
        has moved ``a d + b d**2 / d_stop`` px to the right (``d_stop`` the
        depth at which it stops), for ``(a, b)``.
    projectile : {"dark", "bright"}
        Palette when ``levels`` is None: a dark projectile on a light backdrop
        (grains 125 and 30), or a bright one on a dark backdrop.
    levels : (float, float, float, float) or None
        Grey levels (0-255) of the backdrop, the small grains, the large
        grains and the projectile, in any order; None for the palette.
    grains : bool
        Draw the bed (otherwise a plain backdrop).
    packing : {"lattice", "disordered"}
        A jittered triangular lattice, or a disordered packing (a lattice
        jittered by a third of its pitch, with 6% vacancies, relaxed until no
        two grains overlap).
    bed_fill : float
        Lattice spacing of the bed relative to the mean grain diameter
        (1.0 is touching; larger is looser).
    ejecta : int
        Number of grains thrown up at impact.
    closing_s : float or None
        Time constant with which displaced grains slide back, s (None: they
        stay where they were pushed).
    marker : {None, "dot", "stripe", "highlight"}
        A painted dot or a stripe through the centre (which turn with the
        projectile), or a specular highlight (fixed in the image).
    marker_level : float
        Grey level of the dot or stripe, or the highlight's peak added level.
    spin_rad_s : float
        The projectile's rotation during penetration, rad/s.
    rotation_deg : float
        Camera rotation: gravity points along (sin, cos) of it in the image.
    exposure : float
        Exposure as a fraction of the frame interval (0: no motion blur).
    n_sub : int
        Sub-frames averaged over the exposure.
    noise : float
        Standard deviation of additive Gaussian noise, grey levels (8-bit).
    flicker : float
        Relative amplitude of the frame-to-frame illumination (uniform in
        +- flicker).
    vignetting : float
        Relative darkening at the frame corners.
    gradient : (float, float)
        Relative change of the illumination across the frame, left to right
        and top to bottom.
    jpeg_quality : int or None
        JPEG quality (1-100) each frame passes through, or None.
    bit_depth : {8, 12}
        Output depth: uint8, or uint16 with levels to 4095.
    seed : int
        Seed of every random choice (bed, ejecta, noise).
    """

    width_px: int = 640
    height_px: int = 480
    px_per_cm: float = 12.0
    fps: float = 1000.0
    v0_m_s: float = 2.38
    alpha_s_cm: float = ALPHA_S_PER_CM[0]
    g_m_s2: float = G_M_S2
    diameter_m: float = _D_PROJ
    t_first_s: float = -0.0503
    n_frames: int = 260
    surface_y_px: float = 180.0
    x_px: float = 320.37
    drift_px_per_s: float = 0.0
    sideways: tuple = (0.0, 0.0)
    projectile: str = "dark"
    levels: tuple | None = None
    grains: bool = True
    packing: str = "lattice"
    bed_fill: float = 1.08
    ejecta: int = 14
    closing_s: float | None = 0.03
    marker: str | None = None
    marker_level: float = 0.0
    spin_rad_s: float = 0.0
    rotation_deg: float = 0.0
    exposure: float = 0.0
    n_sub: int = 1
    noise: float = 0.0
    flicker: float = 0.0
    vignetting: float = 0.0
    gradient: tuple = (0.0, 0.0)
    jpeg_quality: int | None = None
    bit_depth: int = 8
    seed: int = 0

    def __post_init__(self):
        for name in ("width_px", "height_px", "n_frames", "n_sub"):
            whole(f"DropScene.{name}", getattr(self, name), minimum=1)
        for name in ("px_per_cm", "fps", "diameter_m", "g_m_s2", "v0_m_s"):
            positive(f"DropScene.{name}", getattr(self, name))
        one_of("DropScene.projectile", self.projectile, tuple(_PALETTES))
        one_of("DropScene.packing", self.packing, ("lattice", "disordered"))
        one_of("DropScene.marker", self.marker, MARKERS)
        one_of("DropScene.bit_depth", self.bit_depth, (8, 12))
        in_range("DropScene.exposure", self.exposure, 0.0, 1.0)
        in_range("DropScene.rotation_deg", self.rotation_deg, -45.0, 45.0)
        if self.jpeg_quality is not None:
            in_range("DropScene.jpeg_quality", self.jpeg_quality, 1, 100)
        if len(self.sideways) != 2:
            raise InputError(f"DropScene: `sideways` must be 2 numbers (a, b), got "
                             f"{self.sideways!r}.")
        if self.levels is not None and len(self.levels) != 4:
            raise InputError(f"DropScene: `levels` must be 4 grey levels (backdrop, small, "
                             f"large, projectile), got {self.levels!r}.")

    @property
    def m_per_px(self) -> float:
        return 0.01 / self.px_per_cm

    @property
    def radius_px(self) -> float:
        return 0.5 * self.diameter_m / self.m_per_px

    @property
    def deceleration_m_s2(self) -> float:
        return self.alpha_s_cm * (self.v0_m_s * 100.0) * self.g_m_s2

    @property
    def palette(self):
        """Backdrop, small grains, large grains and projectile grey levels."""
        return tuple(float(v) for v in (self.levels or _PALETTES[self.projectile]))

    def _clock(self, t):
        t = np.asarray(t, dtype=float)
        return np.maximum(t, -self.v0_m_s / self.g_m_s2)

    def bottom_depth_m(self, t):
        """True depth of the projectile's bottom below the surface at time ``t`` (s)."""
        t = self._clock(t)
        a = self.deceleration_m_s2
        tc = np.clip(t, 0.0, self.v0_m_s / a)
        return np.where(t < 0, self.v0_m_s * t + 0.5 * self.g_m_s2 * t**2,
                        self.v0_m_s * tc - 0.5 * a * tc**2)

    def velocity_m_s(self, t):
        t = self._clock(t)
        a = self.deceleration_m_s2
        return np.where(t < 0, self.v0_m_s + self.g_m_s2 * t,
                        np.where(t < self.v0_m_s / a, self.v0_m_s - a * t, 0.0))

    def acceleration_m_s2(self, t):
        t0 = np.asarray(t, dtype=float)
        t = self._clock(t0)
        t_stop = self.v0_m_s / self.deceleration_m_s2
        return np.where(t0 < -self.v0_m_s / self.g_m_s2, 0.0,
                        np.where(t < 0, self.g_m_s2,
                                 np.where(t < t_stop, -self.deceleration_m_s2, 0.0)))


def _make_bed(scene: DropScene, rng, margin=0.0):
    """Grain centres (N, 2) as world (x, y), radii and grey levels."""
    s = scene.px_per_cm
    r_small, r_large = 0.5 * D_SMALL_M * 100 * s, 0.5 * D_LARGE_M * 100 * s
    d_mean = 2 * (0.84 * r_small + 0.16 * r_large)
    pitch = scene.bed_fill * d_mean
    row_h = pitch * np.sqrt(3) / 2
    _, small, large, _ = scene.palette
    disordered = scene.packing == "disordered"
    jitter = (0.33 if disordered else 0.12) * pitch
    xs, ys, rs = [], [], []
    y_row = scene.surface_y_px
    row = 0
    while y_row < scene.height_px + 2 * r_large + margin:
        x = -r_large - margin + (0.5 * pitch if row % 2 else 0.0)
        while x < scene.width_px + r_large + margin:
            r = r_large if rng.random() < 0.16 else r_small
            xs.append(x + rng.uniform(-jitter, jitter))
            # the first row rests its tops on the nominal surface, give or take
            y0 = y_row + r if row == 0 else y_row + r_small
            ys.append(y0 + rng.uniform(-jitter, jitter))
            rs.append(r)
            x += pitch
        y_row += row_h
        row += 1
    p = np.column_stack([xs, ys])
    r = np.array(rs)
    if disordered:
        keep = rng.random(len(r)) > 0.06  # vacancies
        p, r = p[keep], r[keep]
        _relax(p, r)
    colours = np.where(r > 0.5 * (r_small + r_large), large, small)
    return p, r, colours


def _relax(p, r, iterations=30):
    """Push overlapping disks apart (in place) until no two overlap by more than 1%."""
    tree_r = 2 * float(r.max())
    for _ in range(iterations):
        pairs = cKDTree(p).query_pairs(tree_r, output_type="ndarray")
        if not len(pairs):
            return
        i, j = pairs[:, 0], pairs[:, 1]
        d = p[j] - p[i]
        dist = np.hypot(d[:, 0], d[:, 1])
        over = r[i] + r[j] - dist
        hit = over > 0.01 * (r[i] + r[j])
        if not hit.any():
            return
        i, j, d, dist, over = i[hit], j[hit], d[hit], dist[hit], over[hit]
        u = d / np.maximum(dist, 1e-9)[:, None]
        shift = 0.5 * (over + 0.02)[:, None] * u
        np.add.at(p, i, -shift)
        np.add.at(p, j, shift)


def true_surface_px(centres, radii, width_px) -> float:
    """Mean over columns of the top of the union of disks (first grain pixel from above)."""
    cols = np.arange(width_px, dtype=float)
    top = np.full(width_px, np.inf)
    for (xc, yc), r in zip(centres, radii, strict=False):
        lo, hi = int(np.ceil(xc - r)), int(np.floor(xc + r))
        lo, hi = max(lo, 0), min(hi, width_px - 1)
        if hi < lo:
            continue
        dx = cols[lo:hi + 1] - xc
        y = yc - np.sqrt(np.maximum(r * r - dx * dx, 0.0))
        top[lo:hi + 1] = np.minimum(top[lo:hi + 1], y)
    return float(np.mean(top[np.isfinite(top)]))


def _draw_marker(img, scene, cx, cy, radius, angle):
    """The projectile's dot, stripe or highlight, inside its disk only."""
    h, w = img.shape
    x0, x1 = max(int(cx - radius - 1), 0), min(int(cx + radius + 2), w)
    y0, y1 = max(int(cy - radius - 1), 0), min(int(cy + radius + 2), h)
    if x1 <= x0 or y1 <= y0:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    dx, dy = xx - cx, yy - cy
    inside = np.clip(radius - np.hypot(dx, dy) + 0.5, 0.0, 1.0)
    sub = img[y0:y1, x0:x1]
    if scene.marker == "highlight":
        bump = np.exp(-((dx + 0.3 * radius) ** 2 + (dy + 0.3 * radius) ** 2)
                      / (2 * (0.18 * radius) ** 2))
        sub += (scene.marker_level * bump * inside).astype(np.float32)
        return
    if scene.marker == "dot":
        mx, my = 0.45 * radius * math.cos(angle), 0.45 * radius * math.sin(angle)
        cov = np.clip(0.18 * radius - np.hypot(dx - mx, dy - my) + 0.5, 0.0, 1.0)
    else:  # a stripe through the centre
        dist = np.abs(-math.sin(angle) * dx + math.cos(angle) * dy)
        cov = np.clip(0.06 * radius - dist + 0.5, 0.0, 1.0)
    cov = (cov * inside).astype(np.float32)
    sub += (np.float32(scene.marker_level) - sub) * cov


def render_drop(scene: DropScene | None = None, **overrides):
    """Render a drop with a known path.

    Parameters
    ----------
    scene : DropScene, optional
        What to draw; keyword arguments override its fields
        (``render_drop(noise=4.0)``).

    Returns
    -------
    frames : ndarray, shape (n_frames, height_px, width_px), uint8 (uint16 at 12 bits)
        The footage, grey.
    truth : pandas.DataFrame
        One row per frame: ``frame``, ``t_s`` (time since impact, s),
        ``x_px``, ``y_px`` (true centre in the image at the middle of the
        exposure, px), ``y_m`` (true depth of the bottom below the true
        surface, along gravity, m), ``v_m_s``, ``a_m_s2`` (true, downward),
        ``in_view`` (centre inside the frame), ``at_edge`` (disk touches the
        frame edge). ``truth.attrs`` holds ``surface_y_px`` (true mean
        surface, unrotated), ``radius_px``, ``m_per_px``, ``impact_frame``
        (fractional frame of impact), ``fps``, ``v0_m_s``, ``rotation_deg``
        and ``scene`` (the parameters, as a dict).

    Examples
    --------
    >>> frames, truth = render_drop(n_frames=20, width_px=160, height_px=200,
    ...                             px_per_cm=5.0)
    >>> frames.shape
    (20, 200, 160)
    """
    if scene is None:
        scene = DropScene(**overrides)
    elif overrides:
        scene = DropScene(**{**asdict(scene), **overrides})
    rng = np.random.default_rng(scene.seed)
    backdrop, small, large, proj_level = scene.palette
    h, w = scene.height_px, scene.width_px
    radius = scene.radius_px
    mpp = scene.m_per_px
    theta = math.radians(scene.rotation_deg)
    ct, st = math.cos(theta), math.sin(theta)
    cx0, cy0 = (w - 1) / 2.0, (h - 1) / 2.0

    def to_image(p):
        """World (x, y) -> image (x, y): the camera turned about the frame's centre."""
        p = np.asarray(p, dtype=float)
        dx, dy = p[..., 0] - cx0, p[..., 1] - cy0
        return np.stack([cx0 + ct * dx + st * dy, cy0 - st * dx + ct * dy], axis=-1)

    margin = (h + w) * abs(st) + 2.0
    if scene.grains:
        centres, radii, colours = _make_bed(scene, rng, margin)
        surface = true_surface_px(centres, radii, w)
    else:
        centres = np.zeros((0, 2))
        radii = colours = np.zeros(0)
        surface = float(scene.surface_y_px)

    d_stop = scene.v0_m_s**2 / (2 * scene.deceleration_m_s2) / mpp  # px, where it stops

    def centre_at(t):
        y = surface + float(scene.bottom_depth_m(t)) / mpp - radius
        x = scene.x_px + scene.drift_px_per_s * max(t, -scene.v0_m_s / scene.g_m_s2)
        d = max(float(scene.bottom_depth_m(t)), 0.0) / mpp
        x += scene.sideways[0] * d + scene.sideways[1] * d * d / d_stop
        return float(x), float(y)

    # grains the projectile can reach move; the rest is drawn once
    t_stop = scene.v0_m_s / scene.deceleration_m_s2
    _, y_end = centre_at(t_stop)
    d_max = 2 * radii.max() if len(radii) else 0.0
    path_x = [centre_at(t)[0] for t in np.linspace(0.0, t_stop, 65)]
    moving = (
        (centres[:, 0] > min(path_x) - radius - 3 * d_max)
        & (centres[:, 0] < max(path_x) + radius + 3 * d_max)
        & (centres[:, 1] < y_end + radius + 3 * d_max)
    ) if len(radii) else np.zeros(0, bool)
    static = np.full((h, w), backdrop, np.float32)
    draw_disks(static, to_image(centres[~moving]), radii[~moving], colours[~moving])
    p0 = centres[moving].copy()
    p = p0.copy()
    mr, mc = radii[moving], colours[moving]

    # ejecta: thrown from the surface beside the contact point at impact
    n_ej = int(scene.ejecta) if scene.grains else 0
    ej_r = np.where(rng.random(n_ej) < 0.16, 0.5 * D_LARGE_M, 0.5 * D_SMALL_M) * (
        100 * scene.px_per_cm)
    ej_c = np.where(ej_r > 0.3 * scene.px_per_cm, large, small)
    side = np.where(rng.random(n_ej) < 0.5, -1.0, 1.0)
    ej_x0 = scene.x_px + side * radius * rng.uniform(0.5, 1.2, n_ej)
    ej_y0 = np.full(n_ej, surface - 0.6 * scene.px_per_cm)
    speed = scene.v0_m_s * rng.uniform(0.15, 0.5, n_ej) / mpp  # px/s
    angle = np.deg2rad(rng.uniform(20, 70, n_ej))
    ej_vx = side * speed * np.cos(angle)
    ej_vy = -speed * np.sin(angle)
    ej_t0 = rng.uniform(0.0, 0.01, n_ej)
    g_px = scene.g_m_s2 / mpp
    spin0 = rng.uniform(0, 2 * np.pi)

    dt_frame = 1.0 / scene.fps
    n_sub = scene.n_sub if scene.exposure > 0 else 1
    offsets = (
        (np.arange(n_sub) + 0.5) / n_sub - 0.5
    ) * scene.exposure * dt_frame if n_sub > 1 else np.zeros(1)

    yy, xx = np.mgrid[0:h, 0:w]
    rr2 = (((xx - w / 2) / (w / 2)) ** 2 + ((yy - h / 2) / (h / 2)) ** 2) / 2.0
    gx, gy = scene.gradient
    light = ((1.0 - scene.vignetting * rr2) * (1.0 + gx * (xx / w - 0.5))
             * (1.0 + gy * (yy / h - 0.5))).astype(np.float32)
    full = 4095.0 if scene.bit_depth == 12 else 255.0
    depth_scale = np.float32(full / 255.0)

    frames = np.empty((scene.n_frames, h, w), np.uint16 if scene.bit_depth == 12 else np.uint8)
    t_prev = None
    rows = []
    for k in range(scene.n_frames):
        t_k = scene.t_first_s + k * dt_frame
        acc = np.zeros((h, w), np.float32)
        for off in offsets:
            t = t_k + off
            cx, cy = centre_at(t)
            if len(p):
                if scene.closing_s and t_prev is not None and t > 0:
                    relax = 1.0 - np.exp(-max(t - t_prev, 0.0) / scene.closing_s)
                    p += (p0 - p) * relax
                d = p - np.array([cx, cy])
                dist = np.hypot(d[:, 0], d[:, 1])
                reach = radius + mr + 0.4
                push = dist < reach
                if np.any(push):
                    u = d[push] / np.maximum(dist[push], 1e-9)[:, None]
                    p[push] = np.array([cx, cy]) + u * reach[push][:, None]
            t_prev = t
            img = static.copy()
            draw_disks(img, to_image(p), mr, mc)
            if n_ej:
                te = t - ej_t0
                live = te > 0
                ex = ej_x0 + ej_vx * te
                ey = ej_y0 + ej_vy * te + 0.5 * g_px * te**2
                live &= ey < surface - ej_r
                if np.any(live):
                    e = np.column_stack([ex[live], ey[live]])
                    d = e - np.array([cx, cy])
                    dist = np.hypot(d[:, 0], d[:, 1])
                    reach = radius + ej_r[live] + 0.4
                    close = dist < reach
                    e[close] = np.array([cx, cy]) + (
                        d[close] / np.maximum(dist[close], 1e-9)[:, None] * reach[close][:, None])
                    draw_disks(img, to_image(e), ej_r[live], ej_c[live])
            icx, icy = to_image((cx, cy))
            draw_disk(img, icx, icy, radius, proj_level)
            if scene.marker:
                turn = spin0 + scene.spin_rad_s * max(t, 0.0) - theta
                _draw_marker(img, scene, icx, icy, radius, turn)
            acc += img
        img = acc / len(offsets)
        gain = 1.0 + scene.flicker * rng.uniform(-1.0, 1.0)
        img = img * (light * np.float32(gain * depth_scale))
        if scene.noise > 0:
            img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(
                scene.noise * depth_scale)
        out = np.clip(np.rint(img), 0, full)
        if scene.bit_depth == 12:
            frames[k] = out.astype(np.uint16)
        else:
            img8 = out.astype(np.uint8)
            if scene.jpeg_quality is not None:
                ok, buf = cv2.imencode(".jpg", img8,
                                       [cv2.IMWRITE_JPEG_QUALITY, int(scene.jpeg_quality)])
                img8 = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
            frames[k] = img8
        cx, cy = centre_at(t_k)
        icx, icy = to_image((cx, cy))
        rows.append((k, t_k, icx, icy))

    truth = pd.DataFrame(rows, columns=["frame", "t_s", "x_px", "y_px"])
    t = truth["t_s"].to_numpy()
    truth["y_m"] = scene.bottom_depth_m(t)
    truth["v_m_s"] = scene.velocity_m_s(t)
    truth["a_m_s2"] = scene.acceleration_m_s2(t)
    x, y = truth["x_px"].to_numpy(), truth["y_px"].to_numpy()
    truth["in_view"] = (x >= -0.5) & (x <= w - 0.5) & (y >= -0.5) & (y <= h - 0.5)
    truth["at_edge"] = ((x - radius < -0.5) | (x + radius > w - 0.5)
                        | (y - radius < -0.5) | (y + radius > h - 0.5))
    truth.attrs.update(
        surface_y_px=surface, radius_px=radius, m_per_px=mpp,
        impact_frame=-scene.t_first_s * scene.fps, fps=scene.fps, v0_m_s=scene.v0_m_s,
        rotation_deg=scene.rotation_deg, scene=asdict(scene),
    )
    return frames, truth


CATEGORIES = ("clean", "grains", "appearance", "illumination", "defects", "geometry")
"""Categories of :func:`random_scene`, each a region of the space of footage:

- ``clean``: a plain backdrop, no bed drawn (the surface row is given), no
  camera defect: the projectile's own precision;
- ``grains``: a bed (lattice or disordered), ejecta, a closing crater, grey
  levels in any order, no camera defect;
- ``appearance``: as ``grains``, with a projectile between the backdrop's and
  the grains' grey levels or close to one grain kind's, a marker (dot or
  stripe) or a highlight;
- ``illumination``: as ``grains``, with vignetting (corners up to 30% darker),
  a gradient (up to 30% across the frame) and flicker (up to 5%);
- ``defects``: as ``illumination``, with sensor noise, motion blur of up to
  about 6 px and JPEG compression (or 12-bit output with noise);
- ``geometry``: as ``grains``, with the camera rotated by up to 3 degrees and
  light illumination defects.

Every category draws the frame size (320x240 to 1280x1024), the scale (6 to
30 px/cm, a field of view 15 to 60 cm wide), the rate (500 to 10,000 fps,
log-uniform), v0 (0.5 to 4 m/s), the surface's row (35 to 75% down), the
projectile's column and the seed."""

_SIZES = ((320, 240), (640, 480), (800, 600), (1024, 768), (1280, 1024))


def _levels(rng, category):
    """Backdrop, small grains, large grains, projectile: any order, each visible."""
    for _ in range(1000):
        b, g1, g2, p = rng.uniform(15, 240, 4)
        if category == "appearance":
            kind = rng.integers(3)
            lo, hi = sorted((b, max(g1, g2) if b < min(g1, g2) else min(g1, g2)))
            if kind == 0:  # between the backdrop and the grains
                p = rng.uniform(lo, hi)
            elif kind == 1:  # close to one grain kind
                p = (g1 if rng.random() < 0.5 else g2) + rng.uniform(-12, 12)
        if (abs(p - b) >= 30 and max(abs(g1 - b), abs(g2 - b)) >= 40
                and min(abs(g1 - b), abs(g2 - b)) >= 15 and abs(g1 - g2) >= 15
                and max(abs(p - g1), abs(p - g2)) >= 25 and 5 <= p <= 250):
            return float(b), float(g1), float(g2), float(p)
    raise RuntimeError("no grey levels drawn")  # pragma: no cover


def random_scene(seed, category=None, *, max_frames=500) -> DropScene:
    """A drop drawn at random over the space of footage a lab films.

    Parameters
    ----------
    seed : int
        Decides every choice.
    category : str, optional
        One of :data:`CATEGORIES`; None draws one with the seed.
    max_frames : int
        Most frames in the clip (the free fall from release or from above the
        frame, then the penetration, cut to fit).

    Returns
    -------
    DropScene

    Examples
    --------
    >>> s = random_scene(3, "geometry")
    >>> abs(s.rotation_deg) <= 3 and 6 <= s.px_per_cm <= 30
    True
    """
    rng = np.random.default_rng([int(seed), 97])
    if category is None:
        category = CATEGORIES[int(rng.integers(len(CATEGORIES)))]
    one_of("category", category, CATEGORIES)
    diameter_cm = _D_PROJ * 100
    while True:
        w, h = _SIZES[int(rng.integers(len(_SIZES)))]
        ppc = float(np.clip(w / rng.uniform(15, 60), 6, 30))
        d_px = diameter_cm * ppc
        if d_px <= 0.3 * w and h >= 3.2 * d_px:
            break
    fps = float(np.exp(rng.uniform(np.log(500), np.log(10000))))
    v0 = float(rng.uniform(0.5, 4.0))
    surface = float(rng.uniform(0.35, 0.75) * h)
    surface = max(surface, 1.6 * d_px + 10)
    g = G_M_S2
    mpp = 0.01 / ppc
    # the clip starts at release or as the disk enters the frame, at most max_frames/2
    # before impact; the rest is penetration
    t_release = -v0 / g
    drop = (surface + 2.0) * mpp  # the bottom from just above the frame to the surface, m
    t_enter = (-v0 + math.sqrt(v0 * v0 - 2 * g * drop)) / g if v0 * v0 > 2 * g * drop \
        else t_release
    t_first = max(t_release, t_enter, -0.5 * max_frames / fps)
    t_first -= rng.uniform(0, 3) / fps
    n_pre = int(math.ceil(-t_first * fps))
    t_stop = 1.0 / (ALPHA_S_PER_CM[0] * 100 * g)
    n_frames = int(min(max_frames, n_pre + math.ceil(min(t_stop + 0.02, 0.2) * fps)))
    lv = _levels(rng, category)
    kw = dict(width_px=w, height_px=h, px_per_cm=ppc, fps=fps, v0_m_s=v0, t_first_s=t_first,
              n_frames=n_frames, surface_y_px=surface,
              x_px=float(rng.uniform(0.35, 0.65) * w), levels=lv,
              packing="disordered" if rng.random() < 0.5 else "lattice",
              bed_fill=float(rng.uniform(1.02, 1.12)), ejecta=int(rng.integers(0, 30)),
              closing_s=float(rng.uniform(0.01, 0.06)), seed=int(seed))
    if category == "clean":
        kw.update(grains=False, ejecta=0, levels=(lv[0], lv[1], lv[2], lv[3]))
    else:
        # pushed aside by the grains (drawn apart, so the rest of a seed's draw stands)
        kw.update(sideways=tuple(float(v) for v in np.random.default_rng(
            [int(seed), 98]).uniform(-0.15, 0.15, 2)))
    if category == "appearance" and rng.random() < 0.75:
        marker = ("dot", "stripe", "highlight")[int(rng.integers(3))]
        level = float(rng.uniform(30, 60)) if marker == "highlight" else float(
            np.clip(lv[3] + rng.choice([-1, 1]) * rng.uniform(40, 120), 5, 250))
        kw.update(marker=marker, marker_level=level, spin_rad_s=float(rng.uniform(-3, 3)))
    if category in ("illumination", "defects", "geometry"):
        scale = 1.0 if category != "geometry" else 0.4
        kw.update(vignetting=float(rng.uniform(0, 0.3) * scale),
                  gradient=(float(rng.uniform(-0.3, 0.3) * scale),
                            float(rng.uniform(-0.3, 0.3) * scale)),
                  flicker=float(rng.uniform(0, 0.05) * scale))
    if category == "defects":
        speed_px = v0 / mpp / fps  # px per frame at impact
        exposure = float(min(1.0, rng.uniform(0.2, 1.0) * 6.0 / max(speed_px, 1e-6)))
        kw.update(noise=float(rng.uniform(1, 6)), exposure=exposure,
                  n_sub=int(min(8, max(2, math.ceil(exposure * speed_px)))))
        if rng.random() < 0.25:
            kw.update(bit_depth=12)
        else:
            kw.update(jpeg_quality=int(rng.integers(50, 96)))
    if category == "geometry":
        kw.update(rotation_deg=float(rng.uniform(-3, 3)))
    return DropScene(**kw)


def write_video(frames, path, *, fps=30.0, codec="MJPG", quality=None):
    """Write grey frames to a video file with OpenCV.

    Parameters
    ----------
    frames : ndarray, shape (n, height, width), uint8
    path : str or Path
        Output file (``.avi`` for MJPG, ``.mp4`` for mp4v).
    fps : float
        The rate written in the container (a playback rate, like a camera's).
    codec : str
        FourCC code.
    quality : int, optional
        Encoder quality (MJPG: 1-100).
    """
    frames = np.asarray(frames)
    h, w = frames.shape[1:3]
    with atomic_path(path) as tmp:
        vw = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*codec), float(fps), (w, h),
                             isColor=True)
        if not vw.isOpened():
            raise InputError(f"{path}: OpenCV cannot write video with codec {codec!r}.")
        if quality is not None:
            vw.set(cv2.VIDEOWRITER_PROP_QUALITY, float(quality))
        for f in frames:
            vw.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
        vw.release()
    return path


def write_frame_folder(frames, folder, *, ext="png", prefix="frame_"):
    """Write frames as numbered images ``prefix00000.ext`` into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{prefix}{i:05d}.{ext}"), f)
    return folder
