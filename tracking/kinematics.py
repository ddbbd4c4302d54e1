"""Impact and kinematics in the image: gravity's direction from the free fall.

The free-fall fit, the impact time, v0 and the Savitzky-Golay derivatives are
:mod:`granimpact.kinematics`, shared with :mod:`compare`'s reading of a lab's
own ``t, y`` tables; they are re-exported here. In the image, with ``b(k)``
the row of the projectile's bottom in frame ``k`` and ``S`` the surface row,
:func:`fit_free_fall` is called with the frames and rows, and the fitted
gravity :math:`g = 2 c_2 \\, s \\, f^2` (``s`` metres per pixel, ``f``
frames per second) checks the scale and the rate: more than 5% off 9.81
m/s^2 means a wrong ``fps`` or scale. Then :math:`t = (k - k_0) / f` and
:math:`v_0 = (c_1 + 2 c_2 k_0) s f`.

In a camera turned by an angle :math:`\\theta`, gravity points along
:math:`\\hat g = (\\sin\\theta, \\cos\\theta)` in the image (x right, y down);
:func:`gravity_angle` measures it from the free fall and every depth is
taken along it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granimpact.kinematics import (
    FreeFall,
    default_savgol_window,
    fit_free_fall,
    savgol_derivatives,
)

__all__ = ["POSITION_BIAS_PX", "FreeFall", "Gravity", "default_savgol_window", "fit_free_fall",
           "gravity_angle", "savgol_derivatives"]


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


POSITION_BIAS_PX = 0.005
"""Least smooth bias of the centre over a fall, px, that the residuals of a fit do not show
(the refinement's pixel phase, the backdrop and the light drifting along the path): it
enters the errors of gravity's direction (:func:`gravity_angle`), with the positions' own
scatter where that is larger."""


def gravity_angle(frames, x_px, y_px, *, min_points=8, acceleration_err_deg=0.25,
                  bias_px=POSITION_BIAS_PX):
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
    bias_px : float
        The least smooth bias of the positions over the fall that the fits'
        residuals do not show, px; both errors hold it, or the positions'
        scatter about the fit where that is larger (Notes).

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

    Each error is the fit's, from its residuals, and a bias's: a position
    off by ``b`` px in a way that changes smoothly over the fall moves the
    path's direction by ``b / L`` (``L`` the path's length, px) and the
    acceleration's by ``b / D``, with ``D = c_2 (n / 2)^2`` the parabola's
    sagitta over the ``n`` frames' span (how far the fall departs from
    uniform motion, px). ``b`` is ``bias_px`` and the positions' scatter
    about the fit (each axis its own) together: what moves one frame's
    centre, the noise in the levels that set its edge and the backdrop's
    model, is partly shared by its neighbours along the path. The residuals
    alone stated the acceleration's direction too precisely: on footage
    drawn by Agg (``benchmarks/agg_footage.py``, seeds 0-239) it was more
    than twice its error off in 16% of the draws, up to 0.36 degree against
    0.13 stated; with 0.005 px, in 1%, but on a held-out draw with noise
    (seed 3221: a scatter of 0.02 px, a sagitta of 3.5 px) 0.39 degree off
    against 0.10, which put its impact 2.45 frames late with nothing said;
    with the scatter too, in none of those 240 nor of 300 robustness draws.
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
    # the fit's error of each quadratic coefficient, and the bias's: b px bent over the
    # span's half (n / 2 frames) as a parabola is a coefficient of b / (n / 2)^2
    half2 = max(float(np.ptp(k)) / 2.0, 1.0) ** 2
    scatter_x = math.sqrt(max(float(rx[0]) if len(rx) else 0.0, 1e-12) / dof)
    scatter_y = math.sqrt(max(float(ry[0]) if len(ry) else 0.0, 1e-12) / dof)
    sx = math.hypot(scatter_x * math.sqrt(inv[2, 2]), math.hypot(bias_px, scatter_x) / half2)
    sy = math.hypot(scatter_y * math.sqrt(inv[2, 2]), math.hypot(bias_px, scatter_y) / half2)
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
    path_err = math.degrees(math.hypot(spread * math.sqrt(12.0 / len(k)),
                                       math.hypot(bias_px, spread)) / length)
    if acc_err < acceleration_err_deg:
        angle, err, source = acc, acc_err, "acceleration"
    else:
        angle, err, source = path, path_err, "path"
    return Gravity(angle, err, source, acceleration_deg=acc, acceleration_err_deg=acc_err,
                   path_deg=path, path_err_deg=path_err, n_frames=int(len(k)))
