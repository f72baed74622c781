"""Barr's global deformations: twist, taper and bend about a coordinate axis (Barr 1984).

Each is a map of the coordinates (x, y, z) with a closed-form Jacobian, applied per vertex;
normals follow by the inverse transpose of the Jacobian (Barr's normal transformation rule).
All are written as a displacement added to the input point, so a zero amount is the identity
to the last bit.

A. H. Barr, *Global and Local Deformations of Solid Primitives*, Computer Graphics
(SIGGRAPH '84) 18(3):21–30, 1984.
"""

from __future__ import annotations

import math

from collections.abc import Iterable
from typing import SupportsFloat

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_interval, check_real
from ..mesh import Mesh
from ._apply import apply_point_map, axis_index, center_of

__all__ = ["twist", "taper", "bend"]

_NAMES = "xyz"


def twist(mesh: Mesh, *, angle: float, axis: str | int = "z", center: ArrayLike | None = None) -> Mesh:
    """``mesh`` twisted about an axis: each cross-section turned by an angle growing along the axis.

    Barr's twist about z with θ = f(z) = k (z − z_c):

        X = x cos θ − y sin θ,   Y = x sin θ + y cos θ,   Z = z

    (x, y measured from the axis through ``center``), with k = ``angle`` / L, L the extent of
    the mesh along the axis: the two ends turn ``angle`` degrees against each other.  The map
    keeps volumes (det J = 1).  About "x" the turned plane is (y, z), about "y" it is (z, x).

    Barr 1984, §3 (twisting).

    Parameters
    ----------
    mesh : Mesh
    angle : float
        Total twist in degrees between the mesh's lowest and highest points along the axis;
        positive turns counter-clockwise seen from the axis' positive end (right-hand rule).
    axis : "x", "y" or "z", default "z"
    center : (3,) array_like, optional
        A point of the twist axis (where θ = 0); default the centre of the bounding box.
    """
    a, u, v, c, length = _frame(mesh, axis, center)
    k = math.radians(check_real("twist angle", angle)) / length if length > 0 else 0.0

    def point_map(p: NDArray[np.float64], jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        du, dv, ds = p[:, u] - c[u], p[:, v] - c[v], p[:, a] - c[a]
        theta = k * ds
        S, C_1 = np.sin(theta), _cos_minus_one(theta)
        out = p.copy()
        out[:, u] += C_1 * du - S * dv
        out[:, v] += S * du + C_1 * dv
        if not jacobian:
            return out, None
        J = _identity(len(p))
        C = C_1 + 1.0
        J[:, u, u], J[:, u, v], J[:, u, a] = C, -S, -k * (S * du + C * dv)
        J[:, v, u], J[:, v, v], J[:, v, a] = S, C, k * (C * du - S * dv)
        return out, J

    return apply_point_map(mesh, point_map, reverses=False)


def taper(mesh: Mesh, *, factor: float, axis: str | int = "z", center: ArrayLike | None = None) -> Mesh:
    """``mesh`` tapered along an axis: cross-sections scaled by a factor that changes linearly along it.

    Barr's taper along z with r = f(z) = 1 + a (z − z_c):

        X = r x,   Y = r y,   Z = z

    (x, y measured from the axis through ``center``), with a = ``factor`` / L, L the extent of
    the mesh along the axis: the scale grows by ``factor`` from the lowest to the highest point.
    The cross-section through ``center`` keeps its size.  r must stay positive over the mesh
    (r ≤ 0 would collapse or turn the cross-sections inside out).

    Barr 1984, §3 (tapering).

    Parameters
    ----------
    mesh : Mesh
    factor : float
        Change of the scale r over the mesh's extent along the axis (0: no taper).
    axis : "x", "y" or "z", default "z"
    center : (3,) array_like, optional
        A point of the taper axis (where r = 1); default the centre of the bounding box.
    """
    a, u, v, c, length = _frame(mesh, axis, center)
    f = check_real("taper factor", factor)
    rate = f / length if length > 0 else 0.0
    if mesh.n_vertices and rate:
        t = (mesh.vertices[:, a] - c[a]) / length
        low, high = float(t.min()), float(t.max())
        if not np.all(1.0 + rate * (mesh.vertices[:, a] - c[a]) > 0):
            lo = -1.0 / high if high > 0 else -math.inf
            hi = -1.0 / low if low < 0 else math.inf
            raise ParameterError(f"taper factor {factor} makes the scale 1 + factor·(s − s_c)/L reach zero on this "
                                 f"mesh (the cross-sections would collapse); accepted: {lo:.6g} < factor < {hi:.6g}")

    def point_map(p: NDArray[np.float64], jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        du, dv, ds = p[:, u] - c[u], p[:, v] - c[v], p[:, a] - c[a]
        r_1 = rate * ds
        out = p.copy()
        out[:, u] += r_1 * du
        out[:, v] += r_1 * dv
        if not jacobian:
            return out, None
        J = _identity(len(p))
        J[:, u, u] = J[:, v, v] = 1.0 + r_1
        J[:, u, a], J[:, v, a] = rate * du, rate * dv
        return out, J

    return apply_point_map(mesh, point_map, reverses=False)


def bend(mesh: Mesh, *, angle: float, axis: str | int = "z", toward: str | int | None = None,
         center: ArrayLike | None = None, region: Iterable[SupportsFloat] | None = None) -> Mesh:
    """``mesh`` bent: the part of it in a region along ``axis`` curved into a circular arc toward ``toward``.

    Barr's bend of the y axis toward z (about an axis parallel to x), with bending rate k, centre
    y₀ and bent region y_min ≤ y ≤ y_max; ŷ = clamp(y, y_min, y_max), θ = k (ŷ − y₀):

        X = x
        Y = −sin θ (z − 1/k) + y₀ + cos θ (y − ŷ)
        Z =  cos θ (z − 1/k) + 1/k + sin θ (y − ŷ)

    (z measured from ``center``).  Inside the region the line z = 0 becomes an arc of radius
    1/k; outside it the mesh moves rigidly with the region's ends (the (y − ŷ) terms).  Here
    k = ``angle`` / (y_max − y_min), so the region's ends turn ``angle`` degrees against each
    other; positive bends toward +``toward`` (the centre of curvature sits at z = 1/k).  The
    map folds where z ≥ 1/k inside the region (det J = 1 − k z), so the angle must keep the
    radius beyond the mesh's thickness there.

    Barr 1984, §3 (bending), with his parameters: k, y₀ = ``center``'s coordinate along the
    axis, [y_min, y_max] = ``region``.

    Parameters
    ----------
    mesh : Mesh
    angle : float
        Bend in degrees between the two ends of the region.
    axis : "x", "y" or "z", default "z"
        The direction that is bent (Barr's y).
    toward : "x", "y" or "z", optional
        The direction the axis curves toward (Barr's z); default the next axis after ``axis``
        (x → y, y → z, z → x).
    center : (3,) array_like, optional
        Where the bend is centred (θ = 0; Barr's y₀) and the neutral line through it; default
        the centre of the bounding box.
    region : (2,) array_like, optional
        (y_min, y_max): the coordinates along ``axis`` between which the mesh is bent; default
        the mesh's extent along the axis.
    """
    a = axis_index("axis", axis)
    b = (a + 1) % 3 if toward is None else axis_index("toward", toward)
    if b == a:
        raise ParameterError(f"toward must differ from axis ({_NAMES[a]!r}), got {toward!r}")
    c = center_of(mesh, "center", center)
    lo, hi = _region(mesh, a, region)
    k = math.radians(check_real("bend angle", angle)) / (hi - lo) if hi > lo else 0.0
    y_lo, y_hi = lo - c[a], hi - c[a]
    if k and mesh.n_vertices:
        _check_bend_fold(mesh, k, angle, a, b, c, y_lo, y_hi, hi - lo)

    def point_map(p: NDArray[np.float64], jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        y, z = p[:, a] - c[a], p[:, b] - c[b]
        y_hat = np.clip(y, y_lo, y_hi)
        theta = k * y_hat
        S, C_1 = np.sin(theta), _cos_minus_one(theta)
        rest = y - y_hat
        out = p.copy()
        # Barr's Y − y and Z − z with S/k = ŷ sinc θ and (1 − C)/k = ŷ sin(θ/2) sinc(θ/2): exact at k = 0.
        out[:, a] += -S * z + y_hat * (np.sinc(theta / np.pi) - 1.0) + C_1 * rest
        out[:, b] += C_1 * z + y_hat * np.sin(0.5 * theta) * np.sinc(theta / (2 * np.pi)) + S * rest
        if not jacobian:
            return out, None
        C = C_1 + 1.0
        stretch = np.where((y >= y_lo) & (y <= y_hi), 1.0 - k * z, 1.0)
        J = _identity(len(p))
        J[:, a, a], J[:, a, b] = C * stretch, -S
        J[:, b, a], J[:, b, b] = S * stretch, C
        return out, J

    return apply_point_map(mesh, point_map, reverses=False)


def _check_bend_fold(mesh: Mesh, k: float, angle: float, a: int, b: int, c: NDArray[np.float64], y_lo: float, y_hi: float,
                     length: float) -> None:
    """ParameterError when 1 − k z ≤ 0 at a vertex of the bent region (the bend would fold it)."""
    y = mesh.vertices[:, a] - c[a]
    z = mesh.vertices[(y >= y_lo) & (y <= y_hi), b] - c[b]
    if not len(z) or np.all(1.0 - k * z > 0):
        return
    z_max, z_min = float(z.max()), float(z.min())
    hi = math.degrees(length / z_max) if z_max > 0 else math.inf
    lo = -math.degrees(length / -z_min) if z_min < 0 else -math.inf
    raise ParameterError(
        f"bend angle {angle} puts the centre of curvature (radius {1 / abs(k):.6g}) inside the mesh, which would "
        f"fold; accepted for this mesh and region: {lo:.6g} < angle < {hi:.6g} degrees")


def _frame(mesh: Mesh, axis: str | int, center: ArrayLike | None) -> tuple[int, int, int, NDArray[np.float64], float]:
    """(a, u, v, centre, L): the axis, the two others in cyclic order, the checked centre and the extent."""
    a = axis_index("axis", axis)
    return a, (a + 1) % 3, (a + 2) % 3, center_of(mesh, "center", center), _extent(mesh, a)


def _region(mesh: Mesh, a: int, region: Iterable[SupportsFloat] | None) -> tuple[float, float]:
    if region is None:
        if not mesh.n_vertices:
            return 0.0, 0.0
        return float(mesh.bounds[0, a]), float(mesh.bounds[1, a])
    return check_interval("region", region, names="y_min, y_max")


def _extent(mesh: Mesh, a: int) -> float:
    return float(mesh.bounds[1, a] - mesh.bounds[0, a]) if mesh.n_vertices else 0.0


def _cos_minus_one(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """cos θ − 1 = −2 sin²(θ/2), without the cancellation of ``cos(θ) - 1`` at small θ."""
    half = np.sin(0.5 * theta)
    cos_minus_one: NDArray[np.float64] = -2.0 * half * half
    return cos_minus_one


def _identity(n: int) -> np.ndarray:
    J = np.zeros((n, 3, 3))
    J[:, 0, 0] = J[:, 1, 1] = J[:, 2, 2] = 1.0
    return J
