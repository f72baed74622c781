"""Voxelize a mesh: the voxels whose centres lie inside the solid it bounds, as a bit-packed .npz.

Methods (see docs/volume.md): winding (default; generalized winding numbers, robust to holes,
double walls and flipped parts), parity (crossing count along rays: keeps cavities) and stabbing
(between first and last hit: robust to double walls, fills cavities); parity and stabbing vote
over --directions rays per voxel (Nooruddin & Turk 2003).  `meshforge isosurface` turns the grid
back into a mesh.

Examples:
  meshforge voxelize scan.ply -o scan.npz --resolution 128
  meshforge voxelize part.stl -o part.npz --voxel-size 0.5 --method parity --directions 13
  meshforge voxelize part.stl -o part.npz --resolution 64 --distance --json
"""

from __future__ import annotations

import argparse
import time

from ..errors import ParameterError
from ._common import add_input, add_json_flag, print_json, progress

NAME = "voxelize"
HELP = "voxelize a mesh (winding number, parity, ray stabbing) into a .npz occupancy grid"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    parser.add_argument("-o", "--output", metavar="OUT.npz", required=True,
                        help="voxel grid to write (.npz: occupancy bit-packed, origin, voxel size)")
    size = parser.add_mutually_exclusive_group(required=True)
    size.add_argument("--voxel-size", type=float, metavar="S", help="voxel edge, in mesh units")
    size.add_argument("--resolution", type=int, metavar="N", help="voxels along the longest side of the bounding box")
    parser.add_argument("--method", choices=["winding", "parity", "stabbing"], default="winding",
                        help="inside test (default winding)")
    parser.add_argument("--directions", type=int, choices=[1, 3, 13], default=3,
                        help="rays per voxel for parity and stabbing, combined by majority vote: +x; the 3 axes "
                             "(default); axes, face and body diagonals")
    parser.add_argument("--padding", type=int, default=2, metavar="N", help="empty voxels on every side (default 2)")
    parser.add_argument("--distance", action="store_true",
                        help="also store signed distances to the surface (float32, exact within --band voxels)")
    parser.add_argument("--band", type=float, default=3.0, metavar="B",
                        help="width of the exact distance band, in voxels (default 3)")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..io import load
    from ..volume import voxelize

    if not str(args.output).lower().endswith(".npz"):
        raise ParameterError(f"--output must be a .npz file, got {args.output!r}")
    mesh = load(args.input)
    start = time.perf_counter()
    with progress("voxelizing", total=100, enabled=not args.json) as advance:
        done = [0]

        def report(step: int, total: int) -> None:
            percent = int(100 * step / max(total, 1))
            for _ in range(percent - done[0]):
                advance(args.method)
            done[0] = max(done[0], percent)

        grid = voxelize(mesh, voxel_size=args.voxel_size, resolution=args.resolution, method=args.method,
                        directions=args.directions, padding=args.padding, distance=args.distance,
                        band=args.band, progress=report)
    seconds = time.perf_counter() - start
    grid.save(args.output)
    summary = {"input": args.input, "output": args.output, "method": args.method, "directions": args.directions,
               "shape": list(grid.shape), "voxel_size": grid.voxel_size, "origin": grid.origin.tolist(),
               "filled_voxels": grid.filled, "volume": grid.volume, "mesh_volume": mesh.volume
               if mesh.is_triangle_mesh else None, "distance": grid.distance is not None,
               "seconds": round(seconds, 6)}
    if args.json:
        print_json(summary)
    else:
        nx, ny, nz = grid.shape
        print(f"wrote {args.output}: {nx}x{ny}x{nz} voxels of {grid.voxel_size:.6g}, {grid.filled} filled "
              f"(volume {grid.volume:.6g}) by {args.method} in {seconds:.3f} s")
    return 0
