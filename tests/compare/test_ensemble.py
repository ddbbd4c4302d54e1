"""A whole sweep's statistics on synthetic runs with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from compare import analyse_sweep, write_ensemble_report
from compare._synthetic import write_synthetic_run
from granimpact.errors import InputError
from granimpact.formats import run_folder_name, write_sweep

V0 = (1.12, 2.38, 3.63)
SEEDS = range(4)
ALPHA_S_PER_CM = 0.0050
ALPHA_SD = 0.0004  # the runs' own spread, s/cm
G = 9.81


def _sweep(root, *, slope_m_s3=0.0, seeds=SEEDS, spread=ALPHA_SD):
    """A sweep folder of synthetic runs whose alphas scatter with a known spread."""
    rng = np.random.default_rng(1)
    entries = []
    for v in V0:
        for s in seeds:
            alpha = ALPHA_S_PER_CM + spread * rng.standard_normal()
            key = f"{int(v * 100):04d}{s:012d}"
            folder = root / "runs" / run_folder_name(v, s, key)
            write_synthetic_run(folder, v, seed=100 * s + int(v * 10), n_in=400,
                                alpha_s_per_m=alpha * 100, t_end_s=0.3,
                                decel_slope_m_s3=slope_m_s3 * v, fluct_beta=2.0,
                                fluct_rms_m_s2=0.5)
            side = folder / "trajectory.json"
            meta = json.loads(side.read_text())
            meta["sweep"] = {"key": key, "wall_s": 1.0}
            side.write_text(json.dumps(meta))
            entries.append({"key": key, "v0_m_s": v, "seed": s, "state": "finished",
                            "folder": f"runs/{folder.name}", "wall_s": 1.0})
    entries.append({"key": "lost", "v0_m_s": 1.12, "seed": 99, "state": "failed",
                    "folder": "runs/lost", "wall_s": None, "error": "KilledWorker: ..."})
    write_sweep(root, {"settings": {"preset": "synthetic", "dt_s": 5e-6}, "runs": entries})
    return root


@pytest.fixture(scope="module")
def ens(tmp_path_factory):
    return analyse_sweep(_sweep(tmp_path_factory.mktemp("ens")), force_laws=False)


def test_alpha_over_runs_recovers_the_known_value_with_an_honest_error(ens):
    a = ens.alpha
    assert a.n == len(V0) * len(SEEDS)
    # the error comes from the runs' scatter, so it covers the truth and is of the
    # size the spread gives (sd / sqrt(n), weighted by v0^2), not the fits' own
    assert abs(a["alpha_s_per_cm"] - ALPHA_S_PER_CM) < 3 * a.err("alpha_s_per_cm")
    assert 0.3 * ALPHA_SD / math.sqrt(a.n) < a.err("alpha_s_per_cm") < 3 * ALPHA_SD / math.sqrt(a.n)


def test_each_runs_alpha_and_the_runs_a_5pct_alpha_needs(ens):
    sp = ens.spread
    assert sp["n"] == 12
    assert sp["sd"] == pytest.approx(ALPHA_SD, rel=0.5)
    assert sp["runs_for_5pct"] == math.ceil((sp["sd"] / sp["mean"] / 0.05) ** 2)
    # every run's own a / (v0 g) is in the per-run table
    assert np.allclose(ens.runs["alpha_s_per_cm"],
                       ens.runs["a_m_s2"] / (ens.runs["v0_m_s"] * G) / 100)


def test_per_v0_statistics_and_stopping_times(ens):
    assert list(ens.per_v0["runs"]) == [4, 4, 4]
    # the synthetic impact removes 3.5% of v0 at once, and a run counts as stopped at
    # 5% of v0: 0.915 v0 / (alpha v0 g), whatever v0
    stop = (1 - 0.035 - 0.05) / (ALPHA_S_PER_CM * 100 * G)
    for _, r in ens.per_v0.iterrows():
        assert r["t_stop_s_mean"] == pytest.approx(stop, rel=0.05)
        assert r["t_stop_s_n"] == 4
    r = ens.at(2.38)
    assert r["beta_mean"] == pytest.approx(2.0, abs=0.3)
    mass = 32.2e-3
    assert r["net_force_N_mean"] == pytest.approx(r["mean_force_N_mean"] - mass * G)


def test_constant_deceleration_is_found_constant_and_a_fading_one_is_not(ens, tmp_path):
    assert ens.flatness["constant"] is True
    assert sorted(ens.flatness["by_v0"]) == list(V0)
    fading = analyse_sweep(_sweep(tmp_path, slope_m_s3=-60.0, seeds=range(3)),
                           force_laws=False)
    assert fading.flatness["constant"] is False
    for f in fading.flatness["by_v0"].values():
        assert f["mean"] < 0 and f["p_value"] < 0.05


def test_fstar_slope_from_the_pooled_runs(ens):
    fa = ens.comparison.forces
    assert sorted(fa.fstar) == list(V0)
    assert all(len(fa.groups[v].runs) == 4 for v in V0)
    sl = fa.slope["inflection"]
    # synthetic forces are drawn with F* = 0.047 mN s/cm x v0
    assert sl["slope_mN_s_per_cm"] == pytest.approx(0.047, abs=3 * sl.err("slope_mN_s_per_cm")
                                                    + 0.01)


def test_the_report_shows_the_paper_beside_the_sweep_and_the_failed_run(ens, tmp_path):
    src = _sweep(tmp_path / "src", seeds=range(2))
    page = write_ensemble_report(src, out=tmp_path / "rep", force_laws=False)
    html = page.read_text()
    assert "0.00640 &plusmn; 0.00010" in html and "KilledWorker" in html
    summary = json.loads((tmp_path / "rep" / "ensemble.json").read_text())
    row = next(r for r in summary["table"] if r["key"] == "alpha_s_per_cm")
    assert row["runs"] == 6 and row["paper"] == 0.0064
    assert len(summary["runs"]) == 6 and (tmp_path / "rep" / "figures" / "spread.png").exists()


def test_the_spread_figure_is_laid_out_cleanly(ens, tmp_path):
    from compare.ensemble_report import _spread_figure
    from compare.figures import layout_overlaps

    fig = _spread_figure(ens, tmp_path)
    assert fig and fig.png.exists()
    assert layout_overlaps(fig.figure) == []


def test_a_sweep_without_finished_runs_is_refused(tmp_path):
    write_sweep(tmp_path, {"settings": {}, "runs": []})
    with pytest.raises(InputError, match="no finished run"):
        analyse_sweep(tmp_path)
    with pytest.raises(InputError, match="not a sweep folder"):
        analyse_sweep(tmp_path / "nothing")
