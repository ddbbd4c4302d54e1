"""The scalar layer: the contact law of one pair, Eq. (1) of the paper."""

import math

import numpy as np
import pytest

from simulate import ContactModel, binary_collision
from simulate.contact import normal_force, pair_force, tangential_force

K, GN, GS, MU = 3.2e3, 1e4, 8e3, 0.28
MR = 0.049e-3 / 2


def test_normal_force_damps_only_while_approaching():
    delta = 1e-5
    assert normal_force(delta, 0.3, MR, K, GN, False) == pytest.approx(K * delta + MR * GN * 0.3)
    # separating: the Heaviside factor removes the damping
    assert normal_force(delta, -0.3, MR, K, GN, False) == K * delta
    # so the force is never attractive, however fast the separation
    assert normal_force(1e-9, -100.0, MR, K, GN, False) > 0
    # symmetric damping (no Heaviside factor) acts in both phases and can attract
    assert normal_force(1e-9, -100.0, MR, K, GN, True) < 0


def test_tangential_force_opposes_slip_and_is_capped():
    fn = 0.01
    slow = 1e-4  # viscous regime: m_r gamma_s |v| < mu fn
    assert tangential_force(slow, fn, MR, GS, MU) == pytest.approx(-MR * GS * slow)
    assert tangential_force(-slow, fn, MR, GS, MU) == pytest.approx(MR * GS * slow)
    fast = 10.0  # capped by Coulomb
    assert tangential_force(fast, fn, MR, GS, MU) == pytest.approx(-MU * fn)
    assert tangential_force(0.0, fn, MR, GS, MU) == 0.0


def test_pair_force_is_antisymmetric_and_central_without_slip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        dx, dy = rng.normal(size=2) * 1e-3
        ra = 0.6 * math.hypot(dx, dy) * 1.01
        rb = 0.4 * math.hypot(dx, dy) * 1.01
        dvx, dvy, wa, wb = rng.normal(size=4)
        a = pair_force(dx, dy, dvx, dvy, wa, ra, wb, rb, MR, K, GN, GS, MU, False)
        b = pair_force(-dx, -dy, -dvx, -dvy, wb, rb, wa, ra, MR, K, GN, GS, MU, False)
        assert a[0] == -b[0] and a[1] == -b[1]  # Newton's third law, exactly
        assert a[2] == b[2] and a[3] == b[3]  # same normal force, same torque sign
        # lever arms meet at the contact point: they add up to the centre distance
        assert a[4] + a[5] == pytest.approx(math.hypot(dx, dy), rel=1e-12)
    # no contact, no force
    assert pair_force(1e-2, 0, 1, 0, 0, 3e-3, 0, 2e-3, MR, K, GN, GS, MU, False)[:4] == (0,) * 4


def test_analytic_collision_symmetric_textbook():
    # damped in both phases: e = exp(-gamma pi / (2 omega_d)), t_c = pi / omega_d
    e, tc = binary_collision(1.0, MR, K, GN, symmetric=True)
    wd = math.sqrt(K / MR - GN**2 / 4)
    assert e == pytest.approx(math.exp(-GN * math.pi / (2 * wd)))
    assert tc == pytest.approx(math.pi / wd)


def test_analytic_collision_heaviside_limits():
    # no damping: elastic, half a period
    e, tc = binary_collision(1.0, MR, K, 0.0)
    assert e == pytest.approx(1.0)
    assert tc == pytest.approx(math.pi * math.sqrt(MR / K))
    # Heaviside damping loses less than symmetric damping
    e_h, _ = binary_collision(1.0, MR, K, GN)
    e_s, _ = binary_collision(1.0, MR, K, GN, symmetric=True)
    assert e_s < e_h < 1
    # overdamped approach still separates (undamped rebound)
    e_o, tc_o = binary_collision(1.0, MR, K, 1e6)
    assert 0 < e_o < 0.05 and tc_o > 0


def test_stable_dt_names_the_limit():
    m_r = 0.049e-3 / 2  # two of the lightest grains
    # the paper's constants: the tangential damping is the tightest, as spin makes the
    # slip three times as easy to change (rate 3 gamma_s); then the normal spring
    model = ContactModel()
    assert model.stable_dt_s(0.049e-3) == pytest.approx(2 / (3 * 8e3))
    assert 1e-6 < model.stable_dt_s(0.049e-3)
    soft = ContactModel(gamma_n_per_s=0.0, gamma_s_per_s=0.0)
    assert soft.stable_dt_s(0.049e-3) == pytest.approx(2 / math.sqrt(3.2e3 / m_r))
    # a tangential spring stiffer than the normal one sets its own limit, sqrt(3 kt / m_r)
    stiff = ContactModel(gamma_n_per_s=0.0, gamma_s_per_s=0.0, tangential="spring",
                         kt_ratio=2.0)
    assert stiff.stable_dt_s(0.049e-3) == pytest.approx(2 / math.sqrt(3 * 6.4e3 / m_r))
