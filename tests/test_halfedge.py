"""HalfEdges: PMP-layout invariants on random meshes, tiny fixtures, queries and the four failure modes."""

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import (
    InconsistentOrientationError,
    InvalidMeshError,
    Mesh,
    NonManifoldEdgeError,
    NonManifoldError,
    NonManifoldVertexError,
    NotTriangleMeshError,
    shapes,
)
from meshforge.analysis import analyze
from meshforge.errors import DegenerateFaceError
from meshforge.halfedge import (
    Components,
    HalfEdges,
    _all_triangles,
    _connect,
    degenerate_face_flags,
)

PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------- tiny fixtures (PMP-style)
def one_triangle() -> Mesh:
    return Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])


def fan(n: int = 6, *, closed: bool = True) -> Mesh:
    """Vertex 0 at the centre of n triangles; ``closed=False`` leaves out the last one (centre on the boundary)."""
    angles = 2 * np.pi * np.arange(n) / n
    vertices = np.vstack([[0, 0, 0], np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], 1)])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n if closed else n - 1)]
    return Mesh(vertices, faces)


def open_cone(n: int = 8) -> Mesh:
    """An apex over a ring of n vertices, without a base: a disc whose interior vertex is the apex."""
    angles = 2 * np.pi * np.arange(n) / n
    vertices = np.vstack([[0, 0, 1], np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], 1)])
    return Mesh(vertices, [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)])


def l_shape() -> Mesh:
    """Three unit quads in an L; vertex 4 is the inner corner (a boundary vertex with three faces)."""
    vertices = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [0, 2, 0], [1, 2, 0]]
    return Mesh(vertices, [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6]])


def double_pyramid(*, keep_shared_face_twice: bool = False) -> Mesh:
    """Two tetrahedra on the triangle 0-1-2 (apex 3 above, 4 below).

    Without the shared face it is a closed double pyramid; with the shared face stored once per
    tetrahedron (as trimesh's joined_tetrahedra.obj), the three base edges have four faces.
    """
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 1], [0.3, 0.3, -1]]
    above = [[0, 1, 3], [1, 2, 3], [2, 0, 3]]
    below = [[1, 0, 4], [2, 1, 4], [0, 2, 4]]
    shared = [[0, 2, 1], [0, 1, 2]] if keep_shared_face_twice else []
    return Mesh(vertices, above + below + shared)


def bowtie() -> Mesh:
    """Two triangles sharing only vertex 0."""
    return Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], [[0, 1, 2], [0, 3, 4]])


def two_tetrahedra_at_a_vertex() -> Mesh:
    """Two closed tetrahedra sharing vertex 0: two closed fans, no boundary at the vertex."""
    t = shapes.tetrahedron()
    vertices = np.vstack([t.vertices, -t.vertices[1:]])
    other = np.where(t.faces == 0, 0, t.faces + 3)[:, ::-1]  # mirrored, so flip to keep outward normals
    return Mesh(vertices, np.vstack([t.faces, other]))


def flipped(mesh: Mesh, face: int) -> Mesh:
    faces = mesh.faces.copy()
    faces[face] = faces[face][::-1]
    return Mesh(mesh.vertices, faces)


# ---------------------------------------------------------------------- random meshes
def _poly_grid(nx: int, ny: int, rng) -> list:
    """A quad grid with some quads split into triangles and some pairs merged into hexagons."""
    vid = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    faces, used = [], np.zeros((nx, ny), bool)
    for i in range(nx):
        for j in range(ny):
            if used[i, j]:
                continue
            used[i, j] = True
            quad = [vid[i, j], vid[i + 1, j], vid[i + 1, j + 1], vid[i, j + 1]]
            roll = rng.random()
            if roll < 0.2 and i + 1 < nx and not used[i + 1, j]:
                used[i + 1, j] = True
                faces.append([vid[i, j], vid[i + 1, j], vid[i + 2, j], vid[i + 2, j + 1], vid[i + 1, j + 1],
                              vid[i, j + 1]])
            elif roll < 0.5:
                faces += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
            else:
                faces.append(quad)
    return [[int(v) for v in f] for f in faces]


def _part(kind: str, size: int, rng):
    if kind == "grid":
        m = shapes.grid(size + 1, size + 2)
        return m.vertices, [list(f) for f in m.faces]
    if kind == "icosphere":
        m = shapes.icosphere(1 if size < 3 else 2)
        return m.vertices, [list(f) for f in m.faces]
    nx, ny = size + 1, size + 2
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), indexing="ij")
    vertices = np.stack([x, y, np.zeros_like(x)], -1).reshape(-1, 3)
    return vertices, _poly_grid(nx, ny, rng)


@st.composite
def random_meshes(draw, kinds=("grid", "icosphere", "polygons")):
    """Planar pieces (grids, icosphere subsets, mixed polygons) with holes, several parts, isolated vertices."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n_parts = draw(st.integers(1, 3))
    hole_fraction = draw(st.sampled_from([0.0, 0.05, 0.2, 0.5]))
    vertices, faces = [np.zeros((0, 3))], []
    for _ in range(n_parts):
        v, f = _part(draw(st.sampled_from(kinds)), draw(st.integers(1, 5)), rng)
        keep = rng.random(len(f)) >= hole_fraction
        offset = sum(len(a) for a in vertices)
        faces += [[i + offset for i in face] for face, k in zip(f, keep) if k]
        vertices.append(v + rng.normal(size=3) * 10)
    vertices.append(rng.normal(size=(draw(st.integers(0, 4)), 3)))  # isolated vertices
    vertices = np.vstack(vertices)
    perm = rng.permutation(len(vertices))  # random labels: nothing may depend on vertex order
    inverse = np.argsort(perm)
    faces = [[int(inverse[i]) for i in face] for face in faces]
    return Mesh(vertices[perm], faces if faces else None)


# ---------------------------------------------------------------------- the invariants
def assert_halfedge_invariants(he: HalfEdges, mesh: Mesh) -> None:
    H, E, V, F = he.n_halfedges, he.n_edges, he.n_vertices, he.n_faces
    all_h = np.arange(H)
    idx, offsets = mesh.face_indices, mesh.face_offsets
    assert (H, V, F) == (2 * E, mesh.n_vertices, mesh.n_faces)
    twin = he.he_twin
    assert np.array_equal(twin[twin], all_h) and not np.any(twin == all_h)
    assert np.array_equal(he.he_from_vertex, he.he_to_vertex[twin])
    assert np.array_equal(he.he_edge, all_h >> 1)
    # next / prev: inverse permutations, chained head to tail
    assert np.array_equal(np.sort(he.he_next), all_h)
    assert np.array_equal(he.he_next[he.he_prev], all_h) and np.array_equal(he.he_prev[he.he_next], all_h)
    assert np.array_equal(he.he_to_vertex, he.he_from_vertex[he.he_next])
    # each undirected edge of the face list exactly once, as the rows of Mesh.edges
    assert np.array_equal(he.edges, mesh.edges.reshape(-1, 2))
    assert np.all(he.he_from_vertex[0::2] < he.he_to_vertex[0::2])
    # corners <-> interior half-edges
    ch = he.corner_halfedge
    assert len(np.unique(ch)) == len(idx) == np.count_nonzero(he.he_face >= 0)
    assert np.array_equal(he.he_from_vertex[ch], idx)
    assert np.array_equal(he.he_to_vertex[ch], idx[mesh.corner_next])
    assert np.array_equal(he.he_face[ch], mesh.corner_faces)
    assert np.array_equal(he.he_next[ch], ch[mesh.corner_next])
    assert np.array_equal(he.face_he, ch[offsets[:-1]])
    # the next cycle of each face has the face's degree
    degrees = mesh.face_degrees
    length, cur, done = np.zeros(F, int), he.face_he.copy(), np.zeros(F, bool)
    for k in range(1, int(degrees.max(initial=0)) + 1):
        cur = he.he_next[cur]
        assert np.all(he.he_face[cur] == np.arange(F))
        hit = ~done & (cur == he.face_he)
        length[hit], done = k, done | hit
    assert np.array_equal(length, degrees)
    # boundary half-edges: closed next/prev cycles of boundary half-edges, listed by boundary_loops()
    boundary = he.he_face < 0
    assert np.array_equal(boundary, he.is_boundary_halfedge)
    assert np.all(he.he_face[he.he_next[boundary]] < 0) and np.all(he.he_face[he.he_prev[boundary]] < 0)
    assert np.array_equal(he.is_boundary_edge, boundary[0::2] | boundary[1::2])
    loops = he.boundary_loops()
    assert sum(len(loop) for loop in loops) == np.count_nonzero(boundary)
    loop_pairs = sorted((int(a), int(b)) for loop in loops for a, b in zip(loop, np.roll(loop, -1)))
    boundary_pairs = sorted(zip(he.he_from_vertex[boundary].tolist(), he.he_to_vertex[boundary].tolist()))
    assert loop_pairs == boundary_pairs
    assert he.is_closed == (not boundary.any())
    # vertices
    assert np.array_equal(he.valence, np.bincount(he.he_from_vertex, minlength=V))
    assert he.valence.sum() == 2 * E
    referenced = np.bincount(idx, minlength=V) > 0
    assert np.array_equal(he.vertex_he >= 0, referenced)
    used = he.vertex_he >= 0
    assert np.all(he.he_from_vertex[he.vertex_he[used]] == np.flatnonzero(used))
    on_boundary = np.bincount(he.he_from_vertex[boundary], minlength=V) > 0
    assert np.array_equal(he.is_boundary_vertex, on_boundary)
    assert np.all(he.he_face[he.vertex_he[on_boundary]] < 0)
    # rings: counter-clockwise rotation h -> twin(prev(h)), ending at vertex_he
    offsets_r, ring_he = he.vertex_ring_halfedges()
    assert np.array_equal(np.diff(offsets_r), he.valence)
    owner = np.repeat(np.arange(V), he.valence)
    assert np.array_equal(he.he_from_vertex[ring_he], owner)
    last = offsets_r[1:][used] - 1
    assert np.array_equal(ring_he[last], he.vertex_he[used])
    not_last = np.ones(len(ring_he), bool)
    not_last[last] = False
    assert np.array_equal(ring_he[1:][not_last[:-1]], (he.he_prev[ring_he] ^ 1)[:-1][not_last[:-1]])
    r_offsets, neighbours = he.vertex_rings()
    assert np.array_equal(neighbours, he.he_to_vertex[ring_he])
    f_offsets, ring_faces = he.vertex_face_rings()
    assert np.array_equal(np.diff(f_offsets), np.bincount(idx, minlength=V))
    for v in np.flatnonzero(used)[:60]:
        ring, faces = he.vertex_ring(v), he.vertex_faces(v)
        expected = set(mesh.edges[mesh.edges[:, 0] == v, 1]) | set(mesh.edges[mesh.edges[:, 1] == v, 0])
        assert set(ring.tolist()) == expected and len(ring) == len(expected)
        assert np.array_equal(faces, ring_faces[f_offsets[v]:f_offsets[v + 1]])
        assert sorted(faces.tolist()) == sorted(mesh.corner_faces[idx == v].tolist())
        for i, f in enumerate(faces):  # face i holds v -> ring[i] and ring[i+1] -> v
            corners = mesh.face(f).tolist()
            k = corners.index(v)
            assert corners[(k + 1) % len(corners)] == ring[i]
            assert corners[k - 1] == ring[(i + 1) % len(ring)]
    # components
    count, face_labels, vertex_labels = he.components()
    interior = he.edge_faces[(he.edge_faces >= 0).all(axis=1)]
    assert np.array_equal(face_labels[interior[:, 0]], face_labels[interior[:, 1]])
    assert len(np.unique(face_labels)) == count
    assert np.array_equal(vertex_labels[idx], face_labels[mesh.corner_faces])
    assert np.all(vertex_labels[~referenced] == -1)
    # Euler: chi = sum over components of 2 - 2g - b
    b = np.bincount([vertex_labels[loop[0]] for loop in loops], minlength=count)
    assert he.euler_characteristic == int(np.sum(2 - 2 * he.genus - b))
    assert he.euler_characteristic == np.count_nonzero(referenced) - E + F


@PROPERTY
@given(random_meshes())
def test_random_meshes_build_with_pmp_invariants_or_name_their_pinched_vertices(mesh):
    report = analyze(mesh)
    assert report.nonmanifold_edges == 0 and report.oriented  # the generators make neither problem
    if report.nonmanifold_vertices:
        with pytest.raises(NonManifoldVertexError) as caught:
            HalfEdges.from_mesh(mesh)
        assert np.array_equal(caught.value.elements, report.nonmanifold_vertex_list)
        assert caught.value.count == report.nonmanifold_vertices
        return
    he = HalfEdges.from_mesh(mesh)
    assert_halfedge_invariants(he, mesh)
    assert np.all(he.genus == 0)  # every generated piece is planar
    assert he.components().count == report.components == report.components_edge
    assert he.euler_characteristic == report.euler
    assert he.n_boundary_loops == report.boundary_loops


@PROPERTY
@given(random_meshes(kinds=("icosphere",)), st.integers(0, 2**32 - 1))
def test_from_faces_matches_from_mesh_for_any_vertex_labels(mesh, seed):
    if analyze(mesh).nonmanifold_vertices:
        return
    a = HalfEdges.from_mesh(mesh)
    b = HalfEdges.from_faces(mesh.face_indices.astype(np.int64).tolist(), mesh.face_offsets.tolist(), mesh.n_vertices)
    for name in ("he_to_vertex", "he_next", "he_prev", "he_face", "vertex_he", "face_he", "corner_halfedge"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


# ---------------------------------------------------------------------- known shapes: counts and Euler characteristic
@pytest.mark.parametrize(
    "make, counts, euler, genus, loops",
    [
        (one_triangle, (3, 3, 1), 1, [0], 1),
        (lambda: fan(6, closed=True), (7, 12, 6), 1, [0], 1),
        (lambda: fan(6, closed=False), (7, 11, 5), 1, [0], 1),
        (open_cone, (9, 16, 8), 1, [0], 1),
        (l_shape, (8, 10, 3), 1, [0], 1),
        (shapes.tetrahedron, (4, 6, 4), 2, [0], 0),
        (lambda: shapes.grid(4, 3, quads=True), (20, 31, 12), 1, [0], 1),
        (lambda: shapes.icosphere(2), (162, 480, 320), 2, [0], 0),
        (shapes.torus, (768, 2304, 1536), 0, [1], 0),
        (lambda: shapes.torus(quads=True), (768, 1536, 768), 0, [1], 0),
        (shapes.cylinder, (288, 800, 512), 0, [0], 2),
        (shapes.cube, (8, 12, 6), 2, [0], 0),
        (double_pyramid, (5, 9, 6), 2, [0], 0),
    ],
)
def test_fixture_counts_euler_characteristic_and_genus(make, counts, euler, genus, loops):
    mesh = make()
    he = mesh.halfedges
    assert (he.n_vertices, he.n_edges, he.n_faces) == counts
    assert he.euler_characteristic == euler
    assert he.genus.tolist() == genus
    assert he.n_boundary_loops == loops
    assert he.is_closed == (loops == 0) and he.is_manifold
    assert_halfedge_invariants(he, mesh)


def test_mesh_halfedges_is_cached():
    mesh = shapes.icosphere(1)
    assert mesh.halfedges is mesh.halfedges


def test_arrays_are_read_only():
    he = shapes.tetrahedron().halfedges
    for name in ("he_to_vertex", "he_next", "he_prev", "he_face", "vertex_he", "face_he", "corner_halfedge",
                 "edges", "valence", "edge_faces", "he_from_vertex", "is_boundary_vertex"):
        with pytest.raises(ValueError):
            getattr(he, name)[0] = 0
    with pytest.raises(AttributeError):
        he.he_next = None


def test_open_fan_ring_runs_counter_clockwise_from_boundary_to_boundary():
    he = fan(6, closed=False).halfedges
    assert he.vertex_ring(0).tolist() == [1, 2, 3, 4, 5, 6]
    assert he.vertex_faces(0).tolist() == [0, 1, 2, 3, 4]
    assert he.he_face[he.vertex_he[0]] == -1 and he.is_boundary_vertex[0]
    assert he.valence[0] == 6


def test_l_shape_inner_corner_ring_starts_after_the_gap():
    he = l_shape().halfedges
    assert he.vertex_ring(4).tolist() == [7, 3, 1, 5]
    assert he.vertex_faces(4).tolist() == [2, 0, 1]
    assert he.he_to_vertex[he.vertex_he[4]] == 5


def test_closed_fan_ring_is_the_full_counter_clockwise_cycle():
    he = fan(6, closed=True).halfedges
    ring = he.vertex_ring(0).tolist()
    start = ring.index(1)
    assert ring[start:] + ring[:start] == [1, 2, 3, 4, 5, 6]
    assert not he.is_boundary_vertex[0] and he.is_boundary_vertex[1:].all()


def test_ring_of_every_interior_grid_vertex_turns_counter_clockwise():
    mesh = shapes.grid(5, 5)
    he = mesh.halfedges
    for v in np.flatnonzero(~he.is_boundary_vertex):
        d = mesh.vertices[he.vertex_ring(v)] - mesh.vertices[v]
        angles = np.arctan2(d[:, 1], d[:, 0])
        turns = np.mod(np.diff(np.r_[angles, angles[0]]), 2 * np.pi)
        assert np.isclose(turns.sum(), 2 * np.pi) and np.all(turns < np.pi)


def test_one_triangle_boundary_loop_runs_against_the_face():
    he = one_triangle().halfedges
    (loop,) = he.boundary_loops()
    start = loop.tolist().index(0)
    assert loop.tolist()[start:] + loop.tolist()[:start] == [0, 2, 1]
    assert he.edge_faces.tolist() == [[0, -1], [-1, 0], [0, -1]]  # edges (0,1), (0,2), (1,2)


def test_face_adjacency_of_a_tetrahedron_lists_the_other_three_faces():
    mesh = shapes.tetrahedron()
    adjacency = mesh.halfedges.face_adjacency
    assert adjacency.shape == (4, 3)
    for f in range(4):
        assert sorted(adjacency[f].tolist()) == sorted(set(range(4)) - {f})
        # the neighbour across edge (i, i+1) really holds that edge
        for i in range(3):
            a, b = mesh.faces[f][i], mesh.faces[f][(i + 1) % 3]
            assert {a, b} <= set(mesh.faces[adjacency[f, i]].tolist())


def test_face_neighbors_of_polygons_mark_the_boundary():
    he = l_shape().halfedges
    assert he.face_neighbors(0).tolist() == [-1, 1, 2, -1]
    assert he.face_neighbors(1).tolist() == [-1, -1, -1, 0]
    assert he.face_halfedges(0).tolist() == he.corner_halfedge[:4].tolist()
    with pytest.raises(NotTriangleMeshError, match="triangulate"):
        he.face_adjacency
    with pytest.raises(IndexError):
        he.face_neighbors(3)


def test_components_label_faces_and_vertices_and_skip_isolated_vertices():
    t = shapes.tetrahedron()
    vertices = np.vstack([t.vertices, t.vertices + 5, [[9, 9, 9]]])
    mesh = Mesh(vertices, np.vstack([t.faces, t.faces + 4]))
    comps = mesh.halfedges.components()
    assert isinstance(comps, Components)
    assert comps.count == 2
    assert comps.face_labels.tolist() == [0] * 4 + [1] * 4
    assert comps.vertex_labels.tolist() == [0] * 4 + [1] * 4 + [-1]
    assert mesh.halfedges.genus.tolist() == [0, 0]
    assert mesh.halfedges.euler_characteristic == 4  # the isolated vertex does not count


def test_mesh_without_faces_builds_an_empty_connectivity():
    he = Mesh(np.zeros((3, 3))).halfedges
    assert (he.n_edges, he.n_faces, he.n_halfedges) == (0, 0, 0)
    assert he.vertex_he.tolist() == [-1, -1, -1] and he.valence.tolist() == [0, 0, 0]
    assert he.boundary_loops() == [] and he.components().count == 0
    assert he.euler_characteristic == 0 and he.is_closed
    assert he.vertex_ring(1).tolist() == [] and he.vertex_faces(1).tolist() == []


def test_two_faces_on_the_same_triangle_with_opposite_orientation_are_a_closed_sphere():
    he = Mesh(np.eye(3), [[0, 1, 2], [2, 1, 0]]).halfedges
    assert he.is_closed and he.euler_characteristic == 2 and he.genus.tolist() == [0]


def test_repr_names_the_counts():
    text = repr(shapes.grid(2, 2).halfedges)
    assert "9 vertices" in text and "16 edges" in text and "8 faces" in text and "1 boundary loops" in text


def test_corner_halfedge_maps_corner_attributes_to_halfedges():
    mesh = shapes.cube()
    he = mesh.halfedges
    per_halfedge = np.full(he.n_halfedges, -1)
    per_halfedge[he.corner_halfedge] = np.arange(mesh.n_corners)
    assert np.array_equal(per_halfedge[he.face_he], mesh.face_offsets[:-1])


# ---------------------------------------------------------------------- failure modes
def test_two_tetrahedra_glued_on_a_face_kept_twice_raise_non_manifold_edges():
    with pytest.raises(NonManifoldEdgeError) as caught:
        double_pyramid(keep_shared_face_twice=True).halfedges
    assert caught.value.elements.tolist() == [[0, 1], [0, 2], [1, 2]]
    assert caught.value.count == 3
    assert "3 ([0, 1], [0, 2], [1, 2]) non-manifold edges" in str(caught.value)
    assert "meshforge repair" in str(caught.value)


def test_bowtie_raises_non_manifold_vertex_naming_the_shared_vertex():
    with pytest.raises(NonManifoldVertexError) as caught:
        bowtie().halfedges
    assert caught.value.elements.tolist() == [0]
    assert "1 (0) non-manifold vertices" in str(caught.value)


def test_closed_fans_meeting_at_a_vertex_raise_non_manifold_vertex():
    with pytest.raises(NonManifoldVertexError) as caught:
        two_tetrahedra_at_a_vertex().halfedges
    assert caught.value.elements.tolist() == [0]


def test_closed_and_open_fan_at_one_vertex_raise_non_manifold_vertex():
    t = shapes.tetrahedron()
    mesh = Mesh(np.vstack([t.vertices, [[3, 0, 0], [3, 1, 0]]]), np.vstack([t.faces, [[1, 4, 5]]]))
    with pytest.raises(NonManifoldVertexError) as caught:
        mesh.halfedges
    assert caught.value.elements.tolist() == [1]


def test_one_flipped_face_raises_inconsistent_orientation_naming_its_edges():
    mesh = flipped(shapes.icosahedron(), 7)
    with pytest.raises(InconsistentOrientationError) as caught:
        mesh.halfedges
    expected = sorted(sorted((int(a), int(b))) for a, b in zip(mesh.faces[7], np.roll(mesh.faces[7], -1)))
    assert caught.value.elements.tolist() == [list(e) for e in expected]
    assert "meshforge orient" in str(caught.value)


def test_flipped_face_at_the_boundary_names_only_its_shared_edges():
    mesh = flipped(shapes.grid(3, 3), 0)  # triangle (0, 4, 5): 0-4 is on the boundary, 0-5 and 4-5 are shared
    with pytest.raises(InconsistentOrientationError) as caught:
        mesh.halfedges
    assert caught.value.elements.tolist() == [[0, 5], [4, 5]]
    assert analyze(mesh).inconsistent_edge_list.tolist() == [[0, 5], [4, 5]]


def test_degenerate_face_raises_naming_the_face_and_the_repair_command():
    mesh = Mesh(np.eye(3).tolist() + [[1, 1, 1]], [[0, 1, 2], [0, 2, 2], [1, 3, 2]], allow_degenerate_faces=True)
    with pytest.raises(DegenerateFaceError) as caught:
        mesh.halfedges
    assert isinstance(caught.value, NonManifoldError)
    assert caught.value.elements.tolist() == [1]
    assert "degenerate faces" in str(caught.value) and "meshforge repair" in str(caught.value)


def test_the_most_fundamental_problem_is_reported_first():
    pyramid = double_pyramid(keep_shared_face_twice=True)
    with_degenerate = Mesh(pyramid.vertices, np.vstack([pyramid.faces, [[0, 3, 3]]]), allow_degenerate_faces=True)
    with pytest.raises(DegenerateFaceError):
        with_degenerate.halfedges
    with pytest.raises(NonManifoldEdgeError):
        flipped(pyramid, 0).halfedges
    pinched_and_flipped = Mesh(bowtie().vertices, [[0, 1, 2], [0, 3, 4], [1, 2, 0]])  # face 0 twice, same way
    with pytest.raises(InconsistentOrientationError):
        pinched_and_flipped.halfedges


@pytest.mark.parametrize("faces, offsets, n, match", [
    ([0, 1, 2], [0, 3], 2, "missing vertices"),
    ([0, 1, 2, 0, 1], [0, 3, 5], 3, "fewer than 3"),
    ([0, 1, 2], [0, 2], 3, "start at 0 and end"),
    ([0, -1, 2], [0, 3], 3, "missing vertices"),
])
def test_from_faces_rejects_arrays_that_are_not_faces(faces, offsets, n, match):
    with pytest.raises(InvalidMeshError, match=match):
        HalfEdges.from_faces(faces, offsets, n)


def test_a_vertex_of_valence_twenty_thousand_builds_quickly():
    mesh = fan(20000, closed=True)
    HalfEdges.from_mesh(shapes.tetrahedron())  # compiled
    start = time.perf_counter()
    he = mesh.halfedges
    assert time.perf_counter() - start < 2.0
    assert he.valence[0] == 20000 and len(he.vertex_ring(0)) == 20000


def test_huge_bowtie_fan_raises_instead_of_hanging():
    n = 2000
    big = fan(n, closed=False)
    vertices = np.vstack([big.vertices, big.vertices[1:] * -1])
    faces = np.vstack([big.faces, np.where(big.faces == 0, 0, big.faces + n)])
    with pytest.raises(NonManifoldVertexError) as caught:
        Mesh(vertices, faces).halfedges
    assert caught.value.elements.tolist() == [0]


# ---------------------------------------------------------------------- the triangle path equals the CSR path
def _connect_both_ways(mesh: Mesh) -> list:
    """The build of a triangle mesh through the triangle path (``face_offsets=None``) and the CSR
    path: the arrays, or the error type and its elements."""
    results = []
    for spans in (None, mesh.face_offsets):
        try:
            results.append(_connect(mesh.face_indices, spans, mesh.n_vertices))
        except NonManifoldError as error:
            results.append((type(error), error.elements.dtype, error.elements.tolist()))
    return results


def _assert_same_build(mesh: Mesh):
    triangles, general = _connect_both_ways(mesh)
    if isinstance(triangles, tuple):
        assert triangles == general
        return triangles[0]
    assert triangles.keys() == general.keys()
    for name, array in triangles.items():
        assert array.dtype == general[name].dtype and np.array_equal(array, general[name]), name
    return None


@st.composite
def damaged_triangle_meshes(draw):
    """Random triangle meshes (holes, parts, isolated vertices), some with one of the four problems added."""
    mesh = draw(random_meshes(kinds=("grid", "icosphere")))
    faces = mesh.face_indices.reshape(-1, 3).tolist()
    if faces:
        f = draw(st.integers(0, len(faces) - 1))
        damage = draw(st.sampled_from(["none", "flip", "twice", "repeat", "drop"]))
        if damage == "flip":
            faces[f] = faces[f][::-1]
        elif damage == "twice":
            faces.append(faces[f][::-1])
        elif damage == "repeat":
            faces.append([faces[f][0], faces[f][1], faces[f][0]])
        elif damage == "drop":  # removing a face's neighbours often leaves a bow-tie
            keep = [g for g in faces if faces[f][0] not in g or g == faces[f]]
            faces = keep + [g for g in faces if faces[f][0] in g and g != faces[f]][::2]
    return Mesh(mesh.vertices, faces if faces else None, allow_degenerate_faces=True)


@PROPERTY
@given(damaged_triangle_meshes())
def test_triangle_path_builds_the_same_arrays_or_raises_the_same_error_as_the_csr_path(mesh):
    _assert_same_build(mesh)


@pytest.mark.parametrize("make, error", [
    (one_triangle, None),
    (lambda: fan(6, closed=False), None),
    (lambda: fan(40, closed=True), None),  # a bucket too big for the insertion sort
    (open_cone, None),
    (shapes.cylinder, None),
    (shapes.icosphere, None),
    (lambda: Mesh(np.vstack([shapes.grid(3, 3).vertices, [[9, 9, 9]]]), shapes.grid(3, 3).faces[1:]), None),
    (lambda: Mesh(np.eye(3).tolist() + [[1, 1, 1]], [[0, 1, 2], [0, 2, 2], [1, 3, 2]],
                  allow_degenerate_faces=True), DegenerateFaceError),
    (lambda: double_pyramid(keep_shared_face_twice=True), NonManifoldEdgeError),
    (lambda: flipped(shapes.icosahedron(), 7), InconsistentOrientationError),
    (lambda: flipped(shapes.grid(3, 3), 0), InconsistentOrientationError),
    (bowtie, NonManifoldVertexError),
    (two_tetrahedra_at_a_vertex, NonManifoldVertexError),
])
def test_triangle_path_matches_the_csr_path_on_fixtures(make, error):
    mesh = make()
    assert _all_triangles(mesh.face_offsets)
    assert _assert_same_build(mesh) is error


def test_only_all_triangle_meshes_take_the_triangle_path():
    assert _all_triangles(np.array([0, 3, 6], np.int32)) and _all_triangles(np.array([0], np.int32))
    assert not _all_triangles(np.array([0, 3, 7], np.int32))
    assert not _all_triangles(l_shape().face_offsets)


@pytest.mark.parametrize("degree", [3, 4, 16, 17, 40])
def test_degenerate_face_flags_of_any_degree(degree):
    rng = np.random.default_rng(degree)
    faces = [rng.choice(60, degree, replace=bool(i % 2)) for i in range(40)]
    indices = np.concatenate(faces).astype(np.int32)
    offsets = np.arange(0, degree * 41, degree, dtype=np.int32)
    expected = [len(set(f.tolist())) < degree for f in faces]
    assert degenerate_face_flags(indices, offsets, 60).tolist() == expected
    if degree == 3:
        assert degenerate_face_flags(indices, None, 60).tolist() == expected


def test_degenerate_face_flags_of_mixed_degrees_match_brute_force():
    rng = np.random.default_rng(5)
    faces = [rng.choice(30, rng.integers(3, 12), replace=bool(i % 3)) for i in range(200)]
    indices = np.concatenate(faces).astype(np.int32)
    offsets = np.cumsum([0] + [len(f) for f in faces]).astype(np.int32)
    expected = [len(set(f.tolist())) < len(f) for f in faces]
    assert degenerate_face_flags(indices, offsets, 30).tolist() == expected
