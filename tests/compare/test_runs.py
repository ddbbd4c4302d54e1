"""Reading run folders and trajectories; every kind of bad input gives one clear line."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from compare._runs import load_inputs
from compare._runs import read_run_input as read_run
from compare._synthetic import synthetic_trajectory, write_synthetic_run
from compare.analysis import analyse_forces
from compare.forces import force_distribution
from granimpact.errors import InputError
from granimpact.formats import read_snapshot, write_trajectory


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_read_run_folder(sim_runs):
    run = read_run(sim_runs[1])
    assert run.source == "simulation"
    assert run.v0_m_s == pytest.approx(1.12)
    assert run.snapshot_times_s == (0.02, 0.05, 0.12, 0.20)
    assert run.contacts_path.name == "projectile_contacts.csv"
    snap = run.snapshot_near(0.05)
    assert snap["t_s"] == pytest.approx(0.05)
    assert snap["contact_i"].dtype == np.int64
    c = run.contacts()
    assert {"t_s", "grain", "fy_N"} <= set(c.columns)
    assert c["t_s"].between(0.100, 0.108).all()


def test_folder_of_runs_is_expanded(sim_runs):
    runs = load_inputs([sim_runs[0].parent])
    assert sorted(r.name for r in runs) == sorted(p.name for p in sim_runs)


def _write(tmp_path, name, data, meta):
    path = tmp_path / f"{name}.csv"
    data.to_csv(path, index=False)
    (tmp_path / f"{name}.json").write_text(json.dumps(meta))
    return path


def _refused(fn, *args, **kwargs) -> str:
    """The one-line message with which ``fn(*args, **kwargs)`` refuses its input."""
    with pytest.raises(InputError) as exc:
        fn(*args, **kwargs)
    return _one_line(exc)


def test_schema_violation_names_file_and_column(tmp_path):
    d = synthetic_trajectory(1.0, rate_hz=1000).data.drop(columns=["F_N"])
    d = d.rename(columns={"y_m": "y_cm"})
    path = _write(tmp_path, "bad", d, {"source": "tracking", "v0_m_s": 1.0})
    msg = _refused(load_inputs, [path])
    assert "bad.csv" in msg and "y_cm" in msg


def test_v0_in_cm_per_s_is_caught(tmp_path):
    d = synthetic_trajectory(2.38, rate_hz=1000).data
    path = _write(tmp_path, "cms", d, {"source": "simulation", "v0_m_s": 238.0})
    msg = _refused(load_inputs, [path])
    assert "cms.csv" in msg and "cm/s" in msg


def test_mixed_units_table_in_cm_per_s(tmp_path):
    d = synthetic_trajectory(2.38, rate_hz=1000).data
    d["v_m_s"] *= 100  # the velocity column written in cm/s, the sidecar in m/s
    path = _write(tmp_path, "mixed", d, {"source": "simulation", "v0_m_s": 2.38})
    msg = _refused(load_inputs, [path])
    assert "mixed.csv" in msg and "mixed units" in msg


def test_depth_in_mm_is_caught(tmp_path):
    d = synthetic_trajectory(2.38, rate_hz=1000).data
    d["y_m"] *= 1000
    path = _write(tmp_path, "mm", d, {"source": "simulation", "v0_m_s": 2.38})
    assert "y_m" in _refused(load_inputs, [path])


def test_missing_sidecar(tmp_path):
    d = synthetic_trajectory(1.0, rate_hz=1000).data
    d.to_csv(tmp_path / "lonely.csv", index=False)
    assert "lonely.json" in _refused(load_inputs, [tmp_path / "lonely.csv"])


def test_empty_selection(tmp_path):
    assert "empty selection" in _refused(load_inputs, [])
    (tmp_path / "nothing").mkdir()
    msg = _refused(load_inputs, [tmp_path / "nothing"])
    assert "empty selection" in msg and "nothing" in msg
    assert "empty selection" in _refused(force_distribution, [])


def test_snapshot_missing_key(tmp_path):
    run = write_synthetic_run(tmp_path / "run", 1.0, snapshot_times_s=(0.05,), contacts=False,
                              t_end_s=0.06, n_in=50)
    f = run / "snapshots" / "snap_0000.npz"
    with np.load(f) as z:
        data = {k: z[k] for k in z.files if k != "contact_fn_N"}
    np.savez(f, **data)
    msg = _refused(read_snapshot, f)
    assert "snap_0000.npz" in msg and "contact_fn_N" in msg


def test_listed_snapshot_missing(tmp_path):
    run = write_synthetic_run(tmp_path / "run", 1.0, snapshot_times_s=(0.05,), contacts=False,
                              t_end_s=0.06, n_in=50)
    (run / "snapshots" / "snap_0000.npz").unlink()
    assert "snap_0000.npz" in _refused(read_run, run)


def test_run_without_snapshots_asked_for_forces(tmp_path):
    run = write_synthetic_run(tmp_path / "nosnap", 1.0, snapshot_times_s=(), contacts=False,
                              t_end_s=0.2)
    runs = load_inputs([run])
    msg = _refused(analyse_forces, runs, times_s=[0.05])
    assert "nosnap" in msg and "no snapshots" in msg
    # Not asked for: the force analysis is false with the reason, no error.
    fa = analyse_forces(runs)
    assert not fa and "snapshots" in fa.reason
    # Only trajectory CSVs: asking is an empty selection.
    traj = synthetic_trajectory(1.0, rate_hz=1000)
    csv, _ = write_trajectory(tmp_path / "t.csv", traj.data, traj.meta)
    assert "empty selection" in _refused(analyse_forces, load_inputs([csv]), times_s=[0.05])


def test_snapshot_far_from_requested_time(sim_runs):
    run = read_run(sim_runs[0])
    msg = _refused(run.snapshot_near, 0.08)
    assert "0.08" in msg and "0.05" in msg


def test_unreadable_csv(tmp_path):
    (tmp_path / "junk.csv").write_bytes(b"\xff\xfe\x00garbage")
    (tmp_path / "junk.json").write_text(json.dumps({"source": "tracking", "v0_m_s": 1.0}))
    assert "junk.csv" in _refused(load_inputs, [tmp_path / "junk.csv"])


def test_duplicate_names_are_made_unique(tmp_path):
    a = tmp_path / "a"
    b = tmp_path / "b"
    for p in (a, b):
        p.mkdir()
        traj = synthetic_trajectory(1.0, rate_hz=1000)
        write_trajectory(p / "drop.csv", traj.data, traj.meta)
    runs = load_inputs([a / "drop.csv", b / "drop.csv"])
    assert len({r.name for r in runs}) == 2
    assert isinstance(runs[0].trajectory.data, pd.DataFrame)
