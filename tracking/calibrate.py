"""Calibration: the bed surface in the image and the scale in metres per pixel.

The scale comes from the projectile itself: its diameter is known (4.46 cm in
the paper) and its radius in pixels is measured from the area of its coverage
map in the frames where it falls, fully in view, above the bed
(:func:`scale_from_radii`), unless the user gives ``px_per_cm``. The initial
bed surface is found in the first frame (:func:`find_surface`) unless the user
gives ``surface_y_px``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Surface:
    """The initial bed surface as seen in a frame.

    Attributes
    ----------
    ok : bool
        False when no surface could be found (``reason`` says why).
    y_px : float
        Mean height of the top of the bed over the image columns, px from the
        top (y down).
    roughness_px : float
        Standard deviation of the column tops, px.
    n_columns : int
        Columns used.
    background : float
        Grey level of the backdrop above the bed.
    noise : float
        Noise standard deviation of the backdrop, grey levels.
    threshold : float
        Difference from the backdrop that counts as grain, grey levels.
    reason : str
    """

    ok: bool
    y_px: float = float("nan")
    roughness_px: float = float("nan")
    n_columns: int = 0
    background: float = float("nan")
    noise: float = float("nan")
    threshold: float = float("nan")
    reason: str = ""

    def __bool__(self):
        return self.ok


def find_surface(frame, *, exclude_x=None, top_rows=None):
    """Find the bed's initial surface in a frame (backdrop above, grains below).

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
        A frame from before the impact.
    exclude_x : (float, float), optional
        Columns ``x0 <= x <= x1`` to leave out (where the projectile is).
    top_rows : int, optional
        Rows at the top of the frame that show only the backdrop (default: the
        top 8%).

    Returns
    -------
    Surface

    Notes
    -----
    The backdrop level ``B`` is the median of the top rows, the noise their
    scaled median absolute deviation. Below the surface, pixels differ from
    ``B`` by the grains' contrast; the threshold is half the 30th percentile of
    ``|I - B|`` over the bottom fifth of the frame (so that the fainter of two
    grain tones still counts), and at least five noise deviations. In each
    column, the top of the bed is the first row where the smoothed
    ``|I - B|`` exceeds the threshold, interpolated linearly between rows; the
    surface is the mean of the column tops after rejecting outliers (the
    projectile, ejecta) beyond four median absolute deviations.
    """
    import cv2

    h, w = frame.shape
    if top_rows is None:
        top_rows = max(3, int(0.08 * h))
    sm = cv2.GaussianBlur(frame, (0, 0), 1.0)
    background = float(np.median(sm[:top_rows]))
    noise = 1.4826 * float(np.median(np.abs(frame[:top_rows] - background)))
    d = np.abs(sm - background)
    bottom = d[int(0.8 * h):]
    p30 = float(np.percentile(bottom, 30))
    thresh = max(0.5 * p30, 5.0 * noise / 2.0 + 1e-6, 4.0)
    if np.percentile(bottom, 60) < 2 * thresh or p30 <= 2 * max(noise, 1.0):
        return Surface(
            ok=False, background=background, noise=noise, threshold=thresh,
            reason="the bottom of the frame does not look like a bed of grains (no contrast "
                   "with the backdrop at the top); pass --surface-y-px",
        )
    if thresh < 8.0 * noise:
        # noisy footage: decide on a lightly smoothed image (the edge is still located
        # on it, with a small upward bias in the dips between grains)
        d = np.abs(cv2.GaussianBlur(frame, (0, 0), 0.7) - background)
    else:
        d = np.abs(frame - background)
    above = d > thresh
    above[:top_rows] = False
    any_col = above.any(axis=0)
    first = np.argmax(above, axis=0)
    cols = np.flatnonzero(any_col & (first > 0) & (first < h - 3))
    if exclude_x is not None:
        x0, x1 = exclude_x
        cols = cols[(cols < x0) | (cols > x1)]
    if len(cols) < 0.3 * w:
        return Surface(ok=False, background=background, noise=noise, threshold=thresh,
                       reason="too few image columns show the bed's top; pass --surface-y-px")
    fr = first[cols]
    # the edge is where the column's profile is half-way between the backdrop and the
    # grain it meets (whatever that grain's tone), interpolated between rows
    level = np.maximum(d[fr, cols], np.maximum(d[fr + 1, cols], d[fr + 2, cols]))
    half = 0.5 * level
    row = fr.copy()
    # step up while the pixel above is still beyond the half level
    for _ in range(3):
        up = (row > top_rows) & (d[row - 1, cols] > half)
        row = np.where(up, row - 1, row)
    d1 = d[row, cols]
    d0 = d[row - 1, cols]
    frac = np.clip((half - d0) / np.maximum(d1 - d0, 1e-6), 0.0, 1.0)
    tops = row - 1 + frac
    # the projectile or an ejected grain sits above the bed: drop columns far above the
    # median (the dips between grains are part of the surface and stay)
    med = float(np.median(tops))
    mad = 1.4826 * float(np.median(np.abs(tops - med)))
    keep = tops >= med - max(6 * mad, 3.0)
    tops = tops[keep]
    return Surface(ok=True, y_px=float(tops.mean()), roughness_px=float(tops.std()),
                   n_columns=int(len(tops)), background=background, noise=noise,
                   threshold=thresh)


@dataclass(frozen=True)
class Scale:
    """Metres per pixel.

    Attributes
    ----------
    m_per_px : float
    m_per_px_err : float
        Standard error, m/px.
    diameter_px : float
        Projectile diameter measured in the image, px (NaN if not measured).
    diameter_px_err : float
    n_frames : int
        Frames the diameter was measured in.
    source : {"diameter", "px_per_cm"}
    """

    m_per_px: float
    m_per_px_err: float
    diameter_px: float
    diameter_px_err: float
    n_frames: int
    source: str


def scale_from_radii(radii_px, *, diameter_m, px_per_cm=None):
    """Scale from per-frame projectile radii, or from a given ``px_per_cm``.

    Parameters
    ----------
    radii_px : array_like
        Area radii of the projectile in clean frames, px.
    diameter_m : float
        The projectile's true diameter, m.
    px_per_cm : float, optional
        Given scale; when set, the radii only check it.

    Returns
    -------
    Scale

    Notes
    -----
    ``m_per_px = diameter_m / (2 median(radii))``; its standard error is
    ``1.2533 std / sqrt(n)`` of the median, relative.
    """
    r = np.asarray(radii_px, dtype=float)
    r = r[np.isfinite(r)]
    if len(r):
        d = 2.0 * float(np.median(r))
        d_err = 2.0 * 1.2533 * float(np.std(r)) / np.sqrt(len(r)) if len(r) > 1 else 0.5
    else:
        d, d_err = float("nan"), float("nan")
    if px_per_cm is not None:
        return Scale(m_per_px=0.01 / px_per_cm, m_per_px_err=0.0, diameter_px=d,
                     diameter_px_err=d_err, n_frames=len(r), source="px_per_cm")
    return Scale(m_per_px=diameter_m / d, m_per_px_err=diameter_m / d * d_err / d,
                 diameter_px=d, diameter_px_err=d_err, n_frames=len(r), source="diameter")
