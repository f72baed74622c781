"""Self-intersections: which faces cross each other (:func:`self_intersections`), and their removal
by cutting them out and filling the holes left (:func:`remove_self_intersections`).

Two faces intersect when they share a point beyond what they share by index: faces with a
common edge intersect only when they fold onto each other (coplanar, on the same side), faces
with a common vertex when the edge opposite it in one meets the other.  The pairs come from the
BVH's box-overlap traversal with a triangle–triangle test on every candidate pair
(:meth:`meshforge.geometry.spatial.BVH.overlapping_pairs`); the removal follows the
surface-oriented repair of Botsch, Kobbelt, Pauly, Alliez & Lévy, *Polygon Mesh Processing*
(2010), ch. 8: delete the offending faces and a ring around them, then fill the holes with
Liepa's method (P. Liepa, "Filling Holes in Meshes", SGP 2003).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NonManifoldVertexError, ParameterError
from ..mesh import INDEX_DTYPE, Mesh

__all__ = ["self_intersections", "remove_self_intersections", "SelfIntersectionResult"]


def self_intersections(mesh: Mesh, *, tolerance: float = 1e-10) -> np.ndarray:
    """The pairs of faces that intersect each other, as a (P, 2) int32 array (smaller id first, sorted).

    Faces sharing vertices are judged beyond what they share (module docstring); coplanar
    overlaps count; coincident vertices with different indices are not shared (so a duplicate
    sheet is reported).  Polygons are triangulated and their pairs reported by polygon.

    Parameters
    ----------
    mesh : Mesh
    tolerance : float, default 1e-10
        Faces closer than ``tolerance`` × the bounding-box diagonal intersect (touching counts).

    Returns
    -------
    (P, 2) int32
    """
    from ..geometry.spatial import BVH

    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ParameterError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    if mesh.n_faces < 2:
        return np.zeros((0, 2), np.int32)
    triangles = mesh.triangulate()
    flat = Mesh(triangles.vertices, triangles.faces, allow_degenerate_faces=True)
    pairs = BVH(flat).overlapping_pairs(tolerance=float(tolerance))
    if triangles is not mesh:
        source = triangles.face_attributes["source_face"]
        pairs = np.sort(source[pairs], axis=1)
        pairs = np.unique(pairs[pairs[:, 0] != pairs[:, 1]], axis=0)
    return pairs.astype(np.int32).reshape(-1, 2)


@dataclass(frozen=True)
class SelfIntersectionResult:
    """What :func:`remove_self_intersections` did.

    ``pairs_before`` / ``pairs_after``: intersecting face pairs; ``faces_removed``: faces cut
    out (over all rounds); ``rounds``: cut-and-fill rounds run; ``holes_filled``; ``holes_left``:
    holes the cut opened that could not be filled.
    """

    pairs_before: int
    pairs_after: int
    faces_removed: int
    rounds: int
    holes_filled: int
    holes_left: int

    def to_dict(self) -> dict[str, object]:
        return dict(self.__dict__)


def remove_self_intersections(mesh: Mesh, *, rings: int = 1, max_rounds: int = 3,
                              tolerance: float = 1e-10) -> tuple[Mesh, SelfIntersectionResult]:
    """Cut out the faces that intersect, with ``rings`` rings of faces around them, and fill the holes.

    Each round: find the intersecting pairs (:func:`self_intersections`), delete their faces
    and the faces within ``rings`` vertex rings of them (grown further where the cut would
    leave a vertex with two fans), drop the unused vertices, and fill every hole the cut opened
    with :func:`~meshforge.repair.fill_holes` (Liepa 2003).  Rounds repeat while pairs remain,
    at most ``max_rounds`` times; what is left is reported.

    Parameters
    ----------
    mesh : Mesh
        An oriented manifold.
    rings : int, default 1
        Vertex rings of faces removed around the intersecting faces (0: only those faces).
    max_rounds : int, default 3
    tolerance : float, default 1e-10
        As in :func:`self_intersections`.

    Returns
    -------
    (Mesh, SelfIntersectionResult)
    """
    from ._clean import clean
    from ._holes import fill_holes, holes

    if int(rings) != rings or rings < 0:
        raise ParameterError(f"rings must be an integer >= 0, got {rings!r}")
    if int(max_rounds) != max_rounds or max_rounds < 1:
        raise ParameterError(f"max_rounds must be an integer >= 1, got {max_rounds!r}")
    pairs = self_intersections(mesh, tolerance=tolerance)
    before = len(pairs)
    current = mesh
    removed = filled = left = rounds = 0
    while len(pairs) and rounds < max_rounds:
        rounds += 1
        cut = _grow(current, np.unique(pairs), int(rings))
        if not len(cut):
            break
        keep = np.ones(current.n_faces, bool)
        keep[cut] = False
        touched = np.zeros(current.n_vertices, bool)
        touched[_face_vertices(current, cut)] = True
        rest, report = clean(_subset(current, np.flatnonzero(keep)), remove_degenerate=False,
                             remove_duplicate_faces=False)
        removed += len(cut)
        mask = touched[report.vertex_source]
        opened = [h.index for h in holes(rest) if mask[h.vertices].any()]
        current, fill = fill_holes(rest, holes=opened)
        filled += len(fill.filled)
        left = sum(1 for _, reason in fill.left_open if reason == "non-manifold")
        pairs = self_intersections(current, tolerance=tolerance)
    return current, SelfIntersectionResult(pairs_before=before, pairs_after=len(pairs), faces_removed=removed,
                                           rounds=rounds, holes_filled=filled, holes_left=left)


def _grow(mesh: Mesh, faces: np.ndarray, rings: int) -> np.ndarray:
    """The faces within ``rings`` vertex rings of ``faces``, grown until no vertex keeps two fans;
    a component that would be cut out whole is kept instead (there would be nothing to fill)."""
    selected = np.zeros(mesh.n_faces, bool)
    selected[faces] = True
    corner_face = mesh.corner_faces
    for _ in range(rings):
        hit = np.zeros(mesh.n_vertices, bool)
        hit[mesh.face_indices[selected[corner_face]]] = True
        selected |= np.logical_or.reduceat(hit[mesh.face_indices], mesh.face_offsets[:-1])
    labels = mesh.halfedges.components().face_labels
    while True:
        whole = np.bincount(labels[selected], minlength=labels.max() + 1) == np.bincount(labels)
        selected &= ~whole[labels]
        rest = _subset(mesh, np.flatnonzero(~selected))
        try:
            rest.halfedges
            return np.flatnonzero(selected)
        except NonManifoldVertexError as error:
            pinched = np.zeros(mesh.n_vertices, bool)
            pinched[np.asarray(error.elements, dtype=np.int64)] = True
            selected |= np.logical_or.reduceat(pinched[mesh.face_indices], mesh.face_offsets[:-1])


def _subset(mesh: Mesh, faces: np.ndarray) -> Mesh:
    """The given faces of ``mesh`` (same vertices), with their face and corner attributes."""
    keep = np.zeros(mesh.n_faces, bool)
    keep[faces] = True
    corners = keep[mesh.corner_faces]
    degrees = mesh.face_degrees[faces]
    offsets = np.zeros(len(faces) + 1, dtype=INDEX_DTYPE)
    np.cumsum(degrees, out=offsets[1:])
    return Mesh(mesh.vertices, mesh.face_indices[corners], face_offsets=offsets,
                vertex_attributes=mesh.vertex_attributes,
                face_attributes={k: v[faces] for k, v in mesh.face_attributes.items()},
                corner_attributes={k: v[corners] for k, v in mesh.corner_attributes.items()},
                allow_degenerate_faces=True)


def _face_vertices(mesh: Mesh, faces: np.ndarray) -> np.ndarray:
    keep = np.zeros(mesh.n_faces, bool)
    keep[faces] = True
    return mesh.face_indices[keep[mesh.corner_faces]]
