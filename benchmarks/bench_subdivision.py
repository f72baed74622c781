"""Subdivision: meshforge vs libigl, trimesh, Open3D and PyMeshLab on the shared meshes.

Run: ``python benchmarks/bench_subdivision.py`` (needs ../shared/meshes; peers that are not
installed show up as rows with a note).  Inputs are converted to each peer's own structure
before timing; outputs are read back only for the quality columns:

* ``dev vs igl`` / ``dev vs pymeshlab``: for every output vertex, the distance to the nearest
  vertex of the reference peer's output, max over vertices, divided by the input's bounding-box
  diagonal (the schemes agree exactly where their weights agree, e.g. at valence 6);
* ``dev vs spot_quadrangulated.obj``: the same against Keenan Crane's Catmull-Clark x2 of
  ``spot_control_mesh.obj`` (a file, stored with 6 decimals);
* ``faces``: output face count (quads counted as quads where the library keeps them).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import Table, have, shared_mesh

import meshforge as mf
from meshforge.subdivision import catmull_clark, loop


def _deviation(reference, diagonal):
    from scipy.spatial import cKDTree

    tree = cKDTree(reference)

    def measure(vertices):
        return float(tree.query(vertices)[0].max() / diagonal)

    return measure


def loop_table(name: str, levels: int = 2) -> Table | None:
    path = shared_mesh(name)
    if path is None:
        print(f"skipped: {name} not found in ../shared/meshes")
        return None
    mesh = mf.load(path)
    V, F = mesh.vertices.copy(), mesh.faces.astype(np.int64)  # writable copies: some peers insist
    diagonal = mesh.bbox_diagonal
    reference = None
    if have("igl"):
        import igl

        reference = _deviation(igl.loop(V, F, levels)[0], diagonal)

    def quality(vertices, n_faces):
        row = {"faces": int(n_faces)}
        if reference is not None:
            row["dev vs igl"] = reference(vertices)
        return row

    table = Table(f"Loop x{levels} - {name} ({mesh.n_faces} faces)", repeat=5 if mesh.n_faces < 50_000 else 3)
    table.add("meshforge loop (vertex_rule=warren, as igl)", lambda: loop(mesh, levels=levels, vertex_rule="warren"),
              quality=lambda m: quality(m.vertices, m.n_faces))
    table.add("meshforge loop (vertex_rule=loop, default)", lambda: loop(mesh, levels=levels),
              quality=lambda m: quality(m.vertices, m.n_faces))

    def run_igl():
        import igl

        return igl.loop(V, F, levels)

    table.add("igl.loop", run_igl, quality=lambda r: quality(r[0], len(r[1])), requires="igl")

    def run_trimesh():
        import trimesh

        return trimesh.remesh.subdivide_loop(V, F, iterations=levels)

    table.add("trimesh subdivide_loop", run_trimesh, quality=lambda r: quality(r[0], len(r[1])), requires="trimesh")

    o3d_mesh = None
    if have("open3d"):
        import open3d as o3d

        o3d_mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(F))
    table.add("open3d subdivide_loop", lambda: o3d_mesh.subdivide_loop(number_of_iterations=levels),
              quality=lambda r: quality(np.asarray(r.vertices), len(r.triangles)), requires="open3d")

    def run_pymeshlab():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(V, F))
        ms.meshing_surface_subdivision_loop(iterations=levels, threshold=pymeshlab.PercentageValue(0))
        return ms  # the MeshSet owns the mesh: keep it alive

    table.add("pymeshlab subdivision_loop (incl. numpy->MeshSet)", run_pymeshlab,
              quality=lambda ms: quality(ms.current_mesh().vertex_matrix(), ms.current_mesh().face_number()),
              requires="pymeshlab")
    return table


def catmull_clark_table(name: str, levels: int, *, reference_file: str | None = None) -> Table | None:
    path = shared_mesh(name)
    if path is None:
        print(f"skipped: {name} not found in ../shared/meshes")
        return None
    mesh = mf.load(path)
    diagonal = mesh.bbox_diagonal
    by_file = None
    if reference_file is not None and shared_mesh(reference_file) is not None:
        by_file = _deviation(mf.load(shared_mesh(reference_file)).vertices, diagonal)
    reference = None
    if have("pymeshlab"):
        import pymeshlab

        # PyMeshLab reads the polygons itself (pymeshlab.Mesh(face_list_of_indices=...) hangs on
        # spot_control's pentagons); each timed run copies this mesh into a fresh MeshSet
        loader = pymeshlab.MeshSet()
        loader.load_new_mesh(str(path))
        base = loader.current_mesh()
        ms = pymeshlab.MeshSet()
        ms.add_mesh(base)
        _quiet(lambda: ms.meshing_surface_subdivision_catmull_clark(iterations=levels))
        reference = _deviation(ms.current_mesh().vertex_matrix(), diagonal)

    def quality(vertices, n_faces):
        row = {"faces": int(n_faces)}
        if by_file is not None:
            row[f"dev vs {reference_file}"] = by_file(vertices)
        if reference is not None:
            row["dev vs pymeshlab"] = reference(vertices)
        return row

    table = Table(f"Catmull-Clark x{levels} - {name} ({mesh.n_faces} faces)", repeat=5)
    table.add("meshforge catmull_clark", lambda: catmull_clark(mesh, levels=levels),
              quality=lambda m: quality(m.vertices, m.n_faces))

    def run_pymeshlab():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(loader.current_mesh())  # the loader owns the mesh: it must stay alive
        _quiet(lambda: ms.meshing_surface_subdivision_catmull_clark(iterations=levels))
        return ms  # the MeshSet owns the result: keep it alive

    table.add("pymeshlab subdivision_catmull_clark (incl. copy into a MeshSet)", run_pymeshlab,
              quality=lambda ms: quality(ms.current_mesh().vertex_matrix(),
                                         len(ms.current_mesh().polygonal_face_list())),
              requires="pymeshlab")
    return table


def _quiet(call):
    """PyMeshLab's Catmull-Clark prints 'Mesh has N vert and 0 faces' on stdout: silence it."""
    import os

    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            return call()
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)


def main() -> None:
    tables = [
        loop_table("bunny.obj", 2),
        loop_table("skull.obj", 2),
        catmull_clark_table("spot_quadrangulated.obj", 3),
        catmull_clark_table("spot_control_mesh.obj", 2, reference_file="spot_quadrangulated.obj"),
        catmull_clark_table("bunny.obj", 2),
    ]
    for table in tables:
        if table is not None:
            table.print()


if __name__ == "__main__":
    main()
