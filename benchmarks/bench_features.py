"""Sharp edges: meshforge.geometry.features.sharp_edges vs trimesh and libigl on fandisk.off and igea.ply.

Every library gets the vertices and triangles and marks the interior edges whose two faces meet
at more than 30 degrees (a fresh mesh object per run for meshforge and trimesh, so face normals
and the edge numbering are computed from scratch); the quality column is the number of edges
marked and how many of them differ from meshforge's.
"""

from __future__ import annotations

import numpy as np

import meshforge as mf
from harness import Table, shared_triangles
from meshforge.geometry.features import sharp_edges

ANGLE = 30.0


def edge_set(pairs) -> set:
    pairs = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    return set(map(tuple, pairs.tolist()))


def table_for(name: str):
    mesh = shared_triangles(name)
    if mesh is None:
        return
    v, f = mesh.vertices, np.ascontiguousarray(mesh.faces)
    reference = edge_set(mesh.edges[sharp_edges(mesh, feature_angle=ANGLE)])

    def quality(pairs):
        found = edge_set(pairs)
        return {"sharp edges": len(found), "differ from meshforge": len(found ^ reference)}

    t = Table(f"sharp edges above {ANGLE:g} degrees - {name} ({mesh.n_faces} faces)")

    def meshforge_sharp():
        fresh = mf.Mesh(v, f)
        return fresh.edges[sharp_edges(fresh, feature_angle=ANGLE)]

    t.add("meshforge sharp_edges", meshforge_sharp, quality=quality)

    def trimesh_sharp():
        import trimesh

        tm = trimesh.Trimesh(v, f, process=False)
        return tm.face_adjacency_edges[tm.face_adjacency_angles > np.radians(ANGLE)]

    t.add("trimesh face_adjacency_angles", trimesh_sharp, quality=quality, requires="trimesh")

    def igl_sharp():
        import igl

        return igl.sharp_edges(v, f.astype(np.int64), np.radians(ANGLE))

    t.add("igl sharp_edges", igl_sharp, quality=quality, requires="igl")
    t.print()


def main():
    for name in ("fandisk.off", "igea.ply"):
        table_for(name)


if __name__ == "__main__":
    main()
