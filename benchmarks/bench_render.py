"""Rendering a mesh to an image without a GPU: meshforge's rasterizer against VTK and Open3D offscreen.

Meshes of 10k, 100k and 1M triangles (tori with exact counts; igea Loop-subdivided once, 1.07M,
when ../shared/meshes is there) at 1024x768.  Every case goes from the mesh's arrays to an
RGB array in memory, each time:

- meshforge ``render``: vertex normals, 2x2 supersampling (4 samples per pixel), smooth shading;
  also flat shading with the wireframe; one thread.
- VTK (``vtkRenderWindow`` offscreen, EGL on Mesa's llvmpipe): polydata from the arrays, normals
  (``vtkPolyDataNormals``), render, read the pixels back; and the frame alone on a built scene.
- Open3D (``OffscreenRenderer``, Filament on Vulkan, Mesa's lavapipe): a TriangleMesh from the
  arrays, its vertex normals, add to the scene, render to an image; and the frame alone.

The peers' GL/Vulkan drivers are Mesa's LLVM rasterizers, which use every core (2 here); they
need Debian's libegl-mesa0 (VTK) and libvulkan1 + mesa-vulkan-drivers (Open3D); a peer that
cannot start says so in its row.  Then the viewer: milliseconds from navigation to the first
frame in headless Chromium (WebGL2 on SwiftShader, also a CPU rasterizer) when Chromium,
ChromeDriver and Selenium are installed.

Run: ``python benchmarks/bench_render.py [--quick]``.
"""

from __future__ import annotations

import sys

import numpy as np

import meshforge as mf
from harness import Table, have, shared_triangles, vtk_polydata
from meshforge.render import render

SIZE = (1024, 768)


def meshes(quick: bool):
    yield "torus 10k", mf.shapes.torus(n_major=100, n_minor=50)
    yield "torus 100k", mf.shapes.torus(n_major=320, n_minor=157)
    if quick:
        return
    yield "torus 1M", mf.shapes.torus(n_major=1000, n_minor=500)
    igea = shared_triangles("igea.ply")
    if igea is not None:
        from meshforge.subdivision import loop

        big = loop(igea)
        yield f"igea Loop x1 {big.n_faces // 1000}k", mf.Mesh(big.vertices, big.faces)


def covered(image) -> dict:
    """Share of the image that is not the background (the framing of each library)."""
    image = np.asarray(image)
    corner = image[0, 0].astype(int)
    return {"covered": float(np.mean(np.abs(image[..., :3].astype(int) - corner[:3]).max(axis=-1) > 8))}


def add_meshforge(table: Table, mesh) -> None:
    table.add("meshforge render (smooth, 4 spp)", lambda: render(mesh, size=SIZE), quality=covered)
    table.add("meshforge render (flat, edges, 4 spp)", lambda: render(mesh, size=SIZE, shading="flat", edges=True),
              quality=covered)
    table.add("meshforge render (smooth, 1 spp)", lambda: render(mesh, size=SIZE, supersample=1), quality=covered)


def _camera_of(mesh):
    from meshforge.render import fit_camera

    return fit_camera(mesh.vertices, "iso", aspect=SIZE[0] / SIZE[1])


def add_vtk(table: Table, mesh) -> None:
    if not have("vtk"):
        table.add("VTK offscreen", lambda: None, requires="vtk")
        return
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    camera = _camera_of(mesh)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(*SIZE)
    renderer = vtk.vtkRenderer()
    renderer.SetBackground(1, 1, 1)
    window.AddRenderer(renderer)

    def scene():
        normals = vtk.vtkPolyDataNormals()
        normals.SetInputData(vtk_polydata(mesh.vertices, mesh.faces))
        normals.SplittingOff()
        mapper = vtk.vtkPolyDataMapper()
        mapper.SetInputConnection(normals.GetOutputPort())
        actor = vtk.vtkActor()
        actor.SetMapper(mapper)
        renderer.RemoveAllViewProps()
        renderer.AddActor(actor)
        active = renderer.GetActiveCamera()
        active.SetPosition(*camera.eye)
        active.SetFocalPoint(*camera.target)
        active.SetViewUp(*camera.up)
        active.SetViewAngle(camera.fov)
        renderer.ResetCameraClippingRange()

    def frame():
        window.Render()
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.ReadFrontBufferOff()
        grab.Update()
        image = grab.GetOutput()
        width, height, _ = image.GetDimensions()
        return vtk_to_numpy(image.GetPointData().GetScalars()).reshape(height, width, -1)[::-1]

    def full():
        scene()
        return frame()

    table.add("VTK offscreen (EGL, llvmpipe): arrays to image", full, quality=covered)
    table.add("VTK offscreen: frame only", frame, quality=covered)


_OPEN3D: dict = {}


def add_open3d(table: Table, mesh) -> None:
    if not have("open3d"):
        table.add("Open3D OffscreenRenderer", lambda: None, requires="open3d")
        return
    import open3d as o3d

    camera = _camera_of(mesh)

    def renderer():  # one per process: Filament hangs when a second one starts
        if "renderer" not in _OPEN3D:
            _OPEN3D["renderer"] = o3d.visualization.rendering.OffscreenRenderer(*SIZE)
        return _OPEN3D["renderer"]

    def scene():
        r = renderer()
        r.scene.clear_geometry()
        triangles = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(mesh.vertices)),
                                              o3d.utility.Vector3iVector(mesh.faces.astype(np.int32)))
        triangles.compute_vertex_normals()
        material = o3d.visualization.rendering.MaterialRecord()
        material.shader = "defaultLit"
        r.scene.add_geometry("mesh", triangles, material)
        r.scene.set_background([1, 1, 1, 1])
        r.setup_camera(camera.fov, camera.target, camera.eye, camera.up)

    def frame():
        return np.asarray(renderer().render_to_image())

    def full():
        scene()
        return frame()

    table.add("Open3D OffscreenRenderer (Filament, lavapipe): arrays to image", full, quality=covered)
    table.add("Open3D OffscreenRenderer: frame only", frame, quality=covered)


def viewer_load(quick: bool) -> None:
    from meshforge import viewer
    from meshforge.viewer.browser import Browser, available

    if not available():
        print("\nviewer load time: skipped (Chromium, ChromeDriver or Selenium not installed)")
        return
    print("\n**viewer: ms from navigation to the first frame, headless Chromium 1024x768 (WebGL2 on SwiftShader)**\n")
    print("| mesh | buffers fetched | textures uploaded | first frame | bytes sent |")
    print("|---|---|---|---|---|")
    with Browser(size=SIZE) as browser:
        for name, mesh in meshes(quick):
            with viewer.serve(mesh) as server:
                # the buffers are built before the clock starts: the page's own time
                sent = sum(len(server.scene.geometry(0, b)) for b in ("positions", "normals", "triangles"))
                browser.open(server.url + "?ui=0", timeout=600)  # warm: the browser's shader cache
                timings = browser.open(server.url + "?ui=0", timeout=600)
            print(f"| {name} | {timings['dataMs']:.0f} | {timings['uploadMs']:.0f} | "
                  f"{timings['firstFrameMs']:.0f} | {sent / 1e6:.1f} MB |", flush=True)


def main(argv) -> None:
    quick = "--quick" in argv
    render(mf.shapes.icosphere(2), size=(64, 48), edges=True, shading="flat")  # compile or load the kernels
    render(mf.shapes.icosphere(2), size=(64, 48))
    for name, mesh in meshes(quick):
        table = Table(f"render {name} ({mesh.n_faces} triangles) at {SIZE[0]}x{SIZE[1]}", warmup=1, repeat=3)
        add_meshforge(table, mesh)
        add_vtk(table, mesh)
        add_open3d(table, mesh)
        table.print()
    viewer_load(quick)


if __name__ == "__main__":
    main(sys.argv[1:])
