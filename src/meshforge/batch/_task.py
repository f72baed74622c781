"""The work of one file, as a worker runs it: read, run the pipeline, write, one result row.

Everything here runs in a worker process (a local pool's or a Dask worker's); arguments and the
row are plain data (strings, numbers), so they travel by pickle to any worker.
"""

from __future__ import annotations

import hashlib
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..analysis import TopologyReport
    from ..pipeline import Step

Row = dict[str, Any]
"""One file's row of the results table: column name to value (numbers, text, flags, None)."""

SUMMARY_KEYS = ("vertices", "faces", "components", "boundary_loops", "manifold", "oriented", "closed")
"""The ``info`` figures kept of the input and the output (columns ``in_*`` and ``out_*``)."""

MEMORY_FACTOR = 40
"""Working memory of a file estimated as this many times its size on disk (binary PLY holds a
triangle in about 25 bytes; the mesh, its half-edges and a step's work arrays take about 40 times
that).  A file whose estimate exceeds the worker's memory limit gets an error row unread."""

_STEPS: dict[tuple[str, ...], tuple[Step, ...]] = {}


@dataclass(frozen=True)
class Task:
    """One file to process (plain data: it is sent to the workers)."""

    path: str
    output: str
    steps: tuple[str, ...]
    """The pipeline as step command lines (``"decimate --ratio 0.1"``)."""
    binary: bool = True
    marker: str | None = None
    """A file the task creates when it starts: when it is already there, a worker died on this file
    before and this is the retry."""
    memory_limit: int | None = None


def checksum(path: str | os.PathLike[str]) -> str:
    """BLAKE2b (128 bits) of the file's bytes, hex."""
    digest = hashlib.blake2b(digest_size=16)
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def pipeline_steps(spec: tuple[str, ...]) -> tuple[Step, ...]:
    """The validated steps of ``spec``, made once per process."""
    steps = _STEPS.get(spec)
    if steps is None:
        from .. import pipeline

        steps = _STEPS[spec] = pipeline.steps(list(spec))
    return steps


def warm(spec: tuple[str, ...]) -> None:
    """Prepare a worker once: validate the pipeline and run it on a small sphere and a torus of
    51,888 triangles (above the size where decimation works in parts), so the numba kernels are
    compiled (or loaded from the cache) before the first file, not during it."""
    from .. import pipeline, shapes

    steps = pipeline_steps(tuple(spec))
    for mesh in (shapes.icosphere(3), shapes.torus(n_major=282, n_minor=92)):
        try:
            pipeline.run(mesh, steps)
        except Exception:  # a step may refuse these shapes; the kernels it reached are warm
            pass


def process(task: Task) -> Row:
    """Run ``task``: the result row (status ``ok`` or ``error``, never an exception)."""
    started = time.perf_counter()
    row: Row = {"path": task.path, "output": task.output, "status": "error", "error": "", "size": None,
           "checksum": None, "retried": False, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        row["retried"] = _mark(task.marker)
        row["size"] = os.path.getsize(task.path)
        row["checksum"] = checksum(task.path)
        _check_memory(task, row["size"])
        _run(task, row)
        row["status"] = "ok"
    except Exception as error:  # every failure (MemoryError too) becomes the file's error row
        row["error"] = error_text(error)
    row["seconds"] = round(time.perf_counter() - started, 6)
    return row


def error_text(error: BaseException) -> str:
    from ..errors import MeshError

    if isinstance(error, MeshError):
        return str(error)
    if isinstance(error, MemoryError):
        return "not enough memory for this file"
    if isinstance(error, OSError):
        return f"{error.strerror or error}: {getattr(error, 'filename', '') or ''}".rstrip(": ")
    return f"internal error: {type(error).__name__}: {error}"


def _run(task: Task, row: Row) -> None:
    import json

    from .. import pipeline
    from ..analysis import analyze
    from ..io import load, save

    steps = pipeline_steps(task.steps)
    start = time.perf_counter()
    mesh = load(task.path)
    row["load_seconds"] = round(time.perf_counter() - start, 6)
    row.update(_summary("in", analyze(mesh)))
    out, report = pipeline.run(mesh, steps)
    for step in report.steps:
        prefix = step_prefix(step.index, step.command)
        row[f"{prefix}_seconds"] = round(step.seconds, 6)
        row[f"{prefix}_vertices"] = step.vertices
        row[f"{prefix}_faces"] = step.faces
    row.update(_summary("out", analyze(out)))
    start = time.perf_counter()
    Path(task.output).parent.mkdir(parents=True, exist_ok=True)
    save(out, task.output, binary=task.binary)
    row["save_seconds"] = round(time.perf_counter() - start, 6)
    row["steps"] = json.dumps([s.to_dict() for s in report.steps], default=_plain, allow_nan=False)


def step_prefix(index: int, command: str) -> str:
    return f"step{index}_{command.replace('-', '_')}"


def _summary(prefix: str, topology: TopologyReport) -> Row:
    values = topology.to_dict()
    return {f"{prefix}_{key}": values[key] for key in SUMMARY_KEYS}


def _plain(value: object) -> object:
    import math

    import numpy as np

    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def _mark(marker: str | None) -> bool:
    """Add this attempt (the process id, one line an attempt) to the start marker; True when an
    earlier attempt had started (a worker died on this file)."""
    if marker is None:
        return False
    path = Path(marker)
    retried = path.exists()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        handle.write(f"{os.getpid()}\n")
    return retried


def _check_memory(task: Task, size: int) -> None:
    limit = task.memory_limit or _dask_memory_limit()
    if limit and size * MEMORY_FACTOR > limit:
        from ..errors import MeshError

        raise MeshError(f"{task.path}: a {size / 2**20:.0f} MiB file needs about "
                        f"{size * MEMORY_FACTOR / 2**30:.1f} GiB, more than the worker's memory limit of "
                        f"{limit / 2**30:.1f} GiB; give it a worker with more memory")


def _dask_memory_limit() -> int | None:
    import sys

    if "distributed" not in sys.modules:  # a local pool's worker: no Dask here
        return None
    from distributed import get_worker

    try:
        worker = get_worker()
    except ValueError:  # not inside a Dask worker
        return None
    manager = getattr(worker, "memory_manager", worker)
    return getattr(manager, "memory_limit", None) or None
