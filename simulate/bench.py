"""The simulator's speed on the paper bed with a moving projectile."""

from __future__ import annotations

import time

import numpy as np

from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from simulate.bed import SHIPPED_BEDS

#: The prepared paper bed shipped with the repository.
SAMPLE_BED = SHIPPED_BEDS[0]


def _bed_arrays(pre, grains):
    from simulate.bed import prepare_bed

    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle)
    x, y, r, m, width = bed.x_m, bed.y_m, bed.r_m, bed.m_kg, bed.config.width_m
    if grains is not None:
        reps = int(np.ceil(grains / x.size))
        if reps > 1:  # tile copies of the bed side by side
            x = np.concatenate([x + k * width for k in range(reps)])
            y, r, m = (np.tile(a, reps) for a in (y, r, m))
            width = width * reps
        # keep the grains left of the cut that leaves about `grains`
        cut = np.sort(x)[grains - 1] + 1e-9
        keep = x <= cut
        x, y, r, m = x[keep], y[keep], r[keep], m[keep]
        width = min(width, float(np.max(x + r)) + 1e-6)
    return x, y, r, m, width, float(bed.surface_y_m)


def bench(*, steps: int = 2000, preset="paper", threads: int | None = None,
          grains: int | None = None, v0_m_s: float = C.BETA_V0_M_S, warmup: int = 200) -> dict:
    """Time ``steps`` steps of the bed with the projectile moving through it.

    The projectile starts just inside the bed surface at ``v0_m_s``, so the
    timed steps contain the contacts, list rebuilds and projectile work of a
    real run. Compilation and a warm-up of ``warmup`` steps are not timed.

    Returns
    -------
    dict
        ``particles``, ``steps``, ``threads``, ``wall_s``,
        ``ns_per_particle_step``, ``neighbor_rebuilds``.
    """
    import numba

    from simulate.config import get_preset
    from simulate.simulation import Simulation

    steps = V.whole("steps", steps, minimum=1)
    warmup = V.whole("warmup", warmup, minimum=0)
    v0_m_s = V.number("v0_m_s", v0_m_s, "Give the projectile's downward speed in m/s.")
    if grains is not None:
        grains = V.whole("grains", grains, minimum=100)
    if threads is not None:
        threads = V.whole("threads", threads, minimum=1)
        if threads > numba.config.NUMBA_NUM_THREADS:
            raise InputError(
                f"`threads` must lie in 1..{numba.config.NUMBA_NUM_THREADS}, got {threads}.")
        numba.set_num_threads(threads)
    pre = get_preset(preset) if isinstance(preset, str) else preset
    x, y, r, m, width, surface = _bed_arrays(pre, grains)
    rp = pre.projectile.radius_m
    sim = Simulation(np.append(x, 0.5 * width), np.append(y, surface + rp - 0.002),
                     np.append(r, rp), np.append(m, pre.projectile.mass_kg),
                     vy=np.append(np.zeros(x.size), -v0_m_s), width_m=width, model=pre.model,
                     dt_s=C.DT_S, projectile=True)
    sim.advance(warmup, record_every=10)
    t = time.perf_counter()
    sim.advance(steps, record_every=10)
    wall = time.perf_counter() - t
    return {
        "particles": int(sim.n),
        "steps": steps,
        "threads": int(numba.get_num_threads()),
        "wall_s": round(wall, 4),
        "ns_per_particle_step": round(wall / steps / sim.n * 1e9, 3),
        "neighbor_rebuilds": int(sim.stats[0]),
        "threading_layer": numba.threading_layer(),
    }
