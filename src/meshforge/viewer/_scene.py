"""The meshes of a viewer page as plain metadata and little-endian binary buffers.

Each mesh travels as texel rows for WebGL2 "vertex pulling" (the vertex shader fetches its
triangle and corners from textures by ``gl_VertexID``), so no vertex is duplicated and the
per-face fields and the wireframe need no extra geometry:

============  ===========================  ==================================================
buffer        texels                       content
============  ===========================  ==================================================
positions     V × RGB float32              vertex positions
normals       V × RGB int8 (snorm)         angle-weighted unit vertex normals × 127
triangles     T × RGBA uint32              corners a, b, c and the polygon-side bits (as the
                                           software renderer's wireframe mask)
field         V or T × R float32           raw values of a scalar field (NaN: none)
============  ===========================  ==================================================

Every buffer is padded with zeros to whole rows of :data:`TEXTURE_WIDTH` texels.  Fields are
computed only when the page asks for them (curvature of a million faces takes a while), with
one value range for all meshes of a page, by the same rules as :func:`meshforge.render.render`.
"""

from __future__ import annotations

import json
import math
import threading

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..mesh import Mesh
from ..render import LIGHTING
from ..render.camera import PROJECTIONS, VIEWS
from ..render.colors import COLORMAPS, FIELDS, Coloring, colormap_table, resolve_coloring, shared_range
from ..render.surface import EDGE_COLOR, EDGE_FADE, SURFACE_COLOR, edge_mask, shading_normals

JSONObject = dict[str, Any]
"""A JSON object as the page reads it (values of any JSON type, numpy values made plain by :func:`json_text`)."""

__all__ = ["Scene", "TEXTURE_WIDTH", "json_text"]

BACK_COLOR = (0.85, 0.25, 0.22)
"""Faces seen from behind, when the page's "mark back faces" is on."""

TEXTURE_WIDTH = 2048
"""Texels per row of every buffer: WebGL2 guarantees textures of at least 2048 × 2048."""


class Scene:
    """Meshes (one, or a before/after pair) prepared for the viewer page.

    Parameters
    ----------
    meshes : sequence of Mesh
    labels : sequence of str
        One caption per mesh (file names on the command line).
    view, up, projection
        The starting camera, as for :func:`meshforge.render.render` (the page fits it to its
        own window, as ``render`` fits it to the image).
    """

    def __init__(self, meshes: Iterable[Mesh], labels: Sequence[str] | None = None, *, view: str = "iso", up: str = "y",
                 projection: str = "perspective") -> None:
        self.meshes = [m for m in meshes]
        if not 1 <= len(self.meshes) <= 2 or not all(isinstance(m, Mesh) for m in self.meshes):
            raise ParameterError("the viewer shows one Mesh or a pair of them (before, after)")
        self.labels = [str(x) for x in (labels or (["before", "after"] if len(self.meshes) == 2 else ["mesh"]))]
        if len(self.labels) != len(self.meshes):
            raise ParameterError(f"labels must give one caption per mesh ({len(self.meshes)}), got {len(self.labels)}")
        if view not in VIEWS:
            raise ParameterError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
        if up not in ("y", "z"):
            raise ParameterError(f"up must be 'y' or 'z', got {up!r}")
        if projection not in PROJECTIONS:
            raise ParameterError(f"projection must be one of {', '.join(PROJECTIONS)}, got {projection!r}")
        self.view, self.up, self.projection = view, up, projection
        self.triangulated = [m.triangulate() for m in self.meshes]
        # positions travel relative to the centre of all meshes: float32 keeps its digits for the shape
        low = np.min([m.bounds[0] for m in self.meshes if m.n_vertices] or [np.zeros(3)], axis=0)
        high = np.max([m.bounds[1] for m in self.meshes if m.n_vertices] or [np.zeros(3)], axis=0)
        self.origin = 0.5 * (low + high)
        self._lock = threading.Lock()
        self._fields: dict[str, JSONObject] = {}
        self._geometry: dict[tuple[int, str], bytes] = {}
        self._infos: dict[int, JSONObject] = {}

    # ---------------------------------------------------------------- what the page reads first
    def meta(self) -> JSONObject:
        """Counts, buffer sizes, available fields, the starting view and the colour maps."""
        meshes = []
        for index, (mesh, triangulated) in enumerate(zip(self.meshes, self.triangulated)):
            meshes.append({
                "label": self.labels[index],
                "vertices": mesh.n_vertices,
                "faces": mesh.n_faces,
                "triangles": triangulated.n_faces,
                "polygons": not mesh.is_triangle_mesh,
                "buffers": {name: self.buffer_bytes(index, name) for name in ("positions", "normals", "triangles")},
            })
        return {
            "format": 1,
            "texture_width": TEXTURE_WIDTH,
            "origin": self.origin.tolist(),
            "meshes": meshes,
            "fields": self.field_names(),
            "field_titles": {name: FIELDS[name][0] for name in FIELDS} | {"color": "colour"},
            "view": {"name": self.view, "up": self.up, "projection": self.projection, "fov": 30.0,
                     "views": list(VIEWS)},
            "lighting": LIGHTING,
            "style": {"surface": list(SURFACE_COLOR), "edge": list(EDGE_COLOR), "edge_fade": list(EDGE_FADE),
                      "back": list(BACK_COLOR)},
            "colormaps": {name: _hex_table(name) for name in COLORMAPS},
        }

    def field_names(self) -> list[str]:
        """Fields every mesh of the page can show: the named ones, then shared scalar attributes."""
        names = [n for n in FIELDS if n != "distance" or len(self.meshes) == 2]
        common = None
        for mesh in self.meshes:
            scalars = {name for name, values in {**mesh.vertex_attributes, **mesh.face_attributes}.items()
                       if np.ndim(values) == 1 and np.issubdtype(np.asarray(values).dtype, np.number)}
            if "color" in mesh.vertex_attributes and np.shape(mesh.vertex_attributes["color"])[1:] in ((3,), (4,)):
                scalars.add("color")
            common = scalars if common is None else common & scalars
        return names + sorted((common or set()) - set(names) - {"source_face"})

    # ---------------------------------------------------------------- geometry
    def buffer_bytes(self, index: int, name: str) -> int:
        rows = {"positions": (self.meshes[index].n_vertices, 12), "normals": (self.meshes[index].n_vertices, 3),
                "triangles": (self.triangulated[index].n_faces, 16)}[name]
        return _padded(rows[0]) * rows[1]

    def geometry(self, index: int, name: str) -> bytes:
        """The ``positions``, ``normals`` or ``triangles`` buffer of mesh ``index``."""
        if not (0 <= index < len(self.meshes)) or name not in ("positions", "normals", "triangles"):
            raise KeyError((index, name))
        key = (index, name)
        with self._lock:
            if key not in self._geometry:
                self._geometry[key] = self._make_geometry(index, name)
            return self._geometry[key]

    def _make_geometry(self, index: int, name: str) -> bytes:
        mesh, triangulated = self.meshes[index], self.triangulated[index]
        if name == "positions":
            return _rows((mesh.vertices - self.origin).astype("<f4"), 3)
        if name == "normals":
            normals = np.round(np.clip(shading_normals(mesh), -1.0, 1.0) * 127.0).astype(np.int8)
            return _rows(normals, 3)
        triangles = np.empty((triangulated.n_faces, 4), dtype="<u4")
        triangles[:, :3] = triangulated.faces
        triangles[:, 3] = edge_mask(mesh, triangulated, triangulated.faces)
        return _rows(triangles, 4)

    # ---------------------------------------------------------------- fields, on demand
    def field(self, name: str) -> JSONObject:
        """``{"name", "title", "where", "kind", "colormap", "range", "buffers": [bytes per mesh]}``."""
        if name not in self.field_names():
            raise KeyError(name)
        with self._lock:
            if name not in self._fields:
                self._fields[name] = self._make_field(name)
            return self._fields[name]

    def _make_field(self, name: str) -> JSONObject:
        colorings: list[Coloring] = []
        for index, (mesh, triangulated) in enumerate(zip(self.meshes, self.triangulated)):
            other = self.meshes[1 - index] if len(self.meshes) == 2 else None
            colorings.append(resolve_coloring(mesh, triangulated, name, other=other))
        first = colorings[0]
        if first.kind == "rgb":
            buffers = [_rows(c.rgb.astype("<f4"), 3) for c in colorings]  # type: ignore[union-attr]  # kind "rgb"
            value_range = [0.0, 1.0]
        else:
            buffers = [_rows(c.values.astype("<f4").reshape(-1, 1), 1)  # type: ignore[union-attr]  # kind "values"
                       for c in colorings]
            value_range = list(shared_range(colorings))
        return {"name": name, "title": first.title or name, "where": first.where, "kind": first.kind,
                "colormap": first.colormap, "range": value_range, "buffers": buffers}

    def field_meta(self, name: str) -> JSONObject:
        field = self.field(name)
        return {k: v for k, v in field.items() if k != "buffers"} | {"bytes": [len(b) for b in field["buffers"]]}

    # ---------------------------------------------------------------- the info panel
    def info(self, index: int) -> JSONObject:
        """The ``meshforge info`` summary of mesh ``index`` (topology, geometry, quality)."""
        with self._lock:
            if index not in self._infos:
                self._infos[index] = summary(self.meshes[index])
            return self._infos[index]


def summary(mesh: Mesh) -> JSONObject:
    """What the viewer's info panel lists: the topology report, geometry and quality of ``mesh``."""
    from ..analysis import analyze
    from ..geometry import geometry_summary
    from ..geometry.quality import quality_section

    topology = analyze(mesh)
    return {**topology.to_dict(),
            "geometry": geometry_summary(mesh, closed=topology.closed and topology.oriented).to_dict(),
            "quality": quality_section(mesh)}


def json_text(value: object) -> str:
    """JSON the page's ``JSON.parse`` accepts: numpy values as numbers and lists, NaN and ±inf as null,
    and ``<`` escaped so the text can sit inside a ``<script>`` element."""
    return json.dumps(_plain(value), allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")


def _plain(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


def _padded(count: int) -> int:
    return max(1, -(-count // TEXTURE_WIDTH)) * TEXTURE_WIDTH


def _rows(values: np.ndarray, channels: int) -> bytes:
    """``values`` (N, channels) as bytes, zero-padded to whole texture rows."""
    values = np.ascontiguousarray(values).reshape(-1, channels)
    padded = np.zeros((_padded(len(values)), channels), dtype=values.dtype.newbyteorder("<"))
    padded[:len(values)] = values
    return padded.tobytes()


def _hex_table(name: str) -> str:
    """The 256 entries of a colour map as one hex string (6 digits per entry)."""
    table: NDArray[np.uint8] = np.round(colormap_table(name) * 255.0).astype(np.uint8)
    return table.tobytes().hex()
