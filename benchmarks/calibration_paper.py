"""The paper's question and the cost of a calibration (docs/calibration.md).

``paper``: calibrate mu and gamma_s on the bundled 2.38 m/s sample (tracked at 1000 fps),
then predict drops at 1.12 and 3.63 m/s: footage rendered as the sample was
(:mod:`tracking.artificial`, the paper's constant deceleration, alpha = 0.0064 s/cm) and
tracked the same way, and say whether the calibrated model gives a = alpha v0 g with one
alpha. ``identify``: the known answer; an "experiment" simulated at known parameters on a
bed seed the calibration never uses (its trajectory sampled at 1 kHz, or with
``--footage PX_PER_CM`` filmed by ``granimpact footage`` and tracked), calibrated from the
paper's values; prints the recovered values and the
uncertainty the calibration reports, for each point of ``POINTS``.

Usage::

    python benchmarks/calibration_paper.py paper OUT [--budget 40] [--seeds 2] [--workers 2]
    python benchmarks/calibration_paper.py identify OUT [--preset tiny] [--budget 30] \
        [--seeds 4] [--v0 2.0] [--window 0,0.03] [--duration 0.07] [--dt 5e-6] [--points 3] \
        [--footage 10]

Each step prints its wall time and the CPU (lscpu); a step run again reuses its finished
trials and runs (the calibration's keys).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "sample_data"))
sys.path.insert(0, str(HERE))

POINTS = ({"mu": 0.45, "gamma_s_per_s": 1.6e4}, {"mu": 0.2, "gamma_s_per_s": 4e3},
          {"mu": 0.7, "gamma_s_per_s": 3e4})
"""The known points of ``identify``: the issue's (0.45, 1.6e4) and two others."""

EXPERIMENT_SEED = 100
"""The bed seed of ``identify``'s experiments: the calibrations use seeds 0, 1, ..."""


def _say(t0, msg):
    print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", flush=True)


def _track(video: Path, out: Path) -> Path:
    import tracking

    tracking.track_videos([video], fps=1000.0, out=out, progress=False)
    return out / f"{video.stem}.csv"


def _footage(v0: float, out: Path) -> Path:
    """The sample's scene at another v0 (the frame made tall enough for the deeper stop)."""
    from make_sample_video import SCENE

    from granimpact import constants as C
    from tracking.artificial import render_drop, write_video

    a = SCENE.alpha_s_cm * v0 * 100 * C.G_M_S2
    depth_cm = v0 ** 2 / (2 * a) * 100
    height = int(SCENE.surface_y_px + (depth_cm + SCENE.diameter_m * 100 + 3) * SCENE.px_per_cm)
    height = max(SCENE.height_px, height + (-height) % 16)
    scene = dataclasses.replace(SCENE, v0_m_s=v0, height_px=height, seed=int(v0 * 100))
    frames, _ = render_drop(scene)
    path = out / f"drop_v{int(round(v0 * 100))}.avi"
    out.mkdir(parents=True, exist_ok=True)
    write_video(frames, path, fps=30.0, codec="mp4v")
    return path


def paper(out: Path, *, budget: int, seeds: int, workers: int | None) -> None:
    from bench_tracking import _cpu

    from granimpact.calibration import calibrate, predict
    from granimpact.pipeline import SAMPLE_VIDEO

    t0 = time.perf_counter()
    _say(t0, f"CPU: {_cpu()}")
    sample = _track(SAMPLE_VIDEO, out / "track")
    others = [_track(_footage(v, out / "footage"), out / "track") for v in (1.12, 3.63)]
    _say(t0, f"tracked {sample.name}, {', '.join(p.name for p in others)}")
    t1 = time.perf_counter()
    cal = calibrate(sample, out=out / "calibration", budget=budget, seeds=seeds,
                    workers=workers, progress=False)
    n_runs = sum(len(t.get("run_keys", [])) for t in cal["trials"])
    _say(t0, f"calibration: {time.perf_counter() - t1:.0f} s for {len(cal['trials'])} "
             f"trials ({n_runs} runs), budget {budget}, {seeds} seeds")
    for k in cal["fitted"]:
        u = cal["uncertainty"][k]
        _say(t0, f"  {k} = {cal['parameters'][k]:.4g} +- {u['sigma']} "
                 f"[{u['interval'][0]:.4g}, {u['interval'][1]:.4g}; two sigma "
                 f"{u['interval_2sigma'][0]:.4g}, {u['interval_2sigma'][1]:.4g}] "
                 f"({cal['uncertainty_method']})")
    _say(t0, f"  loss at best {cal['loss_at_best']:.4g} (expected {cal['loss']['expected']}), "
             f"paper's values {cal['trials'][0]['loss']:.4g}, noise {cal['noise']['loss']}, "
             f"rise {cal['noise']['rise']}, realization {cal['noise']['realization']}")
    if cal["caution"]:
        _say(t0, f"  caution: {cal['caution']}")
    t1 = time.perf_counter()
    pred = predict(out / "calibration" / "calibration.json", [sample, *others],
                   out=out / "prediction", workers=workers, progress=False)
    _say(t0, f"prediction: {time.perf_counter() - t1:.0f} s")
    for d in pred["drops"]:
        _say(t0, f"  {d['name']}: v0 {d['v0_m_s']:.4f} m/s, loss {d['loss']:.4g}, "
                 f"rms dy {d['rms_y_m'] * 100:.3g} cm, rms dv {d['rms_v_m_s'] * 100:.3g} cm/s")
    _say(t0, f"  alpha (s/cm): {json.dumps(pred['alpha_s_per_cm'])}")
    import pandas as pd

    from granimpact import constants as C

    runs = pd.read_csv(out / "prediction" / "report" / "runs.csv")
    runs["a_v0g_s_per_cm"] = runs["a_m_s2"] / (runs["v0_m_s"] * 100 * C.G_M_S2)
    for (source, v0), g in runs.groupby(["source", "v0_m_s"]):
        vals = g["a_v0g_s_per_cm"].to_numpy()
        _say(t0, f"  {source} v0 {v0:.3f} m/s: a/(v0 g) = "
                 + ", ".join(f"{x:.5f}" for x in vals) + " s/cm")


def _filmed(run, px_per_cm: float, out: Path) -> Path:
    """A recorded run filmed by ``granimpact footage`` (1 kHz, 20 ms of free fall) and
    tracked by ``granimpact track`` with nothing given but the rate and the projectile's
    diameter (a lab knows both): the experiment's CSV."""
    import simulate
    import tracking

    video = simulate.render_footage(run, out / "experiment.avi", px_per_cm=px_per_cm,
                                    pre_impact_s=0.02, width_px=640, height_px=480,
                                    progress=False)
    side = json.loads(video.with_suffix(".json").read_text())
    tracking.track_videos([video], fps=side["fps"], diameter_m=side["diameter_m"],
                          out=out / "tracked", progress=False)
    return out / "tracked" / f"{video.stem}.csv"


def identify(out: Path, *, preset: str, budget: int, seeds: int, v0: float, window,
             duration: float, dt: float, workers: int | None, points: int = 3,
             footage: float | None = None) -> None:
    from bench_tracking import _cpu

    import simulate
    from granimpact.calibration import calibrate
    from granimpact.formats import surface_crossing_s, write_trajectory

    t0 = time.perf_counter()
    _say(t0, f"CPU: {_cpu()}")
    rows = []
    for i, point in enumerate(POINTS[:points]):
        # the experiment: simulated at the known point (v0 at first contact), filmed and
        # tracked once; a run again finds it (``point.json`` says what it was made of)
        made = {"point": point, "v0_m_s": v0, "v0_at": "contact", "preset": preset,
                "seed": EXPERIMENT_SEED, "duration_s": duration, "dt_s": dt,
                "footage_px_per_cm": footage}
        mark = out / f"point{i}" / "point.json"
        tracked = out / f"point{i}" / "tracked" / "experiment.csv"
        if footage and tracked.exists() and mark.exists() and json.loads(
                mark.read_text()) == made:
            _say(t0, f"point {i}: the experiment filmed and tracked before, {tracked}")
            run = None
        else:
            run = simulate.run_drop(v0, preset=preset, duration_s=duration, dt_s=dt,
                                    seed=EXPERIMENT_SEED, snapshot_times_s=(),
                                    contact_windows_s=(), progress=False,
                                    frame_interval_s=1e-3 if footage else 0.0, **point)
        if footage:
            if run is not None:
                tracked = _filmed(run, footage, out / f"point{i}")
                mark.write_text(json.dumps(made))
            meta = json.loads(tracked.with_suffix(".json").read_text())
            _say(t0, f"filmed at {footage:g} px/cm and tracked: v0 {meta['v0_m_s']:.4f} m/s "
                     f"(true {v0}), g {meta['g_fit_m_s2']:.3f} m/s^2")
            t1 = time.perf_counter()
            cal = calibrate(tracked, out=out / f"point{i}" / "calibration", preset=preset,
                            dt_s=dt, window_s=window, budget=budget, seeds=seeds,
                            workers=workers, progress=False)
            rows.append(_row(point, cal, t1))
            _say(t0, json.dumps(rows[-1]))
            continue
        d = run.trajectory.data
        shift, _ = surface_crossing_s(d)
        d = d.assign(t_s=d["t_s"] - shift)
        step = max(1, int(round(1e-3 / (d["t_s"].iloc[1] - d["t_s"].iloc[0]))))
        d = d.iloc[::step][["t_s", "y_m", "v_m_s", "a_m_s2"]].reset_index(drop=True)
        exp = out / f"point{i}" / "experiment"
        write_trajectory(exp, d, {"source": "tracking", "v0_m_s": v0,
                                  "made_by": f"simulate.run_drop {point}, seed "
                                             f"{EXPERIMENT_SEED}, {preset}, sampled at 1 kHz"})
        t1 = time.perf_counter()
        cal = calibrate(exp.with_suffix(".csv"), out=out / f"point{i}" / "calibration",
                        preset=preset, dt_s=dt, window_s=window, budget=budget, seeds=seeds,
                        workers=workers, progress=False)
        rows.append(_row(point, cal, t1))
        _say(t0, json.dumps(rows[-1]))
    print("| truth mu, gamma_s | found mu (1 sigma; 2 sigma) | found gamma_s (1 sigma; 2 sigma) "
          "| inside 1 sigma | inside 2 sigma | loss at best / rise | paper's values' loss "
          "| edge trials |")
    yn = {True: "yes", False: "no"}
    for r in rows:
        m, g = r["mu"], r["gamma_s_per_s"]
        print(f"| {r['truth']['mu']:g}, {r['truth']['gamma_s_per_s']:.3g} | {m['found']:.3f} "
              f"({m['interval'][0]:.3f}-{m['interval'][1]:.3f}; {m['interval_2sigma'][0]:.3f}-"
              f"{m['interval_2sigma'][1]:.3f}) | {g['found']:.3g} ({g['interval'][0]:.3g}-"
              f"{g['interval'][1]:.3g}; {g['interval_2sigma'][0]:.3g}-"
              f"{g['interval_2sigma'][1]:.3g}) | {yn[m['truth_inside']]}, "
              f"{yn[g['truth_inside']]} | {yn[m['truth_inside_2sigma']]}, "
              f"{yn[g['truth_inside_2sigma']]} | {r['loss_at_best']:.3g} / {r['rise']:.2g} | "
              f"{r['paper_loss']:.3g} | {r['edge_trials']} |")


def _row(point: dict, cal: dict, t1: float) -> dict:
    first = cal["trials"][0]
    row = {"truth": point, "wall_s": round(time.perf_counter() - t1, 1),
           "method": cal["uncertainty_method"], "loss_at_best": cal["loss_at_best"],
           "noise": cal["noise"]["loss"], "rise": cal["noise"]["rise"],
           "realization": cal["noise"]["realization"], "caution": cal["caution"],
           "paper_loss": first["loss"], "paper_params": first["params"],
           "edge_trials": sum(t["kind"] == "edge" for t in cal["trials"]),
           "runs": len({k for t in cal["trials"] for k in t.get("run_keys", [])})}
    for k, truth in point.items():
        u = cal["uncertainty"][k]
        lo, hi = u["interval"]
        lo2, hi2 = u["interval_2sigma"]
        row[k] = {"found": cal["parameters"][k], "sigma": u["sigma"],
                  "interval": [lo, hi], "truth_inside": bool(lo <= truth <= hi),
                  "interval_2sigma": [lo2, hi2], "truth_inside_2sigma": bool(lo2 <= truth <= hi2)}
    return row


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("paper", "identify"))
    ap.add_argument("out", type=Path)
    ap.add_argument("--budget", type=int)
    ap.add_argument("--seeds", type=int)
    ap.add_argument("--workers", type=int)
    ap.add_argument("--preset", default="tiny")
    ap.add_argument("--v0", type=float, default=2.0)
    ap.add_argument("--window", default="0,0.03")
    ap.add_argument("--duration", type=float, default=0.07)
    ap.add_argument("--dt", type=float, default=5e-6)
    ap.add_argument("--points", type=int, default=len(POINTS), help="the first N of POINTS")
    ap.add_argument("--footage", type=float, metavar="PX_PER_CM",
                    help="identify: film each experiment at this scale and track it")
    a = ap.parse_args(argv)
    if a.what == "paper":
        paper(a.out, budget=a.budget or 40, seeds=a.seeds or 2, workers=a.workers)
    else:
        identify(a.out, preset=a.preset, budget=a.budget or 30, seeds=a.seeds or 4, v0=a.v0,
                 window=tuple(float(x) for x in a.window.split(",")), duration=a.duration,
                 dt=a.dt, workers=a.workers, points=a.points, footage=a.footage)


if __name__ == "__main__":
    main()
