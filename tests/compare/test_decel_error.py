"""The error of a run's mean deceleration against the scatter between realizations.

Three kinds of noise, each on many synthetic drops at v0 = 2.38 m/s with the paper's
window 0.02-0.15 s: white tracking noise in y (1000 fps, 1e-5 m, about 0.1 px at 12 px/cm),
drag fluctuations with an f^-2 spectrum above a 15 Hz corner and rms 1 m/s^2 (a simulation,
generated at 10 kHz rather than 100 kHz to keep the test fast; benchmarks/accuracy_compare.py
runs 100 kHz too), and both at 2000 fps. An honest error has median quoted / rms scatter
near 1; least squares, which takes the residuals as independent, is 30-100 times too small
under drag fluctuations, and the test must tell.
"""

from __future__ import annotations

import numpy as np
import pytest

from compare._synthetic import DECEL_ERROR_CASES, decel_error_study, synthetic_trajectory
from compare.fits import (
    _hat_gram_form,
    _second_difference_weights,
    _second_differences,
    fit_penetration,
)

N_REALIZATIONS = 200


@pytest.mark.parametrize("case", list(DECEL_ERROR_CASES))
def test_quoted_error_matches_the_scatter(case):
    kw = DECEL_ERROR_CASES[case]
    r = decel_error_study(N_REALIZATIONS, seed=1000, **kw)
    scatter = r["rms_scatter_m_s2"]
    ratio = float(np.median(r["err_m_s2"])) / scatter
    assert 0.7 < ratio < 1.4, f"{case}: median quoted / rms scatter = {ratio:.2f}"
    # The estimate itself is unbiased: its mean is the truth within the scatter's error.
    assert abs(np.mean(r["decel_m_s2"]) - r["truth_m_s2"]) < 4 * scatter / np.sqrt(N_REALIZATIONS)
    # Pulls: the quoted errors also track the run-to-run size of the deviation.
    pulls = (r["decel_m_s2"] - r["truth_m_s2"]) / r["err_m_s2"]
    assert np.mean(np.abs(pulls) < 2) > 0.85
    ols = float(np.median(r["ols_err_m_s2"])) / scatter
    if kw.get("fluct_rms_m_s2"):
        assert ols < 0.1  # independent residuals are far from the truth here
    else:
        assert 0.7 < ols < 1.4  # and right for white noise alone


def test_drag_and_noise_are_told_apart():
    # White noise in y shows as noise_y_m, drag as a PSD; neither leaks into the other.
    noise = fit_penetration(synthetic_trajectory(2.38, rate_hz=1000, noise_y_m=1e-5,
                                                 source="tracking", seed=2),
                            window_s=(0.02, 0.15)).parabola.stats
    assert noise["noise_y_m"] == pytest.approx(1e-5, rel=0.15)
    drag = fit_penetration(synthetic_trajectory(2.38, rate_hz=1e4, fluct_beta=2.0,
                                                fluct_rms_m_s2=1.0, seed=2),
                           window_s=(0.02, 0.15)).parabola.stats
    assert drag["noise_y_m"] < 1e-8
    assert drag["drag_psd_m2_s4_per_hz"] > 100 * noise["drag_psd_m2_s4_per_hz"] + 1e-3
    assert drag["n_modes"] == 4


def test_curvature_is_a_sum_of_second_differences_on_uneven_sampling():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.02, 0.15, 300))  # frames lost at random
    tau = t - t.mean()
    X = np.column_stack([np.ones_like(tau), tau, tau**2])
    w = -2 * np.linalg.pinv(X)[2]
    u = _second_difference_weights(t, w)
    y = 0.1 + 2.0 * t - 7.4 * t**2 + 1e-5 * rng.standard_normal(len(t))
    assert u @ _second_differences(t, y) == pytest.approx(w @ y, rel=1e-9)
    assert u.sum() == pytest.approx(-1.0)  # a constant a gives decel = -a
    # Twice-integrated white noise of unit intensity has generalized covariance |h|^3/12.
    gc = np.abs(t[:, None] - t[None, :]) ** 3 / 12
    assert _hat_gram_form(t, u) == pytest.approx(w @ gc @ w, rel=1e-9)
    with pytest.raises(ValueError, match="annihilate"):
        _second_difference_weights(t, w + 1.0)


def test_missing_rows_are_dropped_not_fatal():
    tr = synthetic_trajectory(2.38, rate_hz=2000, noise_y_m=1e-5, fluct_beta=2.0,
                              fluct_rms_m_s2=1.0, source="tracking", seed=4)
    d = tr.data.copy()
    d.loc[d.index[::7], "y_m"] = np.nan  # every 7th frame not found
    full = fit_penetration(tr, window_s=(0.02, 0.15))
    holed = fit_penetration(tr.__class__(d, tr.meta, tr.name), window_s=(0.02, 0.15))
    assert np.isfinite(holed.decel_err_m_s2)
    assert holed.decel_err_m_s2 == pytest.approx(full.decel_err_m_s2, rel=0.3)
    assert holed.decel_m_s2 == pytest.approx(full.decel_m_s2, abs=2 * full.decel_err_m_s2)


def test_short_window_falls_back_to_least_squares():
    pen = fit_penetration(synthetic_trajectory(2.0, rate_hz=1000, noise_y_m=1e-5,
                                               source="tracking"), window_s=(0.02, 0.03))
    assert pen and np.isnan(pen.parabola.stats["decel_mode_err_m_s2"])
    assert pen.decel_err_m_s2 == pen.parabola.err("decel_m_s2")
