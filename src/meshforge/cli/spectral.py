"""Spectral filtering on the manifold harmonics: low-pass reconstruction or band enhancement.

Computes the first K eigenpairs of the cotangent Laplacian with the lumped mass matrix
(−L φ = λ M φ, Vallet & Lévy 2008) and filters the vertex coordinates in that basis:

  low-pass  keep the first K modes only: Karni & Gotsman's (2000) spectral compression,
            reconstructed (K = the vertex count reproduces the mesh)
  enhance   scale the coefficients of the modes FIRST..LAST (default K/4..K−1) by --gain
            (default 2) and keep everything else: detail exaggeration

Meshes above 2,000 vertices use shift-invert Lanczos, which finds at most half the vertex
count in modes; smaller meshes are solved densely (any K).  Polygon faces are triangulated
for the operator only.  See docs/spectral.md.

Examples:
  meshforge spectral bunny.obj -o bunny_50.obj --modes 50
  meshforge spectral bunny.obj -o bunny_sharp.obj --modes 200 --filter enhance --band 20 199 --gain 2
  meshforge spectral scan.ply -o scan_kg.ply --modes 100 --weights uniform --json
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ..errors import ParameterError
from ._common import (Advance, Report, Ticked, add_ascii_flag, add_input, add_json_flag, add_output, run_step,
                      with_report, with_ticks)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "spectral"
HELP = "spectral low-pass (compression) or band enhancement on the manifold harmonics"
FILTERS = ("low-pass", "enhance")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--modes", type=int, metavar="K", required=True,
                        help="number of eigenpairs (manifold harmonics) to compute and filter with")
    parser.add_argument("--filter", choices=FILTERS, default="low-pass",
                        help="low-pass: reconstruct from the first K modes (default); "
                             "enhance: scale the modes of --band by --gain")
    parser.add_argument("--band", type=int, nargs=2, metavar=("FIRST", "LAST"),
                        help="enhance: the modes to scale, 0-based and inclusive (default K/4 to K-1)")
    parser.add_argument("--gain", type=float, metavar="G",
                        help="enhance: factor of the band's coefficients (default 2; 1 changes nothing)")
    parser.add_argument("--weights", choices=("cotan", "uniform"), default="cotan",
                        help="cotan: Laplace-Beltrami with a mass matrix (default); "
                             "uniform: the graph Laplacian of the connectivity (Karni & Gotsman)")
    parser.add_argument("--mass", choices=("voronoi", "barycentric"), default="voronoi",
                        help="lumped mass of the cotan operator: mixed Voronoi areas (default) or a third of "
                             "each triangle per corner")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)
    return run_step(args, operation, description=f"spectral {args.filter}", total=operation.iterations,
                    summary=lambda mesh, out, record: (
                        f"{args.filter} on {record['modes']} modes ({record['method']}) of {mesh.n_vertices} "
                        f"vertices, relative change {record['error']:.3g} in {record['seconds']:.3f} s"))


def prepare(args: argparse.Namespace) -> Ticked:
    """The options as ``operation(mesh, advance=None) -> (mesh, record)``, checked before any mesh is read."""
    from ..errors import check_real

    if args.modes < 1:
        raise ParameterError(f"--modes must be a positive integer, got {args.modes}")
    if args.filter != "enhance":
        for flag, value in (("--band", args.band), ("--gain", args.gain)):
            if value is not None:
                raise ParameterError(f"{flag} applies only to --filter enhance")
    gain = 2.0 if args.gain is None else check_real("--gain", args.gain, minimum=-1e3, maximum=1e3)
    if args.band is not None and not 0 <= args.band[0] <= args.band[1] < args.modes:
        raise ParameterError(f"--band must be FIRST LAST with 0 <= FIRST <= LAST < --modes ({args.modes}), "
                             f"got {args.band[0]} {args.band[1]}")

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        from ..filters import spectral_sharpen
        from ..spectral import low_pass, manifold_harmonics

        tick = advance or (lambda name=None: None)
        start = time.perf_counter()
        harmonics = manifold_harmonics(mesh, modes=args.modes, weights=args.weights, mass=args.mass)
        tick("eigenpairs")
        if args.filter == "low-pass":
            result, report = with_report(low_pass(mesh, modes=args.modes, harmonics=harmonics, return_report=True))
        else:
            result, report = with_report(spectral_sharpen(
                mesh, band=None if args.band is None else tuple(args.band), gain=gain, harmonics=harmonics,
                return_report=True))
        tick("filter")
        record = {"filter": args.filter, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
                  "seconds": round(time.perf_counter() - start, 6),
                  **{k: v for k, v in report.to_dict().items() if k not in ("filter", "seconds")},
                  "eigen_seconds": round(harmonics.seconds, 6), "weights": args.weights,
                  "mass": harmonics.mass, "eigenvalues": [float(v) for v in harmonics.eigenvalues]}
        return result, record

    return with_ticks(operation, 2)
