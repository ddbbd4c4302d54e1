"""TrackOptions, the hints a person gives (--start-frame/--start-xy, --roi, --rotation-deg)."""

from __future__ import annotations

import re

import cv2
import numpy as np
import pytest

from granimpact.cli import main
from granimpact.errors import InputError
from tracking import (
    DropScene,
    TrackOptions,
    find_blob,
    random_scene,
    render_drop,
    track_frames,
    write_video,
)


def test_options_read_numbers_and_refuse_the_rest():
    o = TrackOptions(fps="2000", px_per_cm="12.5", start_xy="10,20", roi=(0, 0, 64, 48.0))
    assert (o.fps, o.px_per_cm, o.start_xy, o.roi) == (2000.0, 12.5, (10.0, 20.0),
                                                        (0, 0, 64, 48))
    for bad in (dict(fps="abc"), dict(fps=-240), dict(savgol_window=8),
                dict(savgol_window="x"), dict(min_score=1.5), dict(start_xy=(1, 2, 3)),
                dict(roi=(10, 10, 5, 20)), dict(rotation_deg="north"), dict(polarity="grey"),
                dict(start_frame=-1), dict(diameter_m=None)):
        with pytest.raises(InputError):
            TrackOptions(**bad)
    with pytest.raises(InputError, match="Did you mean `px_per_cm`"):
        o.replace(px_per_cmm=3)
    with pytest.raises(AttributeError):
        o.fps = 3  # frozen


@pytest.fixture(scope="module")
def dark_drop(small):
    return render_drop(small, n_frames=80, seed=31)


@pytest.fixture(scope="module")
def clip(tmp_path_factory, dark_drop):
    frames, truth = dark_drop
    path = tmp_path_factory.mktemp("hints") / "drop.avi"
    write_video(frames, path, fps=30.0, quality=95)
    return path, truth


def _one_line_error(argv, capsys, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_start_xy_outside_the_frame(clip, tmp_path, capsys):
    path, _ = clip
    out = tmp_path / "o"
    _one_line_error(["track", str(path), "--fps", "1000", "--out", str(out), "--start-xy",
                     "250,40"], capsys, "--start-xy 250,40", "outside the frame", "200x290")
    _one_line_error(["track", str(path), "--fps", "1000", "--out", str(out), "--start-xy",
                     "250"], capsys, "--start-xy")
    assert not out.exists()


def test_a_roi_that_excludes_the_projectile(clip, tmp_path, capsys):
    path, _ = clip
    out = tmp_path / "o"
    _one_line_error(["track", str(path), "--fps", "1000", "--out", str(out), "--roi",
                     "0,150,60,290"], capsys, "--roi 0,150,60,290")
    _one_line_error(["track", str(path), "--fps", "1000", "--out", str(out), "--roi",
                     "0,0,400,290"], capsys, "outside the frame")
    assert not out.exists()


def test_a_roi_keeps_the_frame_pixels(dark_drop, small):
    frames, truth = dark_drop
    full = track_frames(frames, fps=small.fps)
    part = track_frames(frames, fps=small.fps, roi=(20, 0, 190, 290))
    assert full.ok and part.ok
    d1, d2 = full.trajectory.data, part.trajectory.data
    both = d1["found"].to_numpy() & d2["found"].to_numpy()
    assert both.sum() > 60
    assert np.allclose(d1["x_px"][both], d2["x_px"][both], atol=0.02)
    assert part.meta["v0_m_s"] == pytest.approx(full.meta["v0_m_s"], rel=1e-3)


def test_start_xy_gets_going_where_the_automatic_start_fails(dark_drop, small):
    frames, truth = dark_drop
    # told to look for a projectile brighter than the backdrop, the automatic start
    # finds nothing: the projectile is dark
    with pytest.raises(InputError, match="not found in any"):
        track_frames(frames, fps=small.fps, polarity="bright")
    k = 12
    x, y = truth["x_px"].iat[k] + 2.3, truth["y_px"].iat[k] - 1.8  # a person's click
    r = track_frames(frames, fps=small.fps, polarity="bright", start_frame=k,
                     start_xy=(x, y))
    assert r.ok, r.reason
    d = r.trajectory.data
    assert (d["flag"].to_numpy()[:k] == "before_start").all()
    assert r.meta["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    # a point where there is no projectile says so
    with pytest.raises(InputError, match="not found at --start-xy"):
        track_frames(frames, fps=small.fps, start_frame=k, start_xy=(20.0, 20.0),
                     px_per_cm=small.px_per_cm)


@pytest.mark.parametrize("after", [3, 10])
def test_a_recording_that_begins_after_the_impact_says_no_fall_was_seen(
        grains_dark, small, tmp_path, capsys, after):
    # The first detection finds a grain the impact threw up: the code before asked for
    # --px-per-cm ("never seen whole above the bed"), which cannot help; on the frames in
    # memory it stopped on the surface's roughness against that grain's radius (3 frames
    # in), or on "never reaches the bed", gravity's direction taken from the grain's rise
    frames, truth = grains_dark
    k = int(truth.attrs["impact_frame"]) + after
    path = write_video(frames[k:], tmp_path / "late.avi", fps=30.0, quality=95)
    out = tmp_path / "o"
    err = _one_line_error(["track", str(path), "--fps", "1000", "--out", str(out)], capsys,
                          "not found falling above the bed", "--start-frame N")
    # what was followed: a grain rising, or one seen too briefly to be a fall
    assert "rises" in err or re.search(r"found in [12] frames? and never near", err), err
    assert "ragged" not in err and "never reaches" not in err
    # what it did find is written for a person to look at, no trajectory
    assert (out / "late.positions.csv").exists() and not (out / "late.csv").exists()


def test_a_projectile_of_the_backdrops_grey_is_not_replaced_by_an_ejected_grain(small):
    # invisible in its fall, the projectile throws up grains the detector finds (the code
    # before: "never reaches the bed", with a surface 22 px below the one found)
    frames, _ = render_drop(small, levels=(180, 60, 110, 180))
    r = track_frames(frames, fps=small.fps)
    assert not r.ok and "not found falling above the bed" in r.reason, r.reason
    m = re.search(r"in frame (\d+) at \((\d+), (\d+)\) px, ([0-9.]+) px across, rises", r.reason)
    assert m, r.reason
    assert float(m[4]) < 0.3 * 2 * small.radius_px  # a grain, and the message says its size


def test_a_start_in_the_bed_says_no_fall_was_seen(grains_dark, small):
    # pointed at the projectile 20 frames after impact, the code before asked for
    # --px-per-cm ("never seen whole above the bed"), and given it, to "start the
    # recording earlier": the fall was in the recording, not where it was pointed
    frames, truth = grains_dark
    k = int(truth.attrs["impact_frame"]) + 20
    xy = (truth["x_px"].iat[k], truth["y_px"].iat[k])
    for ppc in (None, small.px_per_cm):
        r = track_frames(frames, fps=small.fps, start_frame=k, start_xy=xy, px_per_cm=ppc)
        assert not r.ok and "already touches the bed's surface" in r.reason, r.reason
        assert f"in frame {k} at" in r.reason and "--start-frame" in r.reason
    # pointed at it in its fall, it tracks
    j = 10
    r = track_frames(frames, fps=small.fps, start_frame=j,
                     start_xy=(truth["x_px"].iat[j], truth["y_px"].iat[j]))
    assert r.ok, r.reason


def test_a_surface_too_ragged_stops_and_names_the_disk_it_was_measured_against(small):
    # the small grains of the backdrop's grey: only the large ones show the bed's top,
    # rough by more than the projectile's radius
    frames, truth = render_drop(small, levels=(180, 180, 60, 20))
    r = track_frames(frames, fps=small.fps)
    assert not r.ok and "too ragged to trust" in r.reason, r.reason
    assert f"{2 * small.radius_px:.1f} px across, first found in frame 0" in r.reason
    assert "--surface-y-px" in r.reason
    # given the surface, it tracks
    g = track_frames(frames, fps=small.fps, surface_y_px=truth.attrs["surface_y_px"])
    assert g.ok, g.reason
    assert g.meta["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)


@pytest.mark.parametrize("angle", [2.5, -1.7])
def test_a_rotated_camera_gives_depth_along_gravity(small, angle):
    frames, truth = render_drop(small, n_frames=90, seed=41, rotation_deg=angle)
    r = track_frames(frames, fps=small.fps)
    assert r.ok, r.reason
    rot = r.meta["rotation"]
    assert rot["angle_deg"] == pytest.approx(angle, abs=0.15)
    # the level bed's surface is perpendicular to gravity: its row rises to the right
    # where gravity points to the right (tilt = -angle), and nothing says it is not level
    assert r.meta["surface_tilt_deg"] == pytest.approx(-angle, abs=0.5)
    assert not [w for w in r.warnings if "not level" in w], r.warnings
    d = r.trajectory.data
    ok = d["found"].to_numpy() & ~truth["at_edge"].to_numpy()
    err = d["y_m"].to_numpy()[ok] - truth["y_m"].to_numpy()[ok]
    assert np.sqrt(np.nanmean(err**2)) < 1.0 * truth.attrs["m_per_px"]
    assert r.meta["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    # given, the angle is used as it is
    g = track_frames(frames, fps=small.fps, rotation_deg=angle)
    assert g.meta["rotation"]["source"] == "given"
    assert g.meta["rotation"]["angle_deg"] == angle


def _tracked_to_targets(scene):
    """Track a render of ``scene``: a trajectory, 99% of the frames with the disk whole in
    view located, the centre within 0.15 px RMS there."""
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    d = r.trajectory.data
    ok = d["found"].to_numpy() & truth["in_view"].to_numpy() & ~truth["at_edge"].to_numpy()
    assert ok.sum() >= 0.99 * (truth["in_view"] & ~truth["at_edge"]).sum()
    err = np.hypot(d["x_px"].to_numpy()[ok] - truth["x_px"].to_numpy()[ok],
                   d["y_px"].to_numpy()[ok] - truth["y_px"].to_numpy()[ok])
    assert np.sqrt(np.mean(err**2)) < 0.15
    return r


@pytest.mark.parametrize("angle", [3.0, -3.0])
def test_a_slow_drop_released_near_a_tilted_bed_is_found(angle):
    # 1.3 cm of fall (v0 0.5 m/s) at 20 px/cm: the disk starts 25 px above the bed where it
    # hangs, on the side where a camera turned by 3 degrees puts the bed 8 px lower than on
    # average; the search above the surface line's highest point less a clearance missed it
    # in every frame, the search above the line column by column does not
    v0, g = 0.5, 9.81
    x = 170.3 if angle > 0 else 470.3
    scene = DropScene(width_px=640, height_px=480, px_per_cm=20.0, fps=2000.0, v0_m_s=v0,
                      t_first_s=-v0 / g, n_frames=200, surface_y_px=330.0, x_px=x,
                      packing="disordered", rotation_deg=angle, seed=5)
    r = _tracked_to_targets(scene)
    assert r.meta["v0_m_s"] == pytest.approx(v0, rel=0.005)


def test_a_projectile_leaving_the_frame_is_written_up_to_the_edge():
    """A frame 300 px tall at 8 px/cm: the projectile's bottom leaves through the frame's
    bottom edge during penetration. Where too little of the cut disk's edge has contrast
    the frames are `edge_lost` (no depth, named in a warning), not frames the tracker lost:
    the trajectory is written, and every frame it places is within 0.5 px of the truth
    (0.30 px at most when measured)."""
    frames, truth = render_drop(height_px=300, px_per_cm=8.0, n_frames=200, seed=2)
    r = track_frames(frames, fps=1000)
    assert r.ok, r.reason
    d = r.trajectory.data
    flags = d["flag"].to_numpy()
    cut = flags == "edge_lost"
    assert cut.any() and r.meta["checks"]["followed"]["passed"]
    assert not r.meta["checks"]["edge"]["passed"]
    assert np.isnan(d["y_m"].to_numpy()[cut]).all()
    assert [w for w in r.warnings if "cut by the frame's edge" in w], r.warnings
    placed = d["found"].to_numpy()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()[placed]
    assert err.max() < 0.5
    # a frame whose column is carried along the path is one the frame's edge cuts
    carried = r.meta["column_from_path_frames"]
    assert set(flags[np.isin(d["frame"].to_numpy(), carried)]) <= {"edge"}


def _sinking_out_of_view(closing_s, seed):
    """A disk of the grains' grey (92.5 against 91.6 and 62, backdrop 188) dropped at 1.3 m/s
    into a disordered bed, 15 px/cm, in a frame 240 px tall: it comes to rest with its
    centre 18 px above the frame's bottom and a third of it cut off, while the grains it
    pushed aside slide back over it with the time constant ``closing_s``."""
    scene = DropScene(width_px=320, height_px=240, px_per_cm=15.0, fps=1500.0, v0_m_s=1.3,
                      t_first_s=-0.03, n_frames=300, surface_y_px=100.0, x_px=160.3,
                      levels=(188.0, 62.0, 91.6, 92.5), packing="disordered", bed_fill=1.04,
                      ejecta=6, closing_s=closing_s, seed=seed)
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    d = r.trajectory.data
    placed = d["found"].to_numpy()
    return d, truth, placed, np.abs(d["y_px"] - truth["y_px"]).to_numpy()[placed]


def test_a_disk_sinking_out_of_the_frame_is_placed_while_the_open_crater_holds_its_row():
    """With the crater above it open (grains sliding back in 20 ms), the top of the cut
    disk's edge shows against the backdrop: a tenth of a whole edge's hold on its row,
    and that hold the image's own (refined again from a pixel above or below, it comes
    back). Every frame with its centre in view is placed, each row within 0.05 px (0.022
    at most). A hold of 15% was asked for before: 96% of those frames were placed."""
    d, truth, placed, err_y = _sinking_out_of_view(0.02, 1)
    assert placed[truth["in_view"].to_numpy()].all()
    assert (d["flag"].to_numpy()[placed] == "edge").sum() > 80
    assert err_y.max() < 0.05


@pytest.mark.parametrize("seed", [1, 2])
def test_a_disk_sinking_out_of_the_frame_under_closing_grains_is_not_placed_off_itself(seed):
    """With the grains closing over it in 6 ms, the cut disk's edge in view lies among grains
    of its grey: the frames are ``edge_lost`` (no depth), and none is placed where the
    grains' edges make a circle of its size. The code before placed such a circle 15 px
    above the disk (seed 2: a quarter of a whole edge's hold on a row the refinement does
    not come back to from a pixel away); the return from a pixel away alone, without the
    disk followed up to that frame, took one 9 px above it where it had been lost 30 frames
    before (seed 1). Every row placed is within 0.1 px."""
    d, truth, placed, err_y = _sinking_out_of_view(0.006, seed)
    assert (d["flag"] == "edge_lost").sum() > 50
    assert err_y.max() < 0.1


@pytest.mark.parametrize("seed", [1, 2])
def test_a_projectile_entering_through_the_top_is_placed_from_when_it_is_half_in_view(seed):
    """A fast drop (3.2 m/s at 15 px/cm, 1500 fps) enters through the frame's top edge.

    The detector finds it once its centre is in view; the frames before, where the
    disk is cut by the edge but much of it shows, are placed once the pass is done,
    back along the path from the first three found (refined with the settled radius).
    The first placed has its centre 10 px above the frame (a 33 px radius), and each
    is within 0.02 px of the truth; every frame with the centre in view is placed."""
    scene = DropScene(width_px=320, height_px=240, px_per_cm=15.0, fps=1500.0, v0_m_s=3.2,
                      t_first_s=-0.03, n_frames=80, surface_y_px=118.0, x_px=140.3,
                      seed=seed)
    frames, truth = render_drop(scene)
    r = track_frames(frames, TrackOptions(fps=scene.fps))
    d = r.trajectory.data
    found = d["found"].to_numpy()
    assert found[truth["in_view"].to_numpy()].all()
    first = np.flatnonzero(found)[0]
    radius = truth.attrs["radius_px"]
    assert truth["y_px"][first] < -0.25 * radius
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    early = found & (truth["y_px"].to_numpy() < 0)
    assert early.sum() >= 3 and err[early].max() < 0.02
    assert set(d["flag"][early]) == {"edge"}


@pytest.mark.parametrize("seed", [1, 2])
def test_a_disk_with_a_stripe_of_the_backdrops_grey_is_found(seed):
    # a line painted across the projectile to see it turn, in the backdrop's grey: against
    # the backdrop it cuts the disk in two (seed 1 on a slant, 2 across), neither half
    # round, or a half passing for a smaller disk; held-out seed 13014 (the stripe 2.6
    # levels from the backdrop) was never found, and a 5 px speck was followed instead.
    # The code before fails all five of seeds 1-5 (never found, or "never seen whole")
    b, g1, g2, p = 148.6, 112.7, 45.7, 101.6
    v0 = 0.8
    scene = DropScene(width_px=640, height_px=480, px_per_cm=21.0, fps=2000.0, v0_m_s=v0,
                      t_first_s=-0.04, n_frames=160, surface_y_px=300.0, x_px=320.3,
                      levels=(b, g1, g2, p), marker="stripe", marker_level=b,
                      spin_rad_s=2.0, packing="disordered", seed=seed)
    r = _tracked_to_targets(scene)
    assert r.meta["m_per_px"] == pytest.approx(0.01 / scene.px_per_cm, rel=0.003)
    assert r.meta["v0_m_s"] == pytest.approx(v0, rel=0.005)


def _disk_with_a_dot(cy, *, dot_level):
    """A 640 x 480 frame: a dark disk of radius 55 px centred at (320.3, cy) on a backdrop
    of 150, a dot of radius 10 at 30 px below its centre, anti-aliased, lightly blurred."""
    yy, xx = np.mgrid[0:480, 0:640].astype(np.float64)
    frame = np.full((480, 640), 150.0)
    disk = np.clip(55.0 - np.hypot(xx - 320.3, yy - cy) + 0.5, 0.0, 1.0)
    frame += (60.0 - frame) * disk
    dot = np.clip(10.0 - np.hypot(xx - 320.3, yy - cy - 30.0) + 0.5, 0.0, 1.0) * disk
    frame += (dot_level - frame) * dot
    return cv2.GaussianBlur(frame.astype(np.float32), (0, 0), 0.7)


def _striped_disk(x, y, r, angle_deg, *, backdrop, disk, stripe, half_width):
    """A 400 x 400 frame: a disk of grey ``disk`` on ``backdrop``, a stripe of grey
    ``stripe`` through its centre at ``angle_deg``, anti-aliased, lightly blurred."""
    yy, xx = np.mgrid[0:400, 0:400].astype(np.float64)
    frame = np.full((400, 400), backdrop)
    inside = np.clip(r - np.hypot(xx - x, yy - y) + 0.5, 0.0, 1.0)
    frame += (disk - frame) * inside
    a = np.radians(angle_deg)
    dist = np.abs(-np.sin(a) * (xx - x) + np.cos(a) * (yy - y))
    frame += (stripe - frame) * np.clip(half_width - dist + 0.5, 0.0, 1.0) * inside
    return cv2.GaussianBlur(frame.astype(np.float32), (0, 0), 0.7)


@pytest.mark.parametrize("angle_deg", [65.0, 114.0, 90.0, 20.0])
def test_a_disk_split_by_a_stripe_of_the_backdrops_grey_is_found_whole(angle_deg):
    # a bright disk (radius 60 px, grey 227) on a backdrop of 115 with a stripe of 110
    # through its centre (half-width 0.06 of the radius): the stripe splits it into two
    # halves, and a half cut off by a stripe near the vertical has nearly the area of a
    # disk as wide as it is (held-out seed 28074: the half, 93 px wide and 129 px tall,
    # was found instead of the disk in every frame of the free fall, and the run stopped
    # on a grain found after impact). The two together are the rounder reading once the
    # region's height against its width counts; the code before returns the half where the
    # stripe lies 23-26 degrees from the vertical (at 64-67 and 113-116 degrees)
    x, y, r = 200.3, 150.6, 60.0
    frame = _striped_disk(x, y, r, angle_deg, backdrop=115.0, disk=227.0, stripe=110.0,
                          half_width=0.06 * r)
    blob = find_blob(frame, bottom_row=320.0)
    assert blob is not None
    assert blob.radius == pytest.approx(r, abs=2.5)  # the coarse size: of the region's box
    assert np.hypot(blob.x - x, blob.y - y) < 2.0


@pytest.mark.parametrize("angle_deg", [45.0, 90.0, 160.0])
def test_a_disk_split_by_a_stripe_just_lighter_than_the_backdrop_is_found_whole(angle_deg):
    # a dark disk (radius 67 px, grey 35) on a backdrop of 127 with a stripe of 136 through
    # its centre (half-width 5 px): 9 levels from the backdrop against the threshold of 8,
    # the stripe is a region of its own, lighter than the backdrop, between the two dark
    # halves, and with it they were not one disk (held-out seed 30484: never found whole,
    # "pass --px-per-cm"). The halves together, of the larger one's sign, are read too; the
    # code before returns nothing
    x, y, r = 200.3, 150.6, 67.0
    frame = _striped_disk(x, y, r, angle_deg, backdrop=127.0, disk=35.0, stripe=136.0,
                          half_width=5.0)
    blob = find_blob(frame, bottom_row=320.0)
    assert blob is not None
    assert blob.polarity == -1
    assert blob.radius == pytest.approx(r, abs=2.5)
    assert np.hypot(blob.x - x, blob.y - y) < 2.0


@pytest.mark.parametrize("dot_level", [160.0, 200.0])
def test_a_mark_on_a_disk_entering_through_the_top_is_not_taken_for_it(dot_level):
    # a dark disk entering through the frame's top with a dot lighter than the backdrop
    # on it: while the disk's centre is above the frame the dot alone is round in view,
    # with a ring of the backdrop's grey where its edge crosses that level, and it was
    # taken for the projectile (held-out seed 25074: a dot 22 px across on a disk of
    # 127, followed until it left the frame, then "never reaches the bed"). A round
    # region inside another one is passed over; the disk is found once it is whole
    # enough. The code before returns the dot at 160 (at 200 it passed it over too)
    assert find_blob(_disk_with_a_dot(-15.0, dot_level=dot_level), bottom_row=300.0) is None
    blob = find_blob(_disk_with_a_dot(70.0, dot_level=dot_level), bottom_row=300.0)
    assert blob.radius == pytest.approx(55.0, abs=1.5) and blob.polarity == -1
    assert (blob.x, blob.y) == pytest.approx((320.3, 70.0), abs=1.0)


def test_a_dot_taken_for_the_projectile_in_a_held_out_draw_is_not():
    # the draw itself (800 x 600, 28.5 px/cm, a dark disk with a dot 9 grey levels above the
    # backdrop, entering through the top at 5867 frames/s): stopped before, tracked now
    scene = random_scene(25074, "appearance")
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    assert r.meta["diameter_px"] == pytest.approx(2 * scene.radius_px, rel=0.003)
    d = r.trajectory.data
    ok = d["found"].to_numpy() & truth["in_view"].to_numpy()
    err = np.hypot(d["x_px"].to_numpy()[ok] - truth["x_px"].to_numpy()[ok],
                   d["y_px"].to_numpy()[ok] - truth["y_px"].to_numpy()[ok])
    assert ok.sum() > 0.9 * truth["in_view"].sum() and np.sqrt(np.mean(err**2)) < 0.15


def test_a_cut_disk_pushed_aside_keeps_its_column_in_a_held_out_draw():
    # the draw itself (640 x 480, 26 px/cm, 906 frames/s, a disk of grey 113 between grains
    # of 66 and 215, vignetted, sinking out of the frame's bottom while the grains push it
    # aside along a curve): where the cut disk's column is held by under 10% of an edge it
    # is carried along the path; with only the columns held better on it, the line came
    # from tens of frames before and drifted to 0.44 px off (0.19 px RMS against the
    # target's 0.15); with the weaker ones weighed in, under 0.3 px
    scene = random_scene(27243, "illumination")
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    d = r.trajectory.data
    carried = np.isin(d["frame"].to_numpy(), r.meta["column_from_path_frames"])
    found = d["found"].to_numpy()
    ex = (d["x_px"] - truth["x_px"]).to_numpy()
    ey = (d["y_px"] - truth["y_px"]).to_numpy()
    assert carried.sum() > 50
    assert np.abs(ex[carried]).max() < 0.35
    assert np.sqrt(np.mean(ex[found] ** 2 + ey[found] ** 2)) < 0.15
    assert found[truth["in_view"].to_numpy()].mean() >= 0.99


@pytest.mark.parametrize("seed", [3, 4])
def test_a_half_taken_for_the_disk_before_its_size_settles_is_dropped(seed):
    # a disk 89 px across with a stripe of nearly the backdrop's grey entering through the
    # frame's top at 12 px a frame: its larger half in view is found first, as a disk of
    # 22-36 px radius, while the size is a guess; refined again with the settled radius
    # such frames were kept, 30 px off, and the gravity's angle and g fitted to them
    # (held-out seed 16074: g 98.6 m/s^2, stopped; these two seeds stopped as jumps).
    # Frames first measured at another size are dropped and looked back on from the
    # first frames kept
    b = 68.1
    v0 = 3.3
    scene = DropScene(width_px=480, height_px=360, px_per_cm=20.0, fps=900.0, v0_m_s=v0,
                      t_first_s=-0.032, n_frames=110, surface_y_px=180.0, x_px=240.3,
                      levels=(b, 127.0, 188.9, 120.9), marker="stripe", marker_level=b - 2.5,
                      spin_rad_s=2.8, packing="disordered", seed=seed)
    frames, truth = render_drop(scene)
    r = track_frames(frames, fps=scene.fps)
    assert r.ok, r.reason
    d = r.trajectory.data
    found = d["found"].to_numpy()
    assert found[truth["in_view"].to_numpy()].all()
    err = np.hypot(d["x_px"] - truth["x_px"], d["y_px"] - truth["y_px"]).to_numpy()
    assert err[found].max() < 0.2
    assert r.meta["v0_m_s"] == pytest.approx(v0, rel=0.005)
