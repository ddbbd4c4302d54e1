"""The three regimes of the motion: impact, penetration, collapse.

Pica Ciamarra et al. (PRL 92, 194301, 2004) separate the projectile's motion
into *impact* (a large, brief deceleration, to about 0.02 s), *penetration*
(constant mean deceleration, to about 0.15 s) and *collapse* (the projectile
has almost stopped). :func:`find_regimes` locates both boundaries from the
data and reports them beside the paper's, which stay the defaults used by the
fits unless overridden.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from granimpact.formats import as_table

_MIN_POINTS = 12
_MAX_FIT_POINTS = 400


@dataclass(frozen=True)
class Regimes:
    """Regime boundaries of one trajectory.

    Attributes
    ----------
    impact_end_s, collapse_s : float
        The boundaries the fits use (the paper's, a user's, or the detected ones).
    detected_impact_end_s, detected_collapse_s : float
        The boundaries found from the data (NaN when detection failed).
    a_impact_m_s2, a_penetration_m_s2, a_collapse_m_s2 : float
        Mean downward acceleration in each detected regime (slopes of the
        three-segment fit of v(t)), m/s^2.
    method : str
        Where ``impact_end_s`` and ``collapse_s`` came from: ``"paper"``,
        ``"user"``, ``"data"`` or a mix such as ``"paper/data"``.
    ok : bool
        False when the trajectory has no usable penetration window.
    reason : str
        Why, when ``ok`` is false; also notes on detection.
    """

    impact_end_s: float
    collapse_s: float
    detected_impact_end_s: float = np.nan
    detected_collapse_s: float = np.nan
    a_impact_m_s2: float = np.nan
    a_penetration_m_s2: float = np.nan
    a_collapse_m_s2: float = np.nan
    method: str = "paper"
    ok: bool = True
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok

    @property
    def penetration_window_s(self) -> tuple[float, float]:
        """``(impact_end_s, collapse_s)``."""
        return (self.impact_end_s, self.collapse_s)


def regime_time(name: str, value) -> float | None:
    """A regime boundary as given: a time >= 0 in s, or ``None`` (detect it from the data)."""
    if value is None:
        return None
    return V.positive(name, value, "Give a time in s, or None to detect it from the data.",
                      allow_zero=True)


def _three_segments(t: np.ndarray, v: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Best continuous three-segment linear fit of v(t): breakpoints and slopes.

    Grid search over both breakpoints; for each pair the hinge basis
    ``[1, t, (t-t1)+, (t-t2)+]`` is fitted by least squares.
    """
    if len(t) > _MAX_FIT_POINTS:
        idx = np.linspace(0, len(t) - 1, _MAX_FIT_POINTS).round().astype(int)
        t, v = t[idx], v[idx]
    t0, tn = t[0], t[-1]
    span = tn - t0
    g1 = np.linspace(t0 + 0.01 * span, t0 + 0.45 * span, 36)
    g2 = np.linspace(t0 + 0.1 * span, tn - 0.02 * span, 80)
    best = (np.inf, np.nan, np.nan, None)
    ones = np.ones_like(t)
    for t1 in g1:
        t2s = g2[g2 > t1 + 0.05 * span]
        if len(t2s) == 0:
            continue
        # All second breakpoints at once: batched normal equations.
        X = np.broadcast_to(np.column_stack([ones, t, np.clip(t - t1, 0, None)]),
                            (len(t2s), len(t), 3))
        h2 = np.clip(t[None, :] - t2s[:, None], 0, None)[:, :, None]
        X = np.concatenate([X, h2], axis=2)
        gram = np.einsum("kni,knj->kij", X, X)
        rhs = np.einsum("kni,n->ki", X, v)
        try:
            coefs = np.linalg.solve(gram, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError:
            continue
        sse = np.sum((np.einsum("kni,ki->kn", X, coefs) - v[None, :]) ** 2, axis=1)
        k = int(np.argmin(sse))
        if sse[k] < best[0]:
            best = (float(sse[k]), t1, float(t2s[k]), coefs[k])
    _, t1, t2, coef = best
    slopes = np.array([coef[1], coef[1] + coef[2], coef[1] + coef[2] + coef[3]])
    return float(t1), float(t2), slopes


def find_regimes(traj, *, impact_end_s: float | None = C.IMPACT_END_S,
                 collapse_s: float | None = C.COLLAPSE_S) -> Regimes:
    """Find impact, penetration and collapse in a trajectory.

    Parameters
    ----------
    traj : Trajectory, Run or pandas.DataFrame
        Needs ``t_s`` and ``v_m_s`` (SI).
    impact_end_s : float or None, keyword-only
        End of impact used by the fits, s. Default: the paper's 0.02 s.
        ``None`` uses the boundary detected from the data.
    collapse_s : float or None, keyword-only
        Start of collapse used by the fits, s. Default: the paper's 0.15 s
        (clipped to the end of the record). ``None`` uses the detected one.

    Returns
    -------
    Regimes
        Boundaries used and detected; false with a reason when there is no
        penetration window (no data after impact, too few points).

    Notes
    -----
    Detection fits v(t) for ``t_s >= 0`` with three continuous straight
    segments (piecewise-constant acceleration): a steep one (impact), a
    shallower one (penetration, slope ``-alpha v0 g``) and a flat one
    (collapse, the projectile almost at rest). The breakpoints are where
    a(t) changes; they are found by grid search on at most 400 samples.

    Examples
    --------
    A speed that falls steeply to 0.02 s, then slowly to 0.15 s, then stays:

    >>> import numpy as np, pandas as pd
    >>> t = np.arange(0, 0.25, 1e-4)
    >>> v = np.interp(t, [0, 0.02, 0.15, 0.25], [2.38, 2.0, 0.05, 0.0])
    >>> reg = find_regimes(pd.DataFrame({"t_s": t, "v_m_s": v}))
    >>> reg.penetration_window_s, reg.method    # the fits use the paper's window
    ((0.02, 0.15), 'paper')
    >>> round(reg.detected_impact_end_s, 2), round(reg.detected_collapse_s, 2)
    (0.02, 0.15)
    """
    impact_end_s = regime_time("impact_end_s", impact_end_s)
    collapse_s = regime_time("collapse_s", collapse_s)
    data, name = as_table(traj)
    if impact_end_s is not None and collapse_s is not None and collapse_s <= impact_end_s:
        raise InputError(
            f"`collapse_s` ({collapse_s:g} s) must come after `impact_end_s` "
            f"({impact_end_s:g} s)."
        )
    t = data["t_s"].to_numpy(float)
    v = data["v_m_s"].to_numpy(float)
    keep = (t >= 0) & np.isfinite(v)
    t, v = t[keep], v[keep]
    fallback_end = C.IMPACT_END_S if impact_end_s is None else impact_end_s
    fallback_col = C.COLLAPSE_S if collapse_s is None else collapse_s
    if len(t) < _MIN_POINTS:
        why = ("no impact: the trajectory has no rows with t_s >= 0" if len(t) == 0 else
               f"no penetration window: only {len(t)} points after impact in {name}")
        return Regimes(fallback_end, fallback_col, method="paper", ok=False, reason=why)
    t1, t2, slopes = _three_segments(t, v)
    notes = []
    det_ok = slopes[0] < slopes[1] and abs(slopes[2]) < abs(slopes[1])
    if not det_ok:
        notes.append("detection unsure: the segments of v(t) do not show impact, "
                     "penetration and collapse in order")
    methods = []
    if impact_end_s is None:
        use_end, m1 = t1, "data"
    else:
        use_end, m1 = float(impact_end_s), (
            "paper" if impact_end_s == C.IMPACT_END_S else "user")
    if collapse_s is None:
        use_col, m2 = t2, "data"
    else:
        use_col, m2 = float(collapse_s), ("paper" if collapse_s == C.COLLAPSE_S else "user")
    methods = m1 if m1 == m2 else f"{m1}/{m2}"
    if use_col > t[-1]:
        notes.append(f"collapse_s {use_col:g} s is past the record's end; window ends at "
                     f"{t[-1]:.4g} s")
        use_col = float(t[-1])
    ok = True
    n_in = int(np.sum((t >= use_end) & (t <= use_col)))
    if use_col <= use_end or n_in < _MIN_POINTS:
        ok = False
        notes.insert(0, f"no penetration window: {n_in} points between {use_end:.4g} s and "
                        f"{use_col:.4g} s")
    return Regimes(
        impact_end_s=float(use_end), collapse_s=float(use_col),
        detected_impact_end_s=t1, detected_collapse_s=t2,
        a_impact_m_s2=float(slopes[0]), a_penetration_m_s2=float(slopes[1]),
        a_collapse_m_s2=float(slopes[2]), method=methods, ok=ok, reason="; ".join(notes),
    )
