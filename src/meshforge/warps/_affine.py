"""Affine maps x ↦ A x + b: rotate, scale, translate, mirror, and any 3 x 3 / 4 x 4 matrix."""

from __future__ import annotations

import math

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..mesh import Mesh
from ._apply import AXES, apply_point_map, center_of, check_point

__all__ = ["affine", "rotate", "scale", "translate", "mirror", "rotation_matrix"]

_LIMIT = 1e100  # factors and offsets beyond this overflow the face areas of any real mesh


def affine(mesh: Mesh, matrix: ArrayLike, *, offset: ArrayLike | None = None) -> Mesh:
    """``mesh`` moved by the affine map x ↦ A x + b; a mirroring A also reverses the faces.

    Positions p' = A p + b; normals (attributes ``"normal"``) n' ∝ A⁻ᵀ n, renormalised; tangents
    t' ∝ A t.  When det A < 0 the map reverses orientation, so every face's corner order is
    reversed too (and its corner attributes with it): outward normals stay outward and the signed
    volume is multiplied by |det A|.

    Parameters
    ----------
    mesh : Mesh
    matrix : (3, 3), (3, 4) or (4, 4) array_like
        A, or [A | b] (the last row of a 4 x 4 matrix must be 0 0 0 1).
    offset : (3,) array_like, optional
        b (added to a translation already in ``matrix``).

    Raises
    ------
    ParameterError
        A non-finite or singular matrix (det A = 0 flattens the mesh).
    """
    A, b = _split_matrix(matrix)
    if offset is not None:
        b = b + check_point("offset", offset, limit=_LIMIT)
    det = float(np.linalg.det(A))
    if not det or not math.isfinite(det):
        raise ParameterError(f"matrix must be invertible (det A = {det:g}); a singular map flattens the mesh")

    def point_map(points: NDArray[np.float64], jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        # x A₀ + y A₁ + z A₂ + b column by column: no BLAS call (its threads stall on a busy machine)
        moved = points[:, 0:1] * A[:, 0] + points[:, 1:2] * A[:, 1] + points[:, 2:3] * A[:, 2] + b
        return moved, (np.broadcast_to(A, (len(points), 3, 3)) if jacobian else None)

    return apply_point_map(mesh, point_map, reverses=det < 0)


def rotate(mesh: Mesh, *, angle: float, axis: str | ArrayLike = "z", center: ArrayLike | None = None) -> Mesh:
    """``mesh`` rotated by ``angle`` degrees about an axis through ``center`` (right-hand rule).

    Rodrigues' formula R = I + sin θ K + (1 − cos θ) K², K the cross-product matrix of the unit
    axis (O. Rodrigues, *Des lois géométriques qui régissent les déplacements d'un système solide
    dans l'espace*, J. Math. Pures Appl. 5, 1840).

    Parameters
    ----------
    angle : float
        θ in degrees.
    axis : "x", "y", "z" or (3,) array_like, default "z"
        The rotation axis (a vector need not be unit length).
    center : (3,) array_like, optional
        A point of the axis; default the centre of the bounding box.
    """
    R = rotation_matrix(angle, axis)
    c = center_of(mesh, "center", center)
    return affine(mesh, R, offset=c - R @ c)


def scale(mesh: Mesh, *, factor: float | Sequence[float] | NDArray[Any], center: ArrayLike | None = None) -> Mesh:
    """``mesh`` scaled by ``factor`` (one number, or one per axis) about ``center``.

    p' = c + diag(s) (p − c).  Volumes are multiplied by s_x s_y s_z; a negative product mirrors,
    and the faces are reversed to stay outward (see :func:`affine`).

    Parameters
    ----------
    factor : float or (3,) array_like
        Non-zero factors with |s| in [1e-100, 1e100].
    center : (3,) array_like, optional
        The fixed point; default the centre of the bounding box.
    """
    factors = np.broadcast_to(np.asarray(factor, dtype=object), (3,)) if np.ndim(factor) == 0 else factor
    try:
        s = np.array([check_real("scale factor", f, minimum=-_LIMIT, maximum=_LIMIT)
                      for f in factors])  # type: ignore[union-attr]  # a single number was broadcast to three above
    except TypeError:
        raise ParameterError(f"scale factor must be a number or three numbers, got {factor!r}") from None
    if s.shape != (3,) or np.any(np.abs(s) < 1 / _LIMIT):
        raise ParameterError(f"scale factor must be one or three numbers with |factor| >= {1 / _LIMIT:g} "
                             f"(0 flattens the mesh), got {factor!r}")
    c = center_of(mesh, "center", center)
    return affine(mesh, np.diag(s), offset=c - s * c)


def translate(mesh: Mesh, *, offset: ArrayLike) -> Mesh:
    """``mesh`` moved by ``offset``: p' = p + b."""
    return affine(mesh, np.eye(3), offset=check_point("offset", offset, limit=_LIMIT))


def mirror(mesh: Mesh, *, axis: str | ArrayLike = "x", center: ArrayLike | None = None) -> Mesh:
    """``mesh`` reflected in the plane through ``center`` with normal ``axis``; faces reversed to stay outward.

    The Householder reflection H = I − 2 n nᵀ (unit n), p' = c + H (p − c); det H = −1, so every
    face's corner order is reversed (see :func:`affine`) and the signed volume stays positive.

    Parameters
    ----------
    axis : "x", "y", "z" or (3,) array_like, default "x"
        The plane's normal: "x" mirrors x ↦ −x about the centre.
    center : (3,) array_like, optional
        A point of the plane; default the centre of the bounding box.
    """
    n = _unit_axis(axis)
    H = np.eye(3) - 2.0 * np.outer(n, n)
    c = center_of(mesh, "center", center)
    return affine(mesh, H, offset=c - H @ c)


def rotation_matrix(angle: float, axis: str | ArrayLike = "z") -> NDArray[np.float64]:
    """(3, 3) rotation by ``angle`` degrees about ``axis`` (right-hand rule), by Rodrigues' formula.

    Quarter turns about a coordinate axis are exact (their sines and cosines are rounded to 0, ±1).
    """
    degrees = check_real("rotation angle", angle)
    theta = math.radians(degrees)
    k = _unit_axis(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    quarter = degrees % 90 == 0
    s = float(round(math.sin(theta))) if quarter else math.sin(theta)
    c = float(round(math.cos(theta))) if quarter else math.cos(theta)
    rotation: NDArray[np.float64] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    return rotation


def _unit_axis(axis: str | ArrayLike) -> NDArray[np.float64]:
    if isinstance(axis, str):
        if axis.lower() not in AXES:
            raise ParameterError(f"axis must be 'x', 'y', 'z' or three numbers, got {axis!r}")
        unit: NDArray[np.float64] = np.eye(3)[AXES[axis.lower()]]
        return unit
    v = check_point("axis", axis)
    length = float(np.linalg.norm(v))
    if not length > 0:
        raise ParameterError(f"axis must be a non-zero vector, got {v.tolist()}")
    return v / length


def _split_matrix(matrix: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    try:
        m = np.asarray(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"matrix must be a 3 x 3, 3 x 4 or 4 x 4 array of numbers, got {matrix!r}") from None
    if m.shape not in ((3, 3), (3, 4), (4, 4)):
        raise ParameterError(f"matrix must be 3 x 3, 3 x 4 or 4 x 4, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ParameterError("matrix must be finite (it holds NaN or infinity)")
    if m.shape == (4, 4) and not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
        raise ParameterError(f"the last row of a 4 x 4 affine matrix must be 0 0 0 1, got {m[3].tolist()}")
    # mypy narrows m.shape by the membership test above and calls the comparison impossible
    return m[:3, :3].copy(), (m[:3, 3].copy() if m.shape[1] == 4 else np.zeros(3))  # type: ignore[comparison-overlap]
