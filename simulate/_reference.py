"""Plain-NumPy references of the kernels, for the tests (small inputs only).

Written independently of :mod:`simulate.contact` and :mod:`simulate._kernels`:
all pairs by broadcasting, the law with ``np.where``. O(n^2) memory.
"""

from __future__ import annotations

import numpy as np


def neighbor_pairs(x, y, r, skin):
    """All pairs i < j with centre distance below r_i + r_j + skin, sorted."""
    dx = x[None, :] - x[:, None]
    dy = y[None, :] - y[:, None]
    cut = r[:, None] + r[None, :] + skin
    i, j = np.nonzero(np.triu(dx**2 + dy**2 < cut**2, k=1))
    return np.column_stack([i, j]).astype(np.int64)


def _law(dx, dy, dvx, dvy, wa, ra, wb, rb, mr, model):
    """Vectorised law: force on A from B for arrays of contacts (all in contact).

    Returns (fx, fy, fn, ft, lever arm of A).
    """
    d = np.hypot(dx, dy)
    nx, ny = dx / d, dy / d
    delta = ra + rb - d
    la, lb = ra - delta / 2, rb - delta / 2
    vn = dvx * nx + dvy * ny
    vt = -dvx * ny + dvy * nx + wa * la + wb * lb
    damp = (vn > 0) | model.symmetric
    fn = model.k_N_per_m * delta + np.where(damp, mr * model.gamma_n_per_s * vn, 0.0)
    ft = -np.sign(vt) * np.minimum(mr * model.gamma_s_per_s * np.abs(vt), model.mu * np.abs(fn))
    return -fn * nx - ft * ny, -fn * ny + ft * nx, fn, ft, la


def forces(x, y, vx, vy, w, r, m, *, width, walls, g, model):
    """Force (fx, fy) and torque on every body: all pairs, walls, gravity."""
    n = x.size
    fx = np.zeros(n)
    fy = -m * g
    tq = np.zeros(n)
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    dx, dy = x[j] - x[i], y[j] - y[i]
    rs = r[i] + r[j]
    touch = dx**2 + dy**2 < rs**2
    i, j, dx, dy, rs = i[touch], j[touch], dx[touch], dy[touch], rs[touch]
    mr = m[i] * m[j] / (m[i] + m[j])
    f0, f1, _, ft, la = _law(dx, dy, vx[i] - vx[j], vy[i] - vy[j], w[i], r[i], w[j], r[j],
                             mr, model)
    np.add.at(fx, i, f0)
    np.add.at(fy, i, f1)
    np.add.at(tq, i, la * ft)
    if walls:
        for nx_, ny_, dist in ((-1.0, 0.0, x), (1.0, 0.0, width - x), (0.0, -1.0, y)):
            k = np.flatnonzero(dist < r)
            zero = np.zeros(k.size)
            f0, f1, _, ft, la = _law(nx_ * dist[k], ny_ * dist[k], vx[k], vy[k], w[k], r[k],
                                     zero, zero, m[k], model)
            fx[k] += f0
            fy[k] += f1
            tq[k] += la * ft
    return fx, fy, tq


def verlet_step(x, y, vx, vy, w, fx, fy, tq, r, m, dt, force):
    """One velocity-Verlet step; ``force(x, y, vx, vy, w) -> (fx, fy, tq)``."""
    inv_i = 2.0 / (m * r**2)
    vx = vx + 0.5 * dt * fx / m
    vy = vy + 0.5 * dt * fy / m
    w = w + 0.5 * dt * tq * inv_i
    x = x + dt * vx
    y = y + dt * vy
    fx, fy, tq = force(x, y, vx, vy, w)
    vx = vx + 0.5 * dt * fx / m
    vy = vy + 0.5 * dt * fy / m
    w = w + 0.5 * dt * tq * inv_i
    return x, y, vx, vy, w, fx, fy, tq
