"""Histograms of corner angles, triangle quality and valence: the figures a remeshing user checks.

Drawn straight into an image array (bars, axes, bitmap-font labels), so ``meshforge info
--plot`` needs no plotting library.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import SupportsFloat, cast

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..mesh import Mesh
from ._text import draw_text, text_size

__all__ = ["histograms", "corner_angles"]

_BAR = np.array([96, 128, 184], dtype=np.uint8)
_INK = (40, 40, 40)
_GUIDE = np.array([214, 84, 64], dtype=np.uint8)


def corner_angles(mesh: Mesh) -> NDArray[np.float64]:
    """(C,) interior angle in degrees at every face corner (polygons too), atan2(|u × v|, u · v)."""
    faces_next = mesh.corner_next
    previous = np.empty_like(faces_next)
    previous[faces_next] = np.arange(len(faces_next), dtype=faces_next.dtype)
    points = mesh.vertices[mesh.face_indices]
    u = points[faces_next] - points
    v = points[previous] - points
    return cast("NDArray[np.float64]",  # np.linalg.norm is typed Any
                np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))))


def histograms(mesh: Mesh, *, size: tuple[int, int] = (1200, 400)) -> NDArray[np.uint8]:
    """(H, W, 3) uint8: histograms of corner angles, triangle quality Q and vertex valence.

    Angles in 2° bins with a guide at the ideal angle (60° for triangles, 90° for quads);
    Q = (6/√3) A / (s l_max) of the triangles (of the triangulation for polygon meshes) in bins
    of 0.02, 1 for equilateral; valence as bars from 2 to 12 (12 also counts higher valences),
    the regular 6 (4 on quads) marked.  Each panel's title gives the minimum, mean and maximum.
    """
    from ..geometry.quality import triangle_quality, vertex_valences

    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ParameterError(f"size must be (width, height) in pixels, got {size!r}") from None
    if width < 300 or height < 150:
        raise ParameterError(f"size must be at least 300x150 pixels for three histograms, got {size!r}")
    image = np.full((height, width, 3), 255, dtype=np.uint8)
    if mesh.n_faces == 0:
        draw_text(image, "no faces", 10, 10, scale=2, color=_INK)
        return image
    quads = mesh.is_quad_mesh
    angles = corner_angles(mesh)
    quality = triangle_quality(mesh.triangulate())
    valence = vertex_valences(mesh)
    valence = valence[valence > 0]
    panel = width // 3
    scale = max(1, height // 250)
    _panel(image[:, :panel], angles, np.linspace(0.0, 180.0, 91), "corner angle (deg)", 90.0 if quads else 60.0,
           (0, 60, 90, 120, 180), scale)
    _panel(image[:, panel:2 * panel], quality, np.linspace(0.0, 1.0, 51), "triangle quality Q", 1.0,
           (0, 0.5, 1), scale)
    _panel(image[:, 2 * panel:3 * panel], np.minimum(valence, 12), np.arange(1.5, 13.0, 1.0), "valence",
           4.0 if quads else 6.0, (2, 4, 6, 8, 10, 12), scale, statistics=valence)
    return image


def _panel(image: NDArray[np.uint8], values: np.ndarray, bins: NDArray[np.float64], title: str, guide: float,
           ticks: Sequence[float], scale: int, *, statistics: np.ndarray | None = None) -> None:
    height, width = image.shape[:2]
    counts, _ = np.histogram(values, bins=bins)
    shown = values if statistics is None else statistics
    finite = shown[np.isfinite(shown)]
    summary = (f"min {_short(finite.min())} mean {_short(finite.mean())} max {_short(finite.max())}"
               if len(finite) else "no values")
    line = text_size("0", scale)[1]
    left, right = 14 * scale + 36, width - 10 * scale
    top, bottom = 3 * line + 14, height - 2 * line - 10
    draw_text(image, title, left, 6, scale=scale, color=_INK)
    draw_text(image, summary, left, 6 + line + 4, scale=scale, color=_INK)
    if right - left < 20 or bottom - top < 20:
        return
    low, high = bins[0], bins[-1]

    def x_of(value: float) -> int:
        return int(round(left + (value - low) / (high - low) * (right - left)))

    peak = max(int(counts.max()), 1)
    for k, count in enumerate(counts):
        if count == 0:
            continue
        x0, x1 = x_of(bins[k]), max(x_of(bins[k + 1]) - 1, x_of(bins[k]) + 1)
        y0 = bottom - int(round(count / peak * (bottom - top)))
        image[y0:bottom, x0:x1] = _BAR
    guide_x = min(x_of(guide), right - 1)
    image[top:bottom, guide_x] = _GUIDE
    image[bottom, left:right] = _INK
    image[top:bottom + 1, left] = _INK
    draw_text(image, str(peak), 4, top, scale=scale, color=_INK)
    draw_text(image, "0", 4, bottom - line, scale=scale, color=_INK)
    for tick in ticks:
        x = x_of(tick)
        image[bottom:bottom + 4 * scale, x] = _INK
        label = _short(tick)
        draw_text(image, label, x - text_size(label, scale)[0] // 2, bottom + 6 * scale, scale=scale, color=_INK)


def _short(value: SupportsFloat) -> str:
    return f"{float(value):.3g}"
