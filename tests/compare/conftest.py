"""Synthetic inputs with known answers for the compare tests (docs/formats.md layouts)."""

from __future__ import annotations

import pytest

from compare._synthetic import write_synthetic_run, write_synthetic_trajectory

SIM_V0 = (0.6, 1.12, 1.8, 2.38, 3.0)
EXP_V0 = (1.12, 2.38)


@pytest.fixture(scope="session")
def sim_runs(tmp_path_factory):
    """Five simulation run folders, alpha = 0.0064 s/cm, F* = 0.047 mN s/cm x v0, tail
    scale 0.6 F*, drag fluctuations with beta = 2.1, snapshots at the paper's times."""
    root = tmp_path_factory.mktemp("sims")
    return [write_synthetic_run(root / f"sim{int(v * 100)}", v, seed=i, fluct_beta=2.1,
                                fluct_rms_m_s2=1.0, n_in=1000)
            for i, v in enumerate(SIM_V0)]


@pytest.fixture(scope="session")
def exp_trajs(tmp_path_factory):
    """Two tracked trajectories at 2000 fps with 0.02 mm tracking noise."""
    root = tmp_path_factory.mktemp("exps")
    return [write_synthetic_trajectory(root / f"drop{int(v * 100)}", v, rate_hz=2000,
                                       noise_y_m=2e-5, source="tracking", seed=10 + i)
            for i, v in enumerate(EXP_V0)]


@pytest.fixture(scope="session")
def comparison(sim_runs, exp_trajs, tmp_path_factory):
    """compare_runs over all of them, written to a folder (figures included)."""
    from compare.analysis import compare_runs

    out = tmp_path_factory.mktemp("cmp")
    return compare_runs([*sim_runs, *exp_trajs], out=out, progress=False), out
