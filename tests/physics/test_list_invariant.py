"""No contact is ever missed: at every step, every overlapping pair is in the lists.

The kernels find contacts only among the pairs of their neighbour lists: the
grains' half list and the projectile's own list. Each test below drives a run
that stresses those lists (a grain shot at a resting projectile, grains
raining onto it, a small bed's collapse after a drop, fast ejecta against the
walls) one step at a time, and checks after every step, against brute force
over all pairs:

- every pair of grains that overlaps is in the grains' list;
- every grain that overlaps the projectile is in the projectile's list;
- under the paper's (viscous) law, the force and torque on every body equal
  the brute-force sum over all overlapping pairs and walls
  (:func:`simulate._reference.forces`): a missed wall or pair contact shows
  as a force difference.

The runs are tried under both tangential laws; the brute-force force check is
for the viscous law, whose force the reference knows without contact history.
"""

import numpy as np
import pytest

from simulate import ContactModel, Simulation, get_preset, prepare_bed
from simulate import _reference as ref

R1, M1 = 0.228e-2, 0.049e-3  # the paper's small grain
LAWS = ("viscous", "spring")


class Checker:
    """Counts, over the steps it is called at, the overlapping pairs the lists miss."""

    def __init__(self, sim: Simulation, *, forces: bool):
        self.sim = sim
        self.forces = forces and sim.model.tangential == "viscous"
        self.steps = 0
        self.missed_pairs = 0
        self.missed_projectile = 0
        self.worst_force = 0.0
        self.overlapping_seen = 0

    def __call__(self):
        sim = self.sim
        n, ip = sim.n_grains, sim.ip
        x, y, r = sim.x, sim.y, sim.r
        touching = ref.close_pairs(x, y, r)  # every overlapping pair of bodies, by k-d tree
        self.overlapping_seen += len(touching)
        grains = touching[touching[:, 1] < n] if ip >= 0 else touching
        if len(grains):
            listed = sim.neighbor_list()
            key = grains[:, 0] * (n + 1) + grains[:, 1]
            have = listed[:, 0] * (n + 1) + listed[:, 1]
            self.missed_pairs += int(np.count_nonzero(~np.isin(key, have)))
        if ip >= 0:
            on_projectile = touching[touching[:, 1] == ip, 0]
            self.missed_projectile += int(np.count_nonzero(
                ~np.isin(on_projectile, sim.projectile_list())))
        if self.forces:
            # forces are evaluated with the half-step velocity v - dt/2 F/m (as LAMMPS)
            h = 0.5 * sim.dt_s
            vx = sim.vx - h * sim.fx / sim.m
            vy = sim.vy - h * sim.fy / sim.m
            w = sim.omega - h * sim.tq * 2.0 / (sim.m * r**2)
            fx, fy, tq = ref.forces(x, y, vx, vy, w, r, sim.m, width=sim.width_m,
                                    walls=sim.walls, g=sim.g_m_s2, model=sim.model,
                                    pairs=touching)
            scale = max(np.max(np.abs(fx)), np.max(np.abs(fy)), 1e-9)
            err = max(np.max(np.abs(sim.fx - fx)), np.max(np.abs(sim.fy - fy))) / scale
            tscale = max(np.max(np.abs(tq)), 1e-12)
            err = max(err, np.max(np.abs(sim.tq - tq)) / tscale)
            self.worst_force = max(self.worst_force, float(err))
        self.steps += 1

    def run(self, steps: int, *, every: int = 1):
        for _ in range(steps // every):
            self.sim.advance(every)
            self()
        return self

    def assert_clean(self):
        assert self.steps > 0
        assert self.overlapping_seen > 0  # the run really had contacts to miss
        assert self.missed_pairs == 0, f"{self.missed_pairs} grain pairs missed"
        assert self.missed_projectile == 0, (
            f"{self.missed_projectile} grain-projectile overlaps missed")
        if self.forces:
            assert self.worst_force < 1e-9, f"force differs from brute force by {self.worst_force}"


def _model(law):
    return ContactModel(tangential=law)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_grain_shot_at_resting_projectile(law, speed):
    # one grain crosses many skins while the projectile does not move: the
    # projectile's list must follow the grain in, through the bounce and out
    rp, x0 = 0.02, 0.03
    gap = 0.06 - rp - R1 - x0  # 7.7 mm: 15 skins
    sim = Simulation([x0, 0.06], [0.0, 0.0], [R1, rp], [M1, 32.2e-3], vx=[speed, 0.0],
                     width_m=1.0, walls=False, g_m_s2=0.0, model=_model(law), projectile=True,
                     dt_s=1e-6)
    c = Checker(sim, forces=True).run(int((gap + 0.01) / speed / 1e-6))
    c.assert_clean()
    assert sim.vx[0] < 0  # it bounced off instead of passing through
    assert sim.x[0] < 0.06 - rp - R1  # and is out of contact again
    assert sim.stats[0] > 20  # its lists rebuilt many times on the way


@pytest.mark.parametrize("law", LAWS)
def test_grains_rain_onto_a_slow_projectile(law):
    # forty grains fall at 1-2 m/s onto a projectile creeping down at 5 cm/s
    rng = np.random.default_rng(1)
    k = 40
    x = 0.05 + rng.uniform(-0.02, 0.02, k)
    y = 0.06 + np.arange(k) * 0.006
    vy = -rng.uniform(1.0, 2.0, k)
    sim = Simulation(np.append(x, 0.05), np.append(y, 0.03), np.append(np.full(k, R1), 0.02),
                     np.append(np.full(k, M1), 32.2e-3), vy=np.append(vy, -0.05),
                     vx=np.append(rng.normal(0, 0.2, k), 0.0), width_m=0.1, walls=True,
                     g_m_s2=9.81, model=_model(law), projectile=True, dt_s=1e-6)
    c = Checker(sim, forces=True).run(40_000)
    c.assert_clean()
    assert sim.stats[0] > 20  # the grains' list was rebuilt many times


@pytest.mark.parametrize("law", LAWS)
def test_fast_ejecta_against_the_walls(law):
    # grains thrown at 3-6 m/s into the walls, floor and each other
    rng = np.random.default_rng(2)
    k = 60
    width = 0.06
    x = rng.uniform(0.01, width - 0.01, k)
    y = rng.uniform(0.005, 0.05, k)
    speed = rng.uniform(3.0, 6.0, k)
    ang = rng.uniform(0, 2 * np.pi, k)
    keep = np.ones(k, bool)  # no overlaps at the start
    for i in range(k):
        d = np.hypot(x[:i] - x[i], y[:i] - y[i])
        keep[i] = not np.any(d[keep[:i]] < 2.2 * R1)
    x, y, speed, ang = x[keep], y[keep], speed[keep], ang[keep]
    sim = Simulation(x, y, np.full(x.size, R1), np.full(x.size, M1), vx=speed * np.cos(ang),
                     vy=speed * np.sin(ang), width_m=width, walls=True, g_m_s2=9.81,
                     model=_model(law), dt_s=1e-6)
    c = Checker(sim, forces=True).run(20_000)
    c.assert_clean()
    assert sim.x.min() > -R1 and sim.x.max() < width + R1 and sim.y.min() > -R1


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
def test_small_bed_collapse_after_a_drop(law):
    # the tiny bed hit at 2 m/s, checked at every step through the impact and the
    # penetration, walls and floor included (30 ms; the projectile has slowed to
    # about 0.15 m/s by then)
    pre = get_preset("tiny")
    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, seed=0, progress=False)
    xp = 0.5 * bed.config.width_m
    rp = pre.projectile.radius_m
    yp = bed.info["surface_y_m"] + rp + 2 * bed.r_m.max()
    sim = Simulation(np.append(bed.x_m, xp), np.append(bed.y_m, yp), np.append(bed.r_m, rp),
                     np.append(bed.m_kg, pre.projectile.mass_kg),
                     vy=np.append(np.zeros(bed.n), -2.0), width_m=bed.config.width_m,
                     model=_model(law), g_m_s2=9.81, dt_s=1e-6, projectile=True)
    c = Checker(sim, forces=True).run(30_000)
    c.assert_clean()
    assert sim.stats[0] > 10
