"""Neighbour lists against brute force, including overflow and reallocation."""

import numpy as np
import pytest

from simulate import Simulation
from simulate import _kernels as K
from simulate import _reference as ref


def _cloud(n, seed, spread):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, spread, n)
    y = rng.uniform(0, spread, n)
    r = rng.uniform(1e-3, 3e-3, n)
    return x, y, r


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n", [2, 37, 400])
def test_pair_list_equals_brute_force(n, seed):
    x, y, r = _cloud(n, seed, spread=0.05 + 0.0002 * n)
    skin = 5e-4
    # capacity 1 per row and 1 pair in all: overflows at once for dense clouds
    scratch, cnt = np.empty((n, 1), np.int64), np.zeros(n, np.int64)
    pstart, mstart = np.zeros(n + 1, np.int64), np.zeros(n + 1, np.int64)
    pj, mlist = np.empty(1, np.int64), np.empty(1, np.int64)
    total, worst = K.build_pairs(x, y, r, n, skin, scratch, cnt, pstart, pj, mstart, mlist)
    want = ref.neighbor_pairs(x, y, r, skin)
    if worst > 1:
        assert total == -1  # row overflow reported, nothing compacted
        scratch = np.empty((n, worst), np.int64)
        total, _ = K.build_pairs(x, y, r, n, skin, scratch, cnt, pstart, pj, mstart, mlist)
    if total > 1:
        pj, mlist = np.empty(total, np.int64), np.empty(total, np.int64)  # reallocate
        assert K.build_pairs(x, y, r, n, skin, scratch, cnt, pstart, pj, mstart,
                             mlist)[0] == total
    assert total == len(want)
    i = np.repeat(np.arange(n), np.diff(pstart))
    got = np.column_stack([i, pj[:total]])
    assert np.array_equal(got[np.lexsort((got[:, 1], got[:, 0]))], want)
    # the partner index lists, for each grain, exactly the pairs where it is second
    for g in range(n):
        ps = mlist[mstart[g]: mstart[g + 1]]
        assert np.all(pj[ps] == g) and np.all(np.diff(ps) > 0)
    assert mstart[n] == total


def test_simulation_reallocates_and_keeps_list_exact():
    x, y, r = _cloud(300, 11, spread=0.06)
    sim = Simulation(x, y, r, 1e-4 * np.ones(300), width_m=1.0, walls=False, g_m_s2=0.0,
                     skin_m=5e-4)
    assert sim.stats[2] >= 1  # the initial capacities were too small and were grown
    assert np.array_equal(sim.neighbor_list(), ref.neighbor_pairs(x, y, r, 5e-4))


def test_list_rebuilt_as_grains_move():
    rng = np.random.default_rng(2)
    n = 200
    x, y, r = _cloud(n, 2, spread=0.08)
    vx, vy = rng.normal(size=(2, n)) * 2.0
    sim = Simulation(x, y, r, 1e-4 * np.ones(n), vx=vx, vy=vy, width_m=1.0, walls=False,
                     g_m_s2=0.0, skin_m=5e-4, dt_s=1e-6)
    sim.advance(3000)
    assert sim.stats[0] > 5  # rebuilt along the way
    # every pair in contact now is in the current list
    touching = ref.neighbor_pairs(sim.x, sim.y, sim.r, 0.0)
    listed = {tuple(p) for p in sim.neighbor_list()}
    assert all(tuple(p) in listed for p in touching)


def test_projectile_list_overflow_is_reported_not_truncated():
    x, y, r = _cloud(500, 4, spread=0.05)
    x = np.append(x, 0.025)
    y = np.append(y, 0.025)
    r = np.append(r, 0.02)
    qj, qidx = np.empty(3, np.int64), np.empty(500, np.int64)
    count = K.build_projectile_list(x, y, r, 500, 500, 5e-4, qj, qidx)
    assert count > 3
    qj = np.empty(count, np.int64)
    assert K.build_projectile_list(x, y, r, 500, 500, 5e-4, qj, qidx) == count
    d = np.hypot(x[:500] - 0.025, y[:500] - 0.025)
    near = np.flatnonzero(d < 0.02 + r[:500] + 5e-4)
    assert sorted(qj) == list(near)
    assert np.array_equal(np.flatnonzero(qidx >= 0), near) and np.all(qj[qidx[near]] == near)
