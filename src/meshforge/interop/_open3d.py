"""Conversions between :class:`~meshforge.Mesh` and Open3D's triangle meshes (legacy and tensor)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ParameterError
from ..mesh import Mesh
from ._peers import Array, check_mesh, face_array, per_element, require, share, warn_dropped
from .layout import TriangulationMap, from_peer_layout, restore_polygons, to_peer_layout, triangulate_with_map

__all__ = ["to_open3d", "from_open3d"]

# meshforge name -> Open3D tensor name, for vertex and triangle attributes
_TENSOR_NAMES = {"normal": "normals", "color": "colors", "uv": "texture_uvs"}
_MESH_NAMES = {v: k for k, v in _TENSOR_NAMES.items()}
_CORNER_PREFIX = "corner_"


def to_open3d(mesh: Mesh, *, tensor: bool = False, copy: bool = True) -> Any:
    """An Open3D triangle mesh holding ``mesh``: ``open3d.geometry.TriangleMesh`` or, with
    ``tensor=True``, ``open3d.t.geometry.TriangleMesh``.

    Polygons are triangulated (:meth:`Mesh.triangulate`).  The **tensor** mesh holds every
    attribute with its dtype: vertex and triangle attributes under their names (``"normal"``,
    ``"color"``, ``"uv"`` as Open3D's ``normals``, ``colors``, ``texture_uvs``), corner
    attributes as triangle attributes of shape (T, 3, …) (corner ``"uv"`` as ``texture_uvs``,
    others as ``corner_<name>``), and the triangulation map as triangle attributes
    ``source_face`` and ``source_corner``.  The **legacy** mesh has fixed fields only: float64
    vertex normals and RGB colours (uint8 colours are scaled to 0..1), corner (or vertex) uv as
    ``triangle_uvs``, face normals as ``triangle_normals``, integer face ``"material_id"`` as
    ``triangle_material_ids``; anything else is dropped with a warning naming it, and the
    triangulation map must be kept aside (:func:`~meshforge.interop.triangulation_map`).

    Parameters
    ----------
    mesh : Mesh
    tensor : bool, default False
        Build the tensor mesh instead of the legacy one.
    copy : bool, default True
        The tensor mesh can share the mesh's arrays (``copy=False``, zero-copy); Open3D ignores
        numpy's read-only flag, so an in-place Open3D operation would then change the Mesh —
        share only when the Open3D mesh is treated as read-only.  The legacy mesh always copies.

    Raises
    ------
    ImportError
        Open3D is not installed (``pip install 'meshforge[interop]'``).
    """
    check_mesh(mesh, "to_open3d")
    o3d = require("open3d", "meshforge.interop.to_open3d")
    if tensor:
        return _to_tensor(o3d, mesh, copy)
    return _to_legacy(o3d, mesh)


def from_open3d(o3d_mesh: Any, *, face_map: TriangulationMap | None = None) -> Mesh:
    """The :class:`~meshforge.Mesh` of an Open3D triangle mesh (legacy or tensor).

    Tensor meshes: every vertex and triangle attribute comes back under its meshforge name and
    dtype (``normals``, ``colors``, ``texture_uvs`` as ``"normal"``, ``"color"``, ``"uv"``;
    triangle attributes of shape (T, 3, …) named ``texture_uvs`` or ``corner_<name>`` as corner
    attributes), and the polygons are restored from ``source_face`` / ``source_corner`` when
    they still fit.  Legacy meshes: vertex normals, colours (float64 RGB), ``triangle_uvs``
    (corner ``"uv"``), ``triangle_normals`` (face ``"normal"``) and ``triangle_material_ids``
    (face ``"material_id"``); pass ``face_map`` (from
    :func:`~meshforge.interop.triangulation_map` of the polygon mesh) to restore polygons.

    Raises
    ------
    ParameterError
        Not an Open3D triangle mesh, or a ``face_map`` that does not fit its triangles.
    """
    o3d = require("open3d", "meshforge.interop.from_open3d")
    if isinstance(o3d_mesh, o3d.t.geometry.TriangleMesh):
        if face_map is not None:
            raise ParameterError("from_open3d: face_map is for legacy meshes; a tensor mesh carries its own map")
        return _from_tensor(o3d, o3d_mesh)
    if isinstance(o3d_mesh, o3d.geometry.TriangleMesh):
        mesh = _from_legacy(o3d_mesh)
        if face_map is None:
            return mesh
        restored = restore_polygons(mesh, face_map.source_face, face_map.source_corner)
        if restored is None or not np.array_equal(restored.face_offsets, face_map.face_offsets):
            raise ParameterError("from_open3d: face_map does not fit this mesh's triangles (it must come from "
                                 "triangulation_map() of the mesh the Open3D mesh was made from, unedited)")
        return restored
    raise ParameterError(f"from_open3d: expected open3d.geometry.TriangleMesh or open3d.t.geometry.TriangleMesh, "
                         f"got {type(o3d_mesh).__name__}")


# ----------------------------------------------------------------------------------- legacy


def _to_legacy(o3d: Any, mesh: Mesh) -> Any:
    triangles, _ = triangulate_with_map(mesh)
    n_vertices, n_faces = triangles.n_vertices, triangles.n_faces
    utility = o3d.utility

    def vectors(kind: Any, values: Array, dtype: Any = np.float64) -> Any:  # pybind wants writable arrays
        return kind(np.array(values, dtype=dtype, order="C", copy=True))

    faces = triangles.faces if n_faces else np.zeros((0, 3), np.int32)
    out = o3d.geometry.TriangleMesh(vectors(utility.Vector3dVector, triangles.vertices),
                                    vectors(utility.Vector3iVector, faces, np.int32))
    dropped: list[str] = []
    vertex = dict(triangles.vertex_attributes)
    face = dict(triangles.face_attributes)
    corner = dict(triangles.corner_attributes)
    normal = vertex.pop("normal", None)
    if normal is not None and normal.shape == (n_vertices, 3) and normal.dtype.kind == "f":
        out.vertex_normals = vectors(utility.Vector3dVector, normal)
    elif normal is not None:
        dropped.append("vertex 'normal'")
    color = vertex.pop("color", None)
    if color is not None and color.ndim == 2 and color.shape[1] in (3, 4) and color.dtype.kind in "uf":
        rgb = color[:, :3] / 255.0 if color.dtype == np.uint8 else np.asarray(color[:, :3], dtype=np.float64)
        out.vertex_colors = vectors(utility.Vector3dVector, rgb)
        if color.shape[1] == 4:
            dropped.append("the alpha of vertex 'color'")
    elif color is not None:
        dropped.append("vertex 'color'")
    uv = corner.pop("uv", None)
    vertex_uv = vertex.pop("uv", None)
    if uv is None and vertex_uv is not None and vertex_uv.shape == (n_vertices, 2):
        uv = vertex_uv[triangles.face_indices]
    elif vertex_uv is not None:
        dropped.append("vertex 'uv'")
    if uv is not None and uv.shape[1:] == (2,) and uv.dtype.kind == "f":
        out.triangle_uvs = vectors(utility.Vector2dVector, uv)
    elif uv is not None:
        dropped.append("corner 'uv'")
    face_normal = face.pop("normal", None)
    if face_normal is not None and face_normal.shape == (n_faces, 3) and face_normal.dtype.kind == "f":
        out.triangle_normals = vectors(utility.Vector3dVector, face_normal)
    elif face_normal is not None:
        dropped.append("face 'normal'")
    material = face.pop("material_id", None)
    if material is not None and material.shape == (n_faces,) and material.dtype.kind in "iu":
        out.triangle_material_ids = vectors(utility.IntVector, material, np.int32)
    elif material is not None:
        dropped.append("face 'material_id'")
    dropped += [f"vertex {k!r}" for k in vertex] + [f"face {k!r}" for k in face] + [f"corner {k!r}" for k in corner]
    warn_dropped("to_open3d", dropped, " (the tensor mesh, tensor=True, holds them)")
    return out


def _from_legacy(legacy: Any) -> Mesh:
    vertices = np.asarray(legacy.vertices)
    faces = np.asarray(legacy.triangles)
    vertex: dict[str, Array] = {}
    face: dict[str, Array] = {}
    corner: dict[str, Array] = {}
    if legacy.has_vertex_normals():
        vertex["normal"] = np.asarray(legacy.vertex_normals)
    if legacy.has_vertex_colors():
        vertex["color"] = np.asarray(legacy.vertex_colors)
    if legacy.has_triangle_uvs() and len(legacy.triangle_uvs) == 3 * len(faces):
        corner["uv"] = np.asarray(legacy.triangle_uvs)
    if legacy.has_triangle_normals():
        face["normal"] = np.asarray(legacy.triangle_normals)
    if legacy.has_triangle_material_ids():
        face["material_id"] = np.asarray(legacy.triangle_material_ids)
    return Mesh(vertices, face_array(faces), vertex_attributes=vertex, face_attributes=face,
                corner_attributes=corner, allow_degenerate_faces=True)


# ----------------------------------------------------------------------------------- tensor


def _to_tensor(o3d: Any, mesh: Mesh, copy: bool) -> Any:
    layout, _ = to_peer_layout(mesh, triangles=True, per_vertex=False, where="to_open3d")
    core = o3d.core
    out = o3d.t.geometry.TriangleMesh()

    def tensor(values: Array) -> Any:
        if values.dtype == np.float16:  # Open3D has no float16
            values = values.astype(np.float32)
        return core.Tensor.from_numpy(share(np.ascontiguousarray(values), copy))

    out.vertex.positions = tensor(layout.vertices)
    faces = layout.faces if layout.n_faces else np.zeros((0, 3), np.int32)
    out.triangle.indices = tensor(np.ascontiguousarray(faces, dtype=np.int32))
    for name, values in layout.vertex_attributes.items():
        out.vertex[_TENSOR_NAMES.get(name, name)] = tensor(values)
    for name, values in layout.face_attributes.items():
        out.triangle[_TENSOR_NAMES.get(name, name)] = tensor(values)
    for name, values in layout.corner_attributes.items():
        key = "texture_uvs" if name == "uv" else _CORNER_PREFIX + name
        if key in out.triangle:
            raise ParameterError(f"to_open3d: corner attribute {name!r} and a face attribute would both be "
                                 f"triangle attribute {key!r}; rename one")
        out.triangle[key] = tensor(values.reshape((layout.n_faces, 3) + values.shape[1:]))
    return out


def _from_tensor(o3d: Any, source: Any) -> Mesh:
    if str(source.device) != "CPU:0":
        source = source.cpu()
    if "positions" not in source.vertex:
        return Mesh(np.zeros((0, 3)))
    vertices = source.vertex.positions.numpy()
    n_faces = 0
    faces = np.zeros((0, 3), np.int32)
    if "indices" in source.triangle:
        faces = source.triangle.indices.numpy()
        n_faces = len(faces)
    vertex = {_MESH_NAMES.get(k, k): v.numpy() for k, v in source.vertex.items() if k != "positions"}
    face: dict[str, Array] = {}
    corner: dict[str, Array] = {}
    for key, value in source.triangle.items():
        if key == "indices":
            continue
        values = value.numpy()
        if key == "texture_uvs" and values.shape[:2] == (n_faces, 3):
            corner["uv"] = values.reshape((3 * n_faces,) + values.shape[2:])
        elif key.startswith(_CORNER_PREFIX) and values.ndim >= 2 and values.shape[:2] == (n_faces, 3):
            corner[key[len(_CORNER_PREFIX):]] = values.reshape((3 * n_faces,) + values.shape[2:])
        else:
            face[_MESH_NAMES.get(key, key)] = values
    vertex = {k: v for k, v in vertex.items() if per_element(v, len(vertices)) is not None}
    mesh = Mesh(vertices, face_array(faces), vertex_attributes=vertex, face_attributes=face,
                corner_attributes=corner, allow_degenerate_faces=True)
    return from_peer_layout(mesh)
