"""The Dask distributed path of a batch: the same tasks on a cluster's workers."""

from __future__ import annotations

import logging
import uuid
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import TYPE_CHECKING

from ..errors import MeshError, ParameterError

if TYPE_CHECKING:
    from ._task import Row, Task

EXTRA = "pip install 'meshforge[batch]'"


def import_distributed() -> ModuleType:
    """``distributed``, or a clear error naming the extra to install."""
    try:
        import distributed
    except ImportError:
        raise MeshError(f"--scheduler needs Dask distributed, which is not installed: {EXTRA} "
                        "(dask[distributed] and pyarrow); without --scheduler the local pool needs neither") from None
    return distributed


def run_dask(tasks: Sequence[Task], scheduler: str, workers: int, spec: tuple[str, ...], emit: Callable[[Row], None],
             memory_limit: int | None = None) -> str:
    """Send ``tasks`` to the scheduler at ``scheduler`` (or a LocalCluster for ``"local"``), emit each
    row as it arrives, close what was opened; the scheduler's address."""
    distributed = import_distributed()
    import dask

    from . import dead_row
    from ._task import process

    cluster = client = None
    try:
        if scheduler == "local":
            environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
                       if k != "MALLOC_TRIM_THRESHOLD_"}
            with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                                  "distributed.nanny.pre-spawn-environ": environ,
                                  "distributed.worker.profile.enabled": False}):
                cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address="127.0.0.1:0", memory_limit=memory_limit or "auto", silence_logs=logging.ERROR)
            client = distributed.Client(cluster)
        else:
            if not scheduler.strip():
                raise ParameterError("--scheduler is empty; give 'local' or an address such as tcp://HOST:8786")
            try:
                client = distributed.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as error:
                raise MeshError(f"cannot reach the Dask scheduler at {scheduler}: {error}") from None
        client.register_plugin(_warm_plugin(distributed, spec), name=f"meshforge-warm-{uuid.uuid4().hex}")
        run = uuid.uuid4().hex
        futures = client.map(process, tasks, key=[f"meshforge-{run}-{i}" for i in range(len(tasks))], pure=False)
        task_of = {future.key: task for future, task in zip(futures, tasks)}
        for future in distributed.as_completed(futures):
            task = task_of[future.key]
            try:
                row = future.result()
            except distributed.KilledWorker as error:
                row = dead_row(task, f"Dask: {error}")
            except Exception as error:  # the task could not run at all: still one row
                row = {"path": task.path, "output": task.output, "status": "error",
                       "error": f"{task.path}: the task failed on the cluster: {type(error).__name__}: {error}"}
            emit(row)
            future.release()
        return str(client.scheduler.address)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _warm_plugin(distributed: ModuleType, spec: tuple[str, ...]) -> object:
    """A worker plugin warming every worker (also those joining later) once for this pipeline."""

    class Warm(distributed.WorkerPlugin):  # type: ignore[name-defined, misc]  # distributed, imported on first use
        def __init__(self, spec: tuple[str, ...]) -> None:
            self.spec = tuple(spec)

        def setup(self, worker: object) -> None:
            from ._task import warm

            restore_malloc_thresholds()
            warm(self.spec)

    return Warm(spec)


def restore_malloc_thresholds() -> None:
    """Undo the nanny's ``MALLOC_TRIM_THRESHOLD_=65536`` in this worker (glibc).

    Setting it fixes glibc's mmap threshold at 128 KiB, so every array above that is mapped and
    unmapped afresh; measured here, a 55k-triangle file then took 3x as long in a Dask worker as
    in a pool worker.  A LocalCluster of ours starts its workers without it; for workers started
    by ``dask worker`` this puts the thresholds back near glibc's dynamic ones (mmap 32 MiB, trim
    64 MiB).
    """
    import ctypes
    import os
    import sys

    if not sys.platform.startswith("linux") or "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        return
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
    libc.mallopt(M_MMAP_THRESHOLD, 32 << 20)
    libc.mallopt(M_TRIM_THRESHOLD, 64 << 20)
