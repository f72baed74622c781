"""Editing core throughput: collapse, split and flip passes inside numba, ops per second.

Times are the fastest of three runs on fresh copies.  Inputs are generated: a 1M-triangle
grid, collapsed to 10 % of its faces with edges tried in random order (memory-bound: the worst
case; the same on a 100k grid that fits in cache), and an
82k-triangle icosphere (every edge split once, then a valence-improving flip pass).  Each pass
is one numba kernel calling the kernel-level operators of ``meshforge.editing`` the way
decimation and remeshing call them, so the figures are the per-operation cost with no Python
in the loop.  No peer library exposes such operators to compiled user code; for the split pass
the comparison rows produce the same mesh by 1-to-4 midpoint subdivision (numpy + a fresh
half-edge build, and Open3D's ``subdivide_midpoint``).

    python benchmarks/bench_editing.py [--quick]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import have  # noqa: E402

from meshforge import Mesh, shapes  # noqa: E402
from meshforge._numba import kernel  # noqa: E402
from meshforge.editing import (  # noqa: E402
    EDGE_SLOTS,
    LIVE_FACES,
    EditableMesh,
    collapse,
    flip,
    is_boundary_vertex,
    is_collapse_ok,
    is_flip_ok,
    split_edge,
    valence,
)
from meshforge.shapes import _split_1_to_4  # noqa: E402


@kernel
def random_collapses(state, order, target_faces):
    """Try the half-edges of ``order`` (repeating it) until ``target_faces`` remain; midpoint placement.

    Returns (attempts, collapses).
    """
    attempts = 0
    done = 0
    p = np.empty(3)
    stalled = 0
    i = 0
    n = order.shape[0]
    while state.counts[LIVE_FACES] > target_faces and stalled < n:
        h = order[i]
        i += 1
        if i == n:
            i = 0
        if state.edge_deleted[h >> 1]:
            stalled += 1
            continue
        attempts += 1
        if not is_collapse_ok(state, h):
            stalled += 1
            continue
        a = state.he_to[h ^ 1]
        b = state.he_to[h]
        for k in range(3):
            p[k] = 0.5 * (state.points[a, k] + state.points[b, k])
        v = collapse(state, h)
        state.points[v, 0] = p[0]
        state.points[v, 1] = p[1]
        state.points[v, 2] = p[2]
        done += 1
        stalled = 0
    return attempts, done


@kernel
def split_all_edges(state, n_edges):
    """Split edges 0 .. n_edges - 1 at their midpoints; returns the number of splits."""
    p = np.empty(3)
    done = 0
    for e in range(n_edges):
        a = state.he_to[2 * e + 1]
        b = state.he_to[2 * e]
        for k in range(3):
            p[k] = 0.5 * (state.points[a, k] + state.points[b, k])
        if split_edge(state, e, p) >= 0:
            done += 1
    return done


@kernel
def valence_flips(state):
    """One pass of PMP's remeshing flip rule: flip when it lowers the valence deviation from 6 (4 on the boundary).

    Returns (attempts, flips).
    """
    attempts = 0
    done = 0
    for e in range(state.counts[EDGE_SLOTS]):
        if state.edge_deleted[e]:
            continue
        attempts += 1
        if not is_flip_ok(state, e):
            continue
        a0 = 2 * e
        b0 = a0 + 1
        v0 = state.he_to[a0]
        v1 = state.he_to[b0]
        v2 = state.he_to[state.he_next[a0]]
        v3 = state.he_to[state.he_next[b0]]
        deviation_before = 0
        deviation_after = 0
        for v, change in ((v0, -1), (v1, -1), (v2, 1), (v3, 1)):
            target = 4 if is_boundary_vertex(state, v) else 6
            val = valence(state, v)
            deviation_before += (val - target) ** 2
            deviation_after += (val + change - target) ** 2
        if deviation_after < deviation_before:
            flip(state, e)
            done += 1
    return attempts, done


def grid_mesh(n_faces: int) -> Mesh:
    side = int(np.sqrt(n_faces / 2))
    return shapes.grid(side, side)


def numpy_split_baseline(mesh: Mesh) -> Mesh:
    vertices, faces = _split_1_to_4(mesh.vertices, mesh.faces.astype(np.int64))
    result = Mesh(vertices, faces)
    result.halfedges  # noqa: B018  (the rebuild is part of the cost)
    return result


def timed(function, *args):
    start = time.perf_counter()
    result = function(*args)
    return result, time.perf_counter() - start


def best_of(repeat, prepare, run):
    """(result, fastest time) of ``run(prepare())`` over ``repeat`` fresh inputs: the machines are shared."""
    best = None
    for _ in range(repeat):
        subject = prepare()
        result, seconds = timed(run, subject)
        if best is None or seconds < best[1]:
            best = (result, seconds, subject)
    return best


def main(quick: bool = False) -> None:
    collapse_faces = 100_000 if quick else 1_000_000
    split_faces = 20_000 if quick else 100_000
    repeat = 1 if quick else 3
    rows = []

    grid = grid_mesh(collapse_faces)
    _, t_halfedges = timed(lambda: grid.halfedges)
    em, t_build, _ = best_of(repeat, lambda: grid, EditableMesh.from_mesh)
    rng = np.random.default_rng(1)
    order = rng.permutation(2 * em.edge_slots).astype(np.int64)
    warm = EditableMesh.from_mesh(shapes.grid(20, 20))
    random_collapses(warm.state, order[order < 2 * warm.edge_slots], 100)
    (attempts, collapses), t, em = best_of(repeat, lambda: EditableMesh.from_mesh(grid),
                                           lambda m: random_collapses(m.state, order, grid.n_faces // 10))
    em.check_invariants()
    rows.append((f"collapses, random order {grid.n_faces:,} → {em.n_faces:,} faces", attempts, collapses, t))
    small = grid_mesh(collapse_faces // 10)
    small_order = rng.permutation(2 * EditableMesh.from_mesh(small).edge_slots).astype(np.int64)
    (attempts, collapses), t, em_small = best_of(
        repeat, lambda: EditableMesh.from_mesh(small),
        lambda m: random_collapses(m.state, small_order, small.n_faces // 10))
    em_small.check_invariants()
    rows.append((f"collapses, random order {small.n_faces:,} → {em_small.n_faces:,} faces (cache-resident)",
                 attempts, collapses, t))
    (mesh, _, _), t_compact, _ = best_of(repeat, lambda: em, lambda m: m.compact())
    rows.append((f"compact() → Mesh ({mesh.n_faces:,} faces)", 1, 1, t_compact))
    rows.append((f"EditableMesh.from_mesh ({grid.n_faces:,} faces; + {t_halfedges * 1e3:.0f} ms for mesh.halfedges)",
                 1, 1, t_build))

    sphere = shapes.icosphere(round(np.log(split_faces / 20) / np.log(4)))
    n_edges = sphere.halfedges.n_edges
    split_all_edges(EditableMesh.from_mesh(shapes.icosahedron(), extra_vertices=30, extra_faces=60).state, 30)
    splits, t, em = best_of(repeat, lambda: EditableMesh.from_mesh(sphere, extra_vertices=n_edges,
                                                                   extra_faces=2 * n_edges),
                            lambda m: split_all_edges(m.state, n_edges))
    em.check_invariants()
    rows.append((f"split every edge once ({sphere.n_faces:,} → {em.n_faces:,} faces)", n_edges, splits, t))
    baseline, t_numpy, _ = best_of(repeat, lambda: sphere, numpy_split_baseline)
    rows.append((f"  numpy baseline: 1-to-4 midpoint subdivision + half-edge rebuild ({baseline.n_faces:,} faces)",
                 n_edges, n_edges, t_numpy))
    if have("open3d"):
        import open3d as o3d

        legacy = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(sphere.vertices.copy()),
                                           o3d.utility.Vector3iVector(sphere.faces.copy()))
        result, t_o3d, _ = best_of(repeat, lambda: legacy, lambda m: m.subdivide_midpoint(1))
        rows.append((f"  Open3D subdivide_midpoint ({len(result.triangles):,} faces)", n_edges, n_edges, t_o3d))
    valence_flips(EditableMesh.from_mesh(shapes.icosahedron()).state)
    split_mesh = em.compact()[0]
    (attempts, flips), t, em = best_of(repeat, lambda: EditableMesh.from_mesh(split_mesh),
                                       lambda m: valence_flips(m.state))
    em.check_invariants()
    rows.append((f"valence flip pass ({em.n_faces:,} faces)", attempts, flips, t))

    print("| operation | attempts | done | time | attempts/s | done/s |")
    print("|---|---|---|---|---|---|")
    for name, tried, done, seconds in rows:
        print(f"| {name} | {tried:,} | {done:,} | {seconds * 1e3:.1f} ms | {tried / seconds:,.0f} | "
              f"{done / seconds:,.0f} |")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
