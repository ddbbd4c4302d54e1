"""``granimpact demo``: the main job on the bundled sample.

footage -> trajectory -> matched simulation -> fits -> report:

1. ``tracking.track_videos`` on ``sample_data/drop_v238.avi`` (1000 fps);
2. ``compare.report.write_report(..., simulate=True)``: a simulation of the
   paper's model at the measured v0, on the shipped paper bed, then every fit
   for both and the HTML report.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from granimpact.errors import InputError

SAMPLE = Path(__file__).resolve().parent.parent / "sample_data"
VIDEO = SAMPLE / "drop_v238.avi"
FPS = 1000.0


def demo(out="demo-out", *, preset: str = "paper", duration_s: float = 0.2,
         snapshot_times_s=(0.02, 0.05, 0.12, 0.2), progress: bool = True) -> dict:
    """Run the whole chain on the bundled sample video; return the manifest.

    Parameters
    ----------
    out : path
        Output folder: ``track/``, ``report/`` (with ``simulations/``) and
        ``manifest.json``.
    preset : str
        Simulation preset (default ``"paper"``: the shipped 15,000-grain bed).
    duration_s : float
        Simulated time after impact, s.
    snapshot_times_s : tuple of float
        Bed snapshots for the force distributions, s.
    """
    from compare.report import write_report
    from tracking import track_videos

    if not VIDEO.exists():
        raise InputError(f"the sample video {VIDEO} is missing; run from a full clone.")
    out = Path(out)
    steps = []
    t0 = time.perf_counter()

    def say(msg):
        print(f"[demo {time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    say(f"1/2 tracking {VIDEO.name} at {FPS:g} fps")
    track_videos([VIDEO], fps=FPS, out=out / "track", progress=progress)
    traj = out / "track" / f"{VIDEO.stem}.csv"
    meta = json.loads(traj.with_suffix(".json").read_text())
    steps.append({"step": "track", "input": str(VIDEO), "output": str(traj),
                  "v0_m_s": meta["v0_m_s"], "g_fit_m_s2": meta.get("g_fit_m_s2")})
    say(f"    v0 = {meta['v0_m_s']:.4f} m/s, g fit = {meta.get('g_fit_m_s2', float('nan')):.3f}")

    say(f"2/2 simulating the paper's model at that v0 ({preset} preset, {duration_s:g} s), "
        "then fits and report")
    times = tuple(t for t in snapshot_times_s if t <= duration_s)
    # the sample films the paper's projectile, whose mass the camera cannot see: give it,
    # so that the experiment's force on the projectile, m (g - a), is reported too
    from simulate import get_preset

    mass_kg = get_preset(preset).projectile.mass_kg
    page = write_report([traj], simulate=True, out=out / "report", preset=preset,
                        duration_s=duration_s, snapshot_times_s=times, progress=progress,
                        projectile_mass_kg=mass_kg)
    steps.append({"step": "simulate+compare+report", "preset": preset,
                  "duration_s": duration_s, "output": str(page)})
    manifest = {"ran": "footage -> trajectory -> matched simulation -> fits -> report",
                "steps": steps, "wall_s": round(time.perf_counter() - t0, 1)}
    from granimpact._io import write_json

    write_json(out / "manifest.json", manifest)
    say(f"done: open {page}")
    return manifest


def _run(args) -> int:
    manifest = demo(args.out, preset=args.preset, duration_s=args.duration,
                    progress=not args.no_progress)
    print(json.dumps(manifest))
    return 0


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job on the bundled sample",
                       description="Track the sample video, simulate the matching impact, fit "
                                   "both and write the report.")
    p.add_argument("--out", default="demo-out")
    p.add_argument("--preset", default="paper")
    p.add_argument("--duration", type=float, default=0.2, help="simulated time, s")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_run)
