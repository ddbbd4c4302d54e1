"""A string where a number belongs: every public function of compare says which, never TypeError.

For each function every parameter is classified: those taking numbers (a
numeric default, or named here) are given ``"abc"`` (``["abc"]`` for arrays,
``("abc", 0.15)`` for windows) and must raise :class:`InputError` naming the
parameter and the value, in one line; a new parameter must be classified here
before it can slip past.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from compare import analysis, fits, forces, regimes, spectra
from compare._synthetic import sample_forces, synthetic_trajectory
from granimpact.errors import InputError

ARRAYS = {"x", "v0_m_s", "decel_m_s2", "decel_err_m_s2", "depth_m", "forces", "forces_a",
          "forces_b", "f_star_N", "f_star_err_N", "times_s", "force_times_s"}
PAIRS = {"window_s", "band_hz", "penetration_s"}


def _bad(name):
    if name in ARRAYS:
        return ["abc"]
    if name in PAIRS:
        return ("abc", 0.15)
    return "abc"


@pytest.fixture(scope="module")
def traj():
    return synthetic_trajectory(2.38, rate_hz=2000, t_end_s=0.2)


def _cases(traj):
    spec = spectra.multitaper_psd(np.random.default_rng(0).normal(size=512), 1000.0)
    f = sample_forces(300, 0.1, 0.05, rng=0)
    v = [1.0, 2.0, 3.0]
    t = {"traj": traj}
    # function, valid arguments, numeric parameters without a numeric default, the rest
    return [
        (regimes.find_regimes, t, ("impact_end_s", "collapse_s"), ()),
        (fits.fit_penetration, t, ("window_s",), ("regimes",)),
        (fits.fit_alpha, {"v0_m_s": v, "decel_m_s2": v}, ("v0_m_s", "decel_m_s2",
                                                           "decel_err_m_s2"), ()),
        (fits.stopping_time, t, (), ()),
        (fits.fit_depth_vs_v0, {"v0_m_s": v, "depth_m": v}, ("v0_m_s", "depth_m"), ()),
        (fits.mean_force, t, ("window_s", "mass_kg"), ()),
        (fits.fit_force_laws, t, ("window_s",), ("regimes",)),
        (spectra.multitaper_psd, {"x": np.zeros(64), "rate_hz": 1000.0},
         ("x", "rate_hz", "n_tapers"), ("detrend",)),
        (spectra.fit_power_law, {"spec": spec}, ("band_hz",), ("spec", "floor")),
        (spectra.fit_power_law_binned, {"spec": spec}, ("band_hz",), ("spec",)),
        (spectra.acceleration_series, t, ("window_s", "rate_hz"), ("quantity",)),
        (spectra.drag_spectrum, t, ("window_s", "rate_hz", "band_hz"), ("quantity",)),
        (spectra.power_law_noise, {"n": 64, "rate_hz": 1000.0, "beta": 2.0},
         ("n", "rate_hz", "beta"), ("seed",)),
        (forces.semicircle_forces, {"snapshot": {}}, (), ("snapshot", "grains_only")),
        (forces.force_distribution, {"runs": []}, ("times_s",), ("runs",)),
        (forces.fit_exponential_tail, {"forces": f}, ("forces",), ()),
        (forces.inflection_force, {"forces": f}, ("forces", "bandwidth_N"), ()),
        (forces.fit_fstar_slope, {"v0_m_s": v, "f_star_N": v},
         ("v0_m_s", "f_star_N", "f_star_err_N"), ("through_origin",)),
        (forces.compare_distributions, {"forces_a": f, "forces_b": f},
         ("forces_a", "forces_b"), ("label_a", "label_b")),
        (analysis.analyse_run, {"run": None}, ("rate_hz", "band_hz"),
         ("run", "spectrum_quantity", "force_laws")),
        (analysis.analyse_forces, {"runs": []}, ("times_s", "penetration_s"), ("runs",)),
        (analysis.analyse, {"inputs": []}, ("rate_hz", "band_hz", "force_times_s",
                                            "projectile_mass_kg", "v0_m_s"),
         ("inputs", "spectrum_quantity", "force_laws", "units", "progress")),
    ]


def _numeric(fn, extra, other):
    out = []
    for p in inspect.signature(fn).parameters.values():
        if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
            continue
        d = p.default
        if p.name in extra or (isinstance(d, (int, float)) and not isinstance(d, bool)):
            out.append(p.name)
        else:
            assert p.name in other or p.name == "traj", \
                f"{fn.__name__}: classify parameter {p.name!r}"
    return out


def test_every_function_rejects_a_string_for_a_number(traj):
    tried = 0
    for fn, valid, extra, other in _cases(traj):
        for name in _numeric(fn, extra, other):
            with pytest.raises(InputError) as exc:
                fn(**{**valid, name: _bad(name)})
            msg = str(exc.value)
            assert "abc" in msg and f"`{name}`" in msg, f"{fn.__name__}({name}): {msg}"
            assert len(msg.splitlines()) == 1
            tried += 1
    assert tried >= 50


def test_compare_runs_checks_its_options_before_reading(tmp_path):
    with pytest.raises(InputError, match="`rate_hz`"):
        analysis.compare_runs([tmp_path / "missing.csv"], out=tmp_path / "cmp", rate_hz="abc")
    assert not (tmp_path / "cmp").exists()
