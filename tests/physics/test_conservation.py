"""Invariants: energy without dissipation, momentum without walls or gravity."""

import numpy as np

from simulate import ContactModel, Simulation


def _gas(n, seed, width):
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    pitch = width / side
    k = np.arange(n)
    x = (k % side + 0.5) * pitch
    y = (k // side + 0.5) * pitch
    r = rng.uniform(0.3, 0.45, n) * pitch
    m = 0.05e-3 * (r / 2.28e-3) ** 2
    vx, vy = rng.normal(size=(2, n)) * 0.5
    w = rng.normal(size=n) * 50
    return x, y, r, m, vx, vy, w


def test_energy_conserved_without_damping_or_friction():
    # elastic normal springs only: walls, floor and gravity are conservative too
    model = ContactModel(gamma_n_per_s=0.0, gamma_s_per_s=0.0, mu=0.0)
    x, y, r, m, vx, vy, w = _gas(40, 1, 0.04)
    sim = Simulation(x, y, r, m, vx=vx, vy=vy, omega=w, width_m=0.04, model=model,
                     dt_s=1e-6)

    def total():
        e = sim.energy()
        return e["kinetic"] + e["rotational"] + e["elastic"] + e["potential"]

    e0 = total()
    ke0 = sim.energy()["kinetic"]
    series = []
    for _ in range(100):
        sim.advance(1000)
        series.append(total())
    series = np.array(series)
    assert sim.step == 100_000
    # bounded fluctuation (Verlet is symplectic) and no secular drift
    assert np.max(np.abs(series - e0)) < 1e-4 * ke0
    assert abs(np.mean(series[-20:]) - np.mean(series[:20])) < 2e-5 * ke0
    assert sim.stats[0] > 10  # collisions happened: lists were rebuilt


def test_damping_dissipates_energy_monotonically():
    x, y, r, m, vx, vy, w = _gas(40, 2, 0.04)
    sim = Simulation(x, y, r, m, vx=vx, vy=vy, omega=w, width_m=0.04, g_m_s2=0.0, dt_s=1e-6)
    e = [sum(sim.energy()[k] for k in ("kinetic", "rotational", "elastic"))]
    for _ in range(20):
        sim.advance(500)
        e.append(sum(sim.energy()[k] for k in ("kinetic", "rotational", "elastic")))
    # with the Heaviside law, dissipation only ever removes energy
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 0.9 * e[0]


def test_momentum_conserved_in_collisions_without_walls_or_gravity():
    x, y, r, m, vx, vy, w = _gas(60, 3, 0.04)
    sim = Simulation(x, y, r, m, vx=vx, vy=vy, omega=w, width_m=1.0, walls=False, g_m_s2=0.0,
                     dt_s=1e-6)
    p0 = sim.momentum()
    scale = np.sum(m * np.hypot(vx, vy))
    sim.advance(20000)
    assert np.all(np.abs(sim.momentum() - p0) < 1e-13 * scale)
    # and they did collide, with friction and damping on
    assert np.linalg.norm(np.column_stack([sim.vx, sim.vy]) - np.column_stack([vx, vy])) > 0.1
