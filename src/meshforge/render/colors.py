"""Colour maps and the scalar fields a render or the viewer can show.

Two tables, both sampled at 33 points and interpolated linearly (at most 2.5/255 from the
originals for viridis, 4.4/255 for cool-warm):

- ``viridis``, sequential, perceptually uniform (van der Walt & Smith, matplotlib, 2015; CC0);
- ``coolwarm``, diverging, for signed fields (K. Moreland, "Diverging color maps for scientific
  visualization", ISVC 2009).

Fields by name (see :data:`FIELDS`): mean and Gaussian curvature (Meyer et al. 2002), the
triangle quality Q, the valence, and the distance of each vertex to the other mesh of a
comparison; any scalar vertex or face attribute by its name; an ``"color"`` attribute of RGB
rows is shown as it is.
"""

from __future__ import annotations

from dataclasses import dataclass

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any, SupportsFloat

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_interval
from .surface import SURFACE_COLOR

if TYPE_CHECKING:
    from ..mesh import Mesh

__all__ = ["COLORMAPS", "FIELDS", "colormap_table", "parse_color", "check_range", "Coloring", "resolve_coloring", "shared_range"]

_TABLES = {
    "viridis": "440154 470d60 48186a 482374 472d7b 453781 424086 3e4989 3b528b 375b8d 33638d 2f6b8e 2c728e "
               "297a8e 26828e 23898e 21918c 1f988b 1fa088 22a785 28ae80 32b67a 3fbc73 4ec36b 5ec962 70cf57 "
               "84d44b 98d83e addc30 c2df23 d8e219 ece51b fde725",
    "coolwarm": "3b4cc0 445acc 4e68d8 5875e1 6282ea 6c8ff1 779af7 82a6fb 8db0fe 98b9ff a3c2fe aec9fc b9d0f9 "
                "c3d5f4 ccd9ed d5dbe5 dddcdc e5d8d1 ecd3c5 f1ccb8 f5c4ac f7ba9f f7b093 f6a586 f4987a f08b6e "
                "eb7d62 e46e56 dd5f4b d44e41 ca3b37 be242e b40426",
}
COLORMAPS = tuple(_TABLES)
LUT_SIZE = 256

# name -> (title of the colour bar, where it lives, default colour map, how its range is chosen)
FIELDS = {
    "curvature": ("mean curvature", "vertex", "coolwarm", "symmetric"),
    "gaussian-curvature": ("gaussian curvature", "vertex", "coolwarm", "symmetric"),
    "quality": ("triangle quality", "face", "viridis", "unit"),
    "valence": ("valence", "vertex", "coolwarm", "valence"),
    "distance": ("distance", "vertex", "viridis", "zero-max"),
}
ROBUST_PERCENTILE = 95.0
"""Curvature ranges cover this percentile of |value| (a few spikes would wash out the rest)."""

_NAMED = {"white": (1.0, 1.0, 1.0), "black": (0.0, 0.0, 0.0), "grey": (0.5, 0.5, 0.5), "gray": (0.5, 0.5, 0.5),
          "clay": (0.78, 0.76, 0.72), "steel": (0.66, 0.74, 0.86), "red": (0.85, 0.25, 0.22),
          "orange": (0.95, 0.6, 0.2), "blue": (0.25, 0.45, 0.85), "green": (0.35, 0.7, 0.4)}


def colormap_table(name: str, size: int = LUT_SIZE) -> np.ndarray:
    """(size, 3) float64 RGB in [0, 1] of the colour map ``name``."""
    if name not in _TABLES:
        raise ParameterError(f"colormap must be one of {', '.join(COLORMAPS)}, got {name!r}")
    points = np.array([[int(h[k:k + 2], 16) for k in (0, 2, 4)] for h in _TABLES[name].split()], float) / 255.0
    knots = np.linspace(0.0, 1.0, len(points))
    t = np.linspace(0.0, 1.0, size)
    return np.ascontiguousarray(np.stack([np.interp(t, knots, points[:, c]) for c in range(3)], axis=1))


def parse_color(value: str | ArrayLike, what: str = "color") -> NDArray[np.float64]:
    """An RGB triple in [0, 1] from ``(r, g, b)`` in [0, 1], ``"#rrggbb"`` or a few names."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in _NAMED:
            return np.array(_NAMED[text])
        if len(text) == 7 and text[0] == "#":
            try:
                rgb: NDArray[np.float64] = np.array([int(text[k:k + 2], 16) for k in (1, 3, 5)], float) / 255.0
                return rgb
            except ValueError:
                pass
        raise ParameterError(f"{what} must be '#rrggbb', one of {', '.join(_NAMED)} or three numbers in [0, 1], "
                             f"got {value!r}")
    rgb = np.asarray(value, dtype=float)
    if rgb.shape != (3,) or not np.all((rgb >= 0.0) & (rgb <= 1.0)):
        raise ParameterError(f"{what} must be three numbers in [0, 1], '#rrggbb' or a name, got {value!r}")
    return rgb


@dataclass
class Coloring:
    """How one mesh is coloured: a constant, RGB rows, or scalar values to map through a table.

    ``where`` is "vertex" or "face" (faces of the triangulated mesh); ``values`` are raw scalars
    (``kind == "values"``) or (N, 3) RGB rows in [0, 1] (``kind == "rgb"``).
    """

    kind: str  # "constant", "rgb", "values"
    where: str = "vertex"
    values: np.ndarray | None = None
    rgb: np.ndarray | None = None
    title: str = ""
    colormap: str = "viridis"
    range_rule: str = "min-max"


def resolve_coloring(mesh: Mesh, triangulated: Mesh, color: str | ArrayLike | None, *, other: Mesh | None = None,
                     base: str | ArrayLike = SURFACE_COLOR) -> Coloring:
    """The :class:`Coloring` of ``mesh`` for the ``color`` argument of :func:`~meshforge.render.render`.

    ``triangulated`` is ``mesh.triangulate()`` (face fields live on its triangles, with the
    ``"source_face"`` map from polygons); ``other`` is the other mesh of a comparison.
    """
    if color is None:
        return Coloring("constant", rgb=parse_color(base))
    if isinstance(color, str) and color in FIELDS:
        return _field(mesh, triangulated, color, other)
    if isinstance(color, str) and (color in mesh.vertex_attributes or color in mesh.face_attributes):
        return _attribute(mesh, triangulated, color)
    if isinstance(color, str) and color in mesh.corner_attributes:
        raise ParameterError(f"color {color!r} is a corner attribute; only vertex and face attributes can be shown")
    if isinstance(color, str) and not (color.startswith("#") or color.lower() in _NAMED):
        attributes = sorted(set(mesh.vertex_attributes) | set(mesh.face_attributes))
        raise ParameterError(f"color {color!r} is no field ({', '.join(FIELDS)}), no attribute of this mesh "
                             f"({', '.join(attributes) or 'it has none'}) and no colour ('#rrggbb' or a name)")
    if isinstance(color, (str, tuple, list)):  # a numpy array is per element, a tuple one colour
        return Coloring("constant", rgb=parse_color(color))
    return _array(mesh, triangulated, np.asarray(color), "values")


def _field(mesh: Mesh, triangulated: Mesh, name: str, other: Mesh | None) -> Coloring:
    title, where, colormap, rule = FIELDS[name]
    if name == "curvature":
        from ..geometry.curvature import mean_curvature

        values = mean_curvature(triangulated)
    elif name == "gaussian-curvature":
        from ..geometry.curvature import gaussian_curvature

        values = gaussian_curvature(triangulated)
    elif name == "quality":
        from ..geometry.quality import triangle_quality

        values = triangle_quality(triangulated)
    elif name == "valence":
        from ..geometry.quality import vertex_valences

        values = vertex_valences(mesh).astype(float)
    else:  # distance to the other mesh of a comparison
        if other is None:
            raise ParameterError("color='distance' needs a second mesh (compare=...) to measure the distance to")
        from ..geometry.spatial import BVH

        values = BVH.of(other.triangulate()).closest_point(mesh.vertices)[0]
    return Coloring("values", where=where, values=np.asarray(values, float), title=title, colormap=colormap,
                    range_rule=rule)


def _attribute(mesh: Mesh, triangulated: Mesh, name: str) -> Coloring:
    if name in mesh.vertex_attributes:
        values = np.asarray(mesh.vertex_attributes[name])
    else:
        values = np.asarray(mesh.face_attributes[name])
    return _array(mesh, triangulated, values, name)


def _array(mesh: Mesh, triangulated: Mesh, values: NDArray[Any], title: str) -> Coloring:
    values = np.asarray(values)
    if values.dtype == bool:
        values = values.astype(float)
    if not np.issubdtype(values.dtype, np.number):
        raise ParameterError(f"color values must be numbers, got an array of {values.dtype}")
    rows = len(values) if values.ndim else 0
    if rows == mesh.n_vertices:
        where = "vertex"
    elif rows == mesh.n_faces:
        where = "face"
        if triangulated is not mesh:  # polygons: every triangle takes its polygon's value
            values = values[triangulated.face_attributes["source_face"]]
    else:
        raise ParameterError(f"color array must have one row per vertex ({mesh.n_vertices}) or per face "
                             f"({mesh.n_faces}), got shape {values.shape}")
    if values.ndim == 2 and values.shape[1] == 1:
        values = values[:, 0]
    if values.ndim == 1:
        return Coloring("values", where=where, values=values.astype(float), title=str(title))
    if values.ndim == 2 and values.shape[1] in (3, 4):
        rgb = values[:, :3].astype(float)
        if np.issubdtype(values.dtype, np.integer) or (rgb.size and rgb.max() > 1.0):
            rgb = rgb / 255.0
        return Coloring("rgb", where=where, rgb=np.ascontiguousarray(np.clip(rgb, 0.0, 1.0)), title=str(title))
    raise ParameterError(f"color array must be scalars (N,) or RGB rows (N, 3), got shape {values.shape}")


def check_range(value_range: Iterable[SupportsFloat]) -> tuple[float, float]:
    """``(low, high)`` as floats, or a ParameterError."""
    return check_interval("value_range", value_range)


def shared_range(colorings: list[Coloring], value_range: Iterable[SupportsFloat] | None = None) -> tuple[float, float]:
    """One value range for every panel of a comparison, by the field's rule (or ``value_range``)."""
    if value_range is not None:
        return check_range(value_range)
    # called for scalar colorings only, whose values are set
    values = np.concatenate([c.values[np.isfinite(c.values)] for c in colorings])  # type: ignore[index, arg-type]
    rule = colorings[0].range_rule
    if rule == "unit":
        return 0.0, 1.0
    if rule == "valence":
        return 3.0, 9.0  # centred on the regular valence 6
    if len(values) == 0:
        return 0.0, 1.0
    if rule == "symmetric":
        bound = float(np.percentile(np.abs(values), ROBUST_PERCENTILE))
        bound = bound if bound > 0.0 else float(np.abs(values).max()) or 1.0
        return -bound, bound
    low = 0.0 if rule == "zero-max" else float(values.min())
    high = float(values.max())
    if not high > low:
        high = low + (abs(low) if low else 1.0)
    return low, high
