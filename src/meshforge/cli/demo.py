"""Run meshforge's main job on a bundled sample mesh and write the results to a folder.

On Spot (a public-domain quad mesh bundled with meshforge): load and inspect it, build its
half-edge connectivity, Catmull-Clark subdivide it once, triangulate, add noise and remove it
again with Taubin smoothing, decimate the result with quadric error metrics to 10 % of its
faces and measure the Metro distance between the two, computing curvature and normals on the
way.  Every intermediate mesh is written into ``meshforge-demo/`` (or ``--output``), with the
inspection report as ``info.json`` and a summary of every step as ``summary.json``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import data
from ._common import add_ascii_flag, add_json_flag, print_json, progress, to_json

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "demo"
HELP = "run the main job on a bundled sample mesh, results in ./meshforge-demo/"

_STEPS = 9


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", default="meshforge-demo", metavar="FOLDER",
                        help="folder for the results (default: %(default)s)")
    parser.add_argument("--mesh", default="spot", choices=data.names(), help="bundled mesh to use (default: %(default)s)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from .. import decimation, smoothing, subdivision
    from ..geometry.curvature import mean_curvature
    from ..geometry.distance import surface_distance
    from ..io import load, save
    from . import info

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    source = data.path(args.mesh)
    steps: list[dict[str, Any]] = []
    with progress("demo", total=_STEPS, enabled=not args.json) as advance:

        def step(what: str, function: Callable[[], Any], path: str | None = None) -> Any:
            start = time.perf_counter()
            value = function()
            mesh = value[0] if isinstance(value, tuple) else value
            if path is not None:
                save(mesh, out / path, binary=not args.ascii)
            steps.append({"step": what, "seconds": round(time.perf_counter() - start, 4),
                          **({"wrote": str(out / path), "vertices": mesh.n_vertices, "faces": mesh.n_faces}
                             if path else {})})
            advance(what)
            return value

        mesh = step(f"load {source.name}", lambda: load(source), "input.ply")
        report = step("inspect", lambda: info.report(source))
        halfedges = step("half-edge connectivity", lambda: mesh.halfedges)
        fine = step("Catmull-Clark subdivision, 1 level", lambda: subdivision.catmull_clark(mesh), "catmull_clark.obj")
        triangles = step("triangulate", fine.triangulate, "triangles.ply")
        noisy = step("add 1% Gaussian noise along the normals", lambda: _noisy(triangles), "noisy.ply")
        smooth = step("Taubin smoothing, 10 iterations", lambda: smoothing.taubin(noisy, iterations=10), "smoothed.ply")
        coarse, result = step("QEM decimation to 10% of the faces",
                              lambda: decimation.decimate(smooth, ratio=0.1), "decimated.ply")
        distance = step("Metro distance decimated <-> smoothed", lambda: surface_distance(coarse, smooth))
    curvature = mean_curvature(smooth)
    (out / "info.json").write_text(to_json(report))
    summary = {
        "mesh": args.mesh,
        "vertices": mesh.n_vertices,
        "faces": mesh.n_faces,
        "edges": halfedges.n_edges,
        "boundary_loops": report["boundary_loops"],
        "euler": report["euler"],
        "genus": report["genus"],
        "subdivided_faces": fine.n_faces,
        "triangles": triangles.n_faces,
        "noise_rms_before": _rms_offset(noisy, triangles),
        "noise_rms_after_taubin": _rms_offset(smooth, triangles),
        "decimated_faces": coarse.n_faces,
        "decimation_reached_target": result.reached,
        "hausdorff_relative": distance.symmetric.hausdorff_relative,
        "rms_relative": distance.symmetric.rms_relative,
        "mean_curvature_median": float(np.median(curvature)),
        "steps": steps,
        "written": [s["wrote"] for s in steps if "wrote" in s] + [str(out / "info.json"), str(out / "summary.json")],
    }
    summary["written"] += _gallery(out, args.mesh, mesh, fine, triangles, noisy, smooth, coarse, summary)
    (out / "summary.json").write_text(to_json(summary))
    if args.json:
        print_json(summary)
        return 0
    print(f"meshforge demo on bundled mesh {args.mesh!r} ({source.name}), results in {out}/")
    for s in steps:
        detail = f" -> {s['wrote']} ({s['vertices']} vertices, {s['faces']} faces)" if "wrote" in s else ""
        print(f"  {s['seconds']:7.3f} s  {s['step']}{detail}")
    print(f"  inspected: closed={report['closed']}, components={report['components']}, "
          f"euler={report['euler']}, genus={report['genus']}")
    print(f"  noise RMS {summary['noise_rms_before']:.3g} -> {summary['noise_rms_after_taubin']:.3g} after smoothing")
    print(f"  decimated to {coarse.n_faces} faces: Hausdorff {100 * summary['hausdorff_relative']:.3f}% "
          f"and RMS {100 * summary['rms_relative']:.4f}% of the bounding-box diagonal")
    print(f"  wrote {out / 'info.json'} and {out / 'summary.json'}; renders of every step in {out / 'index.html'}")
    return 0


def _gallery(out: Path, name: str, mesh: Mesh, fine: Mesh, triangles: Mesh, noisy: Mesh, smooth: Mesh, coarse: Mesh,
             summary: dict[str, Any]) -> list[str]:
    """index.html: a before/after render of every step that makes a mesh, and the histograms."""
    from ..render.gallery import Step, write_gallery

    return write_gallery(out / "index.html", [
        Step("input", mesh), Step("Catmull-Clark subdivision, 1 level", fine, before=mesh),
        Step("triangulate", triangles, before=fine), Step("1% Gaussian noise along the normals", noisy, before=triangles),
        Step("Taubin smoothing, 10 iterations", smooth, before=noisy),
        Step("QEM decimation to 10% of the faces", coarse, before=smooth),
        Step("Metro distance of the decimated mesh to the smoothed one", coarse, before=smooth,
             options={"color": "distance"}),
    ], title=f"meshforge demo on {name}", summary=summary)


def _noisy(mesh: Mesh) -> Mesh:
    import numpy as np

    from ..geometry.normals import vertex_normals

    rng = np.random.default_rng(0)
    sigma = 0.01 * mesh.bbox_diagonal / np.sqrt(3)
    offsets = rng.normal(scale=sigma, size=(mesh.n_vertices, 1)) * vertex_normals(mesh)
    return mesh.copy_with(vertices=mesh.vertices + offsets)


def _rms_offset(mesh: Mesh, reference: Mesh) -> float:
    import numpy as np

    return float(np.sqrt(np.mean(np.sum((mesh.vertices - reference.vertices) ** 2, axis=1))))
