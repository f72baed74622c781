"""``render``: a mesh (or several, side by side under one camera) to an image array."""

from __future__ import annotations

from dataclasses import dataclass

from collections.abc import Iterable, Sequence
from typing import SupportsFloat

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..mesh import Mesh
from . import _raster
from .camera import PROJECTIONS, Camera, fit_camera
from .colors import COLORMAPS, Coloring, check_range, colormap_table, parse_color, resolve_coloring, shared_range
from ._text import draw_text, text_size
from .surface import EDGE_COLOR, LIGHTING, edge_mask, shading_normals

__all__ = ["render", "SHADINGS", "MAX_SIZE"]

SHADINGS = ("smooth", "flat")
MAX_SIZE = 16384
@dataclass
class _Panel:
    mesh: Mesh
    triangles: np.ndarray
    triangulated: Mesh
    coloring: Coloring


def render(mesh: Mesh, *, size: tuple[int, int] = (800, 600), view: str | Camera = "iso", shading: str = "smooth",
           edges: bool = False, color: str | ArrayLike | None = None, compare: Mesh | Sequence[Mesh] | None = None,
           labels: Sequence[str] | None = None, projection: str = "perspective", up: str = "y",
           colormap: str | None = None, value_range: Iterable[SupportsFloat] | None = None,
           background: str | ArrayLike | None = "white", back_color: str | ArrayLike | None = None,
           supersample: int = 2, edge_width: float = 1.0) -> NDArray[np.uint8]:
    """Render ``mesh`` into an (H, W, 3) uint8 image (H, W, 4 with ``background=None``).

    A z-buffer software rasterizer (numba) with Blinn-Phong lighting from a headlight:
    colour = base · (k_a + k_d max(n·l, 0)) + k_s max(n·h, 0)^s (Phong 1975; Blinn, "Models of
    light reflection for computer synthesized pictures", SIGGRAPH 1977), both sides of every
    face lit; ``supersample``² samples per pixel averaged (anti-aliasing).

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh (drawn as triangles; polygon sides only in the wireframe).
    size : (width, height)
        Pixels of the whole image; with ``compare`` the panels share the width.
    view : str or Camera
        ``"iso"`` (default), ``"front"``, ``"back"``, ``"left"``, ``"right"``, ``"top"``,
        ``"bottom"``, ``"iso-back"``: fitted to all meshes shown; or a :class:`Camera`.
    shading : {"smooth", "flat"}
        Interpolated vertex normals (the ``"normal"`` vertex attribute when present, else
        angle-weighted ones) or one normal per face.
    edges : bool
        Draw the polygon edges (hidden ones stay hidden).
    color : None, str, tuple or array
        ``None`` (a neutral grey-blue), a colour (``"#rrggbb"``, a name, an RGB triple in [0, 1]),
        a field (``"curvature"``, ``"gaussian-curvature"``, ``"quality"``, ``"valence"``,
        ``"distance"`` to the other mesh of a comparison), a vertex or face attribute name, or an
        array with one value (or RGB row) per vertex or face.  Scalar fields get a colour bar;
        in a comparison both panels share one range.
    compare : Mesh or sequence of Mesh, optional
        Meshes shown to the right of ``mesh`` under the same camera ("before / after").
    labels : sequence of str, optional
        One caption per panel; default ``("before", "after")`` for a pair, none for one mesh.
    projection : {"perspective", "orthographic"}
        For named views (a :class:`Camera` carries its own).
    up : {"y", "z"}
        The up axis of the named views.
    colormap : {"viridis", "coolwarm"}, optional
        Default per field: cool-warm for signed fields and valence, viridis otherwise.
    value_range : (low, high), optional
        Fixes the colour range (default: by field; see ``docs/render.md``).
    background : colour or None
        ``None`` gives RGBA with alpha = coverage.
    back_color : colour, optional
        Colour of faces seen from their back side (shows flipped orientation).
    supersample : int
        Samples per pixel along each axis, 1–4.
    edge_width : float
        Wireframe line width in pixels.
    """
    meshes = _meshes(mesh, compare)
    width, height = _size(size)
    if shading not in SHADINGS:
        raise ParameterError(f"shading must be one of {', '.join(SHADINGS)}, got {shading!r}")
    if projection not in PROJECTIONS:
        raise ParameterError(f"projection must be one of {', '.join(PROJECTIONS)}, got {projection!r}")
    if colormap is not None and colormap not in COLORMAPS:
        raise ParameterError(f"colormap must be one of {', '.join(COLORMAPS)}, got {colormap!r}")
    if not (isinstance(supersample, (int, np.integer)) and 1 <= supersample <= 4):
        raise ParameterError(f"supersample must be an integer from 1 to 4, got {supersample!r}")
    if not (np.isfinite(edge_width) and 0.0 < edge_width <= 16.0):
        raise ParameterError(f"edge_width must be in (0, 16] pixels, got {edge_width!r}")
    if value_range is not None:
        check_range(value_range)
    panel_labels = _labels(labels, len(meshes))
    back = None if back_color is None else parse_color(back_color, "back_color")
    fill = None if background is None else parse_color(background, "background")

    panels: list[_Panel] = []
    for index, item in enumerate(meshes):
        triangulated = item.triangulate()
        other = meshes[1 - index] if len(meshes) == 2 else None
        if isinstance(color, str) and color == "distance" and len(meshes) != 2:
            raise ParameterError("color='distance' needs exactly two meshes (mesh and compare=...)")
        coloring = resolve_coloring(item, triangulated, color, other=other)
        panels.append(_Panel(item, np.ascontiguousarray(triangulated.faces, dtype=np.int32), triangulated, coloring))
    scalar = panels[0].coloring.kind == "values"
    value_low, value_high = shared_range([p.coloring for p in panels], value_range) if scalar else (0.0, 1.0)
    table = colormap_table(colormap or panels[0].coloring.colormap)

    bar_width = _bar_width(height, value_low, value_high, panels[0].coloring.title) if scalar else 0
    if bar_width > width // 3:  # a thumbnail: the colour bar would crowd out the mesh
        bar_width = 0
    panel_width = (width - bar_width) // len(meshes)
    if panel_width < 8:
        raise ParameterError(f"size {width}x{height} leaves panels {panel_width} pixels wide; make it wider")
    points = meshes[0].vertices if len(meshes) == 1 else np.concatenate([m.vertices for m in meshes])
    camera = view if isinstance(view, Camera) else fit_camera(
        points, view, aspect=panel_width / height, up=up, projection=projection)

    channels = 3 if fill is not None else 4
    image = np.empty((height, width, channels), dtype=np.uint8)
    image[...] = _background_pixel(fill)
    for index, panel in enumerate(panels):
        rgb, coverage = _render_panel(panel, camera, panel_width, height, supersample, shading, edges, edge_width,
                                      table, value_low, value_high, back)
        left = index * panel_width
        _composite(image[:, left:left + panel_width], rgb, coverage, fill)
        if panel_labels:
            draw_text(image[:, left:left + panel_width], panel_labels[index], 8, 8, scale=_text_scale(height),
                      color=(40, 40, 40))
    if bar_width:
        _draw_bar(image[:, width - bar_width:], table, value_low, value_high, panels[0].coloring.title)
    return image


def _meshes(mesh: Mesh, compare: Mesh | Sequence[Mesh] | None) -> list[Mesh]:
    meshes = [mesh]
    if compare is not None:
        meshes += [compare] if isinstance(compare, Mesh) else list(compare)
    for item in meshes:
        if not isinstance(item, Mesh):
            raise ParameterError(f"render draws Mesh objects, got {type(item).__name__}")
    return meshes


def _size(size: Iterable[int]) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ParameterError(f"size must be (width, height) in pixels, got {size!r}") from None
    if not (1 <= width <= MAX_SIZE and 1 <= height <= MAX_SIZE) or tuple(size) != (width, height):
        raise ParameterError(f"size must be two whole numbers of pixels from 1 to {MAX_SIZE}, got {size!r}")
    return width, height


def _labels(labels: Sequence[str] | None, count: int) -> list[str]:
    if labels is None:
        return ["before", "after"] if count == 2 else ([str(k + 1) for k in range(count)] if count > 2 else [])
    captions = [str(label) for label in labels]
    if len(captions) != count:
        raise ParameterError(f"labels must give one caption per mesh ({count}), got {len(captions)}")
    return captions


def _background_pixel(fill: NDArray[np.float64] | None) -> NDArray[np.uint8]:
    if fill is None:
        return np.zeros(4, dtype=np.uint8)
    pixel: NDArray[np.uint8] = np.round(fill * 255.0).astype(np.uint8)
    return pixel


def _render_panel(panel: _Panel, camera: Camera, width: int, height: int, supersample: int, shading: str,
                  edges: bool, edge_width: float, table: NDArray[np.float64], low: float, high: float,
                  back: NDArray[np.float64] | None) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Shaded colours (H, W, 3) float and coverage (H, W) of one mesh, downsampled from the samples."""
    mesh, triangles = panel.mesh, panel.triangles
    sample_width, sample_height = width * supersample, height * supersample
    column, row, depth, screen_depth = camera.project(mesh.vertices, sample_width, sample_height)
    nearest = np.full(sample_width * sample_height, np.inf)
    face = np.full(sample_width * sample_height, -1, dtype=np.int32)
    _raster.rasterize(column, row, screen_depth, triangles, int(sample_width), int(sample_height),
                      nearest, face)

    right, true_up, forward = camera.frame()
    along = LIGHTING["light"]
    light = along[0] * right + along[1] * true_up - along[2] * forward
    light /= np.linalg.norm(light)
    halfway = light - forward
    halfway /= np.linalg.norm(halfway)
    smooth = shading == "smooth"
    vertex_normals = shading_normals(mesh) if smooth else np.zeros((1, 3))
    mode, values, rgb, base = _color_arrays(panel.coloring, low, high)
    mask = edge_mask(mesh, panel.triangulated, triangles) if edges else np.zeros(len(triangles), dtype=np.uint8)
    out = np.zeros((width * height, 3), dtype=np.float32)
    coverage = np.zeros(width * height, dtype=np.float32)
    material = np.array([LIGHTING["ambient"], LIGHTING["diffuse"], LIGHTING["specular"], LIGHTING["shininess"]])
    _raster.shade(face, column, row, depth, triangles, np.int64(sample_width), np.int64(supersample),
                  camera.projection == "perspective",
                  smooth, np.ascontiguousarray(mesh.vertices), vertex_normals, light, halfway, material, np.int64(mode), values, rgb, table,
                  base, back if back is not None else base, back is not None, mask,
                  float(edge_width) * supersample / 2.0, np.array(EDGE_COLOR), out, coverage)
    samples = float(supersample * supersample)
    return (out / samples).reshape(height, width, 3), (coverage / samples).reshape(height, width)


def _color_arrays(coloring: Coloring, low: float, high: float) -> tuple[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(mode, values, rgb, base) arguments of the shading kernel."""
    empty_values, empty_rgb = np.zeros(1), np.zeros((1, 3))
    if coloring.kind == "constant":
        return _raster.COLOR_CONSTANT, empty_values, empty_rgb, np.asarray(coloring.rgb, float)
    face = coloring.where == "face"
    if coloring.kind == "rgb":
        mode = _raster.COLOR_FACE_RGB if face else _raster.COLOR_VERTEX_RGB
        return mode, empty_values, np.ascontiguousarray(coloring.rgb, float), np.zeros(3)
    mode = _raster.COLOR_FACE_VALUE if face else _raster.COLOR_VERTEX_VALUE
    with np.errstate(invalid="ignore"):
        t = np.clip((coloring.values - low) / (high - low), 0.0, 1.0)  # type: ignore[operator]  # kind "values"
    return mode, np.ascontiguousarray(t, float), empty_rgb, np.zeros(3)


def _composite(target: np.ndarray, rgb: np.ndarray, coverage: np.ndarray, fill: NDArray[np.float64] | None) -> None:
    if fill is None:
        # premultiplied samples: colour = sum over covered samples / covered count
        with np.errstate(invalid="ignore", divide="ignore"):
            colour = np.where(coverage[..., None] > 0, rgb / coverage[..., None], 0.0)
        target[..., :3] = np.round(np.clip(colour, 0.0, 1.0) * 255.0).astype(np.uint8)
        target[..., 3] = np.round(coverage * 255.0).astype(np.uint8)
        return
    blended = rgb + (1.0 - coverage[..., None]) * fill[None, None, :]
    target[...] = np.round(np.clip(blended, 0.0, 1.0) * 255.0).astype(np.uint8)


def _text_scale(height: int) -> int:
    return max(1, round(height / 250))


def _format(value: float) -> str:
    text = f"{value:.3g}"
    return "0" if text in ("-0", "0") else text


def _bar_width(height: int, low: float, high: float, title: str) -> int:
    scale = _text_scale(height)
    label = max(text_size(_format(v), scale)[0] for v in (low, high, 0.5 * (low + high)))
    return max(16 * scale + label + 12 * scale, text_size(title, scale)[0] + 8 * scale)


def _draw_bar(strip: np.ndarray, table: np.ndarray, low: float, high: float, title: str) -> None:
    """A vertical colour bar with its title and the low, middle and high values."""
    height = strip.shape[0]
    scale = _text_scale(height)
    top, bottom = 14 * scale + 8, height - 12 * scale
    left, bar = 4 * scale, 12 * scale
    if bottom - top < 16:
        return
    t = np.linspace(1.0, 0.0, bottom - top)
    colours = table[np.round(t * (len(table) - 1)).astype(int)]
    strip[top:bottom, left:left + bar, :3] = np.round(colours * 255.0).astype(np.uint8)[:, None, :]
    if strip.shape[2] == 4:
        strip[top:bottom, left:left + bar, 3] = 255
    ink = (40, 40, 40)
    strip[top - 1, left - 1:left + bar + 1, :3] = ink
    strip[bottom, left - 1:left + bar + 1, :3] = ink
    strip[top - 1:bottom + 1, left - 1, :3] = ink
    strip[top - 1:bottom + 1, left + bar, :3] = ink
    draw_text(strip, title, 2, 4, scale=scale, color=ink)
    glyph_height = text_size("0", scale)[1]
    for value, y in ((high, top), (0.5 * (low + high), (top + bottom) // 2), (low, bottom)):
        draw_text(strip, _format(value), left + bar + 4 * scale, y - glyph_height // 2, scale=scale, color=ink)
