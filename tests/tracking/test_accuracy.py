"""Accuracy against rendered footage with a known path (the targets of the tracking docs)."""

import numpy as np
import pytest

from tracking import render_drop, track_frames


def _impact_tolerance(truth):
    """Half a frame, or one pixel of surface at the impact speed, whichever is longer."""
    v_px_per_frame = truth.attrs["v0_m_s"] / truth.attrs["m_per_px"] / truth.attrs["fps"]
    return max(0.5, 1.0 / v_px_per_frame)


def test_clean_footage_centre_within_0_1_px(small, centre_rms):
    frames, truth = render_drop(small, grains=False, ejecta=0)
    r = track_frames(frames, fps=small.fps, surface_y_px=truth.attrs["surface_y_px"])
    assert r.ok, r.reason
    d = r.trajectory.data
    assert d["found"].all()
    assert centre_rms(d, truth) <= 0.1
    # scale from the projectile's own diameter
    assert r.meta["m_per_px"] == pytest.approx(truth.attrs["m_per_px"], rel=0.003)


@pytest.mark.parametrize("case", ["grains_dark", "grains_bright"])
def test_among_grains_ejecta_and_closing_crater(case, request, small, centre_rms):
    frames, truth = request.getfixturevalue(case)
    r = track_frames(frames, fps=small.fps)
    assert r.ok, r.reason
    d, m = r.trajectory.data, r.meta
    in_view = truth["in_view"].to_numpy()
    assert d["found"].to_numpy()[in_view].mean() >= 0.99
    # frames where the disk is cut by the top edge are among those tracked
    edge = truth["at_edge"].to_numpy() & in_view
    assert edge.sum() >= 2 and d["found"].to_numpy()[edge].all()
    assert centre_rms(d, truth) <= 0.15
    assert m["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    assert abs(m["impact_frame"] - truth.attrs["impact_frame"]) <= _impact_tolerance(truth)
    assert m["m_per_px"] == pytest.approx(truth.attrs["m_per_px"], rel=0.003)
    assert m["g_fit_m_s2"] == pytest.approx(9.81, rel=0.05)
    assert m["polarity"] == ("dark" if case == "grains_dark" else "bright")
    # sharp frames: the exposure measured from the free fall's edges is a small share
    assert m["exposure_frames"] >= 3 and m["exposure_share"] < 0.2
    # depth of the bottom below the true surface, against the known path
    ok = d["found"].to_numpy() & ~truth["at_edge"].to_numpy()
    err_m = d["y_m"].to_numpy()[ok] - truth["y_m"].to_numpy()[ok]
    assert np.sqrt(np.mean(err_m**2)) < 1.0 * truth.attrs["m_per_px"]


def test_blur_noise_compression_within_0_3_px(defects, small, centre_rms):
    frames, truth = defects
    r = track_frames(frames, fps=small.fps)
    assert r.ok, r.reason
    d = r.trajectory.data
    assert d["found"].to_numpy()[truth["in_view"].to_numpy()].mean() >= 0.99
    assert centre_rms(d, truth) <= 0.3
    # the shutter open the whole frame, drawn as 4 positions: a box of sqrt(15/16) the motion
    assert r.meta["exposure_share"] == pytest.approx(np.sqrt(15 / 16), abs=0.15)
    assert r.meta["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    assert abs(r.meta["impact_frame"] - truth.attrs["impact_frame"]) <= _impact_tolerance(truth)
    assert r.meta["m_per_px"] == pytest.approx(truth.attrs["m_per_px"], rel=0.003)


def test_deceleration_after_impact_is_the_papers(grains_bright, small):
    """v and a from Savitzky-Golay follow a = alpha v0 g after impact, g before."""
    frames, truth = grains_bright
    r = track_frames(frames, fps=small.fps, savgol_window=21)
    d = r.trajectory.data
    t = d["t_s"].to_numpy()
    post = (t > 0.015) & (t < 0.07)
    pre = (t < -0.008) & (t > -0.025)
    a_true = -small.deceleration_m_s2
    assert np.nanmedian(d["a_m_s2"][post]) == pytest.approx(a_true, rel=0.1)
    assert np.nanmedian(d["a_m_s2"][pre]) == pytest.approx(9.81, rel=0.1)
    v_true = small.velocity_m_s(t[post])
    assert np.nanmax(np.abs(d["v_m_s"].to_numpy()[post] - v_true)) < 0.03


@pytest.mark.parametrize("level", [5.0, 230.0])
def test_a_painted_stripe_across_the_disk_keeps_the_scale(level):
    """A stripe through the centre reaches the edge at two places: there the edge band
    mixes the stripe's grey, and those directions (2 of 48 in every frame) have no
    measure. The disk's radius, the scale, is still measured in the free fall: before,
    a frame counted toward it only with 98% of its edge measured, and the 4 striped
    draws of the robustness benchmark at 8-30 px/cm all stopped without a scale."""
    frames, truth = render_drop(width_px=320, height_px=300, px_per_cm=10.0, n_frames=120,
                                surface_y_px=200, x_px=160.4, t_first_s=-0.05, ejecta=0,
                                marker="stripe", marker_level=level, levels=(124, 20, 64, 66),
                                seed=4)
    r = track_frames(frames, fps=1000)
    assert r.ok, r.reason
    assert r.meta["m_per_px"] == pytest.approx(truth.attrs["m_per_px"], rel=3e-3)
    assert r.meta["v0_m_s"] == pytest.approx(2.38, rel=5e-3)


@pytest.mark.parametrize("seed", [1, 2])
def test_a_blurred_disk_entering_through_the_top_is_refined_with_its_blur(seed):
    """A disk 110 px across entering through the frame's top at 12.6 px a frame, its
    shutter open 74% of the frame (9 px of blur), noise and JPEG: until it is whole in view
    it is found afresh in each frame, and those frames were refined as if sharp (and again,
    once the radius settled, as if sharp): only the lower edge in view, its blur moved the
    disk 1.5-2.5 px up, 0.6 px RMS over the clip with nothing said (found on footage drawn
    by matplotlib's Agg, benchmarks/agg_footage.py seed 214). They are refined with the
    blur of the speed between the frames found before and after them."""
    from tracking import DropScene

    scene = DropScene(width_px=440, height_px=600, px_per_cm=24.8, fps=748.0, v0_m_s=3.8,
                      t_first_s=-0.042, n_frames=60, surface_y_px=362.0, x_px=169.2,
                      grains=False, exposure=0.74, n_sub=16, noise=3.7, jpeg_quality=77,
                      seed=seed)
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps, surface_y_px=truth.attrs["surface_y_px"])
    assert r.ok, r.reason
    d = r.trajectory.data
    found = d["found"].to_numpy()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    entering = found & truth["at_edge"].to_numpy() & (truth["y_px"].to_numpy() < 100)
    assert entering.sum() >= 5 and err[entering].max() < 0.15, err[entering]
    assert np.sqrt(np.mean(err[found] ** 2)) < 0.06


@pytest.mark.parametrize("seed", [1, 2])
def test_a_short_exposure_is_measured_where_the_default_band_hides_the_edge(seed):
    """A shutter open a fifth of the frame, 5-6 px of motion a frame, noise and JPEG at
    quality 58, the disk entering through the frame's top. Until the blur is measured the
    edge band is as wide as a whole frame's motion, and the compression's ringing in it
    left 60-70% of the edge with a measure: no frame of the free fall was clean enough
    (90%) to measure the blur, or the radius, from. The radius never settled, and the
    frames of the entering disk, refined with the detection's guess of its size, came out
    1.8-2.4 px off in their row (held-out seed 16166: 0.52 px RMS). The blur is measured
    where half the edge has a measure, and frames refined with a guessed size are refined
    again at the end of the pass if the size never settled."""
    from tracking import DropScene

    scene = DropScene(width_px=480, height_px=360, px_per_cm=20.0, fps=700.0, v0_m_s=2.0,
                      t_first_s=-0.06, n_frames=80, surface_y_px=250.0, x_px=240.3,
                      levels=(126.7, 71.7, 150.5, 232.9), exposure=0.2, n_sub=2, noise=1.4,
                      jpeg_quality=58, packing="disordered", seed=seed)
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    assert r.meta["exposure_share"] == pytest.approx(0.2, abs=0.05)
    d = r.trajectory.data
    found = d["found"].to_numpy()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    entering = found & truth["at_edge"].to_numpy() & (truth["y_px"].to_numpy() < 100)
    assert entering.sum() >= 8 and err[entering].max() < 0.1
    # among the grains, under JPEG at 58, single frames scatter by up to 0.22 px with the
    # search started a little elsewhere (0.05 px RMS over the clip, against the 0.3 px
    # target with compression)
    assert err[found].max() < 0.25
