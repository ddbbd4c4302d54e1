"""The tracker on footage rasterised by matplotlib's Agg (benchmarks/agg_footage.py).

First the footage's own conventions, measured here and not taken from the renderer:
a static disk at a random sub-pixel centre and radius comes back, by this test's
intensity-weighted centroid, at its centre (pixel (row i, column j) centred at x = j,
y = i) and, by its summed coverage, with its area; the grains' coverage likewise, and the
surface row's definition against a row of grains; and, before any score, a drop with no
bed and no defect whose v0 and impact the tracker must give to 0.05% and 0.05 frame
(the truth's impact instant and surface row). Then a fixed sample of the
benchmark's random draws, chosen by a rule that looks only at their size (the first
three seeds from 1000 whose frame is at most 480 x 400 px and whose clip is at most 250
frames), tracked and judged as the benchmark does: none may be wrong and unflagged, and
each is held to what it was measured to achieve, with margins.
"""

from __future__ import annotations

import math
import re
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import agg_footage as af  # noqa: E402

from tracking import TrackOptions, track_frames  # noqa: E402


def _centroid(img):
    """Intensity-weighted centroid ``(x, y)`` and total weight of an image, with the
    centre of pixel (row i, column j) at x = j, y = i."""
    yy, xx = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    w = img.astype(float)
    return (w * xx).sum() / w.sum(), (w * yy).sum() / w.sum(), w.sum()


@pytest.mark.parametrize("seed", range(4))
def test_disk_stamp_centre_and_area(seed):
    """Agg's coverage of the projectile's polygon: the centroid within 0.005 px (it comes
    within 0.002 px), the summed coverage pi r^2 within 0.2% (within 0.1%)."""
    rng = np.random.default_rng([seed, 77])
    r = float(rng.uniform(12, 70))
    x, y = rng.uniform(0, 1, 2) + [150.0, 140.0]
    stamp = af.DiskStamp(r)
    x0, y0, cov = stamp.coverage(x, y)
    cx, cy, area = _centroid(cov)
    assert abs(cx + x0 - x) < 0.005 and abs(cy + y0 - y) < 0.005
    assert area == pytest.approx(math.pi * r * r, rel=0.002)


def test_grain_coverage_centre_and_area():
    """The grains' PathCollection: each grain's coverage gives its centre and area."""
    rng = np.random.default_rng(5)
    xy = np.array([[30.0, 30.0], [90.0, 40.0], [50.0, 95.0]]) + rng.uniform(0, 1, (3, 2))
    radius = np.array([4.2, 9.7, 17.3])
    large = np.array([False, True, True])
    small, big = af.grain_coverage(0, 0, 130, 130, xy, radius, large, (64, 256))
    cov = small + big
    assert small[:60, :60].sum() == pytest.approx(cov[:60, :60].sum())
    for (x, y), r in zip(xy, radius):
        win = np.zeros_like(cov)
        sl = (slice(int(y - r - 2), int(y + r + 3)), slice(int(x - r - 2), int(x + r + 3)))
        win[sl] = cov[sl]
        cx, cy, area = _centroid(win)
        assert abs(cx - x) < 0.02 and abs(cy - y) < 0.02
        assert area == pytest.approx(math.pi * r * r, rel=0.01)


@pytest.mark.parametrize("seed", [3, 11])
def test_filmed_static_disk(seed):
    """A whole frame as :func:`agg_footage.render_drop` films it (no bed, no defect, 8
    bits, the projectile held at rest before its release): the centroid of
    ``level - backdrop`` is the truth's centre within 0.02 px, and its sum the disk's
    area times the contrast within 1%."""
    rng = np.random.default_rng([seed, 78])
    d = af.draw(seed)
    d = replace(d, bed=False, noise=0.0, exposure=0.0, n_sub=1, jpeg_quality=None,
                bit_depth=8, vignetting=0.0, gradient_x=0.0, gradient_y=0.0, flicker=0.0,
                rotation_deg=0.0, width=320, height=300, px_per_cm=float(rng.uniform(6, 14)),
                v0_m_s=float(rng.uniform(0.5, 0.8)), surface_row=float(rng.uniform(250, 260)),
                x_drop=float(rng.uniform(150, 170)), backdrop=200.0, projectile_level=40.0)
    d = replace(d, t_first_s=-d.v0_m_s / af.G_M_S2 - 0.002, n_frames=1)
    frames, truth, info = af.render_drop(d)
    diff = d.backdrop - frames[0].astype(float)
    cx, cy, total = _centroid(diff)
    assert abs(cx - truth["x_px"][0]) < 0.02 and abs(cy - truth["y_px"][0]) < 0.02
    contrast = d.backdrop - d.projectile_level
    assert total / contrast == pytest.approx(math.pi * d.radius**2, rel=0.01)
    # the impact's truth: the bottom at rest lies v0^2 / 2g above the surface row
    fall = (d.v0_m_s**2 / (2 * af.G_M_S2)) / d.m_per_px
    assert truth["y_px"][0] + d.radius == pytest.approx(d.surface_row - fall, abs=1e-9)


def test_surface_row_definition():
    """A level row of touching grains (tops at row 50) and one grain over them whose
    top stands 5.3 px higher: the surface row is the mean of each column's first grain
    (the least row of any disk in the column ``x = j``), a continuous row."""
    r = 6.0
    x = np.arange(0.0, 121.0, 2 * r)
    xy = np.column_stack([np.append(x, 60.4), np.append(np.full(len(x), 56.0), 50.7)])
    radius = np.append(np.full(len(x), r), 6.0)
    row, tops = af.surface_row(xy, radius, 121)
    j = np.arange(121.0)
    u = (j + r) % (2 * r) - r  # offset from the nearest grain of the row
    expected = 56.0 - np.sqrt(r * r - u * u)
    over = np.abs(j - 60.4) <= 6.0
    expected[over] = np.minimum(expected[over], 50.7 - np.sqrt(36.0 - (j[over] - 60.4) ** 2))
    np.testing.assert_allclose(tops, expected, atol=1e-12)
    assert row == pytest.approx(expected.mean())
    assert expected.min() == pytest.approx(50.7 - np.sqrt(36.0 - 0.4**2))


def _sample():
    out = []
    for seed in range(1000, 1400):
        d = af.draw(seed)
        if d.width * d.height <= 480 * 400 and d.n_frames <= 250:
            out.append(seed)
        if len(out) == 3:
            return out
    raise AssertionError("no small draws")  # pragma: no cover


SAMPLE = _sample()

# What each sampled draw was measured to give (the benchmark's judge) with the tracker at
# 31bd9df (tracking/*.py sha1 9afac950a5c1); asserted with margins.
MEASURED = {
    # 368 x 456, 10 px/cm, 935 fps, v0 1.87 m/s from rest, a bed, no defect (12 bits)
    1044: dict(outcome="meets all", rms=0.0239, v0=-0.00016, impact=-0.031, scale=0.00003),
    # 528 x 280, 19.1 px/cm, 2726 fps, 2.80 m/s entering, a bed, turned 2.4 deg, noise
    1099: dict(outcome="meets all", rms=0.0177, v0=-0.00002, impact=0.021, scale=-0.00001),
    # 336 x 416, 21.6 px/cm, 1392 fps, 0.53 m/s from rest, grains 21-26 px across seen over
    # 13 grain widths: meets all (with three warnings). At 895b515, before 31bd9df's change
    # to the bed's coarse row, its surface was found 0.77 px deep: v0 +1.21%, the impact
    # 0.92 frame late, flagged.
    1115: dict(outcome="meets all", rms=0.0130, v0=-0.00039, impact=-0.030, scale=-0.00002),
}


def _track(frames, drop, **kw):
    if drop.bit_depth == 12:  # as the camera's file gives it to the tracker
        frames = frames.astype(np.float32) * np.float32(255 / 4095)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return track_frames(frames, TrackOptions(fps=drop.fps, diameter_m=af.DIAMETER_M, **kw))


def test_truth_of_a_clean_drop():
    """The truth's impact and v0 before anything is scored: sampled draw 1099's drop
    (528 x 280, 19.1 px/cm, 2726 fps, 2.80 m/s, turned 2.4 degrees, 12 bits) filmed
    with no bed and no defect, the surface row given as a user would give it:
    the tracker's v0 within 0.05% of the truth's, its impact within 0.05 frame and its scale
    within 0.05% (measured: +0.0015%, -0.0007 frame, +0.0015%). A pixel convention, a
    surface row or an instant of impact off would show here first."""
    d = replace(af.draw(1099), bed=False, noise=0.0, exposure=0.0, n_sub=1,
                jpeg_quality=None, vignetting=0.0, gradient_x=0.0, gradient_y=0.0,
                flicker=0.0)
    frames, truth, info = af.render_drop(d)
    r = _track(frames, d, surface_y_px=info["surface_y_px"])
    assert r.ok and not r.warnings, (r.reason, r.warnings)
    m = r.meta
    assert abs(m["v0_m_s"] / d.v0_m_s - 1) < 0.0005
    assert abs(m["impact_frame"] - info["impact_frame"]) < 0.05
    assert abs(m["m_per_px"] / d.m_per_px - 1) < 0.0005
    assert m["rotation"]["angle_deg"] == pytest.approx(d.rotation_deg, abs=0.05)


@pytest.mark.parametrize("seed", SAMPLE)
def test_sampled_draw(seed):
    assert SAMPLE == sorted(MEASURED), "the sample rule picked other seeds"
    drop = af.draw(seed)
    frames, truth, info = af.render_drop(drop)
    result = _track(frames, drop, **({} if drop.bed else {"surface_y_px": info["surface_y_px"]}))
    r = af.judge(result, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                 v0=drop.v0_m_s, impact_frame=info["impact_frame"], m_per_px=drop.m_per_px,
                 fps=drop.fps, target=drop.target)
    got = af.outcome(r)
    assert got != "wrong, unflagged", r
    # gravity's direction and the surface's tilt agree on these (within their errors)
    assert not any("rests on gravity's direction" in w for w in result.warnings), result.warnings
    want = MEASURED[seed]
    assert got == want["outcome"], r
    assert r["tracked"] >= 0.99
    assert r["rms_px"] <= max(1.5 * want["rms"], want["rms"] + 0.01)
    assert r["v0_rel"] == pytest.approx(want["v0"], abs=0.001)
    assert r["impact_frames"] == pytest.approx(want["impact"], abs=0.1)
    assert r["scale_rel"] == pytest.approx(want["scale"], abs=0.0005)


# Beds of coarse grains (11-20 px in radius, a third of the projectile across), poured and
# scraped: the surface row the code at 443487b found on their first frames, px deep. The
# search for the columns' tops began below their highest grains, whose columns were
# dropped (the line fitted to 71-90% of the columns); on 137, turned 1.3 degrees, the high
# side's grains reached into the backdrop's band, whose change down the columns was then
# theirs, and the top layer's light grains were taken for the backdrop.
COARSE_BEFORE = {15: 6.18, 19: 2.06, 78: 5.07, 124: 1.73, 183: 3.19, 137: 12.49}


@pytest.mark.parametrize("seed", sorted(COARSE_BEFORE))
def test_surface_of_coarse_beds(seed):
    from tracking import find_surface

    drop = replace(af.draw(seed), n_frames=1)
    frames, _, info = af.render_drop(drop)
    frame = frames[0].astype(np.float32)
    if drop.bit_depth == 12:
        frame *= np.float32(255 / 4095)
    s = find_surface(frame)
    assert s.ok, s.reason
    assert s.roughness_px > 8.0  # the draws are what they were chosen for
    err = s.row_at((frame.shape[1] - 1) / 2) - info["surface_y_px"]
    assert abs(err) < 0.3, (err, COARSE_BEFORE[seed], s.describe())


def test_slow_drop_hanging_just_above_a_coarse_bed():
    """Seed 137: released from rest 32 px above a bed of grains 11 px rough (the surface
    line): within three roughnesses of it, where a first detection was searched for. The
    code before stopped ("not found in any of the 63 frames")."""
    drop = af.draw(137)
    frames, truth, info = af.render_drop(drop)
    assert drop.start == "rest" and drop.v0_m_s < 0.6
    result = _track(frames, drop)
    r = af.judge(result, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                 v0=drop.v0_m_s, impact_frame=info["impact_frame"], m_per_px=drop.m_per_px,
                 fps=drop.fps, target=drop.target)
    assert af.outcome(r) == "meets all", r
    assert abs(r["v0_rel"]) < 0.002 and abs(r["impact_frames"]) < 0.2, r


def test_gravity_from_a_short_fall_is_taken_from_its_path():
    """Seed 230 (1128 x 240 at 23 px/cm and 9491 fps, turned 1.0 degree): over the 95
    frames of free fall the parabola departs from uniform motion by a third of a pixel,
    and the acceleration's direction came out 0.27 degree off, stated to 0.10 from the
    fits' residuals; used, over the 250 px from the surface line's centre, through which
    the depth is measured along gravity, it put the impact 2.2 frames early (a tolerance
    of 2.03, flagged only by the surface line's tilt disagreeing). With a smooth bias of
    the positions allowed for, the acceleration's direction is known only to a degree; the
    path's is used, and the impact meets its target."""
    drop = af.draw(230)
    frames, truth, info = af.render_drop(drop)
    result = _track(frames, drop)
    assert result.ok, result.reason
    rot = result.meta["rotation"]
    assert rot["source"] == "path" and rot["acceleration_err_deg"] > 0.25, rot
    assert abs(rot["angle_deg"] - drop.rotation_deg) < 2 * rot["angle_err_deg"], rot
    assert not any("rests on gravity's direction" in w for w in result.warnings)
    r = af.judge(result, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                 v0=drop.v0_m_s, impact_frame=info["impact_frame"], m_per_px=drop.m_per_px,
                 fps=drop.fps, target=drop.target)
    assert af.outcome(r) == "meets all", r
    # given the camera's angle, the same
    given = _track(frames, drop, rotation_deg=drop.rotation_deg)
    assert abs(given.meta["impact_frame"] - result.meta["impact_frame"]) < 0.1


def test_gravity_from_a_noisy_fall_holds_the_noise_as_a_bias():
    """Held-out seed 3221 (1016 x 576 at 16 px/cm and 7599 fps, no bed, 12 bits with
    noise, turned 2.0 degrees): the centre scatters by 0.02 px a frame in x, and over
    319 frames the parabola departs from uniform motion by 3.5 px. The acceleration's
    direction came out 0.39 degree off, stated to 0.10 (its bias taken as 0.005 px),
    and through the 200 px lever put the impact 2.45 frames late against a tolerance of
    1.8, written with nothing said. With the scatter taken as a bias too it is stated to
    0.35, the path's direction is used, and the impact meets its target."""
    drop = af.draw(3221)
    frames, truth, info = af.render_drop(drop)
    assert not drop.bed and drop.noise > 3
    result = _track(frames, drop, surface_y_px=info["surface_y_px"])
    assert result.ok, result.reason
    rot = result.meta["rotation"]
    assert rot["source"] == "path" and rot["acceleration_err_deg"] > 0.25, rot
    assert abs(rot["angle_deg"] - drop.rotation_deg) < 2 * rot["angle_err_deg"], rot
    r = af.judge(result, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                 v0=drop.v0_m_s, impact_frame=info["impact_frame"], m_per_px=drop.m_per_px,
                 fps=drop.fps, target=drop.target)
    assert af.outcome(r) == "meets all", r


def test_free_fall_clearance_from_the_grains_under_the_disk():
    """Seed 1169 (30 px/cm, 8122 fps, a disk 132 px across falling 0.77 px a frame onto a
    bed 9.1 px rough): counted clear of the bed by twice the roughness, 8 frames of free
    fall, g = 65.9 +- 11.9 m/s^2, and the run stopped blaming the recording rate. The
    grains under the disk leave it clear to within 10.7 px of the line."""
    drop = af.draw(1169)
    frames, truth, info = af.render_drop(drop)
    result = _track(frames, drop)
    r = af.judge(result, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                 v0=drop.v0_m_s, impact_frame=info["impact_frame"], m_per_px=drop.m_per_px,
                 fps=drop.fps, target=drop.target)
    assert af.outcome(r) == "meets all", r
    m = result.meta
    assert m["surface_roughness_px"] > 8.0
    assert 4.0 < m["free_fall_clearance_px"] < 2 * m["surface_roughness_px"] - 4.0
    assert abs(m["g_fit_m_s2"] - 9.81) < 3 * m["g_fit_err_m_s2"]


def test_a_disk_whole_only_near_a_coarse_bed_is_followed():
    """Seed 1195: a disk 117 px across entering a frame 256 rows tall over a bed 12 px
    rough is whole in view only within twice the roughness of the surface line, where no
    first detection was searched for: lost from the frame it came whole (28) on, the run
    stopped for want of a scale. Found above the grains' own tops, it is followed to
    within 0.02 px; with 3 frames of free fall whole and clear of the grains, before
    the impact at frame 36, the run stops and says so."""
    drop = af.draw(1195)
    frames, truth, info = af.render_drop(drop)
    result = _track(frames, drop)
    assert not result.ok
    assert re.search(r"only \d tracked frames of free fall", result.reason), result.reason
    pos = result.positions.merge(truth, on="frame", suffixes=("", "_true"))
    whole = pos[(pos["frame"] >= 28) & (pos["frame"] <= 40)]
    assert whole["found"].all() and (whole["flag"] == "ok").all()
    err = np.hypot(whole["x_px"] - whole["x_px_true"], whole["y_px"] - whole["y_px_true"])
    assert err.max() < 0.05, err.max()


def test_the_impacts_error_holds_gravitys_direction():
    """Seed 29 (1224 x 272, no bed, the surface row given, turned 0.64 degree): the depth
    is taken along gravity from the surface line's centre, 300-odd px from where the
    projectile comes down. The code before 747e8a8 left gravity's direction out of the
    impact's error: 0.31 frame off, quoted to 0.002. Its direction from the acceleration
    was then 0.09 degree off; from the path, used now that the acceleration's error holds
    the positions' smooth bias, it is 0.01 degree off. Both the direction and the impact
    lie within twice their stated errors, and the lever's part is the direction's error
    times that lever arm."""
    drop = af.draw(29)
    frames, truth, info = af.render_drop(drop)
    assert not drop.bed and abs(drop.rotation_deg) > 0.5
    result = _track(frames, drop, surface_y_px=info["surface_y_px"])
    assert result.ok, result.reason
    m = result.meta
    rot = m["rotation"]
    assert abs(rot["angle_deg"] - drop.rotation_deg) < 2 * rot["angle_err_deg"], rot
    off = m["impact_frame"] - info["impact_frame"]
    assert abs(off) < 2 * m["impact_frame_err"], (off, m["impact_frame_err"])
    lever = m["depth_errors"]["gravity_lever_px"]
    arm = abs(truth["x_px"].to_numpy()[round(info["impact_frame"])] - (drop.width - 1) / 2)
    assert lever == pytest.approx(arm * math.radians(rot["angle_err_deg"]), rel=0.05)


def test_a_short_fall_whose_g_misses_names_a_bias_of_the_centre_too():
    """Held-out seed 4042: a disk 78 px across entering a frame 312 rows tall at 896 fps,
    blurred over 0.77 of each frame; over the 12 frames of free fall its parabola departs
    from uniform motion by 0.3 px, its centres are 0.05 px off and bending, and g comes
    out 20% low at the right rate. The run stops (g cannot check the rate), and the reason
    names, beside the rate that would give 9.81 m/s^2, the bias of the centre that would
    give this g."""
    drop = af.draw(4042)
    frames, truth, info = af.render_drop(drop)
    result = _track(frames, drop, surface_y_px=info["surface_y_px"])
    assert not result.ok
    assert "would give 9.81" in result.reason, result.reason
    m = re.search(r"departs from uniform motion by only ([0-9.]+) px, and a bias of "
                  r"([0-9.]+) px", result.reason)
    assert m, result.reason
    assert 0.2 < float(m[1]) < 0.5 and 0.03 < float(m[2]) < 0.1
