"""Synthetic inputs with known answers, for tests and demonstrations.

- :func:`synthetic_trajectory`: a drop with a known constant deceleration
  ``alpha v0 g`` in penetration, a short impact transient, a stop, optional
  drag fluctuations with a known spectral exponent and tracking noise.
- :func:`sample_forces`: normal forces whose density is concave up to a
  known F* and exactly exponential (known scale) beyond it.
- :func:`write_synthetic_run`: a simulation run folder following
  ``docs/formats.md``, with snapshots whose semicircle holds forces drawn
  from :func:`sample_forces` and, outside it, forces of another law.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from compare.spectra import power_law_noise
from granimpact import constants as C
from granimpact.formats import Trajectory, atomic_path, write_trajectory


def synthetic_trajectory(v0_m_s: float, *, alpha_s_per_m: float = C.ALPHA_S_PER_CM[0] * 100,
                         rate_hz: float = 1e5, t_start_s: float = -0.005,
                         t_end_s: float = 0.25, impact_fraction: float = 0.035,
                         impact_tau_s: float = 0.002, fluct_beta: float | None = None,
                         fluct_rms_m_s2: float = 0.0, fluct_corner_hz: float = 15.0,
                         noise_y_m: float = 0.0,
                         source: str = "simulation", mass_kg: float = C.PROJECTILE_MASS_KG,
                         decel_slope_m_s3: float = 0.0, contact_lead_s: float = 0.0,
                         seed: int = 0, name: str = "synthetic") -> Trajectory:
    """A trajectory with known deceleration.

    Downward acceleration for ``t >= 0`` (until v reaches 0, then rest)::

        a(t) = -alpha v0 g - (impact_fraction v0 / tau) exp(-t/tau)
               - decel_slope (t - 0.085) + fluctuation(t)

    so the impact removes ``impact_fraction v0`` and penetration decelerates
    at ``alpha v0 g``; before impact, free fall at g. Columns ``t_s, y_m,
    v_m_s, a_m_s2`` and (simulation) ``F_N = m (g - a)``. With
    ``noise_y_m`` (tracking) y gets white noise and v, a become central
    differences of the noisy y, as a tracker would give.

    ``t = 0`` is where the drag starts. With ``contact_lead_s = 0`` the
    projectile's bottom is at the mean surface then (``y = 0``, tracking's
    convention); with ``contact_lead_s > 0`` it first touches a grain that
    stands above the mean surface and reaches ``y = 0`` that long after,
    as the simulator's first-contact clock has it on a rough bed.
    """
    rng = np.random.default_rng(seed)
    dt = 1 / rate_hz
    t = np.arange(int(round((t_end_s - t_start_s) * rate_hz)) + 1) * dt + t_start_s
    a = np.full_like(t, C.G_M_S2)
    post = t >= 0
    tp = t[post]
    a_post = (-alpha_s_per_m * v0_m_s * C.G_M_S2
              - impact_fraction * v0_m_s / impact_tau_s * np.exp(-tp / impact_tau_s)
              - decel_slope_m_s3 * (tp - 0.085))
    if fluct_beta is not None and fluct_rms_m_s2 > 0:
        a_post = a_post + power_law_noise(len(tp), rate_hz, fluct_beta, rms=fluct_rms_m_s2,
                                          seed=rng.integers(2**31), corner_hz=fluct_corner_hz)
    a[post] = a_post
    # Integrate exactly for piecewise-constant a on the grid (v at nodes, trapezoid for y).
    v = np.empty_like(t)
    i0 = int(np.argmax(post))
    v[: i0 + 1] = v0_m_s + C.G_M_S2 * t[: i0 + 1]
    v[i0:] = v0_m_s + np.concatenate([[0.0], np.cumsum(0.5 * (a[i0 + 1:] + a[i0:-1]) * dt)])
    stopped = np.nonzero(post & (v <= 0))[0]
    if len(stopped):
        k = stopped[0]
        v[k:] = 0.0
        a[k:] = 0.0
    y = np.empty_like(t)
    y[: i0 + 1] = v0_m_s * t[: i0 + 1] + 0.5 * C.G_M_S2 * t[: i0 + 1] ** 2
    y[i0:] = y[i0] + np.concatenate([[0.0], np.cumsum(0.5 * (v[i0 + 1:] + v[i0:-1]) * dt)])
    if contact_lead_s:
        y = y - float(np.interp(contact_lead_s, t, y))
    data = {"t_s": t, "y_m": y, "v_m_s": v, "a_m_s2": a}
    if source == "simulation":
        data["F_N"] = mass_kg * (C.G_M_S2 - a)
    if noise_y_m > 0:
        yn = y + rng.normal(0, noise_y_m, len(y))
        data["y_m"] = yn
        data["v_m_s"] = np.gradient(yn, dt)
        data["a_m_s2"] = np.gradient(data["v_m_s"], dt)
    if source == "tracking":
        data["frame"] = np.arange(len(t))
    meta = {"source": source, "v0_m_s": float(v0_m_s), "synthetic": {
        "alpha_s_per_m": alpha_s_per_m, "decel_m_s2": alpha_s_per_m * v0_m_s * C.G_M_S2,
        "impact_fraction": impact_fraction, "fluct_beta": fluct_beta,
        "fluct_rms_m_s2": fluct_rms_m_s2, "fluct_corner_hz": fluct_corner_hz,
        "noise_y_m": noise_y_m, "seed": seed, "contact_lead_s": contact_lead_s,
        "t_stop_s": float(t[stopped[0]]) if len(stopped) else None}}
    if source == "simulation":
        meta["projectile_mass_kg"] = mass_kg
        meta["t_impact"] = "t = 0 at the projectile's first contact with a grain"
    return Trajectory(data=pd.DataFrame(data), meta=meta, name=name)


def force_density(f, f_star: float, f0: float) -> np.ndarray:
    """The density :func:`sample_forces` draws from (normalized), 1/N."""
    f = np.asarray(f, float)
    s = f_star / f0
    x = f / f_star
    q = np.where(f < f_star, (2 + s) * x - (1 + s) * x**2, np.exp(-(f - f_star) / f0))
    norm = f_star * ((2 + s) / 2 - (1 + s) / 3) + f0
    return np.where(f >= 0, q / norm, 0.0)


def sample_forces(n: int, f_star: float, f0: float, *, rng=None) -> np.ndarray:
    """Forces with density concave on [0, F*] and ``exp(-(F - F*)/F0)`` beyond.

    Below F*, ``P ~ (2 + s) x - (1 + s) x^2`` with ``x = F/F*``, ``s = F*/F0``:
    zero at F = 0, continuous with continuous slope at F*, concave; so F* is
    exactly the inflection where the exponential tail begins.
    """
    rng = np.random.default_rng(rng)
    s = f_star / f0
    bulk_mass = f_star * ((2 + s) / 2 - (1 + s) / 3)
    p_tail = f0 / (bulk_mass + f0)
    n_tail = rng.binomial(n, p_tail)
    tail = f_star + rng.exponential(f0, n_tail)
    qmax = (2 + s) ** 2 / (4 * (1 + s))
    bulk = []
    need = n - n_tail
    while need > 0:
        x = rng.uniform(0, 1, 2 * need + 16)
        keep = x[rng.uniform(0, qmax, len(x)) < (2 + s) * x - (1 + s) * x**2][:need]
        bulk.append(keep * f_star)
        need -= len(keep)
    out = np.concatenate([tail, *bulk]) if bulk else tail
    rng.shuffle(out)
    return out


def synthetic_snapshot(t_s: float, proj_y_m: float, *, f_star: float, f0: float,
                       n_in: int = 600, n_out: int = 600, n_grains: int = 400, rng=None,
                       width_m: float = 0.4, surface_y_m: float = 0.3) -> dict:
    """Snapshot arrays (``docs/formats.md`` keys) with known forces in the semicircle.

    ``n_in`` grain-grain contacts lie in the semicircle of radius 1.5 D
    below the projectile with forces from :func:`sample_forces`; ``n_out``
    lie outside it (above its centre or farther away) with uniform forces up
    to ``3 F*``; a few contacts with the projectile and the walls, inside the
    semicircle, carry ``10 F*`` and must not be selected.
    """
    rng = np.random.default_rng(rng)
    r_p = C.PROJECTILE_DIAMETER_M / 2
    cx, cy = width_m / 2, proj_y_m - r_p
    big_r = C.SEMICIRCLE_RADIUS_D * 2 * r_p
    rho = big_r * np.sqrt(rng.uniform(0, 1, n_in)) * 0.999
    th = rng.uniform(np.pi, 2 * np.pi, n_in)
    xin, yin = cx + rho * np.cos(th), cy + rho * np.sin(th)
    rho = rng.uniform(1.02 * big_r, 3 * big_r, n_out)
    th = rng.uniform(0, 2 * np.pi, n_out)
    xo, yo = cx + rho * np.cos(th), cy + rho * np.sin(th)
    n_sp = 20
    xs, ys = cx + rng.uniform(-big_r, big_r, n_sp) * 0.5, cy - rng.uniform(0, big_r, n_sp) * 0.5
    fin = sample_forces(n_in, f_star, f0, rng=rng)
    fo = rng.uniform(0, 3 * f_star, n_out)
    fsp = np.full(n_sp, 10 * f_star)
    ci = rng.integers(0, n_grains, n_in + n_out + n_sp)
    cj = np.concatenate([(ci[: n_in + n_out] + 1 + rng.integers(0, n_grains - 1, n_in + n_out))
                         % n_grains,
                         np.where(np.arange(n_sp) % 2 == 0, n_grains, -3)])
    fn = np.concatenate([fin, fo, fsp])
    fsum = np.zeros(n_grains)
    np.add.at(fsum, ci, fn)
    gi = cj[(cj >= 0) & (cj < n_grains)]
    np.add.at(fsum, gi, fn[(cj >= 0) & (cj < n_grains)])
    gx = rng.uniform(0, width_m, n_grains)
    gy = rng.uniform(0, surface_y_m, n_grains)
    small = C.N_SMALL / (C.N_SMALL + C.N_LARGE)  # the paper's mixture
    r = np.where(rng.uniform(size=n_grains) < small, C.D_SMALL_M / 2, C.D_LARGE_M / 2)
    return {
        "t_s": np.float64(t_s), "x_m": gx, "y_m": gy, "r_m": r,
        "vx_m_s": np.zeros(n_grains), "vy_m_s": np.zeros(n_grains), "fsum_N": fsum,
        "contact_i": ci.astype(np.int64), "contact_j": cj.astype(np.int64),
        "contact_fn_N": fn, "contact_ft_N": 0.2 * fn,
        "contact_x_m": np.concatenate([xin, xo, xs]),
        "contact_y_m": np.concatenate([yin, yo, ys]),
        "proj_x_m": np.float64(cx), "proj_y_m": np.float64(proj_y_m),
        "proj_vx_m_s": np.float64(0.0), "proj_vy_m_s": np.float64(-1.0),
        "proj_r_m": np.float64(r_p), "surface_y_m": np.float64(surface_y_m),
    }


def write_synthetic_run(out, v0_m_s: float, *, snapshot_times_s=C.SNAPSHOT_TIMES_S,
                        f_star_slope_N_s_per_m: float = C.FSTAR_SLOPE_MN_S_PER_CM[0] / 10,
                        f0_fraction: float = 0.6, n_in: int = 600, contacts: bool = True,
                        seed: int = 0, **traj_kw) -> Path:
    """Write a simulation run folder (``docs/formats.md``) with known answers.

    The trajectory is :func:`synthetic_trajectory`; the semicircle forces at
    every snapshot have F* = ``f_star_slope v0`` and tail scale
    ``f0_fraction F*``; ``projectile_contacts.csv`` holds sine-shaped force
    pulses of a few grains over the paper's Fig. 4 window (0.100-0.108 s).

    Returns
    -------
    Path
        The run folder.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    traj_kw.setdefault("t_end_s", 0.22)
    traj = synthetic_trajectory(v0_m_s, seed=seed, source="simulation", name=out.name,
                                **traj_kw)
    surface = 0.3
    f_star = f_star_slope_N_s_per_m * v0_m_s
    snaps = []
    (out / "snapshots").mkdir(exist_ok=True)
    d = traj.data
    for k, ts in enumerate(snapshot_times_s):
        y = float(np.interp(ts, d["t_s"], d["y_m"]))
        snap = synthetic_snapshot(ts, surface - y + C.PROJECTILE_DIAMETER_M / 2, f_star=f_star,
                                  f0=f0_fraction * f_star, n_in=n_in, rng=rng,
                                  surface_y_m=surface)
        name = f"snapshots/snap_{k:04d}.npz"
        with atomic_path(out / name) as tmp:
            np.savez(tmp, **snap)
        snaps.append({"t_s": float(ts), "file": name})
    contacts_name = None
    if contacts:
        tt = d["t_s"].to_numpy()
        w0, w1 = C.FORCE_WINDOW_S
        m = (tt >= w0) & (tt <= w1)
        rows = []
        for g in range(6):
            t0 = w0 + g * 0.0015 - 0.001
            dur = 0.003
            for t in tt[m]:
                ph = (t - t0) / dur
                if 0 < ph < 1:
                    fy = 0.1 * (1 + g % 3) * np.sin(np.pi * ph)
                    rows.append((t, 100 + g, 0.1 * fy, fy, fy, 0.2 * fy, 0.2, 0.1))
        pd.DataFrame(rows, columns=["t_s", "grain", "fx_N", "fy_N", "fn_N", "ft_N", "x_m",
                                    "y_m"]).to_csv(out / "projectile_contacts.csv", index=False)
        contacts_name = "projectile_contacts.csv"
    meta = {**traj.meta, "config": {"model": {}, "bed": {}, "projectile": {}, "run": {}},
            "seed": seed, "wall_s": 0.0, "steps": 0, "threads": 1, "surface_y_m": surface,
            "bed_height_m": surface, "area_fraction": C.AREA_FRACTION,
            "projectile_radius_m": C.PROJECTILE_DIAMETER_M / 2,
            "projectile_mass_kg": C.PROJECTILE_MASS_KG, "container_width_m": 0.4,
            "snapshots": snaps, "projectile_contacts": contacts_name,
            "contact_windows_s": [list(C.FORCE_WINDOW_S)] if contacts else [],
            "synthetic_forces": {"f_star_N": f_star, "f0_N": f0_fraction * f_star}}
    write_trajectory(out / "trajectory.csv", traj.data, meta)
    return out


def write_synthetic_trajectory(path, v0_m_s: float, **kw) -> Path:
    """Write :func:`synthetic_trajectory` as ``PATH.csv`` + ``PATH.json``; return the CSV path."""
    path = Path(path)
    traj = synthetic_trajectory(v0_m_s, name=path.stem, **kw)
    csv, _ = write_trajectory(path, traj.data, traj.meta)
    return csv



DECEL_ERROR_CASES = {
    "tracking: 1000 fps, white y noise 1e-5 m": dict(
        rate_hz=1000, noise_y_m=1e-5, source="tracking"),
    "simulation: 10 kHz, drag f^-2 above 15 Hz, rms 1 m/s^2": dict(
        rate_hz=1e4, fluct_beta=2.0, fluct_rms_m_s2=1.0, fluct_corner_hz=15.0),
    "both: 2000 fps, 1e-5 m noise and that drag": dict(
        rate_hz=2000, noise_y_m=1e-5, fluct_beta=2.0, fluct_rms_m_s2=1.0,
        fluct_corner_hz=15.0, source="tracking"),
}
"""The three noise cases for the error of the mean deceleration
(``tests/compare/test_decel_error.py``, ``benchmarks/accuracy_compare.py``)."""

def decel_error_study(n: int, v0_m_s: float = C.BETA_V0_M_S, *,
                      window_s=(C.IMPACT_END_S, C.COLLAPSE_S), seed: int = 0,
                      estimators=None, **traj_kw) -> dict:
    """Fit ``n`` realizations of :func:`synthetic_trajectory`: scatter against quoted error.

    Parameters
    ----------
    n : int
        Realizations (seeds ``seed`` to ``seed + n - 1``).
    v0_m_s : float
    window_s : (float, float), keyword-only
        The penetration window of every fit, s.
    estimators : dict of str -> callable, optional, keyword-only
        Other errors to compute: ``f(t_s, y_m) -> float`` on the window's samples.
    **traj_kw
        Passed to :func:`synthetic_trajectory` (rate, noise, drag fluctuations).

    Returns
    -------
    dict
        ``truth_m_s2`` (the deceleration alpha v0 g), arrays ``decel_m_s2``,
        ``err_m_s2`` (:attr:`~compare.fits.PenetrationFit.decel_err_m_s2`),
        ``ols_err_m_s2`` and one per extra estimator, ``rms_scatter_m_s2``
        (rms of decel - truth).
    """
    from compare.fits import fit_penetration

    extra = dict(estimators or {})
    out = {k: np.empty(n) for k in ("decel_m_s2", "err_m_s2", "ols_err_m_s2", *extra)}
    for i in range(n):
        tr = synthetic_trajectory(v0_m_s, seed=seed + i, **traj_kw)
        pen = fit_penetration(tr, window_s=window_s)
        out["decel_m_s2"][i] = pen.decel_m_s2
        out["err_m_s2"][i] = pen.decel_err_m_s2
        out["ols_err_m_s2"][i] = pen.parabola.err("decel_m_s2")
        if extra:
            d = tr.data
            m = d["t_s"].between(*window_s).to_numpy()
            t, y = d["t_s"].to_numpy()[m], d["y_m"].to_numpy()[m]
            for k, f in extra.items():
                out[k][i] = f(t, y)
    truth = tr.meta["synthetic"]["decel_m_s2"]
    out["truth_m_s2"] = truth
    out["rms_scatter_m_s2"] = float(np.sqrt(np.mean((out["decel_m_s2"] - truth) ** 2)))
    return out
