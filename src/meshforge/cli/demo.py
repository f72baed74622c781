"""Run meshforge's main job on a bundled sample mesh and write the results to a folder.

Loads Spot (a public-domain quad mesh bundled with meshforge), inspects it, builds its half-edge
connectivity, triangulates it and writes it in every supported format into ``meshforge-demo/``
(or ``--output``), with the inspection report as ``info.json``.  Later versions add smoothing,
remeshing, decimation and subdivision steps.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from .. import data
from ..io import load, save
from . import info
from ._common import add_json_flag, print_json, progress

NAME = "demo"
HELP = "run the main job on a bundled sample mesh, results in ./meshforge-demo/"


def add_arguments(parser) -> None:
    parser.add_argument("--output", "-o", default="meshforge-demo", help="folder for the results (default: %(default)s)")
    parser.add_argument("--mesh", default="spot", choices=data.names(), help="bundled mesh to use (default: %(default)s)")
    add_json_flag(parser)


def run(args) -> int:
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    source = data.path(args.mesh)
    steps = []

    def step(what, function):
        start = time.perf_counter()
        value = function()
        steps.append({"step": what, "seconds": round(time.perf_counter() - start, 4)})
        advance(what)
        return value

    with progress("demo", total=5, enabled=not args.json) as advance:
        mesh = step(f"load {source.name}", lambda: load(source))
        report = step("inspect", lambda: info.report(source))
        halfedges = step("half-edge connectivity", lambda: mesh.halfedges)
        triangles = step("triangulate", mesh.triangulate)
        written = step("write obj/off/ply/stl", lambda: _write_all(mesh, triangles, out))
    (out / "info.json").write_text(json.dumps(report, indent=2) + "\n")
    written.append(str(out / "info.json"))
    summary = {
        "mesh": args.mesh,
        "vertices": mesh.n_vertices,
        "faces": mesh.n_faces,
        "edges": halfedges.n_edges,
        "boundary_loops": report["boundary_loops"],
        "euler": report["euler"],
        "genus": report["genus"],
        "triangles": triangles.n_faces,
        "written": written,
        "steps": steps,
    }
    if args.json:
        print_json(summary)
        return 0
    print(f"meshforge demo on bundled mesh {args.mesh!r} ({source.name})")
    print(f"  loaded      {mesh.n_vertices} vertices, {mesh.n_faces} faces, {halfedges.n_edges} edges")
    print(f"  inspected   closed={report['closed']}, components={report['components']}, "
          f"euler={report['euler']}, genus={report['genus']}")
    print(f"  triangulated into {triangles.n_faces} triangles")
    for path in written:
        print(f"  wrote       {path}")
    return 0


def _write_all(mesh, triangles, out: Path) -> list[str]:
    targets = [(mesh, out / "spot.obj"), (mesh, out / "spot.off"), (mesh, out / "spot.ply"),
               (triangles, out / "spot_triangles.stl")]
    for m, path in targets:
        save(m, path)
    return [str(p) for _, p in targets]
