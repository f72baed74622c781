"""Run every ``benchmarks/bench_*.py`` and write ``benchmarks/RESULTS.md``: one row per table.

Each script runs in its own process with a timeout; the tables it prints through
``harness.Table`` are collected (``$MESHFORGE_BENCH_JSONL``) into ``benchmarks/results/<script>.jsonl``
and ``RESULTS.md`` is rendered from all of those files, so ``--only`` re-runs some scripts and
keeps the others' last results.  A script that fails, times out or finds no shared meshes is
listed with what happened; the others still run.

For every table (an operation on one mesh) the row gives meshforge's time (the table's first
row, the one the table's ratios are relative to), the fastest peer and the peer with the best
quality figure, each with its time ratio **meshforge ÷ peer** (≤ 1.00: meshforge is as fast or
faster), and the quality figures of meshforge and that peer.  Times are the *fastest* of each
case's timed runs (the tables' ``min`` column): on a shared, loaded machine the median of a
few millisecond-long runs mostly measures the scheduler.

    python benchmarks/run_all.py                    # everything (takes long)
    python benchmarks/run_all.py --only spatial normals --quick
    python benchmarks/run_all.py --skip startup batch --timeout 300
    python benchmarks/run_all.py --render           # RESULTS.md from the stored results only
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
STORE = HERE / "results"
RESULTS = HERE / "RESULTS.md"

HIGHER_IS_BETTER = ("same", "agree", "manifold", "watertight", "regular", "q min", "q mean", "min angle",
                    "share", "success", "ok")
LOWER_IS_BETTER = ("err", "rms", "hausdorff", "max |", "dist", "dev", "loss", "non-manifold", "boundary",
                   "holes", "time", "flipped", "max angle")

NOTES = {
    # title fragment -> what was tried where a row is behind its target peer (docs pages have the detail)
    "first ray hit, 100,000 rays": (
        "tried: watertight test with exact edge signs, 64-byte rows of float32 child boxes in pre-order, "
        "nearer-first loop testing leaves in place, two threads from 10k rays (1.4-1.9x over one). "
        "Profile: 15.3 rows and 3.7 triangles per ray, ~1 us per ray on one core, ~30 ns per row "
        "visited: memory latency, not arithmetic (one cache line per row changed nothing); Embree "
        "fetches fewer, wider (4/8) SIMD nodes and tests triangles in float32"),
    "inside/outside, 100,000 points": (
        "occupancy grid (about two cells per triangle): points in cells no triangle's box reaches take the "
        "winding number of their connected region (one exact axis ray each), the rest walk ~1.2 cells "
        "counting exact crossings; exact"),
    "BVH build": (
        "the same tree without a box fit or a Morton pre-sort (boxes from the SAH bins), ray layouts made "
        "on first use, the root's two subtrees on two threads; on one thread about Open3D's CPU when "
        "quiet; what remains is the binning and partition passes (scalar box updates where Embree "
        "runs SIMD-wide on all cores)"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="NAME",
                        help="run only the scripts whose name contains one of these (e.g. spatial normals)")
    parser.add_argument("--skip", nargs="+", metavar="NAME", default=(),
                        help="leave out the scripts whose name contains one of these (their stored results stay)")
    parser.add_argument("--quick", action="store_true",
                        help="time each case at most 3 times after at most one warm-up run (MESHFORGE_BENCH_QUICK=1; "
                             "some scripts also take smaller inputs)")
    parser.add_argument("--timeout", type=float, default=1200.0, metavar="SECONDS",
                        help="stop a script after this long (default 1200)")
    parser.add_argument("--render", action="store_true", help="only write RESULTS.md from the stored results")
    parser.add_argument("-o", "--output", type=Path, default=RESULTS, help="the Markdown file to write")
    args = parser.parse_args(argv)

    scripts = sorted(HERE.glob("bench_*.py"))
    if args.only:
        scripts = [s for s in scripts if any(word in s.stem for word in args.only)]
    scripts = [s for s in scripts if not any(word in s.stem for word in args.skip)]
    if not scripts:
        parser.error("no bench_*.py script left to run")
    STORE.mkdir(exist_ok=True)
    if not args.render:
        for script in scripts:
            _run(script, timeout=args.timeout, quick=args.quick)
    args.output.write_text(render(), encoding="utf-8")
    print(f"wrote {args.output}")
    return 0


def _run(script: Path, *, timeout: float, quick: bool) -> None:
    tables = STORE / f"{script.stem}.jsonl"
    tables.unlink(missing_ok=True)
    env = dict(os.environ, MESHFORGE_BENCH_JSONL=str(tables))
    if quick:
        env["MESHFORGE_BENCH_QUICK"] = "1"
    started = datetime.datetime.now(datetime.timezone.utc)
    load = _load()
    clock = time.perf_counter()
    print(f"running {script.name} …", flush=True)
    try:
        done = subprocess.run([sys.executable, str(script)], cwd=HERE, env=env, capture_output=True, text=True,
                              timeout=timeout)
        status = "ok" if done.returncode == 0 else f"failed (exit {done.returncode})"
        output, errors = done.stdout, done.stderr
    except subprocess.TimeoutExpired as stopped:
        status = f"timed out after {timeout:.0f} s"
        output = stopped.stdout.decode() if isinstance(stopped.stdout, bytes) else (stopped.stdout or "")
        errors = stopped.stderr.decode() if isinstance(stopped.stderr, bytes) else (stopped.stderr or "")
    skipped = [line.strip() for line in output.splitlines() if line.lower().startswith("skipping")]
    said = [line.strip() for line in output.splitlines()
            if line.strip() and not line.lstrip().startswith(("|", "**")) and line.strip() not in skipped]
    run = {"script": script.name, "status": status, "started": started.strftime("%Y-%m-%d %H:%M UTC"),
           "seconds": round(time.perf_counter() - clock, 1), "load": load, "quick": quick, "skipped": skipped,
           "said": said[:12],
           "tail": "" if status == "ok" else "\n".join(errors.strip().splitlines()[-3:])}
    (STORE / f"{script.stem}.run.json").write_text(json.dumps(run, indent=1), encoding="utf-8")
    print(f"  {status} in {run['seconds']} s", flush=True)


def _load() -> str:
    try:
        return " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


# ------------------------------------------------------------------ rendering
def render() -> str:
    lines = ["# Benchmark results: every operation against its peers", ""]
    lines += _machine() + [""]
    lines += [
        "Generated by `python benchmarks/run_all.py` from the tables the `bench_*.py` scripts print "
        "(each docs page keeps its detailed table).  One row per table: an operation on one mesh.  "
        "**mf ÷ peer** is meshforge's time over the peer's: at most 1.00 means meshforge is as fast or "
        "faster.  *fastest* is the quickest peer, *best quality* the peer with the best first quality "
        "figure of the table (where the figure says which way is better).  Times are the fastest of "
        "each case's in-process runs (the tables' `min` column; the medians of short runs on a loaded "
        "machine mostly measure the scheduler): read the ratios, not the absolute times.", ""]
    runs = {p.stem[: -len(".run")]: json.loads(p.read_text()) for p in sorted(STORE.glob("*.run.json"))}
    header = ("| operation, mesh | meshforge | fastest peer | mf ÷ fastest | best-quality peer | mf ÷ best | "
              "quality: meshforge / best peer | note |")
    for stem, run in runs.items():
        tables = _tables(STORE / f"{stem}.jsonl")
        when = f"{run['started']}, load {run['load']}{', quick' if run.get('quick') else ''}"
        lines += [f"## {run['script']} ({when})", ""]
        if run["status"] != "ok":
            lines += [f"*{run['status']}*" + (f": `{run['tail'].splitlines()[-1]}`" if run["tail"] else ""), ""]
        for note in run.get("skipped", []):
            lines += [f"*{note}*", ""]
        if run.get("said"):
            lines += [f"- {line}" for line in run["said"]] + [""]
        if not tables:
            lines += ["(no harness tables: the script prints its own report)" if run["status"] == "ok" else "", ""]
            continue
        lines += [header, "|" + "---|" * 8]
        lines += [_row(table) for table in tables] + [""]
    return "\n".join(lines).rstrip() + "\n"


def _machine() -> list[str]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    memory = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        memory = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    versions = []
    for name in ("numpy", "numba", "scipy"):
        try:
            versions.append(f"{name} {__import__(name).__version__}")
        except Exception:
            pass
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return [f"- **Machine**: {cpu}, {os.cpu_count()} logical CPUs{memory}, {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, {', '.join(versions)}",
            f"- **Rendered**: {now}; each script's own start time and load average (1, 5, 15 min) are in "
            "its heading"]


def _tables(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def _row(table: dict) -> str:
    rows = [dict(r, time=r.get("min", r.get("time"))) for r in table["rows"]]
    base = rows[0] if rows else {}
    mf_time = base.get("time")
    peers = [r for r in rows[1:] if not r["name"].lower().startswith("meshforge") and r.get("time") is not None]
    fastest = min(peers, key=lambda r: r["time"], default=None)
    key, better = _quality_key(rows)
    best = None
    if key is not None:
        scored = [r for r in peers if isinstance(r.get(key), (int, float))]
        if scored:
            target = (max if better == "higher" else min)(r[key] for r in scored)
            best = min((r for r in scored if r[key] == target), key=lambda r: r["time"])
    cells = [table["title"], _time(mf_time) if mf_time is not None else f"- ({base.get('error', 'no time')})"]
    for peer in (fastest, best):
        if peer is None:
            cells += ["-", "-"]
        else:
            cells += [f"{peer['name']} ({_time(peer['time'])})",
                      f"**{mf_time / peer['time']:.2f}**" if mf_time and peer["time"] else "-"]
    quality = []
    for k in _quality_keys(rows):
        mine = base.get(k)
        theirs = best.get(k) if best is not None else None
        if mine is None and theirs is None:
            continue
        quality.append(f"{k}: {_value(mine)}" + (f" / {_value(theirs)}" if best is not None else ""))
    variants = [r for r in rows[1:] if r["name"].lower().startswith("meshforge") and isinstance(r.get(key), (int, float))]
    if variants and isinstance(base.get(key), (int, float)):
        top = (max if better == "higher" else min)(variants, key=lambda r: r[key])
        if (top[key] > base[key]) if better == "higher" else (top[key] < base[key]):
            quality.append(f"best meshforge variant: {top['name']}, {_value(top[key])} ({_time(top['time'])})")
    cells.append("; ".join(quality))
    cells.append(next((text for fragment, text in NOTES.items() if fragment in table["title"]), ""))
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _quality_keys(rows) -> list[str]:
    keys = []
    for r in rows:
        for k in r:
            if k not in ("name", "time", "min", "error") and k not in keys:
                keys.append(k)
    return keys


def _quality_key(rows):
    """The first quality figure whose name says which way is better: (key, "higher" | "lower")."""
    for k in _quality_keys(rows):
        name = k.lower()
        if any(word in name for word in HIGHER_IS_BETTER) and "non-" not in name:
            return k, "higher"
        if any(word in name for word in LOWER_IS_BETTER):
            return k, "lower"
    return None, None


def _time(t: float) -> str:
    return f"{t * 1e3:.1f} ms" if t < 1 else f"{t:.2f} s"


def _value(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


if __name__ == "__main__":
    sys.exit(main())
