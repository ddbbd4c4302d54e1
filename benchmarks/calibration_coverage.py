"""How often the calibration's intervals hold the truth, along a valley of traded parameters.

The calibration's statistics end to end, on a model whose answer is known and whose runs
cost nothing: y(t) and v(t) move with u w (a curved valley: high u with low w and the
reverse give the same drop, as mu and gamma_s do on the paper's bed) and weakly with
u - w, u and w the unit coordinates of mu and gamma_s (log-scaled). Each draw:

- a truth at random (u, w in 0.3-0.8);
- the experiment: the truth, one realisation of the bed's randomness (v's deviation
  correlated over about 20 samples, y's its integral) and the tracking's white errors;
- ``--trials`` trials at random points, each the model on two common seeds (the same
  two realisations for every trial), the randomness measured on four seeds at the first;
- the loss, the rise and the uncertainty of :mod:`granimpact.calibration`, with
  ``--edges`` rounds of edge trials (the calibration's :data:`EDGE_ROUNDS`).

Usage::

    python benchmarks/calibration_coverage.py [--draws 200] [--edges 3] [--trials 40]

Prints, per parameter, how often the one- and two-sigma intervals hold the truth
(honest intervals: at least 0.68 and 0.95), their median width, and the CPU.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from granimpact import calibration as K

PARAMS = ("mu", "gamma_s_per_s")
BOUNDS = {"mu": (0.1, 1.0), "gamma_s_per_s": (1e3, 5e4)}
N = 150
T = np.linspace(0, 0.15, N)
E_Y, E_V = 5e-4, 2.5e-3
"""The tracking's errors: the bundled sample's (0.5 mm, 2.5 mm/s)."""


def ar1(rng, n_curves, n, phi):
    """Unit-variance AR(1) curves: integrated autocorrelation time (1 + phi) / (1 - phi)."""
    e = rng.normal(size=(n_curves, n)) * math.sqrt(1 - phi * phi)
    x = np.empty((n_curves, n))
    x[:, 0] = rng.normal(size=n_curves)
    for i in range(1, n):
        x[:, i] = phi * x[:, i - 1] + e[:, i]
    return x


def realisations(rng, curves, n, dt):
    """The bed's randomness as a trajectory has it: v's deviation correlated over about
    20 samples, y's its integral (so y's deviation persists over the window)."""
    v = 3e-2 * ar1(rng, curves, n, 0.95)
    return np.cumsum(v, 1) * dt, v


def model(u, w):
    """y and v of the valley model at unit coordinates (u, w)."""
    s1y, s1v = 0.02 * (T / 0.15) ** 2, 0.4 * (T / 0.15)
    s2y, s2v = 0.004 * np.sin(np.pi * T / 0.15), 0.08 * np.cos(np.pi * T / 0.15)
    return u * w * s1y + (u - w) * s2y, 2 - 10 * T + u * w * s1v + (u - w) * s2v


def draw(rng, *, trials: int = 40, edges: int = K.EDGE_ROUNDS) -> dict:
    """One calibration of the valley model; its truth and intervals, unit coordinates."""
    dt = T[1] - T[0]
    truth = rng.uniform(0.3, 0.8, 2)
    sy, sv = realisations(rng, K.REALIZATION_SEEDS, N, dt)
    ey, ev = realisations(rng, 1, N, dt)
    y0, v0 = model(*truth)
    exp = {"t": T, "y": y0 + ey[0] + E_Y * rng.normal(size=N),
           "v": v0 + ev[0] + E_V * rng.normal(size=N),
           "sy_track": np.full(N, E_Y), "sv_track": np.full(N, E_V), "errors": True}
    real = K.realization(exp, [(y0 + sy, v0 + sv)], 2)
    weighed = K.weigh(exp, real)

    def trial(u, w, kind, number):
        y, v = model(u, w)
        ys, vs = y + sy[:2], v + sv[:2]
        per = [K._chi2(weighed, a, b) for a, b in zip(ys, vs)]
        return {"kind": kind, "number": number,
                "loss": K._chi2(weighed, ys.mean(0), vs.mean(0)),
                "loss_noise": float(np.std(per, ddof=1) / math.sqrt(2)),
                "params": {k: K._from_unit(k, x, BOUNDS) for k, x in zip(PARAMS, (u, w))}}

    done = [trial(u, w, "search", i) for i, (u, w) in enumerate(rng.uniform(0, 1, (trials, 2)))]
    rise = K._noise_near_best(done, 2) + real["delta"]  # the edge rounds place by this one
    for _ in range(edges):
        for e in K.edge_points(done, PARAMS, BOUNDS, rise):
            done.append(trial(*(K._to_unit(k, e[k], BOUNDS) for k in PARAMS), "edge",
                              len(done)))
    rise = K._noise_near_best(done, 2) + real["delta"]
    res = K.uncertainty(done, PARAMS, BOUNDS, rise)
    out = {"truth": dict(zip(PARAMS, truth)), "method": res["method"]}
    for name in ("interval", "interval_2sigma"):
        out[name] = {k: tuple(K._to_unit(k, v, BOUNDS) for v in res[name][k]) for k in PARAMS}
    for k in PARAMS:
        x = out["truth"][k]
        out[f"inside_{k}"] = out["interval"][k][0] - 1e-9 <= x <= out["interval"][k][1] + 1e-9
        lo2, hi2 = out["interval_2sigma"][k]
        out[f"inside2_{k}"] = lo2 - 1e-9 <= x <= hi2 + 1e-9
    return out


def coverage(draws: int, *, seed: int = 11, trials: int = 40, edges: int = K.EDGE_ROUNDS,
             progress: bool = False) -> dict:
    """Per parameter: the share of draws whose one- and two-sigma intervals hold the
    truth, and the intervals' median width (unit coordinates)."""
    from tqdm.auto import tqdm

    rng = np.random.default_rng(seed)
    rows = [draw(rng, trials=trials, edges=edges)
            for _ in tqdm(range(draws), desc="draws", disable=not progress)]
    return {k: {"one": float(np.mean([r[f"inside_{k}"] for r in rows])),
                "two": float(np.mean([r[f"inside2_{k}"] for r in rows])),
                "width": float(np.median([np.diff(r["interval"][k])[0] for r in rows]))}
            for k in PARAMS} | {"methods": sorted({r["method"] for r in rows})}


def main(argv=None) -> None:
    from bench_tracking import _cpu

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200)
    ap.add_argument("--edges", type=int, default=K.EDGE_ROUNDS)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = coverage(a.draws, seed=a.seed, trials=a.trials, edges=a.edges, progress=True)
    print(f"CPU: {_cpu()}; {a.draws} draws, {a.trials} trials, {a.edges} edge rounds, "
          f"{time.perf_counter() - t0:.0f} s; methods {res['methods']}")
    print("| parameter | inside 1 sigma | inside 2 sigma | median 1-sigma width (unit) |")
    print("|---|---|---|---|")
    for k in PARAMS:
        r = res[k]
        print(f"| {k} | {r['one']:.2f} | {r['two']:.2f} | {r['width']:.2f} |")


if __name__ == "__main__":
    main()
