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


def close_pairs(x, y, r):
    """Every pair i < j whose disks overlap, sorted: a k-d tree, no neighbour list.

    Bodies more than twice the median radius (a projectile) are paired with
    every other body directly; the rest through a k-d tree query.
    """
    from scipy.spatial import cKDTree

    big = r > 2.0 * np.median(r)
    small = np.flatnonzero(~big)
    found = []
    if small.size > 1:
        p = cKDTree(np.column_stack([x[small], y[small]])).query_pairs(
            2.0 * r[small].max(), output_type="ndarray")
        found.append(small[p.reshape(-1, 2)])
    for b in np.flatnonzero(big):
        other = np.delete(np.arange(x.size), b)
        found.append(np.column_stack([np.full(other.size, b), other]))
    pairs = np.concatenate(found) if found else np.empty((0, 2), np.int64)
    i, j = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keep = (x[j] - x[i]) ** 2 + (y[j] - y[i]) ** 2 < (r[i] + r[j]) ** 2
    key = np.unique(i[keep].astype(np.int64) * x.size + j[keep])
    return np.column_stack([key // x.size, key % x.size])


def forces(x, y, vx, vy, w, r, m, *, width, walls, g, model, pairs=None):
    """Force (fx, fy) and torque on every body: all pairs, walls, gravity.

    ``pairs`` (shape (p, 2), i < j) restricts the pairs looked at to those
    given (every overlapping pair must be among them, :func:`close_pairs`);
    by default all pairs are, in O(n^2) memory.
    """
    n = x.size
    fx = np.zeros(n)
    fy = -m * g
    tq = np.zeros(n)
    if pairs is None:
        i, j = np.nonzero(~np.eye(n, dtype=bool))
    else:
        pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
        i = np.concatenate([pairs[:, 0], pairs[:, 1]])
        j = np.concatenate([pairs[:, 1], pairs[:, 0]])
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
