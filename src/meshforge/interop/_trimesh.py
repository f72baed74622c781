"""Conversions between :class:`~meshforge.Mesh` and ``trimesh.Trimesh``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..mesh import Mesh
from ._peers import Array, check_mesh, face_array, per_element, require, share
from .layout import from_peer_layout, to_peer_layout

if TYPE_CHECKING:
    import trimesh  # type: ignore[import-not-found, import-untyped, unused-ignore]

__all__ = ["to_trimesh", "from_trimesh"]

_META = "meshforge"


def to_trimesh(mesh: Mesh, *, copy: bool = False) -> trimesh.Trimesh:
    """A ``trimesh.Trimesh`` holding ``mesh``, its attributes and the maps back to it.

    trimesh holds triangles and per-vertex data, so polygons are triangulated (face attributes
    ``source_face`` and ``source_corner`` record the map) and corner attributes are split onto
    copies of their vertices (vertex attribute ``source_vertex``); :func:`from_trimesh` undoes
    both.  Vertex ``"normal"`` (float64) becomes ``vertex_normals``, vertex ``"uv"`` (float64) a
    ``TextureVisuals``, a uint8 vertex (else face) ``"color"`` a ``ColorVisuals``; every other
    attribute goes into ``vertex_attributes`` / ``face_attributes`` under its own name and dtype.
    The mesh is built with ``process=False``: nothing is merged or reordered.

    Parameters
    ----------
    mesh : Mesh
    copy : bool, default False
        False shares the vertex and attribute arrays (read-only: numpy refuses in-place edits,
        trimesh's own operations assign new arrays); True gives writable copies.  Faces are
        always new int64 arrays (trimesh's index type).

    Raises
    ------
    ImportError
        trimesh is not installed (``pip install 'meshforge[interop]'``).
    ParameterError
        The mesh already has an attribute of a map's name (``source_face``, ``source_corner``,
        ``source_vertex``) where a map is needed.
    """
    check_mesh(mesh, "to_trimesh")
    tm = require("trimesh", "meshforge.interop.to_trimesh")
    layout, corner_names = to_peer_layout(mesh, triangles=True, per_vertex=True, where="to_trimesh")
    vertex = dict(layout.vertex_attributes)
    face = dict(layout.face_attributes)
    faces = layout.faces.astype(np.int64) if layout.n_faces else np.zeros((0, 3), np.int64)
    n_vertices, n_faces = layout.n_vertices, layout.n_faces
    kwargs: dict[str, Any] = {}
    meta: dict[str, Any] = {"corner_attributes": corner_names}
    normal = vertex.get("normal")
    if normal is not None and normal.dtype == np.float64 and normal.shape == (n_vertices, 3):
        kwargs["vertex_normals"] = share(vertex.pop("normal"), copy)
    uv = vertex.get("uv")
    color = vertex.get("color")
    face_color = face.get("color")
    if uv is not None and uv.dtype == np.float64 and uv.shape == (n_vertices, 2):
        kwargs["visual"] = tm.visual.TextureVisuals(uv=share(vertex.pop("uv"), copy))
    elif color is not None and _rgba_bytes(color, n_vertices):
        meta["color_channels"] = int(color.shape[1])
        kwargs["visual"] = tm.visual.ColorVisuals(vertex_colors=vertex.pop("color"))
    elif face_color is not None and _rgba_bytes(face_color, n_faces):
        meta["color_channels"] = int(face_color.shape[1])
        kwargs["visual"] = tm.visual.ColorVisuals(face_colors=face.pop("color"))
    result: trimesh.Trimesh = tm.Trimesh(
        vertices=share(layout.vertices, copy),
        faces=faces,
        process=False,
        validate=False,
        vertex_attributes={k: share(v, copy) for k, v in vertex.items()},
        face_attributes={k: share(v, copy) for k, v in face.items()},
        metadata={_META: meta},
        **kwargs,
    )
    return result


def from_trimesh(tm: trimesh.Trimesh) -> Mesh:
    """The :class:`~meshforge.Mesh` of a ``trimesh.Trimesh``, polygons and corner attributes restored.

    Vertex normals become vertex ``"normal"`` when the Trimesh holds them (given or loaded, not
    ones trimesh would compute on request); texture coordinates vertex ``"uv"``; vertex or face
    colours ``"color"`` (uint8, RGBA, or RGB when :func:`to_trimesh` was given RGB);
    ``vertex_attributes`` and ``face_attributes`` arrays with one row per element keep their
    names and dtypes.  The maps :func:`to_trimesh` records are used and removed when they still
    fit the mesh (a Trimesh edited since keeps them as ordinary attributes, and its triangles).
    The arrays are copied: the Mesh owns read-only data.
    """
    require("trimesh", "meshforge.interop.from_trimesh")
    if not hasattr(tm, "vertices") or not hasattr(tm, "faces"):
        from ..errors import ParameterError

        raise ParameterError(f"from_trimesh: expected a trimesh.Trimesh, got {type(tm).__name__}")
    vertices = np.asarray(tm.vertices)
    faces = np.asarray(tm.faces)
    n_vertices, n_faces = len(vertices), len(faces)
    meta = tm.metadata.get(_META, {}) if isinstance(getattr(tm, "metadata", None), dict) else {}
    vertex: dict[str, Array] = {}
    face: dict[str, Array] = {}
    for source, target, count in ((tm.vertex_attributes, vertex, n_vertices), (tm.face_attributes, face, n_faces)):
        for name, values in dict(source).items():
            array = per_element(values, count)
            if array is not None:
                target[str(name)] = array
    cache = getattr(tm, "_cache", None)
    if cache is not None and "vertex_normals" in cache:
        normals = per_element(tm.vertex_normals, n_vertices)
        if normals is not None:
            vertex["normal"] = normals
    visual: Any = getattr(tm, "visual", None)
    kind = getattr(visual, "kind", None)
    channels = int(meta.get("color_channels", 4))
    if kind == "texture" and getattr(visual, "uv", None) is not None:
        uv = per_element(visual.uv, n_vertices)
        if uv is not None:
            vertex["uv"] = uv
    elif kind == "vertex":
        vertex["color"] = np.asarray(visual.vertex_colors)[:, :channels]
    elif kind == "face":
        face["color"] = np.asarray(visual.face_colors)[:, :channels]
    mesh = Mesh(vertices, face_array(faces), vertex_attributes=vertex, face_attributes=face,
                allow_degenerate_faces=True)
    return from_peer_layout(mesh, [str(n) for n in meta.get("corner_attributes", ())])


def _rgba_bytes(values: Array, count: int) -> bool:
    return values.dtype == np.uint8 and values.ndim == 2 and values.shape[0] == count and values.shape[1] in (3, 4)
