"""Common runner for meshforge-vs-peers benchmarks: one process, same inputs, ratio tables.

Each ``bench_<topic>.py`` builds :class:`Table` objects, adds one :class:`Case` per library
(meshforge first: ratios are relative to it) and prints them.  A peer that is not installed
or fails shows up as a row with its error instead of stopping the run.  Times are the median
of ``repeat`` runs after ``warmup`` runs, in-process with ``time.perf_counter``; the machines are
shared and noisy, so quote the ratio column, not absolute times.

Two environment variables serve ``run_all.py`` (no bench script needs to know about them):
``MESHFORGE_BENCH_JSONL`` names a file to which every printed table appends one JSON line
(script, title, rows with their times, quality figures and errors), and
``MESHFORGE_BENCH_QUICK=1`` times each case at most three times after at most one warm-up run.
"""

from __future__ import annotations

import importlib
import json
import os
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

SHARED_MESHES = Path(os.environ.get("MESHFORGE_SHARED_MESHES", Path(__file__).resolve().parents[2] / "shared" / "meshes"))


def shared_mesh(name: str) -> Path | None:
    """Path of ``../shared/meshes/<name>``, or ``None`` when the shared folder is absent."""
    path = SHARED_MESHES / name
    return path if path.exists() else None


def shared_triangles(name: str):
    """``../shared/meshes/<name>`` as a Mesh of positions and triangles only, or ``None`` (with a
    note) when the shared folder is absent."""
    import meshforge as mf

    path = shared_mesh(name)
    if path is None:
        print(f"skipping {name}: ../shared/meshes not present")
        return None
    mesh = mf.load(path)
    return mf.Mesh(mesh.vertices, mesh.faces)


def vtk_polydata(vertices, faces):
    """A ``vtkPolyData`` of triangles from (V, 3) positions and (F, 3) vertex ids (copies both)."""
    import numpy as np
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray

    points = vtk.vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(vertices, dtype=float), deep=True))
    offsets = numpy_to_vtkIdTypeArray(np.arange(0, 3 * len(faces) + 1, 3, dtype=np.int64), deep=True)
    connectivity = numpy_to_vtkIdTypeArray(np.asarray(faces).astype(np.int64).ravel(), deep=True)
    cells = vtk.vtkCellArray()
    cells.SetData(offsets, connectivity)
    polydata = vtk.vtkPolyData()
    polydata.SetPoints(points)
    polydata.SetPolys(cells)
    return polydata


def have(module: str) -> bool:
    try:
        importlib.import_module(module)
        return True
    except Exception:  # a peer that fails to import (missing .so) is simply absent
        return False


@dataclass
class Case:
    name: str
    run: Callable[[], Any]
    quality: Callable[[Any], dict] | None = None
    requires: tuple[str, ...] = ()


@dataclass
class Table:
    title: str
    cases: list[Case] = field(default_factory=list)
    warmup: int = 1
    repeat: int = 3

    def add(self, name, run, *, quality=None, requires=()):
        self.cases.append(Case(name, run, quality, tuple([requires] if isinstance(requires, str) else requires)))
        return self

    def measure(self) -> list[dict]:
        if os.environ.get("MESHFORGE_BENCH_QUICK") == "1":
            self.warmup, self.repeat = min(self.warmup, 1), min(self.repeat, 3)
        rows = []
        for case in self.cases:
            row = {"name": case.name}
            missing = [m for m in case.requires if not have(m)]
            if missing:
                row["error"] = f"not installed: {', '.join(missing)}"
                rows.append(row)
                continue
            try:
                for _ in range(self.warmup):
                    result = case.run()
                times = []
                for _ in range(self.repeat):
                    start = time.perf_counter()
                    result = case.run()
                    times.append(time.perf_counter() - start)
                row["time"] = statistics.median(times)
                row["min"] = min(times)
                if case.quality is not None:
                    row.update(case.quality(result))
            except Exception as error:  # a failing peer is a row, not a crash
                row["error"] = f"{type(error).__name__}: {str(error).splitlines()[0][:120] if str(error) else ''}"
            rows.append(row)
        return rows

    def print(self, file=sys.stdout) -> list[dict]:
        rows = self.measure()
        base = rows[0].get("time") if rows else None
        extra = [k for r in rows for k in r if k not in ("name", "time", "min", "error")]
        extra = list(dict.fromkeys(extra))
        print(f"\n**{self.title}**\n", file=file)
        header = ["library", "median", "min", f"x {rows[0]['name'] if rows else ''}", *extra, "note"]
        print("| " + " | ".join(header) + " |", file=file)
        print("|" + "---|" * len(header), file=file)
        for r in rows:
            t = r.get("time")
            ratio = f"{t / base:.2f}" if (t is not None and base) else "-"
            cells = [r["name"], _fmt_time(t), _fmt_time(r.get("min")), ratio]
            cells += [_fmt(r.get(k)) for k in extra]
            cells.append(r.get("error", ""))
            print("| " + " | ".join(cells) + " |", file=file)
        file.flush()
        _record(self.title, rows)
        return rows


class Interleaved:
    """Cases timed in alternation, round after round, so load bursts on the shared machine hit
    every case alike; the ratio column is the median over rounds of (case time / first case
    time) in the same round.  Each case has ``prepare()`` (untimed; a fresh input per round)
    and ``run(input)`` (timed).  One untimed warm-up round first; a failing case is a row."""

    def __init__(self, title: str, rounds: int = 7):
        self.title, self.rounds, self.cases = title, rounds, []

    def add(self, name, run, *, prepare=None, quality=None, requires=()):
        self.cases.append((name, run, prepare or (lambda: None), quality,
                           (requires,) if isinstance(requires, str) else tuple(requires)))
        return self

    def measure(self) -> list[dict]:
        import time

        rows = [{"name": c[0], "times": []} for c in self.cases]
        for row, (_, _, _, _, requires) in zip(rows, self.cases):
            missing = [m for m in requires if not have(m)]
            if missing:
                row["error"] = f"not installed: {', '.join(missing)}"
        for round_ in range(self.rounds + 1):
            order = list(range(len(self.cases)))
            order = order[round_ % len(order):] + order[:round_ % len(order)]   # rotate who goes first
            for k in order:
                _, run, prepare, quality, _ = self.cases[k]
                row = rows[k]
                if "error" in row:
                    continue
                try:
                    item = prepare()
                    start = time.perf_counter()
                    result = run(item)
                    elapsed = time.perf_counter() - start
                    if round_:
                        row["times"].append(elapsed)
                    elif quality is not None:
                        row.update(quality(result))
                except Exception as error:  # noqa: BLE001  (a failing peer is a row, not a crash)
                    row["error"] = f"{type(error).__name__}: {str(error)[:120]}"
        return rows

    def print(self, file=sys.stdout) -> list[dict]:
        rows = self.measure()
        base = rows[0]["times"]
        extra = list(dict.fromkeys(k for r in rows for k in r if k not in ("name", "times", "error")))
        print(f"\n**{self.title}**\n", file=file)
        header = ["library", "min", "median", f"x {rows[0]['name']} (median per round)", *extra, "note"]
        print("| " + " | ".join(header) + " |", file=file)
        print("|" + "---|" * len(header), file=file)
        for r in rows:
            times = r["times"]
            if times and len(base) == len(times):
                ratio = f"{statistics.median(t / b for t, b in zip(times, base)):.2f}"
            else:
                ratio = "-"
            cells = [r["name"], _fmt_time(min(times)) if times else "-", _fmt_time(statistics.median(times)) if times else "-", ratio]
            cells += [f"{r[k]:.4g}" if isinstance(r.get(k), float) else str(r.get(k, "-")) for k in extra]
            cells.append(r.get("error", ""))
            print("| " + " | ".join(cells) + " |", file=file)
        file.flush()
        _record(self.title, [{**{k: v for k, v in r.items() if k != "times"},
                              **({"time": statistics.median(r["times"]), "min": min(r["times"])} if r["times"] else {})}
                             for r in rows])
        return rows


def _record(title: str, rows: list[dict]) -> None:
    """Append the table to ``$MESHFORGE_BENCH_JSONL`` (one JSON line), when it is set."""
    path = os.environ.get("MESHFORGE_BENCH_JSONL")
    if not path:
        return
    line = {"script": Path(sys.argv[0]).name, "title": title, "rows": rows}
    with open(path, "a", encoding="utf-8") as out:
        out.write(json.dumps(line, default=_plain) + "\n")


def _plain(value):
    """JSON for numpy scalars and anything else a quality function returns."""
    try:
        return value.item()
    except (AttributeError, ValueError):
        return str(value)


def _fmt_time(t):
    if t is None:
        return "-"
    return f"{t * 1e3:.1f} ms" if t < 1 else f"{t:.2f} s"


def _fmt(value):
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
