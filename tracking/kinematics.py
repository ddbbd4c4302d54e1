"""Impact and kinematics: free-fall fit, impact time, v0, smoothed v and a.

Notes
-----
Before impact the projectile falls freely. With ``b(k)`` the image row of its
bottom (centre row plus radius) in frame ``k``, the fit is

.. math::

    b(k) = c_0 + c_1 k + c_2 k^2 ,

over the frames whose bottom is clear of the surface and after the release
(the frames before the fitted parabola's vertex show the projectile held at
rest and are left out). The fitted gravity is
:math:`g = 2 c_2 \\, s \\, f^2` (``s`` metres per pixel, ``f`` frames per
second), a check of the scale and the rate: more than 5% off 9.81 m/s^2 means
a wrong ``fps`` or scale. Impact is where the fitted bottom reaches the
surface row ``S``: the fractional frame :math:`k_0` with
:math:`b(k_0) = S`, between the last frame before contact and the first
after. Then :math:`t = (k - k_0) / f` and
:math:`v_0 = (c_1 + 2 c_2 k_0) s f`. Uncertainties propagate the fit's
covariance, the surface's and the scale's.

In a camera turned by an angle :math:`\\theta`, gravity points along
:math:`\\hat g = (\\sin\\theta, \\cos\\theta)` in the image (x right, y down);
:func:`gravity_angle` measures it from the free fall and every depth is
taken along it.

Velocity and acceleration are Savitzky-Golay derivatives (quadratic, window
an option) of the depth ``y_m``, computed separately before and after the
impact and over runs of consecutive tracked frames, so that no window spans
the impact or a gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import savgol_filter


@dataclass(frozen=True)
class FreeFall:
    """Result of :func:`fit_free_fall`; false (``bool(r) is False``) when no fit was made.

    Attributes
    ----------
    ok : bool
    reason : str
        Why no fit was made.
    impact_frame, impact_frame_err : float
        Fractional frame index of impact and its standard error.
    v0_px_per_frame, v0_px_per_frame_err : float
    g_px_per_frame2 : float
        ``2 c2``.
    coef : ndarray, shape (3,)
        ``c0, c1, c2`` about ``k_ref``.
    cov : ndarray, shape (3, 3)
    k_ref : float
    frames : ndarray
        Frames used.
    rms_px : float
        Residual RMS, px.
    """

    ok: bool
    reason: str = ""
    impact_frame: float = float("nan")
    impact_frame_err: float = float("nan")
    v0_px_per_frame: float = float("nan")
    v0_px_per_frame_err: float = float("nan")
    g_px_per_frame2: float = float("nan")
    g_px_per_frame2_err: float = float("nan")
    coef: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    cov: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    k_ref: float = 0.0
    frames: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    rms_px: float = float("nan")

    def __bool__(self):
        return self.ok


def fit_free_fall(frames, bottom_px, *, surface_y_px, surface_err_px=0.0, guard_px=2.0,
                  min_points=5, g_px_per_frame2=None):
    """Fit the free fall before impact and find the impact frame.

    Parameters
    ----------
    frames : array_like of int
        Frame indices of the tracked frames.
    bottom_px : array_like of float
        Image row of the projectile's bottom in those frames, px (y down).
    surface_y_px : float
        Image row of the initial bed surface, px.
    surface_err_px : float
        Standard error of ``surface_y_px``, px.
    guard_px : float
        Frames whose bottom is within this of the surface (or below it) are
        left out of the free-fall fit.
    min_points : int
        Fewest frames a fit needs.
    g_px_per_frame2 : float, optional
        Gravity in px/frame^2, when known: then only ``c0`` and ``c1`` are
        fitted (``c2 = g / 2``), which gives v0 and the impact far more
        precisely over a short fall; ``g_px_per_frame2`` of the result is the
        one given, with no error.

    Returns
    -------
    FreeFall
        False with a reason when the projectile never reaches the surface or
        too few free-fall frames were tracked.
    """
    k = np.asarray(frames, dtype=float)
    b = np.asarray(bottom_px, dtype=float)
    good = np.isfinite(b)
    k, b = k[good], b[good]
    if len(k) == 0:
        return FreeFall(ok=False, reason="no frame was tracked")
    reached = b >= surface_y_px
    if not np.any(reached):
        return FreeFall(
            ok=False,
            reason=(f"the projectile never reaches the bed: its lowest bottom is at row "
                    f"{b.max():.1f} px, above the surface at {surface_y_px:.1f} px; check "
                    "--surface-y-px or film the whole drop"),
        )
    k_first_in = k[np.argmax(reached)]
    pre = (b < surface_y_px - guard_px) & (k < k_first_in)
    if pre.sum() < min_points:
        return FreeFall(
            ok=False,
            reason=(f"only {int(pre.sum())} tracked frames of free fall before impact, "
                    f"{min_points} needed to fit it; start the recording earlier"),
        )
    kp, bp = k[pre], b[pre]
    k_ref = float(kp[-1])
    for _ in range(3):
        x = kp - k_ref
        A = np.column_stack([np.ones_like(x), x, x * x])
        coef, *_ = np.linalg.lstsq(A, bp, rcond=None)
        # a drop from rest: frames before the release (the parabola's vertex) are the
        # projectile held still, not free fall
        vertex = -coef[1] / (2 * coef[2]) if coef[2] > 0 else -np.inf
        later = x > vertex + 1.0
        if later.all() or later.sum() < min_points:
            break
        kp, bp = kp[later], bp[later]
    x = kp - k_ref
    if g_px_per_frame2 is None:
        A = np.column_stack([np.ones_like(x), x, x * x])
        coef, *_ = np.linalg.lstsq(A, bp, rcond=None)
        res = bp - A @ coef
        dof = max(len(bp) - 3, 1)
        s2 = max(float(res @ res) / dof, 1e-6)
        cov = s2 * np.linalg.inv(A.T @ A)
    else:
        half_g = 0.5 * float(g_px_per_frame2)
        A = np.column_stack([np.ones_like(x), x])
        c01, *_ = np.linalg.lstsq(A, bp - half_g * x * x, rcond=None)
        coef = np.array([c01[0], c01[1], half_g])
        res = bp - half_g * x * x - A @ c01
        dof = max(len(bp) - 2, 1)
        s2 = max(float(res @ res) / dof, 1e-6)
        cov = np.zeros((3, 3))
        cov[:2, :2] = s2 * np.linalg.inv(A.T @ A)
    c0, c1, c2 = coef
    # root of c0 + c1 x + c2 x^2 = S nearest the last free-fall frame, moving forward
    roots = np.roots([c2, c1, c0 - surface_y_px]) if abs(c2) > 1e-12 else np.array(
        [(surface_y_px - c0) / c1])
    roots = np.real(roots[np.abs(np.imag(roots)) < 1e-9])
    roots = roots[roots >= -1e-9]
    x_last_pre = 0.0
    x_first_in = k_first_in - k_ref
    cand = roots[(roots >= x_last_pre - 0.5) & (roots <= x_first_in + 1.0)]
    if len(cand) == 0:
        return FreeFall(
            ok=False,
            reason=("the free-fall fit does not reach the surface between the last frame "
                    "above it and the first below it; the projectile was lost near impact"),
            coef=coef, cov=cov, k_ref=k_ref, frames=kp.astype(int),
        )
    x0 = float(cand.min())
    slope = c1 + 2 * c2 * x0
    if slope <= 0:
        return FreeFall(ok=False, reason="the projectile is not falling before impact",
                        coef=coef, cov=cov, k_ref=k_ref, frames=kp.astype(int))
    # d x0 / d c  and  d x0 / d S from c0 + c1 x0 + c2 x0^2 = S
    dx_dc = -np.array([1.0, x0, x0 * x0]) / slope
    dx_ds = 1.0 / slope
    var_x = float(dx_dc @ cov @ dx_dc) + (dx_ds * surface_err_px) ** 2
    # v0 = c1 + 2 c2 x0
    dv_dc = np.array([0.0, 1.0, 2 * x0]) + 2 * c2 * dx_dc
    var_v = float(dv_dc @ cov @ dv_dc) + (2 * c2 * dx_ds * surface_err_px) ** 2
    return FreeFall(
        ok=True, impact_frame=k_ref + x0, impact_frame_err=float(np.sqrt(var_x)),
        v0_px_per_frame=float(slope), v0_px_per_frame_err=float(np.sqrt(var_v)),
        g_px_per_frame2=float(2 * c2), g_px_per_frame2_err=float(2 * np.sqrt(cov[2, 2])),
        coef=coef, cov=cov, k_ref=k_ref, frames=kp.astype(int),
        rms_px=float(np.sqrt(np.mean(res**2))),
    )


def default_savgol_window(fps):
    """The default Savitzky-Golay window: about 10 ms of frames, odd, at least 7."""
    n = int(round(0.01 * fps))
    n = max(n, 7)
    return n if n % 2 else n + 1


def savgol_derivatives(t_s, y_m, *, window, split_at=0.0, polyorder=2):
    """Velocity and acceleration by Savitzky-Golay, never across ``split_at`` or a gap.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Times of consecutive frames (equally spaced), s.
    y_m : ndarray, shape (n,)
        Depth, m; NaN where not tracked.
    window : int
        Window length, frames (odd, > polyorder).
    split_at : float
        Time of impact, s: the two sides are smoothed separately.
    polyorder : int

    Returns
    -------
    v, a : ndarray, shape (n,)
        dy/dt (m/s) and d2y/dt2 (m/s^2); NaN where a run of tracked frames is
        shorter than ``polyorder + 3``.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_m, float)
    v = np.full_like(y, np.nan)
    a = np.full_like(y, np.nan)
    if len(t) < 2:
        return v, a
    dt = float(np.median(np.diff(t)))
    ok = np.isfinite(y)
    side = t >= split_at
    # run boundaries: a change of side, or a gap
    brk = np.flatnonzero((ok[1:] != ok[:-1]) | (side[1:] != side[:-1])) + 1
    starts = np.concatenate([[0], brk])
    ends = np.concatenate([brk, [len(t)]])
    for s, e in zip(starts, ends, strict=False):
        if not ok[s]:
            continue
        n = e - s
        win = min(int(window), n if n % 2 else n - 1)
        if win < polyorder + 3:
            continue
        seg = y[s:e]
        v[s:e] = savgol_filter(seg, win, polyorder, deriv=1, delta=dt, mode="interp")
        a[s:e] = savgol_filter(seg, win, polyorder, deriv=2, delta=dt, mode="interp")
    return v, a


@dataclass(frozen=True)
class Gravity:
    """Gravity's direction in the image, measured from the free fall.

    Attributes
    ----------
    angle_deg : float
        The angle used, degrees: gravity's unit vector in the image (x right,
        y down) is ``(sin, cos)`` of it, so a positive angle means gravity
        points to the right of the image's down.
    angle_err_deg : float
    source : {"acceleration", "path", "given", "none"}
        Which estimate was used.
    acceleration_deg, acceleration_err_deg : float
        From the direction of the fitted acceleration (x and y fitted
        separately with parabolas).
    path_deg, path_err_deg : float
        From the direction of the path (a drop from rest falls along gravity).
    n_frames : int
    """

    angle_deg: float
    angle_err_deg: float
    source: str
    acceleration_deg: float = float("nan")
    acceleration_err_deg: float = float("nan")
    path_deg: float = float("nan")
    path_err_deg: float = float("nan")
    n_frames: int = 0

    def unit(self):
        """``(sin, cos)`` of the angle: gravity's unit vector in image (x, y)."""
        a = math.radians(self.angle_deg)
        return math.sin(a), math.cos(a)


def gravity_angle(frames, x_px, y_px, *, min_points=8, acceleration_err_deg=0.25):
    """Gravity's direction in the image from the free-fall positions.

    Parameters
    ----------
    frames : array_like of int
        Free-fall frames.
    x_px, y_px : array_like of float
        Centre in those frames, px.
    min_points : int
        Fewest frames to measure anything (else the angle is 0, source "none").
    acceleration_err_deg : float
        The acceleration's direction is used when its standard error is below
        this, degrees; otherwise the path's.

    Returns
    -------
    Gravity

    Notes
    -----
    The angle is :math:`\\theta = \\operatorname{atan2}(a_x, a_y)`: the
    projectile accelerates along gravity, so the fitted acceleration's
    direction is gravity's whatever the launch. Over a short fall it is
    imprecise; the direction of the path itself is precise, and is gravity's
    for a projectile released from rest (the usual drop), so it is used then.
    Both are reported.
    """
    k = np.asarray(frames, float)
    x = np.asarray(x_px, float)
    y = np.asarray(y_px, float)
    ok = np.isfinite(x) & np.isfinite(y)
    k, x, y = k[ok], x[ok], y[ok]
    if len(k) < min_points or np.ptp(y) < 3.0:
        return Gravity(0.0, float("nan"), "none", n_frames=int(len(k)))
    kc = k - k.mean()
    A = np.column_stack([np.ones_like(kc), kc, kc * kc])
    cx, rx, *_ = np.linalg.lstsq(A, x, rcond=None)
    cy, ry, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = max(len(k) - 3, 1)
    inv = np.linalg.inv(A.T @ A)
    sx = math.sqrt(max(float(rx[0]) if len(rx) else 0.0, 1e-12) / dof * inv[2, 2])
    sy = math.sqrt(max(float(ry[0]) if len(ry) else 0.0, 1e-12) / dof * inv[2, 2])
    ax, ay = float(cx[2]), float(cy[2])
    acc = math.degrees(math.atan2(ax, ay))
    acc_err = math.degrees(math.hypot(ay * sx, ax * sy) / max(ax * ax + ay * ay, 1e-30))
    # the path's direction: total least squares through the positions
    pts = np.column_stack([x - x.mean(), y - y.mean()])
    _, sv, vt = np.linalg.svd(pts, full_matrices=False)
    ux, uy = vt[0]
    if uy < 0:
        ux, uy = -ux, -uy
    path = math.degrees(math.atan2(ux, uy))
    spread = float(sv[1]) / math.sqrt(max(len(k) - 2, 1))
    length = max(float(np.ptp(pts @ vt[0])), 1e-9)
    path_err = math.degrees(spread / length * math.sqrt(12.0 / len(k)))
    if acc_err < acceleration_err_deg:
        angle, err, source = acc, acc_err, "acceleration"
    else:
        angle, err, source = path, path_err, "path"
    return Gravity(angle, err, source, acceleration_deg=acc, acceleration_err_deg=acc_err,
                   path_deg=path, path_err_deg=path_err, n_frames=int(len(k)))
