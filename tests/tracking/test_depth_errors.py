"""The tracking's errors (the y_err_m and v_err_m_s columns, v0's) against errors measured on truth.

``savgol_velocity_errors`` is a linear propagation; it is held to a Monte Carlo of the
filter itself, across an impact and a gap. The tracker's errors are held to rendered
drops whose true path is known (noise 3 and 6 grey levels, seed 3): before impact
the measured centre error along y was 1.04-1.05 times the estimate; after impact its
scatter 1.30-1.43 times (beside a steady bias of about -0.07 px, which the columns do
not claim to hold: the area check's business), and the measured velocity errors
1.45-1.60 times v_err_m_s (the centre's errors are correlated over a few frames,
which a white-noise propagation does not see). The bounds below are those
factors with margin: an estimate off by a factor of two either way fails them.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from granimpact.kinematics import savgol_derivatives, savgol_velocity_errors
from tracking import TrackOptions, render_drop, track_frames


def test_velocity_errors_match_a_monte_carlo_of_the_filter():
    t = np.arange(-40, 70) * 1e-3
    y = np.zeros_like(t)
    y[60:63] = np.nan  # a gap: runs on either side are filtered apart
    sigma = np.where(t < 0, 2e-4, 5e-4)
    est = savgol_velocity_errors(t, y, sigma, window=11, split_at=0.0)
    rng = np.random.default_rng(7)
    draws = np.array([savgol_derivatives(t, y + rng.normal(0.0, sigma), window=11,
                                         split_at=0.0)[0] for _ in range(4000)])
    sd = draws.std(axis=0)
    ok = np.isfinite(est)
    assert np.array_equal(ok, np.isfinite(sd))
    # 4000 draws: a standard deviation known to about 1.1%; 5% is 4.5 of those
    assert np.max(np.abs(sd[ok] / est[ok] - 1)) < 0.05
    # the ends of a run (off-centre coefficients) are noisier than its middle
    assert est[0] > 2 * est[20]


@pytest.fixture(scope="module", params=[3.0, 6.0])
def noisy(request):
    frames, truth = render_drop(noise=request.param, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = track_frames(frames, TrackOptions(fps=1000))
    assert result.ok, result.reason
    return truth, result


def test_error_columns_hold_the_measured_errors(noisy):
    truth, result = noisy
    d = result.trajectory.data
    parts = result.meta["depth_errors"]
    t = d["t_s"].to_numpy()
    found = d["found"].to_numpy()
    dy = d["y_px"].to_numpy() - truth["y_px"].to_numpy()
    before, after = found & (t < 0), found & (t > 0.005)
    ratio = dy[before].std() / parts["centre_free_fall_px"]
    assert 0.67 < ratio < 1.5, ratio
    ratio = dy[after].std() / parts["centre_after_impact_px"]
    assert 0.9 < ratio < 2.0, ratio
    # y's error holds the surface row's, common to every frame
    mpp = result.meta["m_per_px"]
    y_err = d["y_err_m"].to_numpy()
    assert np.all(y_err[found] >= parts["surface_px"] * mpp * (1 - 1e-12))
    assert np.all(np.isnan(y_err[~found]))
    # velocity: the true one from the truth's exact parabolas (central differences), in
    # the true scale (the column's error holds the scale's)
    v_true = np.gradient(truth["y_px"].to_numpy()) * truth.attrs["m_per_px"] * truth.attrs["fps"]
    z = (d["v_m_s"].to_numpy() - v_true) / d["v_err_m_s"].to_numpy()
    inner = (t > -0.04) & (t < -0.005) | (t > 0.01) & (t < 0.15)
    rms = float(np.sqrt(np.nanmean(z[inner & found] ** 2)))
    assert 0.9 < rms < 3.0, rms


def test_sidecar_says_what_the_errors_hold(noisy):
    _, result = noisy
    parts = result.meta["depth_errors"]
    assert {"centre_free_fall_px", "centre_after_impact_px", "surface_px",
            "scale_rel", "definition"} <= set(parts)
    assert "y_err_m" in result.meta["columns"] and "v_err_m_s" in result.meta["columns"]


def test_a_slow_drop_says_how_uncertain_its_v0_is():
    """At 0.6 m/s and 10 px/cm a row's error of half a pixel moves v0 by about 1%: the
    drop is written with v0's error in a warning, and its v0 lies within it."""
    frames, truth = render_drop(v0_m_s=0.6, px_per_cm=10.0, n_frames=120, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = track_frames(frames, TrackOptions(fps=1000))
    assert r.ok, r.reason
    check = r.meta["checks"]["v0"]
    assert not check["passed"] and check["surface_share_rel"] > 0.5 * check["value_rel"]
    assert [w for w in r.warnings if "v0 = " in w and "surface row" in w], r.warnings
    v0, err = r.meta["v0_m_s"], r.meta["v0_err_m_s"]
    assert abs(v0 - truth.attrs["v0_m_s"]) < 3 * err
    # a fast drop at the same scale is not warned
    frames, _ = render_drop(v0_m_s=2.4, px_per_cm=10.0, n_frames=120, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = track_frames(frames, TrackOptions(fps=1000))
    assert fast.meta["checks"]["v0"]["passed"], fast.meta["checks"]["v0"]


def test_a_rough_bed_seen_over_few_grains_says_how_uncertain_its_surface_is():
    """A disordered bed at 30 px/cm in a frame 420 px wide: its surface (roughness about
    5.6 px, one independent top per 10 columns) is seen over some 40 grain widths, so the
    mean row stands for the bed's height only to about 0.9 px: the `surface` check fails
    and a warning gives the row's, the impact's and v0's uncertainty, which hold the
    truth. A lattice bed at 10 px/cm over 600 px passes it."""
    kw = dict(height_px=520, surface_y_px=330, n_frames=110, fps=2000, v0_m_s=1.5,
              t_first_s=-0.045, ejecta=0)
    frames, truth = render_drop(width_px=420, px_per_cm=30.0, packing="disordered",
                                x_px=210.3, seed=3, **kw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = track_frames(frames, fps=2000)
    assert r.ok, r.reason
    check = r.meta["checks"]["surface"]
    assert not check["passed"] and check["value_px"] > 0.5
    said = [str(w.message) for w in caught if "surface row is uncertain" in str(w.message)]
    assert said and "frame(s)" in said[0] and "v0" in said[0]
    err = r.meta["depth_errors"]["surface_px"]
    assert abs(r.meta["surface_y_px"] - truth.attrs["surface_y_px"]) < 2 * err
    assert abs(r.meta["impact_frame"] - truth.attrs["impact_frame"]) < 2 * r.meta[
        "impact_frame_err"]
    assert abs(r.meta["v0_m_s"] - 1.5) < 2 * r.meta["v0_err_m_s"]

    frames, _ = render_drop(width_px=600, px_per_cm=10.0, packing="lattice", x_px=300.4,
                            seed=3, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = track_frames(frames, fps=2000)
    assert r.ok and r.meta["checks"]["surface"]["passed"], r.meta["checks"]["surface"]
