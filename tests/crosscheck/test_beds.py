"""Many bodies: a 500-disk pile settling, and the projectile entering a small bed.

The pile: 500 grains of the paper (16 % large) dropped from a loose lattice
into a box 25 d1 wide; 0.15 s later (simulator, dt = 5 us) the pile has
landed and is settling, every grain in contact, still moving at ~0.1 m/s.
From that state both codes run 20,000 steps (20 ms). The bed: the same
grains settled to rest (0.5 s), then a projectile of 4 d1 and 16 m1
entering it at 1.5 m/s for 5,000 steps.

Tolerances. Without friction (mu = 0) both codes apply the same law; they
differ only in the order of floating-point sums, an ulp per step, which the
contact network amplifies. Over these 20 ms the measured gap stays near
1e-16 m; the test allows 1e-12 m, far below any physical scale and far above
round-off. With friction the codes read the lever arms of the slip
velocity differently (see ``_harness.READINGS``), a systematic difference of
order delta / 2r (up to ~5 % of the slip velocity in a contact), so
individual trajectories part: the test holds the aggregates (kinetic,
rotational and potential energy, contact count; the projectile's velocity)
to 1 %, the largest grain displacement gap to 0.05 d1, and prints the
measured gaps.
"""

import numpy as np
import pytest
from _harness import M_LARGE, M_SMALL, R_LARGE, R_SMALL, SUMMARY, Case, run_lammps, run_ours

pytestmark = pytest.mark.crosscheck

D1 = 2 * R_SMALL
WIDTH = 25 * D1
N = 500


def pile_state(n=N, seed=0):
    rng = np.random.default_rng(seed)
    big = np.zeros(n, bool)
    big[rng.choice(n, n * 16 // 100, replace=False)] = True
    pitch = 2 * R_LARGE * 1.02
    ncol = int(WIDTH / pitch)
    i = np.arange(n)
    row, col = i // ncol, i % ncol
    x = (col + 0.5) * pitch + 0.25 * pitch * (row % 2) + rng.uniform(-0.01, 0.01, n) * pitch
    y = (row + 0.5) * 0.9 * pitch  # rows overlap by ~5 % of a large diameter
    return dict(x=x, y=y, r=np.where(big, R_LARGE, R_SMALL), m=np.where(big, M_LARGE, M_SMALL),
                vx=rng.normal(0, 0.1, n), vy=rng.normal(0, 0.1, n), omega=rng.normal(0, 20, n))


def _aggregates(rec, k, m, r):
    vx, vy, w, y = rec["vx"][k], rec["vy"][k], rec["omega"][k], rec["y"][k]
    return {"kinetic_J": 0.5 * np.sum(m * (vx**2 + vy**2)),
            "rotational_J": 0.25 * np.sum(m * r**2 * w**2),
            "potential_J": 9.81 * np.sum(m * y)}


def _contacts(x, y, r):
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    c = np.triu(d < r[:, None] + r[None, :], 1).sum()
    return int(c + np.sum(x < r) + np.sum(WIDTH - x < r) + np.sum(y < r))


def _settle(state, steps):
    case = Case(g=9.81, walls=True, width=WIDTH, n_steps=steps, dt=5e-6, record_every=steps,
                record_ids=(0,))
    sim = run_ours(state, case, damping="heaviside")["sim"]
    return dict(x=sim.x, y=sim.y, r=sim.r, m=sim.m, vx=sim.vx, vy=sim.vy, omega=sim.omega)


@pytest.fixture(scope="module")
def settling_pile():
    """The pile 0.15 s after release: landed, dense, still settling."""
    return _settle(pile_state(), 30000)


@pytest.mark.parametrize("mu", [0.0, 0.28], ids=["frictionless", "friction"])
def test_pile_settling(lammps_python, settling_pile, mu):
    state = settling_pile
    case = Case(mu=mu, g=9.81, walls=True, width=WIDTH, n_steps=20000, record_every=1000,
                record_ids=tuple(range(N)))
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    dpos = np.hypot(lam["x"] - ours["x"], lam["y"] - ours["y"]).max(axis=1)
    cl = _contacts(lam["final_x"], lam["final_y"], state["r"])
    co = _contacts(ours["final_x"], ours["final_y"], state["r"])
    label = f"pile 500, {'mu=0' if mu == 0 else 'mu=0.28'}, 20000 steps"
    SUMMARY.append((label, "max position gap (m)", float(dpos.max()), None, ""))
    SUMMARY.append((label, "contacts at the end", cl, co, ""))
    assert co > N / 2  # a pile, not a gas: the test compares contacts
    agg_l = _aggregates(lam, -1, state["m"], state["r"])
    agg_o = _aggregates(ours, -1, state["m"], state["r"])
    for q in agg_l:
        SUMMARY.append((label, q, agg_l[q], agg_o[q], ""))
    if mu == 0:
        assert dpos.max() < 1e-12
        assert cl == co
        return
    assert dpos.max() < 0.05 * D1
    assert abs(cl - co) <= 0.01 * co
    for k in range(len(lam["t_s"])):
        al = _aggregates(lam, k, state["m"], state["r"])
        ao = _aggregates(ours, k, state["m"], state["r"])
        for q in al:
            assert abs(al[q] - ao[q]) <= 1e-2 * abs(ao[q]), (k, q, al[q], ao[q])


@pytest.fixture(scope="module")
def bed_with_projectile(settling_pile):
    """The pile settled to rest by the simulator, and the projectile just above it."""
    sim = type("Bed", (), {k: np.asarray(v) for k, v in _settle(settling_pile, 70000).items()})
    assert np.sqrt(np.mean(sim.vx**2 + sim.vy**2)) < 1e-2  # at rest (creep only)
    rp, mp = 2 * D1, 16 * M_SMALL
    x0 = 0.5 * WIDTH
    near = np.abs(sim.x - x0) < rp + R_LARGE
    top = float(np.max(sim.y[near] + sim.r[near]))
    return dict(x=np.append(sim.x, x0), y=np.append(sim.y, top + rp + 1.234e-4),
                r=np.append(sim.r, rp), m=np.append(sim.m, mp),
                vx=np.append(sim.vx, 0.0), vy=np.append(sim.vy, -1.5),
                omega=np.append(sim.omega, 0.0))


@pytest.mark.parametrize("mu", [0.0, 0.28], ids=["frictionless", "friction"])
def test_projectile_entering_bed(lammps_python, bed_with_projectile, mu):
    state = bed_with_projectile
    ip = state["x"].size - 1
    case = Case(mu=mu, g=9.81, walls=True, width=WIDTH, n_steps=5000, record_every=10,
                record_ids=(ip,), projectile=True)
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    dv = float(ours["vy"][-1, 0] - ours["vy"][0, 0])
    free = -9.81 * case.n_steps * case.dt
    assert dv > 0.5 - free  # the bed, not gravity, changed the speed: a real impact
    gap_y = float(np.abs(lam["y"] - ours["y"]).max())
    gap_v = float(np.abs(lam["vy"] - ours["vy"]).max())
    gap_grains = float(np.hypot(lam["final_x"] - ours["final_x"],
                                lam["final_y"] - ours["final_y"]).max())
    label = f"projectile into bed, {'mu=0' if mu == 0 else 'mu=0.28'}, 5000 steps"
    SUMMARY.append((label, "projectile vy at end (m/s)", lam["vy"][-1, 0], ours["vy"][-1, 0], ""))
    SUMMARY.append((label, "max |gap y| (m)", gap_y, None, ""))
    SUMMARY.append((label, "max |gap vy| / |dv|", gap_v / abs(dv), None, ""))
    SUMMARY.append((label, "max grain position gap (m)", gap_grains, None, ""))
    if mu == 0:
        assert gap_y < 1e-12 and gap_v < 1e-9 * abs(dv) and gap_grains < 1e-12
    else:
        assert gap_v < 1e-2 * abs(dv)
        assert gap_y < 1e-3 * D1
        assert gap_grains < 0.05 * D1
