"""Hole filling: meshforge fill_holes (Liepa 2003) vs MeshLib, PyMeshLab, pymeshfix and trimesh.

Inputs: plane_holes.obj (27 holes), stanford-bunny.obj (5 holes), lato000.ply (a raw range
scan: 9 holes and 10 outer borders of the scan and its islands; given to every library after
``meshforge.repair.repair``, which splits its 2 pinched vertices, since hole filling needs a
manifold) and a unit sphere (``icosphere(6)``, 81,920 faces) with 8 ball-shaped holes of 20–130
edges cut into it, whose true surface is known.

Peers: MeshLib ``fillHoles`` (default metric) and ``fillHoleNicely`` (default settings:
subdivide + curvature-continuous smoothing); PyMeshLab ``meshing_close_holes`` (default
``maxholesize=30`` and 1e6); pymeshfix ``fill_small_boundaries(nbe=0, refine=True)``; trimesh
``repair.fill_holes``.  meshforge rows: ``fill_holes`` defaults (refine, C1 cotangent fairing),
refinement without fairing, and the bare minimum-weight triangulation (``refine=False``).

Columns: ``loops left`` (boundary loops of the result; lato000 keeps its 10 borders with
meshforge's defaults — the ``holes="all"`` row caps them too), ``faces added``, ``closed``
(no boundary, manifold), and for the new faces (those whose centroid is not a centroid of the
input): ``patch RMS dev`` / ``patch max dev`` — area-weighted RMS and max of | ‖c‖ − 1 | over the
centroids c of patch faces (sphere only) — and triangle quality: the median smallest angle
(degrees) and the share of patch triangles with a smallest angle under 30°.

A last table times self-intersection detection: meshforge ``self_intersections`` (face pairs)
against PyMeshLab ``compute_selection_by_self_intersections_per_face`` and pymeshfix
``select_intersecting_triangles`` (faces), on conrod.stl, lato000 and stanford-bunny (cleaned
with ``repair.clean``, not cut); the column is the number of faces involved.

Run: ``python benchmarks/bench_holes.py [holes|crossings]`` (from the repository root, with ``../shared/meshes``).
"""

from __future__ import annotations

import numpy as np
from harness import Table, shared_triangles

import meshforge as mf
from meshforge import repair


def punched_sphere():
    """icosphere(6) minus 8 balls of radii 0.06 … 0.3 centred on the sphere: (mesh, centres, radii)."""
    sphere = mf.shapes.icosphere(6)
    rng = np.random.default_rng(8)
    centres, radii = [], np.linspace(0.06, 0.3, 8)
    while len(centres) < 8:  # non-overlapping balls
        c = rng.normal(size=3)
        c /= np.linalg.norm(c)
        r = radii[len(centres)]
        if all(np.linalg.norm(c - d) > r + s + 0.05 for d, s in zip(centres, radii)):
            centres.append(c)
    centroid = sphere.vertices[sphere.faces].mean(axis=1)
    inside = np.zeros(sphere.n_faces, bool)
    for c, r in zip(centres, radii):
        inside |= np.linalg.norm(centroid - c, axis=1) < r
    holed, _ = repair.clean(mf.Mesh(sphere.vertices, sphere.faces[~inside]))
    return holed


def _keys(vertices, faces):
    c = np.round(np.asarray(vertices)[np.asarray(faces)].mean(axis=1), 9)
    return np.ascontiguousarray(c).view([("x", c.dtype), ("y", c.dtype), ("z", c.dtype)]).ravel()


def quality_of(source, sphere: bool):
    source_keys = _keys(source.vertices, source.faces)

    def quality(result):
        v, f = (np.asarray(a) for a in result)
        out = mf.Mesh(v, f.astype(np.int32), allow_degenerate_faces=True)
        topology = mf.analyze(out)
        new = ~np.isin(_keys(v, f), source_keys)
        row = {"loops left": topology.boundary_loops, "faces added": int(f.shape[0] - source.n_faces),
               "closed": "yes" if topology.closed and topology.manifold else "**no**"}
        p = v[f[new]]
        if sphere and new.any():
            area = out.face_areas[new]
            dev = np.abs(np.linalg.norm(p.mean(axis=1), axis=1) - 1.0)
            row["patch RMS dev"] = float(np.sqrt((area * dev ** 2).sum() / area.sum()))
            row["patch max dev"] = float(dev.max())
        if new.any():
            angles = []
            for k in range(3):
                a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
                cos = (a * b).sum(1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
                angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
            smallest = np.min(angles, axis=0)
            row["patch min angle (median)"] = float(np.median(smallest))
            row["patch < 30 deg"] = f"{100 * float((smallest < 30).mean()):.0f}%"
        return row

    return quality


def meshforge_case(mesh, **options):
    def run():
        out, _ = repair.fill_holes(mesh, **options)
        return out.vertices, out.faces

    return run


def meshlib_case(v, f, nicely: bool):
    def run():
        from meshlib import mrmeshnumpy as mn
        from meshlib import mrmeshpy as mm

        mesh = mn.meshFromFacesVerts(f, v)
        edges = mesh.topology.findHoleRepresentiveEdges()
        if nicely:
            settings = mm.FillHoleNicelySettings()
            for e in edges:
                mm.fillHoleNicely(mesh, e, settings)
        else:
            mm.fillHoles(mesh, edges)
        mesh.pack()
        return mn.getNumpyVerts(mesh), mn.getNumpyFaces(mesh.topology)

    return run


def pymeshlab_case(v, f, size):
    def run():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.meshing_close_holes(maxholesize=size)
        m = ms.current_mesh()
        return m.vertex_matrix(), m.face_matrix()

    return run


def pymeshfix_case(v, f):
    def run():
        import pymeshfix

        tin = pymeshfix.PyTMesh()
        tin.set_quiet(True)
        tin.load_array(v, f)
        tin.fill_small_boundaries(nbe=0, refine=True)
        return tin.return_arrays()

    return run


def trimesh_case(v, f):
    def run():
        import trimesh

        t = trimesh.Trimesh(v, f, process=False)
        trimesh.repair.fill_holes(t)
        return t.vertices, t.faces

    return run


def table(label, mesh, *, sphere=False, repeat=3, borders=False):
    v, f = np.array(mesh.vertices), np.array(mesh.faces, dtype=np.int32)
    quality = quality_of(mesh, sphere)
    t = Table(f"hole filling - {label}")
    t.repeat = repeat
    t.add("meshforge fill_holes (refine + C1 cotan fairing)", meshforge_case(mesh), quality=quality)
    if borders:
        t.add("meshforge fill_holes (holes='all': borders too)", meshforge_case(mesh, holes="all"), quality=quality)
    t.add("meshforge fill_holes (refine, no fairing)", meshforge_case(mesh, fair=None), quality=quality)
    t.add("meshforge fill_holes (triangulation only)", meshforge_case(mesh, refine=False), quality=quality)
    t.add("meshlib fillHoles (default metric)", meshlib_case(v, f, False), quality=quality, requires="meshlib")
    t.add("meshlib fillHoleNicely (defaults)", meshlib_case(v, f, True), quality=quality, requires="meshlib")
    t.add("pymeshlab meshing_close_holes (maxholesize=30)", pymeshlab_case(v, f, 30), quality=quality,
          requires="pymeshlab")
    t.add("pymeshlab meshing_close_holes (maxholesize=1e6)", pymeshlab_case(v, f, 1000000), quality=quality,
          requires="pymeshlab")
    t.add("pymeshfix fill_small_boundaries (all, refine)", pymeshfix_case(v, f), quality=quality,
          requires="pymeshfix")
    t.add("trimesh repair.fill_holes", trimesh_case(v, f), quality=quality, requires="trimesh")
    t.print()


def crossings_table(label, mesh):
    v, f = np.array(mesh.vertices), np.array(mesh.faces, dtype=np.int32)

    def faces(result):
        return {"faces involved": int(len(np.unique(np.asarray(result))))}

    def pymeshlab_run():
        import pymeshlab

        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(v, f))
        ms.compute_selection_by_self_intersections_per_face()
        return np.flatnonzero(ms.current_mesh().face_selection_array())

    def pymeshfix_run():
        import pymeshfix

        tin = pymeshfix.PyTMesh()
        tin.set_quiet(True)
        tin.load_array(v, f)
        return tin.select_intersecting_triangles()

    t = Table(f"self-intersections - {label}")
    t.add("meshforge self_intersections", lambda: repair.self_intersections(mesh), quality=faces)
    t.add("pymeshlab compute_selection_by_self_intersections_per_face", pymeshlab_run, quality=faces,
          requires="pymeshlab")
    t.add("pymeshfix select_intersecting_triangles", pymeshfix_run, quality=faces, requires="pymeshfix")
    t.print()


def main(which=("holes", "crossings")):
    if "crossings" in which:
        for name in ("conrod.stl", "lato000.ply", "stanford-bunny.obj"):
            mesh = shared_triangles(name)
            if mesh is not None:
                mesh, _ = repair.clean(mesh)
                crossings_table(f"{name} ({mesh.n_faces} faces)", mesh)
    if "holes" not in which:
        return
    holed = punched_sphere()
    sizes = sorted(h.edges for h in repair.holes(holed))
    table(f"sphere with 8 holes ({holed.n_faces} faces, holes of {sizes} edges)", holed, sphere=True)
    for name in ("plane_holes.obj", "stanford-bunny.obj"):
        mesh = shared_triangles(name)
        if mesh is not None:
            table(f"{name} ({mesh.n_faces} faces, {len(repair.holes(mesh))} holes)", mesh)
    lato = shared_triangles("lato000.ply")
    if lato is not None:
        lato, _ = repair.repair(lato)
        found = repair.holes(lato)
        table(f"lato000.ply after repair ({lato.n_faces} faces, {sum(not h.border for h in found)} holes, "
              f"{sum(h.border for h in found)} borders)", lato, repeat=1, borders=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:] or ("holes", "crossings"))
