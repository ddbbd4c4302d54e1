"""granimpact calibrate and predict on the tiny preset: real Optuna trials, reruns, bad input.

The "experiment" is the simulator itself at known parameters (mu = 0.45, gamma_s = 1.6e4)
on a bed seed the calibrations never use (100), sampled at 1 kHz as a camera would; the
calibrations run short tiny-bed drops (2 m/s, 0.03 s window, 5 us step: a few tenths of a
second each).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import simulate
from granimpact import calibration as K
from granimpact import cli
from granimpact.errors import InputError, Note
from granimpact.formats import read_run, read_sweep, surface_crossing_s, write_trajectory

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from calibration_coverage import PARAMS, coverage, realisations  # noqa: E402

TRUTH = {"mu": 0.45, "gamma_s_per_s": 1.6e4}
TINY = dict(preset="tiny", dt_s=5e-6, window_s=(0.0, 0.03),
            bounds="mu=0.2:0.8,gamma_s=3e3:3e4", seeds=2, progress=False)
TINY_CLI = ["--preset", "tiny", "--dt", "5e-6", "--window", "0,0.03",
            "--bounds", "mu=0.2:0.8,gamma_s=3e3:3e4", "--no-progress"]


def _experiment(path: Path, v0: float, seed: int, **contact) -> Path:
    run = simulate.run_drop(v0, preset="tiny", duration_s=0.06, dt_s=5e-6, seed=seed,
                            snapshot_times_s=(), contact_windows_s=(), progress=False,
                            **contact)
    d = run.trajectory.data
    shift, _ = surface_crossing_s(d)
    d = d.assign(t_s=d["t_s"] - shift).iloc[::100][["t_s", "y_m", "v_m_s", "a_m_s2"]]
    write_trajectory(path, d.reset_index(drop=True), {"source": "tracking", "v0_m_s": v0})
    return path.with_suffix(".csv")


@pytest.fixture(scope="module")
def drops(tmp_path_factory):
    where = tmp_path_factory.mktemp("drops")
    return {v0: _experiment(where / f"drop{int(v0 * 100)}", v0, 100 + i, **TRUTH)
            for i, v0 in enumerate((2.0, 1.5, 2.5))}


@pytest.fixture(scope="module")
def calibrated(drops, tmp_path_factory):
    out = tmp_path_factory.mktemp("cal")
    result = K.calibrate(drops[2.0], out=out, budget=6, **TINY)
    return out, result


def _fingerprint(folder: Path) -> dict:
    return {str(f.relative_to(folder)): (f.stat().st_mtime_ns,
                                         hashlib.sha256(f.read_bytes()).hexdigest())
            for f in sorted(folder.rglob("*")) if f.is_file()}


def _started(out: Path) -> int:
    lines = (out / "sweep" / "events.jsonl").read_text().splitlines()
    return sum(json.loads(line)["event"] == "started" for line in lines)


# ------------------------------------------------------------------ a calibration
def test_a_tiny_calibration_writes_its_files_and_every_trial(calibrated):
    out, r = calibrated
    for name in ("calibration.json", "trials.json", "index.html",
                 "figures/calibration_overlay.png", "figures/calibration_overlay.svg",
                 "figures/loss_landscape.png", "figures/loss_landscape.svg"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "calibration.json").read_text())["parameters"] == r["parameters"]
    search = [t for t in r["trials"] if t["kind"] == "search"]
    assert len(search) == 6 and r["trials"][-1]["kind"] == "check"
    assert search[0]["params"] == {"mu": 0.28, "gamma_s_per_s": 8000.0}  # the paper's first
    for t in search:
        assert 0.2 <= t["params"]["mu"] <= 0.8 and 3e3 <= t["params"]["gamma_s_per_s"] <= 3e4
        if t["state"] == "failed":  # the tiny projectile can hang above the mean surface
            assert "before the loss's window does" in t["error"] and t["loss"] is None
            continue
        assert t["state"] == "finished" and len(t["loss_per_seed"]) == 2 and t["loss"] > 0
    assert sum(t["state"] == "finished" for t in search) >= 4
    # the unfitted parameters are the preset's; the fitted ones have an uncertainty
    assert r["parameters"]["k_N_per_m"] == simulate.get_preset("tiny").model.k_N_per_m
    assert set(r["uncertainty"]) == {"mu", "gamma_s_per_s"}
    assert r["uncertainty_method"] in ("profile", "bracket")
    assert r["noise"]["loss"] > 0 and r["noise"]["y_spread_m"] > 0
    assert r["loss_at_best"] == r["trials"][-1]["loss"]
    assert r["trials"][-1]["params"] == {k: r["parameters"][k] for k in r["fitted"]}
    assert r["setup"]["seeds"] == [0, 1] and r["setup"]["preset"]["name"] == "tiny"
    # a table without errors: weighed by the bed's randomness, measured on the first batch
    # for the search, then on the best trials' own seeds for the uncertainty
    first = r["noise"]["realization_search"]
    assert "randomness" in r["loss"]["weighting"] and "alone" in r["loss"]["weighting"]
    assert first["seeds"] == 2 and first["measured_on"] == K.REALIZATION_SEEDS
    assert first["params"] == search[0]["params"] and first["y_spread_m"] > 0
    assert json.loads((out / "trials.json").read_text())["realization"] == first
    real = r["noise"]["realization"]
    finished = {t["number"] for t in search if t["state"] == "finished"}
    assert real["measured_on"] == 2 and real["sets"] == len(real["trials"]) == len(finished)
    assert set(real["trials"]) == finished and real["y_spread_m"] > 0
    assert "best" in r["loss"]["weighting"]
    assert 1 <= real["n_eff_y"] <= real["samples"] and 1 <= real["n_eff_v"] <= real["samples"]
    assert r["noise"]["rise"] == pytest.approx(r["noise"]["loss"] + real["delta"])
    for k in r["fitted"]:
        one, two = r["uncertainty"][k]["interval"], r["uncertainty"][k]["interval_2sigma"]
        assert two[0] <= one[0] <= one[1] <= two[1]
    assert r["loss"]["window_s"] == [0.0, 0.03]
    assert 'alt=\'loss_landscape\'' in (out / "index.html").read_text()


def test_the_figures_are_drawn_again_without_overlaps(calibrated):
    from compare.figures import layout_overlaps

    out, _ = calibrated
    started = _started(out)
    figs = K.draw_calibration(out)
    assert set(figs) == {"calibration_overlay", "loss_landscape"}
    for name, fig in figs.items():
        assert layout_overlaps(fig) == [], name
        assert len(fig.axes) >= 2  # two panels, or a panel and its colour bar
    assert _started(out) == started


def test_each_run_records_the_contact_values_it_used(calibrated):
    out, r = calibrated
    trial = r["trials"][3]
    m = read_sweep(out / "sweep")
    entry = next(e for e in m["runs"] if e["key"] == trial["run_keys"][0])
    run = read_run(out / "sweep" / entry["folder"])
    model = run.meta["config"]["model"]
    assert model["mu"] == pytest.approx(trial["params"]["mu"])
    assert model["gamma_s_per_s"] == pytest.approx(trial["params"]["gamma_s_per_s"])
    assert run.meta["contact_overrides"]["mu"] == pytest.approx(trial["params"]["mu"])


def test_a_rerun_reuses_every_finished_trial_and_run(calibrated, drops):
    out, r = calibrated
    runs_before, started = _fingerprint(out / "sweep" / "runs"), _started(out)
    again = K.calibrate(drops[2.0], out=out, budget=6, **TINY)
    assert _fingerprint(out / "sweep" / "runs") == runs_before  # no file touched
    assert _started(out) == started  # no run started
    assert [t["params"] for t in again["trials"]] == [t["params"] for t in r["trials"]]
    assert again["parameters"] == r["parameters"]


def test_a_rerun_computes_every_loss_again_from_the_runs(calibrated, drops, tmp_path):
    """Losses written by other code (or edited) are not trusted: a rerun computes them,
    and the bed's randomness, again from the finished runs, and starts none."""
    import shutil

    out, r = calibrated
    copy = tmp_path / "cal"
    shutil.copytree(out, copy)
    record = json.loads((copy / "trials.json").read_text())
    for t in record["trials"]:
        if t.get("loss") is not None:
            t["loss"] = 999.0
    record["realization"]["v_spread_m_s"] = 1.0
    (copy / "trials.json").write_text(json.dumps(record))
    started = _started(copy)
    again = K.calibrate(drops[2.0], out=copy, budget=6, **TINY)
    assert _started(copy) == started
    assert [t["loss"] for t in again["trials"]] == [t["loss"] for t in r["trials"]]
    assert again["noise"]["realization"] == r["noise"]["realization"]
    assert again["noise"]["realization_search"] == r["noise"]["realization_search"]


def test_a_run_another_calibration_left_unfinished_does_not_stop_the_measurement(
        calibrated, drops, tmp_path):
    """The bed's randomness is measured on its own runs: a run of the folder that a
    stopped calibration left pending is not one of them."""
    import shutil

    out, r = calibrated
    copy = tmp_path / "cal"
    shutil.copytree(out, copy)
    sweep = json.loads((copy / "sweep" / "sweep.json").read_text())
    sweep["runs"].append(dict(sweep["runs"][0], key="0123456789abcdef", state="pending"))
    (copy / "sweep" / "sweep.json").write_text(json.dumps(sweep))
    again = K.calibrate(drops[2.0], out=copy, budget=6, **TINY)
    assert again["noise"]["realization"] == r["noise"]["realization"]
    assert again["caution"] == r["caution"]


def test_a_larger_budget_adds_trials_after_the_finished_ones(calibrated, drops, tmp_path):
    out, r = calibrated
    import shutil

    copy = tmp_path / "cal"
    shutil.copytree(out, copy)
    started = _started(copy)
    more = K.calibrate(drops[2.0], out=copy, budget=10, **TINY)
    search = [t for t in more["trials"] if t["kind"] == "search"]
    assert [t["params"] for t in search[:6]] == [t["params"] for t in r["trials"][:6]]
    assert len(search) == 10
    # with 8 or more finished trials the surrogate's profile, and the edge rounds where
    # it puts the intervals' ends, each a point not run before
    assert sum(t["state"] == "finished" for t in search) >= 8
    assert more["uncertainty_method"] == "profile"
    edges = [t for t in more["trials"] if t["kind"] == "edge"]
    assert 0 < len(edges) <= 4 * K.EDGE_ROUNDS
    kinds = [t["kind"] for t in more["trials"]]
    assert kinds == ["search"] * 10 + ["edge"] * len(edges) + ["check"]
    # four new trials, the edges and a new check, 2 seeds each
    assert _started(copy) - started == 2 * (4 + len(edges) + 1)
    # run again: the same surrogate puts the edges at the same points, whose runs exist
    started = _started(copy)
    again = K.calibrate(drops[2.0], out=copy, budget=10, **TINY)
    assert _started(copy) == started
    assert [t["params"] for t in again["trials"]] == [t["params"] for t in more["trials"]]
    assert again["uncertainty"] == more["uncertainty"]


def test_a_run_is_measured_as_the_experiment_was(tmp_path):
    """The loss compares like with like: a run's y at the experiment's frames, its v
    through the experiment's own Savitzky-Golay filter. A "tracked" table made from a
    run exactly so is that run's measurement to rounding; the run's exact v is not."""
    from granimpact.kinematics import savgol_derivatives

    run = simulate.run_drop(2.0, preset="tiny", duration_s=0.06, dt_s=5e-6, seed=100,
                            snapshot_times_s=(), contact_windows_s=(), progress=False,
                            out=tmp_path / "run")
    d = run.trajectory.data
    shift, _ = surface_crossing_s(d)
    t = np.arange(-10, 55) * 1e-3  # 1 kHz frames, one at the surface crossing
    y = np.interp(t, d["t_s"] - shift, d["y_m"])
    y[10] = 0.0  # (to rounding): the table's own crossing is the run's
    y[20] = np.nan  # a frame the tracker lost
    v, a = savgol_derivatives(t, y, window=11, split_at=0.0)
    table = pd.DataFrame({"t_s": t, "y_m": y, "v_m_s": v, "a_m_s2": a})
    write_trajectory(tmp_path / "drop", table, {"source": "tracking", "v0_m_s": 2.0,
                                                "savgol_window": 11, "savgol_polyorder": 2})
    exp = K._experiment(tmp_path / "drop.csv", (0.0, 0.04))
    assert exp["filter"]["window"] == 11
    ys, vs = K._sim_at(tmp_path / "run", exp)
    np.testing.assert_allclose(ys, exp["y"], atol=1e-12)
    np.testing.assert_allclose(vs, exp["v"], atol=1e-9)
    exact = np.interp(exp["t"], d["t_s"] - shift, d["v_m_s"])
    assert np.max(np.abs(exact - exp["v"])) > 0.01  # the filter smooths the impact by cm/s
    # a table with its own v (no filter said) is compared with the run's exact v
    write_trajectory(tmp_path / "own", table, {"source": "tracking", "v0_m_s": 2.0})
    own = K._experiment(tmp_path / "own.csv", (0.0, 0.04))
    assert own["filter"] is None
    np.testing.assert_allclose(K._sim_at(tmp_path / "run", own)[1], exact, atol=1e-12)


# ------------------------------------------------------------------ the bed's randomness
def test_the_weights_make_the_loss_at_the_truth_a_reduced_chi_squared():
    """Experiment = truth + its own realisation of the bed + the tracking's white errors,
    a trial's seeds = truth + theirs: with sigma^2 = err^2 + (1 + 1/S) s^2 the loss at the
    truth averages 1 per term (2 in all), the expectation the caution holds it to."""
    rng = np.random.default_rng(3)
    n, seeds, e_y, e_v = 150, 2, 5e-4, 2.5e-3
    t = np.linspace(0, 0.15, n)
    dt = t[1] - t[0]
    y0, v0 = 0.1 * t, 2.0 - 10 * t
    exact, measured, reals, known = [], [], [], None
    for _ in range(400):
        ys, vs = realisations(rng, K.REALIZATION_SEEDS, n, dt)  # the trials' seeds first
        ey, ev = realisations(rng, 1, n, dt)
        exp = {"t": t, "y": y0 + ey[0] + e_y * rng.normal(size=n),
               "v": v0 + ev[0] + e_v * rng.normal(size=n),
               "sy_track": np.full(n, e_y), "sv_track": np.full(n, e_v), "errors": True}
        real = K.realization(exp, [(y0 + ys, v0 + vs)], seeds)
        ys, vs = ys[:seeds], vs[:seeds]
        if known is None:  # the process's own variance, from many curves
            ky, kv = realisations(np.random.default_rng(0), 4000, n, dt)
            known = dict(real, y_spread_m=float(np.sqrt(ky.var(0).mean())),
                         v_spread_m_s=float(np.sqrt(kv.var(0).mean())))
        exact.append(K._chi2(K.weigh(exp, known), (y0 + ys).mean(0), (v0 + vs).mean(0)))
        measured.append(K._chi2(K.weigh(exp, real), (y0 + ys).mean(0), (v0 + vs).mean(0)))
        reals.append(real)
    assert np.mean(exact) == pytest.approx(2.0, rel=0.06)  # (1 + 1/S): 1.5 s^2, not s^2
    # weighed by a spread measured on four seeds the loss is higher on average (1/s^2 of
    # a scattered estimate is: measured 2.53), its median lower (1.72)
    assert 2.0 < np.mean(measured) < 3.0 and 1.4 < np.median(measured) < 2.2
    # the spread measured on four seeds is right on average (its square is unbiased)
    assert np.mean([r["v_spread_m_s"] ** 2 for r in reals]) == pytest.approx(
        known["v_spread_m_s"] ** 2, rel=0.1)
    # y's deviation, an integral, persists: fewer independent samples than v's
    assert np.median([r["n_eff_y"] for r in reals]) < np.median([r["n_eff_v"] for r in reals])
    assert np.median([r["n_eff_v"] for r in reals]) < n / 5


def test_one_sigma_from_the_rise_covers_the_truth_as_often_as_it_should():
    """An amplitude fitted to an experiment that is one realisation of the bed, with the
    trials on two common seeds and the randomness measured on four: the interval from
    the loss's rise ``delta`` (the calibration's rule, without the trials' own noise,
    which a linear model does not have) holds the truth at least as often as one and
    two sigma should. Measured: 0.84 and 0.98, the scatter of the fitted amplitude 0.70
    of the stated sigma: on the safe side. (The information-weighted alternative,
    2 / (n_eff_y + n_eff_v), measured 0.57-0.63 at one sigma with the randomness
    measured on two seeds: y and v share their information, v being y's derivative.)"""
    rng = np.random.default_rng(7)
    n = 150
    t = np.linspace(0, 0.15, n)
    dt = t[1] - t[0]
    shape_y, shape_v = 0.1 * t, 2 * (1 - t / 0.15)
    one = two = 0
    found, sigmas = [], []
    draws = 400
    for _ in range(draws):
        sy, sv = realisations(rng, K.REALIZATION_SEEDS, n, dt)  # the first two: the trials'
        ey, ev = realisations(rng, 1, n, dt)
        exp = {"t": t, "y": shape_y + ey[0] + 5e-4 * rng.normal(size=n),
               "v": shape_v + ev[0] + 2.5e-3 * rng.normal(size=n),
               "sy_track": np.full(n, 5e-4), "sv_track": np.full(n, 2.5e-3), "errors": True}
        real = K.realization(exp, [(shape_y + sy, shape_v + sv)], 2)  # the first trial's
        sy, sv = sy[:2], sv[:2]
        w = K.weigh(exp, real)
        a = np.linspace(0.8, 1.2, 5)
        L = [K._chi2(w, x * shape_y + sy.mean(0), x * shape_v + sv.mean(0)) for x in a]
        c2, c1, _ = np.polyfit(a, L, 2)
        a0, sig = -c1 / (2 * c2), math.sqrt(2 * real["delta"] / (2 * c2))
        one += abs(a0 - 1) <= sig
        two += abs(a0 - 1) <= 2 * sig
        found.append(a0)
        sigmas.append(sig)
    assert 0.62 < one / draws < 0.92 and two / draws > 0.9, (one / draws, two / draws)
    assert 0.55 < np.std(found) / np.median(sigmas) < 1.1


def test_the_caution_says_what_the_intervals_leave_out():
    unmeasured = {"noise": {"realization": None}}
    assert "could not be measured" in K._caution(unmeasured, {})
    real = {"n_eff_y": 2.0, "n_eff_v": 8.0}
    ok = {"noise": {"realization": real}, "loss_at_best": 3.0,
          "loss": {"expected": K._expected(real)}}
    assert K._expected(real)["sd"] == pytest.approx(math.sqrt(1 + 0.25))
    assert K._caution(ok, {}) == ""
    bad = dict(ok, loss_at_best=2 + 3.5 * math.sqrt(1.25))
    assert "misses this drop" in K._caution(bad, {})
    bracket = dict(ok, uncertainty_method="bracket")
    assert "not a statistical interval" in K._caution(bracket, {})
    assert K._caution(dict(ok, uncertainty_method="profile"), {}) == ""


# ------------------------------------------------------------------ the uncertainty
def _unit_trials(loss, points, bounds):
    """Search trials at ``points`` (unit coordinates of mu and gamma_s), losses known."""
    return [{"kind": "search", "number": i, "loss": loss(u, w),
             "params": {"mu": K._from_unit("mu", u, bounds),
                        "gamma_s_per_s": K._from_unit("gamma_s_per_s", w, bounds)}}
            for i, (u, w) in enumerate(points)]


def _with_edges(trials, loss, bounds, rise, rounds):
    """The calibration's edge rounds, the loss known: trials where the profile puts the
    one-sigma ends, then the profile again."""
    params = ("mu", "gamma_s_per_s")
    for _ in range(rounds):
        for e in K.edge_points(trials, params, bounds, rise):
            u, w = (K._to_unit(k, e[k], bounds) for k in params)
            trials.append({"kind": "edge", "number": len(trials), "loss": loss(u, w),
                           "params": e})
    return K.uncertainty(trials, params, bounds, rise)


def test_the_profile_of_a_quadratic_is_its_known_curvature():
    # loss = 1 + ((u - 0.4) / 0.1)^2 + ((w - 0.6) / 0.2)^2 in unit coordinates; rise 0.25:
    # the parameters within 0.25 of the minimum lie 0.05 and 0.1 from it. Half the trials
    # near the minimum, as a search puts them; two edge rounds (without them the ends
    # were 0.005-0.02 wide of these)
    bounds = {"mu": (0.0, 1.0), "gamma_s_per_s": (1e3, 1e5)}

    def loss(u, w):
        return 1 + ((u - 0.4) / 0.1) ** 2 + ((w - 0.6) / 0.2) ** 2

    rng = np.random.default_rng(1)
    points = np.vstack([rng.uniform(0, 1, (20, 2)),
                        np.array([0.4, 0.6]) + rng.uniform(-0.3, 0.3, (20, 2))])
    res = _with_edges(_unit_trials(loss, points, bounds), loss, bounds, 0.25, 2)
    assert res["method"] == "profile" and res["clipped"] == []
    assert res["best"]["mu"] == pytest.approx(0.4, abs=0.01)
    assert math.log10(res["best"]["gamma_s_per_s"]) == pytest.approx(4.2, abs=0.02)
    assert res["interval"]["mu"] == pytest.approx([0.35, 0.45], abs=0.006)
    lo, hi = res["interval"]["gamma_s_per_s"]
    assert math.log10(lo) == pytest.approx(4.2 - 0.2, abs=0.012)
    assert math.log10(hi) == pytest.approx(4.2 + 0.2, abs=0.012)
    lo2, hi2 = res["interval_2sigma"]["mu"]  # a rise of 4 x 0.25: twice as far
    assert (lo2, hi2) == pytest.approx((0.3, 0.5), abs=0.012)
    # the edges: the points that hold each interval's ends, inside the one-sigma region
    assert len(res["edges"]) == 4
    assert res["edges"][0]["mu"] == pytest.approx(res["interval"]["mu"][0])
    assert res["edges"][0]["gamma_s_per_s"] == pytest.approx(10 ** 4.2, rel=0.05)


def test_the_profile_follows_a_curved_valley():
    """A banana: the loss is low along w = 0.2 + 0.6 u^2 and rises slowly along it. After
    the edge rounds the profile's intervals are those of the loss itself (brute force on a
    fine grid, the second code) within 0.05 of the range: measured, u 0.165-0.81 and w
    0.205-0.59 against 0.15-0.85 and 0.204-0.636, the upper ends short by 0.04-0.045
    (before the rounds 0.21-0.82 and 0.22-0.595)."""
    bounds = {"mu": (0.0, 1.0), "gamma_s_per_s": (1e3, 1e5)}

    def loss(u, w):
        return 1 + ((w - 0.2 - 0.6 * u ** 2) / 0.04) ** 2 + ((u - 0.5) / 0.35) ** 2

    rng = np.random.default_rng(4)
    u = rng.uniform(0, 1, 30)  # half along the valley, as a search puts them
    points = np.vstack([rng.uniform(0, 1, (30, 2)),
                        np.c_[u, np.clip(0.2 + 0.6 * u ** 2 + rng.normal(0, 0.08, 30), 0, 1)]])
    res = _with_edges(_unit_trials(loss, points, bounds), loss, bounds, 1.0, K.EDGE_ROUNDS)
    g = np.linspace(0, 1, 2001)
    U, W = np.meshgrid(g, g, indexing="ij")
    inside = loss(U, W) <= loss(U, W).min() + 1.0
    assert res["interval"]["mu"] == pytest.approx([U[inside].min(), U[inside].max()],
                                                  abs=0.05)
    lo, hi = (K._to_unit("gamma_s_per_s", v, bounds) for v in res["interval"]["gamma_s_per_s"])
    assert (lo, hi) == pytest.approx((W[inside].min(), W[inside].max()), abs=0.05)


def test_the_profile_covers_the_truth_along_a_valley_as_often_as_it_should():
    """The calibration's statistics end to end on a model with a curved valley of traded
    parameters (benchmarks/calibration_coverage.py: the experiment one realisation of
    the bed, 40 trials at random points on two common seeds, the randomness measured on
    four, the rise from n_eff and the trials' noise, the profile of the surrogate). Over
    30 random truths, without the edge rounds to keep the suite fast, the one-sigma
    intervals hold the truth at least as often as one sigma should, the two-sigma ones
    as two should, and they are not the whole range. (The benchmark's 200 draws, edge
    rounds included, are in docs/calibration.md.)"""
    res = coverage(30, edges=0)
    for k in PARAMS:
        assert res[k]["one"] >= 0.68 and res[k]["two"] >= 0.9, res
        assert res[k]["width"] < 0.8, res
    assert res["methods"] == ["profile"]


def test_too_few_trials_fall_back_to_the_bracket():
    bounds = {"mu": (0.0, 1.0)}
    trials = [{"kind": "search", "number": i, "loss": 5 - (u - 0.5) ** 2 + 0.01 * i,
               "params": {"mu": u}} for i, u in enumerate(np.linspace(0, 1, 4))]
    res = K.uncertainty(trials, ("mu",), bounds, 0.05)
    assert res["method"] == "bracket" and "needs 5 or more" in res["reason"]
    assert res["best"]["mu"] == 0.0 and res["edges"] == []


def test_the_stable_limit_is_the_contact_models():
    model = simulate.get_preset("tiny").model
    m_min = simulate.get_preset("tiny").bed.m_small_kg
    for key in ("k_N_per_m", "gamma_n_per_s", "gamma_s_per_s"):
        limit = K.stable_limit(key, model, m_min, 5e-6)
        assert dataclasses.replace(model, **{key: 0.999 * limit}).stable_dt_s(m_min) > 5e-6
        assert dataclasses.replace(model, **{key: 1.001 * limit}).stable_dt_s(m_min) < 5e-6


# ------------------------------------------------------------------ predict
def test_predict_simulates_the_other_drops_and_compares_them(calibrated, drops, tmp_path):
    out, r = calibrated
    assert cli.main(["predict", str(out / "calibration.json"), str(drops[1.5]),
                     str(drops[2.5]), "--out", str(tmp_path / "p"), "--no-progress",
                     "--json"]) == 0
    p = json.loads((tmp_path / "p" / "prediction.json").read_text())
    assert [d["v0_m_s"] for d in p["drops"]] == [1.5, 2.5]
    assert p["parameters"] == {k: r["parameters"][k] for k in p["parameters"]}
    assert all(d["loss"] > 0 and d["rms_y_m"] > 0 for d in p["drops"])
    assert set(p["alpha_s_per_cm"]) == {"experiment", "prediction"}
    for name in ("residuals.csv", "figures/prediction.png", "report/index.html"):
        assert (tmp_path / "p" / name).stat().st_size > 0, name
    # the runs are the calibration's seeds at each drop's own v0, with its parameters
    runs = read_sweep(tmp_path / "p" / "sweep")["runs"]
    assert sorted((e["v0_m_s"], e["seed"]) for e in runs) == [(1.5, 0), (1.5, 1), (2.5, 0),
                                                              (2.5, 1)]
    assert all(e["config"]["mu"] == r["parameters"]["mu"] for e in runs)


# ------------------------------------------------------------------ --params-from
def test_params_from_round_trips_through_simulate_and_sweep(calibrated, tmp_path):
    out, r = calibrated
    cal = str(out / "calibration.json")
    run_args = ["--v0", "1", "--preset", "tiny", "--duration", "0.01", "--dt", "5e-6",
                "--snapshots", "", "--contact-windows", "none", "--no-progress"]
    assert cli.main(["simulate", *run_args, "--params-from", cal,
                     "--out", str(tmp_path / "a")]) == 0
    used = read_run(tmp_path / "a").meta["config"]["model"]
    for k in ("k_N_per_m", "gamma_n_per_s", "gamma_s_per_s", "mu"):
        assert used[k] == pytest.approx(r["parameters"][k])
    assert cli.main(["simulate", *run_args, "--params-from", cal, "--mu", "0.3",
                     "--out", str(tmp_path / "b")]) == 0  # a flag given beside it wins
    used = read_run(tmp_path / "b").meta["config"]["model"]
    assert used["mu"] == 0.3 and used["gamma_s_per_s"] == pytest.approx(
        r["parameters"]["gamma_s_per_s"])
    assert cli.main(["sweep", "--v0", "1", "--runs", "1", "--preset", "tiny", "--duration",
                     "0.01", "--dt", "5e-6", "--snapshots", "", "--no-progress",
                     "--params-from", cal, "--out", str(tmp_path / "s")]) == 0
    cfg = read_sweep(tmp_path / "s")["runs"][0]["config"]
    assert cfg["mu"] == pytest.approx(r["parameters"]["mu"])
    # without --preset, the calibration's bed
    assert cli.main(["simulate", *[a for a in run_args if a not in ("--preset", "tiny")],
                     "--params-from", cal, "--out", str(tmp_path / "c")]) == 0
    meta = read_run(tmp_path / "c").meta
    assert meta["config"]["preset"] == "tiny" and meta["config"]["model"]["mu"] == \
        pytest.approx(r["parameters"]["mu"])


# ------------------------------------------------------------------ the command line
def test_the_calibrate_command_runs_and_says_what_it_wrote(drops, tmp_path):
    done = subprocess.run([sys.executable, "-m", "granimpact", "calibrate", str(drops[2.0]),
                           "--out", str(tmp_path / "c"), "--budget", "2", "--seeds", "2",
                           *TINY_CLI],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    last = done.stdout.strip().splitlines()[-1]
    assert last.startswith(f"wrote {tmp_path / 'c'}/calibration.json: mu = ")
    assert "Traceback" not in done.stderr
    assert (tmp_path / "c" / "calibration.json").exists()


# ------------------------------------------------------------------ bad input
def _one_line_error(argv, capsys) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


@pytest.mark.parametrize("extra, says", [
    (["--params", "mu,friction"], "unknown parameter 'friction'; choose from k, gamma_n"),
    (["--bounds", "mu=0.8:0.2"], "mu=0.8:0.2 is empty or inverted"),
    (["--bounds", "mu=0.5:0.5"], "mu=0.5:0.5 is empty or inverted"),
    (["--bounds", "gamma_s=1e3:2e5"], "gamma_s < 1.33e+05 1/s"),
    (["--params", "k", "--bounds", "k=1e3:1e7"], "k < 3.92e+06 kg/s^2"),
    (["--bounds", "mu=a:b"], "LOW and HIGH must be numbers"),
    (["--budget", "0"], "`--budget` must be >= 1, got 0"),
    (["--window", "0.1,0.05"], "give 0 <= START < END"),
])
def test_bad_calibrate_input_is_one_line_and_keeps_the_trials(calibrated, drops, extra, says,
                                                              capsys):
    out, _ = calibrated
    before = _fingerprint(out)
    argv = ["calibrate", str(drops[2.0]), "--out", str(out), "--budget", "6", "--seeds", "2",
            *TINY_CLI, *extra]
    line = _one_line_error(argv, capsys)
    assert says in line, line
    assert _fingerprint(out) == before  # finished trials (and everything else) kept


def test_a_tracked_file_without_v0_is_refused(drops, tmp_path, capsys):
    traj = tmp_path / "nov0.csv"
    traj.write_bytes(Path(drops[2.0]).read_bytes())
    meta = json.loads(Path(drops[2.0]).with_suffix(".json").read_text())
    del meta["v0_m_s"]
    traj.with_suffix(".json").write_text(json.dumps(meta))
    line = _one_line_error(["calibrate", str(traj), "--out", str(tmp_path / "o"), *TINY_CLI],
                           capsys)
    assert "v0_m_s" in line and "nov0.csv" in line


def test_a_calibration_folder_of_other_settings_is_refused(calibrated, drops):
    out, _ = calibrated
    with pytest.raises(InputError, match="other settings .*seeds"):
        K.calibrate(drops[2.0], out=out, budget=6, **{**TINY, "seeds": 3})


def test_a_calibration_from_another_bed_is_refused(calibrated, drops, tmp_path, capsys):
    out, _ = calibrated
    cal = str(out / "calibration.json")
    line = _one_line_error(["predict", cal, str(drops[1.5]), "--preset", "small", "--out",
                            str(tmp_path / "p")], capsys)
    assert "another bed ('tiny')" in line and "bed.n_small 252 there, 1680 here" in line
    line = _one_line_error(["simulate", "--v0", "1", "--preset", "paper", "--params-from", cal,
                            "--out", str(tmp_path / "r")], capsys)
    assert line.startswith("granimpact simulate: error: --params-from") and "another bed" in line
    assert not (tmp_path / "p").exists()


def test_a_drop_of_another_projectile_is_said(calibrated, drops, tmp_path):
    out, _ = calibrated
    meta = json.loads(Path(drops[1.5]).with_suffix(".json").read_text())
    meta["options"] = {"diameter_m": 0.0446}
    other = tmp_path / "big.csv"
    other.write_bytes(Path(drops[1.5]).read_bytes())
    other.with_suffix(".json").write_text(json.dumps(meta))
    # said before anything runs: a scheduler where nothing listens stops it right after
    with pytest.warns(Note, match="tracked with a 4.46 cm projectile; the calibration's is "
                                  "1.82 cm"), pytest.raises(InputError, match="no Dask"):
        K.predict(out / "calibration.json", [other], out=tmp_path / "q", progress=False,
                  scheduler="tcp://127.0.0.1:9")


def test_a_labs_own_table_is_the_same_experiment(drops, tmp_path):
    """The tracked drop as a bare table in cm and ms (no sidecar, v0 given) is the
    experiment the trajectory file is: the same samples, v0 and weighting."""
    import pandas as pd

    d = pd.read_csv(drops[2.0])
    # bare columns in cm and ms: v in cm/ms
    pd.DataFrame({"t": d["t_s"] * 1e3, "y": d["y_m"] * 100, "v": d["v_m_s"] * 0.1}).to_csv(
        tmp_path / "own.csv", index=False)
    a = K._experiment(drops[2.0], (0.0, 0.03))
    b = K._experiment(tmp_path / "own.csv", (0.0, 0.03), units="cm,ms", v0_m_s=2.0)
    assert b["v0"] == a["v0"] == 2.0
    for key in ("t", "y", "v", "sy", "sv"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=key)


def test_the_tracking_errors_weight_the_loss(drops, tmp_path):
    """A trajectory with y_err_m and v_err_m_s (as `granimpact track` writes) is weighted
    by them, sample by sample; samples without their errors are left out."""
    import pandas as pd

    d = pd.read_csv(drops[2.0])
    rng = np.random.default_rng(3)
    d["y_err_m"] = rng.uniform(2e-4, 6e-4, len(d))
    d["v_err_m_s"] = rng.uniform(2e-3, 6e-3, len(d))
    d.loc[d.index[len(d) // 2], "v_err_m_s"] = np.nan
    path = tmp_path / "weighted.csv"
    write_trajectory(path, d, {"source": "tracking", "v0_m_s": 2.0})
    plain = K._experiment(drops[2.0], (0.0, 0.03))
    exp = K._experiment(path, (0.0, 0.03))
    assert "tracking's errors" in exp["weighting"] and "scales" in plain["weighting"]
    assert len(exp["t"]) == len(plain["t"]) - 1  # the sample without v_err_m_s
    keep = np.isin(plain["t"], exp["t"])
    np.testing.assert_allclose(exp["y"], plain["y"][keep])
    # each sample keeps its own errors (matched by depth: the loss's clock is shifted)
    rows = d.set_index("y_m").loc[exp["y"]]
    np.testing.assert_allclose(exp["sy"], rows["y_err_m"].to_numpy())
    np.testing.assert_allclose(exp["sv"], rows["v_err_m_s"].to_numpy())


