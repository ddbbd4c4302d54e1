"""Annotated footage: what the tracker saw, frame by frame.

:func:`write_overlay` decodes the footage again and draws, on each frame, the
detected circle and centre (green when found, nothing when not), the initial
bed surface (a dashed red line) and the depth and time (text), into an MJPG
AVI. It is a check for the eye, not a measurement. :func:`write_failing_frames`
draws the frames a run could not trust into one picture.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from granimpact.errors import InputError
from granimpact.formats import atomic_path
from tracking.frames import open_frames


def write_overlay(source, result, path, *, fps=30.0):
    """Write the footage with the tracking drawn on it.

    Parameters
    ----------
    source : str, Path or ndarray
        The footage that was tracked (as given to :func:`tracking.track_video`).
    result : TrackResult
        Its tracking result.
    path : str or Path
        Output video (``.avi``, MJPG).
    fps : float
        Playback rate written in the file.

    Returns
    -------
    Path
    """
    src = open_frames(source)
    pos = result.positions
    if pos is None or len(pos) == 0:
        raise InputError(f"{result.name}: nothing was tracked, so there is nothing to overlay.")
    meta = result.meta
    traj = result.trajectory.data if result.trajectory is not None else None
    radius = float(meta.get("radius_px", np.nanmedian(pos["radius_px"])))
    surface = meta.get("surface_y_px")
    h, w = src.shape
    path = Path(path)
    by_frame = pos.set_index("frame")
    depth = traj.set_index("frame") if traj is not None else None
    with atomic_path(path) as tmp:
        vw = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"MJPG"), float(fps), (w, h))
        if not vw.isOpened():
            raise InputError(f"{path}: OpenCV cannot write an MJPG video here.")
        shift = 4
        f = 1 << shift
        for k, frame in src:
            lo, hi = np.percentile(frame[::4, ::4], [0.5, 99.5])
            img = np.clip((frame - lo) * (255.0 / max(hi - lo, 1.0)), 0, 255).astype(np.uint8)
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
            if surface is not None:
                ys = int(round(surface))
                for x0 in range(0, w, 16):
                    cv2.line(img, (x0, ys), (min(x0 + 8, w - 1), ys), (0, 0, 255), 1)
            if k in by_frame.index:
                row = by_frame.loc[k]
                if bool(row["found"]):
                    cx, cy = float(row["x_px"]), float(row["y_px"])
                    c = (int(round(cx * f)), int(round(cy * f)))
                    cv2.circle(img, c, int(round(radius * f)), (0, 255, 0), 1, cv2.LINE_AA, shift)
                    cv2.drawMarker(img, (int(round(cx)), int(round(cy))), (0, 255, 0),
                                   cv2.MARKER_CROSS, 7, 1)
                label = f"frame {k} {row['flag']}"
                if depth is not None and k in depth.index:
                    d = depth.loc[k]
                    label += f"  t={d['t_s'] * 1000:+.1f} ms"
                    if np.isfinite(d["y_m"]):
                        label += f"  y={d['y_m'] * 100:.2f} cm"
                cv2.putText(img, label, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                            (0, 255, 255), 1, cv2.LINE_AA)
            vw.write(img)
        vw.release()
    return path


_BAD = ("not_found", "jump", "diameter")


def write_failing_frames(source, result, path, *, most=12, tile=160):
    """Draw the frames that failed a check, side by side, into one PNG.

    Each tile is the region around where the projectile was found (or last
    found), with the detected circle in green for a located frame and red for
    a flagged one, and the frame's number and flag.

    Parameters
    ----------
    source : str, Path or ndarray
        The footage that was tracked.
    result : TrackResult
        Its (false) result.
    path : str or Path
        The PNG to write.
    most : int
        Frames drawn at most (spread over the failing ones).
    tile : int
        Tile size, px.

    Returns
    -------
    Path or None
        None when no frame failed or nothing was found to centre on.
    """
    pos = result.positions
    if pos is None or not len(pos):
        return None
    flags = pos["flag"].to_numpy()
    bad = np.flatnonzero(np.isin(flags, _BAD))
    if not len(bad):
        bad = np.flatnonzero(~pos["found"].to_numpy())
    if not len(bad):
        return None
    pick = bad[np.unique(np.linspace(0, len(bad) - 1, min(most, len(bad))).round().astype(int))]
    xs = pos["x_px"].ffill().bfill().to_numpy()
    ys = pos["y_px"].ffill().bfill().to_numpy()
    if not np.isfinite(xs).any():
        return None
    radius = float(result.meta.get("radius_px", np.nanmedian(pos["radius_px"])) or 10.0)
    want = {int(pos["frame"].iat[i]): i for i in pick}
    tiles = []
    for k, frame in open_frames(source):
        i = want.get(k)
        if i is None:
            continue
        half = int(max(2.2 * radius, 20))
        crop = cv2.getRectSubPix(frame, (2 * half + 1, 2 * half + 1), (xs[i], ys[i]))
        lo, hi = np.percentile(crop, [0.5, 99.5])
        img = np.clip((crop - lo) * (255.0 / max(hi - lo, 1.0)), 0, 255).astype(np.uint8)
        img = cv2.cvtColor(cv2.resize(img, (tile, tile)), cv2.COLOR_GRAY2BGR)
        f = tile / (2 * half + 1)
        if bool(pos["found"].iat[i]):
            colour = (0, 255, 0) if flags[i] in ("ok", "edge", "low_contrast") else (0, 0, 255)
            c = (int(round((half + pos["x_px"].iat[i] - xs[i]) * f)),
                 int(round((half + pos["y_px"].iat[i] - ys[i]) * f)))
            cv2.circle(img, c, int(round(radius * f)), colour, 1, cv2.LINE_AA)
        cv2.putText(img, f"{k} {flags[i]}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (0, 255, 255), 1, cv2.LINE_AA)
        tiles.append(img)
        if len(tiles) == len(want):
            break
    if not tiles:
        return None
    cols = min(4, len(tiles))
    rows = -(-len(tiles) // cols)
    sheet = np.zeros((rows * tile, cols * tile, 3), np.uint8)
    for j, t in enumerate(tiles):
        r, c = divmod(j, cols)
        sheet[r * tile:(r + 1) * tile, c * tile:(c + 1) * tile] = t
    path = Path(path)
    with atomic_path(path) as tmp:
        if not cv2.imwrite(str(tmp), sheet):
            raise InputError(f"{path}: OpenCV cannot write a PNG here.")
    return path
