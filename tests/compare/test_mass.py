"""The projectile's mass for tracked footage: a camera measures none, the user gives it.

With the mass, a tracked run's mean force over the paper's window is m (g - a) from its
own a(t): for a constant deceleration alpha v0 g that is m g (1 + alpha v0). A run that
states its mass keeps it; a mass that is no projectile's is refused with the fix.
"""

import json

import pytest

from compare.analysis import analyse
from granimpact.cli import main
from granimpact.errors import InputError

G = 9.81
M = 0.0322


def test_given_mass_gives_the_tracked_runs_force(exp_trajs, sim_runs):
    without = analyse(exp_trajs[:1], force_laws=False, progress=False).runs[0]
    assert not without.mean_force and "mass" in without.mean_force.reason
    comp = analyse([exp_trajs[0], sim_runs[0]], force_laws=False, projectile_mass_kg=M,
                   progress=False)
    exp, sim = comp.runs
    assert exp.run.meta["projectile_mass_source"] == "given"
    v0 = exp.run.v0_m_s
    truth = M * G * (1 + 0.64 * v0)  # m (g + alpha v0 g), alpha = 0.64 s/m
    f = exp.mean_force
    # the synthetic drag fluctuates (rms 1 m/s^2 in the simulation runs only); tracking
    # noise averages over the 8 ms window
    assert f["F_N"] == pytest.approx(truth, abs=3 * f.err("F_N") + 0.01 * truth)
    # the simulation states its own mass and keeps it
    assert sim.run.meta["projectile_mass_source"] == "the run's own"
    assert comp.settings["projectile_mass_kg"] == M


@pytest.mark.parametrize("bad", [0.0, -1.0, 1e6, "heavy"])
def test_a_mass_that_is_no_projectiles_is_refused(exp_trajs, bad):
    with pytest.raises(InputError, match="projectile_mass_kg"):
        analyse(exp_trajs[:1], force_laws=False, projectile_mass_kg=bad, progress=False)


def test_command_line_mass_in_grams(exp_trajs, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(exp_trajs[0]), "--out", str(out), "--no-figures",
                 "--no-force-laws", "--projectile-mass-g", "32.2", "--no-progress"]) == 0
    run = json.loads((out / "summary.json").read_text())["runs"][0]
    assert run["mean_force_N"] == pytest.approx(M * G * (1 + 0.64 * run["v0_m_s"]),
                                                abs=3 * run["mean_force_err_N"])
    assert 0 < run["mean_force_err_N"] < 0.2  # 0.1 N: 0.02 mm noise, differentiated twice
    capsys.readouterr()
    assert main(["compare", str(exp_trajs[0]), "--out", str(tmp_path / "x"),
                 "--projectile-mass-g", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "32.2" in err
    assert not (tmp_path / "x" / "summary.json").exists()
