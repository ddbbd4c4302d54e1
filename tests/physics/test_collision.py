"""Binary collisions against the analytic solution of the piecewise-linear law."""


import numpy as np
import pytest

from simulate import ContactModel, Simulation, binary_collision

R1, M1 = 0.228e-2, 0.049e-3
R2, M2 = 0.3175e-2, 0.097e-3


def _state(sim):
    return dict(x=sim.x.copy(), y=sim.y.copy(), vx=sim.vx.copy(), vy=sim.vy.copy(),
                omega=sim.omega.copy(), t0_s=sim.t_s)


def _collide(v, r, m, model, dt=2e-8, chunk=200):
    """Head-on collision of two disks; return (restitution, contact time).

    Advances in chunks; the chunk in which the disks separate is replayed
    step by step from its saved state (the dynamics are deterministic) to
    interpolate the instant the overlap returns to zero.
    """
    gap = 1e-7
    x = np.array([0.1, 0.1 + r[0] + r[1] + gap])
    vx = np.array([v * m[1] / (m[0] + m[1]), -v * m[0] / (m[0] + m[1])])
    kw = dict(width_m=1.0, walls=False, g_m_s2=0.0, dt_s=dt, model=model)
    sim = Simulation(x, [0.5, 0.5], r, m, vx=vx, **kw)
    t_start = gap / v  # contact begins exactly here (free flight before)
    rs = r[0] + r[1]
    touched = False
    while True:
        saved = _state(sim)
        sim.advance(chunk)
        d = sim.x[1] - sim.x[0]
        touched = touched or d < rs
        if touched and d >= rs:
            break
        assert sim.t_s < 1e-2, "no separation"
    fine = Simulation(saved.pop("x"), saved.pop("y"), r, m, **saved, **kw)
    prev_d = fine.x[1] - fine.x[0]
    while True:
        fine.advance(1)
        d = fine.x[1] - fine.x[0]
        if prev_d < rs <= d:
            t_end = fine.t_s - dt * (d - rs) / (d - prev_d)
            break
        prev_d = d
    e = (sim.vx[1] - sim.vx[0]) / v
    return e, t_end - t_start


@pytest.mark.parametrize("v", [0.5, 2.0, 4.0])
@pytest.mark.parametrize("damping", ["heaviside", "symmetric"])
def test_head_on_restitution_and_contact_time(v, damping):
    model = ContactModel(damping=damping)
    r, m = np.array([R1, R2]), np.array([M1, M2])
    mr = M1 * M2 / (M1 + M2)
    e_th, tc_th = binary_collision(v, mr, model.k_N_per_m, model.gamma_n_per_s,
                                   symmetric=model.symmetric)
    e, tc = _collide(v, r, m, model)
    assert e == pytest.approx(e_th, rel=1e-3)
    assert tc == pytest.approx(tc_th, rel=1e-3)


def test_restitution_independent_of_speed_with_paper_step():
    # the law is linear: e does not depend on v, also with the paper's 1 us step
    model = ContactModel()
    r, m = np.array([R1, R1]), np.array([M1, M1])
    es = [_collide(v, r, m, model, dt=1e-6)[0] for v in (0.5, 1.0, 4.0)]
    e_th, _ = binary_collision(1.0, M1 / 2, model.k_N_per_m, model.gamma_n_per_s)
    assert np.ptp(es) < 5e-3
    assert np.mean(es) == pytest.approx(e_th, rel=2e-2)


def test_wall_is_an_infinitely_heavy_body():
    # a disk hitting the floor: reduced mass is the disk's own mass
    model = ContactModel()
    v = 1.0
    sim = Simulation([0.5], [R1 + 1e-7], [R1], [M1], vy=[-v], width_m=1.0, g_m_s2=0.0,
                     dt_s=2e-8, model=model)
    while sim.vy[0] < 0 or sim.y[0] < R1:
        sim.advance(10)
    e_th, _ = binary_collision(v, M1, model.k_N_per_m, model.gamma_n_per_s)
    assert sim.vy[0] / v == pytest.approx(e_th, rel=1e-3)


def test_oblique_collision_conserves_angular_momentum():
    # friction exchanges spin and translation; angular momentum about the origin
    # (orbital + spin, I = m r^2 / 2) is conserved in a free collision
    model = ContactModel()
    r, m = np.array([R1, R2]), np.array([M1, M2])
    sim = Simulation([0.1, 0.1 + 0.9 * (R1 + R2) + 1e-4], [0.5, 0.5 + 0.45 * (R1 + R2)], r, m,
                     vx=[1.0, -0.5], vy=[0.2, -0.1], omega=[30.0, -10.0], width_m=1.0,
                     walls=False, g_m_s2=0.0, dt_s=1e-7, model=model)

    def ang():
        return float(np.sum(m * (sim.x * sim.vy - sim.y * sim.vx) + 0.5 * m * r**2 * sim.omega))

    p0, l0 = sim.momentum(), ang()
    w0 = sim.omega.copy()
    sim.advance(20000)
    assert np.allclose(sim.momentum(), p0, rtol=0, atol=1e-15)
    assert ang() == pytest.approx(l0, rel=1e-9)
    assert not np.allclose(sim.omega, w0)  # friction acted
