"""Start-up of the command line: every command cold (a fresh kernel cache) and warm, and `import meshforge`.

Each command runs as a user runs it, in a new process (`python -m meshforge COMMAND ...`), on one
mesh (default: ``../shared/meshes/bunny.obj``, 6,598 triangles; else the bundled Spot,
triangulated).  *Cold*: with ``NUMBA_CACHE_DIR`` pointing to a new empty folder, so the command
compiles every kernel it uses (a fresh install's first run).  *Warm*: the median of ``--repeat``
runs once the cache holds the command's kernels.  ``import meshforge``: the median of
``python -X importtime -c "import meshforge"`` (its own cumulative figure) over ``--repeat`` runs.

Writes a markdown table (``--out FILE``, else standard output) for docs/startup.md.  The machines
are shared and noisy: compare columns measured in the same run.

    python benchmarks/bench_startup.py --out /tmp/startup.md
    python benchmarks/bench_startup.py --mesh ../shared/meshes/fandisk.off --no-cold --commands info
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from harness import shared_mesh

COMMANDS = {  # name -> arguments after the input file ({out} is a file in a scratch folder)
    "info": [],
    "convert": ["-o", "{out}.ply"],
    "distance": ["{input}"],
    "normals": ["-o", "{out}.obj"],
    "orient": ["-o", "{out}.ply"],
    "repair": ["-o", "{out}.ply"],
    "smooth": ["-o", "{out}.ply", "--method", "taubin"],
    "subdivide": ["-o", "{out}.ply", "--scheme", "loop"],
    "decimate": ["-o", "{out}.ply", "--ratio", "0.1"],
    "lod": None,  # on a progressive mesh of the input, made first
}

BEFORE = {  # measured by hand on bunny.obj before issue 13 (cold = a fresh cache folder), seconds
    "import meshforge": (None, 0.65),
    "info": (14.3, 1.5), "orient": (11.0, 0.9), "smooth": (8.9, 0.86), "subdivide": (10.1, 1.4),
    "decimate": (42.0, 1.4),
}


def run(argv: list[str], cache: Path, cwd: Path) -> float:
    """Wall-clock seconds of ``python -m meshforge argv`` with the kernel cache ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "meshforge", *argv], env=env, cwd=cwd, capture_output=True,
                          text=True)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"meshforge {' '.join(argv)} failed ({done.returncode}): {done.stderr.strip()}")
    return seconds


def import_seconds(repeat: int) -> float:
    """Median cumulative time of ``import meshforge`` as ``-X importtime`` reports it."""
    figures = []
    for _ in range(repeat):
        done = subprocess.run([sys.executable, "-X", "importtime", "-c", "import meshforge"], capture_output=True,
                              text=True, check=True)
        line = [ln for ln in done.stderr.splitlines() if re.search(r"\|\s*meshforge$", ln)][-1]
        figures.append(int(line.split("|")[1]) / 1e6)
    return statistics.median(figures)


def lod_flag(cache: Path, cwd: Path) -> str:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    text = subprocess.run([sys.executable, "-m", "meshforge", "lod", "--help"], env=env, cwd=cwd,
                          capture_output=True, text=True).stdout
    return "--target-faces" if "--target-faces" in text else "--faces"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mesh", help="mesh file (default: ../shared/meshes/bunny.obj, else bundled Spot)")
    parser.add_argument("--repeat", type=int, default=5, help="warm runs per command (median; default 5)")
    parser.add_argument("--commands", nargs="+", choices=list(COMMANDS), default=list(COMMANDS))
    parser.add_argument("--no-cold", action="store_true", help="skip the cold runs")
    parser.add_argument("--out", help="write the markdown table here (default: standard output)")
    args = parser.parse_args()

    scratch = Path(tempfile.mkdtemp(prefix="meshforge-startup-"))
    try:
        source = _input_mesh(args.mesh, scratch)
        rows = _measure(source, args, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    text = _table(source, rows, args)
    if args.out:
        Path(args.out).write_text(text)
    sys.stdout.write(text)
    return 0


def _input_mesh(path: str | None, scratch: Path) -> Path:
    if path:
        return Path(path).resolve()
    bunny = shared_mesh("bunny.obj")
    if bunny is not None:
        return bunny
    import meshforge as mf

    target = scratch / "spot.ply"
    mf.save(mf.data.load("spot").triangulate(), target)
    return target


def _measure(source: Path, args, scratch: Path) -> list[tuple]:
    warm_cache = scratch / "warm-cache"
    rows = [("import meshforge", None, import_seconds(args.repeat))]
    for name in args.commands:
        try:
            rows.append(_measure_command(name, source, args, scratch, warm_cache))
        except RuntimeError as error:  # a failing command is a row with its error, not the end of the run
            rows.append((name, None, None, str(error)))
        print(f"{name:>16}: " + _cells(rows[-1]), file=sys.stderr)
    return rows


def _cells(row) -> str:
    name, cold, warm, *error = row
    if error:
        return f"failed: {error[0]}"
    return f"cold {'-' if cold is None else f'{cold:.2f}'} s, warm {warm:.2f} s"


def _measure_command(name: str, source: Path, args, scratch: Path, warm_cache: Path) -> tuple:
    """(name, cold seconds or None, warm median seconds) of one command."""
    if name == "lod":
        pm = scratch / "input.pm"
        run(["decimate", str(source), "-o", str(scratch / "pm.ply"), "--ratio", "0.1", "--progressive", str(pm)],
            warm_cache, scratch)
        argv = ["lod", str(pm), "-o", str(scratch / "lod.ply"), lod_flag(warm_cache, scratch), "1000"]
    else:
        argv = [name, str(source), *(a.format(out=scratch / name, input=source) for a in COMMANDS[name])]
    cold = None
    if not args.no_cold:
        cold_cache = scratch / f"cold-{name}"
        cold = run(argv, cold_cache, scratch)
        shutil.rmtree(cold_cache, ignore_errors=True)
    run(argv, warm_cache, scratch)  # fill the shared cache
    warm = statistics.median(run(argv, warm_cache, scratch) for _ in range(args.repeat))
    return name, cold, warm


def _table(source: Path, rows, args) -> str:
    from meshforge import load

    mesh = load(source)
    bunny = source.name == "bunny.obj"
    lines = [f"Mesh: `{source.name}` ({mesh.n_vertices} vertices, {mesh.n_faces} faces); warm: median of "
             f"{args.repeat} runs; {os.cpu_count()} CPUs, shared machine.", ""]
    head = "| | cold (s) | warm (s) |"
    rule = "|---|---:|---:|"
    if bunny:
        head += " before: cold (s) | before: warm (s) |"
        rule += "---:|---:|"
    lines += [head, rule]
    for name, cold, warm, *error in rows:
        label = name if name == "import meshforge" else f"`meshforge {name}`"
        if error:
            lines.append(f"| {label} | failed: {error[0].splitlines()[-1][:120]} | |" + (" | |" if bunny else ""))
            continue
        cells = [label, "" if cold is None else f"{cold:.1f}", f"{warm:.2f}"]
        if bunny:
            before = BEFORE.get(name, (None, None))
            cells += ["" if b is None else f"{b:g}" for b in before]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
