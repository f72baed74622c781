"""Compute vertex normals (or crease-split corner normals) and write them with the mesh.

Weightings of the facet normals (seed 000): ``max`` (Max 1999, exact on spheres), ``angle``
(default), ``area``, ``uniform``, ``inverse-length``.  With ``--crease-angle`` normals are split
per face corner at edges sharper than that angle (written as per-corner normals, e.g. OBJ ``vn``).
"""

from __future__ import annotations

from ..geometry.normals import WEIGHTINGS, corner_normals, vertex_normals
from ..io import load, save
from ._common import add_json_flag, print_json

NAME = "normals"
HELP = "compute vertex or corner normals and store them in the output file"


def add_arguments(parser) -> None:
    parser.add_argument("input", help="mesh file to read")
    parser.add_argument("-o", "--output", required=True, help="file to write (OBJ, PLY or OFF keep normals)")
    parser.add_argument("--weights", choices=WEIGHTINGS, default="angle", help="facet-normal weighting (default angle)")
    parser.add_argument("--crease-angle", type=float, default=None,
                        help="split normals at edges sharper than this many degrees (per-corner normals)")
    add_json_flag(parser)


def run(args) -> int:
    mesh = load(args.input)
    if args.crease_angle is None:
        out = mesh.copy_with(vertex_attributes={**mesh.vertex_attributes,
                                                "normal": vertex_normals(mesh, weighting=args.weights)})
    else:
        corners = corner_normals(mesh, crease_angle=args.crease_angle, weighting=args.weights)
        vertex = {k: v for k, v in mesh.vertex_attributes.items() if k != "normal"}
        out = mesh.copy_with(vertex_attributes=vertex, corner_attributes={**mesh.corner_attributes, "normal": corners})
    save(out, args.output)
    result = {"input": args.input, "output": args.output, "weights": args.weights,
              "per_corner": args.crease_angle is not None, "vertices": mesh.n_vertices}
    if args.json:
        print_json(result)
    else:
        kind = f"corner normals (crease {args.crease_angle} deg)" if args.crease_angle is not None else "vertex normals"
        print(f"wrote {args.output}: {kind}, {args.weights} weighting")
    return 0
