"""Run a pipeline of meshforge commands on one mesh, in memory: read once, every step, write once.

The pipeline is a TOML file with one [[step]] table a step: command = "NAME" and the command's
long options without their dashes as keys (see docs/batch.md):

  [[step]]
  command = "repair"

  [[step]]
  command = "decimate"
  ratio = 0.1
  keep-boundary = true

  [[step]]
  command = "smooth"
  method = "taubin"

The whole pipeline is checked before any file is read (an unknown command or option, a bad value,
a step that needs triangles after one that makes quads: an error naming the step).  The report
gives each step's time, the vertex and face counts after it and the step's own record (what the
command's --json prints).

Examples:
  meshforge run clean.toml scan.ply -o scan_clean.ply
  meshforge run lod.toml part.obj -o part_lod.obj --json
"""

from __future__ import annotations

import argparse

from ._common import add_ascii_flag, add_json_flag, add_output, print_json, progress

NAME = "run"
STEP = False  # a pipeline is not a step of a pipeline
HELP = "run a pipeline of commands (a TOML file) on one mesh in memory"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("pipeline", metavar="PIPELINE", help="pipeline file (.toml, one [[step]] table a step)")
    parser.add_argument("input", metavar="IN", help="mesh file to read (.obj .off .ply .stl)")
    add_output(parser)
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    import time

    from .. import pipeline
    from ..io import load, save

    steps = pipeline.read(args.pipeline)  # checked whole before the mesh is read
    start = time.perf_counter()
    mesh = load(args.input)
    with progress("pipeline", total=len(steps), enabled=not args.json) as advance:
        out, report = pipeline.run(mesh, steps, progress=lambda step: advance(step.command))
    save(out, args.output, binary=not args.ascii)
    seconds = time.perf_counter() - start
    if args.json:
        print_json({"input": args.input, "output": args.output, "pipeline": args.pipeline,
                    "seconds_total": round(seconds, 6), **report.to_dict(),
                    "vertices": out.n_vertices, "faces": out.n_faces})
        return 0
    print(f"wrote {args.output}: {report.vertices_before} -> {out.n_vertices} vertices, "
          f"{report.faces_before} -> {out.n_faces} faces in {seconds:.3f} s")
    for step in report.steps:
        print(f"  {step.index:>2}  {str(steps[step.index - 1]):<40} {step.seconds:9.3f} s  "
              f"{step.vertices:>9} vertices  {step.faces:>9} faces")
    return 0
