"""What both renderers (the software rasterizer and the WebGL viewer) draw of a mesh.

A polygon mesh is drawn as its triangulation (:meth:`meshforge.Mesh.triangulate`); the
wireframe shows the polygon sides only, through a 3-bit mask per triangle; smooth shading uses
the mesh's ``"normal"`` vertex attribute when it has one, else angle-weighted vertex normals
(Thürmer & Wüthrich 1998, :func:`meshforge.geometry.normals.vertex_normals`).
"""

from __future__ import annotations

from typing import TypedDict

import numpy as np

from ..mesh import Mesh

__all__ = ["edge_mask", "shading_normals", "ALL_SIDES", "LIGHTING", "SURFACE_COLOR", "EDGE_COLOR", "EDGE_FADE"]

ALL_SIDES = 7

class Lighting(TypedDict):
    """The Blinn-Phong material of :data:`LIGHTING`."""

    ambient: float
    diffuse: float
    specular: float
    shininess: float
    light: tuple[float, float, float]


LIGHTING: Lighting = {"ambient": 0.28, "diffuse": 0.72, "specular": 0.22, "shininess": 40.0, "light": (-0.35, 0.45, 1.0)}
"""Blinn-Phong material of both renderers: colour = base · (ambient + diffuse max(n·l, 0)) +
specular max(n·h, 0)^shininess, with a headlight l along ``light`` in camera coordinates
(right, up, towards the eye): above and left of the eye; h = (l + v)/|l + v|, v towards the eye."""

SURFACE_COLOR = (0.66, 0.74, 0.86)
"""The colour of a surface without a colour field: a light grey-blue."""

EDGE_COLOR = (0.12, 0.12, 0.14)

EDGE_FADE = (3.0, 12.0)
"""Polygon sides shorter than 3 line widths on screen get no line, longer than 12 a full one,
linear between, so dense meshes do not turn into ink."""


def edge_mask(mesh: Mesh, triangulated: Mesh, triangles: np.ndarray) -> np.ndarray:
    """(T,) uint8: bit k set when side k → k+1 of triangle t is an edge of ``mesh`` (not a diagonal).

    ``triangulated`` is ``mesh.triangulate()`` and ``triangles`` its (T, 3) faces; for a
    triangle mesh every side is an edge.
    """
    if triangulated is mesh:
        return np.full(len(triangles), ALL_SIDES, dtype=np.uint8)
    n = np.int64(mesh.n_vertices)
    edges = mesh.edges.astype(np.int64)
    keys = np.sort(edges[:, 0] * n + edges[:, 1])
    mask = np.zeros(len(triangles), dtype=np.uint8)
    if len(keys) == 0:
        return mask
    for k in range(3):
        a, b = triangles[:, k].astype(np.int64), triangles[:, (k + 1) % 3].astype(np.int64)
        side = np.minimum(a, b) * n + np.maximum(a, b)
        slot = np.minimum(np.searchsorted(keys, side), len(keys) - 1)
        mask |= np.where(keys[slot] == side, 1 << k, 0).astype(np.uint8)
    return mask


def shading_normals(mesh: Mesh) -> np.ndarray:
    """(V, 3) float64 unit normals for smooth shading (the ``"normal"`` attribute when present)."""
    normal = mesh.vertex_attributes.get("normal")
    if normal is not None and np.shape(normal) == (mesh.n_vertices, 3):
        return np.ascontiguousarray(normal, dtype=float)
    from ..geometry.normals import vertex_normals

    return np.ascontiguousarray(vertex_normals(mesh))
