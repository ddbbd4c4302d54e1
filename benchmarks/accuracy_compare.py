"""Is the quoted error of a run's mean deceleration the real one? (compare.fits.fit_penetration)

For each noise case, fits the penetration window (0.02-0.15 s) of many synthetic drops at
v0 = 2.38 m/s (compare._synthetic.synthetic_trajectory, known deceleration alpha v0 g) and
sets the rms scatter of the estimates between realizations against the median quoted
error: the current one (``decel_err_m_s2``: white y noise plus drag fluctuations measured
on the window's higher polynomial modes), the delete-one-block jackknife of the parabola
it replaced (4 blocks), batch means over 6 blocks of second differences (with lag-1
cross terms), and plain least squares. A ratio near 1 is an honest error.

    .venv/bin/python benchmarks/accuracy_compare.py [--n 400] [--quick]
"""

import argparse
import math
import time

import numpy as np

from compare._synthetic import DECEL_ERROR_CASES, decel_error_study
from compare.fits import _second_difference_weights, _second_differences

EXTRA_CASES = {
    "simulation: 100 kHz (not decimated), same drag": dict(
        rate_hz=1e5, fluct_beta=2.0, fluct_rms_m_s2=1.0, fluct_corner_hz=15.0),
    "simulation: 10 kHz, drag f^-2.1 above 15 Hz": dict(
        rate_hz=1e4, fluct_beta=2.1, fluct_rms_m_s2=1.0, fluct_corner_hz=15.0),
}


def old_jackknife(t, y, n_blocks=4):
    """The error quoted before: delete-one-block jackknife of the y(t) parabola."""
    tau = t - 0.5 * (t[0] + t[-1])
    X = np.column_stack([np.ones_like(tau), tau, tau**2])
    groups = np.minimum((tau - tau[0]) / (tau[-1] - tau[0]) * n_blocks, n_blocks - 1).astype(int)
    jk = np.array([-2 * np.linalg.lstsq(X[groups != g], y[groups != g], rcond=None)[0][2]
                   for g in range(n_blocks)])
    return math.sqrt((n_blocks - 1) / n_blocks * float(np.sum((jk - jk.mean()) ** 2)))


def batch_means(t, y, n_blocks=6):
    """Batch means over blocks of a(t): decel = sum_i u_i a_i split into contiguous blocks,
    residuals r_b = D_b - decel U_b, variance sum r_b^2 + 2 sum r_b r_(b+1)."""
    tau = t - 0.5 * (t[0] + t[-1])
    w = -2 * np.linalg.pinv(np.column_stack([np.ones_like(tau), tau, tau**2]))[2]
    u = _second_difference_weights(t, w)
    a = _second_differences(t, y)
    decel = float(w @ y)
    idx = np.minimum(np.arange(len(u)) * n_blocks // len(u), n_blocks - 1)
    r = np.bincount(idx, u * a, n_blocks) + decel * np.bincount(idx, u, n_blocks)
    return math.sqrt(max(float(r @ r + 2 * r[:-1] @ r[1:]), 0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=400, help="realizations per case")
    ap.add_argument("--quick", action="store_true", help="100 realizations, no extra cases")
    args = ap.parse_args()
    n = 100 if args.quick else args.n
    cases = dict(DECEL_ERROR_CASES) if args.quick else {**DECEL_ERROR_CASES, **EXTRA_CASES}
    print("v0 = 2.38 m/s, window 0.02-0.15 s; ratios are median quoted error / rms scatter\n")
    head = (f"{'case':<58} {'n':>4} {'rms scatter':>12} {'new':>10} {'ratio':>6} "
            f"{'jackknife':>10} {'ratio':>6} {'batch a':>10} {'ratio':>6} "
            f"{'OLS':>10} {'ratio':>6}")
    print(head)
    print("-" * len(head))
    for name, kw in cases.items():
        t0 = time.perf_counter()
        r = decel_error_study(n, estimators={"jackknife": old_jackknife,
                                             "batch": batch_means}, **kw)
        sc = r["rms_scatter_m_s2"]
        cells = []
        for key in ("err_m_s2", "jackknife", "batch", "ols_err_m_s2"):
            med = float(np.median(r[key]))
            cells.append(f"{med:>10.3g} {med / sc:>6.2f}")
        print(f"{name:<58} {n:>4} {sc:>12.3g} {' '.join(cells)}   "
              f"({time.perf_counter() - t0:.0f} s)")
    print("\nunits: m/s^2")


if __name__ == "__main__":
    main()
