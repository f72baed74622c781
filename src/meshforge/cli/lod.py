"""Extract one level of detail from a progressive mesh written by ``meshforge decimate --progressive``.

The progressive mesh (Hoppe 1996) holds the input and every recorded collapse; any face count
between the coarsest and the full mesh is reached by replaying collapses or vertex splits.  The
level with at most N faces is the mesh ``meshforge decimate --target-faces N`` writes (also for a
non-manifold input, whose cut copies are welded back).

Examples:
  meshforge decimate scan.ply -o scan_1k.ply --target-faces 1000 --progressive scan.pm
  meshforge lod scan.pm -o scan_5k.ply --target-faces 5000
"""

from __future__ import annotations

import argparse

from ..errors import MeshIOError, ParameterError
from ..io import save
from ._common import add_ascii_flag, add_deprecated_alias, add_json_flag, add_output, print_json

NAME = "lod"
STEP = False  # writes no mesh: not a pipeline step (meshforge.pipeline)
HELP = "extract a level of detail (a face count) from a progressive mesh (.pm)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="IN", help="progressive mesh written by `meshforge decimate --progressive OUT.pm`")
    add_output(parser)
    parser.add_argument("--target-faces", type=int, metavar="N", dest="target_faces",
                        help="face count wanted: the finest level with at most N faces (clamped to the range "
                             "the progressive mesh holds)")
    add_deprecated_alias(parser, "--faces", "--target-faces", dest="target_faces", type=int)
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..progressive import ProgressiveMesh

    if args.target_faces is None:
        raise ParameterError("give --target-faces N (the face count wanted)")
    if args.target_faces < 0:
        raise ParameterError(f"--target-faces must be >= 0, got {args.target_faces}")
    try:
        progressive = ProgressiveMesh.load(args.input)
    except ParameterError as error:
        raise MeshIOError(args.input, f"its records do not fit its mesh: {error}") from None
    except (OSError, ValueError, KeyError) as error:
        raise MeshIOError(args.input, f"not a meshforge progressive mesh: {error}") from None
    faces = min(max(args.target_faces, progressive.min_faces), progressive.max_faces)
    mesh = progressive.mesh(faces=faces)
    save(mesh, args.output, binary=not args.ascii)
    result = {"input": args.input, "output": args.output, "faces_asked": args.target_faces, "faces": mesh.n_faces,
              "vertices": mesh.n_vertices, "min_faces": progressive.min_faces, "max_faces": progressive.max_faces}
    if args.json:
        print_json(result)
    else:
        print(f"wrote {args.output}: {mesh.n_faces} faces, {mesh.n_vertices} vertices "
              f"(the progressive mesh holds {progressive.min_faces}..{progressive.max_faces} faces)")
    return 0
