"""Fig. 4 on synthetic truth: the per-grain forces over 0.100-0.108 s and the mean force."""

from __future__ import annotations

import pytest

G = 9.81


def test_mean_force_over_the_paper_window(comparison):
    comp, _ = comparison
    r = comp.run_nearest(2.38, "simulation")
    mf = r.mean_force
    assert mf.window == (0.100, 0.108) and mf.stats["method"] == "F_N"
    # F = m (g + alpha v0 g) plus the fluctuations' mean over 8 ms (rms 1 m/s^2 x m).
    assert mf["F_N"] == pytest.approx(0.0322 * G * (1 + 0.64 * 2.38), abs=0.06)


def test_contacts_figure(comparison):
    comp, _ = comparison
    fig = comp.figures["fig4"]
    assert fig.ok and "0.100-0.108 s" in fig.caption
