"""Make the face orientation of a mesh consistent and outward.

Works on any face list, including non-manifold, multi-part and unwelded meshes: manifold
patches are oriented by breadth-first search, joined across seams and single-face non-manifold
edges, then each group is turned outward (closed: enclosed volume and nesting; open: the
generalized winding number).  See docs/orientation.md.

Examples:
  meshforge orient scan.ply -o scan_oriented.ply
  meshforge orient assembly.stl -o assembly.obj --consistent-only --json
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ._common import Advance, Operation, Report, add_ascii_flag, add_input, add_json_flag, add_output, run_step

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "orient"
HELP = "make face orientation consistent and outward"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--consistent-only", action="store_true",
                        help="only make neighbours agree; do not choose the outward side")
    parser.add_argument("--gap", type=float, default=0.25, metavar="G",
                        help="join boundary edges of different patches closer than G x their edge length "
                             "(default 0.25; 0 joins only shared edges)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    def summary(mesh: Mesh, out: Mesh, r: Report) -> str:
        lines = [f"flipped {r['flipped_faces']} of {r['faces']} faces ({r['patches']} patches, {r['groups']} groups: "
                 f"{r['closed_groups']} closed, {r['open_groups']} open)"]
        if r["undecided_groups"]:
            lines.append(f"  {r['undecided_groups']} open groups had no clear outside and were left as they were")
        if r["non_orientable_patches"]:
            lines.append(f"  {r['non_orientable_patches']} patches are non-orientable (Möbius-like): some edges stay "
                         "inconsistent")
        return "\n".join(lines)

    return run_step(args, prepare(args), summary=summary)


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (oriented mesh, record)``; the command
    and pipeline steps (:mod:`meshforge.pipeline`) both run it."""
    from ..orientation import orient

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        out, report = orient(mesh, outward=not args.consistent_only, gap=args.gap)
        return out, report.to_dict()

    return operation
