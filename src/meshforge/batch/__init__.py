"""Batch processing: one pipeline over many files, on a local process pool or a Dask cluster.

>>> import meshforge as mf
>>> result = mf.batch.run("scans/**/*.ply", "clean.toml", "out/", workers=2)   # doctest: +SKIP
>>> result.counts                                                               # doctest: +SKIP
{'ok': 198, 'error': 2, 'skipped': 0}

Every file matched by the pattern (a folder: every mesh file under it) goes through the
pipeline (:mod:`meshforge.pipeline`) in a worker; its output is written atomically at the same
path relative to the pattern's folder, under ``out`` (``format`` changes the extension).  Each
file yields one row of ``out/results.parquet`` and ``out/results.csv`` — ``ok``, ``error`` (the
message says what went wrong; a bad file never stops the batch) or ``skipped`` (``resume``: the
output and an ``ok`` row exist for the same input checksum).

Where the work runs:

- ``workers=1``: in this process, one file after the other.
- default: a local process pool of ``workers`` processes (one per core), each warmed once by a
  run of the pipeline on a small sphere, so the numba kernels are loaded per worker, not per file.
  A worker that dies (killed, out of memory) is replaced; the files it was running are run again
  one at a time, and a file on which a worker dies twice gets an error row.
- ``scheduler="tcp://HOST:PORT"``: the same tasks on a Dask distributed cluster, whose workers
  must see the input and output paths; ``scheduler="local"`` starts a ``LocalCluster`` of
  ``workers`` processes on 127.0.0.1 for the run.  A worker that dies on a file is retried once
  by Dask (the LocalCluster's ``allowed-failures`` is 1), and the row says ``retried``.  Needs the
  optional extra ``meshforge[batch]`` (``dask[distributed]``, ``pyarrow``).
"""

from __future__ import annotations

import glob
import os
import shutil
import time
import uuid
from dataclasses import dataclass, field
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import MeshError, ParameterError
from ._table import columns, read_journal, write_tables, Journal
from ._task import MEMORY_FACTOR, Task, checksum, process, warm, Row

if TYPE_CHECKING:
    from ..pipeline import Step, StepSpec

__all__ = ["BatchResult", "run", "find_files", "MEMORY_FACTOR", "STATE_FOLDER"]

STATE_FOLDER = ".meshforge-batch"
"""The folder under ``out`` holding the rows journal and the per-run start markers."""

_MESH_EXTENSIONS = (".obj", ".off", ".ply", ".stl")
MAX_WORKERS = 1024
"""Most worker processes of one machine's pool or LocalCluster."""


@dataclass(frozen=True)
class BatchResult:
    """The rows of a batch (one a file, in input order) and where its tables went."""

    rows: tuple[Row, ...] = field(repr=False)
    columns: tuple[str, ...] = field(repr=False)
    tables: tuple[str, ...]
    seconds: float
    workers: int
    where: str
    """``"serial"``, ``"pool"`` or the Dask scheduler's address."""

    @property
    def counts(self) -> Row:
        out = {"ok": 0, "error": 0, "skipped": 0}
        for row in self.rows:
            out[row["status"]] = out.get(row["status"], 0) + 1
        return out

    def to_dict(self) -> Row:
        return {"files": len(self.rows), **self.counts, "seconds": round(self.seconds, 6), "workers": self.workers,
                "where": self.where, "tables": list(self.tables),
                "errors": [{"path": r["path"], "error": r["error"]} for r in self.rows if r["status"] == "error"]}


def run(pattern: str | os.PathLike[str], pipeline: str | os.PathLike[str] | Iterable[StepSpec],
        out: str | os.PathLike[str], *, format: str | None = None, binary: bool = True, workers: int | None = None,
        scheduler: str | None = None, resume: bool = False, memory_limit: int | None = None,
        on_row: Callable[[Row], None] | None = None) -> BatchResult:
    """Run ``pipeline`` on every file matched by ``pattern``; write outputs and the results table
    under ``out``.

    Parameters
    ----------
    pattern : str
        A glob (``**`` matches folders at any depth) or a folder (every .obj .off .ply .stl under it).
    pipeline : path or steps
        A pipeline TOML file, or steps as :func:`meshforge.pipeline.steps` takes them.
    out : path
        Output folder: outputs at the inputs' paths relative to the pattern's folder, plus
        ``results.parquet``, ``results.csv`` and the state folder ``.meshforge-batch``.
    format : str, optional
        Output format (``"ply"``, ``"obj"``, ``"off"``, ``"stl"``); default: the input's.
    binary : bool
        Binary PLY / STL (default) or text.
    workers : int, optional
        Processes (default: one per core); 1 runs in this process.
    scheduler : str, optional
        ``"tcp://HOST:PORT"`` of a Dask scheduler, or ``"local"`` for a LocalCluster on 127.0.0.1.
    resume : bool
        Skip files whose output exists and whose earlier row is ``ok`` for the same input checksum.
    memory_limit : int, optional
        Bytes a worker may use: files estimated above it (:data:`MEMORY_FACTOR` times their size)
        get an error row unread.  Dask workers use their own limit when this is not given.
    on_row : callable, optional
        Called as ``on_row(row)`` in this process as each file's row arrives.
    """
    from .. import pipeline as pipelines

    start = time.perf_counter()
    steps = pipelines.read(pipeline) if isinstance(pipeline, (str, os.PathLike)) else pipelines.steps(pipeline)
    _check_batch_steps(steps)
    spec = tuple(str(s) for s in steps)
    out = Path(out)
    extension = _extension(format)
    workers = _workers(workers)
    if scheduler is not None and not isinstance(scheduler, str):
        raise ParameterError(f"scheduler={scheduler!r}; give 'local' or a Dask address such as tcp://HOST:8786")
    files, root = find_files(pattern, exclude=out)
    outputs = {str(f): str(_output_path(f, root, out, extension)) for f in files}
    _check_collisions(outputs)
    out.mkdir(parents=True, exist_ok=True)
    state = out / STATE_FOLDER
    schema = columns(steps)
    previous = read_journal(state) if resume else {}
    journal = Journal(state, append=resume)
    markers = state / f"run-{uuid.uuid4().hex}"
    rows: dict[str, Row] = {}

    def emit(row: Row) -> None:
        rows[row["path"]] = row
        journal.add(row)
        if on_row is not None:
            on_row(row)

    tasks: list[Task] = []
    for path in files:
        key = str(path)
        skipped = _resumable(previous.get(key), key, outputs[key])
        if skipped is not None:
            emit(skipped)
            continue
        tasks.append(Task(key, outputs[key], spec, binary, str(markers / f"{len(tasks)}.started"), memory_limit))
    where = "serial" if scheduler is None and workers == 1 else "pool" if scheduler is None else scheduler
    try:
        if not tasks:
            pass
        elif scheduler is not None:
            from ._dask import run_dask

            where = run_dask(tasks, scheduler, workers, spec, emit, memory_limit)
        elif workers == 1 or len(tasks) == 1:  # no pool for one file: no processes to start
            for task in tasks:
                emit(process(task))
        else:
            _run_pool(tasks, min(workers, len(tasks)), spec, emit)
    finally:
        journal.close()
        shutil.rmtree(markers, ignore_errors=True)
        ordered = [rows[str(f)] for f in files if str(f) in rows]
        tables = write_tables(ordered, schema, out)
    return BatchResult(tuple(ordered), tuple(name for name, _ in schema), tuple(tables),
                       time.perf_counter() - start, workers, where)


def find_files(pattern: str | os.PathLike[str], *,
               exclude: str | os.PathLike[str] | None = None) -> tuple[list[Path], Path]:
    """The files a pattern matches (sorted) and the folder their output paths are relative to."""
    text = str(pattern)
    if Path(text).is_dir():
        root = Path(text)
        found = [p for p in root.rglob("*") if p.suffix.lower() in _MESH_EXTENSIONS]
    else:
        parts = Path(text).parts
        fixed = []
        for part in parts[:-1]:
            if glob.has_magic(part):
                break
            fixed.append(part)
        root = Path(*fixed) if fixed else Path(".")
        found = [Path(p) for p in glob.glob(text, recursive=True)]
    skip = Path(exclude).resolve() if exclude is not None else None
    files = sorted({p for p in found if p.is_file() and not (skip is not None and _inside(p.resolve(), skip))})
    if not files:
        raise ParameterError(f"no files match {text!r}")
    return files, root


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _output_path(path: Path, root: Path, out: Path, extension: str | None) -> Path:
    try:
        relative = path.relative_to(root)
    except ValueError:
        relative = Path(path.name)
    suffix = extension or (path.suffix.lower() if path.suffix.lower() in _MESH_EXTENSIONS else ".ply")
    return out / relative.with_suffix(suffix)


def _check_collisions(outputs: dict[str, str]) -> None:
    seen: dict[str, str] = {}
    for source, target in outputs.items():
        if target in seen:
            raise ParameterError(f"{seen[target]} and {source} would both be written to {target}; "
                                 "give --format per extension or separate patterns")
        seen[target] = source


def _check_batch_steps(steps: Sequence[Step]) -> None:
    """Options naming one output file of their own would be overwritten by every file."""
    for step in steps:
        for flag in step.own_files():
            raise ParameterError(f"{step.name}: {flag} writes one file of its own, which every file of a batch "
                                 "would overwrite; run it with `meshforge run` per file")


def _extension(format: str | None) -> str | None:
    if format is None:
        return None
    ext = "." + str(format).lower().lstrip(".")
    if ext not in _MESH_EXTENSIONS:
        raise ParameterError(f"format={format!r}; choose one of {', '.join(e[1:] for e in _MESH_EXTENSIONS)}")
    return ext


def _workers(workers: int | None) -> int:
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ParameterError(f"workers={workers!r}; give a whole number from 1 to {MAX_WORKERS}")
    return workers


def _resumable(previous: Row | None, path: str, output: str) -> Row | None:
    """The skipped row of ``path`` when its earlier run is done for the same input bytes."""
    if previous is None or previous.get("status") not in ("ok", "skipped") or previous.get("output") != output:
        return None
    if not Path(output).exists():
        return None
    try:
        if checksum(path) != previous.get("checksum"):
            return None
    except OSError:
        return None
    return {**previous, "status": "skipped"}


def dead_row(task: Task, detail: str) -> Row:
    """The error row of a file on which workers died."""
    size = None
    try:
        size = os.path.getsize(task.path)
    except OSError:
        pass
    return {"path": task.path, "output": task.output, "status": "error", "size": size, "retried": True,
            "error": f"{task.path}: the worker died twice while processing this file ({detail}); "
                     "it may need more memory than a worker has"}


# --- the local pool -------------------------------------------------------------------------------

def _run_pool(tasks: Sequence[Task], workers: int, spec: tuple[str, ...], emit: Callable[[Row], None]) -> None:
    """Run ``tasks`` on a process pool; after a worker dies, the files it may have been running are
    run again one at a time (so the file that kills a worker is known), then the rest."""
    pending: list[Task] = list(tasks)
    suspects: list[Task] = []
    while pending or suspects:
        group, width = (suspects, 1) if suspects else (pending, workers)
        before = {t.path: _attempts(t) for t in group}
        done = _pool_round(group, width, spec, emit)
        left = [t for t in group if t.path not in done]
        started = [t for t in left if _attempts(t) > before[t.path]]
        waiting = [t for t in left if _attempts(t) == before[t.path]]
        if not done and not started and left:  # the pool broke before any file started
            raise MeshError("the worker processes of the pool failed to start (see the messages above)")
        if group is suspects:
            for task in started:
                emit(dead_row(task, "the process ended without a result"))
            suspects = waiting
        else:
            pending, suspects = waiting, started


def _attempts(task: Task) -> int:
    try:
        return len(Path(task.marker).read_text().split())  # type: ignore[arg-type]  # pool tasks have markers
    except OSError:
        return 0


def _pool_round(group: Sequence[Task], width: int, spec: tuple[str, ...], emit: Callable[[Row], None]) -> set[str]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    done = set()
    # spawn: fresh interpreters that load the numba cache (measured here: forkserver children
    # recompiled every kernel, 95 s against 2.8 s; fork is unsafe with threads running).
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=width, mp_context=context, initializer=warm, initargs=(spec,))
    try:
        futures = {pool.submit(process, task): task for task in group}
        for future in as_completed(futures):
            try:
                row = future.result()
            except BrokenProcessPool:
                continue
            done.add(futures[future].path)
            emit(row)
    except BrokenProcessPool:
        pass
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return done
