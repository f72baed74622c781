"""meshforge.io: round trips, hand-written files of every variant, atomic saving, error messages."""

from __future__ import annotations

import json
import math
import os
import random
import struct
from pathlib import Path

import numpy as np
import pytest

import meshforge as mf
from meshforge import Mesh, MeshIOError
from meshforge.io import _numbers, load, load_with_report, save
from meshforge.io import ply as ply_module

SHARED = Path(__file__).resolve().parents[2] / "shared" / "meshes"
needs_shared = pytest.mark.skipif(not (SHARED / "manifest.json").exists(), reason="../shared/meshes is absent")


# ----------------------------------------------------------------------------------- meshes


def _random_coords(n, seed=0):
    """Full-precision doubles (the round trip must keep every bit)."""
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, 3)) * 10.0 ** rng.integers(-3, 4, size=(n, 1))


def tetrahedron(seed=0) -> Mesh:
    return Mesh(_random_coords(4, seed), [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])


def cube_quads(seed=1) -> Mesh:
    faces = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return Mesh(_random_coords(8, seed), faces)


def mixed_polygons(seed=2) -> Mesh:
    # a pentagon, a quad and triangles (not closed: fine for I/O)
    faces = [[0, 1, 2, 3, 4], [0, 4, 5, 6], [1, 0, 6], [2, 1, 6], [3, 2, 6, 5]]
    return Mesh(_random_coords(7, seed), faces)


MESHES = {"triangles": tetrahedron, "quads": cube_quads, "mixed": mixed_polygons}


def with_attributes(mesh: Mesh, *, corner_uv=False, colors="uint8", normals=True) -> Mesh:
    rng = np.random.default_rng(7)
    v, c = mesh.n_vertices, mesh.n_corners
    vertex_attributes = {}
    if normals:
        vertex_attributes["normal"] = rng.standard_normal((v, 3))
    if colors == "uint8":
        vertex_attributes["color"] = rng.integers(0, 256, (v, 3)).astype(np.uint8)
    elif colors == "float":
        vertex_attributes["color"] = rng.random((v, 3))
    corner_attributes = {}
    if corner_uv:
        corner_attributes["uv"] = rng.random((c, 2))
    else:
        vertex_attributes["uv"] = rng.random((v, 2))
    return mesh.copy_with(vertex_attributes=vertex_attributes, corner_attributes=corner_attributes)


def assert_same(a: Mesh, b: Mesh, *, attributes=True, vertex_dtype_exact=True):
    assert a.n_vertices == b.n_vertices and a.n_faces == b.n_faces
    assert np.array_equal(a.vertices.view(np.uint64), b.vertices.view(np.uint64)), "vertices not bit-identical"
    assert np.array_equal(a.face_indices, b.face_indices)
    assert np.array_equal(a.face_offsets, b.face_offsets)
    if not attributes:
        return
    for kind in ("vertex_attributes", "face_attributes", "corner_attributes"):
        mine, theirs = getattr(a, kind), getattr(b, kind)
        assert set(mine) == set(theirs), (kind, set(mine), set(theirs))
        for name in mine:
            x, y = np.asarray(mine[name]), np.asarray(theirs[name])
            assert x.shape == y.shape, (kind, name, x.shape, y.shape)
            assert np.array_equal(x, y), (kind, name)
            assert x.dtype == y.dtype, (kind, name, x.dtype, y.dtype)


def roundtrip(mesh: Mesh, path: Path, **options) -> Mesh:
    save(mesh, path, **options)
    return load(path)


# ----------------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("kind", MESHES)
@pytest.mark.parametrize("suffix", [".obj", ".off", ".ply"])
def test_roundtrip_geometry_is_bit_identical(tmp_path, kind, suffix):
    mesh = MESHES[kind]()
    assert_same(mesh, roundtrip(mesh, tmp_path / f"m{suffix}"))


@pytest.mark.parametrize("kind", MESHES)
@pytest.mark.parametrize("binary", [True, False])
def test_roundtrip_ply_encodings(tmp_path, kind, binary):
    mesh = with_attributes(MESHES[kind](), corner_uv=(kind == "mixed"))
    mesh = mesh.copy_with(
        face_attributes={
            "color": np.arange(mesh.n_faces * 4, dtype=np.uint8).reshape(-1, 4),
            "label": np.arange(mesh.n_faces, dtype=np.int32) - 2,
            "weight": np.linspace(0, 1, mesh.n_faces).astype(np.float32),
        }
    )
    assert_same(mesh, roundtrip(mesh, tmp_path / "m.ply", binary=binary))


@pytest.mark.parametrize("kind", MESHES)
def test_roundtrip_ply_big_endian(tmp_path, kind):
    mesh = with_attributes(MESHES[kind](), corner_uv=True, colors="float")
    mesh = mesh.copy_with(vertex_attributes={**mesh.vertex_attributes, "quality": np.arange(mesh.n_vertices, dtype=np.uint16)})
    path = tmp_path / "big.ply"
    ply_module.write_ply(mesh, path, byteorder="big")
    assert b"binary_big_endian" in path.read_bytes()[:60]
    mesh2, report = load_with_report(path)
    assert report["encoding"] == "binary_big_endian"
    assert_same(mesh, mesh2)


def test_roundtrip_ply_multicolumn_and_corner_attributes(tmp_path):
    mesh = mixed_polygons()
    rng = np.random.default_rng(3)
    mesh = mesh.copy_with(
        vertex_attributes={"feature": rng.random((mesh.n_vertices, 5)).astype(np.float32), "flag": np.ones(mesh.n_vertices, np.int8)},
        corner_attributes={"weight": rng.random((mesh.n_corners, 3)), "uv": rng.random((mesh.n_corners, 2))},
    )
    for binary in (True, False):
        assert_same(mesh, roundtrip(mesh, tmp_path / "a.ply", binary=binary))


@pytest.mark.parametrize("kind", MESHES)
@pytest.mark.parametrize("corner_uv", [False, True])
def test_roundtrip_obj_with_uv_normals_colors(tmp_path, kind, corner_uv):
    mesh = with_attributes(MESHES[kind](), corner_uv=corner_uv, colors="float")
    back, report = (save(mesh, tmp_path / "m.obj"), load_with_report(tmp_path / "m.obj"))[1]
    assert_same(mesh, back)
    assert report["uv"] == ("corner" if corner_uv else "vertex")
    assert report["normal"] == "vertex"


def test_roundtrip_obj_corner_normals(tmp_path):
    mesh = cube_quads()
    normals = np.repeat(mesh.face_normals, 4, axis=0)
    mesh = mesh.copy_with(corner_attributes={"normal": normals})
    assert_same(mesh, roundtrip(mesh, tmp_path / "m.obj"))
    text = (tmp_path / "m.obj").read_text()
    assert text.count("\nvn ") == 6  # deduplicated per corner


@pytest.mark.parametrize("colors", ["uint8", "float"])
def test_roundtrip_off_variants(tmp_path, colors):
    mesh = with_attributes(mixed_polygons(), colors=colors)
    face_colors = np.random.default_rng(0).integers(0, 256, (mesh.n_faces, 4)).astype(np.uint8)
    face_colors[0, 0] = 200  # not all 0/1: loads back as uint8
    mesh = mesh.copy_with(face_attributes={"color": face_colors})
    path = tmp_path / "m.off"
    save(mesh, path)
    assert path.read_text().startswith("STCNOFF\n")
    assert_same(mesh, load(path))


@pytest.mark.parametrize("kind", ["triangles", "many"])
def test_roundtrip_stl_ascii_is_exact(tmp_path, kind):
    mesh = tetrahedron() if kind == "triangles" else _grid_mesh(7, 5)
    back = roundtrip(mesh, tmp_path / "m.stl", binary=False)
    assert_same(mesh, back)
    assert (tmp_path / "m.stl").read_bytes().startswith(b"solid ")


def test_roundtrip_stl_binary(tmp_path):
    mesh = _grid_mesh(6, 4)
    mesh = mesh.copy_with(vertices=mesh.vertices.astype(np.float32).astype(np.float64))  # STL binary is float32
    path = tmp_path / "m.stl"
    back, report = (save(mesh, path), load_with_report(path))[1]
    assert report["binary"] and path.stat().st_size == 84 + 50 * mesh.n_faces
    assert_same(mesh, back)
    assert report["welded_vertices"] == 3 * mesh.n_faces - mesh.n_vertices
    assert_same(back, roundtrip(back, tmp_path / "again.stl"))


def test_stl_multiple_solids_roundtrip(tmp_path):
    a, b = tetrahedron(1), tetrahedron(2)
    both = Mesh(
        np.vstack([a.vertices, b.vertices]),
        np.vstack([a.faces, b.faces + 4]),
        face_attributes={"solid": np.repeat(np.arange(2, dtype=np.int32), 4)},
    )
    path = tmp_path / "two.stl"
    save(both, path, binary=False)
    assert path.read_text().count("endsolid") == 2
    back, report = load_with_report(path)
    assert report["solids"] == 2 and back.face_attributes["solid"].tolist() == [0] * 4 + [1] * 4
    assert_same(both, back)


def test_stl_refuses_polygons(tmp_path):
    with pytest.raises(MeshIOError, match="triangulate"):
        save(cube_quads(), tmp_path / "q.stl")
    assert not (tmp_path / "q.stl").exists()
    save(cube_quads().triangulate(), tmp_path / "q.stl")  # fine after triangulating


def _grid_mesh(nx, ny, seed=0):
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    vertices = np.stack([x.ravel() + rng.random(x.size), y.ravel() * 1.5, rng.standard_normal(x.size)], axis=1)
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    # vertices in order of first use, as STL welding numbers them
    order = np.unique(faces.ravel(), return_index=True)[1]
    first_use = faces.ravel()[np.sort(order)]
    rank = np.empty(len(first_use), np.int64)
    rank[first_use] = np.arange(len(first_use))
    return Mesh(vertices[first_use], rank[faces])


def test_empty_mesh_roundtrips(tmp_path):
    empty = Mesh(np.zeros((0, 3)))
    for suffix in (".obj", ".off", ".ply"):
        back = roundtrip(empty, tmp_path / f"e{suffix}")
        assert back.n_vertices == 0 and back.n_faces == 0


# ----------------------------------------------------------------------------------- OBJ files


def write(tmp_path, name, content) -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


def test_obj_every_index_form(tmp_path):
    text = """# comment
mtllib x.mtl
o thing
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0 1.0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
g group
usemtl m
s off
f 1 2 3
f 1/1 3/3 4/4
f 1//1 2//1 3//1
f 1/1/1 2/2/1 3/3/1 4/4/1
f -4 -3 -2 -1
f -4/-4/-1 -2/-2/-1 -1/-1/-1
l 1 2
"""
    mesh, report = load_with_report(write(tmp_path, "forms.obj", text))
    assert mesh.n_vertices == 4 and mesh.n_faces == 6
    assert [f.tolist() for f in mesh.polygons()] == [[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 1, 2, 3], [0, 1, 2, 3], [0, 2, 3]]
    assert report["ignored_lines"] == 6
    assert report["ignored_line_kinds"] == {"mtllib": 1, "o": 1, "g": 1, "usemtl": 1, "s": 1, "l": 1}
    # uv / normal missing on some corners: dropped and reported
    assert "uv" not in mesh.vertex_attributes and "uv" not in mesh.corner_attributes
    assert any("uv" in d for d in report["dropped"])


def test_obj_relative_indices_refer_to_vertices_so_far(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\nf 1 2 -1\n"
    mesh = load(write(tmp_path, "rel.obj", text))
    assert mesh.faces.tolist() == [[0, 1, 2], [3, 4, 5], [0, 1, 5]]


def test_obj_vertex_colors_and_uv_per_vertex(tmp_path):
    text = "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvt 0.5 0.25\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\n"
    mesh, report = load_with_report(write(tmp_path, "c.obj", text))
    assert mesh.vertex_attributes["color"].tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    assert mesh.vertex_attributes["uv"].tolist() == [[0.5, 0.25], [1, 1], [0, 1]]
    assert report["uv"] == "vertex"


def test_obj_crlf_tabs_continuation_and_exponents(tmp_path):
    text = "v\t1e-3 -2.5E+2 .5\r\nv 1. 0 0\r\nv 0 1 \\\r\n 0\r\nf 1 2 \\\n 3\r\n"
    mesh = load(write(tmp_path, "w.obj", text))
    assert mesh.vertices.tolist() == [[1e-3, -250.0, 0.5], [1.0, 0, 0], [0, 1, 0]]
    assert mesh.faces.tolist() == [[0, 1, 2]]


def test_obj_repeated_vertex_faces_still_load(tmp_path):
    mesh = load(write(tmp_path, "d.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\nf 1 2 3\n"))
    assert mesh.n_faces == 2 and mesh.degenerate_faces().tolist() == [0]


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("v 0 0 0\nv 1 0 0\nf 1 2 7\n", 3, "face refers to vertex 7 but only 2 vertices are defined"),
        ("v 0 0 0\nv 1 0 0\nv 1 1 1\nf 1 2 0\n", 4, "OBJ indices start at 1"),
        ("v 0 0 0\nf -2 1 1\n", 2, "vertex -2 (relative) but only 1 vertices are defined before this line"),
        ("v 0 0 0\nv 1 zero 0\n", 2, "expected a number, found 'zero'"),
        ("v 0 0\n", 1, "vertex has 2 coordinates"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", 3, "face has 2 vertices"),
        ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3/x\n", 4, "expected a face corner"),
        ("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", 5, "texture coordinate 2 but only 1 texture coordinates"),
        ("v 1e999 0 0\n", 1, "out of the range"),
        ("v nan 0 0\n", 1, "expected a number"),
    ],
)
def test_obj_errors_name_file_and_line(tmp_path, text, line, fragment):
    path = write(tmp_path, "bad.obj", text)
    with pytest.raises(MeshIOError) as info:
        load(path)
    assert info.value.line == line, str(info.value)
    assert str(path) in str(info.value) and f"line {line}" in str(info.value)
    assert fragment in str(info.value)


def test_obj_error_message_shape(tmp_path):
    lines = ["v 0 0 0"] * 3999 + ["f 1 2 4012"]
    path = write(tmp_path, "bunny.obj", "\n".join(lines) + "\n")
    with pytest.raises(MeshIOError, match=r"bunny\.obj, line 4000: face refers to vertex 4012 but only 3999 vertices are defined"):
        load(path)


# ----------------------------------------------------------------------------------- OFF files


@pytest.mark.parametrize(
    "text",
    [
        "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
        "OFF 4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
        "# leading comment\nOFF # keyword\n\n# counts next\n4 2\n0 0 0 # a vertex\n1 0 0\n\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3 # face\n",
        "4 2 5\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
        "OFF\r\n4 2 0\r\n0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n3 0 1 2\r\n3 0 2 3",
    ],
)
def test_off_header_forms_and_comments(tmp_path, text):
    mesh = load(write(tmp_path, "a.off", text))
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_off_colour_normal_texture_variants(tmp_path):
    body = "3 1 0\n0 0 0 {a}\n1 0 0 {b}\n0 1 0 {c}\n3 0 1 2 255 0 0\n"
    coff = load(write(tmp_path, "c.off", "COFF\n" + body.format(a="255 0 0 255", b="0 255 0 255", c="0 0 255 255")))
    assert coff.vertex_attributes["color"].dtype == np.uint8
    assert coff.vertex_attributes["color"][0].tolist() == [255, 0, 0, 255]
    assert coff.face_attributes["color"].tolist() == [[255, 0, 0]]
    noff = load(write(tmp_path, "n.off", "NOFF\n" + body.format(a="0 0 1", b="0 0 1", c="0 0 1")))
    assert noff.vertex_attributes["normal"].tolist() == [[0, 0, 1]] * 3
    cnoff = load(write(tmp_path, "cn.off", "CNOFF\n" + body.format(a="0 0 1 0.5 0.5 0.5", b="0 0 1 1 1 1", c="0 0 1 0 0 0")))
    assert cnoff.vertex_attributes["color"].dtype == np.float64 and cnoff.vertex_attributes["color"][0].tolist() == [0.5] * 3
    st = load(write(tmp_path, "st.off", "STOFF\n" + body.format(a="0.1 0.2", b="0.3 0.4", c="0.5 0.6")))
    assert st.vertex_attributes["uv"].tolist() == [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n", 6, "face 0 refers to vertex 5 but only 3 vertices"),
        ("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", 4, "vertex 1 has 2 numbers"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", 6, "claims 4 vertices but its line has only 3"),
        ("OFF\n3 2 0\n0.5 0.5 0.5\n1.5 0.5 0.5\n0.5 1.5 0.5\n3 0 1 2\n", 6, "the file ends after 3 vertices and 1 faces"),
        ("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", 4, "expected a number, found 'x'"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", 6, "indices must be integers"),
        ("OFF\nthree 1 0\n", 2, "expected the vertex and face counts"),
    ],
)
def test_off_errors_name_file_and_line(tmp_path, text, line, fragment):
    path = write(tmp_path, "bad.off", text)
    with pytest.raises(MeshIOError) as info:
        load(path)
    assert info.value.line == line, str(info.value)
    assert fragment in str(info.value), str(info.value)


def test_off_huge_counts_fail_before_allocating(tmp_path):
    path = write(tmp_path, "huge.off", "OFF\n999999999 1 0\n0 0 0\n")
    with pytest.raises(MeshIOError, match="header declares 999999999 vertices"):
        load(path)


# ----------------------------------------------------------------------------------- PLY files


def _ply_header(fmt, vertex_props, face_line, n_v, n_f, extra=""):
    return (
        f"ply\nformat {fmt} 1.0\ncomment test\n{extra}element vertex {n_v}\n"
        + "".join(f"property {t} {n}\n" for t, n in vertex_props)
        + f"element face {n_f}\n{face_line}\nend_header\n"
    ).encode()


QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)


@pytest.mark.parametrize("count_type, index_type", [("uchar", "int"), ("char", "uint"), ("ushort", "short"), ("uint", "uchar"), ("int", "ushort"), ("uint8", "int8")])
@pytest.mark.parametrize("endian", ["<", ">"])
def test_ply_binary_odd_index_types(tmp_path, count_type, index_type, endian):
    codes = {"uchar": "u1", "char": "i1", "ushort": "u2", "short": "i2", "uint": "u4", "int": "i4", "uint8": "u1", "int8": "i1"}
    faces = [[0, 1, 2], [0, 2, 3], [3, 2, 1, 0]]  # mixed degrees: the general (kernel) path
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    header = _ply_header(fmt, [("float", "x"), ("float", "y"), ("float", "z")], f"property list {count_type} {index_type} vertex_indices", 4, 3)
    body = QUAD.astype(endian + "f4").tobytes()
    for face in faces:
        body += np.array([len(face)], dtype=endian + codes[count_type]).tobytes()
        body += np.array(face, dtype=endian + codes[index_type]).tobytes()
    mesh = load(write(tmp_path, "odd.ply", header + body))
    assert [f.tolist() for f in mesh.polygons()] == faces
    assert mesh.vertices.tolist() == QUAD.tolist()
    # and the uniform fast path (triangles only)
    header = _ply_header(fmt, [("double", "x"), ("double", "y"), ("double", "z")], f"property list {count_type} {index_type} vertex_indices", 4, 2)
    body = QUAD.astype(endian + "f8").tobytes()
    for face in faces[:2]:
        body += np.array([3], dtype=endian + codes[count_type]).tobytes() + np.array(face, dtype=endian + codes[index_type]).tobytes()
    mesh = load(write(tmp_path, "tri.ply", header + body))
    assert mesh.faces.tolist() == faces[:2]


def test_ply_ascii_with_properties_and_other_elements(tmp_path):
    text = """ply
format ascii 1.0
comment hand written
element camera 1
property float focal
property list uchar float distortion
element vertex 4
property float x
property float y
property float z
property uchar red
property uchar green
property uchar blue
property float nx
property float ny
property float nz
property float s
property float t
property float quality
element face 2
property list uchar int vertex_index
property uchar red
property uchar green
property uchar blue
property int label
element material 2
property float shininess
end_header
35.5 2 0.1 0.2
0 0 0 255 0 0 0 0 1 0 0 0.5
1 0 0 0 255 0 0 0 1 1 0 0.25
1 1 0 0 0 255 0 0 1 1 1 1
0 1 0 9 9 9 0 0 1 0 1 0
3 0 1 2 10 20 30 -1
4 0 1 2 3 40 50 60 7
0.5
0.75
"""
    mesh, report = load_with_report(write(tmp_path, "props.ply", text))
    assert report["elements"] == {"camera": 1, "vertex": 4, "face": 2, "material": 2}
    assert report["skipped_elements"] == {"camera": 1, "material": 2}
    assert mesh.vertex_attributes["color"].dtype == np.uint8
    assert mesh.vertex_attributes["color"][3].tolist() == [9, 9, 9]
    assert mesh.vertex_attributes["normal"].dtype == np.float32
    assert mesh.vertex_attributes["uv"].tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]
    assert mesh.vertex_attributes["quality"].tolist() == [0.5, 0.25, 1, 0]
    assert mesh.face_attributes["color"].tolist() == [[10, 20, 30], [40, 50, 60]]
    assert mesh.face_attributes["label"].tolist() == [-1, 7]
    assert [f.tolist() for f in mesh.polygons()] == [[0, 1, 2], [0, 1, 2, 3]]


def _strip_triangles_reference(strips):
    tris = []
    for strip in strips:
        runs, run = [], []
        for i in strip:
            if i < 0:
                runs.append(run)
                run = []
            else:
                run.append(i)
        runs.append(run)
        for run in runs:
            for i in range(len(run) - 2):
                t = (run[i], run[i + 1], run[i + 2]) if i % 2 == 0 else (run[i + 1], run[i], run[i + 2])
                if len(set(t)) == 3:
                    tris.append(list(t))
    return tris


@pytest.mark.parametrize("binary", [False, True])
def test_ply_tristrips(tmp_path, binary):
    # a 2x3 grid as one strip with a restart, plus a second record; includes a degenerate triangle
    strips = [[0, 3, 1, 4, 2, 5, -1, 3, 6, 4, 7, 5, 8], [6, 7, 7, 8]]
    grid = np.array([[x, y, 0] for y in range(3) for x in range(3)], dtype=np.float32)
    header = (
        f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\nelement vertex 9\n"
        "property float x\nproperty float y\nproperty float z\nelement tristrips 2\n"
        "property list int int vertex_indices\nend_header\n"
    ).encode()
    if binary:
        body = grid.astype("<f4").tobytes() + b"".join(np.array([len(s), *s], dtype="<i4").tobytes() for s in strips)
    else:
        body = "".join(" ".join(str(v) for v in row) + "\n" for row in grid.tolist()).encode()
        body += "".join(f"{len(s)} {' '.join(map(str, s))}\n" for s in strips).encode()
    mesh, report = load_with_report(write(tmp_path, "strip.ply", header + body))
    expected = _strip_triangles_reference(strips)
    assert mesh.faces.tolist() == expected
    assert report["strip_triangles"] == len(expected) == 8
    assert report["skipped_degenerate_strip_triangles"] == 2
    # consistent orientation: all normals point the same way
    assert np.all(mesh.face_normals[:, 2] == mesh.face_normals[0, 2])


@pytest.mark.parametrize(
    "header_extra, body, fragment, where",
    [
        ("", b"\x00" * 10, "element 'vertex' claims 3 records of 12 bytes", "offset"),
        ("big", b"", "claims 4000000000 records", "offset"),
    ],
)
def test_ply_binary_size_errors(tmp_path, header_extra, body, fragment, where):
    n = 4000000000 if header_extra == "big" else 3
    header = f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nend_header\n".encode()
    with pytest.raises(MeshIOError, match=fragment) as info:
        load(write(tmp_path, "short.ply", header + body))
    assert info.value.offset == len(header)


def test_ply_errors_name_line_or_offset(tmp_path):
    head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    with pytest.raises(MeshIOError, match="face 0 refers to vertex 3 but only 3 vertices") as info:
        load(write(tmp_path, "a.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"))
    assert info.value.line == 13
    with pytest.raises(MeshIOError, match="has 4 numbers, expected 3") as info:
        load(write(tmp_path, "b.ply", head + "0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n"))
    assert info.value.line == 11
    with pytest.raises(MeshIOError, match="unknown property type 'flot'") as info:
        load(write(tmp_path, "c.ply", head.replace("float y", "flot y")))
    assert info.value.line == 5
    # binary: byte offset of the bad face record
    header = _ply_header("binary_little_endian", [("float", "x"), ("float", "y"), ("float", "z")], "property list uchar int vertex_indices", 4, 2)
    body = QUAD.astype("<f4").tobytes() + bytes([3]) + np.array([0, 1, 2], "<i4").tobytes() + bytes([3]) + np.array([0, 9, 2], "<i4").tobytes()
    with pytest.raises(MeshIOError, match="face 1 refers to vertex 9") as info:
        load(write(tmp_path, "d.ply", header + body))
    assert info.value.offset == len(header) + 48 + 13


def test_ply_writer_rejects_unstorable_attributes(tmp_path):
    mesh = tetrahedron().copy_with(vertex_attributes={"big": np.array([0, 1, 2, 2**40])})
    with pytest.raises(MeshIOError, match="64-bit"):
        save(mesh, tmp_path / "x.ply")
    mesh = tetrahedron().copy_with(vertex_attributes={"has space": np.zeros(4)})
    with pytest.raises(MeshIOError, match="property name"):
        save(mesh, tmp_path / "x.ply")
    assert not (tmp_path / "x.ply").exists()
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------------- STL files


def test_stl_binary_starting_with_solid_is_read_as_binary(tmp_path):
    mesh = _grid_mesh(3, 3)
    mesh = mesh.copy_with(vertices=mesh.vertices.astype(np.float32).astype(np.float64))
    path = tmp_path / "s.stl"
    save(mesh, path)
    data = bytearray(path.read_bytes())
    data[:80] = b"solid but actually binary".ljust(80)
    path.write_bytes(bytes(data))
    back, report = load_with_report(path)
    assert report["binary"]
    assert_same(mesh, back)


def test_stl_ascii_errors(tmp_path):
    text = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid x\n"
    with pytest.raises(MeshIOError, match="facet has 2 vertices") as info:
        load(write(tmp_path, "a.stl", text))
    assert info.value.line == 2
    with pytest.raises(MeshIOError, match="expected a number") as info:
        load(write(tmp_path, "b.stl", text.replace("vertex 1 0 0", "vertex 1 o 0\nvertex 0 1 0")))
    assert info.value.line == 5


def test_stl_binary_count_too_large(tmp_path):
    data = b"\0" * 80 + struct.pack("<I", 2**31) + b"\0" * 100
    with pytest.raises(MeshIOError, match="2147483648 triangles") as info:
        load(write(tmp_path, "big.stl", data))
    assert info.value.offset == 80


# ----------------------------------------------------------------------------------- detection, files


def test_format_detected_from_content(tmp_path):
    mesh = tetrahedron()
    for fmt, binary in (("obj", True), ("off", True), ("ply", True), ("ply", False), ("stl", True), ("stl", False)):
        path = tmp_path / f"mesh_{fmt}_{binary}.data"
        save(mesh, path, format=fmt, binary=binary)
        back, report = load_with_report(path)
        assert report["format"] == fmt
        assert back.n_faces == 4
    with pytest.raises(MeshIOError, match="cannot tell"):
        load(write(tmp_path, "x.data", b"\x01\x02 hello"))
    with pytest.raises(MeshIOError, match="cannot tell the format"):
        save(mesh, tmp_path / "mesh.xyz")
    assert load(tmp_path / "mesh_obj_True.data", format="obj").n_faces == 4


def test_formats_lists_every_format():
    assert set(mf.io.formats()) == {"obj", "off", "ply", "stl", "gltf"}
    assert ".stl" in mf.io.formats()["stl"].extensions


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(MeshIOError, match="no such file") as info:
        load(tmp_path / "nope.obj")
    assert info.value.path == str(tmp_path / "nope.obj")
    with pytest.raises(MeshIOError, match="folder"):
        load(tmp_path)
    with pytest.raises(MeshIOError, match="does not exist"):
        save(tetrahedron(), tmp_path / "no" / "such" / "dir.obj")


def test_atomic_save_failure_leaves_old_file_and_no_temp(tmp_path, monkeypatch):
    target = tmp_path / "m.ply"
    target.write_bytes(b"old content")

    def explode(*args, **kwargs):
        raise RuntimeError("disk on fire")

    # fail after the header was written: the records packer raises mid-write
    monkeypatch.setattr(ply_module, "_pack_records", explode)
    with pytest.raises(RuntimeError, match="disk on fire"):
        save(tetrahedron(), target)
    assert target.read_bytes() == b"old content"
    assert sorted(os.listdir(tmp_path)) == ["m.ply"]
    # a new target that fails does not appear at all
    with pytest.raises(RuntimeError):
        save(tetrahedron(), tmp_path / "new.ply")
    assert sorted(os.listdir(tmp_path)) == ["m.ply"]


def test_atomic_write_turns_os_errors_into_mesh_io_errors(tmp_path, monkeypatch):
    target = tmp_path / "m.obj"
    target.write_text("old")

    def no_space(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", no_space)
    with pytest.raises(MeshIOError, match="No space left") as info:
        save(tetrahedron(), target)
    assert info.value.path == str(target)
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["m.obj"]


def test_save_replaces_existing_file_and_keeps_its_mode(tmp_path):
    target = tmp_path / "m.off"
    target.write_text("old")
    os.chmod(target, 0o640)
    save(tetrahedron(), target)
    assert load(target).n_faces == 4
    assert (target.stat().st_mode & 0o777) == 0o640


# ----------------------------------------------------------------------------------- numbers


def _random_number_strings(count, seed):
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        kind = rng.random()
        if kind < 0.25:
            x = struct.unpack("<d", struct.pack("<Q", rng.getrandbits(64)))[0]
            if math.isfinite(x):
                out += [repr(x), "%.17g" % x, "%.6e" % x]
        elif kind < 0.5:
            x = rng.uniform(-1000, 1000)
            out += ["%.6f" % x, "%.17g" % x, "%.3f" % x, "%.9g" % x]
        elif kind < 0.75:
            digits = "".join(rng.choice("0123456789") for _ in range(rng.randint(1, 24)))
            point = rng.randint(0, len(digits))
            text = digits[:point] + "." + digits[point:]
            if rng.random() < 0.5:
                text += rng.choice("eE") + str(rng.randint(-330, 320))
            out.append(rng.choice(["", "-", "+"]) + text)
        else:
            x = rng.uniform(0.5, 2) * 10.0 ** rng.randint(-30, 30)
            out += ["%.16e" % x, "%.15g" % x, str(float(np.float32(x)))]
    return out


def test_parsed_floats_equal_python_float():
    strings = _random_number_strings(30000, seed=11) + ["0", "-0", "0.0", "-0.0", "1e-400", "4.9e-324", "2.2250738585072014e-308", "1.7976931348623157e308", "9007199254740993", "0.1", "1e23", "8.98846567431158e307"]
    text = " ".join(strings).encode()
    buf = np.frombuffer(text, dtype=np.uint8).copy()
    starts = [0]
    for s in strings[:-1]:
        starts.append(starts[-1] + len(s) + 1)
    mismatches = []
    for s, start in zip(strings, starts):
        value, end, status = _numbers.parse_float(buf, start, len(buf))
        if status == _numbers.FALLBACK:
            continue  # the Python layer uses float() for these
        if status == _numbers.OUT_OF_RANGE:
            assert math.isinf(float(s)), s
            continue
        assert status == _numbers.OK and end == start + len(s), s
        if struct.pack("<d", value) != struct.pack("<d", float(s)):
            mismatches.append((s, value, float(s)))
    assert not mismatches, mismatches[:5]


def test_formatted_floats_read_back_exactly():
    rng = np.random.default_rng(5)
    values = np.concatenate([
        rng.standard_normal(20000) * 10.0 ** rng.integers(-30, 30, 20000),
        np.round(rng.uniform(-10, 10, 5000), 6),
        rng.integers(0, 2**62, 2000).view(np.float64),
        [0.0, -0.0, 1.0, 255.0, 1e16, 1e17, 0.1, 5e-324, 1e300, -1e-300, 2.0**53 + 2],
    ])
    values = values[np.isfinite(values)]
    text = _numbers.float_rows_bytes(b"", values[:, None])
    parsed = np.array([float(s) for s in bytes(text).split()])
    assert np.array_equal(parsed.view(np.uint64), values.view(np.uint64))
    assert bytes(_numbers.float_rows_bytes(b"", np.array([[0.5, 255.0, -0.0, 1e-7]]))) == b"0.5 255 -0 1e-07\n"


# ----------------------------------------------------------------------------------- shared meshes


def _manifest():
    return json.loads((SHARED / "manifest.json").read_text()) if (SHARED / "manifest.json").exists() else []


@needs_shared
@pytest.mark.shared
@pytest.mark.parametrize("entry", _manifest(), ids=lambda e: e["name"])
def test_shared_meshes_match_manifest(entry, tmp_path):
    mesh, report = load_with_report(SHARED / entry["name"])
    assert (mesh.n_vertices, mesh.n_faces) == (entry["stats"]["vertices"], entry["stats"]["faces"])
    # and each survives a round trip through its own format
    path = tmp_path / entry["name"]
    save(mesh, path, binary=report["binary"])
    back = load(path)
    if report["format"] == "stl" and report["binary"]:
        assert_same(mesh, back)
    elif report["format"] != "stl":
        assert_same(mesh, back, attributes=report["format"] in ("ply", "obj"))


@needs_shared
@pytest.mark.shared
def test_igea_tristrips_are_closed_and_consistently_oriented():
    mesh, report = load_with_report(SHARED / "igea.ply")
    assert (mesh.n_vertices, mesh.n_faces) == (134345, 268686)
    a = mesh.face_indices.astype(np.int64)
    b = a[mesh.corner_next]
    directed = a * mesh.n_vertices + b
    assert len(np.unique(directed)) == len(directed)  # no edge used twice in the same direction
    assert np.isin(b * mesh.n_vertices + a, directed).all()  # every edge also used the other way


@needs_shared
@pytest.mark.shared
def test_shared_reports():
    _, report = load_with_report(SHARED / "lato000.ply")
    assert report["skipped_elements"] == {"camera": 1}
    _, report = load_with_report(SHARED / "multibody.stl")
    assert report["solids"] == 2 and report["welded_vertices"] == 3 * 32 - 20
    mesh, report = load_with_report(SHARED / "skull.obj")
    assert report["ignored_line_kinds"] == {"s": 1}
    _, report = load_with_report(SHARED / "conrod.stl")
    assert report["binary"] and report["header"].startswith("LOMSlice")


# ----------------------------------------------------------------------------------- kernel cache

_CACHE_SCRIPT = r"""
import sys, tempfile, pathlib
import numpy as np
import meshforge as mf
from meshforge._numba import KERNELS
folder = pathlib.Path(tempfile.mkdtemp())
mesh = mf.Mesh(np.random.default_rng(0).random((5, 3)), [[0, 1, 2, 3], [0, 2, 4]])
tri = mesh.triangulate()
for name, m, binary in (("a.obj", mesh, True), ("a.off", mesh, True), ("a.ply", mesh, False), ("b.ply", mesh, True),
                        ("a.stl", tri, False), ("b.stl", tri, True)):
    mf.io.save(m, folder / name, binary=binary)
    mf.io.load(folder / name)
io = [k for k in KERNELS if k.py_func.__module__.startswith("meshforge.io") and k.signatures]
print(sum(sum(k.stats.cache_misses.values()) for k in io), max(len(k.signatures) for k in io), len(io))
"""


def test_io_kernels_load_from_cache_in_a_new_process():
    import subprocess
    import sys

    runs = [subprocess.run([sys.executable, "-c", _CACHE_SCRIPT], capture_output=True, text=True, timeout=600) for _ in range(2)]
    for run in runs:
        assert run.returncode == 0, run.stderr
    misses, most_signatures, n_kernels = map(int, runs[1].stdout.split())
    assert n_kernels >= 6
    assert most_signatures == 1, "a kernel was compiled for more than one set of argument types"
    assert misses == 0, "the second process recompiled kernels instead of loading them from the cache"


@pytest.mark.parametrize("ext", ["ply", "obj", "off", "stl", "glb"])
def test_an_empty_mesh_with_attributes_is_written_and_read_back_empty(ext, tmp_path):
    empty = mf.Mesh(np.zeros((0, 3)), np.zeros((0, 3), int), corner_attributes={"uv": np.zeros((0, 2))},
                    vertex_attributes={"color": np.zeros((0, 3))})
    mf.save(empty, tmp_path / f"empty.{ext}")
    back = mf.load(tmp_path / f"empty.{ext}")
    assert back.n_vertices == 0 and back.n_faces == 0
