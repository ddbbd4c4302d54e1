"""The result type every fit returns: true with its numbers, or false with the reason."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from granimpact.formats import to_jsonable


@dataclass(frozen=True)
class FitResult:
    """The outcome of one fit.

    A fit that cannot be made (too few points, no impact, no penetration
    window) is still a :class:`FitResult`: ``ok`` is false, ``reason`` says
    why, and ``bool(result)`` is false, so a report shows the reason instead
    of crashing (as scikit-image's ``FailedEstimation``).

    Attributes
    ----------
    name : str
        What was fitted (``"parabola y(t)"``, ``"alpha"``, ...).
    ok : bool
        Whether the fit was made.
    params : dict of str -> float
        Best-fit values, SI units in the key (``a_m_s2``, ``beta``).
    errors : dict of str -> float
        One-sigma standard errors, same keys as ``params`` where known.
    window : tuple of (float, float) or None
        The range of the independent variable used (``t_s`` for fits in time,
        ``v0_m_s`` across runs, ``F_N`` for force tails).
    window_unit : str
        The unit of ``window``.
    n : int
        Number of data points used.
    stats : dict
        Anything else: confidence limits, p-values, AIC, method notes.
    reason : str
        Why the fit could not be made ("" when ``ok``).
    """

    name: str
    ok: bool
    params: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    window: tuple | None = None
    window_unit: str = "s"
    n: int = 0
    stats: dict = field(default_factory=dict)
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok

    def __getitem__(self, key: str) -> float:
        return self.params[key]

    def get(self, key: str, default=math.nan) -> float:
        """``params[key]`` if the fit was made and has it, else ``default``."""
        return self.params.get(key, default) if self.ok else default

    def err(self, key: str, default=math.nan) -> float:
        """``errors[key]`` if the fit was made and has it, else ``default``."""
        return self.errors.get(key, default) if self.ok else default

    def to_dict(self) -> dict:
        """A JSON-ready dict (non-finite floats become ``None``)."""
        return to_jsonable({
            "name": self.name, "ok": self.ok, "params": self.params, "errors": self.errors,
            "window": self.window, "window_unit": self.window_unit, "n": self.n,
            "stats": self.stats, "reason": self.reason,
        })

    @classmethod
    def failed(cls, name: str, reason: str, *, window=None, window_unit="s", n=0) -> FitResult:
        """A fit that could not be made, with its reason."""
        return cls(name=name, ok=False, reason=reason, window=window, window_unit=window_unit,
                   n=n)
