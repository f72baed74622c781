"""Generalized winding numbers: exact solid angles near the query, the far-field expansion elsewhere.

The winding number w(q) = Σ_f Ω_f(q) / 4π sums the signed solid angles of the triangles
(Van Oosterom–Strackee); it is 1 inside and 0 outside a closed outward-oriented surface and
varies smoothly for open surfaces and soups (Jacobson et al. 2013).  A node whose centre is
farther than β × its radius contributes its second-order far-field expansion about its
area-weighted centroid instead (Barill et al. 2018).  Exact mode errs by ~1e-15 per
triangle; β = 2 (default) differs from exact by ~1e-3 on average and at most 6–9e-3 (random
points around an icosphere, a torus and the bunny), β = 3 by at most ~1e-3.

A. Van Oosterom, J. Strackee, "The solid angle of a plane triangle", IEEE Trans. Biomedical
Engineering 30(2), 1983; A. Jacobson, L. Kavan, O. Sorkine-Hornung, "Robust inside-outside
segmentation using generalized winding numbers", SIGGRAPH 2013; G. Barill, N. Dickson,
R. Schmidt, D. Levin, A. Jacobson, "Fast winding numbers for soups and clouds", SIGGRAPH 2018.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..._numba import kernel
from ._build import OK, STACK, STACK_OVERFLOW


@kernel
def _fit_moments(corners: NDArray[np.float64], origin: NDArray[np.float64], left: NDArray[np.int32], right: NDArray[np.int32], start: NDArray[np.int32],
                 count: NDArray[np.int32], normal: NDArray[np.float64], center: NDArray[np.float64], radius: NDArray[np.float64],
                 first: NDArray[np.float64], second: NDArray[np.float64]) -> None:
    """Far-field data of every node (Barill et al. 2018, expansion up to second order).

    N = Σ A_f n_f; p̃ the area-weighted centroid; radius the farthest corner from p̃;
    ``first`` = Σ A_f n_f ⊗ (c_f − p̃) (3×3 row-major); ``second``[i, jk] =
    Σ_f n_{f,i} ∫_f (x − p̃)_j (x − p̃)_k dA for the six jk in (xx, xy, xz, yy, yz, zz).
    Sums are taken relative to ``origin`` (the box centre) to keep far-away meshes accurate.
    """
    n_nodes = left.shape[0]
    area = np.zeros(n_nodes)
    weighted = np.zeros((n_nodes, 3))  # Σ A_f c_f
    plain = np.zeros((n_nodes, 3))  # Σ c_f (the centre of zero-area nodes)
    outer = np.zeros((n_nodes, 9))  # Σ N_f ⊗ c_f
    raw = np.zeros((n_nodes, 18))  # Σ N_f,i (1/A_f) ∫ x_j x_k dA = Σ N_f,i (Σ_v v_j v_k + 9 c_j c_k) / 12
    v = np.empty((3, 3))
    c = np.empty(3)
    for node in range(n_nodes - 1, -1, -1):
        if left[node] < 0:
            for slot in range(start[node], start[node] + count[node]):
                for corner in range(3):
                    for k in range(3):
                        v[corner, k] = corners[slot, 3 * corner + k] - origin[k]
                for k in range(3):
                    c[k] = (v[0, k] + v[1, k] + v[2, k]) / 3.0
                ux, uy, uz = v[1, 0] - v[0, 0], v[1, 1] - v[0, 1], v[1, 2] - v[0, 2]
                wx, wy, wz = v[2, 0] - v[0, 0], v[2, 1] - v[0, 1], v[2, 2] - v[0, 2]
                n = (0.5 * (uy * wz - uz * wy), 0.5 * (uz * wx - ux * wz), 0.5 * (ux * wy - uy * wx))
                a = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
                area[node] += a
                for i in range(3):
                    normal[node, i] += n[i]
                    weighted[node, i] += a * c[i]
                    plain[node, i] += c[i]
                    for j in range(3):
                        outer[node, 3 * i + j] += n[i] * c[j]
                    jk = 0
                    for j in range(3):
                        for k in range(j, 3):
                            x2 = (v[0, j] * v[0, k] + v[1, j] * v[1, k] + v[2, j] * v[2, k]
                                  + 9.0 * c[j] * c[k]) / 12.0
                            raw[node, 6 * i + jk] += n[i] * x2
                            jk += 1
        else:
            for child in (left[node], right[node]):
                area[node] += area[child]
                for k in range(3):
                    normal[node, k] += normal[child, k]
                    weighted[node, k] += weighted[child, k]
                    plain[node, k] += plain[child, k]
                for k in range(9):
                    outer[node, k] += outer[child, k]
                for k in range(18):
                    raw[node, k] += raw[child, k]
    for node in range(n_nodes):
        for k in range(3):
            c[k] = weighted[node, k] / area[node] if area[node] > 0 else plain[node, k] / count[node]
        for i in range(3):
            for j in range(3):
                first[node, 3 * i + j] = outer[node, 3 * i + j] - normal[node, i] * c[j]
            jk = 0
            for j in range(3):
                for k in range(j, 3):
                    second[node, 6 * i + jk] = (raw[node, 6 * i + jk] - c[j] * outer[node, 3 * i + k]
                                                - outer[node, 3 * i + j] * c[k] + normal[node, i] * c[j] * c[k])
                    jk += 1
        r2 = 0.0
        for slot in range(start[node], start[node] + count[node]):
            for corner in range(3):
                dx = corners[slot, 3 * corner] - origin[0] - c[0]
                dy = corners[slot, 3 * corner + 1] - origin[1] - c[1]
                dz = corners[slot, 3 * corner + 2] - origin[2] - c[2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 > r2:
                    r2 = d2
        radius[node] = math.sqrt(r2)
        for k in range(3):
            center[node, k] = c[k] + origin[k]


@kernel(inner=True)
def _solid_angle(px: float, py: float, pz: float, t: NDArray[np.float64], slot: int) -> float:
    """Signed solid angle of triangle ``slot`` seen from p (Van Oosterom–Strackee)."""
    ax, ay, az = t[slot, 0] - px, t[slot, 1] - py, t[slot, 2] - pz
    bx, by, bz = t[slot, 3] - px, t[slot, 4] - py, t[slot, 5] - pz
    cx, cy, cz = t[slot, 6] - px, t[slot, 7] - py, t[slot, 8] - pz
    la = math.sqrt(ax * ax + ay * ay + az * az)
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    lc = math.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
           + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * math.atan2(det, den)


@kernel
def _winding_numbers(points: NDArray[np.float64], order: NDArray[np.int32], corners: NDArray[np.float64], left: NDArray[np.int32], right: NDArray[np.int32],
                     start: NDArray[np.int32], count: NDArray[np.int32], normal: NDArray[np.float64], center: NDArray[np.float64],
                     radius: NDArray[np.float64], first: NDArray[np.float64], second: NDArray[np.float64], beta: float,
                     winding: NDArray[np.float64]) -> int:
    stack = np.empty(STACK, np.int32)
    inv4pi = 1.0 / (4.0 * math.pi)
    for i in range(order.shape[0]):
        q = order[i]
        px, py, pz = points[q, 0], points[q, 1], points[q, 2]
        total = 0.0
        stack[0] = 0
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            r = (center[node, 0] - px, center[node, 1] - py, center[node, 2] - pz)
            r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
            if r2 > (beta * radius[node]) ** 2:
                total += _far_field(normal, first, second, node, r, r2) * inv4pi
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    total += _solid_angle(px, py, pz, corners, slot) * inv4pi
                continue
            if top + 2 > STACK:
                return STACK_OVERFLOW
            stack[top] = a
            stack[top + 1] = right[node]
            top += 2
        winding[q] = total
    return OK


@kernel(inner=True)
def _far_field(normal: NDArray[np.float64], first: NDArray[np.float64], second: NDArray[np.float64], node: int, r: tuple[float, float, float],
               r2: float) -> float:
    """Σ_f ∫ n·(x − q)/|x − q|³ dA of a node, Taylor-expanded about its centroid (r = p̃ − q).

    With K(r) = r/|r|³ and d = x − p̃: K(r + d) ≈ K + ∂_j K d_j + ½ ∂_j∂_k K d_j d_k, where
    ∂_j K_i = δ_ij/r³ − 3 r_i r_j/r⁵ and
    ∂_k∂_j K_i = −3(δ_ij r_k + δ_ik r_j + δ_jk r_i)/r⁵ + 15 r_i r_j r_k/r⁷.
    """
    d = math.sqrt(r2)
    inv3 = 1.0 / (r2 * d)
    inv5 = inv3 / r2
    total: float = (normal[node, 0] * r[0] + normal[node, 1] * r[1] + normal[node, 2] * r[2]) * inv3
    trace = 0.0
    rmr = 0.0
    for i in range(3):
        trace += first[node, 4 * i]
        for j in range(3):
            rmr += r[i] * first[node, 3 * i + j] * r[j]
    total += trace * inv3 - 3.0 * rmr * inv5
    # second order: T_ijk symmetric in jk, stored as (xx, xy, xz, yy, yz, zz)
    t_iik = 0.0  # Σ_ik T_iik r_k
    t_ijj = 0.0  # Σ_i r_i Σ_j T_ijj
    t_rrr = 0.0  # Σ T_ijk r_i r_j r_k
    for i in range(3):
        jk = 0
        for j in range(3):
            for k in range(j, 3):
                value = second[node, 6 * i + jk]
                jk += 1
                weight = 1.0 if j == k else 2.0
                t_rrr += weight * value * r[i] * r[j] * r[k]
                if j == k:
                    t_ijj += r[i] * value
                if j == i:
                    t_iik += value * r[k]
                elif k == i:
                    t_iik += value * r[j]
    total += 0.5 * (-3.0 * (2.0 * t_iik + t_ijj) * inv5 + 15.0 * t_rrr * inv5 / r2)
    return total
