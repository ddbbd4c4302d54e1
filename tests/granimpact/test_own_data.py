"""A lab's own table of depths goes in: t and y alone, in any units, with or without v0.

The drops are analytic (a free fall, then the paper's constant deceleration
a = -alpha v0 g until rest), so v0, the impact time and the deceleration are
known exactly; the units, the rate, the clock's origin and the noise are drawn
at random.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import tracking
from granimpact import kinematics
from granimpact.cli import main
from granimpact.constants import G_M_S2
from granimpact.errors import InputError
from granimpact.kinematics import LENGTH_UNITS, TIME_UNITS, read_measurement

ALPHA_S_PER_M = 0.46  # 0.0046 s/cm


def drop(v0, rate_hz, *, before_s=0.03, after_s=0.2, noise_m=0.0, seed=0):
    """Times (s, 0 at impact) and depths (m) of an analytic drop, and its deceleration."""
    t = np.arange(-round(before_s * rate_hz), round(after_s * rate_hz)) / rate_hz
    decel = ALPHA_S_PER_M * v0 * G_M_S2
    tau = np.clip(t, 0, v0 / decel)
    y = np.where(t < 0, v0 * t + G_M_S2 * t**2 / 2, v0 * tau - decel * tau**2 / 2)
    y = y + np.random.default_rng(seed).normal(0, noise_m, t.size) if noise_m else y
    return t, y, decel


def write(path, t, y, *, length="m", time="s", named=False, sidecar=None):
    cols = ((f"t_{time}", f"y_{length}") if named else ("t", "y"))
    pd.DataFrame({cols[0]: t / TIME_UNITS[time], cols[1]: y / LENGTH_UNITS[length]}).to_csv(
        path, index=False)
    if sidecar is not None:
        path.with_suffix(".json").write_text(json.dumps(sidecar))
    return path


def test_the_table_goes_through_the_trackers_own_kinematics():
    assert tracking.fit_free_fall is kinematics.fit_free_fall
    assert tracking.savgol_derivatives is kinematics.savgol_derivatives


@pytest.mark.parametrize("length,time,named", [("cm", "ms", False), ("mm", "s", False),
                                               ("m", "s", True), ("cm", "ms", True),
                                               ("um", "us", False)])
def test_exact_drop_in_any_units(tmp_path, length, time, named):
    t, y, decel = drop(2.38, 2000.0)
    offset = 0.0123  # the lab's clock starts elsewhere
    path = write(tmp_path / "drop.csv", t + offset, y, length=length, time=time, named=named)
    traj = read_measurement(path, units=None if named else f"{length},{time}")
    m = traj.meta["measurement"]
    assert traj.v0_m_s == pytest.approx(2.38, rel=1e-6)
    assert m["t_shift_s"] == pytest.approx(offset, abs=1e-7)
    assert m["g_fit_m_s2"] == pytest.approx(G_M_S2, rel=1e-6)
    assert m["v0_from"] == "free-fall fit" and m["derived"] == ["v_m_s", "a_m_s2"]
    d = traj.data
    pen = (d["t_s"] > 0.02) & (d["t_s"] < 0.9 * 2.38 / decel)
    assert np.allclose(d["a_m_s2"][pen], -decel, rtol=1e-6)
    assert np.allclose(d["v_m_s"][pen], 2.38 - decel * d["t_s"][pen], rtol=1e-6)
    assert np.allclose(d["y_m"], y)


def test_random_drops_recover_v0_within_their_error(tmp_path):
    """Units, rates (250 Hz to 10 kHz), speeds, clocks and noise drawn at random."""
    rng = np.random.default_rng(20261215)
    misses = []
    n = 100
    for i in range(n):
        v0 = rng.uniform(0.5, 4.0)
        rate = float(np.exp(rng.uniform(np.log(250), np.log(10_000))))
        noise = rng.choice([0.0, 1e-5, 5e-5, 2e-4])
        length = str(rng.choice(list(LENGTH_UNITS)))
        time = str(rng.choice(list(TIME_UNITS)))
        before = rng.uniform(0.02, 0.1)
        t, y, _ = drop(v0, rate, before_s=before, noise_m=noise, seed=i)
        path = write(tmp_path / f"d{i}.csv", t + rng.uniform(-1, 1), y, length=length,
                     time=time, named=bool(rng.integers(2)))
        units = None if f"t_{time}" in open(path).readline() else f"{length},{time}"
        traj = read_measurement(path, units=units)
        err = traj.meta["v0_err_m_s"]
        # exact data: 1e-6; noisy: within 4 standard errors
        if not abs(traj.v0_m_s - v0) <= 4 * err + 1e-6 * v0:
            misses.append((i, v0, rate, noise, traj.v0_m_s, err))
    assert not misses, misses


def test_uneven_times_need_v_and_a(tmp_path):
    t, y, _ = drop(2.0, 1000.0)
    t = t + np.where(np.arange(t.size) % 2, 1e-4, 0)
    path = write(tmp_path / "jitter.csv", t, y, named=True)
    with pytest.raises(InputError, match="not evenly spaced"):
        read_measurement(path)
    frame = pd.read_csv(path).assign(v_m_s=np.gradient(y, t), a_m_s2=0.0)
    frame.to_csv(path, index=False)
    traj = read_measurement(path)
    assert "derived" not in traj.meta["measurement"]
    assert np.array_equal(traj.data["v_m_s"], frame["v_m_s"])


@pytest.mark.parametrize("case,fix", [
    ("wrong units", "--units cm,ms would give 9.81"),
    ("heights", "give heights negated"),
    ("bare", "carries no unit; pass --units"),
    ("no free fall", '{"source": "tracking", "v0_m_s": IMPACT_SPEED_M_S}'),
    ("bad unit", "give one length unit"),
    ("three speeds", "gives 3 speeds for 1 table"),
])
def test_bad_tables_get_one_line_and_nothing_written(tmp_path, capsys, case, fix):
    t, y, _ = drop(2.38, 1000.0)
    args = []
    if case == "wrong units":  # cm and ms, said to be mm and ms
        path = write(tmp_path / "d.csv", t, y, length="cm", time="ms")
        args = ["--units", "mm,ms"]
    elif case == "heights":
        path = write(tmp_path / "d.csv", t, -y, named=True)
    elif case == "bare":
        path = write(tmp_path / "d.csv", t, y)
    elif case == "no free fall":
        path = write(tmp_path / "d.csv", t[t >= 0], y[t >= 0], named=True)
    elif case == "bad unit":
        path = write(tmp_path / "d.csv", t, y)
        args = ["--units", "inch,s"]
    else:
        path = write(tmp_path / "d.csv", t, y, named=True)
        args = ["--v0", "1,2,3"]
    rc = main(["compare", str(path), *args, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and fix in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_given_v0_serves_a_record_that_starts_at_impact(tmp_path, capsys):
    t, y, decel = drop(1.12, 1000.0)
    path = write(tmp_path / "late.csv", t[t >= 0], y[t >= 0], length="mm", time="ms")
    assert main(["compare", str(path), "--units", "mm,ms", "--v0", "1.12", "--out",
                 str(tmp_path / "cmp"), "--no-figures"]) == 0
    summary = json.loads((tmp_path / "cmp" / "summary.json").read_text())
    fit = summary["alpha_s_per_cm_by_source"]["tracking"]
    # one run: alpha is its deceleration over v0 g
    assert fit["value"] == pytest.approx(ALPHA_S_PER_M / 100, rel=0.01) and fit["runs"] == 1
    said = summary["runs"][0]["measurement"]
    assert said["v0_from"] == "given" and said["units"] == "mm,ms"
    assert "wrote" in capsys.readouterr().out


def test_own_table_and_schema_file_give_the_same_fits(tmp_path):
    """The table of t and y alone against the same drop written as a trajectory file."""
    import compare
    from granimpact.formats import write_trajectory

    t, y, decel = drop(2.38, 1000.0, noise_m=2e-5, seed=3)
    own = write(tmp_path / "own.csv", t, y, length="cm", time="ms")
    traj = read_measurement(own, units="cm,ms")
    write_trajectory(tmp_path / "schema.csv", traj.data, traj.meta)
    a = compare.analyse([own], units="cm,ms", progress=False)
    b = compare.analyse([tmp_path / "schema.csv"], progress=False)
    fa, fb = a.alpha_by_source["tracking"], b.alpha_by_source["tracking"]
    assert fa["alpha_s_per_cm"] == pytest.approx(fb["alpha_s_per_cm"], rel=1e-9)
    assert fa["alpha_s_per_cm"] == pytest.approx(ALPHA_S_PER_M / 100, rel=0.02)
