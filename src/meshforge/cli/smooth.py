"""Smooth a mesh: Laplacian, Taubin, tangential, HC, push-back, implicit, global least squares, bilateral.

Boundary vertices stay fixed unless --boundary smooth (whole 1-ring) or along (along the
boundary curve).  Options that a method does not use are refused.  Defaults are the papers'
(see docs/smoothing.md): laplacian λ 0.5; taubin λ 0.5, μ −0.53; hc α 0, β 0.5; implicit
time step 10 (scale-free), cotan weights; global β 0.1; bilateral 3 iterations, σ_c the mean
edge length.

Examples:
  meshforge smooth scan.ply -o scan_taubin.ply --method taubin --iterations 20
  meshforge smooth scan.ply -o scan_hc.ply --method hc --weights inverse-length --json
  meshforge smooth part.obj -o part_fair.obj --method implicit --time-step 5 --boundary along
"""

from __future__ import annotations

import inspect
import time

from ..errors import ParameterError
from ..geometry.laplacian import WEIGHTS
from ..io import load, save
from ..smoothing import BOUNDARY_MODES, METHODS
from ._common import add_json_flag, print_json, progress

NAME = "smooth"
HELP = "smooth a mesh (laplacian, taubin, tangential, hc, pushback, implicit, global, bilateral)"

_OPTIONS = {  # argparse destination -> (flag, keyword of the smoothing functions)
    "iterations": ("--iterations", "iterations"),
    "lam": ("--lambda", "lam"),
    "mu": ("--mu", "mu"),
    "alpha": ("--alpha", "alpha"),
    "beta": ("--beta", "beta"),
    "time_step": ("--time-step", "time_step"),
    "weights": ("--weights", "weights"),
    "sigma": ("--sigma", "sigma"),
    "sigma_c": ("--sigma-c", "sigma_c"),
    "sigma_s": ("--sigma-s", "sigma_s"),
    "boundary": ("--boundary", "boundary"),
}


def add_arguments(parser) -> None:
    parser.add_argument("input", help="mesh file to read (.obj .off .ply .stl)")
    parser.add_argument("-o", "--output", required=True, help="file to write; the extension picks the format")
    parser.add_argument("--method", choices=list(METHODS), default="taubin", help="smoothing method (default taubin)")
    parser.add_argument("--weights", choices=WEIGHTS,
                        help="edge weights (default: uniform; cotan for implicit; not for bilateral)")
    parser.add_argument("--iterations", type=int, metavar="N", help="number of iterations (not for global)")
    parser.add_argument("--lambda", dest="lam", type=float, metavar="L",
                        help="step λ (laplacian, taubin, tangential, pushback)")
    parser.add_argument("--mu", type=float, help="Taubin's second step μ < −λ (taubin)")
    parser.add_argument("--alpha", type=float, help="hc / pushback α; global: anchor weight")
    parser.add_argument("--beta", type=float, help="hc β; global: barycenter weight")
    parser.add_argument("--time-step", dest="time_step", type=float, help="implicit: scale-free time step")
    parser.add_argument("--sigma", type=float, help="width of the gaussian weights (length units)")
    parser.add_argument("--sigma-c", dest="sigma_c", type=float, help="bilateral: closeness width (length units)")
    parser.add_argument("--sigma-s", dest="sigma_s", type=float, help="bilateral: similarity width (length units)")
    parser.add_argument("--boundary", choices=BOUNDARY_MODES, help="boundary vertices: fixed (default), smooth, along")
    parser.add_argument("--ascii", action="store_true", help="write text PLY/STL instead of binary")
    add_json_flag(parser)


def run(args) -> int:
    function = METHODS[args.method]
    accepted = inspect.signature(function).parameters
    options = {}
    for dest, (flag, keyword) in _OPTIONS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        if keyword not in accepted:
            raise ParameterError(f"{flag} does not apply to --method {args.method}")
        options[keyword] = value
    mesh = load(args.input)
    iterations = options.get("iterations", accepted["iterations"].default if "iterations" in accepted else 1)
    start = time.perf_counter()
    with progress(f"smoothing ({args.method})", total=iterations) as advance:
        if "callback" in accepted:
            options["callback"] = lambda i: advance(f"iteration {i}")
        result, report = function(mesh, return_report=True, **options)
    seconds = time.perf_counter() - start
    save(result, args.output, binary=not args.ascii)
    summary = {
        "input": args.input,
        "output": args.output,
        "method": args.method,
        "vertices": mesh.n_vertices,
        "faces": mesh.n_faces,
        "seconds": round(seconds, 6),
        **{k: v for k, v in report.to_dict().items() if k not in ("method", "seconds")},
    }
    if args.json:
        print_json(summary)
    else:
        volume = report.volume_ratio
        change = f", volume x{volume:.5f}" if volume is not None else ""
        print(f"wrote {args.output}: {args.method} x{report.iterations} on {mesh.n_vertices} vertices "
              f"({report.moved_vertices} moved{change}) in {seconds:.3f} s")
    return 0
