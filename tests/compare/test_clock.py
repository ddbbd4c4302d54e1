"""One clock for both producers: t = 0 where the projectile's bottom reaches the mean surface.

Tracking puts t = 0 there; the simulator at the first contact with a grain, which on a
rough bed comes 1-3 ms earlier. compare shifts every run by its own crossing time when it
reads it, so the overlays, the regime windows and the P(F) times mean the same moments.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from compare._runs import load_inputs, on_surface_clock
from compare._runs import read_run_input as read_run
from compare._synthetic import synthetic_trajectory, write_synthetic_run
from compare.analysis import analyse, compare_runs
from compare.report import write_report
from granimpact.formats import Run, Trajectory, surface_crossing_s, write_trajectory

LEAD_S = 0.00213  # first contact to the mean-surface crossing, not on the sample grid


def test_simulation_clock_is_moved_to_the_surface_crossing(tmp_path):
    rate = 1e4
    path = write_synthetic_run(tmp_path / "sim", 2.38, contact_lead_s=LEAD_S, rate_hz=rate,
                               fluct_beta=2.0, fluct_rms_m_s2=1.0, n_in=100)
    raw = pd.read_csv(path / "trajectory.csv")
    assert np.interp(0.0, raw["t_s"], raw["y_m"]) < -4e-3  # above the surface at contact
    run = read_run(path)
    assert run.t_shift_s == pytest.approx(LEAD_S, abs=1 / rate)  # within one sample
    assert run.clock_reason == ""
    d = run.trajectory.data
    assert np.interp(0.0, d["t_s"], d["y_m"]) == pytest.approx(0.0, abs=2.38 / rate)
    # Snapshots and contacts move with the trajectory; the producer's snapshot for
    # 0.02 s still serves for 0.02 s, labelled with its time on the common clock.
    assert list(run.snapshot_times_s) == pytest.approx(
        [t - run.t_shift_s for t in (0.02, 0.05, 0.12, 0.20)])
    assert run.snapshot_near(0.02)["t_s"] == pytest.approx(0.02 - run.t_shift_s)
    c = run.contacts()
    assert c["t_s"].min() >= 0.100 - run.t_shift_s - 1e-9
    assert c["t_s"].max() <= 0.108 - run.t_shift_s + 1e-9
    assert on_surface_clock(run) is run  # once only


def test_tracking_clock_is_left_as_it_is(exp_trajs):
    for run in load_inputs(exp_trajs):
        fps = 2000.0
        assert run.clock_reason == ""
        assert abs(run.t_shift_s) < 0.1 / fps  # tracking's t = 0 is the crossing already
        raw = pd.read_csv(run.path)
        assert np.allclose(run.trajectory.data["t_s"], raw["t_s"] - run.t_shift_s)


def _same_drop_two_clocks(tmp_path):
    """One noise-free drop written twice: as tracking has it, and with the clock started
    LEAD_S earlier, as the simulator would (the drag starting at the same instant)."""
    tr = synthetic_trajectory(2.38, rate_hz=1e4, source="simulation", seed=3)
    exp = tr.data.drop(columns=["F_N"])
    csv_exp, _ = write_trajectory(tmp_path / "drop.csv", exp, {"source": "tracking",
                                                              "v0_m_s": 2.38})
    sim = tr.data.copy()
    sim["t_s"] = sim["t_s"] + LEAD_S
    csv_sim, _ = write_trajectory(tmp_path / "sim.csv", sim, {
        "source": "simulation", "v0_m_s": 2.38, "projectile_mass_kg": 0.0322,
        "t_impact": "t = 0 at the projectile's first contact with a grain"})
    return csv_exp, csv_sim


def test_overlays_and_windows_use_the_common_clock(tmp_path):
    csv_exp, csv_sim = _same_drop_two_clocks(tmp_path)
    comp = compare_runs([csv_exp, csv_sim], out=tmp_path / "out", force_laws=False,
                        progress=False)
    exp, sim = comp.runs
    assert exp.run.t_shift_s == pytest.approx(0.0, abs=1e-9)
    assert sim.run.t_shift_s == pytest.approx(LEAD_S, abs=1e-6)
    # What Fig. 2 and Fig. 3 draw: the two records of the one drop coincide.
    de, ds = exp.run.trajectory.data, sim.run.trajectory.data
    grid = np.linspace(-0.004, 0.2, 500)
    ye = np.interp(grid, de["t_s"], de["y_m"])
    ys = np.interp(grid, ds["t_s"], ds["y_m"])
    assert np.max(np.abs(ye - ys)) < 1e-6  # on their own clocks they differ by ~5 mm
    assert comp.figures["fig2"].ok and comp.figures["fig3"].ok
    # The 0.02-0.15 s window is the same physical interval for both.
    pe, ps = exp.penetration.parabola, sim.penetration.parabola
    assert pe.window == ps.window == (0.02, 0.15)
    assert ps["y_c_m"] == pytest.approx(pe["y_c_m"], abs=1e-6)
    assert ps["decel_m_s2"] == pytest.approx(pe["decel_m_s2"], rel=1e-6)
    # Without the shift the simulation's window would start 2 ms into penetration.
    own = analyse([Run(Trajectory(pd.read_csv(csv_sim), sim.run.meta, "own"), csv_sim,
                       sim.name, clock="surface")], force_laws=False, progress=False)
    y_own = own.runs[0].penetration.parabola["y_c_m"]
    y_then = pe["y_c_m"] - pe["v_c_m_s"] * LEAD_S - 0.5 * pe["decel_m_s2"] * LEAD_S**2
    assert y_own == pytest.approx(y_then, abs=3e-5)
    assert pe["y_c_m"] - y_own > 2e-3  # 2 mm: what the shift is worth at the window centre
    # The shift is written down.
    table = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert table["t_shift_s"].tolist() == pytest.approx([0.0, LEAD_S], abs=1e-6)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["runs"][1]["t_shift_s"] == pytest.approx(LEAD_S, abs=1e-6)
    assert "y_m = 0" in summary["conventions"]


def test_a_drop_that_stops_above_the_surface_keeps_its_clock(tmp_path):
    tr = synthetic_trajectory(0.5, rate_hz=2000, source="tracking")
    d = tr.data.copy()
    d["y_m"] = d["y_m"] - 0.05  # rests 5 cm above the mean surface line
    csv, _ = write_trajectory(tmp_path / "weak.csv", d, tr.meta)
    t, why = surface_crossing_s(d)
    assert np.isnan(t) and "never reaches" in why
    run = load_inputs([csv])[0]
    assert run.t_shift_s == 0.0 and "own t = 0 is kept" in run.clock_reason
    assert np.allclose(run.trajectory.data["t_s"], d["t_s"], rtol=0, atol=1e-12)
    page = write_report([csv], out=tmp_path / "r", force_laws=False, progress=False)
    assert "never reaches the mean surface" in page.read_text()


def test_crossing_between_samples_and_records_without_one():
    d = pd.DataFrame({"t_s": [-2e-3, -1e-3, 0.0, 1e-3], "y_m": [-3e-3, -1e-3, 3e-3, 5e-3]})
    assert surface_crossing_s(d)[0] == pytest.approx(-0.75e-3)
    d.loc[1, "y_m"] = np.nan  # a frame not found is skipped
    assert surface_crossing_s(d)[0] == pytest.approx(-1e-3)
    starts_at = pd.DataFrame({"t_s": [0.0, 1e-3], "y_m": [0.0, 1e-3]})
    assert surface_crossing_s(starts_at) == (0.0, "")
    inside = pd.DataFrame({"t_s": [0.0, 1e-3], "y_m": [1e-3, 2e-3]})
    t, why = surface_crossing_s(inside)
    assert np.isnan(t) and "starts below" in why


def test_report_shows_the_shift(tmp_path, exp_trajs):
    sim = write_synthetic_run(tmp_path / "sim", 2.38, contact_lead_s=LEAD_S, rate_hz=1e4,
                              n_in=100)
    page = write_report(exp_trajs[1:], sim=[sim], out=tmp_path / "r", force_laws=False,
                        progress=False)
    html = page.read_text()
    assert "t = 0 shift (ms)" in html
    assert f"{LEAD_S * 1e3:+.3f}" in html
    assert "reaches the mean bed" in html
