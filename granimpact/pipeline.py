"""What chains the packages: a matched simulation for each experiment, the demo.

:mod:`tracking`, :mod:`simulate` and :mod:`compare` never import each other;
this application layer does. :func:`report` is the ``granimpact report``
command (with ``simulate=True`` it runs the paper's model at each
experiment's measured v0 first); :func:`demo` is ``make demo``: footage ->
trajectory -> matched simulation -> fits -> report on the bundled sample.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from granimpact import constants as C
from granimpact.errors import InputError
from granimpact.formats import check_out_dir, read_trajectory, write_json

SAMPLE = Path(__file__).resolve().parent.parent / "sample_data"
SAMPLE_VIDEO = SAMPLE / "drop_v238.avi"
SAMPLE_FPS = 1000.0
"""The bundled sample's recording rate, frames/s (its file says 30 for playback)."""


def report(experiments, *, out, sim=(), simulate: bool = False, preset: str = "paper",
           seed: int = 0, duration_s: float = C.DURATION_S,
           snapshot_times_s=C.RUN_SNAPSHOT_TIMES_S, progress: bool = True, **options) -> Path:
    """The ``granimpact report`` command: experiments against simulation and the paper.

    Parameters
    ----------
    experiments : sequence of str or Path
        Trajectory CSVs of the experiments (run folders are accepted too).
    out : str or Path
        Output folder: ``index.html``, ``summary.json``, ``runs.csv``,
        ``figures/`` and, with ``simulate``, ``simulations/<name>/``.
    sim : sequence of str or Path
        Simulation run folders to overlay.
    simulate : bool
        First run :func:`simulate.run_drop` at each experiment's measured v0
        into ``OUT/simulations/<name>`` and overlay it.
    preset, seed, duration_s, snapshot_times_s
        Of those simulations (:func:`simulate.run_drop`); the default
        snapshot times beyond ``duration_s`` are dropped with a note.
    progress : bool
        Progress bars on stderr.
    **options
        As :func:`compare.analyse` (``projectile_mass_kg``, the regime
        windows, the spectrum settings, ``units`` and ``v0_m_s`` of a lab's own
        tables of depths...).

    Returns
    -------
    Path
        ``OUT/index.html``.

    Raises
    ------
    InputError
        Bad input (an unreadable trajectory, ``out`` naming a file, bad
        simulation settings), before anything is simulated.
    """
    import compare

    out = Path(out)
    check_out_dir(out)
    experiments = [experiments] if isinstance(experiments, (str, Path)) else list(experiments)
    sims = list(sim)
    if simulate:
        import simulate as _simulate

        # read and checked before anything is simulated; the runs go on as read
        experiments = compare.load_inputs(experiments, units=options.pop("units", None),
                                          v0_m_s=options.pop("v0_m_s", None))
        for r in experiments:
            # v0 where the experiment's holds: a tracked drop's at the mean surface
            run = _simulate.run_drop(r.v0_m_s, out=out / "simulations" / r.name, preset=preset,
                                     seed=seed, duration_s=duration_s, v0_at=r.trajectory.v0_at,
                                     snapshot_times_s=snapshot_times_s, progress=progress)
            sims.append(run.path)
    return compare.write_report(experiments, sim=sims, out=out, progress=progress, **options)


def demo(out="demo-out", *, preset: str = "paper", duration_s: float = 0.2,
         progress: bool = True) -> dict:
    """Run the whole chain on the bundled sample video; return the manifest.

    footage -> trajectory -> matched simulation -> fits -> report:
    :func:`tracking.track_videos` on ``sample_data/drop_v238.avi`` (1000 fps),
    then :func:`report` with ``simulate=True``: the paper's model at the
    measured v0 on the shipped 15,000-grain bed, every fit for both, and the
    HTML report. The sample films the paper's projectile, whose mass a
    camera cannot see: it is given (32.2 g), so that the experiment's force
    on the projectile, m (g - a), is reported too.

    Parameters
    ----------
    out : path
        Output folder: ``track/``, ``report/`` (with ``simulations/``) and
        ``manifest.json``.
    preset : str
        Simulation preset (``"paper"``: the shipped 15,000-grain bed).
    duration_s : float
        Simulated time after impact, s. 0.2 s on purpose, shorter than the
        :data:`~granimpact.constants.DURATION_S` of ``simulate`` and
        ``report``: it reaches past the paper's collapse (0.15 s), which is
        all the demo's fits need, and keeps ``make demo`` to a few minutes.
    progress : bool
        Progress bars on stderr.

    Returns
    -------
    dict
        The manifest, also written to ``OUT/manifest.json``.
    """
    import tracking

    if not SAMPLE_VIDEO.exists():
        raise InputError(f"the sample video {SAMPLE_VIDEO} is missing; run from a full clone.")
    out = Path(out)
    check_out_dir(out)
    steps = []
    t0 = time.perf_counter()

    def say(msg):
        print(f"[demo {time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    say(f"1/2 tracking {SAMPLE_VIDEO.name} at {SAMPLE_FPS:g} fps")
    tracking.track_videos([SAMPLE_VIDEO], fps=SAMPLE_FPS, out=out / "track", progress=progress)
    traj_path = out / "track" / f"{SAMPLE_VIDEO.stem}.csv"
    meta = read_trajectory(traj_path).meta
    steps.append({"step": "track", "input": str(SAMPLE_VIDEO), "output": str(traj_path),
                  "v0_m_s": meta["v0_m_s"], "g_fit_m_s2": meta.get("g_fit_m_s2")})
    say(f"    v0 = {meta['v0_m_s']:.4f} m/s, g fit = {meta.get('g_fit_m_s2', float('nan')):.3f}")
    say(f"2/2 simulating the paper's model at that v0 ({preset} preset, {duration_s:g} s), "
        "then fits and report")
    page = report([traj_path], simulate=True, out=out / "report", preset=preset,
                  duration_s=duration_s, progress=progress,
                  projectile_mass_kg=C.PROJECTILE_MASS_KG)
    steps.append({"step": "simulate+compare+report", "preset": preset,
                  "duration_s": duration_s, "output": str(page)})
    manifest = {"ran": "footage -> trajectory -> matched simulation -> fits -> report",
                "steps": steps, "wall_s": round(time.perf_counter() - t0, 1)}
    write_json(out / "manifest.json", manifest)
    say(f"done: open {page}")
    return manifest
