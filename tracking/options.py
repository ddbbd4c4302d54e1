"""The options of a tracking run: one frozen, validated :class:`TrackOptions`.

:func:`tracking.track_frames`, :func:`tracking.track_video` and
:func:`tracking.track_videos` each take one ``TrackOptions`` (and keyword
overrides of its fields, which go through it), so a value is checked once,
in one place, whichever function receives it.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass

from granimpact.constants import PROJECTILE_DIAMETER_M
from granimpact.errors import InputError
from granimpact.validation import in_range, number, one_of, positive, whole

POLARITIES = ("auto", "dark", "bright")
"""Values of :attr:`TrackOptions.polarity`."""


def _pair(name, value, fix, n):
    """``value`` (a sequence or a comma-separated string) as a tuple of ``n`` numbers."""
    if isinstance(value, str):
        value = [v for v in value.split(",") if v.strip()]
    try:
        items = list(value)
    except TypeError:
        raise InputError(f"`{name}` must be {n} numbers, got {value!r}. {fix}") from None
    if len(items) != n:
        raise InputError(f"`{name}` must be {n} numbers, got {value!r}. {fix}")
    return tuple(number(name, v, fix) for v in items)


@dataclass(frozen=True)
class TrackOptions:
    """Everything that decides how a video is tracked, validated on construction.

    A string where a number belongs (``fps="2000"``) is read as the number; a
    value that cannot be used raises :class:`~granimpact.errors.InputError`
    naming it and the fix, never a ``TypeError``.

    Parameters
    ----------
    fps : float or None
        The camera's recording rate, frames per second. None: the rate the
        camera wrote into its own file (Photron MRAW, Phantom CINE); a video
        container's rate is its playback rate and is never used. Given for
        such a file, it must agree with the file's rate.
    diameter_m : float
        Projectile diameter, m (the paper's 4.46 cm).
    px_per_cm : float or None
        Image scale, px per cm; None to measure it from the projectile's
        diameter in the free-fall frames.
    surface_y_px : float or None
        Image row of the initial bed surface, px; None to find it in the first
        frame.
    polarity : {"auto", "dark", "bright"}
        ``auto`` (default) learns the projectile's appearance from the frames
        (any grey level against the backdrop and the grains); ``dark`` or
        ``bright`` only makes the first detection look for a projectile darker
        or brighter than the backdrop.
    savgol_window : int or None
        Savitzky-Golay window for v and a, frames (odd, >= 5); None for about
        10 ms.
    min_score : float
        Least match quality (0 to 1) of the coarse detection that counts as
        found.
    start_frame : int or None
        Frame in which to start (with ``start_xy``); earlier frames are not
        searched.
    start_xy : (float, float) or None
        Where the projectile's centre is in ``start_frame`` (default frame 0),
        px: the automatic start is skipped.
    roi : (int, int, int, int) or None
        Region ``x0, y0, x1, y1`` (px, x1 and y1 excluded) the projectile and
        the surface are looked for in; positions stay in the frame's pixels.
    rotation_deg : float or None
        Angle of gravity in the image, degrees (positive: gravity points to
        the right of the image's down); None to measure it from the free fall.
    """

    fps: float | None = None
    diameter_m: float = PROJECTILE_DIAMETER_M
    px_per_cm: float | None = None
    surface_y_px: float | None = None
    polarity: str = "auto"
    savgol_window: int | None = None
    min_score: float = 0.6
    start_frame: int | None = None
    start_xy: tuple | None = None
    roi: tuple | None = None
    rotation_deg: float | None = None

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        if self.fps is not None:
            put("fps", positive("fps", self.fps,
                                "Pass the camera's recording rate in frames per second."))
        put("diameter_m", positive("diameter_m", self.diameter_m,
                                   "Pass the projectile's diameter in metres (the paper's is "
                                   f"{PROJECTILE_DIAMETER_M:g})."))
        if self.px_per_cm is not None:
            put("px_per_cm", positive("px_per_cm", self.px_per_cm,
                                      "Pass the image scale in pixels per centimetre, or leave "
                                      "it out to measure it from the projectile."))
        if self.surface_y_px is not None:
            put("surface_y_px", number("surface_y_px", self.surface_y_px,
                                       "Pass the image row of the bed's surface."))
        one_of("polarity", self.polarity, POLARITIES)
        if self.savgol_window is not None:
            w = whole("savgol_window", self.savgol_window,
                      "Pass an odd whole number of frames >= 5.", minimum=5)
            if w % 2 == 0:
                raise InputError(f"`savgol_window` must be an odd whole number of frames >= 5, "
                                 f"got {self.savgol_window!r}.")
            put("savgol_window", w)
        put("min_score", in_range("min_score", self.min_score, 0.0, 1.0,
                                  "Pass a match quality between 0 and 1.", closed=False))
        if self.start_frame is not None:
            put("start_frame", whole("start_frame", self.start_frame,
                                     "Pass the index of a frame (0 is the first).", minimum=0))
        if self.start_xy is not None:
            put("start_xy", _pair("start_xy", self.start_xy,
                                  "Pass the projectile's centre as X,Y in pixels.", 2))
        if self.roi is not None:
            x0, y0, x1, y1 = _pair("roi", self.roi, "Pass the region as X0,Y0,X1,Y1 in pixels.",
                                   4)
            if not (x1 > x0 and y1 > y0) or min(x0, y0) < 0:
                raise InputError(f"`roi` must be X0,Y0,X1,Y1 with 0 <= X0 < X1 and "
                                 f"0 <= Y0 < Y1, got {self.roi!r}.")
            put("roi", tuple(int(round(v)) for v in (x0, y0, x1, y1)))
        if self.rotation_deg is not None:
            put("rotation_deg", in_range("rotation_deg", self.rotation_deg, -45.0, 45.0,
                                         "Pass gravity's angle in the image in degrees, or "
                                         "leave it out to measure it from the free fall."))

    def replace(self, **overrides) -> TrackOptions:
        """A copy with some fields changed (validated again)."""
        return with_overrides(self, overrides)


def with_overrides(options: TrackOptions | None, overrides: dict) -> TrackOptions:
    """``options`` (default :class:`TrackOptions()`) with keyword overrides of its fields.

    Raises
    ------
    InputError
        An override that is not a field (with the nearest field's name), or a
        bad value.
    """
    if options is None:
        options = TrackOptions()
    elif not isinstance(options, TrackOptions):
        raise InputError(f"`options` must be a tracking.TrackOptions, got "
                         f"{type(options).__name__}; or pass the options as keywords.")
    if not overrides:
        return options
    names = [f.name for f in dataclasses.fields(TrackOptions)]
    for key in overrides:
        if key not in names:
            near = difflib.get_close_matches(key, names, n=1)
            hint = f" Did you mean `{near[0]}`?" if near else f" The options are {names}."
            raise InputError(f"`{key}` is not a tracking option.{hint}")
    return dataclasses.replace(options, **overrides)
