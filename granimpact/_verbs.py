"""The verbs of the ``granimpact`` command line, each a thin shell over one function.

Every verb names the public function it calls and the options of
:data:`granimpact.options.VOCABULARY` it takes; the defaults are the
function's. Each ends with one line saying what it did and where it wrote
(a JSON line instead with ``--json``).

A verb's name and texts are plain strings (:data:`VERBS`); its arguments,
whose defaults come from the functions' signatures, are added by its
``populate`` only when it is the verb run, so ``granimpact --help`` and each
verb import only what they use.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass

from granimpact.errors import InputError
from granimpact.options import Parser, add_options, keywords


def _done(args, sentence: str, record: dict) -> int:
    """Print the verb's last line: the sentence, or with ``--json`` the record."""
    if getattr(args, "json", False):
        print(json.dumps(record, default=str))
    else:
        print(sentence)
    return 0


@dataclass(frozen=True)
class Verb:
    """One verb: its name, its line in ``granimpact --help``, its page's description,
    and ``populate(parser)``, which imports what the verb calls and adds its arguments."""

    name: str
    help: str
    description: str
    populate: Callable[[Parser], None]


# ------------------------------------------------------------------ track
def _track(args) -> int:
    import tracking

    results = tracking.track_videos(args.videos, **keywords(args))
    failed = []
    for r in results:
        for w in r.warnings:
            print(f"granimpact track: warning: {w}", file=sys.stderr)
        if r.ok:
            m = r.trajectory.meta
            flagged = f", {m['flagged_frames']} flagged" if m.get("flagged_frames") else ""
            print(f"{r.name}: v0 = {m['v0_m_s']:.4f} +- {m['v0_err_m_s']:.4f} m/s, "
                  f"impact at frame {m['impact_frame']:.2f}, g_fit = {m['g_fit_m_s2']:.2f} "
                  f"m/s^2, {m['frames_found']}/{m['frames_read']} frames tracked{flagged}; "
                  f"{m['surface_found']}; gravity {m['rotation']['angle_deg']:+.2f} deg from "
                  f"the image's vertical ({m['rotation']['source']})")
        else:
            failed.append(r)
    if failed:
        def reason(r):
            return r.reason if r.reason.startswith(r.name) else f"{r.name}: {r.reason}"

        if len(failed) == 1 and len(results) == 1:
            raise InputError(reason(failed[0]))
        raise InputError(f"{len(failed)} of {len(results)} videos gave no trajectory: "
                         + "; ".join(reason(r) for r in failed))
    files = [f for r in results for f in r.files]
    return _done(args, f"wrote {len(results)} trajectory(ies) to {args.out}/ "
                       f"({', '.join(f for f in files if f.endswith('.csv'))})",
                 {"out": args.out, "files": files})


def _args_track(p) -> None:
    import tracking

    p.add_argument("videos", nargs="+", metavar="VIDEO",
                   help="camera files, videos or frame folders")
    targets = (tracking.track_videos, tracking.TrackOptions)
    add_options(p, targets, "--fps", "--out", "--diameter-cm", "--px-per-cm",
                "--surface-y-px", "--polarity", "--savgol-window", "--overlay", "--workers",
                "--no-progress", "--json",
                helps={"--out": "folder for <stem>.csv, <stem>.json and manifest.json (or, "
                                "when no trajectory can be trusted, <stem>.positions.csv, "
                                "<stem>.failed.json and <stem>.failing.png)"})
    add_options(p, targets, "--start-frame", "--start-xy", "--roi", "--rotation-deg",
                group="when the automatic start fails")
    p.set_defaults(func=_track)


# ------------------------------------------------------------------ simulate
def _simulate(args) -> int:
    import simulate
    from granimpact import calibration

    run = simulate.run_drop(**calibration.with_params_from(keywords(args)))
    m = run.meta
    return _done(args, f"wrote {run.path}/: {m['steps']:,} steps in {m['wall_s']:.1f} s, "
                       f"{len(run.snapshots)} snapshot(s); v0 = {m['v0_m_s']:g} m/s",
                 {"out": str(run.path), "v0_m_s": m["v0_m_s"], "steps": m["steps"],
                  "wall_s": m["wall_s"], "snapshots": list(run.snapshot_times_s)})


def _footage(args) -> int:
    import simulate

    path = simulate.render_footage(args.run, **keywords(args))
    return _done(args, f"wrote {path} and {path.with_suffix('.json').name} (the true path)",
                 {"out": str(path), "sidecar": str(path.with_suffix(".json"))})


def _bed(args) -> int:
    import simulate

    bed = simulate.prepare_preset_bed(**keywords(args))
    info = {k: v for k, v in bed.info.items() if k != "settle"}
    where = f"; wrote {args.out}" if getattr(args, "out", None) else " (in the cache)"
    return _done(args, f"bed of {bed.n:,} grains: area fraction {info['area_fraction']:.3f}, "
                       f"{info['height_m'] * 100:.1f} cm tall{where}",
                 {"grains": bed.n, "out": getattr(args, "out", None), **info})


def _bench(args) -> int:
    import simulate

    r = simulate.bench(**keywords(args))
    return _done(args, f"{r['particles']:,} bodies, {r['steps']} steps on {r['threads']} "
                       f"thread(s): {r['ns_per_particle_step']:.1f} ns per particle-step",
                 r)


def _args_simulate(p) -> None:
    import simulate
    from granimpact import calibration

    add_options(p, simulate.run_drop, "--v0", "--out", "--preset", "--duration", "--dt",
                "--seed", "--snapshots", "--contact-windows", "--record-interval",
                "--damping", "--tangential", "--v0-at", "--bed", "--frames", "--no-progress",
                "--json",
                required=("--out",), helps={"--out": "run folder to write"})
    add_options(p, simulate.run_drop, *_CONTACT, group="contact parameters (default: the "
                "preset's, the paper's for every preset)")
    add_options(p, calibration.contact_from, "--params-from",
                group="contact parameters (default: the preset's, the paper's for every "
                      "preset)")
    p.set_defaults(func=_simulate)


def _args_footage(p) -> None:
    import simulate

    p.add_argument("run", help="run folder (simulated with --frames)")
    add_options(p, simulate.render_footage, "--out", "--px-per-cm", "--pre-impact", "--width",
                "--height", "--overwrite", "--no-progress", "--json",
                helps={"--out": "video to write (.avi), with the true path in <out>.json"})
    p.set_defaults(func=_footage)


def _args_bed(p) -> None:
    import simulate

    add_options(p, simulate.prepare_preset_bed, "--preset", "--seed", "--out", "--no-progress",
                "--json", helps={"--out": "also write the bed to this .npz"})
    p.set_defaults(func=_bed)


def _args_bench(p) -> None:
    import simulate

    add_options(p, simulate.bench, "--steps", "--preset", "--threads", "--grains", "--v0",
                "--json")
    p.set_defaults(func=_bench)


_CONTACT = ("--k", "--gamma-n", "--gamma-s", "--mu")


# ------------------------------------------------------------------ compare, report
_ANALYSIS = ("--impact-end", "--collapse", "--spectrum-quantity", "--rate-hz", "--band-hz",
             "--force-times", "--no-force-laws", "--projectile-mass-g")

#: A lab's own tables of depths (t, y in any units; v0 fitted unless given).
_OWN = ("--units", "--v0")
_OWN_HELPS = {"--v0": "impact speed, m/s, of the tables of depths without a v0 of their "
                      "own, one for all or one each in order; without it, fitted from "
                      "their free fall"}


def _compare(args) -> int:
    import compare

    comp = compare.compare_runs(args.inputs, **keywords(args))
    lines = []
    for src, fit in comp.alpha_by_source.items():
        lines.append(f"{src}: alpha = {fit['alpha_s_per_cm']:.5f} +- "
                     f"{fit.err('alpha_s_per_cm'):.5f} s/cm" if fit else f"{src}: {fit.reason}")
    return _done(args, f"{len(comp.runs)} run(s); {'; '.join(lines)}; wrote "
                       f"{args.out}/summary.json, runs.csv"
                       f"{' and figures/' if comp.figures else ''}",
                 {"out": args.out, "runs": len(comp.runs), "files": comp.files})


def _report(args) -> int:
    from granimpact import pipeline

    page = pipeline.report(args.experiments, **keywords(args))
    return _done(args, f"wrote {page} (open it in a browser)", {"out": str(page)})


def _args_compare(p) -> None:
    import compare

    p.add_argument("inputs", nargs="+", metavar="TRAJ_OR_RUN",
                   help="trajectory CSVs (with their JSON sidecars), a lab's own tables of t "
                        "and y, and simulation run folders")
    add_options(p, (compare.compare_runs, compare.analyse), "--out", "--no-figures", "--export",
                *_ANALYSIS, "--no-progress", "--json",
                helps={"--out": "folder for summary.json, runs.csv and figures/"})
    add_options(p, compare.analyse, *_OWN, group="a lab's own tables of depths",
                lists=("--v0",), helps=_OWN_HELPS)
    p.set_defaults(func=_compare)


def _args_report(p) -> None:
    import compare
    from granimpact import pipeline

    p.add_argument("experiments", nargs="+", metavar="EXPERIMENT",
                   help="trajectory CSVs of the experiments, or a lab's own tables of t and y "
                        "(or run folders)")
    add_options(p, (pipeline.report, compare.analyse), "--out", "--sim", *_ANALYSIS,
                "--no-progress", "--json", nargs={"--sim": "+"},
                helps={"--out": "folder for index.html and what compare writes"})
    add_options(p, (pipeline.report, compare.analyse), *_OWN,
                group="a lab's own tables of depths", lists=("--v0",), helps=_OWN_HELPS)
    add_options(p, pipeline.report, "--simulate", "--preset", "--seed", "--duration",
                "--snapshots", group="matched simulation (--simulate)")
    p.set_defaults(func=_report)


def _plot(args) -> int:
    import compare

    path = compare.plot_trajectories(args.inputs, **keywords(args))
    return _done(args, f"wrote {path}", {"out": str(path)})


def _args_plot(p) -> None:
    import compare

    p.add_argument("inputs", nargs="+", metavar="TRAJ_OR_RUN",
                   help="trajectory CSVs (with their JSON sidecars), a lab's own tables of t "
                        "and y, and simulation run folders")
    add_options(p, compare.plot_trajectories, "--out", "--overwrite", "--json",
                helps={"--out": "image to write: .png, .pdf or .svg"})
    add_options(p, compare.plot_trajectories, *_OWN, group="a lab's own tables of depths",
                lists=("--v0",), helps=_OWN_HELPS)
    p.set_defaults(func=_plot)


# ------------------------------------------------------------------ demo
def _demo(args) -> int:
    from granimpact import pipeline

    manifest = pipeline.demo(**keywords(args))
    page = manifest["steps"][-1]["output"]
    return _done(args, f"demo done in {manifest['wall_s']:.0f} s: open {page}", manifest)


def _args_demo(p) -> None:
    from granimpact import pipeline

    add_options(p, pipeline.demo, "--out", "--preset", "--duration", "--no-progress", "--json",
                helps={"--out": "folder for track/, report/ and manifest.json",
                       "--duration": "simulated time after impact, s (0.2 s: into the "
                                     "collapse, in about two minutes)"})
    p.set_defaults(func=_demo)


# ------------------------------------------------------------------ sweep, reproduce
def _sweep_line(m: dict, out) -> str:
    c = m["counts"]
    walls = [e["wall_s"] for e in m["runs"] if e["state"] == "finished" and e["wall_s"]]
    w = sum(walls) / len(walls) if walls else 0.0
    mean = f", {w:.{0 if w >= 10 else 1}f} s per run" if walls else ""
    failed = f", {c['failed']} failed (errors in {out}/sweep.json)" if c["failed"] else ""
    return (f"wrote {out}/sweep.json: {c['finished']} of {len(m['runs'])} run(s) finished"
            f"{failed}{mean}; runs in {out}/runs/")


def _sweep(args) -> int:
    from granimpact import calibration, sweep

    m = sweep.sweep(**calibration.with_params_from(keywords(args)))
    _done(args, _sweep_line(m, args.out), {"out": args.out, **m["counts"],
                                          "runs": [{k: e[k] for k in ("key", "v0_m_s", "seed",
                                                                        "state", "wall_s")}
                                                   for e in m["runs"]]})
    return 1 if m["counts"]["failed"] else 0


def _reproduce(args) -> int:
    from granimpact import sweep

    kw = keywords(args)
    page = sweep.reproduce(args.sweep_dir, **kw)
    return _done(args, f"wrote {page} (open it in a browser), with ensemble.json and "
                       "runs.csv beside it", {"out": str(page)})


def _args_sweep(p) -> None:
    from granimpact import calibration, sweep

    add_options(p, sweep.sweep, "--v0", "--runs", "--out", "--profile", "--preset",
                "--duration", "--dt", "--seed", "--snapshots", "--force-new", "--no-progress",
                "--json", required=("--out",), lists=("--v0",),
                helps={"--out": "sweep folder for sweep.json, events.jsonl and runs/ (resumed "
                                "if it holds the same sweep)",
                       "--v0": "impact speeds, m/s, downward",
                       "--seed": "seed of the first run's bed (the runs use seed, seed + 1, "
                                 "...)"})
    add_options(p, sweep.sweep, *_CONTACT, "--damping", "--tangential",
                group="contact law (default: the preset's)")
    add_options(p, calibration.contact_from, "--params-from",
                group="contact law (default: the preset's)")
    add_options(p, sweep.sweep, "--scheduler", "--workers", "--threads", group="where it runs")
    p.set_defaults(func=_sweep)


def _args_reproduce(p) -> None:
    from granimpact import sweep

    p.add_argument("sweep_dir", nargs="?", metavar="SWEEP_DIR",
                   help="a sweep folder (granimpact sweep --out); not with --run")
    add_options(p, sweep.reproduce, "--out", "--run", "--profile", "--scheduler", "--workers",
                "--threads", "--no-progress", "--json", required=("--out",),
                helps={"--out": "folder for index.html, ensemble.json, runs.csv and figures/ "
                                "(and sweep/ with --run)"})
    p.set_defaults(func=_reproduce)


# ------------------------------------------------------------------ calibrate, predict
def _calibrate(args) -> int:
    from granimpact import calibration

    r = calibration.calibrate(args.tracked, **keywords(args))
    fitted = ", ".join(
        f"{calibration._short(k)} = {r['parameters'][k]:.4g}"
        + (" ({:.3g} to {:.3g})".format(*r["uncertainty"][k]["interval"])
           if r["uncertainty"][k]["sigma"] else "")
        for k in r["fitted"])
    n = sum(t["kind"] == "search" for t in r["trials"])
    e = r["loss"].get("expected") or {}
    fits = (f" (a fit within the errors gives {e['mean']:g} +- {e['sd']:.2g})"
            if e.get("sd") else "")
    return _done(args, f"wrote {args.out}/calibration.json: {fitted} ({r['uncertainty_method']}"
                       f", one sigma), loss {r['loss_at_best']:.3g} at the best point{fits}, "
                       f"seed noise {r['noise']['loss'] or float('nan'):.2g}, {n} trial(s); "
                       f"report {args.out}/index.html",
                 {"out": args.out, "parameters": r["parameters"],
                  "uncertainty": r["uncertainty"], "loss_at_best": r["loss_at_best"],
                  "noise": r["noise"]["loss"], "trials": n})


def _predict(args) -> int:
    from granimpact import calibration

    r = calibration.predict(args.calibration, args.tracked, **keywords(args))
    a = r["alpha_s_per_cm"]

    def alpha(x):
        return "none" if not x or x.get("value") is None else f"{x['value']:.5f}"

    drops = "; ".join(f"{d['name']} (v0 {d['v0_m_s']:.3g} m/s) loss {d['loss']:.3g}"
                      for d in r["drops"])
    return _done(args, f"wrote {args.out}/prediction.json: {drops}; alpha experiment "
                       f"{alpha(a['experiment'])}, prediction {alpha(a['prediction'])} s/cm; "
                       f"report {args.out}/report/index.html",
                 {"out": args.out, **{k: r[k] for k in ("drops", "alpha_s_per_cm")}})


def _args_calibrate(p) -> None:
    from granimpact import calibration

    p.add_argument("tracked", metavar="TRACKED.csv", help="a tracked trajectory (its sidecar "
                   "holds v0), or a lab's own table of t and y")
    add_options(p, calibration.calibrate, "--out", "--params", "--bounds", "--budget",
                "--seeds", "--seed", "--batch", "--window", "--profile", "--preset", "--dt",
                "--no-progress", "--json", required=("--out",),
                helps={"--out": "folder for calibration.json, trials.json, index.html, "
                                "figures/ and sweep/",
                       "--seed": "the first bed seed (each trial runs seed, seed + 1, ...) "
                                 "and the sampler's seed",
                       "--preset": "the bed and projectile: a preset name (paper, small, "
                                   "tiny) or a JSON file of the lab's own (sections bed, "
                                   "projectile; docs/calibration.md)"})
    add_options(p, calibration.calibrate, "--units", "--v0", group="a lab's own table of depths",
                helps={"--v0": "impact speed of a table of depths without one, m/s; "
                               "without it, fitted from its free fall"})
    add_options(p, calibration.calibrate, "--scheduler", "--workers", "--threads",
                group="where it runs")
    p.set_defaults(func=_calibrate)


def _args_predict(p) -> None:
    from granimpact import calibration

    p.add_argument("calibration", metavar="CALIBRATION.json", help="granimpact calibrate's "
                   "calibration.json")
    p.add_argument("tracked", nargs="+", metavar="TRACKED.csv", help="tracked trajectories "
                   "of the other drops")
    add_options(p, calibration.predict, "--out", "--preset", "--window", "--no-progress",
                "--json", required=("--out",),
                helps={"--out": "folder for prediction.json, residuals.csv, figures/, "
                                "report/ and sweep/",
                       "--preset": "the bed of these drops, checked against the "
                                   "calibration's (none: the calibration's)",
                       "--window": "the loss's window, START,END in s after impact "
                                   "(none: the calibration's)"})
    add_options(p, calibration.predict, *_OWN, group="a lab's own tables of depths",
                lists=("--v0",), helps=_OWN_HELPS)
    add_options(p, calibration.predict, "--scheduler", "--workers", "--threads",
                group="where it runs")
    p.set_defaults(func=_predict)


VERBS = (
    Verb("simulate",
        help="run the paper's MD model for one drop",
        description="Drop the projectile into a prepared bed and record the run folder "
                    "(trajectory, snapshots, projectile contacts).",
        populate=_args_simulate),
    Verb("footage",
        help="film a simulated run as a high-speed camera would",
        description="Render a run recorded with --frames as a video the tracker reads, with the "
                    "true path in a JSON sidecar.",
        populate=_args_footage),
    Verb("bed",
        help="prepare (or take from the cache) a settled bed",
        description="Place grains loosely and settle them under gravity to rest; cached by their "
                    "parameters.",
        populate=_args_bed),
    Verb("bench",
        help="time the simulator on a preset's bed",
        description="Run the bed with a moving projectile; report ns per particle-step.",
        populate=_args_bench),
    Verb("track",
        help="track the projectile in high-speed footage",
        description="Track the projectile in each VIDEO (a Photron .mraw/.cih/.cihx or Phantom "
                    ".cine file, an AVI, MP4 or MOV, a folder of numbered TIFF/PNG frames or a "
                    "TIFF stack) and write OUT/<stem>.csv and OUT/<stem>.json: y(t) of the "
                    "projectile's bottom below the initial bed surface along gravity, t = 0 at "
                    "impact, v0 and the fitted g. A trajectory that fails its checks is not "
                    "written: the positions, the reason and a picture of the failing frames are, "
                    "and the status is 2.",
        populate=_args_track),
    Verb("compare",
        help="fit what the paper fits, for trajectories and runs",
        description="Fit regimes, constant deceleration, alpha, stopping times, the drag spectrum,"
                    " force laws and force distributions; write summary.json, runs.csv and the "
                    "paper's figures.",
        populate=_args_compare),
    Verb("report",
        help="write a self-contained HTML report: experiment against simulation and the paper",
        description="Analyse experiments (and simulations), then write OUT/index.html with the "
                    "figures embedded, the table against the paper's numbers and every fit.",
        populate=_args_report),
    Verb("plot",
        help="draw y(t), v(t), a(t) of trajectories or runs",
        description="A quick look at the data, no fits: y(t), v(t) and a(t) of every input on the "
                    "common clock, into one PNG, PDF or SVG.",
        populate=_args_plot),
    Verb("sweep",
        help="run an ensemble: every (v0, seed) an independent drop",
        description="Run every impact speed on --runs beds (seeds --seed, --seed + 1, ...), each "
                    "run in its own folder OUT/runs/<v0>-<seed>-<key> keyed by everything that "
                    "determines it, with the manifest OUT/sweep.json. Locally on this machine's "
                    "cores, or on a Dask cluster (--scheduler). Killed and started again, it keeps"
                    " and skips its finished runs.",
        populate=_args_sweep),
    Verb("reproduce",
        help="the paper's table from a sweep: alpha, stopping time, beta, mean force, P(F), F*",
        description="Analyse every run of a sweep and write OUT/index.html: the paper's table "
                    "beside the sweep's numbers, each with its uncertainty and number of runs, and"
                    " every run's alpha. With --run, make the profile's sweep first (in "
                    "OUT/sweep).",
        populate=_args_reproduce),
    Verb("calibrate",
        help="fit contact parameters to one tracked drop",
        description="Fit --params of the contact law so that the simulated drop at the tracked v0 "
                    "matches the tracked y(t) and v(t) over --window: Optuna's TPE sampler asks "
                    "--batch trials at a time, each --seeds keyed runs on the same beds, run on "
                    "Dask. Writes OUT/calibration.json (best values, uncertainties, noise, every "
                    "trial), OUT/index.html and OUT/figures/; run again, it reuses its finished "
                    "trials and runs.",
        populate=_args_calibrate),
    Verb("predict",
        help="simulate other drops with calibrated parameters and compare them with their footage",
        description="Simulate each tracked drop at its own v0 with the calibration's parameters, "
                    "bed and seeds; write OUT/prediction.json (loss and residuals per drop, alpha "
                    "of experiment and prediction), OUT/residuals.csv, OUT/figures/ and the "
                    "compare report OUT/report/index.html. A calibration from another bed is "
                    "refused.",
        populate=_args_predict),
    Verb("demo",
        help="run the main job on the bundled sample",
        description="Track the sample video, simulate the matching impact, fit both and write the "
                    "report.",
        populate=_args_demo),
)
"""Every verb, in help order: its name and texts (cheap), and what adds its arguments."""
