"""Warps and polygon filters: meshforge vs trimesh, Open3D, VTK and PyMeshLab on bunny.obj and igea.ply.

Affine maps (a rotation with a translation, and a mirror) have peers: trimesh's
``apply_transform``, Open3D's ``transform``, VTK's ``vtkTransformPolyDataFilter`` and
PyMeshLab's ``set_matrix``.  Quality: the largest distance to the exact image R p + t, and
whether a mirrored closed mesh keeps a positive signed volume (faces reversed).

No peer installed here offers Barr's twist / taper / bend, Sederberg-Parry free-form deformation,
truncation or an edge bevel (PyMeshLab 2025.7, Open3D 0.20, trimesh 5.2, libigl 2.6 and VTK
9.7 were searched: VTK's vtkWarp* filters only add a given displacement or scalar); those rows
are meshforge alone, timed against meshforge's own affine map (warps) and Doo-Sabin
subdivision (filters: the same kind of vertex / edge / face rebuild) for scale.  Every filter
run starts from a fresh Mesh, so the half-edge build is included.

    python benchmarks/bench_warps.py [--quick]
"""

from __future__ import annotations

import sys

import numpy as np

import meshforge as mf
from harness import Table, shared_mesh, vtk_polydata
from meshforge import filters, subdivision, warps


def rotation(angle=37.0, axis=(1.0, 2.0, 0.5), offset=(0.1, -0.2, 0.3)) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = warps.rotation_matrix(angle, list(axis))
    M[:3, 3] = offset
    return M


def mirror_matrix() -> np.ndarray:
    M = np.eye(4)
    M[0, 0] = -1.0
    return M


def affine_table(title, mesh, M):
    v, f = mesh.vertices, np.ascontiguousarray(mesh.triangles)
    exact = v @ M[:3, :3].T + M[:3, 3]
    mirrored = np.linalg.det(M[:3, :3]) < 0

    def quality(result):
        points, faces = result
        points, faces = np.asarray(points), np.asarray(faces)
        row = {"max error": float(np.abs(points - exact).max())}
        if mirrored:
            row["volume > 0"] = bool(mf.Mesh(points, faces).volume > 0)
        return row

    t = Table(title)
    t.add("meshforge warps.affine", lambda: (lambda m: (m.vertices, m.faces))(warps.affine(mesh, M)), quality=quality)

    def trimesh_transform():
        import trimesh

        moved = trimesh.Trimesh(v, f, process=False).apply_transform(M)
        return moved.vertices, moved.faces

    t.add("trimesh apply_transform", trimesh_transform, quality=quality, requires="trimesh")

    def open3d_transform():
        import open3d as o3d

        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(v)), o3d.utility.Vector3iVector(np.array(f)))
        m.transform(M)
        return np.asarray(m.vertices), np.asarray(m.triangles)

    t.add("Open3D transform", open3d_transform, quality=quality, requires="open3d")

    polydata = vtk_polydata(v, f) if _have("vtk") else None

    def vtk_transform():
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy

        transform = vtk.vtkTransform()
        transform.SetMatrix(M.ravel().tolist())
        filt = vtk.vtkTransformFilter()
        filt.SetInputData(polydata)
        filt.SetTransform(transform)
        filt.Update()
        out = filt.GetOutput()
        faces = vtk_to_numpy(out.GetPolys().GetConnectivityArray()).reshape(-1, 3)
        return vtk_to_numpy(out.GetPoints().GetData()), faces

    t.add("VTK vtkTransformFilter", vtk_transform, quality=quality, requires="vtk")

    def pymeshlab_transform():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.set_matrix(transformmatrix=M, freeze=True)
        out = ms.current_mesh()
        return out.vertex_matrix(), out.face_matrix()

    t.add("PyMeshLab set_matrix", pymeshlab_transform, quality=quality, requires="pymeshlab")
    return t.print()


def barr_table(title, mesh):
    M = rotation()
    t = Table(title)
    t.add("meshforge warps.affine (reference)", lambda: warps.affine(mesh, M))
    t.add("meshforge warps.twist 90°", lambda: warps.twist(mesh, angle=90, axis="y"))
    t.add("meshforge warps.taper 0.5", lambda: warps.taper(mesh, factor=0.5, axis="y"))
    t.add("meshforge warps.bend 30°", lambda: warps.bend(mesh, angle=30, axis="y", toward="z"))
    for degree in ((2, 2, 2), (4, 4, 4)):
        lattice = warps.FFDLattice.around(mesh, degree=degree)
        moved = lattice.displaced(np.random.default_rng(0).normal(scale=0.02 * mesh.bbox_diagonal,
                                                                 size=lattice.points.shape))
        t.add(f"meshforge warps.ffd {degree}", lambda moved=moved: warps.ffd(mesh, moved))
    normals = mesh.copy_with(vertex_attributes={"normal": mf.geometry.normals.vertex_normals(mesh)})
    t.add("meshforge warps.twist 90° with normals", lambda: warps.twist(normals, angle=90, axis="y"))
    rows = t.print()
    print("\n(no peer offers Barr's warps or free-form deformation)")
    return rows


def filter_table(title, mesh):
    v, f = mesh.vertices, mesh.faces

    def fresh():
        return mf.Mesh(v, f)

    t = Table(title)
    t.add("meshforge subdivision.doo_sabin (reference)", lambda: subdivision.doo_sabin(fresh()))

    def counts(out):
        return {"faces out": out.n_faces}

    t.add("meshforge filters.truncate 1/3", lambda: filters.truncate(fresh()), quality=counts)
    t.add("meshforge filters.truncate 1/2 (rectify)", lambda: filters.truncate(fresh(), fraction=0.5), quality=counts)
    t.add("meshforge filters.bevel (every edge)", lambda: filters.bevel(fresh()), quality=counts)
    t.add("meshforge filters.bevel --feature-angle 30", lambda: filters.bevel(fresh(), feature_angle=30),
          quality=counts)
    rows = t.print()
    print("\n(no peer offers truncation or an edge bevel)")
    return rows


def _have(module):
    from harness import have

    return have(module)


def main(argv):
    quick = "--quick" in argv
    names = ["bunny.obj"] if quick else ["bunny.obj", "igea.ply"]
    for name in names:
        path = shared_mesh(name)
        if path is None:
            print(f"skipping {name}: ../shared/meshes not present")
            continue
        loaded = mf.load(path)
        mesh = mf.Mesh(loaded.vertices, loaded.faces)
        label = f"{name} ({mesh.n_vertices} vertices, {mesh.n_faces} faces)"
        affine_table(f"Rotation + translation, {label}", mesh, rotation())
        affine_table(f"Mirror x → −x, {label}", mesh, mirror_matrix())
        barr_table(f"Barr warps and FFD, {label}", mesh)
        filter_table(f"Truncate and bevel, {label}", mesh)


if __name__ == "__main__":
    main(sys.argv[1:])
