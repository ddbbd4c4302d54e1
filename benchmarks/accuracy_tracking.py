"""Tracking accuracy on rendered footage with a known path (docs/tracking-accuracy.md).

Renders drops with :mod:`tracking.artificial` (640 x 480 px, 12 px/cm, 1000 fps, the
paper's v0 = 2.38 m/s and a = alpha v0 g, the disk entering through the top edge) in
three conditions and several seeds, tracks them with :func:`tracking.track_frames`
and prints the errors against the truth.

    .venv/bin/python benchmarks/accuracy_tracking.py [--seeds 3] [--quick]
"""

import argparse
import time

import numpy as np

from tracking import DropScene, render_drop, track_frames

CASES = {
    "clean (plain backdrop)": dict(grains=False, ejecta=0),
    "grains, ejecta, closing crater (dark)": dict(),
    "grains, ejecta, closing crater (bright)": dict(projectile="bright"),
    "+ blur, noise, flicker, vignetting, JPEG (dark)": dict(
        exposure=1.0, n_sub=4, noise=5.0, flicker=0.02, vignetting=0.15, jpeg_quality=70),
    "+ blur, noise, flicker, vignetting, JPEG (bright)": dict(
        projectile="bright", exposure=1.0, n_sub=4, noise=5.0, flicker=0.02, vignetting=0.15,
        jpeg_quality=70),
}


def evaluate(scene):
    frames, truth = render_drop(scene)
    a = truth.attrs
    kw = {"surface_y_px": a["surface_y_px"]} if not scene.grains else {}
    t0 = time.perf_counter()
    r = track_frames(frames, fps=scene.fps, **kw)
    wall = time.perf_counter() - t0
    d = r.trajectory.data
    found = d["found"].to_numpy()
    in_view = truth["in_view"].to_numpy()
    e2 = (d["x_px"] - truth["x_px"]) ** 2 + (d["y_px"] - truth["y_px"]) ** 2
    e2 = e2.to_numpy()
    edge = truth["at_edge"].to_numpy()
    v_px = a["v0_m_s"] / a["m_per_px"] / a["fps"]
    m = r.meta
    return dict(
        rms=float(np.sqrt(np.nanmean(e2[found]))),
        rms_noedge=float(np.sqrt(np.nanmean(e2[found & ~edge]))),
        max=float(np.sqrt(np.nanmax(e2[found]))),
        tracked=float(found[in_view].mean()), n_edge=int((edge & in_view).sum()),
        edge_tracked=float(found[edge & in_view].mean()) if (edge & in_view).any() else 1.0,
        v0_rel=m["v0_m_s"] / a["v0_m_s"] - 1, v0_err_rel=m["v0_err_m_s"] / a["v0_m_s"],
        impact=m["impact_frame"] - a["impact_frame"], impact_tol=max(0.5, 1.0 / v_px),
        scale_rel=m["m_per_px"] / a["m_per_px"] - 1, g=m["g_fit_m_s2"],
        surface=m["surface_y_px"] - a["surface_y_px"], fps=len(frames) / wall,
    )


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="fewer frames (80) per drop")
    args = p.parse_args(argv)
    base = DropScene(n_frames=80 if args.quick else 235)
    print("| condition | seed | centre RMS px (no-edge) | max px | tracked | edge frames | "
          "v0 error | v0 err bar | impact error frames | scale error | g fit | surface px |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, over in CASES.items():
        for seed in range(args.seeds):
            scene = DropScene(**{**base.__dict__, **over, "seed": 100 + seed})
            r = evaluate(scene)
            print(f"| {name} | {100 + seed} | {r['rms']:.3f} ({r['rms_noedge']:.3f}) | "
                  f"{r['max']:.2f} | {100 * r['tracked']:.1f}% | {r['n_edge']} "
                  f"({100 * r['edge_tracked']:.0f}%) | {100 * r['v0_rel']:+.2f}% | "
                  f"{100 * r['v0_err_rel']:.2f}% | "
                  f"{r['impact']:+.3f} (tol {r['impact_tol']:.2f}) | "
                  f"{100 * r['scale_rel']:+.3f}% | {r['g']:.3f} | {r['surface']:+.2f} |",
                  flush=True)


if __name__ == "__main__":
    main()
