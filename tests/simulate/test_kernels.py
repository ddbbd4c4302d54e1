"""Each numba kernel against its plain-NumPy reference (simulate._reference)."""

import numpy as np
import pytest

from simulate import ContactModel, Simulation
from simulate import _kernels as K
from simulate import _reference as ref


def _random_bed(n, seed, *, width=0.05, projectile=True):
    """Disks on a jittered grid, squeezed so many overlap; random velocities and spins."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    r = rng.choice([0.228e-2, 0.3175e-2], n)
    pitch = width / side
    k = np.arange(n)
    x = (k % side + 0.5) * pitch + rng.uniform(-0.1, 0.1, n) * pitch
    y = (k // side + 0.5) * pitch + rng.uniform(-0.1, 0.1, n) * pitch
    r = np.minimum(r, 0.56 * pitch)  # overlaps of a few percent with the neighbours
    m = 0.049e-3 * (r / 0.228e-2) ** 2
    if projectile:
        x[-1], y[-1], r[-1], m[-1] = width / 2, width / 2, 2.5 * pitch, 32.2e-3
    v = rng.normal(size=(3, n)) * np.array([[0.3], [0.3], [40.0]])
    return x, y, r, m, v


@pytest.mark.parametrize("damping", ["heaviside", "symmetric"])
@pytest.mark.parametrize("projectile", [False, True])
def test_forces_match_reference(damping, projectile):
    model = ContactModel(damping=damping)
    x, y, r, m, v = _random_bed(120, seed=3, projectile=projectile)
    sim = Simulation(x, y, r, m, vx=v[0], vy=v[1], omega=v[2], width_m=0.05, model=model,
                     projectile=projectile)
    fx, fy, tq = ref.forces(x, y, v[0], v[1], v[2], r, m, width=0.05, walls=True, g=9.81,
                            model=model)
    scale = np.max(np.abs(fx)) + np.max(np.abs(fy))
    assert np.max(np.abs(sim.fx - fx)) <= 1e-12 * scale
    assert np.max(np.abs(sim.fy - fy)) <= 1e-12 * scale
    assert np.max(np.abs(sim.tq - tq)) <= 1e-12 * np.max(np.abs(tq))
    assert np.count_nonzero(tq) > 50  # the configuration really has frictional contacts


def test_steps_match_reference_verlet():
    model = ContactModel()
    x, y, r, m, v = _random_bed(60, seed=5)
    dt = 1e-6
    sim = Simulation(x, y, r, m, vx=v[0], vy=v[1], omega=v[2], width_m=0.05, model=model,
                     dt_s=dt, projectile=True)

    def force(x, y, vx, vy, w):
        return ref.forces(x, y, vx, vy, w, r, m, width=0.05, walls=True, g=9.81, model=model)

    state = (x, y, v[0], v[1], v[2], *force(x, y, v[0], v[1], v[2]))
    for _ in range(50):
        state = ref.verlet_step(*state, r, m, dt, force)
    sim.advance(50)
    for got, want in zip((sim.x, sim.y, sim.vx, sim.vy, sim.omega), state[:5]):
        assert np.max(np.abs(got - want)) <= 1e-12 * max(1.0, np.max(np.abs(want)))


def test_contact_list_matches_reference():
    model = ContactModel()
    x, y, r, m, v = _random_bed(100, seed=7)
    sim = Simulation(x, y, r, m, vx=v[0], vy=v[1], omega=v[2], width_m=0.05, model=model,
                     projectile=True)
    c, fsum = sim.contacts()
    # each grain-grain pair in contact appears once, walls with codes, projectile as index n-1
    pairs = ref.neighbor_pairs(x, y, r, 0.0)
    gg = c[(c[:, 1] >= 0)]
    assert len(gg) == len(pairs)
    got = {(int(a), int(b)) for a, b in gg[:, :2]}
    want = {(int(min(a, b)), int(max(a, b))) for a, b in pairs}
    assert got == want
    # the normal forces balance what the reference applies: sum of |fn| per grain
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.hypot(x[j] - x[i], y[j] - y[i])
    assert np.allclose(np.sort(gg[:, 6]), np.sort(r[i] + r[j] - d), rtol=0, atol=1e-15)
    assert fsum.shape == (sim.n_grains,) and np.all(fsum >= 0)


def test_kick_drift_reports_moved_grains():
    n = 10
    x = np.zeros(n)
    y = np.zeros(n)
    vx = np.arange(n, dtype=float)
    zeros = np.zeros(n)
    ones = np.ones(n)
    over = K.kick_drift(x, y, vx, zeros.copy(), zeros.copy(), zeros, zeros, zeros, ones, ones,
                        n, 0.0, 1.0, zeros, zeros, n, 4.5**2)
    assert np.array_equal(x, np.arange(n))
    assert over == 5  # grains 5..9 moved more than 4.5
