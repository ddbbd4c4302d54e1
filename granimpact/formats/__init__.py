"""The formats every part of the toolkit shares: trajectory, run folder, JSON.

This is the neutral home that :mod:`tracking`, :mod:`simulate` and
:mod:`compare` all import and that imports none of them (numpy and pandas
only). Each format has one reader and one writer, here:

- the **trajectory** (``NAME.csv`` + ``NAME.json``): :class:`Trajectory`,
  :func:`read_trajectory`, :func:`write_trajectory`, :func:`validate`, and
  :func:`as_table`, which every analysis function uses to accept a
  Trajectory, a Run or a DataFrame;
- the **simulation run folder**: :class:`Run` (also a run held in memory),
  :class:`Snapshot`, :func:`read_run`, :func:`write_run`,
  :func:`read_snapshot`, :func:`read_projectile_contacts`, :func:`read_frames`;
- the **sweep folder** (a manifest and keyed run folders): :func:`read_sweep`,
  :func:`write_sweep`, :func:`sweep_runs`, :func:`run_folder_name`,
  :func:`finished_key`;
- **JSON and atomic writes**: :func:`write_json` (strict JSON through
  :func:`to_jsonable`), :func:`atomic_path`, :func:`atomic_dir`, and
  :func:`check_out_dir`, which refuses an output folder that cannot be one.

docs/formats.md describes the files.
"""

from granimpact.formats._atomic import (
    atomic_dir,
    atomic_path,
    check_out_dir,
    check_out_file,
    to_jsonable,
    write_json,
)
from granimpact.formats._run import (
    CONTACT_COLUMNS,
    CONTACTS_FILE,
    FRAME_KEYS,
    FRAMES_FILE,
    SNAPSHOT_DIR,
    SNAPSHOT_KEYS,
    Run,
    Snapshot,
    bare_run,
    memory_run,
    read_frames,
    read_projectile_contacts,
    read_run,
    read_snapshot,
    write_run,
)
from granimpact.formats._sweep import (
    EVENTS_FILE,
    RUN_STATES,
    RUNS_DIR,
    SWEEP_FILE,
    finished_key,
    read_sweep,
    run_folder_name,
    sweep_runs,
    write_sweep,
)
from granimpact.formats._trajectory import (
    OPTIONAL,
    REQUIRED,
    SCHEMA_VERSION,
    SOURCES,
    UNITS,
    Trajectory,
    as_table,
    read_sidecar,
    read_table,
    read_trajectory,
    sidecar_path,
    surface_crossing_s,
    tool_version,
    validate,
    write_trajectory,
)

__all__ = [
    "CONTACTS_FILE", "CONTACT_COLUMNS", "EVENTS_FILE", "RUNS_DIR", "RUN_STATES", "SWEEP_FILE",
    "FRAMES_FILE", "FRAME_KEYS", "OPTIONAL", "REQUIRED", "finished_key", "read_sweep",
    "run_folder_name", "sweep_runs", "write_sweep",
    "Run", "SCHEMA_VERSION", "SNAPSHOT_DIR", "SNAPSHOT_KEYS", "SOURCES", "Snapshot",
    "Trajectory", "UNITS", "as_table", "atomic_dir", "atomic_path", "bare_run",
    "check_out_dir", "check_out_file", "memory_run",
    "read_frames", "read_projectile_contacts", "read_run", "read_sidecar", "read_snapshot",
    "read_table", "read_trajectory",
    "sidecar_path", "surface_crossing_s", "to_jsonable", "tool_version", "validate",
    "write_json", "write_run", "write_trajectory",
]
