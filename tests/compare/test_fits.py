"""Penetration fits, flatness, alpha, stopping time and force laws on known trajectories."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from compare._synthetic import synthetic_trajectory
from compare.fits import (
    fit_alpha,
    fit_depth_vs_v0,
    fit_force_laws,
    fit_penetration,
    mean_force,
    stopping_time,
)
from granimpact.formats import Trajectory

G = 9.81


def test_parabola_and_line_recover_deceleration_with_honest_errors():
    # Tracking at 2000 fps with 0.05 mm noise: the error bars must cover the truth.
    pulls = []
    for seed in range(12):
        tr = synthetic_trajectory(2.38, rate_hz=2000, noise_y_m=5e-5, source="tracking",
                                  seed=seed)
        pen = fit_penetration(tr)
        truth = 0.64 * 2.38 * G
        assert pen.window_s == (0.02, 0.15)
        pulls.append((pen.decel_m_s2 - truth) / pen.decel_err_m_s2)
        assert pen.line["decel_m_s2"] == pytest.approx(truth, abs=5 * pen.line.err("decel_m_s2"))
    pulls = np.array(pulls)
    assert np.abs(pulls).max() < 4
    assert 0.4 < pulls.std() < 2.0  # errors neither wildly small nor large


def test_flatness_passes_constant_and_fails_ramp():
    flat = fit_penetration(synthetic_trajectory(2.38, rate_hz=2000, noise_y_m=5e-5,
                                                source="tracking", seed=3))
    assert flat.flatness.stats["flat"]
    assert abs(flat.flatness["relative_change"]) < 0.1
    # Deceleration growing by 8 m/s^2 over the window (about half its mean).
    ramp = fit_penetration(synthetic_trajectory(2.38, rate_hz=2000, noise_y_m=5e-5,
                                                source="tracking", seed=3,
                                                decel_slope_m_s3=60.0))
    assert not ramp.flatness.stats["flat"]
    assert ramp.flatness.stats["p_value"] < 1e-3
    assert ramp.flatness["slope_m_s3"] == pytest.approx(60.0, rel=0.2)


def test_penetration_without_window_is_false_with_reason():
    tr = synthetic_trajectory(2.0, rate_hz=2000, t_end_s=0.021)
    pen = fit_penetration(tr, window_s=(0.02, 0.021))
    assert not pen and "only" in pen.reason
    assert not pen.flatness and not pen.line
    assert np.isnan(pen.decel_m_s2)


def test_alpha_through_origin():
    rng = np.random.default_rng(0)
    v0 = np.array([0.8, 1.12, 1.6, 2.38, 3.0, 3.63])
    err = 0.02 * 0.64 * v0 * G
    a = 0.64 * v0 * G + rng.normal(0, err)
    fit = fit_alpha(v0, a, err)
    assert fit["alpha_s_per_cm"] == pytest.approx(0.0064, abs=3 * fit.err("alpha_s_per_cm"))
    assert fit.err("alpha_s_per_cm") < 2e-4
    assert fit["t_stop_s"] == pytest.approx(1 / (0.64 * G), rel=0.03)
    assert fit.window == (0.8, 3.63)
    assert not fit_alpha([], [])
    assert "no run" in fit_alpha([1.0], [np.nan]).reason


def test_stopping_time_and_depth():
    tr = synthetic_trajectory(2.38, rate_hz=5000)
    st = stopping_time(tr)
    truth = tr.meta["synthetic"]["t_stop_s"]
    # v falls below 5 % of v0 one twentieth of the way before the stop.
    assert st["t_stop_s"] == pytest.approx(truth - 0.05 / (0.64 * G), abs=2e-3)
    assert st["depth_m"] == pytest.approx(np.interp(st["t_stop_s"], tr.data.t_s, tr.data.y_m))
    never = stopping_time(synthetic_trajectory(2.38, rate_hz=5000, t_end_s=0.08))
    assert not never and "never slowed" in never.reason
    depth = fit_depth_vs_v0([1.0, 2.0, 3.0], [0.05, 0.1, 0.15])
    assert depth["slope_s"] == pytest.approx(0.05)


def test_mean_force_from_column_and_from_mass():
    t = np.arange(0, 0.2, 1e-5)
    rng = np.random.default_rng(1)
    f = 0.57 + rng.normal(0, 0.05, len(t))
    d = pd.DataFrame({"t_s": t, "y_m": t, "v_m_s": np.ones_like(t),
                      "a_m_s2": G - f / 0.0322, "F_N": f})
    tr = Trajectory(d, {"source": "simulation", "v0_m_s": 1.0, "projectile_mass_kg": 0.0322})
    mf = mean_force(tr)
    assert mf.window == (0.100, 0.108)
    assert mf["F_N"] == pytest.approx(0.57, abs=4 * mf.err("F_N"))
    tr2 = Trajectory(d.drop(columns=["F_N"]), tr.meta)
    assert mean_force(tr2)["F_N"] == pytest.approx(mf["F_N"])
    tr3 = Trajectory(d.drop(columns=["F_N"]), {"source": "tracking", "v0_m_s": 1.0})
    assert "mass" in mean_force(tr3).reason


def _kd_trajectory(v0, d1, kappa, rate=2000, t_end=0.15):
    sol = solve_ivp(lambda t, s: [s[1], G - s[1] ** 2 / d1 - kappa * s[0]], (0, t_end),
                    [0.0, v0], t_eval=np.arange(0, t_end, 1 / rate), rtol=1e-10, atol=1e-12)
    y, v = sol.y
    a = G - v**2 / d1 - kappa * y
    d = pd.DataFrame({"t_s": sol.t, "y_m": y, "v_m_s": v, "a_m_s2": a})
    return Trajectory(d, {"source": "simulation", "v0_m_s": v0})


def test_katsuragi_durian_recovered_and_preferred():
    tr = _kd_trajectory(2.0, d1=0.12, kappa=300.0)
    y = tr.data["y_m"].to_numpy()
    tr.data["y_m"] = y + np.random.default_rng(0).normal(0, 2e-5, len(y))
    laws = fit_force_laws(tr, window_s=(0.02, 0.15))
    kd = laws["Katsuragi-Durian"]
    assert kd["d1_m"] == pytest.approx(0.12, rel=0.05)
    assert kd["k_over_m_1_s2"] == pytest.approx(300.0, rel=0.05)
    assert kd.stats["delta_aic"] == 0.0
    assert laws["constant"].stats["delta_aic"] > 10
    assert kd.window == (0.02, 0.15)


def test_constant_deceleration_preferred_when_true():
    tr = synthetic_trajectory(2.38, rate_hz=2000, noise_y_m=2e-5, source="tracking", seed=5)
    laws = fit_force_laws(tr)
    const = laws["constant"]
    assert const["decel_m_s2"] == pytest.approx(0.64 * 2.38 * G, rel=0.01)
    # Poncelet contains the constant law (b = 0): no better by more than chance.
    assert laws["Poncelet"].stats["aic"] > const.stats["aic"] - 4
    assert const.stats["delta_aic"] < 4


def test_force_laws_without_window():
    tr = synthetic_trajectory(2.0, rate_hz=2000, t_end_s=0.021)
    laws = fit_force_laws(tr, window_s=(0.02, 0.021))
    assert all(not f for f in laws.values())
    assert all("only" in f.reason for f in laws.values())
