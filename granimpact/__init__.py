"""granimpact: granular impact experiments, simulation and comparison.

The distribution holds three packages that speak one trajectory format
(:mod:`granimpact.formats`):

- :mod:`tracking`  footage -> trajectory (OpenCV reads frames, trackpy refines centres)
- :mod:`simulate`  configuration -> run (numba soft-core MD of the paper's model)
- :mod:`compare`   trajectories and runs -> fits, figures, reports

This top-level package holds only the version, the error type for bad input
and the command line; it imports nothing heavy.
"""

__version__ = "0.1.0"

from granimpact.errors import InputError  # noqa: E402

__all__ = ["InputError", "__version__"]
