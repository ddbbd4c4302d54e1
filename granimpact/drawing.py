"""One exact anti-aliased disk drawing, for every renderer of the toolkit.

Both renderers of synthetic footage, :mod:`tracking.artificial` (drops with a
known path, for the tracker's tests) and :mod:`simulate.footage` (a simulated
run filmed as a camera would), draw their disks here, so that the "truth"
each writes beside its footage is where the disks really are. Neutral: numpy
only, and neither of the two packages.

Notes
-----
A pixel whose centre lies at distance ``d`` from a disk's centre is covered
to the fraction

.. math::

    c = \\operatorname{clip}(r - d + 1/2,\\; 0,\\; 1),

the area of the pixel inside the disk's edge taken as a straight line through
the pixel, whose radius (from its area) is exact to 0.02 px for the radii drawn here
(r >= 3 px): the
disk's centre, its area (:math:`\\pi r^2`, hence its radius) and its top are
where they are meant to be. The pixel centre of (row i, column j) is at
x = j, y = i, as in OpenCV, numpy and trackpy. A disk is composited over
what is already drawn, ``I <- I + (level - I) c``. (OpenCV's anti-aliased
``cv2.circle`` draws its disks about 0.4 px too large.)

Examples
--------
>>> import numpy as np
>>> img = np.zeros((21, 21), np.float32)
>>> draw_disks(img, [(10.0, 10.0)], [5.0], [1.0])
>>> round(float(np.sqrt(img.sum() / np.pi)), 2)  # the radius its area gives
5.02
"""

from __future__ import annotations

import numpy as np

__all__ = ["draw_disk", "draw_disks"]


def draw_disk(img: np.ndarray, x: float, y: float, radius: float, level: float) -> None:
    """Composite one anti-aliased disk into ``img`` (float32, in place).

    Parameters
    ----------
    img : ndarray, shape (H, W), float32
        The image, grey levels; modified in place.
    x, y : float
        Centre, px (column, row; pixel centres at whole numbers).
    radius : float
        Radius, px.
    level : float
        Grey level inside the disk.
    """
    h, w = img.shape
    x0 = max(int(np.floor(x - radius - 1)), 0)
    x1 = min(int(np.ceil(x + radius + 1)) + 1, w)
    y0 = max(int(np.floor(y - radius - 1)), 0)
    y1 = min(int(np.ceil(y + radius + 1)) + 1, h)
    if x1 <= x0 or y1 <= y0:
        return
    dx = np.arange(x0, x1, dtype=np.float64) - x
    dy = np.arange(y0, y1, dtype=np.float64) - y
    d = np.sqrt(dy[:, None] ** 2 + dx[None, :] ** 2)
    cov = np.clip(radius - d + 0.5, 0.0, 1.0).astype(np.float32)
    sub = img[y0:y1, x0:x1]
    sub += (np.float32(level) - sub) * cov


def draw_disks(img: np.ndarray, centres, radii, levels) -> None:
    """Composite disks into ``img`` in order (later ones over earlier ones).

    Parameters
    ----------
    img : ndarray, shape (H, W), float32
        The image, grey levels; modified in place.
    centres : array_like, shape (n, 2)
        Centres ``(x, y)``, px.
    radii : array_like, shape (n,)
        Radii, px.
    levels : array_like, shape (n,)
        Grey level of each disk.

    Notes
    -----
    The coverages of all the disks are computed at once on a common square
    (numpy, no Python loop per pixel), then composited one disk after the
    other; the result is that of :func:`draw_disk` called for each in order.
    """
    centres = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    radii = np.asarray(radii, dtype=np.float64).ravel()
    levels = np.asarray(levels, dtype=np.float32).ravel()
    h, w = img.shape
    vis = ((centres[:, 0] + radii > -1) & (centres[:, 0] - radii < w)
           & (centres[:, 1] + radii > -1) & (centres[:, 1] - radii < h))
    if not vis.any():
        return
    centres, radii, levels = centres[vis], radii[vis], levels[vis]
    half = int(np.ceil(radii.max())) + 1
    size = 2 * half + 1
    ix = np.floor(centres[:, 0]).astype(np.intp)
    iy = np.floor(centres[:, 1]).astype(np.intp)
    off = np.arange(-half, half + 1, dtype=np.float64)
    for lo in range(0, len(radii), 256):  # bounded memory: 256 squares at a time
        sl = slice(lo, lo + 256)
        dx = off[None, None, :] + (ix[sl] - centres[sl, 0])[:, None, None]
        dy = off[None, :, None] + (iy[sl] - centres[sl, 1])[:, None, None]
        cov = np.clip(radii[sl, None, None] - np.sqrt(dx * dx + dy * dy) + 0.5, 0.0, 1.0
                      ).astype(np.float32)
        for j, i in enumerate(range(lo, min(lo + 256, len(radii)))):
            x0, y0 = ix[i] - half, iy[i] - half
            cx0, cy0 = max(x0, 0), max(y0, 0)
            cx1, cy1 = min(x0 + size, w), min(y0 + size, h)
            if cx1 <= cx0 or cy1 <= cy0:
                continue
            c = cov[j, cy0 - y0:cy1 - y0, cx0 - x0:cx1 - x0]
            sub = img[cy0:cy1, cx0:cx1]
            sub += (levels[i] - sub) * c
