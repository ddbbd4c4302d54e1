"""Every verb's --out: a place that cannot take it gets one line and exit 2, before any work.

Two kinds of bad place for each verb that writes: a path whose folder is a file
(and, for the verbs that write a folder, an existing file named as the folder),
and a folder the system refuses to write in (under /proc, which refuses even
root). Nothing is written, and the file in the way is left as it was.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from granimpact import cli
from granimpact.cli import main

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = str(ROOT / "sample_data" / "drop_v238.avi")
SMALL_RUN = ["--v0", "1", "--preset", "tiny", "--duration", "0.01", "--contact-windows", "none"]

VERBS = next(a for a in cli.build_parser()._actions
             if isinstance(a, argparse._SubParsersAction)).choices

#: verb -> (arguments before --out, what --out names: a folder or a file suffix)
CASES = {
    "simulate": (["simulate", *SMALL_RUN], "folder"),
    "footage": (["footage", "some-run"], ".avi"),
    "bed": (["bed", "--preset", "tiny"], ".npz"),
    "track": (["track", SAMPLE, "--fps", "1000"], "folder"),
    "compare": (["compare", "x.csv"], "folder"),
    "report": (["report", "x.csv"], "folder"),
    "plot": (["plot", "x.csv"], ".png"),
    "sweep": (["sweep", "--v0", "1", "--runs", "1", "--preset", "tiny", "--duration", "0.01"],
              "folder"),
    "reproduce": (["reproduce", "some-sweep"], "folder"),
    "demo": (["demo"], "folder"),
    "calibrate": (["calibrate", "x.csv", "--preset", "tiny"], "folder"),
    "predict": (["predict", "calibration.json", "x.csv"], "folder"),
}


def test_every_verb_that_writes_is_here():
    writes = {name for name, p in VERBS.items()
              if any("--out" in a.option_strings for a in p._actions)}
    assert writes == set(CASES)


def _refused(argv, capsys) -> str:
    rc = main([*argv, "--no-progress"] if "--no-progress" in _flags(argv[0]) else argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ": note: " not in ln]
    assert rc == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _flags(verb):
    return {f for a in VERBS[verb]._actions for f in a.option_strings}


@pytest.mark.parametrize("verb", sorted(CASES))
def test_out_under_a_file(verb, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args, kind = CASES[verb]
    blocker = tmp_path / "blocker"
    blocker.write_text("keep me")
    name = "out" if kind == "folder" else f"out{kind}"
    line = _refused([*args, "--out", str(blocker / name)], capsys)
    assert str(blocker) in line
    assert blocker.read_text() == "keep me"
    if kind == "folder":  # an existing file named as the folder
        line = _refused([*args, "--out", str(blocker)], capsys)
        assert "is a file" in line and blocker.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker"]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize("verb", sorted(CASES))
def test_out_where_nothing_can_be_written(verb, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args, kind = CASES[verb]
    name = "out" if kind == "folder" else f"out{kind}"
    line = _refused([*args, "--out", f"/proc/granimpact-test/{name}"], capsys)
    assert "/proc" in line and "choose another folder" in line
    assert list(tmp_path.iterdir()) == []
