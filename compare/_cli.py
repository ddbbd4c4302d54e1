"""The ``compare`` and ``report`` subcommands (a thin shell over :mod:`compare`)."""

from __future__ import annotations

import argparse

from granimpact.errors import InputError

_PAPER_TIMES = (0.02, 0.05, 0.12, 0.20)


def _time_or_data(text: str):
    """A time in s, or ``data`` (detect from the trajectory)."""
    if text.strip().lower() == "data":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a time in s or 'data', got {text!r}") from None


def _add_analysis_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("fits")
    g.add_argument("--impact-end-s", type=_time_or_data, default=0.02, metavar="S|data",
                   help="end of the impact regime, s, or 'data' to detect it (default 0.02)")
    g.add_argument("--collapse-s", type=_time_or_data, default=0.15, metavar="S|data",
                   help="start of the collapse regime, s, or 'data' (default 0.15)")
    g.add_argument("--spectrum-quantity", choices=("a_from_y", "a", "F"), default="a_from_y",
                   help="series whose spectrum is fitted (default a_from_y: y differentiated "
                        "twice at a common rate, the same for experiment and simulation)")
    g.add_argument("--rate-hz", type=float, default=None,
                   help="common sampling rate of the spectra (default: the lowest input rate)")
    g.add_argument("--band-hz", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                   help="band of the power-law fits, Hz (default 2NW/T to min(rate/4, 1 kHz))")
    g.add_argument("--force-times-s", type=float, nargs="+", default=None, metavar="T",
                   help="times of P(F, t); every simulation run must have snapshots there "
                        "(default: the paper's 0.02 0.05 0.12 0.20 s where runs have them)")
    g.add_argument("--no-force-laws", dest="force_laws", action="store_false",
                   help="skip the Katsuragi-Durian and Poncelet fits")
    g.add_argument("--projectile-mass-g", type=float, default=None, metavar="G",
                   help="the projectile's mass, g, for trajectories whose sidecar has none "
                        "(tracked footage): gives their force on the projectile, m (g - a)")
    p.add_argument("--no-progress", dest="progress", action="store_false", default=None,
                   help="no progress bar")


def _options(args) -> dict:
    return {
        "impact_end_s": args.impact_end_s, "collapse_s": args.collapse_s,
        "spectrum_quantity": args.spectrum_quantity, "rate_hz": args.rate_hz,
        "band_hz": tuple(args.band_hz) if args.band_hz else None,
        "force_times_s": args.force_times_s, "force_laws": args.force_laws,
        "projectile_mass_kg": (args.projectile_mass_g / 1000.0
                               if args.projectile_mass_g is not None else None),
        "progress": args.progress,
    }


def _compare(args) -> int:
    from compare.analysis import compare_runs

    if not args.inputs:
        raise InputError("empty selection: name at least one trajectory CSV or run folder.")
    comp = compare_runs(args.inputs, out=args.out, figures=args.figures, **_options(args))
    a = comp.alpha
    msg = (f"alpha = {a['alpha_s_per_cm']:.5f} +- {a.err('alpha_s_per_cm'):.5f} s/cm, "
           f"1/(alpha g) = {a['t_stop_s']:.3f} s" if a else f"alpha: {a.reason}")
    print(f"{len(comp.runs)} run(s); {msg}; wrote {args.out}/summary.json")
    return 0


def _report(args) -> int:
    from compare.report import write_report

    page = write_report(args.experiments, sim=args.sim or (), simulate=args.simulate,
                        out=args.out, preset=args.preset, seed=args.seed,
                        duration_s=args.duration_s, snapshot_times_s=tuple(args.snapshot_times_s),
                        **_options(args))
    print(f"wrote {page}")
    return 0


def register(subparsers) -> None:
    """Add ``compare`` and ``report`` to the ``granimpact`` command line."""
    p = subparsers.add_parser(
        "compare", help="fit what the paper fits, for trajectories and runs side by side",
        description="Fit regimes, constant deceleration, alpha, stopping times, the drag "
                    "spectrum, force laws and force distributions; write summary.json, "
                    "runs.csv and the paper's figures.")
    p.add_argument("inputs", nargs="+", metavar="TRAJ_OR_RUN",
                   help="trajectory CSVs (with their JSON sidecars) and simulation run folders")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write only summary.json and runs.csv")
    _add_analysis_options(p)
    p.set_defaults(func=_compare)

    p = subparsers.add_parser(
        "report", help="write a self-contained HTML report: experiment against simulation "
                       "and the paper",
        description="Analyse experiments (and simulations), then write OUT/index.html with the "
                    "figures embedded, the table against the paper's numbers and every fit.")
    p.add_argument("experiments", nargs="+", metavar="EXPERIMENT",
                   help="trajectory CSVs of the experiments (or run folders)")
    p.add_argument("--sim", nargs="+", default=None, metavar="RUN",
                   help="simulation run folders to overlay")
    p.add_argument("--simulate", action="store_true",
                   help="run a matching simulation at each experiment's measured v0")
    p.add_argument("--out", required=True, help="output folder")
    g = p.add_argument_group("--simulate")
    g.add_argument("--preset", default="paper", help="simulation preset (default paper)")
    g.add_argument("--seed", type=int, default=0, help="simulation seed (default 0)")
    g.add_argument("--duration-s", type=float, default=0.25,
                   help="simulated time after impact, s (default 0.25)")
    g.add_argument("--snapshot-times-s", type=float, nargs="+", default=list(_PAPER_TIMES),
                   metavar="T", help="snapshot times, s (default the paper's)")
    _add_analysis_options(p)
    p.set_defaults(func=_report, figures=True)
