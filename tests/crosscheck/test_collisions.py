"""Two-disk collisions in both codes: head-on and oblique, with and without spin.

A small and a large grain of the paper (k = 3.2e3, gamma_n = 1e4,
gamma_s = 8e3, mu = 0.28, symmetric damping), no gravity, no walls, dt =
1e-6 s, recorded every step through the whole contact (about 370 steps).

What must agree, and to what:

- Both codes integrate with velocity Verlet, forces seeing the half-step
  velocity, from the same state: with the same law they differ by the order
  of floating-point sums only. Where the tangential law is not involved
  (head-on, no spin) LAMMPS and the simulator agree to 1e-10 (relative to
  the contact distance, the impact speed and v0 / r); restitution and
  contact time agree with the closed form of the linear law to the
  discretisation error.
- Where friction acts, the two codes read the contact point differently (see
  ``_harness.READINGS``: LAMMPS' pair granular takes the slip velocity with
  the full radii). Each code is then held, to 1e-10, to a plain-Python
  velocity Verlet of its own reading; the gap between the codes is that
  reading, and is printed.
"""

import math

import pytest
from _harness import (
    GAMMA_N,
    M_LARGE,
    M_SMALL,
    R_LARGE,
    R_SMALL,
    SUMMARY,
    Case,
    K,
    collision_measures,
    max_gap,
    run_lammps,
    run_ours,
    run_reference,
)

from simulate import binary_collision

pytestmark = pytest.mark.crosscheck

TOL = 1e-10
GAP = 2.345e-6  # initial surface gap, m: closes mid-step at every speed (no tie at contact)
KINDS = {
    # impact parameter (fraction of ra + rb), spin of a, spin of b (in units of v0 / r)
    "head-on": (0.0, 0.0, 0.0),
    "head-on spin": (0.0, 0.6, -0.3),
    "oblique": (0.5, 0.0, 0.0),
    "oblique spin": (0.5, -0.8, 0.4),
}


def _state(v0, kind):
    b, wa, wb = KINDS[kind]
    ra, rb = R_SMALL, R_LARGE
    s = ra + rb
    y = b * s
    x = math.sqrt(s * s - y * y) + GAP
    return dict(x=[0.0, x], y=[0.0, y], r=[ra, rb], m=[M_SMALL, M_LARGE], vx=[v0, 0.0],
                vy=[0.0, 0.0], omega=[wa * v0 / ra, wb * v0 / rb])


def _steps(v0):
    mr = M_SMALL * M_LARGE / (M_SMALL + M_LARGE)
    tc = math.pi * math.sqrt(mr / K)
    return int((GAP / v0 + 1.3 * tc) / 1e-6) + 20


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("v0", [0.5, 1.0, 2.0, 4.0])
def test_collision(lammps_python, v0, kind):
    case = Case(n_steps=_steps(v0), record_every=1, record_ids=(0, 1))
    state = _state(v0, kind)
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    scale = {"x": R_SMALL + R_LARGE, "y": R_SMALL + R_LARGE, "vx": v0, "vy": v0,
             "omega": v0 / R_SMALL}
    gap_l = max_gap(lam, run_reference(state, case, "lammps"), scale=scale)
    gap_o = max_gap(ours, run_reference(state, case, "contact"), scale=scale)
    gap = max_gap(lam, ours, scale=scale)
    ml = collision_measures(lam, R_SMALL, R_LARGE, case.dt)
    mo = collision_measures(ours, R_SMALL, R_LARGE, case.dt)
    label = f"{kind} {v0:g} m/s"
    SUMMARY.append((label, "max trajectory gap (rel)", max(gap.values()), None, ""))
    for q in ("e_n", "t_c", "omega_a", "omega_b", "vt_out"):
        SUMMARY.append((label, q, ml[q], mo[q], ""))
    assert max(gap_l.values()) < TOL, f"LAMMPS vs its reading: {gap_l}"
    assert max(gap_o.values()) < TOL, f"simulator vs its reading: {gap_o}"
    if kind == "head-on":  # no tangential force at all: the codes must coincide
        assert max(gap.values()) < TOL, gap
        mr = M_SMALL * M_LARGE / (M_SMALL + M_LARGE)
        e, tc = binary_collision(v0, mr, K, GAMMA_N, symmetric=True)
        assert ml["t_c"] == mo["t_c"]
        assert abs(ml["t_c"] - tc) <= 2 * case.dt
        # e = 0.16: the slow exit is resolved to about gamma_n dt = 1 % per step
        assert abs(ml["e_n"] - e) < 2.5e-2 * e
        assert ml["omega_a"] == 0.0 and mo["omega_a"] == 0.0
    else:  # friction acted: spin changed in both
        assert abs(ml["omega_a"] - state["omega"][0]) > 1.0
        assert abs(mo["omega_a"] - state["omega"][0]) > 1.0
