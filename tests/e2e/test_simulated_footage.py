"""The loop closed: simulate a drop, film it, track the film, recover the path."""

import json

import numpy as np
import pytest

import tracking
from granimpact.cli import main
from granimpact.constants import D_LARGE_M


@pytest.fixture(scope="module")
def film(tmp_path_factory):
    d = tmp_path_factory.mktemp("film")
    assert main(["simulate", "--v0", "0.8", "--preset", "tiny", "--duration", "0.06",
                 "--frames", "0.001", "--contact-windows", "none", "--out", str(d / "run"),
                 "--no-progress"]) == 0
    assert main(["footage", str(d / "run"), "--out", str(d / "drop.avi"), "--px-per-cm", "20",
                 "--height", "160", "--pre-impact", "0.02", "--no-progress"]) == 0
    return d / "drop.avi", json.loads((d / "drop.json").read_text())


def test_tracker_recovers_the_simulated_path(film):
    video, truth = film
    res = tracking.track_video(video, fps=truth["fps"], diameter_m=truth["diameter_m"],
                               px_per_cm=truth["px_per_cm"])
    assert res, res.reason
    d = res.trajectory.data
    ok = np.isfinite(d["y_px"].to_numpy())
    f = d["frame"].to_numpy()[ok].astype(int)
    tx, ty = np.array(truth["truth"]["x_px"]), np.array(truth["truth"]["y_px"])
    err = np.hypot(d["x_px"].to_numpy()[ok] - tx[f], d["y_px"].to_numpy()[ok] - ty[f])
    assert ok.mean() >= 0.99  # every frame with the disk in view is tracked
    assert np.sqrt(np.mean(err**2)) < 0.3  # sub-pixel, against the simulation's own path
    # t = 0 differs by definition: first contact with the highest grain under the
    # projectile (simulation) against the free fall reaching the mean surface line
    # (tracking), later on a rough bed. Held to the tracker's definition: the true free
    # fall (the frames before first contact, an exact parabola), carried on to the
    # surface line the tracker found, gives the impact frame and speed it must report.
    meta = res.trajectory.meta
    k0 = truth["impact_frame"]
    frames = np.arange(k0 + 1)
    radius_px = truth["diameter_m"] / 2 * truth["px_per_cm"] * 100
    c2, c1, c0 = np.polyfit(frames - k0, ty[: k0 + 1] + radius_px, 2)
    x = (-c1 + np.sqrt(c1**2 - 4 * c2 * (c0 - meta["surface_y_px"]))) / (2 * c2)
    v_true = (c1 + 2 * c2 * x) * truth["fps"] / (truth["px_per_cm"] * 100)
    assert x > 0  # the surface line lies below the first contact
    assert abs(meta["impact_frame"] - (k0 + x)) < 0.5 + 3 * meta["impact_frame_err"]
    assert meta["v0_m_s"] == pytest.approx(v_true, abs=3 * meta["v0_err_m_s"] + 0.01 * v_true)
    # and the speed at first contact is the simulation's v0
    assert truth["v0_at"] == "contact" and truth["v_contact_m_s"] == truth["v0_m_s"]
    assert c1 * truth["fps"] / (truth["px_per_cm"] * 100) == pytest.approx(truth["v0_m_s"],
                                                                        rel=1e-3)
    # what the tracker measures is the speed at the mean surface the simulator states
    # (its surface line is the simulator's mean surface to a fraction of a pixel)
    assert truth["v_surface_m_s"] > truth["v0_m_s"]
    assert meta["v0_m_s"] == pytest.approx(truth["v_surface_m_s"],
                                           abs=3 * meta["v0_err_m_s"] + 0.005 * v_true)


def test_granimpact_track_reads_granimpact_footage(film, tmp_path, capsys):
    """The round trip by the command line, with nothing given but the rate and the disk."""
    video, truth = film
    from granimpact.formats import read_trajectory

    rc = main(["track", str(video), "--fps", f"{truth['fps']:g}", "--diameter-cm",
               f"{truth['diameter_m'] * 100:g}", "--out", str(tmp_path), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    traj = read_trajectory(tmp_path / "drop.csv")
    m = traj.meta
    # the scale from the projectile's own diameter, the surface found in the first frame
    assert m["m_per_px"] == pytest.approx(0.01 / truth["px_per_cm"], rel=0.003)
    # the simulation's surface is the mean of the highest grain top per bin one large
    # grain wide; the tracker's the mean top of every column, dips between grains included:
    # lower, by less than a grain
    d_large_px = D_LARGE_M * 100 * truth["px_per_cm"]
    assert 0 <= m["surface_y_px"] - truth["surface_y_px"] <= d_large_px
    assert m["g_fit_m_s2"] == pytest.approx(9.81, rel=0.05)
    d = traj.data
    ok = np.isfinite(d["y_px"].to_numpy())
    f = d["frame"].to_numpy()[ok].astype(int)
    tx, ty = np.array(truth["truth"]["x_px"]), np.array(truth["truth"]["y_px"])
    err = np.hypot(d["x_px"].to_numpy()[ok] - tx[f], d["y_px"].to_numpy()[ok] - ty[f])
    assert np.sqrt(np.mean(err**2)) < 0.3
    # v0 as the tracker defines it: the true free fall's speed where it meets the surface
    # line found (the simulation's first contact is with the highest grain, earlier)
    k0 = truth["impact_frame"]
    radius_px = truth["diameter_m"] / 2 * truth["px_per_cm"] * 100
    c2, c1, c0 = np.polyfit(np.arange(k0 + 1) - k0, ty[: k0 + 1] + radius_px, 2)
    x = (-c1 + np.sqrt(c1**2 - 4 * c2 * (c0 - m["surface_y_px"]))) / (2 * c2)
    v_true = (c1 + 2 * c2 * x) * truth["fps"] / (truth["px_per_cm"] * 100)
    assert m["v0_m_s"] == pytest.approx(v_true, rel=0.01)


def test_footage_needs_recorded_frames(tmp_path, capsys):
    assert main(["simulate", "--v0", "0.5", "--preset", "tiny", "--duration", "0.002",
                 "--contact-windows", "none", "--out", str(tmp_path / "run"),
                 "--no-progress"]) == 0
    capsys.readouterr()
    rc = main(["footage", str(tmp_path / "run"), "--out", str(tmp_path / "x.avi")])
    err = capsys.readouterr().err
    assert rc == 2 and "--frames" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.avi").exists()


@pytest.mark.parametrize("interval_s", [0.0005, 0.0002])
def test_footage_keeps_every_frame_at_high_rates(tmp_path, interval_s):
    """Every frame comes back; the container holds a playback rate, the sidecar the
    recording's."""
    import cv2

    from simulate.footage import PLAYBACK_FPS

    assert main(["simulate", "--v0", "0.8", "--preset", "tiny", "--duration", "0.01",
                 "--frames", str(interval_s), "--contact-windows", "none",
                 "--out", str(tmp_path / "run"), "--no-progress"]) == 0
    assert main(["footage", str(tmp_path / "run"), "--out", str(tmp_path / "drop.avi"),
                 "--px-per-cm", "10", "--height", "120", "--pre-impact", "0.005",
                 "--no-progress"]) == 0
    side = json.loads((tmp_path / "drop.json").read_text())
    assert side["fps"] == pytest.approx(1 / interval_s, abs=1e-9)
    cap = cv2.VideoCapture(str(tmp_path / "drop.avi"))
    assert cap.get(cv2.CAP_PROP_FPS) == PLAYBACK_FPS
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == len(side["truth"]["frame"])
