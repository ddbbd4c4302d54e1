"""The tangential spring (Cundall-Strack, ``ContactModel(tangential="spring")``).

Analytic cases: a disk held by a stuck contact oscillates tangentially at the
frequency of the spring and the disk's tangential inertia, where the viscous law
lets the slip decay; energy counts the springs (sliding at mu g with either law
is in test_friction.py). Numerics: a spring survives neighbour-list rebuilds, so
results do not depend on the skin.
"""

import math

import numpy as np
import pytest
from _floor import M, R, lever, on_floor

from simulate import ContactModel, Simulation

SPRING = ContactModel(tangential="spring")


def test_stuck_contact_oscillates_at_the_tangential_frequency():
    # no damping, friction never reached: the contact point is held by the spring,
    # and the slip speed v_s = vx + omega l obeys m_t v_s'' = -kt v_s with
    # 1/m_t = 1/m + l^2/I (l = R - delta/2 the lever arm, I = m R^2 / 2)
    model = ContactModel(tangential="spring", gamma_n_per_s=0.0, gamma_s_per_s=0.0, mu=100.0)
    v0 = 1e-3
    sim = on_floor(model, vx=v0)
    arm = lever(model)
    omega_t = math.sqrt(model.kt_N_per_m * (1 / M + arm**2 / (0.5 * M * R**2)))
    t, slip = [], []
    for _ in range(400):
        sim.advance(5)
        t.append(sim.t_s)
        slip.append(sim.vx[0] + sim.omega[0] * arm)
    t, slip = np.array(t), np.array(slip)
    assert np.allclose(slip, v0 * np.cos(omega_t * t), atol=2e-3 * v0)
    # the spring holds the contact: what is stretched is the slip integrated
    assert sim.springs() == pytest.approx(v0 / omega_t * math.sin(omega_t * sim.t_s),
                                          abs=2e-3 * v0 / omega_t)
    # momentum given by the floor: vx = v0 - (kt/m) * int xi dt, a cosine too
    vx_exact = v0 - model.kt_N_per_m / M * v0 / omega_t**2 * (1 - math.cos(omega_t * sim.t_s))
    assert sim.vx[0] == pytest.approx(vx_exact, abs=2e-3 * v0)


def test_viscous_law_has_no_static_friction():
    # the same start under the paper's law: nothing holds the contact, the slip decays
    # at the viscous rate 3 gamma_s (for a disk on a wall) and never comes back
    model = ContactModel(gamma_n_per_s=0.0, mu=100.0)
    v0 = 1e-3
    sim = on_floor(model, vx=v0)
    arm = lever(model)
    rate = model.gamma_s_per_s * (1 + arm**2 / (0.5 * R**2))
    slip = []
    for _ in range(40):
        sim.advance(5)
        slip.append(sim.vx[0] + sim.omega[0] * arm)
    slip = np.array(slip)
    assert np.all(slip > 0) and np.all(np.diff(slip) < 0)  # no oscillation, no sticking
    # exp(-rate t) to the integrator's O(rate dt) per step (rate dt = 0.024)
    assert slip[9] == pytest.approx(v0 * math.exp(-rate * 50e-6), rel=3e-2)
    assert sim.springs().size == 0


def _heap(n, seed):
    rng = np.random.default_rng(seed)
    per_row = 12
    k = np.arange(n)
    r = rng.choice([0.228e-2, 0.3175e-2], n)
    x = 0.004 + (k % per_row) * 0.0068 + (k // per_row % 2) * 0.0034 + rng.uniform(-2e-4, 2e-4, n)
    y = 0.004 + (k // per_row) * 0.0062
    m = 0.049e-3 * (r / 0.228e-2) ** 2
    return x, y, r, m, per_row * 0.0068 + 0.008


def test_energy_with_a_spring_is_conserved_without_damping():
    # A contact that never opens (an opening contact slips first, as mu |F_n| -> 0, or
    # drops its spring, and both dissipate): a disk resting on the floor, set rocking.
    # Without damping and below the cap, kinetic + rotational + k delta^2/2 +
    # kt xi^2/2 + potential is constant over 1e5 steps.
    model = ContactModel(tangential="spring", gamma_n_per_s=0.0, gamma_s_per_s=0.0, mu=100.0)
    sim = on_floor(model, vx=2e-3, omega=0.3)

    def parts():
        e = sim.energy()
        return e["kinetic"] + e["rotational"] + e["elastic"] + e["potential"], e

    e0, first = parts()
    series, spring = [], []
    for _ in range(100):
        sim.advance(1000)
        total, e = parts()
        series.append(total)
        spring.append(0.5 * model.kt_N_per_m * float(np.sum(sim.springs() ** 2)))
    moving = first["kinetic"] + first["rotational"]
    assert max(spring) > 0.3 * moving  # energy goes into the spring and back
    assert np.max(np.abs(np.array(series) - e0)) < 1e-4 * moving
    assert abs(np.mean(series[-20:]) - np.mean(series[:20])) < 1e-5 * moving


def test_springs_survive_list_rebuilds():
    # A pile settling under the spring law: rebuilding the lists often (small skin) or
    # rarely (large skin) must give the same motion, so each pair's spring is carried
    # over. Were it reset at a rebuild, the stuck contacts would jump by kt xi.
    x, y, r, m, width = _heap(48, 1)
    runs = []
    for skin in (2e-5, 1e-3):
        sim = Simulation(x, y, r, m, width_m=width, model=SPRING, dt_s=2e-6, skin_m=skin)
        sim.advance(20_000)
        runs.append(sim)
    few, many = runs[1].stats[0], runs[0].stats[0]
    assert many > 10 * max(few, 1)
    assert runs[0].springs().size > 10
    assert np.max(np.abs(runs[0].x - runs[1].x)) < 1e-9
    assert np.max(np.abs(runs[0].omega - runs[1].omega)) < 1e-6
