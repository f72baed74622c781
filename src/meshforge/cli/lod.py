"""Extract one level of detail from a progressive mesh written by ``meshforge decimate --progressive``.

The progressive mesh (Hoppe 1996) holds the input and every recorded collapse; any face count
between the coarsest and the full mesh is reached by replaying collapses or vertex splits.
"""

from __future__ import annotations

from ..errors import MeshIOError
from ..io import save
from ..progressive import ProgressiveMesh
from ._common import add_json_flag, print_json

NAME = "lod"
HELP = "extract a level of detail (a face count) from a progressive mesh (.pm)"


def add_arguments(parser) -> None:
    parser.add_argument("input", help="progressive mesh written by `meshforge decimate --progressive OUT.pm`")
    parser.add_argument("-o", "--output", required=True, help="mesh file to write")
    parser.add_argument("--faces", type=int, required=True,
                        help="face count wanted (clamped to the range the progressive mesh holds)")
    add_json_flag(parser)


def run(args) -> int:
    try:
        progressive = ProgressiveMesh.load(args.input)
    except (OSError, ValueError, KeyError) as error:
        raise MeshIOError(args.input, f"not a meshforge progressive mesh: {error}") from None
    faces = min(max(args.faces, progressive.min_faces), progressive.max_faces)
    mesh = progressive.mesh(faces=faces)
    save(mesh, args.output)
    result = {"input": args.input, "output": args.output, "faces_asked": args.faces, "faces": mesh.n_faces,
              "vertices": mesh.n_vertices, "min_faces": progressive.min_faces, "max_faces": progressive.max_faces}
    if args.json:
        print_json(result)
    else:
        print(f"wrote {args.output}: {mesh.n_faces} faces, {mesh.n_vertices} vertices "
              f"(the progressive mesh holds {progressive.min_faces}..{progressive.max_faces} faces)")
    return 0
