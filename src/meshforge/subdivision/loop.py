"""Loop subdivision (Loop 1987) with boundaries, sharp and semi-sharp creases, and its limit surface."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._deprecate import renamed_keyword
from ..mesh import Mesh
from ._creases import Corners, Creases, Sharpness
from ._driver import CreasedLevels, check_levels, require_triangles, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import Topology, split_triangles
from ..errors import ParameterError

__all__ = ["loop", "loop_limit", "loop_beta", "VERTEX_RULES"]

VERTEX_RULES = ("loop", "warren")
"""The vertex weights β(n) ``vertex_rule`` chooses between: Loop's original or Warren's."""


@renamed_keyword("beta", "vertex_rule")
@renamed_keyword("crease_angle", "feature_angle")
def loop(mesh: Mesh, *, levels: int = 1, creases: Creases | None = None, feature_angle: float | None = None, corners: Corners | None = None,
         boundary: str = "crease", vertex_rule: str = "loop", return_matrix: bool = False) -> Subdivided:
    """Loop subdivision: every triangle becomes four, the surface converges to a C² box spline.

    Edge point of an interior edge ``(a, b)`` with opposite vertices ``c, d``:
    ``3/8 (a + b) + 1/8 (c + d)``; vertex point of a vertex of valence n:
    ``(1 - nβ) v + β Σ v_j`` with Loop's ``β = (5/8 - (3/8 + ¼ cos(2π/n))²) / n`` (or Warren's
    ``3/(8n)``, ``3/16`` for n = 3).  On a regular mesh (valence 6) the limit surface is the
    three-direction quartic box spline.  Boundary edges and infinitely sharp creases use the
    cubic B-spline rules (edge ``½, ½``; vertex ``1/8, 3/4, 1/8``); vertices with three or more
    sharp edges (or listed in ``corners``) are corners and stay fixed; semi-sharp edges
    (sharpness ``s``) use the crease rules for ``⌊s⌋`` steps and blend for the fractional part
    (see :mod:`meshforge.subdivision._creases`).

    C. Loop, *Smooth subdivision surfaces based on triangles*, MS thesis, University of Utah,
    1987; H. Hoppe et al., *Piecewise smooth surface reconstruction*, SIGGRAPH 1994;
    T. DeRose, M. Kass, T. Truong, *Subdivision surfaces in character animation*, SIGGRAPH 1998.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh, every edge in at most two faces.
    levels : int, default 1
        Number of subdivision steps (faces × 4 each).
    creases : (k, 2) or (k, 3) array, mapping or (pairs, sharpness), optional
        Crease edges as vertex pairs; infinitely sharp unless a sharpness is given (third
        column, ``{(i, j): s}``, or ``(pairs, values)``).
    feature_angle : float, optional
        Also mark every edge whose dihedral angle exceeds this many degrees as an infinitely
        sharp crease (:func:`meshforge.geometry.features.sharp_edges`; ``crease_angle`` is its
        deprecated name).
    corners : array of vertex ids, mapping or (ids, sharpness), optional
        Corner vertices (kept fixed); a finite value makes a semi-sharp vertex.
    boundary : {"crease", "corners"}, default "crease"
        Boundaries are always sharp creases (they converge to the cubic B-spline of the
        boundary polygon); ``"corners"`` also pins boundary vertices with a single face.
    vertex_rule : {"loop", "warren"}, default "loop"
        The vertex weight β: Loop's original or Warren's simplified ``3/(8n)`` (``beta`` is its
        deprecated name).
    return_matrix : bool, default False
        Also return the sparse subdivision matrix ``S`` (new vertices = ``S @ old``), the
        product of the per-level matrices.

    Returns
    -------
    Mesh, or (Mesh, scipy.sparse.csr_array)
        Old vertices keep their indices (moved), edge points follow (``V + edge``, edges in
        ``mesh.edges`` order at level 1).

    Raises
    ------
    NotTriangleMeshError
        For polygon meshes (call ``mesh.triangulate()`` first).
    NonManifoldEdgeError
        For edges shared by more than two faces.
    """
    levels = check_levels(levels)
    _check_vertex_rule(vertex_rule)
    require_triangles(mesh, "Loop subdivision")
    topo = Topology.from_mesh(mesh)
    sharp = Sharpness.from_arguments(mesh, topo, creases=creases, feature_angle=feature_angle, corners=corners,
                                     boundary=boundary)
    levels_of = _levels(sharp, vertex_rule)

    return run_levels(mesh, levels, levels_of.make, return_matrix=return_matrix, topology=topo)


@renamed_keyword("beta", "vertex_rule")
@renamed_keyword("crease_angle", "feature_angle")
def loop_limit(mesh: Mesh, *, levels: int = 0, creases: Creases | None = None, feature_angle: float | None = None, corners: Corners | None = None,
               boundary: str = "crease", vertex_rule: str = "loop", return_matrix: bool = False) -> Subdivided:
    """Positions on the Loop limit surface: ``levels`` Loop steps, then the limit masks.

    Interior vertex of valence n: ``(1 - nχ) v + χ Σ v_j`` with ``χ = 1 / (n + 3/(8β))``
    (regular: ``½`` and ``1/12``, the box spline's values at the lattice points); boundary and
    crease vertices: ``1/6, 2/3, 1/6`` over the two sharp neighbours (the cubic B-spline);
    corners stay.  The connectivity is that of the level-``levels`` mesh.

    Semi-sharp creases have no limit mask until they decay: ``levels`` must be at least the
    largest finite sharpness (rounded up), else ``ValueError`` says how many.  Other
    parameters as in :func:`loop`.
    """
    levels = check_levels(levels)
    _check_vertex_rule(vertex_rule)
    require_triangles(mesh, "the Loop limit")
    topo = Topology.from_mesh(mesh)
    sharp = Sharpness.from_arguments(mesh, topo, creases=creases, feature_angle=feature_angle, corners=corners,
                                     boundary=boundary)
    levels_of = _levels(sharp, vertex_rule)

    def finish(topo: Topology) -> Stencil:
        levels_of.sharp.check_limit(levels)
        return loop_limit_stencil(topo, levels_of.sharp, vertex_rule)

    return run_levels(mesh, levels, levels_of.make, return_matrix=return_matrix, topology=topo, finish=finish)


def _levels(sharp: Sharpness, vertex_rule: str) -> CreasedLevels:
    return CreasedLevels(sharp, lambda topo, sh: loop_step(topo, sh, vertex_rule), split_triangles,
                         lambda topo: 3 * topo.n_faces)


# ---------------------------------------------------------------------- masks
def loop_beta(valence: np.ndarray, rule: str = "loop") -> np.ndarray:
    """β(n): Loop's ``(5/8 - (3/8 + ¼ cos 2π/n)²)/n`` or Warren's ``3/(8n)`` (``3/16`` at n = 3)."""
    valence = np.asarray(valence)
    n = np.arange(1, int(valence.max(initial=0)) + 2, dtype=float)  # a table over the valences present
    if rule == "warren":
        table = np.where(n > 3, 3.0 / (8.0 * n), 3.0 / 16.0)
    else:
        table = (5.0 / 8.0 - (3.0 / 8.0 + 0.25 * np.cos(2.0 * np.pi / n)) ** 2) / n
    beta: NDArray[np.float64] = table[np.maximum(valence, 1) - 1]
    return beta


def loop_step(topo: Topology, sharp: Sharpness, vertex_rule: str) -> Step:
    """The stencil of one Loop step: old vertices, then one edge point per edge."""
    V, E = topo.n_vertices, topo.n_edges
    cv, nxt, prv = topo.corner_vertex, topo.corner_next, topo.corner_prev
    k1, k2 = topo.edge_corners[:, 0], topo.edge_corners[:, 1]
    interior = k2 >= 0
    a, b, c = cv[k1], cv[nxt[k1]], cv[prv[k1]]
    d = np.where(interior, cv[prv[np.maximum(k2, 0)]], c)

    stencil = Stencil(V + E, V)
    t = sharp.edge_crease_weight()  # 1 on boundary and sharp edges
    w_ab = 3.0 / 8.0 + t / 8.0
    w_cd = (1.0 - t) / 8.0
    stencil.dense(V + np.arange(E), [a, b, c, d], [w_ab, w_ab, w_cd, w_cd])

    n = topo.valence
    b_n = np.where(n > 0, loop_beta(n, vertex_rule), 0.0)
    diag, nbr, _ = sharp.vertex_masks(topo, 1.0 - n * b_n, b_n)
    rows, cols, _ = topo.edge_ends
    stencil.dense(np.arange(V), np.arange(V), diag)
    stencil.scattered(rows, cols, nbr)
    return Step(stencil)


def loop_limit_stencil(topo: Topology, sharp: Sharpness, vertex_rule: str) -> Stencil:
    """Limit masks at the vertices of ``topo`` (same vertex count)."""
    V = topo.n_vertices
    n = topo.valence
    b_n = np.where(n > 0, loop_beta(n, vertex_rule), 1.0)
    chi = np.where(n > 0, 1.0 / (n + 3.0 / (8.0 * b_n)), 0.0)
    diag, nbr, _ = sharp.vertex_masks(topo, 1.0 - n * chi, chi, crease_diag=2.0 / 3.0, crease_nbr=1.0 / 6.0,
                                      limit=True)
    rows, cols, _ = topo.edge_ends
    return Stencil(V, V).dense(np.arange(V), np.arange(V), diag).scattered(rows, cols, nbr)


def _check_vertex_rule(vertex_rule: str) -> None:
    if vertex_rule not in VERTEX_RULES:
        raise ParameterError(f"vertex_rule must be one of {', '.join(map(repr, VERTEX_RULES))}, got {vertex_rule!r}")
