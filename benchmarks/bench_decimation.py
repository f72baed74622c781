"""Decimation: meshforge (QEM) vs fast-simplification, pyfqmr, Open3D, PyMeshLab and meshoptimizer.

Inputs: igea.ply (268,686 F) and skull.obj (100,002 F) from ../shared/meshes, decimated to 10 %
and 1 % of their faces.  Quality: Metro-style symmetric Hausdorff and RMS distance between the
input and the result (``meshforge.geometry.distance.surface_distance``, 10 samples per face of
each mesh plus its vertices), relative to the input's bounding-box diagonal; faces left;
manifoldness of the output (``meshforge.analyze``).  Times include each library's own
conversions from numpy arrays (meshforge: half-edge build, decimation and compaction).
"meshforge qem, passes" is ``engine="passes"`` (endpoint-disjoint collapses in passes, one
piece).  Every table is a ``harness.Table``, so ``run_all.py --only bench_decimation`` renders
one row per mesh and ratio into RESULTS.md; its quick mode (MESHFORGE_BENCH_QUICK=1) runs igea
and the 1M-face igea without Open3D and the messy meshes.

    python benchmarks/bench_decimation.py [--quick]
"""

from __future__ import annotations

import os
import sys

import numpy as np
from harness import Table, shared_mesh, shared_triangles

import meshforge as mf
from meshforge.decimation import PARTS_MIN_FACES, decimate
from meshforge.geometry.distance import surface_distance


def quality_of(reference: mf.Mesh, samples: int | None = None):
    def quality(result):
        vertices, faces = result
        faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        out = mf.Mesh(np.asarray(vertices, dtype=np.float64), faces, allow_degenerate_faces=True)
        d = surface_distance(reference, out, samples=samples).symmetric
        report = mf.analyze(out)
        return {"faces": int(out.n_faces), "Hausdorff": d.hausdorff_relative, "RMS": d.rms_relative,
                "manifold": "yes" if report.manifold else "**no**"}

    return quality


def add_cases(table: Table, mesh: mf.Mesh, target: int, *, samples: int | None = None, slow_peers: bool = True) -> None:
    v = np.array(mesh.vertices, dtype=np.float64)
    f = np.array(mesh.faces, dtype=np.int32)
    quality = quality_of(mesh, samples)

    def meshforge_qem(**options):
        def run():
            out, _ = decimate(mf.Mesh(v, f), target_faces=target, **options)
            return out.vertices, out.faces

        return run

    table.add("meshforge qem", meshforge_qem(), quality=quality)
    if len(f) >= PARTS_MIN_FACES:  # the default above decimates in parts: compare one piece and one thread
        table.add("meshforge qem, parts, 1 thread", meshforge_qem(threads=1), quality=quality)
        table.add("meshforge qem, one piece", meshforge_qem(parts=1), quality=quality)
    table.add("meshforge qem, passes", meshforge_qem(engine="passes"), quality=quality)
    table.add("meshforge qem (area-weighted)", meshforge_qem(area_weighted=True), quality=quality)

    def fast_simplification_run():
        import fast_simplification

        return fast_simplification.simplify(v, f, 1.0 - target / len(f))

    table.add("fast-simplification", fast_simplification_run, quality=quality, requires="fast_simplification")

    def pyfqmr_run():
        import pyfqmr

        s = pyfqmr.Simplify()
        s.setMesh(v, f)
        s.simplify_mesh(target_count=target, aggressiveness=7, preserve_border=False, verbose=False)
        vertices, faces, _ = s.getMesh()
        return vertices, faces

    table.add("pyfqmr", pyfqmr_run, quality=quality, requires="pyfqmr")

    def open3d_run():
        import open3d as o3d

        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(f))
        out = m.simplify_quadric_decimation(target_number_of_triangles=target)
        return np.asarray(out.vertices), np.asarray(out.triangles)

    if slow_peers:
        table.add("open3d simplify_quadric_decimation", open3d_run, quality=quality, requires="open3d")

    def pymeshlab_run():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=target)
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()

    table.add("pymeshlab quadric_edge_collapse", pymeshlab_run, quality=quality, requires="pymeshlab")

    def meshoptimizer_run():
        import meshoptimizer

        indices = f.astype(np.uint32).reshape(-1)
        destination = np.zeros_like(indices)
        count = meshoptimizer.simplify(destination, indices, v.astype(np.float32), target_index_count=3 * target,
                                       target_error=1.0)
        return v, destination[:count].reshape(-1, 3)

    table.add("meshoptimizer simplify", meshoptimizer_run, quality=quality, requires="meshoptimizer")


def main(argv) -> None:
    # --quick: skull only; run_all's quick mode (MESHFORGE_BENCH_QUICK=1) keeps the meshes the
    # issue names (igea and the 1M-face igea) and leaves out the slow peers and the messy meshes.
    quick = "--quick" in argv
    harness_quick = os.environ.get("MESHFORGE_BENCH_QUICK") == "1"
    names = ["skull.obj"] if quick else ["igea.ply"] if harness_quick else ["igea.ply", "skull.obj"]
    big = "--no-big" not in argv and not quick
    # Warm the kernels (first compilation, or loading them from the cache) outside the timings.
    decimate(mf.shapes.icosphere(3), ratio=0.5)
    decimate(mf.shapes.icosphere(3), ratio=0.5, area_weighted=True)
    decimate(mf.shapes.icosphere(3), ratio=0.5, engine="passes")
    for name in names:
        mesh = shared_triangles(name)
        if mesh is None:
            continue
        for ratio in (0.1, 0.01):
            target = round(ratio * mesh.n_faces)
            table = Table(f"decimate to {ratio:.0%} - {name} ({mesh.n_faces} -> {target} faces)", warmup=1, repeat=3)
            add_cases(table, mesh, target, slow_peers=not harness_quick)
            table.print()
    if big and shared_mesh("igea.ply") is not None:
        # igea Loop-subdivided once (~1.07M faces); one timed run each, 2M samples per direction.
        from meshforge.subdivision import loop

        mesh = loop(shared_triangles("igea.ply"))
        mesh = mf.Mesh(mesh.vertices, mesh.faces)
        for ratio in (0.1, 0.01):
            target = round(ratio * mesh.n_faces)
            table = Table(f"decimate to {ratio:.0%} - igea Loop x1 ({mesh.n_faces} -> {target} faces)", warmup=1,
                          repeat=3)
            add_cases(table, mesh, target, samples=2_000_000, slow_peers=False)
            table.print()
    if not harness_quick:
        messy(quick)


def messy(quick: bool) -> None:
    """Meshes with holes, islands and non-manifold spots, to 10 %: what is kept, and the error."""
    names = ["plane_holes.obj"] if quick else ["stanford-bunny.obj", "plane_holes.obj", "lato000.ply",
                                               "cycloidal.ply", "non_manif_hole.ply"]
    print("\n## decimate to 10% (keep_boundary=False) - messy meshes\n")
    print("| mesh | faces | reached | boundary loops | non-manifold edges / vertices | RMS | Hausdorff |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        path = shared_mesh(name)
        if path is None:
            continue
        mesh = mf.load(path)
        out, result = decimate(mesh, ratio=0.1)
        before, after = mf.analyze(mesh), mf.analyze(out)
        d = surface_distance(mesh, out).symmetric
        print(f"| {name} | {mesh.n_faces} → {out.n_faces} | {result.reached} | {before.boundary_loops} → "
              f"{after.boundary_loops} | {before.nonmanifold_edges} / {before.nonmanifold_vertices} → "
              f"{after.nonmanifold_edges} / {after.nonmanifold_vertices} | {d.rms_relative:.2e} | "
              f"{d.hausdorff_relative:.2e} |")


if __name__ == "__main__":
    main(sys.argv[1:])
