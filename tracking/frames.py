"""Footage in: videos (AVI, MP4, MOV) and folders of numbered TIFF or PNG frames.

Frames are decoded in order, from the first to the last, without seeking
(seeking in compressed high-speed footage is slow and, for some codecs, not
frame-exact). Every frame comes out as a 2-D ``float32`` grey image whose pixel
(row i, column j) has its centre at x = j, y = i, as in OpenCV, numpy and
trackpy.

A video container's frame rate is its *playback* rate (often 30 fps for
high-speed footage); time in this package always comes from the recording
rate the user passes as ``fps``.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from granimpact.errors import InputError

VIDEO_SUFFIXES = (".avi", ".mp4", ".mov", ".mkv", ".m4v")
"""File suffixes read as videos through OpenCV."""

IMAGE_SUFFIXES = (".tif", ".tiff", ".png")
"""File suffixes read as single frames from a folder."""


class TrackingWarning(UserWarning):
    """Something was measured, but a check failed (truncated file, g off 9.81, ...)."""


def _natural_key(path: Path):
    parts = re.split(r"(\d+)", path.name)
    return [int(p) if p.isdigit() else p.lower() for p in parts]


def _to_grey(img: np.ndarray) -> np.ndarray:
    """A frame as a 2-D float32 grey image (OpenCV's BGR weights for colour)."""
    import cv2

    if img.ndim == 3:
        if img.shape[2] == 4:
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY)
        elif img.shape[2] == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        else:
            img = img[..., 0]
    return np.ascontiguousarray(img, dtype=np.float32)


class FrameSource:
    """The frames of one recording, decoded in order.

    Use :func:`open_frames` to make one. Iterating yields ``(index, frame)``
    with ``frame`` a 2-D ``float32`` array; a source can be iterated more than
    once (each pass decodes from the start).

    Attributes
    ----------
    path : Path
        The video file or the folder of frames.
    kind : {"video", "folder", "array"}
    container_fps : float or None
        The rate written in the video container (playback rate), or None.
    n_frames_declared : int or None
        The number of frames the container declares (None for folders).
    shape : (int, int)
        Frame height and width, px.
    """

    def __init__(self, path, kind, *, files=None, array=None):
        self.path = Path(path) if path is not None else Path("<array>")
        self.kind = kind
        self._files = files
        self._array = array
        self.container_fps = None
        self.n_frames_declared = None
        self.n_frames_read = None
        self.truncated = False
        if kind == "video":
            cap = self._open_capture()
            fps = cap.get(5)  # cv2.CAP_PROP_FPS
            self.container_fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else None
            n = int(cap.get(7))  # cv2.CAP_PROP_FRAME_COUNT
            self.n_frames_declared = n if n > 0 else None
            ok, first = cap.read()
            cap.release()
            if not ok or first is None:
                raise InputError(
                    f"{self.path}: OpenCV opened the file but could not decode a single frame; "
                    "the file is truncated or its codec is not supported. Re-export it as "
                    "AVI (MJPG) or as a folder of TIFF/PNG frames."
                )
            self.shape = _to_grey(first).shape
        elif kind == "folder":
            first = self._read_image(files[0])
            self.shape = first.shape
            self.n_frames_declared = len(files)
        else:
            self.shape = array.shape[1:]
            self.n_frames_declared = len(array)

    def _open_capture(self):
        import cv2

        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            raise InputError(
                f"{self.path}: OpenCV cannot open this file as a video; it is damaged, empty "
                "or in a codec this OpenCV build lacks. Re-export it as AVI (MJPG) or as a "
                "folder of TIFF/PNG frames."
            )
        return cap

    def _read_image(self, file):
        import cv2

        img = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise InputError(
                f"{file}: cannot be read as an image; it is damaged or not a TIFF/PNG. "
                "Remove it from the folder or re-export the frames."
            )
        return _to_grey(img)

    def __len__(self):
        return self.n_frames_read if self.n_frames_read is not None else (
            self.n_frames_declared or 0)

    def __iter__(self):
        if self.kind == "array":
            for i, frame in enumerate(self._array):
                yield i, np.asarray(frame, dtype=np.float32)
            self.n_frames_read = len(self._array)
            return
        if self.kind == "folder":
            for i, file in enumerate(self._files):
                img = self._read_image(file)
                if img.shape != self.shape:
                    raise InputError(
                        f"{file}: frame is {img.shape[1]}x{img.shape[0]} px but the first frame "
                        f"is {self.shape[1]}x{self.shape[0]}; every frame must have one size."
                    )
                yield i, img
            self.n_frames_read = len(self._files)
            return
        cap = self._open_capture()
        i = 0
        try:
            while True:
                ok, img = cap.read()
                if not ok or img is None:
                    break
                yield i, _to_grey(img)
                i += 1
        finally:
            cap.release()
        self.n_frames_read = i
        if self.n_frames_declared and i < self.n_frames_declared:
            self.truncated = True
            warnings.warn(
                f"{self.path.name}: decoded {i} of the {self.n_frames_declared} frames the file "
                "declares; it is truncated or damaged. The frames read were tracked.",
                TrackingWarning, stacklevel=2,
            )

    def __repr__(self):
        return f"FrameSource({str(self.path)!r}, kind={self.kind!r}, shape={self.shape})"


def open_frames(source) -> FrameSource:
    """Open footage for reading in order.

    Parameters
    ----------
    source : str, Path or ndarray
        A video file (AVI, MP4, MOV, ...), a folder of numbered ``.tif``,
        ``.tiff`` or ``.png`` frames (sorted by the numbers in their names), or
        an array of frames with shape ``(n_frames, height, width)``.

    Returns
    -------
    FrameSource

    Raises
    ------
    InputError
        If the file does not exist, cannot be decoded, or the folder holds no
        frames.

    Example
    -------
    >>> src = open_frames("sample_data/drop_v238.avi")  # doctest: +SKIP
    >>> for i, frame in src: ...                         # doctest: +SKIP
    """
    if isinstance(source, np.ndarray):
        if source.ndim != 3 or min(source.shape) == 0:
            raise InputError(
                f"frames: an array of frames must have shape (n_frames, height, width), "
                f"got {source.shape}."
            )
        return FrameSource(None, "array", array=source)
    path = Path(source)
    if not path.exists():
        raise InputError(f"{path}: no such file or folder; pass a video or a folder of frames.")
    if path.is_dir():
        files = sorted(
            (p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()),
            key=_natural_key,
        )
        if not files:
            raise InputError(
                f"{path}: the folder holds no frames (no .tif, .tiff or .png files); "
                "point to the folder the camera's frames were exported into."
            )
        return FrameSource(path, "folder", files=files)
    if path.stat().st_size == 0:
        raise InputError(f"{path}: the file is empty (0 bytes); copy the recording again.")
    if path.suffix.lower() in IMAGE_SUFFIXES:
        raise InputError(
            f"{path}: a single image is not footage; pass the folder that holds the numbered "
            "frames."
        )
    return FrameSource(path, "video")
