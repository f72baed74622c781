"""Start-up of the command line: every command cold (a fresh kernel cache) and warm, and `import meshforge`.

Each command runs as a user runs it, in a new process (`python -m meshforge COMMAND ...`), on one
mesh (default: ``../shared/meshes/bunny.obj``, 6,598 triangles; else the bundled Spot,
triangulated).  *Cold*: with ``NUMBA_CACHE_DIR`` pointing to a new empty folder, so the command
compiles every kernel it uses (a fresh install's first run).  *Warm*: the median of ``--repeat``
runs once the cache holds the command's kernels.  Python's bytecode is cached (in a scratch folder)
as for an installed package.  ``import meshforge``: the median of
``python -X importtime -c "import meshforge"`` (its own cumulative figure) over ``--repeat`` runs.

``--baseline SRC`` also measures another source tree (e.g. an earlier release unpacked with
``git archive``), run for run interleaved with this one so both see the same load, and adds its
columns and the ratio.  Writes a markdown table (``--out FILE``, else standard output) for
docs/startup.md.  The machines are shared and noisy: compare columns measured in the same run.

    python benchmarks/bench_startup.py --out /tmp/startup.md
    python benchmarks/bench_startup.py --baseline /tmp/meshforge-0.1/src --commands info decimate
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

COMMANDS = {  # name -> arguments after the input file ({out}: a file in a scratch folder)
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


class Tree:
    """One meshforge source tree: where it is imported from and its own warm kernel cache."""

    def __init__(self, label: str, src: Path, scratch: Path):
        self.label, self.src = label, src
        self.scratch = scratch / label
        self.scratch.mkdir()
        self.warm_cache = self.scratch / "warm-cache"

    def env(self, cache: Path) -> dict:
        # Bytecode cached as an installed package has it (in a scratch folder, not in the source tree).
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        return {**env, "PYTHONPATH": str(self.src), "NUMBA_CACHE_DIR": str(cache),
                "PYTHONPYCACHEPREFIX": str(self.scratch / "pycache")}

    def run(self, argv: list[str], cache: Path | None = None) -> float:
        """Wall-clock seconds of ``python -m meshforge argv`` (the warm cache unless ``cache``)."""
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "meshforge", *argv], env=self.env(cache or self.warm_cache),
                              cwd=self.scratch, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(f"meshforge {argv[0]} failed ({done.returncode}): {done.stderr.strip()}")
        return seconds

    def import_seconds(self) -> float:
        """Cumulative time of ``import meshforge`` as ``-X importtime`` reports it."""
        done = subprocess.run([sys.executable, "-X", "importtime", "-c", "import meshforge"],
                              env=self.env(self.warm_cache), capture_output=True, text=True, check=True)
        line = [ln for ln in done.stderr.splitlines() if re.search(r"\|\s*meshforge$", ln)][-1]
        return int(line.split("|")[1]) / 1e6

    def argv(self, name: str, source: Path) -> list[str]:
        out = self.scratch / name
        if name != "lod":
            return [name, str(source), *(a.format(out=out, input=source) for a in COMMANDS[name])]
        pm = self.scratch / "input.pm"
        if not pm.exists():
            self.run(["decimate", str(source), "-o", f"{out}_pm.ply", "--ratio", "0.1", "--progressive", str(pm)])
        help_text = subprocess.run([sys.executable, "-m", "meshforge", "lod", "--help"], env=self.env(self.warm_cache),
                                   capture_output=True, text=True).stdout
        flag = "--target-faces" if "--target-faces" in help_text else "--faces"
        return ["lod", str(pm), "-o", f"{out}.ply", flag, "1000"]


def measure(name: str, trees: list[Tree], source: Path, args) -> list:
    """Per tree: (cold seconds or None, warm median seconds), or the error text."""
    results = []
    argvs = []
    for tree in trees:
        try:
            argvs.append(tree.argv(name, source))
            cold = None
            if not args.no_cold:
                cache = tree.scratch / f"cold-{name}"
                cold = tree.run(argvs[-1], cache)
                shutil.rmtree(cache, ignore_errors=True)
            tree.run(argvs[-1])  # fill the warm cache
            results.append([cold, []])
        except RuntimeError as error:
            argvs.append(None)
            results.append(str(error))
    for _ in range(args.repeat):  # interleaved: every tree sees the same load
        for tree, argv, result in zip(trees, argvs, results):
            if isinstance(result, list):
                result[1].append(tree.run(argv))
    return [(r[0], statistics.median(r[1])) if isinstance(r, list) else r for r in results]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mesh", help="mesh file (default: ../shared/meshes/bunny.obj, else bundled Spot)")
    parser.add_argument("--repeat", type=int, default=5, help="warm runs per command (median; default 5)")
    parser.add_argument("--commands", nargs="+", choices=list(COMMANDS), default=list(COMMANDS))
    parser.add_argument("--no-cold", action="store_true", help="skip the cold runs")
    parser.add_argument("--baseline", metavar="SRC", help="another meshforge source tree to measure beside this one")
    parser.add_argument("--out", help="write the markdown table here (default: standard output)")
    args = parser.parse_args()

    import meshforge

    scratch = Path(tempfile.mkdtemp(prefix="meshforge-startup-"))
    try:
        trees = [Tree("this", Path(meshforge.__file__).resolve().parents[1], scratch)]
        if args.baseline:
            trees.append(Tree("baseline", Path(args.baseline).resolve(), scratch))
        source = _input_mesh(args.mesh, scratch)
        imports = [statistics.median(tree.import_seconds() for _ in range(args.repeat)) for tree in trees]
        rows = [("import meshforge", [(None, s) for s in imports])]
        for name in args.commands:
            rows.append((name, measure(name, trees, source, args)))
            print(f"{name:>12}: {rows[-1][1]}", file=sys.stderr)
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


def _table(source: Path, rows, args) -> str:
    from meshforge import load

    mesh = load(source)
    baseline = args.baseline is not None
    lines = [f"Mesh `{source.name}` ({mesh.n_vertices} vertices, {mesh.n_faces} faces); warm: median of "
             f"{args.repeat} runs; {os.cpu_count()} CPUs, shared machine.", ""]
    head, rule = "| | cold (s) | warm (s) |", "|---|---:|---:|"
    if baseline:
        head += " baseline cold (s) | baseline warm (s) | cold: baseline / this | warm: baseline / this |"
        rule += "---:|---:|---:|---:|"
    lines += [head, rule]
    for name, results in rows:
        label = name if name == "import meshforge" else f"`meshforge {name}`"
        cells = [label]
        for result in results:
            if isinstance(result, str):  # the error itself went to stderr
                cells += ["failed", "failed"]
            else:
                cold, warm = result
                cells += ["" if cold is None else f"{cold:.1f}", f"{warm:.2f}" if warm >= 0.1 else f"{warm:.3f}"]
        if baseline:
            a, b = results
            both = not isinstance(a, str) and not isinstance(b, str)
            cells.append(f"{b[0] / a[0]:.1f}" if both and a[0] and b[0] else "")
            cells.append(f"{b[1] / a[1]:.1f}" if both else "")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
