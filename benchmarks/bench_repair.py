"""Repair: meshforge clean / split_nonmanifold / repair vs PyMeshLab and trimesh.

Inputs: stanford-bunny.obj (1113 unreferenced vertices), lato000.ply (2 pinched vertices, 192
unreferenced), cycloidal.ply (242 non-manifold edges, 26 non-manifold vertices), conrod.stl (3
duplicate faces, 3 non-manifold edges, mis-wound facets) and a 1.3M-face STL-like soup
(``icosphere(8)`` with its vertices repeated per face).  Three tables per input:

- *clean*: merge exactly equal vertices, drop duplicate faces and unreferenced vertices —
  meshforge ``clean``; trimesh ``merge_vertices`` + ``update_faces(unique_faces())`` +
  ``remove_unreferenced_vertices``; PyMeshLab ``meshing_remove_duplicate_vertices`` +
  ``meshing_remove_duplicate_faces`` + ``meshing_remove_unreferenced_vertices``;
- *non-manifold*: meshforge ``split_nonmanifold``; PyMeshLab ``meshing_repair_non_manifold_edges``
  (both of its methods) + ``meshing_repair_non_manifold_vertices``;
- *pipeline*: meshforge ``repair`` (outward and consistent-only) against the PyMeshLab chains of
  all of the above + ``meshing_re_orient_faces_coherently`` and the trimesh chain + ``fix_normals``.

PyMeshLab's "Split Vertices" method is skipped on the soup: it needed more than 12 GB there.

Quality columns from ``meshforge.analyze`` of each result: vertices, faces, and whether it is
manifold and oriented.
"""

from __future__ import annotations

import numpy as np
from harness import Table, shared_mesh

import meshforge as mf
from meshforge.repair import clean, repair, split_nonmanifold


def quality(result):
    vertices, faces = (np.asarray(a) for a in result)
    r = mf.analyze(mf.Mesh(vertices, faces, allow_degenerate_faces=True))
    return {"V": r.vertices, "F": r.faces, "nm edges": r.nonmanifold_edges, "nm verts": r.nonmanifold_vertices,
            "manifold": r.manifold, "oriented": r.oriented}


def meshforge_case(function, v, f, **options):
    def run():
        out, _ = function(mf.Mesh(v, f, allow_degenerate_faces=True), **options)
        return out.vertices, out.faces

    return run


def pymeshlab_case(v, f, filters):
    def run():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        for name, options in filters:
            getattr(ms, name)(**options)
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()

    return run


def trimesh_case(v, f, *, fix_normals=False):
    def run():
        import trimesh

        t = trimesh.Trimesh(v, f, process=False)
        t.merge_vertices()
        t.update_faces(t.unique_faces())
        t.remove_unreferenced_vertices()
        if fix_normals:
            trimesh.repair.fix_normals(t)
        return t.vertices, t.faces

    return run


CLEAN = [("meshing_remove_duplicate_vertices", {}), ("meshing_remove_duplicate_faces", {}),
         ("meshing_remove_unreferenced_vertices", {})]
NONMANIFOLD_REMOVE = [("meshing_repair_non_manifold_edges", {"method": "Remove Faces"}),
                      ("meshing_repair_non_manifold_vertices", {})]
NONMANIFOLD_SPLIT = [("meshing_repair_non_manifold_edges", {"method": "Split Vertices"}),
                     ("meshing_repair_non_manifold_vertices", {})]


def skipped(reason):
    def run():
        raise RuntimeError(reason)

    return run


def tables(label, v, f, repeat, *, large=False):
    """The three tables; ``large``: PyMeshLab's split method ran out of 12 GB on the 1.3M soup, so it is skipped."""
    split_case = skipped("skipped: used more than 12 GB here") if large else None
    t = Table(f"clean - {label}")
    t.repeat = repeat
    t.add("meshforge clean", meshforge_case(clean, v, f), quality=quality)
    t.add("trimesh merge_vertices + unique_faces + remove_unreferenced", trimesh_case(v, f), quality=quality,
          requires="trimesh")
    t.add("pymeshlab remove_duplicate_vertices/faces + unreferenced", pymeshlab_case(v, f, CLEAN), quality=quality,
          requires="pymeshlab")
    t.print()

    t = Table(f"non-manifold - {label}")
    t.repeat = repeat
    t.add("meshforge split_nonmanifold", meshforge_case(split_nonmanifold, v, f), quality=quality)
    t.add("pymeshlab non_manifold_edges (split vertices) + vertices",
          split_case or pymeshlab_case(v, f, NONMANIFOLD_SPLIT), quality=quality, requires="pymeshlab")
    t.add("pymeshlab non_manifold_edges (remove faces) + vertices", pymeshlab_case(v, f, NONMANIFOLD_REMOVE),
          quality=quality, requires="pymeshlab")
    t.print()

    t = Table(f"pipeline - {label}")
    t.repeat = repeat
    t.add("meshforge repair", meshforge_case(repair, v, f), quality=quality)
    t.add("meshforge repair (consistent only)", meshforge_case(repair, v, f, outward=False), quality=quality)
    t.add("pymeshlab clean + non-manifold (split) + re_orient_faces_coherently",
          split_case or pymeshlab_case(v, f, CLEAN + NONMANIFOLD_SPLIT + [("meshing_re_orient_faces_coherently", {})]),
          quality=quality, requires="pymeshlab")
    t.add("pymeshlab clean + non-manifold (remove faces) + re_orient_faces_coherently",
          pymeshlab_case(v, f, CLEAN + NONMANIFOLD_REMOVE + [("meshing_re_orient_faces_coherently", {})]),
          quality=quality, requires="pymeshlab")
    t.add("trimesh clean + fix_normals", trimesh_case(v, f, fix_normals=True), quality=quality, requires="trimesh")
    t.print()


def main():
    for name in ("stanford-bunny.obj", "lato000.ply", "cycloidal.ply", "conrod.stl"):
        path = shared_mesh(name)
        if path is None:
            continue
        m = mf.load(path)
        tables(f"{name} ({m.n_faces} faces)", np.array(m.vertices), np.array(m.faces), 3)
    sphere = mf.shapes.icosphere(8)
    soup_v = np.array(sphere.vertices[sphere.face_indices])
    soup_f = np.arange(len(soup_v), dtype=np.int32).reshape(-1, 3)
    tables(f"icosphere(8) as an STL soup ({len(soup_f)} faces, {len(soup_v)} vertices)", soup_v, soup_f, 1,
           large=True)


if __name__ == "__main__":
    main()
