"""glTF 2.0: fixtures laid out like the Khronos sample models, a validator's checks on written files.

The fixtures are built here, byte by byte, with the structure of the Khronos glTF sample models
(``Box``: a node matrix; ``BoxInterleaved``: one strided view for positions and normals;
``SimpleSparseAccessor``: sparse displacements; ``SimpleMeshes``: one mesh under two nodes;
``TriangleWithoutIndices``; strips and fans; several primitives; data-URI and external buffers).
Expected positions are worked out by hand from the transforms.  Files meshforge writes must pass
:func:`validate` — the checks of the specification that the Khronos validator applies to
accessor bounds, alignment, strides and targets — and load in trimesh.
"""

from __future__ import annotations

import base64
import json
import struct
import time

import numpy as np
import pytest

import meshforge as mf
from meshforge import Mesh, MeshIOError
from meshforge.io import gltf, load, load_with_report, save

FLOAT, UBYTE, USHORT, UINT, BYTE, SHORT = 5126, 5121, 5123, 5125, 5120, 5122
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

# the unit cube [0, 1]^3 as 12 outward triangles on 8 corners
CUBE_VERTICES = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float32)
CUBE_FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.uint16)


class Gltf:
    """A glTF document under construction: one buffer, views aligned to 4 bytes."""

    def __init__(self):
        self.json = {"asset": {"version": "2.0", "generator": "test fixture"}, "scene": 0,
                     "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "accessors": [], "bufferViews": []}
        self.blob = bytearray()

    def view(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        self.blob += b"\0" * (-len(self.blob) % 4)
        spec = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target:
            spec["target"] = target
        if stride:
            spec["byteStride"] = stride
        self.blob += data
        self.json["bufferViews"].append(spec)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, view, component, kind, count, offset=0, **extra) -> int:
        spec = {"componentType": component, "type": kind, "count": count, **extra}
        if view is not None:
            spec["bufferView"] = view
            if offset:
                spec["byteOffset"] = offset
        self.json["accessors"].append(spec)
        return len(self.json["accessors"]) - 1

    def array(self, values: np.ndarray, target: int = ARRAY_BUFFER, kind: str | None = None, **extra) -> int:
        values = np.ascontiguousarray(values)
        width = 1 if values.ndim == 1 else values.shape[1]
        kind = kind or ("SCALAR" if width == 1 else f"VEC{width}")
        component = next(k for k, v in DTYPES.items() if np.dtype(v) == values.dtype)
        if kind == "VEC3" and component == FLOAT and "min" not in extra and target == ARRAY_BUFFER:
            extra.update(min=values.min(axis=0).tolist(), max=values.max(axis=0).tolist())
        return self.accessor(self.view(values.tobytes(), target), component, kind, len(values), **extra)

    def mesh(self, *primitives) -> int:
        self.json["meshes"].append({"primitives": list(primitives)})
        return len(self.json["meshes"]) - 1

    def node(self, root: bool = True, **spec) -> int:
        self.json["nodes"].append(spec)
        index = len(self.json["nodes"]) - 1
        if root:
            self.json["scenes"][0]["nodes"].append(index)
        return index

    def cube(self, **attributes) -> dict:
        return {"attributes": {"POSITION": self.array(CUBE_VERTICES), **attributes},
                "indices": self.array(CUBE_FACES.ravel(), ELEMENT_ARRAY_BUFFER)}

    def glb(self) -> bytes:
        self.json["buffers"] = [{"byteLength": len(self.blob)}]
        text = json.dumps(self.json).encode()
        text += b" " * (-len(text) % 4)
        blob = bytes(self.blob) + b"\0" * (-len(self.blob) % 4)
        total = 12 + 8 + len(text) + 8 + len(blob)
        return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<II", len(text), 0x4E4F534A) + text
                + struct.pack("<II", len(blob), 0x004E4942) + blob)

    def embedded(self) -> bytes:
        uri = "data:application/gltf-buffer;base64," + base64.b64encode(bytes(self.blob)).decode()
        self.json["buffers"] = [{"byteLength": len(self.blob), "uri": uri}]
        return json.dumps(self.json).encode()

    def write(self, folder, name: str = "model.glb"):
        path = folder / name
        path.write_bytes(self.glb() if name.endswith(".glb") else self.embedded())
        return path


def world(points, matrix) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    return points @ np.asarray(matrix)[:3, :3].T + np.asarray(matrix)[:3, 3]


# ----------------------------------------------------------------------------------- reading


def test_box_node_matrix_is_applied_column_major(tmp_path):
    doc = Gltf()
    doc.node(mesh=doc.mesh(doc.cube()), matrix=[1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1])  # as Box
    mesh = load(doc.write(tmp_path))
    x, y, z = CUBE_VERTICES.astype(np.float64).T
    assert np.array_equal(mesh.vertices, np.stack([x, z, -y], axis=1))  # columns (1,0,0), (0,0,-1), (0,1,0)
    assert np.array_equal(mesh.faces, CUBE_FACES)
    assert mesh.volume == pytest.approx(1.0)


def test_interleaved_positions_and_normals_in_one_strided_view(tmp_path):
    doc = Gltf()
    normals = (CUBE_VERTICES - 0.5) / np.linalg.norm(CUBE_VERTICES - 0.5, axis=1, keepdims=True)
    interleaved = np.concatenate([normals, CUBE_VERTICES], axis=1).astype("<f4")  # NORMAL first, as BoxInterleaved
    view = doc.view(interleaved.tobytes(), ARRAY_BUFFER, stride=24)
    positions = doc.accessor(view, FLOAT, "VEC3", 8, offset=12, min=[0, 0, 0], max=[1, 1, 1])
    normal = doc.accessor(view, FLOAT, "VEC3", 8)
    indices = doc.array(CUBE_FACES.ravel(), ELEMENT_ARRAY_BUFFER)
    doc.node(mesh=doc.mesh({"attributes": {"POSITION": positions, "NORMAL": normal}, "indices": indices}))
    mesh = load(doc.write(tmp_path))
    assert np.array_equal(mesh.vertices, CUBE_VERTICES)
    assert mesh.vertex_attributes["normal"].dtype == np.float32
    assert np.array_equal(mesh.vertex_attributes["normal"], normals.astype(np.float32))


def test_sparse_accessor_displaces_the_named_elements(tmp_path):
    doc = Gltf()
    grid = np.array([[x, y, 0] for y in range(3) for x in range(4)], dtype=np.float32)  # SimpleSparseAccessor's shape
    faces = np.array([[i + j * 4, i + 1 + j * 4, i + 5 + j * 4] for j in range(2) for i in range(3)], np.uint16)
    moved = np.array([8, 10, 11], dtype=np.uint16)
    lift = np.array([[0, 2, 1], [2, 2, 1], [3, 2, 1]], dtype=np.float32)
    sparse = {"count": 3, "indices": {"bufferView": doc.view(moved.tobytes()), "componentType": USHORT},
              "values": {"bufferView": doc.view(lift.tobytes())}}
    base = doc.view(grid.tobytes(), ARRAY_BUFFER)
    positions = doc.accessor(base, FLOAT, "VEC3", 12, min=[0, 0, 0], max=[3, 2, 1], sparse=sparse)
    zeros_plus = doc.accessor(None, FLOAT, "VEC3", 12, sparse=sparse)  # no bufferView: zeros, then the values
    doc.node(mesh=doc.mesh({"attributes": {"POSITION": positions, "_OFFSET": zeros_plus},
                            "indices": doc.array(faces.ravel(), ELEMENT_ARRAY_BUFFER)}))
    mesh = load(doc.write(tmp_path))
    expected = grid.astype(np.float64)
    expected[moved] = lift
    assert np.array_equal(mesh.vertices, expected)
    offset = np.zeros((12, 3), np.float32)
    offset[moved] = lift
    assert np.array_equal(mesh.vertex_attributes["OFFSET"], offset)


def test_one_mesh_under_two_nodes_gives_two_translated_parts(tmp_path):
    doc = Gltf()
    cube = doc.mesh(doc.cube())
    doc.node(mesh=cube)
    doc.node(mesh=cube, translation=[3, 0, 0], name="right")  # as SimpleMeshes
    mesh, report = load_with_report(doc.write(tmp_path))
    assert report["parts"] == 2 and mesh.n_faces == 24
    assert np.array_equal(mesh.vertices[:8], CUBE_VERTICES)
    assert np.array_equal(mesh.vertices[8:], CUBE_VERTICES + [3, 0, 0])
    assert np.array_equal(mesh.face_attributes["primitive"], [0] * 12 + [1] * 12)
    assert np.array_equal(mesh.faces[12:], CUBE_FACES + 8)
    parts = gltf.load_parts(tmp_path / "model.glb", apply_transforms=False)
    assert [p.node_name for p in parts] == [None, "right"]
    assert np.array_equal(parts[1].mesh.vertices, CUBE_VERTICES) and parts[1].matrix[0, 3] == 3


def test_node_hierarchy_composes_translation_rotation_scale(tmp_path):
    doc = Gltf()
    child = doc.node(root=False, mesh=doc.mesh(doc.cube()), translation=[1, 0, 0])
    s = np.sqrt(0.5)
    doc.node(children=[child], translation=[0, 0, 5], rotation=[0, 0, s, s], scale=[2, 2, 2])  # 90° about z
    mesh = load(doc.write(tmp_path))
    # child: p + (1,0,0); parent: scale 2, rotate (x, y) -> (-y, x), translate (0, 0, 5)
    p = CUBE_VERTICES.astype(np.float64) + [1, 0, 0]
    expected = np.stack([-2 * p[:, 1], 2 * p[:, 0], 2 * p[:, 2] + 5], axis=1)
    assert np.allclose(mesh.vertices, expected, atol=1e-12)
    assert mesh.volume == pytest.approx(8.0)
    local = gltf.load_parts(tmp_path / "model.glb", apply_transforms=False)[0]
    assert np.allclose(world(local.mesh.vertices, local.matrix), expected, atol=1e-12)


def test_a_mirroring_transform_reverses_the_triangles_so_faces_still_face_out(tmp_path):
    doc = Gltf()
    doc.node(mesh=doc.mesh(doc.cube()), scale=[-1, 1, 1])
    mesh = load(doc.write(tmp_path))
    assert np.array_equal(mesh.vertices[:, 0], -CUBE_VERTICES[:, 0])
    assert mesh.volume == pytest.approx(1.0)  # outward: positive volume


def test_every_primitive_and_mode_strips_fans_and_no_indices(tmp_path):
    doc = Gltf()
    square = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    fan = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    strip = {"attributes": {"POSITION": doc.array(square)}, "mode": 5,
             "indices": doc.array(np.arange(4, dtype=np.uint8), ELEMENT_ARRAY_BUFFER)}
    fans = {"attributes": {"POSITION": doc.array(fan)}, "mode": 6,
            "indices": doc.array(np.arange(4, dtype=np.uint32), ELEMENT_ARRAY_BUFFER)}
    unindexed = {"attributes": {"POSITION": doc.array(square[:3])}}  # TriangleWithoutIndices
    lines = {"attributes": {"POSITION": doc.array(square)}, "mode": 1}
    doc.node(mesh=doc.mesh(strip, fans, unindexed, lines))
    mesh, report = load_with_report(doc.write(tmp_path))
    assert report["skipped_primitives"] == {"LINES": 1}
    # strip (0,1,2), (1,3,2); fan (1,2,0), (2,3,0) as the specification numbers them; then (0,1,2)
    assert mesh.faces.tolist() == [[0, 1, 2], [1, 3, 2], [5, 6, 4], [6, 7, 4], [8, 9, 10]]
    assert np.allclose(mesh.face_normals[:, 2], 1.0)  # all counter-clockwise seen from +z
    assert report["parts"] == 3


def test_primitives_with_different_attributes_keep_only_the_common_ones(tmp_path):
    doc = Gltf()
    normals = np.tile(np.array([[0, 0, 1]], np.float32), (8, 1))
    uv = (CUBE_VERTICES[:, :2]).astype(np.float32)
    doc.node(mesh=doc.mesh(doc.cube(NORMAL=doc.array(normals), TEXCOORD_0=doc.array(uv)),
                           doc.cube(NORMAL=doc.array(normals))))
    mesh, report = load_with_report(doc.write(tmp_path))
    assert set(mesh.vertex_attributes) == {"normal"}
    assert any("'uv'" in entry for entry in report["dropped"])


def test_texture_coordinates_are_flipped_to_a_bottom_left_origin_and_colours_keep_their_type(tmp_path):
    doc = Gltf()
    uv = np.array([[0.25, 0.0], [0.5, 0.125], [1.0, 1.0]] + [[0.0, 0.75]] * 5, dtype=np.float32)
    colors = np.arange(32, dtype=np.uint8).reshape(8, 4)
    doc.node(mesh=doc.mesh(doc.cube(TEXCOORD_0=doc.array(uv), COLOR_0=doc.array(colors, normalized=True))))
    mesh = load(doc.write(tmp_path))
    assert np.array_equal(mesh.vertex_attributes["uv"], np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1))
    assert mesh.vertex_attributes["uv"].dtype == np.float64
    assert mesh.vertex_attributes["color"].dtype == np.uint8
    assert np.array_equal(mesh.vertex_attributes["color"], colors)


def test_quantized_positions_are_dequantized(tmp_path):
    doc = Gltf()
    doc.json["extensionsUsed"] = doc.json["extensionsRequired"] = ["KHR_mesh_quantization"]
    quantized = (CUBE_VERTICES * 65535).astype(np.uint16)
    padded = np.concatenate([quantized, np.zeros((8, 1), np.uint16)], axis=1)  # 8-byte stride, 4-aligned
    view = doc.view(padded.tobytes(), ARRAY_BUFFER, stride=8)
    positions = doc.accessor(view, USHORT, "VEC3", 8, normalized=True, min=[0, 0, 0], max=[65535] * 3)
    doc.node(mesh=doc.mesh({"attributes": {"POSITION": positions},
                            "indices": doc.array(CUBE_FACES.ravel(), ELEMENT_ARRAY_BUFFER)}))
    assert np.array_equal(load(doc.write(tmp_path)).vertices, CUBE_VERTICES)


def test_embedded_and_external_buffers(tmp_path):
    doc = Gltf()
    doc.node(mesh=doc.mesh(doc.cube()))
    embedded = load(doc.write(tmp_path, "embedded.gltf"))
    (tmp_path / "cube data.bin").write_bytes(bytes(doc.blob))
    doc.json["buffers"] = [{"byteLength": len(doc.blob), "uri": "cube%20data.bin"}]
    (tmp_path / "external.gltf").write_text(json.dumps(doc.json))
    external = load(tmp_path / "external.gltf")
    for mesh in (embedded, external):
        assert np.array_equal(mesh.vertices, CUBE_VERTICES) and np.array_equal(mesh.faces, CUBE_FACES)
    (tmp_path / "model.data").write_bytes(doc.glb())
    assert load_with_report(tmp_path / "model.data")[1]["format"] == "gltf"  # GLB magic


@pytest.mark.parametrize("extension", ["KHR_draco_mesh_compression", "EXT_meshopt_compression"])
def test_compressed_files_are_refused_naming_the_extension(tmp_path, extension):
    doc = Gltf()
    doc.node(mesh=doc.mesh(doc.cube()))
    doc.json["extensionsUsed"] = doc.json["extensionsRequired"] = [extension]
    with pytest.raises(MeshIOError, match=extension):
        load(doc.write(tmp_path))


def test_optional_compression_without_fallback_data_is_refused(tmp_path):
    doc = Gltf()
    draco = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    positions = doc.accessor(None, FLOAT, "VEC3", 8, min=[0, 0, 0], max=[1, 1, 1])  # placeholder
    doc.node(mesh=doc.mesh({"attributes": {"POSITION": positions}, "extensions": draco}))
    doc.json["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    doc.view(b"\0" * 8)
    with pytest.raises(MeshIOError, match="KHR_draco_mesh_compression"):
        load(doc.write(tmp_path))


@pytest.mark.parametrize("change, message", [
    (lambda d: d.json["accessors"][0].update(count=9), "run past its bufferView"),
    (lambda d: d.json["accessors"][1].update(count=40), "run past"),
    (lambda d: d.json["asset"].update(version="1.0"), "not a glTF 2.0 file"),
    (lambda d: d.json["nodes"][0].update(children=[0]), "not a tree"),
    (lambda d: d.json["bufferViews"][0].update(byteLength=10**6), "outside its buffer"),
    (lambda d: d.json["meshes"][0]["primitives"][0].update(indices=7), "accessors"),
])
def test_broken_references_are_mesh_io_errors(tmp_path, change, message):
    doc = Gltf()
    doc.node(mesh=doc.mesh(doc.cube()))
    change(doc)
    with pytest.raises(MeshIOError, match=message):
        load(doc.write(tmp_path))


def test_an_index_past_the_vertices_is_refused(tmp_path):
    doc = Gltf()
    faces = CUBE_FACES.copy()
    faces[3, 1] = 8
    doc.node(mesh=doc.mesh({"attributes": {"POSITION": doc.array(CUBE_VERTICES)},
                            "indices": doc.array(faces.ravel(), ELEMENT_ARRAY_BUFFER)}))
    with pytest.raises(MeshIOError, match="index 8"):
        load(doc.write(tmp_path))


def test_mutated_glb_files_give_a_mesh_or_a_mesh_io_error_quickly(tmp_path):
    mesh = decorated_triangles()
    save(mesh, tmp_path / "valid.glb")
    data = (tmp_path / "valid.glb").read_bytes()
    rng = np.random.default_rng(5)
    path = tmp_path / "fuzz.glb"
    json_end = 20 + struct.unpack_from("<I", data, 12)[0]
    mutations = [data[:n] for n in sorted(set(rng.integers(0, len(data), 40).tolist()))]
    for _ in range(120):
        flipped = bytearray(data)
        at = int(rng.integers(12, json_end)) if rng.random() < 0.7 else int(rng.integers(len(data)))
        flipped[at] = int(rng.integers(256))
        mutations.append(bytes(flipped))
    for mutated in mutations:
        path.write_bytes(mutated)
        start = time.perf_counter()
        try:
            assert isinstance(load(path), Mesh)
        except MeshIOError as error:
            assert "internal error" not in str(error)
        assert time.perf_counter() - start < 2.0


# ----------------------------------------------------------------------------------- writing


def validate(path) -> dict:
    """The specification's rules for the files meshforge writes, as the Khronos validator checks them.

    Container (GLB header, chunk order, 4-byte padding with spaces / zeros, buffer length within 3
    bytes of the BIN chunk), buffers and views in range, accessor component types allowed per
    semantic (no UNSIGNED_INT outside indices), accessors inside their views, offsets aligned to
    their component size and vertex attributes to 4 bytes, strides in [4, 252], targets on every
    view (no stride on index views), POSITION ``min``/``max`` equal to the float32 data, unit
    normals, indices below the vertex count and never the restart value, whole triangles.
    Returns the document.
    """
    raw = path.read_bytes()
    blobs = []
    if raw[:4] == b"glTF":
        magic, version, length = struct.unpack_from("<4sII", raw)
        assert version == 2 and length == len(raw)
        size, kind = struct.unpack_from("<II", raw, 12)
        assert kind == 0x4E4F534A and size % 4 == 0
        text = raw[20:20 + size]
        assert text == text.rstrip(b" ") + b" " * (len(text) - len(text.rstrip(b" ")))
        document = json.loads(text)
        offset = 20 + size
        if offset < len(raw):
            bin_size, bin_kind = struct.unpack_from("<II", raw, offset)
            assert bin_kind == 0x004E4942 and bin_size % 4 == 0 and offset + 8 + bin_size == len(raw)
            blob = raw[offset + 8:]
            declared = document["buffers"][0]["byteLength"]
            assert "uri" not in document["buffers"][0] and declared <= bin_size <= declared + 3
            assert set(blob[declared:]) <= {0}
            blobs.append(blob[:declared])
    else:
        document = json.loads(raw)
        for buffer in document.get("buffers", []):
            uri = buffer["uri"]
            data = (base64.b64decode(uri.split(",", 1)[1]) if uri.startswith("data:")
                    else (path.parent / uri.replace("%20", " ")).read_bytes())
            assert len(data) == buffer["byteLength"]
            blobs.append(data)
    assert document["asset"]["version"] == "2.0"
    views = document.get("bufferViews", [])
    for view in views:
        assert view["byteOffset"] + view["byteLength"] <= len(blobs[view["buffer"]])
        assert view["byteOffset"] % 4 == 0
    usage = {}
    for mesh in document.get("meshes", []):
        for primitive in mesh["primitives"]:
            counts = set()
            for semantic, index in primitive["attributes"].items():
                usage[index] = semantic
                counts.add(document["accessors"][index]["count"])
            assert len(counts) == 1
            if "indices" in primitive:
                usage[primitive["indices"]] = "INDICES"
    data = {}
    for index, accessor in enumerate(document.get("accessors", [])):
        semantic = usage[index]
        component, kind, count = accessor["componentType"], accessor["type"], accessor["count"]
        assert count >= 1
        dtype = np.dtype(DTYPES[component])
        width = WIDTH[kind]
        view = views[accessor["bufferView"]]
        offset = accessor.get("byteOffset", 0)
        element = dtype.itemsize * width
        stride = view.get("byteStride", element)
        assert offset % dtype.itemsize == 0 and (view["byteOffset"] + offset) % dtype.itemsize == 0
        assert offset + stride * (count - 1) + element <= view["byteLength"]
        if semantic == "INDICES":
            assert kind == "SCALAR" and component in (UBYTE, USHORT, UINT)
            assert view.get("target") == ELEMENT_ARRAY_BUFFER and "byteStride" not in view
        else:
            assert component != UINT
            assert view.get("target") == ARRAY_BUFFER
            assert offset % 4 == 0 and stride % 4 == 0 and 4 <= stride <= 252
        allowed = {"POSITION": {(FLOAT, "VEC3")}, "NORMAL": {(FLOAT, "VEC3")}, "TANGENT": {(FLOAT, "VEC4")},
                   "TEXCOORD_0": {(FLOAT, "VEC2"), (UBYTE, "VEC2"), (USHORT, "VEC2")},
                   "COLOR_0": {(c, k) for c in (FLOAT, UBYTE, USHORT) for k in ("VEC3", "VEC4")}}
        if semantic in allowed:
            assert (component, kind) in allowed[semantic], (semantic, component, kind)
            if component != FLOAT:
                assert accessor.get("normalized") is True
        blob = blobs[view["buffer"]]
        values = np.ndarray((count, width), dtype, buffer=blob, offset=view["byteOffset"] + offset,
                            strides=(stride, dtype.itemsize))
        data[index] = values
        if semantic == "POSITION":
            assert accessor["min"] == values.min(axis=0).astype(np.float64).tolist()
            assert accessor["max"] == values.max(axis=0).astype(np.float64).tolist()
        if semantic == "NORMAL":
            assert np.allclose(np.linalg.norm(values, axis=1), 1.0, atol=1e-6)
    for mesh in document.get("meshes", []):
        for primitive in mesh["primitives"]:
            n_vertices = document["accessors"][primitive["attributes"]["POSITION"]]["count"]
            if "indices" in primitive:
                indices = data[primitive["indices"]]
                restart = np.iinfo(indices.dtype).max
                assert indices.max() < n_vertices and not np.any(indices == restart)
                assert primitive.get("mode", 4) != 4 or len(indices) % 3 == 0
    return document


def decorated_triangles(name: str = "spot") -> Mesh:
    """A bundled mesh, triangulated, with float32-exact positions and attributes glTF holds."""
    mesh = mf.data.load(name).triangulate()
    rng = np.random.default_rng(3)
    v = mesh.n_vertices
    normals = rng.normal(size=(v, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    vertex = {"normal": normals, "color": rng.integers(0, 256, (v, 3)).astype(np.uint8),
              "temperature": rng.random(v).astype(np.float32),
              "tangent": np.concatenate([normals, np.ones((v, 1), np.float32)], axis=1)}
    if "normal" in mesh.corner_attributes:  # the mesh's own corner normals stay
        del vertex["normal"]
    corner = {}
    for key, values in mesh.corner_attributes.items():  # uv on a 2^-16 grid: 1 - v is exact in float32 too
        corner[key] = np.round(values * 2**16) / 2**16 if key == "uv" else values.astype(np.float32)
    return Mesh(mesh.vertices.astype(np.float32).astype(np.float64), mesh.faces, vertex_attributes=vertex,
                corner_attributes=corner)


@pytest.mark.parametrize("name", ["model.glb", "model.gltf", "embedded.gltf"])
def test_written_files_pass_the_validator_checks(tmp_path, name):
    mesh = decorated_triangles()
    save(mesh, tmp_path / name, binary=not name.startswith("embedded"))
    document = validate(tmp_path / name)
    attributes = document["meshes"][0]["primitives"][0]["attributes"]
    assert set(attributes) == {"POSITION", "NORMAL", "COLOR_0", "_temperature", "TANGENT", "TEXCOORD_0"}
    assert len(document["bufferViews"]) == len(document["accessors"]) + 1  # + the map of split seams
    if name == "model.gltf":
        assert (tmp_path / "model.bin").exists()


def test_rgb_bytes_get_a_padded_stride_and_large_meshes_uint32_indices(tmp_path):
    mesh = mf.shapes.icosphere(7)  # 163842 vertices: past uint16
    mesh = mesh.copy_with(vertex_attributes={"color": np.zeros((mesh.n_vertices, 3), np.uint8)})
    save(mesh, tmp_path / "big.glb")
    document = validate(tmp_path / "big.glb")
    primitive = document["meshes"][0]["primitives"][0]
    assert document["accessors"][primitive["indices"]]["componentType"] == UINT
    color = document["accessors"][primitive["attributes"]["COLOR_0"]]
    assert document["bufferViews"][color["bufferView"]]["byteStride"] == 4


@pytest.mark.parametrize("name", mf.data.names())
def test_mesh_to_glb_to_mesh_is_exact_for_float32_data(tmp_path, name):
    mesh = decorated_triangles(name)
    save(mesh, tmp_path / "out.glb")
    back = load(tmp_path / "out.glb")
    assert back.vertices.tobytes() == mesh.vertices.tobytes()
    assert np.array_equal(back.face_indices, mesh.face_indices)
    for table in ("vertex_attributes", "corner_attributes"):
        original, loaded = getattr(mesh, table), getattr(back, table)
        assert set(original) == set(loaded)
        for key in original:
            assert loaded[key].dtype == original[key].dtype and loaded[key].tobytes() == original[key].tobytes(), key


def test_float64_data_is_rounded_to_the_nearest_float32(tmp_path):
    mesh = mf.shapes.torus()
    mesh = mesh.copy_with(vertex_attributes={"normal": mesh.vertices / 3.0})
    save(mesh, tmp_path / "torus.glb")
    back = load(tmp_path / "torus.glb")
    assert np.array_equal(back.vertices, mesh.vertices.astype(np.float32))
    assert np.array_equal(back.vertex_attributes["normal"], (mesh.vertices / 3.0).astype(np.float32))


def test_gltf_to_mesh_to_gltf_keeps_every_stored_value(tmp_path):
    doc = Gltf()
    uv = np.random.default_rng(0).random((8, 2)).astype(np.float32)
    colors = np.arange(24, dtype=np.uint8).reshape(8, 3)
    padded = np.zeros((8, 4), np.uint8)
    padded[:, :3] = colors
    color = doc.accessor(doc.view(padded.tobytes(), ARRAY_BUFFER, stride=4), UBYTE, "VEC3", 8, normalized=True)
    doc.node(mesh=doc.mesh(doc.cube(TEXCOORD_0=doc.array(uv), COLOR_0=color)))
    first = load(doc.write(tmp_path, "first.glb"))
    save(first, tmp_path / "second.glb")
    document = validate(tmp_path / "second.glb")
    raw = (tmp_path / "second.glb").read_bytes()
    blob = raw[28 + struct.unpack_from("<I", raw, 12)[0]:]
    attributes = document["meshes"][0]["primitives"][0]["attributes"]

    def stored(index, width, dtype):
        accessor = document["accessors"][index]
        view = document["bufferViews"][accessor["bufferView"]]
        stride = view.get("byteStride", np.dtype(dtype).itemsize * width)
        return np.ndarray((accessor["count"], width), dtype, buffer=blob, offset=view["byteOffset"],
                          strides=(stride, np.dtype(dtype).itemsize))

    assert np.array_equal(stored(attributes["TEXCOORD_0"], 2, "<f4"), uv)  # the flip undone exactly
    assert np.array_equal(stored(attributes["COLOR_0"], 3, "<u1"), colors)
    assert np.array_equal(stored(attributes["POSITION"], 3, "<f4"), CUBE_VERTICES)


def test_polygons_and_text_glb_are_refused(tmp_path):
    with pytest.raises(MeshIOError, match="triangulate"):
        save(mf.data.load("spot"), tmp_path / "spot.glb")
    with pytest.raises(MeshIOError, match="binary container"):
        save(mf.shapes.tetrahedron(), tmp_path / "t.glb", binary=False)
    assert not list(tmp_path.iterdir())


def test_empty_and_faceless_meshes_write_valid_files(tmp_path):
    save(Mesh(np.zeros((0, 3))), tmp_path / "empty.glb")
    assert load(tmp_path / "empty.glb").n_vertices == 0
    save(Mesh(np.eye(3)), tmp_path / "points.glb")
    validate(tmp_path / "points.glb")
    assert load_with_report(tmp_path / "points.glb")[1]["skipped_primitives"] == {"POINTS": 1}


def test_files_written_by_meshforge_load_in_trimesh(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    mesh = decorated_triangles("spot_control")
    save(mesh, tmp_path / "spot.glb")
    scene = trimesh.load(tmp_path / "spot.glb", process=False)
    (loaded,) = scene.geometry.values()  # trimesh sees the seams split onto vertex copies
    assert len(loaded.faces) == mesh.n_faces
    corners = loaded.vertices[loaded.faces]
    assert np.array_equal(corners, mesh.vertices[mesh.faces])  # every triangle at its place
    assert np.allclose(loaded.vertex_normals[loaded.faces], mesh.vertex_attributes["normal"][mesh.faces], atol=1e-6)
    assert np.allclose(loaded.visual.uv[loaded.faces].reshape(-1, 2), mesh.corner_attributes["uv"], atol=1e-6)
    colored = mf.shapes.icosphere(2)  # trimesh keeps one visual: colours where there are no uv
    colors = np.random.default_rng(0).integers(0, 256, (colored.n_vertices, 4)).astype(np.uint8)
    save(colored.copy_with(vertex_attributes={"color": colors}), tmp_path / "colored.glb")
    (sphere,) = trimesh.load(tmp_path / "colored.glb", process=False).geometry.values()
    assert np.array_equal(sphere.visual.vertex_colors, colors)


def test_files_written_by_trimesh_load_in_meshforge(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(1, 2, 3))
    box.export(tmp_path / "box.glb")
    mesh = load(tmp_path / "box.glb")
    assert np.array_equal(mesh.vertices, box.vertices.astype(np.float32))
    assert np.array_equal(mesh.faces, box.faces)
    assert mesh.volume == pytest.approx(6.0, rel=1e-6)
