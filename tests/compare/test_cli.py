"""The compare and report subcommands: outputs, bad input as exit status 2, --simulate."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pandas as pd
import pytest

import simulate
from compare._synthetic import synthetic_trajectory, write_synthetic_run
from granimpact import cli
from granimpact import constants as C
from granimpact.errors import InputError
from granimpact.formats import read_run, read_trajectory, write_trajectory


def _parser():
    return cli.build_parser()


@pytest.fixture
def main():
    """granimpact.cli.main."""
    return cli.main


def test_compare_writes_summary_runs_and_figures(sim_runs, exp_trajs, tmp_path, main, capsys):
    out = tmp_path / "out"
    rc = main(["compare", str(sim_runs[1]), str(sim_runs[3]), str(exp_trajs[1]), "--out",
               str(out), "--no-force-laws", "--no-progress"])
    assert rc == 0
    assert "alpha" in capsys.readouterr().out
    text = (out / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text  # strict JSON
    s = json.loads(text)
    for key in ("alpha_by_source", "alpha_s_per_cm_by_source", "runs"):
        assert key in s
    for src, a in s["alpha_s_per_cm_by_source"].items():
        assert a["value"] == pytest.approx(0.0064, abs=4 * a["err"] + 1e-5), src
    names = {r["name"] for r in s["runs"]}
    assert names == {"sim112", "sim238", "drop238"}
    for r in s["runs"]:
        for key in ("name", "source", "v0_m_s", "a_m_s2", "a_err_m_s2", "beta", "beta_err"):
            assert key in r
        assert r["window_s"] == [0.02, 0.15]
    drop = next(r for r in s["runs"] if r["name"] == "drop238")
    assert drop["source"] == "tracking" and drop["v0_m_s"] == pytest.approx(2.38)
    assert drop["a_m_s2"] == pytest.approx(0.64 * 2.38 * 9.81, rel=0.01)
    table = pd.read_csv(out / "runs.csv")
    assert len(table) == 3 and "a_err_m_s2" in table.columns
    for n in (1, 2, 3, 4, 5):
        assert (out / "figures" / f"fig{n}.png").stat().st_size > 1000
        assert (out / "figures" / f"fig{n}.svg").exists()
    assert "figures/fig2.png" in s["files"]


def test_options_reach_the_fits(sim_runs, tmp_path, main):
    out = tmp_path / "o"
    rc = main(["compare", str(sim_runs[3]), "--out", str(out), "--impact-end", "0.03",
               "--collapse", "data", "--band-hz", "50,800", "--no-figures",
               "--no-force-laws", "--force-times", "0.05,0.12", "--no-progress"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    r = s["runs"][0]
    assert r["window_s"][0] == 0.03
    assert r["window_s"][1] == pytest.approx(r["detected_collapse_s"])
    whittle = next(f for f in r["fits"] if f["name"].startswith("Whittle"))
    assert whittle["window"] == [50.0, 800.0]
    assert s["forces"]["penetration_times_s"] == [0.05, 0.12]
    assert not (out / "figures").exists()


def _run_bad(main, capsys, argv):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1
    return lines[0]


def test_bad_input_exit_status_2(sim_runs, tmp_path, main, capsys):
    # Schema violation.
    tr = synthetic_trajectory(1.0, rate_hz=1000)
    d = tr.data.rename(columns={"v_m_s": "v_cm_s"})
    d.to_csv(tmp_path / "bad.csv", index=False)
    (tmp_path / "bad.json").write_text(json.dumps(tr.meta))
    line = _run_bad(main, capsys, ["compare", str(tmp_path / "bad.csv"), "--out",
                                   str(tmp_path / "o")])
    assert "bad.csv" in line and "v_cm_s" in line
    # Mixed units: v0 in cm/s in the sidecar.
    meta = {**tr.meta, "v0_m_s": 100.0}
    write_trajectory(tmp_path / "cms.csv", tr.data, meta)
    line = _run_bad(main, capsys, ["compare", str(tmp_path / "cms.csv"), "--out",
                                   str(tmp_path / "o")])
    assert "cms.csv" in line and "m/s" in line
    # Force distributions asked of a run without snapshots.
    nosnap = write_synthetic_run(tmp_path / "nosnap", 1.0, snapshot_times_s=(), contacts=False)
    line = _run_bad(main, capsys, ["compare", str(nosnap), "--out", str(tmp_path / "o"),
                                   "--force-times", "0.05", "--no-force-laws"])
    assert "nosnap" in line and "snapshots" in line
    # Empty selection.
    (tmp_path / "empty").mkdir()
    line = _run_bad(main, capsys, ["compare", str(tmp_path / "empty"), "--out",
                                   str(tmp_path / "o")])
    assert "empty selection" in line
    line = _run_bad(main, capsys, ["report", str(tmp_path / "empty"), "--out",
                                   str(tmp_path / "o")])
    assert "empty selection" in line
    # Missing file.
    line = _run_bad(main, capsys, ["compare", str(tmp_path / "nope.csv"), "--out",
                                   str(tmp_path / "o")])
    assert "nope.csv" in line


def test_handler_raises_input_error_directly(tmp_path):
    args = _parser().parse_args(["compare", str(tmp_path / "missing.csv"), "--out",
                                 str(tmp_path / "o")])
    with pytest.raises(InputError, match="missing.csv"):
        args.func(args)


def test_time_option_parsing():
    p = _parser()
    args = p.parse_args(["compare", "x.csv", "--out", "o", "--impact-end", "data"])
    assert args.impact_end_s is None and not hasattr(args, "collapse_s")  # function's default
    with pytest.raises(SystemExit):
        p.parse_args(["compare", "x.csv", "--out", "o", "--collapse", "soon"])


def test_report_simulate_runs_a_matching_simulation(exp_trajs, tmp_path, main, monkeypatch):
    calls = []

    @functools.wraps(simulate.run_drop)  # the same signature, for the command line
    def run_drop(v0_m_s, *, out, preset, duration_s, seed, snapshot_times_s, progress,
                 v0_at):
        calls.append({"v0_m_s": v0_m_s, "preset": preset, "duration_s": duration_s,
                      "seed": seed, "snapshot_times_s": snapshot_times_s, "v0_at": v0_at})
        path = write_synthetic_run(out, v0_m_s, snapshot_times_s=snapshot_times_s, seed=seed,
                                   n_in=300, t_end_s=duration_s)
        return read_run(path)

    monkeypatch.setattr(simulate, "run_drop", run_drop)
    out = tmp_path / "rep"
    rc = main(["report", str(exp_trajs[0]), "--simulate", "--out", str(out), "--preset",
               "small", "--seed", "3", "--duration", "0.22", "--no-force-laws",
               "--no-progress"])
    assert rc == 0
    # at the tracked v0, which holds where the free fall reaches the mean surface
    assert calls == [{"v0_m_s": pytest.approx(1.12), "preset": "small", "duration_s": 0.22,
                      "seed": 3, "snapshot_times_s": C.RUN_SNAPSHOT_TIMES_S,
                      "v0_at": "surface"}]
    s = json.loads((out / "summary.json").read_text())
    sources = sorted(r["source"] for r in s["runs"])
    assert sources == ["simulation", "tracking"]
    sim = next(r for r in s["runs"] if r["source"] == "simulation")
    assert Path(sim["path"]).parent == out / "simulations"
    html = (out / "index.html").read_text()
    assert html.count("data:image/png;base64,") == 5


def test_export_for_matlab_and_spreadsheets(sim_runs, exp_trajs, tmp_path, main, capsys):
    from scipy.io import loadmat

    out = tmp_path / "x"
    assert main(["compare", str(sim_runs[3]), str(exp_trajs[1]), "--out", str(out),
                 "--no-figures", "--no-force-laws", "--export", "mat,xlsx",
                 "--no-progress"]) == 0
    table = pd.read_csv(out / "runs.csv")
    mat = loadmat(out / "results.mat", squeeze_me=True)
    assert list(mat["runs"]["a_m_s2"].item()) == pytest.approx(table["a_m_s2"].tolist())
    traj = read_trajectory(exp_trajs[1]).data
    assert mat["traj_drop238"]["y_m"].item() == pytest.approx(traj["y_m"].to_numpy())
    sheets = pd.read_excel(out / "results.xlsx", sheet_name=None)
    assert {"runs", "alpha", "sim238", "drop238"} <= set(sheets)
    assert sheets["runs"]["a_m_s2"].tolist() == pytest.approx(table["a_m_s2"].tolist())
    line = _run_bad(main, capsys, ["compare", str(exp_trajs[1]), "--out", str(out),
                                   "--export", "h5"])
    assert "'h5'" in line and "mat, xlsx" in line
