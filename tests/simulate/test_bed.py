"""Bed preparation: loose placement, settling to rest, area fraction, cache."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from simulate import Bed, BedConfig, ContactModel, SettleConfig, Simulation, get_preset, prepare_bed
from simulate.bed import BedWarning, measure, place_loose
from simulate.bench import SAMPLE_BED


def test_loose_placement_has_no_overlap():
    cfg = get_preset("small").bed
    x, y, r, m = place_loose(cfg, seed=3)
    assert x.size == cfg.n_grains and np.sum(r > 0.3e-2) == cfg.n_large
    from simulate._reference import neighbor_pairs

    assert len(neighbor_pairs(x, y, r, 0.0)) == 0
    assert np.all(x - r > 0) and np.all(x + r < cfg.width_m) and np.all(y - r > 0)


def test_tiny_bed_settles_to_rest_and_is_cached(tmp_path):
    pre = get_preset("tiny")
    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, cache_path=tmp_path,
                      progress=False)
    info = bed.info
    assert info["rms_speed_m_s"] < pre.settle.v_rest_m_s  # the stated rest criterion
    again = measure(bed.x_m, bed.y_m, bed.r_m, pre.bed)
    assert again["area_fraction"] == pytest.approx(info["area_fraction"])
    assert 0.75 < info["area_fraction"] < 0.9  # a dense random packing, not a gas or a crystal
    assert info["area_fraction_in_tolerance"] == (abs(info["area_fraction"] - 0.81) <= 0.02)
    assert len(list(tmp_path.glob("bed-*.npz"))) == 1
    again = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, cache_path=tmp_path,
                        progress=False)
    assert np.array_equal(again.x_m, bed.x_m) and again.info == bed.info
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BedWarning)
        other = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle,
                            cache_path=tmp_path, seed=1, progress=False)
    assert not np.array_equal(other.x_m, bed.x_m)
    assert len(list(tmp_path.glob("bed-*.npz"))) == 2


def test_shipped_paper_bed_is_at_rest():
    assert SAMPLE_BED.exists(), "sample_data/paper_bed.npz ships with the repository"
    bed = Bed.load(SAMPLE_BED)
    cfg = BedConfig()
    assert bed.n == 15000 and bed.config == cfg
    assert np.sum(bed.r_m > 0.3e-2) == 2400
    again = measure(bed.x_m, bed.y_m, bed.r_m, cfg)  # recomputed, not read from the file
    assert again["area_fraction"] == pytest.approx(bed.info["area_fraction"])
    assert again["surface_y_m"] == pytest.approx(bed.info["surface_y_m"])
    # the shipped bed is the preset's: prepare_bed finds it instead of settling again
    pre = get_preset("paper")
    assert prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle).info == bed.info
    # at rest: started from the stored positions with zero velocity, under the law it
    # settled with, the bed stays put
    def after_2ms(model):
        sim = Simulation(bed.x_m, bed.y_m, bed.r_m, bed.m_kg, width_m=cfg.width_m, dt_s=5e-6,
                         model=model)
        sim.advance(400)
        rms = np.sqrt(np.mean(sim.vx**2 + sim.vy**2))
        return rms, np.max(np.hypot(sim.x - bed.x_m, sim.y - bed.y_m))

    rms, moved = after_2ms(bed.model)
    assert rms < pre.settle.v_rest_m_s and moved < 1e-4
    # Under the paper's viscous law nothing holds the tangential loads: the bed starts to
    # creep at once (1.3 cm/s RMS, at most 0.14 mm in 2 ms; it compacts by 0.014 over a
    # 0.25 s run, docs/simulation.md), two orders of magnitude below the impact speeds.
    rms_paper, moved_paper = after_2ms(pre.model)
    assert rms_paper > 2 * rms  # the creep is real, and measured, not hidden
    assert rms_paper < 0.03 and moved_paper < 5e-4


def test_bed_roundtrip_is_pickle_free(tmp_path):
    pre = get_preset("tiny")
    x, y, r, m = place_loose(pre.bed, seed=0)
    bed = Bed(x_m=x, y_m=y, r_m=r, m_kg=m, config=pre.bed, info={"surface_y_m": 0.05})
    path = bed.save(tmp_path / "b.npz")
    with np.load(path, allow_pickle=False) as z:
        assert set(z.files) == {"x_m", "y_m", "r_m", "m_kg", "meta"}
    back = Bed.load(Path(path))
    assert np.array_equal(back.y_m, y) and back.config == pre.bed


def test_paper_bed_has_the_experiments_area_fraction():
    bed = Bed.load(SAMPLE_BED)
    phi = measure(bed.x_m, bed.y_m, bed.r_m, bed.config)["area_fraction"]
    assert abs(phi - 0.81) <= 0.02
    assert bed.info["area_fraction_in_tolerance"]
    # settled with the paper's constants, static friction at the paper's mu
    assert bed.model == ContactModel(tangential="spring")


def test_static_friction_holds_a_looser_bed_than_the_viscous_law():
    # The same 2000-grain placement settled three ways. The paper's viscous tangential
    # law has no static friction: the bed creeps towards the densest frictionless
    # packing. A tangential spring at the same mu holds a looser one, and a gentle
    # collapse (the fluidizing air) looser still, within the experiment's 0.81 +- 0.02.
    pre = get_preset("small")
    phi = {}
    for name, cfg in {"viscous": SettleConfig(tangential="viscous", drag_per_s=0.0),
                      "spring": SettleConfig(drag_per_s=0.0),
                      "spring+air": SettleConfig()}.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BedWarning)
            bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=cfg, cache=False,
                              progress=False)
        phi[name] = bed.info["area_fraction"]
    assert phi["viscous"] > 0.83  # outside the experiment's range
    assert phi["spring"] < phi["viscous"] - 0.003
    assert abs(phi["spring+air"] - 0.81) <= 0.02 and phi["spring+air"] < phi["spring"]
