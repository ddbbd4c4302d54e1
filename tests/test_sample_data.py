"""sample_data/README.md says what each shipped file is: its numbers, held against the files.

Each number the README quotes is found in its text by the phrase around it
and compared, at the precision quoted, with what the file itself says: the
paper bed's stored configuration and preparation log (recomputed from the
positions where it can be), the video's container (frames, rate, size,
codec) and its recipe (``make_sample_video.py``'s ``SCENE``, read from its
syntax tree, so tracking is not imported). Every file in the folder is
described, and every file the README says uses one exists and names it.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import numpy as np
import pytest

from granimpact import constants as C

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_data"
README = (SAMPLE / "README.md").read_text()


def _section(name: str) -> str:
    m = re.search(rf"^## {re.escape(name)}\n(.*?)(?=^## |\Z)", README, re.S | re.M)
    assert m, f"sample_data/README.md has no section for {name}"
    return " ".join(m.group(1).split())


def _quoted(text: str, pattern: str) -> list[str]:
    m = re.search(pattern, text)
    assert m, f"sample_data/README.md does not say {pattern!r}"
    return list(m.groups())


def _same(quoted: str, value: float) -> bool:
    """``value`` written to the decimals of ``quoted`` is ``quoted`` (thousands commas ignored)."""
    q = quoted.replace(",", "")
    decimals = len(q.split(".")[1]) if "." in q else 0
    return f"{value:.{decimals}f}" == q


def _check(text: str, pattern: str, *values) -> None:
    got = _quoted(text, pattern)
    for q, v in zip(got, values, strict=True):
        assert _same(q, v), f"README quotes {q} for {v!r} ({pattern!r})"


def test_every_shipped_file_is_described():
    shipped = sorted(p.name for p in SAMPLE.iterdir() if p.is_file() and p.name != "README.md")
    for name in shipped:
        _section(name)
    described = re.findall(r"^## (\S+)", README, re.M)
    assert sorted(described) == shipped


@pytest.mark.parametrize("name", ["drop_v238.avi", "paper_bed.npz"])
def test_the_files_named_as_users_use_them(name):
    used = _quoted(_section(name), r"Used by (.*?)\.(?: |$)")[0]
    paths = re.findall(r"`([\w/]+\.py)(?:::\w+)?`", used)
    assert paths
    for rel in paths:
        assert name in (ROOT / rel).read_text(), f"{rel} does not use {name}"
    if "make demo" in used:
        assert name in (ROOT / "granimpact" / "pipeline.py").read_text() or \
            name in (ROOT / "simulate" / "bed.py").read_text()


def test_paper_bed_is_as_described():
    from simulate.bed import measure

    text = _section("paper_bed.npz")
    with np.load(SAMPLE / "paper_bed.npz", allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        x, y, r, m = (np.array(z[k]) for k in ("x_m", "y_m", "r_m", "m_kg"))
    cfg, model, info, settle = meta["config"], meta["model"], meta["info"], meta["info"]["settle"]
    large = r > 0.5 * (r.min() + r.max())
    # what the positions give, recomputed, is what the log says
    from simulate import BedConfig

    again = measure(x, y, r, BedConfig(**cfg))
    for key in ("area_fraction", "global_area_fraction", "height_m", "surface_y_m",
                "surface_rough_m"):
        assert again[key] == pytest.approx(info[key], rel=1e-12)
    _check(text, r"preset, seed (\d+)\)", meta["seed"])
    _check(text, r"([\d,]+) disks of ([\d.]+) cm \(([\d.]+) g\) and ([\d,]+) of ([\d.]+) cm "
           r"\(([\d.]+) g\)", np.sum(~large), 2 * r[~large][0] * 100, m[~large][0] * 1e3,
           np.sum(large), 2 * r[large][0] * 100, m[large][0] * 1e3)
    assert (cfg["n_small"], cfg["n_large"]) == (np.sum(~large), np.sum(large))
    _check(text, r"(\d+) d1 = ([\d.]+) cm wide", cfg["width_m"] / cfg["d_small_m"],
           cfg["width_m"] * 100)
    _check(text, r"at a ([\d.]+) us step", settle["dt_s"] * 1e6)
    _check(text, r"mu = ([\d.]+)", model["mu"])
    assert "Cundall-Strack tangential spring" in text and model["tangential"] == "spring"
    assert "Heaviside damping" in text and model["damping"] == "heaviside"
    assert (model["k_N_per_m"], model["gamma_n_per_s"], model["gamma_s_per_s"], model["mu"]) \
        == (C.K_N_PER_M, C.GAMMA_N_PER_S, C.GAMMA_S_PER_S, C.MU)  # "the paper's constants"
    _check(text, r"air drag of ([\d.]+) 1/s", settle["drag_per_s"])
    _check(text, r"stayed below ([\d.]+) mm/s for ([\d.]+) ms", settle["v_rest_m_s"] * 1e3,
           settle["hold_s"] * 1e3)
    _check(text, r"took ([\d.]+) s of simulated time \(the air off at ([\d.]+) s\)",
           info["settle_time_s"], info["drag_off_s"])
    _check(text, r"RMS grain speed was then ([\d.]+) mm/s", info["rms_speed_m_s"] * 1e3)
    _check(text, r"Bulk area fraction ([\d.]+) \(global ([\d.]+)\)", info["area_fraction"],
           info["global_area_fraction"])
    _check(text, r"bed height ([\d.]+) cm \(([\d.]+) d1\)", info["height_m"] * 100,
           info["height_m"] / cfg["d_small_m"])
    _check(text, r"surface ([\d.]+) cm above the floor", info["surface_y_m"] * 100)
    _check(text, r"surface roughness ([\d.]+) cm", info["surface_rough_m"] * 100)


def _scene() -> dict:
    """``SCENE``'s keywords in make_sample_video.py, read from its syntax tree."""
    tree = ast.parse((SAMPLE / "make_sample_video.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "SCENE"
                                                for t in node.targets):
            return {k.arg: ast.literal_eval(k.value) for k in node.value.keywords}
    raise AssertionError("make_sample_video.py defines no SCENE")


def test_sample_video_is_as_described():
    import cv2

    text = _section("drop_v238.avi")
    cap = cv2.VideoCapture(str(SAMPLE / "drop_v238.avi"))
    try:
        frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        fps = cap.get(cv2.CAP_PROP_FPS)
        w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        fourcc = int(cap.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode()
        ok, first = cap.read()
    finally:
        cap.release()
    assert ok and first.shape[:2] == (h, w)
    _check(text, r"(\d+) x (\d+) px at", w, h)
    _check(text, r"(\d+) frames recorded", frames)
    _check(text, r"container says (\d+) fps", fps)
    assert f"tagged `{fourcc}`" in text
    scene = _scene()
    assert (scene["width_px"], scene["height_px"], scene["n_frames"]) == (w, h, frames)
    _check(text, r"recorded at (\d+) fps", scene["fps"])
    _check(text, r"seed (\d+)\)", scene["seed"])
    v0, alpha_cm, g = scene["v0_m_s"], scene["alpha_s_cm"], scene["g_m_s2"]
    a = alpha_cm * v0 * 100 * g
    t_stop = v0 / a
    _check(text, r"A dark ([\d.]+) cm disk", scene["diameter_m"] * 100)
    _check(text, r"falls freely for ([\d.]+) ms", -scene["t_first_s"] * 1e3)
    _check(text, r"at frame ([\d.]+) \(t = 0\)", -scene["t_first_s"] * scene["fps"])
    _check(text, r"at v0 = ([\d.]+) m/s", v0)
    _check(text, r"= ([\d.]+) s/cm x ([\d.]+) cm/s x ([\d.]+) m/s\^2 = ([\d.]+) m/s\^2",
           alpha_cm, v0 * 100, g, a)
    _check(text, r"stops after ([\d.]+) s, ([\d.]+) cm deep", t_stop,
           (v0 * t_stop - a * t_stop**2 / 2) * 100)
    _check(text, r"at (\d+) px/cm \(the disk is ([\d.]+) px across\)", scene["px_per_cm"],
           scene["diameter_m"] * 100 * scene["px_per_cm"])
    assert scene["exposure"] == 0.5 and "Half-frame exposure" in text
