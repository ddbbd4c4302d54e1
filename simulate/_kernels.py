"""numba kernels of the simulator: flat contiguous arrays in, arrays out.

Nothing here validates; :class:`simulate.Simulation` does, allocates, and
dispatches. Each kernel has a plain-NumPy reference in
:mod:`simulate._reference`, and the tests hold the two together.

Bodies are numbered ``0 .. n - 1`` for the grains and ``n`` for the
projectile when there is one (``ip >= 0``).

What the kernels share travels in tuples, unpacked where they are used
(numba passes a tuple's members as it would the arguments themselves):

- ``law = (k, gamma_n, gamma_s, mu, symmetric, kt)``, the contact law of
  :class:`simulate.ContactModel`, to every kernel that evaluates it;
- ``box = (width, walls, g, drag)``;
- ``B = (x, y, vx, vy, w, r, m, inv_m, inv_i)``, the bodies, and
  ``F = (fx, fy, tq)``, their forces and torques;
- ``L``, the grains' list (below), ``Q = (qj, qidx, qfx, qfy, qtb, qh)``,
  the projectile's, and ``refs = (xref, yref, pref)``, where the lists were
  built.

Only the serial kernels take the array tuples; the parallel ones
(``prange``) take their arrays one by one, because numba 0.68 loses the
writes to an array taken out of a tuple inside a parallel region
(numba/numba#5872: ``fx, fy = F`` before a ``prange`` loop that sets
``fx[i]`` leaves ``fx`` unchanged). Tuples of numbers (``law``, ``box``)
are safe there.

Neighbour lists
---------------
- grain pairs: a half list in CSR form. The pairs of grain ``i`` (with
  ``j > i`` and centre distance below ``r_i + r_j + skin``) are ``p`` in
  ``pstart[i] .. pstart[i + 1] - 1``, the partner in ``pj[p]``. Each grain
  also knows the pairs where it is the partner: ``mlist[mstart[j] ..
  mstart[j + 1] - 1]``, in increasing ``p``.
- projectile: ``qj[:nq]`` lists the grains within ``R + r_j + 2 skin``;
  ``qidx[j]`` is grain ``j``'s place in it, or -1. It is rebuilt with every
  rebuild of the grains' list, and when the projectile has moved skin/2.

Every pair force is computed once, by a loop that threads share by grain:
grain ``i`` sums its own pairs into ``fx[i]`` (in the order of its row) and
writes each pair's reaction into the partner's slot, ``spx[pslot[p]]``, the
slots of grain ``j`` lying at ``mstart[j] .. mstart[j + 1] - 1`` in the order
of ``mlist`` (``sown[s]`` is the grain of slot ``s``). A flat loop over the
slots then lets each grain add its partner slots, in that order, and a loop
over the grains adds the projectile, walls and gravity. No two threads write the same
element and no sum depends on how the work was split: results are identical
for any number of threads.

The hot loops index with the partner and slot numbers they read from the
lists cast to unsigned (``np.uint64``): numba then omits the negative-index
wraparound it otherwise adds to every such gather, which is about a tenth
of a step (docs/benchmarks.md). The lists themselves stay ``int64``.

A list that outgrows its array is reported (the true count is returned) and
reallocated by the caller, never silently truncated.

Tangential springs (``kt > 0``, the Cundall-Strack form of
:func:`simulate.contact.tangential_spring_force`) keep one number per
contact: ``ph[p]`` per grain pair, ``qh[a]`` per projectile neighbour and
``wh[i, c]`` per body and wall (left, right, floor). A rebuilt list takes
each pair's spring over from the old one. With ``kt = 0`` (the paper's law)
none of them is read or written. ``dth`` is the time over which this
evaluation adds the slip to the springs: the step, or 0 to evaluate the
state without advancing it.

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

#: Stretches of grains the flat loops over partner slots are cut into.
_STRETCHES = 16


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
def _scan(x, y, r, n, skin, scratch, cnt):
    """Per grain, the partners ``j > i`` within ``r_i + r_j + skin``.

    Writes up to ``scratch.shape[1]`` of them into ``scratch[i]`` and the
    true number into ``cnt[i]``; returns the largest count.
    """
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, r[i])
    cell = 2.0 * rmax + skin
    x0, y0, ncx, ncy, start, order = _cell_sort(x, y, n, cell)
    last = scratch.shape[1] - 1  # a longer row is counted, not stored (the caller grows it)
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        ri = r[i] + skin
        cx = min(int((xi - x0) / cell), ncx - 1)
        cy = min(int((yi - y0) / cell), ncy - 1)
        c_ = 0
        for gy in range(max(cy - 1, 0), min(cy + 2, ncy)):
            for gx in range(max(cx - 1, 0), min(cx + 2, ncx)):
                c = gy * ncx + gx
                for s in range(np.uint64(start[c]), np.uint64(start[c + 1])):
                    # branch-free: whether j is a partner is unpredictable
                    j = order[s]
                    u = np.uint64(j)
                    dx = x[u] - xi
                    dy = y[u] - yi
                    cut = ri + r[u]
                    if c_ <= last:  # predictable: false only once a row is full
                        scratch[i, c_] = j  # kept only if counted
                    c_ += (j > i) & (dx * dx + dy * dy < cut * cut)
        cnt[i] = c_
    worst = 0
    for i in range(n):
        worst = max(worst, cnt[i])
    return worst


@njit(**JIT)
def _compact(scratch, cnt, n, pstart, pj, mstart, mlist):
    """Scratch rows to the CSR half list and its partner index; returns P.

    Returns the number of pairs; above ``pj.size`` nothing is written (the
    caller reallocates).
    """
    pstart[0] = 0
    for i in range(n):
        pstart[i + 1] = pstart[i] + cnt[i]
    total = pstart[n]
    if total > pj.shape[0]:
        return total
    for i in range(n):
        base = pstart[i]
        for a in range(cnt[i]):
            pj[base + a] = scratch[i, a]
    mcount = np.zeros(n + 1, np.int64)
    for p in range(total):
        mcount[pj[p] + 1] += 1
    for j in range(n):
        mstart[j + 1] = mstart[j] + mcount[j + 1]
    mstart[0] = 0
    fill = mstart[:-1].copy()
    for p in range(total):
        j = pj[p]
        mlist[fill[j]] = p
        fill[j] += 1
    return total


@njit(**JIT)
def build_pairs(x, y, r, n, skin, scratch, cnt, pstart, pj, mstart, mlist):
    """Build the grain half list; returns (pairs, widest row).

    If the widest row exceeds ``scratch.shape[1]`` or the pairs exceed
    ``pj.size``, the lists are incomplete: reallocate and call again.
    """
    if n == 0:
        pstart[0] = 0
        return 0, 0
    worst = _scan(x, y, r, n, skin, scratch, cnt)
    if worst > scratch.shape[1]:
        return -1, worst
    return _compact(scratch, cnt, n, pstart, pj, mstart, mlist), worst


@njit(**JIT)
def build_projectile_list(x, y, r, n, ip, skin, qj, qidx):
    """Fill ``qj`` with the grains within ``R + r_j + skin`` of the projectile.

    Sets ``qidx`` (place in ``qj`` or -1) and returns the true count (above
    ``qj.size``: overflow, ``qidx`` incomplete). Brute force over the grains:
    O(n), and called only when the projectile has moved.
    """
    xp = x[ip]
    yp = y[ip]
    rp = r[ip] + skin
    cnt = 0
    cap = qj.shape[0]
    for j in range(n):
        qidx[j] = -1
        dx = x[j] - xp
        dy = y[j] - yp
        cut = rp + r[j]
        if dx * dx + dy * dy < cut * cut:
            if cnt < cap:
                qj[cnt] = j
                qidx[j] = cnt
            cnt += 1
    return cnt


# --------------------------------------------------------------------------
# forces
# --------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _body_pair(i, j, x, y, vx, vy, w, r, m, law, xi, dth):
    """Whether bodies ``i`` and ``j`` touch, and the force of ``j`` on ``i``.

    Returns (touching, f, dx, dy) with ``f`` as :func:`simulate.contact.pair_force`
    (zeros when apart) and (dx, dy) the centre of ``j`` minus that of ``i``.
    """
    k, gn, gs, mu, sym, kt = law
    dx = x[j] - x[i]
    dy = y[j] - y[i]
    rs = r[i] + r[j]
    if dx * dx + dy * dy >= rs * rs:
        return False, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), dx, dy
    mi = m[i]
    mj = m[j]
    f = pair_force(dx, dy, vx[i] - vx[j], vy[i] - vy[j], w[i], r[i], w[j], r[j],
                   mi * mj / (mi + mj), k, gn, gs, mu, sym, xi, kt, dth)
    return True, f, dx, dy


@njit(parallel=True, **JIT)
def pair_forces(x, y, vx, vy, w, r, m, n, pstart, pj, pslot, law, dth, ph, fx, fy, tq,
                spx, spy, spt):
    """The force of every grain pair, once.

    ``fx[i]``, ``fy[i]``, ``tq[i]`` become the sums over grain ``i``'s own
    pairs; each pair's force on ``i`` and torque on ``j`` go to ``j``'s slot
    ``pslot[p]`` of ``spx``, ``spy``, ``spt`` (``j`` feels ``-spx``, ``-spy``).
    """
    k, gn, gs, mu, sym, kt = law
    # the row is inlined with the law fixed, so the paper's law carries no spring code
    if kt > 0.0:
        for i in prange(n):
            _pair_row(i, x, y, vx, vy, w, r, m, pstart, pj, pslot, law, dth, True, ph, fx,
                      fy, tq, spx, spy, spt)
    else:
        for i in prange(n):
            _pair_row(i, x, y, vx, vy, w, r, m, pstart, pj, pslot, (k, gn, gs, mu, sym, 0.0),
                      0.0, False, ph, fx, fy, tq, spx, spy, spt)


@njit(inline="always", **JIT)
def _pair_row(i, x, y, vx, vy, w, r, m, pstart, pj, pslot, law, dth, spring, ph, fx, fy, tq,
              spx, spy, spt):
    """Grain ``i``'s row of :func:`pair_forces`; ``spring`` reads and writes ``ph``."""
    a = 0.0
    b = 0.0
    c = 0.0
    for p in range(pstart[i], pstart[i + 1]):
        f = _body_pair(i, np.uint64(pj[p]), x, y, vx, vy, w, r, m, law,
                       ph[p] if spring else 0.0, dth)[1]
        slot = np.uint64(pslot[p])
        spx[slot] = f[0]
        spy[slot] = f[1]
        spt[slot] = f[5] * f[3]
        a += f[0]
        b += f[1]
        c += f[4] * f[3]
        if spring:
            ph[p] = f[6]
    fx[i] = a
    fy[i] = b
    tq[i] = c


@njit(inline="always", **JIT)
def _wall_dist(code, xi, yi, width):
    """Vector from a body's centre to its nearest point on wall ``code``."""
    if code == WALL_LEFT:
        return -xi, 0.0
    if code == WALL_RIGHT:
        return width - xi, 0.0
    return 0.0, -yi


@njit(inline="always", **JIT)
def _walls(i, xi, yi, vxi, vyi, wi, ri, mi, width, law, dth, wh):
    """Force and torque of the left wall, right wall and floor on body ``i``."""
    k, gn, gs, mu, sym, kt = law
    fx = 0.0
    fy = 0.0
    tq = 0.0
    spring = kt > 0.0
    for c in range(3):
        dx, dy = _wall_dist(WALL_LEFT - c, xi, yi, width)
        if dx * dx + dy * dy >= ri * ri:
            if spring:
                wh[i, c] = 0.0  # an open contact forgets its spring
            continue
        f = pair_force(dx, dy, vxi, vyi, wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym,
                       wh[i, c] if spring else 0.0, kt, dth)
        fx += f[0]
        fy += f[1]
        tq += f[4] * f[3]
        if spring:
            wh[i, c] = f[6]
    return fx, fy, tq


@njit(**JIT)
def projectile_forces(B, ip, Q, nq, box, law, dth, wh, F, pc, pc_row):
    """Forces between the projectile and its grains; walls; gravity.

    Writes the projectile's force and torque into ``F``, and the reaction on
    each of its grains into ``qfx``, ``qfy``, ``qtb`` of ``Q`` (summed later
    by the grain). When ``pc_row >= 0``, every contact is stored in
    ``pc[pc_row, c]`` as (grain, fx, fy, fn, ft, cx, cy) of the force of the
    grain on the projectile. Returns (number of contacts, grains' fx on it,
    fy on it).
    """
    x, y, vx, vy, w, r, m, _, _ = B
    qj, _, qfx, qfy, qtb, qh = Q
    width, walls, g, _ = box
    fx, fy, tq = F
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
    spring = law[5] > 0.0
    for a in range(nq):
        j = qj[a]
        xi = qh[a] if spring else 0.0
        touching, f, dx, dy = _body_pair(ip, j, x, y, vx, vy, w, r, m, law, xi, dth)
        if spring:
            qh[a] = f[6]
        if not touching:
            qfx[a] = 0.0
            qfy[a] = 0.0
            qtb[a] = 0.0
            continue
        fxg += f[0]
        fyg += f[1]
        tqp += f[4] * f[3]
        qfx[a] = -f[0]
        qfy[a] = -f[1]
        qtb[a] = f[5] * f[3]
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
        f = _walls(ip, xp, yp, vxp, vyp, wp, rp, mp, width, law, dth, wh)
        fxp += f[0]
        fyp += f[1]
        tqp += f[2]
    fx[ip] = fxp
    fy[ip] = fyp
    tq[ip] = tqp
    return nc, fxg, fyg


@njit(parallel=True, **JIT)
def partner_sums(n, mstart, sown, spx, spy, spt, fx, fy, tq):
    """Each grain subtracts the reactions in its partner slots from its sums.

    One flat pass over the slots (``sown[s]`` is slot ``s``'s grain), cut at
    grain boundaries into ``_STRETCHES`` stretches that the threads share:
    each grain's slots are added in order by one thread, whatever the number
    of threads.
    """
    for t in prange(_STRETCHES):
        a = np.uint64(mstart[t * n // _STRETCHES])
        b = np.uint64(mstart[(t + 1) * n // _STRETCHES])
        for s in range(a, b):
            j = np.uint64(sown[s])
            fx[j] -= spx[s]
            fy[j] -= spy[s]
            tq[j] += spt[s]


@njit(parallel=True, **JIT)
def sum_kick_drift(x, y, vx, vy, w, r, m, inv_m, inv_i, n, qidx, qfx, qfy, qtb, has_q, box,
                   law, dth, wh, fx, fy, tq, h, dt, xref, yref, lim2):
    """Each grain completes its forces, then ``v += h f/m`` and, if ``dt > 0``,
    ``x += dt v``. Returns how many grains are now more than ``sqrt(lim2)``
    from where the list was built.

    Summation order per grain (fixed): its own pairs and then the pairs
    where it is the partner (already in ``fx``, ``fy``, ``tq`` from
    :func:`pair_forces` and :func:`partner_sums`), the projectile, the
    walls, gravity and drag. ``drag`` of ``box`` (1/s) is a background drag
    ``-m drag v`` (bed preparation only).
    """
    width, walls, g, drag = box
    kt = law[5]
    over = 0
    for i in prange(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        wi = w[i]
        mi = m[i]
        fxi = fx[i]
        fyi = fy[i]
        tqi = tq[i]
        if has_q:
            a = qidx[i]
            if a >= 0:
                fxi += qfx[a]
                fyi += qfy[a]
                tqi += qtb[a]
        ri = r[i]
        # only a grain within a radius of a wall can touch it; with springs, every
        # grain visits its walls, to forget the springs of contacts that opened
        if walls and (kt > 0.0 or xi < ri or yi < ri or xi > width - ri):
            f = _walls(i, xi, yi, vxi, vyi, wi, ri, mi, width, law, dth, wh)
            fxi += f[0]
            fyi += f[1]
            tqi += f[2]
        fxi -= mi * drag * vxi
        fyi -= mi * (g + drag * vyi)
        fx[i] = fxi
        fy[i] = fyi
        tq[i] = tqi
        vxi += h * fxi * inv_m[i]
        vyi += h * fyi * inv_m[i]
        vx[i] = vxi
        vy[i] = vyi
        w[i] = wi + h * tqi * inv_i[i]
        if dt > 0.0:
            xi += dt * vxi
            yi += dt * vyi
            x[i] = xi
            y[i] = yi
            ddx = xi - xref[i]
            ddy = yi - yref[i]
            if ddx * ddx + ddy * ddy > lim2:
                over += 1
    return over


# --------------------------------------------------------------------------
# integration (velocity Verlet; forces see the half-step velocity, as LAMMPS)
# --------------------------------------------------------------------------

@njit(parallel=True, **JIT)
def kick_drift(x, y, vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, h, dt, xref, yref, n, lim2):
    """``v += h f/m`` (spin likewise), then ``x += dt v``, for every body.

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


@njit(**JIT)
def _rebuild(B, n, skin, L, refs, stats, kt):
    """Rebuild the grain list in the arrays of ``L``, growing them as needed.

    With tangential springs (``kt > 0``) each pair of the new list takes its
    spring from the same pair in the old list (0 for a new pair).
    """
    x, y, _, _, _, r, _, _, _ = B
    xref, yref, _ = refs
    scratch, cnt, pstart, pj, mstart, mlist, pslot, spx, spy, spt, ph, sown = L
    spring = kt > 0.0
    if spring:
        old_start = pstart.copy()
        old_pj = pj[: pstart[n]].copy()
        old_h = ph[: pstart[n]].copy()
    while True:
        total, worst = build_pairs(x, y, r, n, skin, scratch, cnt, pstart, pj, mstart, mlist)
        if total < 0:
            scratch = np.empty((n, worst + worst // 2 + 2), np.int64)
            stats[2] += 1
            continue
        if total > pj.shape[0]:
            size = total + total // 4 + 16
            pj = np.empty(size, np.int64)
            mlist = np.empty(size, np.int64)
            pslot = np.empty(size, np.int64)
            spx = np.empty(size)
            spy = np.empty(size)
            spt = np.empty(size)
            ph = np.zeros(size)
            sown = np.empty(size, np.int64)
            stats[2] += 1
            continue
        break
    if spring:
        for i in range(n):
            for p in range(pstart[i], pstart[i + 1]):
                j = pj[p]
                h = 0.0
                for q in range(old_start[i], old_start[i + 1]):
                    if old_pj[q] == j:
                        h = old_h[q]
                        break
                ph[p] = h
    for i in range(n):
        xref[i] = x[i]
        yref[i] = y[i]
    stats[0] += 1
    for s in range(pstart[n]):  # each pair's slot among its partner's
        pslot[mlist[s]] = s
    for j in range(n):  # and each slot's grain
        for s in range(mstart[j], mstart[j + 1]):
            sown[s] = j
    return scratch, cnt, pstart, pj, mstart, mlist, pslot, spx, spy, spt, ph, sown


@njit(**JIT)
def _rebuild_projectile(B, n, ip, skin, Q, nq, refs, stats, kt):
    """Rebuild the projectile's list (springs carried over by grain, ``kt > 0``)."""
    # twice the skin. This list is rebuilt with every rebuild of the grains' list
    # (and when the projectile has moved skin/2), so since it was built each grain
    # has moved less than a skin (skin/2 before it, skin/2 after, both measured
    # from the grains' last rebuild) and the projectile less than skin/2: a grain
    # outside R + r_j + 2 skin then cannot reach R + r_j before the next rebuild.
    x, y, _, _, _, r, _, _, _ = B
    pref = refs[2]
    qj, qidx, qfx, qfy, qtb, qh = Q
    spring = kt > 0.0
    if spring:
        old_qj = qj[:nq].copy()
        old_h = qh[:nq].copy()
    nq = build_projectile_list(x, y, r, n, ip, 2.0 * skin, qj, qidx)
    if nq > qj.shape[0]:
        size = nq + nq // 2 + 8
        qj = np.empty(size, np.int64)
        qfx = np.empty(size)
        qfy = np.empty(size)
        qtb = np.empty(size)
        qh = np.zeros(size)
        stats[2] += 1
        nq = build_projectile_list(x, y, r, n, ip, 2.0 * skin, qj, qidx)
    if spring:
        qh[:nq] = 0.0
        for a in range(old_qj.size):
            b = qidx[old_qj[a]]
            if b >= 0:
                qh[b] = old_h[a]
    pref[0] = x[ip]
    pref[1] = y[ip]
    stats[1] += 1
    return nq, (qj, qidx, qfx, qfy, qtb, qh)


@njit(**JIT)
def step_forces(B, n, ip, L, Q, nq, box, law, dth, wh, F, h, dt, refs, lim2, pc, pc_row):
    """Forces at the current state, then the grains' kick (and drift).

    The projectile is not moved here. Returns (grains over the skin,
    projectile contacts, grains' fx on the projectile, fy on it).
    """
    x, y, vx, vy, w, r, m, inv_m, inv_i = B
    _, _, pstart, pj, mstart, _, pslot, spx, spy, spt, ph, sown = L
    _, qidx, qfx, qfy, qtb, _ = Q
    fx, fy, tq = F
    xref, yref, _ = refs
    pair_forces(x, y, vx, vy, w, r, m, n, pstart, pj, pslot, law, dth, ph, fx, fy, tq,
                spx, spy, spt)
    nc = 0
    fxg = 0.0
    fyg = 0.0
    if ip >= 0:
        nc, fxg, fyg = projectile_forces(B, ip, Q, nq, box, law, dth, wh, F, pc, pc_row)
    partner_sums(n, mstart, sown, spx, spy, spt, fx, fy, tq)
    over = sum_kick_drift(x, y, vx, vy, w, r, m, inv_m, inv_i, n, qidx, qfx, qfy, qtb, ip >= 0,
                          box, law, dth, wh, fx, fy, tq, h, dt, xref, yref, lim2)
    return over, nc, fxg, fyg


@njit(**JIT)
def advance(B, F, n, ip, L, Q, nq, refs, box, law, wh, dt, skin, n_steps, R, stats):
    """Advance ``n_steps`` steps of velocity Verlet from a synchronised state.

    On entry and exit, positions, velocities and forces belong to the same
    time. The end-of-step half kick and the next step's half kick are one
    kick of ``dt``. The recorder ``R = (step0, rec_every, rec, pc_on, pc,
    pc_n)``: every ``rec_every`` global steps (``step0`` is the global index
    of the first) the projectile is recorded into ``rec[row]`` as (x, y, vx,
    vy, grains' fx on it, grains' fy on it, number of contacts), and, when
    ``pc_on``, its contacts into ``pc[row]`` (count in ``pc_n[row]``).

    Lists are rebuilt when a grain has moved more than skin/2, the
    projectile's with every such rebuild and when the projectile has moved
    more than skin/2 (no contact can be missed whatever the bodies' speeds,
    tests/physics/test_list_invariant.py); an overflow
    reallocates (``stats``: [grain rebuilds, projectile rebuilds,
    reallocations]). Returns the (possibly new) list arrays ``L``, ``Q``
    and the projectile's neighbour count.
    """
    x, y, vx, vy, w, _, _, inv_m, inv_i = B
    fx, fy, tq = F
    xref, yref, pref = refs
    step0, rec_every, rec, pc_on, pc, pc_n = R
    kt = law[5]
    nbody = n + (1 if ip >= 0 else 0)
    lim2 = (0.5 * skin) ** 2
    h = 0.5 * dt
    row = 0
    over = kick_drift(x, y, vx, vy, w, fx, fy, tq, inv_m, inv_i, nbody, h, dt, xref, yref, n,
                      lim2)
    for s in range(n_steps):
        rebuilt = over > 0
        if rebuilt:
            L = _rebuild(B, n, skin, L, refs, stats, kt)
        if ip >= 0:
            # with every grain rebuild too: the projectile's margin counts on no
            # grain having moved more than a skin since its list was built
            ddx = x[ip] - pref[0]
            ddy = y[ip] - pref[1]
            if rebuilt or ddx * ddx + ddy * ddy > lim2:
                nq, Q = _rebuild_projectile(B, n, ip, skin, Q, nq, refs, stats, kt)
        last = s == n_steps - 1
        record = rec_every > 0 and (step0 + s + 1) % rec_every == 0
        pc_row = row if (record and pc_on) else -1
        kick_h = h if last else dt
        drift = 0.0 if last else dt
        over, nc, fxg, fyg = step_forces(B, n, ip, L, Q, nq, box, law, dt, wh, F, kick_h,
                                         drift, refs, lim2, pc, pc_row)
        if ip >= 0:
            if record:
                rec[row, 0] = x[ip]
                rec[row, 1] = y[ip]
                rec[row, 2] = vx[ip] + h * fx[ip] * inv_m[ip]
                rec[row, 3] = vy[ip] + h * fy[ip] * inv_m[ip]
                rec[row, 4] = fxg
                rec[row, 5] = fyg
                rec[row, 6] = nc
                if pc_on:
                    pc_n[row] = nc
            vx[ip] += kick_h * fx[ip] * inv_m[ip]
            vy[ip] += kick_h * fy[ip] * inv_m[ip]
            w[ip] += kick_h * tq[ip] * inv_i[ip]
            if not last:
                x[ip] += dt * vx[ip]
                y[ip] += dt * vy[ip]
        if record:
            row += 1
    return L, Q, nq


# --------------------------------------------------------------------------
# observables
# --------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _store(out, c, a, b, f, x0, y0, dx, dy, overlap):
    """Row ``c`` of the contact list, if it fits: bodies, forces, point, overlap."""
    if c < out.shape[0]:
        s = f[4] / np.sqrt(dx * dx + dy * dy)
        out[c, 0] = a
        out[c, 1] = b
        out[c, 2] = f[2]
        out[c, 3] = abs(f[3])
        out[c, 4] = x0 + s * dx
        out[c, 5] = y0 + s * dy
        out[c, 6] = overlap


@njit(**JIT)
def contact_list(B, n, ip, L, Q, nq, box, law, wh, out, fsum):
    """Every contact once: rows (i, j, fn, ft, cx, cy, overlap) into ``out``.

    ``j`` is a grain index, ``n`` for the projectile or a wall code. Adds
    each contact's ``|fn|`` to ``fsum`` of the grains involved. Returns the
    number of contacts (more than ``out.shape[0]``: call again with more).
    Springs (``kt > 0``) are read, not advanced.
    """
    x, y, vx, vy, w, r, m, _, _ = B
    _, _, pstart, pj, _, _, _, _, _, _, ph, _ = L
    qj, _, _, _, _, qh = Q
    width, walls, _, _ = box
    k, gn, gs, mu, sym, kt = law
    spring = kt > 0.0
    c = 0
    for i in range(n):
        xi = x[i]
        yi = y[i]
        ri = r[i]
        mi = m[i]
        wi = w[i]
        for p in range(pstart[i], pstart[i + 1]):
            j = pj[p]
            xi_ = ph[p] if spring else 0.0
            touching, f, dx, dy = _body_pair(i, j, x, y, vx, vy, w, r, m, law, xi_, 0.0)
            if not touching:
                continue
            _store(out, c, i, j, f, xi, yi, dx, dy, ri + r[j] - np.sqrt(dx * dx + dy * dy))
            c += 1
            fsum[i] += abs(f[2])
            fsum[j] += abs(f[2])
        if walls:
            for cw in range(3):
                code = WALL_LEFT - cw
                dx, dy = _wall_dist(code, xi, yi, width)
                if dx * dx + dy * dy >= ri * ri:
                    continue
                xi_ = wh[i, cw] if spring else 0.0
                f = pair_force(dx, dy, vx[i], vy[i], wi, ri, 0.0, 0.0, mi, k, gn, gs, mu, sym,
                               xi_, kt, 0.0)
                _store(out, c, i, code, f, xi, yi, dx, dy, ri - np.sqrt(dx * dx + dy * dy))
                c += 1
                fsum[i] += abs(f[2])
    if ip >= 0:
        xp = x[ip]
        yp = y[ip]
        rp = r[ip]
        for a in range(nq):
            j = qj[a]
            xi_ = qh[a] if spring else 0.0
            touching, f, dx, dy = _body_pair(ip, j, x, y, vx, vy, w, r, m, law, xi_, 0.0)
            if not touching:
                continue
            _store(out, c, j, ip, f, xp, yp, dx, dy, rp + r[j] - np.sqrt(dx * dx + dy * dy))
            c += 1
            fsum[j] += abs(f[2])
    return c
