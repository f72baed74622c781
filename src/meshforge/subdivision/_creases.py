"""Sharp and semi-sharp creases (Hoppe et al. 1994; DeRose, Kass & Truong 1998; OpenSubdiv rules).

Every edge carries a sharpness ``s`` (0 smooth, ``inf`` infinitely sharp; boundary edges are
always infinitely sharp) and every vertex a sharpness too (``inf`` for corners).  One
subdivision step:

* **edge point** — ``s >= 1``: the crease rule (midpoint); ``0 < s < 1``: ``s`` × crease rule +
  ``(1 - s)`` × smooth rule; child edges get ``max(s - 1, 0)`` ("uniform" decay);
* **vertex point** — the rule follows the number of sharp incident edges: 0 or 1 smooth
  (1 = dart), 2 crease (``3/4 v + 1/8 (a + b)`` over the two sharp neighbours), 3 or more — or
  a sharp vertex — corner (``v`` stays).  The rule is found twice, with the parent sharpness
  (``s > 0``) and with the child sharpness (``s > 1``); when the two differ the masks are
  blended with the mean sharpness of the edges (and vertex) that become smooth in this step,
  clamped to 1 (OpenSubdiv ``Crease::ComputeFractionalWeightAtVertex``).

The same rule selection, with the limit masks instead of the refinement masks, gives the limit
positions (creases then must be all-or-nothing: 0 or ``inf``).
"""

from __future__ import annotations

from collections.abc import Mapping

from typing import TYPE_CHECKING, Union, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..geometry.features import sharp_edges

if TYPE_CHECKING:
    from ..mesh import Mesh
    from ._topology import Topology

Creases = Union[ArrayLike, Mapping[tuple[int, int], float], tuple[ArrayLike, ArrayLike]]
"""Crease edges: (k, 2) vertex pairs (infinitely sharp), (k, 3) rows (i, j, sharpness), {(i, j): sharpness} or
(pairs, sharpness)."""
Corners = Union[ArrayLike, Mapping[int, float], tuple[ArrayLike, ArrayLike]]
"""Corner vertices: ids (infinitely sharp), {vertex: sharpness} or (ids, sharpness)."""

__all__ = ["Sharpness", "SMOOTH", "CREASE", "CORNER"]

SMOOTH, CREASE, CORNER = 0, 1, 2
_BOUNDARY_MODES = ("crease", "corners")


class Sharpness:
    """Edge and vertex sharpness of one level, with the decay to the next."""

    def __init__(self, edge: NDArray[np.float64], vertex: NDArray[np.float64]) -> None:
        self.edge = edge
        self.vertex = vertex

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_arguments(cls, mesh: Mesh, topo: Topology, *, creases: Creases | None = None,
                       feature_angle: float | None = None, corners: Corners | None = None,
                       boundary: str = "crease") -> Sharpness:
        if boundary not in _BOUNDARY_MODES:
            raise ParameterError(f"boundary must be one of {', '.join(map(repr, _BOUNDARY_MODES))}, got {boundary!r}")
        edge = np.zeros(topo.n_edges)
        if creases is not None:
            pairs, values = _parse_pairs(creases)
            ids = edge_ids(topo, pairs)
            np.maximum.at(edge, ids, values)
        if feature_angle is not None:
            edge[sharp_edges(mesh, feature_angle=feature_angle)] = np.inf
        edge[topo.boundary_edge] = np.inf
        vertex = np.zeros(topo.n_vertices)
        if corners is not None:
            ids, values = _parse_vertices(corners, topo.n_vertices)
            np.maximum.at(vertex, ids, values)
        if boundary == "corners":
            vertex[topo.boundary_vertex & (topo.vertex_face_count == 1)] = np.inf
        return cls(edge, vertex)

    @property
    def any(self) -> bool:
        return bool(np.any(self.edge > 0) or np.any(self.vertex > 0))

    @property
    def semi_sharp(self) -> bool:
        """True when some sharpness is finite and positive (rules may change between levels)."""
        return bool(np.any(np.isfinite(self.edge) & (self.edge > 0))
                    or np.any(np.isfinite(self.vertex) & (self.vertex > 0)))

    def decayed(self) -> "Sharpness":
        """Sharpness of the children (before mapping to child edges): ``max(s - 1, 0)``."""
        return Sharpness(np.maximum(self.edge - 1.0, 0.0), np.maximum(self.vertex - 1.0, 0.0))

    def for_children(self, n_new_edges: int, n_child_vertices: int) -> "Sharpness":
        """The decayed sharpness on the child level of a refinement with the shared numbering:
        edge halves ``2e, 2e+1`` inherit, the ``n_new_edges`` new edges are smooth, old vertices
        keep theirs and new vertices are smooth."""
        d = self.decayed()
        return Sharpness(child_edge_sharpness(d.edge, n_new_edges), child_vertex_sharpness(d.vertex, n_child_vertices))

    def check_limit(self, levels_done: int) -> None:
        semi = np.isfinite(self.edge) & (self.edge > 0)
        semi_v = np.isfinite(self.vertex) & (self.vertex > 0)
        if semi.any() or semi_v.any():
            need = int(np.ceil(max(self.edge[semi].max(initial=0), self.vertex[semi_v].max(initial=0))))
            raise ParameterError(
                "semi-sharp creases have no limit mask until they have decayed: pass "
                f"levels={levels_done + need} (at least {need} more subdivision steps before the projection)"
            )

    # ------------------------------------------------------------------ rules
    def edge_crease_weight(self) -> NDArray[np.float64]:
        """(E,) weight of the crease (midpoint) rule in each edge point: clamp(s, 0, 1)."""
        return np.clip(self.edge, 0.0, 1.0)

    def vertex_masks(self, topo: Topology, smooth_diag: NDArray[np.float64], smooth_nbr: NDArray[np.float64], *, crease_diag: float = 0.75,
                     crease_nbr: float = 0.125, limit: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Blend the smooth / crease / corner vertex masks as the sharpness asks.

        ``smooth_diag`` (V,) and ``smooth_nbr`` (V,) are the smooth rule's weights on the
        vertex and on each edge neighbour.  Returns ``(diag, nbr, smooth_share)``: ``diag``
        (V,), ``nbr`` (2E,) on the directed edge ends of :attr:`Topology.edge_ends`, and the
        share of the smooth rule per vertex, for scheme-specific smooth terms (face points).
        """
        rows, _, edge_of_end = topo.edge_ends
        if not self.any:
            return smooth_diag, smooth_nbr[rows], np.ones(topo.n_vertices)
        sharp_p = self.edge > 0
        rule_p = _classify(topo, sharp_p, self.vertex > 0)
        if limit or not self.semi_sharp:
            weights: list[tuple[NDArray[np.float64] | float, np.ndarray, NDArray[np.bool_]]] = [(1.0, rule_p, sharp_p)]
        else:
            sharp_c = self.edge > 1
            rule_c = _classify(topo, sharp_c, self.vertex > 1)
            pw = np.where(rule_p == rule_c, 1.0, self._fractional_weight(topo))
            weights = [(pw, rule_p, sharp_p), (1.0 - pw, rule_c, sharp_c)]
        diag = np.zeros(topo.n_vertices)
        nbr = np.zeros(len(rows))
        smooth_share = np.zeros(topo.n_vertices)
        for w, rule, sharp in weights:
            smooth = w * (rule == SMOOTH)
            crease = w * (rule == CREASE)
            corner = w * (rule == CORNER)
            smooth_share += smooth
            diag += smooth * smooth_diag + crease * crease_diag + corner
            nbr += smooth[rows] * smooth_nbr[rows] + crease[rows] * crease_nbr * sharp[edge_of_end]
        return diag, nbr, smooth_share

    def _fractional_weight(self, topo: Topology) -> NDArray[np.float64]:
        """Mean parent sharpness of the edges and vertex that turn smooth now, clamped to 1."""
        e = self.edge
        turning = (e > 0) & (e <= 1)
        total = np.bincount(topo.edges[turning].ravel(), np.repeat(e[turning], 2),
                            minlength=topo.n_vertices).astype(float)
        count = np.bincount(topo.edges[turning].ravel(), minlength=topo.n_vertices).astype(float)
        v = self.vertex
        vt = (v > 0) & (v <= 1)
        total += np.where(vt, v, 0.0)
        count += vt
        return cast("NDArray[np.float64]",  # np.divide with out= and where= is typed Any
                    np.minimum(np.divide(total, count, out=np.zeros_like(total), where=count > 0), 1.0))


def _classify(topo: Topology, sharp_edges: np.ndarray, sharp_vertex: np.ndarray) -> np.ndarray:
    n_sharp = np.bincount(topo.edges[sharp_edges].ravel(), minlength=topo.n_vertices)
    rule = np.full(topo.n_vertices, SMOOTH, dtype=np.int8)
    rule[n_sharp == 2] = CREASE
    rule[(n_sharp >= 3) | sharp_vertex] = CORNER
    return rule


# ---------------------------------------------------------------------- parsing
def _parse_pairs(creases: Creases) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """(k, 2) pairs → sharpness inf; (k, 3) rows (i, j, s); {(i, j): s}; or (pairs, values)."""
    if isinstance(creases, Mapping):
        pairs = np.array(list(creases.keys()), dtype=np.int64).reshape(-1, 2)
        values = np.array(list(creases.values()), dtype=float)
    elif isinstance(creases, tuple) and len(creases) == 2 and np.ndim(creases[0]) == 2:
        pairs = np.asarray(creases[0], dtype=np.int64).reshape(-1, 2)
        values = np.broadcast_to(np.asarray(creases[1], dtype=float), (len(pairs),)).copy()
    else:
        array = np.asarray(creases, dtype=float)
        if array.size == 0:
            return np.zeros((0, 2), np.int64), np.zeros(0)
        if array.ndim != 2 or array.shape[1] not in (2, 3):
            raise ParameterError(
                "creases must be a (k, 2) array of vertex pairs, a (k, 3) array of (i, j, sharpness), "
                f"a {{(i, j): sharpness}} mapping or a (pairs, sharpness) tuple; got shape {array.shape}"
            )
        if np.any(array[:, :2] != np.round(array[:, :2])):
            raise ParameterError("crease vertex indices must be integers")
        pairs = array[:, :2].astype(np.int64)
        values = array[:, 2].copy() if array.shape[1] == 3 else np.full(len(pairs), np.inf)
    if np.any(np.isnan(values)) or np.any(values < 0):
        raise ParameterError("crease sharpness must be >= 0 (inf for an infinitely sharp crease)")
    return pairs, values


def _parse_vertices(corners: Corners, n_vertices: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    if isinstance(corners, Mapping):
        ids = np.array(list(corners.keys()), dtype=np.int64)
        values = np.array(list(corners.values()), dtype=float)
    elif isinstance(corners, tuple) and len(corners) == 2 and np.ndim(corners[0]) == 1:
        ids = np.asarray(corners[0], dtype=np.int64)
        values = np.broadcast_to(np.asarray(corners[1], dtype=float), ids.shape).copy()
    else:
        ids = np.asarray(corners, dtype=np.int64).ravel()
        values = np.full(len(ids), np.inf)
    if np.any((ids < 0) | (ids >= n_vertices)):
        raise ParameterError(f"corner vertex indices must lie in [0, {n_vertices})")
    if np.any(np.isnan(values)) or np.any(values < 0):
        raise ParameterError("corner sharpness must be >= 0")
    return ids, values


def edge_ids(topo: Topology, pairs: np.ndarray) -> NDArray[np.intp]:
    """Level-0 edge ids (rows of ``mesh.edges``) of vertex pairs (either order); ValueError for non-edges."""
    n = max(topo.n_vertices, 1)
    edges = topo.edges.astype(np.int64)
    keys = edges[:, 0] * n + edges[:, 1]  # level-0 edges are sorted by this key
    lo, hi = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    if len(pairs) and (lo.min() < 0 or hi.max() >= topo.n_vertices):
        raise ParameterError(f"crease vertex indices must lie in [0, {topo.n_vertices})")
    wanted = lo * n + hi
    pos = np.searchsorted(keys, wanted)
    pos = np.minimum(pos, len(keys) - 1)
    missing = (len(keys) == 0) | (keys[pos] != wanted) if len(keys) else np.ones(len(wanted), bool)
    if np.any(missing):
        bad = pairs[np.flatnonzero(missing)[:10]].tolist()
        raise ParameterError(f"{int(np.sum(missing))} crease pairs are not edges of the mesh (first: {bad})")
    return cast("NDArray[np.intp]", pos)  # searchsorted of an untyped key array: Any


def child_edge_sharpness(decayed_edge: np.ndarray, n_new_edges: int) -> np.ndarray:
    """Child edge sharpness for the shared numbering: halves ``2e, 2e+1`` inherit, new edges 0."""
    out = np.zeros(2 * len(decayed_edge) + n_new_edges)
    out[0:2 * len(decayed_edge):2] = decayed_edge
    out[1:2 * len(decayed_edge):2] = decayed_edge
    return out


def child_vertex_sharpness(decayed_vertex: np.ndarray, n_child_vertices: int) -> np.ndarray:
    out = np.zeros(n_child_vertices)
    out[:len(decayed_vertex)] = decayed_vertex
    return out
