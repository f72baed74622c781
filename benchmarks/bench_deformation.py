"""Deformation: meshforge's ARAP and Laplacian editing against libigl, first solve vs reused solve.

Run: ``python benchmarks/bench_deformation.py [--quick]`` (needs ../shared/meshes; ``--quick``
skips stanford-bunny.obj; libigl rows need ``pip install libigl``).

The same problem on ``bunny.obj`` (3,301 V) and ``stanford-bunny.obj`` (35,947 V): handles =
the vertices in the top 7% of the height (y), moved by 0.1 × the bounding-box diagonal along x;
anchors = the bottom 10%; hard constraints, cotan weights.  Vertices no face uses are dropped
first (stanford-bunny.obj has 1,113: libigl's factorisation fails on their empty rows).

* **ARAP Deformer, first solve and a drag** (the interactive use): the first solve is the set-up
  (cotan weights, stiffness matrix, its factorisation) plus a cold solve to the relative energy
  tolerance; then the handles are dragged on by 0.2% of the diagonal per frame, each frame a
  warm-started solve to the same tolerance on the reused factorisation.  CPU seconds; the ratio
  first / median frame is the "second solve" figure.  Quality: the first answer and the last
  frame against cold solves run until E stops falling.
* **ARAP, 10 iterations**, spokes-and-rims energy (libigl's default on triangles): "first" =
  building the problem (factorisation) and solving, "reused" = one more solve with the problem
  already factorised (meshforge's :class:`~meshforge.deformation.Deformer`, libigl's
  ``ARAPData`` after ``arap_precomputation``).  Both start from the rest pose with the handles
  placed (meshforge's first solve from the harmonic edit, its reused solve from the previous
  result, as interactive tools do).  Quality: the distance to libigl's own 10-iteration result
  and to a converged (300-iteration) meshforge result, over the diagonal.  On bunny.obj both
  are then run for 500 iterations and compared (each energy).
* **Linear editing (one solve)**: meshforge's LSE (3n coupled unknowns) and naive editor (n
  unknowns, three right-hand sides), first and reused; libigl's ``harmonic(V, F, b, bc, 2)``
  (biharmonic deformation, the linear variational editor libigl offers; it factorises on
  every call) as the peer for one linear solve.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import Table, shared_triangles

from meshforge.deformation import Deformer


def referenced(mesh):
    """The mesh without vertices no face uses (stanford-bunny.obj has 1,113; libigl's ARAP
    factorisation fails on their empty rows, meshforge holds them fixed): the same input for both."""
    import meshforge as mf

    used = np.unique(mesh.faces)
    remap = np.full(mesh.n_vertices, -1)
    remap[used] = np.arange(len(used))
    return mf.Mesh(mesh.vertices[used], remap[mesh.faces])


def problem(mesh):
    y = mesh.vertices[:, 1]
    handles = np.flatnonzero(y > np.quantile(y, 0.93))
    anchors = np.flatnonzero(y < np.quantile(y, 0.10))
    targets = mesh.vertices[handles] + (0.1 * mesh.bbox_diagonal, 0.0, 0.0)
    return handles, anchors, targets


def libigl_problem(mesh, handles, anchors, targets):
    """libigl's inputs for the same problem: V, F (int64), the constrained ids b (anchors, then
    handles), their positions bc, and the start U₀ = V with the constrained vertices placed."""
    v, f = np.array(mesh.vertices), np.array(mesh.faces, dtype=np.int64)
    b = np.concatenate([anchors, handles]).astype(np.int32)
    bc = np.concatenate([v[anchors], targets])
    start = v.copy()
    start[b] = bc
    return v, f, b, bc, start


def arap_table(name, mesh, repeat):
    import igl

    handles, anchors, targets = problem(mesh)
    v, f, b, bc, start = libigl_problem(mesh, handles, anchors, targets)

    def igl_data():
        data = igl.ARAPData()
        data.energy = igl.ARAP_ENERGY_TYPE_SPOKES_AND_RIMS
        data.max_iter = 10
        igl.arap_precomputation(v, f, 3, b, data)
        return data

    def ours():
        return Deformer(mesh, handles=handles, anchors=anchors, method="arap", iterations=10, tolerance=0)

    reused_deformer, reused_data = ours(), igl_data()
    reused_deformer.deform(targets)
    reference = igl.arap_solve(bc, reused_data, start)
    converged = Deformer(mesh, handles=handles, anchors=anchors, method="arap", iterations=300,
                         tolerance=1e-12).deform(targets).vertices
    diagonal = mesh.bbox_diagonal

    def quality(result):
        x = result.vertices if hasattr(result, "vertices") else result
        return {"max |x − libigl| / diag": float(np.linalg.norm(x - reference, axis=1).max() / diagonal),
                "max |x − converged| / diag": float(np.linalg.norm(x - converged, axis=1).max() / diagonal)}

    table = Table(f"ARAP, 10 iterations, {name} ({mesh.n_vertices:,} V, {len(handles)} handles, "
                  f"{len(anchors)} anchors)", repeat=repeat)
    table.add("meshforge first (Deformer + deform)", lambda: ours().deform(targets), quality=quality)
    table.add("meshforge reused (deform)", lambda: reused_deformer.deform(targets), quality=quality)
    table.add("libigl first (arap_precomputation + arap_solve)", lambda: igl.arap_solve(bc, igl_data(), start),
              quality=quality, requires="igl")
    table.add("libigl reused (arap_solve)", lambda: igl.arap_solve(bc, reused_data, start), quality=quality,
              requires="igl")
    return table.print()


def converged(mesh, handles, anchors, targets):
    """The ARAP answer (positions, energy) run to convergence from a cold start: Anderson-accelerated
    iterations until E stops falling (tolerance 0), at most 3000."""
    result, report = Deformer(mesh, handles=handles, anchors=anchors, method="arap", iterations=3000,
                              tolerance=0.0).deform(targets, return_report=True)
    return result.vertices, report.energies[-1]


def drag_table(name, mesh, *, step=0.002, frames=8, rounds=3, tolerance=1e-6, check_every_frame=True):
    """A Deformer as an interactive tool uses it: the first solve places the handles 0.1 × diag away
    (set-up + a cold solve to ``tolerance``), then the handles are dragged on by ``step`` × diag per
    frame along x (each frame warm-started).  CPU seconds (process time); each round's ratio is its
    first solve over its median frame, the table gives the median over ``rounds`` drags.
    Distances over the diagonal to converged answers: the first target and every frame
    (``check_every_frame``) or the last frame only (a fine mesh's converged solves take minutes)."""
    import time

    handles, anchors, targets = problem(mesh)
    diagonal = mesh.bbox_diagonal
    frame_targets = [targets + (k * step * diagonal, 0.0, 0.0) for k in range(1, frames + 1)]
    setups, firsts, frame_times, iterations, first_iterations, ratios, mean_ratios = [], [], [], [], [], [], []
    Deformer(mesh, handles=handles, anchors=anchors, method="arap", iterations=3000,
             tolerance=tolerance).deform(targets)          # untimed: the kernels loaded (or compiled) once
    for _ in range(rounds):
        started = time.process_time()
        deformer = Deformer(mesh, handles=handles, anchors=anchors, method="arap", iterations=3000,
                            tolerance=tolerance)
        built = time.process_time()
        first, report = deformer.deform(targets, return_report=True)
        done = time.process_time()
        first_energy = report.energies[-1]
        setups.append(built - started)
        firsts.append(done - started)
        first_iterations.append(report.iterations)
        this_round, results, energies = [], [], []
        for target in frame_targets:
            started = time.process_time()
            last, report = deformer.deform(target, return_report=True)
            this_round.append(time.process_time() - started)
            iterations.append(report.iterations)
            results.append(last.vertices)
            energies.append(report.energies[-1])
        frame_times += this_round
        ratios.append(firsts[-1] / float(np.median(this_round)))
        mean_ratios.append(firsts[-1] / float(np.mean(this_round)))
    reference, reference_energy = converged(mesh, handles, anchors, targets)
    first_error = np.linalg.norm(first.vertices - reference, axis=1).max()
    first_gap = first_energy / reference_energy - 1.0
    checked = range(frames) if check_every_frame else [frames - 1]
    frame_errors, frame_gaps = [], []
    for k in checked:
        reference, reference_energy = converged(mesh, handles, anchors, frame_targets[k])
        frame_errors.append(np.linalg.norm(results[k] - reference, axis=1).max())
        frame_gaps.append(energies[k] / reference_energy - 1.0)
    which = "worst frame" if check_every_frame else "last frame"
    first_time, frame_time = float(np.median(firsts)), float(np.median(frame_times))
    print(f"\n**ARAP Deformer, first solve and a drag, {name} ({mesh.n_vertices:,} V): tolerance {tolerance:g}, "
          f"{frames} frames of {step:g} × diag, CPU s, {rounds} drags**\n")
    print("| solve | CPU (median) | iterations (median) | max ‖x − converged‖ / diag | E / E_converged − 1 |")
    print("|---|---|---|---|---|")
    print(f"| first: set-up (weights, factorisation) | {np.median(setups):.3f} s | | | |")
    print(f"| first: set-up + cold solve | {first_time:.3f} s | {int(np.median(first_iterations))} | "
          f"{first_error / diagonal:.1e} | {first_gap:.1e} |")
    print(f"| drag frame (warm, reused factorisation) | {frame_time:.4f} s | {int(np.median(iterations))} | "
          f"{max(frame_errors) / diagonal:.1e} ({which}), {np.median(frame_errors) / diagonal:.1e} (median) | "
          f"{max(frame_gaps):.1e} ({which}) |")
    print(f"\nfirst solve over a drag frame: **{np.median(ratios):.1f}x** (median frame; rounds: "
          f"{', '.join(f'{r:.1f}' for r in ratios)}), {np.median(mean_ratios):.1f}x over the mean frame; "
          f"frame iterations {iterations[:frames]}")
    return float(np.median(ratios))


def converged_agreement(name, mesh, iterations=500):
    """Both ARAP implementations run to convergence from their own starts: the largest distance
    between their results over the diagonal, for each energy."""
    import igl

    handles, anchors, targets = problem(mesh)
    v, f, b, bc, start = libigl_problem(mesh, handles, anchors, targets)
    print(f"\n**ARAP at convergence ({iterations} iterations), {name}**\n")
    print("| energy | max ‖meshforge − libigl‖ / diag | meshforge energy, first → last |")
    print("|---|---|---|")
    for energy, kind in (("spokes", igl.ARAP_ENERGY_TYPE_SPOKES),
                         ("spokes-and-rims", igl.ARAP_ENERGY_TYPE_SPOKES_AND_RIMS)):
        data = igl.ARAPData()
        data.energy = kind
        data.max_iter = iterations
        igl.arap_precomputation(v, f, 3, b, data)
        reference = igl.arap_solve(bc, data, start)
        ours, report = Deformer(mesh, handles=handles, anchors=anchors, method="arap", energy=energy,
                                iterations=iterations, tolerance=0).deform(targets, return_report=True)
        gap = np.linalg.norm(ours.vertices - reference, axis=1).max() / mesh.bbox_diagonal
        print(f"| {energy} | {gap:.2e} | {report.energies[0]:.5g} → {report.energies[-1]:.5g} |")


def linear_table(name, mesh, repeat):
    import igl

    handles, anchors, targets = problem(mesh)
    v, f = np.array(mesh.vertices), np.array(mesh.faces, dtype=np.int64)
    b = np.concatenate([anchors, handles]).astype(np.int64)
    bc = np.concatenate([v[anchors], targets])
    deformers = {m: Deformer(mesh, handles=handles, anchors=anchors, method=m) for m in ("lse", "naive")}
    table = Table(f"Linear editing, one solve, {name} ({mesh.n_vertices:,} V)", warmup=0 if repeat == 1 else 1,
                  repeat=repeat)
    for method in ("lse", "naive"):
        table.add(f"meshforge {method} first (Deformer + deform)",
                  lambda m=method: Deformer(mesh, handles=handles, anchors=anchors, method=m).deform(targets))
        table.add(f"meshforge {method} reused (deform)", lambda m=method: deformers[m].deform(targets))
    table.add("libigl harmonic k=2 (biharmonic, factorises per call)", lambda: igl.harmonic(v, f, b, bc, 2),
              requires="igl")
    return table.print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="bunny.obj only")
    args = parser.parse_args()
    names = ["bunny.obj"] if args.quick else ["bunny.obj", "stanford-bunny.obj"]
    for name in names:
        mesh = shared_triangles(name)
        if mesh is None:
            continue
        mesh = referenced(mesh)
        big = mesh.n_vertices > 10_000
        drag_table(name, mesh, rounds=1 if big else 5, check_every_frame=not big)
        arap_table(name, mesh, repeat=5)
        if not big:
            converged_agreement(name, mesh)
        linear_table(name, mesh, repeat=1 if big else 3)


if __name__ == "__main__":
    main()
