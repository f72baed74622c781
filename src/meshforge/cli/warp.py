"""Warp a mesh: rotate, scale, translate, mirror, and Barr's twist, taper and bend about an axis.

The operations run in the order they are given on the command line, each about --center (by
default the centre of the bounding box of the mesh as it is at that step) and along --axis.
Twist and bend angles are the total over the mesh's extent along the axis (bend: over
--region), in degrees; a taper factor is the change of the cross-section scale over that extent
(Barr 1984).  A mirror, or a negative scale, reverses the faces so that normals stay outward.
Normals stored in the file are moved by the inverse transpose of the map's Jacobian.
See docs/warps.md.

Examples:
  meshforge warp bar.obj -o bar_twisted.obj --twist 90 --axis z
  meshforge warp bar.obj -o bar_bent.obj --bend 60 --axis z --toward x --region 0.5 2
  meshforge warp part.ply -o part_mirrored.ply --mirror --axis x --json
  meshforge warp scan.ply -o scan_placed.ply --scale 0.001 --rotate -90 --axis x --translate 0 0 1
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError, check_real
from ._common import Advance, Operation, Report, add_ascii_flag, add_input, add_json_flag, add_output, run_step

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "warp"
HELP = "rotate, scale, translate, mirror, twist, taper or bend a mesh"

_OPERATIONS = ("rotate", "scale", "translate", "mirror", "twist", "taper", "bend")


class _Operation(argparse.Action):
    """Appends (operation, values) to ``namespace.operations``, keeping the command-line order."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        done = list(getattr(namespace, "operations", None) or [])
        done.append((self.const, values))
        setattr(namespace, "operations", done)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    ops = parser.add_argument_group("operations (applied in the order given)")
    ops.add_argument("--rotate", action=_Operation, const="rotate", dest="operations", type=float, metavar="DEG",
                     help="rotate by DEG degrees about --axis through --center (right-hand rule)")
    ops.add_argument("--scale", action=_Operation, const="scale", dest="operations", type=float, nargs="+",
                     metavar="S", help="scale by S (one factor, or three: x y z) about --center; non-zero")
    ops.add_argument("--translate", action=_Operation, const="translate", dest="operations", type=float, nargs=3,
                     metavar=("DX", "DY", "DZ"), help="move by (DX, DY, DZ)")
    ops.add_argument("--mirror", action=_Operation, const="mirror", dest="operations", nargs=0,
                     help="reflect in the plane through --center normal to --axis (faces reversed: normals stay out)")
    ops.add_argument("--twist", action=_Operation, const="twist", dest="operations", type=float, metavar="DEG",
                     help="twist about --axis: the ends turn DEG degrees against each other (Barr 1984)")
    ops.add_argument("--taper", action=_Operation, const="taper", dest="operations", type=float, metavar="F",
                     help="taper along --axis: the cross-section scale changes by F over the mesh "
                          "(1 at --center; must stay positive)")
    ops.add_argument("--bend", action=_Operation, const="bend", dest="operations", type=float, metavar="DEG",
                     help="bend --axis toward --toward: the ends of --region turn DEG degrees against each other "
                          "(Barr 1984)")
    where = parser.add_argument_group("where")
    where.add_argument("--axis", choices=("x", "y", "z"), default="z",
                       help="the axis of rotate, twist, taper and bend, and the mirror plane's normal (default z)")
    where.add_argument("--center", type=float, nargs=3, metavar=("X", "Y", "Z"),
                       help="the fixed point / axis point (default: the bounding-box centre at each step)")
    where.add_argument("--toward", choices=("x", "y", "z"),
                       help="bend: the direction the axis curves toward (default the next axis: x→y, y→z, z→x)")
    where.add_argument("--region", type=float, nargs=2, metavar=("LO", "HI"),
                       help="bend: the coordinates along --axis between which the mesh is bent (default its extent)")
    add_ascii_flag(parser)
    add_json_flag(parser)
    parser.set_defaults(operations=None)


def run(args: argparse.Namespace) -> int:
    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        steps = ", ".join(f"{op['operation']} {op['value']}" if op["value"] is not None else op["operation"]
                          for op in record["operations"])
        return f"{steps} on {mesh.n_vertices} vertices in {record['seconds']:.3f} s"

    return run_step(args, prepare(args), description="warping", total=len(args.operations), summary=summary)


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (warped mesh, record)``, checked here
    (before any mesh is read); the command and pipeline steps both run it."""
    from .. import warps

    steps = _checked_steps(args)
    center = list(args.center) if args.center is not None else None

    def call(mesh: Mesh, name: str, value: Any) -> Mesh:
        if name == "rotate":
            return warps.rotate(mesh, angle=value, axis=args.axis, center=center)
        if name == "scale":
            return warps.scale(mesh, factor=value, center=center)
        if name == "translate":
            return warps.translate(mesh, offset=value)
        if name == "mirror":
            return warps.mirror(mesh, axis=args.axis, center=center)
        if name == "twist":
            return warps.twist(mesh, angle=value, axis=args.axis, center=center)
        if name == "taper":
            return warps.taper(mesh, factor=value, axis=args.axis, center=center)
        return warps.bend(mesh, angle=value, axis=args.axis, toward=args.toward, center=center, region=args.region)

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        start = time.perf_counter()
        out = mesh
        for name, value in steps:
            out = call(out, name, value)
            if advance is not None:
                advance(name)
        seconds = time.perf_counter() - start
        return out, {"operations": [{"operation": n, "value": v} for n, v in steps], "axis": args.axis,
                     "vertices": out.n_vertices, "faces": out.n_faces, "volume_before": mesh.volume,
                     "volume_after": out.volume, "seconds": round(seconds, 6)}

    return operation


def _checked_steps(args: argparse.Namespace) -> list[tuple[str, Any]]:
    if not args.operations:
        raise ParameterError("give at least one operation: " + ", ".join(f"--{name}" for name in _OPERATIONS))
    names = [name for name, _ in args.operations]
    if args.toward is not None and "bend" not in names:
        raise ParameterError("--toward applies to --bend")
    if args.region is not None and "bend" not in names:
        raise ParameterError("--region applies to --bend")
    if args.toward is not None and args.toward == args.axis:
        raise ParameterError(f"--toward must differ from --axis ({args.axis})")
    if args.center is not None:
        for value in args.center:
            check_real("--center", value, minimum=-1e100, maximum=1e100)
    if args.region is not None:
        lo, hi = (check_real("--region", v) for v in args.region)
        if not lo < hi:
            raise ParameterError(f"--region must be LO < HI, got {lo:g} {hi:g}")
    steps = []
    for name, value in args.operations:
        flag = f"--{name}"
        if name == "scale":
            if len(value) not in (1, 3):
                raise ParameterError(f"--scale takes one factor or three (x y z), got {len(value)}")
            factors = [check_real(flag, v, minimum=-1e100, maximum=1e100) for v in value]
            if any(abs(f) < 1e-100 for f in factors):
                raise ParameterError(f"--scale factors must be non-zero (|S| >= 1e-100; 0 flattens the mesh), "
                                     f"got {' '.join(f'{f:g}' for f in factors)}")
            value = factors[0] if len(factors) == 1 else factors
        elif name == "translate":
            value = [check_real(flag, v, minimum=-1e100, maximum=1e100) for v in value]
        elif name == "mirror":
            value = None
        else:
            value = check_real(flag, value)
        steps.append((name, value))
    return steps
