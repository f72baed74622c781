"""A page of renders: one before/after picture per step of a pipeline, for ``meshforge demo``.

>>> import meshforge as mf
>>> from meshforge.render.gallery import Step, write_gallery
>>> spot = mf.data.load("spot")
>>> fine = mf.subdivision.catmull_clark(spot)
>>> write_gallery("demo/index.html", [Step("input", spot), Step("Catmull-Clark", fine, before=spot)])
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..mesh import Mesh
from ._png import save_png
from ._plots import histograms
from ._render import render

__all__ = ["Step", "write_gallery", "EDGES_UP_TO"]

EDGES_UP_TO = 30_000
"""Steps with at most this many faces show their wireframe."""


@dataclass
class Step:
    """One picture: ``mesh``, beside ``before`` when given, with render options (``color`` …)."""

    caption: str
    mesh: Mesh
    before: Mesh | None = None
    note: str = ""
    options: dict[str, Any] = field(default_factory=dict)  # keyword arguments of render(), of their own types


def write_gallery(path: str | os.PathLike[str], steps: Iterable[Step], *, title: str = "meshforge",
                  summary: dict[str, object] | None = None, size: tuple[int, int] = (960, 400)) -> list[str]:
    """Write ``path`` (HTML) and one PNG per step beside it (``<stem>-<n>.png``); returns the files written.

    Each step is drawn with :func:`~meshforge.render.render` (before on the left, after on the
    right, one camera); the last mesh also gets the angle, quality and valence histograms.
    ``summary`` (a flat dict) is listed in a table under the pictures.
    """
    path = Path(path)
    steps = list(steps)
    if not steps or not all(isinstance(s, Step) for s in steps):
        raise ParameterError("steps must be a non-empty list of Step records")
    written, sections = [], []
    for number, step in enumerate(steps, start=1):
        options = {"edges": step.mesh.n_faces <= EDGES_UP_TO, **step.options}
        if step.before is None:
            image = render(step.mesh, size=(size[0] // 2, size[1]), **options)
        else:
            options.setdefault("labels", ("before", "after"))
            image = render(step.before, compare=step.mesh, size=size, **options)
        target = path.with_name(f"{path.stem}-{number}.png")
        save_png(image, target)
        written.append(str(target))
        sections.append(_figure(target.name, f"{number}. {step.caption}", step.note, step.mesh))
    plot = path.with_name(f"{path.stem}-histograms.png")
    save_png(histograms(steps[-1].mesh, size=(size[0], size[1] * 3 // 4)), plot)
    written.append(str(plot))
    sections.append(_figure(plot.name, f"angles, quality and valence of the last step ({steps[-1].caption})", "",
                            steps[-1].mesh))
    table = ""
    if summary:
        rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_value(v))}</td></tr>"
                       for k, v in summary.items() if not isinstance(v, (dict, list)))
        table = f"<h2>summary</h2><table>{rows}</table>"
    page = _PAGE.format(title=html.escape(title), sections="\n".join(sections), table=table)
    from ..io import atomic_write

    with atomic_write(path) as handle:
        handle.write(page.encode("utf-8"))
    written.append(str(path))
    return written


def _figure(image: str, caption: str, note: str, mesh: Mesh) -> str:
    detail = f"{mesh.n_vertices} vertices, {mesh.n_faces} faces" + (f" — {note}" if note else "")
    return (f'<figure><img src="{html.escape(image)}" alt="{html.escape(caption)}">'
            f"<figcaption><strong>{html.escape(caption)}</strong> · {html.escape(detail)}</figcaption></figure>")


def _value(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; max-width: 1000px; margin: 2em auto; color: #222; }}
figure {{ margin: 0 0 1.5em; }} img {{ max-width: 100%; border: 1px solid #e2e4e8; }}
figcaption {{ color: #445; }} td {{ padding: 1px 10px 1px 0; }} td:first-child {{ color: #667; }}
</style></head>
<body><h1>{title}</h1>
{sections}
{table}
</body></html>
"""
