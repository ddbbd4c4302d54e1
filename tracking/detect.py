"""Coarse detection: where, to a pixel or two, the projectile is.

Detection goes by what the projectile looks like in this video, not by
whether it is darker or brighter than everything else:

- :func:`find_blob` finds it in the region above the bed (before it reaches
  the grains) as the largest round region that differs from a smooth model
  of the backdrop (a cubic surface fitted with outliers rejected, so that
  vignetting, gradients and flicker leave no trace). It gives a first
  position, a first radius (half the horizontal extent, which motion blur
  does not stretch) and the sign of its contrast, without knowing the scale.
- :class:`Appearance` is the projectile's own image, learned from the
  free-fall frames (markers, highlights and blur included), followed by a
  masked sum of squared differences over the disk's interior only
  (``cv2.matchTemplate``, ``TM_SQDIFF`` with a mask) in a window predicted
  from the previous frames. The interior is the projectile's; what surrounds
  it (backdrop, grains, ejecta, the open crater) changes after impact and
  is not part of the match, and a grey level between the backdrop's and the
  grains' is as good as any other.
- :func:`radius_at` measures the radius of a disk a person points at.
- :func:`match_disk` (normalised cross-correlation with a dark or bright
  disk) is kept for a projectile of known sign.

The sub-pixel centre comes afterwards from :mod:`tracking.refine`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class Blob:
    """A coarse detection.

    Attributes
    ----------
    x, y : float
        Centre estimate, px.
    radius : float
        Radius estimate, px.
    polarity : int
        +1 for a projectile brighter than its surroundings, -1 for darker.
    contrast : float
        Mean difference from the backdrop inside the blob, grey levels.
    """

    x: float
    y: float
    radius: float
    polarity: int
    contrast: float


def backdrop_model(region, *, degree=3, step=None, valid=None):
    """A smooth model of a plain backdrop, outliers (the projectile) rejected.

    Parameters
    ----------
    region : ndarray, shape (H, W), float32
        The part of a frame above the bed.
    degree : int
        Degree of the polynomial surface in x and y.
    step : int, optional
        Sampling step, px (default: about 60 x 80 samples).
    valid : ndarray of bool, shape (H, W), optional
        The pixels that show the backdrop's part of the frame (default: all);
        the rest (the bed below a tilted surface) is left out of the fit.

    Returns
    -------
    model : ndarray, shape (H, W), float32
    noise : float
        Standard deviation of the residual, grey levels.
    """
    h, w = region.shape
    sy = step or max(1, h // 60)
    sx = step or max(1, w // 80)
    ys = np.arange(0, h, sy, dtype=np.float64)
    xs = np.arange(0, w, sx, dtype=np.float64)
    v = region[::sy, ::sx].astype(np.float64).ravel()
    use = np.ones(len(v), bool) if valid is None else valid[::sy, ::sx].ravel()
    u = (xs / max(w - 1, 1)) * 2 - 1
    t = (ys / max(h - 1, 1)) * 2 - 1
    powers = [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]
    uu, tt = np.meshgrid(u, t)
    A = np.column_stack([(uu**i * tt**j).ravel() for i, j in powers])
    # fitted from two starts, all the samples and the middle 60% of their levels, and the
    # fit that leaves more samples within the smaller of the two noises kept: a projectile
    # over a fifth of the region (a disk 114 px across entering a frame 296 rows tall),
    # fitted with the rest by least squares, pulled the model 50 levels towards it and the
    # noise to 20 levels, and the clipping that follows never recovered (agg_footage seed
    # 1007: never found); from the middle alone, a bright disk entering the frame's top
    # was missed in 3 frames (seed 1067)
    fits = [_robust_fit(A, v, use, use, len(powers))]
    if use.any():
        lo, hi = np.percentile(v[use], [20.0, 80.0])
        fits.append(_robust_fit(A, v, use, use & (v >= lo) & (v <= hi), len(powers)))
    tight = max(3.0 * min(f[1] for f in fits), 2.0)
    coef, sigma = max(fits, key=lambda f: np.count_nonzero(use & (np.abs(f[2]) < tight)))[:2]
    uf = (np.arange(w) / max(w - 1, 1)) * 2 - 1
    tf = (np.arange(h) / max(h - 1, 1)) * 2 - 1
    model = np.zeros((h, w), np.float64)
    for c, (i, j) in zip(coef, powers, strict=False):
        model += c * np.outer(tf**j, uf**i)
    return model.astype(np.float32), sigma


def _robust_fit(A, v, valid, keep, n_coef):
    """Least squares of ``v`` on the columns of ``A`` from the samples ``keep``, then four
    times again on the ``valid`` ones within three noises (at least 2 grey levels) of the
    fit: the coefficients, the noise and the residuals."""
    coef = np.zeros(n_coef)
    sigma = 0.0
    res = v.copy()
    for _ in range(4):
        if keep.sum() < n_coef * 3:
            break
        Ak = A[keep]
        # normal equations: the design is small and well conditioned on [-1, 1], and
        # LAPACK's least squares costs fifty times as much here
        coef = np.linalg.solve(Ak.T @ Ak, Ak.T @ v[keep])
        res = v - A @ coef
        sigma = 1.4826 * float(np.median(np.abs(res[keep])))
        keep = valid & (np.abs(res) < max(3.0 * sigma, 2.0))
    return coef, sigma, res


def find_blob(frame, *, bottom_row, min_radius=5.0, polarity=0, max_radius=None):
    """Find a round region that differs from the backdrop, above ``bottom_row``.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
    bottom_row : float or ndarray, shape (W,)
        Only rows above it are searched (the region above the bed), in every
        column or column by column (the line of a tilted surface, less a
        clearance); a region that reaches it is joined to the bed and passed
        over.
    min_radius : float
        Smallest radius accepted, px.
    polarity : {0, -1, 1}
        0: either sign; -1 (+1): only a region darker (brighter) than the
        backdrop.
    max_radius : float, optional
        Largest radius accepted, px.

    Returns
    -------
    Blob or None
        None when no round region is found.
    """
    h, w = frame.shape
    limit = np.broadcast_to(np.asarray(bottom_row, dtype=np.float64), (w,))
    limit = np.clip(np.floor(limit), 0, h).astype(np.intp)  # rows 0 .. limit - 1 searched
    rows = int(limit.max())
    if rows < 2 * min_radius:
        return None
    top = cv2.GaussianBlur(frame[:rows], (0, 0), 1.0)
    above = np.arange(rows)[:, None] < limit[None, :]
    model, noise = backdrop_model(top, valid=None if above.all() else above)
    d = top - model
    thresh = max(6.0 * noise, 8.0)
    if polarity:
        mask = polarity * d > thresh
    else:
        mask = np.abs(d) > thresh
    n, labels, stats, _ = cv2.connectedComponentsWithStats((mask & above).astype(np.uint8),
                                                           connectivity=8)
    if n <= 1:
        return None
    # regions that reach the searched part's lower edge: joined to the bed's edge
    cols = np.flatnonzero(limit > 0)
    joined = set(np.unique(labels[limit[cols] - 1, cols]).tolist())
    order = np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1] + 1
    free = [lab for lab in order[:8] if lab not in joined]
    for lab in order[:4]:
        if stats[lab, cv2.CC_STAT_AREA] < np.pi * min_radius**2:
            return None
        if lab in joined:
            continue  # joined to the bed's edge: grains, not the projectile
        # a disk cut in two by a stripe of the backdrop's grey (a line painted across it to
        # see it turn): its parts lie side by side, and together they are round; a part
        # alone can pass for a smaller disk, and a disk with a speck beside it for a larger
        # one: of the two readings, the rounder (by its area and, whole in view, by its
        # height against its width: a half cut off by a stripe through the centre, 93 px
        # wide and 129 px tall, has nearly the area of a disk 93 px across, held-out seed
        # 28074)
        parts = [lab] + [o for o in free if o != lab and _overlap(stats[lab], stats[o])]
        readings = [parts] if len(parts) > 1 else []
        # and of the parts, those of the largest one's sign: a stripe a few levels lighter
        # than the backdrop across a dark disk is a region of its own between the halves,
        # and with it they are not one disk (held-out seed 30484: a stripe 9 levels from
        # the backdrop against a threshold of 8 through a disk 134 px across, never found
        # whole)
        sign = _sign(stats, labels, d, lab)
        same = [o for o in parts if o == lab or _sign(stats, labels, d, o) == sign]
        if 1 < len(same) < len(parts):
            readings.append(same)
        found = [_round(stats, r, labels, d, w, max_radius) for r in readings]
        found = [f for f in [*found, _round(stats, [lab], labels, d, w, max_radius)] if f]
        if found:
            return min(found, key=lambda f: f[1])[0]
    return None


def _sign(stats, labels, d, lab):
    """Whether component ``lab`` is darker (-1) or lighter (+1) than the backdrop."""
    x0, y0, bw, bh = stats[lab, :4]
    win = labels[y0:y0 + bh, x0:x0 + bw] == lab
    return 1 if float(np.mean(d[y0:y0 + bh, x0:x0 + bw][win])) > 0 else -1


def _overlap(a, b):
    """Whether two components' bounding boxes (x0, y0, w, h) overlap, or come within a
    sixth of the first one's size of each other (a stripe's width, about a sixteenth of
    the disk's diameter, and the blur's)."""
    m = max(2.0, max(a[2], a[3]) / 6.0)
    return (a[0] - m < b[0] + b[2] and b[0] < a[0] + a[2] + m
            and a[1] - m < b[1] + b[3] and b[1] < a[1] + a[3] + m)


def _round(stats, labs, labels, d, w, max_radius):
    """The Blob the components ``labs`` make together and how far they are from a disk, if
    they are one round region; else None.

    How far: ``|log|`` of their area over the disk's, plus, where the region is whole in
    view, ``|log|`` of its height over its width.
    """
    x0 = int(min(stats[i, 0] for i in labs))
    y0 = int(min(stats[i, 1] for i in labs))
    x1 = int(max(stats[i, 0] + stats[i, 2] for i in labs))
    y1 = int(max(stats[i, 1] + stats[i, 3] for i in labs))
    bw, bh = x1 - x0, y1 - y0
    area = float(sum(stats[i, 4] for i in labs))
    if x0 == 0 or x1 == w:
        return None
    r = bw / 2.0
    if max_radius is not None and r > max_radius:
        return None
    if y0 == 0:
        # cut by the top edge: the centre must be inside the frame
        if bh < r:
            return None
        yc = y0 + bh - r
        ratio = area / max(_disk_area_below(r, yc + 0.5), 1.0)
        misfit = abs(math.log(ratio))
    else:
        yc = y0 + bh / 2.0
        ratio = area / (np.pi * r * r)
        misfit = abs(math.log(ratio)) + abs(math.log(bh / bw))
    if not 0.7 < ratio < 1.35:
        return None
    win, dw = labels[y0:y1, x0:x1], d[y0:y1, x0:x1]
    if len(labs) > 1 and len({np.sign(np.mean(dw[win == i])) for i in labs}) > 1:
        return None  # one part darker than the backdrop, another lighter: not one disk
    if _enclosed(labels, labs, x0 + bw / 2.0 - 0.5, yc - 0.5, r):
        return None
    contrast = float(np.mean(dw[np.isin(win, labs)]))
    return Blob(x=x0 + bw / 2.0 - 0.5, y=float(yc - 0.5), radius=float(r),
                polarity=1 if contrast > 0 else -1, contrast=abs(contrast)), misfit


def _enclosed(labels, labs, x, y, r, *, share=0.5):
    """Whether the round region ``labs`` centred at (x, y) lies inside another region:
    over ``share`` of the searched pixels 2-4 px beyond its edge belong to one.

    A projectile in free fall is seen against the backdrop. A round mark on it (a
    painted dot, a highlight) is seen against the projectile: where the projectile's
    edge is cut by the frame's (entering from the top), the mark alone is round, and
    was taken for it (a dot 22 px across on a disk of 127 px, held-out seed 25074:
    followed until it left the frame, then "never reaches the bed").
    """
    h, w = labels.shape
    i0, i1 = max(int(y - r - 5), 0), min(int(y + r + 6), h)
    j0, j1 = max(int(x - r - 5), 0), min(int(x + r + 6), w)
    yy, xx = np.mgrid[i0:i1, j0:j1]
    d = np.hypot(xx - x, yy - y)
    lab = labels[i0:i1, j0:j1][(d >= r + 2.0) & (d <= r + 4.0)]
    if not lab.size:
        return False
    other = (lab != 0) & ~np.isin(lab, labs)
    return bool(other.mean() > share)


def radius_at(frame, x, y, *, r_max):
    """Radius of the disk centred near (x, y): the strongest ring edge of its profile, px.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
    x, y : float
        A point near the disk's centre, px.
    r_max : float
        Largest radius considered, px.

    Returns
    -------
    float
        NaN when the window lies outside the frame.
    """
    h, w = frame.shape
    m = int(math.ceil(r_max)) + 2
    x0, x1 = max(int(x) - m, 0), min(int(x) + m + 1, w)
    y0, y1 = max(int(y) - m, 0), min(int(y) + m + 1, h)
    if x1 - x0 < 5 or y1 - y0 < 5:
        return float("nan")
    win = cv2.GaussianBlur(frame[y0:y1, x0:x1], (0, 0), 1.0)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    r = np.hypot(xx - x, yy - y)
    b = (r * 2).astype(np.intp)
    n = int(2 * r_max) + 2
    inside = b < n
    cnt = np.bincount(b[inside], minlength=n)
    tot = np.bincount(b[inside], weights=win[inside], minlength=n)
    prof = tot / np.maximum(cnt, 1)
    step = np.abs(np.diff(prof))
    step[:6] = 0.0  # the first 3 px: no edge
    k = int(np.argmax(step))
    return (k + 1) / 2.0


class Appearance:
    """The projectile as it looks in this video, and where that look is in a frame.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
        A frame in which the disk is fully in view.
    x, y : float
        Its refined centre, px.
    radius : float
        Its radius, px.
    contrast : float
        Typical difference between the projectile and its surroundings, grey
        levels (the scale of the match quality).
    gain : float
        The frame's illumination relative to the reference (flicker).

    Notes
    -----
    The template is the frame resampled at the disk's centre
    (``cv2.getRectSubPix``), weighted by a mask that holds the interior up to
    1 px inside the edge. :meth:`find` returns the position that minimises the
    masked squared difference in a window, to a fraction of a pixel (a
    parabola through the minimum), and the quality
    ``1 - rms / contrast`` (1: identical). :meth:`learn` blends a newer view
    in, so a slow change (illumination across the frame, blur, a slight
    rotation of a marker) is followed.
    """

    def __init__(self, frame, x, y, radius, *, contrast, gain=1.0):
        self.radius = float(radius)
        self.m = int(math.ceil(radius)) + 1
        n = 2 * self.m + 1
        off = np.arange(-self.m, self.m + 1, dtype=np.float64)
        d = np.hypot(off[None, :], off[:, None])
        self.mask = np.clip(radius - 1.0 - d + 0.5, 0.0, 1.0).astype(np.float32)
        self.weight = float(self.mask.sum())
        self.size = (n, n)
        self.contrast = max(float(contrast), 1.0)
        self.template = self._patch(frame, x, y) / np.float32(gain)

    def _patch(self, frame, x, y):
        return cv2.getRectSubPix(frame, self.size, (float(x), float(y)))

    def fits(self, shape, x, y, search):
        """Whether the search window around (x, y) lies inside a frame of ``shape``."""
        h, w = shape
        r = self.m + search + 1
        return r <= x <= w - 1 - r and r <= y <= h - 1 - r

    def _inside(self, shape, x, y):
        """Which of the template's samples, centred at (x, y), lie in a frame of ``shape``."""
        h, w = shape
        off = np.arange(-self.m, self.m + 1, dtype=np.float64)
        return ((x + off)[None, :] >= 0) & ((x + off)[None, :] <= w - 1) & (
            (y + off)[:, None] >= 0) & ((y + off)[:, None] <= h - 1)

    def learn(self, frame, x, y, *, gain=1.0, rate=0.2):
        """Blend the view of the disk at (x, y) into the template: the part in the frame,
        where the frame's edge cuts the disk (the rest, the frame's edge repeated, is not
        the disk)."""
        new = self._patch(frame, x, y) / np.float32(gain)
        step = np.float32(rate) * (new - self.template)
        if not self.fits(frame.shape, x, y, 0):
            step *= self._inside(frame.shape, x, y)
        self.template += step

    def quality_at(self, frame, x, y, *, gain=1.0):
        """Match quality of the template centred at (x, y), over the part in the frame."""
        patch = self._patch(frame, x, y)
        wgt = self.mask * self._inside(frame.shape, x, y)
        tot = float(wgt.sum())
        if tot < 0.2 * self.weight:
            return float("nan")
        d = patch - self.template * np.float32(gain)
        rms = math.sqrt(float((wgt * d * d).sum()) / tot)
        return 1.0 - rms / (self.contrast * gain)

    def find(self, frame, x, y, search, *, gain=1.0):
        """Best position of the template within ``search`` px of (x, y).

        Returns
        -------
        (x, y, quality) : (float, float, float)
        """
        ix, iy = int(round(x)), int(round(y))
        s = int(math.ceil(search))
        r = self.m + s
        win = frame[iy - r:iy + r + 1, ix - r:ix + r + 1]
        tmpl = self.template * np.float32(gain)
        res = cv2.matchTemplate(win, tmpl, cv2.TM_SQDIFF, mask=self.mask)
        _, _, (px, py), _ = cv2.minMaxLoc(res)
        best = float(res[py, px])
        fx, fy = float(px), float(py)
        if 0 < px < res.shape[1] - 1:
            a, b, c = res[py, px - 1], best, res[py, px + 1]
            den = a - 2 * b + c
            if den > 0:
                fx += 0.5 * (a - c) / den
        if 0 < py < res.shape[0] - 1:
            a, b, c = res[py - 1, px], best, res[py + 1, px]
            den = a - 2 * b + c
            if den > 0:
                fy += 0.5 * (a - c) / den
        rms = math.sqrt(max(best, 0.0) / self.weight)
        return ix - s + fx, iy - s + fy, 1.0 - rms / (self.contrast * gain)


def _disk_area_below(r, c):
    """Area of a disk of radius r whose centre lies c below a line (c may exceed r)."""
    if c >= r:
        return np.pi * r * r
    if c <= -r:
        return 0.0
    # area of the part of the disk on the centre's side of a chord at distance c
    seg = r * r * np.arccos(c / r) - c * np.sqrt(r * r - c * c)
    return np.pi * r * r - seg


def disk_template(radius, polarity, *, ring=None):
    """A disk of ``radius`` (px) with value ``polarity`` inside a zero ring.

    Returns
    -------
    ndarray, shape (2 m + 1, 2 m + 1), float32
        ``m = ceil(radius + ring)``; anti-aliased edge.
    """
    if ring is None:
        ring = max(3.0, 0.3 * radius)
    m = int(np.ceil(radius + ring))
    yy, xx = np.mgrid[-m:m + 1, -m:m + 1]
    cov = np.clip(radius - np.hypot(xx, yy) + 0.5, 0.0, 1.0)
    return (polarity * cov).astype(np.float32)


def _window(frame, x, y, half):
    """Square window of half-size ``half`` around integer (x, y), padded with its mean."""
    h, w = frame.shape
    x0, y0 = x - half, y - half
    x1, y1 = x + half + 1, y + half + 1
    cx0, cy0, cx1, cy1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if cx1 <= cx0 or cy1 <= cy0:
        return None
    sub = frame[cy0:cy1, cx0:cx1]
    if (cx0, cy0, cx1, cy1) == (x0, y0, x1, y1):
        return sub
    out = np.full((y1 - y0, x1 - x0), float(sub.mean()), np.float32)
    out[cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0] = sub
    return out


def match_disk(frame, template, *, x=None, y=None, search=None):
    """Best match of a disk template, over a window or the whole frame.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
    template : ndarray
        From :func:`disk_template`.
    x, y : float, optional
        Centre of the search window, px (the prediction). Both None: whole frame.
    search : float, optional
        Half-size of the search window around (x, y), px.

    Returns
    -------
    (x, y, score) : (float, float, float)
        Best centre (to a pixel, refined by a parabola through the peak) and
        its normalised correlation (-1 to 1); ``score`` is NaN when the window
        lies outside the frame.
    """
    m = template.shape[0] // 2
    if x is None:
        ix = iy = 0
        pad = cv2.copyMakeBorder(frame, m, m, m, m, cv2.BORDER_CONSTANT,
                                 value=float(np.median(frame[::8, ::8])))
        res = cv2.matchTemplate(pad, template, cv2.TM_CCOEFF_NORMED)
        ox, oy = 0, 0
    else:
        ix, iy = int(round(x)), int(round(y))
        s = int(np.ceil(search))
        win = _window(frame, ix, iy, m + s)
        if win is None:
            return np.nan, np.nan, np.nan
        res = cv2.matchTemplate(win, template, cv2.TM_CCOEFF_NORMED)
        ox, oy = ix - s, iy - s
    res = np.nan_to_num(res, nan=-1.0)
    _, score, _, (px, py) = cv2.minMaxLoc(res)
    fx, fy = float(px), float(py)
    if 0 < px < res.shape[1] - 1:
        a, b, c = res[py, px - 1], res[py, px], res[py, px + 1]
        den = a - 2 * b + c
        if den < 0:
            fx += 0.5 * (a - c) / den
    if 0 < py < res.shape[0] - 1:
        a, b, c = res[py - 1, px], res[py, px], res[py + 1, px]
        den = a - 2 * b + c
        if den < 0:
            fy += 0.5 * (a - c) / den
    return fx + ox, fy + oy, float(score)
