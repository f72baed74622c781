"""Isotropic remeshing: meshforge vs gpytoolbox remesh_botsch, PyMeshLab isotropic explicit remeshing and MeshLib.

Inputs: a stretched UV torus of 20,066 faces (R = 1, r = 0.35, 127 x 79 grid: thin triangles, as
in the peer baseline: 53 % of them have an angle below 30°), bunny.obj, stanford-bunny.obj and fandisk.off from ../shared/meshes.
Every library gets the same target edge length L (the mean input edge length) and 10 iterations
(MeshLib: one pass, its default, plus a row with 10 final relaxation iterations).  Quality
(``meshforge.geometry.quality.mesh_quality`` on every output): the smallest angle θ_min, the
share of triangles with θ_min < 30°, the share of valence-6 vertices, the edge-length spread
(std / mean) and the symmetric Hausdorff distance to the input (Metro sampling,
``meshforge.geometry.distance.surface_distance``), relative to the input's bounding-box diagonal.
Times include each library's own conversions from numpy arrays; meshforge's include building the
half-edges and the BVH of a fresh Mesh (nothing cached from an earlier run).

Adaptive remeshing (Dunyach et al. 2013, curvature sizing with the defaults: lengths in [0.2, 5] x
the mean edge, approximation error 1e-3 of the diagonal) on bunny.obj and fandisk.off, against
meshforge's isotropic remeshing at about the same face count (what the sizing field buys: the
Hausdorff distance at equal size) and PyMeshLab's isotropic explicit remeshing with adaptive=True
(its curvature-adaptive variant, target length the mean edge).

    python benchmarks/bench_remeshing.py [--quick]
"""

from __future__ import annotations

import sys

import numpy as np
from harness import Table, shared_triangles

import meshforge as mf
from meshforge.geometry.distance import surface_distance
from meshforge.geometry.quality import mesh_quality
from meshforge.remeshing import adaptive, isotropic


def stretched_torus() -> mf.Mesh:
    torus = mf.shapes.torus(1.0, 0.35, n_major=127, n_minor=79)
    return mf.Mesh(torus.vertices, torus.faces)


def quality_of(reference: mf.Mesh, length: float):
    def quality(result):
        vertices, faces = result
        out = mf.Mesh(np.asarray(vertices, np.float64), np.asarray(faces, np.int64).reshape(-1, 3),
                      allow_degenerate_faces=True)
        q = mesh_quality(out, target_edge_length=length)
        d = surface_distance(reference, out).symmetric
        return {"faces": out.n_faces, "θ_min": q.angle_min, "% θ_min<30°": 100 * q.share_min_angle_below_30,
                "% valence 6": 100 * q.valence_histogram.get(6, 0) / max(q.vertices, 1),
                "edge std/mean": q.edge_length_std / q.edge_length_mean, "Hausdorff": d.hausdorff_relative}

    return quality


def add_cases(table: Table, mesh: mf.Mesh) -> None:
    v = np.array(mesh.vertices, np.float64)
    f = np.array(mesh.faces, np.int32)
    length = float(mesh.edge_lengths.mean())
    quality = quality_of(mesh, length)

    def meshforge_run(**options):
        def run():
            out, _ = isotropic(mf.Mesh(v, f), edge_length=length, **options)
            return out.vertices, out.faces

        return run

    table.add("meshforge isotropic", meshforge_run(), quality=quality)
    table.add("meshforge isotropic, no features", meshforge_run(features=False), quality=quality)

    def gpytoolbox_run():
        import gpytoolbox

        return gpytoolbox.remesh_botsch(v.copy(), f.copy(), i=10, h=length)

    table.add("gpytoolbox remesh_botsch", gpytoolbox_run, quality=quality, requires="gpytoolbox")

    def pymeshlab_run():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.meshing_isotropic_explicit_remeshing(iterations=10, targetlen=pymeshlab.PureValue(length))
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()

    table.add("pymeshlab isotropic_explicit_remeshing", pymeshlab_run, quality=quality, requires="pymeshlab")

    def meshlib_run(relax: int):
        def run():
            import meshlib.mrmeshnumpy as mrn
            import meshlib.mrmeshpy as mr

            m = mrn.meshFromFacesVerts(f, v)
            settings = mr.RemeshSettings()
            settings.targetEdgeLen = length
            settings.projectOnOriginalMesh = True
            settings.finalRelaxIters = relax
            settings.packMesh = True
            mr.remesh(m, settings)
            return mrn.getNumpyVerts(m), mrn.getNumpyFaces(m.topology)

        return run

    table.add("meshlib remesh (defaults)", meshlib_run(0), quality=quality, requires="meshlib")
    table.add("meshlib remesh (10 final relaxations)", meshlib_run(10), quality=quality, requires="meshlib")


def add_adaptive_cases(table: Table, mesh: mf.Mesh) -> None:
    v = np.array(mesh.vertices, np.float64)
    f = np.array(mesh.faces, np.int32)
    mean_edge = float(mesh.edge_lengths.mean())
    quality = quality_of(mesh, mean_edge)
    # The isotropic length giving adaptive's face count (faces ~ area / L²), measured once untimed.
    adaptive_faces = adaptive(mf.Mesh(v, f))[0].n_faces
    isotropic_faces = isotropic(mf.Mesh(v, f), edge_length=mean_edge)[0].n_faces
    same_size = mean_edge * float(np.sqrt(isotropic_faces / adaptive_faces))

    def meshforge_adaptive():
        out, _ = adaptive(mf.Mesh(v, f))
        return out.vertices, out.faces

    def meshforge_isotropic():
        out, _ = isotropic(mf.Mesh(v, f), edge_length=same_size)
        return out.vertices, out.faces

    def pymeshlab_adaptive():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.meshing_isotropic_explicit_remeshing(iterations=10, adaptive=True,
                                                targetlen=pymeshlab.PureValue(mean_edge))
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()

    table.add("meshforge adaptive (defaults)", meshforge_adaptive, quality=quality)
    table.add(f"meshforge isotropic, same faces (L = {same_size / mean_edge:.2f} x mean edge)", meshforge_isotropic,
              quality=quality)
    table.add("pymeshlab isotropic_explicit_remeshing adaptive", pymeshlab_adaptive, quality=quality,
              requires="pymeshlab")


def main(argv: list[str]) -> None:
    quick = "--quick" in argv
    # Warm the kernels (first compilation, or loading them from the cache) outside the timings.
    isotropic(mf.shapes.icosphere(2), iterations=2)
    meshes = [("stretched torus", stretched_torus())]
    for name in (["bunny.obj", "fandisk.off"] if quick else ["bunny.obj", "fandisk.off", "stanford-bunny.obj"]):
        mesh = shared_triangles(name)
        if mesh is not None:
            meshes.append((name, mesh))
    for name, mesh in meshes:
        big = mesh.n_faces > 50_000  # one timed run (the peers take tens of seconds there)
        table = Table(f"isotropic remeshing, 10 iterations, L = mean edge - {name} ({mesh.n_faces} faces)",
                      warmup=0 if big else 1, repeat=1 if quick or big else 3)
        add_cases(table, mesh)
        table.print()
    for name in (["bunny.obj"] if quick else ["bunny.obj", "fandisk.off"]):
        mesh = shared_triangles(name)
        if mesh is None:
            continue
        table = Table(f"adaptive remeshing, 10 iterations - {name} ({mesh.n_faces} faces)", warmup=1,
                      repeat=1 if quick else 3)
        add_adaptive_cases(table, mesh)
        table.print()


if __name__ == "__main__":
    main(sys.argv[1:])
