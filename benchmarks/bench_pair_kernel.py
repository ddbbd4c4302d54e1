"""Where the pair-force loop's time goes: the kernel against stripped-down variants.

Usage::

    .venv/bin/python benchmarks/bench_pair_kernel.py [--reps 300]

On the shipped paper bed (one thread), times ``simulate._kernels.pair_forces``
(the paper's law; it also sums each grain's own pairs and writes the reactions
into the partners' slots) per pair in the half list, beside variants of the
same loop written here, which store four numbers per pair: the law with every
body's own values hoisted out of the pair loop, the state packed into one row
per body (one cache line per gather), the law with the square root and the
divisions replaced by multiplications (wrong physics: only a cost), and a
floor that only gathers the partner's position and stores four numbers. The
first two must give the kernel's pair forces bit for bit (checked); the
differences say what a rewrite of the loop could win.
Record the table in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np
from numba import njit, prange

JIT = dict(nogil=True, error_model="numpy", boundscheck=False)


@njit(inline="always", **JIT)
def _law(dx, dy, dvx, dvy, wi, wj, ri, rj, mi, mj, k, gn, gs, mu, cheap):
    rs = ri + rj
    d2 = dx * dx + dy * dy
    if cheap:  # no sqrt, no division: a cost measurement, not the law
        m_r = 0.5 * mi
        d = 0.5 * d2
        inv_d = d
    else:
        m_r = mi * mj / (mi + mj)
        d = math.sqrt(d2)
        inv_d = 1.0 / d
    nx = dx * inv_d
    ny = dy * inv_d
    delta = rs - d
    la = ri - 0.5 * delta
    lb = rj - 0.5 * delta
    vn = dvx * nx + dvy * ny
    vt = (dvy * nx - dvx * ny) + (wi * la + wj * lb)
    fn = k * delta + m_r * gn * max(vn, 0.0)
    ft = -math.copysign(min(m_r * gs * abs(vt), mu * abs(fn)), vt)
    return -fn * nx - ft * ny, -fn * ny + ft * nx, la * ft, lb * ft


@njit(parallel=True, **JIT)
def hoisted(x, y, vx, vy, w, r, m, n, pstart, pj, k, gn, gs, mu, cheap, pfx, pfy, pta, ptb):
    for i in prange(n):
        xi, yi, vxi, vyi, wi, ri, mi = x[i], y[i], vx[i], vy[i], w[i], r[i], m[i]
        for p in range(pstart[i], pstart[i + 1]):
            j = pj[p]
            dx = x[j] - xi
            dy = y[j] - yi
            rs = ri + r[j]
            if dx * dx + dy * dy >= rs * rs:
                pfx[p] = 0.0
                pfy[p] = 0.0
                pta[p] = 0.0
                ptb[p] = 0.0
                continue
            f = _law(dx, dy, vxi - vx[j], vyi - vy[j], wi, w[j], ri, r[j], mi, m[j],
                     k, gn, gs, mu, cheap)
            pfx[p] = f[0]
            pfy[p] = f[1]
            pta[p] = f[2]
            ptb[p] = f[3]


@njit(parallel=True, **JIT)
def packed(st, n, pstart, pj, k, gn, gs, mu, out):
    """``st`` (n, 8): x, y, vx, vy, w, r, m per row; ``out`` (P, 4)."""
    for i in prange(n):
        xi, yi, vxi, vyi, wi, ri, mi = st[i, 0], st[i, 1], st[i, 2], st[i, 3], st[i, 4], \
            st[i, 5], st[i, 6]
        for p in range(pstart[i], pstart[i + 1]):
            j = pj[p]
            dx = st[j, 0] - xi
            dy = st[j, 1] - yi
            rs = ri + st[j, 5]
            if dx * dx + dy * dy >= rs * rs:
                out[p, 0] = 0.0
                out[p, 1] = 0.0
                out[p, 2] = 0.0
                out[p, 3] = 0.0
                continue
            f = _law(dx, dy, vxi - st[j, 2], vyi - st[j, 3], wi, st[j, 4], ri, st[j, 5], mi,
                     st[j, 6], k, gn, gs, mu, False)
            out[p, 0] = f[0]
            out[p, 1] = f[1]
            out[p, 2] = f[2]
            out[p, 3] = f[3]


@njit(parallel=True, **JIT)
def floor(x, y, n, pstart, pj, pfx, pfy, pta, ptb):
    for i in prange(n):
        xi, yi = x[i], y[i]
        for p in range(pstart[i], pstart[i + 1]):
            j = pj[p]
            dx = x[j] - xi
            dy = y[j] - yi
            pfx[p] = dx * dx + dy * dy
            pfy[p] = dx
            pta[p] = dy
            ptb[p] = 0.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=300)
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    from simulate import Bed, Simulation
    from simulate import _kernels as K
    from simulate.bench import SAMPLE_BED

    bed = Bed.load(SAMPLE_BED)
    sim = Simulation(bed.x_m, bed.y_m, bed.r_m, bed.m_kg, width_m=bed.config.width_m,
                     dt_s=1e-6)
    sim.advance(10)
    n = sim.n_grains
    _, _, pstart, pj, _, _, pslot, spx, spy, spt, ph = sim._L
    md = sim.model
    k, gn, gs, mu = md.k_N_per_m, md.gamma_n_per_s, md.gamma_s_per_s, md.mu
    n_pairs = int(pstart[n])
    s = (sim.x, sim.y, sim.vx, sim.vy, sim.omega, sim.r, sim.m)
    a = [np.empty(n_pairs) for _ in range(4)]
    st = np.zeros((n, 8))
    for c, arr in enumerate(s):
        st[:, c] = arr[:n]
    out = np.empty((n_pairs, 4))

    def per_pair(f):
        f()
        t = time.perf_counter()
        for _ in range(args.reps):
            f()
        return (time.perf_counter() - t) / args.reps / n_pairs * 1e9

    fx, fy, tq = (np.empty(n) for _ in range(3))
    rows = [("kernel (simulate._kernels.pair_forces)",
             per_pair(lambda: K.pair_forces(*s, n, pstart, pj, pslot, k, gn, gs, mu, False, 0.0,
                                            0.0, ph, fx, fy, tq, spx, spy, spt)))]
    slot = pslot[:n_pairs]
    ref = np.stack([spx[slot], spy[slot], spt[slot]], axis=1)  # force on i, torque on j
    rows.append(("own values hoisted", per_pair(
        lambda: hoisted(*s, n, pstart, pj, k, gn, gs, mu, False, *a))))
    assert np.array_equal(np.stack([a[0], a[1], a[3]], axis=1), ref), \
        "hoisted variant differs from the kernel"
    rows.append(("state packed one row per body", per_pair(
        lambda: packed(st, n, pstart, pj, k, gn, gs, mu, out))))
    assert np.array_equal(out[:, [0, 1, 3]], ref), "packed variant differs from the kernel"
    rows.append(("no sqrt, no division (not the law)", per_pair(
        lambda: hoisted(*s, n, pstart, pj, k, gn, gs, mu, True, *a))))
    rows.append(("floor: gather x, y, store four", per_pair(
        lambda: floor(sim.x, sim.y, n, pstart, pj, *a))))
    contacts = len(sim.contacts()[0])
    print(f"paper bed: {n} grains, {n_pairs} pairs in the half list ({n_pairs / n:.2f} per "
          f"grain), {contacts / n:.2f} contacts per grain; one thread, {args.reps} reps")
    print(f"{'variant':40s} {'ns / pair':>10s}")
    for name, v in rows:
        print(f"{name:40s} {v:10.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
