"""Vertex normals: meshforge vs trimesh, Open3D, PyMeshLab and libigl on igea.ply and a 1M-face sphere.

Every library computes face normals from scratch (a fresh mesh object per run for meshforge and
trimesh); quality is the RMS angle to the exact normal on a jittered sphere.
"""

from __future__ import annotations

import numpy as np

import meshforge as mf
from harness import Table, shared_mesh
from meshforge.geometry.normals import vertex_normals


def jittered_sphere(subdivisions=6, seed=0):
    s = mf.shapes.icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    # tangential-ish jitter of up to 0.1 mean edge per coordinate, back onto the sphere: no fold-overs
    v = s.vertices + rng.uniform(-0.1, 0.1, size=s.vertices.shape) * s.edge_lengths.mean()
    return s.copy_with(vertices=v / np.linalg.norm(v, axis=1, keepdims=True))


def rms_degrees(normals, exact):
    cos = np.clip(np.einsum("ij,ij->i", normals, exact), -1, 1)
    return {"ang. RMSE (deg)": float(np.sqrt(np.mean(np.degrees(np.arccos(cos)) ** 2)))}


def table_for(title, mesh, exact=None):
    v, f = mesh.vertices, np.ascontiguousarray(mesh.triangles)
    quality = (lambda n: rms_degrees(np.asarray(n), exact)) if exact is not None else None
    t = Table(title, warmup=2, repeat=15)  # millisecond-long runs: the fastest of 15 is what a loaded machine can show
    for weights in ("area", "angle", "max"):
        t.add(f"meshforge ({weights})", lambda w=weights: vertex_normals(mesh.copy_with(vertices=v), weights=w),
              quality=quality)

    def trimesh_normals():
        import trimesh

        return trimesh.Trimesh(v, f, process=False).vertex_normals

    t.add("trimesh vertex_normals", trimesh_normals, quality=quality, requires="trimesh")

    def open3d_normals():
        import open3d as o3d

        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(v)), o3d.utility.Vector3iVector(np.array(f)))
        m.compute_vertex_normals()
        return np.asarray(m.vertex_normals)

    t.add("open3d compute_vertex_normals (incl. conversion)", open3d_normals, quality=quality, requires="open3d")

    def igl_normals():
        import igl

        return igl.per_vertex_normals(np.array(v), np.array(f))

    t.add("igl per_vertex_normals", igl_normals, quality=quality, requires="igl")

    def pymeshlab_max():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.compute_normal_per_vertex(weightmode="By Angle")
        return ms.current_mesh().vertex_normal_matrix()

    t.add("pymeshlab compute_normal_per_vertex (angle, incl. conversion)", pymeshlab_max, quality=quality,
          requires="pymeshlab")
    t.print()


def main():
    sphere = jittered_sphere()
    table_for(f"vertex normals - jittered icosphere ({sphere.n_faces} faces)", sphere, exact=sphere.vertices)
    path = shared_mesh("igea.ply")
    if path is not None:
        table_for("vertex normals - igea.ply (268686 faces)", mf.load(path))


if __name__ == "__main__":
    main()
