"""Apply a per-point map with its Jacobian to a mesh: positions, normals, tangents and face orientation.

A smooth map x ↦ F(x) with Jacobian J moves a surface's tangent vectors by J and its normals
by the inverse transpose J⁻ᵀ (Barr 1984, §2: n' = det(J) J⁻ᵀ n, the cofactor matrix, which
differs from J⁻ᵀ n by a positive factor where det J > 0).  Where det J < 0 the map reverses
orientation, so a map that reverses it everywhere (a mirror) also reverses the corner order of
every face: the faces keep facing outwards and the signed volume keeps its sign.
"""

from __future__ import annotations

from collections.abc import Callable

from collections.abc import Mapping
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..mesh import Mesh

PointMap = Callable[[np.ndarray, bool], "tuple[np.ndarray, np.ndarray | None]"]
"""``map(points (n, 3), jacobian: bool) -> (moved (n, 3), J (n, 3, 3) or None)``."""

_NORMAL, _TANGENT = "normal", "tangent"


def apply_point_map(mesh: Mesh, point_map: PointMap, *, reverses: bool | None = None) -> Mesh:
    """``mesh`` with every vertex moved by ``point_map`` and its attributes carried along.

    Vertex, corner and face attributes named ``"normal"`` are transformed by J⁻ᵀ (evaluated at
    the vertex, the corner's vertex and the face's centroid) and renormalised; ``"tangent"``
    (its first three components) by J.  Every other attribute is kept.  ``reverses`` says whether
    the map reverses orientation everywhere (an affine map knows from its determinant); ``None``
    decides from det J at the vertices (all negative: reverse the faces).
    """
    needs_jacobian = reverses is None or _has_vectors(mesh)
    moved, jacobian = point_map(mesh.vertices, needs_jacobian)
    if reverses is None:
        assert jacobian is not None  # asked for (needs_jacobian)
        det = _determinants(jacobian)
        reverses = bool(len(det)) and bool(np.all(det < 0))
    vertex = _moved_vectors(mesh.vertex_attributes, lambda: jacobian)
    corner = _moved_vectors(mesh.corner_attributes,  # jacobian was asked for when there are vectors to move
                            lambda: jacobian[mesh.face_indices])  # type: ignore[index]
    face = _moved_vectors(mesh.face_attributes, lambda: point_map(_face_centroids(mesh), True)[1])
    if not (reverses and mesh.n_faces):  # the same faces: their checks and connectivity caches carry over
        return mesh.copy_with(vertices=moved, vertex_attributes=vertex, face_attributes=face,
                              corner_attributes=corner)
    order = reversed_corners(mesh)
    corner = {name: values[order] for name, values in corner.items()}
    return Mesh(moved, mesh.face_indices[order], face_offsets=mesh.face_offsets, vertex_attributes=vertex,
                face_attributes=face, corner_attributes=corner,
                allow_degenerate_faces=True)  # reversed faces repeat a vertex only where the input's did


def reversed_corners(mesh: Mesh) -> NDArray[np.int64]:
    """(C,) corner permutation that reverses every face's corner order in place, keeping its first
    corner first ((a, b, c, d) becomes (a, d, c, b)), so the CSR offsets stay valid."""
    starts = mesh.face_offsets[:-1].astype(np.int64)
    owner = mesh.corner_faces
    degrees = mesh.face_degrees.astype(np.int64)[owner]
    local = np.arange(mesh.n_corners, dtype=np.int64) - starts[owner]
    return cast("NDArray[np.int64]", starts[owner] + np.mod(-local, degrees))  # np.mod of int64: Any


def _has_vectors(mesh: Mesh) -> bool:
    return any(name in table for table in (mesh.vertex_attributes, mesh.corner_attributes, mesh.face_attributes)
               for name in (_NORMAL, _TANGENT))


def _moved_vectors(table: Mapping[str, NDArray[Any]],
                   jacobians: Callable[[], NDArray[np.float64] | None]) -> dict[str, NDArray[Any]]:
    """``table`` with its normal / tangent entries moved by the Jacobians (computed on demand)."""
    out = dict(table)
    for name in (_NORMAL, _TANGENT):
        values = out.get(name)
        if values is None or values.dtype.kind != "f" or values.ndim != 2 or values.shape[1] < 3:
            continue
        J = jacobians()
        assert J is not None  # asked for whenever there are vectors to move
        vectors = values[:, :3].astype(np.float64)
        if name == _NORMAL:  # J⁻ᵀ n, as the cofactor matrix cof(J) n = det(J) J⁻ᵀ n times sign(det J)
            moved = np.einsum("nij,nj->ni", _cofactor(J), vectors) * np.sign(_determinants(J))[:, None]
        else:
            moved = np.einsum("nij,nj->ni", J, vectors)
        length = np.linalg.norm(moved, axis=1, keepdims=True)
        moved = np.divide(moved, length, out=np.zeros_like(moved), where=length > 0)
        out[name] = np.concatenate([moved, values[:, 3:]], axis=1).astype(values.dtype)
    return out


def _determinants(J: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n,) det J = J₀ · (J₁ × J₂) of (n, 3, 3) matrices (a batched LAPACK call costs ~2 µs a matrix)."""
    return cast("NDArray[np.float64]", np.einsum("ni,ni->n", J[:, :, 0], np.cross(J[:, :, 1], J[:, :, 2])))  # einsum: Any


def _cofactor(J: np.ndarray) -> np.ndarray:
    """(n, 3, 3) cofactor matrices det(J) J⁻ᵀ, without an inverse: the columns' cross products."""
    a, b, c = J[:, :, 0], J[:, :, 1], J[:, :, 2]
    return np.stack([np.cross(b, c), np.cross(c, a), np.cross(a, b)], axis=2)


def _face_centroids(mesh: Mesh) -> np.ndarray:
    sums = np.add.reduceat(mesh.vertices[mesh.face_indices], mesh.face_offsets[:-1], axis=0)
    return sums / mesh.face_degrees[:, None]


# ---------------------------------------------------------------------- parameter helpers
AXES = {"x": 0, "y": 1, "z": 2}


def axis_index(name: str, value: str | int) -> int:
    """0, 1 or 2 for an axis given as "x"/"y"/"z" (any case) or 0/1/2."""
    if isinstance(value, str) and value.lower() in AXES:
        return AXES[value.lower()]
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and 0 <= int(value) <= 2:
        return int(value)
    raise ParameterError(f"{name} must be 'x', 'y' or 'z', got {value!r}")


def check_point(name: str, value: ArrayLike, *, limit: float = 1e100) -> NDArray[np.float64]:
    """A finite (3,) float point (or vector) with coordinates within ±``limit``."""
    try:
        point = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be three numbers, got {value!r}") from None
    if point.shape != (3,):
        raise ParameterError(f"{name} must be three numbers, got {value!r}")
    if not np.all(np.isfinite(point)) or np.any(np.abs(point) > limit):
        raise ParameterError(f"{name} must be finite and within ±{limit:g}, got {point.tolist()}")
    return point


def center_of(mesh: Mesh, name: str, center: ArrayLike | None) -> NDArray[np.float64]:
    """``center`` checked, or the centre of the mesh's bounding box when ``None``."""
    if center is None:
        centre: NDArray[np.float64] = mesh.bounds.mean(axis=0)
        return centre
    return check_point(name, center)
