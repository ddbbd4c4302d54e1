"""The paper's fits of the projectile's motion, and force laws beyond it.

Pica Ciamarra et al. (PRL 92, 194301, 2004) find that in the penetration
regime y(t) is a parabola and v(t) a line: the mean deceleration is constant,
and proportional to the impact speed, ``a = alpha v0 g`` with
``alpha = 0.0064 +- 0.0001 s/cm``, so every projectile stops after
``1/(alpha g) ~ 0.15 s``. This module fits those, tests whether a(t) is
really flat in the window, measures each run's stopping time and depth, and
fits two later force laws to the same runs, compared by AIC:

- Katsuragi and Durian (Nature Physics 3, 420, 2007): ``m z'' = m g - m z'^2/d1 - k z``
- Poncelet: ``m z'' = m g - b z'^2 - f0``

Sign convention: the trajectory columns are positive downward, so a slowing
projectile has ``a_m_s2 < 0``; every *deceleration* here (``decel_m_s2``,
and ``a`` of ``a = alpha v0 g``) is the paper's a_y, positive when it slows.
Every result is a :class:`~compare._result.FitResult` stating its window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import integrate, optimize, stats

from compare import _checks as chk
from compare._result import FitResult
from compare.regimes import Regimes, find_regimes
from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from granimpact.formats import as_table

_MIN_POINTS = 8


def _window(data: pd.DataFrame, window_s) -> pd.DataFrame:
    lo, hi = window_s
    t = data["t_s"].to_numpy(float)
    return data[(t >= lo) & (t <= hi)]


def _resolve_window(traj, regimes, window_s) -> tuple[tuple[float, float] | None, str]:
    """The penetration window to use: explicit, from ``regimes``, or the paper's."""
    if window_s is not None:
        return chk.window("window_s", window_s, "Give the window in s, like (0.02, 0.15)."), ""
    reg = regimes if isinstance(regimes, Regimes) else find_regimes(traj)
    if not reg.ok:
        return None, reg.reason
    return reg.penetration_window_s, ""


def _ols(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Least squares with the usual covariance s^2 (X^T X)^-1."""
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    dof = len(y) - X.shape[1]
    s2 = float(resid @ resid) / dof if dof > 0 else math.nan
    cov = s2 * np.linalg.pinv(X.T @ X)
    return coef, cov, s2, dof


@dataclass(frozen=True)
class PenetrationFit:
    """The penetration-regime fits of one trajectory.

    Attributes
    ----------
    parabola : FitResult
        ``y = y_c + v_c tau - decel tau^2 / 2`` with ``tau = t - t_c`` (window
        centre); params ``decel_m_s2``, ``v_c_m_s``, ``y_c_m``, errors from least squares.
    line : FitResult
        ``v = v_c - decel tau``; params ``decel_m_s2``, ``v_c_m_s``.
    flatness : FitResult
        Deceleration in ``n_blocks`` consecutive blocks, and a line through
        them: params ``decel_m_s2`` (mean of blocks), ``slope_m_s3``,
        ``relative_change`` (over the window); stats ``p_value`` (two-sided,
        slope = 0), ``flat`` (p > 0.05), ``block_t_s``, ``block_decel_m_s2``.
    """

    parabola: FitResult
    line: FitResult
    flatness: FitResult

    def __bool__(self) -> bool:
        return self.parabola.ok

    @property
    def window_s(self):
        return self.parabola.window

    @property
    def decel_m_s2(self) -> float:
        """Mean deceleration (parabola fit), m/s^2, positive when slowing."""
        return self.parabola.get("decel_m_s2")

    @property
    def decel_err_m_s2(self) -> float:
        """Its standard error from the window's higher polynomial modes
        (``parabola.stats["decel_mode_err_m_s2"]``), which counts the drag's
        correlated fluctuations as well as the tracking noise; the
        least-squares error when the window is too short for the modes."""
        e = self.parabola.stats.get("decel_mode_err_m_s2", math.nan) if self else math.nan
        return e if np.isfinite(e) else self.parabola.err("decel_m_s2")

    @property
    def reason(self) -> str:
        return self.parabola.reason


def fit_penetration(traj, *, regimes: Regimes | None = None, window_s=None,
                    n_blocks: int = 8, n_modes: int = 4) -> PenetrationFit:
    """Fit the penetration regime: parabola y(t), line v(t), and a flatness test of a(t).

    Parameters
    ----------
    traj : Trajectory, Run or pandas.DataFrame
        Columns ``t_s``, ``y_m``, ``v_m_s`` (SI, positive downward).
    regimes : Regimes, optional, keyword-only
        Boundaries from :func:`~compare.regimes.find_regimes`; by default
        found with the paper's defaults (0.02-0.15 s).
    window_s : (float, float), optional, keyword-only
        Explicit window, s; overrides ``regimes``.
    n_blocks : int, keyword-only
        Blocks for the flatness test.
    n_modes : int, keyword-only
        Polynomial modes above the parabola (degrees 3 to ``2 + n_modes``)
        that measure the noise for the error of the mean deceleration.

    Returns
    -------
    PenetrationFit
        Three :class:`FitResult`; all false with the reason when there is no
        penetration window.

    Notes
    -----
    The paper's claim is that the mean acceleration is constant. The
    flatness test fits v(t) by a line in each of ``n_blocks`` consecutive
    blocks of the window, and a line ``decel(t) = d0 + s t`` through the
    block decelerations; ``p_value`` is the two-sided Student t probability
    of ``s`` under ``s = 0`` with ``n_blocks - 2`` degrees of freedom.
    Blocks, not samples, because the drag fluctuates with an f^-2 spectrum:
    neighbouring samples of a(t) are strongly correlated and a per-sample
    test would call every real trajectory non-flat.

    The error of the mean deceleration counts two noises: white noise in y
    (tracking) and stationary fluctuations of the drag, which y integrates
    twice. The estimate is linear in y, ``decel = w^T y``, and ``w``
    annihilates constants and lines, so it is also a weighted sum of the
    divided second differences of y, ``decel = sum_i u_i a_i`` with
    ``D2^T u = w`` (exact, any sampling). Its variance is::

        var = sigma_y^2 |w|^2 + q u^T G u

    with ``sigma_y^2`` the white variance of y, ``q`` the drag's
    fluctuation intensity at the window's scales (one-sided PSD ``2 q`` of
    a(t); stats ``drag_psd_m2_s4_per_hz``) and ``G`` the Gram matrix of the
    hat functions through which the second differences sample a(t): ``q u^T
    G u`` is the variance for fluctuations whose memory is short against
    the window. ``sigma_y^2`` comes from the third differences of y
    (stats ``noise_y_m``), where drag enters only at order dt^4. ``q``
    comes from the modes the parabola leaves: the projections ``c_k`` of y
    on the discrete orthonormal polynomials of degree 3 to ``2 + n_modes``
    have zero mean under a constant deceleration and variance
    ``sigma_y^2 + q g_k``, with ``g_k`` the same form for that mode; ``q``
    is their maximum-likelihood fit (``q >= 0``). The modes probe scales
    of T/3 to T/6 (T the window), so the error assumes drag memory shorter
    than that; with longer memory no single window can tell drift from
    noise.

    Measured on 400 synthetic runs per case at v0 = 2.38 m/s, window
    0.02-0.15 s (``benchmarks/accuracy_compare.py``), the median quoted
    error over the rms scatter between realizations is 1.05 for 1000 fps
    tracking with 1e-5 m of white noise in y; 1.01 for drag fluctuations
    (f^-2 above a 15 Hz corner, rms 1 m/s^2) at 10 kHz, 0.93 at 100 kHz,
    1.01 for f^-2.1; and 0.97 for noise and drag at 2000 fps. The
    delete-one-block jackknife of the y parabola quoted before gave 1.50,
    0.61, 0.59, 0.61 and 0.64: near right for tracking noise, but 1.6
    times too small under drag fluctuations, because blocks of y share the
    integrated drag (least squares: 0.97, and 0.01-0.03 under drag).
    Batch means over 6 blocks of ``u_i a_i`` (lag-1 cross terms included)
    fail both ways: white noise in y enters adjacent blocks of second
    differences with large opposite terms, which leaves an error 48 times
    too large for tracking noise, and with so few blocks the subtracted
    mean makes it 0.5-0.7 of the truth under drag.

    Examples
    --------
    A projectile entering at 2.38 m/s that slows at the paper's alpha v0 g:

    >>> import numpy as np, pandas as pd
    >>> from granimpact import constants as C
    >>> decel = C.ALPHA_S_PER_CM[0] * 100 * 2.38 * C.G_M_S2      # alpha in s/m
    >>> t = np.arange(0, 0.2, 1e-3)
    >>> traj = pd.DataFrame({"t_s": t, "y_m": 2.38 * t - decel * t**2 / 2,
    ...                      "v_m_s": 2.38 - decel * t})
    >>> pen = fit_penetration(traj, window_s=(C.IMPACT_END_S, C.COLLAPSE_S))
    >>> round(decel, 3), round(float(pen.decel_m_s2), 3), pen.flatness.stats["flat"]
    (14.943, 14.943, True)
    """
    n_blocks = V.whole("n_blocks", n_blocks, "8 is the default.", minimum=3)
    n_modes = V.whole("n_modes", n_modes, "4 (degrees 3-6) is the default.", minimum=1)
    data, name = as_table(traj)
    win, why = _resolve_window(traj, regimes, window_s)
    names = ("parabola y(t)", "line v(t)", "flatness of a(t)")
    if win is None:
        return PenetrationFit(*(FitResult.failed(n, why) for n in names))
    d = _window(data, win)
    d = d[np.isfinite(d["y_m"]) & np.isfinite(d["v_m_s"])]
    n = len(d)
    if n < _MIN_POINTS:
        why = (f"no penetration window: only {n} points between {win[0]:.4g} and "
               f"{win[1]:.4g} s in {name} (need {_MIN_POINTS})")
        return PenetrationFit(*(FitResult.failed(x, why, window=win, n=n) for x in names))
    t = d["t_s"].to_numpy(float)
    tc = 0.5 * (t[0] + t[-1])
    tau = t - tc
    y = d["y_m"].to_numpy(float)
    v = d["v_m_s"].to_numpy(float)
    X = np.column_stack([np.ones_like(tau), tau, tau**2])
    c, cov, s2, _ = _ols(X, y)
    w = -2 * np.linalg.pinv(X)[2]  # decel = w^T y
    mode = _decel_mode_error(t, y, w, n_modes=n_modes)
    parabola = FitResult(
        name="parabola y(t)", ok=True, window=win, n=n,
        params={"decel_m_s2": -2 * c[2], "v_c_m_s": c[1], "y_c_m": c[0], "t_c_s": tc},
        errors={"decel_m_s2": 2 * math.sqrt(cov[2, 2]), "v_c_m_s": math.sqrt(cov[1, 1]),
                "y_c_m": math.sqrt(cov[0, 0])},
        stats={"rms_residual_m": math.sqrt(s2), **mode},
    )
    X = np.column_stack([np.ones_like(tau), tau])
    c, cov, s2, _ = _ols(X, v)
    line = FitResult(
        name="line v(t)", ok=True, window=win, n=n,
        params={"decel_m_s2": -c[1], "v_c_m_s": c[0], "t_c_s": tc},
        errors={"decel_m_s2": math.sqrt(cov[1, 1]), "v_c_m_s": math.sqrt(cov[0, 0])},
        stats={"rms_residual_m_s": math.sqrt(s2)},
    )
    flatness = _flatness(t, v, win, n_blocks)
    return PenetrationFit(parabola, line, flatness)


# --- the error of the mean deceleration -------------------------------------------------

def _second_differences(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Divided second differences ``a_i = 2 [s_i - s_(i-1)] / (t_(i+1) - t_(i-1))``,
    ``s_i`` the slope between samples i and i+1; shape (n - 2,), any sampling."""
    h = np.diff(t)
    return 2 * np.diff(np.diff(y) / h) / (h[:-1] + h[1:])


def _second_difference_weights(t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The weights ``u`` (shape (n - 2,)) with ``u^T a = w^T y`` for every y.

    Solves ``D2^T u = w`` for the operator of :func:`_second_differences`
    by two cumulative sums (O(n)); ``w`` must annihilate constants and lines
    (``sum w = 0``, ``w^T t = 0``), as the weights of a curvature do. Raises
    ``ValueError`` if the identity does not hold to round-off.
    """
    h = np.diff(t)
    q = -np.cumsum(w)[:-1]                              # weights on the slopes
    m = np.concatenate([[0.0], -np.cumsum(q * h)])      # u_i c_i, zero at both ends
    c = 2 / (h[:-1] + h[1:])
    u = m[1:-1] / c
    resid = max(abs(m[-1]) / (float(np.abs(m).max()) or 1.0),
                abs(float(np.sum(w))) / (float(np.abs(w).sum()) or 1.0))
    if not resid < 1e-9:
        raise ValueError(f"D2^T u = w left a relative residual {resid:.2g}: w does not "
                         "annihilate constants and lines")
    return u


def _hat_gram_form(t: np.ndarray, u: np.ndarray) -> float:
    """``u^T G u``: the variance of ``u^T a`` per unit drag intensity.

    The divided second difference ``a_i`` is the mean of a(t) under a hat of
    unit area on ``[t_(i-1), t_(i+1)]``; for fluctuations of a with
    covariance ``q delta(tau)`` the variance of ``u^T a`` is ``q`` times the
    Gram form of those hats (tridiagonal).
    """
    h = np.diff(t)
    span = h[:-1] + h[1:]
    c = 2 / span
    return float(np.sum(u**2 * c**2 * span / 3)
                 + np.sum(u[:-1] * u[1:] * c[:-1] * c[1:] * h[1:-1] / 3))


def _white_noise_variance(t: np.ndarray, y: np.ndarray) -> float:
    """Variance of white noise in y from its third differences (drag enters as dt^4)."""
    idx = np.arange(len(t) - 3)[:, None] + np.arange(4)[None, :]
    tt = t[idx]
    lam = np.empty_like(tt)
    for j in range(4):
        lam[:, j] = 1 / np.prod([tt[:, j] - tt[:, k] for k in range(4) if k != j], axis=0)
    z = np.sum(lam * y[idx], axis=1)
    return float(np.sum(z**2) / np.sum(lam**2))


def _decel_mode_error(t: np.ndarray, y: np.ndarray, w: np.ndarray, *, n_modes: int) -> dict:
    """The error of ``decel = w^T y`` for white noise in y plus drag fluctuations.

    See the Notes of :func:`fit_penetration`. Returns the stats
    ``decel_mode_err_m_s2`` (NaN when the window has too few points for the
    modes), ``n_modes``, ``noise_y_m`` and ``drag_psd_m2_s4_per_hz``.
    """
    out = {"decel_mode_err_m_s2": math.nan, "n_modes": n_modes, "noise_y_m": math.nan,
           "drag_psd_m2_s4_per_hz": math.nan}
    kmax = 2 + n_modes
    if len(t) < max(2 * (kmax + 1), 12):
        return out
    x = 2 * (t - 0.5 * (t[0] + t[-1])) / (t[-1] - t[0])
    basis, _ = np.linalg.qr(np.polynomial.legendre.legvander(x, kmax))
    modes = basis[:, 3:]
    c2 = (modes.T @ y) ** 2
    g = np.array([_hat_gram_form(t, _second_difference_weights(t, m)) for m in modes.T])
    s2 = _white_noise_variance(t, y)
    # Maximum likelihood of q in c_k ~ N(0, s2 + q g_k), q >= 0 (Fisher scoring).
    q = max(0.0, float(np.sum((c2 - s2) * g) / np.sum(g * g)))
    floor = 1e-12 * float(np.max(c2)) + 1e-300
    for _ in range(20):
        v = np.maximum(s2 + q * g, floor)
        step = float(np.sum(g * (c2 - v) / v**2) / np.sum(g * g / v**2))
        q_new = max(0.0, q + step)
        if abs(q_new - q) <= 1e-10 * max(q, floor):
            q = q_new
            break
        q = q_new
    var = s2 * float(w @ w) + q * _hat_gram_form(t, _second_difference_weights(t, w))
    out.update(decel_mode_err_m_s2=math.sqrt(var), noise_y_m=math.sqrt(s2),
               drag_psd_m2_s4_per_hz=2 * q)
    return out


def _flatness(t, v, win, n_blocks) -> FitResult:
    edges = np.linspace(win[0], win[1], n_blocks + 1)
    bt, bd = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (t >= lo) & (t <= hi)
        if m.sum() < 3:
            continue
        slope = np.polyfit(t[m], v[m], 1)[0]
        bt.append(t[m].mean())
        bd.append(-slope)
    bt, bd = np.array(bt), np.array(bd)
    if len(bt) < 3:
        return FitResult.failed(
            "flatness of a(t)", f"too few points for {n_blocks} blocks of at least 3 samples "
            f"in {win[0]:.4g}-{win[1]:.4g} s", window=win, n=len(t))
    X = np.column_stack([np.ones_like(bt), bt - bt.mean()])
    c, cov, _, dof = _ols(X, bd)
    se = math.sqrt(cov[1, 1]) if dof > 0 else math.nan
    tstat = c[1] / se if se > 0 else math.inf * np.sign(c[1])
    p = float(2 * stats.t.sf(abs(tstat), dof)) if dof > 0 and np.isfinite(tstat) else math.nan
    mean = float(bd.mean())
    span = win[1] - win[0]
    return FitResult(
        name="flatness of a(t)", ok=True, window=win, n=len(t),
        params={"decel_m_s2": mean, "slope_m_s3": c[1],
                "relative_change": c[1] * span / mean if mean else math.nan},
        errors={"decel_m_s2": float(bd.std(ddof=1) / math.sqrt(len(bd))), "slope_m_s3": se},
        stats={"p_value": p, "flat": bool(p > 0.05) if np.isfinite(p) else False,
               "n_blocks": len(bt), "block_t_s": bt.tolist(), "block_decel_m_s2": bd.tolist()},
    )


def fit_alpha(v0_m_s, decel_m_s2, decel_err_m_s2=None, *, g_m_s2: float = C.G_M_S2
              ) -> FitResult:
    """Fit ``a = alpha v0 g`` through the origin across runs.

    Parameters
    ----------
    v0_m_s : array_like, shape (n,)
        Impact speeds, m/s.
    decel_m_s2 : array_like, shape (n,)
        Mean decelerations in the penetration window, m/s^2 (positive).
    decel_err_m_s2 : array_like, shape (n,), optional
        Their standard errors; weights ``1/err^2`` when given.
    g_m_s2 : float, keyword-only
        Gravity, m/s^2.

    Returns
    -------
    FitResult
        params ``alpha_s_per_m``, ``alpha_s_per_cm`` (the paper's unit) and
        ``t_stop_s = 1/(alpha g)``, each with its error; window is the range
        of v0 (``window_unit="m/s"``). False with the reason for fewer than
        one usable run.

    Notes
    -----
    Weighted least squares through the origin: ``alpha g = sum(w v0 a) /
    sum(w v0^2)``. Its error is ``sqrt(chi2_red / sum(w v0^2)) / g`` with
    ``chi2_red`` floored at 1 (errors never shrink below what the runs'
    own errors give); without errors, the residual scatter sets it. The
    paper: ``alpha = 0.0064 +- 0.0001 s/cm``, ``1/(alpha g) ~ 0.15 s``.

    Examples
    --------
    >>> fit = fit_alpha([1.12, 2.38], [7.03, 14.94], [0.2, 0.3])
    >>> round(fit["alpha_s_per_cm"], 4), round(fit["t_stop_s"], 3)
    (0.0064, 0.159)
    """
    x = chk.floats("v0_m_s", v0_m_s, "Give the impact speeds in m/s.")
    y = chk.floats("decel_m_s2", decel_m_s2, "Give the decelerations in m/s^2.")
    g_m_s2 = V.positive("g_m_s2", g_m_s2, "Give gravity in m/s^2.")
    if x.shape != y.shape:
        raise InputError(f"`v0_m_s` and `decel_m_s2` must have the same length, got "
                         f"{x.size} and {y.size}.")
    if decel_err_m_s2 is None:
        e = np.ones_like(x)
        weighted = False
    else:
        e = chk.floats("decel_err_m_s2", decel_err_m_s2, "Give their errors in m/s^2.")
        if e.shape != x.shape:
            raise InputError(f"`decel_err_m_s2` must have {x.size} values, got {e.size}.")
        weighted = True
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(e) & (e > 0) & (x > 0)
    x, y, e = x[ok], y[ok], e[ok]
    n = len(x)
    if n == 0:
        return FitResult.failed("alpha: a = alpha v0 g", "no run has a penetration fit",
                                window_unit="m/s")
    w = 1 / e**2
    sxx = float(np.sum(w * x * x))
    k = float(np.sum(w * x * y)) / sxx
    resid = y - k * x
    chi2 = float(np.sum(w * resid**2))
    if weighted:
        scale = max(chi2 / (n - 1), 1.0) if n > 1 else 1.0
        k_err = math.sqrt(scale / sxx)
    elif n > 1:
        k_err = math.sqrt(chi2 / (n - 1) / sxx)
    else:
        k_err = math.nan
    alpha = k / g_m_s2
    alpha_err = k_err / g_m_s2
    t_stop = 1 / (alpha * g_m_s2) if alpha > 0 else math.nan
    return FitResult(
        name="alpha: a = alpha v0 g", ok=True, window=(float(x.min()), float(x.max())),
        window_unit="m/s", n=n,
        params={"alpha_s_per_m": alpha, "alpha_s_per_cm": alpha / 100, "t_stop_s": t_stop},
        errors={"alpha_s_per_m": alpha_err, "alpha_s_per_cm": alpha_err / 100,
                "t_stop_s": t_stop * alpha_err / alpha if alpha > 0 else math.nan},
        stats={"chi2": chi2, "dof": n - 1, "weighted": weighted, "g_m_s2": g_m_s2},
    )


def stopping_time(traj, *, v_frac: float = 0.05, smooth_s: float = 0.005) -> FitResult:
    """A run's measured stopping time and penetration depth.

    Parameters
    ----------
    traj : Trajectory or Run
        Needs ``t_s``, ``y_m``, ``v_m_s`` and the sidecar's ``v0_m_s``.
    v_frac : float, keyword-only
        The projectile counts as stopped when v (smoothed) first falls below
        ``v_frac * v0`` after impact.
    smooth_s : float, keyword-only
        Running-median window for v, s (tracking noise).

    Returns
    -------
    FitResult
        params ``t_stop_s`` (interpolated crossing) and ``depth_m`` (y then);
        stats ``final_depth_m`` (y at the record's end). False with the
        reason if v never falls that low in the record.
    """
    v_frac = V.in_range("v_frac", v_frac, 0, 1, "0.05 is the default.", closed=False)
    smooth_s = V.positive("smooth_s", smooth_s, "Give the running median's window in s.")
    data, name = as_table(traj)
    v0 = float(traj.v0_m_s) if hasattr(traj, "v0_m_s") else float(data["v_m_s"].iloc[0])
    d = data[data["t_s"] >= 0]
    d = d[np.isfinite(d["v_m_s"]) & np.isfinite(d["y_m"])]
    if len(d) < 3:
        return FitResult.failed("stopping time", f"no impact: fewer than 3 points after "
                                f"impact in {name}")
    t = d["t_s"].to_numpy(float)
    dt = float(np.median(np.diff(t)))
    k = max(1, int(round(smooth_s / dt)) | 1)
    vs = pd.Series(d["v_m_s"].to_numpy(float)).rolling(k, center=True, min_periods=1).median()
    vs = vs.to_numpy()
    thr = v_frac * v0
    below = np.nonzero(vs < thr)[0]
    y = d["y_m"].to_numpy(float)
    win = (float(t[0]), float(t[-1]))
    if len(below) == 0:
        return FitResult.failed(
            "stopping time", f"the projectile never slowed below {v_frac:g} v0 = {thr:.3g} m/s "
            f"before the record ends at {t[-1]:.4g} s", window=win, n=len(t))
    i = int(below[0])
    if i == 0:
        ts, ys = t[0], y[0]
    else:
        f = (vs[i - 1] - thr) / (vs[i - 1] - vs[i])
        ts = t[i - 1] + f * (t[i] - t[i - 1])
        ys = y[i - 1] + f * (y[i] - y[i - 1])
    return FitResult(
        name="stopping time", ok=True, window=win, n=len(t),
        params={"t_stop_s": float(ts), "depth_m": float(ys)},
        errors={"t_stop_s": dt},
        stats={"final_depth_m": float(y[-1]), "v_frac": v_frac},
    )


def fit_depth_vs_v0(v0_m_s, depth_m) -> FitResult:
    """Penetration depth against impact speed: a line through the origin.

    The paper: since the deceleration is ``alpha v0 g``, the depth grows
    linearly with v0. Returns params ``slope_s`` (m per m/s) with its error.
    """
    x = chk.floats("v0_m_s", v0_m_s, "Give the impact speeds in m/s.")
    y = chk.floats("depth_m", depth_m, "Give the depths in m.")
    if x.shape != y.shape:
        raise InputError(f"`v0_m_s` and `depth_m` must have the same length, got "
                         f"{x.size} and {y.size}.")
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2:
        return FitResult.failed("depth against v0", f"needs at least 2 runs with a measured "
                                f"depth, got {len(x)}", window_unit="m/s", n=len(x))
    k = float(x @ y / (x @ x))
    r = y - k * x
    err = math.sqrt(float(r @ r) / (len(x) - 1) / float(x @ x))
    return FitResult(name="depth against v0", ok=True, window=(float(x.min()), float(x.max())),
                     window_unit="m/s", n=len(x), params={"slope_s": k}, errors={"slope_s": err})


def mean_force(traj, *, window_s=C.FORCE_WINDOW_S, mass_kg: float | None = None,
               g_m_s2: float = C.G_M_S2) -> FitResult:
    """Mean vertical force of the grains on the projectile over a window.

    Uses the ``F_N`` column (simulation); without it, ``m (g - a)`` from the
    acceleration and the projectile's mass (``mass_kg`` or the sidecar's
    ``projectile_mass_kg``). The paper: 0.57 N over 0.100-0.108 s at v0 =
    238 cm/s (its Fig. 4). The error is the scatter of 4 sub-window means
    over 2.

    Returns
    -------
    FitResult
        params ``F_N``; stats ``method`` (``"F_N"`` or ``"m(g-a)"``).
    """
    lo, hi = chk.window("window_s", window_s, "Give the window in s, like (0.1, 0.108).")
    mass_kg = chk.maybe(V.positive, "mass_kg", mass_kg, "Give the projectile's mass in kg.")
    g_m_s2 = V.positive("g_m_s2", g_m_s2, "Give gravity in m/s^2.")
    data, name = as_table(traj)
    d = _window(data, (lo, hi))
    if len(d) < 4:
        return FitResult.failed("mean force", f"only {len(d)} points in {lo:g}-{hi:g} s",
                                window=(lo, hi), n=len(d))
    if "F_N" in d.columns and np.isfinite(d["F_N"]).all():
        f = d["F_N"].to_numpy(float)
        method = "F_N"
    else:
        meta = getattr(traj, "meta", {}) or {}
        m = mass_kg if mass_kg is not None else meta.get("projectile_mass_kg")
        if m is None:
            return FitResult.failed(
                "mean force", "no F_N column and no projectile mass (pass mass_kg)",
                window=(lo, hi), n=len(d))
        f = float(m) * (g_m_s2 - d["a_m_s2"].to_numpy(float))
        method = "m(g-a)"
    parts = [p.mean() for p in np.array_split(f, 4)]
    return FitResult(name="mean force", ok=True, window=(lo, hi), n=len(f),
                     params={"F_N": float(f.mean())},
                     errors={"F_N": float(np.std(parts, ddof=1) / 2)}, stats={"method": method})


# --- force laws beyond the paper -------------------------------------------------------

def _rhs_kd(g):
    def f(_t, s, c, kappa):
        return [s[1], g - c * s[1] ** 2 - kappa * s[0]]
    return f


def _rhs_poncelet(g):
    def f(_t, s, c, f0):
        return [s[1], g - c * s[1] ** 2 - f0]
    return f


def _integrate(rhs, tau, y0, u0, p):
    sol = integrate.solve_ivp(rhs, (0.0, tau[-1]), [y0, u0], t_eval=tau, args=tuple(p),
                              rtol=1e-8, atol=1e-11, method="RK45")
    if not sol.success or sol.y.shape[1] != len(tau):
        return np.full_like(tau, np.nan)
    return sol.y[0]


def fit_force_laws(traj, *, regimes: Regimes | None = None, window_s=None,
                   g_m_s2: float = C.G_M_S2, max_points: int = 600) -> dict[str, FitResult]:
    """Fit constant deceleration, Katsuragi-Durian and Poncelet laws to y(t); compare by AIC.

    Parameters
    ----------
    traj : Trajectory or Run
        Columns ``t_s``, ``y_m``, ``v_m_s``.
    regimes, window_s : keyword-only
        The window, as for :func:`fit_penetration` (default: the paper's 0.02-0.15 s).
    g_m_s2 : float, keyword-only
    max_points : int, keyword-only
        The window is subsampled evenly to at most this many points.

    Returns
    -------
    dict of str -> FitResult
        Keys ``"constant"``, ``"Katsuragi-Durian"``, ``"Poncelet"``. params:
        constant ``decel_m_s2``; Katsuragi-Durian ``d1_m`` and ``k_over_m_1_s2``;
        Poncelet ``b_over_m_1_m`` and ``f0_over_m_m_s2``; all also ``y_start_m``
        and ``v_start_m_s`` (free initial conditions at the window's start).
        stats ``aic``, ``delta_aic`` (to the best of the three), ``rms_m``.

    Notes
    -----
    Each law is integrated from the window's start (``scipy.integrate.solve_ivp``,
    RK45, rtol 1e-8) with free initial depth and speed, and fitted to y(t) by
    bounded least squares (``scipy.optimize.least_squares``)::

        constant           z'' = -a
        Katsuragi-Durian   z'' = g - z'^2 / d1 - (k/m) z        (d1 > 0, k >= 0)
        Poncelet           z'' = g - (b/m) z'^2 - f0/m          (b >= 0)

    ``AIC = n ln(RSS/n) + 2 p`` with p free parameters (3, 4, 4). It assumes
    independent residuals: a difference of a few units means little when
    y(t) carries the drag's correlated fluctuations.
    """
    g_m_s2 = V.positive("g_m_s2", g_m_s2, "Give gravity in m/s^2.")
    max_points = V.whole("max_points", max_points, "600 is the default.",
                         minimum=_MIN_POINTS + 2)
    data, name = as_table(traj)
    win, why = _resolve_window(traj, regimes, window_s)
    keys = ("constant", "Katsuragi-Durian", "Poncelet")
    if win is None:
        return {k: FitResult.failed(k, why) for k in keys}
    d = _window(data, win)
    d = d[np.isfinite(d["y_m"])]
    if len(d) < _MIN_POINTS + 2:
        why = f"only {len(d)} points in {win[0]:.4g}-{win[1]:.4g} s in {name}"
        return {k: FitResult.failed(k, why, window=win, n=len(d)) for k in keys}
    if len(d) > max_points:
        d = d.iloc[np.linspace(0, len(d) - 1, max_points).round().astype(int)]
    t = d["t_s"].to_numpy(float)
    y = d["y_m"].to_numpy(float)
    tau = t - t[0]
    n = len(t)
    # Start from the parabola through the window.
    c2, c1, c0 = np.polyfit(tau, y, 2)
    a0 = -2 * c2
    scale_y = max(float(np.ptp(y)), 1e-6)
    out: dict[str, FitResult] = {}

    def finish(key, res, pnames, k_params, transform):
        if not res.success or not np.all(np.isfinite(res.fun)):
            return FitResult.failed(key, f"least squares did not converge ({res.message})",
                                    window=win, n=n)
        rss = float(np.sum((res.fun * scale_y) ** 2))
        J = res.jac * scale_y
        try:
            cov = np.linalg.pinv(J.T @ J) * rss / max(n - k_params, 1)
            perr = np.sqrt(np.clip(np.diag(cov), 0, None))
        except np.linalg.LinAlgError:
            perr = np.full(k_params, np.nan)
        params, errors = transform(res.x, perr)
        return FitResult(key, ok=True, window=win, n=n, params=params, errors=errors,
                         stats={"rss_m2": rss, "aic": n * math.log(max(rss, 1e-300) / n)
                                + 2 * k_params, "rms_m": math.sqrt(rss / n)})

    def res_const(p):
        return (p[0] + p[1] * tau - 0.5 * p[2] * tau**2 - y) / scale_y

    r = optimize.least_squares(res_const, [c0, c1, a0], x_scale=[scale_y, 1.0, 10.0])
    out["constant"] = finish("constant", r, None, 3, lambda x, e: (
        {"y_start_m": x[0], "v_start_m_s": x[1], "decel_m_s2": x[2]},
        {"y_start_m": e[0], "v_start_m_s": e[1], "decel_m_s2": e[2]}))

    kd = _rhs_kd(g_m_s2)
    y_start = max(c0, 1e-4)
    u_start = max(c1, 1e-3)
    c_guess = 0.5 * (g_m_s2 + a0) / u_start**2
    k_guess = 0.5 * (g_m_s2 + a0) / y_start
    r = optimize.least_squares(
        lambda p: (_integrate(kd, tau, p[0], p[1], p[2:]) - y) / scale_y,
        [c0, c1, max(c_guess, 1e-3), max(k_guess, 1e-3)],
        bounds=([-np.inf, -np.inf, 0.0, 0.0], np.inf),
        x_scale=[scale_y, 1.0, max(abs(c_guess), 0.1), max(abs(k_guess), 1.0)])

    def kd_transform(x, e):
        c = x[2]
        d1 = 1 / c if c > 0 else math.inf
        return ({"y_start_m": x[0], "v_start_m_s": x[1], "d1_m": d1, "k_over_m_1_s2": x[3]},
                {"y_start_m": e[0], "v_start_m_s": e[1],
                 "d1_m": e[2] / c**2 if c > 0 else math.nan, "k_over_m_1_s2": e[3]})

    out["Katsuragi-Durian"] = finish("Katsuragi-Durian", r, None, 4, kd_transform)

    po = _rhs_poncelet(g_m_s2)
    r = optimize.least_squares(
        lambda p: (_integrate(po, tau, p[0], p[1], p[2:]) - y) / scale_y,
        [c0, c1, 1e-3, g_m_s2 + a0], bounds=([-np.inf, -np.inf, 0.0, -np.inf], np.inf),
        x_scale=[scale_y, 1.0, 0.1, 10.0])
    out["Poncelet"] = finish("Poncelet", r, None, 4, lambda x, e: (
        {"y_start_m": x[0], "v_start_m_s": x[1], "b_over_m_1_m": x[2], "f0_over_m_m_s2": x[3]},
        {"y_start_m": e[0], "v_start_m_s": e[1], "b_over_m_1_m": e[2], "f0_over_m_m_s2": e[3]}))

    aics = [f.stats["aic"] for f in out.values() if f.ok]
    best = min(aics) if aics else math.nan
    for k, f in list(out.items()):
        if f.ok:
            out[k] = FitResult(f.name, True, f.params, f.errors, f.window, f.window_unit, f.n,
                               {**f.stats, "delta_aic": f.stats["aic"] - best}, "")
    return out
