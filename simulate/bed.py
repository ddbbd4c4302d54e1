"""Bed preparation: loose placement, settling under gravity to rest, caching.

The experiment prepared each bed by fluidizing it and slowly removing the
air; the simulation places the grains loosely without overlap and lets them
settle under gravity until they are at rest, with the run's contact law but
(by default) the Cundall-Strack tangential spring, whose static friction
holds the loose packing as the real cylinders' does
(:class:`simulate.SettleConfig`). Prepared beds are cached by their
parameters and seed, so the second run with the same bed starts at once.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from granimpact import validation as V
from granimpact.errors import InputError
from granimpact.formats import atomic_path, check_out_file
from simulate.config import BedConfig, ContactModel, SettleConfig
from simulate.simulation import Simulation


class BedWarning(UserWarning):
    """A prepared bed misses a target of its configuration."""


#: Bumped whenever the preparation changes, so cached beds are not reused.
PREPARATION_VERSION = 3

_ARRAYS = ("x_m", "y_m", "r_m", "m_kg")

#: Prepared beds shipped with the repository, used like cache entries.
SHIPPED_BEDS = (Path(__file__).resolve().parent.parent / "sample_data" / "paper_bed.npz",)


@dataclass(frozen=True, eq=False)
class Bed:
    """A prepared bed at rest.

    Attributes
    ----------
    x_m, y_m, r_m, m_kg : ndarray, shape (n,)
        Grain centres (x from the left wall, y up from the floor), radii and
        masses.
    config : BedConfig
    model : ContactModel
        The contact law it was settled with (the run's, with
        ``SettleConfig.tangential``).
    seed : int
    info : dict
        ``surface_y_m``, ``surface_rough_m``, ``area_fraction``,
        ``height_m``, ``settle_time_s``, ``rms_speed_m_s``, ``max_speed_m_s`` and the settling
        parameters.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    r_m: np.ndarray
    m_kg: np.ndarray
    config: BedConfig
    model: ContactModel = field(default_factory=ContactModel)
    seed: int = 0
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.x_m.size

    @property
    def surface_y_m(self) -> float:
        return float(self.info["surface_y_m"])

    def save(self, path) -> Path:
        """Write the bed as NPZ (no pickle), atomically."""
        path = Path(path)
        meta = {"config": asdict(self.config), "model": asdict(self.model), "seed": self.seed,
                "info": self.info, "preparation_version": PREPARATION_VERSION}
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, x_m=self.x_m, y_m=self.y_m, r_m=self.r_m,
                                    m_kg=self.m_kg, meta=np.array(json.dumps(meta)))
        return path

    @classmethod
    def load(cls, path) -> Bed:
        """Read a bed written by :meth:`save`, and check it (:func:`check_bed`)."""
        path = Path(path)
        if not path.exists():
            raise InputError(
                f"bed file {path} does not exist; prepare one with simulate.prepare_bed.")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: np.array(z[k], dtype=np.float64) for k in _ARRAYS}
                meta = json.loads(str(z["meta"]))
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(f"bed file {path} is not a bed NPZ ({exc}); "
                             "write beds with simulate.Bed.save.") from None
        bed = cls(**arrays, config=BedConfig(**meta["config"]),
                  model=ContactModel(**meta["model"]), seed=int(meta["seed"]), info=meta["info"])
        check_bed(bed, where=str(path))
        return bed


def check_bed(bed: Bed, *, where: str = "bed", max_overlap: float = 0.02) -> None:
    """Reject a bed with grains outside the box or overlapping.

    Parameters
    ----------
    max_overlap : float
        Largest allowed overlap of two grains, as a fraction of the smaller
        diameter. A bed at rest under its own weight overlaps by well under
        1% (k = 3.2e3 kg/s^2 against the weight of 74 layers).
    """
    max_overlap = V.positive("max_overlap", max_overlap,
                             "Give a fraction of the smaller diameter, like 0.02.",
                             allow_zero=True)
    if not isinstance(bed, Bed):
        raise InputError(f"`bed` must be a simulate.Bed, got {type(bed).__name__}; read a bed "
                         "file with simulate.Bed.load.")
    x, y, r = bed.x_m, bed.y_m, bed.r_m
    n = x.size
    if not (y.size == n and r.size == n and bed.m_kg.size == n):
        raise InputError(f"{where}: x, y, r and m must have the same length.")
    w = bed.config.width_m
    tol = max_overlap * 2 * r
    out = (x - r < -tol) | (x + r > w + tol) | (y - r < -tol)
    if np.any(out):
        i = int(np.flatnonzero(out)[0])
        raise InputError(
            f"{where}: grain {i} at x = {x[i]:.4g} m, y = {y[i]:.4g} m (r = {r[i]:.3g} m) "
            f"lies outside the box 0 <= x <= {w:.4g} m, y >= 0; fix or re-prepare the bed."
        )
    sim = Simulation(x, y, r, bed.m_kg, width_m=w, g_m_s2=0.0, walls=False, skin_m=1e-9,
                     model=bed.model)
    pairs = sim.neighbor_list()
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        d = np.hypot(x[j] - x[i], y[j] - y[i])
        ov = (r[i] + r[j] - d) / (2 * np.minimum(r[i], r[j]))
        worst = int(np.argmax(ov))
        if ov[worst] > max_overlap:
            a, b = int(i[worst]), int(j[worst])
            raise InputError(
                f"{where}: grains {a} and {b} overlap by {ov[worst] * 100:.1f}% of the smaller "
                f"diameter (more than {max_overlap * 100:g}%); separate them or re-prepare the bed."
            )


def place_loose(config: BedConfig, *, seed: int = 0, gap: float = 0.05):
    """Place the grains loosely without overlap on a jittered triangular lattice.

    Returns
    -------
    x, y, r, m : ndarray
        Centres, radii and masses; which sites hold large grains is random.
    """
    rng = np.random.default_rng(seed)
    n = config.n_grains
    dl = config.d_large_m if config.n_large else config.d_small_m
    pitch = (1.0 + gap) * dl
    margin = 0.45 * (pitch - 2 * min(config.d_small_m, dl) / 2) / 2  # the largest jitter
    per_row = int((config.width_m - pitch / 2 - dl - 2 * margin) // pitch) + 1
    if per_row < 2:
        raise InputError(f"`width_m` = {config.width_m:g} m is too narrow for the grains.")
    rows = -(-n // per_row)
    k = np.arange(rows * per_row)[:n]
    row, col = k // per_row, k % per_row
    x = dl / 2 + col * pitch + (row % 2) * pitch / 2
    x += (config.width_m - (x.max() + dl / 2)) / 2  # centre the lattice
    y = dl / 2 + margin + row * pitch * math.sqrt(3) / 2
    large = np.zeros(n, bool)
    large[rng.permutation(n)[: config.n_large]] = True
    r = np.where(large, config.d_large_m, config.d_small_m) / 2
    m = np.where(large, config.m_large_kg, config.m_small_kg)
    slack = 0.45 * (pitch - 2 * r) / 2
    x += rng.uniform(-1, 1, n) * slack
    y += rng.uniform(-1, 1, n) * slack
    return x, y, r, m


def surface_profile(x, y, r, width_m, *, bin_m):
    """Height of the bed's top in bins across the central 80% of the width.

    Returns (centres, tops): per bin, the highest grain top (y + r) among the
    grains whose centre falls in it, as a camera sees the bed's edge.
    """
    edges = np.arange(0.1 * width_m, 0.9 * width_m + 1e-12, bin_m)
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    tops = np.full(len(edges) - 1, -np.inf)
    np.maximum.at(tops, idx[ok], (y + r)[ok])
    centres = 0.5 * (edges[1:] + edges[:-1])
    keep = np.isfinite(tops)
    return centres[keep], tops[keep]


def measure(x, y, r, config: BedConfig) -> dict:
    """Surface height, roughness, bulk area fraction and height of a bed.

    Notes
    -----
    The surface is the mean of the per-bin tops (bins one large diameter
    wide). The bulk area fraction counts the grains whose centre lies in a
    window two large diameters away from walls and floor and three below the
    surface (an unbiased estimator in a homogeneous packing). The height is
    the grain area over width times that fraction, as the paper's 65 d1
    quotes it (the paper's count, width and fraction give about 74 d1).
    """
    dl = max(config.d_large_m, config.d_small_m)
    _, tops = surface_profile(x, y, r, config.width_m, bin_m=dl)
    surface = float(np.mean(tops))
    x0, x1 = 2 * dl, config.width_m - 2 * dl
    y0, y1 = 2 * dl, surface - 3 * dl
    phi = float("nan")
    if y1 > y0:
        inside = (x > x0) & (x < x1) & (y > y0) & (y < y1)
        phi = float(np.sum(np.pi * r[inside] ** 2) / ((x1 - x0) * (y1 - y0)))
    area = float(np.sum(np.pi * r**2))
    return {
        "surface_y_m": surface,
        "surface_rough_m": float(np.std(tops)),
        "area_fraction": phi,
        "global_area_fraction": area / (config.width_m * surface),
        "height_m": area / (config.width_m * phi) if phi == phi else surface,
    }


def settle(x, y, r, m, config: BedConfig, model: ContactModel, settle_cfg: SettleConfig, *,
           progress: bool = True):
    """Let grains settle under gravity until at rest; return the state and a log.

    The air drag ``settle_cfg.drag_per_s`` acts until the RMS grain speed
    first falls below ``settle_cfg.v_rest_m_s``; the bed is at rest when,
    from then on and without drag, the RMS speed stays below it for
    ``settle_cfg.hold_s`` of simulated time (see :class:`SettleConfig`).
    Raises :class:`InputError` if that does not happen within
    ``settle_cfg.max_s``.
    """
    sim = Simulation(x, y, r, m, width_m=config.width_m, model=model, g_m_s2=config.g_m_s2,
                     dt_s=settle_cfg.dt_s, drag_per_s=settle_cfg.drag_per_s)
    drag_off_s = 0.0 if settle_cfg.drag_per_s == 0 else None
    chunk = max(1, int(round(1e-3 / settle_cfg.dt_s)))  # check once per ms
    need = max(1, int(math.ceil(settle_cfg.hold_s / (chunk * settle_cfg.dt_s))))
    calm = 0
    bar = _bar(settle_cfg.max_s, "settling bed", progress)
    t_wall = time.perf_counter()
    vrms = float("inf")
    try:
        while sim.t_s < settle_cfg.max_s:
            sim.advance(chunk)
            vrms = float(np.sqrt(np.mean(sim.vx**2 + sim.vy**2)))
            if bar is not None:
                bar.update(chunk * settle_cfg.dt_s)
                bar.set_postfix_str(f"rms speed {vrms * 1e3:.2f} mm/s"
                                    + ("" if drag_off_s is not None else ", air on"))
            if drag_off_s is None:
                if vrms < settle_cfg.v_rest_m_s:  # collapsed: the air is off from now
                    sim.drag_per_s = 0.0
                    drag_off_s = sim.t_s
                continue
            calm = calm + 1 if vrms < settle_cfg.v_rest_m_s else 0
            if calm >= need:
                break
        else:
            raise InputError(
                f"the bed did not come to rest within {settle_cfg.max_s:g} s (RMS grain speed "
                f"{vrms:.3g} m/s > {settle_cfg.v_rest_m_s:g} m/s); raise SettleConfig.max_s."
            )
    finally:
        if bar is not None:
            bar.close()
    log = {"settle_time_s": sim.t_s, "drag_off_s": drag_off_s, "rms_speed_m_s": vrms,
           "max_speed_m_s": float(np.max(np.hypot(sim.vx, sim.vy))),
           "settle_wall_s": time.perf_counter() - t_wall, "settle": asdict(settle_cfg)}
    return sim.x.copy(), sim.y.copy(), log


def _bar(total_s, desc, progress):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total_s, desc=desc, unit="s", unit_scale=False,
                bar_format="{desc}: {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}] "
                           "{postfix}", file=sys.stderr, disable=None)


def cache_dir() -> Path:
    """Where prepared beds are cached: ``$GRANIMPACT_CACHE`` or ``~/.cache/granimpact``."""
    root = os.environ.get("GRANIMPACT_CACHE")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or (Path.home() / ".cache")
    return Path(base) / "granimpact"


def _code_hash() -> str:
    """Hash of the force law and kernels: they decide a settled bed's every bit."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in ("contact.py", "_kernels.py"):
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def bed_key(config: BedConfig, model: ContactModel, settle_cfg: SettleConfig, seed: int) -> str:
    """A hash of everything that determines a prepared bed.

    The parameters, the seed, and the source of the code that settles it:
    a change to the kernels changes the bed's last bits, so it is prepared
    again rather than taken from a stale cache.
    """
    blob = json.dumps({"bed": asdict(config), "model": asdict(model),
                       "settle": asdict(settle_cfg), "seed": int(seed),
                       "version": PREPARATION_VERSION, "code": _code_hash()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def prepare_bed(config: BedConfig | None = None, *, model: ContactModel | None = None,
                settle_cfg: SettleConfig | None = None, seed: int = 0, cache: bool = True,
                cache_path=None, progress: bool = True) -> Bed:
    """Prepare a bed at rest: place loosely, settle under gravity; cached.

    Parameters
    ----------
    config : BedConfig, optional
        The bed (default: the paper's).
    model : ContactModel, optional
        The runs' contact law (default: the paper's); the bed settles with
        it, its tangential law replaced by ``settle_cfg.tangential``.
    settle_cfg : SettleConfig, optional
        Settling step, rest criterion, limits and tangential law.
    seed : int
        Seed of the placement.
    cache : bool
        Reuse a bed prepared before with the same parameters and seed (from
        the cache, or the beds shipped in ``sample_data/``), and store a new
        one.
    cache_path : path, optional
        Cache folder (default :func:`cache_dir`).
    progress : bool
        Show a progress bar.

    Returns
    -------
    Bed

    Warns
    -----
    BedWarning
        If the settled bed's bulk area fraction misses
        ``config.target_area_fraction`` by more than ``config.tolerance``
        (``info["area_fraction_in_tolerance"]`` is then false).
    """
    config = config or BedConfig()
    model = model or ContactModel()
    settle_cfg = settle_cfg or SettleConfig()
    seed = V.whole("seed", seed, "Give the placement's seed, like 0.", minimum=0)
    folder = Path(cache_path) if cache_path is not None else cache_dir()
    # keyed by the law it is settled with: runs that differ only in their
    # tangential law share one bed
    settle_model = replace(model, tangential=settle_cfg.tangential)
    key = bed_key(config, settle_model, settle_cfg, seed)
    path = folder / f"bed-{key}.npz"
    if cache:
        for candidate in (path, *SHIPPED_BEDS):
            if not candidate.exists():
                continue
            try:
                bed = Bed.load(candidate)
            except InputError:
                continue  # a damaged cache entry is prepared again
            if bed.info.get("key") == key:
                return bed
    x, y, r, m = place_loose(config, seed=seed, gap=settle_cfg.lattice_gap)
    x, y, log = settle(x, y, r, m, config, settle_model, settle_cfg, progress=progress)
    info = {"key": key, **measure(x, y, r, config), **log}
    bed = Bed(x_m=x, y_m=y, r_m=r, m_kg=m, config=config, model=settle_model, seed=seed,
              info=info)
    phi = info["area_fraction"]
    info["area_fraction_in_tolerance"] = bool(
        abs(phi - config.target_area_fraction) <= config.tolerance)
    if not info["area_fraction_in_tolerance"]:
        warnings.warn(
            f"the settled bed's bulk area fraction is {phi:.3f}, outside the target "
            f"{config.target_area_fraction} +- {config.tolerance} (settled with the "
            f"{settle_model.tangential} tangential law at mu = {settle_model.mu:g}; see "
            "docs/simulation.md)", BedWarning, stacklevel=2)
    if cache:
        bed.save(path)
    return bed


def prepare_preset_bed(preset="paper", *, seed: int = 0, out=None, cache: bool = True,
                       progress: bool = True) -> Bed:
    """The ``granimpact bed`` command: a preset's bed, prepared or taken from the cache.

    Parameters
    ----------
    preset : str or Preset
        ``"paper"``, ``"small"``, ``"tiny"`` or a :class:`Preset`.
    seed : int
        Seed of the placement.
    out : path, optional
        Also write the bed to this NPZ (:meth:`Bed.save`).
    cache, progress
        As :func:`prepare_bed`.

    Returns
    -------
    Bed

    Examples
    --------
    >>> bed = prepare_preset_bed("tiny", progress=False)   # settled once, then cached
    >>> bed.n, bed.config.n_large, bed.info["area_fraction_in_tolerance"]
    (300, 48, True)
    """
    from simulate.config import Preset, get_preset

    seed = V.whole("seed", seed, "Give the placement's seed, like 0.", minimum=0)
    pre = get_preset(preset) if isinstance(preset, str) else preset
    if not isinstance(pre, Preset):
        raise InputError(f"`preset` must be a preset name or simulate.Preset, got {preset!r}.")
    if out is not None and Path(out).suffix != ".npz":
        raise InputError(f"--out {out} must name an .npz file, like bed.npz.")
    if out is not None:
        check_out_file(out)
    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, seed=seed, cache=cache,
                      progress=progress)
    if out is not None:
        bed.save(out)
    return bed
