"""Calibration: the bed surface in the image and the scale in metres per pixel.

The scale comes from the projectile itself: its diameter is known (4.46 cm in
the paper) and its radius in pixels is measured from the area of its coverage
map in the frames where it falls, fully in view, above the bed
(:func:`scale_from_radii`), unless the user gives ``px_per_cm``. The initial
bed surface is found in the first frame by its texture (:func:`find_surface`),
with its tilt and how sure the finder is, unless the user gives
``surface_y_px``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from granimpact.kinematics import autocorrelation_time


@dataclass(frozen=True)
class Surface:
    """The initial bed surface as seen in a frame.

    Attributes
    ----------
    ok : bool
        False when no surface could be found (``reason`` says why).
    y_px : float
        Mean height of the top of the bed over the image columns used, px from
        the top (y down).
    roughness_px : float
        Standard deviation of the column tops about the fitted line, px.
    n_columns : int
        Columns used.
    tilt_deg : float
        Angle of the fitted surface line, degrees (positive: the line goes down
        to the right, as it does in a camera turned clockwise).
    x_mean_px : float
        Mean column of the tops used, px (with ``y_px``, a point of the line).
    confidence : float
        Share of the image's columns whose top was found and kept (0 to 1).
    texture_ratio : float
        Texture (edge strength) of the bed over that of the backdrop.
    background : float
        Median grey level of the backdrop just above the bed.
    noise : float
        Noise standard deviation of the backdrop, grey levels.
    threshold : float
        Difference from the local backdrop that counts as grain, grey levels.
    near_threshold : float
        Share of the columns whose first grain differs from the backdrop by
        under 1.5 times the threshold (a grain kind near it: see
        :func:`find_surface`).
    threshold_spread_px : float
        Where the surface was found again with half the threshold because a
        grain kind lies near it (:func:`find_surface`): how far the two
        searches' rows lie apart, px (0 otherwise). Neither is known to be the
        bed's: compression's ripples above the grains cross the lower threshold.
    top_clipped : float
        Share of the columns whose first grain lies at the search's first
        row (the search moved up where it was more than 5%).
    correlation_columns : float
        Columns over which neighbouring tops are alike (the integrated
        autocorrelation time of their residuals about the line, at least 1):
        about a grain's width. The mean row's statistical error is
        ``roughness_px / sqrt(n_columns / correlation_columns)``.
    reason : str
    tops_x, tops_y : ndarray or None
        The columns whose top was kept and each one's row, px (None for a
        surface given as a row): the grains a disk comes down on
        (:meth:`guard_at`).
    """

    ok: bool
    y_px: float = float("nan")
    roughness_px: float = float("nan")
    n_columns: int = 0
    tilt_deg: float = 0.0
    x_mean_px: float = float("nan")
    confidence: float = 0.0
    texture_ratio: float = float("nan")
    background: float = float("nan")
    noise: float = float("nan")
    threshold: float = float("nan")
    near_threshold: float = 0.0
    threshold_spread_px: float = 0.0
    top_clipped: float = 0.0
    correlation_columns: float = 1.0
    reason: str = ""
    tops_x: np.ndarray | None = field(default=None, compare=False, repr=False)
    tops_y: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __bool__(self):
        return self.ok

    @property
    def guard_px(self) -> float:
        """How far above the surface line a disk's bottom must be to count as clear of the
        bed (in free fall) anywhere along it: twice the roughness, at least
        :data:`_GUARD_MIN_PX`."""
        return max(_GUARD_MIN_PX, 2 * self.roughness_px)

    def guard_at(self, x, radius) -> float:
        """How far above the surface line at column ``x`` the bottom of a disk of
        ``radius`` px must be to be clear of the grains beneath it, px.

        The disk's lower arc meets the bed first where a column's top comes
        nearest to it: its bottom is clear of the grains under it while it lies
        above ``top(c) + R - sqrt(R**2 - (c - x)**2)`` for every column ``c``
        within ``R`` of ``x``, by a margin of :data:`_GUARD_MARGIN_PX` (the tops'
        own half-pixel error, the disk edge's blur), and at least
        :data:`_GUARD_MIN_PX` above the line.

        At most :attr:`guard_px`, twice the roughness, the clearance taken
        everywhere before: on a coarse bed that is a grain's height, which the
        grains under a given column often do not reach (a disk 132 px across
        falling 0.77 px a frame onto a bed 9.1 px rough: 8 frames of free fall
        clear by twice the roughness, g 66 +- 12 m/s^2; 14 clear of the grains
        under it by 10.7 px, g 9.0 +- 2.4), while a higher clearance, from the
        highest of the hundred-odd tops under a disk, would rest on the one top
        a noisy or compressed frame is likeliest to have found wrong. Where
        under :data:`_GUARD_COVER` of the disk's columns have a top,
        :attr:`guard_px`.
        """
        g = self.guard_px
        if self.tops_x is None or not np.isfinite(x) or not radius > 0:
            return g
        dx = self.tops_x - x
        under = np.abs(dx) < radius
        if np.count_nonzero(under) < _GUARD_COVER * 2 * radius:
            return g
        arc = radius - np.sqrt(radius**2 - dx[under] ** 2)
        highest = float(np.min(self.tops_y[under] + arc))
        return float(min(g, max(_GUARD_MIN_PX, self.row_at(x) - highest + _GUARD_MARGIN_PX)))

    def row_at(self, x):
        """Row of the fitted surface line at column ``x``, px."""
        return self.y_px + math.tan(math.radians(self.tilt_deg)) * (x - self.x_mean_px)

    def describe(self) -> str:
        """One phrase: what was found."""
        if not self.ok:
            return f"no surface ({self.reason})"
        return (f"surface at row {self.y_px:.1f} px, tilt {self.tilt_deg:+.2f} deg, roughness "
                f"{self.roughness_px:.1f} px, {100 * self.confidence:.0f}% of the columns")


_GUARD_MARGIN_PX = 2.0
"""Clearance kept above the highest grain under a disk for it to count as in free fall
(:meth:`Surface.guard_at`), px."""

_GUARD_MIN_PX = 2.0
"""Least clearance above the surface line for a disk to count as in free fall, px."""

_GUARD_COVER = 0.7
"""Share of a disk's columns whose top must be known for its clearance to be taken from
the grains under it (:meth:`Surface.guard_at`)."""

_SHEAR_PX = 3.0
"""A surface found tilted by more than this across half the frame is found again on the frame
sheared level (see :func:`find_surface`), px."""

_REL_THRESH = 0.1
"""Share of the bed's strong contrasts (the 90th percentile of the difference from the
backdrop below the bed's first rows) that a pixel's difference must exceed to count as
grain; at 5%, noise and compression cross it above the bed."""

_TOP_CLIPPED = 0.05
"""Largest share of the columns whose first grain lies at the search's first row before the
search is moved up (:func:`_find_surface`)."""

_CLIP_KEEP = 0.5
"""The search moved up is kept where it leaves at most this share of the columns whose first
grain lay at its first row (:func:`_find_surface`)."""

_HIDDEN_PX = 3.0
"""Rise of the surface found with half the threshold beyond which the first search missed a
whole layer of a faint grain kind (:func:`find_surface`), px."""

_NEAR_SHARE = 0.06
"""Share of the columns whose first grain lies within 1.5 times the threshold from which the
surface is found again with half the threshold (:func:`find_surface`)."""


def find_surface(frame, *, exclude_x=None, below_y=None, top_rows=None, move_up=True):
    """Find the bed's initial surface in a frame (backdrop above, grains below).

    Where the surface found is tilted (a camera turned by a degree or more), it is
    found again on the frame sheared so that the line is level: each column moved
    up or down by the line's height there (linear interpolation), then the line's
    slope added back. On a tilted frame the search for the columns' tops, which
    starts 25 rows above the bed's mean row, misses the high side's highest
    grains: the columns kept there are the lower ones, and the mean row lies
    deeper than the bed's (0.55 px of surface on the draw where this was found,
    1280 px wide, turned 2 degrees, 261 columns missed on the high side). Where
    the second search fails, the first is returned.

    A grain kind whose difference from the backdrop lies near the threshold that
    counts as grain (a tenth of the bed's strong contrasts, :func:`_find_surface`)
    is seen in some columns and not in others (vignetting, noise), whose tops are
    then the other kind's beneath: the surface found lies deep and ragged. Where
    at least :data:`_NEAR_SHARE` of the columns' first grains differ from the
    backdrop by under 1.5 times the threshold, such a kind is there, and the
    surface is found again with half the threshold (held-out seed 8163: a kind
    15.5 grey levels from the backdrop against a threshold of 15.0, the surface
    35 px deep, 0.01 px with half the threshold; suite seed 1411, 1.3 px deep and
    0.28 px). The share measured: 10-61% of the columns on 7 draws where half the
    threshold finds the surface better, at most 3% on 9 noisy, compressed draws
    where it finds their noise or the compression's ripples above the grains.
    Where the kind is under the threshold everywhere, the bed's top layer is not
    seen at all and the surface found is the layer beneath, smooth and a grain
    deep, or that layer's few grains bright enough among it (18-21 px deep on
    four of twelve test beds, at 23.8 px/cm): where half the threshold finds the
    surface higher by more than :data:`_HIDDEN_PX`, no rougher, that one is kept
    (on compressed frames it is at most 1.6 px higher, its ripples counted in
    some columns). Where the share alone decides, the lower threshold may
    instead have found compression's ripples above the grains (held-out seed
    19052, JPEG at quality 59: 1.14 px high, where the whole threshold's row was
    0.01 px deep), and which is right cannot be told from the frame: the two
    rows' distance is returned as ``threshold_spread_px``, which the tracking
    adds to the row's stated error.

    A bed of coarse grains (a third of the projectile across) scraped level
    leaves its highest grains standing above the row where the search for the
    columns' tops begins, 25 rows above the coarse row; their columns were
    dropped and the surface found 1.7-6.2 px deep (footage drawn by
    matplotlib's Agg, ``benchmarks/agg_footage.py``). Where more than
    :data:`_TOP_CLIPPED` of the columns' first grain lies at that row on a
    level frame (or on the level frame of a tilted one, whose high side's
    grains stand above the search too), the search is moved up for those
    columns (``move_up``, :func:`_find_surface`). The tracker asks for that only
    with the projectile's columns set aside, or with none in view: hanging
    just above such a bed, its bottom would be taken for the bed's top.
    """
    kw = dict(exclude_x=exclude_x, below_y=below_y, top_rows=top_rows)
    rels = (_REL_THRESH, 0.5 * _REL_THRESH)
    s, rel, near = _either(_find_surface(frame, **kw, move_up=False, rel_thresh=rels))
    if not s.ok:
        return s
    h, w = frame.shape
    slope = math.tan(math.radians(s.tilt_deg))
    if abs(slope) * 0.5 * w <= _SHEAR_PX and move_up and s.top_clipped > _TOP_CLIPPED:
        # level: where a coarse bed's highest grains stand above the search, again with the
        # search moved up (on a tilted frame, the high side's grains stand above it too,
        # which the level frame below sets right: moved up there instead, the search found
        # the surface 2.9 px high on held-out seed 29209). Its tilt may then call for the
        # level frame (agg_footage seed 15, turned 1.3 degrees: -0.19 degree found, -0.62
        # moved up, the row 3.2 and 0.7 px deep, on the level frame 0.06 px)
        up, rel_up, near_up = _either(_find_surface(frame, **kw, move_up=True,
                                                    rel_thresh=rels))
        if up.ok:
            s, rel, near = up, rel_up, near_up
            slope = math.tan(math.radians(s.tilt_deg))
    if abs(slope) * 0.5 * w <= _SHEAR_PX:
        return s
    xs = np.arange(w, dtype=np.float32)
    shift = (slope * (xs - s.x_mean_px)).astype(np.float32)
    map_x = np.broadcast_to(xs, (h, w)).astype(np.float32)
    map_y = (np.arange(h, dtype=np.float32)[:, None] + shift[None, :]).astype(np.float32)
    level = cv2.remap(np.ascontiguousarray(frame, dtype=np.float32), map_x, map_y,
                      cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if below_y is not None and exclude_x is not None:
        below_y = below_y - slope * (0.5 * (exclude_x[0] + exclude_x[1]) - s.x_mean_px)
    both = _find_surface(level, exclude_x=exclude_x, below_y=below_y, top_rows=top_rows,
                         move_up=move_up, rel_thresh=rels)
    s2 = both[0] if rel == _REL_THRESH else both[1]
    if not s2.ok:
        return s
    # the two thresholds' distance on the level frame (on the tilted one both miss the high
    # side's grains, by different amounts)
    spread = abs(both[0].y_px - both[1].y_px) if near and both[0].ok else 0.0
    # back to the frame's rows: a top at row r of the sheared frame, column x, lies at
    # r + slope (x - x_mean) in the frame
    slope2 = math.tan(math.radians(s2.tilt_deg)) + slope
    return replace(s2, y_px=s2.y_px + slope * (s2.x_mean_px - s.x_mean_px),
                   tilt_deg=math.degrees(math.atan(slope2)), threshold_spread_px=spread,
                   tops_y=s2.tops_y + slope * (s2.tops_x - s.x_mean_px))


def _either(pair):
    """Of the searches at the whole and at half the threshold (:func:`find_surface`), the
    one kept, its threshold, and whether a kind near the threshold decided it."""
    s, low = pair
    if not s.ok:
        return s, _REL_THRESH, False
    hidden = low.ok and s.y_px - low.y_px > _HIDDEN_PX and low.roughness_px <= s.roughness_px
    near = low.ok and s.near_threshold >= _NEAR_SHARE and not hidden
    if near or hidden:
        # a kind near the threshold, seen in some columns only, or a whole layer missed;
        # where only the former, the half threshold may instead have found compression's
        # ripples above the grains (held-out seed 19052, JPEG at quality 59: 1.14 px high,
        # the whole threshold's 0.01 px deep), and the two rows' distance is stated
        spread = abs(s.y_px - low.y_px) if near else 0.0
        return replace(low, threshold_spread_px=spread), 0.5 * _REL_THRESH, near
    return s, _REL_THRESH, near


def _find_surface(frame, *, exclude_x=None, below_y=None, top_rows=None, move_up=True,
                  rel_thresh=(_REL_THRESH,)):
    """One search for the surface (:func:`find_surface`), with the coarse row level, for
    each of the thresholds ``rel_thresh`` (the texture, the coarse row and the backdrop
    found once for them all).

    Brightness does not enter: the bed is told from the backdrop by its
    texture (the grains' edges), and each column's top by its difference from
    the backdrop just above it, so vignetting, a gradient across the frame or
    flicker move nothing.

    Parameters
    ----------
    frame : ndarray, shape (H, W), float32
        A frame from before the impact.
    exclude_x : (float, float), optional
        Columns ``x0 <= x <= x1`` to leave out (where the projectile is).
    below_y : float, optional
        With ``exclude_x``: the rows below this one still show the bed in those
        columns (the projectile is above it), and their tops are found there, on
        a backdrop level carried over from the columns on either side.
    top_rows : int, optional
        Rows at the top of the frame that show only the backdrop (default: the
        top 5%, at least 3).
    move_up : bool
        Whether the band and the search are moved up (20 rows at a time, at
        most three times) where more than 5% of the columns' first grain lies
        at the search's first row (:data:`_TOP_CLIPPED`), while each move
        lessens those columns, and kept where in the end it has at least halved
        them; only those columns are searched higher.
    rel_thresh : tuple of float
        Shares of the bed's strong contrasts a pixel's difference must exceed
        to count as grain (:data:`_REL_THRESH`), one search each.

    Returns
    -------
    list of Surface
        One per threshold; false with the reason when the frame shows no bed.

    Notes
    -----
    1. Texture: the 70th percentile over columns of the gradient magnitude
       (Sobel, after a Gaussian of 1 px) in each row. The backdrop's level is
       its median over the top rows, the bed's the 90th percentile over all
       rows; a bed must stand out by a factor of 3. The coarse surface row is
       the first below which the texture stays above half-way between the
       two, or, where the band above it (step 2) is textured beyond 15% of the
       way (a top layer of grains of nearly the backdrop's grey), the first
       below which it stays above that.
    2. Each column's backdrop level is the median of the 20 rows ending 6 px
       above the coarse row (then a running median over 15 columns, which
       removes a projectile or an ejected grain), carried down the column along
       the backdrop's own change over those rows (the difference of their
       lower and upper halves' medians, a running median over 31 columns):
       vignetting or a gradient moves the backdrop by a few grey levels
       between that band and the bed, as much as the threshold below on a
       compressed frame, which then finds a column's top in the backdrop
       above it. In columns where three of the band's rows are edges of the
       bed's texture (grains reach into it) both come from the columns on
       either side, as in the projectile's (``exclude_x``). A pixel belongs
       to the bed when it differs from its column's backdrop by more than six
       noise deviations of the smoothed backdrop (and at least 4 grey levels,
       and ``rel_thresh`` of the bed's strong contrasts, the 90th percentile
       of the difference below the coarse row: at 5%, noise and compression
       cross the threshold above the bed; a grain kind near the threshold is
       :func:`find_surface`'s to handle), in this row and the next (JPEG rings above the grains'
       tops by about the threshold, a ripple a row high).
    3. In each column the top is where the profile crosses half-way between
       the backdrop and the first grain it meets (whatever that grain's tone),
       interpolated between rows (:func:`_column_tops`: the first grain's own
       level, not a stronger one beneath it; a dip between two grains that
       nearly touch passed over; with noise, the frame smoothed along the
       columns only, so that no gap between grains is filled). Tops far above
       the median (the projectile, ejecta) are dropped; a straight line fitted
       to the rest gives the tilt, their mean the surface row.
    """
    prep = _backdrop(frame, exclude_x=exclude_x, top_rows=top_rows)
    if isinstance(prep, Surface):
        return [prep] * len(rel_thresh)
    out, clipped = zip(*(_tops_at(frame, prep, rel, below_y=below_y) for rel in rel_thresh))
    # a bed whose highest tops stand above the search's first row (coarse grains, a ragged
    # top: those columns' first grain lies at that row, and they were dropped, 10-36% of
    # the columns, the surface found 1.7-16 px deep on footage drawn by matplotlib's Agg):
    # the backdrop's band and the search moved up 20 rows at a time while that lessens
    # the columns found at the first row, kept where in the end it has at least halved
    # them (to a few, on those beds: a camera turned 2.5 degrees over 950 columns took
    # three moves, seed 1195, 0.24 to 0.20 of the columns at the first, then 0.02; on
    # noisy or compressed frames where 6-9% are, the noise's, moving up does not, and
    # found ripples higher up).
    # Only the columns found at the first row are searched higher: in the others what
    # lies above that row does not reach down to it and is not the bed (a projectile
    # hanging just above the bed, whose bottom the moved search would take for its top)
    if not (move_up and out[0].ok and out[0].top_clipped > _TOP_CLIPPED):
        return list(out)
    first = out
    ceiling = np.full(frame.shape[1], _search_start(prep))
    for _ in range(3):
        up = _backdrop(frame, exclude_x=exclude_x, top_rows=top_rows,
                       y_c_max=prep["y_c"] - 20)
        if isinstance(up, Surface):
            break
        ceil_up = np.where(clipped[0], _search_start(up), ceiling)
        moved, clipped_up = zip(*(_tops_at(frame, up, rel, below_y=below_y, ceiling=ceil_up)
                                  for rel in rel_thresh))
        if not moved[0].ok or moved[0].top_clipped >= out[0].top_clipped:
            break
        prep, out, clipped, ceiling = up, moved, clipped_up, ceil_up
        if out[0].top_clipped <= _TOP_CLIPPED:
            break
    return list(out if out[0].top_clipped <= _CLIP_KEEP * first[0].top_clipped else first)


def _backdrop(frame, *, exclude_x=None, top_rows=None, y_c_max=None):
    """What :func:`_find_surface` finds whatever the threshold (steps 1 and 2 of its
    notes): a dict of what the search for the tops needs, or a false :class:`Surface`
    saying why there is none."""
    h, w = frame.shape
    if top_rows is None:
        top_rows = max(3, int(0.05 * h))
    cols = np.arange(w)
    keep_cols = np.ones(w, bool)
    if exclude_x is not None:
        keep_cols &= (cols < exclude_x[0]) | (cols > exclude_x[1])
    sm = cv2.GaussianBlur(frame, (0, 0), 1.0)
    gmag = np.abs(cv2.Sobel(sm, cv2.CV_32F, 1, 0, ksize=3)) + np.abs(
        cv2.Sobel(sm, cv2.CV_32F, 0, 1, ksize=3))
    sub = gmag[:, keep_cols][:, ::2]

    def fail(reason, **kw):
        return Surface(ok=False, reason=reason, **kw)

    if sub.shape[1] < 0.3 * w / 2:
        return fail("too few image columns left to find the bed's top; pass --surface-y-px")
    texture = np.percentile(sub, 70, axis=1)
    texture = np.convolve(texture, np.ones(5) / 5, mode="same")
    t_back = float(np.median(texture[:top_rows]))
    t_bed = float(np.percentile(texture[top_rows:], 90))
    ratio = t_bed / max(t_back, 1e-3)
    if ratio < 3.0:
        return fail("the frame shows no bed of grains: no part of it has much more texture "
                    f"than the top rows (ratio {ratio:.1f}); pass --surface-y-px",
                    texture_ratio=ratio)
    level = t_back + 0.5 * (t_bed - t_back)
    above = texture > level
    run = above[top_rows:-2] & above[top_rows + 1:-1] & above[top_rows + 2:]
    if not run.any():
        return fail("no row where the bed's texture begins; pass --surface-y-px",
                    texture_ratio=ratio)
    y_c = int(np.argmax(run)) + top_rows
    if y_c_max is not None:
        y_c = min(y_c, int(y_c_max))
    # the backdrop's band (below) must lie above the bed: where the top layer is a grain
    # kind of nearly the backdrop's grey, the half-way texture is reached only a grain or
    # two deep (held-out seed 29209, turned 2.7 degrees, a kind 15 levels from the
    # backdrop: 26 rows deep, the band inside the bed, its noise 6.6 levels for 0.001, the
    # threshold 39 levels, the surface 21 px deep and ragged; development seed 20490,
    # level: 19 px deep). Where the band's texture reaches 15% of the way, the row is
    # where that begins (at a quarter, 5 of 18 such beds turned 1.5-2.7 degrees stayed
    # 1.4-23 px deep; at 15% all 18 within 0.3 px, and over 1000 development beds none
    # moved by more than 0.05 px for the worse)
    low = t_back + 0.15 * (t_bed - t_back)
    if np.any(texture[max(0, y_c - 26):max(0, y_c - 6)] > low):
        run_low = (texture[top_rows:-2] > low) & (texture[top_rows + 1:-1] > low) & (
            texture[top_rows + 2:] > low)
        y_c = min(y_c, int(np.argmax(run_low)) + top_rows)
    b1 = y_c - 6
    b0 = max(0, b1 - 20)
    if b1 - b0 < 3:
        return fail(f"the bed's texture begins at row {y_c}, too near the top to see the "
                    "backdrop above it; pass --surface-y-px", texture_ratio=ratio)
    # columns where grains reach into the band (a coarse bed's highest grains, on a turned
    # camera a whole side's): its median there is partly theirs and its change down the
    # column (below) theirs too, carried on by tens of levels (agg_footage seed 137: the
    # backdrop's model 245-259 at the bed where it is 198, the top layer's light grains of
    # 226 missed, the surface 12 px deep, its roughness 23 px): those columns' backdrop is
    # the band's beside them, like the projectile's. A column counts as reached where three
    # of its band's rows are edges of the bed's texture (noise: under 1% of a row's pixels)
    edges = np.count_nonzero(gmag[b0:b1] > level, axis=0)
    clean = keep_cols & (edges < 3)
    if np.count_nonzero(clean) < 0.3 * np.count_nonzero(keep_cols):
        clean = keep_cols
    back = np.median(sm[b0:b1], axis=0).astype(np.float32)
    back = cv2.medianBlur(back.reshape(1, -1), 5).ravel()
    back = _running_median(back, 15)
    # the backdrop's change down the frame (vignetting, a gradient), per column, from the
    # band's upper and lower halves, carried on below it: over the 25 rows to the bed a
    # gradient of 20% across the frame moves the backdrop by a few grey levels
    mid = (b0 + b1) // 2
    grad = (np.median(sm[mid:b1], axis=0) - np.median(sm[b0:mid], axis=0)) / (
        0.5 * (b1 - b0))
    grad = _running_median(grad.astype(np.float32), 31)
    if not clean.all():  # the projectile's columns and the reached: the backdrop beside them
        back[~clean] = np.interp(cols[~clean], cols[clean], back[clean])
        grad[~clean] = np.interp(cols[~clean], cols[clean], grad[clean])
    level_px = float(np.median(back))
    back = back[None, :] + grad[None, :] * (
        np.arange(h, dtype=np.float32)[:, None] - np.float32(0.5 * (b0 + b1 - 1)))
    d = np.abs(sm - back)
    band = d[b0:b1, clean]
    noise = 1.4826 * float(np.median(np.abs(band - np.median(band))))
    raw_noise = 1.4826 * float(np.median(np.abs(np.diff(frame[b0:b1], axis=1)))) / np.sqrt(2)
    below = d[y_c:min(h, y_c + max(10, int(0.1 * h))), keep_cols]
    return dict(keep_cols=keep_cols, y_c=y_c, b0=b0, b1=b1, back=back, noise=noise,
                raw_noise=raw_noise, strong=float(np.percentile(below, 90)), ratio=ratio,
                level_px=level_px)


def _tops_at(frame, prep, rel_thresh, *, below_y=None, ceiling=None):
    """The search for the columns' tops of :func:`_find_surface`, at one threshold: the
    :class:`Surface` and which columns' first grain lies at the search's first row (or at
    ``ceiling``, per column, the row above which nothing is searched where it is lower)."""
    h, w = frame.shape
    keep_cols, y_c, b0, b1, back = (prep[k] for k in ("keep_cols", "y_c", "b0", "b1", "back"))
    noise, raw_noise, ratio = prep["noise"], prep["raw_noise"], prep["ratio"]
    thresh = max(6.0 * noise, 4.0, rel_thresh * prep["strong"])
    # decide on the smoothed image where it is noisy; locate the edge on the frame itself
    # or, with noise, one smoothed along the columns only: smoothed across them, the
    # sides of two grains that nearly touch fill the narrow gap between them
    if thresh < 8.0 * noise or raw_noise > 1.0:
        sd = cv2.GaussianBlur(frame, (1, 5), 0.0, sigmaY=0.7) - back
        d = np.abs(cv2.GaussianBlur(frame, (0, 0), 0.7) - back)
    else:
        sd = frame - back
        d = np.abs(sd)
    start = _search_start(prep)
    hit = _two_rows(d[start:] > thresh)
    searched = keep_cols.copy()
    floor = np.full(w, start)
    if below_y is not None and not keep_cols.all():
        floor[~keep_cols] = max(start, int(math.ceil(below_y)))
        searched[:] = True
    if ceiling is not None:
        floor = np.maximum(floor, ceiling)
    hit[np.arange(start, h)[:, None] < floor[None, :]] = False
    any_col = hit.any(axis=0)
    first = np.argmax(hit, axis=0) + start
    first[~any_col] = h
    clipped = any_col & searched & (first <= floor)
    use = np.flatnonzero(any_col & searched & (first > floor) & (first < h - 3))
    top_clipped = float(np.sum(clipped)) / w
    if len(use) < 0.3 * w:
        return Surface(ok=False, reason="too few image columns show the bed's top; pass "
                       "--surface-y-px", texture_ratio=ratio, noise=raw_noise,
                       threshold=thresh), clipped
    band = sd[b0:b1, keep_cols]
    sd_noise = 1.4826 * float(np.median(np.abs(band - np.median(band))))
    tops, levels = _column_tops(sd, d, first[use], use, start, thresh, noise=sd_noise)
    xs = use.astype(float)
    med = float(np.median(tops))
    mad = 1.4826 * float(np.median(np.abs(tops - med)))
    keep = tops >= med - max(6 * mad, 3.0)
    tops, xs = tops[keep], xs[keep]
    slope, icpt = np.polyfit(xs - xs.mean(), tops, 1)
    resid = tops - (icpt + slope * (xs - xs.mean()))
    return Surface(ok=True, y_px=float(tops.mean()), roughness_px=float(resid.std()),
                   correlation_columns=autocorrelation_time(resid),
                   n_columns=int(len(tops)), tilt_deg=float(np.degrees(np.arctan(slope))),
                   x_mean_px=float(xs.mean()), confidence=float(len(tops)) / w,
                   texture_ratio=ratio, background=prep["level_px"],
                   noise=raw_noise, threshold=thresh,
                   near_threshold=float(np.mean(levels[keep] < 1.5 * thresh)),
                   top_clipped=top_clipped, tops_x=xs, tops_y=tops), clipped


def _search_start(prep):
    """First row of the search for the columns' tops: 25 rows above the coarse row."""
    return max(prep["b0"], prep["y_c"] - 25)


def _column_tops(sd, d, first, cols, start, thresh, *, noise=0.0, depth=5, passes=2):
    """Sub-pixel row of the first grain's top in each column.

    Parameters
    ----------
    sd : ndarray, shape (H, W)
        Signed difference of the frame from each column's backdrop level, grey
        levels, where the edge is located.
    d : ndarray, shape (H, W)
        Its magnitude (or that of a smoother image, with noise), where grains
        are detected.
    first : ndarray of int
        Row of each column where ``d`` first exceeds ``thresh``.
    cols : ndarray of int
        The columns (increasing).
    start : int
        Highest row searched.
    thresh : float
        Difference that counts as grain.
    noise : float
        Noise standard deviation of ``sd`` on the backdrop, grey levels.
    depth : int
        Rows from a detection searched for the grain's level.
    passes : int
        Times a column's detection may be moved below a partial crossing.

    Returns
    -------
    tops : ndarray
        The top in each column, px (pixel centres at whole rows).
    levels : ndarray
        The first grain's level in each column, grey levels.

    Notes
    -----
    The top is where the column's profile (the difference signed in the sense of
    the first grain's tone, so that the backdrop's noise does not add up as a
    bias) crosses half of the first grain's level, interpolated between rows:
    the row where the column's centre line meets the grain's edge, for an
    anti-aliased edge of any slope.

    The first grain's level is the largest difference within ``depth`` rows
    of the detection, unless the profile stops rising (the next row less than
    15% higher, beyond the noise) below 70% of it, at a level where 15% is
    more than four noise deviations: then the largest belongs to a grain of
    stronger contrast beneath a small one, whose top would be missed.

    A column may pass, above its first grain, between two grains that nearly
    touch (or by the rim of one): its pixels are partly covered by both, and the
    difference rises to a fraction of a grain's level and falls back to the
    backdrop's. Taken as a grain of that lower level, such a dip would put the
    column's top several pixels high, at a place its centre line never meets a
    grain. A dip whose peak is less than half of the level of the grains in the
    columns on both sides of it, and after which the profile falls below half
    of that peak, is therefore passed over: the search goes on below it.
    """
    h = sd.shape[0]
    mag = np.abs(sd)
    first = first.copy()
    idx = np.arange(len(cols))
    steps = np.arange(depth)[:, None]
    for it in range(passes + 1):
        prof = mag[np.minimum(first[None, :] + steps, h - 1), cols]
        # the first grain's level: the largest in the rows searched, unless the
        # profile stops rising (by 15%, beyond the noise) well below it first: a
        # small grain of weaker contrast above another
        top_k = np.argmax(prof, axis=0)
        flat = prof[1:] < 1.15 * prof[:-1] + 2.0 * noise
        k = np.where(flat.any(axis=0), np.argmax(flat, axis=0), top_k)
        k = np.where(prof[np.minimum(k + 1, depth - 1), idx] > prof[k, idx], k + 1, k)
        k = np.minimum(k, depth - 1)
        k = np.where((prof[k, idx] < 0.7 * prof[top_k, idx])
                     & (0.15 * prof[k, idx] > 4.0 * noise), k, top_k)
        lev = prof[k, idx]
        if it == passes:
            break
        p = first + k
        # the grains' level in the columns on either side (the column's own where a
        # neighbour is not in ``cols``)
        left, right = lev.copy(), lev.copy()
        for sh in (1, 2):
            lc = np.roll(cols, sh) == cols - sh
            rc = np.roll(cols, -sh) == cols + sh
            left = np.where(lc, np.maximum(left, np.roll(lev, sh)), left)
            right = np.where(rc, np.maximum(right, np.roll(lev, -sh)), right)
        after = mag[np.minimum(p[None, :] + 1 + steps, h - 1), cols]
        falls = after < 0.5 * lev
        dip = (lev < 0.5 * np.minimum(left, right)) & falls.any(axis=0)
        if not dip.any():
            break
        j = np.flatnonzero(dip)
        q = p[j] + 1 + np.argmax(falls[:, j], axis=0)
        rr = np.arange(h)[:, None]
        hit = _two_rows(d[:, cols[j]] > thresh) & (rr >= q[None, :])
        again = hit.any(axis=0) & (q < h - 3)
        first[j[again]] = np.argmax(hit[:, again], axis=0)
    half = 0.5 * lev
    # the profile signed in the sense of the first grain's tone
    sv = sd[:, cols] * np.sign(sd[np.minimum(first + k, h - 1), cols])[None, :]
    # the first row at or below the detection that reaches the half level (a noise
    # spike that crossed the threshold above the edge does not decide)
    reach = np.stack([sv[np.minimum(first + i, h - 1), idx] > half for i in range(depth)])
    row = first + np.argmax(reach, axis=0)
    for _ in range(3):  # step up while the pixel above is still beyond the half level
        up = (row > start) & (sv[row - 1, idx] > half)
        row = np.where(up, row - 1, row)
    d1 = sv[row, idx]
    d0 = sv[row - 1, idx]
    frac = np.clip((half - d0) / np.maximum(d1 - d0, 1e-6), 0.0, 1.0)
    return row - 1 + frac, lev


def _two_rows(over):
    """Where a column is over the threshold in this row and the next (a grain's top, not a
    ripple of compression or a noise spike one row high)."""
    both = np.zeros_like(over)
    both[:-1] = over[:-1] & over[1:]
    return both


def _running_median(v, k):
    """Running median of a 1-D array over ``k`` (odd) samples, edges by reflection."""
    half = k // 2
    p = np.pad(v, half, mode="reflect")
    win = np.lib.stride_tricks.sliding_window_view(p, k)
    return np.median(win, axis=1).astype(np.float32)


def given_surface(frame, y_px) -> Surface:
    """The surface a person gave as an image row (level in the image)."""
    h, w = frame.shape
    top = frame[:max(3, int(0.05 * h))]
    noise = 1.4826 * float(np.median(np.abs(np.diff(top, axis=1)))) / np.sqrt(2)
    return Surface(ok=True, y_px=float(y_px), roughness_px=0.0, n_columns=0, tilt_deg=0.0,
                   x_mean_px=(w - 1) / 2.0, confidence=1.0, background=float(np.median(top)),
                   noise=noise, reason="given")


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


DIAMETER_BIAS_PX = 0.03
"""Error of the disk's measured diameter, px, common to every frame and so not in the
scatter of the frames' radii: what the area of the edge's coverage leaves (measured on
benchmark draws with the code at 5cd01b2, the diameter off by 0.001-0.005 px at the median
without compression, 0.02 px with JPEG, at most 0.09 px)."""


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
    ``m_per_px = diameter_m / (2 median(radii))``; its relative error is the
    diameter's: the median's (``1.2533 std / sqrt(n)``, twice) and
    :data:`DIAMETER_BIAS_PX`, common to every frame, together. Without that
    part the scale's stated error was a tenth of what it was off on
    compressed frames (footage drawn by Agg at JPEG quality 53: the scale
    0.21% off, stated 0.02%), and v0 was beyond twice its stated error on 7
    of 50 clean draws of the robustness benchmark (seeds 30800), each by
    the scale's part.
    """
    r = np.asarray(radii_px, dtype=float)
    r = r[np.isfinite(r)]
    if len(r):
        d = 2.0 * float(np.median(r))
        d_err = (math.hypot(2.0 * 1.2533 * float(np.std(r)) / np.sqrt(len(r)), DIAMETER_BIAS_PX)
                 if len(r) > 1 else 0.5)
    else:
        d, d_err = float("nan"), float("nan")
    if px_per_cm is not None:
        return Scale(m_per_px=0.01 / px_per_cm, m_per_px_err=0.0, diameter_px=d,
                     diameter_px_err=d_err, n_frames=len(r), source="px_per_cm")
    return Scale(m_per_px=diameter_m / d, m_per_px_err=diameter_m / d * d_err / d,
                 diameter_px=d, diameter_px_err=d_err, n_frames=len(r), source="diameter")
