"""The software rasterizer: a z-buffer pass that keeps the nearest face per sample, then shading.

Deferred shading: the first pass (:func:`rasterize`) only writes, for every sample, the depth
and the id of the nearest triangle; the second (:func:`shade`) lights each covered sample once,
so the cost of lighting does not grow with overdraw.

Coverage: a sample at the centre (i + ½, j + ½) belongs to a triangle when its three edge
functions E_k(p) = (b − a) × (p − a) have the sign of the triangle's doubled area, zero
included.  Two triangles sharing an edge evaluate that edge's function with the operands
swapped, which in floating point gives exactly the negated value, so every sample on a shared
edge is covered by at least one of them: no cracks.  Depth ties keep the first triangle (strict
<), so a render is the same bytes every time.

Attributes are interpolated with perspective-correct weights b_i = (λ_i / d_i) / Σ_j (λ_j / d_j),
λ the screen-space barycentric coordinates and d the view depths (λ itself for orthographic
views).  The wireframe is drawn inside the shading pass from the screen-space distance of the
sample to each side of its own triangle, |E_k| / |b − a| (Bærentzen, Munk-Lund, Gjøl & Larsen,
"Two methods for antialiased wireframe drawing with hidden line removal", SCCG 2008): hidden
edges never show, and supersampling anti-aliases the lines with the surface.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from .surface import EDGE_FADE

__all__ = ["to_view", "rasterize", "shade", "COLOR_CONSTANT", "COLOR_VERTEX_VALUE", "COLOR_FACE_VALUE",
           "COLOR_VERTEX_RGB", "COLOR_FACE_RGB"]

COLOR_CONSTANT, COLOR_VERTEX_VALUE, COLOR_FACE_VALUE, COLOR_VERTEX_RGB, COLOR_FACE_RGB = range(5)


@kernel
def to_view(points: NDArray[np.float64], origin: NDArray[np.float64], frame: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """``out[i] = frame · (points[i] − origin)``: coordinates in a camera frame (rows r, u, f).

    A loop rather than a matrix product: BLAS threads on a (V, 3) × (3, 3) product cost more
    than the arithmetic on a busy machine.
    """
    for i in range(points.shape[0]):
        x = points[i, 0] - origin[0]
        y = points[i, 1] - origin[1]
        z = points[i, 2] - origin[2]
        for k in range(3):
            out[i, k] = frame[k, 0] * x + frame[k, 1] * y + frame[k, 2] * z


@kernel
def rasterize(column: NDArray[np.float64], row: NDArray[np.float64], screen_depth: NDArray[np.float64], triangles: NDArray[np.int32], width: int, height: int, depth: NDArray[np.float64],
              face: NDArray[np.int32]) -> None:
    """Nearest triangle per sample: ``depth`` (H·W,) starts at +inf, ``face`` (H·W,) at −1.

    Vertices with a NaN column (behind a perspective eye) drop their triangles.
    """
    for f in range(triangles.shape[0]):
        a, b, c = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        x0, y0, z0 = column[a], row[a], screen_depth[a]
        x1, y1, z1 = column[b], row[b], screen_depth[b]
        x2, y2, z2 = column[c], row[c], screen_depth[c]
        if not (np.isfinite(x0) and np.isfinite(x1) and np.isfinite(x2)):
            continue
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if area == 0.0:
            continue
        inverse = 1.0 / area
        # samples whose centres fall inside the triangle's bounding box
        first_column = max(int(np.ceil(min(x0, x1, x2) - 0.5)), 0)
        last_column = min(int(np.floor(max(x0, x1, x2) - 0.5)), width - 1)
        first_row = max(int(np.ceil(min(y0, y1, y2) - 0.5)), 0)
        last_row = min(int(np.floor(max(y0, y1, y2) - 0.5)), height - 1)
        for j in range(first_row, last_row + 1):
            py = j + 0.5
            start, stop = first_column, last_column
            if stop - start > _SPAN_FROM:
                # the row's span where all three λ_k >= 0, widened by a sample: the exact test decides
                low, high = _span(x1, y1, x2, y2, py, inverse, first_column - 0.5, last_column + 1.5)
                low, high = _span(x2, y2, x0, y0, py, inverse, low, high)
                low, high = _span(x0, y0, x1, y1, py, inverse, low, high)
                start = max(first_column, int(np.floor(low - 0.5)) - 1)
                stop = min(last_column, int(np.ceil(high - 0.5)) + 1)
            for i in range(start, stop + 1):
                px = i + 0.5
                # E_k of the side opposite corner k, divided by the area: λ_k
                l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * inverse
                l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * inverse
                l2 = ((x0 - px) * (y1 - py) - (x1 - px) * (y0 - py)) * inverse
                if l0 >= 0.0 and l1 >= 0.0 and l2 >= 0.0:
                    z = l0 * z0 + l1 * z1 + l2 * z2
                    k = j * width + i
                    if z < depth[k]:
                        depth[k] = z
                        face[k] = f


_SPAN_FROM = 8
"""Rows of a bounding box wider than this many samples are first narrowed to the triangle's span."""


@kernel(inner=True)
def _span(xa: float, ya: float, xb: float, yb: float, py: float, inverse: float, low: float,
          high: float) -> tuple[float, float]:
    """Narrow [low, high] to the columns px where ((xa − px)(yb − py) − (xb − px)(ya − py)) / area >= 0,
    a linear function of px: (ya − yb)·inverse·px + offset."""
    slope = (ya - yb) * inverse
    offset = (xa * (yb - py) - xb * (ya - py)) * inverse
    if slope > 0.0:
        low = max(low, -offset / slope)
    elif slope < 0.0:
        high = min(high, -offset / slope)
    elif offset < 0.0:
        high = low - 1.0  # parallel to the row and outside it: no sample
    return low, high


@kernel
def shade(face: NDArray[np.int32], column: NDArray[np.float64], row: NDArray[np.float64], view_depth: NDArray[np.float64], triangles: NDArray[np.int32], width: np.int64, supersample: np.int64,
          perspective: bool, smooth: bool, vertices: NDArray[np.float64], vertex_normals: NDArray[np.float64], light: NDArray[np.float64], halfway: NDArray[np.float64],
          material: NDArray[np.float64], color_mode: np.int64, values: NDArray[np.float64], rgb: NDArray[np.float64], lut: NDArray[np.float64], base: NDArray[np.float64], back: NDArray[np.float64], use_back: bool,
          edge_mask: NDArray[np.uint8], edge_half_width: float, edge_color: NDArray[np.float64], out: NDArray[np.float32], coverage: NDArray[np.float32]) -> None:
    """Blinn-Phong colour of every covered sample, summed per pixel into ``out`` (h·w, 3) float32.

    Samples are (H·W,) = (h·s × w·s) with s = ``supersample``; ``coverage`` (h·w,) counts the
    covered samples of each pixel, so the pixel colour is ``out / s²`` over the background's
    share ``1 − coverage / s²``.

    ``material`` = (ambient, diffuse, specular, shininess); ``light`` and ``halfway`` are the
    unit light and half vectors (a headlight).  Both sides of a face are lit: the normal is
    turned towards the viewer.  Faces seen from their back take ``back`` when ``use_back``.
    ``values`` in [0, 1] index the colour table ``lut`` (NaN: no value, drawn grey).
    """
    n_lut = lut.shape[0]
    pixel_width = width // supersample
    shininess = int(material[3])
    for k in range(face.shape[0]):
        f = face[k]
        if f < 0:
            continue
        j = k // width
        i = k - j * width
        px, py = i + 0.5, j + 0.5
        a, b, c = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        x0, y0 = column[a], row[a]
        x1, y1 = column[b], row[b]
        x2, y2 = column[c], row[c]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        e0 = (x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)
        e1 = (x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)
        e2 = (x0 - px) * (y1 - py) - (x1 - px) * (y0 - py)
        l0, l1, l2 = e0 / area, e1 / area, e2 / area
        if perspective:
            l0 /= view_depth[a]
            l1 /= view_depth[b]
            l2 /= view_depth[c]
        total = l0 + l1 + l2
        w0, w1, w2 = l0 / total, l1 / total, l2 / total
        # image rows run downwards: a counter-clockwise (front) face has a negative area here
        front = area < 0.0
        if smooth:
            nx = w0 * vertex_normals[a, 0] + w1 * vertex_normals[b, 0] + w2 * vertex_normals[c, 0]
            ny = w0 * vertex_normals[a, 1] + w1 * vertex_normals[b, 1] + w2 * vertex_normals[c, 1]
            nz = w0 * vertex_normals[a, 2] + w1 * vertex_normals[b, 2] + w2 * vertex_normals[c, 2]
        else:  # the face's own normal (b − a) × (c − a), normalised below
            ux, uy, uz = vertices[b, 0] - vertices[a, 0], vertices[b, 1] - vertices[a, 1], vertices[b, 2] - vertices[a, 2]
            vx, vy, vz = vertices[c, 0] - vertices[a, 0], vertices[c, 1] - vertices[a, 1], vertices[c, 2] - vertices[a, 2]
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        if not front:
            nx, ny, nz = -nx, -ny, -nz
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        if length > 0.0:
            nx, ny, nz = nx / length, ny / length, nz / length
        diffuse = max(nx * light[0] + ny * light[1] + nz * light[2], 0.0)
        specular = _power(max(nx * halfway[0] + ny * halfway[1] + nz * halfway[2], 0.0), shininess)
        if use_back and not front:
            r, g, bl = back[0], back[1], back[2]
        elif color_mode == COLOR_CONSTANT:
            r, g, bl = base[0], base[1], base[2]
        elif color_mode == COLOR_VERTEX_RGB or color_mode == COLOR_FACE_RGB:
            if color_mode == COLOR_FACE_RGB:
                r, g, bl = rgb[f, 0], rgb[f, 1], rgb[f, 2]
            else:
                r = w0 * rgb[a, 0] + w1 * rgb[b, 0] + w2 * rgb[c, 0]
                g = w0 * rgb[a, 1] + w1 * rgb[b, 1] + w2 * rgb[c, 1]
                bl = w0 * rgb[a, 2] + w1 * rgb[b, 2] + w2 * rgb[c, 2]
        else:
            if color_mode == COLOR_FACE_VALUE:
                t = values[f]
            else:
                t = w0 * values[a] + w1 * values[b] + w2 * values[c]
            if np.isfinite(t):
                slot = min(max(int(t * (n_lut - 1) + 0.5), 0), n_lut - 1)
                r, g, bl = lut[slot, 0], lut[slot, 1], lut[slot, 2]
            else:
                r, g, bl = 0.6, 0.6, 0.6
        shade_factor = material[0] + material[1] * diffuse
        gloss = material[2] * specular
        r = min(r * shade_factor + gloss, 1.0)
        g = min(g * shade_factor + gloss, 1.0)
        bl = min(bl * shade_factor + gloss, 1.0)
        mask = edge_mask[f]
        if mask != 0:
            # side k runs from corner k to corner k + 1; E of that side is e_{k+2}; short sides fade (EDGE_FADE)
            ink = 0.0
            if mask & 1:
                ink = max(ink, _edge_ink(e2, np.hypot(x1 - x0, y1 - y0), edge_half_width))
            if mask & 2:
                ink = max(ink, _edge_ink(e0, np.hypot(x2 - x1, y2 - y1), edge_half_width))
            if mask & 4:
                ink = max(ink, _edge_ink(e1, np.hypot(x0 - x2, y0 - y2), edge_half_width))
            if ink > 0.0:
                r += ink * (edge_color[0] - r)
                g += ink * (edge_color[1] - g)
                bl += ink * (edge_color[2] - bl)
        pixel = (j // supersample) * pixel_width + i // supersample
        out[pixel, 0] += r
        out[pixel, 1] += g
        out[pixel, 2] += bl
        coverage[pixel] += 1.0



@kernel(inner=True)
def _edge_ink(edge_function: float, length: float, half_width: float) -> float:
    """Opacity of a side's line at a sample: 1 within half a line width (|E| / length), faded by length."""
    if abs(edge_function) > half_width * length:
        return 0.0
    fade = (length / (2.0 * half_width) - EDGE_FADE[0]) / (EDGE_FADE[1] - EDGE_FADE[0])
    return min(max(fade, 0.0), 1.0)


@kernel(inner=True)
def _power(x: float, exponent: int) -> float:
    """x ** exponent for a whole exponent >= 0, by squaring (a few multiplications instead of exp and log)."""
    result = 1.0
    while exponent > 0:
        if exponent & 1:
            result *= x
        x *= x
        exponent >>= 1
    return result
