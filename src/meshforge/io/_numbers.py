"""Numbers in text: correctly rounded parsing, exact shortest formatting, the text kernels.

The kernels work on the whole file as one ``uint8`` array:

* :func:`parse_float` reads a decimal number correctly rounded to the nearest double (the same
  value as Python's ``float()``): up to 19 significant digits are collected as an integer and
  scaled exactly — Clinger's fast path when that is exact, else the Eisel–Lemire algorithm
  with a 128-bit table of powers of five.  The few inputs it cannot decide (more than 19
  digits right at a rounding tie) come back with status ``FALLBACK`` and the Python layer
  parses those tokens with ``float()`` (:func:`apply_fallbacks`).
* :func:`format_float` writes a double as the shortest of 15, 16 or 17 significant digits that
  reads back bit-identical (each candidate is checked with the exact parser), so text files
  round-trip exactly; a value it cannot prove (none in practice) makes the writer fall back to
  Python's ``repr``.
* :func:`tokenize_lines` splits numeric text (OFF, ASCII PLY) into numbers and lines in two
  passes (count, then fill), and the two ``write_*`` kernels format rows of numbers
  (:func:`float_rows_bytes`, :func:`index_rows_bytes` are their Python faces).

Kernels get flat typed arrays only and are always called with the same dtypes (the Python
side casts), so each compiles once and then loads from the cache.

W. D. Clinger, "How to read floating point numbers accurately", PLDI 1990; D. Lemire, "Number
parsing at a gigabyte per second", Software: Practice and Experience 51(8), 2021.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from fractions import Fraction
from typing import Any, NoReturn

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from .._kernels import two_product
from .._numba import kernel
from ..errors import MeshIOError
from ._files import line_of, token_at

__all__ = [
    "OK", "NOT_A_NUMBER", "OUT_OF_RANGE", "FALLBACK", "INTERNAL",
    "parse_float",
    "parse_int",
    "format_float",
    "tokenize_lines",
    "write_float_rows",
    "write_index_rows",
    "float_rows_bytes",
    "index_rows_bytes",
    "apply_fallbacks",
    "raise_tokenizer_error",
    "text_bytes",
]

# ----------------------------------------------------------------------------------- tables


def _power_of_five_table() -> tuple[NDArray[np.uint64], NDArray[np.uint64]]:
    """128-bit normalised (truncated, or for 5^-q rounded up) powers of five, q in [-342, 308]."""
    values = []
    for q in range(-342, 0):
        p5 = 5**-q
        z = p5.bit_length()
        if q >= -27:
            c = 2 ** (z + 127) // p5 + 1
        else:
            c = 2 ** (2 * z + 128) // p5 + 1
            c >>= max(0, c.bit_length() - 128)
        values.append(c)
    for q in range(0, 309):
        p5 = 5**q
        b = p5.bit_length()
        values.append(p5 << (128 - b) if b < 128 else p5 >> (b - 128))
    mask = (1 << 64) - 1
    hi = np.array([v >> 64 for v in values], dtype=np.uint64)
    lo = np.array([v & mask for v in values], dtype=np.uint64)
    return hi, lo


_POW5_HI, _POW5_LO = _power_of_five_table()
_EXACT_POW10 = np.array([10.0**k for k in range(23)])  # exactly representable
_DD_MIN = -300


def _double_double_powers_of_ten() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    hi, lo = [], []
    for k in range(_DD_MIN, -_DD_MIN + 1):
        exact = Fraction(10) ** k
        h = float(exact)
        hi.append(h)
        lo.append(float(exact - Fraction(h)))
    return np.array(hi), np.array(lo)


_P10_HI, _P10_LO = _double_double_powers_of_ten()
_INT_POW10 = np.array([10**k for k in range(19)], dtype=np.int64)

_U0 = np.uint64(0)
_U1 = np.uint64(1)
_U10 = np.uint64(10)
_U32 = np.uint64(32)
_U52 = np.uint64(52)
_U63 = np.uint64(63)
_M32 = np.uint64(0xFFFFFFFF)
_ALL_ONES = np.uint64(0xFFFFFFFFFFFFFFFF)
_PRECISION_MASK = np.uint64(0xFFFFFFFFFFFFFFFF >> 55)
_TWO52 = np.uint64(1 << 52)
_TWO53 = np.uint64(1 << 53)

OK = 0
NOT_A_NUMBER = 1
OUT_OF_RANGE = 2
FALLBACK = 3
INTERNAL = 9  # count and fill passes disagree (a bug): reported instead of writing out of bounds

# ----------------------------------------------------------------------------------- numbers


@kernel(inner=True)
def _mul128(a: np.uint64, b: np.uint64) -> tuple[np.uint64, np.uint64]:
    a_lo = a & _M32
    a_hi = a >> _U32
    b_lo = b & _M32
    b_hi = b >> _U32
    p0 = a_lo * b_lo
    p1 = a_lo * b_hi
    p2 = a_hi * b_lo
    p3 = a_hi * b_hi
    mid = (p0 >> _U32) + (p1 & _M32) + (p2 & _M32)
    lo = (mid << _U32) | (p0 & _M32)
    hi = p3 + (p1 >> _U32) + (p2 >> _U32) + (mid >> _U32)
    return hi, lo


@kernel(inner=True)
def _leading_zeros(w: np.uint64) -> int:
    n = 0
    for bits in (32, 16, 8, 4, 2, 1):
        shift = np.uint64(64 - bits)
        if (w >> shift) == _U0:
            n += bits
            w = w << np.uint64(bits)
    return n


@kernel(inner=True)
def decimal_to_double(w: np.uint64, q: int) -> tuple[float, bool]:
    """The double nearest to ``w * 10**q`` (w: uint64, q: int64) and whether it is certain."""
    if w == _U0 or q < -342:
        return 0.0, True
    if q > 308:
        return np.inf, True
    if w <= _TWO53 and -22 <= q <= 22:  # Clinger: one correctly rounded operation on exact values
        if q >= 0:
            return float(w) * _EXACT_POW10[q], True
        return float(w) / _EXACT_POW10[-q], True
    lz = _leading_zeros(w)
    w = w << np.uint64(lz)
    index = q + 342
    hi, lo = _mul128(w, _POW5_HI[index])
    if (hi & _PRECISION_MASK) == _PRECISION_MASK:
        hi2, lo2 = _mul128(w, _POW5_LO[index])
        lo = lo + hi2
        if hi2 > lo:
            hi = hi + _U1
    if lo == _ALL_ONES and not (-27 <= q <= 55):
        return 0.0, False
    upperbit = hi >> _U63
    shift = upperbit + np.uint64(9)
    mantissa = hi >> shift
    power2 = (((152170 + 65536) * q) >> 16) + 63 + np.int64(upperbit) - lz + 1023
    if power2 <= 0:  # subnormal
        if -power2 + 1 >= 64:
            return 0.0, True
        mantissa = mantissa >> np.uint64(-power2 + 1)
        mantissa = mantissa + (mantissa & _U1)
        mantissa = mantissa >> _U1
        return math.ldexp(float(mantissa), -1074), True
    if lo <= _U1 and -4 <= q <= 23 and (mantissa & np.uint64(3)) == _U1 and (mantissa << shift) == hi:
        mantissa = mantissa & ~_U1
    mantissa = mantissa + (mantissa & _U1)
    mantissa = mantissa >> _U1
    if mantissa >= _TWO53:
        mantissa = _TWO52
        power2 += 1
    if power2 >= 0x7FF:
        return np.inf, True
    return math.ldexp(float(mantissa), int(power2) - 1075), True


@kernel(inner=True)
def parse_float(buf: NDArray[np.uint8], i: int, n: int) -> tuple[float, int, int]:
    """Parse ``[+-]digits[.digits][(e|E)[+-]digits]`` at ``buf[i]``.

    Returns ``(value, end, status)`` with status ``OK``, ``NOT_A_NUMBER`` (nothing numeric at
    ``i``), ``OUT_OF_RANGE`` (overflows a double) or ``FALLBACK`` (let ``float()`` decide).
    The caller checks that ``buf[end]`` is a delimiter.
    """
    neg = False
    if i < n and (buf[i] == 45 or buf[i] == 43):
        neg = buf[i] == 45
        i += 1
    w = _U0
    ndigits = 0
    exponent = 0
    any_digit = False
    truncated = False
    while i < n and 48 <= buf[i] <= 57:
        d = np.uint64(buf[i] - 48)
        any_digit = True
        if ndigits < 19:
            if ndigits > 0 or d != _U0:
                w = w * _U10 + d
                ndigits += 1
        else:
            exponent += 1
            if d != _U0:
                truncated = True
        i += 1
    if i < n and buf[i] == 46:
        i += 1
        while i < n and 48 <= buf[i] <= 57:
            d = np.uint64(buf[i] - 48)
            any_digit = True
            if ndigits < 19:
                if ndigits > 0 or d != _U0:
                    w = w * _U10 + d
                    ndigits += 1
                exponent -= 1
            elif d != _U0:
                truncated = True
            i += 1
    if not any_digit:
        return 0.0, i, NOT_A_NUMBER
    if i < n and (buf[i] | 32) == 101:  # e or E
        j = i + 1
        eneg = False
        if j < n and (buf[j] == 45 or buf[j] == 43):
            eneg = buf[j] == 45
            j += 1
        if j >= n or not (48 <= buf[j] <= 57):
            return 0.0, j, NOT_A_NUMBER
        e = 0
        while j < n and 48 <= buf[j] <= 57:
            if e < 100000:
                e = e * 10 + (buf[j] - 48)
            j += 1
        exponent += -e if eneg else e
        i = j
    value, certain = decimal_to_double(w, exponent)
    if certain and truncated:
        upper, certain = decimal_to_double(w + _U1, exponent)
        certain = certain and upper == value
    if not certain:
        return 0.0, i, FALLBACK
    if value == np.inf:
        return 0.0, i, OUT_OF_RANGE
    return (-value if neg else value), i, OK


@kernel(inner=True)
def parse_int(buf: NDArray[np.uint8], i: int, n: int) -> tuple[int, int, bool]:
    """Parse ``[+-]digits`` at ``buf[i]``: ``(value, end, ok)``; at most 18 digits."""
    neg = False
    if i < n and (buf[i] == 45 or buf[i] == 43):
        neg = buf[i] == 45
        i += 1
    start = i
    value = 0
    while i < n and 48 <= buf[i] <= 57:
        if i - start < 18:
            value = value * 10 + (buf[i] - 48)
        i += 1
    ok = start < i <= start + 18
    return (-value if neg else value), i, ok


@kernel(inner=True)
def _write_uint(out: NDArray[np.uint8], pos: int, value: int) -> int:
    """Decimal digits of ``value >= 0`` at ``out[pos:]``; returns the new position."""
    if value == 0:
        out[pos] = 48
        return pos + 1
    ndigits = 0
    v = value
    while v > 0:
        v //= 10
        ndigits += 1
    end = pos + ndigits
    k = end - 1
    while value > 0:
        out[k] = 48 + value % 10
        value //= 10
        k -= 1
    return end


@kernel(inner=True)
def write_int(out: NDArray[np.uint8], pos: int, value: int) -> int:
    if value < 0:
        out[pos] = 45
        end: int = _write_uint(out, pos + 1, -value)
        return end
    end = _write_uint(out, pos, value)
    return end


@kernel(inner=True)
def format_float(out: NDArray[np.uint8], pos: int, x: float) -> int:
    """Write ``x`` as a decimal that parses back to exactly ``x``; new position or -1."""
    if x != x or x == np.inf or x == -np.inf:
        return -1
    if x == 0.0:
        if math.copysign(1.0, x) < 0:
            out[pos] = 45
            pos += 1
        out[pos] = 48
        return pos + 1
    neg = x < 0
    a = -x if neg else x
    if a < 1e-280 or a > 1e280:
        return -1
    e10 = int(math.floor(math.log10(a)))
    digits17 = np.int64(0)
    for _attempt in range(4):
        k = 16 - e10
        ph, pl = two_product(a, _P10_HI[k - _DD_MIN])
        pl += a * _P10_LO[k - _DD_MIN]
        if ph >= 1e18:
            e10 += 1
            continue
        whole = math.floor(ph)
        d = np.int64(whole) + np.int64(math.floor((ph - whole) + pl + 0.5))
        if d < 10000000000000000:
            e10 -= 1
            continue
        if d >= 100000000000000000:
            if d >= 100000000000000010:
                e10 += 1
                continue
            d = (d + 5) // 10
            e10 += 1
        digits17 = d
        break
    if digits17 == 0:
        return -1
    found = False
    best = np.int64(0)
    ndigits = 17
    for p in (15, 16, 17, 18, 19):
        if p <= 17:
            scale = _INT_POW10[17 - p]
            cand = (digits17 + scale // 2) // scale
            ndigits = p
        else:  # 17 digits, one up or down
            cand = digits17 + (1 if p == 18 else -1)
            ndigits = 17
        e = e10
        if cand >= _INT_POW10[ndigits]:
            cand //= 10
            e += 1
        value, certain = decimal_to_double(np.uint64(cand), e - ndigits + 1)
        if certain and value == a:
            best = cand
            e10 = e
            found = True
            break
    if not found:
        return -1
    while best % 10 == 0 and ndigits > 1:
        best //= 10
        ndigits -= 1
    if neg:
        out[pos] = 45
        pos += 1
    start = pos
    if -5 <= e10 < 17:
        if e10 < 0:
            out[pos] = 48
            out[pos + 1] = 46
            pos += 2
            for _ in range(-e10 - 1):
                out[pos] = 48
                pos += 1
            end: int = _write_uint(out, pos, int(best))
            return end
        end = _write_uint(out, pos, int(best))
        if ndigits <= e10 + 1:  # integer: pad zeros
            for _ in range(e10 + 1 - ndigits):
                out[end] = 48
                end += 1
            return end
        # insert the decimal point after e10 + 1 digits
        point = start + e10 + 1
        k = end
        while k > point:
            out[k] = out[k - 1]
            k -= 1
        out[point] = 46
        return end + 1
    end = _write_uint(out, pos, int(best))
    if ndigits > 1:
        k = end
        while k > start + 1:
            out[k] = out[k - 1]
            k -= 1
        out[start + 1] = 46
        end += 1
    out[end] = 101
    end += 1
    if e10 < 0:
        out[end] = 45
        e10 = -e10
    else:
        out[end] = 43
    end += 1
    if e10 < 10:
        out[end] = 48
        end += 1
    written: int = _write_uint(out, end, e10)
    return written


# ----------------------------------------------------------------------------------- tokenizer


@kernel(inner=True)
def _is_space(c: int) -> bool:
    return c == 32 or c == 9 or c == 11 or c == 12


@kernel
def tokenize_lines(buf: NDArray[np.uint8], start: int, max_lines: int, comment: int, fill: bool, values: NDArray[np.float64],
                   line_first: NDArray[np.int64], line_offset: NDArray[np.int64], fallbacks: NDArray[np.int64], info: NDArray[np.int64]) -> None:
    """Numbers of the non-empty lines of ``buf[start:]`` (at most ``max_lines`` lines).

    Count pass (``fill == 0``): ``info = [lines, numbers, end, 0, 0, 0]``.  Fill pass: writes
    ``values`` (all numbers), ``line_first`` (index of each line's first number, plus one entry
    past the end) and ``line_offset`` (byte offset of each line); ``fallbacks[k] = (offset, index)``
    for numbers that ``float()`` must parse (count in ``info[3]``).  On error
    ``info[4] = status`` and ``info[5] = byte offset``.  ``comment`` < 0 disables comments.
    """
    n = len(buf)
    i = start
    lines = 0
    count = 0
    n_fallback = 0
    while i < n and lines < max_lines:
        c = buf[i]
        if _is_space(c) or c == 13 or c == 10:
            i += 1
            continue
        if c == comment:
            while i < n and buf[i] != 10 and buf[i] != 13:
                i += 1
            continue
        # a line with content starts here
        if fill:
            if lines >= len(line_offset):
                info[4] = INTERNAL
                info[5] = i
                return
            line_first[lines] = count
            line_offset[lines] = i
        while i < n and buf[i] != 10 and buf[i] != 13:
            c = buf[i]
            if _is_space(c):
                i += 1
                continue
            if c == comment:
                while i < n and buf[i] != 10 and buf[i] != 13:
                    i += 1
                break
            if fill:
                value, end, status = parse_float(buf, i, n)
                if status == OK or status == FALLBACK:
                    if end < n and not (_is_space(buf[end]) or buf[end] == 10 or buf[end] == 13 or buf[end] == comment):
                        status = NOT_A_NUMBER
                if status == FALLBACK:
                    if n_fallback < len(fallbacks):
                        fallbacks[n_fallback, 0] = i
                        fallbacks[n_fallback, 1] = count
                    n_fallback += 1
                    value = 0.0
                elif status != OK:
                    info[4] = status
                    info[5] = i
                    return
                if count >= len(values):
                    info[4] = INTERNAL
                    info[5] = i
                    return
                values[count] = value
                i = end
            else:
                while i < n and not (_is_space(buf[i]) or buf[i] == 10 or buf[i] == 13 or buf[i] == comment):
                    i += 1
            count += 1
        lines += 1
    if fill:
        line_first[lines] = count
    info[0] = lines
    info[1] = count
    info[2] = i
    info[3] = n_fallback


# ----------------------------------------------------------------------------------- writers


@kernel
def write_float_rows(out: NDArray[np.uint8], pos: int, texts: NDArray[np.uint8], text_starts: NDArray[np.int64], rows: NDArray[np.float64]) -> int:
    """Rows of numbers, space separated, each wrapped in a prefix and a suffix text.

    ``texts[text_starts[2j]:text_starts[2j+1]]`` is the prefix and the next slice the suffix of
    rows ``r`` with ``r % P == j`` (P = number of pairs), e.g. one pair ``("v ", "\\n")``.
    Returns the new position, or -1 when a value cannot be formatted.
    """
    pairs = (len(text_starts) - 1) // 2
    for r in range(rows.shape[0]):
        j = 2 * (r % pairs)
        for k in range(text_starts[j], text_starts[j + 1]):
            out[pos] = texts[k]
            pos += 1
        for c in range(rows.shape[1]):
            if c:
                out[pos] = 32
                pos += 1
            pos = format_float(out, pos, rows[r, c])
            if pos < 0:
                return -1
        for k in range(text_starts[j + 1], text_starts[j + 2]):
            out[pos] = texts[k]
            pos += 1
    return pos


@kernel
def write_index_rows(out: NDArray[np.uint8], pos: int, prefix: NDArray[np.uint8], indices: NDArray[np.int32], offsets: NDArray[np.int32], uv_indices: NDArray[np.int32],
                     normal_indices: NDArray[np.int32], base: int, count_first: bool, tail: NDArray[np.float64]) -> int:
    """One line per face: ``prefix`` [degree] then the corners, then the ``tail[f]`` numbers.

    Corners are ``v`` or OBJ's ``v/vt``, ``v//vn``, ``v/vt/vn`` when ``uv_indices`` /
    ``normal_indices`` are non-empty; ``base`` is added to every index.  New position or -1.
    """
    with_uv = len(uv_indices) > 0
    with_normal = len(normal_indices) > 0
    for f in range(len(offsets) - 1):
        for k in range(len(prefix)):
            out[pos] = prefix[k]
            pos += 1
        if count_first:
            pos = _write_uint(out, pos, offsets[f + 1] - offsets[f])
            out[pos] = 32
            pos += 1
        for c in range(offsets[f], offsets[f + 1]):
            if c > offsets[f]:
                out[pos] = 32
                pos += 1
            pos = write_int(out, pos, int(indices[c]) + base)
            if with_uv or with_normal:
                out[pos] = 47
                pos += 1
                if with_uv:
                    pos = write_int(out, pos, int(uv_indices[c]) + base)
                if with_normal:
                    out[pos] = 47
                    pos += 1
                    pos = write_int(out, pos, int(normal_indices[c]) + base)
        for t in range(tail.shape[1]):
            out[pos] = 32
            pos += 1
            pos = format_float(out, pos, tail[f, t])
            if pos < 0:
                return -1
        out[pos] = 10
        pos += 1
    return pos


FLOAT_WIDTH = 26  # upper bound of one formatted double plus its separator
INT_WIDTH = 13


def text_bytes(n_rows: int, prefix: bytes, n_floats: int = 0, n_ints: int = 0) -> NDArray[np.uint8]:
    """An output buffer big enough for ``n_rows`` lines with the given numbers."""
    size = n_rows * (len(prefix) + 2 + INT_WIDTH) + n_floats * FLOAT_WIDTH + n_ints * INT_WIDTH + 16
    return np.empty(size, dtype=np.uint8)


def kernel_array(values: ArrayLike, dtype: DTypeLike) -> NDArray[Any]:
    """C-contiguous, writable array of ``dtype``: kernels always see one array type (one compile)."""
    array: NDArray[Any] = np.ascontiguousarray(values, dtype=dtype)
    return array if array.flags.writeable else array.copy()


def as_prefix(prefix: bytes) -> NDArray[np.uint8]:
    return np.frombuffer(prefix, dtype=np.uint8).copy() if prefix else np.zeros(0, dtype=np.uint8)


def float_rows_bytes(prefix: bytes, rows: ArrayLike, *, cycle: list[tuple[bytes, bytes]] | None = None) -> bytes | memoryview:
    """Text of ``rows`` (float64, 2-D), one line each (``prefix`` first), exact.

    ``cycle`` instead gives (prefix, suffix) pairs used by rows in turn.  Kernel with a Python
    fallback for values it cannot format.
    """
    rows = kernel_array(rows, np.float64)
    if rows.ndim == 1:
        rows = rows[:, None]
    cycle = cycle or [(prefix, b"\n")]
    texts = b"".join(p + s for p, s in cycle)
    starts = np.cumsum([0] + [len(t) for pair in cycle for t in pair]).astype(np.int64)
    longest = max(len(p) + len(s) for p, s in cycle)
    out = np.empty(rows.shape[0] * (longest + 1) + rows.size * FLOAT_WIDTH + 16, dtype=np.uint8)
    end = write_float_rows(out, 0, as_prefix(texts), starts, rows)
    if end < 0:
        parts = []
        for r, row in enumerate(rows):
            p, s = cycle[r % len(cycle)]
            parts.append(p + " ".join(repr(float(v)) for v in row).encode("ascii") + s)
        return b"".join(parts)
    # numpy's stubs declare ndarray.__buffer__ only on Python >= 3.12
    return memoryview(out[:end])  # type: ignore[arg-type, unused-ignore]


_EMPTY_INT = np.zeros(0, dtype=np.int32)


def index_rows_bytes(
    prefix: bytes,
    indices: ArrayLike,
    offsets: ArrayLike,
    *,
    uv_indices: ArrayLike | None = None,
    normal_indices: ArrayLike | None = None,
    base: int = 0,
    count_first: bool = False,
    tail: ArrayLike | None = None,
) -> bytes | memoryview:
    indices = kernel_array(indices, np.int32)
    offsets = kernel_array(offsets, np.int32)
    n_faces = len(offsets) - 1
    uv = _EMPTY_INT if uv_indices is None else kernel_array(uv_indices, np.int32)
    nrm = _EMPTY_INT if normal_indices is None else kernel_array(normal_indices, np.int32)
    tail = np.zeros((n_faces, 0)) if tail is None else kernel_array(tail, np.float64).reshape(n_faces, -1)
    per_corner = 1 + (len(uv) > 0) + (len(nrm) > 0)
    out = text_bytes(n_faces, prefix, n_floats=tail.size, n_ints=len(indices) * per_corner)
    end = write_index_rows(
        out, 0, as_prefix(prefix), indices, offsets, uv, nrm, int(base), bool(count_first), tail
    )
    if end < 0:  # only a non-finite or extreme value in tail can get here
        lines = []
        for f in range(n_faces):
            corners = indices[offsets[f] : offsets[f + 1]] + base
            parts = [str(int(offsets[f + 1] - offsets[f]))] if count_first else []
            parts += [str(int(c)) for c in corners]
            parts += [repr(float(t)) for t in tail[f]]
            lines.append(prefix.decode("ascii") + " ".join(parts) + "\n")
        return "".join(lines).encode("ascii")
    # numpy's stubs declare ndarray.__buffer__ only on Python >= 3.12
    return memoryview(out[:end])  # type: ignore[arg-type, unused-ignore]


def apply_fallbacks(buf: NDArray[np.uint8], fallbacks: NDArray[np.int64],
                    targets: NDArray[Any] | Sequence[NDArray[Any]], path: str | os.PathLike[str]) -> None:
    """Parse the tokens the kernel left undecided with ``float()``.

    ``fallbacks`` rows are ``(byte offset, index[, target])``; ``targets`` is one flat array
    or a list of them (selected by the third column).
    """
    for row in fallbacks:
        offset, index = int(row[0]), int(row[1])
        target = targets if isinstance(targets, np.ndarray) else targets[int(row[2])]
        match = re.match(rb"[+-]?[0-9.]+(?:[eE][+-]?[0-9]+)?", bytes(buf[offset : offset + 2000]))
        try:
            value = float(match.group(0))  # type: ignore[union-attr]  # no match: AttributeError, caught below
        except (AttributeError, ValueError):
            raise MeshIOError(path, "expected a number", line=line_of(buf, offset)) from None
        if not math.isfinite(value):
            raise MeshIOError(path, "number out of the range of a double", line=line_of(buf, offset))
        target[index] = value


def raise_tokenizer_error(path: str | os.PathLike[str], buf: NDArray[np.uint8], info: NDArray[np.int64]) -> NoReturn:
    """The MeshIOError for a failed :func:`tokenize_lines` (``info[4]`` status, ``info[5]`` offset)."""
    status, at = int(info[4]), int(info[5])
    if status == INTERNAL:
        what = "internal error: the tokenizer passes disagree; please report it"
    elif status == OUT_OF_RANGE:
        what = f"number out of the range of a double, found {token_at(buf, at)}"
    else:
        what = f"expected a number, found {token_at(buf, at)}"
    raise MeshIOError(path, what, line=line_of(buf, at))
