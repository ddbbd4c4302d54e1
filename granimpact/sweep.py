"""Sweeps and ensembles: independent drops keyed by their configuration, run on Dask.

Every (v0, seed) pair of a sweep is one run of :func:`simulate.run_drop` on the
bed prepared from that seed (through the bed cache: each bed is prepared once,
by one task, before the runs that need it). A run is described by a plain
dict (:func:`run_config`) and named by a hash of everything that determines
it (:func:`run_key`: the configuration, the preset's full parameters and the
simulation code); it is written, complete or not at all, to
``OUT/runs/v<v0>-s<seed>-<key>/`` (:mod:`granimpact.formats`, the sweep
folder). The manifest ``OUT/sweep.json`` lists every run with its key, state
and wall time; ``OUT/events.jsonl`` logs each start, finish and failure.

Scheduling (:func:`execute`): locally, a :class:`dask.distributed.LocalCluster`
of one-thread workers, as many as the cores (two one-thread runs at a time give
more runs per hour on 2 cores than one two-thread run: docs/benchmarks.md);
with ``scheduler="tcp://HOST:PORT"``, an existing Dask cluster. Tasks carry
configurations only and results come back as run folders in the shared output
folder. A worker that dies is retried (Dask's ``retries`` and the scheduler's
allowed failures); a run that still fails is recorded as failed, with its
error, and the others go on. Killed and started again, a sweep keeps and skips
its finished runs (a folder under its final name is always a whole run).

:func:`sweep` is ``granimpact sweep``, :func:`reproduce` is ``granimpact
reproduce``; :data:`PROFILES` are the ``quick`` and ``paper`` sweeps.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import functools
import hashlib
import json
import math
import os
import shutil
import socket
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from granimpact import __version__
from granimpact import constants as C
from granimpact.errors import InputError, Note
from granimpact.formats import (
    EVENTS_FILE,
    RUNS_DIR,
    SWEEP_FILE,
    check_out_dir,
    finished_key,
    read_sweep,
    run_folder_name,
    write_sweep,
)
from granimpact.validation import whole

#: simulate's sources that decide a run's every bit (the bed's code is in its own key)
_PHYSICS_SOURCES = ("contact.py", "_kernels.py", "simulation.py", "run.py", "bed.py")

CONTACT_PARAMETERS = ("k_N_per_m", "gamma_n_per_s", "gamma_s_per_s", "mu")
"""The contact parameters a sweep may set for its runs (:class:`simulate.ContactModel`)."""

CONNECT_TIMEOUT_S = 4.0
"""How long a sweep waits for ``--scheduler`` to answer before saying it cannot be reached
(twice at most: the address is probed, then the Dask client connects)."""

RETRIES = 2
"""How many times a run whose task raised is tried again (a worker that dies is
retried by the scheduler, up to its ``allowed-failures``)."""


class _ProfileDefault:
    """The default of a sweep setting that the profile decides (shown in ``--help``)."""

    def __repr__(self) -> str:
        return "the profile's"


FROM_PROFILE = _ProfileDefault()
"""Default of :func:`sweep`'s settings: take the profile's value (None means the same)."""


@dataclass(frozen=True)
class Profile:
    """A named sweep: impact speeds, runs per speed, bed and time step.

    Attributes
    ----------
    name : str
    v0_m_s : tuple of float
        Impact speeds, m/s.
    runs : int
        Runs (bed seeds) per impact speed.
    preset : str
        Simulation preset.
    duration_s, dt_s : float
        Simulated time after impact and time step, s.
    description : str
        What it is for and why these values (docs/reproduction.md has the evidence).
    """

    name: str
    v0_m_s: tuple
    runs: int
    preset: str
    duration_s: float
    dt_s: float
    description: str


PROFILES: dict[str, Profile] = {
    "quick": Profile(
        name="quick", v0_m_s=C.PAPER_VELOCITIES_M_S, runs=4, preset="paper",
        duration_s=C.DURATION_S, dt_s=5e-6,
        description=(
            "About 20 minutes on 2 cores: the paper's bed and five speeds, 4 runs each, "
            "at a 5 us step (docs/reproduction.md: the time-step study)."),
    ),
    "paper": Profile(
        name="paper", v0_m_s=C.PAPER_VELOCITIES_M_S, runs=50, preset="paper",
        duration_s=C.DURATION_S, dt_s=C.DT_S,
        description=(
            "The paper's ensemble for a cluster: five speeds, 50 runs each (its P(F) and "
            "F* are 50-run averages), the paper's 1 us step."),
    ),
}


def get_profile(name: str) -> Profile:
    """The profile called ``name``; :class:`InputError` naming the known ones otherwise."""
    try:
        return PROFILES[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown profile {name!r}; choose one of "
                         f"{', '.join(PROFILES)}.") from None


# ---------------------------------------------------------------- configurations and keys
def parse_speeds(v0_m_s) -> tuple:
    """Impact speeds as a tuple of floats >= 0, from ``"1.12,2.38"`` or a sequence.

    Raises
    ------
    InputError
        For a non-number, a negative or non-finite speed, or an empty list.
    """
    given = v0_m_s
    items = given.split(",") if isinstance(given, str) else given
    if isinstance(items, (int, float)):
        items = [items]
    try:
        items = [v.strip() if isinstance(v, str) else v for v in items]
    except TypeError:
        raise InputError(f"`--v0` must be impact speeds in m/s, like 1.12,2.38, got "
                         f"{given!r}.") from None
    out = []
    for v in items:
        if isinstance(v, str) and v == "":
            continue
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InputError(f"`--v0` must be comma-separated speeds in m/s, got {v!r} in "
                             f"{given!r}; write them like 1.12,2.38.") from None
        if not math.isfinite(f) or f < 0:
            raise InputError(f"`--v0` speeds must be >= 0 m/s (downward), got {v!r} in "
                             f"{given!r}; the paper's runs use 1 to 4 m/s.")
        if f not in out:
            out.append(f)
    if not out:
        raise InputError(f"`--v0` names no impact speed ({given!r}); give them in m/s, like "
                         "1.12,2.38.")
    return tuple(out)


def _unreachable(scheduler: str, why: str) -> InputError:
    where = scheduler if "://" in scheduler else "tcp://HOST:8786"
    return InputError(
        f"--scheduler {scheduler}: no Dask scheduler answered ({why}); start one with "
        f"`dask scheduler` and workers with `dask worker {where} --nthreads 1` "
        "(docs/sweeps.md), or leave --scheduler out to run on this machine.")


def check_scheduler(scheduler: str, *, timeout_s: float = CONNECT_TIMEOUT_S) -> str:
    """Refuse, within ``timeout_s``, a scheduler address where nothing listens.

    Returns the address; raises :class:`InputError` saying how to start one.
    """
    text = str(scheduler).strip()
    scheme, _, rest = text.rpartition("://")
    if scheme not in ("", "tcp", "tls"):
        raise InputError(f"--scheduler {scheduler}: give a Dask scheduler's address as "
                         "tcp://HOST:PORT (the `dask scheduler` command prints it).")
    host, _, port = rest.rpartition(":")
    try:
        port = int(port)
    except ValueError:
        raise InputError(f"--scheduler {scheduler}: no port; give tcp://HOST:PORT (8786 is "
                         "Dask's default).") from None
    host = host.strip("[]") or "127.0.0.1"
    t0 = time.perf_counter()
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        waited = time.perf_counter() - t0
        why = (f"nothing answered within {waited:.0f} s" if isinstance(exc, TimeoutError)
               else f"{exc.strerror or exc} after {waited:.1f} s")
        raise _unreachable(text, why) from None
    return text if scheme else f"tcp://{text}"


@functools.lru_cache(maxsize=1)
def _physics_hash() -> str:
    """Hash of simulate's sources that decide a run, read once per process: the code this
    process runs, even if the files change under it."""
    import simulate

    here = Path(simulate.__file__).resolve().parent
    h = hashlib.sha256()
    for name in _PHYSICS_SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def preset_of(spec):
    """A :class:`simulate.Preset` from its name, itself, or its dict (``Preset.to_dict()``)."""
    import simulate

    if isinstance(spec, simulate.Preset):
        return spec
    if isinstance(spec, dict):
        try:
            return simulate.Preset(
                name=spec["name"], model=simulate.ContactModel(**spec["model"]),
                bed=simulate.BedConfig(**spec["bed"]),
                projectile=simulate.ProjectileConfig(**spec["projectile"]),
                settle=simulate.SettleConfig(**spec["settle"]),
                description=spec.get("description", ""))
        except (KeyError, TypeError) as exc:
            raise InputError(f"a preset given as a dict needs name, model, bed, projectile "
                             f"and settle as simulate.Preset.to_dict() writes them ({exc}).") \
                from None
    return simulate.get_preset(spec)


def _preset_spec(pre):
    """A registered preset by its name; any other by its full dict (a task carries it)."""
    import simulate

    return pre.name if simulate.PRESETS.get(pre.name) == pre else pre.to_dict()


def _bed_spec(config: dict):
    """What decides a run's bed: its preset, its seed, and a damping override."""
    return (json.dumps(config["preset"], sort_keys=True), config["seed"],
            config.get("damping"))


def run_config(v0_m_s: float, seed: int, *, preset="paper",
               duration_s: float = C.DURATION_S, dt_s: float = C.DT_S,
               record_interval_s: float = C.RECORD_INTERVAL_S,
               snapshot_times_s=C.SNAPSHOT_TIMES_S, contact_windows_s=(C.FORCE_WINDOW_S,),
               k_N_per_m: float | None = None, gamma_n_per_s: float | None = None,
               gamma_s_per_s: float | None = None, mu: float | None = None,
               damping: str | None = None, tangential: str | None = None,
               v0_at: str = "contact") -> dict:
    """One run of a sweep as a plain dict: what a task carries to a worker.

    The keywords are :func:`simulate.run_drop`'s; ``preset`` is a name, a
    :class:`simulate.Preset` or its dict (a lab's own bed travels whole in the
    configuration). Snapshot times and contact windows beyond ``duration_s``
    are left out. ``v0_at="surface"`` (:class:`simulate.DropConfig`) runs a drop
    matched to a tracked one, whose v0 holds at the mean surface. The configuration
    is checked here (it builds the run's
    :class:`simulate.DropConfig` and contact model), so a bad value is
    reported before anything is submitted.

    Raises
    ------
    InputError
        For a value :func:`simulate.run_drop` would refuse.
    """
    import simulate
    from simulate.simulation import check_dt

    pre = preset_of(preset)
    contact = {"k_N_per_m": k_N_per_m, "gamma_n_per_s": gamma_n_per_s,
               "gamma_s_per_s": gamma_s_per_s, "mu": mu}
    laws = {k: v for k, v in (("damping", damping), ("tangential", tangential))
            if v is not None}
    given = {k: v for k, v in contact.items() if v is not None}
    model = dataclasses.replace(pre.model, **given, **laws)
    duration = float(duration_s)
    snaps = tuple(float(t) for t in snapshot_times_s if float(t) <= duration)
    wins = tuple((float(a), float(b)) for a, b in contact_windows_s if float(a) < duration)
    drop = simulate.DropConfig(v0_m_s=v0_m_s, duration_s=duration, dt_s=dt_s,
                               record_interval_s=record_interval_s, snapshot_times_s=snaps,
                               contact_windows_s=wins, v0_at=v0_at)
    m_min = min(m for m, n in ((pre.bed.m_small_kg, pre.bed.n_small),
                               (pre.bed.m_large_kg, pre.bed.n_large)) if n)
    check_dt(drop.dt_s, model, m_min)
    return {
        "v0_m_s": float(drop.v0_m_s), "seed": whole("seed", seed, minimum=0),
        "preset": _preset_spec(pre), "duration_s": float(drop.duration_s),
        "dt_s": float(drop.dt_s),
        "record_interval_s": float(drop.record_interval_s),
        "snapshot_times_s": list(drop.snapshot_times_s),
        "contact_windows_s": [list(w) for w in drop.contact_windows_s],
        **{k: (None if v is None else float(getattr(model, k))) for k, v in contact.items()},
        **laws,  # only when given: the keys of runs with the preset's laws stay as they were
        **({"v0_at": drop.v0_at} if drop.v0_at != "contact" else {}),  # so too for v0's
    }


def run_key(config: dict) -> str:
    """A hash of everything that determines a run: its configuration, the preset's
    parameters (model, bed, projectile, settling) and the simulation code."""

    pre = preset_of(config["preset"])
    blob = json.dumps({"run": config, "preset": pre.to_dict(), "code": _physics_hash()},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def settings_of(config: dict) -> dict:
    """What the runs of one sweep share: a configuration without its v0 and seed, plus the
    code it runs (a hash of simulate's sources)."""
    out = {k: v for k, v in config.items() if k not in ("v0_m_s", "seed")}
    out["simulation_code"] = _physics_hash()
    return out


# ---------------------------------------------------------------- what runs on a worker
def _log_event(out: Path, event: str, **fields) -> None:
    """Append one JSON line to ``OUT/events.jsonl`` (a log: a failed write is not fatal)."""
    rec = {"t": round(time.time(), 3), "event": event, "host": socket.gethostname(),
           "pid": os.getpid(), **fields}
    line = (json.dumps(rec, default=str) + "\n").encode()
    with contextlib.suppress(OSError):
        fd = os.open(out / EVENTS_FILE, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
        finally:
            os.close(fd)


def _set_threads(threads: int) -> int:
    import numba

    n = max(1, min(int(threads), int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(n)
    return n


def bed_task(preset, seed: int, threads: int = 1, damping: str | None = None,
             out: str | None = None) -> dict:
    """Prepare (or find in the cache) the bed of ``seed``: a task of its own, so that every
    run on it finds it ready. ``preset`` as :func:`preset_of` takes it; ``damping``
    overrides the law the bed settles with, as :func:`simulate.run_drop` does; ``out``,
    the sweep folder whose event log records it."""
    import simulate

    _set_threads(threads)
    pre = preset_of(preset)
    if damping is not None:
        pre = dataclasses.replace(pre, model=dataclasses.replace(pre.model, damping=damping))
    t0 = time.perf_counter()
    bed = simulate.prepare_preset_bed(pre, seed=seed, progress=False)
    res = {"seed": int(seed), "bed_key": bed.info.get("key"),
           "wall_s": time.perf_counter() - t0}
    if out is not None:
        _log_event(Path(out), "bed", **res)
    return res


def run_task(config: dict, out: str, threads: int = 1, key: str | None = None,
             *_beds) -> dict:
    """Run one configuration into ``OUT/runs/<name>/``; the Dask task of a sweep.

    Takes and returns plain data only: the run itself comes back as its folder
    in the shared output folder. A run already finished there (its folder
    carries its key) is not run again. ``key`` is the key the sweep computed:
    a worker whose own differs runs other code, and refuses the run.

    Returns
    -------
    dict
        ``state`` ("finished", "skipped" or "disk-full"), ``key``, ``wall_s``,
        ``host``, ``pid``, ``threads``, and ``error`` for a full disk.
    """
    import simulate
    from granimpact.formats import Trajectory, write_run

    out = Path(out)
    if not out.is_dir():
        raise InputError(f"worker {socket.gethostname()}: the sweep folder {out} is not "
                         "visible here; workers must see the output folder at the same path.")
    own = run_key(config)
    if key is not None and own != key:
        raise InputError(f"worker {socket.gethostname()} runs other simulation code than the "
                         f"sweep (key {own} here, {key} there); install the same granimpact "
                         "on every worker.")
    key = own
    folder = out / RUNS_DIR / run_folder_name(config["v0_m_s"], config["seed"], key)
    me = {"key": key, "host": socket.gethostname(), "pid": os.getpid()}
    if finished_key(folder) == key:
        _log_event(out, "skipped", key=key, why="finished before")
        return {"state": "skipped", **me, "wall_s": _wall_of(folder)}
    n = _set_threads(threads)
    _log_event(out, "started", key=key, threads=n)
    t0 = time.perf_counter()
    kw = {k: v for k, v in config.items() if k not in CONTACT_PARAMETERS or v is not None}
    kw["contact_windows_s"] = [tuple(w) for w in kw["contact_windows_s"]]
    kw["preset"] = preset_of(kw["preset"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", Note)
        run = simulate.run_drop(kw.pop("v0_m_s"), progress=False, **kw)
    wall = time.perf_counter() - t0
    meta = dict(run.meta)
    meta["sweep"] = {"key": key, "config": config, "wall_s": wall, "threads": n, **me}
    run = dataclasses.replace(run, trajectory=Trajectory(data=run.trajectory.data, meta=meta,
                                                         name=folder.name))
    try:
        write_run(folder, run)
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            _log_event(out, "disk-full", key=key, error=str(exc))
            return {"state": "disk-full", **me, "wall_s": wall, "error": str(exc)}
        raise
    _log_event(out, "finished", key=key, wall_s=round(wall, 3))
    return {"state": "finished", **me, "wall_s": wall, "threads": n}


def _wall_of(folder: Path) -> float | None:
    try:
        meta = json.loads((folder / "trajectory.json").read_text())
        return meta.get("sweep", {}).get("wall_s", meta.get("wall_s"))
    except (OSError, ValueError):
        return None


# ---------------------------------------------------------------- scheduling
def local_layout(n_runs: int, *, workers: int | None = None, threads: int | None = None,
                 cores: int | None = None) -> tuple[int, int]:
    """Runs at a time and threads per run for a local sweep of ``n_runs`` runs.

    As many one-thread runs at a time as there are cores, while the runs
    outnumber them: on 2 cores two one-thread runs finish more runs per hour
    than one run on two threads (docs/benchmarks.md). Fewer runs than cores
    share the spare cores among them. ``workers`` and ``threads`` override.
    """
    cores = cores or os.cpu_count() or 1
    if workers is not None:
        workers = whole("workers", workers, "Give the runs at a time, >= 1.", minimum=1)
    if threads is not None:
        threads = whole("threads", threads, "Give the numba threads per run, >= 1.",
                        minimum=1)
    if workers is None:
        workers = max(1, min(cores // (threads or 1), n_runs))
    if threads is None:
        threads = max(1, cores // workers)
    return workers, threads


def connect(scheduler: str | None = None, *, runs: int = 1, workers: int | None = None,
            threads: int | None = None):
    """A Dask client for several :func:`execute` calls: a context manager yielding
    ``(client, threads per run, where)``; a LocalCluster sized for ``runs`` runs at a
    time (:func:`local_layout`), or the ``scheduler`` at that address."""
    return _client(scheduler, runs, workers, threads)


@contextlib.contextmanager
def _client(scheduler: str | None, n_runs: int, workers, threads):
    """A Dask client on ``scheduler``, or on a LocalCluster of one-thread workers."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        t0 = time.perf_counter()
        try:
            client = Client(check_scheduler(scheduler), timeout=f"{CONNECT_TIMEOUT_S}s")
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001  (whatever answered is not a Dask scheduler)
            raise _unreachable(scheduler, f"something answered but no Dask handshake came "
                                          f"within {time.perf_counter() - t0:.0f} s: "
                                          f"{type(exc).__name__}") from None
        n_threads = 1 if threads is None else whole("threads", threads, minimum=1)
        try:
            yield client, n_threads, f"Dask scheduler {scheduler}"
        finally:
            client.close()
        return
    w, t = local_layout(n_runs, workers=workers, threads=threads)
    # the workers' own logs stay silent: a run's failure comes back through its future
    # (and into the manifest), while on a loaded machine a worker whose heartbeat is late
    # logs a traceback at ERROR level (it reconnects, or is being closed) that reads as a
    # failure of the sweep
    cluster = LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                           dashboard_address=":0", memory_limit=0,
                           silence_logs=logging.CRITICAL)
    client = Client(cluster)
    try:
        yield client, t, f"local: {w} run(s) at a time on {t} thread(s) each"
    finally:
        client.close()
        cluster.close()


def _entry(config: dict, key: str) -> dict:
    return {"key": key, "v0_m_s": config["v0_m_s"], "seed": config["seed"],
            "folder": f"{RUNS_DIR}/{run_folder_name(config['v0_m_s'], config['seed'], key)}",
            "state": "pending", "wall_s": None, "error": None, "attempts": 0,
            "host": None, "config": config}


def _clean_temporaries(runs_dir: Path) -> None:
    """Remove the temporary folders a killed sweep left (never a run under its final name)."""
    for p in runs_dir.iterdir():
        if p.name.startswith(".") and p.is_dir():
            shutil.rmtree(p, ignore_errors=True)


class _Manifest:
    """The manifest in memory, written (atomically) after every change."""

    def __init__(self, out: Path, entries: list, extra: dict):
        self.out, self.entries, self.extra = out, entries, extra

    def counts(self) -> dict:
        c = {s: 0 for s in ("pending", "running", "finished", "failed")}
        for e in self.entries:
            c[e["state"]] += 1
        return c

    def write(self) -> None:
        now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        if not self.extra.get("created"):
            self.extra["created"] = now
        try:
            write_sweep(self.out, {**self.extra, "updated": now, "counts": self.counts(),
                                   "runs": self.entries})
        except OSError as exc:
            if exc.errno in (errno.ENOSPC, errno.EDQUOT):
                raise _DiskFull(str(exc)) from None
            raise


class _DiskFull(Exception):
    pass


def _bar(total: int, done: int, progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=done, desc="sweep", unit="run", file=sys.stderr,
                bar_format="{desc}: {n}/{total} runs [{elapsed}<{remaining}{postfix}]",
                disable=None)


def execute(configs, *, out, settings: dict | None = None, scheduler: str | None = None,
            workers: int | None = None, threads: int | None = None, merge: bool = False,
            progress: bool = True, connection=None) -> dict:
    """Run configurations (:func:`run_config`) into a sweep folder; the sweep engine.

    Parameters
    ----------
    configs : sequence of dict
        The runs, each from :func:`run_config`.
    out : path
        The sweep folder: ``sweep.json``, ``events.jsonl``, ``runs/``.
    settings : dict, optional
        Recorded in the manifest (what the runs share).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler; default a local cluster.
    workers, threads : int, optional
        Local runs at a time and numba threads per run (:func:`local_layout`);
        with ``scheduler``, threads per run (default 1: start the workers with
        ``--nthreads 1``, one per core).
    merge : bool
        Keep the manifest's other runs (a calibration adds trials to one
        folder); by default the manifest lists exactly ``configs``.
    progress : bool
        A progress bar counting runs (finished, running, failed) with an ETA.
    connection : tuple, optional
        What :func:`connect` yields: a Dask client kept open across several
        calls (a calibration's batches), instead of one made for this call.

    Returns
    -------
    dict
        The manifest as written.

    Raises
    ------
    InputError
        For an unreachable scheduler (within :data:`CONNECT_TIMEOUT_S`), or a
        full disk (the finished runs are kept; the rest are left pending for
        a rerun).
    """
    out = check_out_dir(out)
    entries, seen = [], set()
    for cfg in configs:
        key = run_key(cfg)
        if key in seen:
            continue
        seen.add(key)
        e = _entry(cfg, key)
        folder = out / e["folder"]
        if finished_key(folder) == key:
            e.update(state="finished", wall_s=_wall_of(folder))
        entries.append(e)
    extra = {"tool": f"granimpact {__version__}", "settings": settings or {}}
    if (out / SWEEP_FILE).exists():
        with contextlib.suppress(InputError):
            old = read_sweep(out)
            extra["created"] = old.get("created")
            if merge:
                entries = [e for e in old["runs"] if e["key"] not in seen] + entries
            for e in entries:
                prev = next((o for o in old["runs"] if o["key"] == e["key"]), None)
                if prev and e["state"] != "finished":
                    e["attempts"] = prev.get("attempts", 0)
    manifest = _Manifest(out, entries, extra)
    todo = [e for e in entries if e["state"] != "finished" and e["key"] in seen]
    try:
        with contextlib.ExitStack() as stack:
            if todo:  # connect before anything is written
                client, n_threads, where = connection or stack.enter_context(
                    _client(scheduler, len(todo), workers, threads))
                manifest.extra["scheduler"] = where
            (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
            _clean_temporaries(out / RUNS_DIR)
            manifest.write()
            if todo:
                _schedule(client, n_threads, todo, manifest, out, progress)
    except _DiskFull as exc:
        raise InputError(_disk_full_message(out, manifest, str(exc))) from None
    return read_sweep(out)


def _disk_full_message(out: Path, manifest: _Manifest, error: str) -> str:
    c = manifest.counts()
    free = shutil.disk_usage(out).free / 1e6
    return (f"--out {out}: the disk is full ({error.split(':')[0]}; {free:.1f} MB free); "
            f"the {c['finished']} finished run(s) are kept: free some space or choose another "
            "--out, and run the same command again to finish the rest.")


def _schedule(client, n_threads: int, todo, manifest: _Manifest, out: Path, progress):
    """Submit each seed's bed, then the runs after their beds; follow them to the end."""
    from distributed import wait

    c0 = manifest.counts()
    print(f"granimpact sweep: {len(todo)} run(s) to do, {c0['finished']} finished before; "
          f"{manifest.extra['scheduler']}", file=sys.stderr)
    beds = {}
    for e in todo:
        cfg = e["config"]
        bk = _bed_spec(cfg)
        if bk not in beds:
            tag = hashlib.sha256(repr((bk, _physics_hash())).encode()).hexdigest()[:12]
            beds[bk] = client.submit(bed_task, cfg["preset"], cfg["seed"], n_threads,
                                     cfg.get("damping"), str(out.resolve()),
                                     key=f"bed-s{cfg['seed']}-{tag}",
                                     retries=RETRIES, priority=10, pure=False)
    futures = {}
    for e in todo:
        cfg = e["config"]
        fut = client.submit(run_task, cfg, str(out.resolve()), n_threads, e["key"],
                            beds[_bed_spec(cfg)], key=f"run-{e['key']}",
                            retries=RETRIES, pure=False)
        futures[fut] = e
    bar = _bar(len(manifest.entries), c0["finished"], progress)
    pending = set(futures)
    try:
        while pending:
            try:
                res = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                done, pending = set(res.done), set(res.not_done)
            except TimeoutError:
                done = set()
            full = None
            for fut in done:
                full = _record(fut, futures[fut], manifest) or full
            running = _running(client, {f.key for f in pending})
            for e in (futures[f] for f in pending):
                e["state"] = "running" if f"run-{e['key']}" in running else "pending"
            if done:
                manifest.write()
            if bar is not None:
                c = manifest.counts()
                bar.n = c["finished"] + c["failed"]
                bar.set_postfix_str(f"finished {c['finished']}, running {c['running']}, "
                                    f"failed {c['failed']}")
            if full is not None:
                raise _DiskFull(full)
    except BaseException:
        for f in pending:
            f.cancel()
            futures[f]["state"] = "pending"
        with contextlib.suppress(_DiskFull, OSError):
            manifest.write()
        raise
    finally:
        if bar is not None:
            bar.close()
    manifest.write()


def _running(client, keys) -> set:
    try:
        processing = client.processing()
    except Exception:  # noqa: BLE001  (a diagnostic only: the sweep goes on without it)
        return set()
    return {str(k) for ks in processing.values() for k in ks} & {str(k) for k in keys}


def _record(fut, entry: dict, manifest: _Manifest) -> str | None:
    """Put a finished future's outcome in its entry; the error of a full disk, if that."""
    entry["attempts"] = entry.get("attempts", 0) + 1
    if fut.status == "finished":
        res = fut.result()
        if res["state"] == "disk-full":
            entry["state"] = "pending"
            return res["error"]
        entry.update(state="finished", wall_s=res["wall_s"], error=None, host=res["host"])
        return None
    try:
        exc = fut.exception()
    except Exception as e:  # noqa: BLE001  (a cancelled or lost future: record why)
        exc = e
    entry.update(state="failed", error=f"{type(exc).__name__}: {exc}")
    _log_event(manifest.out, "failed", key=entry["key"], error=entry["error"])
    return None


# ---------------------------------------------------------------- the command
def _pick(value, default):
    return default if value is None or value is FROM_PROFILE else value


def sweep(v0_m_s=FROM_PROFILE, *, out, runs=FROM_PROFILE, profile: str = "quick",
          preset=FROM_PROFILE, duration_s=FROM_PROFILE, dt_s=FROM_PROFILE, seed: int = 0,
          snapshot_times_s=C.SNAPSHOT_TIMES_S, k_N_per_m: float | None = None,
          gamma_n_per_s: float | None = None, gamma_s_per_s: float | None = None,
          mu: float | None = None, damping: str | None = None, tangential: str | None = None,
          scheduler: str | None = None, workers: int | None = None,
          threads: int | None = None, force_new: bool = False,
          progress: bool = True) -> dict:
    """The ``granimpact sweep`` command: every (v0, seed) an independent run.

    Parameters
    ----------
    v0_m_s : str or sequence of float
        Impact speeds, m/s (``"1.12,2.38"`` or a list); default the profile's.
    out : path
        The sweep folder (``sweep.json``, ``events.jsonl``, ``runs/``).
    runs : int
        Runs per impact speed, on the beds of seeds ``seed, seed + 1, ...``.
    profile : {"quick", "paper"}
        Where the defaults of ``v0_m_s``, ``runs``, ``preset``, ``duration_s``
        and ``dt_s`` come from (:data:`PROFILES`).
    preset, duration_s, dt_s, snapshot_times_s
        As :func:`simulate.run_drop` (the default snapshot times beyond the
        duration are left out).
    seed : int
        Seed of the first run's bed.
    k_N_per_m, gamma_n_per_s, gamma_s_per_s, mu : float, optional
        The runs' contact parameters (default the preset's; :func:`simulate.run_drop`).
    damping, tangential : str, optional
        The runs' normal damping and tangential law (:func:`simulate.run_drop`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler (docs/sweeps.md).
    workers, threads : int, optional
        Local runs at a time and threads per run (default: measured best,
        :func:`local_layout`).
    force_new : bool
        Start afresh in a sweep folder made with other settings (its runs are
        removed) instead of refusing.
    progress : bool
        Progress bar.

    Returns
    -------
    dict
        The manifest (``OUT/sweep.json``).

    Raises
    ------
    InputError
        A bad speed list, ``runs`` < 1, an unreachable scheduler, a folder made
        with other settings (naming them), a full disk.

    Examples
    --------
    Each run of a sweep is a plain configuration, named by its key:

    >>> cfg = run_config(1.12, 0, preset="tiny", duration_s=0.05)
    >>> cfg["v0_m_s"], cfg["seed"], cfg["snapshot_times_s"]
    (1.12, 0, [0.02, 0.05])
    >>> run_key(cfg) == run_key(run_config(1.12, 0, preset="tiny", duration_s=0.05))
    True
    """
    prof = get_profile(profile)
    if scheduler:
        scheduler = check_scheduler(scheduler)
    speeds = parse_speeds(_pick(v0_m_s, prof.v0_m_s))
    n = whole("--runs", _pick(runs, prof.runs),
              "Give the number of runs (bed seeds) per impact speed, >= 1.", minimum=1)
    first = whole("--seed", seed, "Give the first bed seed, >= 0.", minimum=0)
    contact = {"k_N_per_m": k_N_per_m, "gamma_n_per_s": gamma_n_per_s,
               "gamma_s_per_s": gamma_s_per_s, "mu": mu}
    common = {"preset": _pick(preset, prof.preset), "duration_s": _pick(duration_s,
                                                                         prof.duration_s),
              "dt_s": _pick(dt_s, prof.dt_s), "snapshot_times_s": snapshot_times_s, **contact,
              "damping": damping, "tangential": tangential}
    dropped = [t for t in C.SNAPSHOT_TIMES_S if tuple(snapshot_times_s) == C.SNAPSHOT_TIMES_S
               and t > float(common["duration_s"])]
    if dropped:
        warnings.warn(f"the default snapshot time(s) {', '.join(f'{t:g}' for t in dropped)} s "
                      f"lie beyond the {common['duration_s']:g} s runs and were dropped", Note,
                      stacklevel=2)
    configs = [run_config(v, s, **common) for v in speeds for s in range(first, first + n)]
    settings = settings_of(configs[0])
    out = check_out_dir(out)
    _check_same_settings(out, settings, force_new)
    return execute(configs, out=out, settings=settings, scheduler=scheduler, workers=workers,
                   threads=threads, progress=progress)


def _check_same_settings(out: Path, settings: dict, force_new: bool) -> None:
    """Refuse to mix runs of other settings into a sweep folder, naming what differs."""
    if not (out / SWEEP_FILE).exists():
        return
    old = read_sweep(out).get("settings", {})
    differ = [k for k in sorted(set(old) | set(settings)) if old.get(k) != settings.get(k)]
    if not differ:
        return
    if force_new:
        shutil.rmtree(out / RUNS_DIR, ignore_errors=True)
        for name in (SWEEP_FILE, EVENTS_FILE):
            with contextlib.suppress(FileNotFoundError):
                (out / name).unlink()
        return
    shown = "; ".join(f"{k}: {_short(old.get(k))} there, {_short(settings.get(k))} now"
                      for k in differ)
    raise InputError(f"--out {out} holds a sweep made with other settings ({shown}); choose "
                     "another --out, or pass --force-new to start afresh (its runs are "
                     "removed).")


def _short(v) -> str:
    if v is None:
        return "none"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return ",".join(_short(x) for x in v) or "none"
    return str(v)


def reproduce(sweep_dir=None, *, out, run: bool = False, profile: str = "quick",
              scheduler: str | None = None, workers: int | None = None,
              threads: int | None = None, progress: bool = True) -> Path:
    """The ``granimpact reproduce`` command: a sweep's table against the paper's.

    Parameters
    ----------
    sweep_dir : path, optional
        A sweep folder (``granimpact sweep``). Not needed with ``run``.
    out : path
        Output folder: ``index.html`` (the paper's table beside the sweep's,
        every run's alpha), ``ensemble.json``, ``runs.csv``, ``figures/``; with
        ``run``, also the sweep itself in ``OUT/sweep/``.
    run : bool
        Make the sweep of ``profile`` first (resuming one there).
    profile, scheduler, workers, threads, progress
        As :func:`sweep`.

    Returns
    -------
    Path
        ``OUT/index.html``.
    """
    import compare

    out = check_out_dir(out)
    if run:
        if sweep_dir is not None:
            raise InputError(f"reproduce --run makes its own sweep in {out}/sweep; drop "
                             f"{sweep_dir} or drop --run to report on it.")
        sweep_dir = out / "sweep"
        sweep(out=sweep_dir, profile=profile, scheduler=scheduler, workers=workers,
              threads=threads, progress=progress)
    elif sweep_dir is None:
        raise InputError("reproduce needs a sweep folder (granimpact reproduce SWEEP_DIR "
                         "--out DIR), or --run to make one first.")
    return compare.write_ensemble_report(sweep_dir, out=out, progress=progress)
