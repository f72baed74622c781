"""Consistent and outward face orientation of raw face lists (non-manifold, multi-part, cracked).

The procedure orients manifold patches, then joins them across seams and cracks (the approach of
Borodin, Zachmann & Klein, "Consistent normal orientation for polygonal meshes", CGI 2004):

1. classify edges by their number of faces: boundary (1), manifold (2), non-manifold (> 2);
2. partition the faces into patches connected through manifold edges;
3. orient each patch consistently by breadth-first search: across a manifold edge the two faces
   must traverse it in opposite directions;
4. find patch–patch boundaries that lie on each other (boundary edges of different patches whose
   midpoints are closer than ``gap`` × their length and that are parallel: unwelded seams and
   cracks) and non-manifold edges where exactly one face of each of two patches meets, and
5. propagate orientations across them, strongest evidence (shared length) first, with a
   union–find that keeps the relative flip of every merged pair of patches;

then every group of patches faces outward: a closed group by the sign of its enclosed volume,
flipped again when it lies inside an odd number of other closed groups (a cavity wall); an open
group by the generalized winding number of the whole mesh (Jacobson et al. 2013) sampled just in
front of and just behind its faces — the side with the smaller winding number is outside, the
visibility idea of Takayama et al. 2014, "Simple and robust orientation…", SGP 2014.

Works on the face list alone, so it accepts what :class:`~meshforge.halfedge.HalfEdges` refuses.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from ._numba import kernel
from ._kernels import counting_sort
from .mesh import INDEX_DTYPE, Mesh

__all__ = ["OrientationReport", "orient", "orient_faces"]


@dataclass(frozen=True)
class OrientationReport:
    """What :func:`orient` did.

    ``flipped_faces``: faces whose winding was reversed; ``patches``: manifold patches found;
    ``groups``: groups after joining patches across seams; ``non_orientable_patches``: patches
    with an odd cycle (Möbius-like; some of their edges stay inconsistent);
    ``undecided_groups``: open groups whose inside/outside vote was too close to call (left as
    step 5 made them); ``seam_links``/``conflicting_links``: cross-patch constraints used/refused.
    """

    faces: int
    flipped_faces: int
    patches: int
    groups: int
    closed_groups: int
    open_groups: int
    non_orientable_patches: int
    undecided_groups: int
    seam_links: int
    conflicting_links: int

    def to_dict(self) -> dict[str, int]:
        return asdict(self)


def orient(mesh: Mesh, *, outward: bool = True, gap: float = 0.25, samples_per_group: int = 64,
           seed: int = 0) -> tuple[Mesh, OrientationReport]:
    """Make the face orientation consistent (and outward) — see the module docstring.

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh; non-manifold and multi-part input is fine.
    outward : bool, default True
        Also choose, per group, the side that faces out; otherwise only consistency.
    gap : float, default 0.25
        Boundary edges of different patches count as one seam when their midpoints are closer
        than ``gap`` × the shorter edge length (relative, so scale-free).
    samples_per_group : int, default 64
        Points per open group at which the winding number votes for a side.
    seed : int
        Sampling seed (the result is deterministic for a given seed).

    Returns
    -------
    (Mesh, OrientationReport)
        The re-oriented mesh (corner attributes follow their corners) and what was done.
    """
    flip, report = orient_faces(mesh, outward=outward, gap=gap, samples_per_group=samples_per_group, seed=seed)
    return flip_faces(mesh, flip), report


def orient_faces(mesh: Mesh, *, outward: bool = True, gap: float = 0.25, samples_per_group: int = 64,
                 seed: int = 0) -> tuple[np.ndarray, OrientationReport]:
    """The per-face flip decision of :func:`orient` ((F,) bool) and its report, without a new mesh."""
    edges = _directed_edges(mesh)
    patch, flip, non_orientable = _orient_patches(mesh, edges)
    n_patches = int(patch.max(initial=-1)) + 1
    links = np.concatenate([_nonmanifold_links(edges, patch, flip), _seam_links(mesh, edges, patch, flip, gap)])
    group, relative, used, conflicts = _join_patches(n_patches, links)
    flip ^= relative[patch]
    face_group = group[patch]
    n_groups = int(group.max(initial=-1)) + 1
    closed = _closed_groups(edges, face_group, n_groups)
    undecided = 0
    if outward and mesh.n_faces:
        flip, undecided = _face_outward(mesh, flip, face_group, closed, samples_per_group, seed)
    report = OrientationReport(
        faces=mesh.n_faces,
        flipped_faces=int(flip.sum()),
        patches=n_patches,
        groups=n_groups,
        closed_groups=int(closed.sum()),
        open_groups=int(n_groups - closed.sum()),
        non_orientable_patches=int(non_orientable),
        undecided_groups=undecided,
        seam_links=int(used),
        conflicting_links=int(conflicts),
    )
    return flip, report


def flip_faces(mesh: Mesh, flip: np.ndarray) -> Mesh:
    """``mesh`` with the corner order of the faces where ``flip`` is True reversed."""
    if not flip.any():
        return mesh
    order = _reversed_corner_order(mesh, flip.astype(np.bool_))
    return Mesh(
        mesh.vertices,
        mesh.face_indices[order],
        face_offsets=mesh.face_offsets,
        vertex_attributes=mesh.vertex_attributes,
        face_attributes=mesh.face_attributes,
        corner_attributes={k: v[order] for k, v in mesh.corner_attributes.items()},
        allow_degenerate_faces=True,
    )


def _reversed_corner_order(mesh: Mesh, flip: np.ndarray) -> np.ndarray:
    """Corner permutation that reverses the faces marked in ``flip`` (first corner kept first):
    corner c of a flipped face [s, e) other than s takes corner s + e − c."""
    corners = np.arange(mesh.n_corners, dtype=np.int64)
    face = mesh.corner_faces
    start = mesh.face_offsets[face].astype(np.int64)
    moved = flip[face] & (corners != start)
    order = corners.copy()
    order[moved] = start[moved] + mesh.face_offsets[face[moved] + 1] - corners[moved]
    return order


# ---------------------------------------------------------------------------------------- steps 1–3
@dataclass(frozen=True)
class _Edges:
    """Corners sorted by undirected edge: ``order`` (corners), ``start`` (run starts), ``size``."""

    tail: NDArray[np.int32]  # (C,) vertex a of the directed corner edge a → b
    head: NDArray[np.int32]
    face: NDArray[np.int32]  # (C,) the face owning each corner
    order: NDArray[np.int32]
    start: NDArray[np.int32]
    size: NDArray[np.int32]


def _directed_edges(mesh: Mesh) -> _Edges:
    tail = mesh.face_indices
    head = tail[mesh.corner_next]
    offsets, order = mesh.edge_corners
    start, size = offsets[:-1], np.diff(offsets)
    loop = tail[order[start]] == head[order[start]]  # a repeated vertex in a face makes no edge
    return _Edges(tail, head, mesh.corner_faces, order, start[~loop].astype(INDEX_DTYPE),
                  size[~loop].astype(INDEX_DTYPE))


def _orient_patches(mesh: Mesh, edges: _Edges) -> tuple[NDArray[np.int32], NDArray[np.bool_], int]:
    """Patches over manifold edges and the flip that makes each consistent (BFS)."""
    two = edges.start[edges.size == 2]
    c1, c2 = edges.order[two], edges.order[two + 1]
    f1, f2 = mesh.corner_faces[c1], mesh.corner_faces[c2]
    same_direction = edges.tail[c1] == edges.tail[c2]  # both run a → b: one must flip
    keep = f1 != f2
    f1, f2, same_direction = f1[keep], f2[keep], same_direction[keep]
    src = np.concatenate([f1, f2])
    dst = np.concatenate([f2, f1])
    parity = np.concatenate([same_direction, same_direction]).astype(np.int8)
    offsets = np.zeros(mesh.n_faces + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=mesh.n_faces), out=offsets[1:])
    by_src = counting_sort(src.astype(INDEX_DTYPE), offsets)
    patch = np.empty(mesh.n_faces, dtype=INDEX_DTYPE)
    flip = np.empty(mesh.n_faces, dtype=np.bool_)
    non_orientable = _bfs_orient(offsets, dst[by_src].astype(INDEX_DTYPE), parity[by_src], patch, flip)
    return patch, flip, non_orientable


@kernel
def _bfs_orient(offsets: NDArray[np.int64], neighbours: NDArray[np.int32], parity: NDArray[np.int8],
                patch: NDArray[np.int32], flip: NDArray[np.bool_]) -> int:
    """Label patches and choose flips so that every manifold edge is traversed both ways.

    Returns the number of patches containing an odd cycle (non-orientable)."""
    n = len(patch)
    patch[:] = -1
    queue = np.empty(n, dtype=np.int32)
    n_patches = 0
    bad = 0
    for seed in range(n):
        if patch[seed] >= 0:
            continue
        patch[seed] = n_patches
        flip[seed] = False
        head, tail = 0, 1
        queue[0] = seed
        odd = False
        while head < tail:
            f = queue[head]
            head += 1
            for k in range(offsets[f], offsets[f + 1]):
                g = neighbours[k]
                want = flip[f] ^ (parity[k] != 0)
                if patch[g] < 0:
                    patch[g] = n_patches
                    flip[g] = want
                    queue[tail] = g
                    tail += 1
                elif flip[g] != want:
                    odd = True
        if odd:
            bad += 1
        n_patches += 1
    return bad


# ---------------------------------------------------------------------------------------- steps 4–5
def _nonmanifold_links(edges: _Edges, patch: NDArray[np.int32], flip: NDArray[np.bool_]) -> NDArray[np.float64]:
    """(k, 4) links (patch a, patch b, same_direction, weight=1) at non-manifold edges where
    exactly one face of each of two patches meets: there the two patches continue each other."""
    runs = np.flatnonzero(edges.size > 2)
    rows: list[tuple[int, int, float, float]] = []
    for r in runs[:100000]:  # bounded: a non-manifold edge is rare
        corners = edges.order[edges.start[r]: edges.start[r] + edges.size[r]]
        p = patch[edges.face[corners]]
        unique, counts = np.unique(p, return_counts=True)
        singles = unique[counts == 1]
        if len(singles) != 2:
            continue
        ca, cb = (corners[p == s][0] for s in singles)
        fa, fb = edges.face[ca], edges.face[cb]
        dir_a = (edges.tail[ca] < edges.head[ca]) ^ flip[fa]
        dir_b = (edges.tail[cb] < edges.head[cb]) ^ flip[fb]
        rows.append((singles[0], singles[1], float(dir_a == dir_b), 1.0))
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


def _seam_links(mesh: Mesh, edges: _Edges, patch: NDArray[np.int32], flip: NDArray[np.bool_],
                gap: float) -> NDArray[np.float64]:
    """(k, 4) links between boundary edges of different patches that lie on each other."""
    boundary = edges.order[edges.start[edges.size == 1]]
    if len(boundary) < 2 or gap <= 0:
        return np.zeros((0, 4))
    from scipy.spatial import cKDTree

    p = mesh.vertices
    a, b = p[edges.tail[boundary]], p[edges.head[boundary]]
    faces = mesh.corner_faces[boundary]
    direction = (b - a) * np.where(flip[faces], -1.0, 1.0)[:, None]
    length = np.linalg.norm(direction, axis=1)
    ok = length > 0
    boundary, direction, length, faces = boundary[ok], direction[ok], length[ok], faces[ok]
    midpoints = 0.5 * (a[ok] + b[ok])
    tree = cKDTree(midpoints)
    pairs = tree.query_pairs(r=gap * float(length.max()), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 4))
    i, j = pairs[:, 0], pairs[:, 1]
    near = np.linalg.norm(midpoints[i] - midpoints[j], axis=1) <= gap * np.minimum(length[i], length[j])
    cos = np.einsum("ij,ij->i", direction[i], direction[j]) / (length[i] * length[j])
    pi, pj = patch[faces[i]], patch[faces[j]]
    keep = near & (np.abs(cos) > 0.9) & (pi != pj)
    weight = np.minimum(length[i], length[j])[keep]
    return np.stack([pi[keep], pj[keep], (cos[keep] > 0).astype(float), weight], axis=1)


def _join_patches(n_patches: int, links: NDArray[np.float64]) -> tuple[NDArray[np.int32], NDArray[np.bool_], int,
                                                                        int]:
    """Union–find with parity over patches; evidence per patch pair summed, strongest first.

    Returns (group label per patch, relative flip per patch, links used, links refused)."""
    parent = np.arange(n_patches, dtype=np.int64)
    parity = np.zeros(n_patches, dtype=np.bool_)
    used = conflicts = 0
    if len(links):
        a = np.minimum(links[:, 0], links[:, 1]).astype(np.int64)
        b = np.maximum(links[:, 0], links[:, 1]).astype(np.int64)
        signed = np.where(links[:, 2] > 0, 1.0, -1.0) * links[:, 3]  # + : must flip relative to each other
        key = a * n_patches + b
        unique, inverse = np.unique(key, return_inverse=True)
        evidence = np.bincount(inverse.ravel(), weights=signed)
        order = np.argsort(-np.abs(evidence), kind="stable")
        used, conflicts = _union_with_parity(parent, parity, unique[order] // n_patches,
                                             unique[order] % n_patches, evidence[order] > 0)
    roots = np.array([_root(parent, parity, p)[0] for p in range(n_patches)], dtype=np.int64)
    relative = np.array([_root(parent, parity, p)[1] for p in range(n_patches)], dtype=np.bool_)
    _, group = np.unique(roots, return_inverse=True)
    return group.astype(INDEX_DTYPE), relative, used, conflicts


def _root(parent: NDArray[np.int64], parity: NDArray[np.bool_], p: int) -> tuple[int, bool]:
    flip = False
    while parent[p] != p:
        flip ^= parity[p]
        p = parent[p]
    return p, flip


def _union_with_parity(parent: NDArray[np.int64], parity: NDArray[np.bool_], a: NDArray[np.int64],
                       b: NDArray[np.int64], must_flip: NDArray[np.bool_]) -> tuple[int, int]:
    used = conflicts = 0
    for x, y, f in zip(a.tolist(), b.tolist(), must_flip.tolist()):
        rx, px = _root(parent, parity, x)
        ry, py = _root(parent, parity, y)
        if rx == ry:
            conflicts += (px ^ py) != f
            continue
        parent[ry] = rx
        parity[ry] = px ^ py ^ f
        used += 1
    return used, conflicts


def _closed_groups(edges: _Edges, face_group: NDArray[np.int32], n_groups: int) -> NDArray[np.bool_]:
    """A group is closed when none of its faces has a boundary or non-manifold edge."""
    is_open = np.zeros(n_groups, dtype=np.bool_)
    is_open[face_group[edges.face[_run_corners(edges, np.flatnonzero(edges.size != 2))]]] = True
    return ~is_open


def _run_corners(edges: _Edges, runs: NDArray[np.intp]) -> NDArray[np.int32]:
    sizes = edges.size[runs]
    starts = np.repeat(edges.start[runs], sizes) + (np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes))
    return cast("NDArray[np.int32]", edges.order[starts])  # fancy indexing is typed as returning Any


# ---------------------------------------------------------------------------------------- outward
def _face_outward(mesh: Mesh, flip: NDArray[np.bool_], face_group: NDArray[np.int32], closed: NDArray[np.bool_],
                  samples_per_group: int, seed: int) -> tuple[NDArray[np.bool_], int]:
    """Flip whole groups so that they face outward; returns (flip, number of undecided groups)."""
    n_groups = len(closed)
    vector_areas = mesh.face_vector_areas * np.where(flip, -1.0, 1.0)[:, None]
    first = mesh.vertices[mesh.face_indices[mesh.face_offsets[:-1]]] - mesh.vertices.mean(axis=0)
    volume = np.bincount(face_group, weights=np.einsum("ij,ij->i", first, vector_areas), minlength=n_groups)
    group_flip = closed & (volume < 0)
    # Open groups vote for their side, closed ones for nesting (a cavity wall flips) — nesting
    # needs another group around.  A second round lets each group see the others as the first
    # round left them.
    voters = ~closed if n_groups == 1 else np.ones(n_groups, dtype=bool)
    if not voters.any():
        return flip ^ group_flip[face_group], 0
    for _ in range(2 if voters.sum() > 1 else 1):
        votes, decided = _winding_votes(mesh, flip ^ group_flip[face_group], face_group, closed,
                                        samples_per_group, seed)
        group_flip ^= voters & decided & (votes < 0)
    return flip ^ group_flip[face_group], int((voters & ~decided & ~closed).sum())


def _winding_votes(mesh: Mesh, flip: NDArray[np.bool_], face_group: NDArray[np.int32], closed: NDArray[np.bool_],
                   samples_per_group: int, seed: int) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Area-weighted vote per group: + when its faces' front side has the lower winding number.

    Sample points on each group's faces are pushed a small step (1e-3 of the local size) along
    ± the face normal; outside is where the generalized winding number of the whole mesh is
    smaller.  For a closed group this decides nesting (a cavity wall flips), for an open group
    its side."""
    from .geometry.spatial import BVH

    tri = mesh.triangulate() if not mesh.is_triangle_mesh else mesh
    source = tri.face_attributes["source_face"] if "source_face" in tri.face_attributes else np.arange(tri.n_faces)
    tri_flip = flip[source]
    oriented = flip_faces(tri, tri_flip)
    rng = np.random.default_rng(seed)
    n_groups = len(closed)
    tri_group = face_group[source]
    area = oriented.face_areas
    picks: list[NDArray[np.int64]] = []
    for g in range(n_groups):
        members = np.flatnonzero(tri_group == g)
        weights = area[members]
        if len(members) == 0 or weights.sum() <= 0:
            picks.append(np.zeros(0, np.int64))
            continue
        k = min(samples_per_group, len(members))
        picks.append(rng.choice(members, size=k, replace=len(members) < k, p=weights / weights.sum()))
    chosen = np.concatenate(picks).astype(np.int64)
    if len(chosen) == 0:
        return np.zeros(n_groups), np.zeros(n_groups, dtype=bool)
    corners = oriented.vertices[oriented.triangles[chosen]]
    bary = rng.dirichlet(np.ones(3), size=len(chosen))
    points = np.einsum("ij,ijk->ik", bary, corners)
    normals = oriented.face_normals[chosen]
    step = 1e-3 * np.sqrt(np.maximum(area[chosen], 1e-300)) + 1e-9 * mesh.bbox_diagonal
    bvh = BVH.of(oriented)
    w_front = bvh.winding_number(points + step[:, None] * normals)
    w_back = bvh.winding_number(points - step[:, None] * normals)
    groups = tri_group[chosen]
    # outside is the side whose winding number is nearer 0 (for either current orientation)
    vote_open = np.sign(np.abs(w_back) - np.abs(w_front)) * area[chosen]
    # a closed group faces out when the front side has the even winding number (0, 2, …)
    inside_count = np.rint(w_front)
    vote_closed = np.where(inside_count % 2 == 0, 1.0, -1.0) * area[chosen]
    vote = np.where(closed[groups], vote_closed, vote_open)
    votes = cast("NDArray[np.float64]",  # numpy types bincount as integer even with float weights
                 np.bincount(groups, weights=vote, minlength=n_groups))
    total = np.bincount(groups, weights=area[chosen], minlength=n_groups)
    decided = np.abs(votes) > 0.1 * total
    return votes, decided
