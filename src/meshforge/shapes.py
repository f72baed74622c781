"""Analytic test shapes (as PMP's ``shapes``): exact surfaces to test algorithms against.

All are consistently oriented with outward normals.
"""

from __future__ import annotations

import numpy as np

from .mesh import Mesh

__all__ = ["tetrahedron", "cube", "icosahedron", "icosphere", "torus", "grid", "cylinder"]


def tetrahedron() -> Mesh:
    """Regular tetrahedron inscribed in the unit sphere."""
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float) / np.sqrt(3)
    return Mesh(v, [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])


def cube() -> Mesh:
    """Axis-aligned quad cube [-1, 1]^3 (6 quads, closed)."""
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    f = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return Mesh(v, f)


def icosahedron() -> Mesh:
    """Regular icosahedron inscribed in the unit sphere."""
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=float)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
         [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    return Mesh(v, f)


def icosphere(subdivisions: int = 3, *, radius: float = 1.0) -> Mesh:
    """Icosahedron split 1-to-4 ``subdivisions`` times, vertices projected to the sphere.

    20·4^s faces, 10·4^s + 2 vertices; every vertex lies exactly (to rounding) on the sphere.
    """
    base = icosahedron()
    vertices, faces = base.vertices.copy(), base.faces.astype(np.int64)
    for _ in range(subdivisions):
        vertices, faces = _split_1_to_4(vertices, faces)
        vertices /= np.linalg.norm(vertices, axis=1, keepdims=True)
    return Mesh(vertices * radius, faces)


def _split_1_to_4(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = len(vertices)
    corner_edges = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1).reshape(-1, 2)
    keys = corner_edges.min(axis=1) * n + corner_edges.max(axis=1)
    unique, inverse = np.unique(keys, return_inverse=True)
    edges = np.stack([unique // n, unique % n], axis=1)
    midpoints = 0.5 * (vertices[edges[:, 0]] + vertices[edges[:, 1]])
    m = (inverse.reshape(-1, 3) + n)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    ab, bc, ca = m[:, 0], m[:, 1], m[:, 2]
    new_faces = np.concatenate([
        np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1), np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)])
    return np.concatenate([vertices, midpoints]), new_faces


def torus(major_radius: float = 1.0, minor_radius: float = 0.35, *, n_major: int = 48, n_minor: int = 16,
          quads: bool = False) -> Mesh:
    """Torus of revolution around z: (R + r cos φ) (cos θ, sin θ) + r sin φ ẑ, on an n_major × n_minor grid."""
    theta = 2 * np.pi * np.arange(n_major) / n_major
    phi = 2 * np.pi * np.arange(n_minor) / n_minor
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    ring = major_radius + minor_radius * np.cos(ph)
    vertices = np.stack([ring * np.cos(th), ring * np.sin(th), minor_radius * np.sin(ph)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    i1, j1 = (i + 1) % n_major, (j + 1) % n_minor
    v00, v10, v11, v01 = i * n_minor + j, i1 * n_minor + j, i1 * n_minor + j1, i * n_minor + j1
    quad = np.stack([v00, v10, v11, v01], axis=-1).reshape(-1, 4)
    return Mesh(vertices, quad if quads else _quads_to_triangles(quad))


def grid(nx: int = 10, ny: int = 10, *, size: tuple[float, float] = (1.0, 1.0), quads: bool = False) -> Mesh:
    """Flat nx × ny grid of cells on [0, sx] × [0, sy] in the z = 0 plane, normals +z (a disc: one boundary)."""
    x, y = np.meshgrid(np.linspace(0, size[0], nx + 1), np.linspace(0, size[1], ny + 1), indexing="ij")
    vertices = np.stack([x, y, np.zeros_like(x)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    v00 = i * (ny + 1) + j
    quad = np.stack([v00, v00 + ny + 1, v00 + ny + 2, v00 + 1], axis=-1).reshape(-1, 4)
    return Mesh(vertices, quad if quads else _quads_to_triangles(quad))


def cylinder(radius: float = 1.0, height: float = 2.0, *, n_around: int = 32, n_along: int = 8) -> Mesh:
    """Open cylinder (no caps: two boundary loops) of triangles around the z axis, z in [0, height]."""
    theta = 2 * np.pi * np.arange(n_around) / n_around
    z = np.linspace(0, height, n_along + 1)
    th, zz = np.meshgrid(theta, z, indexing="ij")
    vertices = np.stack([radius * np.cos(th), radius * np.sin(th), zz], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_around), np.arange(n_along), indexing="ij")
    i1 = (i + 1) % n_around
    quad = np.stack([i * (n_along + 1) + j, i1 * (n_along + 1) + j, i1 * (n_along + 1) + j + 1,
                     i * (n_along + 1) + j + 1], axis=-1).reshape(-1, 4)
    return Mesh(vertices, _quads_to_triangles(quad))


def _quads_to_triangles(quad: np.ndarray) -> np.ndarray:
    return np.concatenate([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]])
