"""Start-up of the command line: every command's first run on a fresh install, and warm, and `import meshforge`.

Each command runs as a user runs it, in a new process (`python -m meshforge COMMAND ...`), on one
mesh (default: ``../shared/meshes/bunny.obj``, 6,598 triangles; else the bundled Spot,
triangulated).

- *Fresh install* (the cold column): the package installed from a wheel built from this tree as
  ``pip install .`` builds it (``setup.py`` compiles the kernels into the wheel: ``--wheel`` gives
  one already built, else it is built first and its build time reported), unpacked with
  ``pip install --no-deps --target`` (bytecode compiled, as pip does), and a new empty kernel
  cache folder for each command: what a user's first run of that command after ``pip install``
  costs, the shipped kernels' adoption included.
- *No shipped kernels*: the source tree with a new empty cache folder, so the command compiles every
  kernel it uses (a wheel built with ``MESHFORGE_BUILD_KERNELS=0``, or one copied to another
  machine, numpy or numba).  ``--no-compile`` skips it (minutes of CPU for all the commands).
- *Warm*: the median of ``--repeat`` runs once the cache holds the command's kernels (the installed
  package's, when there is one; else the source tree's).

Each run is timed in CPU seconds (user + system of the process and its children, the figure to
quote on a shared machine) and wall-clock seconds.  Python's bytecode is cached (in a scratch
folder) as for an installed package.  ``import meshforge``: the median of ``python -X importtime -c
"import meshforge"`` (its own cumulative figure) over ``--repeat`` runs.  ``--quick``: the common
commands and the slowest first runs, warm runs twice.

``--baseline SRC`` also measures another source tree (e.g. an earlier release unpacked with
``git archive``), run for run interleaved with this one so both see the same load, and adds its
columns and the ratio (its cold column: no shipped kernels).  Writes a markdown table
(``--out FILE``, else standard output) for docs/startup.md.  The machines are shared and noisy:
compare columns measured in the same run.

    python benchmarks/bench_startup.py --out /tmp/startup.md
    python benchmarks/bench_startup.py --wheel dist/meshforge-0.2.0-py3-none-any.whl --no-compile
    python benchmarks/bench_startup.py --installed-python .ci-venv/bin/python --no-compile
    python benchmarks/bench_startup.py --quick --baseline /tmp/meshforge-0.1/src
    python benchmarks/bench_startup.py --mesh ../shared/meshes/fandisk.off --no-cold --commands info
"""

from __future__ import annotations

import argparse
import os
import resource
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from harness import shared_mesh

COMMANDS = {  # name -> arguments ({input}: the mesh, {out}: a path in a scratch folder, {x}: an input made first)
    "info": ["{input}"],
    "convert": ["{input}", "-o", "{out}.ply"],
    "distance": ["{input}", "{input}"],
    "normals": ["{input}", "-o", "{out}.obj"],
    "orient": ["{input}", "-o", "{out}.ply"],
    "repair": ["{input}", "-o", "{out}.ply"],
    "holes": ["{input}"],
    "smooth": ["{input}", "-o", "{out}.ply", "--method", "taubin"],
    "subdivide": ["{input}", "-o", "{out}.ply", "--scheme", "loop"],
    "sharpen": ["{input}", "-o", "{out}.ply"],
    "spectral": ["{input}", "-o", "{out}.ply", "--modes", "20"],
    "warp": ["{input}", "-o", "{out}.ply", "--twist", "30"],
    "truncate": ["{input}", "-o", "{out}.ply"],
    "bevel": ["{input}", "-o", "{out}.ply"],
    "decimate": ["{input}", "-o", "{out}.ply", "--ratio", "0.1"],
    "remesh": ["{input}", "-o", "{out}.ply", "--iterations", "2"],
    "deform": ["{input}", "-o", "{out}.ply", "--handles", "{handles}"],
    "lod": ["{pm}", "-o", "{out}.ply", "--target-faces", "1000"],
    "voxelize": ["{input}", "-o", "{out}.npz", "--resolution", "32"],
    "isosurface": ["{grid}", "-o", "{out}.ply"],
    "boolean": ["{sphere}", "{sphere_moved}", "-o", "{out}.ply", "--op", "union"],
    "crop": ["{input}", "-o", "{out}.ply", "--plane", "0", "0", "0", "1", "0", "0"],
    "render": ["{input}", "-o", "{out}.png", "--size", "320x240"],
    "view": ["{input}", "-o", "{out}.html"],
    "run": ["{pipeline}", "{input}", "-o", "{out}.ply"],
    "batch": ["{input}", "--pipeline", "{pipeline}", "-o", "{out}_batch", "--workers", "1"],
    "demo": ["-o", "{out}_demo"],
    "precompile": [],
}
"""Every command of ``meshforge.cli.COMMAND_NAMES`` with a valid command line.  ``boolean`` unites two
overlapping icospheres (it needs closed inputs); ``demo`` works on the bundled Spot whatever ``--mesh``
is; ``precompile`` compiles every kernel (its cold run is the whole cache)."""

QUICK = ("info", "convert", "orient", "smooth", "subdivide", "decimate", "deform", "truncate")
"""The commands ``--quick`` runs (cold once, warm twice): the common ones and the slowest first runs."""


class Tree:
    """One meshforge source tree: where it is imported from and its own warm kernel cache."""

    def __init__(self, label: str, src: Path, scratch: Path, installed: Path | None = None):
        self.label, self.src, self.installed = label, src, installed
        self.scratch = scratch / label
        self.scratch.mkdir()
        self.warm_cache = self.scratch / "warm-cache"

    def env(self, cache: Path, installed: bool = False) -> dict:
        # Bytecode cached as an installed package has it (in a scratch folder, not in the source tree;
        # pip compiled the installed copy's).
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "XDG_CACHE_HOME")}
        if installed:
            if self.installed.is_file():  # the interpreter of an environment meshforge was installed into
                return {**{k: v for k, v in env.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")},
                        "NUMBA_CACHE_DIR": str(cache)}
            return {**env, "PYTHONPATH": str(self.installed), "NUMBA_CACHE_DIR": str(cache)}
        return {**env, "PYTHONPATH": str(self.src), "NUMBA_CACHE_DIR": str(cache),
                "PYTHONPYCACHEPREFIX": str(self.scratch / "pycache")}

    def run(self, argv: list[str], cache: Path | None = None, source: bool = False) -> tuple[float, float]:
        """(CPU, wall-clock) seconds of ``python -m meshforge argv`` (the warm cache unless ``cache``; the
        installed package if there is one, unless ``source``).

        CPU: user + system time of the process and its children (``resource.getrusage``)."""
        installed = self.installed is not None and not source
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        python = str(self.installed) if installed and self.installed.is_file() else sys.executable
        done = subprocess.run([python, "-m", "meshforge", *argv],
                              env=self.env(cache or self.warm_cache, installed),
                              cwd=self.scratch, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise RuntimeError(f"meshforge {argv[0]} failed ({done.returncode}): {done.stderr.strip()}")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return cpu, seconds

    def import_seconds(self) -> float:
        """Cumulative wall time of ``import meshforge`` as ``-X importtime`` reports it (meshforge's own
        modules and whatever they import)."""
        done = subprocess.run([sys.executable, "-X", "importtime", "-c", "import meshforge"],
                              env=self.env(self.warm_cache), capture_output=True, text=True, check=True)
        line = [ln for ln in done.stderr.splitlines() if re.search(r"\|\s*meshforge$", ln)][-1]
        return int(line.split("|")[1]) / 1e6

    def argv(self, name: str, source: Path) -> list[str]:
        """The command line of ``name`` on ``source``, with the inputs it needs made first (warm cache)."""
        out = self.scratch / name
        fields = {"input": str(source), "out": str(out)}
        words = COMMANDS[name]
        if any("{pm}" in w for w in words):
            fields["pm"] = str(self._made("input.pm", ["decimate", str(source), "-o", str(self.scratch / "pm.ply"),
                                                       "--ratio", "0.1", "--progressive"]))
        if any("{grid}" in w for w in words):
            fields["grid"] = str(self._made("grid.npz", ["voxelize", str(source), "--resolution", "32", "-o"]))
        if any("{handles}" in w for w in words):
            fields["handles"] = str(self._handles(source))
        if any("{pipeline}" in w for w in words):
            fields["pipeline"] = str(self._pipeline())
        if any("{sphere" in w for w in words):
            fields["sphere"], fields["sphere_moved"] = (str(p) for p in self._spheres())
        return [name, *(w.format(**fields) for w in words)]

    def _made(self, name: str, argv: list[str]) -> Path:
        """``scratch/name``, written by ``meshforge argv name`` unless it exists."""
        target = self.scratch / name
        if not target.exists():
            self.run([*argv, str(target)])
        return target

    def _handles(self, source: Path) -> Path:
        """A handles file for ``deform``: the vertex of largest y moves up by 5 % of the bounding box, the
        ten of smallest y stay."""
        target = self.scratch / "handles.json"
        if not target.exists():
            import json

            import numpy as np
            from meshforge import load

            vertices = load(source).vertices
            order = np.argsort(vertices[:, 1])
            lift = 0.05 * float(np.ptp(vertices, axis=0).max())
            target.write_text(json.dumps({"handles": {str(int(order[-1])): (vertices[order[-1]] + [0, lift, 0]).tolist()},
                                          "anchors": [int(v) for v in order[:10]]}))
        return target

    def _pipeline(self) -> Path:
        target = self.scratch / "pipeline.toml"
        target.write_text('[[step]]\ncommand = "repair"\n\n[[step]]\ncommand = "decimate"\nratio = 0.5\n\n'
                          '[[step]]\ncommand = "smooth"\n')
        return target

    def _spheres(self) -> tuple[Path, Path]:
        first, second = self.scratch / "sphere.ply", self.scratch / "sphere_moved.ply"
        if not first.exists():
            from meshforge import save, shapes

            sphere = shapes.icosphere(3)
            save(sphere, first)
            save(sphere.moved(vertices=sphere.vertices + [0.5, 0.2, 0.1]), second)
        return first, second


Timing = tuple[float, float]  # (CPU seconds, wall-clock seconds) of one run


def measure(name: str, trees: list[Tree], source: Path, args: argparse.Namespace,
            argv_of: dict[str, list[str]] | None = None) -> list[tuple[tuple[Timing | None, Timing | None], Timing] | str]:
    """Per tree: ((fresh install, no shipped kernels: (CPU, wall) or None), warm (median CPU, median wall)), or
    the error text."""
    results: list = []
    argvs: list[list[str] | None] = []
    for tree in trees:
        try:
            argvs.append(argv_of[tree.label] if argv_of else tree.argv(name, source))
            fresh = cold = None
            if not args.no_cold and tree.installed is not None:
                cache = tree.scratch / f"fresh-{name}"
                fresh = tree.run(argvs[-1], cache)
                shutil.rmtree(cache, ignore_errors=True)
            if not args.no_cold and not args.no_compile:
                cache = tree.scratch / f"cold-{name}"
                cold = tree.run(argvs[-1], cache, source=True)
                shutil.rmtree(cache, ignore_errors=True)
            tree.run(argvs[-1])  # fill the warm cache (the installed package's, if there is one)
            results.append([(fresh, cold), []])
        except RuntimeError as error:
            argvs.append(None)
            results.append(str(error))
            print(error, file=sys.stderr)
    for _ in range(args.repeat):  # interleaved: every tree sees the same load
        for tree, argv, result in zip(trees, argvs, results):
            if isinstance(result, list) and argv is not None:
                result[1].append(tree.run(argv))
    return [(r[0], (statistics.median(c for c, _ in r[1]), statistics.median(w for _, w in r[1])))
            if isinstance(r, list) else r for r in results]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mesh", help="mesh file (default: ../shared/meshes/bunny.obj, else bundled Spot)")
    parser.add_argument("--info-mesh", help="a second mesh for a warm `info` row (default: "
                                            "../shared/meshes/fandisk.off, 12,946 faces, if present)")
    parser.add_argument("--repeat", type=int, default=5, help="warm runs per command (median; default 5)")
    parser.add_argument("--commands", nargs="+", choices=list(COMMANDS), default=None,
                        help="commands to measure (default: all, or those of --quick)")
    parser.add_argument("--quick", action="store_true",
                        help=f"only {', '.join(QUICK)}, warm runs repeated twice")
    parser.add_argument("--no-cold", action="store_true", help="skip the first runs (fresh install and no shipped kernels)")
    parser.add_argument("--no-compile", action="store_true", help="skip the first runs without shipped kernels")
    parser.add_argument("--wheel", help="a wheel built from this tree with its kernels (default: build one)")
    parser.add_argument("--installed-python", help="the Python of an environment this tree was installed into with "
                                                   "`pip install .` (its fresh-install runs instead of a wheel's)")
    parser.add_argument("--baseline", metavar="SRC", help="another meshforge source tree to measure beside this one")
    parser.add_argument("--out", help="write the markdown table here (default: standard output)")
    args = parser.parse_args()
    if args.commands is None:
        args.commands = list(QUICK if args.quick else COMMANDS)
    if args.quick:
        args.repeat = min(args.repeat, 2)

    import meshforge

    scratch = Path(tempfile.mkdtemp(prefix="meshforge-startup-"))
    try:
        installed = (None if args.no_cold else Path(args.installed_python).absolute() if args.installed_python
                     else _install(args.wheel, scratch))
        trees = [Tree("this", Path(meshforge.__file__).resolve().parents[1], scratch, installed)]
        if args.baseline:
            trees.append(Tree("baseline", Path(args.baseline).resolve(), scratch))
        source = _input_mesh(args.mesh, scratch)
        imports = [statistics.median(tree.import_seconds() for _ in range(args.repeat)) for tree in trees]
        rows: list = [("import meshforge", [((None, None), (s, s)) for s in imports])]
        for name in args.commands:
            rows.append((f"`meshforge {name}`", measure(name, trees, source, args)))
            print(f"{name:>12}: {rows[-1][1]}", file=sys.stderr, flush=True)
        info_mesh = Path(args.info_mesh) if args.info_mesh else shared_mesh("fandisk.off")
        if info_mesh is not None:
            cold = args.no_cold
            args.no_cold = True
            argv = ["info", str(Path(info_mesh).resolve())]
            rows.append((f"`meshforge info {info_mesh.name}`",
                         measure("info", trees, source, args, {tree.label: argv for tree in trees})))
            args.no_cold = cold
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    text = _table(source, rows, args)
    if args.out:
        Path(args.out).write_text(text)
    sys.stdout.write(text)
    return 0


def _install(wheel: str | None, scratch: Path) -> Path:
    """The site folder of a wheel with compiled kernels installed (``--target``, bytecode compiled)."""
    if wheel is None:
        root = Path(__file__).resolve().parents[1]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(scratch / "dist"), str(root)],
                       check=True, env={**os.environ, "MESHFORGE_BUILD_KERNELS": "1"})
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        print(f"wheel with kernels built in {cpu:.0f} s of CPU, {time.perf_counter() - start:.0f} s wall",
              file=sys.stderr, flush=True)
        (wheel,) = (str(w) for w in (scratch / "dist").glob("meshforge-*.whl"))
    site = scratch / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), wheel], check=True)
    if not (site / "meshforge" / "_kernels").is_dir():
        raise SystemExit(f"{wheel} holds no compiled kernels (built with MESHFORGE_BUILD_KERNELS=0?)")
    return site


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


def _seconds(x: float) -> str:
    return f"{x:.2f}" if x >= 0.1 else f"{x:.3f}"


def _table(source: Path, rows: list, args: argparse.Namespace) -> str:
    from meshforge import load

    mesh = load(source)
    baseline = args.baseline is not None
    lines = [f"Mesh `{source.name}` ({mesh.n_vertices} vertices, {mesh.n_faces} faces); CPU: user + system seconds "
             f"of the process; fresh install: the wheel with its kernels, a new cache folder; no shipped kernels: a "
             f"new cache folder, every kernel compiled; warm: median of {args.repeat} runs; `import meshforge`: its "
             f"`-X importtime` figure; {os.cpu_count()} CPUs, shared machine.", ""]
    head = ("| | fresh install CPU (s) | fresh install wall (s) | no shipped kernels CPU (s) | no shipped kernels wall (s) "
            "| warm CPU (s) | warm wall (s) |")
    rule = "|---|---:|---:|---:|---:|---:|---:|"
    if baseline:
        head += " baseline cold CPU (s) | baseline warm CPU (s) | cold CPU: baseline / this | warm CPU: baseline / this |"
        rule += "---:|---:|---:|---:|"
    lines += [head, rule]

    def first(t: Timing | None, k: int) -> str:
        return "" if t is None else f"{t[k]:.1f}"

    for label, results in rows:
        cells = [label]
        for k, result in enumerate(results):
            if isinstance(result, str):  # the error itself went to stderr
                cells += ["failed"] * (6 if k == 0 else 2)
                continue
            (fresh, cold), warm = result
            if k == 0:
                cells += [first(fresh, 0), first(fresh, 1), first(cold, 0), first(cold, 1),
                          _seconds(warm[0]), _seconds(warm[1])]
            else:
                cells += [first(cold, 0), _seconds(warm[0])]
        if baseline:
            a, b = results
            both = not isinstance(a, str) and not isinstance(b, str)
            cells.append(f"{b[0][1][0] / a[0][1][0]:.1f}" if both and a[0][1] and b[0][1] else "")
            cells.append(f"{b[1][0] / a[1][0]:.1f}" if both else "")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
