"""Regenerate the figures of the documentation: ``python docs/figures/make.py [NAME ...]``.

Each figure is a function registered with ``@figure(name, page)`` that returns an image array,
usually ``render(before, compare=after, ...)``; it is written to ``docs/figures/<name>.png`` and
the page shows it with ``![caption](figures/<name>.png)``.  The meshes are the bundled ones
(``meshforge.data``) or generated, so the script runs on a fresh clone.  The viewer's
screenshots need headless Chromium, ChromeDriver and Selenium (they are skipped without them).

Adding a figure for a new page takes a few lines::

    @figure("remeshing", "remeshing.md")
    def remeshing():
        before = mf.data.load("spot").triangulate()
        return render(before, compare=isotropic_remeshing(before), edges=True, size=PAIR)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import meshforge as mf
from meshforge.render import render, save_png

HERE = Path(__file__).resolve().parent
PAIR = (1200, 450)
"""The size of a before/after figure."""
FIGURES: dict = {}


def figure(name: str, page: str):
    """Register a function returning the image of ``docs/figures/<name>.png``, shown on ``page``."""

    def register(function):
        FIGURES[name] = (page, function)
        return function

    return register


def first(value):
    """The mesh of a ``(Mesh, Result)`` pair, or the mesh itself."""
    return value[0] if isinstance(value, tuple) else value


def beside(*images) -> np.ndarray:
    """Images of one height next to each other."""
    return np.concatenate(images, axis=1)


def noisy(mesh, share=0.01, seed=0):
    """``mesh`` with Gaussian noise of ``share`` of its bounding-box diagonal along the normals."""
    from meshforge.geometry.normals import vertex_normals

    rng = np.random.default_rng(seed)
    offsets = rng.normal(scale=share * mesh.bbox_diagonal / np.sqrt(3), size=(mesh.n_vertices, 1))
    return mesh.copy_with(vertices=mesh.vertices + offsets * vertex_normals(mesh))


def spot_triangles():
    return mf.Mesh(mf.data.load("spot").triangulate().vertices, mf.data.load("spot").triangulate().faces)


# ---------------------------------------------------------------------------------------- the pages
@figure("smoothing", "smoothing.md")
def smoothing():
    from meshforge.smoothing import taubin

    rough = noisy(spot_triangles())
    return render(rough, compare=taubin(rough, iterations=10), labels=("1% noise", "Taubin, 10 iterations"),
                  view="iso-back", size=PAIR)


@figure("subdivision", "subdivision.md")
def subdivision():
    from meshforge.subdivision import catmull_clark

    control = mf.data.load("spot_control")
    return render(control, compare=catmull_clark(control, levels=2), edges=True, view="iso-back",
                  labels=("control mesh (tri, quad, pentagon)", "Catmull-Clark, 2 levels"), size=PAIR)


@figure("holes", "holes.md")
def holes():
    from meshforge.repair import fill_holes

    spot = spot_triangles()
    centre = spot.vertices[spot.faces].mean(axis=1)
    diagonal = spot.bbox_diagonal
    cut = np.zeros(spot.n_faces, bool)
    for direction, r in (((1, 1, 1), 0.07), ((1, 0.1, 1), 0.05), ((0.3, 1, 1.2), 0.06), ((1.2, 0.6, 0.2), 0.05)):
        seed = spot.vertices[np.argmax(spot.vertices @ np.array(direction, float))]
        cut |= np.linalg.norm(centre - seed, axis=1) < r * diagonal
    holed, _ = mf.repair.clean(mf.Mesh(spot.vertices, spot.faces[~cut]))
    filled, result = fill_holes(holed)
    return render(holed, compare=filled, edges=True, view="iso", size=PAIR, back_color="#d05030",
                  labels=(f"{len(result.filled)} holes", f"filled: +{result.faces_added} faces (Liepa, C1)"))


@figure("decimation", "decimation.md")
def decimation():
    from meshforge.decimation import decimate

    fine = spot_triangles()
    coarse = first(decimate(fine, ratio=0.1))
    return render(fine, compare=coarse, edges=True, view="iso-back", size=PAIR,
                  labels=(f"{fine.n_faces} triangles", f"QEM to 10%: {coarse.n_faces}"))


@figure("vertex_decimation", "vertex_decimation.md")
def vertex_decimation():
    from meshforge.decimation import vertex_decimation as remove_vertices

    fine = spot_triangles()
    coarse = first(remove_vertices(fine, target_faces=fine.n_faces // 10))
    return render(fine, compare=coarse, edges=True, view="iso-back", size=PAIR,
                  labels=(f"{fine.n_faces} triangles", f"vertex removal to 10%: {coarse.n_faces}"))


@figure("remeshing", "remeshing.md")
def remeshing():
    from meshforge.geometry.quality import mesh_quality
    from meshforge.remeshing import isotropic

    torus = mf.shapes.torus(1.0, 0.35, n_major=100, n_minor=14)
    remeshed, _ = isotropic(torus)
    before, after = mesh_quality(torus), mesh_quality(remeshed)
    return render(torus, compare=remeshed, edges=True, view="iso", size=PAIR,
                  labels=(f"stretched torus: min angle {before.angle_min:.0f}°",
                          f"isotropic, L = mean edge: min angle {after.angle_min:.0f}°"))


@figure("orientation", "orientation.md")
def orientation():
    from meshforge.orientation import orient

    mesh = spot_triangles()
    flipped = np.random.default_rng(1).random(mesh.n_faces) < 0.3
    faces = np.where(flipped[:, None], mesh.faces[:, ::-1], mesh.faces)
    scrambled = mf.Mesh(mesh.vertices, faces)
    return render(scrambled, compare=first(orient(scrambled)), back_color="#d8432f", view="iso-back", size=PAIR,
                  labels=("30% of the faces flipped (back sides red)", "orient"))


@figure("repair", "repair.md")
def repair():
    from meshforge.repair import repair as fix

    mesh = mf.data.load("multibody")
    return render(mesh, compare=first(fix(mesh)), back_color="#d8432f", edges=True, size=PAIR,
                  labels=("two solids, one inside out (back sides red)", "repair"))


@figure("curvature", "curvature.md")
def curvature():
    mesh = spot_triangles()
    half = (PAIR[0] // 2, PAIR[1])
    return beside(render(mesh, color="curvature", view="iso-back", size=half),
                  render(mesh, color="gaussian-curvature", view="iso-back", size=half))


@figure("normals", "normals.md")
def normals():
    from meshforge.subdivision import loop

    mesh = loop(mf.shapes.icosahedron())
    half = (PAIR[0] // 2, PAIR[1])
    return beside(render(mesh, shading="flat", labels=["flat: face normals"], size=half),
                  render(mesh, shading="smooth", labels=["smooth: angle-weighted vertex normals"], size=half))


@figure("quality", "quality.md")
def quality():
    from meshforge.decimation import decimate

    fine = spot_triangles()
    return render(fine, compare=first(decimate(fine, ratio=0.05)), color="quality", edges=True, view="iso-back",
                  labels=("Spot, triangulated", "QEM to 5%"), size=PAIR)


@figure("spatial", "spatial.md")
def spatial():
    from meshforge.decimation import decimate

    fine = spot_triangles()
    return render(fine, compare=first(decimate(fine, ratio=0.02)), color="distance", view="iso-back", size=PAIR,
                  labels=("distance to the decimated mesh", "decimated to 2%: distance to the input"))


@figure("halfedge", "halfedge.md")
def halfedge():
    mesh = spot_triangles()
    return render(mesh, compare=mf.data.load("hole_capsule"), color="valence", edges=True, size=PAIR,
                  labels=("valence of Spot's triangles", "hole_capsule: boundary loops"))


@figure("interop", "interop.md")
def interop():
    from meshforge.interop.layout import triangulate_with_map

    quads = mf.data.load("spot")
    triangles, face_map = triangulate_with_map(quads)  # what trimesh, Open3D and glTF hold
    return render(quads, compare=triangles, edges=True, view="iso-back", size=PAIR,
                  labels=(f"{quads.n_faces} quads", f"{triangles.n_faces} triangles, mapped back to "
                                                             f"{face_map.source_face.max() + 1} quads"))


@figure("render", "render.md")
def rendering():
    mesh = spot_triangles()
    third = (PAIR[0] // 3, PAIR[1])
    return beside(render(mesh, view="iso-back", size=third, labels=["smooth"]),
                  render(mesh, view="iso-back", size=third, shading="flat", edges=True, labels=["flat, edges"]),
                  render(mesh, view="iso-back", size=third, color="quality", labels=["quality"]))


@figure("histograms", "render.md")
def info_histograms():
    from meshforge.render import histograms

    return histograms(spot_triangles(), size=(1200, 360))


@figure("batch", "batch.md")
def batch():
    from meshforge import pipeline

    torus = mf.shapes.torus(n_major=120, n_minor=40)
    noise = np.random.default_rng(3).normal(scale=0.004, size=torus.vertices.shape)
    mesh = torus.copy_with(vertices=torus.vertices + noise)
    out, _ = pipeline.run(mesh, ["repair", "decimate --ratio 0.1", "smooth --method taubin --iterations 10"])
    return render(mesh, compare=out, edges=True, view="iso", size=PAIR,
                  labels=(f"input: {mesh.n_faces} noisy triangles", f"repair, decimate 10%, smooth: {out.n_faces}"))


def viewer_screenshots() -> list[str]:
    """docs/figures/viewer.png and viewer_side.png: the page in headless Chromium."""
    from meshforge import viewer
    from meshforge.subdivision import catmull_clark
    from meshforge.viewer.browser import Browser, available

    if not available():
        print("viewer screenshots skipped: Chromium, ChromeDriver or Selenium missing")
        return []
    control = mf.data.load("spot_control")
    written = []
    with Browser(size=(1200, 700)) as browser, viewer.serve(control, catmull_clark(control, levels=2),
                                                             labels=["spot_control_mesh.obj", "Catmull-Clark x2"],
                                                             view="iso-back") as server:
        browser.open(server.url)
        browser.driver.find_element("id", "mf-edges").click()
        browser.wait_frame()
        _wait_info(browser)
        written.append(_shot(browser, "viewer"))
        browser.driver.find_element("id", "mf-side").click()
        from selenium.webdriver.support.ui import Select

        Select(browser.driver.find_element("id", "mf-field")).select_by_value("quality")
        browser.driver.execute_async_script(
            "const done = arguments[0]; const wait = () => window.meshforge.viewer.fields.quality ? done()"
            " : setTimeout(wait, 50); wait();")
        browser.wait_frame()
        written.append(_shot(browser, "viewer_side"))
    return written


def _wait_info(browser) -> None:
    browser.driver.execute_async_script(
        "const done = arguments[0]; const wait = () => (window.meshforge.viewer.infos || []).length ? done()"
        " : setTimeout(wait, 50); wait();")


def _shot(browser, name: str) -> str:
    path = HERE / f"{name}.png"
    path.write_bytes(browser.screenshot())
    return str(path)


@figure("volume", "volume.md")
def volume():
    from meshforge.volume import repair_volumetric

    before = mf.data.load("hole_capsule").triangulate()  # three holes
    after, _ = repair_volumetric(before, resolution=48)
    return render(before, compare=after, edges=True, view="iso-back", size=PAIR)


@figure("booleans", "booleans.md")
def booleans():
    from meshforge import booleans as ops
    from meshforge.shapes import icosphere, torus

    sphere = icosphere(4)
    ring = torus(0.9, 0.3, n_major=96, n_minor=32)
    ring = mf.Mesh(ring.vertices[:, [0, 2, 1]] + (0.0, 0.0, 0.2), ring.faces)
    return render(ops.difference(sphere, ring), compare=ops.union(sphere, ring), size=PAIR)


# ---------------------------------------------------------------------------------------- spectral (i17-spectral)
@figure("spectral", "spectral.md")
def spectral():
    from meshforge.filters import spectral_sharpen
    from meshforge.spectral import low_pass, manifold_harmonics

    spot = spot_triangles()
    harmonics = manifold_harmonics(spot, modes=300)
    panels = [low_pass(spot, modes=k, harmonics=harmonics) for k in (10, 30, 100, 300)]
    enhanced = spectral_sharpen(spot, band=(30, 299), gain=2.0, harmonics=harmonics)
    return render(panels[0], compare=[*panels[1:], spot, enhanced],
                  labels=("10 modes", "30 modes", "100 modes", "300 modes", "input (2,930 vertices)",
                          "modes 30-299 x2"), view="iso-back", size=(1800, 380))


# ------------------------------------------------------------------------------ deformation (i17-deform)
@figure("deformation", "deformation.md")
def deformation():
    from meshforge.deformation import laplacian_edit

    bar = mf.shapes.cylinder(radius=0.2, height=2.0, n_around=24, n_along=40)
    z = bar.vertices[:, 2]
    top, bottom = z > 2.0 - 1e-9, z < 1e-9
    angle = np.radians(90)
    pivot = np.array([0.8, 0.0, 1.2])          # bend the top ring a quarter turn about this axis (along y)
    turn = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    handles = {int(v): turn @ (bar.vertices[v] - pivot) + pivot for v in np.flatnonzero(top)}
    edited = [laplacian_edit(bar, handles=handles, anchors=bottom, method=method, iterations=50)
              for method in ("naive", "lse", "arap")]
    return render(bar, compare=edited, up="z", view="front", size=(1200, 450),
                  labels=("rest", "naive", "LSE (2004)", "ARAP (2007)"))


# ---------------------------------------------------------------------------------------- warps and filters
def _bar():
    """A closed quad box 0.6 x 0.6 x 3 with 8 x 8 x 40 cells (a bar to twist and bend)."""
    from meshforge import subdivision, warps

    box = warps.scale(mf.shapes.cube(), factor=[0.3, 0.3, 1.5], center=[0, 0, 0])
    return subdivision.midpoint(box, levels=3)


@figure("warps", "warps.md")
def warps_figure():
    from meshforge import warps

    bar = _bar()
    twisted = warps.twist(bar, angle=180, axis="z")
    bent = warps.bend(twisted, angle=120, axis="z", toward="x")
    return render(twisted, compare=bent, labels=("twist 180° about z", "then bend 120° toward x"),
                  edges=True, view="front", up="z", size=PAIR)


@figure("filters", "filters.md")
def filters_figure():
    from meshforge import filters, subdivision

    football = filters.truncate(mf.shapes.icosahedron())
    cube = subdivision.midpoint(mf.shapes.cube(), levels=2)
    beveled = filters.bevel(cube, width=0.15, feature_angle=45)
    return render(football, compare=beveled, edges=True, view="iso", size=PAIR, shading="flat",
                  labels=("truncate(icosahedron): 12 pentagons, 20 hexagons", "bevel(feature_angle=45)"))


def main(names) -> None:
    chosen = names or list(FIGURES) + ["viewer"]
    for name in chosen:
        if name == "viewer":
            for path in viewer_screenshots():
                print(f"wrote {path}")
            continue
        page, function = FIGURES[name]
        path = HERE / f"{name}.png"
        save_png(function(), path)
        print(f"wrote {path} (shown on docs/{page})")


if __name__ == "__main__":
    main(sys.argv[1:])
