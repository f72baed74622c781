"""Bevel: chamfer the edges of a polygon mesh (all of them, or those above a dihedral angle)."""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING, Any, Union, cast

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, check_real
from ..mesh import Mesh
from ._polygons import Rings, build_mesh, corner_of_halfedge, drop_repeats, offsets_of

if TYPE_CHECKING:
    from ..halfedge import HalfEdges

__all__ = ["bevel", "BevelReport"]

DEFAULT_WIDTH_SHARE = 0.1
"""Default width: this share of the mean edge length (halved limit where the mesh needs less)."""


@dataclass(frozen=True)
class BevelReport:
    """What :func:`bevel` did (returned with the mesh when ``return_report=True``)."""

    width: float
    """The bevel width used (length units)."""
    max_width: float
    """The widest bevel this mesh and edge selection accept (exclusive)."""
    beveled_edges: int
    """Number of edges chamfered."""
    clamped_corners: int = 0
    """With ``clamp=True``: the new corners placed closer than ``width`` (to stay clear of their neighbours)."""

    def to_dict(self) -> dict[str, float | int]:
        return {"width": self.width, "max_width": self.max_width, "beveled_edges": self.beveled_edges,
                "clamped_corners": self.clamped_corners}


def bevel(mesh: Mesh, *, width: float | None = None, feature_angle: float | None = None, clamp: bool = False,
          return_report: bool = False) -> Union[Mesh, tuple[Mesh, BevelReport]]:
    """Chamfer edges: each beveled edge becomes a strip face of width ``width`` between its two shrunk faces.

    Every face keeps its degree, but its corners at the bevelled edges move inwards; each
    beveled edge (v, w) becomes the quad (c_f,w, c_f,v, c_g,v, c_g,w) between its faces f and g,
    and each vertex with at least three cut sectors becomes a polygon of its new corners in
    ring order.  Bevelling every edge of a closed mesh is the expansion (cantellation, Conway's
    *e* = *aa*) combinatorially: F' = F + E + V faces, the cube's 6 + 12 + 8 = 26 of the
    rhombicuboctahedron (its regular one at width a / (2 + √2) on the cube of edge a).

    Corner positions: the beveled edges at a vertex v split its ring of faces into sectors;
    every sector gets one new corner.  Between beveled edges with directions a (the sector's
    clockwise side, into v) and b (its counter-clockwise side, out of v) the corner lies in the
    plane through v normal to the sector's mean face normal n, at distance w from both edge lines:

        c = v + w (m_a + m_b) / (1 + m_a · m_b),   m_a = n × (−a),  m_b = n × b  (unit),

    the inward edge normals (the offset construction of a constant-width chamfer; for a sector of
    one face it is the face's own corner offset, for a straight feature line through v the
    point w m across it).  A sector beside the boundary slides its corner along the boundary
    edge d, to distance w from the beveled edge e: c = v + w d / sin∠(d, e).  A vertex on a
    single beveled edge is not cut: the strip ends there in a triangle.  Faces without a vertex
    on a beveled edge are unchanged.

    Boundary: boundary edges are never beveled (they have one face); a cut boundary vertex
    keeps its position as a corner of its vertex polygon, so the outline is kept.  Isolated
    vertices are dropped.  Vertex attributes are copied from the vertex a corner belongs to,
    face attributes from the face each new face borders; float corner attributes (UVs) move with
    their corners inside each old face (the move written over the corner's two face edges), and
    the new faces' corners take the values of the old faces' corners they came from.

    The widest width with no corner passing another along an edge is computed exactly (all
    corners move linearly in w): a larger ``width`` is refused, unless ``clamp`` (Blender's
    *clamp overlap*) places each corner that would pass a neighbour at its own largest width instead.

    Offset construction as in Blender's *Bevel* modifier; J. H. Conway, H. Burgiel,
    C. Goodman-Strauss, *The Symmetries of Things*, A K Peters 2008, ch. 21 (expansion);
    G. W. Hart, *Conway Notation for Polyhedra*, 1998.

    Parameters
    ----------
    mesh : Mesh
        A manifold, consistently oriented polygon mesh.
    width : float, optional
        Distance of the new edges from the old ones, in the faces' planes (length units).
        Default ``0.1`` of the mean edge length, or half the largest accepted width if smaller.
    feature_angle : float, optional
        Bevel only the edges whose dihedral angle exceeds this many degrees
        (:func:`meshforge.geometry.features.sharp_edges`); default every interior edge.
    clamp : bool, default False
        Accept any width: a corner that would pass a neighbour along a face side stops just
        short of meeting it (the width at which the forward parts of the two corners' moves
        fill the side), so the bevel narrows locally near short edges instead of being refused.
    return_report : bool, default False
        Also return a :class:`BevelReport`.
    """
    he = mesh.halfedges
    boundary_edge = np.asarray(he.is_boundary_edge)
    if feature_angle is None:
        beveled = ~boundary_edge
    else:
        from ..geometry.features import sharp_edges

        beveled = sharp_edges(mesh, feature_angle=feature_angle) & ~boundary_edge
    plan = _Plan(mesh, he, beveled, boundary_edge)
    max_width = plan.max_width()
    if width is None:
        mean_edge = float(mesh.edge_lengths.mean()) if len(mesh.edges) else 0.0
        width = min(DEFAULT_WIDTH_SHARE * mean_edge, 0.5 * max_width)
        if beveled.any() and not width > 0:
            raise ParameterError("bevel: no positive width fits this mesh (an edge of zero length, or an "
                                 "unbeveled edge in line with a beveled one, at a cut vertex)")
    else:
        width = check_real("width", width, minimum=0.0, exclusive=True)
        if beveled.any() and not width < max_width and not clamp:
            raise ParameterError(f"width must be > 0 and < {max_width:.6g} on this mesh (wider, corners would pass "
                                 f"each other along an edge), got {width!r}")
    if not isinstance(clamp, bool):
        raise ParameterError(f"clamp must be True or False, got {clamp!r}")
    widths = np.minimum(width, plan.corner_limits()) if clamp else np.full(len(plan.delta), width)
    result = plan.build(widths)
    if return_report:
        return result, BevelReport(float(width), float(max_width), int(beveled.sum()), int(np.sum(widths < width)))
    return result


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return cast("NDArray[np.float64]",  # np.linalg.norm is typed as returning Any
                np.divide(v, length, out=np.zeros_like(v), where=length > 0))


class _Plan:
    """The sectors of the cut vertices, their corner directions, and the faces of the result."""

    def __init__(self, mesh: Mesh, he: HalfEdges, beveled: NDArray[np.bool_], boundary_edge: NDArray[np.bool_]) -> None:
        self.mesh, self.he, self.beveled = mesh, he, beveled
        rings = self.rings = Rings(he)
        P = mesh.vertices
        self.frm = np.asarray(he.he_from_vertex, np.int64)
        self.to = np.asarray(he.he_to_vertex, np.int64)
        vectors = P[self.to] - P[self.frm]
        self.length: NDArray[np.float64] = np.linalg.norm(vectors, axis=1)
        self.direction: NDArray[np.float64] = np.divide(vectors, self.length[:, None], out=np.zeros_like(vectors),
                                                        where=self.length[:, None] > 0)

        edge = rings.halfedge >> 1
        cut = beveled[edge] | boundary_edge[edge]
        n_beveled = np.bincount(rings.owner[beveled[edge]], minlength=mesh.n_vertices)
        self.boundary_vertex = np.asarray(he.is_boundary_vertex)
        self.moving = (n_beveled >= 2) | (self.boundary_vertex & (n_beveled >= 1))
        slot_moving = self.moving[rings.owner]
        start = cut & slot_moving & (rings.face >= 0)
        starts = np.flatnonzero(start)
        self.sector_slot = starts
        self.sector_owner = rings.owner[starts]

        # The sector of every slot: the last start at or before it, or the vertex's last sector (cyclic wrap).
        n_slots = len(rings.owner)
        marker = np.maximum.accumulate(np.where(start, np.arange(n_slots), -1)) if n_slots else np.zeros(0, np.int64)
        sector_at = np.full(n_slots, -1, np.int64)
        sector_at[starts] = np.arange(len(starts))
        vertex_start = rings.offsets[rings.owner]
        last = marker[np.maximum(rings.offsets[1:] - 1, 0)][rings.owner] if n_slots else marker
        own = np.where(marker >= vertex_start, marker, last)
        self.slot_sector: NDArray[np.int64] = np.where(slot_moving, sector_at[np.maximum(own, 0)], -1)

        # The sector's end: the next cut slot of its vertex, cyclically.
        cuts = np.flatnonzero(cut & slot_moving)
        following = np.searchsorted(cuts, starts, side="right")
        following_slot = cuts[np.minimum(following, len(cuts) - 1)] if len(cuts) else starts
        same = (following < len(cuts)) & (rings.owner[following_slot] == self.sector_owner)
        first_cut = cuts[np.searchsorted(cuts, rings.offsets[self.sector_owner])] if len(cuts) else starts
        ends = np.where(same, following_slot, first_cut)
        self.delta = self._directions(starts, ends, boundary_edge)

    def _directions(self, starts: NDArray[np.int64], ends: NDArray[np.int64],
                    boundary_edge: NDArray[np.bool_]) -> NDArray[np.float64]:
        """(sectors, 3) corner displacement per unit width."""
        rings, beveled = self.rings, self.beveled
        hs, ht = rings.halfedge[starts], rings.halfedge[ends]
        delta = np.zeros((len(starts), 3))

        # Between two beveled edges: the offset corner in the sector's plane (its faces' mean normal).
        offset = beveled[hs >> 1] & beveled[ht >> 1]
        faces = rings.face >= 0
        counted = faces & (self.slot_sector >= 0)
        sector, face_normals = self.slot_sector[counted], self.mesh.face_normals[rings.face[counted]]
        normal = np.stack([np.bincount(sector, face_normals[:, axis], minlength=len(starts)) for axis in range(3)],
                          axis=1)[offset]
        m_a = _unit(np.cross(normal, -self.direction[ht[offset]]))  # the sector lies clockwise of its end edge
        m_b = _unit(np.cross(normal, self.direction[hs[offset]]))   # and counter-clockwise of its start edge
        denominator = 1.0 + np.einsum("ij,ij->i", m_a, m_b)
        delta[offset] = np.divide(m_a + m_b, denominator[:, None], out=np.full_like(m_a, np.inf),
                                  where=denominator[:, None] > 1e-12)

        # Beside the boundary: slide along the boundary edge to distance 1 from the beveled edge's line.
        slide = ~offset
        d = np.where(boundary_edge[hs >> 1], hs, ht)[slide]
        e = np.where(boundary_edge[hs >> 1], ht, hs)[slide]
        sine = np.linalg.norm(np.cross(self.direction[d], self.direction[e]), axis=1)
        sigma = np.divide(1.0, sine, out=np.full_like(sine, np.inf), where=sine > 1e-12)
        delta[slide] = sigma[:, None] * self.direction[d]
        return delta

    def corner_delta(self, h: NDArray[np.int64]) -> NDArray[np.float64]:
        """(n, 3) displacement per unit width of the corner whose outgoing half-edge is h (0 if not cut)."""
        padded = np.concatenate([self.delta, np.zeros((1, 3))])  # sector −1 (not cut) reads the zero row
        return padded[self.slot_sector[self.rings.slot_of[h]]]

    def max_width(self) -> float:
        """The largest width (exclusive) at which no two corners of a face side pass each other."""
        he = self.he
        h = np.flatnonzero(np.asarray(he.he_face) >= 0)
        nxt = np.asarray(he.he_next, np.int64)[h]
        u = self.direction[h]
        along = np.einsum("ij,ij->i", self.corner_delta(h), u) - np.einsum("ij,ij->i", self.corner_delta(nxt), u)
        with np.errstate(invalid="ignore", divide="ignore"):
            bad = ~np.isfinite(along)
            along = np.where(bad, 0.0, along)
            limits = np.where(along > 0, self.length[h] / np.where(along > 0, along, 1.0), np.inf)
        limits[bad] = 0.0
        return float(limits.min()) if len(limits) else np.inf

    def corner_limits(self) -> NDArray[np.float64]:
        """(sectors,) the largest width of each new corner for which, on every face side it ends,
        the positive parts of the two corners' moves along the side stay within it."""
        he = self.he
        h = np.flatnonzero(np.asarray(he.he_face) >= 0)
        nxt = np.asarray(he.he_next, np.int64)[h]
        u = self.direction[h]
        with np.errstate(invalid="ignore"):
            ahead = np.maximum(np.einsum("ij,ij->i", self.corner_delta(h), u), 0.0)
            back = np.maximum(-np.einsum("ij,ij->i", self.corner_delta(nxt), u), 0.0)
            total = ahead + back
            side = np.where(total > 0, self.length[h] / np.where(total > 0, total, 1.0), np.inf)
        side[~np.isfinite(total)] = 0.0
        limits: NDArray[np.float64] = np.full(len(self.delta), np.inf)
        for corner in (h, nxt):
            sector = self.slot_sector[self.rings.slot_of[corner]]
            cut = sector >= 0
            np.minimum.at(limits, sector[cut], side[cut])
        return limits * (1.0 - 1e-9)

    def corner_vertex(self, h: NDArray[np.int64]) -> NDArray[np.int64]:
        """The new vertex of the corner with outgoing half-edge h: its sector's, or the old vertex."""
        sector = self.slot_sector[self.rings.slot_of[h]]
        return np.where(sector >= 0, self.mesh.n_vertices + sector, self.frm[h])

    def build(self, widths: np.ndarray) -> Mesh:
        """The bevelled mesh with each new corner at its width (one per sector)."""
        mesh, he, rings = self.mesh, self.he, self.rings
        P = mesh.vertices
        moves = np.where(widths[:, None] > 0, widths[:, None] * self.delta, 0.0)  # a corner held at 0 stays put
        vertices = np.concatenate([P, P[self.sector_owner] + moves])

        corner_he = np.asarray(he.corner_halfedge, np.int64)
        corner_values = self._corner_values(vertices, corner_he)
        old = (self.corner_vertex(corner_he), mesh.face_degrees, np.arange(mesh.n_faces), corner_values)

        he_next = np.asarray(he.he_next, np.int64)
        e = np.flatnonzero(self.beveled)
        h, g = 2 * e, 2 * e + 1
        strips = np.stack([self.corner_vertex(he_next[h]), self.corner_vertex(h),
                           self.corner_vertex(he_next[g]), self.corner_vertex(g)], axis=1)
        strip_flat, strip_degrees, kept = drop_repeats(strips)
        corner_of = corner_of_halfedge(he, mesh.n_corners)
        strip_corners = np.stack([corner_of[he_next[h]], corner_of[h], corner_of[he_next[g]], corner_of[g]],
                                 axis=1)[kept]
        edge_faces = (strip_flat, strip_degrees, rings.face[rings.slot_of[h]],
                      {name: values[strip_corners] for name, values in corner_values.items()})

        # Vertex polygons: the sectors in ring order, closed through the vertex on the boundary.
        cut = np.flatnonzero(self.moving)
        n_sectors = np.bincount(self.sector_owner, minlength=mesh.n_vertices)[cut]
        closing = self.boundary_vertex[cut].astype(np.int64)
        counts = n_sectors + closing
        offsets = offsets_of(counts)
        flat = np.empty(int(counts.sum()), np.int64)
        first_sector = np.searchsorted(self.sector_owner, cut)
        rank = np.arange(len(self.sector_owner)) - np.repeat(first_sector, n_sectors)
        polygon = np.repeat(np.arange(len(cut)), n_sectors)
        flat[offsets[polygon] + rank] = mesh.n_vertices + np.arange(len(self.sector_owner))
        flat[offsets[1:][closing > 0] - 1] = cut[closing > 0]
        source = rings.face[self.sector_slot[np.minimum(first_sector, max(len(self.sector_slot) - 1, 0))]] \
            if len(self.sector_slot) else np.zeros(len(cut), np.int64)
        # a sector's corner takes its value in the sector's first face; the closing vertex its own there
        first_corner = corner_of[rings.halfedge[self.sector_slot]]
        closing_corner = corner_of[rings.halfedge[rings.offsets[cut[closing > 0]]]]
        ring_values = {}
        for name, values in corner_values.items():
            flat_values = np.zeros((len(flat), *values.shape[1:]), values.dtype)
            flat_values[offsets[polygon] + rank] = values[first_corner]
            flat_values[offsets[1:][closing > 0] - 1] = mesh.corner_attributes[name][closing_corner]
            ring_values[name] = flat_values
        vertex_faces = (flat, counts, source, ring_values)

        vertex = {name: np.concatenate([values, values[self.sector_owner]])
                  for name, values in mesh.vertex_attributes.items()}
        return build_mesh(vertices, [old, edge_faces, vertex_faces], vertex_attributes=vertex,
                          face_attributes=dict(mesh.face_attributes))

    def _corner_values(self, vertices: np.ndarray, corner_he: np.ndarray) -> dict[str, NDArray[Any]]:
        """Float corner attributes (UVs) at the old faces' moved corners: the move d of corner c
        written as α e₁ + β e₂ over its face's two edges (least squares), applied to the values."""
        mesh = self.mesh
        floats = {n: v for n, v in mesh.corner_attributes.items() if v.dtype.kind == "f"}
        if not floats:
            return {}
        P = mesh.vertices
        nxt = mesh.corner_next.astype(np.int64)
        prv = np.empty_like(nxt)
        prv[nxt] = np.arange(len(nxt))
        idx = mesh.face_indices
        d = vertices[self.corner_vertex(corner_he)] - P[idx]
        e1, e2 = P[idx[nxt]] - P[idx], P[idx[prv]] - P[idx]
        a, b, c = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
        r1, r2 = np.einsum("ij,ij->i", d, e1), np.einsum("ij,ij->i", d, e2)
        det = a * c - b * b
        ok = det > 1e-12 * a * c
        alpha = np.divide(c * r1 - b * r2, det, out=np.zeros_like(det), where=ok)
        beta = np.divide(a * r2 - b * r1, det, out=np.zeros_like(det), where=ok)
        out: dict[str, NDArray[Any]] = {}
        for name, values in floats.items():
            shape = (-1,) + (1,) * (values.ndim - 1)
            moved = (values + alpha.reshape(shape) * (values[nxt] - values)
                     + beta.reshape(shape) * (values[prv] - values))
            out[name] = moved.astype(values.dtype)
        return out
