"""File I/O: meshforge vs trimesh and open3d, loading and saving OBJ / PLY.

Inputs: ``skull.obj`` (100k triangles) and ``igea.ply`` (268k triangles as triangle strips) from
../shared/meshes when present, and a generated ~1M-triangle mesh (a 708 x 708 grid with random
heights, full-precision doubles) saved by meshforge as binary PLY and as OBJ in a temporary
folder.  Run ``python benchmarks/bench_io.py``; tables print in Markdown.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import Table, shared_mesh  # noqa: E402

import meshforge as mf  # noqa: E402


def grid_mesh(n: int = 708, seed: int = 0) -> mf.Mesh:
    """An n x n vertex grid, two triangles per cell, random heights."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), rng.random(n * n) * 0.05], axis=1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return mf.Mesh(vertices, faces)


def _counts(v, f):
    return {"V": int(v), "F": int(f)}


def _mf_quality(mesh):
    return _counts(mesh.n_vertices, mesh.n_faces)


def _trimesh_quality(mesh):
    return _counts(len(mesh.vertices), len(mesh.faces))


def _o3d_quality(mesh):
    return _counts(len(np.asarray(mesh.vertices)), len(np.asarray(mesh.triangles)))


def load_table(title: str, path: Path) -> Table:
    table = Table(title)
    table.add("meshforge", lambda: mf.io.load(path), quality=_mf_quality)

    def trimesh_load():
        import trimesh

        mesh = trimesh.load(path, process=False, force="mesh")
        if len(mesh.faces) == 0:
            raise RuntimeError(f"trimesh read {len(mesh.vertices)} vertices and no faces")
        return mesh

    def open3d_load():
        import open3d as o3d

        mesh = o3d.io.read_triangle_mesh(str(path))
        if len(np.asarray(mesh.triangles)) == 0:
            raise RuntimeError("open3d read no triangles")
        return mesh

    table.add("trimesh", trimesh_load, quality=_trimesh_quality, requires="trimesh")
    table.add("open3d", open3d_load, quality=_o3d_quality, requires="open3d")
    return table


def save_table(title: str, mesh: mf.Mesh, folder: Path, suffix: str) -> Table:
    table = Table(title)
    table.add("meshforge", lambda: mf.io.save(mesh, folder / f"mf{suffix}"))
    state = {}

    def trimesh_save():
        import trimesh

        if "tm" not in state:
            state["tm"] = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        state["tm"].export(folder / f"tm{suffix}")

    def open3d_save():
        import open3d as o3d

        if "o3d" not in state:
            state["o3d"] = o3d.geometry.TriangleMesh(
                o3d.utility.Vector3dVector(np.array(mesh.vertices)),
                o3d.utility.Vector3iVector(np.array(mesh.faces, dtype=np.int32)),
            )
        if not o3d.io.write_triangle_mesh(str(folder / f"o3d{suffix}"), state["o3d"], write_ascii=False):
            raise RuntimeError("open3d could not write")

    table.add("trimesh", trimesh_save, requires="trimesh")
    table.add("open3d", open3d_save, requires="open3d")
    return table


def main() -> None:
    tables = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name in ("skull.obj", "igea.ply"):
            path = shared_mesh(name)
            if path is not None:
                tables.append(load_table(f"load {name}", path))
        big = grid_mesh()
        big_ply, big_obj = folder / "grid_1M.ply", folder / "grid_1M.obj"
        mf.io.save(big, big_ply)
        mf.io.save(big, big_obj)
        print(f"generated mesh: {big.n_vertices} vertices, {big.n_faces} triangles; "
              f"PLY {big_ply.stat().st_size / 1e6:.1f} MB, OBJ {big_obj.stat().st_size / 1e6:.1f} MB")
        tables.append(load_table(f"load generated {big.n_faces // 1000}k-triangle binary PLY", big_ply))
        tables.append(load_table(f"load generated {big.n_faces // 1000}k-triangle OBJ", big_obj))
        skull = shared_mesh("skull.obj")
        if skull is not None:
            skull_mesh = mf.io.load(skull)
            tables.append(save_table("save skull as OBJ", skull_mesh, folder, ".obj"))
        igea = shared_mesh("igea.ply")
        if igea is not None:
            tables.append(save_table("save igea as binary PLY", mf.io.load(igea), folder, ".ply"))
        tables.append(save_table(f"save generated {big.n_faces // 1000}k triangles as binary PLY", big, folder, ".ply"))
        tables.append(save_table(f"save generated {big.n_faces // 1000}k triangles as OBJ", big, folder, ".obj"))
        for table in tables:
            table.print()


if __name__ == "__main__":
    main()
