"""glTF 2.0: meshforge vs trimesh and Open3D, loading and saving a 1M-triangle ``.glb``.

Input: the generated ~1M-triangle grid of ``bench_io.py`` (708 x 708 vertices, random heights)
with vertex normals and texture coordinates, written as ``.glb`` once by meshforge and once by
trimesh, plus a data-URI ``.gltf`` (one text file) written by meshforge.  Loads are to a mesh
with positions, triangles, normals and uv: meshforge's ``load``; trimesh's ``load`` as it comes
(a Scene) and ``force="mesh"`` without processing; Open3D's ``read_triangle_mesh``.  Run
``python benchmarks/bench_gltf.py``; tables print in Markdown.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_io import grid_mesh  # noqa: E402
from harness import Table  # noqa: E402

import meshforge as mf  # noqa: E402


def textured_grid() -> mf.Mesh:
    mesh = grid_mesh()
    normals = mf.geometry.normals.vertex_normals(mesh)
    return mesh.copy_with(vertex_attributes={"normal": normals, "uv": mesh.vertices[:, :2].copy()})


def _counts(v: int, f: int, normals: bool) -> dict:
    return {"V": int(v), "F": int(f), "normals": normals}


def load_table(title: str, path: Path) -> Table:
    table = Table(title)
    table.add("meshforge", lambda: mf.io.load(path),
              quality=lambda m: _counts(m.n_vertices, m.n_faces, "normal" in m.vertex_attributes))

    def trimesh_scene():
        import trimesh

        scene = trimesh.load(path)  # trimesh's default: a Scene of processed meshes
        (mesh,) = scene.geometry.values()
        return mesh

    def trimesh_mesh():
        import trimesh

        return trimesh.load(path, force="mesh", process=False)

    def trimesh_quality(mesh):
        return _counts(len(mesh.vertices), len(mesh.faces), "vertex_normals" in mesh._cache)

    def open3d_load():
        import open3d as o3d

        mesh = o3d.io.read_triangle_mesh(str(path))
        if len(np.asarray(mesh.triangles)) == 0:
            raise RuntimeError("open3d read no triangles")
        return mesh

    table.add("trimesh load (Scene)", trimesh_scene, quality=trimesh_quality, requires="trimesh")
    table.add("trimesh load(force='mesh', process=False)", trimesh_mesh, quality=trimesh_quality,
              requires="trimesh")
    table.add("open3d", open3d_load, requires="open3d",
              quality=lambda m: _counts(len(m.vertices), len(m.triangles), m.has_vertex_normals()))
    return table


def save_table(title: str, mesh: mf.Mesh, folder: Path) -> Table:
    table = Table(title)
    table.add("meshforge", lambda: mf.io.save(mesh, folder / "mf_save.glb"))
    state = {}

    def trimesh_save():
        import trimesh

        if "tm" not in state:
            state["tm"] = mf.interop.to_trimesh(mesh, copy=True)
            assert isinstance(state["tm"], trimesh.Trimesh)
        state["tm"].export(folder / "tm_save.glb")

    def open3d_save():
        import open3d as o3d

        if "o3d" not in state:
            state["o3d"] = mf.interop.to_open3d(mesh)
        if not o3d.io.write_triangle_mesh(str(folder / "o3d_save.glb"), state["o3d"]):
            raise RuntimeError("open3d could not write")

    table.add("trimesh", trimesh_save, requires="trimesh")
    table.add("open3d", open3d_save, requires="open3d")
    return table


def main() -> None:
    import meshforge.interop  # noqa: F401  (to_trimesh for the peers' inputs)

    tables = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        mesh = textured_grid()
        ours, embedded = folder / "grid_mf.glb", folder / "grid_mf.gltf"
        mf.io.save(mesh, ours)
        mf.io.save(mesh, embedded, binary=False)
        print(f"generated mesh: {mesh.n_vertices} vertices, {mesh.n_faces} triangles, normals and uv; "
              f"GLB {ours.stat().st_size / 1e6:.1f} MB, data-URI glTF {embedded.stat().st_size / 1e6:.1f} MB")
        tables.append(load_table(f"load {mesh.n_faces // 1000}k-triangle .glb written by meshforge", ours))
        try:
            theirs = folder / "grid_tm.glb"
            mf.interop.to_trimesh(mesh).export(theirs)
            tables.append(load_table(f"load {mesh.n_faces // 1000}k-triangle .glb written by trimesh", theirs))
        except ImportError:
            print("trimesh not installed: no trimesh-written file")
        tables.append(load_table(f"load {mesh.n_faces // 1000}k-triangle data-URI .gltf", embedded))
        tables.append(save_table(f"save {mesh.n_faces // 1000}k triangles as .glb", mesh, folder))
        for table in tables:
            table.print()


if __name__ == "__main__":
    main()
