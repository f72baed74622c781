"""As-rigid-as-possible deformation (Sorkine & Alexa 2007): local rotations, global Poisson solve.

Energy with cotangent weights w (½(cot α + cot β) per edge, ½ cot per face corner):

- ``"spokes"`` (Sorkine & Alexa 2007, eq. 3): E = ½ Σ_i Σ_{j∈N(i)} w_ij ‖e'_ij − R_i e_ij‖²,
  e_ij = p_i − p_j, one rotation per vertex fitted to its spokes;
- ``"spokes-and-rims"`` (Chao, Pinkall, Sanan & Schröder 2010, libigl's default for
  triangle meshes): E = ⅓ Σ_f Σ_{(j,k)∈f} w^f_jk Σ_{i∈f} ‖e'_jk − R_i e_jk‖², each vertex's
  rotation fitted to every edge of its incident triangles.

(The factors ½ and ⅓ make both global steps the same Poisson system.)  Local step: R_i =
V_i U_iᵀ from the SVD of the covariance S_i = Σ w e e'ᵀ = U_i Σ_i V_iᵀ, the sign of U's
last column flipped when det < 0.  Global step: K p' = b, K = D − W the cotan stiffness
matrix (libigl's −cotmatrix) and b_i = Σ_j w_ij ½(R_i + R_j) e_ij (spokes) or
Σ_f Σ_k w^f_ik ⅓(R_a + R_b + R_c) e_ik (spokes and rims), on the unknown vertices with the
others held; K is factorised once and reused by every iteration and every handle position.
Each step minimises E over one of its two arguments, so E never increases.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .._numba import kernel
from ..errors import ParameterError
from ..geometry.laplacian import EdgeOperator, edge_weights
from ..linalg import factorize
from ..mesh import Mesh

__all__ = ["ENERGIES", "ArapSystem"]

ENERGIES = ("spokes-and-rims", "spokes")


class ArapSystem:
    """The ARAP energy of one mesh, factorised for one set of unknown vertices.

    Both energies are sums of terms c · w ‖e'_jk − R_i e_jk‖² over *groups* of edges that share
    their owners i (the vertices whose rotations apply): spokes make every edge a group owned
    by its two ends (c = ½), spokes and rims make every triangle a group of its three edges
    owned by its three corners (c = ⅓).  A group's covariance Σ w e e'ᵀ is formed once and
    added to each owner; a right-hand side term uses the sum of the owners' rotations.
    """

    def __init__(self, mesh: Mesh, weights: str, energy: str, unknown: NDArray[np.int64], known: NDArray[np.int64],
                 soft: NDArray[np.int64], omega: float) -> None:
        if energy not in ENERGIES:
            raise ParameterError(f"unknown energy {energy!r}; choose one of {', '.join(ENERGIES)}")
        if energy == "spokes-and-rims" and (weights != "cotan" or (mesh.n_faces and not mesh.is_triangle_mesh)):
            raise ParameterError("energy 'spokes-and-rims' needs cotan weights on a triangle mesh; use "
                                 "energy='spokes' (any weights, any polygon mesh) or mesh.triangulate() first")
        self.energy = energy
        self.n = mesh.n_vertices
        rest = np.asarray(mesh.vertices, dtype=np.float64)
        edges = np.asarray(mesh.edges, dtype=np.int32)
        # raw cotangents (as libigl's cotmatrix): the stiffness matrix stays positive semi-definite
        w = edge_weights(mesh, weights, clamp=False) if weights == "cotan" else edge_weights(mesh, weights)
        if energy == "spokes":
            self.owners, tail, head, item_w, self.c = edges, edges[:, 0], edges[:, 1], w, 0.5
        else:
            triangles = np.asarray(mesh.faces, dtype=np.int32)
            self.owners = triangles
            tail = triangles[:, [1, 2, 0]].reshape(-1)      # the edge opposite each corner: (b, c), (c, a), (a, b)
            head = triangles[:, [2, 0, 1]].reshape(-1)
            item_w, self.c = _half_cotangents(rest, triangles).reshape(-1), 1.0 / 3.0
        per_group = 1 if energy == "spokes" else 3
        self.owners = np.ascontiguousarray(self.owners, dtype=np.int32)
        self.tail = np.ascontiguousarray(tail, dtype=np.int32)
        self.head = np.ascontiguousarray(head, dtype=np.int32)
        self.w = np.ascontiguousarray(item_w, dtype=np.float64)
        self.per_group = per_group
        self.rest_edges = np.ascontiguousarray(rest[self.tail] - rest[self.head])
        self._weighted_edges = np.ascontiguousarray(self.w[:, None] * self.rest_edges)
        self._rest_squares = float(np.sum(self.w * np.einsum("ij,ij->i", self.rest_edges, self.rest_edges)))
        op = EdgeOperator(mesh.n_vertices, mesh.edges)
        stiffness = sp.csc_array(op.matrix(-w, -w, op.row_sums(w, w)))     # K = D − W
        self.unknown, self.known, self.soft = unknown, known, soft
        self.omega2 = omega * omega
        system = stiffness[unknown][:, unknown]
        if len(soft):
            system = system + sp.csc_array((np.full(len(soft), self.omega2), (soft, soft)), shape=system.shape)
        self._coupling = sp.csr_array(stiffness[unknown][:, known])
        # many three-column back-substitutions: the factors solved by one kernel, not SuperLU's solve
        self._solve = factorize(system, symmetric=True, what="ARAP global step", triangular=True)
        # b for R_i = I: the harmonic (Poisson) edit's right-hand side
        self.rest_rhs: NDArray[np.float64] = np.asarray(stiffness @ rest)
        self.rotations = np.empty((self.n, 3, 3))
        self.rhs = np.zeros((self.n, 3))
        self._covariance = np.empty((self.n, 3, 3))
        self._eigenvectors = np.empty((self.n, 3, 3))   # each vertex's last Jacobi eigenvectors: the next start
        self._warm = False

    def local_step(self, x: NDArray[np.float64]) -> float:
        """Fit the rotations R_i to positions ``x`` (into :attr:`rotations`), form the next global step's
        right-hand side b(R) (into :attr:`rhs`) and return E(x, R), without the soft-constraint term."""
        energy = float(_arap_iteration(self.owners, self.per_group, self.tail, self.head, self.w,
                                       self._weighted_edges, self._rest_squares, x, self.c, self._covariance, self.rotations, self.rhs, self._eigenvectors,
                                       self._warm))
        self._warm = True
        return energy

    def global_step(self, rhs: NDArray[np.float64], known_term: NDArray[np.float64],
                    soft_term: NDArray[np.float64]) -> NDArray[np.float64]:
        """(U, 3) positions of the unknown vertices minimising E for the rotations whose right-hand side
        b is ``rhs`` ((V, 3)): K_UU x_U = b_U − K_UK x_K (+ ω² u on soft vertices), one back-substitution
        of the reused factorisation for the three columns at once.  ``known_term`` = K_UK x_K and
        ``soft_term`` = ω² u come from :meth:`constant_terms`."""
        b = np.subtract(np.take(rhs, self.unknown, axis=0), known_term)    # take: 3x faster than rhs[unknown]
        if len(self.soft):
            b[self.soft] += soft_term
        solution: NDArray[np.float64] = self._solve(b)
        return solution

    def constant_terms(self, known_positions: NDArray[np.float64],
                       soft_targets: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """K_UK x_K and ω² u: the parts of the global step's right-hand side fixed for one handle position."""
        return self._coupling @ known_positions, self.omega2 * soft_targets


def _half_cotangents(rest: NDArray[np.float64], triangles: NDArray[np.int32]) -> NDArray[np.float64]:
    """(F, 3) ½ cot of each corner's angle, raw (libigl's cotmatrix_entries)."""
    p = rest[triangles]
    out = np.empty((len(p), 3))
    for corner in range(3):
        u = p[:, (corner + 1) % 3] - p[:, corner]
        v = p[:, (corner + 2) % 3] - p[:, corner]
        cross = np.linalg.norm(np.cross(u, v), axis=1)
        dot = np.einsum("ij,ij->i", u, v)
        out[:, corner] = 0.5 * np.divide(dot, cross, out=np.zeros_like(dot), where=cross > np.finfo(float).tiny)
    return out


@kernel
def _arap_iteration(owners: NDArray[np.int32], per_group: int, tail: NDArray[np.int32], head: NDArray[np.int32],
                    w: NDArray[np.float64], weighted_edges: NDArray[np.float64], rest_squares: float,
                    x: NDArray[np.float64], c: float,
                    covariance: NDArray[np.float64], rotations: NDArray[np.float64],
                    rhs: NDArray[np.float64], eigenvectors: NDArray[np.float64], warm: bool) -> float:
    """One local step and the next global step's right-hand side, in one pass, into preallocated arrays.

    ``weighted_edges`` (T, 3): w e for each rest edge e; ``rest_squares``: Σ w ‖e‖².

    ``covariance`` (V, 3, 3) ← S_i = Σ w e e'ᵀ; ``rotations`` (V, 3, 3) ← R_i = V Uᵀ of S_i = U Σ Vᵀ
    (det R = +1), the Jacobi iterations started from ``eigenvectors`` (V, 3, 3: the previous call's V
    of each vertex, where ``warm``) and leaving the new V there; ``rhs`` (V, 3) ← b_j = c Σ ±w (Σ_owners R) e (+ at an edge's tail, − at its head).
    Returns E(x, R) = c Σ w Σ_owners ‖e' − R e‖², from
    ‖e' − R e‖² = ‖e'‖² + ‖e‖² − 2 tr(R e e'ᵀ).
    """
    n = covariance.shape[0]
    n_owners = owners.shape[1]
    covariance[:, :, :] = 0.0
    group = np.empty((3, 3))
    squares = 0.0
    for g in range(owners.shape[0]):
        group[:, :] = 0.0
        for t in range(g * per_group, (g + 1) * per_group):
            d0 = x[tail[t], 0] - x[head[t], 0]
            d1 = x[tail[t], 1] - x[head[t], 1]
            d2 = x[tail[t], 2] - x[head[t], 2]
            squares += w[t] * (d0 * d0 + d1 * d1 + d2 * d2)
            e0, e1, e2 = weighted_edges[t, 0], weighted_edges[t, 1], weighted_edges[t, 2]
            group[0, 0] += e0 * d0
            group[0, 1] += e0 * d1
            group[0, 2] += e0 * d2
            group[1, 0] += e1 * d0
            group[1, 1] += e1 * d1
            group[1, 2] += e1 * d2
            group[2, 0] += e2 * d0
            group[2, 1] += e2 * d1
            group[2, 2] += e2 * d2
        for k in range(n_owners):
            i = owners[g, k]
            for row in range(3):
                for col in range(3):
                    covariance[i, row, col] += group[row, col]
    _fit_rotations(covariance, rotations, eigenvectors, warm)
    trace = 0.0
    for i in range(n):
        for r in range(3):
            for q in range(3):
                trace += rotations[i, r, q] * covariance[i, q, r]
    rhs[:, :] = 0.0
    total = group
    for g in range(owners.shape[0]):
        total[:, :] = 0.0
        for k in range(n_owners):
            i = owners[g, k]
            for r in range(3):
                for q in range(3):
                    total[r, q] += rotations[i, r, q]
        for t in range(g * per_group, (g + 1) * per_group):
            e0, e1, e2 = c * weighted_edges[t, 0], c * weighted_edges[t, 1], c * weighted_edges[t, 2]
            for r in range(3):
                value = total[r, 0] * e0 + total[r, 1] * e1 + total[r, 2] * e2
                rhs[tail[t], r] += value
                rhs[head[t], r] -= value
    energy: float = c * (n_owners * (squares + rest_squares) - 2.0 * trace)
    return energy


@kernel(inner=True)
def _fit_rotations(covariance: NDArray[np.float64], rotations: NDArray[np.float64],
                   eigenvectors: NDArray[np.float64], warm: bool) -> None:
    """``rotations[i]`` ← the rotation V Uᵀ nearest each 3×3 ``covariance[i]`` = U Σ Vᵀ (signed SVD:
    det U = det V = +1, the sign on the smallest singular value), from the cyclic Jacobi
    eigenvectors V of sᵀ s and U by Gram–Schmidt of s V (McAdams et al. 2011's route, without its
    quaternion tricks).  With ``warm`` the Jacobi sweeps of vertex i start from ``eigenvectors[i]``
    (Jacobi on gᵀ sᵀs g, nearly diagonal when s changed little since g was found: one or two sweeps
    instead of four to six); ``eigenvectors[i]`` ← the V found.  The sweeps stop when the
    off-diagonal entries are below 1e-12 of the trace (the rotation to about 1e-12: its energy
    error is second order, 1e-24; 1e-16 took one sweep more for nothing the iterations can see).  One loop
    over the vertices with the matrices indexed in place (no per-vertex call or array view: 1.4x
    faster than a per-vertex function)."""
    a, v, vs, u = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for i in range(covariance.shape[0]):
        if warm:                        # a ← (s g)ᵀ (s g) = gᵀ sᵀs g for the guess g
            for r in range(3):
                for q in range(3):
                    v[r, q] = eigenvectors[i, r, q]
            for r in range(3):
                for q in range(3):
                    vs[r, q] = covariance[i, r, 0] * v[0, q] + covariance[i, r, 1] * v[1, q] + covariance[i, r, 2] * v[2, q]
            for r in range(3):
                for q in range(r, 3):
                    a[r, q] = vs[0, r] * vs[0, q] + vs[1, r] * vs[1, q] + vs[2, r] * vs[2, q]
                    a[q, r] = a[r, q]
        else:
            for r in range(3):
                for q in range(r, 3):
                    a[r, q] = covariance[i, 0, r] * covariance[i, 0, q] + covariance[i, 1, r] * covariance[i, 1, q] + covariance[i, 2, r] * covariance[i, 2, q]
                    a[q, r] = a[r, q]
                    v[r, q] = v[q, r] = 1.0 if r == q else 0.0
        scale = a[0, 0] + a[1, 1] + a[2, 2]
        if not scale > 0.0:
            for r in range(3):
                for q in range(3):
                    rotations[i, r, q] = 1.0 if r == q else 0.0
                    eigenvectors[i, r, q] = rotations[i, r, q]
            continue
        a00, a11, a22, a01, a02, a12 = a[0, 0], a[1, 1], a[2, 2], a[0, 1], a[0, 2], a[1, 2]
        for sweep in range(12):     # cyclic Jacobi on the symmetric a, its six entries as scalars
            if a01 * a01 + a02 * a02 + a12 * a12 <= 1e-24 * scale * scale:
                break
            if a01 != 0.0:          # pair (0, 1), third index 2
                a00, a11, a02, a12, cos, sin = _jacobi_pair(a00, a11, a01, a02, a12)
                a01 = 0.0
                _rotate_columns(v, 0, 1, cos, sin)
            if a02 != 0.0:          # pair (0, 2), third index 1
                a00, a22, a01, a12, cos, sin = _jacobi_pair(a00, a22, a02, a01, a12)
                a02 = 0.0
                _rotate_columns(v, 0, 2, cos, sin)
            if a12 != 0.0:          # pair (1, 2), third index 0
                a11, a22, a01, a02, cos, sin = _jacobi_pair(a11, a22, a12, a01, a02)
                a12 = 0.0
                _rotate_columns(v, 1, 2, cos, sin)
        a[0, 0], a[1, 1], a[2, 2] = a00, a11, a22
        # order the eigenvectors by decreasing eigenvalue (the smallest singular value last)
        first, second, third = 0, 1, 2
        if a[first, first] < a[second, second]:
            first, second = second, first
        if a[second, second] < a[third, third]:
            second, third = third, second
        if a[first, first] < a[second, second]:
            first, second = second, first
        for r in range(3):
            vs[r, 0], vs[r, 1], vs[r, 2] = v[r, first], v[r, second], v[r, third]
        # det V = +1
        det = (vs[0, 0] * (vs[1, 1] * vs[2, 2] - vs[1, 2] * vs[2, 1]) - vs[0, 1] * (vs[1, 0] * vs[2, 2] - vs[1, 2] * vs[2, 0])
               + vs[0, 2] * (vs[1, 0] * vs[2, 1] - vs[1, 1] * vs[2, 0]))
        if det < 0.0:
            for r in range(3):
                vs[r, 2] = -vs[r, 2]
        for r in range(3):     # columns s v_1, s v_2
            u[r, 0] = covariance[i, r, 0] * vs[0, 0] + covariance[i, r, 1] * vs[1, 0] + covariance[i, r, 2] * vs[2, 0]
            u[r, 1] = covariance[i, r, 0] * vs[0, 1] + covariance[i, r, 1] * vs[1, 1] + covariance[i, r, 2] * vs[2, 1]
        norm = np.sqrt(u[0, 0] ** 2 + u[1, 0] ** 2 + u[2, 0] ** 2)
        for r in range(3):
            u[r, 0] /= norm
        dot = u[0, 0] * u[0, 1] + u[1, 0] * u[1, 1] + u[2, 0] * u[2, 1]
        for r in range(3):
            u[r, 1] -= dot * u[r, 0]
        norm = np.sqrt(u[0, 1] ** 2 + u[1, 1] ** 2 + u[2, 1] ** 2)
        if norm <= 1e-12 * np.sqrt(scale):        # rank one: any unit vector perpendicular to u_1
            k = 0 if abs(u[0, 0]) < 0.6 else 1
            dot = u[k, 0]
            for r in range(3):
                u[r, 1] = (1.0 if r == k else 0.0) - dot * u[r, 0]
            norm = np.sqrt(u[0, 1] ** 2 + u[1, 1] ** 2 + u[2, 1] ** 2)
        for r in range(3):
            u[r, 1] /= norm
        u[0, 2] = u[1, 0] * u[2, 1] - u[2, 0] * u[1, 1]
        u[1, 2] = u[2, 0] * u[0, 1] - u[0, 0] * u[2, 1]
        u[2, 2] = u[0, 0] * u[1, 1] - u[1, 0] * u[0, 1]
        for r in range(3):
            for q in range(3):
                rotations[i, r, q] = vs[r, 0] * u[q, 0] + vs[r, 1] * u[q, 1] + vs[r, 2] * u[q, 2]
                eigenvectors[i, r, q] = vs[r, q]


@kernel(inner=True)
def _jacobi_pair(app: float, aqq: float, apq: float, arp: float,
                 arq: float) -> tuple[float, float, float, float, float, float]:
    """One Jacobi rotation J = [[c, s], [−s, c]] in the (p, q) plane of a symmetric 3×3 a, zeroing
    a_pq (Golub & Van Loan's symmetric Schur step): the new a_pp, a_qq, a_rp, a_rq (r the third
    index) and (c, s)."""
    theta = (aqq - app) / (2.0 * apq)
    t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
    cos = 1.0 / np.sqrt(t * t + 1.0)
    sin = t * cos
    return app - t * apq, aqq + t * apq, cos * arp - sin * arq, sin * arp + cos * arq, cos, sin


@kernel(inner=True)
def _rotate_columns(v: NDArray[np.float64], p: int, q: int, cos: float, sin: float) -> None:
    """v ← v J for the Jacobi rotation J in the (p, q) plane."""
    for k in range(3):
        vkp, vkq = v[k, p], v[k, q]
        v[k, p], v[k, q] = cos * vkp - sin * vkq, sin * vkp + cos * vkq
