"""Fig. 2 on synthetic truth: constant deceleration alpha v0 g, alpha = 0.0064 s/cm,
stopping time 1/(alpha g) ~ 0.15 s independent of v0, depth linear in v0."""

from __future__ import annotations

import json

import numpy as np
import pytest

G = 9.81


def test_alpha_and_stopping_time(comparison):
    comp, out = comparison
    s = json.loads((out / "summary.json").read_text())
    assert "alpha_s_per_cm" not in s  # experiment and simulation are never pooled
    assert sorted(comp.alpha_by_source) == ["simulation", "tracking"]
    for src, fit in comp.alpha_by_source.items():
        assert fit.n == {"simulation": 5, "tracking": 2}[src]
        assert fit["alpha_s_per_cm"] == pytest.approx(0.0064, abs=4 * fit.err("alpha_s_per_cm")
                                                      + 2e-5), src
        assert fit["t_stop_s"] == pytest.approx(1 / (0.64 * G), abs=4 * fit.err("t_stop_s")
                                                + 2e-4)
        got = s["alpha_s_per_cm_by_source"][src]
        assert got["value"] == pytest.approx(fit["alpha_s_per_cm"]) and got["runs"] == fit.n
    sim = comp.alpha_by_source["simulation"]
    assert sim.err("alpha_s_per_cm") < 1e-4  # as tight as the paper's


def test_each_run_decelerates_at_alpha_v0_g(comparison):
    comp, _ = comparison
    for r in comp.runs:
        truth = 0.64 * r.run.v0_m_s * G
        pen = r.penetration
        assert pen.window_s == (0.02, 0.15)
        # The drag fluctuations (rms 1 m/s^2, 15 Hz corner) move a window's mean by about
        # 0.35 m/s^2 (rms over realizations); the quoted error counts them
        # (tests/compare/test_decel_error.py), so it bounds the miss.
        assert pen.decel_err_m_s2 > 0
        assert abs(pen.decel_m_s2 - truth) < 4 * pen.decel_err_m_s2, r.name
        assert pen.flatness.stats["p_value"] > 0.001


def test_stopping_time_independent_of_v0(comparison):
    comp, _ = comparison
    t = np.array([r.stopping["t_stop_s"] for r in comp.runs])
    v0 = np.array([r.run.v0_m_s for r in comp.runs])
    assert np.all(np.abs(t - 0.965 / (0.64 * G)) < 0.015)  # 3.5 % of v0 goes in the impact
    assert abs(np.polyfit(v0, t, 1)[0]) < 0.01  # no trend with v0 (s per m/s)
    depth = comp.depth_by_source["simulation"]
    # Depth = v0 t_stop / 2 for a constant deceleration from (nearly) v0.
    assert depth["slope_s"] == pytest.approx(0.5 * 0.965**2 / (0.64 * G), rel=0.08)


def test_figure_files(comparison):
    comp, out = comparison
    fig = comp.figures["fig2"]
    assert fig.ok
    png, svg = fig.paths
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20000
    assert svg.read_text().lstrip().startswith("<?xml")
