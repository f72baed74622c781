"""Corrupted files: only MeshIOError (or a valid Mesh) may come out, quickly.

Valid small files of every format and encoding are truncated at many points, get random bytes
flipped or inserted, and get absurd element counts in their headers.  Each load must return a
:class:`Mesh` or raise :class:`MeshIOError` — never MemoryError, IndexError or a numba error —
and finish within two seconds.  The reader's safety net turns unexpected exceptions into
``MeshIOError("internal error …")``; the tests fail on those too, since they mark reader bugs.
"""

from __future__ import annotations

import re
import struct
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import Mesh, MeshIOError
from meshforge.io import load, save
from meshforge.io import ply as ply_module

TIME_LIMIT = 2.0
TOKENS = [b"-1", b"0", b"999999999", b"4294967295", b"nan", b"1e999", b"-", b".", b"/", b"//", b" ", b"\n", b"\r",
          b"#", b"\x00", b"\xff", b"e", b"f ", b"v ", b"3 ", b"end_header\n", b"solid", b"facet", b"endfacet\n"]  # fmt: skip


def _sample_mesh() -> Mesh:
    rng = np.random.default_rng(0)
    vertices = rng.standard_normal((7, 3))
    faces = [[0, 1, 2, 3, 4], [0, 4, 5, 6], [1, 0, 6], [2, 1, 6], [3, 2, 6, 5]]
    mesh = Mesh(vertices, faces)
    return mesh.copy_with(
        vertex_attributes={"color": rng.integers(0, 256, (7, 3)).astype(np.uint8), "normal": rng.standard_normal((7, 3))},
        face_attributes={"label": np.arange(5, dtype=np.int32)},
        corner_attributes={"uv": rng.random((mesh.n_corners, 2))},
    )


def _triangles(mesh: Mesh) -> Mesh:
    tri = mesh.triangulate()
    return Mesh(tri.vertices.astype(np.float32).astype(np.float64), tri.faces, face_attributes={"solid": (np.arange(tri.n_faces) > 3).astype(np.int32)})


@pytest.fixture(scope="module")
def samples(tmp_path_factory) -> dict[str, tuple[str, bytes]]:
    """name -> (suffix, valid file bytes)."""
    folder = tmp_path_factory.mktemp("samples")
    mesh = _sample_mesh()
    tri = _triangles(mesh)
    out = {}

    def keep(name, suffix, write):
        path = folder / f"{name}{suffix}"
        write(path)
        out[name] = (suffix, path.read_bytes())

    keep("obj", ".obj", lambda p: save(mesh, p))
    keep("off", ".off", lambda p: save(mesh.copy_with(face_attributes={"color": np.full((5, 3), 200, np.uint8)}), p))
    keep("ply_ascii", ".ply", lambda p: save(mesh, p, binary=False))
    keep("ply_le", ".ply", lambda p: save(mesh, p))
    keep("ply_be", ".ply", lambda p: ply_module.write_ply(tri.copy_with(face_attributes={}), p, byteorder="big"))
    keep("ply_le_tri", ".ply", lambda p: save(tri, p))
    keep("stl_ascii", ".stl", lambda p: save(tri, p, binary=False))
    keep("stl_binary", ".stl", lambda p: save(tri, p))
    strips = (
        b"ply\nformat binary_little_endian 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\n"
        b"element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
        + np.array([[x, y, 0] for y in range(3) for x in range(3)], "<f4").tobytes()
        + np.array([13, 0, 3, 1, 4, 2, 5, -1, 3, 6, 4, 7, 5, 8], "<i4").tobytes()
    )
    keep("ply_strips", ".ply", lambda p: p.write_bytes(strips))
    return out


@pytest.fixture(scope="module", autouse=True)
def _warm_kernels(samples, tmp_path_factory):
    """Load every sample once untimed, so compiling kernels (cold cache) is not timed below."""
    folder = tmp_path_factory.mktemp("warm")
    for name, (suffix, data) in samples.items():
        path = folder / f"{name}{suffix}"
        path.write_bytes(data)
        load(path)


def _check(path, data: bytes) -> None:
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        result = load(path)
    except MeshIOError as error:
        assert "internal error" not in str(error), f"reader bug on mutated input: {error}"
        assert str(path) in str(error)
    else:
        assert isinstance(result, Mesh)
    elapsed = time.perf_counter() - start
    assert elapsed < TIME_LIMIT, f"load took {elapsed:.2f} s"


def _mutations(data: bytes, seed: int):
    rng = np.random.default_rng(seed)
    n = len(data)
    for cut in sorted(set(np.linspace(0, n - 1, 48).astype(int).tolist())):
        yield data[:cut]
    for _ in range(80):
        flipped = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            flipped[int(rng.integers(n))] = int(rng.integers(256))
        yield bytes(flipped)
    for _ in range(60):
        at = int(rng.integers(n + 1))
        piece = TOKENS[int(rng.integers(len(TOKENS)))] if rng.random() < 0.7 else rng.bytes(int(rng.integers(1, 6)))
        yield data[:at] + piece + data[at:]
    for _ in range(20):  # delete a span
        a = int(rng.integers(n))
        yield data[:a] + data[a + int(rng.integers(1, 12)) :]


@pytest.mark.parametrize(
    "name", ["obj", "off", "ply_ascii", "ply_le", "ply_be", "ply_le_tri", "ply_strips", "stl_ascii", "stl_binary"]
)
def test_mutated_files_raise_only_mesh_io_error(samples, tmp_path, name):
    suffix, data = samples[name]
    path = tmp_path / f"fuzz{suffix}"
    _check(path, data)  # the valid file loads
    assert isinstance(load(path), Mesh)
    for k, mutated in enumerate(_mutations(data, seed=sum(map(ord, name)))):
        _check(path, mutated)


@pytest.mark.parametrize(
    "name, pattern, replacement",
    [
        ("ply_le", rb"element vertex \d+", b"element vertex 4000000000"),
        ("ply_le", rb"element face \d+", b"element face 4000000000"),
        ("ply_ascii", rb"element vertex \d+", b"element vertex 4000000000"),
        ("ply_ascii", rb"element face \d+", b"element face 2147483647"),
        ("ply_be", rb"element face \d+", b"element face 999999999999"),
        ("ply_strips", rb"element tristrips \d+", b"element tristrips 4000000000"),
        ("off", rb"\n\d+ \d+ \d+\n", b"\n999999999 1 0\n"),
        ("off", rb"\n\d+ \d+ \d+\n", b"\n7 999999999 0\n"),
    ],
)
def test_huge_header_counts_fail_fast(samples, tmp_path, name, pattern, replacement):
    suffix, data = samples[name]
    bomb = re.sub(pattern, replacement, data, count=1)
    assert bomb != data
    path = tmp_path / f"bomb{suffix}"
    path.write_bytes(bomb)
    start = time.perf_counter()
    with pytest.raises(MeshIOError) as info:
        load(path)
    assert time.perf_counter() - start < TIME_LIMIT
    assert "internal error" not in str(info.value)


@pytest.mark.parametrize("count", [2**31, 2**32 - 1, 1, 0])
def test_binary_stl_count_field(samples, tmp_path, count):
    _, data = samples["stl_binary"]
    bomb = data[:80] + struct.pack("<I", count) + data[84:]
    path = tmp_path / "bomb.stl"
    path.write_bytes(bomb)
    try:
        mesh = load(path)  # a smaller count leaves trailing bytes: still a valid read
        assert mesh.n_faces == count
    except MeshIOError as error:
        assert count > (len(data) - 84) // 50 and "triangles" in str(error)


def test_binary_ply_list_count_bombs(tmp_path):
    header = (
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        b"element face 2\nproperty list uint int vertex_indices\nend_header\n"
    )
    body = np.zeros(9, "<f4").tobytes()
    for first in (4000000000, 3, 2**31):
        faces = struct.pack("<I3i", first, 0, 1, 2) + struct.pack("<I3i", 4000000000, 0, 1, 2)
        path = tmp_path / "list.ply"
        path.write_bytes(header + body + faces)
        with pytest.raises(MeshIOError, match="ends inside record|claims"):
            load(path)


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    prefix=st.sampled_from([b"ply\nformat ascii 1.0\n", b"ply\nformat binary_little_endian 1.0\n", b"OFF\n", b"solid x\n", b"v 0 0 0\n", b""]),
    body=st.binary(max_size=200),
    suffix=st.sampled_from([".ply", ".off", ".stl", ".obj", ".mesh"]),
)
def test_random_bytes_after_a_plausible_start(tmp_path, prefix, body, suffix):
    _check(tmp_path / f"random{suffix}", prefix + body)
