"""The command line's one vocabulary: each option spelled once, for every verb.

Every flag of every ``granimpact`` verb is an :class:`Option` of
:data:`VOCABULARY`: its spelling on the command line, the keyword of the
Python function it sets, how its text is read and how its value reaches
Python (``--diameter-cm 4.46`` sets ``diameter_m=0.0446``). A verb names the
options it takes and the function (or configuration dataclass) it calls;
the default shown in ``--help`` and used when the flag is absent is that
function's own default, read from its signature, so the command line and a
script can never disagree (tests/e2e/test_vocabulary.py holds them equal).

Units: times are in s and speeds in m/s, unsuffixed (``--duration 0.3``,
``--v0 2.38``); any other unit is named in the flag (``--px-per-cm``,
``--diameter-cm``, ``--projectile-mass-g``, ``--rate-hz``). Lists are
comma-separated (``--snapshots 0.02,0.05,0.12,0.2``).
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import inspect
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

REQUIRED = inspect.Parameter.empty


def _number_list(kind=float):
    def parse(text: str):
        text = text.strip()
        if text == "":
            return ()
        try:
            return tuple(kind(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated numbers, like 0.02,0.05, got {text!r}") from None
    return parse


def _word_list(text: str) -> tuple:
    return tuple(w.strip() for w in text.split(",") if w.strip())


def _windows(text: str):
    """``START,END[;START,END]`` in s, or ``none``."""
    if text.strip().lower() in ("", "none"):
        return ()
    out = []
    for part in text.split(";"):
        v = _number_list()(part)
        if len(v) != 2:
            raise argparse.ArgumentTypeError(f"a window is START,END in s, got {part!r}")
        out.append(v)
    return tuple(out)


def _pair(text: str):
    v = _number_list()(text)
    if len(v) != 2:
        raise argparse.ArgumentTypeError(f"expected two numbers LOW,HIGH, got {text!r}")
    return v


def _numbers(n: int, shape: str):
    def parse(text: str):
        v = _number_list()(text)
        if len(v) != n:
            raise argparse.ArgumentTypeError(f"expected {n} comma-separated numbers {shape}, "
                                             f"got {text!r}")
        return v
    return parse


def _time_or_data(text: str):
    """A time in s, or ``data`` (detect it from the trajectory)."""
    if text.strip().lower() == "data":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in s or 'data', got {text!r}") from None


def _scaled(factor: float):
    def to_python(v):
        return None if v is None else v * factor
    return to_python


def _show_list(v) -> str:
    if v is None:
        return "none"
    if isinstance(v, (tuple, list)):
        if v and isinstance(v[0], (tuple, list)):
            return ";".join(_show_list(w) for w in v) or "none"
        return ",".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) or "none"
    return str(v)


@dataclass(frozen=True)
class Option:
    """One command-line option and the keyword it sets.

    Attributes
    ----------
    flag : str
        The spelling, ``--name``.
    dest : str
        The keyword of the Python function (or field of the dataclass) it sets.
    help : str
        What it is, with its unit; the default is appended from the function.
    parse : callable or None
        Text to value (argparse ``type``); None for a switch.
    metavar : str, optional
    choices : tuple, optional
    switch : bool or None
        ``True``: the flag sets ``dest`` to True (``--overlay``); ``False``:
        to False (``--no-progress``); None: it takes a value.
    to_python : callable, optional
        The parsed value to the function's unit (``--diameter-cm`` -> m).
    from_python : callable, optional
        The function's default to the flag's unit, for ``--help``.
    """

    flag: str
    dest: str
    help: str
    parse: Callable[[str], Any] | None = float
    metavar: str | None = None
    choices: tuple | None = None
    switch: bool | None = None
    to_python: Callable[[Any], Any] | None = None
    from_python: Callable[[Any], Any] | None = None

    def python_value(self, value):
        return self.to_python(value) if self.to_python is not None else value

    def shown(self, default) -> str:
        if self.from_python is not None and default is not None:
            default = self.from_python(default)
        return _show_list(default)


def _opts(*options: Option) -> dict[str, Option]:
    return {o.flag: o for o in options}


VOCABULARY: dict[str, Option] = _opts(
    # ----------------------------------------------------------- everywhere
    Option("--out", "out", "output file or folder", str, metavar="PATH"),
    Option("--no-progress", "progress", "no progress bar", None, switch=False),
    Option("--overwrite", "overwrite", "replace an existing output file", None, switch=True),
    Option("--json", "json", "print the result as one JSON line instead of a sentence", None,
           switch=True),
    # ----------------------------------------------------------- simulation
    Option("--v0", "v0_m_s", "impact speed, m/s, downward", float, metavar="M_S"),
    Option("--preset", "preset", "simulation preset: paper (15,000 grains), small (2,000) or "
           "tiny (300)", str, metavar="NAME"),
    Option("--duration", "duration_s", "simulated time after impact, s", float, metavar="S"),
    Option("--dt", "dt_s", "time step, s (the paper's is 1e-6)", float, metavar="S"),
    Option("--seed", "seed", "seed of the bed preparation", int, metavar="N"),
    Option("--snapshots", "snapshot_times_s", "bed snapshot times after impact, s, comma-"
           "separated; default times beyond --duration are dropped with a note",
           _number_list(), metavar="T,T,..."),
    Option("--contact-windows", "contact_windows_s", "windows where every grain-projectile "
           "contact is recorded, START,END[;START,END] in s, or none", _windows,
           metavar="A,B[;A,B]"),
    Option("--record-interval", "record_interval_s", "trajectory sampling interval, s", float,
           metavar="S"),
    Option("--damping", "damping", "normal damping: heaviside (the paper) or symmetric "
           "(as LAMMPS gran/hooke, for cross-checks); default the preset's", str,
           choices=("heaviside", "symmetric")),
    Option("--tangential", "tangential", "tangential law of the run: viscous (the paper's "
           "Eq. 1) or spring (Cundall-Strack, static friction); default the preset's", str,
           choices=("viscous", "spring")),
    Option("--v0-at", "v0_at", "where the projectile moves at --v0: at its first contact "
           "with a grain (default) or at the bed's mean surface, as the tracker measures "
           "v0 (a tracked drop's)", str, choices=("contact", "surface")),
    Option("--bed", "bed", "a prepared bed NPZ to use instead of the preset's", str,
           metavar="NPZ"),
    Option("--frames", "frame_interval_s", "keep every grain's position at this interval, s, "
           "for `granimpact footage` (0: none)", float, metavar="S"),
    Option("--steps", "steps", "time steps to time", int, metavar="N"),
    Option("--threads", "threads", "numba threads (default: all cores; a sweep's: the cores "
           "over --workers)", int, metavar="N"),
    Option("--grains", "grains", "resize the bed to about this many grains (tiled or cut)",
           int, metavar="N"),
    # ----------------------------------------------------------- footage
    Option("--px-per-cm", "px_per_cm", "image scale, px/cm", float, metavar="S"),
    Option("--pre-impact", "pre_impact_s", "free fall shown before impact, s", float,
           metavar="S"),
    Option("--width", "width_px", "frame width, px", int, metavar="PX"),
    Option("--height", "height_px", "frame height, px", int, metavar="PX"),
    # ----------------------------------------------------------- tracking
    Option("--fps", "fps", "the camera's recording rate, frames/s (default: the rate a "
           "camera file (MRAW, CINE) holds; a video file's rate is its playback rate and is "
           "never used; given with a camera file, it must agree)", float, metavar="FPS"),
    Option("--diameter-cm", "diameter_m", "projectile diameter, cm", float, metavar="CM",
           to_python=_scaled(0.01), from_python=_scaled(100.0)),
    Option("--surface-y-px", "surface_y_px", "image row of the initial bed surface, px "
           "(default: found in the first frames)", float, metavar="Y"),
    Option("--polarity", "polarity", "auto: the projectile's look is learned from the "
           "footage (any grey against backdrop and grains); dark or bright: the first "
           "detection looks only for a projectile darker or brighter than the backdrop", str,
           choices=("auto", "dark", "bright")),
    Option("--savgol-window", "savgol_window", "Savitzky-Golay window for v and a, frames "
           "(odd; default about 10 ms)", int, metavar="N"),
    Option("--overlay", "overlay", "also write <stem>_overlay.avi with the detection drawn",
           None, switch=True),
    Option("--workers", "workers", "videos tracked, or runs simulated, in parallel (a "
           "sweep's default: one per core, docs/benchmarks.md)", int, metavar="N"),
    Option("--start-frame", "start_frame", "frame to start in, with --start-xy (default: "
           "the first)", int, metavar="N"),
    Option("--start-xy", "start_xy", "where the projectile's centre is in --start-frame, "
           "X,Y in px (default: found automatically)", _numbers(2, "X,Y"), metavar="X,Y"),
    Option("--roi", "roi", "region to look for the projectile and the surface in, "
           "X0,Y0,X1,Y1 in px (default: the whole frame)", _numbers(4, "X0,Y0,X1,Y1"),
           metavar="X0,Y0,X1,Y1"),
    Option("--rotation-deg", "rotation_deg", "gravity's angle in the image, degrees, "
           "positive when it points right of the image's down (default: measured from the "
           "free fall)", float, metavar="DEG"),
    # ----------------------------------------------------------- analysis
    Option("--impact-end", "impact_end_s", "end of the impact regime, s, or 'data' to "
           "detect it", _time_or_data, metavar="S|data"),
    Option("--collapse", "collapse_s", "start of the collapse regime, s, or 'data'",
           _time_or_data, metavar="S|data"),
    Option("--spectrum-quantity", "spectrum_quantity", "series whose spectrum is fitted: "
           "a_from_y (y differentiated twice at a common rate, alike for experiment and "
           "simulation), a or F", str, choices=("a_from_y", "a", "F")),
    Option("--rate-hz", "rate_hz", "common sampling rate of the spectra, Hz (default: the "
           "lowest input rate)", float, metavar="HZ"),
    Option("--band-hz", "band_hz", "band of the power-law fits, LOW,HIGH in Hz (default "
           "2NW/T to min(rate/4, 1 kHz))", _pair, metavar="LOW,HIGH"),
    Option("--force-times", "force_times_s", "times of P(F, t), s, comma-separated; every "
           "simulation run must have snapshots there (default: the paper's, where runs have "
           "them)", _number_list(), metavar="T,T,..."),
    Option("--no-force-laws", "force_laws", "skip the Katsuragi-Durian and Poncelet fits",
           None, switch=False),
    Option("--projectile-mass-g", "projectile_mass_kg", "the projectile's mass, g, for "
           "trajectories whose sidecar has none (tracked footage): gives their force on the "
           "projectile, m (g - a)", float, metavar="G", to_python=_scaled(1e-3),
           from_python=_scaled(1e3)),
    Option("--export", "export", "also write the results for other programs: mat (MATLAB), "
           "xlsx (spreadsheet; needs openpyxl), comma-separated", _word_list,
           metavar="FORMAT,..."),
    Option("--no-figures", "figures", "write only summary.json and runs.csv", None,
           switch=False),
    Option("--units", "units", "units of a table's bare t and y columns (a lab's own "
           "measurement), LENGTH,TIME like cm,ms; columns named t_s, y_m or t_ms, y_cm carry "
           "their own", str, metavar="L,T"),
    Option("--sim", "sim", "simulation run folders to overlay", str, metavar="RUN"),
    Option("--simulate", "simulate", "run a matching simulation at each experiment's "
           "measured v0 first", None, switch=True),
    # ----------------------------------------------------------- contact parameters
    Option("--k", "k_N_per_m", "normal spring constant k, kg/s^2 (the paper's 3.2e3); "
           "default the preset's", float, metavar="KG_S2"),
    Option("--gamma-n", "gamma_n_per_s", "normal viscoelastic constant gamma_n, 1/s (the "
           "paper's 1e4); default the preset's", float, metavar="PER_S"),
    Option("--gamma-s", "gamma_s_per_s", "tangential viscous constant gamma_s, 1/s (the "
           "paper's 8e3); default the preset's", float, metavar="PER_S"),
    Option("--mu", "mu", "friction coefficient mu (the paper's 0.28); default the preset's",
           float, metavar="MU"),
    # ----------------------------------------------------------- sweeps
    Option("--runs", "runs", "runs per impact speed, each on its own bed (seeds --seed, "
           "--seed + 1, ...)", str, metavar="N"),
    Option("--profile", "profile", "a named sweep: quick (about 20 minutes on 2 cores) or "
           "paper (the paper's 50-run ensembles at 1 us, for a cluster); it sets the "
           "defaults of --v0, --runs, --preset, --duration and --dt", str,
           choices=("quick", "paper")),
    Option("--scheduler", "scheduler", "address of a running Dask scheduler, tcp://HOST:PORT "
           "(default: a local cluster on this machine's cores)", str, metavar="ADDRESS"),
    Option("--force-new", "force_new", "start afresh in a sweep folder made with other "
           "settings (its runs are removed) instead of refusing", None, switch=True),
    Option("--run", "run", "make the profile's sweep first, in OUT/sweep (resumed if there)",
           None, switch=True),
    # ----------------------------------------------------------- calibration
    Option("--params", "params", "contact parameters to fit, comma-separated, of k, "
           "gamma_n, gamma_s, mu", str, metavar="NAME,..."),
    Option("--bounds", "bounds", "search ranges, NAME=LOW:HIGH comma-separated, like "
           "mu=0.1:1.0,gamma_s=1e3:5e4 (default: mu 0.1:1, gamma_s 1e3:5e4, k 1e3:1e4, "
           "gamma_n 1e3:1e5)", str, metavar="N=LO:HI,..."),
    Option("--budget", "budget", "search trials, each --seeds runs (one check trial at the "
           "best point follows)", int, metavar="N"),
    Option("--seeds", "seeds", "bed seeds per trial, --seed, --seed + 1, ..., the same for "
           "every trial (2 or more measure the noise)", int, metavar="N"),
    Option("--batch", "batch", "trials asked of the sampler and run at once on Dask", int,
           metavar="N"),
    Option("--window", "window_s", "the loss's window, START,END in s after impact", _pair,
           metavar="START,END"),
    Option("--params-from", "params_from", "take k, gamma_n, gamma_s and mu from a "
           "calibration.json (granimpact calibrate), and its bed unless --preset is given; "
           "a contact flag given beside it wins; refused with a --preset of another bed "
           "(default: none)", str, metavar="CALIBRATION.json"),
)


class Parser(argparse.ArgumentParser):
    """An argument parser without abbreviations whose errors are one line with a hint."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def parse_known_args(self, args=None, namespace=None):
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def _verb_flags(self) -> list[str]:
        """The flags of this parser, or of the verb named on the command line."""
        flags = [o for a in self._actions for o in a.option_strings]
        for a in self._actions:
            if isinstance(a, argparse._SubParsersAction):
                for word in getattr(self, "_argv", []):
                    if word in a.choices:
                        return a.choices[word]._verb_flags()
        return flags

    def error(self, message):
        hint = ""
        prog = self.prog
        if "unrecognized arguments" in message:
            words = message.split(":", 1)[1].split()
            flags = self._verb_flags()
            for a in self._actions:  # name the verb in the message
                if isinstance(a, argparse._SubParsersAction):
                    verb = next((w for w in getattr(self, "_argv", []) if w in a.choices), None)
                    if verb:
                        prog = a.choices[verb].prog
            for w in words:
                if w.startswith("-"):
                    typed = w.split("=")[0]
                    # an abbreviation hints the flag it abbreviates (--dur: --duration,
                    # not the as-near --mu)
                    prefixed = [f for f in flags if f.startswith(typed)]
                    near = difflib.get_close_matches(typed, prefixed, n=1, cutoff=0.0) or (
                        difflib.get_close_matches(typed, flags, n=1, cutoff=0.6))
                    if near:
                        hint = f"; did you mean {near[0]}?"
                        break
            if not hint:
                hint = f"; see {prog} --help"
        print(f"{prog}: error: {message}{hint}", file=sys.stderr)
        raise SystemExit(2)


def defaults_of(target) -> dict[str, Any]:
    """Keyword -> default of a function's parameters or a dataclass's fields.

    A tuple of targets merges theirs, the first that has a keyword deciding
    (a command that passes ``**options`` on names the function that takes them).
    """
    if isinstance(target, tuple):
        out: dict[str, Any] = {}
        for t in reversed(target):
            out.update(defaults_of(t))
        return out
    if dataclasses.is_dataclass(target):
        out = {}
        for f in dataclasses.fields(target):
            if f.default is not dataclasses.MISSING:
                out[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                out[f.name] = f.default_factory()
            else:
                out[f.name] = REQUIRED
        return out
    return {name: p.default for name, p in inspect.signature(target).parameters.items()
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


def add_options(parser: argparse.ArgumentParser, target, *flags: str, group: str | None = None,
                nargs: dict | None = None, required: tuple = (), helps: dict | None = None,
                lists: tuple = ()) -> None:
    """Add the options ``flags`` of :data:`VOCABULARY` to ``parser``, defaults from ``target``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    target : callable, dataclass or tuple of them
        What the options set: each option's ``dest`` must be one of its
        keywords (or fields), whose default becomes the option's.
    *flags : str
        The options, by spelling (``"--duration"``).
    group : str, optional
        Put them in an argument group of that title.
    nargs : dict, optional
        Flag -> argparse ``nargs`` for options that take several words
        (``--sim RUN RUN``).
    required : tuple of str
        Flags the command line requires although the function has a default
        for them (``simulate --out``: a script may keep a run in memory).
    helps : dict, optional
        Flag -> what it is for this verb, instead of the vocabulary's general
        help (``--out``: "run folder to write"); the spelling and keyword stay.
    lists : tuple of str
        Flags that take a comma-separated list for this verb (``sweep --v0
        1.12,2.38``): their text is passed on whole, for the function to
        read and check.
    """
    defaults = defaults_of(target)
    where = parser.add_argument_group(group) if group else parser
    registered = list(parser.get_default("_options") or [])
    targets = list(parser.get_default("_targets") or [])
    targets += list(target) if isinstance(target, tuple) else [target]
    for flag in flags:
        opt = VOCABULARY[flag]
        if helps and flag in helps:
            opt = dataclasses.replace(opt, help=helps[flag])
        if opt.dest not in defaults and opt.dest != "json":
            raise TypeError(f"{getattr(target, '__name__', target)} has no keyword {opt.dest!r} "
                            f"for {flag}")
        default = defaults.get(opt.dest, False)
        kw: dict[str, Any] = {"dest": opt.dest}
        if opt.switch is not None:
            kw["action"] = "store_true" if opt.switch else "store_false"
            kw["help"] = opt.help
            kw["default"] = argparse.SUPPRESS
        else:
            kw.update(type=str if flag in lists else opt.parse,
                      metavar=f"{opt.metavar},..." if flag in lists else opt.metavar,
                      choices=opt.choices)
            if nargs and flag in nargs:
                kw["nargs"] = nargs[flag]
            if default is REQUIRED or flag in required:
                kw["required"] = True
                kw["help"] = f"{opt.help} (required)"
            else:
                shown = "" if default is None and "default" in opt.help else (
                    f" (default: {opt.shown(default)})")
                kw["help"] = opt.help + ("; a comma-separated list" if flag in lists
                                         else "") + shown
                kw["default"] = argparse.SUPPRESS
        where.add_argument(flag, **kw)
        registered.append(opt)
    parser.set_defaults(_options=registered, _targets=targets)


def keywords(args: argparse.Namespace, *, exclude=("json",)) -> dict[str, Any]:
    """The keywords the parsed options set, in the function's units.

    An option not given on the command line is left out, so the function's
    own default applies.
    """
    return {opt.dest: opt.python_value(getattr(args, opt.dest))
            for opt in getattr(args, "_options", [])
            if opt.dest not in exclude and hasattr(args, opt.dest)}
