"""Batch throughput: one pipeline over a folder of meshes, serial vs local pool vs Dask LocalCluster.

The folder holds ``--files`` noisy tori of 10k–100k triangles (sizes spread evenly, binary PLY).
The pipeline is ``repair → decimate --ratio 0.1 → smooth --method taubin`` (10 iterations).  Runs:

- meshforge serial (``workers=1``: this process, one file after the other),
- meshforge local pool (``--workers`` processes, warmed once),
- meshforge on a Dask ``LocalCluster`` (``--workers`` processes on 127.0.0.1, one thread each),
- a plain loop of PyMeshLab calls doing the same steps (merge close vertices, repair non-manifold
  edges and vertices, re-orient coherently, quadric edge collapse to 10 %, Taubin λ 0.5 μ −0.53 ×10),
- a plain loop of trimesh calls (merge vertices, drop degenerate and duplicate faces, fix normals,
  ``simplify_quadric_decimation`` (fast-simplification) to 10 %, ``filter_taubin`` ×10).

Figures: files per second, speed-up against meshforge serial, the per-file overhead of the Dask
path against the pool (the same folder: (time Dask − time pool) / files, and on ``--tiny`` files
of 1k triangles through a ``convert`` step, where the work is nothing but overhead), and the peak
resident memory of each worker process (sampled every 50 ms).  The machine is shared and noisy:
compare ratios measured in one run.

    python benchmarks/bench_batch.py --files 200 --out /tmp/batch.md
    python benchmarks/bench_batch.py --files 40 --workers 2 --no-peers
"""

from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import meshforge as mf

PIPELINE = ["repair", "decimate --ratio 0.1", "smooth --method taubin --iterations 10"]


def make_folder(folder: Path, files: int, low: int = 10_000, high: int = 100_000, seed: int = 7) -> list[Path]:
    """``files`` noisy tori of ``low``..``high`` triangles (2 n_major n_minor faces, n_major = 3 n_minor)."""
    rng = np.random.default_rng(seed)
    paths = []
    for i, faces in enumerate(np.linspace(low, high, files).astype(int)):
        n_minor = max(6, int(round(np.sqrt(faces / 6))))
        torus = mf.shapes.torus(n_major=3 * n_minor, n_minor=n_minor)
        noise = rng.normal(scale=0.002, size=torus.vertices.shape)
        mesh = torus.copy_with(vertices=torus.vertices + noise)
        path = folder / f"part{i // 50:02d}" / f"torus_{i:03d}.ply"
        path.parent.mkdir(parents=True, exist_ok=True)
        mf.save(mesh, path)
        paths.append(path)
    return paths


class PeakMemory:
    """Peak resident memory of every descendant process (and of this one), sampled every 50 ms."""

    def __init__(self):
        import psutil

        self._psutil = psutil
        self.peaks: dict[int, int] = {}
        self.names: dict[int, str] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def _sample(self):
        me = self._psutil.Process()
        while not self._stop.is_set():
            for process in [me, *me.children(recursive=True)]:
                try:
                    rss = process.memory_info().rss
                    if process.pid not in self.names:
                        self.names[process.pid] = " ".join(process.cmdline())
                except (self._psutil.NoSuchProcess, self._psutil.AccessDenied):
                    continue
                self.peaks[process.pid] = max(self.peaks.get(process.pid, 0), rss)
            self._stop.wait(0.05)

    def worker_peak(self, *, here: bool = False) -> float:
        """The largest peak of a worker process (this one's when the work ran here), MiB; the helper
        processes of multiprocessing and Dask (resource tracker, nanny) are not workers."""
        workers = [] if here else [v for pid, v in self.peaks.items() if pid != os.getpid()
                   and not any(word in self.names.get(pid, "") for word in ("resource_tracker", "nanny"))
                   and v > 0]
        return max(workers or [self.peaks.get(os.getpid(), 0)]) / 2**20


def meshforge_run(pattern, out, **options):
    """(seconds, peak MiB per worker, files/s between the first and the last row: without start-up)."""
    arrivals = []
    with PeakMemory() as memory:
        start = time.perf_counter()
        result = mf.batch.run(pattern, PIPELINE, out, on_row=lambda row: arrivals.append(time.perf_counter()),
                              **options)
        seconds = time.perf_counter() - start
    assert result.counts["error"] == 0, [r["error"] for r in result.rows if r["status"] == "error"][:3]
    steady = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    return seconds, memory.worker_peak(here=options.get("workers") == 1), steady


def pymeshlab_loop(paths, out: Path):
    import pymeshlab

    out.mkdir(parents=True, exist_ok=True)
    with PeakMemory() as memory:
        start = time.perf_counter()
        for path in paths:
            ms = pymeshlab.MeshSet()
            ms.load_new_mesh(str(path))
            ms.meshing_remove_duplicate_vertices()
            ms.meshing_repair_non_manifold_edges()
            ms.meshing_repair_non_manifold_vertices()
            ms.meshing_re_orient_faces_coherently()
            faces = ms.current_mesh().face_number()
            ms.meshing_decimation_quadric_edge_collapse(targetfacenum=max(4, faces // 10))
            ms.apply_coord_taubin_smoothing(lambda_=0.5, mu=-0.53, stepsmoothnum=10)
            ms.save_current_mesh(str(out / path.name))
        seconds = time.perf_counter() - start
    return seconds, memory.worker_peak(here=True), None


def trimesh_loop(paths, out: Path):
    import trimesh

    out.mkdir(parents=True, exist_ok=True)
    with PeakMemory() as memory:
        start = time.perf_counter()
        for path in paths:
            mesh = trimesh.load(str(path), process=False)
            mesh.merge_vertices()
            mesh.update_faces(mesh.nondegenerate_faces())
            mesh.update_faces(mesh.unique_faces())
            mesh.fix_normals()
            mesh = mesh.simplify_quadric_decimation(face_count=max(4, len(mesh.faces) // 10))
            trimesh.smoothing.filter_taubin(mesh, lamb=0.5, nu=0.53, iterations=10)
            mesh.export(str(out / path.name))
        seconds = time.perf_counter() - start
    return seconds, memory.worker_peak(here=True), None


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--files", type=int, default=200, help="meshes in the folder (default 200)")
    parser.add_argument("--tiny", type=int, default=100, help="tiny files for the overhead run (default 100)")
    parser.add_argument("--workers", type=int, default=2, help="pool and LocalCluster workers (default 2)")
    parser.add_argument("--no-peers", action="store_true", help="skip the PyMeshLab and trimesh loops")
    parser.add_argument("--out", help="write the markdown table here (default: standard output)")
    args = parser.parse_args()

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as scratch:
        scratch = Path(scratch)
        paths = make_folder(scratch / "in", args.files)
        faces = [mf.load(p).n_faces for p in (paths[0], paths[-1])]
        pattern = str(scratch / "in" / "**" / "*.ply")
        for path in (paths[0], paths[-1]):  # this process's kernels loaded (the workers are warmed by the batch)
            mf.pipeline.run(mf.load(path), PIPELINE)

        serial, *figures = meshforge_run(pattern, scratch / "serial", workers=1)
        rows.append(("meshforge serial", serial, *figures))
        pool, *figures = meshforge_run(pattern, scratch / "pool", workers=args.workers)
        rows.append((f"meshforge pool, {args.workers} workers", pool, *figures))
        cluster, *figures = meshforge_run(pattern, scratch / "dask", workers=args.workers, scheduler="local")
        rows.append((f"meshforge Dask LocalCluster, {args.workers} workers", cluster, *figures))
        if not args.no_peers:
            rows.append(("PyMeshLab loop (serial)", *pymeshlab_loop(paths, scratch / "pymeshlab")))
            rows.append(("trimesh loop (serial)", *trimesh_loop(paths, scratch / "trimesh")))

        tiny = scratch / "tiny"
        tiny.mkdir()
        for i in range(args.tiny):
            mf.save(mf.shapes.icosphere(3), tiny / f"s{i:03d}.ply")
        tiny_times, steady = {}, {}
        for label, options in (("pool", {"workers": args.workers}),
                               ("dask", {"workers": args.workers, "scheduler": "local"})):
            arrivals = []
            start = time.perf_counter()
            result = mf.batch.run(str(tiny / "*.ply"), ["convert"], scratch / f"tiny-{label}",
                                  on_row=lambda row: arrivals.append(time.perf_counter()), **options)
            tiny_times[label] = time.perf_counter() - start
            steady[label] = (arrivals[-1] - arrivals[0]) / (len(arrivals) - 1)  # after start-up
            assert result.counts["ok"] == args.tiny

    lines = [f"{args.files} tori of {faces[0]:,}–{faces[-1]:,} triangles (binary PLY), pipeline "
             f"`{' → '.join(PIPELINE)}`, {os.cpu_count()} cores (shared with other jobs).", "",
             "| run | seconds | files/s | speed-up vs meshforge serial | files/s after start-up | "
             "peak memory per worker (MiB) |",
             "|---|---:|---:|---:|---:|---:|"]
    for label, seconds, memory, after_start in rows:
        lines.append(f"| {label} | {seconds:.1f} | {args.files / seconds:.2f} | {serial / seconds:.2f}x | "
                     f"{f'{after_start:.2f}' if after_start else '–'} | {memory:.0f} |")
    lines += ["", f"Dask path against the pool on this folder: {(cluster - pool) / args.files * 1000:+.0f} ms a file "
              "(start-up included).",
              f"{args.tiny} files of 1,280 triangles through `convert` (nothing but overhead): total pool "
              f"{tiny_times['pool']:.1f} s, Dask LocalCluster {tiny_times['dask']:.1f} s (start-up included); "
              f"between the first and the last row: pool {steady['pool'] * 1000:.0f} ms a file, Dask "
              f"{steady['dask'] * 1000:.0f} ms a file ({(steady['dask'] - steady['pool']) * 1000:+.0f} ms)."]
    text = "\n".join(lines) + "\n"
    if args.out:
        Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
