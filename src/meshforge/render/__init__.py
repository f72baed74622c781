"""Pictures of meshes without a GPU or a display: a numba software rasterizer and PNG files.

>>> import meshforge as mf
>>> from meshforge.render import render, save_png
>>> mesh = mf.data.load("spot")
>>> image = render(mesh, size=(640, 480), edges=True)        # (480, 640, 3) uint8
>>> save_png(render(mesh, color="curvature", view="front"), "spot_curvature.png")

``render`` draws one mesh, or several side by side under one camera (``compare=``), with a
z-buffer, Blinn-Phong lighting, supersampling, an optional wireframe and colour maps of scalar
fields with a colour bar.  ``histograms`` draws the angle, quality and valence histograms of
``meshforge info --plot``; ``render.gallery`` writes a page of before/after renders (``meshforge
demo``'s ``index.html``).  ``render.camera``, ``render.colors`` and ``render.surface`` hold the
cameras, colour fields and drawing rules that the browser viewer shares.
"""

from .camera import PROJECTIONS, VIEWS, Camera, fit_camera
from .colors import COLORMAPS, FIELDS, colormap_table
from ._png import encode_png, save_png
from ._render import SHADINGS, render
from .surface import LIGHTING
from ._plots import histograms

__all__ = ["precompile_tour", "render", "save_png", "encode_png", "histograms", "Camera", "fit_camera", "VIEWS", "PROJECTIONS",
           "SHADINGS", "LIGHTING", "COLORMAPS", "FIELDS", "colormap_table"]


def precompile_tour() -> None:
    """Call every rendering kernel once (``meshforge precompile``)."""
    from .. import shapes

    sphere = shapes.icosphere(1)
    render(sphere, size=(32, 24), edges=True, shading="flat", projection="orthographic")
    render(sphere, size=(32, 24), color="valence", back_color="red")
