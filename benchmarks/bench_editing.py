"""Editing core throughput: collapse, split and flip passes inside numba, ops per second.

Inputs are generated: a 1M-triangle grid (collapsed in random order to 10 % of its faces) and a
100k-triangle icosphere-like closed mesh (every edge split once, then a valence-improving
flip pass).  Each pass is one numba kernel calling the kernel-level operators of
``meshforge.editing`` (the way decimation and remeshing call them), so the figures are the
per-operation cost with no Python in the loop.  No peer library exposes these operators to
compiled user code; the comparison row rebuilds the same result with numpy (1-to-4 midpoint
subdivision + a fresh half-edge build for the split pass).

    python benchmarks/bench_editing.py [--quick]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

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


def main(quick: bool = False) -> None:
    collapse_faces = 100_000 if quick else 1_000_000
    split_faces = 20_000 if quick else 100_000
    rows = []

    grid = grid_mesh(collapse_faces)
    em, t_build = timed(EditableMesh.from_mesh, grid)
    rng = np.random.default_rng(1)
    order = rng.permutation(2 * em.edge_slots).astype(np.int64)
    warm = EditableMesh.from_mesh(shapes.grid(20, 20))
    random_collapses(warm.state, order[order < 2 * warm.edge_slots], 100)
    (attempts, collapses), t = timed(random_collapses, em.state, order, grid.n_faces // 10)
    em.check_invariants()
    rows.append((f"random collapses {grid.n_faces:,} → {em.n_faces:,} faces", attempts, collapses, t))
    (mesh, _, _), t_compact = timed(em.compact)
    rows.append((f"compact() → Mesh ({mesh.n_faces:,} faces)", 1, 1, t_compact))
    rows.append((f"EditableMesh.from_mesh ({grid.n_faces:,} faces)", 1, 1, t_build))

    sphere = shapes.icosphere(int(round(np.log(split_faces / 20) / np.log(4))))
    em = EditableMesh.from_mesh(sphere, extra_vertices=sphere.halfedges.n_edges,
                                extra_faces=2 * sphere.halfedges.n_edges)
    split_all_edges(EditableMesh.from_mesh(shapes.icosahedron(), extra_vertices=30, extra_faces=60).state, 30)
    n_edges = em.edge_slots
    splits, t = timed(split_all_edges, em.state, n_edges)
    em.check_invariants()
    rows.append((f"split every edge once ({sphere.n_faces:,} → {em.n_faces:,} faces)", n_edges, splits, t))
    baseline, t_numpy = timed(numpy_split_baseline, sphere)
    rows.append((f"  numpy baseline: 1-to-4 midpoint subdivision + half-edge rebuild ({baseline.n_faces:,} faces)",
                 n_edges, n_edges, t_numpy))
    valence_flips(EditableMesh.from_mesh(shapes.icosahedron()).state)
    (attempts, flips), t = timed(valence_flips, em.state)
    em.check_invariants()
    rows.append((f"valence flip pass ({em.n_faces:,} faces)", attempts, flips, t))

    print("| operation | attempts | done | time | attempts/s | done/s |")
    print("|---|---|---|---|---|---|")
    for name, tried, done, seconds in rows:
        print(f"| {name} | {tried:,} | {done:,} | {seconds * 1e3:.1f} ms | {tried / seconds:,.0f} | "
              f"{done / seconds:,.0f} |")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
