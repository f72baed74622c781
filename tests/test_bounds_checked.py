"""A few small kernel tests run again with numba's bounds checking on (``NUMBA_BOUNDSCHECK=1``).

Compiled kernels do not check array indices: an id past an array's end reads or writes
whatever memory is there.  With ``NUMBA_BOUNDSCHECK=1`` every index is checked and an
out-of-range one raises ``IndexError``.  The flag changes the machine code, so the tests run in
a subprocess with a cache folder of their own (kernels compiled with and without the checks
never mix).  The whole suite is run that way now and then; this CI-sized subset keeps the
kernels of the areas below honest on every run: 65 s of CPU from an empty cache folder, 59 s of
it compiling (21 s the decimation engine, 15 s the half-edge build), measured on the shared
2-core machine; a few seconds once the folder holds the kernels.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BOUNDS_CHECKED_TESTS = {
    "editing": [
        "tests/test_editing.py::test_operators_are_callable_from_a_user_kernel_and_match_the_python_wrappers",
        "tests/test_editing.py::test_cut_parts_pass_the_invariant_check_and_hold_exactly_their_faces[2-1]",
        "tests/test_editing.py::test_parts_edited_away_from_their_seams_glue_into_a_valid_mesh",
    ],
    "decimation": [
        "tests/test_decimation.py::test_target_vertices",
    ],
    "progressive": [
        "tests/test_progressive.py::test_nonmanifold_input_coarsens_and_refines_back_to_itself_exactly[book]",
        "tests/test_progressive.py::test_replay_kernels_return_the_bad_record_instead_of_writing_past_the_arrays",
    ],
    "spatial": [
        "tests/test_spatial.py::test_rays_through_vertices_and_edges_cross_a_closed_surface_exactly_once_or_evenly",
        "tests/test_spatial.py::test_first_hit_through_a_vertex_or_edge_is_that_point",
        "tests/test_spatial_wide.py::test_one_leaf_and_partly_filled_rows_answer_like_brute_force",
    ],
}
"""The tests run with bounds checking, by area: a few small ones that reach the area's kernels.
Another area adds its own list here: small tests only, reaching few kernels outside the area
(each run compiles them anew, with the checks: reading an OBJ file or building a BVH alone adds
about 10 s)."""


def test_kernel_tests_pass_with_bounds_checking():
    cache = Path(tempfile.gettempdir()) / f"meshforge-boundscheck-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    src = ROOT / "src"
    env = {**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(cache),
           "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
    tests = [test for area in BOUNDS_CHECKED_TESTS.values() for test in area]
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", *tests],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, f"with NUMBA_BOUNDSCHECK=1:\n{done.stdout[-4000:]}\n{done.stderr[-2000:]}"
    assert f"{len(tests)} passed" in done.stdout, done.stdout[-2000:]  # none skipped or missing
