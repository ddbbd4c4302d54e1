"""Fig. 3 on synthetic truth: drag fluctuations with beta = 2.1 in the penetration window
(0.02-0.15 s) of a drop at 238 cm/s, sampled every 10 microseconds."""

from __future__ import annotations

import pytest

from compare._runs import read_run_input as read_run
from compare.analysis import analyse


def test_beta_of_the_238_run_at_the_simulation_rate(sim_runs):
    comp = analyse([read_run(sim_runs[3])], force_laws=False, progress=False)
    r = comp.runs[0]
    assert r.run.v0_m_s == pytest.approx(2.38)
    assert comp.settings["spectrum_rate_hz"] == pytest.approx(1e5)
    w = r.spectrum["whittle"]
    assert w.window[1] == 1000.0
    assert w.stats["beta_lo"] < 2.1 < w.stats["beta_hi"]
    assert w.err("beta") < 0.25  # the paper quotes +- 0.2
    b = r.spectrum["binned"]
    assert b["beta"] == pytest.approx(2.1, abs=3 * b.err("beta"))


def test_experiment_and_simulation_share_the_sampling(comparison):
    comp, _ = comparison
    # With 2000 fps experiments present, every spectrum is taken at 2000 Hz.
    assert comp.settings["spectrum_rate_hz"] == pytest.approx(2000.0)
    for r in comp.runs:
        spec = r.spectrum["spectrum"]
        assert spec.rate_hz == pytest.approx(2000.0)
        assert spec.duration_s == pytest.approx(0.13, abs=0.002)
    sims = [r for r in comp.runs if r.run.source == "simulation"]
    inside = sum(r.spectrum["whittle"].stats["beta_lo"] < 2.1 < r.spectrum["whittle"].stats[
        "beta_hi"] for r in sims)
    assert inside >= len(sims) - 1
    assert comp.figures["fig3"].ok
