"""Removing what a face list should not hold: duplicate vertices, degenerate, duplicate faces, unused vertices.

Definitions (those of :mod:`meshforge.analysis`, so that ``analyze`` of the result counts zero):

- *duplicate vertices*: positions within ``merge_distance`` of each other, grouped transitively
  (connected components of the "within distance" graph; 0 means exactly equal coordinates, with
  −0.0 = 0.0); each group becomes its lowest-numbered vertex, which does not move;
- *degenerate face*: uses a vertex more than once (after merging);
- *zero-area face* (only with ``area_tolerance``): |vector area| ≤ tolerance × (longest side)²,
  a scale-free test — a needle or a cap with collinear corners;
- *duplicate face*: the same vertices (as a multiset) as an earlier face, in any rotation or
  orientation; the first is kept;
- *unreferenced vertex*: used by no face.

The operations of MeshLab's ``Remove Duplicate Vertices / Faces``, ``Remove Unreferenced
Vertices`` and trimesh's ``merge_vertices`` / ``unique_faces`` (Botsch, Kobbelt, Pauly, Alliez &
Lévy, *Polygon Mesh Processing*, 2010, ch. 8), over flat arrays: an exact hash for equal
positions, then a k-d tree over the distinct positions for a distance, a hash of sorted corner lists for faces.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._kernels import group_equal_rows, union_find
from ..mesh import INDEX_DTYPE, Mesh
from ..errors import ParameterError

__all__ = ["CleanReport", "clean"]


@dataclass(frozen=True)
class CleanReport:
    """What :func:`clean` did.

    Counts of removed elements: ``merged_vertices`` (vertices merged into an earlier one),
    ``degenerate_faces``, ``zero_area_faces``, ``duplicate_faces``, ``unreferenced_vertices``;
    sizes before and after.  Index maps (left out by :meth:`to_dict`): ``vertex_map`` (V_in,)
    and ``face_map`` (F_in,) give the output element of every input element (−1: removed; a
    merged vertex maps to the vertex it was merged into, when that survives), ``vertex_source``
    (V_out,) and ``face_source`` (F_out,) the input element of every output element.
    """

    vertices_before: int
    faces_before: int
    vertices: int
    faces: int
    merged_vertices: int
    degenerate_faces: int
    zero_area_faces: int
    duplicate_faces: int
    unreferenced_vertices: int
    vertex_map: np.ndarray = field(repr=False, compare=False)
    face_map: np.ndarray = field(repr=False, compare=False)
    vertex_source: np.ndarray = field(repr=False, compare=False)
    face_source: np.ndarray = field(repr=False, compare=False)

    _COUNTS = ("vertices_before", "faces_before", "vertices", "faces", "merged_vertices", "degenerate_faces",
               "zero_area_faces", "duplicate_faces", "unreferenced_vertices")

    def to_dict(self) -> dict[str, int]:
        return {key: int(getattr(self, key)) for key in self._COUNTS}


def clean(mesh: Mesh, *, merge_distance: float = 0.0, remove_degenerate: bool = True,
          remove_duplicate_faces: bool = True, remove_unreferenced: bool = True,
          area_tolerance: float | None = None) -> tuple[Mesh, CleanReport]:
    """Merge duplicate vertices, then drop degenerate and duplicate faces and unreferenced vertices.

    Steps in this order (definitions in the module docstring): merge vertices within
    ``merge_distance``; drop faces that repeat a vertex, and zero-area faces when
    ``area_tolerance`` is given; drop duplicate faces (keep the first); drop vertices no face
    uses.  Survivors keep their order and their vertex, face and corner attributes (a merged
    group keeps the attributes of its lowest-numbered vertex).

    Parameters
    ----------
    mesh : Mesh
    merge_distance : float, default 0.0
        Absolute distance (mesh units) within which vertices merge; 0 merges only exactly equal
        positions (unwelded STL-like input).  Groups are transitive: a chain of close vertices
        becomes one vertex.
    remove_degenerate : bool, default True
        Drop faces that use a vertex more than once (after merging).
    remove_duplicate_faces : bool, default True
        Drop faces with the same vertices as an earlier face, in any order.
    remove_unreferenced : bool, default True
        Drop vertices that no face uses (merged-away vertices are always dropped).
    area_tolerance : float, optional
        Also drop faces whose area is at most ``area_tolerance`` × their longest side squared
        (0 drops exactly flat faces).  Off by default: removing a zero-area face with three
        distinct corners opens a crack in an otherwise closed surface.

    Returns
    -------
    (Mesh, CleanReport)
    """
    merge_distance = float(merge_distance)
    if not np.isfinite(merge_distance) or merge_distance < 0:
        raise ParameterError(f"merge_distance must be a finite distance >= 0, got {merge_distance}")
    if area_tolerance is not None and not (np.isfinite(area_tolerance) and area_tolerance >= 0):
        raise ParameterError(f"area_tolerance must be a finite number >= 0 or None, got {area_tolerance}")
    n_vertices, n_faces = mesh.n_vertices, mesh.n_faces
    representative = _merge_groups(mesh.vertices, merge_distance)
    merged = Mesh(mesh.vertices, representative[mesh.face_indices], face_offsets=mesh.face_offsets,
                  allow_degenerate_faces=True)

    keep_face = np.ones(n_faces, dtype=bool)
    degenerate = merged.degenerate_faces() if remove_degenerate else np.zeros(0, INDEX_DTYPE)
    keep_face[degenerate] = False
    flat = np.zeros(n_faces, dtype=bool)
    if area_tolerance is not None:
        flat = keep_face & (merged.face_areas <= float(area_tolerance) * _longest_side(merged) ** 2)
        keep_face &= ~flat
    n_duplicate = 0
    if remove_duplicate_faces:
        survivors = np.flatnonzero(keep_face)
        idx, offsets, _ = _subset_faces(merged, survivors)
        subset = Mesh(merged.vertices, idx, face_offsets=offsets, allow_degenerate_faces=True)
        duplicate = survivors[subset.duplicate_faces()]
        keep_face[duplicate] = False
        n_duplicate = len(duplicate)

    kept_faces = np.flatnonzero(keep_face)
    idx, offsets, _ = _subset_faces(merged, kept_faces)
    keep_vertex = representative == np.arange(n_vertices)
    n_unreferenced = 0
    if remove_unreferenced:
        referenced = np.bincount(idx, minlength=n_vertices) > 0
        n_unreferenced = int(np.count_nonzero(keep_vertex & ~referenced))
        keep_vertex &= referenced
    vertex_source = np.flatnonzero(keep_vertex).astype(INDEX_DTYPE)
    new_index = np.full(n_vertices, -1, dtype=INDEX_DTYPE)
    new_index[vertex_source] = np.arange(len(vertex_source), dtype=INDEX_DTYPE)
    face_map = np.full(n_faces, -1, dtype=INDEX_DTYPE)
    face_map[kept_faces] = np.arange(len(kept_faces), dtype=INDEX_DTYPE)
    kept_corners = keep_face[mesh.corner_faces]

    out = Mesh(
        mesh.vertices[vertex_source],
        new_index[idx],
        face_offsets=offsets,
        vertex_attributes={k: v[vertex_source] for k, v in mesh.vertex_attributes.items()},
        face_attributes={k: v[kept_faces] for k, v in mesh.face_attributes.items()},
        corner_attributes={k: v[kept_corners] for k, v in mesh.corner_attributes.items()},
        allow_degenerate_faces=not remove_degenerate,
    )
    report = CleanReport(
        vertices_before=n_vertices, faces_before=n_faces, vertices=out.n_vertices, faces=out.n_faces,
        merged_vertices=int(n_vertices - np.count_nonzero(representative == np.arange(n_vertices))),
        degenerate_faces=len(degenerate), zero_area_faces=int(flat.sum()), duplicate_faces=n_duplicate,
        unreferenced_vertices=n_unreferenced,
        vertex_map=_readonly(new_index[representative]), face_map=_readonly(face_map),
        vertex_source=_readonly(vertex_source), face_source=_readonly(kept_faces.astype(INDEX_DTYPE)),
    )
    return out, report


# ---------------------------------------------------------------------------------------- steps
def _merge_groups(vertices: np.ndarray, distance: float) -> np.ndarray:
    """(V,) the lowest-numbered vertex of each vertex's group (itself when alone).

    Equal positions first, by an exact hash of the coordinates (as the STL reader welds);
    for ``distance > 0`` the distinct positions within ``distance`` of each other, found by a
    k-d tree, are then joined by union–find.
    """
    n = len(vertices)
    if n == 0:
        return np.zeros(0, INDEX_DTYPE)
    group, first = group_equal_rows(vertices)  # numbered by first appearance; -0.0 = 0.0
    n_groups = len(first)
    if distance > 0 and n_groups > 1:
        from scipy.spatial import cKDTree

        pairs = cKDTree(vertices[first]).query_pairs(r=distance, output_type="ndarray")
        pairs = pairs.astype(INDEX_DTYPE)
        _, label = union_find(n_groups, pairs[:, 0].copy(), pairs[:, 1].copy())  # numbered by smallest group
        group = label[group]
    lowest = np.empty(int(group.max()) + 1, dtype=INDEX_DTYPE)
    lowest[group[::-1]] = np.arange(n - 1, -1, -1, dtype=INDEX_DTYPE)  # the last write is the lowest vertex
    return lowest[group]


def _subset_faces(mesh: Mesh, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR (indices, offsets, degrees) of the listed faces of ``mesh``, in that order."""
    degrees = mesh.face_degrees[faces]
    offsets = np.zeros(len(faces) + 1, dtype=INDEX_DTYPE)
    np.cumsum(degrees, out=offsets[1:])
    keep = np.zeros(mesh.n_faces, dtype=bool)
    keep[faces] = True
    return mesh.face_indices[keep[mesh.corner_faces]], offsets, degrees


def _longest_side(mesh: Mesh) -> np.ndarray:
    """(F,) the longest side of each face."""
    p = mesh.vertices
    sides = np.linalg.norm(p[mesh.face_indices[mesh.corner_next]] - p[mesh.face_indices], axis=1)
    return np.maximum.reduceat(sides, mesh.face_offsets[:-1]) if mesh.n_faces else np.zeros(0)


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.flags.writeable = False
    return array
