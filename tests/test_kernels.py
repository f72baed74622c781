"""The shared kernels against brute force: union-find, counting sort, Morton codes, row hashing."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge._kernels import counting_sort, group_equal_rows, morton_codes, repeated_rows, spread_bits, union_find
from meshforge.errors import ParameterError

PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def components_by_search(n, pairs):
    """Labels by breadth-first search from each unlabelled node in increasing order."""
    neighbours = [[] for _ in range(n)]
    for a, b in pairs:
        neighbours[a].append(b)
        neighbours[b].append(a)
    labels = [-1] * n
    count = 0
    for start in range(n):
        if labels[start] >= 0:
            continue
        labels[start] = count
        queue = [start]
        while queue:
            x = queue.pop()
            for y in neighbours[x]:
                if labels[y] < 0:
                    labels[y] = count
                    queue.append(y)
        count += 1
    return count, labels


@PROPERTY
@given(st.integers(1, 60).flatmap(lambda n: st.tuples(
    st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=80))))
def test_union_find_labels_components_in_order_of_their_smallest_node(case):
    n, pairs = case
    a = np.array([p[0] for p in pairs], np.int32)
    b = np.array([p[1] for p in pairs], np.int32)
    count, labels = union_find(n, a, b)
    assert (count, labels.tolist()) == components_by_search(n, pairs)


@PROPERTY
@given(st.lists(st.integers(0, 9), max_size=200))
def test_counting_sort_is_the_stable_argsort(keys):
    keys = np.array(keys, np.int32)
    offsets = np.zeros(11, np.int64)
    np.cumsum(np.bincount(keys, minlength=10), out=offsets[1:])
    assert counting_sort(keys, offsets).tolist() == np.argsort(keys, kind="stable").tolist()


def interleave(x: int, y: int, z: int, bits: int) -> int:
    """Bit i of x, y, z at bits 3i, 3i + 1, 3i + 2 (the definition of the Morton code)."""
    code = 0
    for i in range(bits):
        code |= ((x >> i) & 1) << (3 * i) | ((y >> i) & 1) << (3 * i + 1) | ((z >> i) & 1) << (3 * i + 2)
    return code


def test_spread_bits_puts_bit_i_at_bit_3i():
    rng = np.random.default_rng(1)
    values = rng.integers(0, 1 << 21, 500, dtype=np.uint64)
    expected = [interleave(int(v), 0, 0, 21) for v in values]
    assert spread_bits(values).tolist() == expected
    assert int(spread_bits(np.uint64((1 << 21) - 1))) == 0x1249249249249249  # every third bit of 63


@pytest.mark.parametrize("bits, cube", [(21, False), (10, True), (4, False)])
def test_morton_codes_interleave_the_quantised_coordinates(bits, cube):
    rng = np.random.default_rng(bits)
    points = rng.uniform([-1, 0, 5], [3, 0.5, 9], (300, 3))
    box = np.array([[-1.0, 0.0, 5.0], [3.0, 0.5, 9.0]])
    top = (1 << bits) - 1
    scale = top / (box[1] - box[0]).max() if cube else top / (box[1] - box[0])
    q = np.floor(np.clip((points - box[0]) * scale, 0, top)).astype(int)
    expected = [interleave(*map(int, row), bits) for row in q]
    assert morton_codes(points, box, bits=bits, cube=cube).tolist() == expected


def test_morton_codes_clamp_outside_the_box_and_ignore_flat_axes():
    box = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]])  # z has no extent
    codes = morton_codes(np.array([[-5.0, 2.0, 3.0], [1.0, 1.0, 0.0]]), box, bits=2)
    assert codes.tolist() == [interleave(0, 3, 0, 2), interleave(3, 3, 0, 2)]
    with pytest.raises(ParameterError, match="bits"):
        morton_codes(np.zeros((1, 3)), bits=22)


def test_morton_order_keeps_neighbours_in_space_near_each_other_in_the_order():
    grid = np.stack(np.meshgrid(np.arange(8), np.arange(8), np.arange(8), indexing="ij"), -1).reshape(-1, 3)
    order = np.argsort(morton_codes(grid.astype(float)))
    # every aligned 2x2x2 block of the grid is 8 consecutive codes
    blocks = (grid[order] // 2) @ np.array([16, 4, 1])
    assert all(len(set(blocks[i:i + 8])) == 1 for i in range(0, 512, 8))


@PROPERTY
@given(st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), min_size=1, max_size=100))
def test_group_equal_rows_numbers_groups_by_first_appearance(rows):
    rows = np.array(rows, np.int64)
    inverse, first = group_equal_rows(rows)
    seen = {}
    for r in map(tuple, rows.tolist()):
        seen.setdefault(r, len(seen))
    assert inverse.tolist() == [seen[r] for r in map(tuple, rows.tolist())]
    assert [tuple(r) for r in rows[first].tolist()] == list(seen)
    assert repeated_rows(rows).tolist() == [i != first[inverse[i]] for i in range(len(rows))]


def test_group_equal_rows_of_floats_takes_minus_zero_for_zero_and_compares_exactly():
    rows = np.array([[0.0, 1.0, 2.0], [-0.0, 1.0, 2.0], [0.0, 1.0, 2.0 + 1e-15], [np.float32(0.1), 1, 2]])
    inverse, first = group_equal_rows(rows)
    assert inverse.tolist() == [0, 0, 1, 2] and first.tolist() == [0, 2, 3]
    assert repeated_rows(rows).tolist() == [False, True, False, False]


def test_group_equal_rows_of_many_float32_positions_matches_numpy_unique():
    # float32 values widened to float64 have all-zero low words: the hash must still spread them
    rng = np.random.default_rng(3)
    rows = rng.integers(0, 50, (20000, 3)).astype(np.float32).astype(np.float64) / 7
    inverse, first = group_equal_rows(rows)
    unique, numpy_first = np.unique(rows, axis=0, return_index=True)
    assert len(first) == len(unique)
    assert np.array_equal(np.sort(first), np.sort(numpy_first))
    assert np.array_equal(rows[first][inverse], rows)


def test_morton_codes_of_a_subnormally_thin_box_give_that_axis_no_bits():
    # top / extent overflows for a subnormal extent: found by the remeshing invariant test.
    points = np.array([[0.0, 0.0, 0.0], [1.0, 1e-310, 0.0], [0.5, 0.0, 1.0]])
    with np.errstate(all="raise"):
        codes = morton_codes(points, bits=4)
    flat = points.copy()
    flat[:, 1] = 0.0
    assert codes.tolist() == morton_codes(flat, bits=4).tolist()
