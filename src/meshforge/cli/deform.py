"""Deform a mesh by moving handle vertices: Laplacian surface editing (naive, LSE) or as-rigid-as-possible.

HANDLES.json gives the handles and the anchors (vertex ids of the input mesh, 0-based):

  {"handles": {"120": [0.1, 0.5, 0.3], "121": [0.1, 0.6, 0.3]}, "anchors": [0, 1, 2, 3]}

Handles move to the given positions, anchors stay where they are, and with --rings or --radius
only the vertices that close to a handle move (the rest stay fixed).  Methods: lse (default;
Sorkine et al. 2004, implicit similarity transforms), naive (δ kept as is: translation only),
arap (Sorkine & Alexa 2007; --iterations local/global steps, default 10).  See docs/deformation.md.

Examples:
  meshforge deform bunny.obj -o bunny_lse.obj --handles ears.json
  meshforge deform bunny.obj -o bunny_arap.obj --handles ears.json --method arap --iterations 30 --json
  meshforge deform scan.ply -o scan_bump.ply --handles tip.json --rings 8 --weights uniform
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ._common import (Advance, Report, Ticked, add_ascii_flag, add_input, add_json_flag, add_output, run_step,
                      with_report, with_ticks)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "deform"
HELP = "move handle vertices and let the surface follow (Laplacian editing: lse, naive, arap)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--handles", required=True, metavar="HANDLES.json",
                        help='JSON file {"handles": {"<vertex id>": [x, y, z], ...}, "anchors": [ids ...]} '
                             "(anchors optional)")
    parser.add_argument("--method", choices=["lse", "naive", "arap"], default="lse",
                        help="lse: implicit similarity transforms (default); naive: δ unchanged; arap: as rigid as "
                             "possible")
    parser.add_argument("--iterations", type=int, metavar="N",
                        help="arap: at most N local/global iterations (default 10)")
    parser.add_argument("--tolerance", type=float, metavar="T",
                        help="arap: stop when an iteration lowers the energy by less than this fraction "
                             "(default 1e-6)")
    parser.add_argument("--weights", choices=["cotan", "uniform", "inverse-length", "gaussian"], default="cotan",
                        help="edge weights of the Laplacian (default cotan, triangle meshes only; uniform works "
                             "on any polygon mesh)")
    parser.add_argument("--constraint", choices=["hard", "soft"], default="hard",
                        help="hard: handles land exactly and anchors stay (default); soft: pulled with weight ω")
    parser.add_argument("--omega", type=float, metavar="W", help="ω of soft constraints (default 1)")
    parser.add_argument("--energy", choices=["spokes-and-rims", "spokes"],
                        help="arap: fit each rotation to the vertex's spokes, or also the rims of its triangles "
                             "(default: spokes-and-rims with cotan weights on triangles, else spokes)")
    region = parser.add_mutually_exclusive_group()
    region.add_argument("--rings", type=int, metavar="K",
                        help="move only vertices within K edge rings of a handle (the rest stay fixed)")
    region.add_argument("--radius", type=float, metavar="R",
                        help="move only vertices within distance R of a handle along the edges (mesh units)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)

    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        steps = f", {record['iterations']} iterations" if args.method == "arap" else ""
        return (f"{args.method} with {record['handles']} handles and {record['anchors']} anchors, "
                f"{record['moved_vertices']} of {mesh.n_vertices} vertices moved{steps} in {record['seconds']:.3f} s")

    return run_step(args, operation, description=f"deforming ({args.method})", total=operation.iterations,
                    summary=summary)


def prepare(args: argparse.Namespace) -> Ticked:
    """The options as one operation ``(mesh, advance=None) -> (deformed mesh, record)``, checked here
    (the handles file is read and its shape checked before any mesh is read)."""
    from ..errors import ParameterError, check_real

    handles, anchors = read_handles(args.handles)
    options = {"method": args.method, "weights": args.weights, "constraint": args.constraint}
    for name in ("iterations", "tolerance", "omega", "energy"):
        value = getattr(args, name, None)
        if value is not None:
            if args.method != "arap" and name in ("iterations", "tolerance", "energy"):
                raise ParameterError(f"--{name} applies to --method arap only")
            if name == "omega" and args.constraint != "soft":
                raise ParameterError("--omega applies to --constraint soft only")
            options[name] = value
    if getattr(args, "rings", None) is not None and args.rings < 0:
        raise ParameterError(f"--rings must be a non-negative integer, got {args.rings}")
    if getattr(args, "radius", None) is not None:
        check_real("--radius", args.radius, minimum=0.0)

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        from ..deformation import laplacian_edit, region_of_interest

        _check_ids(args.handles, mesh, handles, anchors)
        region = None
        if getattr(args, "rings", None) is not None or getattr(args, "radius", None) is not None:
            region = region_of_interest(mesh, list(handles), rings=getattr(args, "rings", None),
                                        distance=getattr(args, "radius", None))
        callback = (lambda i: advance(f"iteration {i}")) if advance is not None else None
        start = time.perf_counter()
        result, report = with_report(laplacian_edit(mesh, handles=handles, anchors=anchors, region=region,
                                                    return_report=True, callback=callback, **options))
        record = report.to_dict()
        record["seconds"] = round(time.perf_counter() - start, 6)
        record["energies"] = [round(e, 12) for e in record["energies"]]
        return result, {"vertices": mesh.n_vertices, "faces": mesh.n_faces, **record}

    return with_ticks(operation, options.get("iterations", 10) if args.method == "arap" else 1)


def read_handles(path: str) -> tuple[dict[int, list[float]], list[int]]:
    """({vertex: [x, y, z]}, [anchor ids]) from a handles JSON file; errors name the file and the entry."""
    import json
    import math

    from ..errors import MeshIOError, ParameterError

    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
    except OSError as error:
        raise MeshIOError(path, f"cannot read the handles file ({error.strerror or error})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ParameterError(f"{path}: not valid JSON ({error})") from None
    if not isinstance(data, dict) or "handles" not in data:
        raise ParameterError(f'{path}: expected an object {{"handles": {{"<vertex id>": [x, y, z], ...}}, '
                             f'"anchors": [ids ...]}}')
    unknown = sorted(set(data) - {"handles", "anchors"})
    if unknown:
        raise ParameterError(f"{path}: unknown key {unknown[0]!r} (expected 'handles' and 'anchors')")
    entries = data["handles"]
    if not isinstance(entries, dict) or not entries:
        raise ParameterError(f'{path}: "handles" must be a non-empty object {{"<vertex id>": [x, y, z], ...}}')
    handles: dict[int, list[float]] = {}
    for key, value in entries.items():
        vertex = _vertex_id(key)
        if vertex is None:
            raise ParameterError(f'{path}: handles entry "{key}": the key must be a vertex id (a non-negative '
                                 "integer)")
        if (not isinstance(value, list) or len(value) != 3
                or not all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)
                           for c in value)):
            raise ParameterError(f'{path}: handles entry "{key}": the position must be three finite numbers '
                                 f"[x, y, z], got {json.dumps(value)[:60]}")
        if vertex in handles:
            raise ParameterError(f'{path}: handles entry "{key}": vertex {vertex} is given twice')
        handles[vertex] = [float(c) for c in value]
    anchors = data.get("anchors", [])
    if not isinstance(anchors, list):
        raise ParameterError(f'{path}: "anchors" must be a list of vertex ids')
    for n, value in enumerate(anchors):
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise ParameterError(f"{path}: anchors entry {n} ({json.dumps(value)[:40]}) is not a vertex id "
                                 "(a non-negative integer)")
    both = sorted(set(handles) & set(anchors))
    if both:
        raise ParameterError(f"{path}: vertex {both[0]} is both a handle and an anchor")
    return handles, sorted(set(anchors))


def _vertex_id(key: str) -> int | None:
    text = key.strip()
    return int(text) if text.isdigit() else None


def _check_ids(path: str, mesh: Mesh, handles: dict[int, list[float]], anchors: list[int]) -> None:
    from ..errors import ParameterError

    for vertex in handles:
        if vertex >= mesh.n_vertices:
            raise ParameterError(f'{path}: handles entry "{vertex}": vertex {vertex} does not exist (the mesh has '
                                 f"{mesh.n_vertices} vertices, 0 .. {mesh.n_vertices - 1})")
    for vertex in anchors:
        if vertex >= mesh.n_vertices:
            raise ParameterError(f"{path}: anchors entry {vertex}: vertex {vertex} does not exist (the mesh has "
                                 f"{mesh.n_vertices} vertices, 0 .. {mesh.n_vertices - 1})")
