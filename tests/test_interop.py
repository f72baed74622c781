"""Conversions to and from trimesh, Open3D, PyVista and meshio: exact round trips, what each peer sees.

Every round trip mesh -> peer -> mesh must give the same arrays bit for bit (positions, faces,
attributes with their dtypes).  The peers are optional: a test of a missing peer skips.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import interop
from meshforge.errors import ParameterError
from meshforge.interop import layout

BUNDLED = mf.data.names()


def assert_identical(a: mf.Mesh, b: mf.Mesh) -> None:
    """Positions bit for bit, the same faces, every attribute with its dtype and bytes."""
    assert a.vertices.tobytes() == b.vertices.tobytes()
    assert np.array_equal(a.face_offsets, b.face_offsets)
    assert np.array_equal(a.face_indices, b.face_indices)
    for kind in ("vertex_attributes", "face_attributes", "corner_attributes"):
        ta, tb = getattr(a, kind), getattr(b, kind)
        assert set(ta) == set(tb), (kind, sorted(ta), sorted(tb))
        for name in ta:
            assert ta[name].dtype == tb[name].dtype, (kind, name, ta[name].dtype, tb[name].dtype)
            assert ta[name].shape == tb[name].shape, (kind, name)
            assert ta[name].tobytes() == tb[name].tobytes(), (kind, name)


def decorated(name: str) -> mf.Mesh:
    """A bundled mesh with attributes of every kind and several dtypes added."""
    mesh = mf.data.load(name)
    rng = np.random.default_rng(len(name))
    v, f = mesh.n_vertices, mesh.n_faces
    normals = rng.normal(size=(v, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    vertex = {"normal": normals, "color": rng.integers(0, 256, (v, 4)).astype(np.uint8),
              "weight": rng.random(v).astype(np.float32), "selected": rng.random(v) < 0.5}
    if not mesh.corner_attributes:
        vertex["uv"] = rng.random((v, 2))
    corner = dict(mesh.corner_attributes)
    corner["crease"] = rng.integers(0, 3, mesh.n_corners).astype(np.int16)
    face = {**mesh.face_attributes, "label": rng.integers(0, 5, f).astype(np.int64),
            "quality": rng.random(f)}
    if "normal" in corner:
        corner.pop("normal")
        corner["corner_normal"] = mesh.corner_attributes["normal"]
    return mesh.copy_with(vertex_attributes=vertex, face_attributes=face, corner_attributes=corner)


# ----------------------------------------------------------------------------------- layout maps


@st.composite
def polygon_meshes(draw):
    n_vertices = draw(st.integers(3, 12))
    degrees = draw(st.lists(st.integers(3, 7), min_size=1, max_size=8))
    faces = [draw(st.permutations(range(n_vertices)))[:k] if k <= n_vertices else list(range(n_vertices))
             for k in degrees]
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n_corners = sum(len(f) for f in faces)
    levels = draw(st.integers(1, 3))  # few distinct values: corners at a vertex often agree
    corner = {"uv": rng.integers(0, levels, (n_corners, 2)).astype(np.float64),
              "tag": rng.integers(0, levels, n_corners).astype(np.uint8)}
    return mf.Mesh(rng.random((n_vertices, 3)), faces, corner_attributes=corner,
                   face_attributes={"id": np.arange(len(faces))},
                   vertex_attributes={"w": rng.random(n_vertices)}, allow_degenerate_faces=True)


@settings(max_examples=60, deadline=None)
@given(polygon_meshes())
def test_triangulation_map_restores_every_polygon_exactly(mesh):
    triangles, face_map = layout.triangulate_with_map(mesh)
    assert triangles.is_triangle_mesh
    assert len(face_map.source_face) == int((mesh.face_degrees - 2).sum())
    # each triangle corner holds the vertex of the polygon corner it names
    assert np.array_equal(mesh.face_indices[face_map.source_corner], triangles.faces)
    assert np.array_equal(mesh.corner_faces[face_map.source_corner[:, 0]], face_map.source_face)
    restored = layout.restore_polygons(triangles, face_map.source_face, face_map.source_corner)
    assert_identical(restored, mesh)


@settings(max_examples=60, deadline=None)
@given(polygon_meshes())
def test_split_corners_gives_one_vertex_per_distinct_corner_values_and_welds_back(mesh):
    split, source = layout.split_corners(mesh)
    # brute force: the distinct (vertex, corner values) pairs, plus the vertices no corner uses
    pairs = {(int(v), mesh.corner_attributes["uv"][c].tobytes(), mesh.corner_attributes["tag"][c].tobytes())
             for c, v in enumerate(mesh.face_indices)}
    unused = mesh.n_vertices - len(set(mesh.face_indices.tolist()))
    assert split.n_vertices == len(pairs) + unused
    assert not split.corner_attributes
    # every corner sees its own values through its (possibly new) vertex, at its own position
    for name in ("uv", "tag"):
        assert np.array_equal(split.vertex_attributes[name][split.face_indices], mesh.corner_attributes[name])
    assert np.array_equal(split.vertices, mesh.vertices[source])
    assert np.array_equal(source[split.face_indices], mesh.face_indices)
    assert_identical(layout.weld_corners(split, source, ["uv", "tag"]), mesh)


def test_maps_that_no_longer_fit_are_refused():
    mesh = mf.data.load("spot_control")
    triangles, face_map = layout.triangulate_with_map(mesh)
    edited = triangles.copy_with(faces=triangles.faces[::-1])
    assert layout.restore_polygons(edited, face_map.source_face, face_map.source_corner) is None
    split, source = layout.split_corners(mesh)
    vertices = split.vertices.copy()
    vertices[-1] += 1e-9  # a copied seam vertex no longer sits on its original
    moved = split.copy_with(vertices=vertices)
    assert layout.weld_corners(moved, source, ["uv"]) is None


def test_a_mesh_with_a_vertex_and_a_corner_attribute_of_one_name_is_refused():
    mesh = mf.data.load("spot")
    both = mesh.copy_with(vertex_attributes={"uv": np.zeros((mesh.n_vertices, 2))})
    with pytest.raises(ParameterError, match="'uv'"):
        layout.split_corners(both)


# ----------------------------------------------------------------------------------- missing peers


@pytest.mark.parametrize("function, module", [("to_trimesh", "trimesh"), ("to_open3d", "open3d"),
                                              ("to_pyvista", "pyvista"), ("to_meshio", "meshio")])
def test_a_missing_peer_is_an_import_error_naming_the_extra(monkeypatch, function, module):
    monkeypatch.setitem(sys.modules, module, None)  # import of a None entry raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'meshforge\[interop\]'") as error:
        getattr(interop, function)(mf.shapes.tetrahedron())
    assert module in str(error.value)


@pytest.mark.parametrize("function", ["to_trimesh", "to_open3d", "to_pyvista", "to_meshio"])
def test_converters_refuse_what_is_not_a_mesh(function):
    with pytest.raises(ParameterError, match="meshforge.Mesh"):
        getattr(interop, function)(np.zeros((3, 3)))


# ----------------------------------------------------------------------------------- trimesh


@pytest.mark.parametrize("name", BUNDLED)
def test_trimesh_round_trip_is_exact(name):
    pytest.importorskip("trimesh")
    mesh = decorated(name)
    assert_identical(interop.from_trimesh(interop.to_trimesh(mesh)), mesh)
    plain = mf.data.load(name)
    assert_identical(interop.from_trimesh(interop.to_trimesh(plain)), plain)


def test_trimesh_sees_the_triangles_with_their_face_map_and_attributes():
    trimesh = pytest.importorskip("trimesh")
    mesh = mf.data.load("spot_control")  # triangles, quads and pentagons, corner uv
    tm = interop.to_trimesh(mesh)
    assert isinstance(tm, trimesh.Trimesh)
    assert len(tm.faces) == int((mesh.face_degrees - 2).sum())
    source = tm.face_attributes["source_face"]
    original = tm.vertex_attributes["source_vertex"][tm.faces]  # seam copies name their vertex
    assert np.array_equal(tm.vertices[tm.faces], mesh.vertices[original])
    for t in range(len(tm.faces)):  # every triangle lies on the polygon the map names
        assert set(original[t].tolist()) <= set(mesh.face(source[t]).tolist())
    # the copies of seam vertices carry the corner uv: every triangle corner sees its polygon corner's uv
    corner = tm.face_attributes["source_corner"]
    assert np.array_equal(tm.visual.uv[tm.faces], mesh.corner_attributes["uv"][corner])
    assert tm.area == pytest.approx(mesh.triangulate().area, rel=1e-12)  # trimesh measures the same triangles


def test_trimesh_shares_read_only_vertices_of_a_triangle_mesh():
    pytest.importorskip("trimesh")
    mesh = mf.shapes.icosphere(2)
    tm = interop.to_trimesh(mesh)
    assert np.shares_memory(tm.vertices, mesh.vertices)
    with pytest.raises(ValueError, match="read-only"):
        tm.vertices += 1.0
    writable = interop.to_trimesh(mesh, copy=True)
    writable.vertices += 1.0
    assert not np.shares_memory(writable.vertices, mesh.vertices)
    assert mesh.vertices[0, 0] == mf.shapes.icosphere(2).vertices[0, 0]


def test_trimesh_objects_from_elsewhere_convert():
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.icosphere(subdivisions=2)
    mesh = interop.from_trimesh(box)
    assert np.array_equal(mesh.faces, box.faces) and np.array_equal(mesh.vertices, box.vertices)
    assert mesh.volume == pytest.approx(box.volume, rel=1e-12)
    assert "normal" not in mesh.vertex_attributes  # trimesh would compute them; it does not hold them
    box.vertex_normals  # now cached by trimesh: held
    assert np.array_equal(interop.from_trimesh(box).vertex_attributes["normal"], box.vertex_normals)


def test_an_edited_trimesh_keeps_its_triangles_and_the_map_as_attributes():
    pytest.importorskip("trimesh")
    mesh = mf.data.load("hole_capsule")
    tm = interop.to_trimesh(mesh)
    tm.update_faces(np.arange(len(tm.faces)) != 0)  # remove one triangle: a quad is no longer whole
    back = interop.from_trimesh(tm)
    assert back.is_triangle_mesh and back.n_faces == len(tm.faces)
    assert "source_face" in back.face_attributes


def test_a_polygon_mesh_with_an_attribute_named_like_a_map_is_refused():
    pytest.importorskip("trimesh")
    mesh = mf.data.load("hole_capsule")
    clash = mesh.copy_with(face_attributes={"source_corner": np.zeros(mesh.n_faces)})
    with pytest.raises(ParameterError, match="source_corner"):
        interop.to_trimesh(clash)


# ----------------------------------------------------------------------------------- Open3D


@pytest.mark.parametrize("name", BUNDLED)
def test_open3d_tensor_round_trip_is_exact(name):
    pytest.importorskip("open3d")
    mesh = decorated(name)
    assert_identical(interop.from_open3d(interop.to_open3d(mesh, tensor=True)), mesh)


@pytest.mark.parametrize("name", BUNDLED)
def test_open3d_legacy_round_trip_is_exact_for_what_it_holds(name):
    pytest.importorskip("open3d")
    plain = mf.data.load(name)
    rng = np.random.default_rng(1)
    mesh = plain.copy_with(
        vertex_attributes={"normal": rng.normal(size=(plain.n_vertices, 3)), "color": rng.random((plain.n_vertices, 3))},
        face_attributes={"normal": rng.normal(size=(plain.n_faces, 3)),
                         "material_id": rng.integers(0, 3, plain.n_faces).astype(np.int32)},
        corner_attributes={"uv": rng.random((plain.n_corners, 2))})
    legacy = interop.to_open3d(mesh)
    back = interop.from_open3d(legacy, face_map=interop.triangulation_map(mesh))
    assert_identical(back, mesh)


def test_open3d_legacy_warns_about_what_it_cannot_hold_and_sees_the_rest():
    o3d = pytest.importorskip("open3d")
    mesh = decorated("multibody")
    with pytest.warns(UserWarning, match="'label'.*tensor=True"):
        legacy = interop.to_open3d(mesh)
    assert isinstance(legacy, o3d.geometry.TriangleMesh)
    assert legacy.get_surface_area() == pytest.approx(mesh.area, rel=1e-12)
    assert np.array_equal(np.asarray(legacy.vertex_colors), mesh.vertex_attributes["color"][:, :3] / 255.0)


def test_open3d_tensor_shares_memory_only_when_asked():
    pytest.importorskip("open3d")
    mesh = mf.shapes.icosphere(2)
    shared = interop.to_open3d(mesh, tensor=True, copy=False)
    assert np.shares_memory(shared.vertex.positions.numpy(), mesh.vertices)
    copied = interop.to_open3d(mesh, tensor=True)
    assert not np.shares_memory(copied.vertex.positions.numpy(), mesh.vertices)


def test_open3d_meshes_from_elsewhere_convert():
    o3d = pytest.importorskip("open3d")
    box = o3d.geometry.TriangleMesh.create_box(1.0, 2.0, 3.0)
    mesh = interop.from_open3d(box)
    assert mesh.volume == pytest.approx(6.0, rel=1e-12)
    tensor = o3d.t.geometry.TriangleMesh.from_legacy(box)
    assert interop.from_open3d(tensor).volume == pytest.approx(6.0, rel=1e-12)
    with pytest.raises(ParameterError, match="does not fit"):
        interop.from_open3d(box, face_map=interop.triangulation_map(mf.data.load("hole_capsule")))


# ----------------------------------------------------------------------------------- PyVista


@pytest.mark.parametrize("name", BUNDLED)
def test_pyvista_round_trip_is_exact(name):
    pytest.importorskip("pyvista")
    mesh = decorated(name)
    assert_identical(interop.from_pyvista(interop.to_pyvista(mesh)), mesh)
    assert_identical(interop.from_pyvista(interop.to_pyvista(mesh, copy=False)), mesh)


def test_pyvista_holds_the_polygons_themselves():
    pytest.importorskip("pyvista")
    mesh = mf.data.load("chamfer_cube")  # triangles and quads
    polydata = interop.to_pyvista(mesh)
    assert polydata.n_cells == mesh.n_faces
    assert [list(f) for f in polydata.irregular_faces] == [f.tolist() for f in mesh.polygons()]
    assert polydata.volume == pytest.approx(mesh.volume, rel=1e-9)


def test_pyvista_shares_memory_only_when_asked():
    pytest.importorskip("pyvista")
    mesh = mf.data.load("hole_capsule")
    assert np.shares_memory(np.asarray(interop.to_pyvista(mesh, copy=False).points), mesh.vertices)
    assert not np.shares_memory(np.asarray(interop.to_pyvista(mesh).points), mesh.vertices)


def test_pyvista_strips_and_foreign_cells():
    pv = pytest.importorskip("pyvista")
    points = np.random.default_rng(0).random((7, 3))
    strip = pv.PolyData(points, strips=np.array([7, 0, 1, 2, 3, 4, 5, 6]), verts=np.array([1, 6]))
    strip.cell_data["id"] = np.array([10, 20])  # the vertex cell, then the strip
    mesh = interop.from_pyvista(strip)
    reference = strip.triangulate()  # VTK's own decomposition of the strip
    assert np.array_equal(mesh.faces, reference.regular_faces)
    assert np.array_equal(mesh.face_attributes["id"], [20] * 5)
    with pytest.raises(ParameterError, match="extract_surface"):
        interop.from_pyvista(pv.ImageData(dimensions=(2, 2, 2)))


# ----------------------------------------------------------------------------------- meshio


@pytest.mark.parametrize("name", BUNDLED)
def test_meshio_round_trip_is_exact(name):
    pytest.importorskip("meshio")
    mesh = decorated(name)
    assert_identical(interop.from_meshio(interop.to_meshio(mesh)), mesh)


def test_meshio_blocks_by_degree_and_restores_an_interleaved_face_order():
    pytest.importorskip("meshio")
    mesh = mf.Mesh(np.random.default_rng(0).random((8, 3)),
                   [[0, 1, 2], [0, 1, 2, 3], [4, 5, 6], [3, 4, 5, 6, 7], [1, 2, 3, 4]],
                   face_attributes={"id": np.arange(5)})
    converted = interop.to_meshio(mesh)
    assert [(b.type, len(b.data)) for b in converted.cells] == [("triangle", 2), ("quad", 2), ("polygon", 1)]
    assert "face_order" in converted.cell_data
    assert_identical(interop.from_meshio(converted), mesh)
    ordered = mf.data.load("hole_capsule")
    assert "face_order" not in interop.to_meshio(ordered).cell_data


@pytest.mark.parametrize("suffix", [".vtu", ".vtk"])
def test_files_written_and_read_through_meshio_keep_positions_faces_and_attributes(tmp_path, suffix):
    pytest.importorskip("meshio")
    mesh = mf.data.load("spot_control")
    mesh = mesh.copy_with(face_attributes={"label": np.arange(mesh.n_faces, dtype=np.int32)}, corner_attributes={})
    path = tmp_path / f"spot{suffix}"
    interop.save_meshio(mesh, path)
    back, report = interop.load_meshio(path)
    assert report["cell_blocks"] == {"quad": 160, "polygon": 16, "triangle": 4}
    assert back.vertices.tobytes() == mesh.vertices.tobytes()
    assert np.array_equal(back.face_indices, mesh.face_indices)
    assert np.array_equal(back.face_attributes["label"], mesh.face_attributes["label"])
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # the temporary file is gone


def test_meshio_volume_cells_are_left_out_and_reported():
    meshio = pytest.importorskip("meshio")
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    tet = meshio.Mesh(points, [("tetra", np.array([[0, 1, 2, 3]])), ("triangle", np.array([[0, 2, 1]]))])
    mesh = interop.from_meshio(tet)
    assert mesh.n_faces == 1
    with pytest.raises(ParameterError, match="tetra"):
        interop.from_meshio(meshio.Mesh(points, [("tetra", np.array([[0, 1, 2, 3]]))]))


def test_peers_agree_with_each_other_on_the_same_triangles():
    """trimesh, Open3D and VTK measure the converted triangles like meshforge does."""
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("open3d")
    pytest.importorskip("pyvista")
    mesh = mf.shapes.torus()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert interop.to_trimesh(mesh).volume == pytest.approx(mesh.volume, rel=1e-12)
        assert interop.to_open3d(mesh).get_volume() == pytest.approx(mesh.volume, rel=1e-12)
    assert interop.to_pyvista(mesh).volume == pytest.approx(mesh.volume, rel=1e-9)
    assert isinstance(trimesh.Trimesh, type)
