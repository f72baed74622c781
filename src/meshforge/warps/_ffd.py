"""Free-form deformation with a trivariate Bernstein lattice (Sederberg & Parry 1986)."""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..mesh import Mesh
from ._apply import apply_point_map, check_point

__all__ = ["FFDLattice", "ffd"]

_CHUNK = 1 << 15  # vertices per contraction: keeps the (chunk, l+1, m+1, 3) intermediates small


@dataclass(frozen=True)
class FFDLattice:
    """A parallelepiped lattice of (l+1)(m+1)(n+1) control points (Sederberg & Parry 1986, §3).

    The lattice spans X₀ + s S + t T + u U for s, t, u ∈ [0, 1]; its undisplaced control points
    are P⁰_ijk = X₀ + (i/l) S + (j/m) T + (k/n) U.  Move control points with :meth:`displaced`
    or :meth:`with_points`; :func:`ffd` deforms a mesh by the moved lattice.

    Attributes
    ----------
    origin : (3,) ndarray
        X₀, the lattice's corner.
    axes : (3, 3) ndarray
        The rows S, T, U (edges of the parallelepiped; linearly independent).
    points : (l+1, m+1, n+1, 3) ndarray
        The control points P_ijk (the undisplaced ones for a new lattice).
    """

    origin: NDArray[np.float64]
    axes: NDArray[np.float64]
    points: NDArray[np.float64]

    def __post_init__(self) -> None:
        origin = check_point("lattice origin", self.origin)
        try:
            axes = np.array(self.axes, dtype=np.float64)
            points = np.array(self.points, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError("lattice axes and points must be arrays of numbers") from None
        if axes.shape != (3, 3) or not np.all(np.isfinite(axes)):
            raise ParameterError(f"lattice axes must be a finite 3 x 3 array (rows S, T, U), got shape {axes.shape}")
        det = float(np.linalg.det(axes))
        scale = float(np.prod(np.linalg.norm(axes, axis=1)))
        if not abs(det) > 1e-12 * scale:
            raise ParameterError("lattice axes S, T, U must be linearly independent (the box has no volume)")
        if points.ndim != 4 or points.shape[3] != 3 or min(points.shape[:3]) < 2:
            raise ParameterError("lattice points must have shape (l+1, m+1, n+1, 3) with l, m, n >= 1, "
                                 f"got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ParameterError("lattice points must be finite")
        for name, value in (("origin", origin), ("axes", axes), ("points", points)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @classmethod
    def box(cls, lower: ArrayLike, upper: ArrayLike, *, degree: Sequence[int] = (2, 2, 2)) -> FFDLattice:
        """The undisplaced lattice of the axis-aligned box [lower, upper] with (l, m, n) = ``degree``."""
        lower, upper = check_point("lower", lower), check_point("upper", upper)
        if not np.all(upper > lower):
            raise ParameterError(f"upper must exceed lower on every axis, got {lower.tolist()} and {upper.tolist()}")
        return cls.parallelepiped(lower, np.diag(upper - lower), degree=degree)

    @classmethod
    def around(cls, mesh: Mesh, *, degree: Sequence[int] = (2, 2, 2), margin: float = 0.05) -> FFDLattice:
        """The undisplaced box lattice around ``mesh``, grown by ``margin`` of its extent on each side."""
        margin = check_real("margin", margin, minimum=0.0, maximum=1e6)
        low, high = mesh.bounds
        pad = np.maximum((high - low) * margin, 1e-9 * max(mesh.bbox_diagonal, 1.0))
        return cls.box(low - pad, high + pad, degree=degree)

    @classmethod
    def parallelepiped(cls, origin: ArrayLike, axes: ArrayLike, *, degree: Sequence[int] = (2, 2, 2)) -> FFDLattice:
        """The undisplaced lattice P⁰_ijk = X₀ + (i/l) S + (j/m) T + (k/n) U."""
        l, m, n = _degrees(degree)
        rows = np.asarray(axes, dtype=np.float64)
        s, t, u = np.meshgrid(np.arange(l + 1) / l, np.arange(m + 1) / m, np.arange(n + 1) / n, indexing="ij")
        grid = np.stack([s, t, u], axis=-1)
        return cls(np.asarray(origin, dtype=np.float64), rows, np.asarray(origin, dtype=np.float64) + grid @ rows)

    @property
    def degree(self) -> tuple[int, int, int]:
        """(l, m, n): the Bernstein degrees along S, T, U."""
        l, m, n = (int(x) - 1 for x in self.points.shape[:3])
        return l, m, n

    def rest_points(self) -> NDArray[np.float64]:
        """(l+1, m+1, n+1, 3) the undisplaced control points P⁰_ijk of this lattice."""
        return FFDLattice.parallelepiped(self.origin, self.axes, degree=self.degree).points

    def with_points(self, points: ArrayLike) -> FFDLattice:
        """The same lattice with control points ``points``."""
        return FFDLattice(self.origin, self.axes, points)  # type: ignore[arg-type]  # __post_init__ converts it

    def displaced(self, displacement: ArrayLike) -> FFDLattice:
        """The lattice with every control point moved by ``displacement`` ((l+1, m+1, n+1, 3), broadcast)."""
        return self.with_points(self.points + np.asarray(displacement, dtype=np.float64))

    def local_coordinates(self, points: ArrayLike) -> NDArray[np.float64]:
        """(n, 3) lattice coordinates (s, t, u) of ``points``: X = X₀ + s S + t T + u U."""
        return cast("NDArray[np.float64]",  # np.linalg.inv is typed Any
                    (np.asarray(points, dtype=np.float64) - self.origin) @ np.linalg.inv(self.axes))


def ffd(mesh: Mesh, lattice: FFDLattice) -> Mesh:
    """``mesh`` deformed by a free-form deformation lattice: the trivariate Bernstein map of its control points.

    A point X = X₀ + s S + t T + u U inside the lattice (0 ≤ s, t, u ≤ 1) moves to

        X_ffd = Σ_i Σ_j Σ_k B_i^l(s) B_j^m(t) B_k^n(u) P_ijk,   B_i^l(s) = C(l, i) sᶦ (1 − s)ˡ⁻ᶦ,

    computed as X + Σ B (P_ijk − P⁰_ijk): the Bernstein basis reproduces linear functions, so an
    undisplaced lattice is the identity.  Points outside the lattice do not move (Sederberg &
    Parry's convention; keep the boundary control points in place for a continuous result).
    Normals follow the Jacobian of the map, from the Bernstein derivatives
    d/ds B_i^l = l (B_{i−1}^{l−1} − B_i^{l−1}).

    T. W. Sederberg, S. R. Parry, *Free-Form Deformation of Solid Geometric Models*, Computer
    Graphics (SIGGRAPH '86) 20(4):151–160, 1986.

    Parameters
    ----------
    mesh : Mesh
    lattice : FFDLattice
        The lattice with its (moved) control points.
    """
    if not isinstance(lattice, FFDLattice):
        raise ParameterError(f"lattice must be an FFDLattice, got {type(lattice).__name__}")
    delta = lattice.points - lattice.rest_points()
    inverse = cast("NDArray[np.float64]", np.linalg.inv(lattice.axes))  # numpy types inv as any floating  # rows of d(s, t, u)/dX: stu = (X − X₀) A⁻¹ with A's rows S, T, U
    degree = lattice.degree

    def point_map(p: NDArray[np.float64], jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        stu = (p - lattice.origin) @ inverse
        inside = np.flatnonzero(np.all((stu >= 0.0) & (stu <= 1.0), axis=1))
        out = p.copy()
        J = np.broadcast_to(np.eye(3), (len(p), 3, 3)).copy() if jacobian else None
        for start in range(0, len(inside), _CHUNK):
            rows = inside[start:start + _CHUNK]
            d, dd = _bernstein_sum(stu[rows], delta, degree, jacobian)
            out[rows] += d
            if J is not None and dd is not None:  # both when jacobian
                # dX_ffd/dX = I + (dD/d(s,t,u)) · d(s,t,u)/dX
                J[rows] += np.einsum("nda,ab->ndb", dd, inverse.T)
        return out, J

    return apply_point_map(mesh, point_map, reverses=None)


def _bernstein_sum(stu: NDArray[np.float64], delta: NDArray[np.float64], degree: tuple[int, int, int],
                   jacobian: bool) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Σ B_i(s) B_j(t) B_k(u) Δ_ijk (n, 3) and, with ``jacobian``, its (n, 3, 3) derivative by (s, t, u).

    Contracted one axis at a time (u by a matrix product, then t, then s), as de Casteljau
    would: O(n (l+1)(m+1)(n+1)) work without an (n, l+1, m+1, n+1) array.
    """
    (I, J, K), n = (d + 1 for d in degree), len(stu)
    Bs, Bt, Bu = (_bernstein(stu[:, a], degree[a]) for a in range(3))
    by_k = delta.transpose(2, 0, 1, 3).reshape(K, I * J * 3)

    def over_u(B: NDArray[np.float64]) -> NDArray[np.float64]:  # (n, I, J, 3)
        product: NDArray[np.float64] = np.einsum("nk,kx->nx", B, by_k).reshape(n, I, J, 3)  # no BLAS threads for a
        return product  # 3..65-wide product

    def over_t(B: NDArray[np.float64], A: NDArray[np.float64]) -> NDArray[np.float64]:  # (n, I, 3)
        product: NDArray[np.float64] = np.einsum("nj,nijd->nid", B, A)
        return product

    def over_s(B: NDArray[np.float64], A: NDArray[np.float64]) -> NDArray[np.float64]:  # (n, 3)
        product: NDArray[np.float64] = np.einsum("ni,nid->nd", B, A)
        return product

    A_u = over_u(Bu)
    A_tu = over_t(Bt, A_u)
    total = over_s(Bs, A_tu)
    if not jacobian:
        return total, None
    dBs, dBt, dBu = (_bernstein_derivative(stu[:, a], degree[a]) for a in range(3))
    d_s = over_s(dBs, A_tu)
    d_t = over_s(Bs, over_t(dBt, A_u))
    d_u = over_s(Bs, over_t(Bt, over_u(dBu)))
    return total, np.stack([d_s, d_t, d_u], axis=2)


def _bernstein(x: NDArray[np.float64], degree: int) -> NDArray[np.float64]:
    """(n, degree+1) B_i^degree(x)."""
    i = np.arange(degree + 1)
    coefficients = np.array([comb(degree, int(j)) for j in i], dtype=np.float64)
    weights: NDArray[np.float64] = coefficients * x[:, None] ** i * (1.0 - x[:, None]) ** (degree - i)
    return weights


def _bernstein_derivative(x: NDArray[np.float64], degree: int) -> NDArray[np.float64]:
    """(n, degree+1) d/dx B_i^degree(x) = degree (B_{i−1}^{degree−1} − B_i^{degree−1})."""
    lower = _bernstein(x, degree - 1)
    out = np.zeros((len(x), degree + 1))
    out[:, 1:] += lower
    out[:, :-1] -= lower
    return degree * out


def _degrees(degree: Sequence[int]) -> tuple[int, int, int]:
    try:
        values = tuple(int(d) for d in degree)
        exact = all(float(d) == int(d) for d in degree)
    except (TypeError, ValueError):
        raise ParameterError(f"degree must be three integers (l, m, n) >= 1, got {degree!r}") from None
    if len(values) != 3 or not exact or min(values) < 1 or max(values) > 64:
        raise ParameterError(f"degree must be three integers (l, m, n) in 1..64, got {degree!r}")
    return values
