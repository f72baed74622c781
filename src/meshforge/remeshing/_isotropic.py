"""Isotropic and adaptive remeshing: the Botsch–Kobbelt loop on the editing core.

Per iteration (Botsch & Kobbelt 2004, §4): split long edges, collapse short edges, flip toward
valence 6, tangential relaxation, projection onto the input.  The four local passes are numba
kernels over the editable state (:mod:`._passes`); projection is one batched closest-point query
of the input's own triangles (:class:`~meshforge.geometry.spatial.BVH`), and, for vertices on
a feature or boundary line, of the input's feature segments.  The sizing field is constant for
:func:`isotropic` and follows the curvature for :func:`adaptive` (Dunyach et al. 2013).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from ..errors import MeshError, NonManifoldError, ParameterError
from ..mesh import Mesh
from ._sizing import curvature_sizing, line_turns

if TYPE_CHECKING:
    from ..editing import EditState
    from ..geometry.spatial import BVH

__all__ = ["isotropic", "adaptive", "RemeshingResult"]

MAX_FACES = 100_000_000
"""Refuse a target length that would make more faces than this (est. area / (√3/4 · L²))."""

FOLD_ANGLE = 60.0
"""A collapse is refused when a surviving face would turn by more than this (degrees) or degenerate."""
FLIP_FOLD_ANGLE = 90.0
"""A flip is refused when the new pair's normals would differ by more than this (degrees) and by
more than the old pair's (a limit of 60° instead cost 2.4 % of the valence-6 vertices on a torus:
it refuses the flips that clear slivers)."""
MAX_REVERT_ROUNDS = 8
"""Rounds of putting back the vertices of faces that relaxation and projection folded over."""
CLEANUP_ANGLE = 30.0
"""The final clean-up works on the triangles with a corner angle below this (degrees)."""
CLEANUP_ROUNDS = 5
"""Sweeps of the final clean-up (it stops earlier once a sweep changes nothing)."""
CLEANUP_LONGEST_EDGE = 1.5
"""A clean-up collapse may leave edges up to this times L (the loop's bound is 4/3: on fandisk.off
that bound left 8 of the triangles below 30° away from corners, 1.4 left 3, 1.5 none)."""


@dataclass(frozen=True)
class RemeshingResult:
    """What a remeshing run did (lengths in mesh units)."""

    method: str
    iterations: int
    target_edge_length: float
    """The isotropic target L (for adaptive: the mean of the sizing field over the input vertices)."""
    min_length: float
    max_length: float
    vertices_before: int
    faces_before: int
    vertices_after: int
    faces_after: int
    splits: int
    collapses: int
    flips: int
    feature_edges: int
    """Input edges kept as features: sharp edges and (unless kept fixed) boundary edges."""
    corners: int
    """Input vertices pinned as feature corners (on a number of feature edges other than 0 and 2)."""
    nonmanifold_vertices_added: int
    """Vertex copies made by cutting non-manifold input (0 for manifold input)."""
    degenerate_faces_removed: int
    """Input faces dropped: those repeating a vertex and repeated faces (same three vertices)."""
    seconds: float

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


# ---------------------------------------------------------------------- public functions
def isotropic(mesh: Mesh, *, edge_length: float | None = None, relative_length: float | None = None,
              diagonal_fraction: float | None = None, iterations: int = 10, feature_angle: float = 45.0,
              features: bool = True, keep_boundary: bool = False, projection: bool = True,
              callback: Callable[[int], object] | None = None) -> tuple[Mesh, RemeshingResult]:
    """Isotropic remeshing toward one target edge length L (Botsch & Kobbelt's incremental loop).

    Each iteration: split every edge longer than 4/3 L at its midpoint; collapse every edge
    shorter than 4/5 L unless the link condition fails, a face would fold, or an edge longer than
    4/3 L would appear; flip an edge when that brings its four vertices closer to their ideal
    valence (6 inside; θ/60° triangles in each fan between feature or boundary edges, 4 edges on
    a straight boundary); move each vertex to the barycenter c of its neighbours (beside a
    feature line: the area-weighted centroid of its faces) projected into its tangent plane,
    p ← p + (I − n nᵀ)(c − p); project onto the input.
    After the last iteration one sweep flips every edge that is not locally Delaunay (Lawson),
    then each triangle still below 30° gets the first local change that raises its smallest
    angle: a flip, a collapse, a vertex move (checked as in L. A. Freitag's "smart" smoothing,
    1997) or a split, followed by a projection of the vertices it moved.
    The bounds 4/3 and 4/5 make a split or collapse land closest to L: |4/3 L − L| = |2/3 L − L|
    and |4/5 L − L| = |6/5 L − L|.

    M. Botsch, L. Kobbelt, "A Remeshing Approach to Multiresolution Modeling", Eurographics
    Symposium on Geometry Processing 2004; area-weighted centroids as in M. Dunyach,
    D. Vanderhaeghe, L. Barthe, M. Botsch, "Adaptive Remeshing for Real-Time Mesh Deformation",
    Eurographics 2013 short papers.

    Features (on by default): edges sharper than ``feature_angle`` and boundary edges are
    feature lines — never flipped, collapsed only along the line, split vertices projected onto
    the input's feature segments; corners (vertices on ≠ 2 feature edges) never move.
    Non-manifold input is cut into a manifold first (:func:`meshforge.repair.split_nonmanifold`);
    polygons are triangulated; faces repeating a vertex are dropped.  Topology is kept: the
    Euler characteristic and the boundary loops of every component.

    Parameters
    ----------
    mesh : Mesh
    edge_length : float, optional
        Target edge length L in mesh units.
    relative_length : float, optional
        L as a multiple of the mean input edge length.  Default (none of the three given): 1.0.
    diagonal_fraction : float, optional
        L as a fraction of the bounding-box diagonal (PyMeshLab's convention, e.g. 0.01).
    iterations : int, default 10
        Iterations of the loop (pmp-library's and gpytoolbox's default).
    feature_angle : float, default 45.0
        Dihedral angle in degrees above which an edge is a feature.
    features : bool, default True
        Detect sharp edges; ``False`` keeps only the boundary as a feature line.
    keep_boundary : bool, default False
        Keep the boundary exactly: boundary vertices pinned, boundary edges neither split nor
        collapsed.  By default boundary vertices slide along the input boundary.
    projection : bool, default True
        Project onto the input surface after each relaxation.
    callback : callable, optional
        Called with the iteration number (1-based) after each iteration.

    Returns
    -------
    (Mesh, RemeshingResult)
    """
    prepared = _checked(mesh, iterations, feature_angle)
    length = _target_length(prepared.mesh, edge_length, relative_length, diagonal_fraction)
    sizing = np.full(prepared.mesh.n_vertices, length)
    return _remesh(prepared, sizing, "isotropic", length, length, length, iterations, feature_angle, features,
                   keep_boundary, projection, callback, None)


def adaptive(mesh: Mesh, *, min_length: float | None = None, max_length: float | None = None,
             approximation_error: float | None = None, iterations: int = 10, feature_angle: float = 45.0,
             features: bool = True, keep_boundary: bool = False, projection: bool = True,
             callback: Callable[[int], object] | None = None) -> tuple[Mesh, RemeshingResult]:
    """Curvature-adaptive remeshing: the same loop with a sizing field L(x) from the curvature.

    L(x) = √(6ε/κ(x) − 3ε²), clamped to [min_length, max_length], with κ the largest absolute
    principal curvature and ε the approximation error: the edge length at which a chord of a
    circle of radius 1/κ stays within ε of it (Dunyach et al. 2013, Eq. 1).  An edge is split
    above 4/3 and collapsed below 4/5 of the smaller sizing of its ends; new vertices take the
    sizing of the input at their projection.

    M. Dunyach, D. Vanderhaeghe, L. Barthe, M. Botsch, "Adaptive Remeshing for Real-Time Mesh
    Deformation", Eurographics 2013 short papers; the loop of M. Botsch, L. Kobbelt, "A
    Remeshing Approach to Multiresolution Modeling", SGP 2004.

    Parameters
    ----------
    mesh : Mesh
    min_length, max_length : float, optional
        Bounds of the sizing field in mesh units; defaults 0.2 and 5 times the mean input edge
        length.
    approximation_error : float, optional
        ε in mesh units; default 0.001 of the bounding-box diagonal.
    iterations, feature_angle, features, keep_boundary, projection, callback
        As in :func:`isotropic`.

    Returns
    -------
    (Mesh, RemeshingResult)
    """
    prepared = _checked(mesh, iterations, feature_angle)
    base = prepared.mesh
    mean_edge = float(base.edge_lengths.mean()) if len(base.edges) else 0.0
    low = 0.2 * mean_edge if min_length is None else _positive("min_length", min_length)
    high = 5.0 * mean_edge if max_length is None else _positive("max_length", max_length)
    if not low > 0:
        raise ParameterError("adaptive: the mesh has no edge of positive length to derive min_length from; "
                             "give min_length and max_length")
    if high < low:
        raise ParameterError(f"max_length must be at least min_length ({low:g}), got {high:g}")
    error = 1e-3 * base.bbox_diagonal if approximation_error is None else \
        _positive("approximation_error", approximation_error)
    sizing = curvature_sizing(base, _feature_lines(base, feature_angle, features, keep_boundary), error, low, high)
    _check_face_estimate(base, low)
    return _remesh(prepared, sizing, "adaptive", float(sizing.mean()), low, high, iterations, feature_angle, features,
                   keep_boundary, projection, callback, sizing)


# ---------------------------------------------------------------------- preparation
@dataclass
class _Prepared:
    mesh: Mesh
    vertices_before: int
    faces_before: int
    added_vertices: int
    removed_faces: int


def _prepare(mesh: Mesh) -> _Prepared:
    """A triangle mesh that builds half-edges: triangulated, without faces repeating a vertex, cut if non-manifold."""
    if not isinstance(mesh, Mesh):
        raise ParameterError(f"mesh must be a meshforge.Mesh, got {type(mesh).__name__}")
    before_v, before_f = mesh.n_vertices, mesh.n_faces
    if mesh.n_faces == 0:
        raise MeshError("remeshing needs a mesh with faces; this one has none")
    work = mesh if mesh.is_triangle_mesh else mesh.triangulate()
    removed = 0
    degenerate = work.degenerate_faces()
    if len(degenerate):
        removed = int(len(degenerate))
        work = _without_faces(work, degenerate)
        if work.n_faces == 0:
            raise MeshError("remeshing: every face repeats a vertex; nothing to remesh")
    duplicate = work.duplicate_faces()
    if len(duplicate):
        # Two faces on the same three vertices make a two-triangle pillow or a doubled sheet:
        # keep the first (the cut below separates the rest cleanly).
        removed += int(len(duplicate))
        work = _without_faces(work, duplicate)
    if not np.isfinite(work.vertices).all():
        raise MeshError("remeshing: vertex coordinates contain NaN or infinity; fix or drop those vertices first")
    added = 0
    try:
        work.halfedges
    except NonManifoldError:
        # Cut non-manifold edges and vertices, then orient the faces consistently (cutting
        # mis-wound edges instead would shatter a mis-oriented but otherwise fine surface).
        from ..repair import repair

        work, report = repair(work, outward=False)
        added = int(report.split.added_vertices) if report.split is not None else 0
    return _Prepared(work, before_v, before_f, added, removed)


def _without_faces(mesh: Mesh, drop: NDArray[np.integer[Any]]) -> Mesh:
    """The triangle mesh without faces ``drop``, its vertex, face and corner attributes kept."""
    keep = np.ones(mesh.n_faces, bool)
    keep[drop] = False
    corners = np.arange(mesh.n_corners).reshape(-1, 3)[keep].ravel()
    return Mesh(mesh.vertices, mesh.triangles[keep], vertex_attributes=dict(mesh.vertex_attributes),
                face_attributes={k: v[keep] for k, v in mesh.face_attributes.items()},
                corner_attributes={k: v[corners] for k, v in mesh.corner_attributes.items()})


def _checked(mesh: Mesh, iterations: int, feature_angle: float) -> _Prepared:
    """The common parameters checked, then the mesh prepared."""
    _check_iterations(iterations)
    _check_feature_angle(feature_angle)
    return _prepare(mesh)


def _check_feature_angle(feature_angle: float) -> None:
    try:
        value = float(feature_angle)
    except (TypeError, ValueError):
        raise ParameterError(f"feature_angle must be a number of degrees >= 0, got {feature_angle!r}") from None
    if not (value >= 0 and math.isfinite(value)):
        raise ParameterError(f"feature_angle must be a finite number of degrees >= 0, got {feature_angle!r}")


def _check_iterations(iterations: int) -> None:
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 0:
        raise ParameterError(f"iterations must be an integer >= 0, got {iterations!r}")


def _positive(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a positive number, got {value!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return value


def _target_length(mesh: Mesh, edge_length: float | None, relative_length: float | None,
                   diagonal_fraction: float | None) -> float:
    given = [name for name, value in (("edge_length", edge_length), ("relative_length", relative_length),
                                      ("diagonal_fraction", diagonal_fraction)) if value is not None]
    if len(given) > 1:
        raise ParameterError(f"give one of edge_length, relative_length, diagonal_fraction, not {' and '.join(given)}")
    if edge_length is not None:
        length = _positive("edge_length", edge_length)
    elif diagonal_fraction is not None:
        length = _positive("diagonal_fraction", diagonal_fraction) * mesh.bbox_diagonal
    else:
        factor = 1.0 if relative_length is None else _positive("relative_length", relative_length)
        lengths = mesh.edge_lengths
        length = factor * float(lengths.mean()) if len(lengths) else 0.0
    if not length > 0:
        raise ParameterError("the target edge length is 0 (every edge has zero length); give edge_length")
    _check_face_estimate(mesh, length)
    return length


def _check_face_estimate(mesh: Mesh, length: float) -> None:
    estimate = _face_estimate(mesh, length)
    if estimate > MAX_FACES:
        raise ParameterError(f"an edge length of {length:g} would make about {estimate:.3g} faces on this mesh "
                             f"(area {mesh.area:g}); the limit is {MAX_FACES:.0e}: choose a larger length")


def _face_estimate(mesh: Mesh, length: float) -> float:
    """Faces of an equilateral tiling with side ``length``: area / (√3/4 · L²)."""
    return mesh.area / (math.sqrt(3.0) / 4.0 * length * length)


# ---------------------------------------------------------------------- the loop
def _remesh(prepared: _Prepared, sizing_in: NDArray[np.float64], method: str, length: float, low: float, high: float,
            iterations: int, feature_angle: float, features: bool, keep_boundary: bool, projection: bool,
            callback: Callable[[int], object] | None,
            adaptive_sizing: NDArray[np.float64] | None) -> tuple[Mesh, RemeshingResult]:
    from ..editing import NO_CAPACITY, EditableMesh
    from ..geometry.spatial import BVH
    from ._passes import (collapse_short_edges, feature_degrees, flip_edges, improve_small_angles, revert_folds,
                          split_long_edges, tangential_relaxation)

    start = time.perf_counter()
    mesh = prepared.mesh
    he = mesh.halfedges
    feature = _feature_lines(mesh, feature_angle, features, keep_boundary)
    boundary = np.asarray(he.is_boundary_edge, bool)
    corners = _corners(mesh, feature, feature_angle)
    locked = corners.copy()
    if keep_boundary:
        locked[mesh.edges[boundary].ravel()] = True
    estimate = _face_estimate(mesh, float(low))
    # Bounded work: a split pass stops at a few times the faces an equilateral tiling needs
    # (the collapses of the same iteration then thin out what the splits of slivers made).
    max_faces = int(min(4.0 * estimate + 2 * mesh.n_faces + 1000, 2 * MAX_FACES))
    extra_faces = int(min(max(0.0, 1.3 * estimate - mesh.n_faces), 4.0 * mesh.n_faces + 1e6)) + 64
    em = EditableMesh.from_mesh(mesh, extra_vertices=extra_faces // 2 + 32, extra_faces=extra_faces)
    state = em.state
    n_e, n_v = len(feature), mesh.n_vertices
    state.locked_edge[:n_e] = feature
    state.locked_vertex[:n_v] = locked
    sizing = np.zeros(len(state.vertex_he))
    sizing[:n_v] = sizing_in

    surface = BVH.of(mesh) if projection else None
    curves = _curve_bvh(mesh, feature) if projection and feature.any() else None
    adaptive_values = None if adaptive_sizing is None else np.asarray(adaptive_sizing, np.float64)
    min_cos = math.cos(math.radians(FOLD_ANGLE))
    flip_cos = math.cos(math.radians(FLIP_FOLD_ANGLE))
    splits = np.zeros(1, np.int64)
    collapses = np.zeros(1, np.int64)
    flips = np.zeros(1, np.int64)
    for iteration in range(iterations):
        resume: int | np.int64 = 0
        order = _longest_first(state, int(em.edge_slots))
        while True:
            status, resume = split_long_edges(state, sizing, bool(keep_boundary), order, np.int64(resume),
                                              np.int64(max_faces), splits)
            if status != NO_CAPACITY:
                break
            cap_v, cap_e, cap_f = em.capacity
            em.reserve(cap_v, cap_f, cap_e)  # double, then resume where the pass stopped
            state = em.state
            grown = np.zeros(len(state.vertex_he))
            grown[:len(sizing)] = sizing
            sizing = grown
        collapse_short_edges(state, sizing, min_cos, collapses)
        valence = np.empty(len(state.vertex_he), np.int64)
        walled = np.empty(len(state.vertex_he), np.bool_)
        flip_edges(state, valence, walled, flip_cos, False, flips)
        n_slots = int(em.vertex_slots)
        target = np.empty((len(state.vertex_he), 3))
        moved = np.zeros(len(state.vertex_he), np.bool_)
        degree = np.empty(len(state.vertex_he), np.int32)
        feature_degrees(state, degree)
        tangential_relaxation(state, method == "isotropic", degree, target, moved)
        old = state.points.copy()
        moving = np.flatnonzero(moved[:n_slots])
        state.points[moving] = target[moving]
        reference = np.zeros_like(state.points)
        if projection:
            _project(state, degree[:n_slots], surface, curves, sizing, adaptive_values, mesh, reference)
        for _ in range(MAX_REVERT_ROUNDS):
            if revert_folds(state, old, reference) == 0:
                break
        if callback is not None:
            callback(iteration + 1)
    if iterations:
        # A last Delaunay sweep: the valence flips leave edges whose opposite angles sum past π
        # (an obtuse triangle beside a feature line, whose vertices cannot flip it themselves).
        # The last iteration's scratch arrays still fit: nothing grows the state after its splits.
        flip_edges(state, valence, walled, flip_cos, True, flips)
        # A last clean-up of the triangles still below 30° (flip, collapse, move or split,
        # whichever raises the smallest angle there), each sweep followed by a projection of
        # the vertices it moved or made.
        touched = np.zeros(len(state.vertex_he), np.bool_)
        for _ in range(CLEANUP_ROUNDS):
            touched[:] = False
            if improve_small_angles(state, sizing, math.radians(CLEANUP_ANGLE), min_cos, flip_cos,
                                    CLEANUP_LONGEST_EDGE, touched, splits, collapses, flips) == 0:
                break
            if projection:
                n_slots = int(em.vertex_slots)
                feature_degrees(state, degree)
                degree[~touched] = -1  # only the touched vertices are projected
                reference = np.zeros_like(state.points)
                old = state.points.copy()
                _project(state, degree[:n_slots], surface, curves, sizing, adaptive_values, mesh, reference)
                for _ in range(MAX_REVERT_ROUNDS):
                    if revert_folds(state, old, reference) == 0:
                        break
    out, _, _ = em.compact()
    out = _resample_attributes(_without_unreferenced(out), mesh, surface)
    seconds = time.perf_counter() - start
    result = RemeshingResult(
        method=method, iterations=int(iterations), target_edge_length=float(length), min_length=float(low),
        max_length=float(high), vertices_before=prepared.vertices_before, faces_before=prepared.faces_before,
        vertices_after=out.n_vertices, faces_after=out.n_faces, splits=int(splits[0]), collapses=int(collapses[0]),
        flips=int(flips[0]), feature_edges=int(feature.sum()), corners=int(corners.sum()),
        nonmanifold_vertices_added=prepared.added_vertices, degenerate_faces_removed=prepared.removed_faces,
        seconds=seconds)
    return out, result


def _feature_lines(mesh: Mesh, feature_angle: float, features: bool, keep_boundary: bool) -> NDArray[np.bool_]:
    """(E,) bool: the feature lines — sharp edges (with ``features``) and, unless the boundary
    is kept fixed, the boundary edges."""
    from ..geometry.features import sharp_edges

    boundary = np.asarray(mesh.halfedges.is_boundary_edge, bool)
    feature = sharp_edges(mesh, feature_angle=feature_angle) if features else np.zeros(len(boundary), bool)
    return feature if keep_boundary else feature | boundary


def _longest_first(state: EditState, n_edges: int) -> NDArray[np.int64]:
    """Edge ids 0 … n_edges − 1 by decreasing length (deleted edges included: the pass skips them)."""
    ends = state.points[state.he_to[:2 * n_edges].reshape(-1, 2)]
    lengths = np.einsum("ij,ij->i", ends[:, 0] - ends[:, 1], ends[:, 0] - ends[:, 1])
    return np.argsort(-lengths, kind="stable").astype(np.int64)


def _corners(mesh: Mesh, feature: NDArray[np.bool_], feature_angle: float) -> NDArray[np.bool_]:
    """(V,) bool: vertices on a number of feature edges other than 0 and 2, and vertices where a
    feature line (or the boundary) turns by more than ``feature_angle`` degrees.

    The second kind keeps the corners of a boundary (a square's four corners) and the kinks of a
    crease, which would otherwise be cut off by sliding along the line."""
    count = np.bincount(mesh.edges[feature].ravel(), minlength=mesh.n_vertices)
    corners = cast("NDArray[np.bool_]", (count != 0) & (count != 2))  # ndarray.__ne__ is typed as returning Any
    v, turn, _ = line_turns(mesh, feature)
    corners[v[np.degrees(turn) > feature_angle]] = True
    return corners


def _curve_bvh(mesh: Mesh, feature: NDArray[np.bool_]) -> tuple[BVH, NDArray[np.int32]]:
    """A BVH over the feature segments, each a degenerate triangle (a, b, b)."""
    from ..geometry.spatial import BVH

    segments = mesh.edges[feature]
    triangles = np.column_stack([segments[:, 0], segments[:, 1], segments[:, 1]])
    return BVH(Mesh(mesh.vertices, triangles, allow_degenerate_faces=True)), segments


def _project(state: EditState, degree: NDArray[np.int32], surface: BVH | None,
             curves: tuple[BVH, NDArray[np.int32]] | None, sizing: NDArray[np.float64],
             adaptive_values: NDArray[np.float64] | None, mesh: Mesh, reference: NDArray[np.float64]) -> None:
    """Closest points: vertices off the features onto the input's triangles, feature vertices onto
    its feature segments; corners stay.  ``reference`` ← the input's face normal at each
    projection off the features.  With a sizing field, a vertex takes the input's sizing
    interpolated at its projection."""
    n = len(degree)
    points = state.points
    free = ~state.locked_vertex[:n]
    inside = np.flatnonzero(free & (degree == 0))
    on_line = np.flatnonzero(free & (degree == 2))
    if len(inside):
        assert surface is not None  # projection is on: the caller built the BVH of the input
        _, face, closest, bary = surface.closest_point(points[inside])
        points[inside] = closest
        reference[inside] = mesh.face_normals[face]
        if adaptive_values is not None:
            sizing[inside] = np.einsum("ij,ij->i", adaptive_values[mesh.triangles[face]], bary)
    if len(on_line) and curves is not None:
        bvh, segments = curves
        _, segment, closest, bary = bvh.closest_point(points[on_line])
        points[on_line] = closest
        if adaptive_values is not None:
            ends = segments[segment]
            sizing[on_line] = (bary[:, 0] * adaptive_values[ends[:, 0]]
                               + (bary[:, 1] + bary[:, 2]) * adaptive_values[ends[:, 1]])


def _resample_attributes(out: Mesh, mesh: Mesh, surface: BVH | None) -> Mesh:
    """Float vertex and corner attributes of the input, interpolated on the output.

    A vertex attribute takes the barycentric blend over the input triangle holding the vertex's
    closest point.  A corner attribute (UVs with seams, split normals) is blended over the input
    triangle nearest to the output face's centroid, with each output corner's barycentric
    coordinates in that triangle's plane: the three corners of a face read one input face, so a
    face beside a UV seam takes the values of its own side.  Other attributes keep what the
    editing operators carried (copied from the nearest parent vertex); integer corner attributes
    are dropped."""
    vertex_names = [k for k, v in mesh.vertex_attributes.items() if np.issubdtype(v.dtype, np.floating)]
    corner_names = [k for k, v in mesh.corner_attributes.items() if np.issubdtype(v.dtype, np.floating)]
    if out.n_vertices == 0 or not (vertex_names or corner_names):
        return out
    if surface is None:  # remeshed without projection
        from ..geometry.spatial import BVH

        surface = BVH.of(mesh)
    vertex_attributes = dict(out.vertex_attributes)
    if vertex_names:
        _, face, _, bary = surface.closest_point(out.vertices)
        for name in vertex_names:
            vertex_attributes[name] = _blend(mesh.vertex_attributes[name][mesh.triangles[face]], bary)
    corner_attributes = {}
    if corner_names:
        triangles = out.triangles
        _, face, _, _ = surface.closest_point(out.vertices[triangles].mean(axis=1))
        bary = _plane_barycentric(mesh.vertices[mesh.triangles[face]], out.vertices[triangles])  # (F, 3, 3)
        input_corners = 3 * face[:, None] + np.arange(3)  # the prepared input is a triangle mesh
        for name in corner_names:
            values = mesh.corner_attributes[name][input_corners]  # (F, 3, ...)
            blended = _blend(np.repeat(values[:, None], 3, axis=1).reshape((-1,) + values.shape[1:]),
                             bary.reshape(-1, 3))
            corner_attributes[name] = blended
    return out.copy_with(vertex_attributes=vertex_attributes, corner_attributes=corner_attributes)


def _blend(rows: NDArray[np.floating[Any]], weights: NDArray[np.float64]) -> NDArray[np.floating[Any]]:
    """Σ_k weights[:, k] · rows[:, k] for rows (N, 3, ...) and weights (N, 3), in the rows' dtype."""
    return cast("NDArray[np.floating[Any]]",  # ndarray.sum(axis=...) is typed as returning Any
                (rows * weights.reshape(weights.shape + (1,) * (rows.ndim - 2))).sum(axis=1).astype(rows.dtype))


def _plane_barycentric(triangle: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(F, K, 3) barycentric coordinates of points (F, K, 3) in the planes of triangles (F, 3, 3),
    from the least-squares solve of p − a = u (b − a) + v (c − a); a degenerate triangle gives its
    first corner's weights (1, 0, 0)."""
    a = triangle[:, 0][:, None]
    e1 = (triangle[:, 1] - triangle[:, 0])[:, None]
    e2 = (triangle[:, 2] - triangle[:, 0])[:, None]
    d = points - a
    g11 = np.einsum("fkx,fkx->fk", e1, e1)
    g12 = np.einsum("fkx,fkx->fk", e1, e2)
    g22 = np.einsum("fkx,fkx->fk", e2, e2)
    r1 = np.einsum("fkx,fkx->fk", np.broadcast_to(e1, d.shape), d)
    r2 = np.einsum("fkx,fkx->fk", np.broadcast_to(e2, d.shape), d)
    det = g11 * g22 - g12 * g12
    ok = det > 1e-300
    safe = np.where(ok, det, 1.0)
    u = np.where(ok, (g22 * r1 - g12 * r2) / safe, 0.0)
    v = np.where(ok, (g11 * r2 - g12 * r1) / safe, 0.0)
    return np.stack([1.0 - u - v, u, v], axis=-1)


def _without_unreferenced(out: Mesh) -> Mesh:
    """``out`` without the vertices no face uses (stray input vertices are not surface samples)."""
    used = np.zeros(out.n_vertices, bool)
    used[out.triangles.ravel()] = True
    if used.all():
        return out
    remap = np.cumsum(used) - 1
    return Mesh(out.vertices[used], remap[out.triangles], vertex_attributes={k: v[used] for k, v in
                                                                              out.vertex_attributes.items()},
                face_attributes=dict(out.face_attributes))
