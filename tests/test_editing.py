"""The editing core: operators keep every half-edge invariant and change V − E + F exactly as documented.

Property tests run random sequences of guard-approved collapses, splits, flips and vertex
removals (with the hole re-triangulated) on closed, open and holed meshes; PMP-style fixtures
(one-ring, open cone, L-shape, tetrahedron, triangular tube) pin the guards' boundary cases.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import Mesh, shapes
from meshforge.editing import (
    DELETED,
    LIVE_FACES,
    NO_CAPACITY,
    EditableMesh,
    EditError,
    InvariantError,
    collapse,
    collapse_flips_triangle_normals,
    is_collapse_ok,
    split_edge,
)
from meshforge.halfedge import HalfEdges

# ---------------------------------------------------------------------- fixtures


def one_ring(n: int = 6, *, height: float = 0.0) -> Mesh:
    """A centre vertex 0 and a rim of n vertices (a fan of n triangles); height > 0 makes an open cone."""
    angles = 2 * np.pi * np.arange(n) / n
    rim = np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], axis=1)
    vertices = np.vstack([[0.0, 0.0, height], rim])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    return Mesh(vertices, faces)


def l_shape() -> Mesh:
    """Three unit squares in an L (the top-right square of a 2 × 2 block missing), two triangles each.

    Vertices (x, y) on the 3 × 3 lattice, id = 3y + x; (2, 2) is unused and dropped.
    """
    lattice = [(x, y) for y in range(3) for x in range(3)][:-1]
    vertices = np.array([(x, y, 0.0) for x, y in lattice])
    squares = [(0, 0), (1, 0), (0, 1)]
    faces = []
    for x, y in squares:
        a, b, c, d = 3 * y + x, 3 * y + x + 1, 3 * (y + 1) + x + 1, 3 * (y + 1) + x
        faces += [[a, b, c], [a, c, d]]
    return Mesh(vertices, faces)


def holed_grid() -> Mesh:
    """A 6 × 6 grid with two holes (the faces around two interior vertices removed), unused vertices dropped."""
    grid = shapes.grid(6, 6)
    faces = grid.faces
    centres = [8, 26]
    keep = ~np.isin(faces, centres).any(axis=1)
    faces = faces[keep]
    used = np.unique(faces)
    remap = np.full(grid.n_vertices, -1)
    remap[used] = np.arange(len(used))
    return Mesh(grid.vertices[used], remap[faces])


def triangular_tube() -> Mesh:
    """An open prism: two triangles of vertices joined by six triangles; both ends are triangular holes."""
    angles = 2 * np.pi * np.arange(3) / 3
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    vertices = np.vstack([np.c_[ring, np.zeros(3)], np.c_[ring, np.ones(3)]])
    faces = []
    for i in range(3):
        j = (i + 1) % 3
        faces += [[i, j, 3 + j], [i, 3 + j, 3 + i]]
    return Mesh(vertices, faces)


MESHES = {
    "icosphere": lambda: shapes.icosphere(1),
    "torus": lambda: shapes.torus(n_major=9, n_minor=6),
    "grid": lambda: shapes.grid(5, 4),
    "holed_grid": holed_grid,
    "cylinder": lambda: shapes.cylinder(n_around=7, n_along=3),
    "cone": lambda: one_ring(7, height=1.0),
}


def counts(em: EditableMesh) -> tuple[int, int, int]:
    return em.n_vertices, em.n_edges, em.n_faces


def check_compact(em: EditableMesh) -> Mesh:
    """compact() builds a valid HalfEdges with the same Euler characteristic and face count."""
    mesh, vertex_map, face_map = em.compact()
    he = HalfEdges.from_mesh(mesh)
    assert mesh.n_faces == em.n_faces
    assert he.n_edges == em.n_edges
    assert he.euler_characteristic == em.euler_characteristic
    live_v = em.live_vertices()
    assert np.array_equal(vertex_map[live_v], np.arange(len(live_v)))
    assert np.array_equal(mesh.vertices, em.points[live_v])
    assert (face_map[em.live_faces()] >= 0).all() and np.count_nonzero(face_map >= 0) == mesh.n_faces
    return mesh


# ---------------------------------------------------------------------- properties

OPERATIONS = ("collapse", "split_edge", "split_face", "flip", "remove_vertex")


def plan_diagonals(em: EditableMesh, corners: list[int]) -> list[tuple[int, int]] | None:
    """Diagonals triangulating the polygon ``corners`` (cyclic order) that are not edges of the mesh, or None.

    Recursive: split off the first diagonal that does not exist yet, then triangulate both halves.
    """
    n = len(corners)
    if n <= 3:
        return []
    for i in range(n - 2):
        for j in range(i + 2, n):
            if (i == 0 and j == n - 1) or em.find_halfedge(corners[i], corners[j]) >= 0:
                continue
            first = plan_diagonals(em, corners[i:j + 1])
            second = plan_diagonals(em, corners[j:] + corners[:i + 1])
            if first is not None and second is not None:
                return [(corners[i], corners[j])] + first + second
    return None


def remove_and_triangulate(em: EditableMesh, v: int) -> bool:
    """Remove v and triangulate its hole with insert_diagonal; False (nothing changed) when refused."""
    if not em.is_remove_vertex_ok(v):
        return False
    ring = [int(w) for w in em.vertex_ring(v)][::-1]  # the hole's corners, in its cyclic order
    diagonals = plan_diagonals(em, ring)
    if diagonals is None:
        return False
    hole = em.remove_vertex(v)
    assert sorted(em.face_vertices(hole).tolist()) == sorted(ring)
    region = [hole]
    for a, b in diagonals:
        f = next(f for f in region if {a, b} <= set(em.face_vertices(f).tolist()))
        h = em.insert_diagonal(f, a, b)
        assert (em.from_vertex(h), em.to_vertex(h)) == (a, b)
        region.append(int(em.state.he_face[h ^ 1]))
    assert all(len(em.face_vertices(f)) == 3 for f in region)
    return True


def apply_random_operation(em: EditableMesh, kind: str, pick: int) -> tuple[int, int, int] | None:
    """Apply one guard-approved operation chosen by ``pick``; return the expected (ΔV, ΔE, ΔF), or None."""
    if kind == "collapse":
        edges = em.live_edges()
        h = int(2 * edges[pick % len(edges)] + (pick // len(edges)) % 2)
        if not em.is_collapse_ok(h):
            return None
        boundary = em.is_boundary_edge(h >> 1)
        a, b = em.from_vertex(h), em.to_vertex(h)
        em.collapse(h, 0.5 * (em.points[a] + em.points[b]))
        return (-1, -2, -1) if boundary else (-1, -3, -2)
    if kind == "split_edge":
        edges = em.live_edges()
        e = int(edges[pick % len(edges)])
        boundary = em.is_boundary_edge(e)
        v = em.split_edge(e)
        assert em.is_boundary_vertex(v) == boundary
        return (1, 2, 1) if boundary else (1, 3, 2)
    if kind == "split_face":
        faces = em.live_faces()
        em.split_face(int(faces[pick % len(faces)]))
        return (1, 3, 2)
    if kind == "remove_vertex":
        vertices = em.live_vertices()
        v = int(vertices[pick % len(vertices)])
        boundary = em.is_boundary_vertex(v)
        if not remove_and_triangulate(em, v):
            return None
        return (-1, -2, -1) if boundary else (-1, -3, -2)
    edges = em.live_edges()
    e = int(edges[pick % len(edges)])
    if not em.is_flip_ok(e):
        return None
    em.flip(e)
    return (0, 0, 0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(MESHES)),
       steps=st.lists(st.tuples(st.sampled_from(OPERATIONS), st.integers(0, 10_000)), min_size=1, max_size=40))
def test_random_allowed_operations_keep_invariants_and_change_euler_exactly(name, steps):
    em = EditableMesh.from_mesh(MESHES[name](), extra_vertices=8, extra_faces=16)
    chi = em.euler_characteristic
    for kind, pick in steps:
        before = counts(em)
        expected = apply_random_operation(em, kind, pick)
        em.check_invariants()
        after = counts(em)
        change = tuple(a - b for a, b in zip(after, before))
        assert change == (expected or (0, 0, 0)), (kind, change, expected)
        assert em.euler_characteristic == chi
    check_compact(em)


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(MESHES)), seed=st.integers(0, 2**31 - 1))
def test_collapsing_until_every_collapse_is_refused_keeps_a_valid_mesh(name, seed):
    em = EditableMesh.from_mesh(MESHES[name]())
    chi = em.euler_characteristic
    rng = np.random.default_rng(seed)
    progress = True
    while progress:
        progress = False
        for h in rng.permutation(2 * em.edge_slots):
            if em.is_collapse_ok(int(h)):
                em.collapse(int(h))
                progress = True
        em.check_invariants()
    assert em.euler_characteristic == chi
    mesh = check_compact(em)
    # Nothing collapsible is left: a closed genus-0 surface ends as a tetrahedron.
    if name == "icosphere":
        assert (mesh.n_vertices, mesh.n_faces) == (4, 4)


@settings(max_examples=30, deadline=None)
@given(steps=st.lists(st.tuples(st.sampled_from(("insert_vertex", "insert_edge", "remove_edge", "split_face",
                                                 "collapse", "remove_vertex")),
                                st.integers(0, 10_000)), min_size=1, max_size=30))
def test_polygon_operations_and_collapses_keep_invariants_and_change_euler_exactly(steps):
    em = EditableMesh.from_mesh(shapes.torus(n_major=6, n_minor=4, quads=True))
    chi = em.euler_characteristic
    for kind, pick in steps:
        before = counts(em)
        expected = (0, 0, 0)
        if kind == "insert_vertex":
            edges = em.live_edges()
            em.insert_vertex(int(edges[pick % len(edges)]))
            expected = (1, 1, 0)
        elif kind == "remove_edge":
            edges = em.live_edges()
            e = int(edges[pick % len(edges)])
            if em.is_remove_edge_ok(e):
                em.remove_edge(e)
                expected = (0, -1, -1)
        elif kind == "split_face":
            faces = em.live_faces()
            f = int(faces[pick % len(faces)])
            k = len(em.face_vertices(f))
            em.split_face(f)
            expected = (1, k, k - 1)
        elif kind == "remove_vertex":
            vertices = em.live_vertices()
            v = int(vertices[pick % len(vertices)])
            if em.is_remove_vertex_ok(v):
                n = em.valence(v)  # the torus is closed: n edges go, n faces become one
                corners = sum(len(em.face_vertices(f)) - 2 for f in set(_faces_around(em, v)))
                f = em.remove_vertex(v)
                assert len(em.face_vertices(f)) == corners
                expected = (-1, -n, -(n - 1))
        elif kind == "collapse":
            edges = em.live_edges()
            h = int(2 * edges[pick % len(edges)] + (pick // len(edges)) % 2)
            if em.is_collapse_ok(h):
                # A triangle beside the edge disappears with one more edge; a polygon loses a corner.
                sides = [int(em.state.he_face[g]) for g in (h, h ^ 1)]
                triangles = sum(1 for f in sides if f >= 0 and len(em.face_vertices(f)) == 3)
                em.collapse(h)
                expected = (-1, -1 - triangles, -triangles)
        else:
            faces = em.live_faces()
            f = int(faces[pick % len(faces)])
            h0 = int(em.state.face_he[f])
            cycle = [h0]
            while int(em.state.he_next[cycle[-1]]) != h0:
                cycle.append(int(em.state.he_next[cycle[-1]]))
            if len(cycle) >= 4:
                h1 = cycle[2 + pick % (len(cycle) - 3)]
                if em.find_halfedge(em.to_vertex(h0), em.to_vertex(h1)) < 0:
                    em.insert_edge(h0, h1)
                    expected = (0, 1, 1)
        em.check_invariants()
        assert tuple(a - b for a, b in zip(counts(em), before)) == expected, kind
        assert em.euler_characteristic == chi
    check_compact(em)


def _faces_around(em: EditableMesh, v: int) -> list[int]:
    """The faces at v in rotation order (−1 for the boundary gap)."""
    s = em.state
    h0 = int(s.vertex_he[v])
    faces, h = [], h0
    while True:
        faces.append(int(s.he_face[h]))
        h = int(s.he_next[h ^ 1])
        if h == h0:
            return faces


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(MESHES)), seed=st.integers(0, 2**31 - 1))
def test_removing_vertices_until_every_removal_is_refused_keeps_a_valid_mesh(name, seed):
    em = EditableMesh.from_mesh(MESHES[name](), extra_faces=400)
    chi = em.euler_characteristic
    rng = np.random.default_rng(seed)
    progress = True
    while progress:
        progress = False
        for v in rng.permutation(em.vertex_slots):
            if not em.state.vertex_deleted[v] and remove_and_triangulate(em, int(v)):
                progress = True
                em.check_invariants()
    assert em.euler_characteristic == chi
    mesh = check_compact(em)
    if name == "icosphere":  # a closed genus-0 surface ends as a tetrahedron, as with collapses
        assert (mesh.n_vertices, mesh.n_faces) == (4, 4)


# ---------------------------------------------------------------------- vertex removal fixtures


def test_remove_vertex_of_a_one_ring_leaves_the_rim_polygon():
    em = EditableMesh.from_mesh(one_ring(6))
    assert em.is_remove_vertex_ok(0)
    f = em.remove_vertex(0)
    em.check_invariants()
    assert counts(em) == (6, 6, 1)
    corners = em.face_vertices(f).tolist()
    assert sorted(corners) == [1, 2, 3, 4, 5, 6]
    start = corners.index(1)
    assert corners[start:] + corners[:start] == [1, 2, 3, 4, 5, 6]  # the rim's own orientation
    mesh = check_compact(em)
    assert mesh.face_degrees.tolist() == [6]


def test_remove_boundary_vertex_closes_the_hole_with_a_boundary_edge():
    em = EditableMesh.from_mesh(shapes.grid(3, 3))
    v = 1  # (0, 1/3) on the left side: neighbours 0 and 2 along the boundary, two inside
    ring = sorted(int(w) for w in em.vertex_ring(v))
    assert em.is_boundary_vertex(v) and len(ring) == 4 and {0, 2} <= set(ring)
    before = counts(em)
    f = em.remove_vertex(v)
    em.check_invariants()
    assert tuple(a - b for a, b in zip(counts(em), before)) == (-1, -3, -2)
    assert sorted(em.face_vertices(f).tolist()) == ring
    h = em.find_halfedge(0, 2)
    assert h >= 0 and em.is_boundary_edge(h >> 1)
    assert [em.is_boundary_vertex(w) for w in ring] == [w in (0, 2) for w in ring]


def test_remove_vertex_is_refused_on_tetrahedron_ear_triangular_hole_and_locks():
    tetra = EditableMesh.from_mesh(shapes.tetrahedron())
    assert not any(tetra.is_remove_vertex_ok(v) for v in range(4))  # the triangle would duplicate a face
    with pytest.raises(EditError):
        tetra.remove_vertex(0)
    tetra.check_invariants()
    ear = EditableMesh.from_mesh(Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]]))
    assert not ear.is_remove_vertex_ok(1) and not ear.is_remove_vertex_ok(3)  # one triangle each
    assert ear.is_remove_vertex_ok(0)
    tube = EditableMesh.from_mesh(triangular_tube())
    assert not any(tube.is_remove_vertex_ok(v) for v in range(6))  # both neighbours on the rim are joined
    em = EditableMesh.from_mesh(one_ring(6))
    em.locked_vertex[0] = True
    assert not em.is_remove_vertex_ok(0)
    em.locked_vertex[0] = False
    em.locked_edge[em.find_halfedge(0, 4) >> 1] = True
    assert not em.is_remove_vertex_ok(0)
    em.locked_edge[:] = False
    assert em.is_remove_vertex_ok(0)
    em.remove_vertex(0)
    with pytest.raises(EditError):
        em.remove_vertex(0)


def test_remove_vertex_is_refused_when_the_hole_would_repeat_a_vertex():
    # Two quads at v share corner w, which is not a neighbour of v: the hole would pass w twice.
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0], [1, -1, 0], [0, 1, 0], [0, -1, 0]], float)
    v, a, w, b, c, d, e = range(7)
    faces = [[v, b, w, a], [v, a, w, c], [v, c, e], [v, e, d], [v, d, b]]
    em = EditableMesh.from_mesh(Mesh(vertices, faces))
    assert not em.is_remove_vertex_ok(v)


def test_insert_diagonal_cuts_the_face_between_two_corners():
    em = EditableMesh.from_mesh(one_ring(6))
    f = em.remove_vertex(0)
    h = em.insert_diagonal(f, 1, 4)
    em.check_invariants()
    assert int(em.state.he_face[h]) == f
    assert sorted(em.face_vertices(f).tolist()) == [1, 4, 5, 6]  # f keeps the corners from 4 on to 1
    assert sorted(em.face_vertices(int(em.state.he_face[h ^ 1])).tolist()) == [1, 2, 3, 4]
    with pytest.raises(EditError):
        em.insert_diagonal(f, 4, 5)  # neighbours along the face
    with pytest.raises(EditError):
        em.insert_diagonal(f, 1, 2)  # 2 is not a corner of f


# ---------------------------------------------------------------------- collapse fixtures


def test_collapse_of_a_one_ring_spoke_removes_the_centre_and_two_faces():
    em = EditableMesh.from_mesh(one_ring(6))
    h = em.find_halfedge(0, 1)
    assert em.is_collapse_ok(h)
    kept = em.collapse(h, [0.5, 0.0, 0.0])
    em.check_invariants()
    assert kept == 1 and counts(em) == (6, 9, 4)
    assert np.allclose(em.points[1], [0.5, 0.0, 0.0])
    assert em.is_boundary_vertex(1) and sorted(em.vertex_ring(1)) == [2, 3, 4, 5, 6]
    check_compact(em)


def test_collapse_of_a_rim_edge_is_a_boundary_collapse():
    em = EditableMesh.from_mesh(one_ring(6))
    h = em.find_halfedge(1, 2)
    assert em.is_boundary_edge(h >> 1) and em.is_collapse_ok(h) and em.is_collapse_ok(h ^ 1)
    em.collapse(h)
    em.check_invariants()
    assert counts(em) == (6, 10, 5)


def test_collapsing_the_centre_into_the_rim_or_the_rim_into_the_centre_are_both_allowed():
    for a, b in ((0, 3), (3, 0)):
        em = EditableMesh.from_mesh(one_ring(5))
        h = em.find_halfedge(a, b)
        assert em.is_collapse_ok(h)
        em.collapse(h)
        em.check_invariants()
        assert em.is_boundary_vertex(b)


def test_open_cone_collapses_down_to_a_single_triangle_and_no_further():
    em = EditableMesh.from_mesh(one_ring(8, height=1.0))
    while True:
        allowed = [h for h in range(2 * em.edge_slots) if em.is_collapse_ok(h)]
        if not allowed:
            break
        em.collapse(allowed[0])
        em.check_invariants()
    assert counts(em) == (3, 3, 1)


def test_interior_edge_between_two_boundary_vertices_is_refused_on_an_l_shape():
    em = EditableMesh.from_mesh(l_shape())
    # 1 = (1, 0) and 4 = (1, 1), the notch corner: both on the boundary, the edge between two squares.
    h = em.find_halfedge(1, 4)
    assert h >= 0 and not em.is_boundary_edge(h >> 1)
    assert em.is_boundary_vertex(1) and em.is_boundary_vertex(4)
    assert not em.is_collapse_ok(h) and not em.is_collapse_ok(h ^ 1)
    with pytest.raises(EditError):
        em.collapse(h)
    em.check_invariants()
    assert counts(em) == (8, 13, 6)
    # A boundary edge of the same vertex is fine.
    assert em.is_collapse_ok(em.find_halfedge(1, 0))


def test_every_collapse_of_a_tetrahedron_is_refused():
    em = EditableMesh.from_mesh(shapes.tetrahedron())
    assert not any(em.is_collapse_ok(h) for h in range(2 * em.edge_slots))


def test_collapse_that_would_close_a_triangular_hole_is_refused():
    em = EditableMesh.from_mesh(triangular_tube())
    for h in range(2 * em.edge_slots):
        a, b = em.from_vertex(h), em.to_vertex(h)
        if (a < 3) == (b < 3):  # an edge of a triangular end: its third rim vertex is a common neighbour
            assert not em.is_collapse_ok(h)


@pytest.mark.parametrize("faces, collapsed", [
    ([[2, 0, 1, 3], [3, 0, 2], [0, 3, 1]], (2, 0)),  # the quad would shrink onto triangle (0, 3, 1)
    ([[3, 1, 0, 2], [0, 1, 3, 2]], (3, 1)),  # two quads back to back would both shrink to (0, 1, 2)
    ([[3, 0, 2, 1], [3, 2, 0], [2, 3, 1]], (2, 0)),  # the quad would shrink onto (2, 3, 1) renamed
], ids=["quad-onto-triangle", "quad-onto-quad", "quad-onto-renamed-triangle"])
def test_collapse_that_leaves_two_triangles_on_the_same_vertices_is_refused(faces, collapsed):
    # Closed polygon meshes found by a random search: each collapse passed the vertex link test.
    mesh = Mesh(np.random.default_rng(0).random((4, 3)), faces)
    em = EditableMesh.from_mesh(mesh)
    assert not em.is_collapse_ok(em.find_halfedge(*collapsed))


def test_collapse_of_the_last_triangle_is_refused():
    em = EditableMesh.from_mesh(Mesh(np.eye(3), [[0, 1, 2]]))
    assert not any(em.is_collapse_ok(h) for h in range(6))


def test_two_triangles_collapse_to_one():
    em = EditableMesh.from_mesh(Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]]))
    h = em.find_halfedge(0, 1)
    assert em.is_collapse_ok(h)
    em.collapse(h)
    em.check_invariants()
    assert counts(em) == (3, 3, 1)
    assert not em.is_collapse_ok(em.find_halfedge(0, 2))  # the interior diagonal was refused before, too


def test_locks_block_removal_and_moves_but_not_collapsing_onto_a_locked_vertex():
    em = EditableMesh.from_mesh(one_ring(6))
    em.locked_vertex[0] = True
    assert not em.is_collapse_ok(em.find_halfedge(0, 1))
    assert em.is_collapse_ok(em.find_halfedge(1, 0))
    em.locked_vertex[0] = False
    em.locked_edge[em.find_halfedge(0, 3) >> 1] = True
    assert not em.is_collapse_ok(em.find_halfedge(0, 1))  # would move the locked edge 0–3
    assert not em.is_collapse_ok(em.find_halfedge(3, 0))
    assert em.is_collapse_ok(em.find_halfedge(1, 0))
    assert not em.is_flip_ok(em.find_halfedge(0, 3) >> 1)


def test_lock_boundary_keeps_every_boundary_vertex_through_a_collapse_pass():
    mesh = holed_grid()
    em = EditableMesh.from_mesh(mesh)
    em.lock_boundary()
    boundary = [v for v in range(em.vertex_slots) if em.is_boundary_vertex(v)]
    for h in range(2 * em.edge_slots):
        if em.is_collapse_ok(h):
            em.collapse(h)
    em.check_invariants()
    assert not em.state.vertex_deleted[boundary].any()
    assert sorted(v for v in em.live_vertices() if em.is_boundary_vertex(v)) == boundary


# ---------------------------------------------------------------------- flips and splits


def test_flip_turns_the_diagonal_of_a_quad():
    em = EditableMesh.from_mesh(Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]]))
    e = em.find_halfedge(0, 2) >> 1
    assert em.is_flip_ok(e)
    em.flip(e)
    em.check_invariants()
    assert sorted(em.edge_vertices(e)) == [1, 3]
    assert em.find_halfedge(0, 2) < 0
    mesh = check_compact(em)
    assert sorted(map(sorted, mesh.faces.tolist())) == [[0, 1, 3], [1, 2, 3]]


def test_flip_is_refused_on_a_boundary_edge_and_when_the_new_edge_exists():
    em = EditableMesh.from_mesh(one_ring(6))
    rim = em.find_halfedge(1, 2) >> 1
    assert not em.is_flip_ok(rim)
    with pytest.raises(EditError):
        em.flip(rim)
    tetra = EditableMesh.from_mesh(shapes.tetrahedron())
    assert not any(tetra.is_flip_ok(e) for e in range(tetra.edge_slots))
    # A valence-3 interior vertex: flipping one of its edges would duplicate an existing edge.
    em = EditableMesh.from_mesh(one_ring(3))
    em2 = EditableMesh.from_mesh(Mesh(np.vstack([em.points, [[0, 0, -1.0]]]),
                                      [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]))
    assert not any(em2.is_flip_ok(e) for e in range(em2.edge_slots))


def test_split_of_a_boundary_edge_adds_a_boundary_vertex_and_one_face():
    em = EditableMesh.from_mesh(shapes.grid(3, 3))
    e = next(e for e in range(em.edge_slots) if em.is_boundary_edge(e))
    a, b = em.edge_vertices(e)
    v = em.split_edge(e)
    em.check_invariants()
    assert counts(em) == (17, 35, 19)
    assert em.is_boundary_vertex(v) and em.state.he_face[em.state.vertex_he[v]] < 0
    assert np.allclose(em.points[v], 0.5 * (em.points[a] + em.points[b]))
    assert sorted(map(int, em.vertex_ring(v))) == sorted({a, b, *em.vertex_ring(v)})
    check_compact(em)


def test_split_of_an_interior_edge_and_of_a_face():
    em = EditableMesh.from_mesh(shapes.icosahedron())
    em.split_edge(0)
    em.check_invariants()
    assert counts(em) == (13, 33, 22)
    v = em.split_face(3, [0.0, 0.0, 0.0])
    em.check_invariants()
    assert counts(em) == (14, 36, 24) and em.valence(v) == 3


def test_split_face_of_a_quad_makes_four_triangles():
    em = EditableMesh.from_mesh(shapes.cube())
    v = em.split_face(0)
    em.check_invariants()
    assert counts(em) == (9, 16, 9) and em.valence(v) == 4


def test_locked_edge_split_passes_the_lock_to_both_halves():
    em = EditableMesh.from_mesh(shapes.grid(2, 2))
    e = em.find_halfedge(0, 1) >> 1
    em.locked_edge[e] = True
    v = em.split_edge(e)
    halves = [em.find_halfedge(v, 0) >> 1, em.find_halfedge(v, 1) >> 1]
    assert all(em.locked_edge[halves])
    assert not em.locked_edge[[em.find_halfedge(v, w) >> 1 for w in em.vertex_ring(v) if w not in (0, 1)]].any()


# ---------------------------------------------------------------------- geometric guards


def test_fold_over_is_detected_when_the_kept_vertex_moves_past_the_ring():
    em = EditableMesh.from_mesh(shapes.grid(4, 4))
    centre = 6  # (1, 1) of the 5 × 5 lattice in [0, 1]²
    h = em.find_halfedge(centre, em.vertex_ring(centre)[0])
    assert not em.collapse_flips_normals(h, max_angle=10.0)
    beyond = em.points[centre] + 3.0 * (em.points[centre] - em.points[em.to_vertex(h)])  # past the far side
    assert em.collapse_flips_normals(h, beyond, max_angle=170.0)
    tilted = em.points[em.to_vertex(h)] + [0.0, 0.0, 0.2]
    assert em.collapse_flips_normals(h, tilted, max_angle=10.0)
    assert not em.collapse_flips_normals(h, tilted, max_angle=80.0)


@numba.njit(cache=False)
def _triangle_folds(state, h, p, min_cos):
    return collapse_flips_triangle_normals(state, h, p, min_cos)


def _folds_by_brute_force(mesh, h, p, max_angle):
    """(folds, margin) of collapsing half-edge h (its from-vertex into its to-vertex, placed at p):
    every face at either end but the triangles beside the edge (which vanish; a polygon there
    loses a corner), its Newell normal before and after (numpy), degenerate after when
    |2A| ≤ 1e−12 × its longest side², folding when the normals' angle exceeds max_angle;
    margin: how far the closest face is from flipping the answer."""
    he = mesh.halfedges
    v0, v1 = he.he_to_vertex[h ^ 1], he.he_to_vertex[h]
    beside = {he.he_face[h], he.he_face[h ^ 1]}
    folds, margin = False, np.inf
    for f, polygon in enumerate(mesh.polygons()):
        polygon = list(polygon)
        if (f in beside and len(polygon) == 3) or not (v0 in polygon or v1 in polygon):
            continue
        before = mesh.vertices[polygon]
        after = before.copy()
        after[[i for i, v in enumerate(polygon) if v in (v0, v1)]] = p
        n = np.cross(before - before[0], np.roll(before, -1, axis=0) - before[0]).sum(axis=0)
        m = np.cross(after - after[0], np.roll(after, -1, axis=0) - after[0]).sum(axis=0)
        longest = (np.linalg.norm(after - np.roll(after, -1, axis=0), axis=1) ** 2).max()
        if np.linalg.norm(n) == 0.0:
            continue
        if np.linalg.norm(m) <= 1e-12 * longest:
            return True, np.inf
        cos = n @ m / np.linalg.norm(n) / np.linalg.norm(m)
        folds |= cos < np.cos(np.radians(max_angle))
        margin = min(margin, abs(cos - np.cos(np.radians(max_angle))))
    return folds, margin


@pytest.mark.parametrize("name", ["bumpy sphere", "quad control mesh"])
def test_collapse_flips_normals_matches_a_brute_force_angle_test(name):
    """The fold guard (cross products of each triangle's spoke, Newell normals for polygons)
    decides as a numpy reference of every surviving face's normal before and after, at random
    placements around the edges and three angle bounds (cases within 1e−9 of the bound left out)."""
    if name == "bumpy sphere":
        s = shapes.icosphere(2)
        mesh = s.copy_with(vertices=s.vertices * (1 + 0.2 * np.sin(5 * s.vertices[:, :1])))
    else:
        from meshforge import data

        mesh = data.load("spot_control")  # quads
    em = EditableMesh.from_mesh(mesh)
    rng = np.random.default_rng(3)
    he = mesh.halfedges
    triangles = mesh.is_triangle_mesh
    checked = 0
    for h in rng.choice(2 * he.n_edges, size=min(120, 2 * he.n_edges), replace=False):
        a, b = mesh.vertices[he.he_to_vertex[h ^ 1]], mesh.vertices[he.he_to_vertex[h]]
        p = 0.5 * (a + b) + rng.normal(scale=0.3 * np.linalg.norm(b - a), size=3)
        for angle in (30.0, 60.0, 90.0):
            expected, margin = _folds_by_brute_force(mesh, int(h), p, angle)
            if margin > 1e-9:
                assert em.collapse_flips_normals(int(h), p, max_angle=angle) == expected, (h, angle)
                if triangles:  # the triangle meshes' variant (the decimation engine's) decides the same
                    assert _triangle_folds(em.state, int(h), p, np.cos(np.radians(angle))) == expected
                checked += 1
    assert checked > 100


def test_quality_helpers_on_equilateral_and_right_triangles():
    s = np.sqrt(3) / 2
    em = EditableMesh.from_mesh(Mesh([[0, 0, 0], [1, 0, 0], [0.5, s, 0], [0, 1, 0]], [[0, 1, 2]]))
    angle, aspect = em.face_quality(0)
    assert angle == pytest.approx(60.0) and aspect == pytest.approx(1.0)
    right = EditableMesh.from_mesh(Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    angle, aspect = right.vertex_quality(0)
    assert angle == pytest.approx(45.0) and aspect == pytest.approx(np.sqrt(3) * 2 / 2)


def test_collapse_quality_reports_the_triangles_left_around_the_kept_vertex():
    em = EditableMesh.from_mesh(one_ring(6))
    h = em.find_halfedge(1, 0)
    angle, aspect = em.collapse_quality(h)  # rim vertex 1 removed, centre stays: 4 triangles around it
    assert 0 < angle <= 60.0 + 1e-9 and aspect >= 1.0
    em.collapse(h)
    assert em.vertex_quality(0)[0] == pytest.approx(angle)


# ---------------------------------------------------------------------- capacity, compact, garbage


def test_split_without_room_returns_no_capacity_and_changes_nothing_until_reserved():
    em = EditableMesh.from_mesh(shapes.icosahedron())
    before = (counts(em), em.state.he_next.copy())
    assert _kernel_split(em.state, 0) == NO_CAPACITY
    assert counts(em) == before[0] and np.array_equal(em.state.he_next, before[1])
    em.reserve(1, 2)
    assert em.capacity == (13, 33, 22)
    assert _kernel_split(em.state, 0) == 12
    em.check_invariants()
    em.split_edge(1)  # the Python wrapper grows on its own
    em.check_invariants()
    assert em.n_vertices == 14


def test_operators_on_deleted_elements_report_deleted():
    em = EditableMesh.from_mesh(shapes.icosphere(1))
    h = next(h for h in range(2 * em.edge_slots) if em.is_collapse_ok(h))
    face = int(em.state.he_face[h])
    em.collapse(h)
    assert _kernel_collapse(em.state, h) == DELETED
    with pytest.raises(EditError):
        em.split_face(face)
    with pytest.raises(EditError):
        em.collapse_quality(h)
    with pytest.raises(EditError):
        em.flip(h >> 1)
    with pytest.raises(EditError):
        em.split_edge(h >> 1)


def test_compact_carries_vertex_and_face_attributes():
    grid = shapes.grid(3, 3)
    color = grid.vertices * [1.0, 2.0, 0.0]
    label = np.arange(grid.n_vertices, dtype=np.int32)
    mesh = grid.copy_with(vertex_attributes={"color": color, "label": label},
                          face_attributes={"region": np.arange(grid.n_faces) % 3})
    em = EditableMesh.from_mesh(mesh, extra_vertices=4, extra_faces=8)
    e = em.find_halfedge(5, 6) >> 1
    v = em.split_edge(e, 0.25 * em.points[5] + 0.75 * em.points[6])
    f = em.split_face(0)
    em.collapse(next(h for h in range(2 * em.edge_slots) if em.is_collapse_ok(h)))
    out, vertex_map, face_map = em.compact()
    assert out.vertex_attributes["label"].dtype == np.int32
    assert out.face_attributes["region"].dtype == mesh.face_attributes["region"].dtype
    new = vertex_map[v]
    assert np.allclose(out.vertex_attributes["color"][new], 0.25 * color[5] + 0.75 * color[6])
    assert out.vertex_attributes["label"][new] == 6  # the nearest parent's label
    kept = np.flatnonzero(vertex_map[:grid.n_vertices] >= 0)
    assert np.array_equal(out.vertex_attributes["label"][vertex_map[kept]], label[kept])
    assert out.vertex_attributes["color"][vertex_map[f]].shape == (3,)
    regions = out.face_attributes["region"]
    live_original = np.flatnonzero(face_map[:grid.n_faces] >= 0)
    assert np.array_equal(regions[face_map[live_original]], mesh.face_attributes["region"][live_original])


def test_collect_garbage_renumbers_in_place_like_compact():
    em = EditableMesh.from_mesh(shapes.torus(n_major=10, n_minor=6), extra_vertices=10, extra_faces=20)
    rng = np.random.default_rng(3)
    for _ in range(30):
        h = int(rng.integers(2 * em.edge_slots))
        if em.is_collapse_ok(h):
            em.collapse(h)
    for e in rng.choice(em.live_edges(), 5, replace=False):
        em.split_edge(int(e))
    expected, _, _ = em.compact()
    vertex_map, edge_map, face_map = em.collect_garbage()
    em.check_invariants()
    assert em.vertex_slots == em.n_vertices and em.edge_slots == em.n_edges and em.face_slots == em.n_faces
    assert np.count_nonzero(edge_map >= 0) == em.n_edges
    again, identity, _ = em.compact()
    assert np.array_equal(identity, np.arange(em.n_vertices))
    assert np.array_equal(again.vertices, expected.vertices)
    assert np.array_equal(again.face_indices, expected.face_indices)
    assert em.is_collapse_ok(next(h for h in range(2 * em.edge_slots) if em.is_collapse_ok(h)))


def test_check_invariants_names_the_broken_element():
    em = EditableMesh.from_mesh(shapes.icosahedron())
    em.state.he_next[5] = em.state.he_next[7]
    with pytest.raises(InvariantError) as info:
        em.check_invariants()
    assert info.value.code == 13
    em = EditableMesh.from_mesh(shapes.icosahedron())
    em.state.vertex_he[3] = em.state.vertex_he[4]
    with pytest.raises(InvariantError, match="vertex_he"):
        em.check_invariants()


def test_from_mesh_rejects_non_manifold_input():
    from meshforge.errors import NonManifoldError

    with pytest.raises(NonManifoldError):
        EditableMesh.from_mesh(Mesh(np.zeros((5, 3)), [[0, 1, 2], [0, 1, 3], [0, 1, 4]]))


# ---------------------------------------------------------------------- kernel level


@numba.njit(cache=False)
def _kernel_split(state, e):
    return split_edge(state, e, np.array([0.0, 0.0, 0.0]))


@numba.njit(cache=False)
def _kernel_collapse(state, h):
    return collapse(state, h)


@numba.njit(cache=False)
def _collapse_in_order(state, target_faces):
    """A user kernel driving the operators: what decimation does, without Python per step."""
    done = 0
    for h in range(state.he_to.shape[0]):
        if state.counts[LIVE_FACES] <= target_faces:
            break
        if is_collapse_ok(state, h):
            collapse(state, h)
            done += 1
    return done


def test_operators_are_callable_from_a_user_kernel_and_match_the_python_wrappers():
    mesh = shapes.icosphere(2)
    em = EditableMesh.from_mesh(mesh)
    done = _collapse_in_order(em.state, 100)
    em.check_invariants()
    reference = EditableMesh.from_mesh(mesh)
    for h in range(2 * reference.edge_slots):
        if reference.n_faces <= 100:
            break
        if reference.is_collapse_ok(h):
            reference.collapse(h)
    assert em.n_faces == reference.n_faces <= 100 and done == (mesh.n_faces - em.n_faces) // 2
    assert np.array_equal(em.compact()[0].face_indices, reference.compact()[0].face_indices)


def test_precompile_tour_runs_every_entry_kernel():
    from meshforge.editing import precompile_tour

    precompile_tour()


# ---------------------------------------------------------------------- cutting into parts and gluing back
def _holed_lattice(n=24):
    """An n × n grid with three holes (the 1-rings of three vertices removed)."""
    g = shapes.grid(n, n)
    keep = ~np.isin(g.faces, [n + 4, 7 * (n + 1) + 9, 15 * (n + 1) + 17]).any(axis=1)
    return Mesh(g.vertices, g.faces[keep])


def _labels(mesh, n_parts, step):
    """Parts of cells of the lattice: (i + step · j) mod n_parts — step 1 with two parts is a
    checkerboard, whose lattice vertices have four fans in two parts (pinches)."""
    cells = np.floor(mesh.vertices[mesh.triangles].mean(axis=1)[:, :2] * 12).astype(int)
    return ((cells[:, 0] + step * cells[:, 1]) % n_parts).astype(np.int32)


def _group(labels, n):
    """(order, starts, rank) of a stable sort by label (what MeshCut expects of its ``group``)."""
    order = np.argsort(labels, kind="stable")
    starts = np.searchsorted(labels[order], np.arange(n + 1)).astype(np.int64)
    rank = np.empty(len(labels), np.int32)
    rank[order] = np.arange(len(labels)) - starts[labels[order]]
    return order, starts, rank


def _face_set(faces):
    """Faces as a set of rows, each rotated to start at its smallest vertex (winding kept)."""
    faces = np.asarray(faces)
    shift = faces.argmin(axis=1)
    rolled = np.array([np.roll(f, -k) for f, k in zip(faces, shift)])
    return {tuple(r) for r in rolled.tolist()}


@pytest.mark.parametrize("n_parts, step", [(2, 1), (7, 3), (40, 5)])
def test_cut_parts_pass_the_invariant_check_and_hold_exactly_their_faces(n_parts, step):
    """Each part of a cut (holes, and pinched vertices where the labelling touches itself at a
    corner) is a valid editable mesh whose faces, on the vertices of its fans, are the part's faces."""
    from meshforge.editing import MeshCut, check_state

    mesh = _holed_lattice()
    cut = MeshCut(mesh, _labels(mesh, n_parts, step), n_parts, _group)
    pinched = 0
    for p in range(n_parts):
        em = cut.part(p)
        assert check_state(em.state) == (0, -1)
        out, vertex_map, _ = em.compact()
        fans = cut.fans_of(p)
        pinched += len(fans) - len(np.unique(cut.fan_vertex[fans]))
        original = cut.fan_vertex[fans[np.argsort(vertex_map)[-out.n_vertices:]]]  # slots in order: all live
        assert _face_set(original[out.triangles]) == _face_set(mesh.triangles[cut.faces_of(p)])
    assert sum(len(cut.faces_of(p)) for p in range(n_parts)) == mesh.n_faces
    if n_parts == 2:
        assert pinched > 0  # the checkerboard pinches the parts at the lattice vertices


@pytest.mark.parametrize("n_parts, step", [(2, 1), (7, 3)])
def test_gluing_the_parts_of_a_cut_gives_the_mesh_back(n_parts, step):
    from meshforge.editing import MeshCut, check_state, glue

    mesh = _holed_lattice()
    cut = MeshCut(mesh, _labels(mesh, n_parts, step), n_parts, _group)
    parts = [cut.part(p) for p in range(n_parts)]
    glued = glue(parts, [cut.fan_vertex[cut.fans_of(p)] for p in range(n_parts)])
    assert check_state(glued.mesh.state) == (0, -1)
    out, _, _ = glued.mesh.compact()
    vertex_of = np.concatenate([cut.fan_vertex[cut.fans_of(p)] for p in range(n_parts)])[glued.first_slot]
    assert np.array_equal(np.sort(vertex_of), np.unique(mesh.triangles))  # the holes' centres are unused
    assert np.array_equal(out.vertices, mesh.vertices[vertex_of])
    assert _face_set(vertex_of[out.triangles]) == _face_set(mesh.triangles)
    assert (glued.copies > 1).sum() > 0 and (glued.edge_old < 0).sum() > 0  # seams were glued


def test_parts_edited_away_from_their_seams_glue_into_a_valid_mesh():
    """Random guard-approved collapses in every part, with the seam vertices and their neighbours
    locked: the glued mesh passes the invariant check and has the parts' faces and the input's
    boundary loops and Euler characteristic."""
    from meshforge.editing import MeshCut, check_state, glue

    mesh = _holed_lattice()
    n_parts = 5
    cut = MeshCut(mesh, _labels(mesh, n_parts, 2), n_parts, _group)
    fans_per_vertex = np.bincount(cut.fan_vertex, minlength=mesh.n_vertices)
    near_seam = fans_per_vertex > 1
    near_seam[mesh.edges[near_seam[mesh.edges].any(axis=1)].ravel()] = True
    rng = np.random.default_rng(5)
    parts = []
    for p in range(n_parts):
        em = cut.part(p)
        em.locked_vertex[near_seam[cut.fan_vertex[cut.fans_of(p)]]] = True
        for h in rng.permutation(2 * em.edge_slots):
            if em.n_faces <= len(cut.faces_of(p)) // 2:
                break
            if em.is_collapse_ok(int(h)):
                em.collapse(int(h))
        assert check_state(em.state) == (0, -1)
        parts.append(em)
    glued = glue(parts, [cut.fan_vertex[cut.fans_of(p)] for p in range(n_parts)])
    assert check_state(glued.mesh.state) == (0, -1)
    assert glued.mesh.n_faces == sum(em.n_faces for em in parts) < mesh.n_faces
    assert glued.mesh.euler_characteristic == mesh.halfedges.euler_characteristic
    out, _, _ = glued.mesh.compact()
    assert len(out.halfedges.boundary_loops()) == len(mesh.halfedges.boundary_loops())
