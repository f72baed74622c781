"""Extract the surface of a voxel grid (.npz from `meshforge voxelize`) by marching cubes.

The output is welded, closed, manifold and oriented outwards, in the grid's world coordinates.
Grids with signed distances give their zero set; occupancy grids the level 0.5 after the 3x3x3
Gaussian filter of Nooruddin & Turk 2003 (--no-filter: the voxel staircase).

Examples:
  meshforge isosurface scan.npz -o scan_surface.ply
  meshforge isosurface part.npz -o part.obj --level 0.4 --no-filter --json
"""

from __future__ import annotations

import argparse
import time

from ._common import add_ascii_flag, add_json_flag, add_output, print_json, progress

NAME = "isosurface"
HELP = "marching cubes on a .npz voxel grid: a closed manifold mesh"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="IN.npz", help="voxel grid written by `meshforge voxelize`")
    add_output(parser)
    parser.add_argument("--level", type=float, metavar="L",
                        help="iso-value (default 0 for signed distances, 0.5 for occupancy)")
    parser.add_argument("--no-filter", action="store_true",
                        help="occupancy grids: skip the 3x3x3 Gaussian filter (a staircase through voxel faces)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..analysis import analyze
    from ..io import save
    from ..volume import VoxelGrid, isosurface

    grid = VoxelGrid.load(args.input)
    start = time.perf_counter()
    with progress("marching cubes", total=grid.shape[0], enabled=not args.json) as advance:
        done = [0]

        def report(planes: int, total: int) -> None:
            for _ in range(planes - done[0]):
                advance()
            done[0] = planes

        mesh = isosurface(grid, level=args.level, filter=not args.no_filter, progress=report)
    seconds = time.perf_counter() - start
    if mesh.n_faces == 0:
        from ..errors import ParameterError

        raise ParameterError(f"--level {args.level} gives no surface: the grid's values do not cross it")
    save(mesh, args.output, binary=not args.ascii)
    topology = analyze(mesh)
    summary = {"input": args.input, "output": args.output, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
               "closed": topology.closed, "manifold": topology.manifold, "volume": mesh.volume,
               "seconds": round(seconds, 6)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output}: {mesh.n_vertices} vertices, {mesh.n_faces} faces, "
              f"{'closed' if topology.closed else 'open'}, {'manifold' if topology.manifold else 'NOT manifold'}, "
              f"volume {mesh.volume:.6g} in {seconds:.3f} s")
    return 0
