"""Run a pipeline on every file a pattern matches: on this machine's cores or a Dask cluster.

Outputs are written atomically under the output folder at the inputs' paths relative to the
pattern's folder (--format changes their extension), with results.parquet and results.csv: one
row per input file with its status (ok, error, skipped), the error message, per-step times and
counts and the info figures of input and output (columns: docs/batch.md).  A bad file never
stops the batch: its row says what went wrong.  --resume skips files whose output exists and
whose earlier row is ok for the same input checksum.

By default the files run on a local process pool (one worker per core, each warmed once);
--scheduler tcp://HOST:PORT sends them to a Dask distributed cluster (started with `dask
scheduler` and `dask worker`; the workers must see the same paths), --scheduler local starts a
LocalCluster on 127.0.0.1 for the run.  Dask needs the optional extra meshforge[batch].

Examples:
  meshforge batch 'scans/**/*.ply' --pipeline clean.toml -o cleaned/
  meshforge batch assets/ --pipeline lod.toml -o lods/ --format obj --workers 4
  meshforge batch 'scans/**/*.ply' --pipeline clean.toml -o cleaned/ --resume
  meshforge batch 'scans/**/*.ply' --pipeline clean.toml -o cleaned/ --scheduler tcp://10.0.0.5:8786
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ._common import add_ascii_flag, add_json_flag, print_json, progress

NAME = "batch"
STEP = False  # a batch is not a step of a pipeline
HELP = "run a pipeline on many files (local process pool or a Dask cluster), with a results table"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("pattern", metavar="GLOB",
                        help="files to process: a glob (quote it; ** matches folders at any depth) or a folder "
                             "(every .obj .off .ply .stl under it)")
    parser.add_argument("--pipeline", required=True, metavar="P.toml",
                        help="pipeline file (one [[step]] table a step; see `meshforge run --help`)")
    parser.add_argument("-o", "--output", "--out", dest="output", required=True, metavar="DIR",
                        help="output folder: the outputs, results.parquet and results.csv")
    parser.add_argument("--format", choices=("obj", "off", "ply", "stl"),
                        help="format of the outputs (default: each input's own)")
    add_ascii_flag(parser)
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes (default: one per core; 1 runs the files in this process); with "
                             "--scheduler local, the LocalCluster's workers")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask scheduler (tcp://HOST:PORT) or 'local' for a LocalCluster on 127.0.0.1 "
                             "(needs meshforge[batch])")
    parser.add_argument("--resume", action="store_true",
                        help="skip files whose output and ok row exist for the same input checksum")
    parser.add_argument("--memory-limit", type=float, metavar="GB",
                        help="memory a worker may use, in GB: larger files get an error row unread (default: "
                             "no limit on the pool; a Dask worker's own limit)")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from .. import batch

    memory = None
    if args.memory_limit is not None:
        if not (math.isfinite(args.memory_limit) and args.memory_limit > 0):
            raise ParameterError(f"--memory-limit {args.memory_limit:g}; give a positive number of GB")
        memory = int(min(args.memory_limit, 2.0**40) * 1e9)
    failed = 0

    with progress("files", total=_count(args.pattern, args.output), enabled=not args.json) as advance:
        def on_row(row: dict[str, Any]) -> None:
            nonlocal failed
            failed += row["status"] == "error"
            advance(f"{failed} failed" if failed else Path(row["path"]).name)

        result = batch.run(args.pattern, args.pipeline, args.output, format=args.format, binary=not args.ascii,
                           workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                           memory_limit=memory, on_row=on_row)
    if args.json:
        print_json(result.to_dict())
        return 0
    counts = result.counts
    print(f"{len(result.rows)} files in {result.seconds:.1f} s ({result.where}, {result.workers} workers): "
          f"{counts['ok']} ok, {counts['error']} errors, {counts['skipped']} skipped; wrote "
          f"{', '.join(result.tables)}")
    errors = [row for row in result.rows if row["status"] == "error"]
    for row in errors[:20]:
        print(f"  error: {row['error']}")
    if len(errors) > 20:
        print(f"  … {len(errors) - 20} more in the results table")
    return 0


def _count(pattern: str, output: str | None) -> int:
    """How many files the bar counts (the batch itself reports a pattern matching none)."""
    from ..batch import find_files

    try:
        return len(find_files(pattern, exclude=output)[0])
    except ParameterError:
        return 0
