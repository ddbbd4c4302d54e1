"""Long recordings: 10,000 frames of 640 x 480 at 5000 fps through ``granimpact track``.

The issue's upper length. Renders a drop (v0 1.5 m/s, released from rest in view;
the projectile at rest for four fifths of the recording, as a camera triggered on
the drop records it), writes it as an mp4v AVI, tracks it with the command line in
a child process and prints the child's wall time, frames/s, peak resident memory
and the trajectory against the rendered truth. Two scenes:

- ``plain``: no bed drawn (the surface row given), the disk in full view
  throughout: what a long recording costs where every frame is followed;
- ``bed``: a disordered bed of the default palette, ejecta and a closing crater.

    .venv/bin/python benchmarks/long_video.py [--frames 10000] [--scene plain bed]
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from tracking import DropScene, render_drop

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_tracking import _cpu  # noqa: E402

# the command line in a child that reports its own peak memory, VmHWM (getrusage's
# ru_maxrss survives fork and exec: it would report the parent's rendering)
_CHILD = ("import sys; from granimpact.cli import main; rc = main(sys.argv[1:]); "
          "hwm = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')]; "
          "print('peak_kib', *hwm, file=sys.stderr); sys.exit(rc)")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=10_000)
    p.add_argument("--scene", nargs="+", choices=("plain", "bed"), default=["plain", "bed"])
    p.add_argument("--keep", type=Path, help="folder to keep the videos and the results in")
    args = p.parse_args(argv)
    print(f"machine: {_cpu()}")
    for name in args.scene:
        with tempfile.TemporaryDirectory() as tmp:
            where = (args.keep / name) if args.keep else Path(tmp)
            where.mkdir(parents=True, exist_ok=True)
            run_one(name, args.frames, where)
    return 0


def run_one(name, n_frames, where):
    scene = DropScene(width_px=640, height_px=480, px_per_cm=12.0, fps=5000.0, v0_m_s=1.5,
                      t_first_s=-0.16, n_frames=n_frames, surface_y_px=330.0, x_px=300.4,
                      grains=name == "bed", packing="disordered", ejecta=12, closing_s=0.03,
                      seed=7)
    video = where / "long_drop.avi"
    truth = _render_video(name, scene, video)
    out = where / "tracked"
    cmd = [sys.executable, "-c", _CHILD, "track", str(video), "--fps", str(scene.fps),
           "--out", str(out), "--no-progress"]
    if not scene.grains:
        cmd += ["--surface-y-px", str(truth.attrs["surface_y_px"])]
    t0 = time.perf_counter()
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    peak = [ln for ln in run.stderr.splitlines() if ln.startswith("peak_kib")]
    peak_mib = int(peak[-1].split()[1]) / 1024 if peak else float("nan")
    print(f"{name}: granimpact track exit {run.returncode}, {wall:.1f} s wall (start-up "
          f"included), {scene.n_frames / wall:.0f} frames/s, peak resident memory "
          f"{peak_mib:.0f} MiB")
    if run.returncode != 0:
        said = [ln for ln in run.stderr.splitlines() if "error" in ln]
        print(f"{name}: {said[-1] if said else run.stderr.strip()[-300:]}")
        return
    traj = pd.read_csv(out / "long_drop.csv")
    meta = json.loads((out / "long_drop.json").read_text())
    m = traj.merge(truth, on="frame", suffixes=("", "_true"))
    found = m["found"].astype(bool) & m["x_px"].notna()
    err = np.hypot(m["x_px"] - m["x_px_true"], m["y_px"] - m["y_px_true"])[found]
    in_view = m["in_view"] & ~m["at_edge"]
    flags = traj["flag"].value_counts().to_dict()
    print(f"{name}: located {int(found.sum())} of the {int(in_view.sum())} frames with the "
          f"disk whole in view; centre RMS {float(np.sqrt(np.mean(err**2))):.3f} px; v0 "
          f"{100 * (meta['v0_m_s'] / scene.v0_m_s - 1):+.2f}%; impact "
          f"{meta['impact_frame'] - truth.attrs['impact_frame']:+.2f} frames; flags {flags}")
    by_flag = ", ".join(f"{f} {float(np.sqrt(np.mean(err[m['flag'][found] == f] ** 2))):.3f}"
                        for f in sorted(set(m["flag"][found])))
    print(f"{name}: centre RMS by flag, px: {by_flag}; frames not located with the disk in "
          f"view: {int((in_view & ~found).sum())}")
    for w in meta.get("warnings", []):
        print(f"{name}: warning: {w[:200]}")


def _render_video(name, scene, video):
    """Render ``scene`` into ``video``; returns the truth (the frames are freed on return,
    before the child that tracks them is started)."""
    t0 = time.perf_counter()
    frames, truth = render_drop(scene)
    print(f"{name}: rendered {len(frames)} frames of {frames.shape[2]}x{frames.shape[1]} in "
          f"{time.perf_counter() - t0:.0f} s")
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 30.0,
                             (frames.shape[2], frames.shape[1]), isColor=False)
    for f in frames:
        writer.write(f)
    writer.release()
    return truth


if __name__ == "__main__":
    sys.exit(main())
