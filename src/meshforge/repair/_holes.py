"""Holes: the inventory of boundary loops (:func:`holes`) and Liepa's filling (:func:`fill_holes`).

Liepa's three steps (P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry
Processing 2003), each on every selected hole:

1. *triangulate* the boundary loop by the minimum (max dihedral, area) weight dynamic programme
   (:func:`~meshforge.repair.minimum_weight_triangulation`), never re-using an edge the mesh has;
2. *refine*: split a patch triangle at its centroid v_c when α‖v_c − v_m‖ > max(σ(v_c), σ(v_m))
   for its three corners m, where σ of a boundary vertex is the mean length of its edges in the
   surrounding mesh and σ(v_c) the mean of the corners' σ; then flip patch edges that are not
   Delaunay (the opposite vertex inside the other triangle's smallest circumsphere); repeat
   until nothing splits (:mod:`._refine`, on the editing core's ``split_face``, ``flip`` and
   ``is_flip_ok``);
3. *fair* the patch's interior vertices: U²_ω = 0 (C1, the bi-Laplacian) or U_ω = 0 (C0) with
   the mesh around fixed (:func:`meshforge.smoothing.fair` on the patch and the faces around its
   rim).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, SolverError
from ..mesh import INDEX_DTYPE, Mesh
from ._triangulation import minimum_weight_triangulation

if TYPE_CHECKING:
    from ..halfedge import HalfEdges

__all__ = ["Hole", "FillResult", "holes", "fill_holes", "DP_LIMIT", "BORDER_FRACTION"]

DP_LIMIT = 400
"""Holes with more boundary edges are first cut in two along their shortest balanced chord (and
so on) before the O(n³)-time, O(n²)-memory programme runs on the parts (400 edges: ~0.3 s, 7 MB)."""

BORDER_FRACTION = 0.3
"""The largest loop of a component is its *outer border* (not a hole) when a patch over it would
be at least this fraction of the component's area: a sheet's rim, a scan's outline, an island."""

_FAIRING = {"C0": 1, "C1": 2}


HoleSelection = Union[Callable[["Hole"], object], Sequence[int], ArrayLike, str, None]
"""``fill_holes(holes=...)``: ``None`` (the holes not on a border), ``"all"``, hole indices or a predicate."""

@dataclass(frozen=True)
class Hole:
    """One boundary loop of a mesh, as :func:`holes` lists it.

    ``vertices`` in the order of the boundary half-edges (the faces beside them on the left when
    seen from outside); ``perimeter`` and ``diameter`` (the diagonal of the loop's bounding box)
    in mesh units; ``area`` the estimate ‖½ Σ p_j × p_{j+1}‖ of a patch over it (exact for a
    planar loop); ``component`` the connected component it bounds; ``border``: the loop is the
    outer border of an open surface (see :data:`BORDER_FRACTION`), which :func:`fill_holes`
    leaves open by default.
    """

    index: int
    vertices: np.ndarray = field(repr=False, compare=False)
    edges: int
    perimeter: float
    diameter: float
    area: float
    component: int
    border: bool

    def to_dict(self) -> dict[str, object]:
        return {"index": self.index, "edges": self.edges, "perimeter": self.perimeter, "diameter": self.diameter,
                "area": self.area, "component": self.component, "border": self.border}


@dataclass(frozen=True)
class FillResult:
    """What :func:`fill_holes` did.

    ``holes``: boundary loops found; ``filled``: indices (into :func:`holes`) of the holes
    closed; ``left_open``: (index, reason) of the others — ``"border"`` (an open surface's
    outline), ``"not selected"`` (by ``max_edges``, ``max_diameter`` or ``holes``),
    ``"non-manifold"`` (every triangulation would repeat an edge of the mesh), ``"island"``
    (another component lies in the hole, which a patch would cross); ``split``: the
    filled holes longer than :data:`DP_LIMIT` edges that were cut into parts first;
    ``faces_added``, ``vertices_added``; ``max_dihedral``: the largest dihedral angle (degrees)
    of the triangulations before refinement; ``refinement_rounds``; ``fairing``: what fairing
    ran (``"C1 cotan"`` …, ``"none"``, or the fallback used).  ``patch_faces`` (left out of
    :meth:`to_dict`): the ids of the new faces in the output.
    """

    holes: int
    filled: tuple[int, ...]
    left_open: tuple[tuple[int, str], ...]
    split: tuple[int, ...]
    faces_added: int
    vertices_added: int
    max_dihedral: float
    refinement_rounds: int
    fairing: str
    patch_faces: np.ndarray = field(repr=False, compare=False)

    @property
    def holes_left(self) -> int:
        """Holes (not borders) still open."""
        return sum(1 for _, reason in self.left_open if reason != "border")

    def to_dict(self) -> dict[str, object]:
        return {"holes": self.holes, "filled": len(self.filled), "holes_left": self.holes_left,
                "left_open": [{"hole": int(i), "reason": r} for i, r in self.left_open],
                "split": [int(i) for i in self.split], "faces_added": self.faces_added,
                "vertices_added": self.vertices_added, "max_dihedral": self.max_dihedral,
                "refinement_rounds": self.refinement_rounds, "fairing": self.fairing}


# ---------------------------------------------------------------------------------------- inventory
def holes(mesh: Mesh) -> list[Hole]:
    """Every boundary loop of a mesh with its size, a patch-area estimate and whether it is a border.

    A hole is a cycle of boundary edges (edges with one face), traced along the boundary
    half-edges (Liepa 2003, "identifying holes").  Per loop: edge count, perimeter, bounding-box
    diagonal, the vector-area estimate ‖½ Σ p_j × p_{j+1}‖ of a patch, its component, and
    whether it is that component's outer border: its largest loop when the estimate reaches
    :data:`BORDER_FRACTION` of the component's area.

    Parameters
    ----------
    mesh : Mesh
        Any mesh whose faces form an oriented manifold (``meshforge.repair.repair`` makes one).

    Returns
    -------
    list of Hole
        In the order of ``mesh.halfedges.boundary_loops()``.
    """
    he = mesh.halfedges
    loops = he.boundary_loops()
    if not loops:
        return []
    components = he.components()
    p = mesh.vertices
    component_area = np.bincount(components.face_labels, weights=mesh.face_areas, minlength=components.count)
    rows = []
    for loop in loops:
        q = p[loop]
        nxt = np.roll(q, -1, axis=0)
        vector_area = 0.5 * np.cross(q - q.mean(axis=0), nxt - q.mean(axis=0)).sum(axis=0)
        rows.append((float(np.linalg.norm(nxt - q, axis=1).sum()), float(np.linalg.norm(q.max(0) - q.min(0))),
                     float(np.linalg.norm(vector_area)), int(components.vertex_labels[loop[0]])))
    border = np.zeros(len(loops), bool)
    for c in np.unique([r[3] for r in rows]):
        members = [i for i, r in enumerate(rows) if r[3] == c]
        largest = max(members, key=lambda i: rows[i][2])
        border[largest] = rows[largest][2] >= BORDER_FRACTION * component_area[c]
    return [Hole(index=i, vertices=loop, edges=len(loop), perimeter=r[0], diameter=r[1], area=r[2],
                 component=r[3], border=bool(border[i])) for i, (loop, r) in enumerate(zip(loops, rows))]


# ---------------------------------------------------------------------------------------- filling
def fill_holes(mesh: Mesh, *, max_edges: int | None = None, max_diameter: float | None = None,
               holes: HoleSelection = None,
               refine: bool = True, density: float = 2.0 ** 0.5, fair: str | None = "C1",
               weights: str = "cotan") -> tuple[Mesh, FillResult]:
    """Close holes by Liepa's triangulate–refine–fair: patches that blend with the surface around.

    Steps (module docstring): minimum (max dihedral, area) triangulation of each boundary loop
    by dynamic programming; refinement — split at the centroid v_c when
    α‖v_c − v_m‖ > max(σ(v_c), σ(v_m)) for all three corners, Delaunay flips — until the patch
    density matches the mesh around; fairing U²_ω(v) = 0 (C1) or U_ω(v) = 0 (C0) of the new
    vertices with the surrounding rings fixed.  New faces run the way the faces around them do
    (consistent orientation); numeric vertex attributes are interpolated at new vertices, face
    attributes copied from a face beside the hole.  P. Liepa, "Filling Holes in Meshes", SGP 2003.

    Parameters
    ----------
    mesh : Mesh
        An oriented manifold (``meshforge.repair.repair`` makes one); polygons are kept, the
        patches are triangles.
    max_edges : int, optional
        Fill only holes of at most this many boundary edges (MeshLab's "max size to be closed";
        default: no limit).
    max_diameter : float, optional
        Fill only holes whose bounding-box diagonal is at most this (mesh units).
    holes : callable, sequence of int or "all", optional
        Which holes to fill: a predicate on :class:`Hole`, hole indices (of :func:`holes`), or
        ``"all"`` to include borders.  Default: every hole that is not an open surface's border
        (so that a sheet is never capped by accident).  ``max_edges`` and ``max_diameter`` apply
        as well.
    refine : bool, default True
        Refine the patches to the density around them (else the bare triangulation).
    density : float, default √2
        Liepa's density factor α: larger gives more, smaller triangles.
    fair : {"C1", "C0", None}, default "C1"
        Fair the refined patch: "C1" solves U²_ω = 0 (thin plate, tangent-continuous with the
        surface), "C0" U_ω = 0 (membrane), None keeps the refined, flat patch.
    weights : {"cotan", "uniform", "inverse-length"}, default "cotan"
        The umbrella weights ω of the fairing: Liepa's harmonic, uniform and scale-dependent.

    Returns
    -------
    (Mesh, FillResult)
        The original faces first, unchanged and in order, then the patches.
    """
    from ..smoothing._common import check_weights

    check_weights(weights)
    if fair not in (None, *_FAIRING):
        raise ParameterError(f"fair must be 'C1', 'C0' or None, got {fair!r}")
    if max_edges is not None and (int(max_edges) != max_edges or max_edges < 3):
        raise ParameterError(f"max_edges must be an integer >= 3 or None, got {max_edges!r}")
    if max_diameter is not None and not (np.isfinite(max_diameter) and max_diameter > 0):
        raise ParameterError(f"max_diameter must be a positive length or None, got {max_diameter!r}")
    density = float(density)
    if not (np.isfinite(density) and density > 0):
        raise ParameterError(f"density must be a positive number (Liepa's alpha, default sqrt 2), got {density}")
    inventory = globals()["holes"](mesh)
    chosen, left_open = _select(inventory, holes, max_edges, max_diameter)

    he = mesh.halfedges
    patches: list[tuple[Hole, NDArray[np.int32]]] = []
    split: list[int] = []
    angles: list[float] = []
    for hole, blocked in zip(chosen, _existing_diagonals(mesh, chosen)):
        triangles, angle, parted = _triangulate_hole(mesh, he, hole.vertices, blocked)
        if triangles is None:
            left_open.append((hole.index, "non-manifold"))
            continue
        patches.append((hole, triangles))
        angles.append(angle)
        if parted:
            split.append(hole.index)
    crossed = _islands_crossed(mesh, he, patches)
    if crossed:
        keep = [k for k in range(len(patches)) if k not in crossed]
        left_open.extend((patches[k][0].index, "island") for k in crossed)
        split = [i for i in split if i not in {patches[k][0].index for k in crossed}]
        patches, angles = [patches[k] for k in keep], [angles[k] for k in keep]
    left_open.sort()
    if not patches:
        return mesh, FillResult(holes=len(inventory), filled=(), left_open=tuple(left_open), split=(),
                                faces_added=0, vertices_added=0, max_dihedral=0.0, refinement_rounds=0,
                                fairing="none", patch_faces=np.zeros(0, INDEX_DTYPE))
    out, rounds, fairing = _build(mesh, he, patches, refine=refine, density=density, fair=fair, weights=weights)
    n_patch = out.n_faces - mesh.n_faces
    return out, FillResult(
        holes=len(inventory), filled=tuple(sorted(h.index for h, _ in patches)), left_open=tuple(left_open),
        split=tuple(split), faces_added=n_patch, vertices_added=out.n_vertices - mesh.n_vertices,
        max_dihedral=float(np.degrees(max(angles))), refinement_rounds=rounds, fairing=fairing,
        patch_faces=np.arange(mesh.n_faces, out.n_faces, dtype=INDEX_DTYPE))


# ---------------------------------------------------------------------------------------- steps
def _select(inventory: list[Hole], which: HoleSelection, max_edges: int | None,
            max_diameter: float | None) -> tuple[list[Hole], list[tuple[int, str]]]:
    """(holes to fill, [(index, reason) of the others])."""
    if which is None:
        wanted = [not h.border for h in inventory]
    elif isinstance(which, str):
        if which != "all":
            raise ParameterError(f"holes must be a predicate, hole indices or 'all', got {which!r}")
        wanted = [True] * len(inventory)
    elif callable(which):
        wanted = [bool(which(h)) for h in inventory]
    else:
        indices = np.asarray(which).ravel()
        if indices.size and (indices.dtype.kind not in "iu" or indices.min() < 0 or indices.max() >= len(inventory)):
            raise ParameterError(f"holes must be indices in 0..{len(inventory) - 1} of meshforge.repair.holes(mesh), "
                                 f"got {which!r}")
        wanted = np.isin(np.arange(len(inventory)), indices).tolist()
    chosen: list[Hole] = []
    left: list[tuple[int, str]] = []
    for hole, want in zip(inventory, wanted):
        fits = (max_edges is None or hole.edges <= max_edges) and (max_diameter is None or hole.diameter <= max_diameter)
        if want and fits:
            chosen.append(hole)
        else:
            left.append((hole.index, "border" if hole.border and which is None else "not selected"))
    return chosen, left


def _existing_diagonals(mesh: Mesh, chosen: list[Hole]) -> list[NDArray[np.bool_]]:
    """Per hole, an (n, n) bool matrix: which pairs of its loop's vertices an edge joins already.

    Loops of a manifold never share a vertex, so a patch's new edges join vertices of its own
    loop only and cannot collide with another hole's: the mesh's edges are all there is to check.
    """
    loop_of = np.full(mesh.n_vertices, -1, np.int64)
    position = np.zeros(mesh.n_vertices, np.int64)
    for k, hole in enumerate(chosen):
        loop_of[hole.vertices] = k
        position[hole.vertices] = np.arange(hole.edges)
    a, b = mesh.edges[:, 0], mesh.edges[:, 1]
    same = (loop_of[a] >= 0) & (loop_of[a] == loop_of[b])
    blocked = [np.zeros((h.edges, h.edges), bool) for h in chosen]
    for k, i, j in zip(loop_of[a[same]], position[a[same]], position[b[same]]):
        blocked[k][i, j] = blocked[k][j, i] = True
    return blocked


def _triangulate_hole(mesh: Mesh, he: HalfEdges, loop: NDArray[np.int32],
                      blocked: NDArray[np.bool_]) -> tuple[NDArray[np.int32] | None, float, bool]:
    """(triangles as vertex ids or None, max dihedral in radians, whether the loop was cut first)."""
    loop = np.asarray(loop, dtype=np.int64)
    n = len(loop)
    if n < 3:
        return None, 0.0, False
    # the face across each boundary edge loop[j] → loop[j+1]: the twin of the boundary half-edge
    outgoing = he.vertex_he[loop]
    across = he.he_face[outgoing ^ 1]
    edge_normals = np.where((across >= 0)[:, None], mesh.face_normals[np.maximum(across, 0)], 0.0)
    pieces = [(np.arange(n), edge_normals)]
    triangles, angle = [], 0.0
    while pieces:
        corners, normals = pieces.pop()
        m = len(corners)
        if m > DP_LIMIT:
            a, b = _balanced_chord(mesh.vertices[loop[corners]], blocked[np.ix_(corners, corners)])
            if a < 0:
                return None, 0.0, True
            chord = np.zeros((1, 3))  # an inner edge: nothing beyond it to compare with
            pieces.append((corners[a:b + 1], np.concatenate([normals[a:b], chord])))
            pieces.append((np.concatenate([corners[b:], corners[:a + 1]]),
                           np.concatenate([normals[b:], normals[:a], chord])))
            blocked[corners[a], corners[b]] = blocked[corners[b], corners[a]] = True
            continue
        local, piece_angle, _ = minimum_weight_triangulation(mesh.vertices[loop[corners]], edge_normals=normals,
                                                             forbidden=blocked[np.ix_(corners, corners)])
        if local is None:
            return None, 0.0, n > DP_LIMIT
        triangles.append(loop[corners[local]])
        angle = max(angle, piece_angle)
    return np.concatenate(triangles).astype(INDEX_DTYPE), angle, n > DP_LIMIT


def _islands_crossed(mesh: Mesh, he: HalfEdges, patches: list[tuple[Hole, NDArray[np.int32]]]) -> set[int]:
    """The patches (by position) that another component comes close to: an island inside the
    hole, which a patch would cross (Liepa's method ignores islands).  Close: within the mean
    edge length at the rim plus a tenth of the hole's diameter of the (unrefined) patch."""
    labels = he.components().vertex_labels
    if len(patches) == 0 or labels.max() < 1:
        return set()
    from ..geometry.spatial import BVH

    triangles = np.concatenate([t for _, t in patches])
    owner = np.concatenate([np.full(len(t), k) for k, (_, t) in enumerate(patches)])
    bvh = BVH(Mesh(mesh.vertices, triangles, allow_degenerate_faces=True))
    sigma = _boundary_sigma(mesh)
    reach = np.array([sigma[h.vertices].mean() + 0.1 * h.diameter for h, _ in patches])
    component = np.array([h.component for h, _ in patches])
    low = np.min([mesh.vertices[h.vertices].min(axis=0) - r for (h, _), r in zip(patches, reach)], axis=0)
    high = np.max([mesh.vertices[h.vertices].max(axis=0) + r for (h, _), r in zip(patches, reach)], axis=0)
    near = np.flatnonzero((labels >= 0) & (mesh.vertices >= low).all(axis=1) & (mesh.vertices <= high).all(axis=1))
    if not len(near):
        return set()
    distance, face = bvh.closest_point(mesh.vertices[near])[:2]
    k = owner[np.asarray(face, dtype=np.int64)]
    hit = (labels[near] != component[k]) & (np.asarray(distance) <= reach[k])
    return set(np.unique(k[hit]).tolist())


def _balanced_chord(points: np.ndarray, blocked: np.ndarray) -> tuple[int, int]:
    """(a, b), a < b: the shortest chord not in the mesh that cuts the loop into parts of n/3 … 2n/3."""
    n = len(points)
    best, pair = np.inf, (-1, -1)
    for a in range(n):
        b = np.arange(a + n // 3, min(a + 2 * n // 3, n - 1) + 1)
        if not len(b):
            continue
        d = np.linalg.norm(points[b] - points[a], axis=1)
        d[blocked[a, b]] = np.inf
        k = int(np.argmin(d))
        if d[k] < best:
            best, pair = d[k], (a, int(b[k]))
    return pair


def _build(mesh: Mesh, he: HalfEdges, patches: list[tuple[Hole, NDArray[np.int32]]], *, refine: bool, density: float, fair: str | None,
           weights: str) -> tuple[Mesh, int, str]:
    """The output mesh: the original faces, then the refined and faired patches."""
    from ._refine import refine_patches

    triangles = np.concatenate([t for _, t in patches])
    label = np.concatenate([np.full(len(t), k, INDEX_DTYPE) for k, (_, t) in enumerate(patches)])
    rounds = 0
    new_points = np.zeros((0, 3))
    vertex_rows: dict[str, NDArray[Any]] = {}
    if refine:
        sigma = _boundary_sigma(mesh)
        triangles, label, new_points, vertex_rows, rounds = refine_patches(mesh, triangles, label, sigma, density)
    n_v = mesh.n_vertices
    vertices = np.concatenate([mesh.vertices, new_points])
    fairing = "none"
    if fair is not None and len(new_points):
        vertices, fairing = _fair(mesh, vertices, triangles, n_v, order=_FAIRING[fair], weights=weights,
                                  name=fair)
    # face attributes of a patch: those of a face beside its hole
    beside = np.array([he.he_face[he.vertex_he[hole.vertices[0]] ^ 1] for hole, _ in patches], dtype=np.int64)
    face_attributes = {k: np.concatenate([v, v[beside[label]]]) for k, v in mesh.face_attributes.items()}
    vertex_attributes = {}
    for name, values in mesh.vertex_attributes.items():
        extra = vertex_rows.get(name)
        if extra is None:  # not numeric, or nothing was refined: the nearest boundary vertex's value
            extra = values[_nearest_rim_vertex(vertices, n_v, patches, label, triangles)]
        vertex_attributes[name] = np.concatenate([values, extra.astype(values.dtype)])
    corner_attributes = {}
    if mesh.corner_attributes:
        corner_vertex = triangles.ravel()
        source = _corner_source(mesh, corner_vertex, vertices, n_v, patches, label, triangles)
        corner_attributes = {k: np.concatenate([v, v[source]]) for k, v in mesh.corner_attributes.items()}
    offsets = np.concatenate([mesh.face_offsets, mesh.face_offsets[-1] + 3 * np.arange(1, len(triangles) + 1)])
    out = Mesh(vertices, np.concatenate([mesh.face_indices, triangles.ravel()]).astype(INDEX_DTYPE),
               face_offsets=offsets.astype(INDEX_DTYPE), vertex_attributes=vertex_attributes,
               face_attributes=face_attributes, corner_attributes=corner_attributes,
               allow_degenerate_faces=True)
    return out, rounds, fairing


def _boundary_sigma(mesh: Mesh) -> np.ndarray:
    """(V,) σ(v): the mean length of the edges at v in the mesh (Liepa's boundary edge-length data)."""
    edges = mesh.edges
    lengths = mesh.edge_lengths
    total = np.bincount(edges.ravel(), weights=np.repeat(lengths, 2), minlength=mesh.n_vertices)
    count = np.bincount(edges.ravel(), minlength=mesh.n_vertices)
    return np.divide(total, count, out=np.zeros(mesh.n_vertices), where=count > 0)


def _fair(mesh: Mesh, vertices: NDArray[np.float64], triangles: NDArray[np.int32], n_v: int, *, order: int,
          weights: str, name: str) -> tuple[NDArray[np.float64], str]:
    """Fair the new vertices on a local mesh: the patches and the faces at their rims (all that
    U² of a new vertex reaches).  Falls back to uniform weights if the cotangent system
    is singular (degenerate triangles around a hole)."""
    from ..smoothing import fair as fair_region

    rim = np.zeros(len(vertices), bool)
    rim[triangles.ravel()] = True
    rim[n_v:] = False
    # U² at a new vertex reaches the Laplacians of the rim vertices: all their faces come along
    near = np.flatnonzero(np.add.reduceat(rim[mesh.face_indices], mesh.face_offsets[:-1]) > 0)
    ring_faces = _faces_of(mesh, near)
    faces = np.concatenate([ring_faces, triangles]).reshape(-1, 3)
    used = np.unique(faces)
    local = np.full(len(vertices), -1, np.int64)
    local[used] = np.arange(len(used))
    sub = Mesh(vertices[used], local[faces].astype(INDEX_DTYPE), allow_degenerate_faces=True)
    free = used >= n_v
    for w in (weights, "uniform"):
        try:
            faired = fair_region(sub, free, order=order, weights=w)
        except SolverError:
            continue
        if np.isfinite(faired.vertices).all():
            out = np.array(vertices)
            out[used] = faired.vertices
            return out, f"{name} {w}" + ("" if w == weights else f" (fallback: {weights} was singular)")
    return vertices, "none (the fairing system was singular)"


def _faces_of(mesh: Mesh, faces: NDArray[np.intp]) -> NDArray[np.int32]:
    """(k, 3) triangles of the given faces (polygons fanned: fairing weights need triangles)."""
    tri = mesh.triangulate()
    if tri is mesh:
        return mesh.faces[faces]
    return tri.faces[np.isin(tri.face_attributes["source_face"], faces)]


def _nearest_rim_vertex(vertices: NDArray[np.float64], n_v: int, patches: list[tuple[Hole, NDArray[np.int32]]], label: NDArray[np.int32],
                        triangles: NDArray[np.int32]) -> NDArray[np.int64]:
    """For each new vertex, the closest vertex of its hole's boundary loop."""
    n_new = len(vertices) - n_v
    if n_new == 0:
        return np.zeros(0, np.int64)
    owner = np.full(n_new, -1, np.int64)
    new = triangles.ravel() >= n_v
    owner[triangles.ravel()[new] - n_v] = np.repeat(label, 3)[new]
    nearest = np.empty(n_new, np.int64)
    for k, (hole, _) in enumerate(patches):
        mine = np.flatnonzero(owner == k)
        if len(mine):
            d = np.linalg.norm(vertices[n_v + mine, None] - vertices[hole.vertices][None], axis=2)
            nearest[mine] = hole.vertices[np.argmin(d, axis=1)]
    return nearest


def _corner_source(mesh: Mesh, corner_vertex: NDArray[np.int32], vertices: NDArray[np.float64], n_v: int,
                   patches: list[tuple[Hole, NDArray[np.int32]]], label: NDArray[np.int32], triangles: NDArray[np.int32]) -> NDArray[np.int64]:
    """For each patch corner, an original corner whose values it takes: one at the same vertex for
    a rim vertex, one at the nearest rim vertex for a new vertex."""
    first_corner = np.full(mesh.n_vertices, 0, np.int64)
    first_corner[mesh.face_indices[::-1]] = np.arange(mesh.n_corners - 1, -1, -1)
    target = corner_vertex.astype(np.int64).copy()
    new = target >= n_v
    if new.any():
        target[new] = _nearest_rim_vertex(vertices, n_v, patches, label, triangles)[target[new] - n_v]
    return first_corner[target]

