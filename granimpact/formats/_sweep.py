"""The sweep folder: a manifest and one run folder per (v0, seed), each keyed by a hash.

A sweep folder (docs/formats.md) holds::

    sweep.json          the manifest: settings, and every run's key, state and wall time
    events.jsonl        one JSON line per run started, finished, skipped or failed
    runs/<name>/        a run folder (read_run) per finished run

A run folder's name is ``v<v0 in m/s>-s<seed>-<key>``; its ``trajectory.json``
carries the key and the configuration under ``sweep``, so a folder is the
finished run of a configuration only when both agree. Run folders are
written complete or not at all (:func:`granimpact.formats.atomic_dir`): a
folder under its final name is always a finished run. The writer is
:mod:`granimpact.sweep`; :mod:`compare` reads sweeps through
:func:`read_sweep` and :func:`sweep_runs`.
"""

from __future__ import annotations

import json
from pathlib import Path

from granimpact.errors import InputError
from granimpact.formats._atomic import write_json

SWEEP_FILE = "sweep.json"
EVENTS_FILE = "events.jsonl"
RUNS_DIR = "runs"
SWEEP_SCHEMA = 1
RUN_STATES = ("pending", "running", "finished", "failed")
"""A run's state in the manifest."""


def run_folder_name(v0_m_s: float, seed: int, key: str) -> str:
    """The folder name of a run: ``v2.380-s3-1a2b3c4d5e6f7a8b``."""
    return f"v{float(v0_m_s):.3f}-s{int(seed)}-{key}"


def write_sweep(folder, manifest: dict) -> Path:
    """Write ``FOLDER/sweep.json`` atomically (the old one stays until the new is whole)."""
    return write_json(Path(folder) / SWEEP_FILE, {"schema": SWEEP_SCHEMA, **manifest})


def read_sweep(folder) -> dict:
    """Read and check a sweep's manifest.

    Returns
    -------
    dict
        ``settings`` (what every run shares), ``runs`` (each with ``key``,
        ``v0_m_s``, ``seed``, ``folder``, ``state``, ``wall_s``, ``error``)
        and the rest of the manifest.

    Raises
    ------
    InputError
        If the folder holds no ``sweep.json`` or it is not a sweep manifest.
    """
    folder = Path(folder)
    path = folder / SWEEP_FILE
    if not path.exists():
        raise InputError(f"{folder}: not a sweep folder: it holds no {SWEEP_FILE}; make one "
                         "with `granimpact sweep --out FOLDER`.")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable sweep manifest ({exc}).") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("runs"), list):
        raise InputError(f"{path}: not a sweep manifest (no 'runs' list).")
    for entry in manifest["runs"]:
        missing = [k for k in ("key", "v0_m_s", "seed", "folder", "state")
                   if not isinstance(entry, dict) or k not in entry]
        if missing:
            raise InputError(f"{path}: a run entry lacks {', '.join(missing)}: {entry!r}.")
        if entry["state"] not in RUN_STATES:
            raise InputError(f"{path}: run {entry['key']} has state {entry['state']!r}, not "
                             f"one of {', '.join(RUN_STATES)}.")
    return manifest


def finished_key(run_folder) -> str | None:
    """The sweep key of a finished run folder (from its ``trajectory.json``), or None."""
    side = Path(run_folder) / "trajectory.json"
    try:
        meta = json.loads(side.read_text())
    except (OSError, ValueError):
        return None
    sweep = meta.get("sweep") if isinstance(meta, dict) else None
    return sweep.get("key") if isinstance(sweep, dict) else None


def sweep_runs(folder, *, states=("finished",)) -> list[tuple[dict, Path]]:
    """The manifest's runs in ``states``, each with its run folder.

    A run the manifest calls finished must have its folder, carrying its
    key; otherwise :class:`InputError` names it.
    """
    folder = Path(folder)
    manifest = read_sweep(folder)
    out = []
    for entry in manifest["runs"]:
        if entry["state"] not in states:
            continue
        path = folder / entry["folder"]
        if entry["state"] == "finished" and finished_key(path) != entry["key"]:
            raise InputError(f"{path}: the manifest lists run {entry['key']} as finished but "
                             "its folder is missing or holds another run; rerun the sweep "
                             "(it redoes that run).")
        out.append((entry, path))
    return out
