"""Synthetic footage of a drop, with a known path: the ground truth for tests.

Like trackpy's ``artificial`` module, this renders images whose answer is
known. A bed of black (large) and grey (small) disks, as in Fig. 1 of Pica
Ciamarra et al., PRL 92, 194301 (2004), fills the lower part of the frame; a
disk of known diameter falls freely, hits the surface at ``t = 0`` with speed
``v0`` and then decelerates at the paper's constant rate ``a = alpha v0 g``
until it stops after ``1 / (alpha g)``. Grains in its way are pushed aside,
ejecta fly out of the surface at impact, and the crater closes behind the
projectile. Optional camera defects: motion blur (exposure averaged over
sub-frames), Gaussian noise, flicker, vignetting and JPEG compression.

The path is exact: :func:`render_drop` returns the true centre of the
projectile at each frame time (the middle of the exposure), the true mean
height of the bed surface, the true impact frame and the scale.

Notes
-----
Kinematics of the bottom of the projectile, depth ``y`` below the surface
(positive downward), time ``t`` since impact:

.. math::

    y(t) = v_0 t + g t^2 / 2 \\quad (t < 0), \\qquad
    y(t) = v_0 t - a t^2 / 2 \\quad (0 \\le t \\le v_0 / a),

with :math:`a = \\alpha v_0 g` and the projectile at rest afterwards.

The bed's true surface is the mean over the image columns of the top of the
union of the grains (the first grain pixel from above, at half coverage), the
same quantity :func:`tracking.calibrate.find_surface` measures.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from granimpact.errors import InputError

_PALETTES = {
    # backdrop (also the gaps between grains), grey grains, black grains, projectile
    "dark": dict(backdrop=205.0, grey=125.0, black=30.0, projectile=55.0),
    "bright": dict(backdrop=45.0, grey=120.0, black=15.0, projectile=235.0),
}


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
    projectile : {"dark", "bright"}
        Dark projectile on a light backdrop, or bright one on a dark backdrop.
    grains : bool
        Draw the bed (otherwise a plain backdrop).
    bed_fill : float
        Lattice spacing of the bed relative to the mean grain diameter
        (1.0 is touching; larger is looser).
    ejecta : int
        Number of grains thrown up at impact.
    closing_s : float or None
        Time constant with which displaced grains slide back, s (None: they
        stay where they were pushed).
    exposure : float
        Exposure as a fraction of the frame interval (0: no motion blur).
    n_sub : int
        Sub-frames averaged over the exposure.
    noise : float
        Standard deviation of additive Gaussian noise, grey levels.
    flicker : float
        Relative standard deviation of the frame-to-frame illumination.
    vignetting : float
        Relative darkening at the frame corners.
    jpeg_quality : int or None
        JPEG quality (1-100) each frame passes through, or None.
    seed : int
        Seed of every random choice (bed, ejecta, noise).
    """

    width_px: int = 640
    height_px: int = 480
    px_per_cm: float = 12.0
    fps: float = 1000.0
    v0_m_s: float = 2.38
    alpha_s_cm: float = 0.0064
    g_m_s2: float = 9.81
    diameter_m: float = 0.0446
    t_first_s: float = -0.0503
    n_frames: int = 260
    surface_y_px: float = 180.0
    x_px: float = 320.37
    drift_px_per_s: float = 0.0
    projectile: str = "dark"
    grains: bool = True
    bed_fill: float = 1.08
    ejecta: int = 14
    closing_s: float | None = 0.03
    exposure: float = 0.0
    n_sub: int = 1
    noise: float = 0.0
    flicker: float = 0.0
    vignetting: float = 0.0
    jpeg_quality: int | None = None
    seed: int = 0

    def __post_init__(self):
        for name in ("width_px", "height_px", "n_frames", "n_sub"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"DropScene: `{name}` must be >= 1, got {getattr(self, name)}.")
        for name in ("px_per_cm", "fps", "diameter_m", "g_m_s2"):
            if not getattr(self, name) > 0:
                raise InputError(f"DropScene: `{name}` must be > 0, got {getattr(self, name)}.")
        if self.projectile not in _PALETTES:
            raise InputError(
                f"DropScene: `projectile` must be 'dark' or 'bright', got {self.projectile!r}."
            )
        if not 0 <= self.exposure <= 1:
            raise InputError(f"DropScene: `exposure` must be in [0, 1], got {self.exposure}.")
        if self.jpeg_quality is not None and not 1 <= self.jpeg_quality <= 100:
            raise InputError(
                f"DropScene: `jpeg_quality` must be 1-100 or None, got {self.jpeg_quality}."
            )

    @property
    def m_per_px(self) -> float:
        return 0.01 / self.px_per_cm

    @property
    def radius_px(self) -> float:
        return 0.5 * self.diameter_m / self.m_per_px

    @property
    def deceleration_m_s2(self) -> float:
        return self.alpha_s_cm * (self.v0_m_s * 100.0) * self.g_m_s2

    def bottom_depth_m(self, t):
        """True depth of the projectile's bottom below the surface at time ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        a = self.deceleration_m_s2
        t_stop = self.v0_m_s / a
        tc = np.clip(t, 0.0, t_stop)
        return np.where(
            t < 0,
            self.v0_m_s * t + 0.5 * self.g_m_s2 * t**2,
            self.v0_m_s * tc - 0.5 * a * tc**2,
        )

    def velocity_m_s(self, t):
        t = np.asarray(t, dtype=float)
        a = self.deceleration_m_s2
        t_stop = self.v0_m_s / a
        return np.where(t < 0, self.v0_m_s + self.g_m_s2 * t,
                        np.where(t < t_stop, self.v0_m_s - a * t, 0.0))

    def acceleration_m_s2(self, t):
        t = np.asarray(t, dtype=float)
        t_stop = self.v0_m_s / self.deceleration_m_s2
        return np.where(t < 0, self.g_m_s2,
                        np.where(t < t_stop, -self.deceleration_m_s2, 0.0))


def _make_bed(scene: DropScene, rng):
    """Grain centres (N, 2) as (x, y), radii and grey levels on a jittered lattice."""
    s = scene.px_per_cm
    r_small, r_large = 0.5 * 0.456 * s, 0.5 * 0.635 * s
    d_mean = 2 * (0.84 * r_small + 0.16 * r_large)
    pitch = scene.bed_fill * d_mean
    row_h = pitch * np.sqrt(3) / 2
    pal = _PALETTES[scene.projectile]
    xs, ys, rs, cs = [], [], [], []
    y_row = scene.surface_y_px
    row = 0
    while y_row < scene.height_px + 2 * r_large:
        x = -r_large + (0.5 * pitch if row % 2 else 0.0)
        while x < scene.width_px + r_large:
            large = rng.random() < 0.16
            r = r_large if large else r_small
            jitter = 0.12 * pitch
            xs.append(x + rng.uniform(-jitter, jitter))
            # the first row rests its tops on the nominal surface, give or take
            y0 = y_row + r if row == 0 else y_row + r_small
            ys.append(y0 + rng.uniform(-jitter, jitter))
            rs.append(r)
            cs.append(pal["black"] if large else pal["grey"])
            x += pitch
        y_row += row_h
        row += 1
    return np.column_stack([xs, ys]), np.array(rs), np.array(cs)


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


def _draw_disks(img, centres, radii, colours):
    """Paint disks into ``img`` in order, each with exact-to-0.01-px anti-aliasing.

    A pixel's coverage is ``clip(r - d + 1/2, 0, 1)`` with ``d`` the distance
    from its centre to the disk's; this keeps each disk's centre, radius and
    top exactly where they are meant to be (OpenCV's anti-aliased circles come
    out about 0.4 px too large).
    """
    if len(radii) == 0:
        return
    centres = np.asarray(centres, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    colours = np.asarray(colours, dtype=np.float32)
    h, w = img.shape
    half = int(np.ceil(radii.max())) + 1
    size = 2 * half + 1
    ix = np.floor(centres[:, 0]).astype(int)
    iy = np.floor(centres[:, 1]).astype(int)
    off = np.arange(-half, half + 1, dtype=np.float64)
    dx = off[None, None, :] + (ix - centres[:, 0])[:, None, None]
    dy = off[None, :, None] + (iy - centres[:, 1])[:, None, None]
    cov = np.clip(radii[:, None, None] - np.sqrt(dx * dx + dy * dy) + 0.5, 0.0, 1.0)
    cov = cov.astype(np.float32)
    pad = np.pad(img, half + 1, mode="edge") if img.ndim == 2 else None
    ox = ix - half + half + 1
    oy = iy - half + half + 1
    keep = (ox > -size) & (oy > -size) & (ox < w + 2 * half + 2) & (oy < h + 2 * half + 2)
    ph, pw = pad.shape
    for i in np.flatnonzero(keep).tolist():
        x0, y0 = int(ox[i]), int(oy[i])
        if x0 < 0 or y0 < 0 or x0 + size > pw or y0 + size > ph:
            continue
        c = cov[i]
        sl = pad[y0:y0 + size, x0:x0 + size]
        sl += (colours[i] - sl) * c
    img[...] = pad[half + 1:half + 1 + h, half + 1:half + 1 + w]


def _draw_projectile(img, cx, cy, radius, level):
    """Composite an anti-aliased disk (coverage by distance to the edge) into ``img``."""
    h, w = img.shape
    x0, x1 = max(int(np.floor(cx - radius - 2)), 0), min(int(np.ceil(cx + radius + 2)) + 1, w)
    y0, y1 = max(int(np.floor(cy - radius - 2)), 0), min(int(np.ceil(cy + radius + 2)) + 1, h)
    if x1 <= x0 or y1 <= y0:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(xx - cx, yy - cy)
    cov = np.clip(radius - d + 0.5, 0.0, 1.0)
    sub = img[y0:y1, x0:x1]
    sub *= 1.0 - cov
    sub += level * cov


def render_drop(scene: DropScene | None = None, **overrides):
    """Render a drop with a known path.

    Parameters
    ----------
    scene : DropScene, optional
        What to draw; keyword arguments override its fields
        (``render_drop(noise=4.0)``).

    Returns
    -------
    frames : ndarray, shape (n_frames, height_px, width_px), uint8
        The footage, grey.
    truth : pandas.DataFrame
        One row per frame: ``frame``, ``t_s`` (time since impact, s),
        ``x_px``, ``y_px`` (true centre at the middle of the exposure, px),
        ``y_m`` (true depth of the bottom below the true surface, m),
        ``v_m_s``, ``a_m_s2`` (true, downward), ``in_view`` (centre inside the
        frame), ``at_edge`` (disk touches the frame edge). ``truth.attrs``
        holds ``surface_y_px`` (true mean surface), ``radius_px``,
        ``m_per_px``, ``impact_frame`` (fractional frame of impact), ``fps``,
        ``v0_m_s`` and ``scene`` (the parameters, as a dict).

    Example
    -------
    >>> frames, truth = render_drop(n_frames=20, width_px=160, height_px=200,
    ...                             px_per_cm=5.0)
    >>> frames.shape
    (20, 200, 160)
    """
    import cv2

    if scene is None:
        scene = DropScene(**overrides)
    elif overrides:
        scene = DropScene(**{**asdict(scene), **overrides})
    rng = np.random.default_rng(scene.seed)
    pal = _PALETTES[scene.projectile]
    h, w = scene.height_px, scene.width_px
    radius = scene.radius_px
    mpp = scene.m_per_px

    if scene.grains:
        centres, radii, colours = _make_bed(scene, rng)
        surface = true_surface_px(centres, radii, w)
    else:
        centres = np.zeros((0, 2))
        radii = colours = np.zeros(0)
        surface = float(scene.surface_y_px)

    def centre_at(t):
        y = surface + scene.bottom_depth_m(t) / mpp - radius
        x = scene.x_px + scene.drift_px_per_s * t
        return x, y

    # grains the projectile can reach move; the rest is drawn once
    t_stop = scene.v0_m_s / scene.deceleration_m_s2
    _, y_end = centre_at(t_stop)
    d_max = 2 * radii.max() if len(radii) else 0.0
    moving = (
        (np.abs(centres[:, 0] - scene.x_px) < radius + 3 * d_max)
        & (centres[:, 1] < y_end + radius + 3 * d_max)
    ) if len(radii) else np.zeros(0, bool)
    static = np.full((h, w), pal["backdrop"], np.float32)
    _draw_disks(static, centres[~moving], radii[~moving], colours[~moving])
    p0 = centres[moving].copy()
    p = p0.copy()
    mr, mc = radii[moving], colours[moving]

    # ejecta: thrown from the surface beside the contact point at impact
    n_ej = int(scene.ejecta) if scene.grains else 0
    ej_r = np.where(rng.random(n_ej) < 0.16, 0.5 * 0.635, 0.5 * 0.456) * scene.px_per_cm
    ej_c = np.where(ej_r > 0.3 * scene.px_per_cm, pal["black"], pal["grey"])
    side = np.where(rng.random(n_ej) < 0.5, -1.0, 1.0)
    ej_x0 = scene.x_px + side * radius * rng.uniform(0.5, 1.2, n_ej)
    ej_y0 = np.full(n_ej, surface - 0.6 * scene.px_per_cm)
    speed = scene.v0_m_s * rng.uniform(0.15, 0.5, n_ej) / mpp  # px/s
    angle = np.deg2rad(rng.uniform(20, 70, n_ej))
    ej_vx = side * speed * np.cos(angle)
    ej_vy = -speed * np.sin(angle)
    ej_t0 = rng.uniform(0.0, 0.01, n_ej)
    g_px = scene.g_m_s2 / mpp

    dt_frame = 1.0 / scene.fps
    n_sub = scene.n_sub if scene.exposure > 0 else 1
    offsets = (
        (np.arange(n_sub) + 0.5) / n_sub - 0.5
    ) * scene.exposure * dt_frame if n_sub > 1 else np.zeros(1)

    yy, xx = np.mgrid[0:h, 0:w]
    rr = np.hypot((xx - w / 2) / (w / 2), (yy - h / 2) / (h / 2)) / np.sqrt(2)
    vignette = (1.0 - scene.vignetting * rr**2).astype(np.float32)

    frames = np.empty((scene.n_frames, h, w), np.uint8)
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
            _draw_disks(img, p, mr, mc)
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
                    _draw_disks(img, e, ej_r[live], ej_c[live])
            _draw_projectile(img, cx, cy, radius, pal["projectile"])
            acc += img
        img = acc / len(offsets)
        gain = 1.0 + scene.flicker * rng.standard_normal()
        img = img * vignette * gain
        if scene.noise > 0:
            img = img + rng.normal(0.0, scene.noise, img.shape).astype(np.float32)
        img8 = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        if scene.jpeg_quality is not None:
            ok, buf = cv2.imencode(".jpg", img8, [cv2.IMWRITE_JPEG_QUALITY, scene.jpeg_quality])
            img8 = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
        frames[k] = img8
        cx, cy = centre_at(t_k)
        rows.append((k, t_k, cx, cy))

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
        scene=asdict(scene),
    )
    return frames, truth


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
    import cv2

    from granimpact.formats import atomic_path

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
    from pathlib import Path

    import cv2

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"{prefix}{i:05d}.{ext}"), f)
    return folder
