"""The high-speed cameras' own files: Photron MRAW (+ .cih/.cihx) and Phantom CINE.

Both formats hold the real recording rate and 12-bit (or 8- or 16-bit)
frames. The headers are read with the cameras' community readers, ``pymraw``
(``pyMRAW.get_cih``, and its 12-bit unpacking kernel) and ``pims``
(``pims.Cine``); every size the header declares is checked against the file
before a frame is read, so a truncated file or a header that disagrees with
its size stops with one line instead of a reader's traceback.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granimpact.errors import InputError

MRAW_SUFFIXES = (".mraw", ".cih", ".cihx")
CINE_SUFFIXES = (".cine",)


class CameraFile:
    """Header facts and an in-order frame reader of one camera file.

    Attributes
    ----------
    path : Path
    fps : float
        Recording rate the camera wrote, frames/s.
    bit_depth : int
        Effective bits per pixel (12 for most high-speed cameras).
    n_frames : int
    shape : (int, int)
        Height and width, px.
    """

    def __init__(self, path, fps, bit_depth, n_frames, shape, read):
        self.path = Path(path)
        self.fps = float(fps)
        self.bit_depth = int(bit_depth)
        self.n_frames = int(n_frames)
        self.shape = (int(shape[0]), int(shape[1]))
        self._read = read

    def frames(self):
        """Yield ``(index, frame)`` with ``frame`` the raw integer image, in order."""
        for i in range(self.n_frames):
            yield i, self._read(i)


def open_mraw(path) -> CameraFile:
    """Open a Photron MRAW recording by its ``.mraw``, ``.cih`` or ``.cihx`` file."""
    import pyMRAW

    path = Path(path)
    header = None
    for ext in (".cihx", ".cih"):
        cand = path.with_suffix(ext)
        if cand.exists():
            header = cand
            break
    if header is None:
        raise InputError(f"{path}: no .cih or .cihx header beside it; copy the header the "
                         "camera software wrote with the .mraw file into the same folder.")
    mraw = path.with_suffix(".mraw")
    if not mraw.exists():
        raise InputError(f"{header}: no {mraw.name} beside it; copy the recording's .mraw "
                         "file into the same folder.")
    try:
        cih = pyMRAW.get_cih(str(header))
        n = int(cih["Total Frame"])
        h, w = int(cih["Image Height"]), int(cih["Image Width"])
        bits = int(cih["Color Bit"])
        fps = float(cih["Record Rate(fps)"])
        effective = int(cih.get("EffectiveBit Depth", bits))
        side = str(cih.get("EffectiveBit Side", "Lower")).lower()
        kind = str(cih.get("File Format", "MRaw")).lower()
    except (KeyError, ValueError, TypeError, IndexError, OSError) as exc:
        raise InputError(f"{header}: the header cannot be read ({type(exc).__name__}: {exc}); "
                         "it is damaged or not a Photron header.") from None
    if kind != "mraw":
        raise InputError(f"{header}: the header says the frames are {kind!r}, not MRAW; "
                         "open the exported frames instead.")
    if bits not in (8, 12, 16) or min(n, h, w) < 1 or not fps > 0:
        raise InputError(f"{header}: the header says {n} frames of {w}x{h} px at {bits} bits "
                         f"and {fps:g} fps, which no recording has; it is damaged.")
    frame_bytes = h * w * bits // 8
    size = mraw.stat().st_size
    if size != n * frame_bytes:
        what = "truncated" if size < n * frame_bytes else "longer than its header says"
        raise InputError(
            f"{mraw}: the header {header.name} says {n} frames of {w}x{h} px at {bits} bits "
            f"({n * frame_bytes:,} bytes) but the file has {size:,} bytes: it is {what}. "
            f"Copy the recording again (or cut the header's Total Frame to "
            f"{size // frame_bytes}).")
    data = np.memmap(mraw, dtype=np.uint8, mode="r")
    unpack12 = pyMRAW.nb_read_uint12
    dtype = np.uint8 if bits == 8 else np.dtype("<u2")

    def read(i):
        chunk = np.asarray(data[i * frame_bytes:(i + 1) * frame_bytes])
        if bits == 12:
            return unpack12(chunk).reshape(h, w)
        return np.frombuffer(chunk, dtype=dtype).reshape(h, w)

    depth = bits if side == "higher" else min(effective, bits)
    return CameraFile(mraw, fps, depth, n, (h, w), read)


def open_cine(path) -> CameraFile:
    """Open a Phantom CINE recording (uncompressed, grey or colour)."""
    import pims

    path = Path(path)
    size = path.stat().st_size
    try:
        cine = pims.Cine(str(path))
        n = int(cine.image_count)
        w, h = cine.frame_shape
        fps = float(cine.frame_rate)
        bits = int(cine.setup_fields_dict.get("real_bpp") or cine.bitmapinfo_dict["bi_bit_count"])
        stored = int(cine.bitmapinfo_dict["bi_bit_count"])
        image_size = int(cine.bitmapinfo_dict["bi_image_size"]) or w * h * stored // 8
        locations = list(getattr(cine, "image_locations", []))
    except Exception as exc:  # noqa: BLE001 - any reader failure is a damaged header
        raise InputError(f"{path}: the CINE header cannot be read ({type(exc).__name__}); the "
                         "file is truncated or damaged. Copy the recording again.") from None
    if cine.compression == 2:
        # CC_UNINT: the colour sensor's own mosaic, one colour a pixel, not yet interpolated
        # (often packed at 10 bits through the camera's curve): neither pims nor this reader
        # decodes it
        packed = int(cine.bitmapinfo_dict.get("bi_compression", 0))
        raise InputError(
            f"{path}: the CINE file holds a colour sensor's raw frames (uninterpolated, "
            f"compression 2{', packed' if packed else ''}, {bits} bits), which this reader "
            "does not decode; save the recording from the camera software as an "
            "interpolated (colour or grey) CINE, or export it as 16-bit TIFF frames.")
    if cine.compression != 0:
        raise InputError(f"{path}: the CINE file holds JPEG-compressed frames (compression "
                         f"{cine.compression}), which this reader does not decode; save it "
                         "uncompressed from the camera software, or export 16-bit TIFF frames.")
    if len(locations) != n or n < 1 or min(w, h) < 1 or not fps > 0:
        raise InputError(f"{path}: the header says {n} frames of {w}x{h} px at {fps:g} fps but "
                         f"lists {len(locations)} images; the file is truncated or damaged.")
    end = max(locations) + 8 + image_size
    if end > size:
        have = sum(1 for loc in locations if loc + 8 + image_size <= size)
        raise InputError(
            f"{path}: the header says {n} frames of {w}x{h} px ({stored} bits stored), ending at "
            f"byte {end:,}, but the file has {size:,} bytes: it is truncated ({have} whole "
            "frames). Copy the recording again.")

    def read(i):
        return np.asarray(cine.get_frame(i))

    return CameraFile(path, fps, min(bits, 16), n, (h, w), read)
