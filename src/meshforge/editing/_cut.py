"""Cutting a half-edge mesh into parts along a face labelling, and gluing editable parts back.

**Cut.**  A label per face splits the mesh into parts.  Around every vertex, each maximal run of
consecutive faces of one part is a *fan* (:func:`vertex_fans`); in its part, every fan becomes
a vertex of its own, so every part is an oriented manifold even where the labelling pinches it
at a vertex.  A part's editable state is built straight from the whole mesh's half-edges
(:func:`part_halfedges`: no face list, validation or half-edge build of its own).
:class:`MeshCut` holds the fans and the grouping of faces and fans by part, and makes the
:class:`~meshforge.editing.EditableMesh` of any part.

**Glue.**  :func:`glue` makes one editable mesh of several, side by side, after editing:
vertex slots given one label become one vertex, and two boundary edges of different meshes
between the same two labels become one interior edge (:func:`glued_halfedges`).  The live
elements are renumbered in slot order; deleted ones are dropped.

Gluing the parts of a cut with the labels of their fans (a fan's vertex, or any coarser
grouping of consecutive fans of a vertex) gives back a manifold when the parts' edits left the
seams alone: the seam vertices neither moved nor removed, and no new edge between two seam
vertices (both sides of a seam could make one, and glued they would be one edge of four
faces).  :func:`~meshforge.editing.check_state` verifies the result.  Decimation in parts is
built on the two operations (``docs/decimation.md``, *Large meshes*).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._numba import kernel
from ._editable import EditableMesh
from ._state import EDGE_SLOTS, FACE_SLOTS, VERTEX_SLOTS

if TYPE_CHECKING:
    from ..mesh import Mesh
    from ._state import HalfEdgeArrays

Grouping = Callable[[NDArray[np.int32], int], tuple[NDArray[np.int32], NDArray[np.int64], NDArray[np.int32]]]
"""``group(labels, n) -> (order, starts, rank)`` of :class:`MeshCut` (a stable counting sort by label)."""


class MeshCut:
    """A half-edge mesh cut into ``n_parts`` parts along ``part_of_face`` (see the module docstring).

    ``group(labels, n) -> (order, starts, rank)`` sorts indices by label (stably): ``order``
    the indices by label, ``starts`` (n + 1,) where each label's run starts, ``rank`` each
    index's position in its run (the caller's counting sort).

    Attributes: ``fan_of_he`` (H,): the fan of the corner of ``he_face[g]`` at the tail of each
    half-edge g (−1 on the boundary); per fan ``fan_vertex``, ``fan_part``, ``first_fan`` (the
    first fan of its vertex in ring order) and ``joined`` (the next fan of its vertex follows it
    with no boundary gap: the fans of a vertex are numbered consecutively in ring order); the
    faces and fans grouped by part (``face_order``/``face_starts``/``face_rank``,
    ``fan_order``/``fan_starts``/``fan_rank``).
    """

    fan_of_he: NDArray[np.int32]
    fan_vertex: NDArray[np.int32]
    fan_part: NDArray[np.int32]
    first_fan: NDArray[np.bool_]
    joined: NDArray[np.bool_]
    fan_order: NDArray[np.int32]
    fan_starts: NDArray[np.int64]
    fan_rank: NDArray[np.int32]
    face_order: NDArray[np.int32]
    face_starts: NDArray[np.int64]
    face_rank: NDArray[np.int32]

    def __init__(self, mesh: Mesh, part_of_face: ArrayLike, n_parts: int, group: Grouping) -> None:
        he = mesh.halfedges
        self.mesh, self.n_parts = mesh, int(n_parts)
        self.part_of_face = np.ascontiguousarray(part_of_face, np.int32)
        self.fan_of_he, self.fan_vertex, self.fan_part, self.first_fan, self.joined = vertex_fans(
            he.he_to_vertex, he.he_next, he.he_face, he.vertex_he, self.part_of_face)
        self.fan_order, self.fan_starts, self.fan_rank = group(self.fan_part, self.n_parts)
        self.face_order, self.face_starts, self.face_rank = group(self.part_of_face, self.n_parts)
        self._scratch = np.empty(len(he.he_next), np.int32)  # each part writes its own faces' entries

    def fans_of(self, p: int) -> NDArray[np.int32]:
        """The fans of part p, in the order of its vertex slots."""
        return self.fan_order[self.fan_starts[p]:self.fan_starts[p + 1]]

    def faces_of(self, p: int) -> NDArray[np.int32]:
        """The faces of the whole mesh in part p, in the order of its face slots."""
        return self.face_order[self.face_starts[p]:self.face_starts[p + 1]]

    def part(self, p: int) -> EditableMesh:
        """The editable mesh of part p: a vertex per fan (:meth:`fans_of`), the positions and vertex
        attributes of their vertices, its faces (:meth:`faces_of`) with their face attributes.

        Parts may be made in parallel threads (each writes only its own faces' entries of the
        shared scratch)."""
        he, mesh = self.mesh.halfedges, self.mesh
        fans, faces = self.fans_of(p), self.faces_of(p)
        vertices = self.fan_vertex[fans]
        arrays = part_halfedges(he.he_next, he.he_prev, he.he_face, he.face_he, self.fan_of_he, self.fan_rank,
                                self.part_of_face, self.face_rank, faces, p, len(fans), self._scratch)
        vertex_attributes = {k: v[vertices] for k, v in mesh.vertex_attributes.items()}
        return EditableMesh.from_halfedges(mesh.vertices[vertices], arrays, vertex_attributes=vertex_attributes,
                                           face_attributes={k: v[faces] for k, v in mesh.face_attributes.items()})


@dataclass
class Glued:
    """What :func:`glue` made: the editable ``mesh`` and how its elements relate to the inputs'.

    Old slots are counted over the inputs side by side (mesh i's slots from ``starts[i]``:
    vertex, edge and face columns).  ``vertex_new`` (old vertex slot → new vertex, −1 if
    deleted), ``first_slot`` (new vertex → its first old slot), ``copies`` (new vertex → how
    many live old slots it merges), ``face_slot`` (new face → old slot), ``edge_old`` (new
    edge → old edge, −1 for an edge glued from two boundary edges), ``he_new`` (old half-edge →
    new, −1 for the boundary half-edges of a glued edge).
    """

    mesh: EditableMesh
    starts: NDArray[np.int64]
    vertex_new: NDArray[np.int32]
    first_slot: NDArray[np.int32]
    copies: NDArray[np.int32]
    face_slot: NDArray[np.int32]
    edge_old: NDArray[np.int32]
    he_new: NDArray[np.int32]


def glue(meshes: Sequence[EditableMesh], labels: Sequence[NDArray[np.integer[Any]]],
         scratch: NDArray[np.int32] | None = None) -> Glued:
    """One editable mesh of ``meshes`` (EditableMesh, side by side): vertex slots with one label
    become one vertex, and boundary edges between the same two labels one interior edge.

    ``labels[i]`` (one int per vertex slot of ``meshes[i]``, ≥ 0).  ``scratch``: an int32 array
    of −1 with an entry per label, used and left written (callers gluing disjoint sets of labels
    may share one); by default one is allocated.  The positions, vertex and face attributes come
    from each new element's first old slot.  The inputs are not changed.  Preconditions are in
    the module docstring; check the result with ``check_invariants``.
    """
    states = [em.state for em in meshes]
    slots = np.array([[st.counts[k] for k in (VERTEX_SLOTS, EDGE_SLOTS, FACE_SLOTS)] for st in states], np.int64)
    starts = np.zeros((len(states) + 1, 3), np.int64)
    starts[1:] = np.cumsum(slots, axis=0)
    n_v, n_e, n_f = slots.T

    def side_by_side(name: str, counts: NDArray[np.int64]) -> NDArray[Any]:
        return np.concatenate([getattr(st, name)[:c] for st, c in zip(states, counts, strict=True)])

    label = np.concatenate([np.asarray(x[:c], np.int32) for x, c in zip(labels, n_v, strict=True)])
    if scratch is None:
        scratch = np.full(int(label.max()) + 1 if len(label) else 0, -1, np.int32)
    arrays, vertex_new, first_slot, copies, face_slot, edge_old, he_new = glued_halfedges(
        starts, side_by_side("he_to", 2 * n_e), side_by_side("he_next", 2 * n_e), side_by_side("he_prev", 2 * n_e),
        side_by_side("he_face", 2 * n_e), side_by_side("face_he", n_f), side_by_side("vertex_deleted", n_v),
        side_by_side("edge_deleted", n_e), side_by_side("face_deleted", n_f), label, scratch)
    attributes = [em.attributes_of(slice(None), slice(None)) for em in meshes]
    vertex_attributes = {k: np.concatenate([a[k] for a, _ in attributes])[first_slot] for k in attributes[0][0]}
    face_attributes = {k: np.concatenate([a[k] for _, a in attributes])[face_slot] for k in attributes[0][1]}
    em = EditableMesh.from_halfedges(side_by_side("points", n_v)[first_slot], arrays,
                                     vertex_attributes=vertex_attributes, face_attributes=face_attributes)
    return Glued(em, starts, vertex_new, first_slot, copies, face_slot, edge_old, he_new)


# ---------------------------------------------------------------------- kernels
@kernel
def vertex_fans(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                vertex_he: NDArray[np.int32], part_of_face: NDArray[np.int32]) -> tuple[
        NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.bool_], NDArray[np.bool_]]:
    """Cut each vertex's ring of faces into fans: maximal runs of consecutive faces of one part.

    Returns ``fan_of_he`` (the fan of the corner of he_face[g] at the tail of each half-edge g;
    −1 on the boundary), and per fan its vertex, its part, whether it is its vertex's first
    fan and whether the next fan of its vertex (the first, after the last) follows it with no
    boundary gap between them.  The fans of a vertex are numbered consecutively in ring order,
    starting after a boundary gap or a change of part.
    """
    n_h = len(he_to)
    fan_of_he = np.full(n_h, -1, np.int32)
    fan_vertex = np.empty(n_h, np.int32)
    fan_part = np.empty(n_h, np.int32)
    first = np.zeros(n_h, np.bool_)
    joined = np.zeros(n_h, np.bool_)
    ring = np.empty(max(n_h, 1), np.int64)
    n_fans = 0
    for v in range(len(vertex_he)):
        g0 = vertex_he[v]
        if g0 < 0:
            continue
        k = 0
        g = g0
        while True:
            ring[k] = g
            k += 1
            g = he_next[g ^ 1]
            if g == g0:
                break
        # Start after a cut: the boundary gap (vertex_he is the boundary half-edge) or a part change.
        start = 0
        for i in range(k):
            f_prev = he_face[ring[(i + k - 1) % k]]
            f = he_face[ring[i]]
            if f >= 0 and (f_prev < 0 or part_of_face[f_prev] != part_of_face[f]):
                start = i
                break
        first_of_v = n_fans
        previous = -1
        for j in range(k):
            g = ring[(start + j) % k]
            f = he_face[g]
            if f < 0:
                previous = -1
                continue
            if previous < 0 or part_of_face[f] != previous:
                if previous >= 0:
                    joined[n_fans - 1] = True
                fan_vertex[n_fans] = v
                fan_part[n_fans] = part_of_face[f]
                first[n_fans] = n_fans == first_of_v
                n_fans += 1
                previous = part_of_face[f]
            fan_of_he[g] = n_fans - 1
        if n_fans > first_of_v and he_face[ring[(start + k - 1) % k]] >= 0:
            joined[n_fans - 1] = True  # no gap before the first fan: the ring closes
    return (fan_of_he, fan_vertex[:n_fans].copy(), fan_part[:n_fans].copy(), first[:n_fans].copy(),
            joined[:n_fans].copy())


@kernel
def part_halfedges(he_next: NDArray[np.int32], he_prev: NDArray[np.int32], he_face: NDArray[np.int32],
                   face_he: NDArray[np.int32], fan_of_he: NDArray[np.int32], fan_rank: NDArray[np.int32],
                   part_of_face: NDArray[np.int32], face_rank: NDArray[np.int32], faces: NDArray[np.int32], p: int,
                   n_vertices: int, he_local: NDArray[np.int32]) -> HalfEdgeArrays:
    """The half-edge arrays (``EditableMesh.from_halfedges``' layout) of part p, straight from the
    whole mesh's half-edges: its vertices are its fans (fan f is vertex ``fan_rank[f]``), its
    faces ``faces`` (face ``faces[i]`` is face i, ``face_rank[faces[i]] == i``), its edges
    numbered as its faces meet them.

    An edge whose other face is outside the part is a boundary edge of the part; the successor
    of its boundary half-edge, which ends at the fan of the tail u of the inner half-edge g, is
    found by turning around u from g, face by face within the part, to the last inner
    half-edge k into u: the boundary half-edge leaves u along k's edge.  ``he_local`` (one per
    half-edge of the whole mesh) is scratch: the part writes the entries of its faces' half-edges only.
    """
    n_f = len(faces)
    n_e = 0
    for lf in range(n_f):  # number the edges: an inner edge takes the number its first face gave it
        g = face_he[faces[lf]]
        for _ in range(3):
            t = he_face[g ^ 1]
            if t >= 0 and part_of_face[t] == p and face_rank[t] < lf:
                he_local[g] = he_local[g ^ 1]
            else:
                he_local[g] = n_e
                n_e += 1
            g = he_next[g]
    he_to = np.empty(2 * n_e, np.int32)
    nxt = np.empty(2 * n_e, np.int32)
    prv = np.empty(2 * n_e, np.int32)
    face = np.full(2 * n_e, -1, np.int32)
    vertex_he = np.empty(n_vertices, np.int32)
    local_face_he = np.empty(n_f, np.int32)
    for lf in range(n_f):
        g = face_he[faces[lf]]
        local_face_he[lf] = 2 * he_local[g] + (g & 1)
        for _ in range(3):
            lh = 2 * he_local[g] + (g & 1)
            n = he_next[g]
            q = he_prev[g]
            face[lh] = lf
            nxt[lh] = 2 * he_local[n] + (n & 1)
            prv[lh] = 2 * he_local[q] + (q & 1)
            he_to[lh] = fan_rank[fan_of_he[n]]
            he_to[lh ^ 1] = fan_rank[fan_of_he[g]]
            vertex_he[fan_rank[fan_of_he[g]]] = lh
            g = n
    for lf in range(n_f):  # the boundary loops (after the inner links: a boundary vertex_he wins)
        g = face_he[faces[lf]]
        for _ in range(3):
            t = he_face[g ^ 1]
            if t < 0 or part_of_face[t] != p:
                b = (2 * he_local[g] + (g & 1)) ^ 1
                k = g
                while True:
                    q = he_prev[k]
                    f = he_face[q ^ 1]
                    if f < 0 or part_of_face[f] != p:
                        break
                    k = q ^ 1
                out = (2 * he_local[q] + (q & 1)) ^ 1
                nxt[b] = out
                prv[out] = b
                vertex_he[fan_rank[fan_of_he[g]]] = out
            g = he_next[g]
    return he_to, nxt, prv, face, vertex_he, local_face_he


@kernel
def glued_halfedges(starts: NDArray[np.int64], he_to: NDArray[np.int32], he_next: NDArray[np.int32],
                    he_prev: NDArray[np.int32], he_face: NDArray[np.int32], face_he: NDArray[np.int32],
                    vertex_dead: NDArray[np.bool_], edge_dead: NDArray[np.bool_], face_dead: NDArray[np.bool_],
                    vertex_label: NDArray[np.int32], new_of_label: NDArray[np.int32]) -> tuple[
        HalfEdgeArrays, NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32],
        NDArray[np.int32], NDArray[np.int32]]:
    """The half-edge arrays (``EditableMesh.from_halfedges``' layout) of editable states glued into one.

    The input is the states side by side, each numbered in its own slots (``starts[i]``: where
    state i's vertex, edge and face slots start), deleted slots flagged, and each vertex slot's
    label: slots with one label are one vertex.  Live vertices and faces are numbered in slot
    order; an edge with faces on both sides keeps its two half-edges; the boundary edges are
    sorted by their ends' labels, and two with the same ends (the two sides of a seam) become
    one edge of their inner half-edges.  The boundary loops left are linked by turning around
    each boundary vertex.  ``new_of_label`` is the labels' scratch (−1 where unused).

    Returns (arrays, vertex_new, first_slot, copies, face_slot, edge_old, he_new) as
    :class:`Glued` describes them.
    """
    n_parts = len(starts) - 1
    n_vs, n_es, n_fs = len(vertex_label), len(edge_dead), len(face_dead)
    vertex_new = np.full(n_vs, -1, np.int32)
    first_slot = np.empty(n_vs, np.int32)
    copies = np.zeros(n_vs, np.int32)
    n_v = 0
    for v in range(n_vs):
        if not vertex_dead[v]:
            w = new_of_label[vertex_label[v]]
            if w < 0:
                w = n_v
                new_of_label[vertex_label[v]] = w
                first_slot[w] = v
                n_v += 1
            vertex_new[v] = w
            copies[w] += 1
    face_new = np.full(n_fs, -1, np.int32)
    face_slot = np.empty(n_fs, np.int32)
    n_f = 0
    for f in range(n_fs):
        if not face_dead[f]:
            face_new[f] = n_f
            face_slot[n_f] = f
            n_f += 1
    he_new = np.full(2 * n_es, -1, np.int32)
    edge_old = np.empty(n_es, np.int32)
    inner = np.empty(n_es, np.int32)  # the inner half-edge of each boundary edge
    keys = np.empty(n_es, np.int64)
    n_e = 0
    n_b = 0
    for p in range(n_parts):
        for e in range(starts[p, 1], starts[p + 1, 1]):
            if edge_dead[e]:
                continue
            h = 2 * e
            if he_face[h] >= 0 and he_face[h + 1] >= 0:
                he_new[h] = 2 * n_e
                he_new[h + 1] = 2 * n_e + 1
                edge_old[n_e] = e
                n_e += 1
            else:
                g = h if he_face[h] >= 0 else h + 1
                a = vertex_new[starts[p, 0] + he_to[g ^ 1]]
                b = vertex_new[starts[p, 0] + he_to[g]]
                inner[n_b] = g
                keys[n_b] = np.int64(min(a, b)) * n_v + max(a, b)
                n_b += 1
    order = np.argsort(keys[:n_b])
    i = 0
    while i < n_b:
        g = inner[order[i]]
        if i + 1 < n_b and keys[order[i + 1]] == keys[order[i]]:  # the two sides of a seam
            he_new[g] = 2 * n_e
            he_new[inner[order[i + 1]]] = 2 * n_e + 1
            edge_old[n_e] = -1
            i += 2
        else:
            he_new[g] = 2 * n_e + (g & 1)
            he_new[g ^ 1] = 2 * n_e + 1 - (g & 1)
            edge_old[n_e] = g >> 1
            i += 1
        n_e += 1
    to = np.empty(2 * n_e, np.int32)
    nxt = np.full(2 * n_e, -1, np.int32)
    prv = np.full(2 * n_e, -1, np.int32)
    face = np.full(2 * n_e, -1, np.int32)
    vertex_he = np.full(n_v, -1, np.int32)
    new_face_he = np.empty(n_f, np.int32)
    for p in range(n_parts):
        v0, h0, f0 = starts[p, 0], 2 * starts[p, 1], starts[p, 2]
        for h in range(h0, 2 * starts[p + 1, 1]):
            nh = he_new[h]
            if nh < 0:
                continue
            to[nh] = vertex_new[v0 + he_to[h]]
            if he_face[h] >= 0:
                face[nh] = face_new[f0 + he_face[h]]
                nxt[nh] = he_new[h0 + he_next[h]]
                prv[nh] = he_new[h0 + he_prev[h]]
                vertex_he[vertex_new[v0 + he_to[h ^ 1]]] = nh
        for f in range(starts[p, 2], starts[p + 1, 2]):
            if not face_dead[f]:
                new_face_he[face_new[f]] = he_new[h0 + face_he[f]]
    for b in range(2 * n_e):  # the boundary loops: b ends at u, the tail of its inner twin
        if face[b] >= 0:
            continue
        k = b ^ 1
        while True:  # turn around u through its faces to the boundary half-edge leaving u
            q = prv[k] ^ 1
            if face[q] < 0:
                break
            k = q
        nxt[b] = q
        prv[q] = b
        vertex_he[to[b]] = q
    return ((to, nxt, prv, face, vertex_he, new_face_he), vertex_new, first_slot[:n_v].copy(), copies[:n_v].copy(),
            face_slot[:n_f].copy(), edge_old[:n_e].copy(), he_new)
