"""The spectrum estimator on synthetic noise with a known exponent.

Series of the length and rate of a penetration window: 0.13 s sampled every
10 microseconds (simulation) and at 2000 frames per second (experiment).
"""

from __future__ import annotations

import numpy as np
import pytest

from compare._synthetic import synthetic_trajectory
from compare.spectra import (
    acceleration_series,
    differentiator_gain,
    drag_spectrum,
    fit_power_law,
    fit_power_law_binned,
    multitaper_psd,
    power_law_noise,
)
from granimpact.errors import InputError

CASES = [(1e5, 13000, 0.10), (2000.0, 260, 0.20)]  # rate, samples, tolerance on the mean


@pytest.mark.parametrize("rate, n, tol", CASES)
@pytest.mark.parametrize("beta", [1.5, 2.0, 2.5])
def test_whittle_recovers_beta_with_calibrated_interval(rate, n, tol, beta):
    est, covered, binned = [], 0, []
    for seed in range(20):
        spec = multitaper_psd(power_law_noise(n, rate, beta, seed=seed), rate)
        fit = fit_power_law(spec)
        assert fit.window == spec.default_band()
        est.append(fit["beta"])
        covered += fit.stats["beta_lo"] <= beta <= fit.stats["beta_hi"]
        binned.append(fit_power_law_binned(spec)["beta"])
    assert np.mean(est) == pytest.approx(beta, abs=tol)
    assert np.mean(binned) == pytest.approx(beta, abs=tol)
    assert covered >= 16  # a 95 % interval; P(<= 15 of 20) is 3e-4


def test_psd_normalization_white_noise():
    rng = np.random.default_rng(0)
    x = rng.normal(0, 2.0, 20000)
    spec = multitaper_psd(x, 1000.0, detrend="constant")
    # One-sided white noise: S = 2 sigma^2 / fs; its integral is the variance.
    assert np.mean(spec.psd) == pytest.approx(2 * 4.0 / 1000.0, rel=0.05)
    assert np.sum(spec.psd) * (spec.f_hz[1] - spec.f_hz[0]) == pytest.approx(4.0, rel=0.05)
    fit = fit_power_law(spec, band_hz=(10, 400))
    assert abs(fit["beta"]) < 0.1


def test_floor_is_fitted_when_present():
    rate, n = 1e5, 13000
    x = power_law_noise(n, rate, 2.0, seed=3)
    spec = multitaper_psd(x, rate)
    level = spec.psd[np.searchsorted(spec.f_hz, 400)]
    noisy = multitaper_psd(x + np.random.default_rng(4).normal(0, np.sqrt(level * rate / 2), n),
                           rate)
    fit = fit_power_law(noisy)
    assert fit.stats["floor_fitted"]
    assert fit["C"] == pytest.approx(level, rel=0.3)
    assert fit["beta"] == pytest.approx(2.0, abs=0.4)
    assert not fit_power_law(spec).stats["floor_fitted"]


def test_too_short_is_false_with_reason():
    spec = multitaper_psd(power_law_noise(64, 2000.0, 2.0, seed=0), 2000.0)
    fit = fit_power_law(spec)
    assert not fit and "independent" in fit.reason


def test_acceleration_from_y_matches_column():
    tr = synthetic_trajectory(2.38, fluct_beta=2.0, fluct_rms_m_s2=1.0, fluct_corner_hz=0,
                              seed=2)
    _, a_y, fs = acceleration_series(tr, window_s=(0.02, 0.15))
    _, a_c, _ = acceleration_series(tr, window_s=(0.02, 0.15), quantity="a")
    assert fs == pytest.approx(1e5)
    assert np.corrcoef(a_y, a_c[: len(a_y)])[0, 1] > 0.99
    assert differentiator_gain([0.0], 1e5)[0] == pytest.approx(1.0)
    assert differentiator_gain([25000.0], 1e5)[0] == pytest.approx((np.sin(np.pi / 4)
                                                                     / (np.pi / 4)) ** 4)


def test_drag_spectrum_of_a_trajectory():
    # Drag fluctuations with beta = 2.1 above a 15 Hz corner, on a drop at 238 cm/s.
    betas = []
    for seed in range(4):
        tr = synthetic_trajectory(2.38, fluct_beta=2.1, fluct_rms_m_s2=2.0, seed=seed)
        out = drag_spectrum(tr, window_s=(0.02, 0.15))
        w = out["whittle"]
        assert w.window == (pytest.approx(8 / 0.13, rel=0.01), 1000.0)
        betas.append(w["beta"])
        assert w.stats["beta_lo"] - 0.1 < 2.1 < w.stats["beta_hi"] + 0.1
    assert np.mean(betas) == pytest.approx(2.1, abs=0.15)


def test_bad_inputs():
    with pytest.raises(InputError, match="rate_hz"):
        multitaper_psd(np.zeros(100), -1.0)
    with pytest.raises(InputError, match="non-finite"):
        multitaper_psd(np.full(100, np.nan), 100.0)
    spec = multitaper_psd(power_law_noise(1000, 1000.0, 2.0, seed=0), 1000.0)
    with pytest.raises(InputError, match="band_hz"):
        fit_power_law(spec, band_hz=(100, 10))
    tr = synthetic_trajectory(1.0, rate_hz=1000, source="tracking")
    with pytest.raises(InputError, match="F_N"):
        acceleration_series(tr, quantity="F")
    assert not drag_spectrum(tr, window_s=(0.02, 0.025))["whittle"]


def test_simulation_spectrum_also_at_its_own_rate(comparison):
    # footage at 2000 fps sets the common rate; each simulation run is also fitted at
    # its own rate, where the band is wide enough for the f^-2.1 drag it was made with
    comp, _ = comparison
    sims = [r for r in comp.runs if r.run.source == "simulation"]
    assert sims
    for r in sims:
        row = r.row()
        assert row["native_rate_hz"] > 1.5 * comp.settings["spectrum_rate_hz"]
        assert abs(row["beta_native"] - 2.1) < 3 * row["beta_native_err"] + 0.15
    for r in comp.runs:
        if r.run.source == "tracking":
            assert r.spectrum_native is None
