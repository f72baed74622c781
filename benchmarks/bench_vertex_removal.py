"""Vertex decimation (Schroeder et al. 1992): meshforge's vertex removal vs meshforge's QEM and VTK's vtkDecimatePro.

Inputs: skull.obj (100,002 F) and igea.ply (268,686 F) from ../shared/meshes, decimated to 10 %
and 1 % of their faces.  Quality as in ``bench_decimation.py``: Metro-style symmetric Hausdorff
and RMS distance to the input (``surface_distance``, 10 samples per face of each mesh plus its
vertices) relative to the bounding-box diagonal; faces left; manifoldness (``meshforge.analyze``).
Times include each library's conversions from numpy arrays.

vtkDecimatePro is VTK's descendant of the 1992 algorithm (vertex classification and the
average-plane / boundary-line errors, but the vertex goes by an edge collapse instead of loop
splitting, and errors accumulate).  It runs twice, with ``PreserveTopology`` on and
``Splitting`` off (no tears): with VTK's default feature angle of 15°, and with 180° (no
feature edges, like meshforge's default).

    python benchmarks/bench_vertex_removal.py [--quick]
"""

from __future__ import annotations

import sys

import numpy as np
from bench_decimation import quality_of
from harness import Table, shared_triangles, vtk_polydata

import meshforge as mf
from meshforge.decimation import decimate
from meshforge.decimation._vertex_removal import vertex_decimation


def vtk_decimate_pro(vertices: np.ndarray, faces: np.ndarray, target: int, feature_angle: float):
    """vtkDecimatePro to ``target`` faces, topology preserved, no splitting; returns (vertices, faces)."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    polydata = vtk_polydata(vertices, faces)
    decimator = vtk.vtkDecimatePro()
    decimator.SetInputData(polydata)
    decimator.SetTargetReduction(1.0 - target / len(faces))
    decimator.PreserveTopologyOn()
    decimator.SplittingOff()
    decimator.BoundaryVertexDeletionOn()
    decimator.SetFeatureAngle(feature_angle)
    decimator.Update()
    out = decimator.GetOutput()
    return (vtk_to_numpy(out.GetPoints().GetData()).astype(np.float64),
            vtk_to_numpy(out.GetPolys().GetConnectivityArray()).reshape(-1, 3))


def add_cases(table: Table, mesh: mf.Mesh, target: int) -> None:
    v = np.array(mesh.vertices, dtype=np.float64)
    f = np.array(mesh.faces, dtype=np.int32)
    quality = quality_of(mesh)

    def meshforge_run(function):
        def run():
            out, _ = function(mf.Mesh(v, f), target_faces=target)
            return out.vertices, out.faces

        return run

    table.add("meshforge vertex_decimation", meshforge_run(vertex_decimation), quality=quality)
    table.add("meshforge decimate (qem)", meshforge_run(decimate), quality=quality)
    for angle in (15.0, 180.0):
        table.add(f"vtk vtkDecimatePro (feature angle {angle:g})",
                  lambda angle=angle: vtk_decimate_pro(v, f, target, angle), quality=quality, requires="vtk")


def main(argv) -> None:
    names = ["skull.obj"] if "--quick" in argv else ["skull.obj", "igea.ply"]
    # Warm the kernels (first compilation, or loading them from the cache) outside the timings.
    vertex_decimation(mf.shapes.icosphere(3), ratio=0.5)
    decimate(mf.shapes.icosphere(3), ratio=0.5)
    for name in names:
        mesh = shared_triangles(name)
        if mesh is None:
            continue
        for ratio in (0.1, 0.01):
            target = round(ratio * mesh.n_faces)
            table = Table(f"vertex decimation to {ratio:.0%} - {name} ({mesh.n_faces} -> {target} faces)",
                          warmup=1, repeat=3)
            add_cases(table, mesh, target)
            table.print()


if __name__ == "__main__":
    main(sys.argv[1:])
