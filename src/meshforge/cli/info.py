"""Print what a mesh file holds: counts, topology and geometry.

Counts (vertices, edges, faces by degree), connected components, boundary loops, non-manifold
edges and vertices, orientation consistency, Euler characteristic and genus, whether it is
closed, area, volume (closed meshes), bounding box, edge-length statistics, and the number of
duplicate, degenerate and unreferenced elements.  Exit status is 0 even for a broken mesh:
the report says what is wrong and which command fixes it.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from ._common import FORMATS, Report, add_json_flag, fmt, print_json

if TYPE_CHECKING:
    from ..mesh import Mesh

SELF_INTERSECTION_LIMIT = 200_000
"""Faces above which ``info`` skips the self-intersection count (it says so): the count builds a BVH."""

NAME = "info"
HELP = "print counts, topology and geometry of a mesh file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help=f"mesh file to inspect ({FORMATS})")
    parser.add_argument("--elements", action="store_true",
                        help="also list the offending elements (non-manifold edges/vertices, inconsistent edges)")
    parser.add_argument("--plot", metavar="OUT.png",
                        help="also write histograms of corner angles, triangle quality and valence to a PNG file")
    parser.add_argument("--no-self-intersections", action="store_true",
                        help=f"skip counting the faces that cross each other (skipped anyway above "
                             f"{SELF_INTERSECTION_LIMIT:,} faces)")
    add_json_flag(parser)


def report(path: str | os.PathLike[str], *, elements: bool = False, self_intersections: bool = True) -> Report:
    """The info report of one file as a plain dict (what ``--json`` prints)."""
    from ..analysis import analyze
    from ..geometry import geometry_summary
    from ..geometry.quality import quality_section
    from ..io import load_with_report

    mesh, read = load_with_report(path)
    topology = analyze(mesh)
    geometry = geometry_summary(mesh, closed=topology.closed and topology.oriented)
    return {
        "file": str(path),
        "read": read,
        **topology.to_dict(elements=elements),
        "geometry": geometry.to_dict(),
        "quality": quality_section(mesh),
        "self_intersections": _self_intersections(mesh) if self_intersections else {"skipped": "asked"},
        "attributes": {
            "vertex": sorted(mesh.vertex_attributes),
            "face": sorted(mesh.face_attributes),
            "corner": sorted(mesh.corner_attributes),
        },
    }


def _self_intersections(mesh: Mesh) -> Report:
    """The pairs and faces that cross each other, or why they were not counted."""
    if mesh.n_faces > SELF_INTERSECTION_LIMIT:
        return {"skipped": f"more than {SELF_INTERSECTION_LIMIT:,} faces"}
    from ..repair import self_intersections

    pairs = self_intersections(mesh)
    return {"pairs": int(len(pairs)), "faces": int(len(set(pairs.ravel().tolist())))}


def advice(r: Report) -> list[str]:
    hints = []
    if r["nonmanifold_edges"] or r["nonmanifold_vertices"] or r["degenerate_faces"] or r["duplicate_faces"]:
        hints.append("run `meshforge repair` to split non-manifold elements and drop degenerate/duplicate faces")
    if r["self_intersections"].get("pairs"):
        hints.append("run `meshforge repair --self-intersections remove` to cut out and refill crossing faces")
    if not r["oriented"]:
        hints.append("run `meshforge orient` to make the face orientation consistent")
    return hints


def run(args: argparse.Namespace) -> int:
    r = report(args.file, elements=args.elements, self_intersections=not args.no_self_intersections)
    if args.plot:
        from ..io import load
        from ..render import histograms, save_png

        save_png(histograms(load(args.file)), args.plot)
        r["plot"] = args.plot
    if args.json:
        print_json(r)
        return 0
    g = r["geometry"]
    degrees = ", ".join(f"{_degree_name(k)} {v}" for k, v in sorted(r["face_degrees"].items(), key=lambda kv: int(kv[0])))
    lines = [
        f"{r['file']} ({r['read'].get('format', '?')})",
        f"  vertices            {r['vertices']}  (unreferenced {r['unreferenced_vertices']}, "
        f"duplicate positions {r['duplicate_vertices']})",
        f"  edges               {r['edges']}  (boundary {r['boundary_edges']}, non-manifold {r['nonmanifold_edges']})",
        f"  faces               {r['faces']}  ({degrees or 'none'}; degenerate {r['degenerate_faces']}, "
        f"duplicate {r['duplicate_faces']})",
        f"  components          {r['components']} through vertices, {r['components_edge']} through edges",
        f"  boundary loops      {r['boundary_loops']}",
        f"  non-manifold verts  {r['nonmanifold_vertices']}",
        f"  orientation         {'consistent' if r['oriented'] else str(r['inconsistent_edges']) + ' inconsistent edges'}",
        f"  closed              {'yes' if r['closed'] else 'no'}",
        f"  euler characteristic {r['euler']}" + (f", genus {r['genus']}" if r.get("genus") is not None else ""),
        f"  area                {fmt(g['area'])}",
        f"  volume              {fmt(g['volume']) if g['volume'] is not None else '- (not closed and oriented)'}",
        f"  bounding box        {_vec(g['bbox_min'])} .. {_vec(g['bbox_max'])}  (diagonal {fmt(g['bbox_diagonal'])})",
        f"  edge length         min {fmt(g['edge_length_min'])}  mean {fmt(g['edge_length_mean'])}  "
        f"max {fmt(g['edge_length_max'])}  std {fmt(g['edge_length_std'])}",
        f"  zero-area faces     {g['zero_area_faces']}",
        f"  self-intersections  {_crossing_line(r['self_intersections'])}",
    ]
    lines += _quality_lines(r["quality"])
    ignored = r["read"].get("ignored_lines")
    if ignored:
        lines.append(f"  ignored lines       {ignored} ({', '.join(f'{k} {v}' for k, v in r['read'].get('ignored_line_kinds', {}).items())})")
    attributes = [f"{where}:{name}" for where, names in r["attributes"].items() for name in names]
    if attributes:
        lines.append(f"  attributes          {', '.join(attributes)}")
    if args.elements:
        for key in ("nonmanifold_edge_list", "nonmanifold_vertex_list", "inconsistent_edge_list"):
            if r.get(key):
                lines.append(f"  {key.replace('_', ' ')}: {r[key][:50]}{' …' if len(r[key]) > 50 else ''}")
    lines += [f"  hint: {h}" for h in advice(r)]
    if args.plot:
        lines.append(f"  wrote {args.plot}: histograms of corner angles, triangle quality and valence")
    print("\n".join(lines))
    return 0


def _crossing_line(x: Report) -> str:
    if "skipped" in x:
        return f"not counted ({x['skipped']})"
    return f"{x['faces']} faces in {x['pairs']} crossing pairs" if x["pairs"] else "none"


def _quality_lines(q: Report) -> list[str]:
    if "q_mean" not in q:
        return [f"  quality             {q.get('note', '-')}"]
    return [
        f"  triangle quality    Q min {fmt(q['q_min'])}  mean {fmt(q['q_mean'])}  (1 = equilateral)",
        f"  angles              min {fmt(q['angle_min'])}  max {fmt(q['angle_max'])} deg;  "
        f"{100 * q['share_min_angle_below_30']:.1f}% with an angle < 30, "
        f"{100 * q['share_max_angle_above_120']:.1f}% with an angle > 120",
        f"  regular vertices    {100 * q['regular_vertex_share']:.1f}% (valence 6 inside, 4 on the boundary)",
    ]


def _degree_name(k: int) -> str:
    return {3: "tri", 4: "quad", 5: "pent", 6: "hex"}.get(int(k), f"{k}-gon")


def _vec(v: Iterable[Any]) -> str:
    return "(" + ", ".join(fmt(x) for x in v) + ")"
