"""Liepa's patch refinement: centroid splits to the density of the mesh around, Delaunay flips.

For every patch triangle (v_i, v_j, v_k) with centroid v_c and σ(v_c) = (σ_i + σ_j + σ_k)/3:
split it at v_c when α‖v_c − v_m‖ > σ(v_c) and α‖v_c − v_m‖ > σ(v_m) for all three corners m,
and give v_c that σ.  Then flip every patch edge whose opposite vertex on one side lies inside
the smallest sphere through the triangle on the other side (a Delaunay criterion in 3-D, CGAL's
``side_of_bounded_sphere``), if the editing core's ``is_flip_ok`` allows it.  Repeat until no
triangle splits.  σ of a boundary vertex is the mean length of its edges in the mesh.

P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry Processing 2003, §4.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..editing import (
    EDGE_SLOTS,
    FACE_SLOTS,
    NO_CAPACITY,
    VERTEX_SLOTS,
    EditableMesh,
    flip,
    has_room,
    is_flip_ok,
    split_face,
)
from ..mesh import INDEX_DTYPE, Mesh

if TYPE_CHECKING:
    from ..editing._state import EditState

_S = TypeVar("_S", bound=np.generic)

__all__ = ["refine_patches", "MAX_ROUNDS"]

MAX_ROUNDS = 30
"""Split rounds at most (each round splits a triangle into three, so its edges shrink by about
√3): a patch 3^15 times the size of its rim's edges would need more."""
_MAX_SWEEPS = 50
"""Flip sweeps per round at most: 3-D Delaunay flips on a curved patch can cycle."""


def refine_patches(mesh: Mesh, triangles: NDArray[np.int32], label: NDArray[np.int32], sigma: NDArray[np.float64],
                   density: float) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.float64], dict[str, NDArray[Any]], int]:
    """Refine the patch ``triangles`` (labelled by hole) of holes in ``mesh``.

    The patches alone are edited (discs whose rims are the holes' loops); an edge of the mesh
    between two rim vertices is the one thing outside them a flip could duplicate, so those are
    passed to the kernel as forbidden diagonals.  Returns (triangles, label, new vertex
    positions, numeric vertex attributes of the new vertices by name, rounds).  New vertices
    are numbered from ``mesh.n_vertices`` on.
    """
    n_v = mesh.n_vertices
    rim = np.unique(triangles)
    local = np.full(n_v, -1, np.int64)
    local[rim] = np.arange(len(rim))
    numeric = {k: np.asarray(v)[rim] for k, v in mesh.vertex_attributes.items()
               if np.asarray(v).dtype.kind in "biuf"}
    patch_mesh = Mesh(mesh.vertices[rim], local[triangles].astype(INDEX_DTYPE), vertex_attributes=numeric,
                      allow_degenerate_faces=True)
    edges = mesh.edges
    both = (local[edges[:, 0]] >= 0) & (local[edges[:, 1]] >= 0)
    pairs = np.sort(local[edges[both]], axis=1)
    forbidden = np.unique(pairs[:, 0] * len(rim) + pairs[:, 1])
    p = mesh.vertices
    t = triangles.astype(np.int64)
    area = 0.5 * np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1).sum()
    rim_sigma = sigma[rim]
    mean_sigma = float(rim_sigma[rim_sigma > 0].mean()) if (rim_sigma > 0).any() else 1.0
    estimate = int(min(4.0 * area / mean_sigma ** 2 * density ** 2, 1e7)) + 64
    editable = EditableMesh.from_mesh(patch_mesh, extra_vertices=estimate, extra_faces=2 * estimate)
    rounds = np.zeros(1, np.int64)
    face_label = _resized(np.asarray(label, INDEX_DTYPE), len(editable.state.face_he), -1)
    vertex_sigma = _resized(sigma[rim].astype(np.float64), len(editable.state.vertex_he), 0.0)
    while _refine(editable.state, face_label, vertex_sigma, float(density), MAX_ROUNDS, _MAX_SWEEPS,
                  forbidden, len(rim), rounds) == NO_CAPACITY:
        grow = max(estimate, int(editable.state.counts[VERTEX_SLOTS]))
        editable.reserve(grow, 2 * grow)  # what was refined stays: the kernel goes on from there
        face_label = _resized(face_label, len(editable.state.face_he), -1)
        vertex_sigma = _resized(vertex_sigma, len(editable.state.vertex_he), 0.0)
    state = editable.state
    used_v, used_f = int(state.counts[VERTEX_SLOTS]), int(state.counts[FACE_SLOTS])
    patch = np.flatnonzero(~state.face_deleted[:used_f])
    h0 = state.face_he[patch]
    h1 = state.he_next[h0]
    h2 = state.he_next[h1]
    # half-edge h runs into he_to[h]: the corners from(h0) = to(h2), to(h0), to(h1) keep the winding
    corners = np.stack([state.he_to[h2], state.he_to[h0], state.he_to[h1]], axis=1).astype(np.int64)
    to_global = np.concatenate([rim, n_v + np.arange(used_v - len(rim))])
    attributes: dict[str, NDArray[Any]] = {}
    if numeric and used_v > len(rim):
        attributes, _ = editable.attributes_of(np.arange(len(rim), used_v), np.zeros(0, np.int64))
    return (to_global[corners].astype(INDEX_DTYPE), face_label[patch], np.array(state.points[len(rim):used_v]),
            attributes, int(rounds[0]))


def _resized(values: NDArray[_S], n: int, fill: float) -> NDArray[_S]:
    out = np.full(n, fill, values.dtype)
    out[:len(values)] = values
    return out


# ---------------------------------------------------------------------------------------- kernels
@kernel(inner=True)
def _inside_bounded_sphere(points: NDArray[np.float64], a: int, b: int, c: int, d: int) -> bool:
    """d lies strictly inside the smallest sphere through a, b, c (centre in their plane)."""
    ux, uy, uz = points[a, 0] - points[c, 0], points[a, 1] - points[c, 1], points[a, 2] - points[c, 2]
    vx, vy, vz = points[b, 0] - points[c, 0], points[b, 1] - points[c, 1], points[b, 2] - points[c, 2]
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    w2 = wx * wx + wy * wy + wz * wz
    if w2 == 0.0:
        return False
    u2 = ux * ux + uy * uy + uz * uz
    v2 = vx * vx + vy * vy + vz * vz
    # circumcentre − c = ((|u|² v − |v|² u) × (u × v)) / (2 |u × v|²)
    sx, sy, sz = u2 * vx - v2 * ux, u2 * vy - v2 * uy, u2 * vz - v2 * uz
    ox = (sy * wz - sz * wy) / (2.0 * w2)
    oy = (sz * wx - sx * wz) / (2.0 * w2)
    oz = (sx * wy - sy * wx) / (2.0 * w2)
    r2 = ox * ox + oy * oy + oz * oz
    dx = points[d, 0] - points[c, 0] - ox
    dy = points[d, 1] - points[c, 1] - oy
    dz = points[d, 2] - points[c, 2] - oz
    inside: bool = dx * dx + dy * dy + dz * dz < r2 * (1.0 - 1e-10)
    return inside


@kernel(inner=True)
def _joined_outside(forbidden: NDArray[np.int64], n_rim: int, c: int, d: int) -> bool:
    """Rim vertices c and d are joined by an edge of the mesh around (sorted keys lo·n_rim + hi)."""
    if c >= n_rim or d >= n_rim:
        return False
    key = min(c, d) * n_rim + max(c, d)
    i = np.searchsorted(forbidden, key)
    joined: bool = i < forbidden.shape[0] and forbidden[i] == key
    return joined


@kernel
def _refine(state: EditState, label: NDArray[np.int32], sigma: NDArray[np.float64], alpha: float, max_rounds: int, max_sweeps: int,
            forbidden: NDArray[np.int64], n_rim: int, rounds: NDArray[np.int64]) -> int:
    """Split rounds and flip sweeps of the module docstring; NO_CAPACITY when room ran out (the
    caller grows the state and calls again: what was done stays done)."""
    he_to, he_next, he_face, face_he = state.he_to, state.he_next, state.he_face, state.face_he
    face_deleted, edge_deleted, points, counts = state.face_deleted, state.edge_deleted, state.points, state.counts
    centroid = np.empty(3)
    while rounds[0] < max_rounds:
        splits = 0
        n_faces = counts[FACE_SLOTS]
        for f in range(n_faces):
            if label[f] < 0 or face_deleted[f]:
                continue
            h = face_he[f]
            corner = (he_to[h], he_to[he_next[h]], he_to[he_next[he_next[h]]])
            sc = 0.0
            for k in range(3):
                sc += sigma[corner[k]] / 3.0
            for k in range(3):
                centroid[k] = (points[corner[0], k] + points[corner[1], k] + points[corner[2], k]) / 3.0
            split = True
            for m in corner:
                dx = centroid[0] - points[m, 0]
                dy = centroid[1] - points[m, 1]
                dz = centroid[2] - points[m, 2]
                reach = alpha * np.sqrt(dx * dx + dy * dy + dz * dz)
                if reach <= sc or reach <= sigma[m]:
                    split = False
            if not split:
                continue
            if not has_room(state, 1, 3, 2):
                return NO_CAPACITY
            first = counts[FACE_SLOTS]
            v = split_face(state, f, centroid)
            for g in range(first, counts[FACE_SLOTS]):
                label[g] = label[f]
            sigma[v] = sc
            splits += 1
        for _ in range(max_sweeps):
            flips = 0
            for e in range(counts[EDGE_SLOTS]):
                if edge_deleted[e]:
                    continue
                fa = he_face[2 * e]
                fb = he_face[2 * e + 1]
                if fa < 0 or fb < 0 or label[fa] < 0 or label[fb] < 0:
                    continue
                a = he_to[2 * e]
                b = he_to[2 * e + 1]
                c = he_to[he_next[2 * e]]
                d = he_to[he_next[2 * e + 1]]
                if ((_inside_bounded_sphere(points, a, b, c, d) or _inside_bounded_sphere(points, b, a, d, c))
                        and is_flip_ok(state, e) and not _joined_outside(forbidden, n_rim, c, d)):
                    flip(state, e)
                    flips += 1
            if flips == 0:
                break
        rounds[0] += 1
        if splits == 0:
            break
    return 0
