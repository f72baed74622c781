"""Half-edge build, topology analysis and ring/component queries: meshforge vs trimesh vs a pure-numpy build.

Inputs: a generated 1M-triangle grid (vertex labels in grid order, and the same grid with the
labels shuffled: the worst case for memory locality) and igea.ply (268,686 triangles) when
../shared/meshes and meshforge.io are available.

    python benchmarks/bench_halfedge.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Table, shared_mesh  # noqa: E402

from meshforge import Mesh, shapes  # noqa: E402
from meshforge.analysis import analyze  # noqa: E402
from meshforge.halfedge import HalfEdges  # noqa: E402


def numpy_halfedges(faces: np.ndarray, n_vertices: int) -> dict:
    """The same half-edge arrays for a triangle mesh with numpy only (argsort of edge keys; no fan check)."""
    n_faces = len(faces)
    a = faces.ravel().astype(np.int64)
    b = np.roll(faces, -1, axis=1).ravel().astype(np.int64)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = lo * n_vertices + hi
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    first = np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]
    edge_of_sorted = np.cumsum(first) - 1
    corner_edge = np.empty_like(edge_of_sorted)
    corner_edge[order] = edge_of_sorted
    unique_keys = sorted_keys[first]
    n_edges = len(unique_keys)
    corner_he = 2 * corner_edge + (a > b)
    he_to = np.empty(2 * n_edges, np.int64)
    he_to[0::2], he_to[1::2] = unique_keys % n_vertices, unique_keys // n_vertices
    he_face = np.full(2 * n_edges, -1, np.int64)
    he_face[corner_he] = np.repeat(np.arange(n_faces), 3)
    he_next = np.full(2 * n_edges, -1, np.int64)
    he_next[corner_he] = corner_he.reshape(-1, 3)[:, [1, 2, 0]].ravel()
    boundary = np.flatnonzero(he_face < 0)
    he_from = he_to[np.arange(2 * n_edges) ^ 1]
    # one outgoing boundary half-edge per vertex on a manifold boundary
    out = np.full(n_vertices, -1, np.int64)
    out[he_from[boundary]] = boundary
    he_next[boundary] = out[he_to[boundary]]
    he_prev = np.empty_like(he_next)
    he_prev[he_next] = np.arange(2 * n_edges)
    vertex_he = np.full(n_vertices, -1, np.int64)
    vertex_he[he_from] = np.arange(2 * n_edges)
    vertex_he[he_from[boundary]] = boundary
    return {"he_to": he_to, "he_next": he_next, "he_prev": he_prev, "he_face": he_face, "vertex_he": vertex_he}


def trimesh_connectivity(vertices, faces):
    import trimesh

    m = trimesh.Trimesh(vertices, faces, process=False)
    return m.face_adjacency, m.edges_unique


def trimesh_topology(vertices, faces):
    import trimesh

    m = trimesh.Trimesh(vertices, faces, process=False)
    return {"watertight": m.is_watertight, "winding_consistent": m.is_winding_consistent,
            "euler": m.euler_number, "bodies": m.body_count}


def trimesh_rings(vertices, faces):
    import trimesh

    return trimesh.Trimesh(vertices, faces, process=False).vertex_neighbors


def trimesh_components(vertices, faces):
    import trimesh

    m = trimesh.Trimesh(vertices, faces, process=False)
    return trimesh.graph.connected_components(m.face_adjacency, nodes=np.arange(len(faces)))


def inputs() -> list[tuple[str, Mesh]]:
    grid = shapes.grid(708, 707)
    perm = np.random.default_rng(0).permutation(grid.n_vertices)
    shuffled = Mesh(grid.vertices[np.argsort(perm)], perm[grid.faces])
    meshes = [(f"grid {grid.n_faces:,} tris", grid), (f"shuffled grid {shuffled.n_faces:,} tris", shuffled)]
    path = shared_mesh("igea.ply")
    if path is not None:
        try:
            from meshforge.io import load

            igea = load(path)
            meshes.append((f"igea.ply {igea.n_faces:,} tris", igea))
        except Exception as error:  # io not there yet: the generated inputs still run
            print(f"(igea.ply skipped: {type(error).__name__}: {error})")
    return meshes


def main() -> None:
    HalfEdges.from_mesh(shapes.tetrahedron())  # compile (or load the cached kernels) outside the timings
    analyze(shapes.tetrahedron())
    shapes.tetrahedron().halfedges.vertex_rings()
    for name, mesh in inputs():
        v, f = mesh.vertices, mesh.triangles
        Table(f"half-edge build, {name}").add(
            "meshforge HalfEdges.from_mesh", lambda: HalfEdges.from_mesh(mesh),
            quality=lambda he: {"edges": he.n_edges},
        ).add(
            "pure numpy (argsort keys, no fan check)", lambda: numpy_halfedges(f, len(v)),
            quality=lambda r: {"edges": len(r["he_to"]) // 2},
        ).add(
            "trimesh face_adjacency + edges_unique", lambda: trimesh_connectivity(v, f),
            quality=lambda r: {"edges": len(r[1])}, requires="trimesh",
        ).print()

        Table(f"topology report, {name}").add(
            "meshforge analyze", lambda: analyze(mesh),
            quality=lambda r: {"euler": r.euler, "closed": r.closed},
        ).add(
            "trimesh watertight/winding/euler/bodies", lambda: trimesh_topology(v, f),
            quality=lambda r: {"euler": r["euler"], "closed": r["watertight"]}, requires="trimesh",
        ).print()

        he = HalfEdges.from_mesh(mesh)
        Table(f"all 1-rings, {name}").add(
            "meshforge build + vertex_rings (CSR, ordered)", lambda: HalfEdges.from_mesh(mesh).vertex_rings(),
        ).add(
            "meshforge vertex_rings on built half-edges", lambda: _fresh(he).vertex_rings(),
        ).add(
            "trimesh vertex_neighbors (lists, unordered)", lambda: trimesh_rings(v, f), requires="trimesh",
        ).print()

        Table(f"face components, {name}").add(
            "meshforge build + components", lambda: HalfEdges.from_mesh(mesh).components(),
            quality=lambda c: {"count": c.count},
        ).add(
            "meshforge components on built half-edges", lambda: _fresh(he).components(),
            quality=lambda c: {"count": c.count},
        ).add(
            "trimesh graph.connected_components(face_adjacency)", lambda: trimesh_components(v, f),
            quality=lambda c: {"count": len(c)}, requires="trimesh",
        ).print()


def _fresh(he: HalfEdges) -> HalfEdges:
    """The same connectivity without its cached queries, so each run computes them."""
    he._cache.clear()
    return he


if __name__ == "__main__":
    main()
