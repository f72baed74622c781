"""Measure the distance between two surfaces as Metro does (Cignoni et al. 1998).

Samples A area-uniformly (10 samples per face by default, plus its vertices), finds each
sample's closest point on B, and prints the maximum (Hausdorff), mean and RMS distance; then the
same from B to A and both combined.  Figures are absolute and in percent of A's bounding-box
diagonal.  Polygon meshes are triangulated first (the distance to a planar polygon is the
distance to its triangles).
"""

from __future__ import annotations

import argparse
from typing import Any

from ._common import Advance, add_json_flag, fmt, print_json, progress

NAME = "distance"
HELP = "Hausdorff, mean and RMS distance between two surfaces (Metro)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("a", metavar="A", help="first mesh file (its bounding-box diagonal scales the %% figures)")
    parser.add_argument("b", metavar="B", help="second mesh file")
    parser.add_argument("--samples", type=_count, default=None, metavar="N",
                        help="area-uniform samples per direction (default: 10 x the faces of the sampled mesh)")
    parser.add_argument("--one-sided", action="store_true", help="measure only from A to B")
    parser.add_argument("--no-vertices", action="store_true", help="do not add the vertices to the samples")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the random sampling (default 0)")
    add_json_flag(parser)


def report(path_a: str, path_b: str, *, samples: int | None = None, symmetric: bool = True,
           include_vertices: bool = True, seed: int = 0, advance: Advance) -> dict[str, Any]:
    """The distance report as a plain dict (what ``--json`` prints); ``advance`` ticks 3 times."""
    from ..geometry.distance import surface_distance
    from ..io import load

    a = load(path_a).triangulate()
    advance(f"read {a.n_faces} faces")
    b = load(path_b).triangulate()
    advance(f"read {b.n_faces} faces")
    result = surface_distance(a, b, samples=samples, symmetric=symmetric, include_vertices=include_vertices,
                              seed=seed)
    advance("done")
    return {"a": str(path_a), "b": str(path_b), **result.to_dict()}


def run(args: argparse.Namespace) -> int:
    with progress("distance", total=3, enabled=not args.json) as advance:
        r = report(args.a, args.b, samples=args.samples, symmetric=not args.one_sided,
                   include_vertices=not args.no_vertices, seed=args.seed, advance=advance)
    if args.json:
        print_json(r)
        return 0
    lines = [
        f"A {r['a']}",
        f"B {r['b']}",
        f"bounding-box diagonal of A: {fmt(r['diagonal'])}",
        f"  {'':<10} {'Hausdorff':>24} {'mean':>24} {'RMS':>24} {'samples':>16}",
    ]
    for key, label in (("a_to_b", "A -> B"), ("b_to_a", "B -> A"), ("symmetric", "symmetric")):
        d = r[key]
        if d is None:
            continue
        cells = [f"{fmt(d[name])} ({_percent(d[name + '_relative'])})" for name in ("hausdorff", "mean", "rms")]
        samples = f"{d['samples']} + {d['vertex_samples']} v"
        lines.append(f"  {label:<10} {cells[0]:>24} {cells[1]:>24} {cells[2]:>24} {samples:>16}")
    print("\n".join(lines))
    return 0


def _count(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError("must be a non-negative integer")
    return value


def _percent(value: float) -> str:
    return f"{100 * value:.4g}%"
