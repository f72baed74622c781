"""File plumbing shared by the formats: reading a whole file, atomic writing, error locations.

:func:`read_file` gives the file as one writable ``uint8`` array (what the parsing kernels
read); :func:`atomic_write` writes through a temporary file in the same folder and replaces the
target only on success, so an interrupted save never leaves a partly written file;
:func:`line_of` and :func:`token_at` turn byte offsets into the line numbers and quoted tokens
of :class:`~meshforge.errors.MeshIOError` messages.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidMeshError, MeshIOError
from ..mesh import Mesh

__all__ = ["read_file", "atomic_path", "atomic_write", "line_of", "token_at", "make_mesh", "as_rows"]


def read_file(path: str | os.PathLike[str]) -> NDArray[np.uint8]:
    """The whole file as a writable, contiguous ``uint8`` array; ``MeshIOError`` if unreadable."""
    try:
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            buf = np.empty(size, dtype=np.uint8)
            # numpy's stubs declare ndarray.__buffer__ only on Python >= 3.12
            view = memoryview(buf)  # type: ignore[arg-type, unused-ignore]
            got = 0
            while got < size:
                n = handle.readinto(view[got:])
                if not n:
                    break
                got += n
            if got < size:
                buf = buf[:got].copy()
            extra = handle.read()
            if extra:  # the file grew while we read it (or is a pipe-like file)
                buf = np.concatenate([buf, np.frombuffer(extra, dtype=np.uint8)])
            return buf
    except FileNotFoundError:
        raise MeshIOError(path, "no such file") from None
    except IsADirectoryError:
        raise MeshIOError(path, "is a folder, not a mesh file") from None
    except PermissionError:
        raise MeshIOError(path, "permission denied") from None
    except OSError as error:
        raise MeshIOError(path, f"cannot read the file: {error.strerror or error}") from None


def line_of(buf: NDArray[np.uint8], offset: int) -> int:
    """1-based line number of byte ``offset``."""
    offset = max(0, min(int(offset), len(buf)))
    return int(np.count_nonzero(buf[:offset] == 10)) + 1


def token_at(buf: NDArray[np.uint8], offset: int, limit: int = 40) -> str:
    """The whitespace-delimited text at ``offset`` (for messages)."""
    chunk = bytes(buf[offset : offset + limit])
    match = re.match(rb"[^\s]*", chunk)
    text = match.group(0) if match else b""
    if not text and offset >= len(buf):
        return "end of file"
    return repr(text.decode("latin-1"))


def make_mesh(path: str | os.PathLike[str], vertices: ArrayLike, faces: ArrayLike | None = None,
              **kwargs: Any) -> Mesh:
    """``Mesh(..., allow_degenerate_faces=True)``, turning ``InvalidMeshError`` into ``MeshIOError``."""
    try:
        return Mesh(vertices, faces, allow_degenerate_faces=True, **kwargs)
    except InvalidMeshError as error:
        raise MeshIOError(path, f"the file does not describe a valid mesh: {error}") from None


def as_rows(values: ArrayLike, n: int) -> NDArray[Any]:
    """``values`` (an attribute array of n elements) as an (n, k) array, also for n = 0 (where
    ``reshape(n, -1)`` cannot infer k)."""
    array: NDArray[Any] = np.asarray(values)
    width = int(np.prod(array.shape[1:])) if array.ndim > 1 else 1
    rows: NDArray[Any] = array.reshape(n, width)
    return rows


def _target_mode(path: Path) -> int:
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str = ".tmp") -> Iterator[str]:
    """Yield the path of a new temporary file beside ``path``; on success it replaces ``path`` atomically.

    For writers that take a file name (the temporary file ends with ``suffix``, so a writer that
    reads the format from the extension sees the target's).  On any error the temporary file is
    removed, ``path`` is untouched, and ``OSError`` becomes :class:`MeshIOError`.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=folder)
    except FileNotFoundError:
        raise MeshIOError(path, f"folder {str(folder)!r} does not exist") from None
    except PermissionError:
        raise MeshIOError(path, f"permission denied: cannot create a file in {str(folder)!r}") from None
    except OSError as error:
        raise MeshIOError(path, f"cannot write: {error.strerror or error}") from None
    os.close(fd)
    try:
        yield temp
        os.chmod(temp, _target_mode(path))
        os.replace(temp, path)
    except BaseException as error:
        try:
            os.unlink(temp)
        except OSError:
            pass
        if isinstance(error, MeshIOError):
            raise
        if isinstance(error, OSError):
            raise MeshIOError(path, f"cannot write: {error.strerror or error}") from None
        raise


@contextmanager
def atomic_write(path: str | os.PathLike[str]) -> Iterator[IO[bytes]]:
    """Yield a binary file object; on success it replaces ``path`` atomically.

    The data go to a temporary file in the same folder (:func:`atomic_path`), which is flushed,
    fsynced and then ``os.replace``-d onto ``path``.
    """
    with atomic_path(path) as temp, open(temp, "wb") as handle:
        yield handle
        handle.flush()
        os.fsync(handle.fileno())
