"""The drag spectrum: multitaper power spectrum and its power-law exponent.

Pica Ciamarra et al. (PRL 92, 194301, 2004), Fig. 3 inset: the power
spectrum of the projectile's acceleration in the penetration window
(0.02-0.15 s, v0 = 238 cm/s) goes as ``f^-beta`` with ``beta = 2.1 +- 0.2``,
the spectrum of random jumps in the drag.

Pipeline (the same for experiment and simulation, so they can be compared):

1. :func:`acceleration_series`: the acceleration on a uniform grid in the
   window, either the trajectory's own column or (``quantity="a_from_y"``)
   the second central difference of y(t) resampled at a common rate;
2. :func:`multitaper_psd`: linear detrend, DPSS tapers
   (``scipy.signal.windows.dpss``), one-sided PSD;
3. :func:`fit_power_law`: Whittle maximum likelihood of ``A f^-beta + C``
   over a stated band, with a confidence interval;
4. :func:`fit_power_law_binned`: least squares on log-binned estimates, a
   cross-check.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal, stats

from compare import _checks as chk
from compare._result import FitResult
from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from granimpact.formats import as_table

QUANTITIES = ("a_from_y", "a", "F")
"""What a spectrum can be taken of (:func:`acceleration_series`)."""

DEFAULT_NW = 4.0
"""Time-bandwidth product of the tapers."""

MAX_BAND_HZ = 1000.0
"""Default upper band edge, Hz: below the grains' contact frequency
``sqrt(k/m1)/(2 pi) ~ 1.3 kHz`` of the paper's model, where another physics starts."""


@dataclass(frozen=True)
class Spectrum:
    """A multitaper spectrum.

    Attributes
    ----------
    f_hz : numpy.ndarray, shape (m,)
        Frequencies (DC excluded), Hz.
    psd : numpy.ndarray, shape (m,)
        One-sided power spectral density, (unit of x)^2 / Hz.
    n_tapers : int
        K, tapers averaged: each estimate is about ``S chi2_{2K} / (2K)``.
    nw : float
        Time-bandwidth product; the resolution half-width is ``W = nw / T``.
    duration_s : float
        T, the series' length.
    rate_hz : float
    """

    f_hz: np.ndarray
    psd: np.ndarray
    n_tapers: int
    nw: float
    duration_s: float
    rate_hz: float

    @property
    def bandwidth_hz(self) -> float:
        """W = NW / T, the half-width of the spectral window."""
        return self.nw / self.duration_s

    def default_band(self) -> tuple[float, float]:
        """``(2W, min(rate/4, 1000 Hz))``: above the detrending's reach, below the
        differentiator's roll-off and the contact frequency."""
        return (2 * self.bandwidth_hz, min(self.rate_hz / 4, MAX_BAND_HZ))


@functools.lru_cache(maxsize=16)
def _tapers(n: int, nw: float, k: int) -> np.ndarray:
    return signal.windows.dpss(n, nw, Kmax=k)


def multitaper_psd(x, rate_hz: float, *, nw: float = DEFAULT_NW, n_tapers: int | None = None,
                   detrend: str = "linear") -> Spectrum:
    """Multitaper power spectral density (Thomson 1982) with DPSS tapers.

    Parameters
    ----------
    x : array_like, shape (n,)
        Uniformly sampled series.
    rate_hz : float
        Sampling rate, Hz.
    nw : float, keyword-only
        Time-bandwidth product (default 4).
    n_tapers : int, optional, keyword-only
        K (default ``2 nw - 1``).
    detrend : {"linear", "constant", "none"}, keyword-only

    Returns
    -------
    Spectrum

    Notes
    -----
    ``S(f) = (2 / (K fs)) sum_k |sum_n w_k[n] x[n] e^{-2 pi i f n / fs}|^2``
    with unit-energy tapers ``w_k``; the factor 2 makes it one-sided, so
    ``sum S df`` is the variance. Frequencies from ``1/T`` to below Nyquist.
    """
    x = chk.floats("x", x, "Give the series as numbers.")
    if len(x) < 16:
        raise InputError(f"a spectrum needs a 1-D series of at least 16 samples, got shape "
                         f"{x.shape}.")
    if not np.all(np.isfinite(x)):
        raise InputError("the series for the spectrum has missing or non-finite values.")
    rate_hz = V.positive("rate_hz", rate_hz, "Give the sampling rate in Hz.")
    nw = V.number("nw", nw, f"{DEFAULT_NW:g} is the default.")
    if not 1 <= nw < len(x) / 4:
        raise InputError(f"`nw` must be between 1 and n/4 = {len(x) / 4:g}, got {nw!r}.")
    k = chk.maybe(V.whole, "n_tapers", n_tapers, "Leave it out for 2 nw - 1.", minimum=1)
    k = k if k is not None else max(1, int(2 * nw) - 1)
    V.one_of("detrend", detrend, ("linear", "constant", "none"))
    if detrend != "none":
        x = signal.detrend(x, type=detrend)
    n = len(x)
    tapers = _tapers(n, float(nw), k)
    spec = np.abs(np.fft.rfft(tapers * x[None, :], axis=1)) ** 2
    psd = 2 * spec.mean(axis=0) / rate_hz
    f = np.fft.rfftfreq(n, 1 / rate_hz)
    keep = (f > 0) & (f < rate_hz / 2)
    return Spectrum(f_hz=f[keep], psd=psd[keep], n_tapers=k, nw=float(nw),
                    duration_s=n / rate_hz, rate_hz=float(rate_hz))


def _band(spec: Spectrum, band_hz):
    """The fit band and its mask; an empty default band gives an empty mask.

    A band given by the user must be well formed (InputError otherwise); the
    default band of a window too short for its rate is empty, and the fits
    then report that instead of failing.
    """
    lo, hi = spec.default_band() if band_hz is None else chk.band_hz(band_hz)
    m = (spec.f_hz >= lo) & (spec.f_hz <= hi)
    return (lo, hi), m


def fit_power_law(spec: Spectrum, *, band_hz=None, level: float = 0.95,
                  floor: bool = True) -> FitResult:
    """Whittle maximum-likelihood fit of ``S(f) = A f^-beta + C`` over a band.

    Parameters
    ----------
    spec : Spectrum
        From :func:`multitaper_psd`.
    band_hz : (float, float), optional, keyword-only
        Frequencies used, Hz; default :meth:`Spectrum.default_band`.
    level : float, keyword-only
        Confidence level of the interval on beta.
    floor : bool, keyword-only
        Fit the white floor C (else C = 0).

    Returns
    -------
    FitResult
        params ``beta``, ``A``, ``C``; errors ``beta``; stats ``beta_lo``,
        ``beta_hi`` (the interval), ``level``, ``n_freq``, ``n_independent``.
        Window: the band, in Hz. False with the reason for fewer than 4
        independent estimates in the band.

    Notes
    -----
    Each multitaper estimate is ``S chi2_{2K}/(2K)``, so the negative
    log-likelihood (Whittle's, generalized to K tapers) is
    ``K sum_j [ln S(f_j) + S_hat_j / S(f_j)]``, minimized over ``ln A``,
    ``beta``, ``ln C``. Estimates closer than the bandwidth 2W are
    correlated: about one in ``2 NW`` Fourier frequencies is independent,
    so the Fisher information ``K sum_j d ln S d ln S^T`` is divided by
    ``2 NW`` before the Wald interval ``beta +- z sqrt(I^-1)`` is formed.
    """
    level = V.in_range("level", level, 0, 1, "0.95 is the default.", closed=False)
    (lo, hi), m = _band(spec, band_hz)
    f, s = spec.f_hz[m], spec.psd[m]
    k = spec.n_tapers
    step = 2 * spec.nw
    n_ind = len(f) / step
    name = "Whittle A f^-beta + C"
    if n_ind < 4 or len(f) < 6:
        return FitResult.failed(name, f"only {len(f)} frequencies ({n_ind:.1f} independent) "
                                f"in the band {lo:.3g}-{hi:.3g} Hz; lengthen the window or "
                                "widen the band", window=(lo, hi), window_unit="Hz", n=len(f))
    if np.any(s <= 0):
        return FitResult.failed(name, "the spectrum has zero power in the band",
                                window=(lo, hi), window_unit="Hz", n=len(f))
    lf = np.log(f) - np.log(f).mean()
    f_ref = float(np.exp(np.log(f).mean()))
    # Work with S / median(S) so the parameters are of order one.
    s_ref = float(np.median(s))
    sn = s / s_ref

    def nll(p, with_floor):
        la, beta = p[0], p[1]
        pw = np.exp(la - beta * lf)
        c = math.exp(p[2]) if with_floor else 0.0
        sm = pw + c
        r = 1 / sm - sn / sm**2
        val = k * float(np.sum(np.log(sm) + sn / sm))
        grad = [k * float(r @ pw), -k * float(r @ (lf * pw))]
        if with_floor:
            grad.append(k * float(np.sum(r)) * c)
        return val, np.array(grad)

    # Without a floor, A has a closed form for each beta (A = mean(S_hat f^beta)):
    # a one-dimensional profile likelihood.
    def profile(beta):
        g = np.exp(-beta * lf)
        la = math.log(float(np.mean(sn / g)))
        return nll([la, beta], False)[0], la

    r1 = optimize.minimize_scalar(lambda b: profile(b)[0], bounds=(-10.0, 20.0),
                                  method="bounded", options={"xatol": 1e-6})
    la1 = profile(r1.x)[1]
    fits = {False: optimize.OptimizeResult(x=np.array([la1, r1.x]), fun=r1.fun)}
    if floor:
        best = None
        for lc in (math.log(np.min(sn)) - 3, math.log(np.min(sn))):
            r = optimize.minimize(lambda p: nll(p, True)[0], [la1, r1.x, lc],
                                  method="Nelder-Mead",
                                  options={"xatol": 1e-6, "fatol": 1e-8, "maxiter": 3000})
            if best is None or r.fun < best.fun:
                best = r
        fits[True] = best
    # Keep the floor only when it improves the likelihood significantly (likelihood
    # ratio with the correlation correction): a free floor otherwise biases beta upward.
    lr = 2 * (fits[False].fun - fits[True].fun) / step if floor else 0.0
    use_floor = bool(floor and lr > stats.chi2.ppf(0.95, 1))
    best = fits[use_floor]
    la, beta = best.x[0], best.x[1]
    c = math.exp(best.x[2]) if use_floor else 0.0
    pw = np.exp(la - beta * lf)
    sm = pw + c
    cols = [pw / sm, -lf * pw / sm] + ([c / sm] if use_floor else [])
    D = np.column_stack(cols)
    info = k * (D.T @ D) / step
    try:
        se = math.sqrt(np.linalg.inv(info)[1, 1])
    except np.linalg.LinAlgError:
        se = math.nan
    z = stats.norm.ppf(0.5 + level / 2)
    ok = bool(np.isfinite(beta) and np.isfinite(se))
    if not ok:
        return FitResult.failed(name, "the likelihood has no finite maximum in the band",
                                window=(lo, hi), window_unit="Hz", n=len(f))
    note = ("" if beta > 0.5 else "the spectrum does not fall with f in the band: measurement "
            "noise (tracking noise rises as f^4 in an acceleration spectrum) dominates; lower "
            "the band's upper edge")
    return FitResult(
        name=name, ok=True, window=(lo, hi), window_unit="Hz", n=len(f),
        params={"beta": float(beta), "A": float(math.exp(la) * s_ref * f_ref**beta),
                "C": float(c * s_ref)},
        errors={"beta": se},
        stats={"beta_lo": beta - z * se, "beta_hi": beta + z * se, "level": level,
               "n_freq": len(f), "n_independent": n_ind, "n_tapers": k, "nw": spec.nw,
               "floor_fitted": use_floor, "floor_lr": lr, "note": note},
    )


def fit_power_law_binned(spec: Spectrum, *, band_hz=None, bins_per_decade: int = 8
                         ) -> FitResult:
    """Least-squares cross-check: a line through log-binned ``log S`` against ``log f``.

    The PSD is averaged in logarithmic frequency bins over the band; a line
    ``log10 S = log10 A - beta log10 f`` is fitted to the bin means.

    Returns
    -------
    FitResult
        params ``beta``, ``A``; errors ``beta`` (least squares); stats ``n_bins``.
    """
    bins_per_decade = V.whole("bins_per_decade", bins_per_decade, "8 is the default.",
                              minimum=1)
    (lo, hi), m = _band(spec, band_hz)
    f, s = spec.f_hz[m], spec.psd[m]
    name = "log-binned least squares"
    if len(f) < 3:
        return FitResult.failed(name, f"only {len(f)} frequencies in the band",
                                window=(lo, hi), window_unit="Hz", n=len(f))
    n_b = max(3, int(math.ceil(bins_per_decade * math.log10(hi / lo))))
    edges = np.logspace(math.log10(lo), math.log10(hi), n_b + 1)
    idx = np.clip(np.digitize(f, edges) - 1, 0, n_b - 1)
    xb, yb = [], []
    for b in range(n_b):
        sel = idx == b
        if sel.any():
            xb.append(np.log10(f[sel]).mean())
            yb.append(np.log10(s[sel].mean()))
    xb, yb = np.array(xb), np.array(yb)
    if len(xb) < 3:
        return FitResult.failed(name, f"only {len(xb)} occupied bins in the band",
                                window=(lo, hi), window_unit="Hz", n=len(f))
    res = stats.linregress(xb, yb)
    return FitResult(name=name, ok=True, window=(lo, hi), window_unit="Hz", n=len(f),
                     params={"beta": float(-res.slope), "A": float(10**res.intercept)},
                     errors={"beta": float(res.stderr)}, stats={"n_bins": len(xb)})


def native_rate_hz(traj) -> float:
    """The sampling rate of a trajectory after impact (median spacing), Hz."""
    data, _ = as_table(traj)
    t = data["t_s"].to_numpy(float)
    return float(1 / np.median(np.diff(t)))


def acceleration_series(traj, *, window_s=(C.IMPACT_END_S, C.COLLAPSE_S),
                        quantity: str = "a_from_y", rate_hz: float | None = None
                        ) -> tuple[np.ndarray, np.ndarray, float]:
    """The acceleration in a window, uniformly sampled, ready for a spectrum.

    Parameters
    ----------
    traj : Trajectory, Run or DataFrame
    window_s : (float, float), keyword-only
    quantity : {"a_from_y", "a", "F"}, keyword-only
        ``"a_from_y"``: y(t) linearly interpolated at ``rate_hz`` and
        differentiated twice by central differences, the same for every
        source; ``"a"``: the ``a_m_s2`` column; ``"F"``: the ``F_N`` column.
    rate_hz : float, optional, keyword-only
        Common sampling rate; default the trajectory's own.

    Returns
    -------
    t_s : numpy.ndarray
    x : numpy.ndarray
        m/s^2 (N for ``"F"``).
    rate_hz : float
    """
    lo, hi, quantity, rate_hz = _series_options(window_s, quantity, rate_hz)
    data, name = as_table(traj)
    col = {"a_from_y": "y_m", "a": "a_m_s2", "F": "F_N"}[quantity]
    if col not in data.columns:
        raise InputError(f"{name}: the spectrum of {quantity!r} needs column {col!r}; use "
                         "quantity='a_from_y'.")
    fs = native_rate_hz(traj) if rate_hz is None else rate_hz
    t = data["t_s"].to_numpy(float)
    x = data[col].to_numpy(float)
    ok = np.isfinite(x)
    t, x = t[ok], x[ok]
    pad = 1 / fs if quantity == "a_from_y" else 0.0
    lo_c, hi_c = max(lo, t[0] + pad), min(hi, t[-1] - pad)
    n = int(math.floor((hi_c - lo_c) * fs + 1e-9)) + 1
    if n < 16:
        raise InputError(f"{name}: only {max(n, 0)} samples at {fs:g} Hz in {lo:g}-{hi:g} s; "
                         "the spectrum needs at least 16.")
    tu = lo_c + np.arange(n) / fs
    if quantity == "a_from_y":
        yy = np.interp(np.concatenate([[tu[0] - 1 / fs], tu, [tu[-1] + 1 / fs]]), t, x)
        xu = (yy[2:] - 2 * yy[1:-1] + yy[:-2]) * fs**2
    else:
        xu = np.interp(tu, t, x)
    return tu, xu, fs


def _series_options(window_s, quantity, rate_hz):
    """The options of :func:`acceleration_series`, checked: (start, end, quantity, rate)."""
    lo, hi = chk.window("window_s", window_s, "Give the window in s, like (0.02, 0.15).")
    V.one_of("quantity", quantity, QUANTITIES)
    rate_hz = chk.maybe(V.positive, "rate_hz", rate_hz, "Give the sampling rate in Hz, or "
                        "None for the trajectory's own.")
    return lo, hi, quantity, rate_hz


def differentiator_gain(f_hz, rate_hz):
    """|H(f)|^2 / (2 pi f)^4 of the second central difference: ``(sin(pi f/fs)/(pi f/fs))^4``."""
    th = np.pi * np.asarray(f_hz, float) / rate_hz
    return (np.sinc(th / np.pi)) ** 4


def drag_spectrum(traj, *, window_s=(C.IMPACT_END_S, C.COLLAPSE_S),
                  quantity: str = "a_from_y", rate_hz: float | None = None,
                  nw: float = DEFAULT_NW, band_hz=None, level: float = 0.95) -> dict:
    """The drag spectrum of one trajectory with both power-law fits.

    Parameters
    ----------
    traj : Trajectory or Run
    window_s, quantity, rate_hz : keyword-only
        As :func:`acceleration_series`.
    nw : float, keyword-only
    band_hz : (float, float), optional, keyword-only
        Fit band; default ``(2W, min(rate/4, 1000 Hz))``.
    level : float, keyword-only

    Returns
    -------
    dict
        ``spectrum`` (:class:`Spectrum`, corrected for the differentiator's
        gain when ``quantity="a_from_y"``), ``whittle`` and ``binned``
        (:class:`FitResult`), ``window_s``, ``quantity``.

    Examples
    --------
    Fluctuations with a known f^-2 spectrum as the acceleration, at 10 kHz:

    >>> import numpy as np, pandas as pd
    >>> t = np.arange(0, 0.2, 1e-4)
    >>> a = power_law_noise(t.size, 1e4, 2.0, seed=1, corner_hz=5.0)
    >>> out = drag_spectrum(pd.DataFrame({"t_s": t, "a_m_s2": a}), quantity="a")
    >>> fit = out["whittle"]                       # over 0.02-0.15 s, 61 Hz to 1 kHz
    >>> bool(fit.stats["beta_lo"] < 2.0 < fit.stats["beta_hi"]), round(fit["beta"], 1)
    (True, 1.8)
    """
    # bad options are errors; a window the data cannot fill is a failed fit
    window_s = _series_options(window_s, quantity, rate_hz)[:2]
    nw = V.number("nw", nw, f"{DEFAULT_NW:g} is the default.")
    level = V.in_range("level", level, 0, 1, "0.95 is the default.", closed=False)
    if band_hz is not None:
        chk.band_hz(band_hz)
    try:
        _, x, fs = acceleration_series(traj, window_s=window_s, quantity=quantity,
                                       rate_hz=rate_hz)
    except InputError as exc:
        failed = FitResult.failed("Whittle A f^-beta + C", str(exc), window_unit="Hz")
        return {"spectrum": None, "whittle": failed,
                "binned": FitResult.failed("log-binned least squares", str(exc),
                                           window_unit="Hz"),
                "window_s": tuple(window_s), "quantity": quantity}
    spec = multitaper_psd(x, fs, nw=nw)
    if quantity == "a_from_y":
        spec = Spectrum(spec.f_hz, spec.psd / differentiator_gain(spec.f_hz, fs),
                        spec.n_tapers, spec.nw, spec.duration_s, spec.rate_hz)
    return {"spectrum": spec, "whittle": fit_power_law(spec, band_hz=band_hz, level=level),
            "binned": fit_power_law_binned(spec, band_hz=band_hz),
            "window_s": tuple(map(float, window_s)), "quantity": quantity}


def power_law_noise(n: int, rate_hz: float, beta: float, *, rms: float = 1.0, seed=None,
                    oversample: int = 8, corner_hz: float = 0.0) -> np.ndarray:
    """Gaussian noise with power spectrum ``~ f^-beta``, for testing the estimator.

    Synthesized in the frequency domain on ``oversample * n`` samples (random
    phases, amplitudes ``f^(-beta/2)``, Rayleigh-distributed) and cut to the
    middle ``n``, so the series is not periodic and has the low-frequency
    wander a real window has. Scaled to standard deviation ``rms``. With
    ``corner_hz`` the spectrum is ``(f^2 + corner^2)^(-beta/2)``: flat below
    the corner (a finite memory), ``f^-beta`` well above it.
    """
    n = V.whole("n", n, "Give the number of samples.", minimum=1)
    rate_hz = V.positive("rate_hz", rate_hz, "Give the sampling rate in Hz.")
    beta = V.number("beta", beta, "Give the spectral exponent, like 2.")
    rms = V.positive("rms", rms, "Give the standard deviation of the series.", allow_zero=True)
    oversample = V.whole("oversample", oversample, "8 is the default.", minimum=1)
    corner_hz = V.positive("corner_hz", corner_hz, "Use 0 for a pure power law.",
                           allow_zero=True)
    rng = np.random.default_rng(seed)
    m = oversample * n
    f = np.fft.rfftfreq(m, 1 / rate_hz)
    amp = np.zeros_like(f)
    amp[1:] = (f[1:] ** 2 + corner_hz**2) ** (-beta / 4)
    coef = amp * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f)))
    x = np.fft.irfft(coef, n=m)
    start = (m - n) // 2
    x = x[start:start + n]
    return rms * (x - x.mean()) / x.std()
