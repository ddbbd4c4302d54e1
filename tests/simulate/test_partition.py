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
def test_grain_list_equals_brute_force(n, seed):
    x, y, r = _cloud(n, seed, spread=0.05 + 0.0002 * n)
    skin = 5e-4
    nb = np.empty((n, 1), np.int64)  # capacity 1: overflows at once for dense clouds
    nn = np.zeros(n, np.int64)
    worst = K.build_grain_list(x, y, r, n, skin, nb, nn)
    if worst > nb.shape[1]:
        nb = np.empty((n, worst), np.int64)  # reallocate to the reported need, rebuild
        worst2 = K.build_grain_list(x, y, r, n, skin, nb, nn)
        assert worst2 == worst
    got = sorted((i, int(j)) for i in range(n) for j in nb[i, : nn[i]] if i < j)
    want = [tuple(p) for p in ref.neighbor_pairs(x, y, r, skin)]
    assert got == want
    # the full list is symmetric
    full = {(i, int(j)) for i in range(n) for j in nb[i, : nn[i]]}
    assert all((j, i) in full for i, j in full)


def test_simulation_reallocates_and_keeps_list_exact():
    x, y, r = _cloud(300, 11, spread=0.06)
    sim = Simulation(x, y, r, 1e-4 * np.ones(300), width_m=1.0, walls=False, g_m_s2=0.0,
                     skin_m=5e-4)
    assert sim.stats[2] >= 1  # the initial capacity of 8 was too small and was grown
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
    nbp = np.empty(3, np.int64)
    count = K.build_projectile_list(x, y, r, 500, 500, 5e-4, nbp)
    assert count > 3
    nbp = np.empty(count, np.int64)
    assert K.build_projectile_list(x, y, r, 500, 500, 5e-4, nbp) == count
    d = np.hypot(x[:500] - 0.025, y[:500] - 0.025)
    assert sorted(nbp) == list(np.flatnonzero(d < 0.02 + r[:500] + 5e-4))
