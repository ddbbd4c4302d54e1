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
floor that only gathers the partner's position and stores four numbers.

Two more variants ask what SIMD could win. numba/LLVM vectorises the law
(AVX2: ``vsqrtpd``, ``vdivpd``, checked in the assembly) only over inputs
that lie contiguous in memory, never over the gathered pair loop itself. So
"vectorised law" times the law alone on pairs gathered beforehand, and
"staged" is the whole job done that way: per block of about 256 pairs,
gather the pair's inputs into a per-thread buffer, run the vectorised law,
then sum and scatter as the kernel does.

Every variant that computes the law must give the kernel's pair forces bit
for bit (checked); the differences say what a rewrite of the loop could win.
All index with unsigned partner numbers, as the kernel does.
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
def _law(dx, dy, dvx, dvy, wi, wj, ri, rj, m_r, k, gn, gs, mu, cheap):
    """The law as ``simulate.contact.pair_force`` computes it, op for op, without
    a branch: where the disks are apart the results are zeroed by selects, so
    the same function serves the loops that skip such pairs and the vectorised
    one that cannot."""
    rs = ri + rj
    d2 = dx * dx + dy * dy
    touch = (d2 < rs * rs) & (d2 != 0.0)
    if cheap:  # no sqrt, no division: a cost measurement, not the law
        d = 0.5 * d2
        inv_d = d
    else:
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
    fx = -fn * nx - ft * ny
    fy = -fn * ny + ft * nx
    if not touch:
        fx = 0.0
        fy = 0.0
        ft = 0.0
    return fx, fy, la * ft, lb * ft


@njit(parallel=True, **JIT)
def hoisted(x, y, vx, vy, w, r, m, n, pstart, pj, k, gn, gs, mu, cheap, pfx, pfy, pta, ptb):
    for i in prange(n):
        xi, yi, vxi, vyi, wi, ri, mi = x[i], y[i], vx[i], vy[i], w[i], r[i], m[i]
        for p in range(pstart[i], pstart[i + 1]):
            j = np.uint64(pj[p])
            dx = x[j] - xi
            dy = y[j] - yi
            rs = ri + r[j]
            if dx * dx + dy * dy >= rs * rs:
                pfx[p] = 0.0
                pfy[p] = 0.0
                pta[p] = 0.0
                ptb[p] = 0.0
                continue
            # the cheap variant also drops the reduced mass's division
            m_r = 0.5 * mi if cheap else mi * m[j] / (mi + m[j])
            f = _law(dx, dy, vxi - vx[j], vyi - vy[j], wi, w[j], ri, r[j], m_r,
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
            j = np.uint64(pj[p])
            dx = st[j, 0] - xi
            dy = st[j, 1] - yi
            rs = ri + st[j, 5]
            if dx * dx + dy * dy >= rs * rs:
                out[p, 0] = 0.0
                out[p, 1] = 0.0
                out[p, 2] = 0.0
                out[p, 3] = 0.0
                continue
            f = _law(dx, dy, vxi - st[j, 2], vyi - st[j, 3], wi, st[j, 4], ri, st[j, 5],
                     mi * st[j, 6] / (mi + st[j, 6]), k, gn, gs, mu, False)
            out[p, 0] = f[0]
            out[p, 1] = f[1]
            out[p, 2] = f[2]
            out[p, 3] = f[3]


@njit(parallel=True, **JIT)
def floor(x, y, n, pstart, pj, pfx, pfy, pta, ptb):
    for i in prange(n):
        xi, yi = x[i], y[i]
        for p in range(pstart[i], pstart[i + 1]):
            j = np.uint64(pj[p])
            dx = x[j] - xi
            dy = y[j] - yi
            pfx[p] = dx * dx + dy * dy
            pfy[p] = dx
            pta[p] = dy
            ptb[p] = 0.0


@njit(**JIT)
def law_lanes(nq, g, k, gn, gs, mu, out):
    """The law over pairs staged in the rows of ``g`` (dx, dy, dvx, dvy, wi, wj,
    ri, rj, m_r); the force on i, its torque and the torque on j in ``out``."""
    for q in range(nq):
        f = _law(g[0, q], g[1, q], g[2, q], g[3, q], g[4, q], g[5, q], g[6, q], g[7, q],
                 g[8, q], k, gn, gs, mu, False)
        out[0, q] = f[0]
        out[1, q] = f[1]
        out[2, q] = f[2]
        out[3, q] = f[3]


@njit(**JIT)
def _stage(x, y, vx, vy, w, r, m, p0, p1, pi, pj, g):
    for q in range(p1 - p0):
        i = np.uint64(pi[p0 + q])
        j = np.uint64(pj[p0 + q])
        g[0, q] = x[j] - x[i]
        g[1, q] = y[j] - y[i]
        g[2, q] = vx[i] - vx[j]
        g[3, q] = vy[i] - vy[j]
        g[4, q] = w[i]
        g[5, q] = w[j]
        g[6, q] = r[i]
        g[7, q] = r[j]
        g[8, q] = m[i] * m[j] / (m[i] + m[j])


@njit(parallel=True, **JIT)
def staged(x, y, vx, vy, w, r, m, pstart, pi, pj, pslot, k, gn, gs, mu, rowblk, nt, bmax,
           law, fx, fy, tq, spx, spy, spt):
    """Gather a block's pairs, run the vectorised law, sum and scatter like the kernel.

    Without ``law``, the law is skipped (the block's outputs are whatever the
    buffer holds): the cost of staging alone.
    """
    nb = rowblk.size - 1
    for t in prange(nt):
        g = np.empty((9, bmax))
        out = np.zeros((4, bmax))
        for b in range(t * nb // nt, (t + 1) * nb // nt):
            i0 = rowblk[b]
            i1 = rowblk[b + 1]
            p0 = pstart[i0]
            _stage(x, y, vx, vy, w, r, m, p0, pstart[i1], pi, pj, g)
            if law:
                law_lanes(pstart[i1] - p0, g, k, gn, gs, mu, out)
            for i in range(i0, i1):
                a = 0.0
                c = 0.0
                e = 0.0
                for p in range(pstart[i], pstart[i + 1]):
                    q = p - p0
                    s = np.uint64(pslot[p])
                    spx[s] = out[0, q]
                    spy[s] = out[1, q]
                    spt[s] = out[3, q]
                    a += out[0, q]
                    c += out[1, q]
                    e += out[2, q]
                fx[i] = a
                fy[i] = c
                tq[i] = e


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
    _, _, pstart, pj, _, _, pslot, spx, spy, spt, ph, _ = sim._L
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
             per_pair(lambda: K.pair_forces(*s, n, pstart, pj, pslot,
                                            (k, gn, gs, mu, False, 0.0), 0.0, ph, fx, fy, tq,
                                            spx, spy, spt)))]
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
    # the SIMD variants: the law alone on pre-gathered pairs, then the whole job staged
    pi = np.repeat(np.arange(n), np.diff(pstart[: n + 1]))
    g = np.empty((9, n_pairs))
    _stage(*s, 0, n_pairs, pi, pj, g)
    lanes = np.empty((4, n_pairs))
    rows.append(("vectorised law alone, pairs pre-gathered", per_pair(
        lambda: law_lanes(n_pairs, g, k, gn, gs, mu, lanes))))
    assert np.array_equal(lanes[[0, 1, 3]].T, ref), "vectorised law differs from the kernel"
    asm = next(iter(law_lanes.inspect_asm().values()))
    assert "vsqrtpd" in asm and "ymm" in asm, "the law was not vectorised on this machine"
    cuts = [0]
    for i in range(n):  # blocks of whole rows, about 256 pairs each
        if pstart[i + 1] - pstart[cuts[-1]] >= 256:
            cuts.append(i + 1)
    if cuts[-1] != n:
        cuts.append(n)
    rowblk = np.array(cuts)
    bmax = int(np.max(np.diff(pstart[rowblk])))
    sfx, sfy, stq, sx, sy, stt = (np.empty_like(v) for v in (fx, fy, tq, spx, spy, spt))
    rows.append(("staged: gather a block, vectorised law, scatter", per_pair(
        lambda: staged(*s, pstart, pi, pj, pslot, k, gn, gs, mu, rowblk, 1, bmax, True,
                       sfx, sfy, stq, sx, sy, stt))))
    assert np.array_equal(np.stack([sx[slot], sy[slot], stt[slot]], axis=1), ref) and \
        np.array_equal(sfx, fx) and np.array_equal(stq, tq), "staged variant differs"
    rows.append(("floor: the staged variant without the law", per_pair(
        lambda: staged(*s, pstart, pi, pj, pslot, k, gn, gs, mu, rowblk, 1, bmax, False,
                       sfx, sfy, stq, sx, sy, stt))))
    contacts = len(sim.contacts()[0])
    print(f"paper bed: {n} grains, {n_pairs} pairs in the half list ({n_pairs / n:.2f} per "
          f"grain), {contacts / n:.2f} contacts per grain; one thread, {args.reps} reps")
    print(f"{'variant':48s} {'ns / pair':>10s}")
    for name, v in rows:
        print(f"{name:48s} {v:10.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
