"""The marching-cubes case table, derived from the cube's geometry rather than typed in.

For each of the 256 sign patterns of a cell's eight corners the surface inside the cell is
built from its traces on the six faces (Lorensen & Cline 1987): on a face, each edge whose ends
differ in sign carries a surface vertex; two such vertices are joined by a segment; a face with
four (corners alternating in sign, the ambiguous face) joins them so that the *inside* corners
stay apart.  That rule depends on the face's four corners only, so the two cells that share a
face always agree on it: the surface is closed and every edge has exactly two triangles (the
consistency condition of Nielson & Hamann 1991, "The asymptotic decider", met here by a fixed
choice instead of the decider's bilinear test).

Each segment is directed so that, seen from outside the cell, the inside corners lie on its
right; the segments then chain into closed loops oriented counter-clockwise around the outward
normal (inside → outside), and each loop is cut into a fan of triangles.  The apex of the fan
is chosen so that no diagonal joins two vertices on one cell face: such a diagonal could also
be a diagonal of the neighbouring cell and make an edge with four triangles.

Corner ``c`` of a cell sits at ``(c & 1, c >> 1 & 1, c >> 2 & 1)``; edge ``4a + r`` runs along
axis ``a`` from the ``r``-th corner with bit ``a`` clear.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

__all__ = ["cell_tables", "EDGE_AXIS", "EDGE_BASE"]


def _edges() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    axis: list[int] = []
    base: list[int] = []
    for a in range(3):
        for c in range(8):
            if not c >> a & 1:
                axis.append(a)
                base.append(c)
    return np.array(axis, np.int32), np.array(base, np.int32)


EDGE_AXIS, _EDGE_CORNER = _edges()
EDGE_BASE = np.array([[c & 1, c >> 1 & 1, c >> 2 & 1] for c in _EDGE_CORNER], np.int32)
"""(12, 3): the corner an edge starts from, as offsets in the cell."""


def _corner(c: int) -> np.ndarray:
    return np.array([c & 1, c >> 1 & 1, c >> 2 & 1], float)


def _edge_of(c0: int, c1: int) -> int:
    low, high = min(c0, c1), max(c0, c1)
    a = (high ^ low).bit_length() - 1
    return next(e for e in range(12) if EDGE_AXIS[e] == a and _EDGE_CORNER[e] == low)


def _faces() -> list[tuple[NDArray[np.float64], list[int]]]:
    """The six faces: (outward normal, four corners in cyclic order)."""
    faces: list[tuple[NDArray[np.float64], list[int]]] = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for side in (0, 1):
            ring: list[int] = []
            for ub, uc in ((0, 0), (1, 0), (1, 1), (0, 1)):
                ring.append((side << a) | (ub << b) | (uc << c))
            normal = np.zeros(3)
            normal[a] = 1.0 if side else -1.0
            faces.append((normal, ring))
    return faces


_FACES = _faces()
_EDGE_FACES = [frozenset(f for f, (_, ring) in enumerate(_FACES)
                         if _EDGE_CORNER[e] in ring and (_EDGE_CORNER[e] | 1 << EDGE_AXIS[e]) in ring)
               for e in range(12)]


def _segments(case: int) -> dict[int, int]:
    """Directed segments ``{from_edge: to_edge}`` of the surface's trace on the cell faces."""
    inside = [bool(case >> c & 1) for c in range(8)]
    following: dict[int, int] = {}
    for normal, ring in _FACES:
        crossings = [k for k in range(4) if inside[ring[k]] != inside[ring[(k + 1) % 4]]]
        pairs: list[tuple[int, int, int]] = []  # (edge, edge, an inside corner on the side the segment cuts off)
        if len(crossings) == 2:
            k0, k1 = crossings
            reference = next(ring[k] for k in range(4) if inside[ring[k]])
            pairs.append((_edge_of(ring[k0], ring[(k0 + 1) % 4]), _edge_of(ring[k1], ring[(k1 + 1) % 4]), reference))
        elif len(crossings) == 4:
            for k in range(4):
                if inside[ring[k]]:  # cut this inside corner off: its two face edges
                    pairs.append((_edge_of(ring[k], ring[(k + 1) % 4]), _edge_of(ring[(k - 1) % 4], ring[k]), ring[k]))
        for e0, e1, reference in pairs:
            p, q = _midpoint(e0), _midpoint(e1)
            if np.dot(np.cross(q - p, _corner(reference) - p), normal) > 0:
                e0, e1 = e1, e0  # the inside corner must lie on the right, seen from outside
            following[e0] = e1
    return following


def _midpoint(e: int) -> NDArray[np.float64]:
    midpoint: NDArray[np.float64] = 0.5 * (_corner(_EDGE_CORNER[e]) + _corner(_EDGE_CORNER[e] | 1 << EDGE_AXIS[e]))
    return midpoint


def _fan(loop: list[int]) -> list[tuple[int, int, int]]:
    n = len(loop)
    for apex in range(n):
        order = loop[apex:] + loop[:apex]
        if all(not (_EDGE_FACES[order[0]] & _EDGE_FACES[order[k]]) for k in range(2, n - 1)):
            return [(order[0], order[k], order[k + 1]) for k in range(1, n - 1)]
    raise AssertionError(f"no safe fan for loop {loop}")  # never: checked over all 256 cases at build


@functools.lru_cache(maxsize=None)
def cell_tables() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """``(counts, edges)``: triangles per case (256,) int32 and their edges (256, 12, 3) int32."""
    counts = np.zeros(256, np.int32)
    edges = np.full((256, 12, 3), -1, np.int32)
    for case in range(256):
        following = _segments(case)
        triangles: list[tuple[int, int, int]] = []
        while following:
            start = min(following)
            loop = [start]
            nxt = following.pop(start)
            while nxt != start:
                loop.append(nxt)
                nxt = following.pop(nxt)
            triangles.extend(_fan(loop))
        counts[case] = len(triangles)
        if triangles:
            edges[case, :len(triangles)] = triangles
    counts.flags.writeable = False
    edges.flags.writeable = False
    return counts, edges
