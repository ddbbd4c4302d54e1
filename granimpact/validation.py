"""The validators every configuration uses: one message shape for every bad value.

Each takes the parameter's name, the value received and (optionally) the fix,
and returns the value converted (a float, an int, a tuple) or raises
:class:`~granimpact.errors.InputError` with one line naming all three. A
string where a number belongs is an ``InputError`` like any other bad value,
never a ``TypeError``.

Examples
--------
>>> positive("fps", "240")
240.0
>>> positive("fps", -240, "Pass the recording rate in frames/s.")
Traceback (most recent call last):
...
granimpact.errors.InputError: `fps` must be > 0, got -240. Pass the recording rate in frames/s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from granimpact.errors import InputError


def _tail(fix: str) -> str:
    return f" {fix}" if fix else ""


def number(name: str, value, fix: str = "") -> float:
    """``value`` as a finite float."""
    if isinstance(value, bool):
        raise InputError(f"`{name}` must be a number, got {value!r}.{_tail(fix)}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a number, got {value!r}.{_tail(fix)}") from None
    if not math.isfinite(out):
        raise InputError(f"`{name}` must be finite, got {value!r}.{_tail(fix)}")
    return out


def positive(name: str, value, fix: str = "", *, allow_zero: bool = False) -> float:
    """``value`` as a float > 0 (or >= 0 with ``allow_zero``)."""
    out = number(name, value, fix)
    if out < 0 or (out == 0 and not allow_zero):
        rel = ">= 0" if allow_zero else "> 0"
        raise InputError(f"`{name}` must be {rel}, got {value!r}.{_tail(fix)}")
    return out


def in_range(name: str, value, lo: float, hi: float, fix: str = "", *,
             closed: bool = True) -> float:
    """``value`` as a float in ``[lo, hi]`` (open interval with ``closed=False``)."""
    out = number(name, value, fix)
    ok = lo <= out <= hi if closed else lo < out < hi
    if not ok:
        brackets = "[]" if closed else "()"
        raise InputError(f"`{name}` must lie in {brackets[0]}{lo:g}, {hi:g}{brackets[1]}, got "
                         f"{value!r}.{_tail(fix)}")
    return out


def whole(name: str, value, fix: str = "", *, minimum: int | None = None) -> int:
    """``value`` as an int (a float with no fractional part is accepted), >= ``minimum``."""
    if isinstance(value, bool):
        raise InputError(f"`{name}` must be a whole number, got {value!r}.{_tail(fix)}")
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be a whole number, got {value!r}.{_tail(fix)}") from None
    if not math.isfinite(f) or f != int(f):
        raise InputError(f"`{name}` must be a whole number, got {value!r}.{_tail(fix)}")
    out = int(f)
    if minimum is not None and out < minimum:
        raise InputError(f"`{name}` must be >= {minimum}, got {value!r}.{_tail(fix)}")
    return out


def one_of(name: str, value, choices: Iterable, fix: str = ""):
    """``value`` if it is one of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        shown = ", ".join(repr(c) for c in choices)
        raise InputError(f"`{name}` must be one of {shown}, got {value!r}.{_tail(fix)}")
    return value


def numbers(name: str, values, fix: str = "", *, allow_zero: bool = True) -> tuple:
    """``values`` (a sequence, or a comma-separated string) as a tuple of floats >= 0."""
    if isinstance(values, str):
        values = [v for v in values.split(",") if v.strip()]
    try:
        items = list(values)
    except TypeError:
        raise InputError(
            f"`{name}` must be a list of numbers, got {values!r}.{_tail(fix)}") from None
    return tuple(positive(name, v, fix, allow_zero=allow_zero) for v in items)
