"""Detail transfer (coating) and blending: Laplacian systems whose right-hand side is copied from other shapes."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..linalg import factorize
from ..mesh import Mesh
from ._constraints import Constraints, vertex_ids
from ._editing import _coordinates
from ._linear import LeastSquares, delta_operator, similarity_operator

__all__ = ["detail_transfer", "blend", "local_frames"]


def detail_transfer(mesh: Mesh, *, base: Mesh, target: Mesh, weights: str = "cotan", omega: float = 0.1,
                    frames: bool = True) -> Mesh:
    """Put the detail of ``mesh`` over ``base`` onto ``target``: coating, multiresolution editing.

    The detail is the high-pass part of ``mesh``: its differential coordinates minus those of
    its smooth ``base`` (same connectivity), ξ = L_B (M − B), and the displacement d = M − B,
    both written in the local frames of ``base`` (vertex normal, a tangent towards the first
    neighbour) and rebuilt in the frames of ``target`` (ξ', d').  The result minimises

        ‖L_T x − (L_T T + ξ')‖² + ω² ‖x − (T + d')‖²

    with L_T the row-normalised Laplacian of ``target``: the detail is copied into the
    right-hand side (Sorkine et al. 2004, §"coating transfer"), and the weak positional term
    (ω small) fixes the low frequencies the Laplacian does not see.  ``target = base`` gives
    ``mesh`` back, and a rigid motion of ``base`` gives the same motion of ``mesh`` (exactly, with
    ``frames=True``).

    References: O. Sorkine, D. Cohen-Or, Y. Lipman, M. Alexa, C. Rössl, H.-P. Seidel,
    "Laplacian Surface Editing", Symposium on Geometry Processing 2004; M. Botsch, O. Sorkine,
    "On Linear Variational Surface Deformation Methods", IEEE TVCG 14(1), 2008
    (multiresolution editing).

    Parameters
    ----------
    mesh : Mesh
        The detailed surface M.
    base : Mesh
        M smoothed (e.g. by :func:`meshforge.smoothing.implicit_fairing`), same faces.
    target : Mesh
        The new base T (B edited, deformed, or another smooth shape), same faces.
    weights : {"cotan", "uniform", "inverse-length", "gaussian"}, default "cotan"
    omega : float, default 0.1
        Weight of the positional term (relative to the Laplacian rows).
    frames : bool, default True
        Rotate the detail with the base's local frames (False: copy the vectors as they are).
    """
    for name, other in (("base", base), ("target", target)):
        _same_faces(mesh, other, name)
    omega = check_real("omega", omega, minimum=0.0, exclusive=True, maximum=1e150)
    base_l, _ = delta_operator(base, weights)
    target_l, _ = delta_operator(target, weights)
    xi = base_l @ (mesh.vertices - base.vertices)
    displacement = np.asarray(mesh.vertices - base.vertices)
    if frames:
        f_base, f_target = local_frames(base), local_frames(target)
        xi = np.einsum("vij,vj->vi", f_target, np.einsum("vji,vj->vi", f_base, xi))
        displacement = np.einsum("vij,vj->vi", f_target, np.einsum("vji,vj->vi", f_base, displacement))
    t = np.asarray(target.vertices, dtype=np.float64)
    rhs_delta = target_l @ t + xi
    normal = sp.csc_array(target_l.T @ target_l + omega * omega * sp.eye_array(mesh.n_vertices))
    solve = factorize(normal, symmetric=True, what="detail transfer")
    return target.moved(solve(target_l.T @ rhs_delta + omega * omega * (t + displacement)))


def blend(first: Mesh, second: Mesh, *, weight: ArrayLike = 0.5, region: ArrayLike | None = None, method: str = "naive",
          weights: str = "cotan") -> Mesh:
    """Blend two shapes of the same connectivity through their differential coordinates.

    With t_i = ``weight`` (a number or one per vertex, in [0, 1]), the blended target is
    p_i = (1 − t_i) v¹_i + t_i v²_i and δ*_i = (1 − t_i) δ¹_i + t_i δ²_i.  The vertices of
    ``region`` (default: those with 0 < t_i < 1, the seam where the shapes mix) are solved for,
    the others stay at p: the rows of both shapes are concatenated in one system, each vertex
    keeping its own side's δ,

        min Σ_i ‖L(x)_i − δ*_i‖²   (naive)   or   Σ_i ‖T_i(x) δ*_i − L(x)_i‖²   (``"lse"``),

    with L the row-normalised Laplacian of p.  t = 0 gives ``first``, t = 1 gives ``second``.
    Stitching: give t = 0 on one part, 1 on the other and a seam region between (solved with
    each side's own δ), and the seam takes the detail of both while joining them smoothly.

    Reference: O. Sorkine et al., "Laplacian Surface Editing", SGP 2004 (blending, transplanting).

    Parameters
    ----------
    first, second : Mesh
        Same faces.
    weight : float or (V,) array, default 0.5
    region : vertex indices or (V,) bool mask, optional
    method : {"naive", "lse"}, default "naive"
    weights : {"cotan", "uniform", "inverse-length", "gaussian"}, default "cotan"
    """
    _same_faces(first, second, "second")
    if method not in ("naive", "lse"):
        raise ParameterError(f"unknown method {method!r}; blend uses 'naive' or 'lse'")
    t = np.broadcast_to(np.asarray(weight, dtype=np.float64), (first.n_vertices,)) if np.ndim(weight) == 0 \
        else np.asarray(weight, dtype=np.float64)
    if t.shape != (first.n_vertices,) or not np.all((t >= 0) & (t <= 1)):
        raise ParameterError(f"weight must be a number or one number per vertex ({first.n_vertices}), "
                             "each in [0, 1]")
    blended = (1 - t)[:, None] * first.vertices + t[:, None] * second.vertices
    target = first.moved(blended)
    first_l, _ = delta_operator(first, weights)
    second_l, _ = delta_operator(second, weights)
    deltas = (1 - t)[:, None] * (first_l @ first.vertices) + t[:, None] * (second_l @ second.vertices)
    laplacian, degree = delta_operator(target, weights)
    ids = np.flatnonzero((t > 0) & (t < 1)) if region is None else vertex_ids(first, region, "region")
    if not len(ids):
        return target
    constraints = Constraints(target, np.zeros(0, dtype=np.int64), None, ids, constraint="hard", degree=degree)
    constraints.check_determined(target, similarity=method == "lse", what="blend")
    known = blended[constraints.known]
    x = np.array(blended)
    none = np.zeros(0, dtype=np.int64)
    if method == "naive":
        system = LeastSquares(laplacian, deltas, constraints.unknown, constraints.known, none, 1.0, what="blend")
        x[constraints.unknown] = system.solve(known, np.zeros((0, 3)))
    else:
        similarity, degenerate = similarity_operator(laplacian, blended, deltas)
        matrix = sp.csr_array(sp.kron(laplacian, sp.eye_array(3), format="csr") - similarity)
        rhs = np.where(degenerate[:, None], deltas, 0.0).reshape(-1, 1)
        system = LeastSquares(matrix, rhs, _coordinates(constraints.unknown), _coordinates(constraints.known), none,
                              1.0, what="blend")
        x[constraints.unknown] = system.solve(known.reshape(-1, 1), np.zeros((0, 1))).reshape(-1, 3)
    return first.moved(x)


def local_frames(mesh: Mesh) -> NDArray[np.float64]:
    """(V, 3, 3) orthonormal frames [t, b, n] as columns: n the vertex normal, t the direction to
    the vertex's first neighbour (lowest index) projected on the tangent plane, b = n × t.
    Vertices where either is undefined get the identity."""
    from ..geometry.normals import vertex_normals

    n = mesh.n_vertices
    normal = vertex_normals(mesh, weights="area")
    edges = np.asarray(mesh.edges)
    both = np.concatenate([edges, edges[:, ::-1]])
    order = np.lexsort((both[:, 1], both[:, 0]))
    first_of = np.full(n, -1)
    starts = np.unique(both[order, 0], return_index=True)
    first_of[starts[0]] = both[order[starts[1]], 1]
    frames = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    has = first_of >= 0
    tangent = np.zeros((n, 3))
    tangent[has] = mesh.vertices[first_of[has]] - mesh.vertices[has]
    tangent -= np.einsum("ij,ij->i", tangent, normal)[:, None] * normal
    length = np.linalg.norm(tangent, axis=1)
    ok = has & (length > 1e-12 * max(mesh.bbox_diagonal, np.finfo(float).tiny)) & \
        (np.linalg.norm(normal, axis=1) > 0.5)
    t = tangent[ok] / length[ok, None]
    frames[ok] = np.stack([t, np.cross(normal[ok], t), normal[ok]], axis=2)
    return frames


def _same_faces(mesh: Mesh, other: Mesh, name: str) -> None:
    if (other.n_vertices != mesh.n_vertices or other.n_faces != mesh.n_faces
            or not np.array_equal(other.face_indices, mesh.face_indices)
            or not np.array_equal(other.face_offsets, mesh.face_offsets)):
        raise ParameterError(f"{name} must have the same vertices and faces (connectivity) as the mesh: "
                             f"{other.n_vertices} vertices / {other.n_faces} faces against "
                             f"{mesh.n_vertices} / {mesh.n_faces}")
