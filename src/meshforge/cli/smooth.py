"""Smooth a mesh: Laplacian, Taubin, tangential, HC, push-back, implicit, global least squares, bilateral.

Boundary vertices stay fixed unless --boundary smooth (whole 1-ring) or along (along the
boundary curve).  Options that a method does not use are refused.  Defaults (see
docs/smoothing.md): laplacian λ 0.5; taubin λ 0.5, μ −0.53 (MeshLab's pair); hc α 0, β 0.5
(Vollmer et al. 1999); implicit time step 10 (scale-free), cotan weights; global barycenter
weight 0.1 and anchor weight 5 (Ji et al. 2005); bilateral 3 iterations, σ_c the mean edge length.

Examples:
  meshforge smooth scan.ply -o scan_taubin.ply --method taubin --iterations 20
  meshforge smooth scan.ply -o scan_hc.ply --method hc --weights inverse-length --json
  meshforge smooth part.obj -o part_fair.obj --method implicit --time-step 5 --boundary along
  meshforge smooth part.obj -o part_ls.obj --method global --barycenter-weight 0.03
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ..errors import ParameterError
from ._common import (Advance, Report, Ticked, add_ascii_flag, add_input, add_json_flag, add_output,
                      deprecation_notice, run_step, volume_change, with_report, with_ticks)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "smooth"
HELP = "smooth a mesh (laplacian, taubin, tangential, hc, pushback, implicit, global, bilateral)"

_OPTIONS = {  # argparse destination -> (flag, keyword of the smoothing functions)
    "iterations": ("--iterations", "iterations"),
    "lam": ("--lambda", "lam"),
    "mu": ("--mu", "mu"),
    "alpha": ("--alpha", "alpha"),
    "beta": ("--beta", "beta"),
    "anchor_weight": ("--anchor-weight", "anchor_weight"),
    "barycenter_weight": ("--barycenter-weight", "barycenter_weight"),
    "time_step": ("--time-step", "time_step"),
    "weights": ("--weights", "weights"),
    "sigma": ("--sigma", "sigma"),
    "sigma_c": ("--sigma-c", "sigma_c"),
    "sigma_s": ("--sigma-s", "sigma_s"),
    "boundary": ("--boundary", "boundary"),
}

_RENAMED = {  # method -> {old destination: new destination}: old meanings kept for one release
    "global": {"alpha": "anchor_weight", "beta": "barycenter_weight"},
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..geometry.laplacian import WEIGHTS
    from ..smoothing import BOUNDARY_MODES, METHODS

    add_input(parser)
    add_output(parser)
    parser.add_argument("--method", choices=list(METHODS), default="taubin", help="smoothing method (default taubin)")
    parser.add_argument("--weights", choices=WEIGHTS,
                        help="edge weights of the Laplacian (default: uniform; cotan for implicit; not for bilateral)")
    parser.add_argument("--iterations", type=int, metavar="N", help="number of iterations (not for global)")
    parser.add_argument("--lambda", dest="lam", type=float, metavar="L",
                        help="step λ (laplacian, taubin, tangential, pushback)")
    parser.add_argument("--mu", type=float, metavar="M", help="Taubin's second step μ < −λ (taubin)")
    parser.add_argument("--alpha", type=float, metavar="A",
                        help="hc: α, the weight of the original points in the push-back (Vollmer et al. 1999); "
                             "pushback: the share of the Laplacian step")
    parser.add_argument("--beta", type=float, metavar="B", help="hc: β, the weight of the point's own difference")
    parser.add_argument("--anchor-weight", dest="anchor_weight", type=float, metavar="W",
                        help="global: weight of the anchor rows (Ji et al. 2005's α; before 0.2: --alpha)")
    parser.add_argument("--barycenter-weight", dest="barycenter_weight", type=float, metavar="W",
                        help="global: weight of the face-barycenter rows (Ji et al. 2005's β; before 0.2: --beta)")
    parser.add_argument("--time-step", dest="time_step", type=float, metavar="T",
                        help="implicit: scale-free time step (in units of h² ≈ ℓ²/4, ℓ the mean edge length)")
    parser.add_argument("--sigma", type=float, metavar="S", help="width of the gaussian edge weights (length units)")
    parser.add_argument("--sigma-c", dest="sigma_c", type=float, metavar="S",
                        help="bilateral: closeness width (length units; default the mean edge length)")
    parser.add_argument("--sigma-s", dest="sigma_s", type=float, metavar="S",
                        help="bilateral: similarity width (length units)")
    parser.add_argument("--boundary", choices=BOUNDARY_MODES,
                        help="boundary vertices: fixed (default), smooth (whole 1-ring) or along (the boundary curve)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)  # every option checked before the mesh is read

    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        return (f"{args.method} x{record['iterations']} on {mesh.n_vertices} vertices "
                f"({record['moved_vertices']} moved{volume_change(record)}) in {record['seconds']:.3f} s")

    return run_step(args, operation, description=f"smoothing ({args.method})", total=operation.iterations,
                    summary=summary)


def prepare(args: argparse.Namespace) -> Ticked:
    """The options as one operation ``(mesh, advance=None) -> (smoothed mesh, record)``, checked here
    (before any mesh is read); the command and pipeline steps (:mod:`meshforge.pipeline`) both run it.
    ``operation.iterations`` is the number of progress ticks it makes."""
    import inspect

    from ..smoothing import METHODS

    function = METHODS[args.method]
    accepted = inspect.signature(function).parameters
    for old, new in _RENAMED.get(args.method, {}).items():
        if getattr(args, old) is not None and old not in accepted:
            if getattr(args, new) is not None:
                raise ParameterError(f"give {_OPTIONS[new][0]} only ({_OPTIONS[old][0]} is its deprecated name "
                                     f"for --method {args.method})")
            deprecation_notice("meshforge smooth", f"{_OPTIONS[old][0]} with --method {args.method}", _OPTIONS[new][0])
            setattr(args, new, getattr(args, old))
            setattr(args, old, None)
    options = {}
    for dest, (flag, keyword) in _OPTIONS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        if keyword not in accepted:
            raise ParameterError(f"{flag} does not apply to --method {args.method}")
        options[keyword] = value

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        call = dict(options)
        if advance is not None and "callback" in accepted:
            call["callback"] = lambda i: advance(f"iteration {i}")
        start = time.perf_counter()
        result, report = with_report(function(mesh, return_report=True, **call))
        seconds = time.perf_counter() - start
        return result, {
            "method": args.method,
            "vertices": mesh.n_vertices,
            "faces": mesh.n_faces,
            "seconds": round(seconds, 6),
            **{k: v for k, v in report.to_dict().items() if k not in ("method", "seconds")},
        }

    return with_ticks(operation, options.get("iterations",
                                       accepted["iterations"].default if "iterations" in accepted else 1))
