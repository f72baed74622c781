"""Compile every numba kernel of meshforge once, so later runs start fast.

Kernels are compiled on first use and cached on disk (see ``meshforge._numba``); this command
runs each of them on the bundled sample meshes, with a progress bar, and reports any kernel
that the tour did not reach.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from .._numba import KERNELS, cache_dir
from ._common import add_json_flag, print_json, progress

NAME = "precompile"
HELP = "compile all numba kernels once (first run only takes a while)"


def add_arguments(parser) -> None:
    add_json_flag(parser)


def tour_steps():
    """(name, callable) pairs that together call every kernel at least once."""
    from .. import analysis, data, io

    def round_trips(name):
        def run():
            mesh = io.load(data.path(name))
            analysis.analyze(mesh)
            if mesh.n_faces and analysis.analyze(mesh).manifold and analysis.analyze(mesh).oriented:
                he = mesh.halfedges
                he.vertex_rings()
                he.boundary_loops()
                he.components()
            with tempfile.TemporaryDirectory() as folder:
                for ext in ("obj", "off", "ply", "stl"):
                    target = mesh.triangulate() if ext == "stl" else mesh
                    path = Path(folder) / f"m.{ext}"
                    io.save(target, path)
                    io.load(path)
                    if ext in ("ply", "stl"):
                        io.save(target, path, binary=False)
                        io.load(path)
        return run

    return [(f"{name}", round_trips(name)) for name in data.names()]


def run(args) -> int:
    start = time.perf_counter()
    steps = tour_steps()
    with progress("compiling kernels (first run only)", total=len(steps), enabled=not args.json) as advance:
        for name, function in steps:
            function()
            advance(name)
    missing = [f"{k.py_func.__module__}.{k.py_func.__name__}" for k in KERNELS if not k.signatures]
    result = {
        "kernels": len(KERNELS),
        "compiled": len(KERNELS) - len(missing),
        "not_reached": missing,
        "cache_dir": cache_dir,
        "seconds": round(time.perf_counter() - start, 2),
    }
    if args.json:
        print_json(result)
    else:
        print(f"compiled {result['compiled']} of {result['kernels']} kernels in {result['seconds']} s "
              f"(cache: {cache_dir or 'none: no writable folder, kernels compile in every process'})")
        for name in missing:
            print(f"  not reached by the tour: {name}")
    return 0 if not missing else 1
