"""PNG files from image arrays with the standard library's zlib (no imaging library needed).

A PNG (ISO/IEC 15948, W3C PNG specification) is the signature, an IHDR chunk (size, 8 bits per
channel, colour type 2 = RGB or 6 = RGBA), IDAT chunks holding the zlib stream of the filtered
rows, and IEND; each chunk is length, type, data and the CRC-32 of type and data.  Every row is
stored with filter 1 ("Sub": each byte minus the byte one pixel to its left), which turns the
flat backgrounds and smooth shading of a render into runs of zeros that deflate well, and is
computed for the whole image at once.
"""

from __future__ import annotations

import struct
import zlib

import os

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError

__all__ = ["encode_png", "save_png"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_SUB_FILTER = 1


def encode_png(image: ArrayLike, *, compression: int = 6) -> bytes:
    """The PNG file bytes of ``image``: (H, W, 3) RGB or (H, W, 4) RGBA uint8 (or (H, W) grey)."""
    image = np.asarray(image)
    if image.ndim == 2:
        image = np.repeat(image[:, :, None], 3, axis=2)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.shape[0] < 1 or image.shape[1] < 1:
        raise ParameterError(f"image must be an (H, W, 3) or (H, W, 4) array, got shape {image.shape}")
    if image.dtype != np.uint8:
        raise ParameterError(f"image must be uint8, got {image.dtype} (scale floats to 0..255 first)")
    height, width, channels = image.shape
    rows = np.ascontiguousarray(image).reshape(height, width * channels)
    filtered = np.empty((height, width * channels + 1), dtype=np.uint8)
    filtered[:, 0] = _SUB_FILTER
    filtered[:, 1:channels + 1] = rows[:, :channels]
    np.subtract(rows[:, channels:], rows[:, :-channels], out=filtered[:, channels + 1:])  # wraps mod 256
    header = struct.pack(">IIBBBBB", width, height, 8, 2 if channels == 3 else 6, 0, 0, 0)
    return b"".join([_SIGNATURE, _chunk(b"IHDR", header),
                     _chunk(b"IDAT", zlib.compress(filtered.tobytes(), compression)), _chunk(b"IEND", b"")])


def save_png(image: ArrayLike, path: str | os.PathLike[str]) -> None:
    """Write ``image`` ((H, W, 3|4) uint8) to ``path`` as PNG, atomically (no partial file on failure)."""
    from ..io import atomic_write

    data = encode_png(image)
    with atomic_write(path) as handle:
        handle.write(data)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
