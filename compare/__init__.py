"""compare: fits, spectra, force distributions, figures and reports.

This ``__init__`` imports nothing heavy: the producers (:mod:`tracking`,
:mod:`simulate`) import :mod:`compare.schema` and must not pull in scipy or
matplotlib through it.
"""

__all__: list[str] = []
