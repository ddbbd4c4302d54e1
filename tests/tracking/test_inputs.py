"""Bad input, file formats and the command line (granimpact track)."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granimpact.errors import InputError
from granimpact.formats import read_trajectory
from tracking import open_frames, render_drop, track_video, write_frame_folder, write_video

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data" / "drop_v238.avi"


def run_cli(argv, capsys):
    """granimpact.cli.main: InputError -> one line, status 2."""
    from granimpact.cli import main

    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def short_clip(tmp_path_factory, small):
    frames, truth = render_drop(small, n_frames=70, seed=11)
    d = tmp_path_factory.mktemp("clip")
    path = write_video(frames, d / "drop.avi", fps=30.0, codec="MJPG", quality=95)
    return Path(path), frames, truth


def test_missing_fps_shows_container_rate(short_clip, capsys, tmp_path):
    rc, out, err = run_cli(["track", str(short_clip[0]), "--out", str(tmp_path)], capsys)
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "30 fps" in err and "--fps" in err and "playback" in err


def test_cli_writes_trajectory_through_schema(short_clip, capsys, tmp_path):
    path, frames, truth = short_clip
    rc, out, err = run_cli(["track", str(path), "--fps", "1000", "--out", str(tmp_path),
                            "--no-progress", "--overlay"], capsys)
    assert rc == 0, err
    traj = read_trajectory(tmp_path / "drop.csv")
    assert traj.source == "tracking"
    for col in ("frame", "t_s", "x_px", "y_px", "y_m", "v_m_s", "a_m_s2", "found", "flag"):
        assert col in traj.data.columns
    for key in ("fps", "m_per_px", "surface_y_px", "impact_frame", "v0_m_s", "v0_err_m_s",
                "g_fit_m_s2"):
        assert np.isfinite(traj.meta[key])
    assert traj.v0_m_s == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    assert (tmp_path / "drop_overlay.avi").stat().st_size > 0
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["videos"][0]["ok"]


@pytest.mark.parametrize("content", [b"", b"not a video at all" * 100])
def test_unreadable_file(tmp_path, capsys, content):
    bad = tmp_path / "bad.avi"
    bad.write_bytes(content)
    rc, out, err = run_cli(["track", str(bad), "--fps", "1000", "--out", str(tmp_path / "o")],
                           capsys)
    assert rc == 2 and err.count("\n") == 1 and "bad.avi" in err


def test_truncated_video_warns_and_keeps_what_was_read(short_clip, tmp_path, capsys):
    data = short_clip[0].read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: int(len(data) * 0.8)])
    rc, out, err = run_cli(["track", str(cut), "--fps", "1000", "--out", str(tmp_path / "o")],
                           capsys)
    assert rc == 0, err
    assert "truncated" in err and "warning" in err
    traj = read_trajectory(tmp_path / "o" / "cut.csv")
    assert 30 < len(traj.data) < 70
    assert traj.meta["truncated"]


def test_folder_without_frames(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "notes.txt").write_text("x")
    rc, out, err = run_cli(["track", str(tmp_path / "empty"), "--fps", "1000", "--out",
                            str(tmp_path / "o")], capsys)
    assert rc == 2 and "no frames" in err and err.count("\n") == 1


def test_png_folder_in_numeric_order(tmp_path, short_clip):
    frames = short_clip[1][:12]
    folder = write_frame_folder(frames, tmp_path / "f", ext="png", prefix="img")
    # names that sort wrongly as text: img2 must come before img10
    for p in sorted(folder.iterdir()):
        p.rename(folder / f"img{int(p.stem[3:])}.png")
    src = open_frames(folder)
    got = [f for _, f in src]
    assert len(got) == 12
    assert all(np.array_equal(g, f.astype(np.float32)) for g, f in zip(got, frames, strict=False))


def test_projectile_never_found(tmp_path, capsys, small):
    frames, _ = render_drop(small, n_frames=30, x_px=-400.0)  # the drop happens out of view
    path = write_video(frames, tmp_path / "bed.avi", fps=30.0, quality=95)
    rc, out, err = run_cli(["track", str(path), "--fps", "1000", "--out", str(tmp_path / "o")],
                           capsys)
    assert rc == 2 and "not found in any" in err and err.count("\n") == 1


def test_never_reaches_the_bed_writes_positions(tmp_path, capsys, small):
    frames, _ = render_drop(small, n_frames=14)  # ends 20 ms before impact
    path = write_video(frames, tmp_path / "high.avi", fps=30.0, quality=95)
    rc, out, err = run_cli(["track", str(path), "--fps", "1000", "--out", str(tmp_path / "o")],
                           capsys)
    assert rc == 2 and "never reaches the bed" in err and err.count("\n") == 1
    pos = pd.read_csv(tmp_path / "o" / "high.positions.csv")
    assert pos["found"].sum() >= 12
    failed = json.loads((tmp_path / "o" / "high.failed.json").read_text())
    assert not failed["ok"]


def test_diameter_that_matches_nothing(short_clip, tmp_path, capsys):
    rc, out, err = run_cli(["track", str(short_clip[0]), "--fps", "1000", "--out",
                            str(tmp_path), "--px-per-cm", "10", "--diameter-cm", "3.5"], capsys)
    assert rc == 2 and "diameter" in err and err.count("\n") == 1


@pytest.mark.parametrize("fps", [1300, 30])
def test_wrong_fps_stops_and_names_the_rate_that_fits(short_clip, tmp_path, capsys, fps):
    """A g that a wrong --fps explains is never written; the message gives the right rate."""
    rc, out, err = run_cli(["track", str(short_clip[0]), "--fps", str(fps), "--out",
                            str(tmp_path)], capsys)
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    rate = float(re.search(r"a recording rate of ([0-9.e+]+) fps would give 9.81", err)[1])
    assert rate == pytest.approx(1000, rel=0.02)
    assert not (tmp_path / "drop.csv").exists()
    failed = json.loads((tmp_path / "drop.failed.json").read_text())
    assert not failed["ok"] and failed["g_fit_m_s2"] == pytest.approx(9.81 * (fps / 1000) ** 2,
                                                                      rel=0.05)
    assert (tmp_path / "drop.positions.csv").exists()


@pytest.mark.parametrize("bad", [dict(fps=-240), dict(fps=1000, px_per_cm=0),
                                 dict(fps=1000, savgol_window=8)])
def test_bad_options(short_clip, bad):
    with pytest.raises(InputError, match="must be"):
        track_video(short_clip[0], **bad)


def test_sample_video(tmp_path, capsys):
    """sample_data/drop_v238.avi: synthetic, true v0 = 2.38 m/s, impact at frame 50.30."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("mk", SAMPLE.with_name("make_sample_video.py"))
    mk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mk)
    _, truth = render_drop(mk.SCENE, n_frames=1)
    rc, out, err = run_cli(["track", str(SAMPLE), str(SAMPLE.with_name("drop_v238.avi")),
                            "--fps", "1000", "--out", str(tmp_path)], capsys)
    # the same video twice: two outputs of one name are refused
    assert rc == 2 and "share the name" in err
    rc, out, err = run_cli(["track", str(SAMPLE), "--fps", "1000", "--out", str(tmp_path)],
                           capsys)
    assert rc == 0, err
    m = read_trajectory(tmp_path / "drop_v238.csv").meta
    assert m["v0_m_s"] == pytest.approx(2.38, rel=0.005)
    assert m["impact_frame"] == pytest.approx(50.3, abs=0.5)
    assert m["m_per_px"] == pytest.approx(mk.SCENE.m_per_px, rel=0.003)
    assert m["surface_y_px"] == pytest.approx(truth.attrs["surface_y_px"], abs=1.0)


def test_two_videos_in_parallel(short_clip, tmp_path, capsys):
    a = tmp_path / "a.avi"
    b = tmp_path / "b.avi"
    a.write_bytes(short_clip[0].read_bytes())
    b.write_bytes(b"garbage" * 10)
    rc, out, err = run_cli(["track", str(a), str(b), "--fps", "1000", "--out",
                            str(tmp_path / "o"), "--workers", "2"], capsys)
    assert rc == 2 and "1 of 2 videos" in err and "b.avi" in err
    assert read_trajectory(tmp_path / "o" / "a.csv").v0_m_s == pytest.approx(2.38, rel=0.005)


def test_failing_frames_are_drawn_for_a_person(tmp_path, small):
    import cv2

    from tracking import TrackResult, track_frames, write_failing_frames

    frames, _ = render_drop(small, n_frames=30, seed=3)
    r = track_frames(frames, fps=1000)  # ends before impact: a false result, with positions
    pos = r.positions.copy()
    pos.loc[[20, 22, 25], "flag"] = "jump"
    failed = TrackResult(name="x", ok=False, reason="three frames jump", positions=pos,
                         meta=r.meta)
    png = write_failing_frames(frames, failed, tmp_path / "x.failing.png", tile=160)
    img = cv2.imread(str(png))
    assert img.shape == (160, 3 * 160, 3)  # one tile per failing frame
    assert img.std() > 10  # the footage is in it, not a blank sheet
