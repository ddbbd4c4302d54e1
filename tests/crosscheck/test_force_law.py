"""One force evaluation, many contacts: LAMMPS' reading of the law, term by term.

Both codes evaluate the forces of the same state at step 0 (``run 0`` in
LAMMPS, the constructor in the simulator). Pairs sit far apart in the box and
single disks press on each wall, so every body has at most one contact. The
normal law, the damping ``m_r gamma_n v_n`` (symmetric), the tangential
damping ``x_gamma_t = gamma_s / gamma_n`` and the Coulomb cap on
``mu |F_n|`` (damping included) agree to round-off; the lever arms of the
tangential law differ (see :data:`_harness.READINGS`), and LAMMPS matches
the simulator's law evaluated with its lever arms to round-off.
"""

import numpy as np
import pytest
from _harness import M_LARGE, M_SMALL, R_LARGE, R_SMALL, Case, _contact_forces, run_lammps, run_ours

pytestmark = pytest.mark.crosscheck

W = 0.2


def _contacts_state(seed=0, n_pairs=8, n_wall=3):
    rng = np.random.default_rng(seed)
    xs, ys, rs, ms = [], [], [], []
    for p in range(n_pairs):
        big = rng.random(2) < 0.5
        r = np.where(big, R_LARGE, R_SMALL)
        m = np.where(big, M_LARGE, M_SMALL)
        d = r.sum() - rng.uniform(1e-5, 3e-4)
        a = rng.uniform(0, 2 * np.pi)
        x0, y0 = 0.03 + 0.018 * p, 0.05 + 0.03 * (p % 3)
        xs += [x0, x0 + d * np.cos(a)]
        ys += [y0, y0 + d * np.sin(a)]
        rs += list(r)
        ms += list(m)
    for wall in ("left", "right", "floor"):
        for q in range(n_wall):
            big = rng.random() < 0.5
            r, m = (R_LARGE, M_LARGE) if big else (R_SMALL, M_SMALL)
            inset = r - rng.uniform(1e-5, 3e-4)
            if wall == "left":
                x, y = inset, 0.05 + 0.02 * q
            elif wall == "right":
                x, y = W - inset, 0.05 + 0.02 * q
            else:
                x, y = 0.05 + 0.03 * q, inset
            xs.append(x)
            ys.append(y)
            rs.append(r)
            ms.append(m)
    n = len(xs)
    return dict(x=np.array(xs), y=np.array(ys), r=np.array(rs), m=np.array(ms),
                vx=rng.uniform(-2, 2, n), vy=rng.uniform(-2, 2, n),
                omega=rng.uniform(-500, 500, n))


@pytest.fixture(scope="module")
def state():
    return _contacts_state()


@pytest.mark.parametrize("mu", [0.28, 0.02, 0.0])
def test_forces_match_the_lammps_reading(lammps_python, state, mu):
    n = state["x"].size
    case = Case(mu=mu, walls=True, width=W, n_steps=0, record_ids=tuple(range(n)))
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    s = {k: np.asarray(v, float) for k, v in state.items()}
    pred = _contact_forces(s["x"], s["y"], s["vx"], s["vy"], s["omega"], s["r"], s["m"], case,
                           "lammps")
    ftol = 1e-12 * np.abs(ours["fx"][0]).max()
    ttol = 1e-12 * np.abs(ours["tq"][0]).max() + 1e-300
    # every body touches something (the case tests what it means to)
    assert np.all(np.hypot(ours["fx"][0], ours["fy"][0]) > 1e-3)
    for k, p in (("fx", pred[0]), ("fy", pred[1])):
        np.testing.assert_allclose(lam[k][0], p, rtol=0, atol=ftol, err_msg=k)
    np.testing.assert_allclose(lam["tq"][0], pred[2], rtol=0, atol=ttol)
    gap_f = np.abs(lam["fy"][0] - ours["fy"][0]).max() + np.abs(lam["fx"][0] - ours["fx"][0]).max()
    if mu == 0.0:  # no tangential force: the two readings coincide
        assert gap_f <= 2 * ftol
        assert np.abs(lam["tq"][0]).max() == 0.0 and np.abs(ours["tq"][0]).max() == 0.0
    elif mu == 0.02:  # every contact slides at the cap mu |F_n|: the lever arms only
        # choose the sign of the slip, so the forces coincide (the wall torques do not)
        assert gap_f <= 2 * ftol
    else:  # viscous contacts: the surface velocity, hence the force, differs
        assert gap_f > 1e3 * ftol


def test_masses(lammps_python, state):
    """LAMMPS uses our masses exactly; read_data's density means mass / sphere volume."""
    case = Case(n_steps=0, walls=True, width=W)
    lam = run_lammps(lammps_python, state, case)
    np.testing.assert_array_equal(lam["rmass"], state["m"])
    # the data file carries density m / ((4/3) pi r^3): read_data's mass from it is ours,
    # so dimension 2 does not switch read_data to the disk's area
    np.testing.assert_allclose(lam["rmass_from_density"], state["m"], rtol=1e-14)
