"""Volumes: marching cubes, voxelization and volumetric repair, meshforge against its peers.

- *marching cubes*: the signed distance of a torus (R = 0.6, r = 0.25) sampled on 256³ in
  [−1, 1]³ — meshforge ``marching_cubes``; scikit-image ``marching_cubes`` (Lewiner); Open3D's
  tensor ``create_isosurfaces`` (VTK flying edges); gpytoolbox ``marching_cubes``.  Quality:
  faces, closed and manifold (meshforge.analyze after welding by position), outward, vertex RMS
  distance to the analytic torus in voxels.
- *voxelization*: bunny.obj (closed) at 128 voxels along its longest side — meshforge's
  winding, parity and stabbing (3-axis vote); trimesh ``voxelized(pitch).fill()``; Open3D
  ``VoxelGrid.create_from_triangle_mesh`` (surface voxels only: no inside test).  Quality: the
  voxel volume's relative error against the mesh volume.
- *volumetric repair*: stanford-bunny.obj (5 holes) — meshforge ``repair_volumetric`` at 128;
  pymeshfix ``MeshFix.repair`` (a surface method, for reference).  Quality: closed, manifold,
  Hausdorff input → result in units of the voxel size.

Run: ``python benchmarks/bench_volume.py [mc] [voxelize] [repair]`` (peers optional).
"""

from __future__ import annotations

import numpy as np
from harness import Table, shared_triangles

import meshforge as mf
from meshforge.volume import marching_cubes, repair_volumetric, voxelize

N = 256
R, r = 0.6, 0.25


def torus_field(n=N):
    axis = np.linspace(-1.0, 1.0, n, dtype=np.float64)
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return (np.sqrt((np.sqrt(x * x + y * y) - R) ** 2 + z * z) - r).astype(np.float32), axis[1] - axis[0]


def torus_quality(h):
    def quality(result):
        vertices, faces = (np.asarray(a, dtype=float) for a in result)
        mesh = mf.Mesh(vertices, np.asarray(faces, np.int64), allow_degenerate_faces=True)
        from meshforge.repair import clean

        welded, _ = clean(mesh)
        t = mf.analyze(welded)
        x, y, z = vertices.T
        distance = np.sqrt((np.sqrt(x * x + y * y) - R) ** 2 + z * z) - r
        return {"faces": len(faces), "closed": t.closed, "manifold": t.manifold, "outward": welded.volume > 0,
                "vertex RMS (voxels)": float(np.sqrt(np.mean(distance ** 2)) / h)}

    return quality


def marching_cubes_table():
    values, h = torus_field()
    origin = (-1.0, -1.0, -1.0)
    table = Table(f"marching cubes - torus SDF {N}^3")
    table.add("meshforge marching_cubes", lambda: _mf_mc(values, origin, h), quality=torus_quality(h))

    def skimage_run():
        from skimage import measure

        v, f, _, _ = measure.marching_cubes(values, 0.0, spacing=(h, h, h), method="lewiner")
        return v + origin, f

    def open3d_run():
        import open3d as o3d

        mesh = o3d.t.geometry.TriangleMesh.create_isosurfaces(o3d.core.Tensor(values), [0.0])
        v = mesh.vertex.positions.numpy().astype(float)[:, ::-1] * h + origin  # (x, y, z) = index (k, j, i)
        return v, mesh.triangle.indices.numpy()[:, ::-1]

    def gpytoolbox_run():
        import gpytoolbox

        axis = np.linspace(-1.0, 1.0, N)
        gx, gy, gz = np.meshgrid(axis, axis, axis, indexing="ij")
        grid = np.stack([gx.ravel(order="F"), gy.ravel(order="F"), gz.ravel(order="F")], axis=1)
        return gpytoolbox.marching_cubes(values.ravel(order="F").astype(float), grid, N, N, N, 0.0)

    table.add("skimage marching_cubes (lewiner)", skimage_run, quality=torus_quality(h), requires="skimage")
    table.add("open3d.t create_isosurfaces (flying edges)", open3d_run, quality=torus_quality(h), requires="open3d")
    table.add("gpytoolbox marching_cubes", gpytoolbox_run, quality=torus_quality(h), requires="gpytoolbox")
    table.repeat = 3
    table.print()


def _mf_mc(values, origin, h):
    mesh = marching_cubes(values, origin=origin, voxel_size=h)
    return mesh.vertices, mesh.faces


def voxelization_table():
    mesh = shared_triangles("bunny.obj")
    if mesh is None:
        return
    volume = mesh.volume
    resolution = 128
    pitch = float((mesh.bounds[1] - mesh.bounds[0]).max()) / resolution
    table = Table(f"voxelization - bunny.obj ({mesh.n_faces} faces) at {resolution} voxels along the longest side")

    def volume_error(result):
        count, size = result
        return {"voxels filled": int(count), "volume rel. error": float(count * size ** 3 / volume - 1)}

    for method in ("winding", "parity", "stabbing"):
        table.add(f"meshforge voxelize ({method})", lambda method=method: _mf_vox(mesh, resolution, method),
                  quality=volume_error)

    def trimesh_run():
        import trimesh

        t = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        grid = t.voxelized(pitch).fill()
        return grid.filled_count, pitch

    def open3d_run():
        import open3d as o3d

        o = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(mesh.vertices)),
                                      o3d.utility.Vector3iVector(np.array(mesh.faces, np.int32)))
        grid = o3d.geometry.VoxelGrid.create_from_triangle_mesh(o, voxel_size=pitch)
        return len(grid.get_voxels()), pitch

    table.add("trimesh voxelized().fill()", trimesh_run, quality=volume_error, requires="trimesh")
    table.add("open3d VoxelGrid (surface voxels only)", open3d_run, quality=volume_error, requires="open3d")
    table.print()


def _mf_vox(mesh, resolution, method):
    grid = voxelize(mesh, resolution=resolution, method=method)
    return grid.filled, grid.voxel_size


def repair_table():
    mesh = shared_triangles("stanford-bunny.obj")
    if mesh is None:
        return
    resolution = 128
    h = float((mesh.bounds[1] - mesh.bounds[0]).max()) / resolution
    table = Table(f"volumetric repair - stanford-bunny.obj ({mesh.n_faces} faces, 5 holes)")
    table.warmup, table.repeat = 0, 1

    def quality(result):
        vertices, faces = result
        out = mf.Mesh(np.asarray(vertices, float), np.asarray(faces, np.int64))
        t = mf.analyze(out)
        from meshforge.geometry.distance import surface_distance

        d = surface_distance(mesh, out, symmetric=False)
        return {"faces": out.n_faces, "closed": t.closed, "manifold": t.manifold,
                "Hausdorff in->out (voxels)": d.a_to_b.hausdorff / h}

    def meshforge_run():
        out, _ = repair_volumetric(mesh, resolution=resolution, measure=False)
        return out.vertices, out.faces

    def pymeshfix_run():
        import pymeshfix

        fix = pymeshfix.MeshFix(mesh.vertices, mesh.faces)
        fix.repair()
        return fix.points, fix.faces

    table.add("meshforge repair_volumetric (128)", meshforge_run, quality=quality)
    table.add("pymeshfix MeshFix.repair (surface)", pymeshfix_run, quality=quality, requires="pymeshfix")
    table.print()


if __name__ == "__main__":
    import sys

    tables = {"mc": marching_cubes_table, "voxelize": voxelization_table, "repair": repair_table}
    for name in sys.argv[1:] or tables:
        tables[name]()
