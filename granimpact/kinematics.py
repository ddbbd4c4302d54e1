"""Kinematics of a drop: the free-fall fit, the impact, v0, and smoothed v and a.

Shared by :mod:`tracking` (in the image's frames and pixels) and by the reading
of a lab's own table of depths (:func:`read_measurement`, which :mod:`compare`
uses): one fit and one derivative for both, so that a trajectory measured
elsewhere goes through the path a tracked one does.

Notes
-----
Before impact the projectile falls freely. With ``b(k)`` the depth of its
bottom at sample ``k`` (in the image: the row of its bottom, y down), the fit is

.. math::

    b(k) = c_0 + c_1 k + c_2 k^2 ,

over the samples whose bottom is clear of the surface and after the release
(the samples before the fitted parabola's vertex show the projectile held at
rest and are left out). Impact is where the fitted bottom reaches the surface
``S``: the fractional sample :math:`k_0` with :math:`b(k_0) = S`, between the
last sample before contact and the first after; v0 is the slope there,
:math:`c_1 + 2 c_2 k_0`. With gravity known only :math:`c_0, c_1` are fitted
(:math:`c_2 = g/2`); the free fit's :math:`2 c_2` is then the check of the
units, the rate and the scale. Uncertainties propagate the fit's covariance
and the surface's.

Velocity and acceleration are Savitzky-Golay derivatives (quadratic, window
an option) of the depth ``y_m``, computed separately before and after the
impact and over runs of consecutive samples, so that no window spans the
impact or a gap.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import savgol_coeffs, savgol_filter

from granimpact.constants import G_M_S2
from granimpact.errors import InputError, Note
from granimpact.formats import Trajectory, read_sidecar, read_table, sidecar_path

__all__ = ["FreeFall", "G_TOLERANCE", "LENGTH_UNITS", "TIME_UNITS", "default_savgol_window",
           "fit_free_fall", "parse_units", "read_measurement", "savgol_derivatives",
           "savgol_velocity_errors"]

G_TOLERANCE = 0.05
"""A free fall whose fitted g is further than this (relative) from 9.81 m/s^2, and
by more than 3 sigma, has its rate, scale or units wrong."""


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


def autocorrelation_time(dev) -> float:
    """Integrated autocorrelation time, in samples, of deviations (one curve, or curves as rows).

    The autocorrelation is not centred (a deviation that persists over the curve is
    one number, not many; pass residuals about a fit for the usual centred one) and
    summed while it stays positive (Geyer's initial positive sequence); 1 for white
    noise, the curve's length for a constant offset. The number of consecutive
    samples that count as one independent sample in a mean's error.
    """
    dev = np.atleast_2d(np.asarray(dev, dtype=float))
    c0 = float(np.sum(dev * dev))
    if c0 <= 0:
        return 1.0
    tau = 1.0
    for k in range(1, dev.shape[1]):
        r = float(np.sum(dev[:, :-k] * dev[:, k:])) / c0
        if r <= 0:
            break
        tau += 2.0 * r
    return tau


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
    for s, e, win in _savgol_runs(t, y, window, split_at, polyorder):
        seg = y[s:e]
        v[s:e] = savgol_filter(seg, win, polyorder, deriv=1, delta=dt, mode="interp")
        a[s:e] = savgol_filter(seg, win, polyorder, deriv=2, delta=dt, mode="interp")
    return v, a


def savgol_velocity_errors(t_s, y_m, y_noise_m, *, window, split_at=0.0, polyorder=2):
    """Standard error of :func:`savgol_derivatives`' velocity from independent errors of y.

    The velocity is a linear filter of the depths, ``v_i = sum_j c_ij y_j``, so
    independent errors ``sigma_j`` of the depths give ``sigma_v,i = sqrt(sum_j
    c_ij^2 sigma_j^2)``: the filter's own coefficients, at the window's centre
    and, near a run's ends, at the off-centre positions its ``interp`` mode
    evaluates (:func:`scipy.signal.savgol_coeffs` with ``pos``). An error common
    to every sample (an offset of the surface) does not enter a velocity; give
    only the part that changes from sample to sample.

    Parameters
    ----------
    t_s, y_m : ndarray, shape (n,)
        As for :func:`savgol_derivatives` (NaN in ``y_m`` where not tracked).
    y_noise_m : float or ndarray, shape (n,)
        Standard error of each depth, independent from sample to sample, m.
    window, split_at, polyorder
        As for :func:`savgol_derivatives`.

    Returns
    -------
    ndarray, shape (n,)
        Standard error of v, m/s; NaN where :func:`savgol_derivatives` gives no v.

    Examples
    --------
    Depths with 1 mm of white noise, 1 kHz, an 11-sample window: the central
    velocity's error is ``1e-3 * 1e3 * sqrt(12 / (11 * 120))``, about 0.095 m/s.

    >>> import numpy as np
    >>> t = np.arange(-20, 20) * 1e-3
    >>> err = savgol_velocity_errors(t, np.zeros(40), 1e-3, window=11, split_at=1.0)
    >>> round(float(err[20]), 4)
    0.0953
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_m, float)
    var = np.broadcast_to(np.asarray(y_noise_m, float) ** 2, y.shape)
    out = np.full_like(y, np.nan)
    if len(t) < 2:
        return out
    dt = float(np.median(np.diff(t)))
    for s, e, win in _savgol_runs(t, y, window, split_at, polyorder):
        h = win // 2
        seg = var[s:e]
        n = e - s
        c2 = _velocity_coeffs_squared(win, polyorder, dt)
        # interior: the centred coefficients, slid along the run
        out[s + h:e - h] = np.sqrt(np.convolve(seg, c2[h][::-1], mode="valid"))
        # the ends: the first and last windows' polynomial evaluated off-centre
        out[s:s + h] = np.sqrt(c2[:h] @ seg[:win])
        out[e - h:e] = np.sqrt(c2[win - h:] @ seg[n - win:])
    return out


@functools.lru_cache(maxsize=32)
def _velocity_coeffs_squared(win, polyorder, dt):
    """Squared Savitzky-Golay first-derivative coefficients, one row per position in the
    window (row p: the value at sample p of the window, in dot-product order)."""
    return np.array([savgol_coeffs(win, polyorder, deriv=1, delta=dt, pos=p, use="dot")
                     for p in range(win)]) ** 2


def _savgol_runs(t, y, window, split_at, polyorder):
    """(start, end, window) of each run of tracked samples on one side of ``split_at``.

    Runs are cut at a change of side or a gap; a run shorter than
    ``polyorder + 3`` samples is skipped; the window shrinks (odd) to a short run.
    """
    ok = np.isfinite(y)
    side = t >= split_at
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
        yield int(s), int(e), win


# --- a lab's own table of depths ------------------------------------------------------

LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6}
"""Length units a table of depths may be in (metres per unit)."""

TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
"""Time units a table of depths may be in (seconds per unit)."""

#: Samples whose bottom is within this of the surface are left out of the
#: free-fall fit: the bed's surface is rough on the scale of a grain (4-5 mm),
#: and the first contact may come before the mean surface is reached.
SURFACE_GUARD_M = 1e-3

#: Samples in a row at or below the surface that make the crossing (a noisy depth
#: touches 0 before the projectile reaches it).
_SUSTAINED = 5

#: The unit the free-fall fit of a table works in (the fit's noise floor is
#: 1e-6 of a unit squared: far below any measurement's resolution).
_FIT_UNIT_M = 1e-5

#: Columns a table of depths may hold, by quantity: (name, length power, time power).
_QUANTITIES = {"t": (0, 1), "y": (1, 0), "v": (1, -1), "a": (1, -2)}
_SI = {"t": "t_s", "y": "y_m", "v": "v_m_s", "a": "a_m_s2"}


def parse_units(units) -> tuple[str, str]:
    """``"cm,ms"`` (either order) as ``("cm", "ms")``; ``None`` is ``("m", "s")``.

    Raises
    ------
    InputError
        An unknown unit, two lengths or two times.
    """
    if units is None:
        return "m", "s"
    parts = [u.strip() for u in (units.split(",") if isinstance(units, str) else units)]
    length = [u for u in parts if u in LENGTH_UNITS]
    time = [u for u in parts if u in TIME_UNITS]
    unknown = [u for u in parts if u not in LENGTH_UNITS and u not in TIME_UNITS]
    if unknown or len(length) > 1 or len(time) > 1 or not parts:
        raise InputError(
            f"--units {','.join(parts)}: give one length unit ({', '.join(LENGTH_UNITS)}) and "
            f"one time unit ({', '.join(TIME_UNITS)}), like --units cm,ms.")
    return (length or ["m"])[0], (time or ["s"])[0]


def _suffixed() -> dict[str, str]:
    """Column names that carry their units, to the quantity they hold."""
    out = {}
    for lu in LENGTH_UNITS:
        for tu in TIME_UNITS:
            out.setdefault(f"t_{tu}", "t")
            out.setdefault(f"y_{lu}", "y")
            out.setdefault(f"v_{lu}_{tu}", "v")
            out.setdefault(f"a_{lu}_{tu}2", "a")
    return out


def _factor(name: str, quantity: str, length: str, time: str) -> float:
    """SI per unit of a column: from its name's suffix, or ``length``/``time`` if bare."""
    lp, tp = _QUANTITIES[quantity]
    if name != quantity:  # the name carries the units: t_ms, y_cm, v_cm_s, a_mm_s2
        bits = name.split("_")[1:]
        length = bits[0] if lp else length
        time = (bits[1].rstrip("2") if lp else bits[0]) if tp else time
    return LENGTH_UNITS[length] ** lp * TIME_UNITS[time] ** tp


def _columns(data: pd.DataFrame, where: str, units) -> tuple[dict, str, str]:
    """Which column holds t, y (and v, a, if any), and the units of the bare ones."""
    length, time = parse_units(units)
    known = _suffixed()
    found: dict[str, str] = {}
    for col in data.columns:
        q = col if col in _QUANTITIES else known.get(col)
        if q is None:
            continue
        if q in found:
            raise InputError(f"{where}: columns {found[q]!r} and {col!r} both hold {q}; keep one.")
        found[q] = col
    for q in ("t", "y"):
        if q not in found:
            raise InputError(
                f"{where}: no column of {'times' if q == 't' else 'depths'}: name it {_SI[q]!r} "
                f"(or {q!r} with --units, or with its unit like "
                f"{'t_ms' if q == 't' else 'y_cm'}); columns found: "
                f"{', '.join(map(str, data.columns)) or 'none'}.")
    bare = [c for q, c in found.items() if c == q]
    if units is None and bare:
        raise InputError(
            f"{where}: column {bare[0]!r} carries no unit; pass --units LENGTH,TIME (like "
            "--units cm,ms, or m,s) or name the columns with their units (t_s, y_m).")
    for c in found.values():
        if not np.issubdtype(data[c].dtype, np.number):
            raise InputError(f"{where}: column {c!r} must be numeric, got {data[c].dtype}; "
                             "check the file's delimiter and header.")
    return found, length, time


def _minimal_sidecar(path: Path) -> str:
    return (f"give --v0 M_S, or write {sidecar_path(path).name} beside it holding "
            '{"source": "tracking", "v0_m_s": IMPACT_SPEED_M_S}')


def _best_units(g_fit: float, length: str, time: str) -> str:
    """The units under which a free fall read as ``g_fit`` in (length, time) gives 9.81."""
    best, off = "", math.inf
    for lu, lf in LENGTH_UNITS.items():
        for tu, tf in TIME_UNITS.items():
            g = g_fit * (lf / LENGTH_UNITS[length]) / (tf / TIME_UNITS[time]) ** 2
            if abs(g / G_M_S2 - 1) < off:
                best, off = f"{lu},{tu}", abs(g / G_M_S2 - 1)
    return f"; --units {best} would give {G_M_S2}" if off < G_TOLERANCE else ""


def read_measurement(path, *, units=None, v0_m_s=None, savgol_window=None) -> Trajectory:
    """A lab's own table of depths as a trajectory: ``t`` and ``y``, in any units.

    The table needs a time and a depth column (``y``: the projectile's bottom
    below the initial bed surface, positive downward, the schema's); velocity
    and acceleration columns are kept when present, and derived otherwise by
    :func:`savgol_derivatives`, as tracking derives them. The impact speed is,
    in this order: ``v0_m_s``, the sidecar's ``v0_m_s``, or the free-fall fit
    (:func:`fit_free_fall` with g known, over the samples before the depth
    reaches 0, as tracking fits it; the clock is then put at t = 0 where the
    fit reaches the surface). A free fall long enough to fit g freely checks
    the units: more than 5% (and 3 sigma) off 9.81 m/s^2 stops the reading.

    Parameters
    ----------
    path : str or Path
        A CSV table. Columns ``t_s, y_m`` (SI), or named with their units
        (``t_ms``, ``y_cm``, ``v_cm_s``, ``a_mm_s2``), or bare ``t, y`` (and
        ``v, a``) with ``units`` (columns named with their units ignore it).
        A JSON sidecar of the same stem is read when present (its ``source``
        defaults to ``"tracking"``: a measurement).
    units : str, optional
        The units of bare columns, ``"LENGTH,TIME"`` like ``"cm,ms"``
        (:data:`LENGTH_UNITS`, :data:`TIME_UNITS`).
    v0_m_s : float, optional
        The impact speed, m/s (overrides the sidecar's and the fit).
    savgol_window : int, optional
        Savitzky-Golay window for v and a, samples (default
        :func:`default_savgol_window`: about 10 ms).

    Returns
    -------
    Trajectory
        In SI units; its sidecar says what was read and what derived
        (``measurement``).

    Raises
    ------
    InputError
        A missing or unreadable file, columns that are not a table of depths,
        unknown units, times that do not increase (or are not evenly spaced,
        when v and a must be derived), depths that decrease (heights, not
        depths), no v0 to be had (the message shows the sidecar to write), a
        free fall whose g says the units are wrong.

    Examples
    --------
    A drop filmed at 1 kHz, its depths in cm and its times in ms:

    >>> import tempfile, numpy as np, pandas as pd
    >>> from pathlib import Path
    >>> t = np.arange(-20.0, 60.0)                    # ms
    >>> s = t / 1000
    >>> y = np.where(s < 0, 2.38 * s + 9.81 * s**2 / 2, 2.38 * s - 30 * s**2 / 2) * 100
    >>> path = Path(tempfile.mkdtemp()) / "drop.csv"
    >>> pd.DataFrame({"t": t, "y": y}).to_csv(path, index=False)
    >>> traj = read_measurement(path, units="cm,ms")
    >>> round(traj.v0_m_s, 3), traj.meta["measurement"]["v0_from"]
    (2.38, 'free-fall fit')
    >>> round(float(traj.data["a_m_s2"].iloc[40]), 1)   # the deceleration, m/s^2
    -30.0
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a folder; name the CSV table of the measurement.")
    if not path.exists():
        raise InputError(f"{path}: no such file; pass a CSV table of t and y.")
    table = read_table(path)
    side = sidecar_path(path)
    meta = read_sidecar(side) if side.exists() else {}
    cols, length, time = _columns(table, str(path), units)
    data = pd.DataFrame({_SI[q]: table[c].to_numpy(float) * _factor(c, q, length, time)
                         for q, c in cols.items()})
    extra = [c for c in table.columns if c not in cols.values() and c not in data.columns]
    for c in extra:
        data[c] = table[c].to_numpy()
    t = data["t_s"].to_numpy()
    y = data["y_m"].to_numpy()
    if not np.all(np.isfinite(t)):
        raise InputError(f"{path}: column {cols['t']!r} has missing values; every row needs a "
                         "time.")
    if len(t) < 2 or np.any(np.diff(t) <= 0):
        raise InputError(f"{path}: column {cols['t']!r} must increase strictly (and hold two "
                         "rows at least); sort the rows by time.")
    ok = np.isfinite(y)
    if ok.sum() < 2:
        raise InputError(f"{path}: column {cols['y']!r} holds fewer than two depths.")
    if y[ok][-1] < y[ok][0]:
        raise InputError(
            f"{path}: column {cols['y']!r} decreases over the record ({y[ok][0]:.4g} to "
            f"{y[ok][-1]:.4g} m): y is the depth of the projectile's bottom below the bed "
            "surface, positive downward; give heights negated.")
    if "v" in cols:
        _check_agree(path, t, y, data["v_m_s"].to_numpy(), cols)
    dt = float(np.median(np.diff(t)))
    derive = [q for q in ("v", "a") if q not in cols]
    if derive and np.ptp(np.diff(t)) > 1e-3 * dt:
        raise InputError(
            f"{path}: the times are not evenly spaced (steps from {np.diff(t).min():.4g} to "
            f"{np.diff(t).max():.4g} s), and v and a are derived at one rate; resample the "
            "table, or give v and a columns.")
    note = {"file": path.name, "columns": {_SI[q]: c for q, c in cols.items()},
            "units": f"{length},{time}", "rate_hz": 1.0 / dt}
    if v0_m_s is not None:
        v0, v0_err, how = float(v0_m_s), float("nan"), "given"
        if "v0_m_s" in meta and abs(float(meta["v0_m_s"]) - v0) > 1e-9:
            warnings.warn(Note(f"{path}: v0 = {v0:g} m/s as given, not the sidecar's "
                               f"{float(meta['v0_m_s']):g}"), stacklevel=2)
    elif "v0_m_s" in meta:
        v0, v0_err, how = float(meta["v0_m_s"]), meta.get("v0_err_m_s", float("nan")), "sidecar"
    else:
        v0, v0_err, shift, g_note = _fit_impact(t, y, dt, path, length, time)
        how = "free-fall fit"
        t = t - shift
        data["t_s"] = t
        note.update(t_shift_s=shift, **g_note)
    note["v0_from"] = how
    if derive:
        window = savgol_window or default_savgol_window(1.0 / dt)
        v, a = savgol_derivatives(t, data["y_m"].to_numpy(), window=window, split_at=0.0)
        if "v" in derive:
            data["v_m_s"] = v
        if "a" in derive:
            data["a_m_s2"] = a
        note.update(derived=[_SI[q] for q in derive], savgol_window=int(window),
                    savgol_polyorder=2)
    meta = {"source": "tracking", **meta, "v0_m_s": v0, "v0_err_m_s": v0_err,
            "measurement": note}
    data = data[[*(c for c in ("t_s", "y_m", "v_m_s", "a_m_s2") if c in data.columns),
                 *(c for c in data.columns if c not in ("t_s", "y_m", "v_m_s", "a_m_s2"))]]
    return Trajectory(data=data, meta=meta, name=path.stem)


def _check_agree(path, t, y, v, cols) -> None:
    """A table's depths and velocities in the same units: dy/dt is v, within a factor 2."""
    slope = np.gradient(y, t)
    use = np.isfinite(slope) & np.isfinite(v) & (np.abs(v) > 0.05 * np.nanmax(np.abs(v)))
    if use.sum() < 3:
        return
    ratio = float(np.median(slope[use] / v[use]))
    if not 0.5 < ratio < 2.0:
        raise InputError(
            f"{path}: columns {cols['y']!r} and {cols['v']!r} disagree: the depths change "
            f"{ratio:.3g} times as fast as the velocities say; one of them is in other units "
            "than its name (or --units) says.")


def _fit_impact(t, y, dt, path, length, time):
    """v0, its error, the impact time and the g check, from the free fall of a table."""
    k = (t - t[0]) / dt
    # a noisy depth touches 0 before the projectile does: the crossing is the first
    # sample from which the next few all lie at or below the surface, and the touches
    # before it (within the guard, never fitted) are left out of the search
    below = np.isfinite(y) & (y >= 0)
    run = min(_SUSTAINED, len(y))
    sustained = np.flatnonzero(np.convolve(below, np.ones(run), "valid") == run)
    y = y.copy()
    if sustained.size:
        y[: sustained[0]][below[: sustained[0]]] = np.nan
    b = y / _FIT_UNIT_M
    guard = SURFACE_GUARD_M / _FIT_UNIT_M
    g_unit = G_M_S2 * dt**2 / _FIT_UNIT_M
    known = fit_free_fall(k, b, surface_y_px=0.0, guard_px=guard, g_px_per_frame2=g_unit)
    if not known:
        why = known.reason
        reached = np.flatnonzero(y >= 0)
        n_free = int(np.sum(y[: reached[0] if reached.size else len(y)] < -SURFACE_GUARD_M))
        if n_free < 5:
            why = (f"the record holds {n_free} samples of free fall more than "
                   f"{SURFACE_GUARD_M * 1e3:g} mm above the surface, 5 needed to fit it (y is "
                   "0 at the bed surface, negative above it)")
        raise InputError(f"{path}: no v0 to be had: {why}; {_minimal_sidecar(path)}.")
    out = {}
    free = fit_free_fall(k, b, surface_y_px=0.0, guard_px=guard, min_points=8)
    if free:
        g_fit = free.g_px_per_frame2 * _FIT_UNIT_M / dt**2
        g_err = free.g_px_per_frame2_err * _FIT_UNIT_M / dt**2
        out = {"g_fit_m_s2": g_fit, "g_fit_err_m_s2": g_err}
        if not (abs(g_fit / G_M_S2 - 1) <= G_TOLERANCE or abs(g_fit - G_M_S2) <= 3 * g_err):
            raise InputError(
                f"{path}: the free fall gives g = {g_fit:.3g} +- {g_err:.2g} m/s^2 in the units "
                f"read ({length}, {time}), not {G_M_S2}: the units are wrong"
                f"{_best_units(g_fit, length, time)}, or y is not the depth of a falling "
                "projectile.")
    v0 = known.v0_px_per_frame * _FIT_UNIT_M / dt
    v0_err = known.v0_px_per_frame_err * _FIT_UNIT_M / dt
    return v0, v0_err, float(t[0] + known.impact_frame * dt), out
