"""Regime boundaries found from the data, and the paper's as overridable defaults."""

from __future__ import annotations

import pytest

from compare._synthetic import synthetic_trajectory
from compare.regimes import find_regimes
from granimpact.errors import InputError


@pytest.mark.parametrize("v0", [1.5, 2.38, 3.63])
def test_detects_impact_and_collapse(v0):
    # A strong impact (15 % of v0 lost in ~5 ms), then alpha v0 g, then rest.
    tr = synthetic_trajectory(v0, impact_fraction=0.15, impact_tau_s=0.004, rate_hz=20000)
    t_stop = tr.meta["synthetic"]["t_stop_s"]
    reg = find_regimes(tr, impact_end_s=None, collapse_s=None)
    assert reg.ok and reg.method == "data"
    assert 0.004 < reg.detected_impact_end_s < 0.03
    assert reg.detected_collapse_s == pytest.approx(t_stop, abs=0.006)
    # The middle segment's slope is the penetration deceleration.
    assert -reg.a_penetration_m_s2 == pytest.approx(0.64 * v0 * 9.81, rel=0.05)
    assert abs(reg.a_collapse_m_s2) < 0.05 * abs(reg.a_penetration_m_s2)
    assert reg.penetration_window_s == (reg.detected_impact_end_s, reg.detected_collapse_s)


def test_paper_defaults_and_overrides():
    tr = synthetic_trajectory(2.38, rate_hz=5000)
    reg = find_regimes(tr)
    assert reg.penetration_window_s == (0.02, 0.15) and reg.method == "paper"
    assert 0.1 < reg.detected_collapse_s < 0.2  # still reported
    reg = find_regimes(tr, impact_end_s=0.03, collapse_s=None)
    assert reg.impact_end_s == 0.03 and reg.method == "user/data"
    assert reg.collapse_s == reg.detected_collapse_s


def test_window_clipped_to_record():
    tr = synthetic_trajectory(2.38, rate_hz=5000, t_end_s=0.1)
    reg = find_regimes(tr)
    assert reg.ok and reg.collapse_s == pytest.approx(0.1)
    assert "past the record's end" in reg.reason


def test_no_impact_is_a_false_result():
    tr = synthetic_trajectory(2.0, rate_hz=5000, t_start_s=-0.05, t_end_s=-0.001)
    reg = find_regimes(tr)
    assert not reg and "no impact" in reg.reason


def test_too_few_points_after_impact():
    tr = synthetic_trajectory(2.0, rate_hz=100, t_start_s=-0.05, t_end_s=0.05)
    reg = find_regimes(tr)
    assert not reg and "only" in reg.reason


def test_bad_boundaries():
    tr = synthetic_trajectory(2.0, rate_hz=2000)
    with pytest.raises(InputError, match="collapse_s"):
        find_regimes(tr, impact_end_s=0.1, collapse_s=0.05)
    with pytest.raises(InputError, match="impact_end_s"):
        find_regimes(tr, impact_end_s=-1)
