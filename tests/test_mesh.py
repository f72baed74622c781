"""The Mesh type: construction checks, CSR/dense faces, attributes, derived data, triangulation."""

import numpy as np
import pytest

from meshforge import InvalidMeshError, Mesh, NotTriangleMeshError, shapes

SQUARE_AND_ROOF = (
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 2, 0]],
    [[0, 1, 2, 3], [3, 2, 4]],
)


def test_mixed_polygons_are_stored_as_csr():
    m = Mesh(*SQUARE_AND_ROOF)
    assert m.n_faces == 2 and m.n_corners == 7
    assert m.face_offsets.tolist() == [0, 4, 7]
    assert m.face(1).tolist() == [3, 2, 4]
    assert m.uniform_degree is None
    with pytest.raises(InvalidMeshError, match="mixed degrees"):
        m.faces
    with pytest.raises(NotTriangleMeshError, match="triangulate"):
        m.triangles


def test_dense_faces_are_a_view_of_the_csr_corners():
    m = shapes.icosphere(1)
    assert m.faces.shape == (80, 3)
    assert np.shares_memory(m.faces, m.face_indices)
    assert m.faces.dtype == np.int32 and m.vertices.dtype == np.float64


def test_csr_constructor_matches_nested_lists():
    a = Mesh(*SQUARE_AND_ROOF)
    b = Mesh(SQUARE_AND_ROOF[0], [0, 1, 2, 3, 3, 2, 4], face_offsets=[0, 4, 7])
    assert np.array_equal(a.face_indices, b.face_indices)
    assert np.array_equal(a.face_offsets, b.face_offsets)


def test_arrays_are_read_only_and_inputs_are_copied():
    vertices = np.zeros((3, 3))
    m = Mesh(vertices, [[0, 1, 2]], allow_degenerate_faces=True)
    vertices[0, 0] = 5
    assert m.vertices[0, 0] == 0
    for array in (m.vertices, m.face_indices, m.face_offsets, m.face_normals, m.edges):
        with pytest.raises(ValueError):
            array[0] = 1


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "NaN or infinite"),
        ([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], "vertex 0"),
        (np.zeros((3, 2)), None, r"shape \(V, 3\)"),
        (np.eye(3), [[0, 1, 3]], "refers to vertex 3, but the mesh has 3 vertices"),
        (np.eye(3), [[0, -1, 2]], "vertex -1"),
        (np.eye(3), [[0, 1]], "fewer than 3"),
        (np.eye(3), [[0, 1, 1]], "repeat a vertex"),
        (np.eye(3), [[0, 1.5, 2]], "must be integers"),
        (np.eye(3), np.zeros((2, 3, 1), int), "must be an"),
    ],
)
def test_bad_input_raises_a_clear_error(vertices, faces, message):
    with pytest.raises(InvalidMeshError, match=message):
        Mesh(vertices, faces)


def test_degenerate_faces_are_accepted_when_allowed_and_reported():
    m = Mesh(np.eye(3), [[0, 1, 2], [0, 1, 1]], allow_degenerate_faces=True)
    assert m.degenerate_faces().tolist() == [1]
    ragged = Mesh(np.eye(4)[:, :3], [[0, 1, 2, 3], [0, 1, 1]], allow_degenerate_faces=True)
    assert ragged.degenerate_faces().tolist() == [1]


def test_attribute_lengths_are_checked():
    with pytest.raises(InvalidMeshError, match="vertex attribute 'color' has 2 rows"):
        Mesh(np.eye(3), [[0, 1, 2]], vertex_attributes={"color": np.zeros((2, 3))})
    with pytest.raises(InvalidMeshError, match="corner attribute 'uv'"):
        Mesh(np.eye(3), [[0, 1, 2]], corner_attributes={"uv": np.zeros((4, 2))})


def test_vector_area_of_a_planar_polygon_is_exact():
    m = Mesh(*SQUARE_AND_ROOF)
    assert np.allclose(m.face_vector_areas, [[0, 0, 1.0], [0, 0, 0.5]])
    assert m.area == pytest.approx(1.5)
    assert np.allclose(m.face_normals, [[0, 0, 1], [0, 0, 1]])


def test_zero_area_face_has_zero_normal_not_nan():
    m = Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
    assert np.array_equal(m.face_normals, np.zeros((1, 3)))


def test_volume_and_area_of_analytic_shapes():
    assert shapes.cube().volume == pytest.approx(8.0)
    assert shapes.cube().area == pytest.approx(24.0)
    sphere = shapes.icosphere(5)
    assert sphere.volume == pytest.approx(4 / 3 * np.pi, rel=2e-3)
    assert sphere.area == pytest.approx(4 * np.pi, rel=2e-3)
    # volume is translation invariant for closed meshes
    moved = sphere.copy_with(vertices=sphere.vertices + 1000.0)
    assert moved.volume == pytest.approx(sphere.volume, rel=1e-9)


def test_edges_count_matches_euler_characteristic():
    for mesh, chi in ((shapes.icosphere(2), 2), (shapes.torus(), 0), (shapes.grid(4, 5), 1), (shapes.cube(), 2)):
        assert mesh.n_vertices - len(mesh.edges) + mesh.n_faces == chi
        assert np.all(mesh.edges[:, 0] < mesh.edges[:, 1])
        e = mesh.corner_edges
        assert np.bincount(e, minlength=len(mesh.edges)).max() <= 2


@pytest.mark.parametrize("seed", range(4))
def test_edges_are_the_sorted_unique_corner_sides_by_either_sort(seed):
    from meshforge.mesh import _number_edges

    rng = np.random.default_rng(seed)
    n_vertices = int(rng.integers(3, 40))
    faces = [rng.integers(0, n_vertices, rng.integers(3, 7)).tolist() for _ in range(60)]
    mesh = Mesh(rng.random((n_vertices, 3)), faces, allow_degenerate_faces=True)
    idx = mesh.face_indices.astype(np.int64)
    nxt = idx[mesh.corner_next]
    pairs = np.stack([np.minimum(idx, nxt), np.maximum(idx, nxt)], axis=1)
    unique, inverse = np.unique(pairs, axis=0, return_inverse=True)
    assert np.array_equal(mesh.edges, unique) and np.array_equal(mesh.corner_edges, inverse.ravel())
    offsets, corners = mesh.edge_corners
    assert np.array_equal(corners, np.argsort(inverse.ravel(), kind="stable"))
    assert np.array_equal(np.diff(offsets), np.bincount(inverse.ravel(), minlength=len(unique)))
    for packed, two_sorts in zip(_number_edges(mesh.face_indices, mesh.corner_next, n_vertices),
                                 _number_edges(mesh.face_indices, mesh.corner_next, n_vertices, pack=False)):
        assert np.array_equal(packed, two_sorts)


def test_copy_with_keeps_attributes_that_still_fit():
    m = Mesh(np.eye(3), [[0, 1, 2]], vertex_attributes={"color": np.ones((3, 3))},
             face_attributes={"label": [7]}, corner_attributes={"uv": np.zeros((3, 2))})
    moved = m.copy_with(vertices=m.vertices * 2)
    assert set(moved.vertex_attributes) == {"color"} and set(moved.face_attributes) == {"label"}
    refaced = m.copy_with(faces=[[0, 2, 1]])
    assert set(refaced.vertex_attributes) == {"color"}
    assert not refaced.face_attributes and not refaced.corner_attributes
    assert m.faces.tolist() == [[0, 1, 2]]  # the original is untouched


def test_triangulate_preserves_area_orientation_and_attributes():
    m = Mesh(*SQUARE_AND_ROOF, face_attributes={"label": [3, 4]},
             corner_attributes={"uv": np.arange(14, dtype=float).reshape(7, 2)})
    t = m.triangulate()
    assert t.is_triangle_mesh and t.n_faces == 3
    assert t.area == pytest.approx(m.area)
    assert np.allclose(t.face_normals, [0, 0, 1])
    assert t.face_attributes["label"].tolist() == [3, 3, 4]
    assert t.face_attributes["source_face"].tolist() == [0, 0, 1]
    # each triangle corner carries the uv of the polygon corner it came from
    uv = m.corner_attributes["uv"]
    for tri, corners in zip(t.faces, t.corner_attributes["uv"].reshape(-1, 3, 2)):
        for vertex, value in zip(tri, corners):
            polygon_corner = np.flatnonzero(m.face_indices == vertex)
            assert any(np.array_equal(uv[c], value) for c in polygon_corner)


def test_triangulate_cuts_quads_along_the_shorter_diagonal():
    # a kite whose 1-3 diagonal is much shorter than 0-2
    m = Mesh([[0, 0, 0], [1, -0.2, 0], [2, 0, 0], [1, 0.2, 0]], [[0, 1, 2, 3]])
    t = m.triangulate()
    assert {tuple(sorted(f)) for f in t.faces} == {(1, 2, 3), (0, 1, 3)}
    assert t.area == pytest.approx(m.area)


def test_closed_quad_mesh_triangulates_to_closed_triangle_mesh():
    t = shapes.torus(quads=True).triangulate()
    assert t.n_vertices - len(t.edges) + t.n_faces == 0
    assert t.volume == pytest.approx(shapes.torus(quads=True).volume)


def test_repr_names_counts_and_attributes():
    m = Mesh(np.eye(3), [[0, 1, 2]], vertex_attributes={"color": np.ones((3, 3))})
    assert repr(m) == "<Mesh 3 vertices, 1 triangles, attributes=[v:color]>"
