"""Start-up: cached kernels load without numba's full target initialisation, and still work beside
kernels that compile in the same process.

Each case runs in new processes sharing one fresh kernel cache folder: the first process compiles
and caches, the later ones load from the cache as a warm command does.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import meshforge

SOURCE = Path(meshforge.__file__).resolve().parents[1]

PROBE = '''
import numpy as np
from meshforge._numba import kernel


@kernel
def triangular(n):
    """1 + 2 + ... + n in a new array (allocates: needs numba's runtime)."""
    out = np.empty(n, np.int64)
    total = 0
    for i in range(n):
        total += i + 1
        out[i] = total
    return out


@kernel
def triangular_sum(n):
    """Sum of the first n triangular numbers, through the kernel above."""
    return triangular(n).sum()
'''


def _run(tmp_path: Path, code: str) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(SOURCE)]),
           "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_cached_kernel_loads_without_importing_scipy_linalg_and_allocates(tmp_path: Path) -> None:
    (tmp_path / "startup_probe.py").write_text(PROBE)
    code = """
        import json, sys
        import startup_probe as p
        values = p.triangular(5).tolist()
        hits = sum(p.triangular.stats.cache_hits.values())
        print(json.dumps({"values": values, "hits": hits, "linalg": "scipy.linalg" in sys.modules}))
    """
    first = _run(tmp_path, code)
    second = _run(tmp_path, code)
    assert first["values"] == second["values"] == [1, 3, 6, 10, 15]
    assert first["hits"] == 0 and second["hits"] == 1
    # numba's target initialisation imports scipy.linalg; loading a cached kernel no longer does.
    assert second["linalg"] is False


def test_kernel_compiled_after_a_lightly_loaded_one_calls_it_correctly(tmp_path: Path) -> None:
    (tmp_path / "startup_probe.py").write_text(PROBE)
    _run(tmp_path, "import json, startup_probe as p; print(json.dumps(p.triangular(4).tolist()))")
    # triangular comes from the cache (no target refresh); triangular_sum then compiles against it.
    result = _run(tmp_path, """
        import json
        import startup_probe as p
        first = p.triangular(4).tolist()
        total = int(p.triangular_sum(6))
        print(json.dumps({"first": first, "total": total,
                          "compiled": sum(p.triangular_sum.stats.cache_misses.values()),
                          "loaded": sum(p.triangular.stats.cache_hits.values())}))
    """)
    assert result["first"] == [1, 3, 6, 10]
    assert result["total"] == 1 + 3 + 6 + 10 + 15 + 21
    assert result["compiled"] == 1 and result["loaded"] == 1


def test_mesh_analysis_from_a_warm_cache_matches_the_cold_run(tmp_path: Path) -> None:
    code = """
        import json
        import meshforge as mf
        mesh = mf.shapes.torus(n_major=12, n_minor=6)
        report = mf.analyze(mesh)
        print(json.dumps({"euler": report.euler, "genus": list(report.genus), "components": report.components}))
    """
    cold, warm = _run(tmp_path, code), _run(tmp_path, code)
    assert cold == warm == {"euler": 0, "genus": [1], "components": 1}
