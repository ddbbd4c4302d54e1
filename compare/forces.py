"""Force distributions in front of the projectile (simulation snapshots).

Pica Ciamarra et al. (PRL 92, 194301, 2004), Fig. 5: the distribution
P(F, t) of the normal contact forces between grains whose contact point
lies in the semicircle of radius 1.5 D centred on the projectile's lowest
point (below it) is time invariant during penetration, decays exponentially
beyond an inflection F*, and F* grows linearly with v0, slope
``0.047 +- 0.004 mN s/cm`` (50-run averages).

This module selects those forces, averages P(F, t) over runs, estimates F*
two ways (the inflection of a smoothed P(F), and the threshold above which
an exponential fits best by the Kolmogorov-Smirnov distance), fits the tail
by maximum likelihood, fits F* against v0 and tests whether P(F) at two
times is one distribution. Forces are in N; reports show mN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import ndimage, stats

from compare import _checks as chk
from compare._result import FitResult
from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError


def semicircle_forces(snapshot: dict, *, radius_D: float = C.SEMICIRCLE_RADIUS_D,
                      grains_only: bool = True) -> np.ndarray:
    """Normal forces of the contacts in the semicircle below the projectile.

    Parameters
    ----------
    snapshot : dict
        A snapshot as read by :func:`compare._runs.read_snapshot` (keys of
        ``docs/formats.md``).
    radius_D : float, keyword-only
        Radius of the semicircle in projectile diameters D = 2 ``proj_r_m``.
    grains_only : bool, keyword-only
        Keep only grain-grain contacts (the paper's "forces between grains");
        if false, contacts with the projectile and walls count too.

    Returns
    -------
    numpy.ndarray, shape (k,)
        ``contact_fn_N`` of the selected contacts, N.

    Notes
    -----
    The centre is the projectile's lowest point ``(proj_x_m, proj_y_m -
    proj_r_m)``; a contact is kept when its point lies within ``radius_D *
    D`` of it and not above it.
    """
    radius_D = _radius(radius_D)
    r = float(snapshot["proj_r_m"])
    cx, cy = float(snapshot["proj_x_m"]), float(snapshot["proj_y_m"]) - r
    x = np.asarray(snapshot["contact_x_m"], float)
    y = np.asarray(snapshot["contact_y_m"], float)
    fn = np.asarray(snapshot["contact_fn_N"], float)
    sel = (y <= cy) & ((x - cx) ** 2 + (y - cy) ** 2 <= (radius_D * 2 * r) ** 2)
    if grains_only:
        n = len(np.asarray(snapshot["x_m"]))
        i = np.asarray(snapshot["contact_i"])
        j = np.asarray(snapshot["contact_j"])
        sel &= (i >= 0) & (i < n) & (j >= 0) & (j < n)
    return fn[sel]


@dataclass(frozen=True)
class ForceDistributions:
    """P(F, t) averaged over runs.

    Attributes
    ----------
    table : pandas.DataFrame
        Columns ``t_s`` (requested time), ``F_N`` (bin centre), ``P_per_N``
        (probability density averaged over runs), ``P_err_per_N`` (standard
        error over runs; NaN for one run), ``count`` (contacts in the bin, all runs).
    forces : dict of float -> numpy.ndarray
        Pooled forces at each time, N.
    per_run : dict of float -> list of numpy.ndarray
        The forces of each run at each time.
    runs : list of str
        Run names, in order.
    """

    table: pd.DataFrame
    forces: dict = field(default_factory=dict)
    per_run: dict = field(default_factory=dict)
    runs: list = field(default_factory=list)

    @property
    def times_s(self) -> list[float]:
        return list(self.forces)


def _radius(radius_D) -> float:
    return V.positive("radius_D", radius_D, f"Give it in projectile diameters; the paper "
                      f"uses {C.SEMICIRCLE_RADIUS_D:g}.")


def force_distribution(runs, *, times_s=C.SNAPSHOT_TIMES_S, n_bins: int = 40,
                       tol_s: float = 2e-3, radius_D: float = C.SEMICIRCLE_RADIUS_D
                       ) -> ForceDistributions:
    """P(F, t) of the normal forces in the semicircle, averaged over runs.

    Parameters
    ----------
    runs : sequence of compare._runs.Run
        Simulation run folders with snapshots near each time.
    times_s : sequence of float, keyword-only
        Times since impact, s (default the paper's 0.02, 0.05, 0.12, 0.20).
    n_bins : int, keyword-only
        Linear bins from 0 to the largest force.
    tol_s : float, keyword-only
        A snapshot counts for time t when within ``tol_s`` of it.
    radius_D : float, keyword-only

    Returns
    -------
    ForceDistributions

    Raises
    ------
    InputError
        If ``runs`` is empty, a run has no snapshots (a trajectory CSV, or a
        run simulated without snapshot times), no snapshot lies near a
        requested time, or no contact lies in the semicircle.
    """
    times = list(V.numbers("times_s", np.atleast_1d(times_s).tolist(),
                           "Give times after impact in s, like 0.02,0.05."))
    n_bins = V.whole("n_bins", n_bins, "40 is the default.", minimum=1)
    tol_s = V.positive("tol_s", tol_s, "Give the tolerance in s.", allow_zero=True)
    radius_D = _radius(radius_D)
    runs = list(runs)
    if not runs:
        raise InputError("empty selection: force distributions need at least one simulation "
                         "run folder with snapshots.")
    if not times:
        raise InputError("empty selection: `times_s` names no time for P(F, t).")
    per_run: dict[float, list[np.ndarray]] = {t: [] for t in times}
    for run in runs:
        for t in times:
            f = semicircle_forces(run.snapshot_near(t, tol_s=tol_s), radius_D=radius_D)
            if len(f) == 0:
                raise InputError(f"{run.path}: no grain contact in the semicircle below the "
                                 f"projectile at t = {t:g} s; is the projectile in the bed?")
            per_run[t].append(f)
    fmax = max(float(np.max(np.concatenate(v))) for v in per_run.values())
    edges = np.linspace(0.0, fmax * (1 + 1e-9), n_bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    rows = []
    for t, lst in per_run.items():
        dens = np.array([np.histogram(f, bins=edges, density=True)[0] for f in lst])
        counts = np.histogram(np.concatenate(lst), bins=edges)[0]
        err = (dens.std(axis=0, ddof=1) / math.sqrt(len(lst)) if len(lst) > 1
               else np.full(n_bins, np.nan))
        rows.append(pd.DataFrame({"t_s": t, "F_N": centres, "P_per_N": dens.mean(axis=0),
                                  "P_err_per_N": err, "count": counts}))
    return ForceDistributions(
        table=pd.concat(rows, ignore_index=True),
        forces={t: np.concatenate(v) for t, v in per_run.items()},
        per_run=per_run, runs=[r.name for r in runs])


def _clean_forces(forces, name) -> np.ndarray:
    f = chk.floats(name, np.ravel(forces) if np.ndim(forces) > 1 else forces,
                   "Give normal forces in N.")
    f = f[np.isfinite(f)]
    if np.any(f < 0):
        raise InputError(f"`{name}`: normal forces are magnitudes, got a negative value "
                         f"({f.min():g} N).")
    return f


def fit_exponential_tail(forces, *, min_tail: int = 50, n_candidates: int = 60) -> FitResult:
    """Exponential tail ``P(F) ~ exp(-(F - F_min)/F0)`` by maximum likelihood above F_min.

    Parameters
    ----------
    forces : array_like
        Normal forces, N.
    min_tail : int, keyword-only
        Fewest forces above a candidate threshold.
    n_candidates : int, keyword-only
        Candidate thresholds: quantiles of the forces from the 2nd percentile
        up to where ``min_tail`` forces remain.

    Returns
    -------
    FitResult
        params ``F_min_N`` (threshold, the KS estimator of F*), ``F0_N``
        (tail scale); errors ``F0_N``; stats ``ks_distance``, ``n_tail``,
        ``tail_fraction``. Window: ``(F_min, max F)`` in N.

    Notes
    -----
    For each candidate F_min the shifted exponential's maximum-likelihood
    scale is ``F0 = mean(F - F_min)`` over ``F >= F_min`` (standard error
    ``F0 / sqrt(n)``); the threshold kept is the one with the smallest
    Kolmogorov-Smirnov distance between the tail's empirical distribution and
    the fitted exponential (Clauset, Shalizi and Newman, SIAM Rev. 51, 661,
    2009, for power laws).
    """
    min_tail = V.whole("min_tail", min_tail, "50 is the default.", minimum=1)
    n_candidates = V.whole("n_candidates", n_candidates, "60 is the default.", minimum=1)
    f = np.sort(_clean_forces(forces, "forces"))
    n = len(f)
    if n < min_tail + 5:
        return FitResult.failed("exponential tail", f"only {n} forces; need more than "
                                f"{min_tail + 5}", window_unit="N", n=n)
    qmax = 1 - min_tail / n
    cands = np.unique(np.quantile(f, np.linspace(0.02, qmax, n_candidates)))
    best = (np.inf, None)
    for fm in cands:
        tail = f[f >= fm] - fm
        m = len(tail)
        if m < min_tail:
            continue
        f0 = tail.mean()
        if f0 <= 0:
            continue
        cdf = 1 - np.exp(-tail / f0)
        emp_hi = np.arange(1, m + 1) / m
        emp_lo = np.arange(0, m) / m
        d = max(np.max(emp_hi - cdf), np.max(cdf - emp_lo))
        if d < best[0]:
            best = (d, (fm, f0, m))
    if best[1] is None:
        return FitResult.failed("exponential tail", "no threshold leaves enough forces",
                                window_unit="N", n=n)
    fm, f0, m = best[1]
    return FitResult(
        name="exponential tail", ok=True, window=(float(fm), float(f[-1])), window_unit="N",
        n=int(m), params={"F_min_N": float(fm), "F0_N": float(f0)},
        errors={"F0_N": float(f0 / math.sqrt(m))},
        stats={"ks_distance": float(best[0]), "n_tail": int(m), "tail_fraction": m / n})


def _smoothed_second_derivative(f, h, grid):
    """Gaussian-kernel density and its second derivative on a uniform grid (binned KDE)."""
    dx = grid[1] - grid[0]
    hist = np.histogram(f, bins=np.append(grid - dx / 2, grid[-1] + dx / 2))[0].astype(float)
    hist /= len(f) * dx
    sigma = h / dx
    p = ndimage.gaussian_filter1d(hist, sigma, order=0, mode="constant")
    p2 = ndimage.gaussian_filter1d(hist, sigma, order=2, mode="constant") / dx**2
    return p, p2


def _inflection(f, h, grid):
    p, p2 = _smoothed_second_derivative(f, h, grid)
    k0 = int(np.argmax(p))
    s = np.sign(p2[k0:])
    up = np.nonzero((s[:-1] < 0) & (s[1:] > 0))[0]
    if len(up) == 0:
        return math.nan
    k = k0 + int(up[0])
    x0, x1 = grid[k], grid[k + 1]
    y0, y1 = p2[k], p2[k + 1]
    return float(x0 - y0 * (x1 - x0) / (y1 - y0))


def inflection_force(forces, *, bandwidth_N: float | None = None, n_boot: int = 100,
                     seed: int = 0) -> FitResult:
    """F* as the inflection of a smoothed P(F): where it turns from concave to convex.

    Parameters
    ----------
    forces : array_like
        Normal forces, N.
    bandwidth_N : float, optional, keyword-only
        Gaussian kernel width, N. Default ``0.5 min(sd, IQR/1.34) n^(-1/9)``
        (the n^(-1/9) rate of second-derivative estimation; the factor 0.5
        balances the smoothing's shift of F* against spurious crossings).
    n_boot : int, keyword-only
        Bootstrap resamples for the error.
    seed : int, keyword-only

    Returns
    -------
    FitResult
        params ``F_star_N``; errors ``F_star_N`` (bootstrap standard
        deviation); stats ``bandwidth_N``. False when P(F) has no such point.

    Notes
    -----
    Beyond the mode, P(F) is concave until it starts its exponential decay,
    which is convex: F* is the first zero of P''(F) from negative to positive
    above the mode. The smoothing moves it by a fraction of the bandwidth.
    """
    bandwidth_N = chk.maybe(V.positive, "bandwidth_N", bandwidth_N, "Give the kernel width "
                            "in N, or None for the default.")
    n_boot = V.whole("n_boot", n_boot, "100 is the default.", minimum=0)
    seed = V.whole("seed", seed, minimum=0)
    f = _clean_forces(forces, "forces")
    n = len(f)
    if n < 100:
        return FitResult.failed("inflection F*", f"only {n} forces; need at least 100",
                                window_unit="N", n=n)
    sd = f.std()
    iqr = np.subtract(*np.percentile(f, [75, 25])) / 1.34
    h = bandwidth_N if bandwidth_N is not None else 0.5 * min(sd, iqr or sd) * n ** (-1 / 9)
    if not h > 0:
        return FitResult.failed("inflection F*", "all forces are equal", window_unit="N", n=n)
    hi = np.quantile(f, 0.999) + 3 * h
    grid = np.linspace(0, hi, 512)
    fs = _inflection(f, h, grid)
    if not np.isfinite(fs):
        return FitResult.failed("inflection F*", "the smoothed P(F) never turns convex above "
                                "its mode", window_unit="N", n=n)
    rng = np.random.default_rng(seed)
    boots = [_inflection(rng.choice(f, n), h, grid) for _ in range(n_boot)]
    boots = np.array([b for b in boots if np.isfinite(b)])
    err = float(boots.std(ddof=1)) if len(boots) > 2 else math.nan
    return FitResult(name="inflection F*", ok=True, window=(0.0, float(hi)), window_unit="N",
                     n=n, params={"F_star_N": fs}, errors={"F_star_N": err},
                     stats={"bandwidth_N": float(h), "n_boot": int(len(boots))})


def fit_fstar_slope(v0_m_s, f_star_N, f_star_err_N=None, *, through_origin: bool = False
                    ) -> FitResult:
    """F* against v0: a straight line, slope in N s/m and in the paper's mN s/cm.

    Parameters
    ----------
    v0_m_s : array_like, shape (n,)
    f_star_N : array_like, shape (n,)
    f_star_err_N : array_like, shape (n,), optional
        Weights ``1/err^2`` when given.
    through_origin : bool, keyword-only
        Fit ``F* = s v0`` instead of ``F* = s v0 + c``.

    Returns
    -------
    FitResult
        params ``slope_N_s_per_m``, ``slope_mN_s_per_cm`` (x 10) and
        ``intercept_N``; errors from weighted least squares (scaled by the
        reduced chi-square when above 1). The paper: 0.047 +- 0.004 mN s/cm.
    """
    x = chk.floats("v0_m_s", v0_m_s, "Give the impact speeds in m/s.")
    y = chk.floats("f_star_N", f_star_N, "Give F* in N.")
    e = (np.ones_like(x) if f_star_err_N is None else
         chk.floats("f_star_err_N", f_star_err_N, "Give the errors of F* in N."))
    if not x.shape == y.shape == e.shape:
        raise InputError(f"`v0_m_s`, `f_star_N` and `f_star_err_N` must have the same length, "
                         f"got {x.size}, {y.size} and {e.size}.")
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(e) & (e > 0)
    x, y, e = x[ok], y[ok], e[ok]
    k = 1 if through_origin else 2
    name = "F* against v0"
    if len(np.unique(x)) < k + 1:
        return FitResult.failed(name, f"needs at least {k + 1} different impact speeds with an "
                                f"F*, got {len(np.unique(x))}", window_unit="m/s", n=len(x))
    X = x[:, None] if through_origin else np.column_stack([x, np.ones_like(x)])
    w = 1 / e
    coef, *_ = np.linalg.lstsq(X * w[:, None], y * w, rcond=None)
    r = (y - X @ coef) * w
    chi2 = float(r @ r)
    dof = len(x) - k
    scale = chi2 / dof if f_star_err_N is None else max(chi2 / dof, 1.0)
    cov = np.linalg.inv((X * w[:, None]).T @ (X * w[:, None])) * scale
    s, se = float(coef[0]), math.sqrt(cov[0, 0])
    c = 0.0 if through_origin else float(coef[1])
    ce = 0.0 if through_origin else math.sqrt(cov[1, 1])
    return FitResult(name=name, ok=True, window=(float(x.min()), float(x.max())),
                     window_unit="m/s", n=len(x),
                     params={"slope_N_s_per_m": s, "slope_mN_s_per_cm": 10 * s,
                             "intercept_N": c},
                     errors={"slope_N_s_per_m": se, "slope_mN_s_per_cm": 10 * se,
                             "intercept_N": ce},
                     stats={"chi2": chi2, "dof": dof, "through_origin": through_origin})


def compare_distributions(forces_a, forces_b, *, label_a: str = "a", label_b: str = "b"
                          ) -> FitResult:
    """Are two samples of forces from one distribution? Two-sample KS and Anderson-Darling.

    Returns
    -------
    FitResult
        params ``ks_D`` and ``ad_statistic``; stats ``ks_p``, ``ad_p``
        (Anderson-Darling p, clipped by scipy to 0.001-0.25) and ``same``
        (both p > 0.05).

    Notes
    -----
    The tests take the contacts as independent. Forces along one chain are
    not, so with real snapshots the p-values are too small; compare the
    averaged curves of Fig. 5 as well.
    """
    a = _clean_forces(forces_a, "forces_a")
    b = _clean_forces(forces_b, "forces_b")
    name = f"P(F) at {label_a} vs {label_b}"
    if len(a) < 10 or len(b) < 10:
        return FitResult.failed(name, f"need at least 10 forces in each sample, got {len(a)} "
                                f"and {len(b)}", window_unit="N")
    ks = stats.ks_2samp(a, b)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ad = stats.anderson_ksamp([a, b])
    adp = float(ad.pvalue)
    return FitResult(name=name, ok=True, window=(float(min(a.min(), b.min())),
                                                 float(max(a.max(), b.max()))),
                     window_unit="N", n=len(a) + len(b),
                     params={"ks_D": float(ks.statistic), "ad_statistic": float(ad.statistic)},
                     stats={"ks_p": float(ks.pvalue), "ad_p": adp,
                            "same": bool(ks.pvalue > 0.05 and adp > 0.05),
                            "n_a": len(a), "n_b": len(b)})
