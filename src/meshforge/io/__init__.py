"""Reading and writing mesh files: OBJ, OFF, PLY, STL and glTF 2.0 (other formats through meshio).

>>> import meshforge as mf
>>> mesh = mf.io.load("bunny.ply")
>>> mf.io.save(mesh, "bunny.obj")
>>> mesh, report = mf.io.load_with_report("part.stl")   # report: format, counts, welded vertices …

Readers pick the format by file extension, or by content when the extension is unknown (PLY
magic, OFF keyword, binary STL size check, ``solid``, OBJ statements).  Every problem with a
file — missing, truncated, malformed, a header that claims more than the file holds — raises
:class:`~meshforge.errors.MeshIOError` naming the file and the line (text) or byte offset
(binary).  Writers replace the target atomically: the data go to a temporary file in the same
folder that is renamed over the target only when complete.
"""

from __future__ import annotations

import importlib
import os
import re
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import MeshError, MeshIOError, ParameterError
from ..mesh import Mesh
from . import _files
from ._files import atomic_path, atomic_write

__all__ = ["load", "load_with_report", "save", "formats", "Format", "detect_format", "atomic_path", "atomic_write"]


@dataclass(frozen=True)
class Format:
    """A supported file format."""

    name: str
    extensions: tuple[str, ...]
    description: str
    writes_binary: bool
    writes_text: bool

    def __str__(self) -> str:
        return f"{self.name} ({', '.join(self.extensions)}): {self.description}"


_FORMATS = {
    "obj": Format("obj", (".obj",), "Wavefront OBJ: polygons, uv, normals, vertex colours (text)", False, True),
    "off": Format("off", (".off",), "Object File Format (OFF/COFF/NOFF/STOFF): polygons, colours (text)", False, True),
    "ply": Format("ply", (".ply",), "Stanford PLY: ascii and binary, any vertex/face properties, tristrips", True, True),
    "stl": Format("stl", (".stl",), "STL: binary and ascii triangles, vertices welded on reading", True, True),
    "gltf": Format("gltf", (".gltf", ".glb"), "glTF 2.0: triangles, normals, uv, colours (.glb binary, .gltf JSON)",
                   True, True),
}
_EXTENSIONS = {ext: f.name for f in _FORMATS.values() for ext in f.extensions}
_OBJ_LINE = re.compile(rb"^[ \t]*(v|vt|vn|f|o|g|s|usemtl|mtllib|l|p)[ \t]", re.MULTILINE)
_OFF_LINE = re.compile(rb"^(?:ST|C|N|4|n)*OFF(?![A-Za-z0-9_])")


def _format_module(name: str) -> ModuleType:
    """The module of format ``name`` (imported on first use: a command loads only its formats'
    kernels)."""
    return importlib.import_module(f".{name}", __name__)


def __getattr__(name: str) -> ModuleType:
    if name in _FORMATS:
        return _format_module(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def formats() -> dict[str, Format]:
    """The supported formats by name (``"obj"``, ``"off"``, ``"ply"``, ``"stl"``)."""
    return dict(_FORMATS)


def _normalise_format(path: str | os.PathLike[str], name: str | None) -> str | None:
    if name is None:
        return None
    key = str(name).lower().lstrip(".")
    if key not in _FORMATS:
        raise MeshIOError(path, f"unknown format {name!r}; supported: {', '.join(_FORMATS)}")
    return key


def _sniff(buf: NDArray[np.uint8]) -> str | None:
    head = buf[:8192].tobytes()
    if head.startswith(b"ply") and head[3:4] in (b"\n", b"\r"):
        return "ply"
    if head.startswith(b"glTF") or (head.lstrip()[:1] == b"{" and b'"asset"' in head):  # GLB magic, glTF JSON
        return "gltf"
    if _format_module("stl").is_binary_stl(buf):
        return "stl"
    stripped = head.lstrip()
    if stripped[:5].lower() == b"solid":
        return "stl"
    for line in head.splitlines():
        line = line.split(b"#", 1)[0].strip()
        if not line:
            continue
        if _OFF_LINE.match(line):
            return "off"
        break
    if _OBJ_LINE.search(head):
        return "obj"
    return None


def detect_format(path: str | os.PathLike[str], buf: NDArray[np.uint8] | None = None) -> str:
    """The format of ``path``: from its extension, else from its first bytes."""
    by_extension = _EXTENSIONS.get(Path(path).suffix.lower())
    if by_extension is not None:
        return by_extension
    if buf is None:
        buf = _files.read_file(path)
    found = _sniff(buf)
    if found is None:
        raise MeshIOError(
            path, f"cannot tell the file format from the name or the content; pass format= ({', '.join(_FORMATS)})"
        )
    return found


def load_with_report(path: str | os.PathLike[str], *, format: str | None = None,
                     engine: str = "meshforge") -> tuple[Mesh, dict[str, Any]]:
    """Read a mesh file and a dict of facts about the read.

    The report always has ``"format"``, ``"binary"``, ``"vertices"`` and ``"faces"``, plus
    per-format entries: OBJ ``"ignored_lines"`` / ``"ignored_line_kinds"`` (statements such as
    ``l``, ``usemtl`` that were skipped), ``"uv"`` / ``"normal"`` (``"vertex"`` or ``"corner"``);
    PLY ``"encoding"``, ``"elements"`` (name → count), ``"skipped_elements"``, ``"strip_triangles"``;
    STL ``"welded_vertices"``, ``"solids"``, ``"solid_names"``; ``"dropped"`` lists data that had
    no place in the mesh (e.g. colours on only some vertices).

    ``engine="meshio"`` reads the file through meshio instead (VTK/VTU, Gmsh, Abaqus … — the
    optional ``interop`` extra; ``format`` is then a meshio format name), see
    :func:`meshforge.interop.load_meshio`.
    """
    if _use_meshio(engine):
        from ..interop import load_meshio

        mesh, report = load_meshio(path, file_format=format)
        report["path"] = str(path)
        return mesh, report
    fmt = _normalise_format(path, format)
    buf = _files.read_file(path)
    if fmt is None:
        fmt = detect_format(path, buf)
    try:
        mesh, report = getattr(_format_module(fmt), f"read_{fmt}")(path, buf)
    except MeshIOError:
        raise
    except MeshError as error:
        raise MeshIOError(path, f"the file does not describe a valid mesh: {error}") from None
    except MemoryError:
        raise MeshIOError(path, "not enough memory to read this file") from None
    except Exception as error:  # a reader bug must still surface as a MeshIOError
        raise MeshIOError(path, f"internal error while reading ({type(error).__name__}: {error}); please report it") from error
    report["path"] = str(path)
    report["file_size"] = int(len(buf))
    return mesh, report


def load(path: str | os.PathLike[str], *, format: str | None = None, engine: str = "meshforge") -> Mesh:
    """Read a mesh file (OBJ, OFF, PLY, STL, glTF; others with ``engine="meshio"``); see :func:`load_with_report`."""
    return load_with_report(path, format=format, engine=engine)[0]


def _use_meshio(engine: str) -> bool:
    if engine not in ("meshforge", "meshio"):
        raise ParameterError(f"engine must be 'meshforge' or 'meshio', got {engine!r}")
    return engine == "meshio"


def save(mesh: Mesh, path: str | os.PathLike[str], *, format: str | None = None, binary: bool = True,
         engine: str = "meshforge") -> None:
    """Write ``mesh`` to ``path`` atomically; the format comes from ``format`` or the extension.

    ``binary`` selects binary little-endian PLY / binary STL (default) or their ASCII forms;
    OBJ and OFF are always text.  Raises :class:`MeshIOError` when the file cannot be written
    or the format cannot hold the mesh (e.g. polygons in STL).
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"save() needs a meshforge.Mesh, got {type(mesh).__name__}")
    if _use_meshio(engine):  # formats meshforge does not write itself; format is a meshio format name
        from ..interop import save_meshio

        save_meshio(mesh, path, file_format=format)
        return
    fmt = _normalise_format(path, format) or _EXTENSIONS.get(Path(path).suffix.lower())
    if fmt is None:
        raise MeshIOError(
            path, f"cannot tell the format from the extension {Path(path).suffix!r}; pass format= ({', '.join(_FORMATS)})"
        )
    if os.path.isdir(path):
        raise MeshIOError(path, "is a folder")
    writer = getattr(_format_module(fmt), f"write_{fmt}")
    if fmt in ("obj", "off"):
        writer(mesh, path)
    else:
        writer(mesh, path, binary=bool(binary))
