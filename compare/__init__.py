"""compare: fits, spectra, force distributions, figures and reports.

Trajectories from :mod:`tracking` and runs from :mod:`simulate` go in; the
paper's fits (regimes, constant deceleration, alpha, stopping time, the drag
spectrum, force distributions and F*), force laws beyond it, its figures and a
self-contained HTML report come out.

It reads every file through :mod:`granimpact.formats` and imports neither
producer. This ``__init__`` imports nothing heavy: the public names below are
imported from their modules on first use.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    # reading inputs
    "load_inputs": "compare._runs", "on_surface_clock": "compare._runs",
    "FitResult": "compare._result",
    # regimes and fits
    "Regimes": "compare.regimes", "find_regimes": "compare.regimes",
    "PenetrationFit": "compare.fits", "fit_penetration": "compare.fits",
    "fit_alpha": "compare.fits", "stopping_time": "compare.fits",
    "fit_depth_vs_v0": "compare.fits", "mean_force": "compare.fits",
    "fit_force_laws": "compare.fits",
    # spectra
    "Spectrum": "compare.spectra", "multitaper_psd": "compare.spectra",
    "fit_power_law": "compare.spectra", "fit_power_law_binned": "compare.spectra",
    "acceleration_series": "compare.spectra", "drag_spectrum": "compare.spectra",
    "power_law_noise": "compare.spectra",
    # forces
    "semicircle_forces": "compare.forces", "force_distribution": "compare.forces",
    "ForceDistributions": "compare.forces", "fit_exponential_tail": "compare.forces",
    "inflection_force": "compare.forces", "fit_fstar_slope": "compare.forces",
    "compare_distributions": "compare.forces",
    # the commands
    "analyse": "compare.analysis", "compare_runs": "compare.analysis",
    "Comparison": "compare.analysis", "write_report": "compare.report",
    "draw_all": "compare.figures", "plot_trajectories": "compare.plots",
    # a whole sweep
    "analyse_sweep": "compare.ensemble", "Ensemble": "compare.ensemble",
    "write_ensemble_report": "compare.ensemble_report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'compare' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
