"""A drop run on the tiny preset: outputs, recorders, consistency, determinism."""

import json

import numba
import numpy as np
import pandas as pd
import pytest

import simulate.simulation as simmod
from granimpact.formats import read_run, read_trajectory
from simulate import Simulation, run_drop

V0 = 0.6


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "v06"
    return run_drop(V0, out=out, preset="tiny", duration_s=0.03,
                    snapshot_times_s=(0.0, 0.01, 0.02), contact_windows_s=((0.004, 0.007),),
                    progress=False)


def test_run_folder_follows_the_documented_format(run):
    p = run.path
    assert sorted(f.name for f in p.iterdir()) == [
        "projectile_contacts.csv", "snapshots", "trajectory.csv", "trajectory.json"]
    meta = json.loads((p / "trajectory.json").read_text())
    for key in ("source", "v0_m_s", "config", "seed", "version", "wall_s", "surface_y_m",
                "snapshots", "projectile_radius_m", "projectile_mass_kg", "area_fraction"):
        assert key in meta
    assert meta["source"] == "simulation" and meta["v0_m_s"] == V0
    assert meta["config"]["model"]["k_N_per_m"] == 3.2e3
    traj = read_trajectory(p / "trajectory.csv")
    assert list(traj.data.columns[:5]) == ["t_s", "y_m", "v_m_s", "a_m_s2", "F_N"]
    assert [s["t_s"] for s in meta["snapshots"]] == [0.0, 0.01, 0.02]
    again = read_run(p)
    assert len(again.snapshots) == 3 and len(again.contacts()) == len(run.contacts())


def test_impact_is_at_t0_with_v0(run):
    d = run.trajectory.data
    assert np.allclose(np.diff(d.t_s), 1e-5)
    at0 = d.loc[np.argmin(np.abs(d.t_s))]
    assert at0.t_s == pytest.approx(0, abs=1e-12)
    # released so as to reach the bed at v0 at t = 0; the bed's creep (mm/s) moves
    # the first contact by less than one 1 us step
    assert at0.v_m_s == pytest.approx(V0, rel=1e-3)
    before, after = d[d.t_s < 0], d[d.t_s > 0]
    assert len(before) >= 1
    assert np.all(before.F_N == 0) and np.allclose(before.a_m_s2, 9.81)  # free fall
    assert after.n_contacts.iloc[0] > 0  # in contact 10 us after t = 0
    # the bed stops the projectile: it decelerates and slows down
    assert after.v_m_s.iloc[-1] < 0.5 * V0
    assert np.mean(after.F_N[after.t_s < 0.01]) > 0


def test_contact_forces_add_up_to_the_drag(run):
    c = run.contacts()
    assert c.t_s.min() > 0.004 - 1e-9 and c.t_s.max() <= 0.007 + 1e-9
    total = c.groupby(c.t_s.round(9)).fy_N.sum()
    d = run.trajectory.data
    drag = d.set_index(d.t_s.round(9)).F_N.reindex(total.index)
    assert np.allclose(total.values, drag.values, rtol=1e-8, atol=1e-12)
    assert set(c.grain) <= set(range(300))


def test_snapshots_hold_forces_consistently(run):
    touching = 0
    for s in (snap.load() for snap in run.snapshots):
        n = s["x_m"].size
        assert n == 300
        # per-grain sum of |normal force| equals the sum over that grain's contacts
        fsum = np.zeros(n)
        i, j, fn = s["contact_i"], s["contact_j"], np.abs(s["contact_fn_N"])
        np.add.at(fsum, i, fn)
        grains = (j >= 0) & (j < n)
        np.add.at(fsum, j[grains], fn[grains])
        assert np.allclose(fsum, s["fsum_N"], rtol=1e-12)
        assert np.all(s["contact_fn_N"] >= 0)  # Heaviside law: never attractive
        touching += np.count_nonzero(j == n)
    assert touching > 0  # the projectile is among the contacts of some snapshot
    # the weight of the bed is carried by the floor (static at t = 0)
    s0 = run.snapshots[0].load()
    floor = s0["contact_fn_N"][s0["contact_j"] == -3].sum()
    weight = 9.81 * np.sum(run.meta["config"]["bed"]["m_small_kg"] * 252 +
                           run.meta["config"]["bed"]["m_large_kg"] * 48)
    assert floor == pytest.approx(weight, rel=0.05)


def test_second_run_uses_the_cached_bed(run, tmp_path):
    again = run_drop(V0, preset="tiny", duration_s=0.002, progress=False,
                     contact_windows_s=())
    assert again.meta["bed"]["settle_time_s"] == run.meta["bed"]["settle_time_s"]
    assert again.meta["surface_y_m"] == run.meta["surface_y_m"]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_results_do_not_depend_on_thread_count(monkeypatch):
    monkeypatch.setattr(simmod, "PARALLEL_MIN_BODIES", 0)  # use threads even for 400 bodies
    rng = np.random.default_rng(9)
    n = 400
    side = 20
    k = np.arange(n)
    x = (k % side + 0.5) * 4.4e-3 + 0.01
    y = (k // side + 0.5) * 4.4e-3
    r = rng.choice([2.28e-3, 2.3e-3], n)
    m = 0.05e-3 * np.ones(n)
    x[-1], y[-1], r[-1], m[-1] = 0.054, 0.12, 0.0223, 32.2e-3
    vy = np.zeros(n)
    vy[-1] = -2.0
    results = []
    before = numba.get_num_threads()
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            sim = Simulation(x, y, r, m, vy=vy, width_m=0.108, projectile=True)
            res = sim.advance(4000, record_every=10, record_contacts=True)
            results.append((sim.x.copy(), sim.vy.copy(), sim.omega.copy(), res["rec"]))
    finally:
        numba.set_num_threads(before)
    for a, b in zip(*results):
        assert np.array_equal(a, b)  # bit for bit
    assert np.max(results[0][3][:, 6]) > 0  # the projectile did hit grains


def test_run_is_reproducible(run):
    again = run_drop(V0, preset="tiny", duration_s=0.03, snapshot_times_s=(0.01,),
                     contact_windows_s=(), progress=False)
    a = again.trajectory.data
    b = run.trajectory.data
    assert np.allclose(a.y_m.values, b.y_m.values, rtol=1e-9, atol=0)
    assert isinstance(a, pd.DataFrame)
