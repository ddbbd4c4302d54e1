"""Fig. 5 on synthetic truth: P(F) in the semicircle, time invariant during penetration,
exponential beyond F*, F* = 0.047 mN s/cm x v0."""

from __future__ import annotations

import json

import pytest


def test_fstar_slope(comparison):
    comp, out = comparison
    fa = comp.forces
    assert fa.ok and list(fa.fstar) == [0.6, 1.12, 1.8, 2.38, 3.0]
    sl = fa.slope["inflection"]
    assert sl["slope_mN_s_per_cm"] == pytest.approx(0.047, abs=3 * sl.err("slope_mN_s_per_cm"))
    assert sl.err("slope_mN_s_per_cm") < 0.01
    ks = fa.slope["ks"]
    assert ks["slope_mN_s_per_cm"] == pytest.approx(0.047, rel=0.3)
    for v, d in fa.fstar.items():
        tail = d["tail"]
        assert tail["F0_N"] == pytest.approx(0.6 * 4.7e-3 * v, abs=4 * tail.err("F0_N"))
    s = json.loads((out / "summary.json").read_text())
    assert s["forces"]["slope"]["inflection"]["params"]["slope_mN_s_per_cm"] == pytest.approx(
        sl["slope_mN_s_per_cm"])


def test_time_invariance_during_penetration(comparison):
    comp, _ = comparison
    same = comp.forces.same_distribution
    assert same.name == "P(F) at 0.05 s vs 0.12 s"
    assert same.stats["same"]


def test_distribution_figure(comparison):
    comp, _ = comparison
    assert comp.figures["fig5"].ok and comp.figures["fig1"].ok
    dist = comp.forces.groups[comp.forces.fig5_group()]
    assert comp.forces.fig5_group() == 1.12
    assert sorted(dist.table["t_s"].unique()) == [0.02, 0.05, 0.12, 0.2]
