"""Coarse detection: where, to a pixel or two, the projectile is.

Two detectors, both cheap:

- :func:`find_blob` looks for the projectile in the plain region above the
  bed (before it has reached the grains) by background subtraction: the
  largest round connected region that differs from the backdrop. It gives a
  first position, a first radius (half the horizontal extent, which motion
  blur does not stretch) and the polarity (dark or bright projectile) without
  knowing the scale.
- :func:`match_disk` is normalised cross-correlation (``cv2.matchTemplate``,
  ``TM_CCOEFF_NORMED``) with a disk of the expected radius inside a dark or
  bright ring, over a search window predicted from the previous frames (or the
  whole frame, to find the projectile again).

The sub-pixel centre comes afterwards from :mod:`tracking.refine`.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def find_blob(frame, *, background, bottom_row, min_radius=5.0, noise=None):
    """Find a round region that differs from a plain backdrop, above ``bottom_row``.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
    background : float
        Backdrop grey level (above the bed).
    bottom_row : int
        Only rows ``0 .. bottom_row - 1`` are searched (the region above the bed).
    min_radius : float
        Smallest radius accepted, px.
    noise : float, optional
        Noise standard deviation of the backdrop, grey levels (estimated if None).

    Returns
    -------
    Blob or None
        None when no round region is found.
    """
    import cv2

    bottom_row = int(min(bottom_row, frame.shape[0]))
    if bottom_row < 2 * min_radius:
        return None
    top = cv2.GaussianBlur(frame[:bottom_row], (0, 0), 1.0)
    d = top - np.float32(background)
    if noise is None:
        sample = d[::4, ::4]
        noise = 1.4826 * float(np.median(np.abs(sample - np.median(sample))))
    thresh = max(6.0 * noise, 12.0)
    mask = (np.abs(d) > thresh).astype(np.uint8)
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return None
    order = np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1] + 1
    h, w = frame.shape
    for lab in order[:3]:
        x0, y0, bw, bh, area = stats[lab, :5]
        if area < np.pi * min_radius**2:
            return None
        if y0 + bh >= bottom_row:
            continue  # joined to the bed's edge: grains, not the projectile
        touches_top = y0 == 0
        touches_side = x0 == 0 or x0 + bw == w
        if touches_side:
            continue
        r = bw / 2.0
        if touches_top:
            # centre must be inside the frame: the visible height exceeds the radius
            if bh < r:
                continue
            yc = y0 + bh - r
            full = np.pi * r * r
            # visible part of a disk whose centre is yc below the top edge
            seg = _disk_area_below(r, yc + 0.5)
            ratio = area / max(seg, 1.0)
        else:
            yc = y0 + bh / 2.0
            full = np.pi * r * r
            ratio = area / full
        if not 0.7 < ratio < 1.35:
            continue
        sel = labels[y0:y0 + bh, x0:x0 + bw] == lab
        contrast = float(np.mean(d[y0:y0 + bh, x0:x0 + bw][sel]))
        return Blob(x=x0 + bw / 2.0 - 0.5, y=float(yc - 0.5 if not touches_top else yc - 0.5),
                    radius=float(r), polarity=1 if contrast > 0 else -1,
                    contrast=abs(contrast))
    return None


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
    import cv2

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
