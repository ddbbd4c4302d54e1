"""A drop run on the tiny preset: outputs, recorders, consistency, determinism."""

import json

import numba
import numpy as np
import pandas as pd
import pytest

import simulate.simulation as simmod
from granimpact.errors import InputError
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


@pytest.mark.parametrize("v0", [0.6, 2.0])
def test_v0_at_the_surface_is_the_free_falls_speed_at_the_mean_surface(v0):
    """A drop matched to a tracked one: v0 holds where the free fall would bring the
    projectile's bottom to the mean surface, as the tracker measures it."""
    contact = run_drop(v0, preset="tiny", duration_s=0.002, snapshot_times_s=(),
                       contact_windows_s=(), progress=False)
    run = run_drop(v0, preset="tiny", duration_s=0.002, snapshot_times_s=(),
                   contact_windows_s=(), progress=False, v0_at="surface")
    m, d = run.meta, run.trajectory.data
    g = m["g_m_s2"]
    assert m["v0_at"] == "surface" and m["v0_m_s"] == v0 and m["v_surface_m_s"] == v0
    at0 = d.loc[np.argmin(np.abs(d.t_s))]
    before, after = d[d.t_s < 0], d[d.t_s > 0]
    # the first contact is at t = 0, at the height the geometry gave
    assert np.all(before.F_N == 0) and after.n_contacts.iloc[0] > 0
    assert -at0.y_m == pytest.approx(m["first_contact_height_m"], abs=1e-6)
    assert at0.v_m_s == pytest.approx(m["v_contact_m_s"], rel=1e-4)
    # the free fall from the last sample before contact, carried on to y = 0 as if
    # the bed were not there, reaches it at v0 (the tiny bed's top grain stands
    # millimetres above its mean surface: a difference of several per mille at 0.6 m/s)
    y1, v1 = before.y_m.iloc[-1], before.v_m_s.iloc[-1]
    assert y1 < 0 and np.sqrt(v1 ** 2 - 2 * g * y1) == pytest.approx(v0, rel=1e-6)
    assert abs(m["v_contact_m_s"] - v0) > 1e-3
    # the default, v0 at first contact, states the same link the other way round
    cm = contact.meta
    assert cm["v0_at"] == "contact" and cm["v_contact_m_s"] == v0
    assert cm["v_surface_m_s"] ** 2 == pytest.approx(v0 ** 2 + 2 * g * cm[
        "first_contact_height_m"], rel=1e-12)


def test_first_contact_below_the_mean_surface_keeps_the_crossing_in_the_record():
    """Over a dip the first contact lies below the mean surface: the release starts
    above it, so the surface clock is measured, not left at first contact."""
    import dataclasses

    from granimpact.formats import surface_crossing_s
    from simulate import get_preset, prepare_bed

    pre = get_preset("tiny")
    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, seed=0,
                      progress=False)
    xc, rp, s = 0.5 * bed.config.width_m, pre.projectile.radius_m, bed.surface_y_m
    # take away the grains under the projectile that reach within 1 mm of the surface
    keep = ~((np.abs(bed.x_m - xc) < rp + bed.r_m) & (bed.y_m + bed.r_m > s - 1e-3))
    dip = dataclasses.replace(bed, **{k: getattr(bed, k)[keep]
                                      for k in ("x_m", "y_m", "r_m", "m_kg")})
    v0 = 1.5
    run = run_drop(v0, preset=pre, bed=dip, duration_s=0.004, snapshot_times_s=(),
                   contact_windows_s=(), progress=False, v0_at="surface")
    m, d = run.meta, run.trajectory.data
    assert m["first_contact_height_m"] < -5e-4
    t_cross, why = surface_crossing_s(d)
    assert np.isfinite(t_cross) and t_cross < 0, why
    # crossing the mean surface at v0 (free fall: the bed is reached later)
    assert np.interp(t_cross, d.t_s, d.v_m_s) == pytest.approx(v0, rel=1e-4)
    assert np.all(d.F_N[d.t_s < 0] == 0) and d.n_contacts[d.t_s > 0].iloc[0] > 0


def test_v0_at_is_checked():
    with pytest.raises(InputError, match="v0_at"):
        run_drop(1.0, preset="tiny", duration_s=0.002, progress=False, v0_at="bottom")
    # too slow at the surface to reach the grain standing above it
    with pytest.raises(InputError, match="would not reach the grain"):
        run_drop(0.05, preset="tiny", duration_s=0.002, progress=False, v0_at="surface",
                 snapshot_times_s=(), contact_windows_s=())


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
