"""Sharp edges and feature corners from dihedral angles, as PMP's ``features``.

The dihedral angle of an edge with two faces is the angle between their unit normals n₀, n₁
(0 where the surface is flat, 90° on a cube's edge).  An edge is *sharp* when that angle
exceeds the feature angle θ, tested as n₀ · n₁ < cos θ (PMP's ``detect_features``).  At
θ equal to an angle of the mesh rounding decides (cos 90° is 6e-17 in floating point, so a
cube's edges are sharp at θ = 90): choose θ between the angles that occur.  Edges
without exactly two faces — boundary edges (one face) and non-manifold edges (three or more) —
have no dihedral angle and are never sharp here; callers that treat them as features add
them (subdivision and corner normals always split at them).  A face of zero area has normal 0,
so its edges count as 90°.

A *feature corner* is a vertex on a number of feature edges other than 0 and 2: the end of a
feature line or a junction of several, where a feature curve has no tangent.  Remeshing and
decimation pin such vertices; the vertices on exactly two feature edges may slide along them.

All functions take any polygon mesh and index edges as the rows of :attr:`Mesh.edges
<meshforge.Mesh.edges>`.

Reference: D. Sieger, M. Botsch, *The Polygon Mesh Processing Library* (``pmp::detect_features``).
"""

from __future__ import annotations

import math

from typing import SupportsFloat, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..mesh import Mesh

__all__ = ["dihedral_angles", "sharp_edges", "feature_corners"]


def dihedral_angles(mesh: Mesh) -> np.ndarray:
    """(E,) angle in degrees between the normals of the two faces of each edge; NaN for edges
    without exactly two faces (boundary and non-manifold edges).

    Computed as atan2(|n₀ × n₁|, n₀ · n₁), accurate near 0° and 180°.
    """
    n0, n1, two = _edge_face_normals(mesh)
    angles = np.full(len(two), np.nan)
    angles[two] = np.degrees(np.arctan2(np.linalg.norm(np.cross(n0, n1), axis=1), _dot(n0, n1)))
    return angles


def sharp_edges(mesh: Mesh, *, feature_angle: float = 45.0) -> np.ndarray:
    """(E,) bool: the edges whose two faces meet at a dihedral angle above ``feature_angle`` degrees.

    n₀ · n₁ < cos θ, as PMP's ``detect_features(mesh, angle)``; boundary and non-manifold edges
    are not marked (see the module docstring).

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh.
    feature_angle : float, default 45.0
        θ in degrees, at least 0; 180 or more marks nothing, 0 every edge that is not flat.
    """
    angle = _check_feature_angle(feature_angle)
    n0, n1, two = _edge_face_normals(mesh)
    sharp = np.zeros(len(two), dtype=bool)
    sharp[two] = _dot(n0, n1) < math.cos(math.radians(min(angle, 180.0)))
    return sharp


def feature_corners(mesh: Mesh, sharp: ArrayLike) -> NDArray[np.bool_]:
    """(V,) bool: the vertices on a number of feature edges other than 0 and 2.

    ``sharp`` is an (E,) bool mask over :attr:`Mesh.edges <meshforge.Mesh.edges>` (for example
    :func:`sharp_edges`, or it or-ed with the boundary edges).
    """
    sharp = np.asarray(sharp, dtype=bool)
    if sharp.shape != (len(mesh.edges),):
        raise ParameterError(f"sharp must be one bool per edge ({len(mesh.edges)}), got shape {sharp.shape}")
    count = np.bincount(mesh.edges[sharp].ravel(), minlength=mesh.n_vertices)
    return cast("NDArray[np.bool_]", (count != 0) & (count != 2))  # ndarray.__ne__ is typed Any


def _check_feature_angle(feature_angle: SupportsFloat | str) -> float:
    try:
        angle = float(feature_angle)
    except (TypeError, ValueError):
        raise ParameterError(f"feature_angle must be a number of degrees, got {feature_angle!r}") from None
    if not angle >= 0:
        raise ParameterError(f"feature_angle must be >= 0 degrees, got {feature_angle}")
    return angle


def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row dot products summed x, y, z in that order (the rounding of a scalar loop, like PMP's)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _edge_face_normals(mesh: Mesh) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Unit normals (k, 3) of the first and second face of the ``two`` (E,) edges with exactly two faces."""
    offsets, corners = mesh.edge_corners
    two = np.diff(offsets) == 2
    first = corners[offsets[:-1][two]]
    faces = mesh.corner_faces
    normals = mesh.face_normals
    return normals[faces[first]], normals[faces[corners[offsets[:-1][two] + 1]]], two
