"""The friction cap: a sliding or spinning disk on the floor decelerates at mu g."""

import numpy as np
import pytest
from _floor import G, R, lever, on_floor

from simulate import ContactModel

MU = 0.28


@pytest.mark.parametrize("tangential", ["viscous", "spring"])
def test_sliding_disk_decelerates_at_mu_g_then_rolls(tangential):
    # the same with the paper's viscous law and with the tangential spring: both are
    # capped by Coulomb's mu |F_n| while the disk slides
    model = ContactModel(tangential=tangential)
    v0 = 0.5
    sim = on_floor(model, vx=v0)
    sim.advance(2000)  # let the normal contact settle (damped quickly)
    t, v = [], []
    for _ in range(30):
        sim.advance(1000)
        t.append(sim.t_s)
        v.append(sim.vx[0])
    t, v = np.array(t), np.array(v)
    slip = v - (-sim.omega[0]) * R  # contact-point speed, omega < 0 spins it forward
    sliding = slip > 1e-3
    assert sliding.sum() > 10
    a = np.polyfit(t[sliding], v[sliding], 1)[0]
    assert -a == pytest.approx(MU * G, rel=1e-3)
    # friction torque spins it up until it rolls; angular momentum about the contact
    # point is conserved, so v_final = v0 m R^2 / (m R^2 + I) = 2/3 v0 (I = m R^2 / 2)
    sim.advance(60_000)
    assert sim.vx[0] == pytest.approx(2 / 3 * v0, rel=2e-3)
    # rolling without slip at the contact point; with the spring exactly, not nearly
    slip = abs(sim.vx[0] + sim.omega[0] * lever(model))
    assert slip < (1e-9 if tangential == "spring" else 1e-3)


def test_spinning_disk_accelerates_at_mu_g():
    w0 = -200.0  # clockwise: the contact point moves backwards, friction pushes forward
    sim = on_floor(omega=w0)
    sim.advance(2000)
    t0, v0, w_start = sim.t_s, sim.vx[0], sim.omega[0]
    sim.advance(20000)
    a = (sim.vx[0] - v0) / (sim.t_s - t0)
    alpha = (sim.omega[0] - w_start) / (sim.t_s - t0)
    assert a == pytest.approx(MU * G, rel=1e-3)
    # the spin slows at mu m g R / I = 2 mu g / R
    assert alpha == pytest.approx(2 * MU * G / R, rel=1e-3)
