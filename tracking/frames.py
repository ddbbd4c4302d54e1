"""Footage in: the cameras' files, videos, and folders or stacks of TIFF/PNG frames.

Read, in order from the first frame to the last without seeking (seeking in
compressed high-speed footage is slow and, for some codecs, not
frame-exact):

- Photron MRAW (``.mraw`` with its ``.cih``/``.cihx`` header) and Phantom
  CINE (``.cine``), which hold the recording rate and 12-bit frames
  (:mod:`tracking._camera`);
- videos (AVI, MP4, MOV, ...) through OpenCV;
- folders of numbered TIFF or PNG frames (8 or 16 bits), and multi-page TIFF
  stacks.

Every frame comes out as a 2-D ``float32`` grey image on the 8-bit scale
(0 to 255) whatever the camera's bit depth: a 12-bit level ``v`` becomes
``v * 255 / 4095``, a float that keeps every one of the 4096 levels, so the
refinement sees the full depth while every threshold of the tracker is in
one unit. Pixel (row i, column j) has its centre at x = j, y = i, as in
OpenCV, numpy and trackpy.

A video container's frame rate is its *playback* rate (often 30 fps for
high-speed footage) and is never used as the recording rate; a camera file's
rate is (:attr:`FrameSource.recording_fps`).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import cv2
import numpy as np

from granimpact.errors import InputError
from tracking._camera import CINE_SUFFIXES, MRAW_SUFFIXES, open_cine, open_mraw

IMAGE_SUFFIXES = (".tif", ".tiff", ".png")
"""File suffixes read as single frames from a folder."""


class TrackingWarning(UserWarning):
    """Something was measured, but a check failed (truncated file, g off 9.81, ...)."""


def _natural_key(path: Path):
    parts = re.split(r"(\d+)", path.name)
    return [int(p) if p.isdigit() else p.lower() for p in parts]


def _to_grey(img: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """A frame as a 2-D float32 grey image (OpenCV's BGR weights for colour), times ``scale``."""
    if img.ndim == 3:
        if img.shape[2] == 4:
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY)
        elif img.shape[2] == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        else:
            img = img[..., 0]
    out = np.ascontiguousarray(img, dtype=np.float32)
    if scale != 1.0:
        out *= np.float32(scale)
    return out


def _depth_of(img: np.ndarray) -> int:
    """Effective bits of an image: 8 for 8-bit data, else the bits its largest level needs."""
    if img.dtype.itemsize == 1:
        return 8
    top = int(np.max(img)) if img.size else 0
    return int(min(16, max(9, int(np.ceil(np.log2(top + 1))))))


def _scale_of(bits: int) -> float:
    return 1.0 if bits <= 8 else 255.0 / (2**bits - 1)


class FrameSource:
    """The frames of one recording, decoded in order.

    Use :func:`open_frames` to make one. Iterating yields ``(index, frame)``
    with ``frame`` a 2-D ``float32`` array on the 8-bit scale; a source can be
    iterated more than once (each pass decodes from the start).

    Attributes
    ----------
    path : Path
        The file or the folder of frames.
    kind : {"video", "folder", "stack", "mraw", "cine", "array"}
    container_fps : float or None
        The rate written in a video container (its playback rate), or None.
    recording_fps : float or None
        The recording rate a camera file holds (MRAW, CINE), or None.
    bit_depth : int
        Effective bits per pixel of the recording (8, 10, 12, 16).
    n_frames_declared : int or None
        The number of frames the file declares.
    shape : (int, int)
        Frame height and width, px.
    """

    def __init__(self, path, kind, *, files=None, array=None, camera=None):
        self.path = Path(path) if path is not None else Path("<array>")
        self.kind = kind
        self._files = files
        self._array = array
        self._camera = camera
        self.container_fps = None
        self.recording_fps = None
        self.n_frames_declared = None
        self.n_frames_read = None
        self.truncated = False
        self.bit_depth = 8
        self._scale = 1.0
        if kind == "video":
            cap = self._open_capture()
            fps = cap.get(cv2.CAP_PROP_FPS)
            self.container_fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else None
            n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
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
            first = self._raw_image(files[0])
            self.bit_depth = _depth_of(first)
            self._scale = _scale_of(self.bit_depth)
            self.shape = _to_grey(first).shape
            self.n_frames_declared = len(files)
        elif kind == "stack":
            import tifffile

            try:
                with tifffile.TiffFile(str(self.path)) as tif:
                    first = tif.pages[0].asarray()
                    self.n_frames_declared = len(tif.pages)
            except Exception as exc:  # noqa: BLE001 - any reader failure is a damaged file
                raise InputError(f"{self.path}: cannot be read as a TIFF stack "
                                 f"({type(exc).__name__}); it is damaged.") from None
            self.bit_depth = _depth_of(first)
            self._scale = _scale_of(self.bit_depth)
            self.shape = _to_grey(first).shape
        elif kind in ("mraw", "cine"):
            self.recording_fps = camera.fps
            self.bit_depth = camera.bit_depth
            self._scale = _scale_of(camera.bit_depth)
            self.n_frames_declared = camera.n_frames
            self.shape = camera.shape
        else:
            self.shape = array.shape[1:]
            self.n_frames_declared = len(array)

    def _open_capture(self):
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            raise InputError(
                f"{self.path}: OpenCV cannot open this file as a video; it is damaged, empty "
                "or in a codec this OpenCV build lacks. Re-export it as AVI (MJPG) or as a "
                "folder of TIFF/PNG frames."
            )
        return cap

    def _raw_image(self, file):
        img = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise InputError(
                f"{file}: cannot be read as an image; it is damaged or not a TIFF/PNG. "
                "Remove it from the folder or re-export the frames."
            )
        return img

    def __len__(self):
        return self.n_frames_read if self.n_frames_read is not None else (
            self.n_frames_declared or 0)

    def __iter__(self):
        if self.kind == "array":
            for i, frame in enumerate(self._array):
                yield i, np.asarray(frame, dtype=np.float32)
            self.n_frames_read = len(self._array)
            return
        if self.kind in ("mraw", "cine"):
            for i, raw in self._camera.frames():
                yield i, _to_grey(raw, self._scale)
            self.n_frames_read = self._camera.n_frames
            return
        if self.kind == "stack":
            import tifffile

            with tifffile.TiffFile(str(self.path)) as tif:
                for i, page in enumerate(tif.pages):
                    yield i, self._same_size(_to_grey(page.asarray(), self._scale), i)
            self.n_frames_read = self.n_frames_declared
            return
        if self.kind == "folder":
            for i, file in enumerate(self._files):
                yield i, self._same_size(_to_grey(self._raw_image(file), self._scale), i, file)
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

    def _same_size(self, img, i, file=None):
        if img.shape != tuple(self.shape):
            where = file if file is not None else f"{self.path}: frame {i}"
            raise InputError(
                f"{where}: frame is {img.shape[1]}x{img.shape[0]} px but the first frame "
                f"is {self.shape[1]}x{self.shape[0]}; every frame must have one size."
            )
        return img

    def __repr__(self):
        return f"FrameSource({str(self.path)!r}, kind={self.kind!r}, shape={self.shape})"


def open_frames(source) -> FrameSource:
    """Open footage for reading in order.

    Parameters
    ----------
    source : str, Path or ndarray
        A Photron MRAW recording (its ``.mraw``, ``.cih`` or ``.cihx`` file),
        a Phantom ``.cine`` file, a video file (AVI, MP4, MOV, ...), a folder
        of numbered ``.tif``, ``.tiff`` or ``.png`` frames (sorted by the
        numbers in their names), a multi-page TIFF stack, or an array of
        frames with shape ``(n_frames, height, width)``.

    Returns
    -------
    FrameSource

    Raises
    ------
    InputError
        If the file does not exist, cannot be decoded, is truncated (a camera
        file whose header declares more than it holds), or the folder holds no
        frames.

    Examples
    --------
    >>> src = open_frames("sample_data/drop_v238.avi")
    >>> index, frame = next(iter(src))
    >>> index, frame.ndim
    (0, 2)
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
    suffix = path.suffix.lower()
    if suffix in MRAW_SUFFIXES:
        return FrameSource(path, "mraw", camera=open_mraw(path))
    if suffix in CINE_SUFFIXES:
        return FrameSource(path, "cine", camera=open_cine(path))
    if suffix in (".tif", ".tiff") and _tiff_pages(path) > 1:
        return FrameSource(path, "stack")
    if suffix in IMAGE_SUFFIXES:
        raise InputError(
            f"{path}: a single image is not footage; pass the folder that holds the numbered "
            "frames."
        )
    return FrameSource(path, "video")


def _tiff_pages(path: Path) -> int:
    import tifffile

    try:
        with tifffile.TiffFile(str(path)) as tif:
            return len(tif.pages)
    except Exception:  # noqa: BLE001 - not a readable TIFF: reported as a single image
        return 0
