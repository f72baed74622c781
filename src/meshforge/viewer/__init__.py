"""A browser viewer for one mesh or a before/after pair: hand-written WebGL2, served on 127.0.0.1.

>>> import meshforge as mf
>>> from meshforge import viewer
>>> before = mf.data.load("spot")
>>> after = mf.subdivision.catmull_clark(before)
>>> viewer.write_html("spot.html", before, after)       # one self-contained file, works offline
>>> with viewer.serve(before, after) as server:          # http://127.0.0.1:<port>/
...     print(server.url)

The page orbits, pans and zooms; toggles before/after or shows both side by side under one
camera; draws the wireframe; maps the fields of :func:`meshforge.render.render` (curvature,
quality, valence, distance, attributes) with their colour bar; and lists the ``meshforge info``
summary of each mesh.  Meshes travel as binary buffers (a million faces in about 30 MB).  In
Jupyter a :class:`~meshforge.Mesh` shows itself with :func:`notebook_html`.
"""

from __future__ import annotations

import base64
import gzip
from importlib import resources
from typing import TYPE_CHECKING, Any

from ..errors import MeshError, ParameterError
from ._scene import TEXTURE_WIDTH, Scene, json_text
from ._server import LOOPBACK, ViewerServer

if TYPE_CHECKING:
    import os
    from collections.abc import Sequence

    from ..mesh import Mesh

__all__ = ["Scene", "ViewerServer", "serve", "page_html", "static_html", "write_html", "notebook_html",
           "NOTEBOOK_FACE_LIMIT", "LOOPBACK", "TEXTURE_WIDTH"]

NOTEBOOK_FACE_LIMIT = 200_000
"""Above this many faces a notebook shows a render instead of the interactive page."""


def _asset(name: str) -> str:
    return resources.files(__name__).joinpath(name).read_text(encoding="utf-8")


def page_html(data: str | None = None) -> str:
    """The viewer page; ``data`` (JSON text) embeds the scene, else the page asks its server."""
    script = _asset("viewer.js").replace("</script", "<\\/script")
    page = _asset("page.html").replace("<!--MESHFORGE-SCRIPT-->", f"<script>\n{script}\n</script>")
    embedded = "" if data is None else f'<script type="application/json" id="meshforge-data">{data}</script>'
    return page.replace("<!--MESHFORGE-DATA-->", embedded)


def _scene(mesh: Mesh, other: Mesh | None, labels: Sequence[str] | None, view: str, up: str,
           projection: str) -> Scene:
    return Scene([mesh] if other is None else [mesh, other], labels, view=view, up=up, projection=projection)


def serve(mesh: Mesh, other: Mesh | None = None, *, labels: Sequence[str] | None = None, port: int = 0, view: str = "iso", up: str = "y",
          projection: str = "perspective") -> ViewerServer:
    """Serve the viewer of ``mesh`` (and ``other``, shown as after) on 127.0.0.1; returns the started server.

    ``port=0`` picks a free port (``server.url`` tells which).  Stop it with ``server.close()``
    or use it as a context manager.
    """
    if not (isinstance(port, int) and 0 <= port <= 65535):
        raise ParameterError(f"port must be an integer from 0 to 65535 (0: any free port), got {port!r}")
    return ViewerServer(_scene(mesh, other, labels, view, up, projection), page_html(), port=port).start()


def static_html(mesh: Mesh, other: Mesh | None = None, *, labels: Sequence[str] | None = None, view: str = "iso",
                up: str = "y",
                projection: str = "perspective", fields: bool = True) -> str:
    """One self-contained HTML page with the meshes embedded (gzip, base64): open it from disk, share it.

    ``fields=False`` leaves out the colour fields (a smaller file).
    """
    scene = _scene(mesh, other, labels, view, up, projection)
    meta = scene.meta()
    json_parts, binary = {}, {}
    for index in range(len(scene.meshes)):
        for name in ("positions", "normals", "triangles"):
            binary[f"mesh/{index}/{name}"] = _pack(scene.geometry(index, name))
        json_parts[f"info/{index}.json"] = scene.info(index)
    shown = []
    for name in meta["fields"] if fields else []:
        try:
            field = scene.field(name)
        except MeshError:  # a field this mesh cannot show is left out of the page
            continue
        shown.append(name)
        json_parts[f"field/{name}.json"] = scene.field_meta(name)
        for index, buffer in enumerate(field["buffers"]):
            binary[f"field/{name}/{index}"] = _pack(buffer)
    meta["fields"] = shown
    json_parts["scene.json"] = meta
    return page_html(json_text({"json": json_parts, "binary": binary}))


def write_html(path: str | os.PathLike[str], mesh: Mesh, other: Mesh | None = None, **options: Any) -> None:
    """Write :func:`static_html` to ``path`` atomically (no partial file on failure)."""
    from ..io import atomic_write

    text = static_html(mesh, other, **options)
    with atomic_write(path) as handle:
        handle.write(text.encode("utf-8"))


def notebook_html(mesh: Mesh, *, face_limit: int = NOTEBOOK_FACE_LIMIT, height: int = 480) -> str:
    """HTML for a notebook cell: the viewer in an ``<iframe>`` up to ``face_limit`` faces, else a PNG render."""
    import html

    if mesh.n_faces <= face_limit:
        page = static_html(mesh, fields=False)
        return (f'<iframe srcdoc="{html.escape(page, quote=True)}" style="width:100%;height:{int(height)}px;'
                f'border:1px solid #ddd" sandbox="allow-scripts"></iframe>')
    from ..render import encode_png, render

    png = base64.b64encode(encode_png(render(mesh, size=(800, 600)))).decode("ascii")
    return (f'<img src="data:image/png;base64,{png}" alt="{html.escape(repr(mesh))}" width="800" height="600">'
            f"<div><small>{mesh.n_faces} faces: a render (the viewer shows up to {face_limit})</small></div>")


def _pack(data: bytes) -> str:
    return base64.b64encode(gzip.compress(data, compresslevel=6, mtime=0)).decode("ascii")
