"""Footage of a simulated drop, as a high-speed camera would film it.

A run recorded with ``frame_interval_s`` keeps every grain's position at each
frame (``frames.npz`` in the run folder). :func:`render_footage` draws them
as the experiment looks (paper Fig. 1): a light backdrop, black large
cylinders, grey small ones and a dark projectile, anti-aliased exactly at
sub-pixel precision (:mod:`granimpact.drawing`, shared with the tracker's
renderer), and writes a video the tracker reads like a camera's.

Before impact nothing but free fall happens: the bed is at rest and the
projectile falls at v0 - g t, which velocity Verlet integrates exactly. The
footage therefore starts ``pre_impact_s`` before impact with the projectile
placed on that parabola over the bed's initial state, so that the tracker
can fit the free fall as it does on real footage.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from granimpact import validation as V
from granimpact.drawing import draw_disk, draw_disks
from granimpact.errors import InputError
from granimpact.formats import Run, atomic_path, check_out_file, read_run, write_json

#: Grey levels: backdrop, small grains, large grains, projectile.
LEVELS = (205, 125, 30, 55)
#: The rate written in the video container: a playback rate, as a high-speed
#: camera's export writes; the recording's rate is in the sidecar.
PLAYBACK_FPS = 30.0


def _frames(run) -> tuple[Run, dict]:
    run = run if isinstance(run, Run) else read_run(run)
    return run, run.frames()


def render_footage(run, out, *, px_per_cm: float = 12.0, pre_impact_s: float = 0.05,
                   width_px: int = 640, height_px: int = 480, overwrite: bool = False,
                   progress: bool = True) -> Path:
    """Render a recorded run as a video file.

    Parameters
    ----------
    run : Run or path
        A run folder (or :class:`granimpact.formats.Run`) recorded with frames.
    out : path
        Video to write (``.avi``, Motion-JPEG), atomically.
    px_per_cm : float
        Scale, pixels per centimetre.
    pre_impact_s : float
        Free fall shown before impact, s.
    width_px, height_px : int
        Frame width and height, px, at most; the view is centred on the
        projectile's column, with the bed surface 40% down the frame.
    overwrite : bool
        Replace an existing video at ``out`` (refused otherwise).
    progress : bool
        Show a progress bar.

    Returns
    -------
    Path
        The video. Its container says :data:`PLAYBACK_FPS`, a playback rate
        as a high-speed camera's export does (the AVI writer cannot hold
        rates above 600 fps: it would drop frames); the sidecar ``<out>.json``
        holds the recording's rate ``fps`` (1 / frame interval), px_per_cm, the
        surface row and the true path of the projectile's centre in pixels,
        frame by frame.
    """
    import cv2

    px_per_cm = V.positive("px_per_cm", px_per_cm, "Give the scale in pixels per cm, like 12.")
    pre_impact_s = V.positive("pre_impact_s", pre_impact_s, "Give the free fall to show in s, "
                              "or 0 for none.", allow_zero=True)
    width_px = V.whole("width_px", width_px, minimum=1)
    height_px = V.whole("height_px", height_px, minimum=1)
    out = Path(out)
    if out.suffix.lower() != ".avi":
        raise InputError(f"--out {out} must name an .avi video (Motion-JPEG), like v238.avi.")
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; name the video to write, like {out}/v238.avi.")
    if out.exists() and not overwrite:
        raise InputError(f"--out {out} exists; pass --overwrite to replace it, or another name.")
    check_out_file(out)
    run, fr = _frames(run)
    meta = run.meta
    t = fr["t_s"]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1e-3
    # the recording's rate (1 / dt is 1999.99... at 2000 fps in floating point)
    fps = float(np.round(1.0 / dt, 3))
    g = float(meta["g_m_s2"])
    # the speed at first contact (t = 0); a run made with v0 at the surface states both
    v0 = float(meta.get("v_contact_m_s", meta["v0_m_s"]))
    # the recording starts at impact; prepend the free fall on the analytic parabola
    i0 = int(np.argmin(np.abs(t)))
    n_pre = int(round(pre_impact_s / dt))
    t_pre = t[i0] + dt * np.arange(-n_pre, 0)
    yp0, xp0 = float(fr["proj_y_m"][i0]), float(fr["proj_x_m"][i0])
    times = np.concatenate([t_pre, t[i0:]])
    proj_y = np.concatenate([yp0 - v0 * (t_pre - t[i0]) - 0.5 * g * (t_pre - t[i0]) ** 2,
                             fr["proj_y_m"][i0:]])
    proj_x = np.concatenate([np.full(n_pre, xp0), fr["proj_x_m"][i0:]])

    scale = px_per_cm * 100.0
    w_px, h_px = int(width_px), int(height_px)
    width_m = float(meta["container_width_m"])
    w_px = min(w_px, int(math.ceil(width_m * scale)))
    surface = float(meta["surface_y_m"])
    left = min(max(xp0 - 0.5 * w_px / scale, 0.0), max(width_m - w_px / scale, 0.0))
    top = surface + 0.4 * h_px / scale  # metres at row 0

    def to_px(x_m, y_m):
        return (x_m - left) * scale, (top - y_m) * scale

    r = fr["r_m"]
    large = r > 0.5 * (r.min() + r.max()) if r.max() > r.min() else np.zeros(r.size, bool)
    rp = float(meta["projectile_radius_m"])
    out = Path(out)
    truth = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(times), desc="footage", unit="frame", disable=None)
    with atomic_path(out, suffix=".avi") as tmp:
        vw = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"MJPG"), PLAYBACK_FPS, (w_px, h_px),
                             False)
        if not vw.isOpened():
            raise InputError(f"OpenCV cannot write {out}; give a path ending in .avi.")
        try:
            for f, tf in enumerate(times):
                row = i0 if f < n_pre else i0 + f - n_pre
                gx, gy = to_px(fr["x_m"][row].astype(float), fr["y_m"][row].astype(float))
                img = np.full((h_px, w_px), LEVELS[0], np.float32)
                draw_disks(img, np.column_stack([gx, gy]), r * scale,
                           np.where(large, LEVELS[2], LEVELS[1]))
                px, py = to_px(proj_x[f], proj_y[f])
                draw_disk(img, px, py, rp * scale, LEVELS[3])
                vw.write(np.clip(np.rint(img), 0, 255).astype(np.uint8))
                truth.append((f, float(tf), px, py))
                if bar is not None:
                    bar.update()
        finally:
            vw.release()
            if bar is not None:
                bar.close()
    write_json(out.with_suffix(".json"), {
        "fps": fps, "px_per_cm": px_per_cm, "surface_y_px": (top - surface) * scale,
        "impact_frame": n_pre, "v0_m_s": float(meta["v0_m_s"]),
        "v0_at": meta.get("v0_at", "contact"), "v_contact_m_s": v0,
        "v_surface_m_s": meta.get("v_surface_m_s"), "diameter_m": 2 * rp,
        "truth": {"frame": [t_[0] for t_ in truth], "t_s": [t_[1] for t_ in truth],
                  "x_px": [t_[2] for t_ in truth], "y_px": [t_[3] for t_ in truth]},
        "run": str(run.path) if run.path else None,
    })
    return out
