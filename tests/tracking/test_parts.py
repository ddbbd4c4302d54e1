"""The pieces on analytic cases: refinement, surface, free-fall fit, derivatives."""

import re
from dataclasses import replace

import numpy as np
import pytest

from granimpact.drawing import draw_disk as _draw_projectile
from granimpact.drawing import draw_disks
from tracking import (
    find_surface,
    fit_free_fall,
    refine_disk,
    render_drop,
    savgol_derivatives,
    scale_from_radii,
)
from tracking.artificial import random_scene, true_surface_px
from tracking.calibrate import DIAMETER_BIAS_PX
from tracking.kinematics import POSITION_BIAS_PX, gravity_angle


def _disk_image(x, y, r, *, shape=(90, 100), inside=40.0, outside=200.0):
    img = np.full(shape, outside, np.float32)
    _draw_projectile(img, x, y, r, inside)
    return img


@pytest.mark.parametrize("x,y", [(50.0, 40.0), (47.31, 44.77), (52.5, 38.25)])
def test_refine_pixel_convention_and_subpixel(x, y):
    """A disk centred on pixel (row i, column j) is found at x = j, y = i; offsets too."""
    img = _disk_image(x, y, 17.3)
    ref = refine_disk(img, round(x) + 0.8, round(y) - 0.7, 17.0, min_contrast=20)
    assert ref.x == pytest.approx(x, abs=0.01)
    assert ref.y == pytest.approx(y, abs=0.01)
    assert ref.radius == pytest.approx(17.3, abs=0.02)


def test_refine_ignores_one_sided_surroundings():
    """Surroundings bright on one side and nearly the projectile's tone on the other.

    A plain centre of mass would be pulled by ~R/4 toward the bright side; the
    coverage map is normalised per direction, so the centre stays.
    """
    x, y = 50.37, 44.61
    yy, xx = np.mgrid[0:90, 0:100]
    img = np.where(xx > x, 250.0, 5.0).astype(np.float32)
    _draw_projectile(img, x, y, 17.3, 60.0)
    ref = refine_disk(img, 50.0, 45.0, 17.3, min_contrast=20)
    assert ref.x == pytest.approx(x, abs=0.03)
    assert ref.y == pytest.approx(y, abs=0.03)


def _half_among_grains(x, y, r, rg, *, back=84.0, grain=210.0, proj=46.0, gap=0.0):
    """A disk whose lower half touches two rows of grains; the backdrop's grey lies between.

    The grains stand against the disk's edge from 10 to 170 degrees (below it), so
    the pixels of its edge there mix three levels (projectile, the backdrop in the
    thin gaps beside it, grain); above it the backdrop alone.
    """
    img = np.full((110, 110), back, np.float32)
    cs = []
    for row in range(2):
        d = r + rg + gap + row * 1.8 * rg
        step = 2 * np.arcsin(rg / d)
        cs += [(x + d * np.cos(a), y + d * np.sin(a))
               for a in np.arange(np.radians(10), np.radians(170) + 1e-9, step)]
    draw_disks(img, np.array(cs), np.full(len(cs), rg), np.full(len(cs), grain))
    _draw_projectile(img, x, y, r, proj)
    return img


@pytest.mark.parametrize("x,y,r,rg", [(55.37, 50.62, 20.0, 5.0), (54.81, 50.13, 16.4, 4.0)])
def test_refine_ignores_edge_read_among_grains(x, y, r, rg):
    """A half of the edge among grains whose edge pixels mix in the backdrop's grey.

    There the coverage reads the thin gaps of backdrop beside the disk as part of it
    (no pixel is beyond either level), so the map gains area on the grains' side:
    its centroid alone was 0.24-0.35 px off toward the grains and its area radius
    0.18-0.26 px large (measured on these and similar disks). Those directions
    (their outside a grain's grey, with the backdrop's, seen outside the upper
    half, in between) have edge radii off the circle of the known radius that
    the two-level half agrees with, so they carry no information: the centre is
    now within 0.015 px. The area radius still counts them as measured (it is
    how the radius is measured, and the tracking's `area` check reads it).
    """
    img = _half_among_grains(x, y, r, rg)
    ref = refine_disk(img, round(x) + 0.6, round(y) - 0.7, r, min_contrast=20)
    assert np.hypot(ref.x - x, ref.y - y) < 0.05
    assert ref.radius > r + 0.1
    assert ref.contrast_frac > 0.9  # the directions set aside still have contrast
    old = refine_disk(img, round(x) + 0.6, round(y) - 0.7, r, min_contrast=20,
                      known_radius=False)  # a first guess of the radius: nothing set aside
    assert np.hypot(old.x - x, old.y - y) > 0.2


@pytest.mark.parametrize("x,y,r,rg,gap", [(55.37, 50.62, 20.0, 5.0, 0.4),
                                          (54.81, 50.13, 16.4, 4.0, 0.3),
                                          (55.12, 49.71, 24.0, 2.0, 0.4)])
def test_refine_ignores_a_gap_thinner_than_a_pixel(x, y, r, rg, gap):
    """A projectile whose grey lies between the backdrop's and the grains'.

    The grains below it stand a fraction of a pixel off its edge, so its edge pixels
    there mix the projectile, the light gap and the dark grain: a mix of the gap and
    the grain reads as the projectile's grey, and the map gains area on the grains'
    side, though no other direction's surroundings lie between the projectile's grey
    and the grain's. The gap shows as pixels lighter than the projectile beside the
    dark grains: those directions are set aside, and the centre is held by the upper
    half: 0.005-0.016 px off, where it was 0.20 and 0.29 px off toward the grains on
    the first two (the third's grains, 4 px across, left it 0.004 px off either way).
    """
    img = _half_among_grains(x, y, r, rg, back=204.0, grain=54.0, proj=167.0, gap=gap)
    ref = refine_disk(img, round(x) + 0.6, round(y) - 0.7, r, min_contrast=20)
    assert np.hypot(ref.x - x, ref.y - y) < 0.05


def test_refine_disk_cut_by_the_frame_edge():
    img = _disk_image(50.2, 10.4, 17.3)  # top 7 px of the disk outside the frame
    ref = refine_disk(img, 51.0, 11.0, 17.3, min_contrast=20)
    assert ref.in_frame_frac < 1
    assert np.hypot(ref.x - 50.2, ref.y - 10.4) < 0.1


def test_refine_keeps_a_noisy_compressed_edge():
    """Noise of 4 grey levels and JPEG at quality 65 on a disk against a plain backdrop.

    Compression keeps noise and ringing near edges while it smooths the flat backdrop the
    frame's noise is measured on, so a threshold from that noise alone (min_contrast 5)
    set aside half the directions as holding a pixel beyond either level: the disk was
    never seen with its whole edge, and the scale could not be measured (4 draws of the
    robustness benchmark stopped so). The edge's own spread now sets the threshold.
    """
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(3)
    x, y, r = 60.4, 58.7, 40.0
    img = _disk_image(x, y, r, shape=(120, 120), inside=109.0, outside=66.0)
    img = np.clip(img + rng.normal(0, 4.0, img.shape), 0, 255).astype(np.uint8)
    _, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 65])
    img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE).astype(np.float32)
    ref = refine_disk(img, 60.0, 59.0, r, min_contrast=5.0)
    assert ref.contrast_frac > 0.98
    assert np.hypot(ref.x - x, ref.y - y) < 0.1
    assert ref.radius == pytest.approx(r, abs=0.1)


def test_refine_measured_shares():
    """The share of the edge's hold on the centre: 1 all round, about a half where the
    frame's edge cuts the disk in half, and along y, more than along x, where only the
    top of the edge has contrast (a disk whose sides and bottom match the surroundings)."""
    x, y, r = 50.3, 44.6, 17.3
    whole = refine_disk(_disk_image(x, y, r), 50.0, 45.0, r, min_contrast=20)
    assert whole.measured_x == pytest.approx(1.0, abs=1e-6)
    assert whole.measured_y == pytest.approx(1.0, abs=1e-6)
    cut = refine_disk(_disk_image(x, 0.3, r), 50.0, 0.0, r, min_contrast=20)
    assert 0.4 < cut.measured_x < 0.6 and 0.4 < cut.measured_y < 0.6
    img = _disk_image(x, y, r)
    yy, _ = np.mgrid[0:90, 0:100]
    img[yy > y - 0.5 * r] = 40.0  # below the top of the disk: its own grey
    _draw_projectile(img, x, y, r, 40.0)
    top = refine_disk(img, 50.0, 45.0, r, min_contrast=20)
    assert top.measured_y > top.measured_x + 0.2


def test_surface_correlation_length():
    """One independent top per grain: tops constant over blocks of w columns have an
    integrated autocorrelation time of about w columns; independent tops about 1."""
    from granimpact.kinematics import autocorrelation_time as _correlation_length

    rng = np.random.default_rng(0)
    assert _correlation_length(rng.normal(size=4000)) == pytest.approx(1.0, abs=0.3)
    for w in (6, 15):
        blocks = np.repeat(rng.normal(size=4000 // w + 1), w)[rng.integers(w):][:4000]
        assert _correlation_length(blocks) == pytest.approx(w, rel=0.25)


def test_rendered_projectile_pushed_aside_follows_its_truth():
    """The sideways motion in the bed: the truth's column is x + a d + b d^2 / d_stop at
    penetration d (px, of the bottom), and the disk is drawn there (its dark pixels'
    centroid, on a plain backdrop, within 0.02 px)."""
    frames, truth = render_drop(n_frames=60, width_px=320, height_px=240, px_per_cm=8.0,
                                fps=500.0, t_first_s=-0.02, surface_y_px=60.0, x_px=150.3,
                                grains=False, ejecta=0, sideways=(0.15, -0.1),
                                levels=(200.0, 120.0, 60.0, 30.0))
    a = truth.attrs
    d_stop = 2.38**2 / (2 * 0.0064 * 238 * 9.81) / a["m_per_px"]
    radius = 0.5 * 0.0446 / a["m_per_px"]
    d = np.maximum(truth["y_px"].to_numpy() + radius - a["surface_y_px"], 0.0)
    assert d.max() > 40.0
    np.testing.assert_allclose(truth["x_px"], 150.3 + 0.15 * d - 0.1 * d**2 / d_stop,
                               atol=1e-6)
    yy, xx = np.mgrid[0:240, 0:320]
    for k in (0, 30, 59):
        cover = np.clip((frames[k].astype(float) - 200.0) / (30.0 - 200.0), 0, 1)
        assert (cover * xx).sum() / cover.sum() == pytest.approx(truth["x_px"][k], abs=0.02)


def test_surface_of_rendered_bed():
    frames, truth = render_drop(n_frames=1, width_px=300, height_px=200, px_per_cm=10,
                                surface_y_px=90, x_px=150, t_first_s=-0.2, ejecta=0)
    s = find_surface(frames[0].astype(np.float32))
    assert s.ok
    assert s.y_px == pytest.approx(truth.attrs["surface_y_px"], abs=1.0)


def _surface_errors(**kw):
    """Found minus true surface row on the first frame of six beds (seeds 0-5), px."""
    scene = dict(n_frames=1, width_px=320, height_px=240, px_per_cm=14.6, surface_y_px=172,
                 x_px=115, t_first_s=-0.2, ejecta=0, packing="disordered",
                 levels=(142.0, 113.0, 202.0, 180.0))
    scene.update(kw)
    out = []
    for seed in range(6):
        frames, truth = render_drop(seed=seed, **scene)
        s = find_surface(frames[0].astype(np.float32))
        assert s.ok, s.reason
        out.append(s.y_px - truth.attrs["surface_y_px"])
    return np.array(out)


@pytest.mark.parametrize("light", [
    {},
    {"gradient": (0.0, -0.3), "noise": 2.5},
    {"vignetting": 0.25, "noise": 2.5},
])
def test_surface_of_a_compressed_bed_lit_unevenly(light):
    """JPEG at quality 52 rings above the grains' tops by about the threshold, a ripple a
    row high; the backdrop's change down the frame (a gradient, vignetting) adds a few grey
    levels between the rows it is measured on and the bed. Counted as grain, the ripples
    put a fifth of the columns' tops 3-30 px high: the surface 0.7-1.0 px high on average
    over these beds. A top must hold over two rows, and the backdrop is carried down its
    column along its own change: within 0.25 px on average."""
    e = _surface_errors(jpeg_quality=52, **light)
    assert abs(e.mean()) < 0.25, e
    assert np.abs(e).max() < 0.5, e


@pytest.mark.parametrize("px_per_cm", [8.1, 23.8])
@pytest.mark.parametrize("levels", [(217.0, 232.5, 66.0, 17.0), (35.0, 19.3, 214.6, 221.7)])
def test_surface_with_a_grain_kind_near_the_threshold(levels, px_per_cm):
    """One grain kind 15-16 grey levels from the backdrop, the other 150-180: the threshold
    (a tenth of the strong contrast) lies near the weak kind's level. Seen in some columns
    only, the others reaching down to grains beneath, it left the surface 0.2-0.4 px deep
    on average at 8.1 px/cm (0.56 at most); not seen at all, the surface found was the
    layer beneath, smooth, 18-21 px deep (four of these twelve beds, at 23.8 px/cm). The
    share of first grains near the threshold, or a surface found higher with half the
    threshold, tells, and half of it is used. Measured now: within 0.1 px on average, 0.4 px
    at most (one bed at 8.1 px/cm, where the weak kind is 1.7 times the threshold and its
    2-3 px grains' partly covered pixels fall below it in some columns)."""
    e = _surface_errors(levels=levels, px_per_cm=px_per_cm)
    assert abs(e.mean()) < 0.1, e
    assert np.abs(e).max() < 0.45, e


@pytest.mark.parametrize("seed", [1, 2])
def test_surface_of_a_bed_seen_by_a_turned_camera(seed):
    """A camera turned by 2.5 degrees, 1280 px wide at 30 px/cm: the bed's top rises 28 px
    from one side to the other. The search for the tops starts 25 rows above the mean
    row, so a single search missed the high side's highest grains (about a fifth of the
    columns): its mean row, carried along gravity, lay 1.9-2.4 px deeper than the bed's
    on these seeds (0.35-2.4 px on seeds 0-5). Found again on the frame sheared level,
    every column is used and the row is within 0.15 px, the tilt within 0.15 degrees."""
    frames, truth = render_drop(n_frames=1, width_px=1280, height_px=600, px_per_cm=30.0,
                                packing="disordered", surface_y_px=330, x_px=640.2,
                                t_first_s=-0.3, ejecta=0, rotation_deg=2.5, seed=seed)
    frame = frames[0].astype(np.float32)
    s = find_surface(frame)
    h, w = frame.shape
    th = np.radians(2.5)
    # the mean top carried along gravity: the world's row of the bed's surface
    along = (h - 1) / 2 + np.sin(th) * (s.x_mean_px - (w - 1) / 2) + np.cos(th) * (
        s.y_px - (h - 1) / 2)
    assert along == pytest.approx(truth.attrs["surface_y_px"], abs=0.15)
    assert s.tilt_deg == pytest.approx(-2.5, abs=0.15)
    assert s.confidence > 0.99


@pytest.mark.parametrize("rotation_deg", [2.7, -2.7, 1.5])
def test_surface_of_a_top_layer_of_nearly_the_backdrops_grey(rotation_deg):
    """A grain kind 15 levels from the backdrop, the other 146, the camera turned by up to
    2.7 degrees (held-out seed 29209's levels and scale). The coarse row, where the texture
    reaches half of the bed's, lay a grain or two deep, the backdrop's band above it inside
    the bed: its noise (6.6 levels for 0.001) set the threshold above the weak kind, and
    the surface was found 15-24 px deep on 8 of these 18 beds (29209 itself stopped: the
    projectile, hanging just above that ragged line, hidden from every first detection).
    The band is kept above where the texture first reaches 15% of the bed's."""
    out = []
    for seed in range(6):
        frames, truth = render_drop(n_frames=1, width_px=320, height_px=240, px_per_cm=13.0,
                                    packing="disordered", surface_y_px=140, x_px=164.5,
                                    t_first_s=-0.3, ejecta=0, rotation_deg=rotation_deg,
                                    seed=seed, levels=(73.0, 58.0, 219.0, 136.0))
        frame = frames[0].astype(np.float32)
        s = find_surface(frame)
        assert s.ok, s.reason
        h, w = frame.shape
        th = np.radians(rotation_deg)
        along = (h - 1) / 2 + np.sin(th) * (s.x_mean_px - (w - 1) / 2) + np.cos(th) * (
            s.y_px - (h - 1) / 2)
        out.append(along - truth.attrs["surface_y_px"])
    assert np.abs(out).max() < 0.4, out


@pytest.mark.parametrize("seed, category", [(29209, "geometry"), (20490, "defects"),
                                            (20591, "illumination")])
def test_surface_of_draws_whose_band_lay_in_the_bed(seed, category):
    # 21, 19 and 1.0 px deep before (a kind 15, 39 and 19 levels from the backdrop)
    scene = random_scene(seed, category)
    frames, truth = render_drop(scene, n_frames=1)
    frame = frames[0].astype(np.float32)
    s = find_surface(frame)
    assert s.ok, s.reason
    assert s.row_at((frame.shape[1] - 1) / 2) == pytest.approx(truth.attrs["surface_y_px"],
                                                              abs=0.3)


def _two_row_bed(max_gap_px, *, shape=(160, 600), r=6.0, back=200.0, small=40.0, noise=0.0,
                 seed=5):
    """Two rows of grains; in the top row neighbours stand 0 to ``max_gap_px`` apart."""
    rng = np.random.default_rng(seed)
    h, w = shape
    img = np.full(shape, back, np.float32)
    xs = [-r]
    while xs[-1] < w + r:
        xs.append(xs[-1] + 2 * r + rng.uniform(0, max_gap_px))
    top = [(x, 80.0 + r) for x in xs]
    low = [(x + r, 80.0 + 2.7 * r) for x in xs]
    centres = np.array(top + low)
    radii = np.full(len(centres), r)
    draw_disks(img, centres, radii, np.full(len(centres), small))
    img[int(80 + 3.5 * r):] = small
    if noise:
        img += rng.normal(0, noise, img.shape).astype(np.float32)
    return img, true_surface_px(centres, radii, w)


@pytest.mark.parametrize("max_gap_px", [1.0, 1.5])
@pytest.mark.parametrize("noise", [0.0, 3.0])
def test_surface_top_between_grains_that_nearly_touch(max_gap_px, noise):
    """A column through a gap narrower than a pixel meets the grain below, not the sides.

    Its pixels are partly covered by the two grains beside it; taken as a grain of that
    lower level, the gap would put the column's top several pixels high (the surface
    0.2-0.45 px high on average here). Smoothing across the columns fills the gaps too.
    """
    img, truth = _two_row_bed(max_gap_px, noise=noise)
    s = find_surface(img)
    assert s.ok
    assert s.y_px == pytest.approx(truth, abs=0.15)


def test_surface_top_of_a_small_weak_grain_above_a_strong_one():
    """The first grain's own level decides its top, not a stronger grain's beneath it."""
    h, w = 120, 200
    img = np.full((h, w), 50.0, np.float32)
    img[70:] = 140.0  # a bed of strong contrast (90 levels)
    centres = np.array([(x, 68.6) for x in np.arange(3.0, w, 9.0)])
    radii = np.full(len(centres), 1.6)  # 3 px grains of weak contrast (20 levels) on top
    draw_disks(img, centres, radii, np.full(len(centres), 70.0))
    cols = np.arange(w, dtype=float)
    dx = np.abs(cols[:, None] - centres[None, :, 0]).min(axis=1)
    on = dx <= 1.6
    tops = np.where(on, 68.6 - np.sqrt(np.maximum(1.6**2 - dx**2, 0)), 69.5)
    s = find_surface(img)
    assert s.y_px == pytest.approx(tops.mean(), abs=0.15)


def test_surface_under_the_projectile_is_searched_below_it():
    """The projectile's columns count, below it, with the backdrop carried over to them."""
    img, truth = _two_row_bed(1.5)
    _draw_projectile(img, 300.0, 40.0, 25.0, 120.0)
    s = find_surface(img, exclude_x=(272.0, 328.0), below_y=69.0)
    assert s.n_columns > 0.95 * img.shape[1]
    assert s.y_px == pytest.approx(truth, abs=0.15)
    s_out = find_surface(img, exclude_x=(272.0, 328.0))
    assert s_out.n_columns < 0.95 * img.shape[1]


def test_clearance_under_a_disk_from_the_grains_beneath_it():
    """A disk's bottom is clear of the bed while its lower arc stays above every column's
    top under it (Surface.guard_at): analytic cases on a level line at row 100."""
    from tracking import Surface

    xs = np.arange(0.0, 400.0)
    flat = np.full_like(xs, 100.0)
    rough = Surface(ok=True, y_px=100.0, roughness_px=6.0, n_columns=400, x_mean_px=199.5,
                    tops_x=xs, tops_y=flat)
    assert rough.guard_px == 12.0
    # a level top: the margin alone
    assert rough.guard_at(200.0, 20.0) == pytest.approx(2.0)
    # one grain 5 px high at 0.6 R from the disk's column: the arc stands 0.2 R above the
    # bottom there, so the grain meets it when the bottom is 1 px above the line
    bump = flat.copy()
    bump[212] = 95.0
    s = replace(rough, tops_y=bump)
    assert s.guard_at(200.0, 20.0) == pytest.approx(1.0 + 2.0)
    # the same grain beyond the disk's reach counts for nothing
    assert s.guard_at(240.0, 20.0) == pytest.approx(2.0)
    # a grain higher than twice the roughness: at most guard_px (the bound the fits hold)
    high = flat.copy()
    high[200] = 80.0
    assert replace(rough, tops_y=high).guard_at(200.0, 20.0) == pytest.approx(12.0)
    # under the disk too few tops known, or none: twice the roughness
    few = Surface(ok=True, y_px=100.0, roughness_px=6.0, n_columns=20, x_mean_px=199.5,
                  tops_x=xs[::3], tops_y=flat[::3])
    assert few.guard_at(200.0, 20.0) == pytest.approx(12.0)
    assert replace(rough, tops_x=None, tops_y=None).guard_at(200.0, 20.0) == 12.0
    # a tilted line (slope m) under the disk: the arc meets it where its tangent is the
    # line's, R (sqrt(1 + m^2) - 1) above the bottom's row on the line
    m = 0.05
    tilted = replace(rough, tilt_deg=float(np.degrees(np.arctan(m))),
                     tops_y=100.0 + m * (xs - 199.5))
    assert tilted.guard_at(300.0, 20.0) == pytest.approx(
        2.0 + 20.0 * (np.sqrt(1 + m * m) - 1), abs=1e-3)


def test_surface_missing_is_a_false_result():
    s = find_surface(np.full((100, 120), 128, np.float32))
    assert not s and "surface" in s.reason


def test_free_fall_fit_recovers_impact_v0_and_g():
    fps, mpp, g, v0 = 2000.0, 5e-4, 9.81, 2.0
    k0 = 40.37
    k = np.arange(0, 60)
    t = (k - k0) / fps
    surface = 200.0
    bottom = surface + (v0 * t + 0.5 * g * t**2) / mpp
    bottom = np.where(t < 0, bottom, surface + v0 * t / mpp)  # in the bed: anything
    rng = np.random.default_rng(1)
    ff = fit_free_fall(k, bottom + rng.normal(0, 0.05, len(k)), surface_y_px=surface)
    assert ff
    assert ff.impact_frame == pytest.approx(k0, abs=0.05)
    assert ff.v0_px_per_frame * mpp * fps == pytest.approx(v0, rel=0.002)
    assert ff.g_px_per_frame2 * mpp * fps**2 == pytest.approx(g, rel=0.03)
    assert 0 < ff.v0_px_per_frame_err < 0.01


def test_free_fall_fails_when_the_bed_is_never_reached():
    k = np.arange(30)
    ff = fit_free_fall(k, 50 + 2.0 * k, surface_y_px=300.0)
    assert not ff and "never reaches the bed" in ff.reason


def test_free_fall_that_misses_the_surface_says_by_how_much():
    """A slow fall (0.2 px a frame) whose bottom reaches the surface row a pixel ahead of
    its free fall (lost near impact, or a surface row off): the reason names the frame
    and how far short the fit stands, and the two options that set the row."""
    k = np.arange(80)
    bottom = 100.0 + 0.2 * k + 0.0005 * k * k
    bottom[k >= 70] += 1.0  # the last frames a pixel ahead
    from tracking._analysis import _short_of_surface

    surface = bottom[70] - 0.1
    ff = fit_free_fall(k, bottom, surface_y_px=surface, guard_px=2.0)
    assert not ff and "does not reach the surface" in ff.reason
    reason = _short_of_surface(ff, k, bottom, surface)
    m = re.search(r"frame (\d+)\) the free fall fitted to the (\d+) frames above it is "
                  r"([0-9.]+) px short", reason)
    assert m, reason
    assert int(m[1]) == 70 and 0.7 < float(m[3]) < 1.0
    assert "--surface-y-px" in reason and "--rotation-deg" in reason


def _turned_fall(angle_deg, n, c2, *, lateral=0.0, v_in=0.0):
    """Centre of a fall along gravity turned by ``angle_deg`` in the image: ``v_in`` px a
    frame along gravity at the first frame, ``c2`` px a frame^2 its quadratic coefficient,
    ``lateral`` px a frame across it."""
    k = np.arange(n, dtype=float)
    a = np.radians(angle_deg)
    along, across = v_in * k + c2 * k * k, lateral * k
    x = 300 + along * np.sin(a) + across * np.cos(a)
    return k, x, 40 + along * np.cos(a) - across * np.sin(a)


def test_gravity_angle_of_a_turned_drop_and_of_a_throw():
    """Released from rest, the path and the acceleration both point along gravity; thrown
    sideways, only the acceleration does, and it is the one used while it is precise."""
    k, x, y = _turned_fall(2.1, 60, 0.02, v_in=1.5)
    g = gravity_angle(k, x, y)
    assert g.source == "acceleration"
    assert g.acceleration_deg == pytest.approx(2.1, abs=1e-6)
    assert g.path_deg == pytest.approx(2.1, abs=1e-6)
    # the bias allowed for sets the errors of exact positions: b / D and b / L
    d = 0.02 * (59 / 2) ** 2
    assert g.acceleration_err_deg == pytest.approx(np.degrees(POSITION_BIAS_PX / d), rel=0.01)
    length = np.ptp(0.02 * k**2 + 1.5 * k)
    assert g.path_err_deg == pytest.approx(np.degrees(POSITION_BIAS_PX / length), rel=0.01)
    k, x, y = _turned_fall(-1.3, 120, 0.02, lateral=0.05, v_in=1.0)
    g = gravity_angle(k, x, y)
    assert g.source == "acceleration"
    assert g.acceleration_deg == pytest.approx(-1.3, abs=1e-6)
    assert abs(g.path_deg + 1.3) > 0.5


def _residual_only_angle_err(k, x, y):
    """The acceleration's direction's error from the fits' residuals alone, degrees."""
    kc = k - k.mean()
    a = np.column_stack([np.ones_like(kc), kc, kc * kc])
    inv22 = np.linalg.inv(a.T @ a)[2, 2]
    (cx, rx), (cy, ry) = (np.linalg.lstsq(a, v, rcond=None)[:2] for v in (x, y))
    sx, sy = (np.sqrt(max(float(r[0]) if len(r) else 0.0, 1e-12) / (len(k) - 3) * inv22)
              for r in (rx, ry))
    return np.degrees(np.hypot(cy[2] * sx, cx[2] * sy) / (cx[2] ** 2 + cy[2] ** 2))


def test_gravity_angle_errors_hold_a_smooth_bias_of_the_positions():
    """Random falls (8-400 frames, turned by up to 3 degrees, some thrown sideways), each
    position with noise (none, or 0.001-0.05 px) and a bias that changes smoothly along
    the fall (a random mix of Legendre polynomials up to the third order, at most the
    bias allowed for: the larger of POSITION_BIAS_PX and the noise): the acceleration's
    direction lies within twice its stated error in at least 95% of them. The fits'
    residuals alone do not see such a bias, and state the direction too precisely."""
    rng = np.random.default_rng(20261225)
    miss, miss_bare, n = 0, 0, 300
    for _ in range(n):
        frames = int(rng.integers(8, 401))
        # the sagitta over the fall: 2-2000 px
        c2 = 10 ** rng.uniform(np.log10(2.0), np.log10(2000.0)) / ((frames - 1) / 2) ** 2
        angle = rng.uniform(-3, 3)
        lateral = rng.choice([0.0, rng.normal(0, 0.02)]) * c2 * frames
        k, x, y = _turned_fall(angle, frames, c2, lateral=lateral, v_in=rng.uniform(0, 50) * c2)
        u = np.linspace(-1, 1, frames)
        noise = rng.choice([0.0, rng.uniform(0.001, 0.05)])
        for pos in (x, y):
            shape = np.polynomial.legendre.legval(u, np.r_[0.0, rng.uniform(-1, 1, 3)])
            bias = max(POSITION_BIAS_PX, noise) * rng.uniform(0.2, 1.0)
            pos += bias * shape / np.abs(shape).max() + rng.normal(0, noise, frames)
        g = gravity_angle(k, x, y)
        miss += abs(g.acceleration_deg - angle) > 2 * g.acceleration_err_deg
        miss_bare += abs(g.acceleration_deg - angle) > 2 * _residual_only_angle_err(k, x, y)
    assert miss <= 0.05 * n, f"{miss} of {n} beyond twice the stated error"
    assert miss_bare > 0.2 * n, miss_bare


def test_pivot_shift_and_lever_of_gravitys_direction():
    """The depth is taken along gravity from the surface line's centre. Where the line's
    tilt and gravity's direction agree (a level bed: tilt = -angle) the line at the
    impact's column is where that level puts it; where they disagree beyond their errors,
    the two lie |dx (sin a + tan(tilt) cos a)| apart along gravity, dx the column's
    distance from the line's centre. The direction's error alone moves the depth by dx
    times it (the lever)."""
    from tracking._analysis import _lever_err, _pivot_shift
    from tracking.calibrate import Surface
    from tracking.kinematics import Gravity

    surf = Surface(ok=True, y_px=200.0, roughness_px=1.0, n_columns=600, tilt_deg=-1.0,
                   x_mean_px=320.0, confidence=1.0, correlation_columns=5.0)
    x = np.full(10, 570.0)
    clear = np.ones(10, bool)
    radius = 20.0
    level = Gravity(1.0, 0.02, "acceleration")
    assert _pivot_shift(surf, level, x, clear, radius) == 0.0
    turned = Gravity(0.5, 0.02, "acceleration")
    a, t = np.radians(0.5), np.radians(-1.0)
    dx = 250.0 + radius * np.sin(a)
    want = abs(dx * (np.sin(a) + np.tan(t) * np.cos(a)))
    assert want > 2.0
    assert _pivot_shift(surf, turned, x, clear, radius) == pytest.approx(want, rel=1e-9)
    # within twice the two errors: no shift said
    loose = Gravity(0.5, 0.3, "acceleration")
    assert _pivot_shift(surf, loose, x, clear, radius) == 0.0
    assert _pivot_shift(surf, Gravity(0.5, 0.0, "given"), x, clear, radius) == 0.0
    assert _lever_err(surf, turned, 570.0, radius) == pytest.approx(dx * np.radians(0.02))
    assert _lever_err(surf, Gravity(0.5, 0.0, "given"), 570.0, radius) == 0.0


def test_savgol_does_not_smooth_across_impact():
    fps = 1000.0
    t = (np.arange(-40, 80) + 0.3) / fps
    v0, a = 2.0, -15.0
    y = np.where(t < 0, v0 * t + 0.5 * 9.81 * t**2, v0 * t + 0.5 * a * t**2)
    v, acc = savgol_derivatives(t, y, window=15)
    assert np.allclose(acc[t < 0], 9.81, atol=1e-6)
    assert np.allclose(acc[t >= 0], a, atol=1e-6)
    assert np.allclose(v, np.where(t < 0, v0 + 9.81 * t, v0 + a * t), atol=1e-8)
    # a gap splits the run; too short a run is left NaN, never filled
    y2 = y.copy()
    y2[60:63] = np.nan
    y2[64:67] = np.nan
    v2, _ = savgol_derivatives(t, y2, window=15)
    assert np.isnan(v2[60:67]).all()


def test_scale_from_radii():
    s = scale_from_radii([20.0, 20.1, 19.9], diameter_m=0.04)
    assert s.m_per_px == pytest.approx(0.001)
    # the diameter's error: the median's and the bias common to every frame, which no
    # number of frames averages away
    radii = 20.0 + np.random.default_rng(3).normal(0, 0.01, 4000)
    s = scale_from_radii(radii, diameter_m=0.04)
    stat = 2 * 1.2533 * np.std(radii) / np.sqrt(len(radii))
    assert s.diameter_px_err == pytest.approx(np.hypot(stat, DIAMETER_BIAS_PX))
    assert s.m_per_px_err / s.m_per_px == pytest.approx(s.diameter_px_err / s.diameter_px)
    assert DIAMETER_BIAS_PX / 40 < s.m_per_px_err / s.m_per_px < 1.01 * DIAMETER_BIAS_PX / 40
    s = scale_from_radii([20.0], diameter_m=0.04, px_per_cm=10.0)
    assert s.m_per_px == pytest.approx(0.001) and s.source == "px_per_cm"


def test_a_frame_found_after_a_gap_farther_than_the_motion_allows_is_a_jump():
    """After impact the projectile slows to 0.1 px per frame; frames 60-67 are not located
    (lost among the grains). Found again 15 px to the side, it cannot have got there in
    8 frames: a jump, and so is the next frame beside it; found where its motion leads,
    it is not. A run that short is too short for the local parabola, and 15 px in 8 frames
    is slower than the free fall's speed, so only the gap's reach sees it."""
    from tracking._analysis import _jumps

    frames = np.arange(80)
    k0 = 20
    t = np.maximum(frames - k0, 0).astype(float)
    # free fall at 3 px/frame, then a deceleration to rest by frame 80
    y = np.where(frames < k0, 3.0 * (frames - k0), 3.0 * t - 0.05 * t**2)
    y = np.where(frames >= 50, y[50] + 0.1 * (frames - 50), y)
    x = np.full(80, 100.0)
    use = np.ones(80, bool)
    use[60:68] = False
    kw = dict(v_max=1.5 * 3.0 + 2.0, g_px=0.01)
    assert not _jumps(frames, x, y, use, k0, **kw).any()
    x2 = x.copy()
    x2[68:70] -= 15.0
    use2 = use.copy()
    use2[70:] = False  # lost again after the two frames, as the disk leaves the view
    bad = _jumps(frames, x2, y, use2, k0, **kw)
    assert list(np.flatnonzero(bad)) == [68, 69]
    assert not _jumps(frames, x, y, use2, k0, **kw).any()


def _tracker_over_a_bed(surface_y=330.0, radius=26.75):
    from tracking import TrackOptions
    from tracking._tracker import _Tracker
    from tracking.calibrate import given_surface

    tr = _Tracker(TrackOptions(), (480, 640), 5000.0)
    tr.surface = given_surface(np.full((480, 640), 200.0, np.float32), surface_y)
    tr.radius = radius
    return tr


def test_prediction_in_the_bed_does_not_amplify_the_centre_scatter():
    """A disk at rest 90 px deep whose centre scatters by 0.3 px from frame to frame (a
    disk hugged by grains, few directions of its edge measured): the next frame is
    predicted within 1.4 times the scatter (the parabola fitted to the last 8 frames),
    not 4.4 times (the one through the last three, which put such a disk 3 px away)."""
    rng = np.random.default_rng(5)
    err = []
    for _ in range(400):
        tr = _tracker_over_a_bed()
        x, y = 300.0 + rng.normal(0, 0.3, 20), 420.0 + rng.normal(0, 0.3, 20)
        tr.history = [(k, x[k], y[k]) for k in range(20)]
        px, py, _ = tr._predict(20)
        err += [px - 300.0, py - 420.0]
    rms = float(np.sqrt(np.mean(np.square(err))))
    assert 0.3 < rms < 0.55, rms


def test_prediction_follows_a_free_fall_and_a_deceleration_exactly():
    """Noiseless: a free fall (3 px/frame, g) above the bed, and a disk slowing at a
    constant rate in it, are predicted exactly one and three frames on."""
    tr = _tracker_over_a_bed()
    def fall(k):
        return 300.0 + 0.1 * k, 200.0 + 3.0 * k + 0.02 * k * k

    tr.history = [(k, *fall(k)) for k in range(10)]
    for k in (10, 12):
        assert tr._predict(k)[:2] == pytest.approx(fall(k))
    tr.history = [(k, 300.0, 380.0 + 1.5 * k - 0.01 * k * k) for k in range(30)]
    assert tr._predict(31)[:2] == pytest.approx((300.0, 380.0 + 1.5 * 31 - 0.01 * 31**2))


def test_a_disk_lost_in_the_bed_is_searched_for_where_it_was_lost():
    """Lost at 0.6 px/frame 100 px deep, it is searched for within three frames' motion of
    where it was last found, however long it stays lost (its last speed carried on
    500 frames would put it 300 px on, out of the frame, and the rest of the recording
    would read as out of view)."""
    tr = _tracker_over_a_bed()
    tr.history = [(k, 300.0, 400.0 + 0.6 * k) for k in range(30)]
    yl = tr.history[-1][2]
    for k in (31, 40, 529):
        px, py, _ = tr._predict(k)
        assert px == pytest.approx(300.0) and 0.0 < py - yl <= 3 * 0.6 + 1e-9


def _blurred_disk(shape, x, y, r, length, angle, inside, outside, *, n_pos=41, ss=4):
    """A disk moving ``length`` px along ``angle`` during the exposure, drawn here
    independently of the package's renderers: ``ss`` x ``ss`` samples a pixel, the
    exposure as ``n_pos`` positions (continuous, to a fraction of a sample)."""
    h, w = shape
    off = (np.arange(ss) + 0.5) / ss - 0.5
    ys = (np.arange(h)[:, None] + off).ravel()
    xs = (np.arange(w)[:, None] + off).ravel()
    cov = np.zeros((h * ss, w * ss))
    for s in np.linspace(-0.5, 0.5, n_pos) * length:
        cov += ((xs[None, :] - x - s * np.cos(angle)) ** 2
                + (ys[:, None] - y - s * np.sin(angle)) ** 2 <= r * r)
    cov = cov.reshape(h, ss, w, ss).mean(axis=(1, 3)) / n_pos
    return (outside + (inside - outside) * cov).astype(np.float32)


@pytest.mark.parametrize("seed", range(3))
def test_edge_blur_measures_the_motion_blur(seed):
    """Random draws of blur length (0-8 px), direction, speed (1-3 times the blur),
    radius, grey levels (contrast 40 or more, either sign) and noise: the blur's length
    comes back within 0.5 px + 12% of it (noiseless within 0.15 px + 5%): the edge band
    that it sets holds a blur 2 px longer than it. A disk too small for its edge band (as
    wide as the frame's motion) is not measured."""
    from tracking.refine import edge_blur

    rng = np.random.default_rng([seed, 41])
    for i in range(8):
        length = rng.uniform(0.0, 8.0)
        angle = np.pi / 2 + rng.uniform(-0.4, 0.4) * (4.0 if i % 4 == 3 else 1.0)
        r = rng.uniform(15.0, 30.0)
        a, b = rng.uniform(0, 255, 2)
        while abs(a - b) < 40:
            a, b = rng.uniform(0, 255, 2)
        lo = max(length, 0.5)  # the blur is at most a frame's motion
        v = rng.uniform(lo, min(3.0 * lo, 2.0 * (r - 10.5)))
        n = 2 * int(r + 0.5 * v + 12)
        x, y = n / 2 + rng.uniform(-1, 1), n / 2 + rng.uniform(-1, 1)
        img = _blurred_disk((n, n), x, y, r, length, angle, a, b)
        noise = rng.uniform(0.0, 2.5) if i % 2 else 0.0
        img += rng.normal(0.0, noise, img.shape).astype(np.float32) if noise else 0.0
        l2 = edge_blur(img, x, y, r, v * np.cos(angle), v * np.sin(angle))
        tol = 0.5 + 0.12 * length if noise else 0.15 + 0.05 * length
        assert abs(np.sqrt(max(l2, 0.0)) - length) < tol, (i, length, l2, r, a - b, noise, v)
    img = _blurred_disk((60, 60), 30.0, 30.0, 8.0, 4.0, np.pi / 2, 40.0, 200.0)
    assert edge_blur(img, 30.0, 30.0, 8.0, 0.0, 12.0) is None


@pytest.mark.parametrize("seed", range(2))
def test_area_radius_of_noisy_compressed_blurred_disks(seed):
    """The area radius, where the radius is known (the tracker's), on random draws of
    radius (8-40 px), sub-pixel centre, grey levels (either sign, contrast 30 or more, 3
    noise deviations clear of 0 and 255), noise up to 12% of the contrast, JPEG quality
    40-95 in 60% of draws and blur of 0-4 px in 30%, drawn independently of the package's
    renderers: within 0.05 px in each draw (the mean of 4 frames), and 0.025 px RMS over
    them. Clipping the whole band to 0-1 biased it by -0.02 px on average (noise), the band
    unclipped by +0.02 px (compression's ringing beside the edge)."""
    cv2 = pytest.importorskip("cv2")
    from tracking.refine import band_blur

    rng = np.random.default_rng([seed, 43])
    errs = []
    for _ in range(16):
        r = rng.uniform(8.0, 40.0)
        while True:
            a, b = rng.uniform(0, 255, 2)
            noise = rng.uniform(0.0, 0.12) * abs(a - b)
            if abs(a - b) >= 30 and min(a, b) > 3 * noise and max(a, b) < 255 - 3 * noise:
                break
        q = int(rng.uniform(40, 95)) if rng.random() < 0.6 else None
        length = rng.uniform(0.0, 4.0) if rng.random() < 0.3 else 0.0
        n = 2 * int(r + 14)
        e = []
        for _ in range(4):
            x, y = n / 2 + rng.uniform(-1, 1), n / 2 + rng.uniform(-1, 1)
            img = _blurred_disk((n, n), x, y, r, length, np.pi / 2, a, b)
            img = img + rng.normal(0.0, noise, img.shape)
            if q is not None:
                _, buf = cv2.imencode(".jpg", np.clip(np.round(img), 0, 255).astype(np.uint8),
                                      [cv2.IMWRITE_JPEG_QUALITY, q])
                img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
            ref = refine_disk(img.astype(np.float32), x + 0.3, y - 0.3, r,
                              blur=band_blur(length), min_contrast=10.0,
                              noise=max(noise, 0.5))
            e.append(ref.radius - r)
        errs.append(float(np.mean(e)))
        assert abs(errs[-1]) < 0.05, (r, a, b, noise, q, length, errs[-1])
    assert np.sqrt(np.mean(np.square(errs))) < 0.025


@pytest.mark.parametrize("seed, category", [(19052, "defects"), (22, "defects"),
                                            (219, "illumination"), (31, "grains")])
def test_surface_found_with_half_the_threshold_states_how_far_the_whole_one_lies(seed,
                                                                                 category):
    """Draws of the robustness benchmark whose first frame has a grain kind near the
    threshold, so that the surface is found again with half of it. On a compressed frame
    the lower threshold also finds the ripples above the grains: held-out seed 19052
    (JPEG q59) 1.14 px high, seed 22 (q72) 0.54 px high, where the whole threshold's rows
    are 0.01 and 0.27 px deep; that was written unflagged with v0 0.68% off. Which search
    is right cannot be told from the frame, so their distance joins the row's stated
    error (with the definition's 0.5 px), and it covers the error; on uncompressed frames
    the two agree better and the lower is right (seeds 219 and 31: within 0.05 px)."""
    import dataclasses

    from tracking.artificial import random_scene

    scene = dataclasses.replace(random_scene(seed, category), n_frames=1)
    frames, truth = render_drop(scene)
    s = find_surface(frames[0].astype(np.float32))
    err = s.y_px - truth.attrs["surface_y_px"]
    assert s.threshold_spread_px > 0.1
    assert abs(err) <= np.hypot(0.5, s.threshold_spread_px)
    if scene.jpeg_quality is not None:
        assert err < -0.5  # the ripples' bias this is about is still there
    else:
        assert abs(err) < 0.1


@pytest.mark.parametrize("angle_deg, release", [(0.0, False), (2.0, False), (-2.5, True)])
def test_the_frames_before_the_first_detection_in_view_by_the_fall_are_named(angle_deg,
                                                                           release):
    # the free fall along gravity (g known), as the analysis fits it, its centre entering
    # the region's top edge (row -0.5) between frames, turned by the camera's angle; a drop
    # released above the view holds there before it (carried back past the release, the
    # parabola would come down into the view again)
    from types import SimpleNamespace

    from tracking._analysis import _unplaced_entry

    g, k0, surface_v, radius = 0.4, 40.0, 200.0, 30.0
    v0 = 12.0 if release else 16.0
    ff = SimpleNamespace(g_px_per_frame2=g, v0_px_per_frame=v0, impact_frame=k0)
    frames = np.arange(70)
    dk = np.maximum(frames, k0 - v0 / g) - k0
    v = surface_v - radius + v0 * dk + 0.5 * g * dk**2
    u = 80.0 + 0.05 * frames  # a slow drift across gravity
    t = np.radians(angle_deg)
    x, y = u * np.cos(t) + v * np.sin(t), v * np.cos(t) - u * np.sin(t)
    assert v.min() < -5 and (not release or dk[0] == dk[5])
    found = y > radius  # whole in view: the first detection
    flags = np.where(found, "ok", "not_found")
    clear = found & (frames < 36)
    unit, shape = (np.sin(t), np.cos(t)), (240, 160)
    got = _unplaced_entry(frames, x, y, found, flags, clear, ff, surface_v, radius, unit,
                          shape)
    want = frames[~found & (y >= -0.5)]
    assert 2 <= len(want) < np.argmax(found)  # some in view, some above it
    assert list(got) == list(want)
    # frames placed by the look back are not named
    flags[want[-1]] = "edge"
    got = _unplaced_entry(frames, x, y, found, flags, clear, ff, surface_v, radius, unit,
                          shape)
    assert list(got) == list(want[:-1])
