"""Compute vertex normals (or corner normals split at sharp edges) and write them with the mesh.

Weightings of the facet normals: ``max`` (Max 1999, exact on spheres), ``angle`` (default;
Thürmer & Wüthrich 1998), ``area``, ``uniform`` (Gouraud 1971), ``inverse-length``.  With
``--feature-angle`` normals are split per face corner at edges whose faces meet at more than
that dihedral angle (written as per-corner normals, e.g. OBJ ``vn``).  See docs/normals.md.

Examples:
  meshforge normals part.obj -o part_normals.obj --weights max
  meshforge normals cad.ply -o cad_split.obj --feature-angle 30
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ._common import (Advance, Operation, Report, add_ascii_flag, add_deprecated_alias, add_input, add_json_flag,
                      add_output, run_step)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "normals"
HELP = "compute vertex or corner normals and store them in the output file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..geometry.normals import WEIGHTS

    add_input(parser)
    add_output(parser, help="mesh file to write (OBJ, PLY and OFF keep the normals; STL does not)")
    parser.add_argument("--weights", choices=WEIGHTS, default="angle",
                        help="weighting of the facet normals (default angle)")
    parser.add_argument("--feature-angle", dest="feature_angle", type=float, metavar="DEG",
                        help="split normals at edges whose dihedral angle exceeds DEG degrees (0-180; "
                             "writes per-corner normals)")
    add_deprecated_alias(parser, "--crease-angle", "--feature-angle", dest="feature_angle", type=float)
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        kind = (f"corner normals (feature angle {args.feature_angle:g} deg)" if args.feature_angle is not None
                else "vertex normals")
        return f"{kind}, {args.weights} weighting"

    return run_step(args, prepare(args), summary=summary)


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (mesh with normals, record)``; the
    command and pipeline steps (:mod:`meshforge.pipeline`) both run it."""
    from ..geometry.normals import corner_normals, vertex_normals

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        if args.feature_angle is None:
            out = mesh.copy_with(vertex_attributes={**mesh.vertex_attributes,
                                                    "normal": vertex_normals(mesh, weights=args.weights)})
        else:
            corners = corner_normals(mesh, feature_angle=args.feature_angle, weights=args.weights)
            vertex = {k: v for k, v in mesh.vertex_attributes.items() if k != "normal"}
            out = mesh.copy_with(vertex_attributes=vertex,
                                 corner_attributes={**mesh.corner_attributes, "normal": corners})
        return out, {"weights": args.weights, "per_corner": args.feature_angle is not None,
                     "feature_angle": args.feature_angle, "vertices": mesh.n_vertices}

    return operation
