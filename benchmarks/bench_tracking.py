"""Tracking speed: frames per second on 640 x 480 footage (target: at least 300).

Tracks sample_data/drop_v238.avi (640 x 480, 235 frames, mp4v; decoding
included) and a rendered 640 x 480 drop held in memory (decoding excluded),
after a warm-up run that pays trackpy's import and numba's compilation once.
Prints one line per measurement.

    .venv/bin/python benchmarks/bench_tracking.py [--repeat 3]
"""

import argparse
import os
import platform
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
    t0 = time.perf_counter()
    track_frames(frames[:60], fps=1000)
    print(f"warm-up (import trackpy, compile numba, 60 frames): {time.perf_counter() - t0:.2f} s")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    for label, run, n in [
        (f"video file {SAMPLE.name} (decode + track)", lambda: track_video(SAMPLE, fps=1000),
         235),
        ("frames in memory (track only)", lambda: track_frames(frames, fps=1000), len(frames)),
    ]:
        best = float("inf")
        for _ in range(args.repeat):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                run()
                best = min(best, time.perf_counter() - t0)
        print(f"{label}: {n} frames 640x480 in {best:.3f} s = {n / best:.0f} frames/s (best of "
              f"{args.repeat})")


if __name__ == "__main__":
    main()
