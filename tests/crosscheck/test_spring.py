"""The tangential spring (ContactModel(tangential="spring")) against LAMMPS.

LAMMPS runs ``tangential linear_history kt x_gamma_t mu``: the Cundall-Strack
spring on the accumulated slip, the same damping, the Coulomb cap, and the
same rescaling of the spring while sliding. The codes still read the lever
arms differently (docs/crosscheck.md); at a wall the difference is delta/2r,
below 1e-4 for a disk resting on the floor, so there the two must agree
closely; in a grain collision it is a few per cent of the spin.
"""

import math

import numpy as np
import pytest
from _harness import M_LARGE, M_SMALL, R_LARGE, R_SMALL, SUMMARY, Case, K, run_lammps, run_ours

pytestmark = pytest.mark.crosscheck

G = 9.81
W = 0.05


def _on_floor(vx, omega=0.0):
    return dict(x=[0.02], y=[R_SMALL - M_SMALL * G / K], vx=[vx], vy=[0.0], omega=[omega],
                r=[R_SMALL], m=[M_SMALL])


def _gap(a, b, key, scale):
    return float(np.max(np.abs(a[key][:, 0] - b[key][:, 0]))) / scale


def test_sliding_disk_sticks_into_rolling(lammps_python):
    # slides at mu g until the spring catches the contact, then rolls at 2/3 v0
    v0 = 0.5
    case = Case(g=G, walls=True, width=0.2, tangential="spring", n_steps=70_000,
                record_every=500)  # wide enough not to reach the right wall
    state = _on_floor(v0)
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    gap_v = _gap(lam, ours, "vx", v0)
    gap_w = _gap(lam, ours, "omega", v0 / R_SMALL)
    SUMMARY.append(("spring: disk sliding on the floor", "max vx gap / v0", gap_v, None, ""))
    SUMMARY.append(("spring: disk sliding on the floor", "final vx", lam["vx"][-1, 0],
                    ours["vx"][-1, 0], ""))
    for rec in (lam, ours):
        assert rec["vx"][-1, 0] == pytest.approx(2 / 3 * v0, rel=2e-3)
        assert rec["vx"][-1, 0] + rec["omega"][-1, 0] * R_SMALL == pytest.approx(0, abs=1e-4)
    assert gap_v < 1e-4 and gap_w < 1e-4


def test_stuck_contact_oscillates_alike(lammps_python):
    # the spring holds the contact: the slip oscillates at sqrt(kt (1/m + r^2/I))
    v0 = 1e-3
    case = Case(g=G, walls=True, width=W, tangential="spring", gamma_n=0.0, gamma_s=0.0,
                mu=100.0, n_steps=3000, record_every=5)
    state = _on_floor(v0)
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    t = lam["t_s"]
    omega_t = math.sqrt(2 / 7 * K * 3 / M_SMALL)
    slip_l = lam["vx"][:, 0] + lam["omega"][:, 0] * R_SMALL
    slip_o = ours["vx"][:, 0] + ours["omega"][:, 0] * R_SMALL
    gap = float(np.max(np.abs(slip_l - slip_o))) / v0
    SUMMARY.append(("spring: stuck disk on the floor", "max slip gap / v0", gap, None, ""))
    assert np.allclose(slip_l, v0 * np.cos(omega_t * t), atol=3e-3 * v0)
    assert gap < 1e-3


@pytest.mark.parametrize("v0", [0.5, 2.0])
@pytest.mark.parametrize("b", [0.2, 0.6])
def test_oblique_collision(lammps_python, v0, b):
    # a small grain hits a large one at impact parameter b (in units of the contact
    # distance), without spin. The spring changes the spin each grain leaves with
    # (measured: by 0.6% of v0/r at b = 0.2, 4% at b = 0.6, against the viscous law) by
    # far more than the two codes differ (0.01-0.08%): LAMMPS sees the spring as we do.
    d = R_SMALL + R_LARGE
    state = dict(x=[-b * d, 0.0], y=[-(math.sqrt(d**2 - (b * d) ** 2) + 2e-6), 0.0],
                 r=[R_SMALL, R_LARGE], m=[M_SMALL, M_LARGE], vx=[0.0, 0.0], vy=[v0, 0.0],
                 omega=[0.0, 0.0])
    tc = math.pi * math.sqrt(M_SMALL * M_LARGE / (M_SMALL + M_LARGE) / K)
    n = int(1.5 * tc / 1e-6) + 10
    results = {}
    for tang in ("spring", "viscous"):
        case = Case(tangential=tang, n_steps=n, record_every=n, record_ids=(0, 1))
        results[tang] = (run_lammps(lammps_python, state, case), run_ours(state, case))
    lam, ours = results["spring"]
    scale_w = v0 / R_SMALL
    gap_v = max(float(np.max(np.abs(lam[k][-1] - ours[k][-1]))) for k in ("vx", "vy")) / v0
    gap_w = float(np.max(np.abs(lam["omega"][-1] - ours["omega"][-1]))) / scale_w
    effect = float(np.max(np.abs(results["viscous"][1]["omega"][-1] - ours["omega"][-1])))
    label = f"spring: collision b = {b:g}, {v0:g} m/s"
    SUMMARY.append((label, "velocity gap / v0", gap_v, None, ""))
    SUMMARY.append((label, "spin gap / (v0/r)", gap_w, None, ""))
    SUMMARY.append((label, "spin of small after", lam["omega"][-1, 0], ours["omega"][-1, 0],
                    ""))
    SUMMARY.append((label, "spin change by the spring", effect / scale_w, None, ""))
    assert gap_v < 5e-3 and gap_w < 5e-2
    assert effect / scale_w > 10 * gap_w
