"""glTF 2.0 (``.gltf`` with its buffers, and binary ``.glb``): triangle meshes in, triangle meshes out.

Reading takes every triangle primitive (``TRIANGLES``, ``TRIANGLE_STRIP``, ``TRIANGLE_FAN``)
of every mesh node of the scene, with the node transforms applied (world matrix = the product
of the ``matrix`` or ``translation · rotation · scale`` of the node and its ancestors), and
joins them into one :class:`~meshforge.Mesh`; :func:`load_parts` keeps them apart, with or
without their transforms.  Accessors of every component type are read — interleaved buffer
views (``byteStride``), sparse accessors, data-URI and external buffers, quantized attributes
(``KHR_mesh_quantization``) — and checked against the buffers they point into, so a bad file
is a :class:`~meshforge.errors.MeshIOError` naming the accessor, never a crash.  Draco- and
meshopt-compressed data (``KHR_draco_mesh_compression``, ``EXT_meshopt_compression``) are
refused with an error naming the extension.

Attributes: ``POSITION`` → positions (float64), ``NORMAL`` → ``"normal"``, ``TEXCOORD_0`` →
``"uv"`` (``TEXCOORD_n`` → ``"uv<n>"``), ``COLOR_0`` → ``"color"`` (``COLOR_n`` →
``"color<n>"``), ``TANGENT`` → ``"tangent"``, ``JOINTS_n`` / ``WEIGHTS_n`` → ``"joints<n>"`` /
``"weights<n>"``, application attributes ``_NAME`` → ``"NAME"``; the file's component type is
kept (normalized uint8 colours stay uint8), except texture coordinates: glTF puts their origin
at the top left of the image, OBJ and PLY at the bottom left, so ``v`` is flipped (``1 - v``,
exact in float64) on reading and writing.

Writing gives one mesh, one primitive: positions as float32 with their exact ``min``/``max``,
the attributes above, indices as uint16 when every index fits (else uint32), every view aligned
to 4 bytes and tagged with its target.  glTF stores float32 only: positions and float64
attributes are rounded to the nearest float32 (a mesh read from glTF writes back bit-identical).
glTF holds triangles and per-vertex data: polygons raise :class:`MeshIOError` (triangulate
first, as for STL), and corner attributes are split onto copies of their vertices, with the map
back (``source_vertex``) kept in the primitive's ``extras`` so that meshforge welds the copies
again on reading.  Face attributes have no place in glTF and are not written.
"""

from __future__ import annotations

import base64
import json
import os
import struct
import urllib.parse
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import MeshIOError, ParameterError
from ..mesh import Mesh
from ._files import atomic_write, make_mesh, read_file

__all__ = ["read_gltf", "write_gltf", "load_parts", "GltfPart"]

Array = npt.NDArray[Any]
Json = dict[str, Any]

GLB_MAGIC = b"glTF"
_JSON_CHUNK = 0x4E4F534A
_BIN_CHUNK = 0x004E4942
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
COMPONENT_TYPES: dict[int, np.dtype[Any]] = {
    5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
    5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4"),
}
_COMPONENT_OF = {v: k for k, v in COMPONENT_TYPES.items()}
COMPONENT_COUNTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_TYPE_OF = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}
_NORMALIZE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_MODES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES", 5: "TRIANGLE_STRIP",
          6: "TRIANGLE_FAN"}
_COMPRESSION = {"KHR_draco_mesh_compression": "Draco", "EXT_meshopt_compression": "meshopt",
                "KHR_meshopt_compression": "meshopt"}
_GENERATOR = "meshforge"


@dataclass(frozen=True)
class GltfPart:
    """One primitive of one mesh node of a glTF scene.

    ``mesh`` is in world coordinates with ``matrix`` the identity when the transforms were
    applied, else in the primitive's own coordinates with ``matrix`` its node's world matrix
    (4 x 4, column vectors: ``world = matrix @ [x, y, z, 1]``).
    """

    mesh: Mesh
    matrix: Array
    node: int | None
    node_name: str | None
    mesh_index: int
    mesh_name: str | None
    primitive: int
    dropped: tuple[str, ...] = field(default=())


# ----------------------------------------------------------------------------------- reading


def read_gltf(path: str | os.PathLike[str], buf: npt.NDArray[np.uint8]) -> tuple[Mesh, dict[str, Any]]:
    """Read a ``.gltf`` / ``.glb`` file (given as its bytes ``buf``) as one mesh and a report.

    The parts of :func:`load_parts` (transforms applied) are joined in scene order; a vertex
    attribute that not every part has (or has with another dtype or width) is dropped and
    listed in the report's ``"dropped"``.  With more than one part, face attribute
    ``"primitive"`` (int32) numbers the part each face comes from.  The report has
    ``"format"``, ``"binary"`` (GLB), ``"vertices"``, ``"faces"``, ``"parts"``,
    ``"skipped_primitives"`` (mode name → count: points and lines), ``"extensions_used"``,
    ``"generator"`` and ``"dropped"``.
    """
    document = _Document(path, buf)
    parts, skipped = document.parts(apply_transforms=True)
    dropped: list[str] = [entry for part in parts for entry in part.dropped]
    if not parts:
        mesh = Mesh(np.zeros((0, 3)))
    elif len(parts) == 1:
        mesh = parts[0].mesh
    else:
        mesh = _join([part.mesh for part in parts], dropped, path)
    report: dict[str, Any] = {
        "format": "gltf", "binary": document.binary, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
        "parts": len(parts), "skipped_primitives": skipped,
        "extensions_used": list(document.json.get("extensionsUsed", [])),
        "generator": document.json.get("asset", {}).get("generator"), "dropped": sorted(set(dropped)),
    }
    return mesh, report


def load_parts(path: str | os.PathLike[str], *, apply_transforms: bool = True) -> list[GltfPart]:
    """Every triangle primitive of every mesh node of a glTF file's scene, as separate meshes.

    Parameters
    ----------
    path : str or path
        A ``.gltf`` or ``.glb`` file.
    apply_transforms : bool, default True
        True: each mesh in world coordinates (``part.matrix`` is the identity); False: in its
        primitive's own coordinates, with its node's world matrix in ``part.matrix``.

    The scene is ``scene`` (else the first); a file without scenes gives every mesh once with
    the identity.  A mesh used by several nodes gives one part per node.  Points and lines
    primitives are skipped.
    """
    if not isinstance(apply_transforms, bool):
        raise ParameterError(f"apply_transforms must be True or False, got {apply_transforms!r}")
    return _Document(path, read_file(path)).parts(apply_transforms=apply_transforms)[0]


class _Document:
    """A parsed glTF file: the JSON, its buffers (loaded on first use) and typed accessor reads."""

    def __init__(self, path: str | os.PathLike[str], buf: npt.NDArray[np.uint8]):
        self.path = path
        self.folder = Path(path).parent
        self.binary = bytes(buf[:4]) == GLB_MAGIC
        self.bin_chunk: npt.NDArray[np.uint8] | None = None
        self.json = self._parse(buf)
        self.buffers: dict[int, npt.NDArray[np.uint8]] = {}
        asset = self.json.get("asset")
        if not isinstance(asset, dict) or not str(asset.get("version", "")).startswith("2."):
            version = asset.get("version") if isinstance(asset, dict) else None
            raise MeshIOError(path, f"not a glTF 2.0 file (asset.version is {version!r})")
        for name in self.json.get("extensionsRequired", []):
            if name in _COMPRESSION:
                self._refuse(name)

    # -------------------------------------------------------------- container and buffers
    def _parse(self, buf: npt.NDArray[np.uint8]) -> Json:
        if not self.binary:
            text = bytes(buf)
            try:
                document = json.loads(text.decode("utf-8-sig"))
            except (UnicodeDecodeError, ValueError) as error:
                raise MeshIOError(self.path, f"not valid glTF JSON: {error}") from None
            return self._object(document, "the file")
        if len(buf) < 20:
            raise MeshIOError(self.path, "GLB file shorter than its 12-byte header and first chunk header", offset=0)
        _, version, length = struct.unpack_from("<4sII", bytes(buf[:12]))
        if version != 2:
            raise MeshIOError(self.path, f"GLB container version {version}; glTF 2.0 needs version 2", offset=4)
        if length > len(buf):
            raise MeshIOError(self.path, f"GLB header says {length} bytes but the file has {len(buf)}", offset=8)
        offset, document = 12, None
        while offset + 8 <= length:
            size, kind = struct.unpack_from("<II", bytes(buf[offset:offset + 8]))
            start = offset + 8
            if start + size > length:
                raise MeshIOError(self.path, f"GLB chunk of {size} bytes runs past the end of the file", offset=offset)
            if kind == _JSON_CHUNK and document is None:
                try:
                    document = json.loads(bytes(buf[start:start + size]).decode("utf-8"))
                except (UnicodeDecodeError, ValueError) as error:
                    raise MeshIOError(self.path, f"GLB JSON chunk is not valid JSON: {error}", offset=start) from None
            elif kind == _BIN_CHUNK and self.bin_chunk is None:
                self.bin_chunk = buf[start:start + size]
            offset = start + size + (-size % 4)
        if document is None:
            raise MeshIOError(self.path, "GLB file has no JSON chunk", offset=12)
        return self._object(document, "the JSON chunk")

    def _object(self, value: Any, what: str) -> Json:
        if not isinstance(value, dict):
            raise MeshIOError(self.path, f"{what} is not a JSON object")
        return value

    def _refuse(self, extension: str) -> None:
        raise MeshIOError(
            self.path, f"uses {extension} ({_COMPRESSION[extension]}-compressed data), which meshforge does not "
            "decode; decompress it first (for example with glTF-Transform's copy command)")

    def _item(self, kind: str, index: Any) -> Json:
        items = self.json.get(kind)
        if not isinstance(index, int) or isinstance(index, bool) or not isinstance(items, list) \
                or not 0 <= index < len(items) or not isinstance(items[index], dict):
            count = len(items) if isinstance(items, list) else 0
            raise MeshIOError(self.path, f"refers to {kind}[{index!r}] but the file has {count} {kind}")
        item: Json = items[index]
        return item

    def buffer(self, index: int) -> npt.NDArray[np.uint8]:
        if index in self.buffers:
            return self.buffers[index]
        spec = self._item("buffers", index)
        uri = spec.get("uri")
        length = spec.get("byteLength")
        if not isinstance(length, int) or length < 0:
            raise MeshIOError(self.path, f"buffers[{index}] has no valid byteLength")
        if uri is None:
            if index != 0 or self.bin_chunk is None:
                marker = spec.get("extensions", {})
                if any(name in marker for name in _COMPRESSION):
                    self._refuse(next(name for name in _COMPRESSION if name in marker))
                raise MeshIOError(self.path, f"buffers[{index}] has no uri and is not the GLB binary chunk")
            data = self.bin_chunk
        elif isinstance(uri, str) and uri.startswith("data:"):
            header, _, payload = uri.partition(",")
            if not header.endswith(";base64"):
                raise MeshIOError(self.path, f"buffers[{index}]: only base64 data URIs are supported")
            try:
                data = np.frombuffer(base64.b64decode(payload, validate=True), dtype=np.uint8)
            except ValueError as error:
                raise MeshIOError(self.path, f"buffers[{index}]: bad base64 data URI ({error})") from None
        elif isinstance(uri, str):
            if "://" in uri:
                raise MeshIOError(self.path, f"buffers[{index}] refers to {uri!r}; only local files are read")
            data = read_file(self.folder / urllib.parse.unquote(uri))
        else:
            raise MeshIOError(self.path, f"buffers[{index}] has a uri that is not a string")
        if len(data) < length:
            raise MeshIOError(self.path, f"buffers[{index}] declares {length} bytes but holds {len(data)}")
        self.buffers[index] = data[:length]
        return self.buffers[index]

    def view(self, index: int) -> tuple[npt.NDArray[np.uint8], int | None]:
        """The bytes of bufferViews[index] and its byteStride."""
        spec = self._item("bufferViews", index)
        if any(name in spec.get("extensions", {}) for name in _COMPRESSION) and \
                self._item("buffers", spec.get("buffer")).get("uri") is None:
            self._refuse(next(name for name in _COMPRESSION if name in spec["extensions"]))
        data = self.buffer(spec.get("buffer"))  # type: ignore[arg-type]
        offset, length = spec.get("byteOffset", 0), spec.get("byteLength")
        if not isinstance(offset, int) or not isinstance(length, int) or offset < 0 or length < 0 \
                or offset + length > len(data):
            raise MeshIOError(self.path, f"bufferViews[{index}] (byteOffset {offset}, byteLength {length}) lies "
                                         f"outside its buffer of {len(data)} bytes")
        stride = spec.get("byteStride")
        if stride is not None and (not isinstance(stride, int) or not 4 <= stride <= 252):
            raise MeshIOError(self.path, f"bufferViews[{index}] has byteStride {stride!r}; glTF allows 4 to 252")
        return data[offset:offset + length], stride

    # -------------------------------------------------------------- accessors
    def accessor(self, index: int) -> tuple[Array, Json]:
        """The elements of accessors[index] as a (count, components) array of its component type."""
        spec = self._item("accessors", index)
        what = f"accessors[{index}]"
        dtype = COMPONENT_TYPES.get(spec.get("componentType"))  # type: ignore[arg-type]
        width = COMPONENT_COUNTS.get(spec.get("type"))  # type: ignore[arg-type]
        count = spec.get("count")
        if dtype is None or width is None or not isinstance(count, int) or count < 0:
            raise MeshIOError(self.path, f"{what} has componentType {spec.get('componentType')!r}, type "
                                         f"{spec.get('type')!r}, count {count!r}: not a valid accessor")
        element = dtype.itemsize * width
        if "bufferView" in spec:
            data, stride = self.view(spec["bufferView"])
            offset = spec.get("byteOffset", 0)
            step = stride or element
            if not isinstance(offset, int) or offset < 0 or (count and offset + step * (count - 1) + element > len(data)):
                raise MeshIOError(self.path, f"{what}: {count} elements of {element} bytes every {step} bytes from "
                                             f"byte {offset} run past its bufferView of {len(data)} bytes")
            if offset % dtype.itemsize or step % dtype.itemsize:
                raise MeshIOError(self.path, f"{what} is not aligned to its {dtype.itemsize}-byte components")
            values = np.ndarray((count, width), dtype=dtype, buffer=data, offset=offset,
                                strides=(step, dtype.itemsize)) if count else np.zeros((0, width), dtype)
        else:
            values = np.zeros((count, width), dtype)
        sparse = spec.get("sparse")
        if sparse is not None:
            values = self._sparse(values, sparse, what)
        return values, spec

    def _sparse(self, base: Array, sparse: Any, what: str) -> Array:
        if not isinstance(sparse, dict) or not isinstance(sparse.get("indices"), dict) \
                or not isinstance(sparse.get("values"), dict):
            raise MeshIOError(self.path, f"{what}.sparse needs count, indices and values")
        n = sparse.get("count")
        indices_spec, values_spec = sparse["indices"], sparse["values"]
        index_type = COMPONENT_TYPES.get(indices_spec.get("componentType"))
        if not isinstance(n, int) or n < 1 or index_type is None or index_type.kind != "u":
            raise MeshIOError(self.path, f"{what}.sparse has count {n!r} and index componentType "
                                         f"{indices_spec.get('componentType')!r}")
        positions = self._packed(indices_spec, index_type, n, 1, f"{what}.sparse.indices")[:, 0].astype(np.int64)
        replacement = self._packed(values_spec, base.dtype, n, base.shape[1], f"{what}.sparse.values")
        if np.any(positions >= len(base)) or np.any(np.diff(positions) <= 0):
            raise MeshIOError(self.path, f"{what}.sparse.indices must increase strictly and stay below "
                                         f"count {len(base)}")
        values = np.array(base, copy=True)
        values[positions] = replacement
        return values

    def _packed(self, spec: Json, dtype: np.dtype[Any], count: int, width: int, what: str) -> Array:
        data, _ = self.view(spec.get("bufferView"))  # type: ignore[arg-type]
        offset = spec.get("byteOffset", 0)
        size = dtype.itemsize * width * count
        if not isinstance(offset, int) or offset < 0 or offset + size > len(data) or offset % dtype.itemsize:
            raise MeshIOError(self.path, f"{what}: {size} bytes from byte {offset} do not fit its bufferView "
                                         f"of {len(data)} bytes (or are misaligned)")
        return np.ndarray((count, width), dtype=dtype, buffer=data, offset=offset)

    # -------------------------------------------------------------- scene
    def parts(self, *, apply_transforms: bool) -> tuple[list[GltfPart], dict[str, int]]:
        skipped: dict[str, int] = {}
        result: list[GltfPart] = []
        for world, mesh_index, node_index, node in self._mesh_nodes():
            spec = self._item("meshes", mesh_index)
            primitives = spec.get("primitives")
            if not isinstance(primitives, list):
                raise MeshIOError(self.path, f"meshes[{mesh_index}] has no primitives list")
            for number, primitive in enumerate(primitives):
                if not isinstance(primitive, dict):
                    raise MeshIOError(self.path, f"meshes[{mesh_index}].primitives[{number}] is not an object")
                mode = primitive.get("mode", 4)
                if mode not in (4, 5, 6):
                    name = _MODES.get(mode, str(mode))
                    skipped[name] = skipped.get(name, 0) + 1
                    continue
                mesh, dropped = self._primitive(primitive, f"meshes[{mesh_index}].primitives[{number}]")
                if apply_transforms:
                    mesh = transform(mesh, world)
                result.append(GltfPart(
                    mesh=mesh, matrix=np.eye(4) if apply_transforms else world,
                    node=node_index, node_name=node.get("name") if node is not None else None,
                    mesh_index=mesh_index, mesh_name=spec.get("name"), primitive=number, dropped=tuple(dropped)))
        return result, skipped

    def _mesh_nodes(self) -> Iterator[tuple[Array, Any, int | None, Json | None]]:
        """(world matrix, mesh index, node index, node) for every node with a mesh, depth first."""
        scenes = self.json.get("scenes")
        nodes = self.json.get("nodes", [])
        if not scenes:
            if nodes:
                children = {c for n in nodes if isinstance(n, dict) for c in n.get("children", [])}
                roots = [i for i in range(len(nodes)) if i not in children]
            else:
                for index in range(len(self.json.get("meshes", []))):
                    yield np.eye(4), index, None, None
                return
        else:
            scene = self._item("scenes", self.json.get("scene", 0))
            roots = scene.get("nodes", [])
        stack = [(root, np.eye(4)) for root in reversed(roots)]
        seen: set[int] = set()
        while stack:
            index, parent = stack.pop()
            if index in seen:
                raise MeshIOError(self.path, f"nodes[{index}] is reached twice: the node hierarchy is not a tree")
            seen.add(index)
            node = self._item("nodes", index)
            world = parent @ self._local_matrix(node, index)
            if "mesh" in node:
                yield world, node["mesh"], index, node
            stack.extend((child, world) for child in reversed(node.get("children", [])))

    def _local_matrix(self, node: Json, index: int) -> Array:
        try:
            if "matrix" in node:
                values = np.array(node["matrix"], dtype=np.float64)
                if values.shape != (16,):
                    raise ValueError("matrix needs 16 numbers")
                return values.reshape(4, 4).T  # column-major in the file
            translation = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
            x, y, z, w = np.array(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64)
            scale = np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
            if translation.shape != (3,) or scale.shape != (3,):
                raise ValueError("translation and scale need 3 numbers")
        except (TypeError, ValueError) as error:
            raise MeshIOError(self.path, f"nodes[{index}] has a bad transform: {error}") from None
        rotation = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        matrix = np.eye(4)
        matrix[:3, :3] = rotation * scale  # R · S: scale the columns
        matrix[:3, 3] = translation
        return matrix

    # -------------------------------------------------------------- primitives
    def _primitive(self, primitive: Json, what: str) -> tuple[Mesh, list[str]]:
        extensions = primitive.get("extensions", {})
        attributes = primitive.get("attributes")
        if not isinstance(attributes, dict) or "POSITION" not in attributes:
            raise MeshIOError(self.path, f"{what} has no POSITION attribute")
        for name in _COMPRESSION:  # an optional compression must come with uncompressed data
            if name in extensions and "bufferView" not in self._item("accessors", attributes["POSITION"]):
                self._refuse(name)
        positions, spec = self.accessor(attributes["POSITION"])
        if positions.shape[1] != 3:
            raise MeshIOError(self.path, f"{what}: POSITION must be VEC3, got {spec.get('type')}")
        n_vertices = len(positions)
        vertices = _as_float(positions, spec)
        vertex: dict[str, Array] = {}
        dropped: list[str] = []
        for semantic, index in attributes.items():
            if semantic == "POSITION":
                continue
            values, spec = self.accessor(index)
            if len(values) != n_vertices:
                raise MeshIOError(self.path, f"{what}: attribute {semantic} has {len(values)} elements but "
                                             f"POSITION has {n_vertices}")
            key = _attribute_name(semantic)
            if key is None:
                dropped.append(f"attribute {semantic}")
                continue
            vertex[key] = _attribute_values(semantic, values, spec)
        triangles = self._triangles(primitive, n_vertices, what)
        mesh = make_mesh(self.path, vertices, triangles, vertex_attributes=vertex)
        return self._welded(mesh, primitive, what), dropped

    def _triangles(self, primitive: Json, n_vertices: int, what: str) -> Array:
        if "indices" in primitive:
            values, spec = self.accessor(primitive["indices"])
            if values.shape[1] != 1 or values.dtype.kind != "u":
                raise MeshIOError(self.path, f"{what}: indices must be unsigned SCALAR, got {spec.get('type')} of "
                                             f"componentType {spec.get('componentType')}")
            indices = values[:, 0]
            if len(indices) and int(indices.max()) >= n_vertices:
                raise MeshIOError(self.path, f"{what}: index {int(indices.max())} refers past the {n_vertices} "
                                             "vertices")
        else:
            indices = np.arange(n_vertices, dtype=np.uint32)
        mode = primitive.get("mode", 4)
        if mode == 4:
            if len(indices) % 3:
                raise MeshIOError(self.path, f"{what}: {len(indices)} indices are not a whole number of triangles")
            return indices.reshape(-1, 3)
        count = max(len(indices) - 2, 0)
        i = np.arange(count)
        if mode == 5:  # strip: triangle i is (i, i+1+i%2, i+2-i%2)
            odd = i % 2
            return np.stack([indices[i], indices[i + 1 + odd], indices[i + 2 - odd]], axis=1)
        first = np.full(count, indices[0] if len(indices) else 0, indices.dtype)
        return np.stack([indices[i + 1], indices[i + 2], first], axis=1)  # fan: (i+1, i+2, 0)

    def _welded(self, mesh: Mesh, primitive: Json, what: str) -> Mesh:
        """The corner attributes meshforge split onto vertex copies when it wrote the file, welded back."""
        extras = primitive.get("extras")
        record = extras.get(_GENERATOR) if isinstance(extras, dict) else None
        if not isinstance(record, dict) or not isinstance(record.get("source_vertex"), int):
            return mesh
        from ..interop.layout import weld_corners

        data, _ = self.view(record["source_vertex"])
        if len(data) != 4 * mesh.n_vertices:
            return mesh
        names = [str(n) for n in record.get("corner_attributes", []) if isinstance(n, str)]
        welded = weld_corners(mesh, np.frombuffer(data.tobytes(), dtype="<u4"), names)
        return mesh if welded is None else welded


def _as_float(values: Array, spec: Json) -> Array:
    """Accessor values as floats: float32 data as they are, integers as float64, dequantized
    (``normalized``) as the specification says."""
    if values.dtype.kind == "f":
        return values
    if not spec.get("normalized", False):
        return values.astype(np.float64)
    scaled: Array = values.astype(np.float64) / _NORMALIZE[int(spec["componentType"])]
    return np.maximum(scaled, -1.0)


def _attribute_name(semantic: str) -> str | None:
    if semantic.startswith("_"):
        return semantic[1:] or None
    base, _, number = semantic.rpartition("_")
    if semantic in ("NORMAL", "TANGENT"):
        return semantic.lower()
    if base in ("TEXCOORD", "COLOR") and number.isdigit():
        stem = "uv" if base == "TEXCOORD" else "color"
        return stem if number == "0" else f"{stem}{int(number)}"
    if base in ("JOINTS", "WEIGHTS") and number.isdigit():
        return f"{base.lower()}{int(number)}"
    return None


def _attribute_values(semantic: str, values: Array, spec: Json) -> Array:
    width = values.shape[1]
    if semantic.startswith("TEXCOORD_"):
        uv = _as_float(values, spec).astype(np.float64)
        uv[:, 1] = 1.0 - uv[:, 1]  # glTF's origin is the image's top left
        return uv
    if semantic in ("NORMAL", "TANGENT") and values.dtype.kind != "f":
        values = _as_float(values, spec).astype(np.float32)
    kept: Array = np.ascontiguousarray(values)
    return kept[:, 0] if width == 1 else kept


def transform(mesh: Mesh, matrix: npt.ArrayLike) -> Mesh:
    """``mesh`` moved by the 4 x 4 ``matrix``: positions, normals and tangents, face order kept upright.

    Positions ``p' = M p``, normals by the inverse transpose (the cofactor matrix, so a singular
    matrix — a node scaled to zero — still gives a result), tangents' xyz by ``M``, both
    renormalized (:func:`meshforge.warps.apply_point_map`).  A mirroring matrix (negative
    determinant) also reverses every face, as glTF renderers do, so faces keep facing outwards.
    The identity returns ``mesh`` itself (bit-identical).
    """
    from ..warps import apply_point_map

    m = np.asarray(matrix, dtype=np.float64)
    if np.array_equal(m, np.eye(4)):
        return mesh
    linear, offset = m[:3, :3], m[:3, 3]

    def point_map(points: Array, jacobian: bool) -> tuple[Array, Array | None]:
        return points @ linear.T + offset, (np.broadcast_to(linear, (len(points), 3, 3)) if jacobian else None)

    return apply_point_map(mesh, point_map, reverses=bool(np.linalg.det(linear) < 0))


def _join(meshes: list[Mesh], dropped: list[str], path: str | os.PathLike[str]) -> Mesh:
    """The meshes side by side, with the attributes every one has alike and face attribute ``primitive``."""
    def common(kind: str) -> dict[str, Array]:
        tables = [getattr(m, kind) for m in meshes]
        names = set(tables[0]).union(*tables[1:])
        joined = {}
        for name in sorted(names):
            arrays = [t.get(name) for t in tables]
            if any(a is None for a in arrays) or len({(a.dtype, a.shape[1:]) for a in arrays}) != 1:
                dropped.append(f"{kind.split('_')[0]} attribute {name!r} (not in every part alike)")
                continue
            joined[name] = np.concatenate(arrays)
        return joined

    shift = np.cumsum([0] + [m.n_vertices for m in meshes[:-1]])
    faces = np.concatenate([m.faces.astype(np.int64) + s for m, s in zip(meshes, shift)]) if meshes else None
    part = np.repeat(np.arange(len(meshes), dtype=np.int32), [m.n_faces for m in meshes])
    return make_mesh(path, np.concatenate([m.vertices for m in meshes]) if meshes else np.zeros((0, 3)), faces,
                     vertex_attributes=common("vertex_attributes"),
                     face_attributes={**common("face_attributes"), "primitive": part},
                     corner_attributes=common("corner_attributes"))


# ----------------------------------------------------------------------------------- writing


def write_gltf(mesh: Mesh, path: str | os.PathLike[str], *, binary: bool = True) -> None:
    """Write a triangle mesh as glTF 2.0: ``.glb`` (one binary file) or ``.gltf`` (JSON).

    ``.gltf`` with ``binary=True`` (the default) writes the buffer beside it as
    ``<name>.bin``; ``binary=False`` embeds it as a base64 data URI (one text file).  A
    ``.glb`` target needs ``binary=True``; any other extension gives GLB, or JSON with
    ``binary=False``.  Both files are written atomically (the buffer first).

    Raises
    ------
    MeshIOError
        Polygons (glTF holds triangles: ``mesh.triangulate()`` first), coordinates beyond the
        float32 range, a ``.glb`` asked for as text, or an unwritable target.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix == ".glb" and not binary:
        raise MeshIOError(path, "GLB is a binary container; write a .gltf file for text (buffers as data URIs)")
    if mesh.n_faces and not mesh.is_triangle_mesh:
        raise MeshIOError(path, "glTF holds triangles, but faces have degrees "
                                f"{', '.join(map(str, np.unique(mesh.face_degrees)))}: call mesh.triangulate() "
                                "first (or meshforge convert --triangulate)")
    from ..interop.layout import split_corners

    corner_names = list(mesh.corner_attributes)
    try:
        split, source_vertex = split_corners(mesh)
    except ParameterError as error:
        raise MeshIOError(path, str(error)) from None
    document, views = _encode(split, source_vertex if corner_names else None, corner_names, path)
    if suffix == ".glb" or (suffix != ".gltf" and binary):
        _write_glb(target, document, views)
        return
    blob_size = _layout_size(views)
    if views and binary:
        bin_path = target.with_suffix(".bin")
        document["buffers"] = [{"byteLength": blob_size, "uri": urllib.parse.quote(bin_path.name)}]
        with atomic_write(bin_path) as handle:
            _write_views(handle, views)
    elif views:
        document["buffers"] = [{"byteLength": blob_size, "uri": "data:application/octet-stream;base64,"
                                + base64.b64encode(_joined(views)).decode("ascii")}]
    with atomic_write(target) as handle:
        handle.write(json.dumps(document, separators=(",", ":")).encode("utf-8"))


def _encode(mesh: Mesh, source_vertex: Array | None, corner_names: list[str],
            path: str | os.PathLike[str]) -> tuple[Json, list[Array]]:
    """The glTF JSON (without ``buffers``) and the bufferViews' bytes, each view 4-byte aligned."""
    views: list[Array] = []
    view_specs: list[Json] = []
    accessors: list[Json] = []

    def add_view(data: Array, target: int | None, stride: int | None = None) -> int:
        offset = _layout_size(views)
        views.append(data)
        spec: Json = {"buffer": 0, "byteOffset": offset, "byteLength": int(data.nbytes)}
        if stride is not None:
            spec["byteStride"] = stride
        if target is not None:
            spec["target"] = target
        view_specs.append(spec)
        return len(view_specs) - 1

    def add_accessor(values: Array, target: int, *, normalized: bool = False, bounds: bool = False) -> int:
        values = np.ascontiguousarray(values).reshape(len(values), -1)
        width = values.shape[1]
        element = values.dtype.itemsize * width
        stride = None
        if target == ARRAY_BUFFER and element % 4:  # vertex attributes: every element on a 4-byte boundary
            stride = element + (-element % 4)
            padded = np.zeros((len(values), stride), np.uint8)
            padded[:, :element] = values.view(np.uint8).reshape(len(values), element)
            data = padded
        else:
            data = np.ascontiguousarray(values)
        spec: Json = {"bufferView": add_view(data, target, stride), "componentType": _COMPONENT_OF[values.dtype],
                      "count": len(values), "type": "SCALAR" if target == ELEMENT_ARRAY_BUFFER else _TYPE_OF[width]}
        if normalized:
            spec["normalized"] = True
        if bounds:
            spec["min"] = [float(x) for x in values.min(axis=0)] if len(values) else [0.0] * width
            spec["max"] = [float(x) for x in values.max(axis=0)] if len(values) else [0.0] * width
        accessors.append(spec)
        return len(accessors) - 1

    from .. import __version__

    document: Json = {"asset": {"version": "2.0", "generator": f"{_GENERATOR} {__version__}"}, "scene": 0,
                      "scenes": [{"nodes": []}]}
    if mesh.n_vertices == 0:  # an accessor needs at least one element: an empty scene
        return document, views
    with np.errstate(over="ignore"):
        positions = mesh.vertices.astype("<f4")
    if not np.isfinite(positions).all():
        raise MeshIOError(path, "coordinates exceed the float32 range of glTF")
    attributes = {"POSITION": add_accessor(positions, ARRAY_BUFFER, bounds=True)}
    for name, values in mesh.vertex_attributes.items():
        encoded = _encoded_attribute(name, values)
        if encoded is not None:
            semantic, data, normalized = encoded
            attributes[semantic] = add_accessor(data, ARRAY_BUFFER, normalized=normalized)
    primitive: Json = {"attributes": attributes, "mode": 4 if mesh.n_faces else 0}  # no faces: points
    if "TEXCOORD_0" in attributes:  # a textured look needs a material (trimesh reads uv only then): a plain one
        primitive["material"] = 0
        document["materials"] = [{"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.8}}]
    if mesh.n_faces:
        index_type = "<u2" if mesh.n_vertices <= 0xFFFF else "<u4"  # 0xFFFF itself is the restart value
        primitive["indices"] = add_accessor(mesh.faces.astype(index_type).ravel(), ELEMENT_ARRAY_BUFFER, bounds=False)
    if source_vertex is not None:
        primitive["extras"] = {_GENERATOR: {"corner_attributes": corner_names,
                                            "source_vertex": add_view(source_vertex.astype("<u4"), None)}}
    document.update(scenes=[{"nodes": [0]}], nodes=[{"mesh": 0}], meshes=[{"primitives": [primitive]}],
                    accessors=accessors, bufferViews=view_specs)
    return document, views


def _encoded_attribute(name: str, values: Array) -> tuple[str, Array, bool] | None:
    """(semantic, data, normalized) of a vertex attribute, or None when glTF has no place for it."""
    array = values.reshape(len(values), -1) if values.ndim <= 2 else None
    if array is None or not 1 <= array.shape[1] <= 4:
        return None
    width, kind = array.shape[1], array.dtype.kind
    semantic = _semantic(name)
    if semantic == "NORMAL" or semantic == "TANGENT":
        if kind != "f" or width != (3 if semantic == "NORMAL" else 4):
            return None
        return semantic, array.astype("<f4"), False
    if semantic.startswith("TEXCOORD_"):
        if kind != "f" or width != 2:
            return None
        uv = array.astype(np.float64)
        uv[:, 1] = 1.0 - uv[:, 1]
        return semantic, uv.astype("<f4"), False
    if semantic.startswith("COLOR_"):
        if width not in (3, 4) or (kind not in "f" and array.dtype not in (np.uint8, np.uint16)):
            return None
        if kind == "f":
            return semantic, array.astype("<f4"), False
        return semantic, array.astype(array.dtype.newbyteorder("<")), True
    if semantic.startswith(("JOINTS_", "WEIGHTS_")):
        if width != 4:
            return None
        if semantic.startswith("JOINTS_"):
            return (semantic, array.astype(array.dtype.newbyteorder("<")), False) \
                if array.dtype in (np.uint8, np.uint16) else None
        return semantic, array.astype("<f4"), False
    # application-specific: byte, short and float components (not uint32, which glTF reserves for indices)
    if kind == "b":
        return semantic, array.astype("<u1"), False
    if array.dtype in (np.int8, np.uint8, np.int16, np.uint16):
        return semantic, array.astype(array.dtype.newbyteorder("<")), False
    if kind == "f":
        return semantic, array.astype("<f4"), False
    if kind in "iu" and len(array):
        low, high = int(array.min()), int(array.max())
        for dtype in ("<i2", "<u2"):
            info = np.iinfo(dtype)
            if info.min <= low and high <= info.max:
                return semantic, array.astype(dtype), False
    return None


def _semantic(name: str) -> str:
    for stem, semantic in (("uv", "TEXCOORD"), ("color", "COLOR"), ("joints", "JOINTS"), ("weights", "WEIGHTS")):
        if name == stem:
            return f"{semantic}_0"
        if name.startswith(stem) and name[len(stem):].isdigit() and not name[len(stem):].startswith("0"):
            return f"{semantic}_{int(name[len(stem):])}"
    if name in ("normal", "tangent"):
        return name.upper()
    return "_" + name


def _layout_size(views: list[Array]) -> int:
    """The buffer length the views take, each starting on a 4-byte boundary."""
    size = 0
    for view in views:
        size += -size % 4 + int(view.nbytes)
    return size


def _write_views(handle: Any, views: list[Array]) -> None:
    size = 0
    for view in views:
        pad = -size % 4
        handle.write(b"\0" * pad)
        handle.write(np.ascontiguousarray(view).data)
        size += pad + int(view.nbytes)


def _joined(views: list[Array]) -> bytes:
    parts: list[bytes] = []
    size = 0
    for view in views:
        pad = -size % 4
        parts += [b"\0" * pad, np.ascontiguousarray(view).tobytes()]
        size += pad + int(view.nbytes)
    return b"".join(parts)


def _write_glb(target: Path, document: Json, views: list[Array]) -> None:
    blob_size = _layout_size(views)
    if views:
        document["buffers"] = [{"byteLength": blob_size}]
    text = json.dumps(document, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    bin_size = blob_size + (-blob_size % 4)
    total = 12 + 8 + len(text) + (8 + bin_size if views else 0)
    with atomic_write(target) as handle:
        handle.write(struct.pack("<4sII", GLB_MAGIC, 2, total))
        handle.write(struct.pack("<II", len(text), _JSON_CHUNK))
        handle.write(text)
        if views:
            handle.write(struct.pack("<II", bin_size, _BIN_CHUNK))
            _write_views(handle, views)
            handle.write(b"\0" * (bin_size - blob_size))
