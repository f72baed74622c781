"""Mesh layouts a peer can hold, and the way back: triangulation with a recorded map, split corners.

Two differences between meshforge's :class:`~meshforge.Mesh` and most other mesh types decide
what a conversion must do, and how the round trip can still be exact:

* **Polygons.** trimesh, Open3D and glTF hold triangles only.  :func:`triangulate_with_map`
  triangulates with :meth:`Mesh.triangulate` (quads along their shorter diagonal, larger polygons
  as fans) and records, for every triangle corner, the polygon corner it came from
  (``source_corner``, (T, 3)) besides the polygon itself (``source_face``, (T,)).
  :func:`restore_polygons` scatters the triangles' vertices back onto those corners, so the
  polygons come back with their own first corner and order — bit for bit, attributes included —
  as long as the triangles still tile every polygon of the map.
* **Corner attributes.** Per-corner data (texture coordinates and normals at seams and creases)
  have no place in trimesh, VTK or glTF, which store per-vertex data only.  :func:`split_corners`
  copies a vertex once for every distinct combination of corner values around it (compared bit
  for bit) and turns the corner attributes into vertex attributes; the original vertices keep
  their indices and the copies follow, with ``source_vertex`` mapping every vertex to the one it
  copies.  :func:`weld_corners` undoes it exactly.

The maps are plain arrays, so each converter stores them where its peer keeps per-element data
(trimesh's ``face_attributes``, Open3D's triangle attributes, VTK point data, glTF attributes).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import ParameterError
from ..mesh import Mesh

__all__ = [
    "TriangulationMap",
    "triangulation_map",
    "triangulate_with_map",
    "restore_polygons",
    "split_corners",
    "weld_corners",
    "to_peer_layout",
    "from_peer_layout",
    "MAP_NAMES",
]

#: Attribute names the converters use for their maps: a mesh that needs a map and already has an
#: attribute of that name is refused (its values would be overwritten).
MAP_NAMES = ("source_face", "source_corner", "source_vertex")

Int32Array = npt.NDArray[np.int32]
_CORNER_KEY = "__corner__"


@dataclass(frozen=True)
class TriangulationMap:
    """How the triangles of a triangulated polygon mesh map back onto its polygons.

    Attributes
    ----------
    source_face : (T,) int32
        The polygon each triangle belongs to.
    source_corner : (T, 3) int32
        The polygon corner (an index into the polygon mesh's ``face_indices``) each triangle
        corner came from.
    face_offsets : (P+1,) int32
        The polygon mesh's ``face_offsets`` (polygon ``p`` owns corners ``face_offsets[p]`` to
        ``face_offsets[p+1]``).
    """

    source_face: Int32Array
    source_corner: Int32Array
    face_offsets: Int32Array


def triangulation_map(mesh: Mesh) -> TriangulationMap:
    """The map :func:`triangulate_with_map` records for ``mesh`` (without building the triangles' mesh).

    For a peer that cannot store it (Open3D's legacy ``TriangleMesh``): keep it beside the peer
    object and pass it back, ``from_open3d(legacy, face_map=triangulation_map(mesh))``.
    """
    return triangulate_with_map(mesh)[1]


def triangulate_with_map(mesh: Mesh) -> tuple[Mesh, TriangulationMap]:
    """``mesh.triangulate()`` and the map from its triangles back to the polygons.

    A triangle mesh is returned as it is, with the identity map.  Corner attributes follow their
    corners and face attributes are repeated on every triangle of a polygon (as
    :meth:`Mesh.triangulate` does); the map is not added to the mesh.
    """
    offsets = np.asarray(mesh.face_offsets, dtype=np.int32)
    if mesh.is_triangle_mesh or mesh.n_faces == 0:
        n = mesh.n_faces
        return mesh, TriangulationMap(np.arange(n, dtype=np.int32),
                                      np.arange(3 * n, dtype=np.int32).reshape(n, 3), offsets)
    if _CORNER_KEY in mesh.corner_attributes:
        raise ParameterError(f"corner attribute {_CORNER_KEY!r} is reserved for triangulation maps; rename it")
    tagged = mesh.copy_with(corner_attributes={**mesh.corner_attributes,
                                               _CORNER_KEY: np.arange(mesh.n_corners, dtype=np.int32)})
    triangles = tagged.triangulate()
    source_corner = np.ascontiguousarray(triangles.corner_attributes[_CORNER_KEY], dtype=np.int32).reshape(-1, 3)
    source_face = np.asarray(triangles.face_attributes["source_face"], dtype=np.int32)
    corner_attributes = {k: v for k, v in triangles.corner_attributes.items() if k != _CORNER_KEY}
    face_attributes = {k: v for k, v in triangles.face_attributes.items() if k != "source_face"}
    if "source_face" in mesh.face_attributes:  # triangulate() replaced it: keep the mesh's own values
        face_attributes["source_face"] = np.asarray(mesh.face_attributes["source_face"])[source_face]
    result = triangles.copy_with(face_attributes=face_attributes, corner_attributes=corner_attributes)
    return result, TriangulationMap(source_face, source_corner, offsets)


def restore_polygons(mesh: Mesh, source_face: npt.ArrayLike, source_corner: npt.ArrayLike) -> Mesh | None:
    """The polygon mesh a triangulation came from, or ``None`` when the map does not fit ``mesh``.

    ``face_indices[source_corner[t, i]] = triangles[t, i]``: every polygon corner takes the vertex
    of a triangle corner recorded for it.  The map fits when its arrays have one row per
    triangle, every polygon ``0 … P-1`` has ``k - 2`` triangles for its ``k`` corners, every
    recorded corner lies in its own polygon, every corner is covered, and triangle corners that
    share a polygon corner agree on its vertex (so a mesh whose triangles were edited after
    the conversion is not silently glued into wrong polygons).  Face attributes are taken from
    each polygon's first triangle, corner attributes from the triangle corners.
    """
    faces = mesh.faces if mesh.n_faces else np.zeros((0, 3), np.int32)
    face_of = np.asarray(source_face)
    corner_of = np.asarray(source_corner)
    n = len(faces)
    if (mesh.n_faces and not mesh.is_triangle_mesh) or face_of.shape != (n,) or corner_of.shape != (n, 3):
        return None
    if face_of.dtype.kind not in "iu" or corner_of.dtype.kind not in "iu":
        return None
    if n == 0:
        return mesh
    face_of = face_of.astype(np.int64)
    corner_of = corner_of.astype(np.int64)
    if face_of.min() < 0:
        return None
    triangles_per_face = np.bincount(face_of)
    if triangles_per_face.min() < 1:
        return None
    degrees = triangles_per_face + 2
    offsets = np.zeros(len(degrees) + 1, dtype=np.int64)
    np.cumsum(degrees, out=offsets[1:])
    first, last = offsets[face_of][:, None], offsets[face_of + 1][:, None]
    if np.any(corner_of < first) or np.any(corner_of >= last):
        return None
    flat = corner_of.ravel()
    n_corners = int(offsets[-1])
    if np.count_nonzero(np.bincount(flat, minlength=n_corners)) != n_corners:
        return None
    indices = np.empty(n_corners, dtype=np.int32)
    indices[flat] = faces.ravel()
    if not np.array_equal(indices[corner_of], faces):
        return None
    order = np.argsort(face_of, kind="stable")
    first_triangle = order[offsets[:-1] - 2 * np.arange(len(degrees))]
    # the corner values of a polygon corner seen by several triangles must agree too
    corner_attributes = {}
    for name, values in mesh.corner_attributes.items():
        restored = np.empty((n_corners,) + values.shape[1:], dtype=values.dtype)
        restored[flat] = values
        if not np.array_equal(restored[flat].view(np.uint8), np.ascontiguousarray(values).view(np.uint8)):
            return None
        corner_attributes[name] = restored
    return Mesh(
        mesh.vertices,
        indices,
        face_offsets=offsets,
        vertex_attributes=mesh.vertex_attributes,
        face_attributes={name: values[first_triangle] for name, values in mesh.face_attributes.items()},
        corner_attributes=corner_attributes,
        allow_degenerate_faces=True,
    )


def split_corners(mesh: Mesh, names: Iterable[str] | None = None) -> tuple[Mesh, Int32Array]:
    """Corner attributes as vertex attributes: one copy of a vertex per distinct set of corner values.

    Returns the split mesh and ``source_vertex`` (V',) int32.  The first ``V`` vertices are the
    mesh's own, in order (an unused vertex stays, with zero corner values); every corner whose
    values (all of ``names``, default all corner attributes, compared bit for bit) differ from
    those of the first corner at its vertex moves to a copy of that vertex, copies numbered in
    order of their first corner.  Vertex attributes are copied along; the named corner
    attributes become vertex attributes of the same names, other corner attributes are kept.
    A mesh without corner attributes comes back unchanged with ``source_vertex = arange(V)``.
    """
    chosen = list(mesh.corner_attributes) if names is None else list(names)
    for name in chosen:
        if name not in mesh.corner_attributes:
            raise ParameterError(f"names: {name!r} is not a corner attribute; the mesh has "
                                 f"{sorted(mesh.corner_attributes)}")
        if name in mesh.vertex_attributes:
            raise ParameterError(f"the mesh has both a vertex and a corner attribute {name!r}; a peer with "
                                 "per-vertex data only cannot hold both: rename or drop one")
    n_vertices = mesh.n_vertices
    if not chosen or mesh.n_corners == 0:
        identity = np.arange(n_vertices, dtype=np.int32)
        if not chosen:
            return mesh, identity
        empty = {name: np.zeros((n_vertices,) + mesh.corner_attributes[name].shape[1:],
                                mesh.corner_attributes[name].dtype) for name in chosen}
        rest = {k: v for k, v in mesh.corner_attributes.items() if k not in chosen}
        return mesh.copy_with(vertex_attributes={**mesh.vertex_attributes, **empty}, corner_attributes=rest), identity
    corner_vertex = mesh.face_indices.astype(np.int64)
    value_id = _row_ids([mesh.corner_attributes[name] for name in chosen], mesh.n_corners)
    # one key per (vertex, corner values); its first corner decides the numbering
    key = corner_vertex * (int(value_id.max()) + 1) + value_id
    unique_keys, first_corner, corner_to_key = np.unique(key, return_index=True, return_inverse=True)
    key_vertex = corner_vertex[first_corner]
    # the key seen first at each vertex keeps the vertex; np.unique sorts keys by vertex first
    by_vertex = np.lexsort((first_corner, key_vertex))
    starts = np.ones(len(unique_keys), dtype=bool)
    starts[1:] = key_vertex[by_vertex][1:] != key_vertex[by_vertex][:-1]
    keeps = np.zeros(len(unique_keys), dtype=bool)
    keeps[by_vertex[starts]] = True
    new_index = np.empty(len(unique_keys), dtype=np.int64)
    new_index[keeps] = key_vertex[keeps]
    copies = np.flatnonzero(~keeps)
    copies = copies[np.argsort(first_corner[copies], kind="stable")]
    new_index[copies] = n_vertices + np.arange(len(copies))
    source_vertex = np.concatenate([np.arange(n_vertices), key_vertex[copies]]).astype(np.int32)
    # the corner whose values each new vertex carries
    carrier = np.zeros(n_vertices + len(copies), dtype=np.int64)
    carrier[new_index] = first_corner
    used = np.zeros(n_vertices + len(copies), dtype=bool)
    used[new_index] = True
    vertex_attributes: dict[str, npt.NDArray[np.generic]] = {
        name: values[source_vertex] for name, values in mesh.vertex_attributes.items()}
    for name in chosen:
        values = mesh.corner_attributes[name][carrier]
        values[~used] = 0
        vertex_attributes[name] = values
    split = Mesh(
        mesh.vertices[source_vertex],
        new_index[corner_to_key].astype(np.int32),
        face_offsets=mesh.face_offsets,
        vertex_attributes=vertex_attributes,
        face_attributes=mesh.face_attributes,
        corner_attributes={k: v for k, v in mesh.corner_attributes.items() if k not in chosen},
        allow_degenerate_faces=True,
    )
    return split, source_vertex


def weld_corners(mesh: Mesh, source_vertex: npt.ArrayLike, names: Iterable[str]) -> Mesh | None:
    """Undo :func:`split_corners`: the copies merged into their vertices, ``names`` corner attributes again.

    Returns ``None`` when ``source_vertex`` does not describe a split of ``mesh``: one entry per
    vertex, the originals ``0 … V-1`` first (each its own source), copies pointing at originals,
    and every copy at exactly its original's position (so an edited peer mesh is never welded
    into a different shape).
    """
    source = np.asarray(source_vertex)
    n_total = mesh.n_vertices
    chosen = list(names)
    if source.shape != (n_total,) or source.dtype.kind not in "iu" or any(
            name not in mesh.vertex_attributes for name in chosen):
        return None
    source = source.astype(np.int64)
    not_self = np.flatnonzero(source != np.arange(n_total))
    n_vertices = int(not_self[0]) if len(not_self) else n_total
    copies = source[n_vertices:]
    if np.any(copies < 0) or np.any(copies >= n_vertices):
        return None
    vertices = mesh.vertices
    if not np.array_equal(vertices[n_vertices:].view(np.uint64), vertices[copies].view(np.uint64)):
        return None
    corner_vertex = mesh.face_indices
    return Mesh(
        vertices[:n_vertices],
        source[corner_vertex].astype(np.int32),
        face_offsets=mesh.face_offsets,
        vertex_attributes={k: v[:n_vertices] for k, v in mesh.vertex_attributes.items() if k not in chosen},
        face_attributes=mesh.face_attributes,
        corner_attributes={**mesh.corner_attributes, **{name: mesh.vertex_attributes[name][corner_vertex]
                                                        for name in chosen}},
        allow_degenerate_faces=True,
    )


def to_peer_layout(mesh: Mesh, *, triangles: bool, per_vertex: bool, where: str) -> tuple[Mesh, list[str]]:
    """``mesh`` as a peer holds it, with the maps back as attributes.

    ``triangles``: polygons are triangulated, with face attributes ``source_face`` (T,) and
    ``source_corner`` (T, 3) (:func:`triangulate_with_map`).  ``per_vertex``: corner attributes
    become vertex attributes by :func:`split_corners`, with vertex attribute ``source_vertex``.
    Returns the mesh and the names of the corner attributes that were split (for
    :func:`from_peer_layout`).  A mesh that needs a map and already has an attribute of its name
    is refused with a :class:`ParameterError` naming it (``where`` is the calling function).
    """
    if triangles and mesh.n_faces and not mesh.is_triangle_mesh:
        for name in ("source_face", "source_corner"):
            if name in mesh.face_attributes:
                raise ParameterError(f"{where}: the polygons are triangulated and face attribute {name!r} would "
                                     "hold the map back to them; rename the mesh's own attribute")
        mesh, face_map = triangulate_with_map(mesh)
        mesh = mesh.copy_with(face_attributes={**mesh.face_attributes, "source_face": face_map.source_face,
                                               "source_corner": face_map.source_corner})
    split: list[str] = []
    if per_vertex and mesh.corner_attributes:
        if "source_vertex" in mesh.vertex_attributes:
            raise ParameterError(f"{where}: corner attributes are stored per vertex and vertex attribute "
                                 "'source_vertex' would hold the map back to them; rename the mesh's own attribute")
        split = list(mesh.corner_attributes)
        try:
            mesh, source_vertex = split_corners(mesh)
        except ParameterError as error:
            raise ParameterError(f"{where}: {error}") from None
        mesh = mesh.copy_with(vertex_attributes={**mesh.vertex_attributes, "source_vertex": source_vertex})
    return mesh, split


def from_peer_layout(mesh: Mesh, corner_names: Iterable[str] = ()) -> Mesh:
    """Undo :func:`to_peer_layout` where the maps are present and still fit; otherwise ``mesh`` as it is.

    ``source_vertex`` (with ``corner_names``, the attributes that were split) welds the copied
    vertices back; ``source_face`` with ``source_corner`` restores the polygons.  A map that no
    longer fits (the peer's mesh was edited) is left in place as an ordinary attribute.
    """
    names = list(corner_names)
    if names and "source_vertex" in mesh.vertex_attributes:
        bare = mesh.copy_with(vertex_attributes={k: v for k, v in mesh.vertex_attributes.items()
                                                 if k != "source_vertex"})
        welded = weld_corners(bare, mesh.vertex_attributes["source_vertex"], names)
        if welded is not None:
            mesh = welded
    faces = mesh.face_attributes
    if "source_face" in faces and "source_corner" in faces:
        bare = mesh.copy_with(face_attributes={k: v for k, v in faces.items()
                                               if k not in ("source_face", "source_corner")})
        restored = restore_polygons(bare, faces["source_face"], faces["source_corner"])
        if restored is not None:
            mesh = restored
    return mesh


def _row_ids(columns: list[npt.NDArray[np.generic]], n_rows: int) -> npt.NDArray[np.int64]:
    """An id per row of the side-by-side ``columns``: equal ids for bit-identical rows."""
    raw = np.concatenate([np.ascontiguousarray(c).reshape(n_rows, -1).view(np.uint8).reshape(n_rows, -1)
                          for c in columns], axis=1)
    rows = np.ascontiguousarray(raw).view(np.dtype((np.void, raw.shape[1]))).ravel()
    ids: npt.NDArray[np.int64] = np.unique(rows, return_inverse=True)[1].astype(np.int64).ravel()
    return ids

