"""``granimpact track``: footage -> trajectories, a shell over :func:`tracking.track_videos`."""

from __future__ import annotations

import sys


def register(subparsers):
    """Add the ``track`` subcommand."""
    p = subparsers.add_parser(
        "track",
        help="track the projectile in high-speed footage and write its trajectory",
        description=(
            "Track the projectile in each VIDEO (AVI, MP4, MOV, or a folder of numbered "
            "TIFF/PNG frames) and write DIR/<stem>.csv and DIR/<stem>.json: y(t) of the "
            "projectile's bottom below the initial bed surface, with t = 0 at impact, v0 "
            "and the fitted g."
        ),
    )
    p.add_argument("videos", nargs="+", metavar="VIDEO", help="video files or frame folders")
    p.add_argument("--fps", type=float, default=None,
                   help="the camera's recording rate, frames/s (required; the file's rate "
                        "is a playback rate)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--diameter-cm", type=float, default=4.46,
                   help="projectile diameter, cm (default 4.46, the paper's)")
    p.add_argument("--px-per-cm", type=float, default=None, metavar="S",
                   help="image scale, px/cm (default: measured from the projectile)")
    p.add_argument("--surface-y-px", type=float, default=None, metavar="Y",
                   help="image row of the initial bed surface (default: found in frame 0)")
    p.add_argument("--polarity", choices=("auto", "dark", "bright"), default="auto",
                   help="projectile darker or brighter than its surroundings")
    p.add_argument("--savgol-window", type=int, default=None, metavar="N",
                   help="Savitzky-Golay window for v and a, frames (odd; default ~10 ms)")
    p.add_argument("--overlay", action="store_true",
                   help="also write DIR/<stem>_overlay.avi with the detection drawn on it")
    p.add_argument("--workers", type=int, default=2, help="videos tracked in parallel")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)
    return p


def _run(args) -> int:
    from granimpact.errors import InputError
    from tracking.track import track_videos

    if args.diameter_cm is None or not args.diameter_cm > 0:
        raise InputError(
            f"`--diameter-cm` must be > 0, got {args.diameter_cm}. Pass the projectile's "
            "diameter in centimetres (the paper's is 4.46)."
        )
    results = track_videos(
        args.videos, fps=args.fps, out=args.out, diameter_m=args.diameter_cm / 100.0,
        px_per_cm=args.px_per_cm, surface_y_px=args.surface_y_px, polarity=args.polarity,
        savgol_window=args.savgol_window, overlay=args.overlay, workers=args.workers,
        progress=not args.no_progress,
    )
    failed = []
    for r in results:
        for w in r.warnings:
            print(f"granimpact track: warning: {w}", file=sys.stderr)
        if r.ok:
            m = r.trajectory.meta
            print(f"{r.name}: v0 = {m['v0_m_s']:.4f} +- {m['v0_err_m_s']:.4f} m/s, "
                  f"impact at frame {m['impact_frame']:.2f}, g_fit = {m['g_fit_m_s2']:.2f} "
                  f"m/s^2, {m['frames_found']}/{m['frames_read']} frames tracked")
        else:
            failed.append(r)
    if failed:
        if len(failed) == 1 and len(results) == 1:
            raise InputError(_reason(failed[0]))
        raise InputError(
            f"{len(failed)} of {len(results)} videos gave no trajectory: "
            + "; ".join(_reason(r) for r in failed)
        )
    return 0


def _reason(r):
    reason = r.reason
    return reason if reason.startswith(r.name) else f"{r.name}: {reason}"
