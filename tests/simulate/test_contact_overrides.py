"""The four contact parameters set per run: recorded, applied to the drop, not to the bed."""

import json

import numpy as np
import pytest

from granimpact import cli
from granimpact import constants as C
from granimpact.errors import InputError
from simulate import run_drop

KW = dict(preset="tiny", duration_s=0.02, snapshot_times_s=(0.0,), contact_windows_s=(),
          progress=False)


@pytest.fixture(scope="module")
def paper():
    return run_drop(1.0, **KW)


def test_the_paper_values_given_explicitly_change_nothing(paper):
    same = run_drop(1.0, k_N_per_m=C.K_N_PER_M, gamma_n_per_s=C.GAMMA_N_PER_S,
                    gamma_s_per_s=C.GAMMA_S_PER_S, mu=C.MU, **KW)
    assert np.array_equal(same.trajectory.data["y_m"], paper.trajectory.data["y_m"])
    assert same.meta["contact_overrides"] == {"k_N_per_m": C.K_N_PER_M,
                                              "gamma_n_per_s": C.GAMMA_N_PER_S,
                                              "gamma_s_per_s": C.GAMMA_S_PER_S, "mu": C.MU}
    assert paper.meta["contact_overrides"] == {}


def test_more_friction_stops_the_projectile_sooner_on_the_same_bed(paper):
    sticky = run_drop(1.0, mu=0.9, gamma_s_per_s=3e4, **KW)
    model = sticky.meta["config"]["model"]
    assert (model["mu"], model["gamma_s_per_s"], model["k_N_per_m"]) == (0.9, 3e4, C.K_N_PER_M)
    # the bed is the preset's: the same grains at impact (20 us of creep under
    # the two laws apart, well under a micrometre)
    s0, p0 = sticky.snapshots[0].load(), paper.snapshots[0].load()
    assert sticky.meta["bed"]["key"] == paper.meta["bed"]["key"]
    assert np.max(np.abs(s0["x_m"] - p0["x_m"])) < 1e-6
    # a stronger tangential drag slows the projectile more: a shallower depth at 20 ms
    assert sticky.trajectory.data["y_m"].iloc[-1] < paper.trajectory.data["y_m"].iloc[-1]


@pytest.mark.parametrize("kw, words", [
    ({"mu": -0.1}, "`mu` must be >= 0"),
    ({"k_N_per_m": "soft"}, "`k_N_per_m` must be a number"),
    ({"gamma_n_per_s": 1e7}, "unstable"),
])
def test_bad_values_are_refused_naming_them(kw, words):
    with pytest.raises(InputError, match=words):
        run_drop(1.0, **{**KW, **kw})


def test_the_flags_reach_the_run_and_its_json(tmp_path, capsys):
    out = tmp_path / "run"
    rc = cli.main(["simulate", "--v0", "1", "--out", str(out), "--preset", "tiny",
                   "--duration", "0.01", "--snapshots", "0", "--contact-windows", "none",
                   "--mu", "0.5", "--gamma-s", "1.2e4", "--k", "4e3", "--gamma-n", "9e3",
                   "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    meta = json.loads((out / "trajectory.json").read_text())
    assert meta["contact_overrides"] == {"k_N_per_m": 4e3, "gamma_n_per_s": 9e3,
                                         "gamma_s_per_s": 1.2e4, "mu": 0.5}
    assert meta["config"]["model"]["mu"] == 0.5
