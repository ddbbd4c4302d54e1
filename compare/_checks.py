"""Checks of the arguments of compare's functions, on :mod:`granimpact.validation`.

The validators there take scalars and lists of non-negative numbers; a fit
also takes arrays of measurements (NaN allowed: a run without a fit) and
windows ``(start, end)``. Each raises :class:`~granimpact.errors.InputError`
naming the parameter, the value and the fix, never ``TypeError``.
"""

from __future__ import annotations

import numpy as np

from granimpact import validation as V
from granimpact.errors import InputError


def floats(name: str, values, fix: str = "") -> np.ndarray:
    """``values`` as a 1-D float array (NaN and inf kept: the fits skip them)."""
    try:
        out = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        tail = f" {fix}" if fix else ""
        raise InputError(f"`{name}` must be numbers, got {values!r}.{tail}") from None
    if out.ndim != 1:
        raise InputError(f"`{name}` must be one-dimensional, got shape {out.shape}.")
    return out


def window(name: str, value, fix: str = "", *, lo: float | None = None) -> tuple[float, float]:
    """``value`` as ``(start, end)`` with ``end > start`` (and ``start > lo`` if given)."""
    try:
        items = list(value)
    except TypeError:
        items = None
    if items is None or len(items) != 2:
        tail = f" {fix}" if fix else ""
        raise InputError(f"`{name}` must be a pair (start, end), got {value!r}.{tail}")
    a, b = (V.number(name, v, fix) for v in items)
    if not b > a or (lo is not None and not a > lo):
        rel = f"{lo:g} < start < end" if lo is not None else "start < end"
        tail = f" {fix}" if fix else ""
        raise InputError(f"`{name}` must satisfy {rel}, got {value!r}.{tail}")
    return a, b


def band_hz(value) -> tuple[float, float]:
    """A frequency band ``(low, high)`` in Hz with ``0 < low < high``."""
    return window("band_hz", value, "Give (low, high) in Hz, like (10, 1000).", lo=0.0)


def maybe(validator, name: str, value, *args, **kwargs):
    """``None`` as is, anything else through ``validator``."""
    return None if value is None else validator(name, value, *args, **kwargs)
