"""Orientation: meshforge vs trimesh fix_normals, Open3D orient_triangles, PyMeshLab
re_orient_faces_coherently and libigl bfs_orient (+ orient_outward where available).

Inputs: conrod.stl (real mis-wound STL), multibody.stl, and igea / bunny / plane_holes with 10 %,
50 % of faces flipped at random and with a whole patch (half the mesh) flipped.  Quality:
share of manifold edges traversed both ways (consistent), and share of faces that agree with the
reference outward orientation (the file for igea/bunny/plane_holes; conrod's stored facet
normals; for multibody, meshforge's result checked by volume sign).
"""

from __future__ import annotations

import numpy as np

import meshforge as mf
from harness import Table, shared_mesh
from meshforge.orientation import flip_faces, orient


def consistent_share(faces, n_vertices):
    m = mf.Mesh(np.zeros((n_vertices, 3)), faces, allow_degenerate_faces=True)
    r = mf.analyze(m)
    manifold_edges = r.edges - r.boundary_edges - r.nonmanifold_edges
    return 1.0 - r.inconsistent_edges / max(manifold_edges, 1)


def outward_share(vertices, faces, reference_normals):
    n = mf.Mesh(vertices, faces, allow_degenerate_faces=True).face_normals
    return float(np.mean(np.einsum("ij,ij->i", n, reference_normals) > 0))


def peers(table, v, f, reference_normals):
    def quality(faces):
        faces = np.asarray(faces)
        q = {"consistent": consistent_share(faces, len(v))}
        if len(faces) == len(f) and reference_normals is not None:
            q["outward"] = outward_share(v, faces, reference_normals)
        return q

    table.add("meshforge orient", lambda: orient(mf.Mesh(v, f, allow_degenerate_faces=True))[0].faces, quality=quality)
    table.add("meshforge orient (consistent only)",
              lambda: orient(mf.Mesh(v, f, allow_degenerate_faces=True), outward=False)[0].faces, quality=quality)

    def trimesh_fix():
        import trimesh

        t = trimesh.Trimesh(np.array(v), np.array(f), process=False)
        trimesh.repair.fix_normals(t)
        return t.faces

    table.add("trimesh repair.fix_normals", trimesh_fix, quality=quality, requires="trimesh")

    def open3d_orient():
        import open3d as o3d

        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(v)), o3d.utility.Vector3iVector(np.array(f)))
        if not m.orient_triangles():
            raise RuntimeError("orient_triangles returned False")
        return np.asarray(m.triangles)

    table.add("open3d orient_triangles", open3d_orient, quality=quality, requires="open3d")

    def pymeshlab_orient():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(np.array(v), np.array(f)))
        ms.meshing_re_orient_faces_coherently()
        return ms.current_mesh().face_matrix()

    table.add("pymeshlab re_orient_faces_coherently", pymeshlab_orient, quality=quality, requires="pymeshlab")

    def igl_orient():
        import igl

        ff, components = igl.bfs_orient(np.array(f, dtype=np.int64))
        return igl.orient_outward(np.array(v), ff, components.reshape(-1, 1).astype(np.int64))[0]

    table.add("igl bfs_orient + orient_outward", igl_orient, quality=quality, requires="igl")


def main():
    rng = np.random.default_rng(0)
    conrod = shared_mesh("conrod.stl")
    if conrod is not None:
        raw = np.fromfile(conrod, dtype=np.uint8)
        count = int(np.frombuffer(raw[80:84].tobytes(), "<u4")[0])
        record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        stored = np.frombuffer(raw[84: 84 + 50 * count].tobytes(), dtype=record)["n"].astype(float)
        m = mf.load(conrod)
        t = Table("orientation - conrod.stl (6442 faces, 2170 mis-wound, 3 non-manifold edges)")
        peers(t, m.vertices, m.faces, stored)
        t.print()
    multibody = shared_mesh("multibody.stl")
    if multibody is not None:
        m = mf.load(multibody)
        reference = orient(m)[0].face_normals
        t = Table("orientation - multibody.stl (2 bodies, one flipped)")
        peers(t, m.vertices, m.faces, reference)
        t.print()
    for name in ("bunny.obj", "plane_holes.obj", "igea.ply"):
        path = shared_mesh(name)
        if path is None:
            continue
        m = mf.load(path)
        for label, flip in (("10% flipped", rng.random(m.n_faces) < 0.1),
                            ("50% flipped", rng.random(m.n_faces) < 0.5),
                            ("half flipped as a patch", m.face_normals[:, 0] > np.median(m.face_normals[:, 0]))):
            scrambled = flip_faces(m, flip)
            t = Table(f"orientation - {name} ({m.n_faces} faces), {label}")
            t.repeat = 1 if m.n_faces > 100000 else 3
            peers(t, scrambled.vertices, scrambled.faces, m.face_normals)
            t.print()


if __name__ == "__main__":
    main()
