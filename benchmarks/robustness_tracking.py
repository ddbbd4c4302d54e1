"""Tracking robustness over random draws of footage (docs/tracking-accuracy.md).

Each draw is a drop rendered by :func:`tracking.random_scene` over the space of
footage a lab films (grey levels in any order, illumination, noise, blur,
compression, frame sizes, scales, rates, v0 0.5-4 m/s, rotation, lattice and
disordered beds, ejecta, markers and highlights), or, for the ``simulated``
category (run first), a small bed simulated by ``granimpact simulate --frames`` and filmed
by ``granimpact footage`` (the simulator's own grains and motion; the truth is
the footage's sidecar). Every draw is tracked with no hint but what a user
would know: the rate only where the file does not hold it, the surface row
only for ``clean`` (which has no bed).

Each draw ends in one of four outcomes:

- **meets all**: a trajectory, and every target met (centre RMS <= 0.1 px
  clean, <= 0.15 px among grains, <= 0.3 px with noise/blur/compression;
  >= 99% of in-view frames tracked; v0 within 0.5%; impact within half a
  frame or 1 px of surface; scale within 0.3%);
- **flagged**: a trajectory that misses a target, written with its flagged
  frames or warnings;
- **stopped**: no trajectory, with a one-line reason;
- **wrong, unflagged**: a trajectory that misses a target with nothing
  flagged: the outcome that must never happen. Among these, **gross** ones
  are far off (centre RMS > 1 px, < 90% of in-view frames, v0 > 2% or scale
  > 1% off, impact > 3 tolerances off).

    .venv/bin/python benchmarks/robustness_tracking.py --draws 300 [--simulated 10]
        [--out robustness.csv] [--seed0 0] [--workers 2] [--frames N] [--overexpose]

A clip ends 20 ms after the projectile stops, at most 500 frames. ``--frames N``
records every analytic draw on to N frames (the camera left recording: the
projectile at rest in the bed for the rest of the clip; at 8 bits where the draw
has 12, to keep the rendered clip in memory). ``--overexpose`` films every analytic
draw with too much light: its grey levels times a gain of 1.2-3, clipped at the
sensor's full scale (the edge's pixels beyond it read it; the tracker warns).
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from granimpact.errors import InputError
from tracking import TrackOptions, open_frames, render_drop, track_frames, track_video
from tracking.artificial import CATEGORIES, random_scene

TARGET_RMS = {"clean": 0.1, "grains": 0.15, "defects": 0.3}


def rms_target(scene) -> float:
    """The centre target a draw is held to: by what it holds."""
    if scene.noise > 0 or scene.exposure > 0 or scene.jpeg_quality is not None:
        return TARGET_RMS["defects"]
    return TARGET_RMS["grains"] if scene.grains else TARGET_RMS["clean"]


def judge(result, truth_xy, in_view, *, v0, impact_frame, m_per_px, fps, target):
    """Errors of a result against the truth, and whether each target is met."""
    out = {"ok": bool(result.ok), "flagged": bool(result.flagged), "reason": result.reason}
    if not result.ok:
        return out
    d = result.trajectory.data
    m = result.meta
    found = d["found"].to_numpy() & np.isfinite(d["x_px"].to_numpy())
    e = np.hypot(d["x_px"].to_numpy() - truth_xy[:, 0], d["y_px"].to_numpy() - truth_xy[:, 1])
    rms = float(np.sqrt(np.mean(e[found] ** 2))) if found.any() else float("inf")
    tracked = float(found[in_view].mean()) if in_view.any() else 0.0
    v_px = v0 / m_per_px / fps
    tol = max(0.5, 1.0 / v_px)
    out.update(
        rms_px=rms, max_px=float(e[found].max()) if found.any() else float("inf"),
        tracked=tracked, v0_rel=m["v0_m_s"] / v0 - 1,
        impact_frames=m["impact_frame"] - impact_frame, impact_tol=tol,
        impact_err=m.get("impact_frame_err", np.nan), v0_err_rel=m["v0_err_m_s"] / v0,
        surface_err_px=m.get("depth_errors", {}).get("surface_px", np.nan),
        scale_rel=m["m_per_px"] / m_per_px - 1, g=m["g_fit_m_s2"],
        rotation_deg=m["rotation"]["angle_deg"],
        rotation_err_deg=m["rotation"]["angle_err_deg"],
        rotation_source=m["rotation"]["source"], flagged_frames=m.get("flagged_frames", 0),
        clipped=max(m.get("edge_clipped_share", {}).values(), default=0.0),
        warnings=len(result.warnings),
    )
    out["gross"] = bool(rms > 1.0 or tracked < 0.9 or abs(out["v0_rel"]) > 0.02
                        or abs(out["scale_rel"]) > 0.01 or abs(out["impact_frames"]) > 3 * tol)
    out["meets"] = bool(rms <= target and tracked >= 0.99 and abs(out["v0_rel"]) <= 0.005
                        and abs(out["impact_frames"]) <= tol and abs(out["scale_rel"]) <= 0.003)
    return out


def run_scene(seed, category, frames=None, overexpose=False):
    scene = random_scene(seed, category)
    if frames:
        # the same draw, the camera left recording
        scene = replace(scene, n_frames=max(frames, scene.n_frames), bit_depth=8)
    if overexpose:
        # the same draw filmed with too much light or gain: every level times 1.2-3, those
        # beyond the sensor's full scale clipped (drawn apart, so the rest of the draw stands)
        gain = float(np.random.default_rng([seed, 31]).uniform(1.2, 3.0))
        scene = replace(scene, levels=tuple(gain * v for v in scene.palette),
                        marker_level=gain * scene.marker_level)
    frames, truth = render_drop(scene)
    a = truth.attrs
    kw = {"surface_y_px": a["surface_y_px"]} if not scene.grains else {}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if scene.bit_depth == 12:
                # 12-bit frames as the camera's own file would give them: scaled to 0-255
                frames = frames.astype(np.float32) * np.float32(255 / 4095)
            r = track_frames(frames, TrackOptions(fps=scene.fps, **kw))
    except InputError as exc:
        return scene, {"ok": False, "flagged": False, "reason": str(exc), "raised": True,
                       "wall_s": time.perf_counter() - t0, "n": len(frames)}
    wall = time.perf_counter() - t0
    res = judge(r, truth[["x_px", "y_px"]].to_numpy(), truth["in_view"].to_numpy(),
                v0=scene.v0_m_s, impact_frame=a["impact_frame"], m_per_px=a["m_per_px"],
                fps=scene.fps, target=rms_target(scene))
    res.update(wall_s=wall, n=len(frames), target=rms_target(scene))
    return scene, res


def run_simulated(seed, work: Path):
    """A small simulated bed filmed by `granimpact footage`, tracked like a user's video."""
    rng = np.random.default_rng([seed, 11])
    v0 = float(rng.uniform(0.5, 3.0))
    ppc = float(rng.uniform(10, 24))
    fps = float(rng.choice([1000, 2000]))
    d = work / f"sim{seed}"
    run = [sys.executable, "-m", "granimpact"]
    subprocess.run(run + ["simulate", "--v0", f"{v0:.3f}", "--preset", "tiny", "--duration",
                          "0.05", "--frames", f"{1 / fps:.6g}", "--contact-windows", "none",
                          "--seed", str(seed % 3), "--out", str(d / "run"), "--no-progress"],
                   check=True, capture_output=True)
    subprocess.run(run + ["footage", str(d / "run"), "--out", str(d / "drop.avi"),
                          "--px-per-cm", f"{ppc:.3f}", "--height", str(int(rng.choice(
                              [200, 240, 320]))), "--pre-impact", "0.03", "--no-progress"],
                   check=True, capture_output=True)
    side = json.loads((d / "drop.json").read_text())
    tr = side["truth"]
    xy = np.column_stack([tr["x_px"], tr["y_px"]])
    h, w = open_frames(d / "drop.avi").shape
    in_view = (xy[:, 0] >= -0.5) & (xy[:, 0] <= w - 0.5) & (xy[:, 1] >= -0.5) & (
        xy[:, 1] <= h - 0.5)
    # the impact as the tracker defines it: the true free fall carried to the surface line
    k0 = side["impact_frame"]
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = track_video(d / "drop.avi", fps=side["fps"], diameter_m=side["diameter_m"])
    except InputError as exc:
        return {"ok": False, "flagged": False, "reason": str(exc), "raised": True,
                "category": "simulated", "seed": seed}
    wall = time.perf_counter() - t0
    impact = float("nan")
    if r.ok:
        radius_px = side["diameter_m"] / 2 * side["px_per_cm"] * 100
        frames = np.arange(k0 + 1)
        c2, c1, c0 = np.polyfit(frames - k0, xy[: k0 + 1, 1] + radius_px, 2)
        s = r.meta["surface_y_px"]
        disc = c1**2 - 4 * c2 * (c0 - s)
        impact = k0 + (-c1 + np.sqrt(max(disc, 0.0))) / (2 * c2) if c2 else float("nan")
        # v0 the tracker must report: the true free fall's speed at that line
        v_line = (c1 + 2 * c2 * (impact - k0)) * side["fps"] / (side["px_per_cm"] * 100)
    else:
        v_line = side["v0_m_s"]
    res = judge(r, xy, in_view, v0=v_line, impact_frame=impact,
                m_per_px=0.01 / side["px_per_cm"], fps=side["fps"],
                target=TARGET_RMS["grains"])
    res.update(category="simulated", seed=seed, wall_s=wall, n=len(xy),
               target=TARGET_RMS["grains"],
               width=w, height=h, px_per_cm=side["px_per_cm"], fps=side["fps"], v0=v0)
    return res


COLUMNS = ("category", "seed", "outcome", "ok", "flagged", "meets", "gross", "rms_px", "max_px",
           "target", "tracked", "v0_rel", "v0_err_rel", "impact_frames", "impact_tol",
           "impact_err", "surface_err_px", "scale_rel", "g", "rotation_deg", "rotation_err_deg",
           "rotation_source", "flagged_frames", "clipped", "warnings", "width", "height",
           "px_per_cm", "fps", "v0", "rotation", "marker", "bits", "n", "wall_s", "reason")


def _row(r):
    return pd.DataFrame([r]).reindex(columns=COLUMNS)


def _keep(r, rows, out, label):
    """Judge a draw's outcome, append it to ``out`` and print its line."""
    r["outcome"] = outcome(r)
    rows.append(r)
    _row(r).to_csv(out, mode="a" if rows[:-1] else "w", header=not rows[:-1], index=False)
    print(f"{label} {r['outcome']:16s} rms {r.get('rms_px', float('nan')):.3f} v0 "
          f"{100 * r.get('v0_rel', float('nan')):+.2f}% imp "
          f"{r.get('impact_frames', float('nan')):+.2f} sc "
          f"{100 * r.get('scale_rel', float('nan')):+.3f}% {r['reason'][:90]}", flush=True)


def _draw(job):
    return run_scene(*job)


def outcome(r) -> str:
    if not r["ok"]:
        return "stopped"
    if r.get("meets"):
        return "meets all"
    return "flagged" if r["flagged"] else "wrong, unflagged"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=300, help="random analytic draws")
    p.add_argument("--simulated", type=int, default=10, help="simulated-bed draws")
    p.add_argument("--seed0", type=int, default=0)
    p.add_argument("--category", choices=CATEGORIES, default=None)
    p.add_argument("--out", default="robustness.csv", help="one row per draw")
    p.add_argument("--workers", type=int, default=1, help="draws rendered and tracked at once")
    p.add_argument("--frames", type=int, default=None,
                   help="every analytic draw a clip of this many frames (long recordings)")
    p.add_argument("--overexpose", action="store_true",
                   help="every analytic draw with its levels times a gain of 1.2-3, clipped "
                        "at the sensor's full scale (a back light or gain too strong)")
    p.add_argument("--table-from", metavar="CSV", help="print the table of a run's rows "
                   "(also of a run stopped early) and exit")
    args = p.parse_args(argv)
    if args.table_from:
        df = pd.read_csv(args.table_from)
        df["ok"] = df["ok"].astype(str).eq("True")
        print(f"{len(df)} draws from {args.table_from}\n")
        return table(df)
    rows = []
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as work:
        for j in range(args.simulated):
            r = run_simulated(args.seed0 + j, Path(work))
            _keep(r, rows, args.out, f"sim {j + 1:3d}:")
    jobs = [(args.seed0 + i, args.category or CATEGORIES[i % len(CATEGORIES)], args.frames,
             args.overexpose) for i in range(args.draws)]
    pool = ProcessPoolExecutor(args.workers) if args.workers > 1 else None
    done = pool.map(_draw, jobs) if pool else map(_draw, jobs)
    for i, ((seed, cat, *_), (scene, r)) in enumerate(zip(jobs, done)):
        r.update(category=cat, seed=seed, width=scene.width_px, height=scene.height_px,
                 px_per_cm=scene.px_per_cm, fps=scene.fps, v0=scene.v0_m_s,
                 rotation=scene.rotation_deg, marker=scene.marker, bits=scene.bit_depth)
        _keep(r, rows, args.out,
              f"{i + 1:4d} {cat:12s} seed {seed:4d} {scene.width_px}x{scene.height_px} "
              f"{scene.px_per_cm:5.1f} px/cm {scene.fps:6.0f} fps v0 {scene.v0_m_s:4.2f}:")
    if pool:
        pool.shutdown()
    df = pd.concat([_row(r) for r in rows], ignore_index=True)
    df.to_csv(args.out, index=False)
    print(f"\nmachine: {platform.processor() or platform.machine()}, "
          f"{time.perf_counter() - t_all:.0f} s; one row per draw in {args.out}\n")
    table(df)


def table(df):
    """Print the table by category of a benchmark's rows."""
    print("| category | draws | meets all | flagged | stopped | wrong, unflagged (gross) | "
          "median centre RMS px | misses: centre, tracked, v0, impact, scale |")
    print("|---|---|---|---|---|---|---|---|")
    for cat, g in [*df.groupby("category", sort=False), ("all", df)]:
        oc = g["outcome"].value_counts()
        ok = g[g["ok"]]
        gross = int((g["outcome"].eq("wrong, unflagged")
                     & g["gross"].astype(str).eq("True")).sum())
        miss = [int((ok["rms_px"] > ok["target"]).sum()), int((ok["tracked"] < 0.99).sum()),
                int((ok["v0_rel"].abs() > 0.005).sum()),
                int((ok["impact_frames"].abs() > ok["impact_tol"]).sum()),
                int((ok["scale_rel"].abs() > 0.003).sum())] if len(ok) else [0] * 5
        print(f"| {cat} | {len(g)} | {oc.get('meets all', 0)} | {oc.get('flagged', 0)} | "
              f"{oc.get('stopped', 0)} | {oc.get('wrong, unflagged', 0)} ({gross}) | "
              f"{ok['rms_px'].median():.3f} | {', '.join(map(str, miss))} |")


if __name__ == "__main__":
    main()
