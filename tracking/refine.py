"""Sub-pixel centre of the projectile: trackpy's centre of mass on a coverage map.

A centre of mass of raw intensities is pulled toward whatever surrounds the
projectile: among black and grey grains the surroundings differ from side to
side, and a bright gap on one side drags the centroid by a sizeable fraction
of a pixel. :func:`refine_disk` therefore turns the window around the coarse
position into a *coverage map* first, then lets trackpy
(:func:`trackpy.refine.center_of_mass.refine_com_arr`, the Crocker-Grier
centroid the paper used) find its centre of mass.

Notes
-----
Along each of ``n_bins`` directions from the current centre, the projectile's
level :math:`I_p` is measured just inside its edge and the surroundings'
level :math:`I_o` just outside. A pixel of the edge band whose intensity is
:math:`I` is covered by the projectile to the fraction

.. math::

    m = \\frac{I - I_o}{I_p - I_o}, \\quad 0 \\le m \\le 1,

whatever the grain beside it (black, grey or a bright gap), because a pixel on
a sharp edge, or a motion-blurred one, mixes the two levels linearly. Inside
the band the map is 1, outside it 0. The band reaches 2.5 px inside the circle
and 1 px outside (a sharp edge's pixels reach 0.71 px beyond it), widened each
way for motion blur by :func:`band_blur`; the blur's length is measured from
the free fall by :func:`edge_blur`. The map's centroid is the disk's centre,
and its sum the disk's area, :math:`\\pi R^2`, which gives the radius (the
calibration) independently of blur.

Some directions carry no information, and there the map holds the model disk
of the known radius :math:`R` at the current centre, a neutral value:

- pixels outside the image;
- directions where the edge has no contrast (a dark projectile against a
  black grain);
- directions whose edge band holds a pixel more than 10% of the contrast
  (plus the noise) beyond either level: no mix of the two (a gap lighter or
  darker than a mid-grey projectile, between it and a grain). The noise is
  the larger of three times the frame's (``noise``, at least 1.25 grey levels
  for the rounding; without it a quarter of ``min_contrast``) and four times the
  spread of the projectile's level sampled just inside this edge: compression
  keeps noise and ringing near edges while it smooths the flat backdrop on
  which the frame's noise is measured (the surroundings' spread is left out:
  among grains it is their texture);
- where :math:`R` is measured (``known_radius``: the tracker's, from the
  free fall), directions whose edge may mix three levels and is off the
  circle of radius :math:`R` that the others agree on. Where a third grey
  lies between the projectile's and the surroundings' (the backdrop seen in
  the thin gaps between the disk and the grains touching it), the edge
  pixels mix three levels and read as partly covered, no pixel beyond either
  level: the map gains area on that side, and its centroid moves toward it.
  The projectile's grey between two others (a light gap beside a dark grain,
  thinner than a pixel) reads as coverage in the same way. A direction is
  suspect when its edge band holds a pixel beyond either level by more than
  three times the edge's noise plus two grey levels (a faint sign of a third
  level), or when another direction's surroundings level lies between its
  own two (more than 15% of the contrast from either) and its own
  surroundings are not uniform (their spread over 15% of the contrast and 4
  noise deviations: the backdrop seen between grains). The
  coverage summed over a direction's band, less the model disk's, divided by
  the direction's arc, is its edge radius less :math:`R`; a circle of radius
  :math:`R` about the centre moved by :math:`(d_x, d_y)` has
  :math:`r(\\theta) - R = d_x \\cos\\theta + d_y \\sin\\theta`. That move is
  fitted to the directions that are not suspect (two levels, a reliable
  edge): the one most of them agree with, within three times their noise
  (the projectile's spread over the contrast) and at least 0.1 px, among
  those that pairs of them 60-120 degrees apart give, refitted by least
  squares (tracking._edge). Where they are enough (at least 8 and 20% of
  the directions measured) and agree (70% of them), and where few directions
  fall short of that circle (at most 10%: three levels gain area, they do
  not lose it), every direction off it by more than its tolerance carries no
  information. Where this sets none aside and the surroundings differ
  between directions, the circle is fitted to all of them, the one most of
  the edge agrees on; failing that, to the directions whose surroundings
  have no other direction's level between theirs and the projectile's.
  Suspect directions on it, and an edge that reads three levels
  all round (no two-level direction to hold it to; its gain moves no centre
  where it is even), are left as they are.

The centre is then iterated: the model fill follows the estimate, so the
centroid of a map whose edge is filled to a share :math:`J` (a 2 x 2 matrix,
the identity where all of it is) moves by :math:`J d` when the estimate
moves by :math:`d`; each step is taken :math:`(I - J)^{-1}` times as far
(at most 5 times), until the estimate moves less than ``tol`` (0.01 px), or
by no less than the step before (a disk buried among grains, a tenth of its
edge measured: which directions hold it changes as it moves, and it cycles).
How much the measured directions hold the centre is reported as the share
of a whole edge's hold, the diagonal of :math:`I - J` at the end
(``measured_x``, ``measured_y``). A disk cut
in half by the frame's edge holds about half in each direction; one whose
sides and bottom lie among grains of its own grey holds its row (the top of
its edge) better than its column.

The radius is that of the map's area, the directions set aside as off the
circle counted as measured: it measures the known radius (in the free fall),
so it must not hold it, and it keeps showing the area gained among grains
(the `area` check of the tracking). Where the radius is known, the band's
pixels farther inside the circle than the band reaches outside it count as
covered and the rest are clipped to 0-1, symmetric about the circle, so that
the biases of clipping noise (which lowers the pixels inside and raises those
outside) and of compression's ringing on either side cancel; for a first
guess the band is summed unclipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_TWO_PI = 2.0 * np.pi

_COM = [None]  # trackpy's refine_com_arr, bound on first use (importing trackpy takes ~1 s)


_EDGE = [None]  # tracking._edge.clean_edge, bound on first use (numba compiles it)
_LEVELS = [None]  # and tracking._edge.edge_levels


def _load_edge():
    """Bind the edge's kernels once per process (importing numba takes a moment)."""
    from tracking._edge import clean_edge, edge_levels

    _EDGE[0], _LEVELS[0] = clean_edge, edge_levels


def _load_trackpy():
    """Bind trackpy's centroid once per process, so ``import tracking`` stays light."""
    from trackpy.refine.center_of_mass import refine_com_arr

    _COM[0] = refine_com_arr
    return refine_com_arr


@dataclass(frozen=True)
class Refined:
    """A refined centre.

    Attributes
    ----------
    x, y : float
        Centre, px (pixel (row i, column j) has its centre at x = j, y = i).
    radius : float
        Radius from the area of the coverage map, px (directions set aside as
        off the circle counted as measured).
    contrast_frac : float
        Fraction of the edge band that is in the image and has usable contrast
        (1 for a disk fully in view against any distinct surroundings).
    in_frame_frac : float
        Fraction of the edge band inside the image.
    measured_x, measured_y : float
        The share of the whole edge's hold on the centre's column, and on its
        row (the depth), that the measured directions carry (``1 - J_xx``,
        ``1 - J_yy``, ``J`` the share filled with the model disk): 1 for a disk
        whose edge is measured all round, about 0.5 for one cut in half by the
        frame's edge, 0 where the centre is held along that axis only by the
        estimate it started from.
    iterations : int
    """

    x: float
    y: float
    radius: float
    contrast_frac: float
    in_frame_frac: float
    measured_x: float
    measured_y: float
    iterations: int


class _Ring:
    """Pixels of a window near a circle's edge, set up once per refinement."""

    def __init__(self, n, cx, cy, radius, blur, valid):
        idx = np.arange(n, dtype=np.float64)
        r0 = np.hypot(idx[None, :] - cx, idx[:, None] - cy)
        self.cx0, self.cy0 = cx, cy
        self.lo = radius - _IN - blur - 2.5 - _SLACK
        self.hi = radius + _OUT + blur + _OUT_W + _SLACK
        self.interior = (r0 <= self.lo).astype(np.float64)
        sel = np.flatnonzero(((r0 > self.lo) & (r0 < self.hi)).ravel())
        self.flat = sel
        self.x = (sel % n).astype(np.float64)
        self.y = (sel // n).astype(np.float64)
        self.valid = valid.ravel()[sel]
        self.noise = None  # spread of the projectile's level just inside the edge, on first use


_SLACK = 1.5
_K_TOL = 3.0  # a direction's tolerance on its edge radius, in its noise's standard deviations
_TOL_MIN = 0.1  # and at least this, px


class _Trig(dict):
    """Cosines and sines of the directions' middles, per number of directions."""

    def __missing__(self, n):
        a = (np.arange(n) + 0.5) * (_TWO_PI / n) - np.pi
        self[n] = (np.cos(a), np.sin(a))
        return self[n]


_TRIG = _Trig()

_BEYOND = 0.1  # share of the contrast beyond a level (plus noise) that is no mix
_K_NOISE = 4.0  # the noise beyond a level that is still a mix, in the edge's noise deviations
# a pixel beyond a level by more than _K_THIRD noise deviations plus _Q_THIRD grey levels is
# a sign of a third level in the edge
_K_THIRD, _Q_THIRD = 3.0, 2.0
# the least noise a frame is taken to have, grey levels: the rounding of the levels to
# integers, and the rendering of the edge's mix
_NOISE_FLOOR = 1.25
# edge band: from _IN px inside the radius to _OUT px outside (plus the blur); the
# surroundings' level is sampled in the _OUT_W px beyond it. A sharp edge's pixels reach
# 0.71 px beyond the circle (a pixel's half-diagonal): the band holds them, and the
# surroundings are sampled as near them as that allows (among grains, a level sampled
# farther out is more often a grain's or a gap's that the edge does not mix: with 1.5 px,
# the centre of 10 of 11 held-out draws among grains missed 0.15 px RMS, 1 of them now)
_IN, _OUT, _OUT_W = 2.5, 1.0, 1.5
_PIXEL_REACH = 0.75
# a move smaller than this, no smaller than the one before, ends the iteration (px)
_CYCLE = 0.1


def band_blur(length):
    """How far the edge band must be widened each way for motion blur of ``length`` px.

    A blurred edge's pixels reach half the blur, plus a pixel's half-diagonal, beyond
    the circle; the band reaches ``_OUT`` px beyond it without widening.
    """
    return max(0.5 * length + _PIXEL_REACH - _OUT, 0.0)


def coverage_map(win, valid, cx, cy, radius, *, blur=0.0, min_contrast=10.0, n_bins=48,
                 ring=None, known_radius=True, noise=None):
    """Coverage of each window pixel by a disk centred near (cx, cy) (window coordinates).

    Parameters
    ----------
    win : ndarray, shape (n, n), float32
        Window of the frame.
    valid : ndarray of bool, shape (n, n)
        Pixels inside the frame.
    cx, cy : float
        Current centre estimate, window pixels.
    radius : float
        Disk radius, px.
    blur : float
        Extra half-width of the edge band, px (half the motion-blur length).
    min_contrast : float
        Smallest usable difference between the projectile and its
        surroundings along a direction, grey levels.
    n_bins : int
        Number of directions.
    ring : _Ring, optional
        The pixels near the edge from the previous call.
    known_radius : bool
        Whether ``radius`` is the disk's measured radius (to a few hundredths
        of a pixel), so that directions off the circle are set aside.
    noise : float, optional
        The frame's noise, grey levels (one standard deviation); None takes
        a quarter of ``min_contrast``.

    Returns
    -------
    m : ndarray, shape (n, n), float64
        Coverage, 0 to 1.
    contrast_frac, in_frame_frac : float
        As in :class:`Refined` (the directions set aside as off the circle
        still count as having contrast).
    ring : _Ring
        The pixels near the edge, to pass back while the centre moves little.
    follow : ndarray, shape (2, 2)
        The share of the edge filled with the model disk, per direction: moved
        by d, the map's centroid moves by ``follow @ d``.
    gained : float
        Coverage the directions set aside as off the circle held beyond the
        model disk's, and the measured pixels' beyond their clipping to 0-1
        (where ``known_radius``, only the pixels farther inside the circle than
        the band reaches outside it, counted as covered), px^2: the map's sum
        plus it is the disk's area.
    """
    n = win.shape[0]
    if ring is None or np.hypot(cx - ring.cx0, cy - ring.cy0) > _SLACK:
        ring = _Ring(n, cx, cy, radius, blur, valid)
    vals = win.ravel()[ring.flat]
    ok = ring.valid
    # each pixel's direction and distance from the centre, the projectile's level ip just
    # inside the edge and the surroundings' io just outside it per direction, and the
    # band's coverage as the mix of the two (_edge.edge_levels, compiled). A direction
    # whose edge band holds a pixel beyond either level is no mix of the two (a gap
    # lighter or darker than a mid-grey projectile, between it and a grain): its pixels
    # carry no information here. Beyond means by more than _BEYOND of the contrast plus
    # the noise: the larger of the frame's, ``noise``, and the spread of the projectile's
    # level just inside its edge here, which compression keeps near edges where it
    # smooths the flat backdrop the frame's is measured on (measured once per ring: the
    # centre moves by a fraction of a pixel while it is kept); not the surroundings',
    # whose spread among grains is their texture, not noise; nor the smallest usable
    # contrast, which follows the projectile's own: against a backdrop far from its
    # grey, a grain a tenth of that contrast beyond it passed for a mix
    frame_noise = 0.25 * min_contrast if noise is None else max(noise, _NOISE_FLOOR)
    if _LEVELS[0] is None:
        _load_edge()
    (b, r, inner, outer, band, band_good, mr, raw, ip, io, contrast, cnt_i, good_bin,
     local) = _LEVELS[0](
        vals, ok, ring.x, ring.y, float(cx), float(cy), float(radius), float(blur),
        int(n_bins), float(min_contrast), float(frame_noise),
        -1.0 if ring.noise is None else ring.noise, _TWO_PI, _IN, _OUT, _OUT_W, _BEYOND,
        _K_NOISE)
    ring.noise = local
    r_in = radius - _IN - blur
    r_out = radius + _OUT + blur
    n_contrast = int(band_good.sum())
    n_band = max(int(band.sum()), 1)
    # directions whose edge radius disagrees with the circle of the known radius that most
    # directions agree on carry no information either; every band pixel without a measure
    # holds the model disk at the current centre
    follow, gained = _EDGE[0](
        b, r, band, band_good, mr, vals, inner, ip, io, cnt_i.astype(np.float64), contrast,
        good_bin, float(radius), float(r_in), float(r_out), _K_TOL, _TOL_MIN, *_TRIG[n_bins],
        bool(known_radius), raw, outer, _K_THIRD * local + _Q_THIRD)
    # the map is clipped to 0-1; its area is not the clipped map's: with noise, clipping
    # raises the pixels just outside the edge and lowers those inside it, and the band holds
    # more of the latter (2.5 px inside, 1 px outside): at 8% of the contrast the radius came
    # out 0.045 px (0.3% at 6 px/cm) short. Unclipped, the noise averages out, but
    # compression's ringing beside the edge does not (the scale 0.66% off at contrast 42,
    # JPEG q51).
    # With the radius known, the band's pixels farther inside than it reaches outside are
    # counted as covered, and the rest, symmetric about the circle, clipped: the two
    # clippings' biases cancel, and so do the ringing's (random draws of radius, contrast,
    # noise, compression and blur: 0.014-0.020 px RMS, against 0.028-0.035 either way)
    if known_radius:
        deep = band_good & (r <= radius - _OUT - blur)
        gained += float(np.sum(1.0 - mr[deep]))
    else:
        gained += float(np.sum(raw[band_good]) - np.sum(mr[band_good]))
    m = ring.interior.copy()
    m.ravel()[ring.flat] = mr
    return m, n_contrast / n_band, float((band & ok).sum()) / n_band, ring, follow, gained


def refine_disk(frame, x, y, radius, *, blur=0.0, min_contrast=10.0, n_bins=48,
                max_iterations=8, tol=0.01, known_radius=True, noise=None):
    """Sub-pixel centre and area radius of a disk near (x, y).

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
        The frame, grey levels.
    x, y : float
        Coarse centre, px.
    radius : float
        Expected radius, px.
    blur : float
        Half the motion-blur length, px (widens the edge band).
    min_contrast : float
        Smallest usable edge contrast, grey levels.
    n_bins : int
        Directions around the edge.
    max_iterations : int
    tol : float
        Stop when the centre moves less than this, px.
    known_radius : bool
        Whether ``radius`` is the disk's measured radius (to a few hundredths
        of a pixel: the tracker's, from the free fall), so that directions
        whose edge is off that circle are set aside; False for a first guess.
    noise : float, optional
        The frame's noise, grey levels: a pixel of the edge beyond either
        level by more than three times this is no mix of the two. None
        takes a quarter of ``min_contrast``.

    Returns
    -------
    Refined or None
        None when the window lies outside the frame.

    Notes
    -----
    See the module's notes. The centroid is computed by
    :func:`trackpy.refine.center_of_mass.refine_com_arr` on the coverage map,
    with a mask that holds the whole edge band.
    """
    refine_com_arr = _COM[0] or _load_trackpy()
    h, w = frame.shape
    half = int(np.ceil(radius + blur + 8.0))
    ix, iy = int(round(x)), int(round(y))
    x0, y0 = ix - half, iy - half
    n = 2 * half + 1
    cx0, cy0 = max(x0, 0), max(y0, 0)
    cx1, cy1 = min(x0 + n, w), min(y0 + n, h)
    if cx1 <= cx0 or cy1 <= cy0:
        return None
    if (cx0, cy0, cx1, cy1) == (x0, y0, x0 + n, y0 + n):
        win = frame[y0:y0 + n, x0:x0 + n]
        valid = np.ones((n, n), bool)
    else:
        win = np.zeros((n, n), np.float32)
        valid = np.zeros((n, n), bool)
        win[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0] = frame[cy0:cy1, cx0:cx1]
        valid[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0] = True
    cx, cy = float(x - x0), float(y - y0)
    mask_radius = int(np.ceil(radius + blur + 4.0))
    ring = None
    iterations = 0
    last_move = np.inf
    for it in range(1, max_iterations + 1):
        iterations = it
        m, cfrac, vfrac, ring, follow, gained = coverage_map(
            win, valid, cx, cy, radius, blur=blur, min_contrast=min_contrast, n_bins=n_bins,
            ring=ring, known_radius=known_radius, noise=noise)
        res = refine_com_arr(m, m, mask_radius, np.array([[cy, cx]]), max_iterations=10,
                             engine="numba", characterize=False)
        ny, nx = float(res[0, 0]), float(res[0, 1])
        if not (np.isfinite(nx) and np.isfinite(ny)):
            return None
        # the model fill follows the estimate: moved by d, the map's centroid moves by J d
        # (J = follow), so the iteration contracts by J toward the answer; stepping
        # (I - J)^-1 times as far lands on it (at most 5 times, in a direction nearly all
        # filled)
        lam, vec = np.linalg.eigh(follow)
        step = vec @ ((vec.T @ np.array([nx - cx, ny - cy])) / (1.0 - np.minimum(lam, 0.8)))
        nx, ny = cx + float(step[0]), cy + float(step[1])
        moved = np.hypot(nx - cx, ny - cy)
        cx, cy = nx, ny
        if abs(cx - half) > half - mask_radius - 1 or abs(cy - half) > half - mask_radius - 1:
            break  # drifted to the window's border: stop, the caller judges
        if moved < tol:
            break
        if it >= 3 and moved >= last_move and moved < _CYCLE:
            # no longer contracting: which directions hold the centre changes as it moves
            # by hundredths of a pixel (a disk buried among grains, a tenth of its edge
            # measured, cycles through three points 0.04 px apart until max_iterations);
            # any of them is as good
            break
        last_move = moved
    # the area of the disk as measured (the directions set aside as off the circle count
    # as seen: the known radius is measured by this area, so it must not hold it)
    area_r = float(np.sqrt(max(m.sum() + gained, 0.0) / np.pi))
    return Refined(x=cx + x0, y=cy + y0, radius=area_r, contrast_frac=cfrac,
                   in_frame_frac=vfrac, measured_x=float(max(1.0 - follow[0, 0], 0.0)),
                   measured_y=float(max(1.0 - follow[1, 1], 0.0)), iterations=iterations)


def edge_blur(frame, x, y, radius, vx, vy, *, n_bins=32):
    """Motion blur's length along (vx, vy), px, from the radial profile of a disk's edge.

    For a disk against uniform surroundings (the free fall): along each direction the
    coverage of the edge's pixels, read from the projectile's and the surroundings'
    levels there, less a sharp disk's, summed against the distance from the circle, is
    half the variance of the edge's profile. Motion blur of length :math:`L` along the
    velocity widens the edge in direction :math:`\\theta` by a box of length
    :math:`L |\\cos(\\theta - \\phi)|` (variance :math:`L^2 \\cos^2(\\theta - \\phi) / 12`);
    the pixels, the optics and compression widen it alike all round. The fit of the
    variance to :math:`a + b \\cos^2(\\theta - \\phi)` gives :math:`L^2 = 12 b`, to second
    order in the errors of the centre and the radius.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
    x, y : float
        Centre, px (the middle of the exposure: the refined centre).
    radius : float
        Radius, px (the measured one).
    vx, vy : float
        Velocity, px per frame: the blur is at most its length over a frame.
    n_bins : int
        Directions around the edge.

    Returns
    -------
    float or None
        :math:`L^2`, px^2 (may come out slightly negative for a sharp edge, from noise);
        None where the window leaves the frame, the edge's contrast is too low, or
        the disk is too small for its edge band (as wide as the frame's motion: the
        projectile's level is sampled inside it).
    """
    speed = float(np.hypot(vx, vy))
    half_w = 2.5 + 0.5 * speed
    half = int(np.ceil(radius + half_w + 4.0))
    ix, iy = int(round(x)), int(round(y))
    h, w = frame.shape
    if (ix - half < 0 or iy - half < 0 or ix + half >= w or iy + half >= h
            or radius < half_w + 8.0):
        return None
    win = frame[iy - half:iy + half + 1, ix - half:ix + half + 1].astype(np.float64)
    idx = np.arange(2 * half + 1, dtype=np.float64) - half
    dx = idx[None, :] - (x - ix)
    dy = idx[:, None] - (y - iy)
    r = np.hypot(dx, dy)
    b = np.minimum(((np.arctan2(dy, dx) + np.pi) * (n_bins / _TWO_PI)).astype(np.intp),
                   n_bins - 1)
    cos_t, sin_t = _TRIG[n_bins]
    c2 = ((cos_t * vx + sin_t * vy) / max(speed, 1e-12)) ** 2  # cos^2 to the velocity
    # the band as wide as the frame's motion allows, then as wide as the blur found (a
    # band wider than the edge adds only the noise of its pixels, weighted by their
    # distance from the circle)
    l2 = _edge_variance(win, r, b, radius, half_w, c2, n_bins)
    if l2 is not None and l2 < (2.0 * half_w - 6.0) ** 2:
        l2 = _edge_variance(win, r, b, radius, 3.0 + 0.5 * math.sqrt(max(l2, 0.0)), c2,
                            n_bins)
    return l2


def _edge_variance(win, r, b, radius, half_w, c2, n_bins):
    """The fit of :func:`edge_blur` over a band of half-width ``half_w``: ``12 b``."""
    inner = (r > radius - half_w - 2.5) & (r <= radius - half_w)
    outer = (r >= radius + half_w) & (r < radius + half_w + 2.5)
    band = np.abs(r - radius) < half_w

    def level(sel):
        cnt = np.bincount(b[sel], minlength=n_bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.bincount(b[sel], weights=win[sel], minlength=n_bins) / cnt

    ip, io = level(inner), level(outer)
    contrast = ip - io
    if not np.all(np.isfinite(contrast)) or np.median(np.abs(contrast)) < 10.0:
        return None
    ok = np.abs(contrast) >= 0.5 * np.median(np.abs(contrast))
    bb = b[band]
    m = (win[band] - io[bb]) / contrast[bb]
    sharp = np.clip(radius - r[band] + 0.5, 0.0, 1.0)
    s = np.bincount(bb, weights=(m - sharp) * (r[band] - radius), minlength=n_bins)
    cnt = np.bincount(bb, minlength=n_bins)
    ok &= cnt > 0
    var = 2.0 * s[ok] * (2.0 * half_w) / cnt[ok]
    a = np.vstack([np.ones(int(ok.sum())), c2[ok]]).T
    coef, *_ = np.linalg.lstsq(a, var, rcond=None)
    return 12.0 * float(coef[1])
