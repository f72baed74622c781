"""Compile every numba kernel of meshforge once, so later runs start fast.

Kernels are compiled on first use and cached on disk (see ``meshforge._numba``); this command
runs each of them on the bundled sample meshes, with a progress bar, and reports any kernel
that the tour did not reach.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._numba import KERNELS, cache_dir
from ._common import add_json_flag, print_json, progress

NAME = "precompile"
HELP = "compile all numba kernels once (first run only takes a while)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)


def tour_steps() -> list[tuple[str, Callable[[], None]]]:
    """(name, callable) pairs that together call every entry kernel at least once."""
    return [
        ("file formats", _tour_io),
        ("connectivity", _tour_connectivity),
        ("normals and curvature", _tour_normals_curvature),
        ("spatial index and distances", _tour_spatial),
        ("orientation", _tour_orientation),
        ("editing", _tour_editing),
        ("subdivision", _tour_subdivision),
        ("smoothing", _tour_smoothing),
        ("hole filling", _tour_holes),
        ("decimation", _tour_decimation),
        ("remeshing", _tour_remeshing),
        ("deformation", _tour_deformation),
        ("rendering", _tour_render),
        ("volumes", _tour_volume),
    ]


def _tour_io() -> None:
    from .. import data, io

    for name in data.names():
        mesh = io.load(data.path(name))
        with tempfile.TemporaryDirectory() as folder:
            for ext in ("obj", "off", "ply", "stl"):
                target = mesh.triangulate() if ext == "stl" else mesh
                path = Path(folder) / f"m.{ext}"
                io.save(target, path)
                io.load(path)
                if ext in ("ply", "stl"):
                    io.save(target, path, binary=False)
                    io.load(path)


def _tour_connectivity() -> None:
    from .. import analysis, data, shapes

    for mesh in (data.load("spot"), data.load("hole_capsule"), shapes.icosphere(2)):
        analysis.analyze(mesh)
        he = mesh.halfedges
        he.vertex_rings()
        he.vertex_face_rings()
        he.boundary_loops()
        he.components()
        he.genus
    analysis.analyze(data.load("joined_tetrahedra"))


def _tour_normals_curvature() -> None:
    from .. import data, shapes
    from ..geometry import curvature, normals

    for mesh in (shapes.icosphere(2), data.load("spot_control")):
        for weights in normals.WEIGHTS:
            normals.vertex_normals(mesh, weights=weights)
        normals.corner_normals(mesh)
    sphere = shapes.icosphere(2)
    curvature.principal_curvatures(sphere)


def _tour_spatial() -> None:
    import numpy as np

    from .. import shapes
    from ..geometry import distance, quality, spatial

    sphere, torus = shapes.icosphere(2), shapes.torus()
    bvh = spatial.BVH.of(sphere)
    points = np.random.default_rng(0).normal(size=(64, 3))
    bvh.closest_point(points)
    bvh.ray_first_hit(points, -points)
    bvh.ray_hit_count(points, -points)
    bvh.contains(points)
    bvh.contains(np.random.default_rng(1).normal(size=(10_000, 3)))  # enough points for the occupancy grid
    bvh.winding_number(points)
    bvh.winding_number(points, exact=True)
    bvh.overlapping_pairs()
    bvh.overlapping_pairs(spatial.BVH.of(torus))
    distance.surface_distance(sphere, torus)
    quality.mesh_quality(sphere)
    quality.quality_section(sphere)


def _tour_orientation() -> None:
    from .. import data, shapes
    from ..orientation import orient

    orient(data.load("multibody"))
    orient(shapes.cylinder())


def _tour_editing() -> None:
    from .. import editing

    editing.precompile_tour()


def _tour_subdivision() -> None:
    import numpy as np

    from .. import data, shapes, subdivision

    tri, quads, open_quads = shapes.icosphere(1), data.load("spot_control"), data.load("hole_capsule")
    for scheme in (subdivision.loop, subdivision.sqrt3, subdivision.butterfly, subdivision.midpoint,
                   subdivision.phong, subdivision.tri_to_quad):
        scheme(tri)
    for scheme in (subdivision.catmull_clark, subdivision.doo_sabin, subdivision.quad_to_tri):
        scheme(quads)
        scheme(open_quads)
    subdivision.loop_limit(tri)
    subdivision.catmull_clark_limit(quads)
    subdivision.loop(tri, feature_angle=30)
    subdivision.catmull_clark(quads, feature_angle=30)
    square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    subdivision.chaikin(square, closed=True)
    subdivision.four_point(square, closed=True)


def _tour_smoothing() -> None:
    from .. import data, shapes, smoothing

    sphere = shapes.icosphere(2)
    for method in smoothing.METHODS.values():
        method(sphere)
    smoothing.fair(data.load("hole_capsule").triangulate(), [0, 1, 2])


def _tour_holes() -> None:
    from .. import data, repair

    repair.fill_holes(data.load("hole_capsule"))  # triangulation (exact), refinement, fairing
    repair.minimum_weight_triangulation(data.load("hole_capsule").vertices[:8], exact=False)


def _tour_decimation() -> None:
    from .. import decimation, progressive
    from ..decimation import _vertex_removal

    decimation.precompile_tour()
    _vertex_removal.precompile_tour()
    progressive.precompile_tour()


def _tour_remeshing() -> None:
    from .. import data, remeshing

    cube = data.load("chamfer_cube")  # feature lines and corners: every pass, both projections
    remeshing.isotropic(cube, relative_length=0.8, iterations=1)
    remeshing.adaptive(cube, iterations=1)


def _tour_deformation() -> None:
    import numpy as np

    from .. import deformation, shapes

    bar = shapes.cylinder(n_around=8, n_along=4)
    top = np.flatnonzero(bar.vertices[:, 2] > bar.vertices[:, 2].max() - 1e-9)
    bottom = np.flatnonzero(bar.vertices[:, 2] < bar.vertices[:, 2].min() + 1e-9)
    handles = {int(v): bar.vertices[v] + (0.1, 0.0, 0.0) for v in top}
    for method in ("naive", "lse", "arap"):
        deformation.laplacian_edit(bar, handles=handles, anchors=bottom, method=method, iterations=2)
    deformation.laplacian_edit(bar, handles=handles, anchors=bottom, method="arap", energy="spokes", iterations=2)


def _tour_render() -> None:
    from .. import render

    render.precompile_tour()


def _tour_volume() -> None:
    from .. import shapes, volume

    sphere = shapes.icosphere(1)
    for method in volume.METHODS:
        grid = volume.voxelize(sphere, resolution=6, method=method)
    volume.isosurface(grid)


def compile_steps(names: list[str] | None = None, *, enabled: bool = False) -> dict[str, Any]:
    """Run the tour's steps (``names``, default all; a progress bar when ``enabled``); returns the report
    (kernels, compiled, not_reached, cache_dir, seconds, and each step's seconds)."""
    start = time.perf_counter()
    steps = [(name, function) for name, function in tour_steps() if names is None or name in names]
    seconds: dict[str, float] = {}
    with progress("compiling kernels (first run only)", total=len(steps), enabled=enabled) as advance:
        for name, function in steps:
            began = time.perf_counter()
            function()
            seconds[name] = round(time.perf_counter() - began, 2)
            advance(name)
    missing = [f"{k.py_func.__module__}.{k.py_func.__name__}" for k in KERNELS if not k.signatures]
    return {
        "kernels": len(KERNELS),
        "compiled": len(KERNELS) - len(missing),
        "not_reached": missing,
        "cache_dir": cache_dir,
        "seconds": round(time.perf_counter() - start, 2),
        "steps": seconds,
    }


SHARES = (("decimation", "editing", "deformation", "rendering"),)
"""The tour's steps compiled in a second process when the wheel is built (the rest in the first):
about half the compile time each (measured: decimation 35 %, editing 17 %, remeshing 9 %, the
spatial index 9 %, the readers and writers 7 % of the whole)."""


def ship(target: str, *, jobs: int = 2) -> int:
    """Compile every kernel and put the cache in ``target`` with its manifest: the kernels a wheel
    ships (``setup.py`` calls this in the build environment, on the built package).

    With ``jobs=2`` the tour runs in two processes with their own cache folders (numba's cache is
    not safe for two processes adding signatures of one kernel at once), which are then merged;
    a last pass of the whole tour in this process loads them all and compiles whatever is missing.
    Returns 0, or 1 if some kernel was not reached.
    """
    import json
    import os
    import shutil
    import subprocess
    import sys

    from .. import _numba

    if cache_dir is None:
        raise RuntimeError("no writable kernel cache folder to compile the shipped kernels in")
    children = []
    if jobs > 1:
        shares = [[name for name, _ in tour_steps() if name not in SHARES[0]], list(SHARES[0])]
        for share in shares:
            root = tempfile.mkdtemp(prefix="meshforge-kernels-")
            env = {**os.environ, "NUMBA_CACHE_DIR": root}
            code = ("import sys; from meshforge.cli.precompile import compile_steps; r = compile_steps(sys.argv[1:]); "
                    "print('meshforge: compiled', r['steps'], 'in', r['seconds'], 's', file=sys.stderr)")
            children.append((root, subprocess.Popen([sys.executable, "-c", code, *share], env=env)))
        failed = [process.wait() for _, process in children]
        for root, _ in children:
            if not any(failed):
                merge_caches(os.path.join(root, f"src-{_numba.fingerprint}"), cache_dir)
            shutil.rmtree(root, ignore_errors=True)
        if any(failed):
            raise RuntimeError(f"compiling the kernels failed (exit codes {failed})")
    report = compile_steps()
    if os.path.exists(target):
        shutil.rmtree(target)
    shutil.copytree(cache_dir, target, ignore=shutil.ignore_patterns("*.tmp", _numba._ADOPTED))
    with open(os.path.join(target, _numba.SHIPPED_MANIFEST), "w", encoding="utf-8") as manifest:
        json.dump({**_numba.shipped_manifest(), "kernels": report["compiled"]}, manifest, indent=1)
    print(f"meshforge: {report['compiled']} of {report['kernels']} kernels compiled into {target}", file=sys.stderr)
    return 0 if not report["not_reached"] else 1


def merge_caches(source: str, target: str) -> None:
    """Add the compiled signatures of numba's cache folder ``source`` to ``target`` (same layout):
    an index of both gets the union of their entries, each data file renumbered as needed."""
    import os
    import pickle
    import shutil

    from numba.core.serialize import dumps

    for folder, _, names in os.walk(source):
        for name in names:
            if not name.endswith(".nbi"):
                continue
            relative = os.path.relpath(folder, source)
            into = os.path.join(target, relative)
            os.makedirs(into, exist_ok=True)
            base = name[:-len(".nbi")]
            with open(os.path.join(folder, name), "rb") as index:
                version = pickle.load(index)
                stamp, overloads = pickle.loads(index.read())
            merged: dict[Any, str] = {}
            if os.path.exists(os.path.join(into, name)):
                with open(os.path.join(into, name), "rb") as index:
                    if pickle.load(index) != version:
                        continue
                    their_stamp, merged = pickle.loads(index.read())
                    if their_stamp != stamp:
                        continue
            used = set(merged.values())
            for key, data in overloads.items():
                if key in merged:
                    continue
                number = 1
                while f"{base}.{number}.nbc" in used:
                    number += 1
                merged[key] = f"{base}.{number}.nbc"
                used.add(merged[key])
                shutil.copyfile(os.path.join(folder, data), os.path.join(into, merged[key]))
            with open(os.path.join(into, name), "wb") as index:
                pickle.dump(version, index, protocol=-1)
                index.write(dumps((stamp, merged)))  # type: ignore[no-untyped-call]  # numba is unannotated


def run(args: argparse.Namespace) -> int:
    result = compile_steps(enabled=not args.json)
    if args.json:
        print_json(result)
    else:
        print(f"compiled {result['compiled']} of {result['kernels']} kernels in {result['seconds']} s "
              f"(cache: {cache_dir or 'none: no writable folder, kernels compile in every process'})")
        for name in result["not_reached"]:
            print(f"  not reached by the tour: {name}")
    return 0 if not result["not_reached"] else 1
