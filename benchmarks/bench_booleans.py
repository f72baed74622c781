"""Booleans: meshforge (through manifold3d) against trimesh (manifold engine), MeshLib and raw manifold3d.

Two icospheres of 327,680 faces each (``icosphere(7)``, the nearest level to 200k), unit
radius, centres 1 apart, in numpy arrays; each row goes from arrays to arrays (conversion
included).  Quality: closed and manifold (meshforge.analyze), relative volume error against
the analytic union 2·(4π/3) − lens and difference 4π/3 − lens, lens = π(4R + d)(2R − d)²/12.
Also ballA.off ∪ ballB.off (3,796 faces each).

Run: ``python benchmarks/bench_booleans.py`` (from the repository root; peers optional).
"""

from __future__ import annotations

import numpy as np
from harness import Table, shared_triangles

import meshforge as mf
from meshforge import booleans
from meshforge.shapes import icosphere

LENS = np.pi * (4 + 1) * (2 - 1) ** 2 / 12
EXPECTED = {"union": 2 * 4 * np.pi / 3 - LENS, "difference": 4 * np.pi / 3 - LENS}


def table(a: mf.Mesh, b: mf.Mesh, operation: str, title: str, expected=None):
    t = Table(title)
    va, fa, vb, fb = a.vertices, a.faces, b.vertices, b.faces

    def quality(result):
        vertices, faces = (np.asarray(x) for x in result)
        mesh = mf.Mesh(np.asarray(vertices, float), np.asarray(faces, np.int64))
        topology = mf.analyze(mesh)
        row = {"faces": mesh.n_faces, "closed": topology.closed, "manifold": topology.manifold}
        if expected is not None:
            row["vol. rel. error"] = abs(mesh.volume / expected - 1)
        return row

    def meshforge_run():
        out = booleans.boolean(mf.Mesh(va, fa), mf.Mesh(vb, fb), operation=operation)
        return out.vertices, out.faces

    def manifold_run():
        import manifold3d as m3

        left = m3.Manifold(m3.Mesh64(vert_properties=va, tri_verts=fa.astype(np.uint64)))
        right = m3.Manifold(m3.Mesh64(vert_properties=vb, tri_verts=fb.astype(np.uint64)))
        out = (left + right if operation == "union" else left - right).to_mesh64()
        return out.vert_properties[:, :3], out.tri_verts

    def trimesh_run():
        import trimesh

        left, right = trimesh.Trimesh(va, fa, process=False), trimesh.Trimesh(vb, fb, process=False)
        out = trimesh.boolean.boolean_manifold([left, right], operation=operation)
        return out.vertices, out.faces

    def meshlib_run():
        import meshlib.mrmeshnumpy as mn
        import meshlib.mrmeshpy as mr

        left, right = mn.meshFromFacesVerts(fa, va), mn.meshFromFacesVerts(fb, vb)
        kind = mr.BooleanOperation.Union if operation == "union" else mr.BooleanOperation.DifferenceAB
        out = mr.boolean(left, right, kind).mesh
        return mn.getNumpyVerts(out), mn.getNumpyFaces(out.topology)

    t.add("meshforge booleans.boolean", meshforge_run, quality=quality)
    t.add("manifold3d (arrays in and out)", manifold_run, quality=quality, requires="manifold3d")
    t.add("trimesh boolean_manifold", trimesh_run, quality=quality, requires=("trimesh", "manifold3d"))
    t.add("meshlib boolean", meshlib_run, quality=quality, requires="meshlib")
    t.print()


if __name__ == "__main__":
    sphere = icosphere(7)
    other = mf.Mesh(sphere.vertices + (1.0, 0.0, 0.0), sphere.faces)
    for operation in ("union", "difference"):
        table(sphere, other, operation, f"boolean {operation} - 2x icosphere(7) ({sphere.n_faces} faces each)",
              EXPECTED[operation])
    a, b = shared_triangles("ballA.off"), shared_triangles("ballB.off")
    if a is not None:
        table(a, b, "union", "boolean union - ballA.off + ballB.off")
