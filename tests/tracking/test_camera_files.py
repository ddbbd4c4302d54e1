"""The cameras' own files: MRAW, CINE and 16-bit TIFF keep their rate, depth and frames."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import tifffile
from _camera_files import write_cine, write_mraw

from granimpact.cli import main
from granimpact.errors import InputError
from granimpact.formats import read_trajectory
from tracking import open_frames, render_drop
from tracking.track import recording_rate

TWELVE = np.float32(255 / 4095)


@pytest.fixture(scope="module")
def noise12():
    """Small 12-bit frames with every level used, to check that no bit is lost."""
    rng = np.random.default_rng(12)
    return rng.integers(0, 4096, (4, 18, 26)).astype(np.uint16)


@pytest.fixture(scope="module")
def drop12(small):
    """A short drop rendered at 12 bits (levels to 4095)."""
    return render_drop(small, n_frames=80, seed=21, bit_depth=12, noise=1.0)


def _frames(source):
    return np.array([f for _, f in source])


@pytest.mark.parametrize("bits", [16, 12])
def test_mraw_gives_rate_depth_and_every_level(tmp_path, noise12, bits):
    cih = write_mraw(noise12, tmp_path / "rec.mraw", fps=7500, bits=bits)
    for path in (cih, cih.with_suffix(".mraw")):
        src = open_frames(path)
        assert (src.kind, src.recording_fps, src.bit_depth) == ("mraw", 7500.0, 12)
        got = _frames(src)
        assert got.shape == noise12.shape
        # the 12-bit levels, scaled to 0-255 as floats: all 4096 distinct levels survive
        assert np.array_equal(got, noise12.astype(np.float32) * TWELVE)


def test_cine_gives_rate_depth_and_every_level(tmp_path, noise12):
    src = open_frames(write_cine(noise12, tmp_path / "rec.cine", fps=4000))
    assert (src.kind, src.recording_fps, src.bit_depth) == ("cine", 4000.0, 12)
    assert np.array_equal(_frames(src), noise12.astype(np.float32) * TWELVE)


def test_16_bit_tiff_folder_and_stack_keep_their_depth(tmp_path, noise12):
    folder = tmp_path / "tif"
    folder.mkdir()
    for i, f in enumerate(noise12):
        assert cv2.imwrite(str(folder / f"f{i:03d}.tif"), f)
    src = open_frames(folder)
    assert (src.kind, src.bit_depth, src.recording_fps) == ("folder", 12, None)
    assert np.array_equal(_frames(src), noise12.astype(np.float32) * TWELVE)
    stack = tmp_path / "stack.tif"
    tifffile.imwrite(stack, noise12, photometric="minisblack")
    src = open_frames(stack)
    assert (src.kind, src.bit_depth, len(_frames(src))) == ("stack", 12, len(noise12))
    assert np.array_equal(_frames(src), noise12.astype(np.float32) * TWELVE)


def test_a_camera_file_needs_no_fps(tmp_path, capsys, drop12):
    frames, truth = drop12
    path = write_cine(frames, tmp_path / "drop.cine", fps=1000)
    rc = main(["track", str(path), "--out", str(tmp_path / "o"), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    m = read_trajectory(tmp_path / "o" / "drop.csv").meta
    assert (m["fps"], m["fps_source"], m["bit_depth"]) == (1000.0, "file", 12)
    assert m["v0_m_s"] == pytest.approx(truth.attrs["v0_m_s"], rel=0.005)
    assert m["m_per_px"] == pytest.approx(truth.attrs["m_per_px"], rel=0.003)
    manifest = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert manifest["videos"][0]["ok"] and manifest["options"]["fps"] is None
    # the same rate given agrees
    assert recording_rate(1000.0, open_frames(path)) == (1000.0, "option")


@pytest.mark.parametrize("kind", ["cine", "mraw"])
def test_fps_contradicting_the_file_stops_naming_both(tmp_path, capsys, noise12, kind):
    path = (write_cine(noise12, tmp_path / "rec.cine", fps=1000) if kind == "cine"
            else write_mraw(noise12, tmp_path / "rec.mraw", fps=1000, bits=12))
    out = tmp_path / "o"
    rc = main(["track", str(path), "--fps", "2000", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "--fps 2000" in err and "1000 fps" in err
    assert not out.exists()


def _refused(argv, capsys, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_truncated_or_inconsistent_mraw_is_refused(tmp_path, capsys, noise12):
    cih = write_mraw(noise12, tmp_path / "rec.mraw", fps=7500, bits=12)
    raw = cih.with_suffix(".mraw")
    data = raw.read_bytes()
    raw.write_bytes(data[: len(data) - 100])
    out = tmp_path / "o"
    _refused(["track", str(cih), "--out", str(out)], capsys, "truncated", "rec.cih")
    raw.write_bytes(data + b"\0" * 300)
    _refused(["track", str(cih), "--out", str(out)], capsys, "longer than its header says")
    assert not out.exists()
    raw.unlink()
    _refused(["track", str(cih), "--out", str(out)], capsys, "rec.mraw")


def test_truncated_cine_is_refused(tmp_path, capsys, noise12):
    path = write_cine(noise12, tmp_path / "rec.cine", fps=4000)
    data = path.read_bytes()
    out = tmp_path / "o"
    path.write_bytes(data[: len(data) - 200])
    _refused(["track", str(path), "--out", str(out)], capsys, "truncated", "rec.cine")
    path.write_bytes(data[:300])  # the header itself cut short
    _refused(["track", str(path), "--out", str(out)], capsys, "rec.cine")
    assert not out.exists()
    with pytest.raises(InputError, match="truncated"):
        open_frames(tmp_path / "rec.cine")
