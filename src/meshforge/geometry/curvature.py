"""Discrete curvatures of triangle meshes, normalised by the mixed Voronoi area.

Meyer, Desbrun, Schröder & Barr, "Discrete differential-geometry operators for triangulated
2-manifolds", VisMath 2002 (published 2003):

- mean curvature normal  K(x_i) = −(1/A_i) (L x)_i = 2 H_i n_i,  L the cotangent Laplacian
  (negative semi-definite, see :mod:`meshforge.geometry.laplacian`), A_i the mixed area, both
  with PMP's cotangent clamp (angles treated as lying in [3°, 177°]);
  H_i = ½ |K(x_i)|, signed positive where the surface bends away from its normal (a sphere with
  outward normals has H = 1/R);
- Gaussian curvature  K_G(x_i) = (2π − Σ_j θ_j) / A_i, the angle defect (π − Σ θ_j at boundary
  vertices: the turning of the boundary curve);
- principal curvatures  κ_{1,2} = H ± √max(H² − K_G, 0);
- principal directions: eigenvectors of the shape operator of a least-squares quadric
  z = a x² + b x y + c y² + d x + e y fitted to the 1-ring in the tangent frame of the vertex
  normal (Goldfeather & Interrante 2004 style; the magnitudes above stay Meyer's).

Mean curvature and principal values are 0 at boundary vertices, where the cotangent formula
does not measure curvature.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..mesh import Mesh
from .laplacian import boundary_edges, laplacian, vertex_areas
from .normals import vertex_normals

__all__ = ["mean_curvature", "gaussian_curvature", "principal_curvatures", "PrincipalCurvatures"]


def mean_curvature(mesh: Mesh) -> NDArray[np.float64]:
    """(V,) signed mean curvature H = ½ (mean-curvature normal) · n; 0 on the boundary."""
    area = _safe(vertex_areas(mesh, "voronoi", clamp=True))  # clamped like the Laplacian, as PMP pairs them
    normal_curvature = -(laplacian(mesh, "cotan") @ mesh.vertices) / area[:, None]
    sign = np.sign(np.einsum("ij,ij->i", normal_curvature, vertex_normals(mesh, weights="angle")))
    h = 0.5 * np.linalg.norm(normal_curvature, axis=1) * np.where(sign == 0, 1.0, sign)
    h[_boundary_vertices(mesh)] = 0.0
    return cast("NDArray[np.float64]", h)  # np.linalg.norm is typed as returning Any


def gaussian_curvature(mesh: Mesh) -> NDArray[np.float64]:
    """(V,) Gaussian curvature by the angle defect over the mixed area (π − Σθ on the boundary)."""
    triangles = mesh.triangles
    angle_sum = np.zeros(mesh.n_vertices)
    _accumulate_angles(mesh.vertices, np.ascontiguousarray(triangles), angle_sum)
    full = np.where(_boundary_vertices(mesh), np.pi, 2 * np.pi)
    return (full - angle_sum) / _safe(vertex_areas(mesh, "voronoi", clamp=True))


@dataclass(frozen=True)
class PrincipalCurvatures:
    """κ1 ≥ κ2 per vertex and their unit directions d1, d2 (tangent, orthogonal to the normal)."""

    k1: NDArray[np.float64]
    k2: NDArray[np.float64]
    d1: NDArray[np.float64]
    d2: NDArray[np.float64]


def principal_curvatures(mesh: Mesh) -> PrincipalCurvatures:
    """Principal curvatures from H and K_G, directions from a 1-ring quadric fit (module docstring)."""
    h, k = mean_curvature(mesh), gaussian_curvature(mesh)
    root = np.sqrt(np.maximum(h * h - k, 0.0))
    k1, k2 = h + root, h - root
    boundary = _boundary_vertices(mesh)
    k1[boundary] = k2[boundary] = 0.0
    normals = vertex_normals(mesh, weights="angle")
    edges = mesh.edges
    both = np.concatenate([edges, edges[:, ::-1]])
    order = np.argsort(both[:, 0], kind="stable")
    offsets = np.zeros(mesh.n_vertices + 1, dtype=np.int64)
    np.cumsum(np.bincount(both[:, 0], minlength=mesh.n_vertices), out=offsets[1:])
    d1 = np.zeros((mesh.n_vertices, 3))
    _quadric_directions(mesh.vertices, normals, offsets, both[order, 1].astype(np.int32), d1)
    d2 = np.cross(normals, d1)
    return PrincipalCurvatures(k1, k2, d1, d2)


def _safe(area: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.where(area > 0, area, np.inf)


def _boundary_vertices(mesh: Mesh) -> NDArray[np.bool_]:
    on_boundary = np.zeros(mesh.n_vertices, dtype=bool)
    on_boundary[mesh.edges[boundary_edges(mesh)].ravel()] = True
    return on_boundary


@kernel
def _accumulate_angles(points: NDArray[np.float64], triangles: NDArray[np.int32], out: NDArray[np.float64]) -> None:
    for f in range(len(triangles)):
        for k in range(3):
            i, j, l = triangles[f, k], triangles[f, (k + 1) % 3], triangles[f, (k + 2) % 3]
            ax, ay, az = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1], points[j, 2] - points[i, 2]
            bx, by, bz = points[l, 0] - points[i, 0], points[l, 1] - points[i, 1], points[l, 2] - points[i, 2]
            cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            out[i] += np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@kernel
def _quadric_directions(points: NDArray[np.float64], normals: NDArray[np.float64], offsets: NDArray[np.int64],
                        neighbours: NDArray[np.int32], out: NDArray[np.float64]) -> None:
    """Direction of maximal normal curvature of the fitted quadric, per vertex (zero if undetermined)."""
    for v in range(len(offsets) - 1):
        nx, ny, nz = normals[v, 0], normals[v, 1], normals[v, 2]
        # a tangent frame (t1, t2, n)
        if abs(nx) < 0.9:
            tx, ty, tz = 0.0, -nz, ny
        else:
            tx, ty, tz = nz, 0.0, -nx
        length = np.sqrt(tx * tx + ty * ty + tz * tz)
        if length == 0.0:
            continue
        tx, ty, tz = tx / length, ty / length, tz / length
        sx, sy, sz = ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx
        ata = np.zeros((5, 5))
        atb = np.zeros(5)
        count = offsets[v + 1] - offsets[v]
        if count < 5:
            continue
        for k in range(offsets[v], offsets[v + 1]):
            u = neighbours[k]
            dx, dy, dz = points[u, 0] - points[v, 0], points[u, 1] - points[v, 1], points[u, 2] - points[v, 2]
            x = dx * tx + dy * ty + dz * tz
            y = dx * sx + dy * sy + dz * sz
            z = dx * nx + dy * ny + dz * nz
            row = np.array([x * x, x * y, y * y, x, y])
            for r in range(5):
                atb[r] += row[r] * z
                for c in range(5):
                    ata[r, c] += row[r] * row[c]
        scale = 0.0
        for r in range(5):
            scale = max(scale, ata[r, r])
        if scale == 0.0:
            continue
        for r in range(5):
            ata[r, r] += 1e-12 * scale
        a, b, c, _, _ = np.linalg.solve(ata, atb)
        # second fundamental form [[2a, b], [b, 2c]] w.r.t. n; with H > 0 for a sphere with outward
        # normals the curvature is κ = −II, so κ1 belongs to the smaller eigenvalue of II
        p, q, s = 2 * a, b, 2 * c
        theta = 0.5 * np.arctan2(2 * q, p - s)
        cx, cy = np.cos(theta), np.sin(theta)
        if p * cx * cx + 2 * q * cx * cy + s * cy * cy > p * cy * cy - 2 * q * cx * cy + s * cx * cx:
            cx, cy = -cy, cx
        out[v, 0] = cx * tx + cy * sx
        out[v, 1] = cx * ty + cy * sy
        out[v, 2] = cx * tz + cy * sz
