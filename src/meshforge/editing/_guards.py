"""Guards for the operators: topological validity (link condition, flip validity) and geometric checks.

Topological guards return ``True`` when the operation keeps an oriented 2-manifold and honour
the locks (``state.locked_vertex``, ``state.locked_edge``).  Geometric guards are separate
kernels so that an algorithm pays only for the ones it uses: fold-over after a collapse, and
the worst angle / aspect ratio of the triangles around a vertex or a collapse.  Angles are in
radians at this level.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Union

import numpy as np
from numpy.typing import NDArray

from ._state import EDGE_SLOTS, VERTEX_SLOTS, core, find_halfedge, next_stamp, small

if TYPE_CHECKING:
    from ._state import EditState

    _Point = Union[NDArray[np.float64], tuple[float, float, float]]
    """A position: an array, or the ``_NOWHERE`` tuple passed with v0 = v1 = −1."""

DEGENERATE_AREA = 1e-12
"""A face counts as degenerate when |twice its vector area| ≤ this × (its longest side)²."""

_NOWHERE = (0.0, 0.0, 0.0)
"""The ``p`` passed with v0 = v1 = −1: positions as they are now."""


# ---------------------------------------------------------------------- topology
@small
def _opposite_vertex(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32], h: int) -> int:
    """The third vertex of the triangle of ``h``; −1 on the boundary or when the face is a polygon."""
    if he_face[h] < 0:
        return -1
    h1 = he_next[h]
    if he_next[he_next[h1]] != h:
        return -1
    opposite: int = he_to[h1]
    return opposite


@small
def _is_ear(he_next: NDArray[np.int32], he_face: NDArray[np.int32], h: int) -> bool:
    """The triangle of h has both other sides on the boundary (collapsing h would leave a dangling edge)."""
    h1 = he_next[h]
    h2 = he_next[h1]
    ear: bool = max(he_face[h1 ^ 1], he_face[h2 ^ 1]) < 0
    return ear


@core
def _quad_becomes_duplicate(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32], h: int,
                            v0: int, v1: int) -> bool:
    """The face of h is a quad whose collapse leaves a triangle (v1, a, b) on the same vertices as
    another triangle: an existing (v1, b, a) or (v0, b, a) (renamed by the collapse), or the quad
    on the other side of the edge shrinking too."""
    h2 = he_next[he_next[h]]
    h3 = he_next[h2]
    if he_next[h3] != h:
        return False
    g = h2 ^ 1
    opposite = _opposite_vertex(he_to, he_next, he_face, g)
    if opposite == v0 or opposite == v1:
        return True
    f = he_face[g]
    if f < 0 or f != he_face[h ^ 1]:
        return False
    quad: bool = he_next[he_next[he_next[he_next[g]]]] == g
    return quad


@core
def is_collapse_ok(state: EditState, h: int) -> bool:
    """Collapsing ``h`` (from-vertex removed, to-vertex kept) keeps an oriented 2-manifold.

    The link condition of Dey et al. (1999) with PMP's boundary rules.  Refused when
    - the edge is deleted, from(h) is locked, or any edge at from(h) is locked (it would move
      or vanish; collapsing *onto* a locked vertex is allowed — keep its position);
    - a triangle beside the edge has its two other sides on the boundary (an ear: the
      collapse would leave a dangling edge; this also refuses the last triangle);
    - both faces beside the edge are triangles with the same opposite vertex;
    - the edge is interior but both endpoints are on the boundary (the result would be a
      pinched, non-manifold vertex);
    - the endpoints have a common neighbour other than the opposite vertices of the
      triangles beside the edge (two edges would merge into one with > 2 faces);
    - the edge is inside a tetrahedron (the opposite vertices are joined by an edge whose two
      triangles are the other two faces: two faces on the same three vertices would remain),
      or a quad beside the edge would shrink onto an existing triangle the same way;
    - a polygon face (degree > 3) at from(h), other than the two beside the edge, contains
      to(h) (it would repeat a vertex).

    When it returns True, ``state.stamp`` holds the mark ``state.counts[STAMP]`` on exactly the
    neighbours of to(h) (callers may use it to test adjacency to to(h) in O(1)).
    """
    if h < 0 or h >= 2 * state.counts[EDGE_SLOTS]:
        return False
    if state.edge_deleted[h >> 1]:
        return False
    he_to, he_next, he_face = state.he_to, state.he_next, state.he_face
    vertex_he, stamp, locked_edge = state.vertex_he, state.stamp, state.locked_edge
    o = h ^ 1
    v0 = he_to[o]
    v1 = he_to[h]
    if state.locked_vertex[v0]:
        return False
    fh = he_face[h]
    fo = he_face[o]
    vl = _opposite_vertex(he_to, he_next, he_face, h)
    vr = _opposite_vertex(he_to, he_next, he_face, o)
    if vl >= 0:
        if _is_ear(he_next, he_face, h) or vl == vr:
            return False
    if vr >= 0:
        if _is_ear(he_next, he_face, o):
            return False
    if fh >= 0 and vl < 0:
        if _quad_becomes_duplicate(he_to, he_next, he_face, h, v0, v1):
            return False
    if fo >= 0 and vr < 0:
        if _quad_becomes_duplicate(he_to, he_next, he_face, o, v0, v1):
            return False
    if fh >= 0 and fo >= 0:
        # An interior edge between two boundary vertices.
        if max(he_face[vertex_he[v0]], he_face[vertex_he[v1]]) < 0:
            return False
    # Mark the neighbours of v1, then walk the ring of v0.
    mark = next_stamp(state)
    g0 = vertex_he[v1]
    g = g0
    while True:
        stamp[he_to[g]] = mark
        g = he_next[g ^ 1]
        if g == g0:
            break
    valence0 = 0
    g0 = vertex_he[v0]
    g = g0
    while True:
        valence0 += 1
        if locked_edge[g >> 1]:
            return False
        w = he_to[g]
        if stamp[w] == mark:
            if w != v1 and w != vl and w != vr:
                return False
        f = he_face[g]
        if f >= 0 and f != fh and f != fo:
            k = he_next[g]
            if he_next[he_next[k]] != g:  # a polygon: must not contain v1
                while k != g:
                    if he_to[k] == v1:
                        return False
                    k = he_next[k]
        g = he_next[g ^ 1]
        if g == g0:
            break
    if valence0 == 3 and vl >= 0 and vr >= 0:
        if _in_tetrahedron(state, v0, v1, vl, vr):
            return False
    return True


@small
def _in_tetrahedron(state: EditState, v0: int, v1: int, vl: int, vr: int) -> bool:
    """Edge vl–vr exists and its two faces are triangles with third vertices v0 and v1."""
    he_to, he_next, he_face = state.he_to, state.he_next, state.he_face
    g = find_halfedge(state, vl, vr)
    if g < 0:
        return False
    a: int = _opposite_vertex(he_to, he_next, he_face, g)
    b: int = _opposite_vertex(he_to, he_next, he_face, g ^ 1)
    return (a == v0 and b == v1) or (a == v1 and b == v0)


@core
def is_flip_ok(state: EditState, e: int) -> bool:
    """Flipping edge ``e`` keeps a manifold: e is live, unlocked, interior, between two triangles,
    their opposite vertices differ and are not joined by an edge already.

    As in PMP there is no valence rule: an interior endpoint of valence 3 is refused by the
    existing-edge test anyway; a boundary endpoint of valence 3 may drop to valence 2.
    """
    if e < 0 or e >= state.counts[EDGE_SLOTS]:
        return False
    if state.edge_deleted[e]:
        return False
    if state.locked_edge[e]:
        return False
    he_to, he_next, he_face = state.he_to, state.he_next, state.he_face
    h0 = 2 * e
    h1 = h0 + 1
    a = _opposite_vertex(he_to, he_next, he_face, h0)
    b = _opposite_vertex(he_to, he_next, he_face, h1)
    if min(a, b) < 0:
        return False
    if a == b:
        return False
    unjoined: bool = find_halfedge(state, a, b) < 0
    return unjoined


@core
def hole_start(state: EditState, v: int) -> int:
    """The outgoing half-edge of ``v`` whose face begins the hole polygon of ``remove_vertex(v)``.

    The hole's corners run counter-clockwise around v, from face to face by ``twin(prev(g))``:
    for an interior vertex from ``vertex_he[v]``; for a boundary vertex from the twin of the
    boundary half-edge that enters v, so that the walk ends at ``vertex_he[v]`` (the boundary
    half-edge that leaves v).  −1 for an isolated vertex.
    """
    h0: int = state.vertex_he[v]
    if h0 < 0:
        return -1
    if state.he_face[h0] < 0:
        entering_twin: int = state.he_prev[h0] ^ 1
        return entering_twin
    return h0


@core
def is_remove_vertex_ok(state: EditState, v: int) -> bool:
    """``remove_vertex(v)`` keeps an oriented 2-manifold.

    The hole polygon's corners are the vertices of v's faces other than v, in order (for a
    boundary vertex, closed by a new boundary edge between its two boundary neighbours).
    Refused when
    - v is deleted, isolated or locked, or an edge at v is locked;
    - the polygon repeats a vertex (two faces at v share a vertex besides their common
      spoke: the polygon would pinch);
    - the polygon is a triangle on the same three vertices as a triangle across one of its
      sides (a vertex of valence 3 on a tetrahedron);
    - v is on the boundary and its two boundary neighbours are joined by an edge already
      (the hole is a triangle: closing it would duplicate that edge), or v has a single face
      (an *ear*: there is no hole to leave — remove its triangle with ``collapse`` along a
      boundary edge of v instead).
    Costs one walk around v and its faces.
    """
    n_v = state.counts[VERTEX_SLOTS]
    if v < 0 or v >= n_v:
        return False
    if state.vertex_deleted[v] or state.locked_vertex[v]:
        return False
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    stamp, locked_edge = state.stamp, state.locked_edge
    start = hole_start(state, v)
    if start < 0:
        return False
    boundary = he_face[state.vertex_he[v]] < 0
    mark = next_stamp(state)
    corners = 0
    g = start
    while True:
        if locked_edge[g >> 1]:
            return False
        k = he_next[g]
        last = he_prev[g]
        while k != last:  # the face's sides away from v: the hole's sides
            w = he_to[k ^ 1]
            if stamp[w] == mark:
                return False
            stamp[w] = mark
            corners += 1
            k = he_next[k]
        g = last ^ 1
        if he_face[g] < 0 or g == start:
            break
    if boundary:
        if locked_edge[g >> 1]:  # the boundary half-edge leaving v
            return False
        w = he_to[g]
        if stamp[w] == mark:
            return False
        stamp[w] = mark
        corners += 1
        if corners == 2 or find_halfedge(state, he_to[start], w) >= 0:
            return False
    if corners == 3:
        # A triangular hole: no triangle across one of its sides may have the third corner opposite.
        g = start
        while True:
            k = he_next[g]
            last = he_prev[g]
            while k != last:
                t = k ^ 1
                if he_face[t] >= 0:
                    t1 = he_next[t]
                    if he_next[he_next[t1]] == t:
                        opposite = he_to[t1]
                        if opposite != v and stamp[opposite] == mark:
                            return False
                k = he_next[k]
            g = last ^ 1
            if he_face[g] < 0 or g == start:
                break
    return True


# ---------------------------------------------------------------------- geometry
@small
def _position(points: NDArray[np.float64], w: int, v0: int, v1: int, p: _Point, k: int) -> float:
    """Coordinate k of vertex w after collapsing v0 into v1 placed at p (now, with v0 = v1 = −1)."""
    if w == v0 or w == v1:
        return p[k]
    now: float = points[w, k]
    return now


@core
def _face_normal_after(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64], h: int,
                       v0: int, v1: int, p: _Point) -> tuple[float, float, float, float]:
    """Twice the vector area of the face of h (Newell, relative to its first corner) and its longest side².

    Positions are those after collapsing v0 into v1 at p (pass v0 = v1 = −1 for the current ones).
    """
    w0 = he_to[h ^ 1]
    ox = _position(points, w0, v0, v1, p, 0)
    oy = _position(points, w0, v0, v1, p, 1)
    oz = _position(points, w0, v0, v1, p, 2)
    nx = ny = nz = 0.0
    longest = 0.0
    ax = ay = az = 0.0
    g = h
    while True:
        w = he_to[g]
        bx = _position(points, w, v0, v1, p, 0) - ox
        by = _position(points, w, v0, v1, p, 1) - oy
        bz = _position(points, w, v0, v1, p, 2) - oz
        nx += ay * bz - az * by
        ny += az * bx - ax * bz
        nz += ax * by - ay * bx
        side = (bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2
        longest = max(longest, side)
        ax, ay, az = bx, by, bz
        g = he_next[g]
        if g == h:
            break
    return nx, ny, nz, longest


@core
def _face_folds(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64], g: int, v0: int,
                v1: int, p: NDArray[np.float64], min_cos: float) -> bool:
    """The face of g turns by more than acos(min_cos) or becomes degenerate in the collapse."""
    nx, ny, nz, _ = _face_normal_after(he_to, he_next, points, g, -1, -1, _NOWHERE)
    mx, my, mz, longest = _face_normal_after(he_to, he_next, points, g, v0, v1, p)
    before = np.sqrt(nx * nx + ny * ny + nz * nz)
    after = np.sqrt(mx * mx + my * my + mz * mz)
    if before <= 0.0:
        return False  # already degenerate: no direction to keep
    if after <= DEGENERATE_AREA * longest:
        return True
    folds: bool = nx * mx + ny * my + nz * mz < min_cos * before * after
    return folds


@small
def _triangle_turns(ax: float, ay: float, az: float, bx: float, by: float, bz: float, qx: float, qy: float, qz: float,
                    px: float, py: float, pz: float, min_cos: float) -> bool:
    """Triangle (a, b, q) turns by more than acos(min_cos) or becomes degenerate when a moves to p.

    With e = q − b the side opposite a, the normal before is n = (b − a) × e and after
    m = (b − p) × e.  Degenerate after: |m| ≤ ``DEGENERATE_AREA`` × (longest side)²; already
    degenerate before: not judged.  The turn test n·m < min_cos |n| |m| is compared squared,
    without square roots (the hot path of the decimation engine)."""
    ex, ey, ez = qx - bx, qy - by, qz - bz
    ux, uy, uz = bx - ax, by - ay, bz - az
    nx, ny, nz = uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex
    ux, uy, uz = bx - px, by - py, bz - pz
    mx, my, mz = uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex
    before2 = nx * nx + ny * ny + nz * nz
    if not before2 > 0.0:
        return False
    after2 = mx * mx + my * my + mz * mz
    vx, vy, vz = qx - px, qy - py, qz - pz
    longest = max(ex * ex + ey * ey + ez * ez, max(ux * ux + uy * uy + uz * uz, vx * vx + vy * vy + vz * vz))
    if after2 <= (DEGENERATE_AREA * longest) ** 2:
        return True
    dot = nx * mx + ny * my + nz * mz
    bound2 = min_cos * min_cos * before2 * after2
    return (dot < 0.0 and (min_cos >= 0.0 or dot * dot > bound2)) or (min_cos > 0.0 and dot * dot < bound2)


@core
def _fan_folds(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
               vertex_he: NDArray[np.int32], points: NDArray[np.float64], centre: int, skip_a: int, skip_b: int,
               px: float, py: float, pz: float, min_cos: float) -> bool:
    """A triangle around ``centre`` (other than faces skip_a, skip_b) folds when ``centre`` moves
    to p (:func:`_triangle_turns`); reads only (to, next) of each spoke."""
    cx, cy, cz = points[centre, 0], points[centre, 1], points[centre, 2]
    g0 = vertex_he[centre]
    g = g0
    while True:
        f = he_face[g]
        if f >= 0 and f != skip_a and f != skip_b:
            b = he_to[g]
            c = he_to[he_next[g]]
            if _triangle_turns(cx, cy, cz, points[b, 0], points[b, 1], points[b, 2], points[c, 0], points[c, 1],
                               points[c, 2], px, py, pz, min_cos):
                return True
        g = he_next[g ^ 1]
        if g == g0:
            break
    return False


@small
def collapse_flips_triangle_normals(state: EditState, h: int, p: NDArray[np.float64], min_cos: float) -> bool:
    """:func:`collapse_flips_normals` for a triangle mesh (every face around both ends a
    triangle): the same test, without the polygon case, reading only the spokes' (to, next)."""
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    v0 = he_to[h ^ 1]
    v1 = he_to[h]
    fh = he_face[h]
    fo = he_face[h ^ 1]
    folds: bool = (_fan_folds(he_to, he_next, he_face, vertex_he, points, v0, fh, fo, p[0], p[1], p[2], min_cos)
                   or _fan_folds(he_to, he_next, he_face, vertex_he, points, v1, fh, fo, p[0], p[1], p[2], min_cos))
    return folds


@core
def collapse_flips_normals(state: EditState, h: int, p: NDArray[np.float64], min_cos: float) -> bool:
    """Collapsing ``h`` with the kept vertex at ``p`` folds the surface.

    True when a face that survives the collapse (around either endpoint; the triangles beside
    the edge vanish) turns its normal by more than acos(``min_cos``) — pass
    ``np.cos(max_angle)`` — or becomes degenerate (twice its area ≤ :data:`DEGENERATE_AREA` ×
    longest side²).  Faces degenerate already are not judged.  A triangle is judged by
    :func:`_triangle_turns` (cross products of its spoke, no square roots), a polygon by its
    Newell normal.
    """
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    o = h ^ 1
    v0 = he_to[o]
    v1 = he_to[h]
    fh = he_face[h]
    fo = he_face[o]
    # Triangles beside the edge vanish; polygons beside it survive and are judged once, from v0.
    skip_h = -2
    skip_o = -2
    if fh >= 0:
        if he_next[he_next[he_next[h]]] == h:
            skip_h = fh
    if fo >= 0:
        if he_next[he_next[he_next[o]]] == o:
            skip_o = fo
    for centre in (v0, v1):
        g0 = vertex_he[centre]
        g = g0
        while True:
            f = he_face[g]
            judge = f >= 0 and f != skip_h and f != skip_o
            if centre == v1 and (f == fh or f == fo):
                judge = False
            if judge:
                b = he_to[g]
                c = he_to[he_next[g]]
                if he_next[he_next[he_next[g]]] != g:
                    if _face_folds(he_to, he_next, points, g, v0, v1, p, min_cos):
                        return True
                elif _triangle_turns(points[centre, 0], points[centre, 1], points[centre, 2], points[b, 0],
                                     points[b, 1], points[b, 2], points[c, 0], points[c, 1], points[c, 2], p[0], p[1],
                                     p[2], min_cos):
                    return True
            g = he_next[g ^ 1]
            if g == g0:
                break
    return False


@core
def triangle_min_angle(ax: float, ay: float, az: float, bx: float, by: float, bz: float, cx: float, cy: float,
                       cz: float) -> float:
    """The smallest corner angle (radians) of triangle abc, atan2(|u × v|, u · v) at each corner."""
    best = np.inf
    for corner in range(3):
        if corner == 0:
            ux, uy, uz, vx, vy, vz = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
        elif corner == 1:
            ux, uy, uz, vx, vy, vz = cx - bx, cy - by, cz - bz, ax - bx, ay - by, az - bz
        else:
            ux, uy, uz, vx, vy, vz = ax - cx, ay - cy, az - cz, bx - cx, by - cy, bz - cz
        wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        best = min(best, np.arctan2(np.sqrt(wx * wx + wy * wy + wz * wz), ux * vx + uy * vy + uz * vz))
    return best


@core
def triangle_aspect_ratio(ax: float, ay: float, az: float, bx: float, by: float, bz: float, cx: float, cy: float,
                          cz: float) -> float:
    """√3 l_max² / (4A): 1 for an equilateral triangle, ∞ for a degenerate one (as geometry.quality)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    double_area = np.sqrt(wx * wx + wy * wy + wz * wz)
    longest = max(ux * ux + uy * uy + uz * uz, max(vx * vx + vy * vy + vz * vz,
                                                   (cx - bx) ** 2 + (cy - by) ** 2 + (cz - bz) ** 2))
    if double_area <= 0.0:
        return np.inf
    aspect: float = np.sqrt(3.0) * longest / (2.0 * double_area)
    return aspect


@core
def _triangle_quality_after(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64], g: int,
                            v0: int, v1: int, p: _Point) -> tuple[float, float]:
    """(min angle, aspect ratio) of the triangle of g after collapsing v0 into v1 at p (v0 = v1 = −1: now)."""
    a = he_to[g ^ 1]
    b = he_to[g]
    c = he_to[he_next[g]]
    ax, ay, az = _position(points, a, v0, v1, p, 0), _position(points, a, v0, v1, p, 1), \
        _position(points, a, v0, v1, p, 2)
    bx, by, bz = _position(points, b, v0, v1, p, 0), _position(points, b, v0, v1, p, 1), \
        _position(points, b, v0, v1, p, 2)
    cx, cy, cz = _position(points, c, v0, v1, p, 0), _position(points, c, v0, v1, p, 1), \
        _position(points, c, v0, v1, p, 2)
    return (triangle_min_angle(ax, ay, az, bx, by, bz, cx, cy, cz),
            triangle_aspect_ratio(ax, ay, az, bx, by, bz, cx, cy, cz))


@core
def _ring_quality(state: EditState, centres: tuple[int, ...], skip_a: int, skip_b: int, v0: int, v1: int,
                  p: _Point) -> tuple[float, float]:
    """(smallest angle, largest aspect) of the triangles around the vertices ``centres``.

    Faces ``skip_a`` and ``skip_b`` are left out; a triangle at two centres must be one of
    them (true for the endpoints of an edge), so none is counted twice.
    """
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    min_angle = np.inf
    max_aspect = 0.0
    for i in range(len(centres)):
        g0 = vertex_he[centres[i]]
        if g0 < 0:
            continue
        g = g0
        while True:
            f = he_face[g]
            if f >= 0 and f != skip_a and f != skip_b:
                if he_next[he_next[he_next[g]]] == g:
                    angle, aspect = _triangle_quality_after(he_to, he_next, points, g, v0, v1, p)
                    min_angle = min(min_angle, angle)
                    max_aspect = max(max_aspect, aspect)
            g = he_next[g ^ 1]
            if g == g0:
                break
    return min_angle, max_aspect


@core
def collapse_quality(state: EditState, h: int, p: NDArray[np.float64]) -> tuple[float, float]:
    """(smallest angle, largest aspect ratio) of the triangles that survive collapsing ``h`` with
    the kept vertex at ``p`` (radians; polygons are skipped; (inf, 0.0) when there are none)."""
    o = h ^ 1
    v0 = state.he_to[o]
    v1 = state.he_to[h]
    quality: tuple[float, float] = _ring_quality(state, (v0, v1), state.he_face[h], state.he_face[o], v0, v1, p)
    return quality


@core
def vertex_quality(state: EditState, v: int) -> tuple[float, float]:
    """(smallest angle, largest aspect ratio) of the triangles around ``v`` now (radians; (inf, 0.0) if none)."""
    quality: tuple[float, float] = _ring_quality(state, (v,), -2, -2, -1, -1, _NOWHERE)
    return quality


@core
def face_quality(state: EditState, f: int) -> tuple[float, float]:
    """(smallest angle, aspect ratio) of triangle ``f`` (radians)."""
    quality: tuple[float, float] = _triangle_quality_after(state.he_to, state.he_next, state.points, state.face_he[f],
                                                           -1, -1, _NOWHERE)
    return quality
