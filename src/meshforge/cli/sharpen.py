"""Sharpen a mesh by unsharp masking: x' = x + S·(x − smooth(x)).

The smoother is any of `meshforge smooth`'s methods (default one Laplacian step, λ 0.5); its
residual x − smooth(x) is the mesh's detail, added back --strength times.  With one Laplacian
step this is x + S·λ·K x, the inverse of smoothing to first order.  Boundary vertices stay
fixed unless --boundary smooth or along.  For enhancement of chosen frequency bands use
`meshforge spectral --filter enhance`.  See docs/spectral.md.

Examples:
  meshforge sharpen part.obj -o part_sharp.obj --strength 1.5
  meshforge sharpen scan.ply -o scan_sharp.ply --method taubin --iterations 5 --json
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any, cast

from ..errors import ParameterError
from ._common import (Advance, Report, Ticked, add_ascii_flag, add_input, add_json_flag, add_output, run_step,
                      volume_change, with_report, with_ticks)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "sharpen"
HELP = "sharpen a mesh by unsharp masking on a smoother (x + S·(x − smooth(x)))"

_OPTIONS = {  # argparse destination -> (flag, keyword of the smoothing functions), as `meshforge smooth`
    "lam": ("--lambda", "lam"),
    "mu": ("--mu", "mu"),
    "alpha": ("--alpha", "alpha"),
    "beta": ("--beta", "beta"),
    "time_step": ("--time-step", "time_step"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..geometry.laplacian import WEIGHTS
    from ..smoothing import BOUNDARY_MODES, METHODS

    add_input(parser)
    add_output(parser)
    parser.add_argument("--strength", type=float, default=1.0, metavar="S",
                        help="how many times the smoother's residual is added back (default 1; 0 changes nothing)")
    parser.add_argument("--method", choices=list(METHODS), default="laplacian",
                        help="the smoother whose residual is the detail (default laplacian)")
    parser.add_argument("--iterations", type=int, default=1, metavar="N",
                        help="iterations of the smoother: more gives coarser detail (default 1)")
    parser.add_argument("--weights", choices=WEIGHTS, default="uniform",
                        help="edge weights of the smoother's Laplacian (default uniform; not for bilateral)")
    parser.add_argument("--lambda", dest="lam", type=float, metavar="L",
                        help="the smoother's step λ (laplacian default 0.5, taubin, tangential, pushback)")
    parser.add_argument("--mu", type=float, metavar="M", help="Taubin's second step μ < −λ (taubin)")
    parser.add_argument("--alpha", type=float, metavar="A", help="hc: α; pushback: the share of the Laplacian step")
    parser.add_argument("--beta", type=float, metavar="B", help="hc: β")
    parser.add_argument("--time-step", dest="time_step", type=float, metavar="T", help="implicit: the time step")
    parser.add_argument("--boundary", choices=BOUNDARY_MODES, default="fixed",
                        help="boundary vertices: fixed (default), smooth (whole 1-ring) or along (the boundary curve)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)

    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        return (f"unsharp masking x{record['strength']:g} on {args.method} x{record['iterations']} "
                f"({record['moved_vertices']} moved{volume_change(record)}) in {record['seconds']:.3f} s")

    return run_step(args, operation, description=f"sharpening ({args.method})", total=operation.iterations,
                    summary=summary)


def prepare(args: argparse.Namespace) -> Ticked:
    """The options as ``operation(mesh, advance=None) -> (mesh, record)``, checked before any mesh is read."""
    import inspect

    from ..errors import check_real
    from ..smoothing import METHODS

    check_real("--strength", args.strength, minimum=0.0, maximum=1e3)
    if args.iterations < 0:
        raise ParameterError(f"--iterations must be a non-negative integer, got {args.iterations}")
    accepted = inspect.signature(METHODS[args.method]).parameters
    options = {}
    for dest, (flag, keyword) in _OPTIONS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        if keyword not in accepted:
            raise ParameterError(f"{flag} does not apply to --method {args.method}")
        options[keyword] = value

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        from ..filters import sharpen

        callback = None if advance is None else (lambda i: advance(f"iteration {i}"))
        start = time.perf_counter()
        result, report = with_report(sharpen(mesh, strength=args.strength, method=args.method,
                                             iterations=args.iterations, weights=args.weights, boundary=args.boundary,
                                             callback=callback, return_report=True, **options))
        record = report.to_dict()
        details = cast(dict[str, Any], record.pop("details"))  # to_dict() is typed dict[str, object]
        return result, {"method": args.method, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
                        "seconds": round(time.perf_counter() - start, 6),
                        **{k: v for k, v in record.items() if k not in ("method", "seconds")},
                        "strength": details.pop("strength"), "smoothing": details}

    return with_ticks(operation, max(args.iterations, 1))
