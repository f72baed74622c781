"""Smoothing: meshforge vs trimesh, Open3D and PyMeshLab; operator assembly; solver choices.

Run: ``python benchmarks/bench_smoothing.py [--quick]`` (needs ../shared/meshes for skull and
igea; peers that are not installed show up as rows with a note).

* **Explicit smoothing, 10 iterations** on ``skull.obj`` and ``igea.ply``: the cases run in
  alternation, round after round (:class:`harness.Interleaved`), and every library gets a fresh mesh
  object per round, built outside the timed region (trimesh and PyMeshLab smooth in place;
  meshforge's ``Mesh`` caches its edge list, so a fresh one pays for it).  One extra meshforge
  row re-uses a mesh whose edges are cached (what a second pass costs).
  Quality: volume after/before and the RMS of the vertex displacement, over the bounding-box
  diagonal (how far the smoother moved the surface).
* **Noisy sphere, 10 iterations**: icosphere(7) (327,680 faces, R = 1) with radial Gaussian
  noise of 0.25 × the mean edge length (the peer baseline's ``noisysphere``); quality: RMS
  radial error sqrt(mean (|v| − 1)²) before and after, and the volume ratio.
* **Operator assembly** on icosphere(8) (1.31M faces), and **solvers** for the implicit and
  global least-squares systems (direct SuperLU factorisation vs CG vs LSQR).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import Interleaved, Table, have, shared_mesh

import meshforge as mf
from meshforge import shapes
from meshforge.geometry import laplacian as lp
from meshforge.smoothing import (
    global_laplacian_smoothing,
    hc_laplacian,
    implicit_fairing,
    laplacian_smoothing,
    taubin,
)


def _uncached(mesh: mf.Mesh) -> mf.Mesh:
    """The same mesh with an empty cache (``copy_with`` would carry the edge list over)."""
    return mf.Mesh(mesh.vertices, mesh.face_indices, face_offsets=mesh.face_offsets)


def _trimesh(v, f):
    import trimesh

    return trimesh.Trimesh(v.copy(), f.copy(), process=False)


def _open3d(v, f):
    import open3d as o3d

    return o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v.copy()), o3d.utility.Vector3iVector(f.copy()))


def _meshset(v, f):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(v.copy(), f.copy()))
    return ms


def _vertices(result) -> np.ndarray:
    """Vertex positions of whatever a library returned."""
    if isinstance(result, mf.Mesh):
        return result.vertices
    if hasattr(result, "current_mesh"):  # pymeshlab MeshSet
        return result.current_mesh().vertex_matrix()
    return np.asarray(result.vertices)


def _volume(vertices, faces) -> float:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def explicit_tables(name: str, quick: bool) -> list[Interleaved]:
    path = shared_mesh(name)
    if path is None:
        print(f"skipped: {name} not found in ../shared/meshes")
        return []
    mesh = mf.load(path)
    v, f = np.ascontiguousarray(mesh.vertices), mesh.faces.astype(np.int64)
    f32 = mesh.faces.astype(np.int32)
    volume0, diagonal = _volume(v, f), mesh.bbox_diagonal

    def quality(result):
        out = _vertices(result)
        return {"vol after/before": _volume(out, f) / volume0,
                "RMS displacement / diag": float(np.sqrt(np.mean(np.sum((out - v) ** 2, axis=1)))) / diagonal}

    cached = _uncached(mesh)
    _ = cached.edges, cached.corner_edges
    rounds = 5 if quick else 9
    tables = []
    fresh = {"prepare": lambda: _uncached(mesh), "quality": quality}

    t = Interleaved(f"Laplacian x10 (uniform, lambda 0.5) - {name} ({mesh.n_faces} faces)", rounds)
    t.add("meshforge laplacian_smoothing", lambda m: laplacian_smoothing(m, iterations=10), **fresh)
    t.add("meshforge laplacian_smoothing (edges cached: a second pass)",
          lambda m: laplacian_smoothing(cached, iterations=10), quality=quality)
    _peer_rows(t, v, f, f32, quality, trimesh=lambda tm: _trimesh_call("filter_laplacian", tm, lamb=0.5, iterations=10,
                                                                        volume_constraint=False),
               trimesh_name="trimesh filter_laplacian (lamb .5, no volume constraint)",
               open3d=[("open3d filter_smooth_laplacian (lambda .5)",
                        lambda o: o.filter_smooth_laplacian(number_of_iterations=10, lambda_filter=0.5)),
                       ("open3d filter_smooth_simple (average with itself)",
                        lambda o: o.filter_smooth_simple(number_of_iterations=10))],
               meshlab=("pymeshlab apply_coord_laplacian_smoothing (uniform)", "apply_coord_laplacian_smoothing",
                        {"stepsmoothnum": 10, "cotangentweight": False}))
    tables.append(t)

    t = Interleaved(f"Taubin x10 (lambda 0.5, mu -0.53) - {name}", rounds)
    t.add("meshforge taubin", lambda m: taubin(m, iterations=10), **fresh)
    _peer_rows(t, v, f, f32, quality,
               trimesh=lambda tm: _trimesh_call("filter_taubin", tm, lamb=0.5, nu=0.53, iterations=20),
               trimesh_name="trimesh filter_taubin (20 half-steps)",
               open3d=[("open3d filter_smooth_taubin",
                        lambda o: o.filter_smooth_taubin(number_of_iterations=10, lambda_filter=0.5, mu=-0.53))],
               meshlab=("pymeshlab apply_coord_taubin_smoothing", "apply_coord_taubin_smoothing",
                        {"lambda_": 0.5, "mu": -0.53, "stepsmoothnum": 10}))
    tables.append(t)

    t = Interleaved(f"HC x10 - {name}", rounds)
    t.add("meshforge hc_laplacian (alpha 0.1, beta 0.5 as trimesh)",
          lambda m: hc_laplacian(m, iterations=10, alpha=0.1, beta=0.5), **fresh)
    t.add("meshforge hc_laplacian (default alpha 0, beta 0.5)", lambda m: hc_laplacian(m, iterations=10), **fresh)
    _peer_rows(t, v, f, f32, quality,
               trimesh=lambda tm: _trimesh_call("filter_humphrey", tm, alpha=0.1, beta=0.5, iterations=10),
               trimesh_name="trimesh filter_humphrey (alpha 0.1, beta 0.5)",
               meshlab=("pymeshlab apply_coord_hc_laplacian_smoothing x10 (one step per call)",
                        "apply_coord_hc_laplacian_smoothing", {}, 10))
    tables.append(t)
    return tables


def _trimesh_call(function, mesh, **options):
    import trimesh

    return getattr(trimesh.smoothing, function)(mesh, **options)


def _peer_rows(table, v, f, f32, quality, *, trimesh=None, trimesh_name="", open3d=(), meshlab=None):
    """Add the peers' rows: trimesh and PyMeshLab smooth in place (a fresh object per round),
    Open3D returns a new mesh (one object)."""
    if trimesh is not None:
        table.add(trimesh_name, trimesh, prepare=lambda: _trimesh(v, f), quality=quality, requires="trimesh")
    if open3d and have("open3d"):
        o3 = _open3d(v, f32)
        for name, call in open3d:
            table.add(name, call, prepare=lambda: o3, quality=quality, requires="open3d")
    if meshlab is not None:
        name, method, options, *times = meshlab

        def run(ms):
            for _ in range(times[0] if times else 1):
                getattr(ms, method)(**options)
            return ms

        table.add(name, run, prepare=lambda: _meshset(v, f32), quality=quality, requires="pymeshlab")


def noisy_sphere_table(quick: bool) -> Interleaved:
    sphere = shapes.icosphere(6 if quick else 7)
    rng = np.random.default_rng(0)
    sigma = 0.25 * sphere.edge_lengths.mean()
    noisy = _uncached(sphere.copy_with(
        vertices=sphere.vertices * (1 + sigma * rng.standard_normal((sphere.n_vertices, 1)))))
    v, f = np.ascontiguousarray(noisy.vertices), noisy.faces.astype(np.int64)
    f32 = noisy.faces.astype(np.int32)
    volume0 = _volume(v, f)
    rms_in = float(np.sqrt(np.mean((np.linalg.norm(v, axis=1) - 1) ** 2)))

    def quality(result):
        out = _vertices(result)
        return {"RMS radial error in": rms_in,
                "RMS radial error out": float(np.sqrt(np.mean((np.linalg.norm(out, axis=1) - 1) ** 2))),
                "vol after/before": _volume(out, f) / volume0}

    fresh = {"prepare": lambda: _uncached(noisy), "quality": quality}
    t = Interleaved(f"noisy sphere x10 iterations - icosphere ({noisy.n_faces} faces, noise 0.25 mean edge)",
                    3 if quick else 5)
    t.add("meshforge laplacian_smoothing", lambda m: laplacian_smoothing(m, iterations=10), **fresh)
    t.add("meshforge taubin", lambda m: taubin(m, iterations=10), **fresh)
    t.add("meshforge hc_laplacian", lambda m: hc_laplacian(m, iterations=10), **fresh)
    t.add("meshforge implicit_fairing (1 step)", implicit_fairing, **fresh)
    t.add("meshforge global_laplacian_smoothing", global_laplacian_smoothing, **fresh)
    t.add("trimesh filter_laplacian (lamb .5, no volume constraint)",
          lambda tm: _trimesh_call("filter_laplacian", tm, lamb=0.5, iterations=10, volume_constraint=False),
          prepare=lambda: _trimesh(v, f), quality=quality, requires="trimesh")
    t.add("trimesh filter_taubin (20 half-steps)",
          lambda tm: _trimesh_call("filter_taubin", tm, lamb=0.5, nu=0.53, iterations=20),
          prepare=lambda: _trimesh(v, f), quality=quality, requires="trimesh")
    t.add("trimesh filter_humphrey (alpha .1, beta .5)",
          lambda tm: _trimesh_call("filter_humphrey", tm, alpha=0.1, beta=0.5, iterations=10),
          prepare=lambda: _trimesh(v, f), quality=quality, requires="trimesh")
    if have("open3d"):
        o3 = _open3d(v, f32)
        t.add("open3d filter_smooth_laplacian (lambda .5)",
              lambda o: o.filter_smooth_laplacian(number_of_iterations=10, lambda_filter=0.5),
              prepare=lambda: o3, quality=quality)
        t.add("open3d filter_smooth_taubin",
              lambda o: o.filter_smooth_taubin(number_of_iterations=10, lambda_filter=0.5, mu=-0.53),
              prepare=lambda: o3, quality=quality)
    for name, method, options in (
        ("pymeshlab laplacian (uniform)", "apply_coord_laplacian_smoothing", {"stepsmoothnum": 10,
                                                                             "cotangentweight": False}),
        ("pymeshlab taubin", "apply_coord_taubin_smoothing", {"lambda_": 0.5, "mu": -0.53, "stepsmoothnum": 10}),
    ):
        t.add(name, lambda ms, method=method, options=options: getattr(ms, method)(**options) or ms,
              prepare=lambda: _meshset(v, f32), quality=quality, requires="pymeshlab")
    return t


def assembly_table(quick: bool) -> Interleaved:
    big = shapes.icosphere(7 if quick else 8)
    cached = _uncached(big)
    _ = cached.edges, cached.corner_edges
    t = Interleaved(f"operator assembly - icosphere ({big.n_faces} faces)", 3)
    t.add("Mesh.edges + corner_edges (fresh mesh)", _edges_of, prepare=lambda: _uncached(big))
    t.add("laplacian cotan (fresh mesh, with its edges)", lambda m: lp.laplacian(m, "cotan"),
          prepare=lambda: _uncached(big))
    t.add("laplacian cotan (edges cached)", lambda m: lp.laplacian(cached, "cotan"))
    t.add("laplacian uniform random-walk (edges cached)",
          lambda m: lp.laplacian(cached, "uniform", normalization="random-walk"))
    t.add("vertex_areas voronoi (mixed)", lambda m: lp.vertex_areas(cached, "voronoi"))
    if have("igl"):
        import igl

        v, f = np.ascontiguousarray(big.vertices), big.faces.astype(np.int64)
        t.add("igl.cotmatrix", lambda m: igl.cotmatrix(v, f))
        t.add("igl.massmatrix voronoi", lambda m: igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI))
    return t


def _edges_of(mesh):
    return mesh.edges, mesh.corner_edges


def solver_tables(quick: bool) -> list[Table]:
    tables = []
    for name in ("bunny.obj", "skull.obj") if quick else ("bunny.obj", "stanford-bunny.obj", "skull.obj", "igea.ply"):
        path = shared_mesh(name)
        if path is None:
            continue
        mesh = mf.load(path)
        t = Table(f"solvers - {name} ({mesh.n_vertices} vertices)", warmup=0, repeat=1)

        def details(result):
            report = result[1]
            out = {"solver": report.details.get("solver")}
            if "cg_iterations" in report.details:
                out["CG steps"] = str(report.details["cg_iterations"])
            if "lsqr_iterations" in report.details:
                out["LSQR steps"] = str(report.details["lsqr_iterations"])
            return out

        for solver in ("direct", "cg"):
            t.add(f"implicit_fairing 3 iterations, solver={solver}",
                  lambda s=solver, m=mesh: implicit_fairing(m, iterations=3, solver=s, return_report=True),
                  quality=details)
        for solver in ("direct", "cg", "lsqr"):
            t.add(f"global_laplacian_smoothing, solver={solver}",
                  lambda s=solver, m=mesh: global_laplacian_smoothing(m, solver=s, return_report=True),
                  quality=details)
        tables.append(t)
    return tables


def matvec_table() -> Interleaved | None:
    """The explicit step as a scipy CSR product against a numba loop over the same CSR rows."""
    path = shared_mesh("igea.ply")
    if path is None:
        return None
    import numba

    mesh = mf.load(path)
    from meshforge.smoothing._common import Stencil

    step = Stencil(mesh).step(0.5)
    x = np.ascontiguousarray(mesh.vertices)

    @numba.njit(nogil=True, error_model="numpy")
    def ring_step(indptr, indices, data, x, out):
        for i in range(x.shape[0]):
            a0 = a1 = a2 = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                j, w = indices[k], data[k]
                a0 += w * x[j, 0]
                a1 += w * x[j, 1]
                a2 += w * x[j, 2]
            out[i, 0], out[i, 1], out[i, 2] = a0, a1, a2

    def numba_run():
        a, b = x.copy(), np.empty_like(x)
        for _ in range(10):
            ring_step(step.indptr, step.indices, step.data, a, b)
            a, b = b, a
        return a

    numba_run()
    t = Interleaved("10 explicit steps, prebuilt operator - igea", 15)

    def scipy_run():
        y = x
        for _ in range(10):
            y = step @ y
        return y

    t.add("scipy CSR @ (V, 3)", lambda _: scipy_run())
    t.add("numba loop over the CSR rings", lambda _: numba_run())
    return t


def accuracy_table(levels=(5,), iterations=(0, 1, 5, 10, 20, 50)) -> None:
    """RMS radial error (and volume ratio) vs iterations on unit spheres with 1%-of-radius radial noise."""
    from meshforge.smoothing import METHODS

    for level in levels:
        sphere = shapes.icosphere(level)
        rng = np.random.default_rng(7)
        noisy = sphere.copy_with(vertices=sphere.vertices * (1 + 0.01 * rng.standard_normal((sphere.n_vertices, 1))))

        def rms(mesh):
            return float(np.sqrt(np.mean((np.linalg.norm(mesh.vertices, axis=1) - 1) ** 2)))

        print(f"\n**RMS radial error / R vs iterations - icosphere({level}), {sphere.n_vertices} vertices, "
              f"radial noise 1% R (volume ratio after 50 in the last column)**\n")
        print("| method (defaults) | " + " | ".join(str(k) for k in iterations) + " | volume after 50 |")
        print("|---|" + "---|" * (len(iterations) + 1))
        for name, function in METHODS.items():
            cells, volume = [], None
            for k in iterations:
                if name == "global":
                    out, report = function(noisy, return_report=True) if k else (noisy, None)
                else:
                    out, report = function(noisy, iterations=k, return_report=True)
                cells.append(f"{rms(out):.2e}" if (name != "global" or k in (0, 1)) else "")
                volume = report.volume_ratio if report is not None else volume
            print(f"| {name} | " + " | ".join(cells) + f" | {volume:.4f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller meshes and fewer repeats")
    parser.add_argument("--accuracy", action="store_true", help="only the RMS-vs-iterations tables")
    args = parser.parse_args()
    if args.accuracy:
        accuracy_table(levels=(4, 5))
        return
    laplacian_smoothing(shapes.icosphere(2))   # compile the kernels outside the tables
    tables = []
    for name in ("skull.obj", "igea.ply"):
        tables += explicit_tables(name, args.quick)
    tables.append(noisy_sphere_table(args.quick))
    tables.append(assembly_table(args.quick))
    matvec = matvec_table()
    if matvec is not None:
        tables.append(matvec)
    tables += solver_tables(args.quick)
    for table in tables:
        table.print()


if __name__ == "__main__":
    main()
