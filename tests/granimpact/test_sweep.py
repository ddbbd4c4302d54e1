"""granimpact sweep on the tiny preset: keys, restart after a kill, a dying worker, bad input."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from granimpact import cli
from granimpact import sweep as S
from granimpact.errors import InputError
from granimpact.formats import finished_key, read_run, read_sweep

# short tiny runs: a few seconds each on one thread
TINY = ["--preset", "tiny", "--duration", "0.05", "--dt", "1e-6", "--snapshots", "0.02",
        "--no-progress"]
TINY_KW = dict(preset="tiny", duration_s=0.05, dt_s=1e-6, snapshot_times_s=(0.02,),
               progress=False)


def _cli(*args):
    return subprocess.Popen([sys.executable, "-m", "granimpact", "sweep", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _finished(out: Path) -> list[Path]:
    runs = out / "runs"
    return sorted(p for p in runs.iterdir() if not p.name.startswith(".")
                  and finished_key(p)) if runs.is_dir() else []


def _fingerprint(folder: Path) -> dict:
    """Every file of a run folder: its inode, modification time and content hash."""
    return {str(f.relative_to(folder)): (f.stat().st_ino, f.stat().st_mtime_ns,
                                         hashlib.sha256(f.read_bytes()).hexdigest())
            for f in sorted(folder.rglob("*")) if f.is_file()}


def _events(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]


def _wait_for(cond, timeout_s, what):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout_s:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.2)


# ------------------------------------------------------------------ keys and layout
def test_the_key_names_everything_that_determines_a_run():
    base = S.run_config(1.0, 0, **{k: v for k, v in TINY_KW.items() if k != "progress"})
    key = S.run_key(base)
    assert S.run_key(dict(base)) == key
    for change in ({"dt_s": 2e-6}, {"seed": 1}, {"v0_m_s": 1.5}, {"mu": 0.5},
                   {"preset": "small"}, {"duration_s": 0.06}, {"damping": "symmetric"}):
        assert S.run_key({**base, **change}) != key, change
    # the default snapshot times beyond the duration are left out of the configuration
    assert S.run_config(1.0, 0, preset="tiny", duration_s=0.05)["snapshot_times_s"] == [
        0.02, 0.05]


def test_a_worker_with_other_code_refuses_the_run(tmp_path):
    cfg = S.run_config(1.0, 0, **{k: v for k, v in TINY_KW.items() if k != "progress"})
    with pytest.raises(InputError, match="other simulation code"):
        S.run_task(cfg, str(tmp_path), 1, "0" * 16)
    assert not (tmp_path / "runs").exists()


def test_local_layout_gives_each_core_a_one_thread_run():
    assert S.local_layout(10, cores=2) == (2, 1)
    assert S.local_layout(1, cores=2) == (1, 2)  # a lone run takes both cores
    assert S.local_layout(10, cores=2, threads=2) == (1, 2)
    assert S.local_layout(10, cores=8, workers=3) == (3, 2)


def test_profiles():
    paper, quick = S.get_profile("paper"), S.get_profile("quick")
    assert paper.dt_s == 1e-6 and paper.runs == 50 and len(paper.v0_m_s) == 5
    assert quick.preset == "paper" and quick.dt_s > paper.dt_s
    # the trajectory's 10 us sampling stays a whole number of steps
    assert (1e-5 / quick.dt_s) == pytest.approx(round(1e-5 / quick.dt_s))
    with pytest.raises(InputError, match="unknown profile"):
        S.get_profile("fast")


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("args, words", [
    (["--v0", "1.12,abc"], ["'abc'", "1.12,2.38"]),
    (["--v0", "1.12,-2"], ["'-2'", ">= 0"]),
    (["--v0", "1", "--runs", "0"], ["`--runs` must be >= 1", "got '0'"]),
    (["--v0", "1", "--runs", "two"], ["`--runs` must be a whole number", "'two'"]),
])
def test_bad_values_are_one_line_and_write_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "s"
    assert cli.main(["sweep", *args, "--out", str(out), *TINY]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granimpact sweep: error:"), err
    for w in words:
        assert w in err[0]
    assert not out.exists()


def test_an_unreachable_scheduler_is_said_within_10_s(tmp_path, capsys):
    with socket.socket() as s:  # a port where nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "s"
    t0 = time.monotonic()
    rc = cli.main(["sweep", "--v0", "1", "--runs", "1", "--out", str(out), *TINY,
                   "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert time.monotonic() - t0 < 10
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"tcp://127.0.0.1:{port}" in err and "`dask scheduler`" in err
    assert "`dask worker" in err and not out.exists()


# ------------------------------------------------------------------ kill and restart
@pytest.fixture(scope="module")
def killed_and_resumed(tmp_path_factory):
    """A local sweep killed (the whole process group, SIGKILL) after its first finished
    run, then started again with the same command."""
    out = tmp_path_factory.mktemp("resume") / "s"
    args = ["--v0", "1.0,2.0", "--runs", "2", "--out", str(out), "--workers", "1", *TINY]
    proc = _cli(*args)
    try:
        _wait_for(lambda: len(_finished(out)) >= 1 or proc.poll() is not None, 180,
                  "the first finished run")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    kept = {p.name: _fingerprint(p) for p in _finished(out)}
    assert 1 <= len(kept) < 4, "the kill came too late to interrupt the sweep"
    before = _events(out)
    assert cli.main(["sweep", *args]) == 0
    return out, kept, before


def test_a_restart_keeps_finished_runs_untouched(killed_and_resumed):
    out, kept, before = killed_and_resumed
    for name, prints in kept.items():
        assert _fingerprint(out / "runs" / name) == prints
    m = read_sweep(out)
    assert m["counts"]["finished"] == 4 and len(m["runs"]) == 4
    started_again = {e["key"] for e in _events(out)[len(before):] if e["event"] == "started"}
    kept_keys = {finished_key(out / "runs" / n) for n in kept}
    assert not (started_again & kept_keys)  # not redone
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]


def test_the_resumed_sweep_gives_the_same_result_as_one_never_killed(killed_and_resumed,
                                                                     tmp_path):
    out, _, _ = killed_and_resumed
    fresh = tmp_path / "fresh"
    S.sweep("1.0,2.0", runs=2, out=fresh, workers=2, **TINY_KW)
    a = {p.name: p for p in _finished(out)}
    b = {p.name: p for p in _finished(fresh)}
    assert sorted(a) == sorted(b)  # the same keys
    for name in a:
        for f in ("trajectory.csv", "snapshots/snap_0000.npz"):
            assert (a[name] / f).read_bytes() == (b[name] / f).read_bytes(), (name, f)


def test_a_folder_of_other_settings_is_refused_naming_them(killed_and_resumed, capsys):
    out, _, _ = killed_and_resumed
    args = ["--v0", "1.0", "--runs", "1", "--out", str(out), *TINY]
    args[args.index("--dt") + 1] = "2e-6"
    assert cli.main(["sweep", *args, "--mu", "0.4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "other settings" in err[0], err
    assert "dt_s: 1e-06 there, 2e-06 now" in err[0] and "mu: none there, 0.4 now" in err[0]
    assert "--force-new" in err[0]
    assert read_sweep(out)["counts"]["finished"] == 4  # untouched


def test_force_new_starts_afresh(tmp_path):
    out = tmp_path / "s"
    S.sweep("1.0", runs=1, out=out, **TINY_KW)
    old = _finished(out)
    m = S.sweep("1.0", runs=1, out=out, force_new=True, **{**TINY_KW, "dt_s": 2e-6})
    assert m["settings"]["dt_s"] == 2e-6 and m["counts"]["finished"] == 1
    assert len(old) == 1 and not old[0].exists() and len(_finished(out)) == 1


# ------------------------------------------------------------------ a worker that dies
def test_a_worker_killed_mid_sweep_every_run_finishes_once(tmp_path):
    from distributed import Client, LocalCluster

    out = tmp_path / "s"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", memory_limit=0) as cluster, \
            Client(cluster) as client:
        pids = set(client.run(os.getpid).values())
        proc = _cli("--v0", "1.0,1.5,2.0", "--runs", "2", "--out", str(out), *TINY,
                    "--scheduler", cluster.scheduler_address)
        victim = {}

        def a_run_is_going():
            if not (out / "events.jsonl").exists():
                return proc.poll() is not None
            ev = _events(out)
            done = {e["key"] for e in ev if e["event"] == "finished"}
            going = [e for e in ev if e["event"] == "started" and e["key"] not in done
                     and e["pid"] in pids]
            if going:
                victim.update(going[0])
            return bool(going) or proc.poll() is not None

        _wait_for(a_run_is_going, 120, "a run to start on a worker")
        assert victim, proc.communicate()
        os.kill(victim["pid"], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    m = read_sweep(out)
    assert m["counts"]["finished"] == 6 and m["counts"]["failed"] == 0
    ev = _events(out)
    finished = [e["key"] for e in ev if e["event"] == "finished"]
    assert sorted(finished) == sorted(e["key"] for e in m["runs"])  # each exactly once
    starts = [e for e in ev if e["event"] == "started" and e["key"] == victim["key"]]
    assert len(starts) == 2 and starts[1]["pid"] != victim["pid"]  # killed, then redone
    for e in m["runs"]:
        assert finished_key(out / e["folder"]) == e["key"]
        read_run(out / e["folder"])


def test_a_run_that_keeps_failing_is_recorded_and_the_others_finish(tmp_path):
    kw = {k: v for k, v in TINY_KW.items() if k != "progress"}
    good = S.run_config(1.0, 0, **kw)
    bad = {**S.run_config(1.5, 0, **kw), "v0_m_s": -1.0}  # past the checks: fails on a worker
    m = S.execute([good, bad], out=tmp_path / "s", progress=False)
    states = {e["v0_m_s"]: e for e in m["runs"]}
    assert states[1.0]["state"] == "finished"
    assert states[-1.0]["state"] == "failed" and "`v0_m_s` must be >= 0" in states[-1.0]["error"]
    assert m["counts"] == {"pending": 0, "running": 0, "finished": 1, "failed": 1}
    failed = [e for e in _events(tmp_path / "s") if e["event"] == "failed"]
    assert [e["key"] for e in failed] == [states[-1.0]["key"]]
    # tried 1 + RETRIES times before it was given up
    started = [e for e in _events(tmp_path / "s") if e["event"] == "started"
               and e["key"] == states[-1.0]["key"]]
    assert len(started) == 1 + S.RETRIES


# ------------------------------------------------------------------ a full disk
@pytest.fixture
def small_disk(tmp_path):
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1200k", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({r.stderr.strip()}); the full-disk "
                    "test needs root")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], check=False)


def test_a_full_disk_is_one_line_exit_2_and_loses_no_finished_run(small_disk, capsys):
    out = small_disk / "s"
    args = ["--v0", "1.0,2.0", "--runs", "2", "--out", str(out), *TINY]
    rc = cli.main(["sweep", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert "disk is full" in err[-1] and "run the same command again" in err[-1], err
    assert err[-1].startswith("granimpact sweep: error:")
    kept = {p.name: _fingerprint(p) for p in _finished(out)}
    assert 1 <= len(kept) < 4
    for name in kept:
        read_run(out / "runs" / name)  # whole
    # space freed: the same command finishes the rest and keeps those
    subprocess.run(["mount", "-o", "remount,size=20m", str(small_disk)], check=True)
    assert cli.main(["sweep", *args]) == 0
    assert read_sweep(out)["counts"]["finished"] == 4
    for name, prints in kept.items():
        assert _fingerprint(out / "runs" / name) == prints


# ------------------------------------------------------------------ reproduce --run
def test_reproduce_run_makes_the_profiles_sweep_then_its_table(tmp_path, monkeypatch, capsys):
    import dataclasses

    # the quick profile on the tiny bed: the chaining, not the physics, is under test here
    tiny = dataclasses.replace(S.PROFILES["quick"], v0_m_s=(1.0, 2.0), runs=1, preset="tiny",
                               duration_s=0.2)
    monkeypatch.setitem(S.PROFILES, "quick", tiny)
    out = tmp_path / "rep"
    assert cli.main(["reproduce", "--run", "--profile", "quick", "--out", str(out),
                     "--no-progress"]) == 0
    assert f"wrote {out}/index.html" in capsys.readouterr().out
    assert read_sweep(out / "sweep")["counts"]["finished"] == 2
    table = json.loads((out / "ensemble.json").read_text())["table"]
    assert next(r for r in table if r["key"] == "alpha_s_per_cm")["runs"] == 2
    with pytest.raises(InputError, match="needs a sweep folder"):
        S.reproduce(out=tmp_path / "x")

