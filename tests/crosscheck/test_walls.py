"""A disk against each wall (left, right, floor), in both codes.

A small grain meets the wall at 0.5 and 4 m/s, square on without spin (the
tangential law is idle: the codes must coincide, and the restitution off an
infinitely heavy wall, m_r = m, is the closed form's) and obliquely with
spin (the tangential law acts: each code is held to its own reading of the
lever arms, which differ more at walls, where LAMMPS' fix wall/gran also
takes the full radius for the torque). Gravity acts on the floor case.
"""

import math

import numpy as np
import pytest
from _harness import (
    GAMMA_N,
    M_SMALL,
    R_SMALL,
    SUMMARY,
    Case,
    K,
    max_gap,
    run_lammps,
    run_ours,
    run_reference,
)

from simulate import binary_collision

pytestmark = pytest.mark.crosscheck

W = 0.05
GAP = 1.2345e-6
TOL = 1e-10


def _state(wall, v0, oblique):
    r = R_SMALL
    vt, w = (0.6 * v0, -0.5 * v0 / r) if oblique else (0.0, 0.0)
    if wall == "left":
        return dict(x=[r + GAP], y=[0.02], vx=[-v0], vy=[vt], omega=[w]), 0
    if wall == "right":
        return dict(x=[W - r - GAP], y=[0.02], vx=[v0], vy=[vt], omega=[w]), 0
    return dict(x=[0.02], y=[r + GAP], vx=[vt], vy=[-v0], omega=[w]), 1


@pytest.mark.parametrize("oblique", [False, True], ids=["square", "oblique-spin"])
@pytest.mark.parametrize("v0", [0.5, 4.0])
@pytest.mark.parametrize("wall", ["left", "right", "floor"])
def test_wall(lammps_python, wall, v0, oblique):
    state, axis = _state(wall, v0, oblique)
    state.update(r=[R_SMALL], m=[M_SMALL])
    tc = math.pi * math.sqrt(M_SMALL / K)
    case = Case(g=9.81 if wall == "floor" else 0.0, walls=True, width=W, record_every=1,
                n_steps=int((GAP / v0 + 1.4 * tc) / 1e-6) + 20, record_ids=(0,))
    lam = run_lammps(lammps_python, state, case)
    ours = run_ours(state, case)
    scale = {"x": R_SMALL, "y": R_SMALL, "vx": v0, "vy": v0, "omega": v0 / R_SMALL}
    gap_l = max_gap(lam, run_reference(state, case, "lammps"), scale=scale)
    gap_o = max_gap(ours, run_reference(state, case, "contact"), scale=scale)
    gap = max_gap(lam, ours, scale=scale)
    vn = "vy" if axis else "vx"
    e_l = -lam[vn][-1, 0] / state[vn][0]
    e_o = -ours[vn][-1, 0] / state[vn][0]
    label = f"{wall} wall {'oblique+spin' if oblique else 'square'} {v0:g} m/s"
    SUMMARY.append((label, "max trajectory gap (rel)", max(gap.values()), None, ""))
    SUMMARY.append((label, "e_n", e_l, e_o, ""))
    SUMMARY.append((label, "omega after", lam["omega"][-1, 0], ours["omega"][-1, 0], ""))
    assert max(gap_l.values()) < TOL, f"LAMMPS vs its reading: {gap_l}"
    assert max(gap_o.values()) < TOL, f"simulator vs its reading: {gap_o}"
    # the disk has left the wall at the end of the record
    pos = lam["y" if axis else "x"][-1, 0]
    assert min(pos, W - pos) > R_SMALL
    if not oblique:
        assert max(gap.values()) < TOL, gap
        e, _ = binary_collision(v0, M_SMALL, K, GAMMA_N, symmetric=True)
        # gravity on the floor: the speed leaving differs by g t ~ 3e-3 m/s
        assert abs(e_l - e) < 2.5e-2 * e + (0.01 / v0 if wall == "floor" else 0.0)
        assert np.all(lam["omega"] == 0) and np.all(ours["omega"] == 0)
