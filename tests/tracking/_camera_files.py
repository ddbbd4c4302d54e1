"""Writers of the cameras' files for the tests: Photron MRAW and Phantom CINE.

MRAW: 8 or 16 bits through pymraw's own writer (``pyMRAW.save_mraw``), and
12 bits packed two pixels in three bytes, big-endian nibbles, as Photron's
format specifies (pymraw reads it, it does not write it). CINE: the
documented layout (Vision Research, "Cine file format"): CINEFILEHEADER (44
bytes), BITMAPINFOHEADER (40 bytes), SETUP, tagged blocks (time stamps and
exposures), the table of image offsets, and per image an annotation and the
pixels, bottom row first; the SETUP's field layout is taken from pims's
table of it (pims has no writer).
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np


def write_mraw(frames, path, *, fps, bits=16):
    """Write ``frames`` (uint16, n x h x w) as ``path`` (.mraw) + .cih; returns the .cih."""
    import pyMRAW

    path = Path(path)
    frames = np.asarray(frames)
    n, h, w = frames.shape
    if bits in (8, 16):
        _, cih = pyMRAW.save_mraw(frames, str(path.with_suffix(".cih")), bit_depth=bits,
                                  info_dict={"Record Rate(fps)": f"{fps:g}"})
        return Path(cih)
    v = frames.astype(np.uint16).reshape(-1, 2)
    packed = np.empty((v.shape[0], 3), np.uint8)
    packed[:, 0] = v[:, 0] >> 4
    packed[:, 1] = ((v[:, 0] & 0xF) << 4) | (v[:, 1] >> 8)
    packed[:, 2] = v[:, 1] & 0xFF
    path.with_suffix(".mraw").write_bytes(packed.tobytes())
    cih = path.with_suffix(".cih")
    cih.write_text("#Camera Information Header\n" + "".join(
        f"{k} : {v}\n" for k, v in {
            "Record Rate(fps)": f"{fps:g}", "Shutter Speed(s)": "0.000100",
            "Total Frame": n, "Original Total Frame": n, "Image Width": w, "Image Height": h,
            "Color Type": "Mono", "Color Bit": 12, "File Format": "MRaw",
            "EffectiveBit Depth": 12, "EffectiveBit Side": "Lower",
            "Comment Text": "written by the granimpact tests"}.items()))
    return cih


def write_cine(frames, path, *, fps, real_bpp=12):
    """Write ``frames`` (uint16, n x h x w) as an uncompressed grey 16-bit CINE file."""
    from pims.cine import BITMAP_INFO_FIELDS, HEADER_FIELDS, SETUP_FIELDS

    frames = np.asarray(frames, dtype="<u2")
    n, h, w = frames.shape
    setup_fmt = "<" + "".join(f for _, f in SETUP_FIELDS)
    setup_size = struct.calcsize(setup_fmt)
    values = []
    for _, fmt in SETUP_FIELDS:
        count = struct.calcsize("<" + fmt)
        if fmt.endswith("s"):
            values.append(b"")
            continue
        k = len(struct.unpack("<" + fmt, b"\0" * count))
        values.extend([0] * k)
    fields = [name for name, _ in SETUP_FIELDS]

    def put(name, value):
        # position of the field's first value in the flat list
        pos = 0
        for nm, fmt in SETUP_FIELDS:
            if nm == name:
                values[pos] = value
                return
            pos += 1 if fmt.endswith("s") else len(struct.unpack(
                "<" + fmt, b"\0" * struct.calcsize("<" + fmt)))
        raise KeyError(name)

    assert "frame_rate" in fields
    put("frame_rate", int(round(fps)))
    put("frame_rate_16", min(int(round(fps)), 65535))
    put("real_bpp", real_bpp)
    put("software_version", 702)
    put("length", setup_size)
    put("im_width", w)
    put("im_height", h)
    setup = struct.pack(setup_fmt, *values)
    # tagged blocks: 1002 image time (TIME64 per image), 1003 exposure (UINT32 per image)
    t0 = 1_700_000_000 << 32
    times = struct.pack(f"<{n}Q", *[t0 + int(i / fps * 2**32) for i in range(n)])
    exps = struct.pack(f"<{n}I", *[int(0.5 / fps * 2**32)] * n)
    tags = (struct.pack("<IHH", 8 + len(times), 1002, 1) + times
            + struct.pack("<IHH", 8 + len(exps), 1003, 0) + exps)
    off_header = struct.calcsize("<" + "".join(f for _, f in HEADER_FIELDS))
    off_bitmap = off_header
    off_setup = off_bitmap + struct.calcsize("<" + "".join(f for _, f in BITMAP_INFO_FIELDS))
    off_offsets = off_setup + setup_size + len(tags)
    image_size = w * h * 2
    first_image = off_offsets + 8 * n
    locations = [first_image + i * (8 + image_size) for i in range(n)]
    header = struct.pack("<2sHHHiIiIIIIQ", b"CI", off_header, 0, 1, 0, n, 0, n, off_bitmap,
                         off_setup, off_offsets, t0)
    bitmap = struct.pack("<IiiHHIIiiII", 40, w, h, 1, 16, 0, image_size, 0, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(header + bitmap + setup + tags + struct.pack(f"<{n}Q", *locations))
        for fr in frames:
            f.write(struct.pack("<II", 8, image_size))  # annotation: its size, the image's
            f.write(fr[::-1].tobytes())  # bottom row first
    return Path(path)
