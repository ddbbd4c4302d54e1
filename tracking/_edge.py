"""The directions of a disk's edge that are off the circle of its known radius.

Compiled by numba on first use (:func:`tracking.refine.coverage_map` imports it
lazily, so ``import tracking`` stays light).
"""

import numpy as np
from numba import njit

# surroundings are not uniform where their spread exceeds this many of the projectile's
# noise deviations and this share of the contrast
_K_SPREAD, _SPREAD_SHARE = 4.0, 0.15


@njit(cache=True)
def _fit(shift, cos_t, sin_t, sel):
    """Least squares of shift ~ dx cos + dy sin over ``sel``."""
    s11 = s12 = s22 = t1 = t2 = 0.0
    for k in range(shift.size):
        if sel[k]:
            c, s, v = cos_t[k], sin_t[k], shift[k]
            s11 += c * c
            s12 += c * s
            s22 += s * s
            t1 += c * v
            t2 += s * v
    det = s11 * s22 - s12 * s12
    if det <= 1e-3 * (s11 + s22) ** 2:
        return False, 0.0, 0.0
    return True, (s22 * t1 - s12 * t2) / det, (s11 * t2 - s12 * t1) / det


@njit(cache=True)
def three_level(ip, io, usable, share=0.15, anywhere=False):
    """Directions whose surroundings are one of three levels with another in between.

    A direction whose outside level ``io`` has, between it and the projectile's
    ``ip`` (more than ``share`` of the contrast from either), the outside level
    of another direction (the backdrop seen in a gap, where this direction sees
    a grain) may mix the three in its edge pixels: a gap beside the disk then
    reads as partly covered. With ``anywhere``, another direction's outside
    level anywhere but within ``share`` of the contrast of ``ip`` or ``io``
    counts too: beyond the projectile's (a light gap beside a dark grain mixes
    to the grey of a projectile between them) or beyond ``io``.
    """
    n = ip.size
    out = np.zeros(n, np.bool_)
    for k in range(n):
        if not usable[k]:
            continue
        c = io[k] - ip[k]
        for j in range(n):
            if usable[j] and j != k:
                f = (io[j] - ip[k]) / c
                if share < f < 1.0 - share or (anywhere and (f < -share or f > 1.0 + share)):
                    out[k] = True
                    break
    return out


@njit(cache=True)
def inconsistent_directions(shift, usable, risky, tol, cos_t, sin_t, all_usable=False):
    """Directions off the circle of the known radius that the two-level directions agree on.

    Parameters
    ----------
    shift : ndarray, shape (n,)
        Each direction's edge radius minus the known radius, px, seen from the
        current centre.
    usable : ndarray of bool, shape (n,)
        Directions with a measured edge.
    risky : ndarray of bool, shape (n,)
        Usable directions whose edge may mix three levels (:func:`three_level`).
    tol : ndarray, shape (n,)
        Each direction's tolerance, px (a few times its noise).
    cos_t, sin_t : ndarray, shape (n,)
        The directions.
    all_usable : bool
        Fit the circle to every usable direction, the risky ones too (the
        circle that most of the edge agrees on), instead of to the others.

    Returns
    -------
    ndarray of bool, shape (n,)
        The usable directions to treat as carrying no information: none unless
        some are risky.

    Notes
    -----
    A circle of the known radius about the centre moved by (dx, dy) has
    ``shift = dx cos + dy sin``. The move is fitted to the other usable
    directions (two levels, a reliable edge): every pair of them 60 to 120
    degrees apart gives one, the one that most of them agree with (truncated
    quadratic loss on ``shift / tol``) is refitted by least squares on those
    within tolerance. It is used where they are at least 8 and 20% of the
    usable directions, where at least 70% of them agree with it, and where at
    most 10% (or 2) of all fall short of it (coverage read from three levels
    is gained, not lost): then every usable direction off it by more than its
    tolerance is set aside.
    """
    n = shift.size
    out = np.zeros(n, np.bool_)
    m = 0
    ms = 0
    n_risky = 0
    for k in range(n):
        if usable[k]:
            m += 1
            if risky[k]:
                n_risky += 1
            else:
                ms += 1
    if all_usable:
        ms = m
    if n_risky == 0 or ms < max(8, 0.2 * m):
        return out
    safe = np.zeros(n, np.bool_)
    w = np.zeros(n)
    for k in range(n):
        safe[k] = usable[k] and (all_usable or not risky[k])
        w[k] = 1.0 / tol[k]
    best = np.inf
    bx = by = 0.0
    s_lo, s_hi = max(n // 6, 1), max(n // 3, 1)
    for i in range(n):
        if not safe[i]:
            continue
        for sep in range(s_lo, s_hi + 1, 2):
            j = (i + sep) % n
            if not safe[j]:
                continue
            s = cos_t[i] * sin_t[j] - sin_t[i] * cos_t[j]
            dx = (shift[i] * sin_t[j] - shift[j] * sin_t[i]) / s
            dy = (cos_t[i] * shift[j] - cos_t[j] * shift[i]) / s
            if dx * dx + dy * dy > 4.0:
                continue
            cost = 0.0
            for k in range(n):
                if safe[k]:
                    u = (shift[k] - dx * cos_t[k] - dy * sin_t[k]) * w[k]
                    cost += min(u * u, 1.0)
                    if cost >= best:
                        break
            if cost < best:
                best, bx, by = cost, dx, dy
    if not np.isfinite(best):
        return out
    sel = np.zeros(n, np.bool_)
    dx, dy = bx, by
    for _ in range(3):
        for k in range(n):
            sel[k] = safe[k] and abs(shift[k] - dx * cos_t[k] - dy * sin_t[k]) < tol[k]
        ok, dx, dy = _fit(shift, cos_t, sin_t, sel)
        if not ok:
            return out
    n_agree = 0
    n_short = 0
    for k in range(n):
        e = shift[k] - dx * cos_t[k] - dy * sin_t[k]
        if usable[k]:
            out[k] = abs(e) >= tol[k]
            n_agree += safe[k] and not out[k]
            n_short += e <= -tol[k]
    if n_agree < 0.7 * ms or n_short > max(2, 0.1 * m):
        return np.zeros(n, np.bool_)
    return out


@njit(cache=True)
def clean_edge(b, r, band, band_good, mr, vals, inner, ip, io, cnt_i, contrast, good_bin,
               radius, r_in, r_out, k_tol, tol_min, cos_t, sin_t, hold, raw, outer, faint):
    """Mark the edge's inconsistent directions as without information and fill the map.

    Works on the pixels of the edge ring (:class:`tracking.refine._Ring`): ``b`` their
    direction, ``r`` their distance from the current centre, ``band`` those of the
    edge band, ``band_good`` those with a measured coverage ``mr`` (updated in place:
    the pixels of inconsistent directions leave ``band_good``, and every band pixel
    without a measure gets the model disk's coverage), ``inner`` the samples of the
    projectile's level (``ip`` per direction; ``io`` the surroundings', sampled at
    ``outer``), ``raw`` the band's coverage before clipping: a pixel beyond either
    level by more than ``faint`` grey levels (the noise and the levels' rounding) is a
    sign of a third level (a gap thinner than a pixel, between the disk and a grain).
    Directions are set aside only where
    ``hold`` (the radius is measured, not a first guess), by the first of these that
    sets any aside:

    1. a circle fitted to the directions without a sign of a third level: none seen
       in the band, and where another direction's surroundings lie between this
       one's two levels (:func:`three_level`), its own surroundings uniform (the
       backdrop's gaps between grains show in their spread);
    2. the circle most usable directions agree on, where any direction's
       surroundings differ from another's (``three_level`` ``anywhere``);
    3. a circle fitted to the directions that :func:`three_level` does not mark.
    Returns the 2 x 2 matrix of the edge's share that follows the estimate, per
    direction (``sum u u^T`` over the filled share of the edge), and the coverage
    that the directions set aside held beyond the model disk's (their area still
    counts in the disk's area radius, which is how the known radius is measured).
    """
    n = cos_t.size
    n_all = np.zeros(n)
    n_good = np.zeros(n)
    excess = np.zeros(n)
    sq = np.zeros(n)
    sq_out = np.zeros(n)
    n_out = np.zeros(n)
    third = np.zeros(n, np.bool_)
    for p in range(b.size):
        k = b[p]
        if band[p]:
            n_all[k] += 1.0
            if band_good[p]:
                n_good[k] += 1.0
                excess[k] += mr[p] - min(max(radius - r[p] + 0.5, 0.0), 1.0)
                lim = faint / max(abs(contrast[k]), 1e-6)
                if raw[p] < -lim or raw[p] > 1.0 + lim:
                    third[k] = True
        if inner[p]:
            sq[k] += vals[p] * vals[p]
        if outer[p]:
            sq_out[k] += vals[p] * vals[p]
            n_out[k] += 1.0
    out = np.zeros(n, np.bool_)
    if hold:
        # the projectile's noise: the median spread of its level just inside the edge
        var = np.empty(n)
        nv = 0
        for k in range(n):
            if cnt_i[k] > 1:
                var[nv] = sq[k] / cnt_i[k] - ip[k] * ip[k]
                nv += 1
        sig = np.sqrt(max(np.median(var[:nv]), 0.0)) if nv else 0.0
        # per direction: the edge radius's excess over the known radius (the coverage
        # gained per px of edge radius is the direction's arc, from its count of band
        # pixels), and its tolerance
        per_px = radius / (0.5 * (r_in + r_out) * (r_out - r_in))
        shift = np.zeros(n)
        tol = np.full(n, tol_min)
        usable = np.zeros(n, np.bool_)
        for k in range(n):
            arc = n_all[k] * per_px
            usable[k] = good_bin[k] and n_all[k] > 0 and n_good[k] == n_all[k]
            if usable[k]:
                shift[k] = excess[k] / arc
                c = abs(contrast[k])
                if c > 0:
                    tol[k] = max(k_tol * sig * np.sqrt(n_all[k]) / (c * arc), tol_min)
        between = three_level(ip, io, usable)
        risky = np.zeros(n, np.bool_)
        for k in range(n):
            spread = np.sqrt(max(sq_out[k] / n_out[k] - io[k] * io[k], 0.0)) if n_out[k] else 0.0
            risky[k] = usable[k] and (third[k] or (between[k] and spread > max(
                _K_SPREAD * sig, _SPREAD_SHARE * abs(contrast[k]))))
        out = inconsistent_directions(shift, usable, risky, tol, cos_t, sin_t)
        if not out.any():
            out = inconsistent_directions(shift, usable, three_level(ip, io, usable, 0.15, True),
                                          tol, cos_t, sin_t, True)
        if not out.any():
            out = inconsistent_directions(shift, usable, between, tol, cos_t, sin_t)
    n_fill = np.zeros(n)
    gained = 0.0
    for p in range(b.size):
        if band[p]:
            k = b[p]
            model = min(max(radius - r[p] + 0.5, 0.0), 1.0)
            if band_good[p] and out[k]:
                band_good[p] = False
                gained += mr[p] - model
            if not band_good[p]:
                mr[p] = model
                n_fill[k] += 1.0
    tot = 0.5 * max(n_all.sum(), 1.0)
    j = np.zeros((2, 2))
    for k in range(n):
        f = n_fill[k] / tot
        j[0, 0] += f * cos_t[k] * cos_t[k]
        j[0, 1] += f * cos_t[k] * sin_t[k]
        j[1, 1] += f * sin_t[k] * sin_t[k]
    j[1, 0] = j[0, 1]
    return j, gained


@njit(cache=True, error_model="numpy")
def edge_levels(vals, ok, rx, ry, cx, cy, radius, blur, n_bins, min_contrast, frame_noise,
                local, two_pi, pix_in, pix_out, out_w, beyond0, k_noise):
    """The edge ring's pixels measured against the disk at (cx, cy): the first half of
    :func:`tracking.refine.coverage_map`, one pass over the ring in place of its array
    operations (the same arithmetic in the same order, so the same numbers).

    ``vals``, ``ok``, ``rx``, ``ry`` are the ring's levels, whether each is in the frame,
    and its position; ``local`` the spread of the projectile's level inside its edge
    (negative: not yet measured, then measured here). Returns the direction ``b`` and
    radius ``r`` of each pixel, the masks ``inner``, ``outer``, ``band`` and
    ``band_good``, the coverage ``mr`` (the interior 1, measured band pixels their
    clipped mix) and ``raw`` (unclipped), the levels ``ip``, ``io``, their
    ``contrast``, the inner counts, ``good_bin`` and ``local``.
    """
    m = vals.size
    r = np.empty(m)
    b = np.empty(m, np.intp)
    scale = n_bins / two_pi
    for k in range(m):
        dx = rx[k] - cx
        dy = ry[k] - cy
        r[k] = np.sqrt(dx * dx + dy * dy)
        bk = int((np.arctan2(dy, dx) + np.pi) * scale)
        b[k] = bk if bk < n_bins - 1 else n_bins - 1
    r_in = radius - pix_in - blur
    r_out = radius + pix_out + blur
    inner = np.empty(m, np.bool_)
    outer = np.empty(m, np.bool_)
    band = np.empty(m, np.bool_)
    cnt_i = np.zeros(n_bins)
    cnt_o = np.zeros(n_bins)
    tot_i = np.zeros(n_bins)
    tot_o = np.zeros(n_bins)
    for k in range(m):
        inner[k] = ok[k] and r[k] > r_in - 2.5 and r[k] <= r_in
        outer[k] = ok[k] and r[k] >= r_out and r[k] < r_out + out_w
        band[k] = r[k] > r_in and r[k] < r_out
        if inner[k]:
            cnt_i[b[k]] += 1.0
            tot_i[b[k]] += vals[k]
        if outer[k]:
            cnt_o[b[k]] += 1.0
            tot_o[b[k]] += vals[k]
    ip = tot_i / cnt_i
    io = tot_o / cnt_o
    n_missing = 0
    for j in range(n_bins):
        n_missing += cnt_i[j] == 0
    if 0 < n_missing < n_bins:
        # a direction without inner samples (the interior out of the frame) borrows
        # the projectile's level from the others
        med = np.median(ip[cnt_i > 0])
        for j in range(n_bins):
            if cnt_i[j] == 0:
                ip[j] = med
    contrast = ip - io
    good_bin = np.empty(n_bins, np.bool_)
    for j in range(n_bins):
        good_bin[j] = cnt_o[j] > 0 and np.isfinite(contrast[j]) and abs(contrast[j]) >= min_contrast
    mr = np.zeros(m)
    raw = np.zeros(m)
    band_good = np.empty(m, np.bool_)
    for k in range(m):
        if r[k] <= r_in:
            mr[k] = 1.0
        band_good[k] = band[k] and ok[k] and good_bin[b[k]]
        if band_good[k]:
            raw[k] = (vals[k] - io[b[k]]) / contrast[b[k]]
    if local < 0.0:
        resid = np.empty(m)
        n_r = 0
        for k in range(m):
            if inner[k]:
                d = vals[k] - ip[b[k]]
                if np.isfinite(d):
                    resid[n_r] = abs(d)
                    n_r += 1
        local = 1.4826 * np.sort(resid[:n_r])[n_r // 2] if n_r >= 32 else 0.0
    spread = max(3.0 * frame_noise, k_noise * local)
    beyond = np.empty(n_bins)
    for j in range(n_bins):
        beyond[j] = beyond0 + spread / max(abs(contrast[j]), 1e-6)
    bad_bin = np.zeros(n_bins, np.bool_)
    any_bad = False
    for k in range(m):
        if band_good[k] and (raw[k] < -beyond[b[k]] or raw[k] > 1.0 + beyond[b[k]]):
            bad_bin[b[k]] = True
            any_bad = True
    if any_bad:
        for j in range(n_bins):
            good_bin[j] = good_bin[j] and not bad_bin[j]
        for k in range(m):
            band_good[k] = band_good[k] and not bad_bin[b[k]]
    for k in range(m):
        if band_good[k]:
            mr[k] = min(max(raw[k], 0.0), 1.0)
    return b, r, inner, outer, band, band_good, mr, raw, ip, io, contrast, cnt_i, good_bin, local
