"""Force distributions on synthetic forces with a known inflection and tail."""

from __future__ import annotations

import numpy as np
import pytest

from compare._runs import read_run_input as read_run
from compare._synthetic import force_density, sample_forces, synthetic_snapshot
from compare.forces import (
    compare_distributions,
    fit_exponential_tail,
    fit_fstar_slope,
    force_distribution,
    inflection_force,
    semicircle_forces,
)
from granimpact.errors import InputError

FS, F0 = 5.26e-3, 3.16e-3  # F* at 112 cm/s with the paper's slope; tail scale


def test_sampler_matches_density():
    f = sample_forces(200000, FS, F0, rng=0)
    h, e = np.histogram(f, bins=60, range=(0, 25e-3), density=False)
    c = 0.5 * (e[1:] + e[:-1])
    expected = force_density(c, FS, F0) * len(f) * (e[1] - e[0])
    m = expected > 50
    assert np.all(np.abs(h[m] - expected[m]) < 5 * np.sqrt(expected[m]))


def test_semicircle_selects_only_grain_contacts_inside():
    snap = synthetic_snapshot(0.05, 0.2, f_star=FS, f0=F0, n_in=500, n_out=400, rng=1)
    f = semicircle_forces(snap)
    assert len(f) == 500  # not the 400 outside, not the projectile or wall contacts
    assert f.max() < 10 * FS
    assert len(semicircle_forces(snap, grains_only=False)) == 520
    assert len(semicircle_forces(snap, radius_D=0.5)) < 500


def test_exponential_tail_scale_by_maximum_likelihood():
    pulls, thresholds = [], []
    for seed in range(10):
        fit = fit_exponential_tail(sample_forces(4000, FS, F0, rng=seed))
        pulls.append((fit["F0_N"] - F0) / fit.err("F0_N"))
        thresholds.append(fit["F_min_N"])
        assert fit.window[0] == fit["F_min_N"]
    assert np.abs(pulls).max() < 4
    # The KS threshold lands near the onset of the exponential (it tends to fall
    # a little below F*, where the bulk already looks exponential).
    assert np.mean(thresholds) == pytest.approx(FS, rel=0.25)


def test_tail_of_pure_exponential():
    f = 2e-3 + np.random.default_rng(0).exponential(4e-3, 5000)
    fit = fit_exponential_tail(f)
    assert fit["F0_N"] == pytest.approx(4e-3, rel=0.08)
    assert not fit_exponential_tail(f[:20])


def test_inflection_estimator():
    est, errs = [], []
    for seed in range(16):
        fit = inflection_force(sample_forces(4000, FS, F0, rng=seed), n_boot=30, seed=seed)
        est.append(fit["F_star_N"])
        errs.append(fit.err("F_star_N"))
    assert np.mean(est) == pytest.approx(FS, rel=0.08)
    # The bootstrap error matches the scatter between samples.
    assert np.mean(errs) == pytest.approx(np.std(est, ddof=1), rel=0.5)
    no = inflection_force(np.random.default_rng(1).exponential(1e-3, 2000), n_boot=5)
    # A pure exponential has no interior F*: at most a few bandwidths from the origin.
    assert not no or no["F_star_N"] < 4 * no.stats["bandwidth_N"]


def test_fstar_slope_in_paper_units():
    v0 = np.array([0.6, 1.12, 1.8, 2.38, 3.0])
    fs = 4.7e-3 * v0 + np.random.default_rng(0).normal(0, 2e-4, len(v0))
    fit = fit_fstar_slope(v0, fs, np.full(len(v0), 2e-4))
    assert fit["slope_mN_s_per_cm"] == pytest.approx(0.047, abs=3 * fit.err("slope_mN_s_per_cm"))
    assert fit["slope_N_s_per_m"] * 10 == pytest.approx(fit["slope_mN_s_per_cm"])
    assert not fit_fstar_slope([1.0, 1.0], [1e-3, 1e-3])


def test_two_sample_test():
    a = sample_forces(1500, FS, F0, rng=1)
    same = compare_distributions(a, sample_forces(1500, FS, F0, rng=2))
    assert same.stats["same"] and same.stats["ks_p"] > 0.05
    other = compare_distributions(a, sample_forces(1500, FS, 1.5 * F0, rng=3))
    assert not other.stats["same"] and other.stats["ks_p"] < 1e-3
    with pytest.raises(InputError, match="negative"):
        compare_distributions(a, -a)


def test_distribution_averaged_over_runs(sim_runs):
    runs = [read_run(p) for p in sim_runs[1:2]]
    dist = force_distribution(runs, times_s=(0.05, 0.12))
    tab = dist.table
    assert set(tab.columns) == {"t_s", "F_N", "P_per_N", "P_err_per_N", "count"}
    for _t, sub in tab.groupby("t_s"):
        width = sub["F_N"].iloc[1] - sub["F_N"].iloc[0]
        assert (sub["P_per_N"] * width).sum() == pytest.approx(1.0)
        assert sub["count"].sum() == 1000
    # Averaging runs with the same law reproduces it: compare with the density.
    sub = tab[tab.t_s == 0.05]
    expect = force_density(sub["F_N"], 4.7e-3 * 1.12, 0.6 * 4.7e-3 * 1.12)
    big = sub["count"] > 40
    assert np.allclose(sub["P_per_N"][big], expect[big], rtol=0.35)
