"""BVH build and queries: meshforge vs trimesh (rtree), libigl (AABB) and Open3D (Embree).

Input: ``../shared/meshes/skull.obj`` (49,999 V / 100,002 F, closed), or a 327,680-face icosphere
when the shared folder is absent.  Query points are uniform in the bounding box enlarged by 5% on
each side; rays start there with random directions.

- closest point, 1M points (agreement: max |d − d_brute| on 1000 points against a numpy brute
  force over all triangles; peers: max |d − d_meshforge|);
- trimesh's ``proximity.closest_point`` needs ~1.5 ms per point here, so it runs on 10k points in
  a table of its own (meshforge on the same 10k points); its rtree ray test (no Embree installed)
  collects all candidate boxes at once (100k rays ran out of 23 GB), so its rays and ``contains``
  run on 500;
- build, first ray hit (100k rays), inside/outside (100k points), self-intersections;
- before the timings, exactness: first hits and hit counts against an all-pairs numpy ray test
  on 300 rays, and ``contains`` against the exact winding number on the first 1000 points;
- last, meshforge against Open3D alone in interleaved rounds (the two alternate, so a load burst
  hits both) on skull.obj, igea.ply and bunny.obj: build, first hits (100k rays; threads and one),
  ``contains`` (100k points) and closest points (100k points).

    python benchmarks/bench_spatial.py
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Interleaved, Table, have, shared_mesh  # noqa: E402

import meshforge  # noqa: E402
from meshforge import Mesh, shapes  # noqa: E402
from meshforge.geometry.spatial import BVH  # noqa: E402

QUICK = os.environ.get("MESHFORGE_BENCH_QUICK") == "1"  # run_all.py --quick: a fifth of the closest points
N_POINTS = 200_000 if QUICK else 1_000_000
N_TRIMESH = 10_000
N_TRIMESH_RAYS = 500  # trimesh's rtree ray test gathers every candidate box at once: 1000 rays peaked at 5.4 GB
N_RAYS = 100_000
N_INSIDE = 100_000
N_CHECK = 1000


def load_input():
    path = shared_mesh("skull.obj")
    if path is not None:
        return "skull.obj", meshforge.load(path)
    return "icosphere(7)", shapes.icosphere(7)


def brute_force_distances(points: np.ndarray, mesh) -> np.ndarray:
    """Distance to every triangle (plane where the foot falls inside, else the nearest edge), chunked."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    unit = n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    out = np.empty(len(points))
    for i, p in enumerate(points):
        rel = p - a
        height = np.einsum("tk,tk->t", rel, unit)
        foot = p - height[:, None] * unit
        inside = np.ones(len(a), bool)
        for u, v in ((a, b), (b, c), (c, a)):
            inside &= np.einsum("tk,tk->t", np.cross(v - u, foot - u), n) >= 0
        best = np.abs(height[inside]).min(initial=np.inf)
        for u, v in ((a, b), (b, c), (c, a)):
            e = v - u
            t = np.clip(np.einsum("tk,tk->t", p - u, e) / np.maximum(np.einsum("tk,tk->t", e, e), 1e-300), 0, 1)
            best = min(best, np.linalg.norm(p - (u + t[:, None] * e), axis=1).min())
        out[i] = best
    return out


def brute_force_rays(origins, directions, mesh):
    """(R, F) ray parameters of every ray–triangle hit by Cramer's rule (inf for a miss), per ray."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    out = np.full((len(origins), len(a)), np.inf)
    for i, (o, d) in enumerate(zip(origins, directions)):
        p = np.cross(d, e2)
        det = np.einsum("tk,tk->t", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = o - a
            u = np.einsum("tk,tk->t", s, p) / det
            q = np.cross(s, e1)
            v = (q @ d) / det
            t = np.einsum("tk,tk->t", e2, q) / det
        hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (np.abs(det) > 1e-300)
        out[i, hit] = t[hit]
    return out


def main() -> None:
    name, mesh = load_input()
    v, f = mesh.vertices, mesh.triangles
    f64 = f.astype(np.int64)
    print(f"input: {name}, {mesh.n_vertices:,} vertices, {mesh.n_faces:,} triangles")
    low, high = mesh.bounds
    pad = 0.05 * (high - low)
    rng = np.random.default_rng(0)
    points = rng.uniform(low - pad, high + pad, (N_POINTS, 3))
    directions = rng.normal(size=(N_RAYS, 3))
    bvh = BVH(mesh)
    bvh.closest_point(points[:10])  # compile (or load the cached kernels) outside the timings
    bvh.ray_first_hit(points[:10], directions[:10])
    bvh.ray_hit_count(points[:10], directions[:10])
    bvh.winding_number(points[:10])
    bvh.contains(points[:10])  # also finds, once per BVH, whether the mesh is closed (it is)

    reference = bvh.closest_point(points)[0]
    check = brute_force_distances(points[:N_CHECK], mesh)
    print(f"closest point vs brute force on {N_CHECK} points: max |d - d_brute| = "
          f"{np.abs(reference[:N_CHECK] - check).max():.3g}")

    def agreement(d):
        return {"max |d - d_meshforge|": float(np.abs(np.asarray(d)[:N_CHECK] - reference[:N_CHECK]).max())}

    tri_mesh = _trimesh(v, f) if have("trimesh") else None
    scene = _open3d_scene(v, f) if have("open3d") else None
    tree = _igl_tree(v, f64) if have("igl") else None

    Table(f"BVH build, {name}", repeat=5).add(
        "meshforge BVH (binned SAH)", lambda: BVH(mesh),
    ).add(
        "trimesh triangles_tree (rtree)", lambda: _trimesh(v, f).triangles_tree, requires=("trimesh", "rtree"),
    ).add(
        "igl AABB.init", lambda: _igl_tree(v, f64), requires="igl",
    ).add(
        "open3d RaycastingScene (Embree) + 1 query", lambda: _open3d_scene(v, f).compute_distance(
            _o3d_points(points[:1])), requires="open3d",
    ).print()

    Table(f"closest point, {N_POINTS:,} points, {name}", warmup=0, repeat=1).add(
        "meshforge closest_point (auto: threads above 200k)", lambda: bvh.closest_point(points)[0],
        quality=agreement,
    ).add(
        "meshforge closest_point, workers=1", lambda: bvh.closest_point(points, workers=1)[0], quality=agreement,
    ).add(
        "igl AABB.squared_distance (prebuilt)", lambda: np.sqrt(tree.squared_distance(v, f64, points)[0]),
        quality=agreement, requires="igl",
    ).add(
        "igl point_mesh_squared_distance (build + query)",
        lambda: np.sqrt(__import__("igl").point_mesh_squared_distance(points, v, f64)[0]),
        quality=agreement, requires="igl",
    ).add(
        "open3d compute_closest_points (prebuilt)", lambda: _o3d_distance(scene, points),
        quality=agreement, requires="open3d",
    ).print()

    few = points[:N_TRIMESH]
    Table(f"closest point, {N_TRIMESH:,} points, {name}", warmup=0, repeat=1).add(
        "meshforge closest_point", lambda: bvh.closest_point(few)[0], quality=agreement,
    ).add(
        "trimesh proximity.closest_point (rtree)",
        lambda: __import__("trimesh").proximity.closest_point(tri_mesh, few)[1],
        quality=agreement, requires=("trimesh", "rtree"),
    ).print()

    origins = points[:N_RAYS]
    hits = bvh.ray_first_hit(origins, directions)
    brute_t = brute_force_rays(origins[:300], directions[:300], mesh)
    print(f"first hits vs brute force on 300 rays: max |t - t_brute| = "
          f"{np.abs(np.where(np.isfinite(hits[0][:300]), hits[0][:300], 0) - np.where(np.isfinite(brute_t.min(axis=1)), brute_t.min(axis=1), 0)).max():.3g}, "
          f"same hit/miss: {np.mean(np.isfinite(hits[0][:300]) == np.isfinite(brute_t.min(axis=1))):.4f}, "
          f"same hit counts: {np.mean(bvh.ray_hit_count(origins[:300], directions[:300]) == np.isfinite(brute_t).sum(axis=1)):.4f}")

    def ray_agreement(face):
        face = np.asarray(face)
        return {"same first face": float(np.mean(face == hits[1]))}

    Table(f"first ray hit, {N_RAYS:,} rays, {name}", warmup=1, repeat=5).add(
        "meshforge ray_first_hit (watertight, 2 threads)", lambda: bvh.ray_first_hit(origins, directions)[1],
        quality=ray_agreement,
    ).add(
        "meshforge ray_first_hit, workers=1", lambda: bvh.ray_first_hit(origins, directions, workers=1)[1],
        quality=ray_agreement,
    ).add(
        "igl AABB.intersect_ray_first (prebuilt)",
        lambda: tree.intersect_ray_first(v, f64, origins, directions)[0], quality=ray_agreement, requires="igl",
    ).add(
        "open3d cast_rays (prebuilt)", lambda: _o3d_first_hits(scene, origins, directions),
        quality=ray_agreement, requires="open3d",
    ).print()

    inside_points = points[:N_INSIDE]
    # reference: the exact winding number (O(F) per point) on the first N_CHECK points
    inside = bvh.winding_number(inside_points[:N_CHECK], exact=True) > 0.5

    def inside_agreement(answer):
        answer = np.asarray(answer)[:N_CHECK]
        return {"same inside/outside": float(np.mean(answer == inside[: len(answer)]))}

    Table(f"inside/outside, {N_INSIDE:,} points, {name}", warmup=1, repeat=5).add(
        "meshforge contains (exact signed crossings, closed mesh)", lambda: bvh.contains(inside_points),
        quality=inside_agreement,
    ).add(
        "meshforge contains, workers=1", lambda: bvh.contains(inside_points, workers=1), quality=inside_agreement,
    ).add(
        "meshforge winding_number > 0.5 (fast, beta 2)", lambda: bvh.winding_number(inside_points) > 0.5,
        quality=inside_agreement,
    ).add(
        "meshforge ray_hit_count parity (1 ray)",
        lambda: bvh.ray_hit_count(inside_points, directions[:N_INSIDE]) % 2 == 1, quality=inside_agreement,
    ).add(
        "igl fast_winding_number > 0.5",
        lambda: __import__("igl").fast_winding_number(v, f64, inside_points) > 0.5,
        quality=inside_agreement, requires="igl",
    ).add(
        "open3d compute_occupancy (prebuilt)", lambda: _o3d_occupancy(scene, inside_points),
        quality=inside_agreement, requires="open3d",
    ).print()

    k = N_TRIMESH_RAYS
    Table(f"first ray hit, {k:,} rays (for trimesh), {name}", warmup=0, repeat=1).add(
        "meshforge ray_first_hit", lambda: bvh.ray_first_hit(origins[:k], directions[:k])[1],
        quality=lambda face: {"same first face": float(np.mean(face == hits[1][:k]))},
    ).add(
        "trimesh ray.intersects_first (rtree, no embree)",
        lambda: tri_mesh.ray.intersects_first(origins[:k], directions[:k]),
        quality=lambda face: {"same first face": float(np.mean(face == hits[1][:k]))}, requires="trimesh",
    ).print()

    Table(f"inside/outside, {k:,} points (for trimesh), {name}", warmup=0, repeat=1).add(
        "meshforge contains", lambda: bvh.contains(inside_points[:k]), quality=inside_agreement,
    ).add(
        "meshforge contains(exact=True)", lambda: bvh.contains(inside_points[:k], exact=True),
        quality=inside_agreement,
    ).add(
        "trimesh contains (ray parity)", lambda: tri_mesh.contains(inside_points[:k]),
        quality=inside_agreement, requires="trimesh",
    ).print()

    shift = 0.02 * mesh.bbox_diagonal
    doubled = Mesh(np.concatenate([v, v + shift]), np.concatenate([f, f + len(v)]))
    for label, target in ((name, mesh), (f"{name} + a copy shifted by 2% of the diagonal", doubled)):
        target_bvh = BVH(target)
        Table(f"self-intersecting triangle pairs, {label}", warmup=1, repeat=3).add(
            "meshforge overlapping_pairs (BVH prebuilt)", lambda: target_bvh.overlapping_pairs(),
            quality=lambda p: {"pairs": len(p), "faces": len(np.unique(p))},
        ).add(
            "pymeshlab compute_selection_by_self_intersections_per_face",
            lambda: _pymeshlab_self_intersections(target.vertices, target.triangles),
            quality=lambda n: {"faces": n}, requires="pymeshlab",
        ).print()


def open3d_rounds(rounds: int = 5) -> None:
    """meshforge and Open3D's RaycastingScene alternating round by round on each shared mesh."""
    if not have("open3d"):
        print("open3d not installed: no interleaved comparison")
        return
    for name in ("skull.obj", "igea.ply", "bunny.obj"):
        path = shared_mesh(name)
        if path is None:
            continue
        mesh = meshforge.load(path)
        v, f = mesh.vertices, mesh.triangles
        low, high = mesh.bounds
        pad = 0.05 * (high - low)
        rng = np.random.default_rng(1)
        points = rng.uniform(low - pad, high + pad, (N_RAYS, 3))
        directions = rng.normal(size=(N_RAYS, 3))
        bvh = BVH(mesh)
        bvh.ray_first_hit(points[:10], directions[:10])
        bvh.contains(points[:10])
        bvh.closest_point(points[:10])
        scene = _open3d_scene(v, f)
        label = f"{name} ({mesh.n_faces:,} F)"
        Interleaved(f"BVH build vs Open3D, {label}", rounds=rounds).add(
            "meshforge BVH + 1 closest point", lambda _: BVH(mesh).closest_point(points[:1]),
        ).add(
            "open3d RaycastingScene + 1 query", lambda _: _open3d_scene(v, f).compute_distance(_o3d_points(points[:1])),
        ).add(  # the 4-wide ray layout is made on the first ray query
            "meshforge BVH + 1 ray (4-wide layout made)", lambda _: BVH(mesh).ray_first_hit(points[:1], directions[:1]),
        ).print()
        hits = bvh.ray_first_hit(points, directions)[1]
        same = lambda face: {"same first face": float(np.mean(np.asarray(face) == hits))}  # noqa: E731
        Interleaved(f"first ray hit vs Open3D, {N_RAYS:,} rays, {label}", rounds=rounds).add(
            "meshforge ray_first_hit (auto threads)", lambda _: bvh.ray_first_hit(points, directions)[1], quality=same,
        ).add(
            "meshforge ray_first_hit, workers=1", lambda _: bvh.ray_first_hit(points, directions, workers=1)[1],
            quality=same,
        ).add(
            "open3d cast_rays", lambda _: _o3d_first_hits(scene, points, directions), quality=same,
        ).print()
        inside = bvh.contains(points)
        agree = lambda answer: {"same inside/outside": float(np.mean(np.asarray(answer) == inside))}  # noqa: E731
        Interleaved(f"inside/outside vs Open3D, {N_INSIDE:,} points, {label}", rounds=rounds).add(
            "meshforge contains (auto threads)", lambda _: bvh.contains(points), quality=agree,
        ).add(
            "open3d compute_occupancy", lambda _: _o3d_occupancy(scene, points), quality=agree,
        ).add(
            "meshforge contains, workers=1", lambda _: bvh.contains(points, workers=1), quality=agree,
        ).add(  # a fresh BVH (built untimed): the first call makes the contains layout and the occupancy grid
            "meshforge contains, first call (grid made)", lambda fresh: fresh.contains(points), prepare=lambda: BVH(mesh),
            quality=agree,
        ).print()
        near = points[:100_000]
        distance = bvh.closest_point(near)[0]
        close = lambda d: {"max |d - d_meshforge|": float(np.abs(np.asarray(d) - distance).max())}  # noqa: E731
        Interleaved(f"closest point vs Open3D, {len(near):,} points, {label}", rounds=rounds).add(
            "meshforge closest_point", lambda _: bvh.closest_point(near)[0], quality=close,
        ).add(
            "open3d compute_closest_points", lambda _: _o3d_distance(scene, near), quality=close,
        ).print()


def _trimesh(v, f):
    import trimesh

    return trimesh.Trimesh(v, f, process=False)


def _igl_tree(v, f64):
    import igl

    tree = igl.AABB()
    tree.init(v, f64)
    return tree


def _open3d_scene(v, f):
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
    return scene


def _o3d_points(points):
    import open3d as o3d

    return o3d.core.Tensor(points.astype(np.float32))


def _o3d_distance(scene, points):
    closest = scene.compute_closest_points(_o3d_points(points))["points"].numpy()
    return np.linalg.norm(closest - points, axis=1)


def _o3d_first_hits(scene, origins, directions):
    import open3d as o3d

    rays = o3d.core.Tensor(np.hstack([origins, directions]).astype(np.float32))
    ids = scene.cast_rays(rays)["primitive_ids"].numpy().astype(np.int64)
    ids[ids == scene.INVALID_ID] = -1
    return ids


def _o3d_occupancy(scene, points):
    return scene.compute_occupancy(_o3d_points(points)).numpy() > 0.5


def _pymeshlab_self_intersections(v, f):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(v, f))
    ms.compute_selection_by_self_intersections_per_face()
    return int(ms.current_mesh().selected_face_number())


if __name__ == "__main__":
    main()
    open3d_rounds()
