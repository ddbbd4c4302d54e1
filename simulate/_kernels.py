"""numba kernels of the simulator: flat contiguous arrays in, arrays out.

Nothing here validates; :class:`simulate.Simulation` does, allocates, and
dispatches. Each kernel has a plain-NumPy reference in
:mod:`simulate._reference`, and the tests hold the two together.

Bodies are numbered ``0 .. n_grains - 1`` for the grains and ``n_grains`` for
the projectile when there is one (``ip >= 0``). Layout of the neighbour
lists:

- grain-grain: ``nb[i, :nn[i]]`` lists every grain ``j != i`` within
  ``r_i + r_j + skin`` of grain ``i`` (a full list: each pair appears twice,
  so that every grain sums its own forces and threads never write to the
  same element; results do not depend on the number of threads).
- projectile: ``nbp[:nnp]`` lists the grains within ``R + r_j + 2 skin``.
  Its forces are applied serially after the grain loop.

``nn[i]`` (``nnp``) holds the true count even when it exceeds the capacity
of ``nb`` (``nbp``): the caller sees the overflow, reallocates and rebuilds;
nothing is silently truncated.

Note on numba's cache: a kernel's cache is keyed to this file. The contact
law lives in :mod:`simulate.contact`; after editing it, clear the
``__pycache__`` folder of this package.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from simulate.contact import pair_force

# One set of JIT flags for every kernel. No fastmath: results must be
# reproducible and IEEE, so that thread count and compiler never change them.
JIT = dict(cache=True, nogil=True, error_model="numpy", boundscheck=False)

WALL_LEFT, WALL_RIGHT, FLOOR = -1, -2, -3


# --------------------------------------------------------------------------
# neighbour lists
# --------------------------------------------------------------------------

@njit(**JIT)
def _cell_sort(x, y, n, cell):
    """Counting sort of grains into square cells of side ``cell``.

    Returns (x0, y0, ncx, ncy, start, order): grains of cell ``c`` are
    ``order[start[c]:start[c + 1]]``, in increasing index.
    """
    x0 = x[0]
    x1 = x[0]
    y0 = y[0]
    y1 = y[0]
    for i in range(n):
        x0 = min(x0, x[i])
        x1 = max(x1, x[i])
        y0 = min(y0, y[i])
        y1 = max(y1, y[i])
    ncx = int((x1 - x0) / cell) + 1
    ncy = int((y1 - y0) / cell) + 1
    # a runaway grain must not allocate a huge grid: clamp (still correct, as
    # neighbours always lie in the same or adjacent clamped cells)
    cap = 4 * n + 16
    if ncx > cap:
        ncx = cap
    if ncy > max(1, cap // ncx):
        ncy = max(1, cap // ncx)
    ncell = ncx * ncy
    cid = np.empty(n, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        cx = min(int((x[i] - x0) / cell), ncx - 1)
        cy = min(int((y[i] - y0) / cell), ncy - 1)
        c = cy * ncx + cx
        cid[i] = c
        count[c + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cid[i]
        order[fill[c]] = i
        fill[c] += 1
    return x0, y0, ncx, ncy, start, order


@njit(parallel=True, **JIT)
def build_grain_list(x, y, r, n, skin, nb, nn):
    """Fill the full grain-grain list ``nb``/``nn``; return the largest count.

    A return value above ``nb.shape[1]`` means overflow: enlarge and rebuild.
    """
    if n == 0:
        return 0
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, r[i])
    cell = 2.0 * rmax + skin
    x0, y0, ncx, ncy, start, order = _cell_sort(x, y, n, cell)
    cap = nb.shape[1]
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        ri = r[i] + skin
        cx = min(int((xi - x0) / cell), ncx - 1)
        cy = min(int((yi - y0) / cell), ncy - 1)
        cnt = 0
        for gy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for gx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                c = gy * ncx + gx
                for s in range(start[c], start[c + 1]):
                    j = order[s]
                    if j == i:
                        continue
                    dx = x[j] - xi
                    dy = y[j] - yi
                    cut = ri + r[j]
                    if dx * dx + dy * dy < cut * cut:
                        if cnt < cap:
                            nb[i, cnt] = j
                        cnt += 1
        nn[i] = cnt
    worst = 0
    for i in range(n):
        worst = max(worst, nn[i])
    return worst


@njit(**JIT)
def build_projectile_list(x, y, r, n, ip, skin, nbp):
    """Fill ``nbp`` with the grains within ``R + r_j + skin`` of the projectile.

    Returns the true count (above ``nbp.size``: overflow). Brute force over
    the grains: O(n), and called only when the projectile has moved.
    """
    xp = x[ip]
    yp = y[ip]
    rp = r[ip] + skin
    cnt = 0
    cap = nbp.shape[0]
    for j in range(n):
        dx = x[j] - xp
        dy = y[j] - yp
        cut = rp + r[j]
        if dx * dx + dy * dy < cut * cut:
            if cnt < cap:
                nbp[cnt] = j
            cnt += 1
    return cnt


# --------------------------------------------------------------------------
# forces
# --------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _walls(xi, yi, vxi, vyi, wi, ri, mi, width, k, gn, gs, mu, sym):
    """Force and torque of the left wall, right wall and floor on one body."""
    fx = 0.0
    fy = 0.0
    tq = 0.0
    if xi < ri:
        f = pair_force(-xi, 0.0, vxi, vyi, wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym)
        fx += f[0]
        fy += f[1]
        tq += f[4] * f[3]
    if width - xi < ri:
        f = pair_force(width - xi, 0.0, vxi, vyi, wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym)
        fx += f[0]
        fy += f[1]
        tq += f[4] * f[3]
    if yi < ri:
        f = pair_force(0.0, -yi, vxi, vyi, wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym)
        fx += f[0]
        fy += f[1]
        tq += f[4] * f[3]
    return fx, fy, tq


@njit(parallel=True, **JIT)
def grain_forces(x, y, vx, vy, w, r, m, n, nb, nn, width, walls, g, drag,
                 k, gn, gs, mu, sym, fx, fy, tq):
    """Forces and torques on every grain from grains, walls and gravity.

    ``drag`` (1/s) adds a background drag ``-m drag v`` (bed preparation
    only: the air of a fluidized bed; 0 in a run).

    Writes ``fx[:n]``, ``fy[:n]``, ``tq[:n]`` (the projectile's share is
    added afterwards by :func:`projectile_forces`).
    """
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        ri = r[i]
        mi = m[i]
        wi = w[i]
        fxi = -mi * drag * vxi
        fyi = -mi * (g + drag * vyi)
        tqi = 0.0
        for a in range(nn[i]):
            j = nb[i, a]
            dx = x[j] - xi
            dy = y[j] - yi
            rs = ri + r[j]
            if dx * dx + dy * dy >= rs * rs:
                continue
            mj = m[j]
            f = pair_force(dx, dy, vxi - vx[j], vyi - vy[j], wi, ri, w[j], r[j],
                           mi * mj / (mi + mj), k, gn, gs, mu, sym)
            fxi += f[0]
            fyi += f[1]
            tqi += f[4] * f[3]
        if walls:
            f = _walls(xi, yi, vxi, vyi, wi, ri, mi, width, k, gn, gs, mu, sym)
            fxi += f[0]
            fyi += f[1]
            tqi += f[2]
        fx[i] = fxi
        fy[i] = fyi
        tq[i] = tqi


@njit(**JIT)
def projectile_forces(x, y, vx, vy, w, r, m, ip, nbp, nnp, width, walls, g,
                      k, gn, gs, mu, sym, fx, fy, tq, pc, pc_row):
    """Forces between the projectile ``ip`` and its grains; walls; gravity.

    Writes the projectile's force and adds the reaction to each grain.
    When ``pc_row >= 0``, every contact is stored in ``pc[pc_row, a]`` as
    (grain, fx, fy, fn, ft, cx, cy) of the force of the grain on the
    projectile; returns (number of contacts, grains' fx on it, fy on it).
    """
    xp = x[ip]
    yp = y[ip]
    vxp = vx[ip]
    vyp = vy[ip]
    rp = r[ip]
    mp = m[ip]
    wp = w[ip]
    fxg = 0.0
    fyg = 0.0
    tqp = 0.0
    nc = 0
    for a in range(nnp):
        j = nbp[a]
        dx = x[j] - xp
        dy = y[j] - yp
        rs = rp + r[j]
        if dx * dx + dy * dy >= rs * rs:
            continue
        mj = m[j]
        f = pair_force(dx, dy, vxp - vx[j], vyp - vy[j], wp, rp, w[j], r[j],
                       mp * mj / (mp + mj), k, gn, gs, mu, sym)
        fxg += f[0]
        fyg += f[1]
        tqp += f[4] * f[3]
        fx[j] -= f[0]
        fy[j] -= f[1]
        tq[j] += f[5] * f[3]
        if pc_row >= 0 and nc < pc.shape[1]:
            s = f[4] / np.sqrt(dx * dx + dy * dy)
            pc[pc_row, nc, 0] = j
            pc[pc_row, nc, 1] = f[0]
            pc[pc_row, nc, 2] = f[1]
            pc[pc_row, nc, 3] = f[2]
            pc[pc_row, nc, 4] = f[3]
            pc[pc_row, nc, 5] = xp + s * dx
            pc[pc_row, nc, 6] = yp + s * dy
        nc += 1
    fxp = fxg
    fyp = fyg - mp * g
    if walls:
        f = _walls(xp, yp, vxp, vyp, wp, rp, mp, width, k, gn, gs, mu, sym)
        fxp += f[0]
        fyp += f[1]
        tqp += f[2]
    fx[ip] = fxp
    fy[ip] = fyp
    tq[ip] = tqp
    return nc, fxg, fyg


# --------------------------------------------------------------------------
# integration (velocity Verlet; forces see the half-step velocity, as LAMMPS)
# --------------------------------------------------------------------------

@njit(parallel=True, **JIT)
def kick_drift(x, y, vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, h, dt, xref, yref, n, lim2):
    """``v += h f/m`` (spin likewise), then ``x += dt v``.

    Returns how many grains (``i < n``) moved more than ``sqrt(lim2)`` since
    the list was built (``xref``, ``yref``).
    """
    over = 0
    for i in prange(nbody):
        vxi = vx[i] + h * fx[i] * inv_m[i]
        vyi = vy[i] + h * fy[i] * inv_m[i]
        w[i] += h * tq[i] * inv_i[i]
        vx[i] = vxi
        vy[i] = vyi
        xi = x[i] + dt * vxi
        yi = y[i] + dt * vyi
        x[i] = xi
        y[i] = yi
        if i < n:
            ddx = xi - xref[i]
            ddy = yi - yref[i]
            if ddx * ddx + ddy * ddy > lim2:
                over += 1
    return over


@njit(parallel=True, **JIT)
def kick(vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, h):
    """``v += h f/m`` and ``omega += h torque/I`` for every body."""
    for i in prange(nbody):
        vx[i] += h * fx[i] * inv_m[i]
        vy[i] += h * fy[i] * inv_m[i]
        w[i] += h * tq[i] * inv_i[i]


@njit(**JIT)
def compute_forces(x, y, vx, vy, w, r, m, n, ip, nb, nn, nbp, nnp, width, walls, g, drag,
                   k, gn, gs, mu, sym, fx, fy, tq, pc, pc_row):
    """All forces of the system; see :func:`grain_forces`, :func:`projectile_forces`."""
    grain_forces(x, y, vx, vy, w, r, m, n, nb, nn, width, walls, g, drag, k, gn, gs, mu, sym,
                 fx, fy, tq)
    if ip >= 0:
        return projectile_forces(x, y, vx, vy, w, r, m, ip, nbp, nnp, width, walls, g,
                                 k, gn, gs, mu, sym, fx, fy, tq, pc, pc_row)
    return 0, 0.0, 0.0


@njit(**JIT)
def advance(x, y, vx, vy, w, fx, fy, tq, r, m, inv_m, inv_i, n, ip,
            nb, nn, nbp, nnp0, xref, yref, pref, width, walls, g, drag, k, gn, gs, mu, sym,
            dt, skin, n_steps, step0, rec_every, rec, pc_on, pc, pc_n, stats):
    """Advance ``n_steps`` steps of velocity Verlet from a synchronised state.

    On entry and exit, positions, velocities and forces belong to the same
    time. Every ``rec_every`` global steps (``step0`` is the global index of
    the first) the projectile is recorded into ``rec[row]`` as (x, y, vx,
    vy, grains' fx on it, grains' fy on it, number of contacts), and, when
    ``pc_on``, its contacts into ``pc[row]`` (count in ``pc_n[row]``).

    Neighbour lists are rebuilt when a grain has moved more than skin/2, the
    projectile's when it has moved more than skin/2; an overflow
    reallocates the list (``stats``: [grain rebuilds, projectile rebuilds,
    reallocations]). Returns the (possibly new) ``nb`` and ``nbp``, and the
    projectile's neighbour count.
    """
    nbody = n + (1 if ip >= 0 else 0)
    lim2 = (0.5 * skin) ** 2
    row = 0
    nnp = nnp0
    for s in range(n_steps):
        over = kick_drift(x, y, vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, 0.5 * dt, dt,
                          xref, yref, n, lim2)
        if over > 0:
            nb = _rebuild_grains(x, y, r, n, skin, nb, nn, xref, yref, stats)
        if ip >= 0:
            ddx = x[ip] - pref[0]
            ddy = y[ip] - pref[1]
            if ddx * ddx + ddy * ddy > lim2:
                nnp = _rebuild_projectile(x, y, r, n, ip, skin, nbp, pref, stats)
                if nnp > nbp.shape[0]:
                    nbp = np.empty(nnp + nnp // 2 + 8, np.int64)
                    stats[2] += 1
                    nnp = _rebuild_projectile(x, y, r, n, ip, skin, nbp, pref, stats)
        record = rec_every > 0 and (step0 + s + 1) % rec_every == 0
        pc_row = row if (record and pc_on) else -1
        res = compute_forces(x, y, vx, vy, w, r, m, n, ip, nb, nn, nbp, nnp, width, walls, g,
                             drag, k, gn, gs, mu, sym, fx, fy, tq, pc, pc_row)
        kick(vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, 0.5 * dt)
        if record:
            if ip >= 0:
                rec[row, 0] = x[ip]
                rec[row, 1] = y[ip]
                rec[row, 2] = vx[ip]
                rec[row, 3] = vy[ip]
                rec[row, 4] = res[1]
                rec[row, 5] = res[2]
                rec[row, 6] = res[0]
                if pc_on:
                    pc_n[row] = res[0]
            row += 1
    return nb, nbp, nnp


@njit(**JIT)
def _rebuild_grains(x, y, r, n, skin, nb, nn, xref, yref, stats):
    worst = build_grain_list(x, y, r, n, skin, nb, nn)
    if worst > nb.shape[1]:
        nb = np.empty((n, worst + worst // 2 + 2), np.int64)
        stats[2] += 1
        build_grain_list(x, y, r, n, skin, nb, nn)
    for i in range(n):
        xref[i] = x[i]
        yref[i] = y[i]
    stats[0] += 1
    return nb


@njit(**JIT)
def _rebuild_projectile(x, y, r, n, ip, skin, nbp, pref, stats):
    # twice the skin: the grains may each have moved up to skin/2 since their
    # own list was built, the projectile skin/2 since this one was
    nnp = build_projectile_list(x, y, r, n, ip, 2.0 * skin, nbp)
    pref[0] = x[ip]
    pref[1] = y[ip]
    stats[1] += 1
    return nnp


# --------------------------------------------------------------------------
# observables
# --------------------------------------------------------------------------

@njit(**JIT)
def contact_list(x, y, vx, vy, w, r, m, n, ip, nb, nn, nbp, nnp, width, walls,
                 k, gn, gs, mu, sym, out, fsum):
    """Every contact once: rows (i, j, fn, ft, cx, cy, overlap) into ``out``.

    ``j`` is a grain index, ``n`` for the projectile or a wall code. Adds
    each contact's ``|fn|`` to ``fsum`` of the grains involved. Returns the
    number of contacts (more than ``out.shape[0]``: call again with more).
    """
    cap = out.shape[0]
    c = 0
    for i in range(n):
        xi = x[i]
        yi = y[i]
        ri = r[i]
        mi = m[i]
        wi = w[i]
        for a in range(nn[i]):
            j = nb[i, a]
            if j <= i:
                continue
            dx = x[j] - xi
            dy = y[j] - yi
            rs = ri + r[j]
            if dx * dx + dy * dy >= rs * rs:
                continue
            mj = m[j]
            f = pair_force(dx, dy, vx[i] - vx[j], vy[i] - vy[j], wi, ri, w[j], r[j],
                           mi * mj / (mi + mj), k, gn, gs, mu, sym)
            d = np.sqrt(dx * dx + dy * dy)
            s = f[4] / d
            if c < cap:
                out[c, 0] = i
                out[c, 1] = j
                out[c, 2] = f[2]
                out[c, 3] = abs(f[3])
                out[c, 4] = xi + s * dx
                out[c, 5] = yi + s * dy
                out[c, 6] = rs - d
            c += 1
            fsum[i] += abs(f[2])
            fsum[j] += abs(f[2])
        if walls:
            for code in (WALL_LEFT, WALL_RIGHT, FLOOR):
                if code == WALL_LEFT:
                    dx, dy = -xi, 0.0
                elif code == WALL_RIGHT:
                    dx, dy = width - xi, 0.0
                else:
                    dx, dy = 0.0, -yi
                if dx * dx + dy * dy >= ri * ri:
                    continue
                f = pair_force(dx, dy, vx[i], vy[i], wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym)
                d = np.sqrt(dx * dx + dy * dy)
                s = f[4] / d
                if c < cap:
                    out[c, 0] = i
                    out[c, 1] = code
                    out[c, 2] = f[2]
                    out[c, 3] = abs(f[3])
                    out[c, 4] = xi + s * dx
                    out[c, 5] = yi + s * dy
                    out[c, 6] = ri - d
                c += 1
                fsum[i] += abs(f[2])
    if ip >= 0:
        xp = x[ip]
        yp = y[ip]
        rp = r[ip]
        mp = m[ip]
        for a in range(nnp):
            j = nbp[a]
            dx = x[j] - xp
            dy = y[j] - yp
            rs = rp + r[j]
            if dx * dx + dy * dy >= rs * rs:
                continue
            mj = m[j]
            f = pair_force(dx, dy, vx[ip] - vx[j], vy[ip] - vy[j], w[ip], rp, w[j], r[j],
                           mp * mj / (mp + mj), k, gn, gs, mu, sym)
            d = np.sqrt(dx * dx + dy * dy)
            s = f[4] / d
            if c < cap:
                out[c, 0] = j
                out[c, 1] = ip
                out[c, 2] = f[2]
                out[c, 3] = abs(f[3])
                out[c, 4] = xp + s * dx
                out[c, 5] = yp + s * dy
                out[c, 6] = rs - d
            c += 1
            fsum[j] += abs(f[2])
    return c
