"""Tracking speed: frames per second (targets: 300 at 640 x 480; 100 at 1024 x 768, 5000 fps).

Tracks sample_data/drop_v238.avi (640 x 480, 235 frames, mp4v; decoding
included), a rendered 640 x 480 drop held in memory (decoding excluded), and a
1024 x 768 drop at 5000 fps and 22 px/cm with a mid-grey projectile (darker
than the backdrop, lighter than the grains) held in memory, after a warm-up
run that pays trackpy's import and numba's compilation once. Prints one line
per measurement, with the CPU.

    .venv/bin/python benchmarks/bench_tracking.py [--repeat 3]
"""

import argparse
import os
import platform
import subprocess
import time
import warnings
from pathlib import Path

from tracking import DropScene, render_drop, track_frames, track_video

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "drop_v238.avi"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    frames, _ = render_drop(DropScene(n_frames=235, seed=1))
    big = DropScene(width_px=1024, height_px=768, px_per_cm=22.0, fps=5000.0, v0_m_s=2.38,
                    t_first_s=-0.03, n_frames=400, surface_y_px=420.0, x_px=500.3,
                    levels=(200.0, 110.0, 35.0, 140.0), packing="disordered", seed=2)
    big_frames, _ = render_drop(big)
    t0 = time.perf_counter()
    track_frames(frames[:60], fps=1000)
    print(f"warm-up (import trackpy, compile numba, 60 frames): {time.perf_counter() - t0:.2f} s")
    print(f"machine: {_cpu()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.1f}")
    for label, run, n in [
        (f"video file {SAMPLE.name} (decode + track)", lambda: track_video(SAMPLE, fps=1000),
         235),
        ("frames in memory (track only)", lambda: track_frames(frames, fps=1000), len(frames)),
        ("1024x768, 5000 fps, mid-grey projectile, in memory",
         lambda: track_frames(big_frames, fps=big.fps), len(big_frames)),
    ]:
        best = float("inf")
        for _ in range(args.repeat):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                run()
                best = min(best, time.perf_counter() - t0)
        print(f"{label}: {n} frames in {best:.3f} s = {n / best:.0f} frames/s (best of "
              f"{args.repeat})")


def _cpu():
    """The CPU's model name, as lscpu gives it."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
    except OSError:
        out = ""
    names = [ln.split(":", 1)[1].strip() for ln in out.splitlines()
             if ln.startswith("Model name")]
    return names[0] if names else platform.machine()


if __name__ == "__main__":
    main()
