"""Spectral: the k smallest eigenpairs of −L φ = λ M φ, meshforge against scipy and robust-laplacian.

Run: ``python benchmarks/bench_spectral.py [--quick] [--modes 50 100 200]`` (needs ../shared/meshes
for bunny.obj and stanford-bunny.obj; robust-laplacian is a peer of the [bench] extra).

Rows, on the same operator (meshforge's unclamped cotan stiffness and mixed Voronoi mass) unless
said otherwise, all from the same M-orthonormal problem:

* **meshforge** ``manifold_harmonics``: shift-invert Lanczos about σ = −0.01·4π/area with the
  shifted matrix factorised once (SuperLU, symmetric mode), then Rayleigh-Ritz (M-orthonormal);
* **scipy eigsh, plain**: ARPACK's Lanczos on the pencil without shift-invert (``which="SM"``,
  M⁻¹ applied by scipy): what one writes without knowing the trick;
* **scipy eigsh, shift-invert**: scipy's own shift-invert (``sigma``, its default SuperLU);
* **robust-laplacian + eigsh**: N. Sharp, K. Crane, "A Laplacian for nonmanifold triangle
  meshes" (SGP 2020): its intrinsic-Delaunay Laplacian and barycentric mass, then scipy's
  shift-invert at σ = 1e-8 as its README does (a different operator: its eigenvalues differ
  where the mesh is not Delaunay).

Quality: the largest relative eigenvalue difference to meshforge's (|λ − λ_mf| / λ_mf,k) and
the M-orthonormality error max |ΦᵀMΦ − I| of each row's vectors.  Both meshes are compacted to
the vertices that faces use (stanford-bunny.obj has 1,113 unreferenced vertices, which a peer's
mass matrix would make singular).  The cases run in alternation, round after round, after an
untimed round that also measures the quality (``harness.Interleaved``; 3 timed
rounds on bunny.obj, 1 on stanford-bunny.obj, where the plain run is measured at the first k
only: it does not converge there); "converged" counts the eigenpairs a run returned.  The machine is shared, so
quote the ratio column, and run with ``OPENBLAS_NUM_THREADS=1``: ARPACK's dense steps on a
loaded 2-core machine were 3–10x slower (and erratic) with OpenBLAS's default threads.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import Interleaved, Table, have, shared_triangles

import meshforge as mf
from meshforge.spectral import manifold_harmonics, spectral_operators


PLAIN_RESTARTS = 300
"""Restarts allowed to the plain Lanczos run (it converges slowly at the small end of the spectrum;
a row that did not converge within them says so)."""


def compacted(mesh: mf.Mesh) -> mf.Mesh:
    """The mesh on the vertices its faces use."""
    used, faces = np.unique(mesh.faces, return_inverse=True)
    return mf.Mesh(mesh.vertices[used], faces.reshape(mesh.faces.shape))


def orthonormality(vectors: np.ndarray, areas: np.ndarray) -> float:
    gram = vectors.T @ (vectors * areas[:, None])
    return float(np.abs(gram - np.eye(gram.shape[0])).max())


def eigenpair_table(name: str, mesh: mf.Mesh, k: int, *, rounds: int, plain: bool = True):
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    stiffness, areas = spectral_operators(mesh)
    M = sp.diags_array(areas, format="csc")
    A = stiffness.tocsc()
    reference = {}

    def ours(_):
        return manifold_harmonics(mesh, modes=k)

    def keep(result):
        reference["values"] = result.eigenvalues
        return {"max rel. Δλ": 0.0, "orthonormality": orthonormality(result.basis, result.areas), "converged": k}

    def against(result, mass=None):
        values, vectors = result[0], result[1]
        mass = areas if mass is None else mass
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
        ours = reference["values"][:len(values)]
        return {"max rel. Δλ": float(np.abs(values - ours).max() / reference["values"][-1]),
                "orthonormality": orthonormality(vectors, mass), "converged": len(values)}

    def plain_lanczos(_):
        try:
            return spla.eigsh(A, k=k, M=M, which="SM", maxiter=PLAIN_RESTARTS, tol=1e-10)
        except spla.ArpackNoConvergence as error:   # the row shows the time spent and what converged
            return error.eigenvalues, error.eigenvectors

    sigma = -0.01 * 4 * np.pi / areas.sum()

    def scipy_shift_invert(_):
        return spla.eigsh(A, k=k, M=M, sigma=sigma, which="LM")

    def robust(_):
        import robust_laplacian

        L, mass = robust_laplacian.mesh_laplacian(np.asarray(mesh.vertices), np.asarray(mesh.faces))
        values, vectors = spla.eigsh(L, k=k, M=mass, sigma=1e-8, which="LM")
        return values, vectors, mass.diagonal()

    table = Interleaved(f"{k} eigenpairs on {name} ({mesh.n_vertices:,} vertices)", rounds=rounds)
    table.add("meshforge manifold_harmonics", ours, quality=keep)
    table.add("scipy eigsh, shift-invert (sigma)", scipy_shift_invert, quality=against)
    if plain:
        table.add(f"scipy eigsh, plain (which='SM', {PLAIN_RESTARTS} restarts)", plain_lanczos, quality=against)
    table.add("robust-laplacian + eigsh (sigma=1e-8)", robust, quality=lambda r: against(r, r[2]),
              requires="robust_laplacian")
    return table


def operator_table(name: str, mesh: mf.Mesh) -> Table:
    table = Table(f"operator assembly on {name} ({mesh.n_vertices:,} vertices)", warmup=1, repeat=5)
    table.add("meshforge spectral_operators (cotan, Voronoi mass)",
              lambda: spectral_operators(mf.Mesh(mesh.vertices, mesh.faces)))
    table.add("robust-laplacian mesh_laplacian",
              lambda: __import__("robust_laplacian").mesh_laplacian(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
              requires="robust_laplacian")
    if have("igl"):
        import igl

        V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int64)
        table.add("libigl cotmatrix + massmatrix (Voronoi)",
                  lambda: (igl.cotmatrix(V, F), igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)))
    return table


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="bunny.obj only, k = 50")
    parser.add_argument("--modes", type=int, nargs="+", default=[50, 100, 200])
    parser.add_argument("--meshes", nargs="+", default=["bunny.obj", "stanford-bunny.obj"])
    args = parser.parse_args(argv)
    meshes = ["bunny.obj"] if args.quick else args.meshes
    modes = [50] if args.quick else args.modes
    started = time.perf_counter()
    for name in meshes:
        mesh = shared_triangles(name)
        if mesh is None:
            continue
        mesh = compacted(mesh)
        operator_table(name, mesh).print()
        large = mesh.n_vertices > 10_000
        for k in modes:
            # the plain run does not converge on the large mesh even at k = 50: measured once there
            eigenpair_table(name, mesh, k, rounds=1 if large else 3, plain=not large or k == modes[0]).print()
    print(f"\n(total {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
