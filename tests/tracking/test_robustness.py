"""A fixed sample of the robustness benchmark's random draws: one per category.

benchmarks/robustness_tracking.py runs hundreds of draws; here each category
of :func:`tracking.random_scene` contributes one, chosen by a rule that looks
only at its size (the first seed from 1000 + 100 i whose frame is at most
320 x 240 px, with at most 120 frames, to keep the suite fast), never at how
it tracks. Every draw must end with a trajectory that meets the targets, or
be flagged or stopped with a reason: never a trajectory that misses a target
with nothing flagged. Where a sampled draw misses a target, the test that
says so is marked as a known failure with the numbers measured, so the
suite shows it rather than hides it.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from granimpact.errors import InputError
from tracking import TrackOptions, _tracker, refine_disk, render_drop, track_frames
from tracking.artificial import CATEGORIES, DropScene, random_scene

TARGET_RMS = {"clean": 0.1, "grains": 0.15, "defects": 0.3}
MAX_FRAMES = 120


def _pick(category):
    base = 1000 + 100 * CATEGORIES.index(category)
    for seed in range(base, base + 100):
        s = random_scene(seed, category, max_frames=MAX_FRAMES)
        if s.width_px * s.height_px <= 320 * 240 and s.n_frames <= MAX_FRAMES:
            return s
    raise AssertionError(f"no small draw in {category}")  # pragma: no cover


def _target(scene):
    if scene.noise > 0 or scene.exposure > 0 or scene.jpeg_quality is not None:
        return TARGET_RMS["defects"]
    return TARGET_RMS["grains"] if scene.grains else TARGET_RMS["clean"]


@pytest.fixture(scope="module", params=CATEGORIES)
def draw(request):
    scene = _pick(request.param)
    frames, truth = render_drop(scene)
    if scene.bit_depth == 12:
        frames = frames.astype(np.float32) * np.float32(255 / 4095)
    a = truth.attrs
    opts = TrackOptions(fps=scene.fps, **({} if scene.grains else
                                          {"surface_y_px": a["surface_y_px"]}))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = track_frames(frames, opts)
    except InputError as exc:  # a stop with a reason is an allowed outcome
        result = exc
    return request.param, scene, truth, result


def _tracked(scene):
    """The truth of a draw rendered, and its tracking with no hint but the recording rate."""
    frames, truth = render_drop(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return truth, track_frames(frames, TrackOptions(fps=scene.fps))


def _misses(scene, truth, result):
    """The targets a written trajectory misses, with the measured values."""
    a = truth.attrs
    d = result.trajectory.data
    m = result.meta
    found = d["found"].to_numpy() & np.isfinite(d["x_px"].to_numpy())
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    rms = float(np.sqrt(np.mean(err[found] ** 2)))
    in_view = truth["in_view"].to_numpy()
    v_px = a["v0_m_s"] / a["m_per_px"] / a["fps"]
    out = {}
    if rms > _target(scene):
        out["centre RMS px"] = rms
    if found[in_view].mean() < 0.99:
        out["tracked"] = float(found[in_view].mean())
    if abs(m["v0_m_s"] / a["v0_m_s"] - 1) > 0.005:
        out["v0 error"] = m["v0_m_s"] / a["v0_m_s"] - 1
    if abs(m["impact_frame"] - a["impact_frame"]) > max(0.5, 1.0 / v_px):
        out["impact frames"] = m["impact_frame"] - a["impact_frame"]
    if abs(m["m_per_px"] / a["m_per_px"] - 1) > 0.003:
        out["scale error"] = m["m_per_px"] / a["m_per_px"] - 1
    return out


def test_never_a_wrong_trajectory_without_a_flag(draw):
    category, scene, truth, result = draw
    if isinstance(result, InputError):
        assert len(str(result).splitlines()) == 1
        return
    if not result.ok:
        assert result.reason and result.positions is not None
        return
    misses = _misses(scene, truth, result)
    assert not misses or result.flagged, (category, misses)


# Sampled draws measured to miss a target (flagged, so the test above holds), by category,
# with the numbers; none now (seed 1100 of the grains, 6 px/cm, missed with 0.23 px RMS
# until the edge band was narrowed). The benchmark's table in docs/tracking-accuracy.md has
# the rates over many draws.
KNOWN: dict[str, str] = {}


def test_meets_every_target(draw, request):
    category, scene, truth, result = draw
    if category in KNOWN:
        request.applymarker(pytest.mark.xfail(strict=True, reason=KNOWN[category]))
    assert not isinstance(result, InputError), str(result)
    assert result.ok, result.reason
    assert not _misses(scene, truth, result)


def test_an_edge_read_among_grains_is_set_aside_and_the_area_still_shows_it():
    """Seed 133: a bright projectile over dark grains and a mid-grey backdrop at 30 px/cm.

    The backdrop seen in the thin gaps between the disk and the grains touching it
    is read as part of its edge there, which moved the centroid steadily (0.2 px
    RMS after impact) without scattering. Those directions are off the circle of
    the free fall's radius that the two-level directions agree on, so they are set
    aside: the centre is now within 0.01 px RMS after impact. The area radius
    still counts them (it is how the radius is measured), so the area check still
    warns here (0.17 px): it no longer means the centre is off, only that the edge
    read more than the disk among the grains. A clean draw passes the area check.
    """
    truth, r = _tracked(random_scene(133, "grains"))
    d = r.trajectory.data
    after = (d["t_s"] > 0.005).to_numpy() & d["found"].to_numpy()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()[after]
    assert np.sqrt(np.mean(err**2)) < 0.05 < TARGET_RMS["grains"]
    assert r.meta["checks"]["precision"]["passed"]
    area = r.meta["checks"]["area"]
    assert not area["passed"] and area["value_px"] > 0.05
    assert any("area radius" in w for w in r.warnings)

    clean = random_scene(0, "clean")
    frames, truth = render_drop(clean)
    r = track_frames(frames, TrackOptions(fps=clean.fps,
                                          surface_y_px=truth.attrs["surface_y_px"]))
    assert r.meta["checks"]["area"]["passed"], r.meta["checks"]["area"]


def test_a_grain_a_little_beyond_the_projectiles_grey_is_no_mix_of_its_edge():
    """Seed 211, frame 208: deep in the bed at 6 px/cm, a projectile of grey 147 among
    grains of 134 and 205 on a backdrop of 239.

    Where a grain of 134 touches the disk in a direction whose surroundings are the
    light grains, its pixels in the edge band lie 22% of that edge's contrast beyond
    the projectile's level: no mix of the two. The tracker's smallest usable contrast
    (a fifth of the projectile's 92 grey levels against the backdrop) once stood for
    the frame's noise in that test, which let them pass for coverage: in the edge band
    widened by 0.5 px each way (the band of before, and the one for 1.5 px of motion
    blur) the centre is 0.24 px off that way, 0.12 px without; the frame's own noise
    (nil here; 1.25 grey levels at least, for the rounding) sets those directions
    aside. The band of a sharp frame, 1 px beyond the circle, takes in little of that
    grain: within 0.15 px either way.
    """
    draw = random_scene(211, "grains")
    frames, truth = render_drop(draw, n_frames=209)
    k = 208
    x, y = truth["x_px"][k], truth["y_px"][k]
    frame = frames[k].astype(np.float32)
    r = truth.attrs["radius_px"]
    for dx, dy in [(0.6, 0.4), (-0.5, 0.3), (0.0, -0.6)]:
        for blur in (0.0, 0.5):
            ref = refine_disk(frame, x + dx, y + dy, r, blur=blur, min_contrast=0.2 * 92,
                              noise=0.0)
            assert np.hypot(ref.x - x, ref.y - y) < 0.15
        ref = refine_disk(frame, x + dx, y + dy, r, blur=0.0, min_contrast=0.2 * 92)
        assert np.hypot(ref.x - x, ref.y - y) < 0.15
    old = refine_disk(frame, x + 0.6, y + 0.4, r, blur=0.5, min_contrast=0.2 * 92)
    assert np.hypot(old.x - x, old.y - y) > 0.2


def test_a_disk_leaving_through_a_vignetted_corner_is_followed_to_the_edge():
    """Seed 8081 (illumination): 320 x 240 px, 27% vignetting, a projectile 28 grey levels
    lighter than the backdrop, 66 px across, going out through the frame's bottom.

    Its template was learned only where the disk was whole; leaving through the darkened
    corner, the part in view grew up to 14% (30 grey levels) darker than it, where the
    match allows an RMS difference of 40% of the 28 levels' contrast: its 9 last in-view
    frames were lost, every one of them refined to within 0.05 px. The template goes on
    learning from the part in view.
    """
    truth, r = _tracked(random_scene(8081, "illumination"))
    d = r.trajectory.data
    in_view = truth["in_view"].to_numpy()
    found = d["found"].to_numpy()
    assert found[in_view].all(), np.flatnonzero(in_view & ~found)
    cut = in_view & truth["at_edge"].to_numpy()
    assert cut.sum() >= 9
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()[cut]
    assert err.max() < 0.15, err


def test_a_disk_entering_a_frame_lit_unevenly_is_placed_as_it_enters():
    """Held-out seed 29015 (illumination): 800 x 600 px at 26 px/cm, a projectile 116 px
    across, the brightest thing in view, entering through the frame's top and leaving
    through its bottom, under a top-to-bottom gradient of 29% and vignetting of 14%.

    The frames before the first detection are looked back on once the pass is done; they
    were matched against the appearance learned last, at the frame's other end under other
    light, which scores the disk entering 0.48 against the 0.6 asked for (the view first
    learned scores it 0.89): the frame whose centre had just entered the view (0.1 px
    inside its top) was left out, 98.1% of the in-view frames with nothing said.
    """
    truth, r = _tracked(random_scene(29015, "illumination"))
    d = r.trajectory.data
    in_view = truth["in_view"].to_numpy()
    found = d["found"].to_numpy()
    assert found[in_view].all(), np.flatnonzero(in_view & ~found)
    entering = found & truth["at_edge"].to_numpy() & (truth["y_px"].to_numpy() < 100)
    assert entering.sum() >= 5
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    assert err[entering].max() < 0.05, err[entering]
    assert r.meta["checks"]["entry"]["passed"]


@pytest.mark.parametrize("seed", [1, 2])
def test_a_column_the_edge_hardly_holds_is_fitted_with_its_neighbours(seed, monkeypatch):
    """A projectile of the grains' own grey (114.5, between grains of 112 and 117).

    Deep in the bed its column rests on the few directions where the crater or a gap
    shows its edge, and takes their errors whole; fitted with its neighbours' columns,
    each weighted by the share of the edge that holds it, it comes closer to the
    truth (over the 31 and 28 frames fitted: 0.010 and 0.015 px RMS without, 0.006
    and 0.009 px with). The same footage tracked without the fit gives the comparison; the rows,
    and the columns the edge holds, are the same either way.
    """
    fitted, truth = _drop_among(114.5, seed)
    monkeypatch.setattr(_tracker, "_HOLD_X", 0.0)  # no column is fitted
    plain, _ = _drop_among(114.5, seed)
    ks = np.array(fitted.meta["column_fitted_frames"], dtype=int)
    assert len(ks) > 20 and plain.meta["column_fitted_frames"] == []
    f, p = fitted.trajectory.data, plain.trajectory.data
    np.testing.assert_array_equal(f["y_px"], p["y_px"])
    other = np.setdiff1d(np.flatnonzero(f["found"].to_numpy()), ks)
    np.testing.assert_array_equal(f["x_px"].to_numpy()[other], p["x_px"].to_numpy()[other])
    tx = truth["x_px"].to_numpy()[ks]
    rms_fit = np.sqrt(np.mean((f["x_px"].to_numpy()[ks] - tx) ** 2))
    rms_plain = np.sqrt(np.mean((p["x_px"].to_numpy()[ks] - tx) ** 2))
    assert rms_fit < 0.8 * rms_plain, (rms_fit, rms_plain)


def _drop_among(projectile_grey, seed, n_frames=150):
    """A slow drop into a disordered bed of grains 112 and 117 on a backdrop of 154."""
    scene = DropScene(width_px=320, height_px=240, px_per_cm=12.0, fps=1000.0, v0_m_s=1.0,
                      t_first_s=-0.03, n_frames=n_frames, surface_y_px=85.0, x_px=160.3,
                      levels=(154.0, 112.0, 117.0, projectile_grey), packing="disordered",
                      bed_fill=1.05, ejecta=5, seed=seed)
    frames, truth = render_drop(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return track_frames(frames, TrackOptions(fps=scene.fps)), truth


@pytest.mark.parametrize("seed", [1, 2])
def test_a_centre_resting_on_a_few_directions_of_the_edge_is_warned(seed):
    """A projectile of the grains' own grey (114.5, between grains of 112 and 117).

    Among the grains its edge stands out only where the crater above it or a gap
    of the backdrop's grey touches it: in the frames where under a fifth of the
    edge has contrast, the centre rests on a few directions and takes their
    errors whole, without scattering (over the robustness benchmark's draws such
    frames were off by 0.18 px RMS; here 0.15-0.17 px). Recorded on for 0.1 s
    with the disk at rest among the grains, more than a tenth of the frames after
    impact are such here (about half), and the trajectory says so; a dark
    projectile in the same bed passes the check.
    """
    r, truth = _drop_among(114.5, seed, n_frames=250)
    check = r.meta["checks"]["edge_share"]
    d = r.trajectory.data
    k0 = truth.attrs["impact_frame"]
    after = d["flag"].isin(["ok", "low_contrast"]).to_numpy() & (d["frame"] > k0 + 2).to_numpy()
    faint = after & (d["contrast"] < 0.2).to_numpy()
    assert check["frames"] == faint.sum() > 0.1 * after.sum()
    assert not check["passed"] and r.flagged
    assert any("under 20% of the projectile's edge" in w for w in r.warnings)

    r, _ = _drop_among(20.0, seed, n_frames=250)
    check = r.meta["checks"]["edge_share"]
    assert check["passed"] and check["frames"] == 0
    assert not any("projectile's edge stands out" in w for w in r.warnings)


def test_a_cut_disk_resting_on_a_faint_edge_is_warned():
    """Held-out seed 18278 (appearance): a dark disk leaving the frame's bottom among
    grains, a fifth of its edge measured in the frames where the frame's edge cuts it,
    placed up to 1.1 px off. The check of the edge's share left out the cut frames, so
    the trajectory was written with nothing flagged; they count now, and it is warned.
    Since the columns a cut disk's edge holds weakly are weighed into the path its
    column is carried along, those frames are within 0.2 px (0.16 at most; 0.31 px RMS
    before, 0.06 now): the warning stays where a share of the frames rests on so little
    of the edge, whatever the error turns out to be."""
    truth, r = _tracked(random_scene(18278, "appearance"))
    d = r.trajectory.data
    flags = d["flag"].to_numpy()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    cut = flags == "edge"
    assert (cut & (d["contrast"] < 0.2).to_numpy()).sum() >= 10
    assert np.nanmax(err[cut]) < 0.2
    assert not r.meta["checks"]["edge_share"]["passed"]
    assert any("edge stands out" in w for w in r.warnings)


@pytest.mark.parametrize("levels, clipped", [
    ((1.5 * 255, None, None, 40.0), "outside"),   # a back light brighter than the sensor reads
    ((200.0, None, None, -100.0), "inside"),      # a black projectile beyond the sensor's zero
    ((240.0, None, None, 40.0), None),            # within the range: nothing to say
])
def test_a_level_clipped_beside_the_edge_is_warned_with_the_diameters_bias(levels, clipped):
    import dataclasses

    s = _pick("grains")
    lv = tuple(v if v is not None else s.palette[i] for i, v in enumerate(levels))
    scene = dataclasses.replace(s, levels=lv, noise=2.0)
    frames, _ = render_drop(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = track_frames(frames, TrackOptions(fps=scene.fps))
    said = [w for w in r.warnings if "full scale" in w]
    share = r.meta["edge_clipped_share"]
    scale_err = r.meta["m_per_px"] / scene.m_per_px - 1
    if clipped is None:
        assert not said and max(share.values()) < 0.05
        assert abs(scale_err) < 0.001
        return
    assert share[clipped] > 0.9
    assert len(said) == 1 and f"just {clipped} the projectile's edge" in said[0]
    # what the warning says happens does: the diameter in px reads small where the
    # surroundings clip (the scale, m per px, large), large where the projectile does
    if clipped == "outside":
        assert "reads small" in said[0] and scale_err > 0.001
    else:
        assert "reads large" in said[0] and scale_err < -0.001
    # the scale from the free fall's g is offered only where g is measured to 0.1%: not on
    # this short fall (60 ms at 6 px/cm)
    assert r.meta["g_fit_err_m_s2"] > 1e-3 * 9.81
    assert not any("free fall alone gives a scale" in w for w in r.warnings)


def test_a_clipped_backdrop_gets_the_free_falls_scale_offered_and_it_holds():
    """With the backdrop 1.6 times the full scale the diameter reads 0.59% small; with g =
    9.81 m/s^2 and the rate known, the free fall (120 ms, g to 0.01%) gives the scale
    within 0.005%. Given back as --px-per-cm, the bottom's row comes from its radius and v0
    is nearer (what is left is the surface's: its grains' tops against the clipped backdrop
    read deep alike)."""
    import dataclasses

    base = random_scene(3, "grains", max_frames=200)
    scene = dataclasses.replace(base, levels=(400.0, 120.0, 170.0, 40.0), noise=2.0)
    frames, _ = render_drop(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = track_frames(frames, TrackOptions(fps=scene.fps))
    assert r.meta["m_per_px"] / scene.m_per_px - 1 > 0.004
    offer = [w for w in r.warnings if "free fall alone gives a scale" in w]
    assert len(offer) == 1
    ppc = float(offer[0].split("--px-per-cm ")[1].split()[0])
    assert abs(ppc / scene.px_per_cm - 1) < 5e-4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r2 = track_frames(frames, TrackOptions(fps=scene.fps, px_per_cm=ppc))
    again = [w for w in r2.warnings if "full scale" in w]
    assert len(again) == 1 and "the scale is the one given" in again[0]
    assert not any("free fall alone" in w for w in r2.warnings)
    v0_err = abs(r.meta["v0_m_s"] / scene.v0_m_s - 1)
    assert abs(r2.meta["v0_m_s"] / scene.v0_m_s - 1) < 0.5 * v0_err


def test_a_stop_on_g_names_the_clipping_too_where_a_level_clips():
    """The overexposed benchmark's draw 22035 (levels times 1.76: a bright projectile
    clipped to white, a light gradient, 24 ms of free fall at 10 px/cm): the clipped
    edge's bias differs between the disk's sides as the light changes along the path,
    the path bends by 0.05 px, and the free fall's g comes out 9% low. The run stops on g
    (which a wrong rate would explain); the reason names the clipping as well."""
    import dataclasses

    base = random_scene(22035, "geometry")
    gain = float(np.random.default_rng([22035, 31]).uniform(1.2, 3.0))
    scene = dataclasses.replace(base, levels=tuple(gain * v for v in base.palette),
                                marker_level=gain * base.marker_level)
    frames, _ = render_drop(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = track_frames(frames, TrackOptions(fps=scene.fps))
    assert not r.ok and "check --fps" in r.reason
    assert "or the clipping the warning names" in r.reason
    assert any("full scale" in w for w in r.warnings)
