"""The numba kernels of the .frd reader: ASCII data rows and element blocks, the binary element
walk, the connectivity gather, node id lookups, and a CONTACT block's rows to a frame's arrays
(node list check, non-finite check, rows to keep, float64 columns) in one call, ASCII text
decoded in the same call.

An ASCII row is `` -1``, a right-aligned node id of ``width`` digits (I5 or I10) and E12.5
values, then a newline. A value in ccx's own form, sign (blank or ``-``), ``d.ddddd``, ``E``, a
signed two-digit exponent, is decoded here as the six-digit integer mantissa m times 10**k with
k = exponent - 5: m and 10**|k| (|k| <= 22) are exact doubles, so one multiplication or
division rounds once and gives the same double as Python's ``float()`` of the text (Clinger's
fast path). A row of zeros only is compared with their text instead, as 8-byte words; an I10
id is decoded 8 digits at once. Any other row, an
exponent outside that range, or text that is not a number is left to the caller, which
decodes it with numpy (and reports what is malformed).

A binary element block is int32 words: per element its id, type code, group, material, then
as many node ids as the type has, so element e's place is known only after e - 1 are walked.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: 10**k for 0 <= k <= 22, every one an exact double
_POW10 = np.array([10.0**k for k in range(23)])
_SPACE, _MINUS, _PLUS, _DOT, _ZERO, _E = 32, 45, 43, 46, 48, 69
_U64 = np.uint64
#: the bytes of ccx's CONTACT rows: -1, I10 id, six E12.5 values, newline
_CONTACT_ROW = 3 + 10 + 6 * 12 + 1
#: zeros as ccx writes them, six of them
_ZERO_TEXT = np.frombuffer(b" 0.00000E+00" * 6, np.uint8).copy()
#: the same text as 9 little-endian words
_ZERO_WORDS = np.frombuffer(_ZERO_TEXT, "<u8").astype(np.uint64)


@nb.njit(cache=True, nogil=True)
def _digit(a: np.ndarray, i: int) -> int:
    """The digit ``a[i]`` (ASCII); above 9 when it is not a digit."""
    return np.int64(np.uint8(a[i] - _ZERO))


@nb.njit(cache=True, nogil=True)
def _field(a: np.ndarray, start: int, stop: int) -> int:
    """The right-aligned integer of ``a[start:stop]`` (blanks, then digits); 0 if all blank,
    -1 if it is anything else."""
    value, first = 0, start
    while first < stop and a[first] == _SPACE:
        first += 1
    for i in range(first, stop):
        d = _digit(a, i)
        if d > 9:
            return -1
        value = value * 10 + d
    return value


@nb.njit(cache=True, nogil=True)
def _marks(row: np.ndarray, width: int) -> bool:
    """True if the data row ``row`` (its bytes) starts `` -1``, ends in a newline and its id
    field ends in a digit."""
    ok = (row[0] == _SPACE) & (row[1] == _MINUS) & (row[2] == _ZERO + 1)
    return ok & (row[row.size - 1] == 10) & (_digit(row, 2 + width) <= 9)


@nb.njit(cache=True, nogil=True)
def _zeros(row: np.ndarray, width: int) -> bool:
    """True if every value of the data row ``row`` is `` 0.00000E+00`` (most rows of a
    CONTACT block: compared with that text, not decoded)."""
    if width == 10 and row.size == _CONTACT_ROW:  # as 9 little-endian words of 8 bytes
        words = _U64(0)
        for j in range(9):
            w = _U64(0)
            for k in range(8):
                w |= _U64(row[13 + 8 * j + k]) << _U64(8 * k)
            words |= w ^ _ZERO_WORDS[j]
        return words == _U64(0)
    diff = 0
    for c in range(3 + width, row.size - 1, 12):
        for k in range(12):
            diff |= row[c + k] ^ _ZERO_TEXT[k]
    return diff == 0


@nb.njit(cache=True, nogil=True)
def _values(row: np.ndarray, width: int, out: np.ndarray) -> bool:
    """Decode the values of the data row ``row`` into ``out``; False if one is not in ccx's
    form. Branch-free over the bytes: every check is or-ed."""
    bad = False
    for j in range(out.size):
        c = 3 + width + 12 * j
        sign, esign = row[c], row[c + 9]
        d0, d1, d2 = _digit(row, c + 1), _digit(row, c + 3), _digit(row, c + 4)
        d3, d4, d5 = _digit(row, c + 5), _digit(row, c + 6), _digit(row, c + 7)
        e0, e1 = _digit(row, c + 10), _digit(row, c + 11)
        bad |= (d0 > 9) | (d1 > 9) | (d2 > 9) | (d3 > 9) | (d4 > 9) | (d5 > 9)
        bad |= (e0 > 9) | (e1 > 9) | (row[c + 2] != _DOT) | (row[c + 8] != _E)
        bad |= ((sign != _SPACE) & (sign != _MINUS)) | ((esign != _PLUS) & (esign != _MINUS))
        e = e0 * 10 + e1
        k = (-e if esign == _MINUS else e) - 5
        bad |= (k < -22) | (k > 22)
        k = min(max(k, -22), 22)
        m = float(((((d0 * 10 + d1) * 10 + d2) * 10 + d3) * 10 + d4) * 10 + d5)
        v = m * _POW10[k] if k >= 0 else m / _POW10[-k]
        out[j] = -v if sign == _MINUS else v
    return not bad


@nb.njit(cache=True, nogil=True)
def _id10(row: np.ndarray) -> int:
    """:func:`_field` of an I10 id at column 3: its last 8 bytes as one little-endian word
    decoded at once (spaces taken as zeros, then digit pairs, quads and octets combined by
    three multiplications), the first 2 bytes one by one; -1 unless every byte is a digit or a
    leading space."""
    w = _U64(0)
    for k in range(8):
        w |= _U64(row[5 + k]) << _U64(8 * k)
    space = ((~w & _U64(0x1010101010101010)) >> _U64(4)) * _U64(0xFF)  # bytes with bit 4 clear
    bad = ((w ^ _U64(0x2020202020202020)) & space) != _U64(0)  # ... that are not spaces
    bad |= (space & (space + _U64(1))) != _U64(0)  # a space after a digit
    v = (w | _U64(0x1010101010101010)) - _U64(0x3030303030303030)  # spaces to '0', digits
    bad |= (((v + _U64(0x7676767676767676)) | v) & _U64(0x8080808080808080)) != _U64(0)
    v = ((v * _U64(10)) + (v >> _U64(8))) & _U64(0x00FF00FF00FF00FF)
    v = ((v * _U64(100)) + (v >> _U64(16))) & _U64(0x0000FFFF0000FFFF)
    v = ((v * _U64(10000)) + (v >> _U64(32))) & _U64(0x00000000FFFFFFFF)
    d0, d1 = _digit(row, 3), _digit(row, 4)
    blank0, blank1 = row[3] == _SPACE, row[4] == _SPACE
    bad |= ((d0 > 9) & ~blank0) | ((d1 > 9) & ~blank1)
    bad |= (~blank0 & blank1) | (~blank1 & ((space & _U64(1)) != _U64(0)))
    high = (0 if blank0 else d0) * 10 + (0 if blank1 else d1)
    return -1 if bad else high * 100000000 + np.int64(v)


@nb.njit(cache=True, nogil=True)
def parse_rows(
    rows: np.ndarray, width: int, nval: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node ids (n,) int64, values (n, nval) float64 and the indices of the rows not decoded
    (not in ccx's form: their ids and values are left 0) of the (n, row bytes) uint8 ``rows``."""
    n = rows.shape[0]
    ids = np.zeros(n, np.int64)
    vals = np.zeros((n, nval), np.float64)
    odd = np.empty(n, np.int64)  # not np.flatnonzero of a mask: its compile costs 0.3 s
    n_odd = 0
    for r in range(n):
        row = rows[r]
        node = _id10(row) if width == 10 else _field(row, 3, 3 + width)
        if _marks(row, width) & (node >= 0) and (
            _zeros(row, width) or _values(row, width, vals[r])
        ):
            ids[r] = node
        else:
            odd[n_odd] = r
            n_odd += 1
            vals[r, :] = 0.0
    return ids, vals, odd[:n_odd]


@nb.njit(cache=True, nogil=True)
def end_line(text: np.ndarray) -> int:
    """The index of the first newline followed by `` -3`` (a block's end line) in the uint8
    ``text``, -1 if there is none: what ``bytes.find`` gives, found a byte at a time (faster on
    data lines, whose many digits 3 slow the skip search of ``bytes.find``)."""
    for i in range(text.size - 3):
        if text[i] == 10 and text[i + 1] == _SPACE and text[i + 2] == _MINUS:
            if text[i + 3] == _ZERO + 3:
                return i
    return -1


@nb.njit(cache=True, nogil=True)
def element_starts(
    words: np.ndarray, n: int, nodes: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Walk ``n`` binary elements of the int32 ``words``: their type codes (n,), the word
    index of each one's first node id (n,), the elements walked and the words they span.

    ``nodes[code]`` is the node count of a type code (0: unknown). The walk stops early, at
    the element whose 4 header words are not all there or whose type code is unknown; the
    last element's node ids may reach past the end of ``words`` (the caller checks).
    """
    types = np.zeros(n, np.int64)
    starts = np.zeros(n, np.int64)
    i = 0
    for e in range(n):
        if i + 4 > words.size:
            return types, starts, e, i
        code = words[i + 1]
        if code < 0 or code >= nodes.size or nodes[code] == 0:
            return types, starts, e, i
        types[e], starts[e] = code, i + 4
        i += 4 + nodes[code]
    return types, starts, n, i


@nb.njit(cache=True, nogil=True)
def connectivity(words: np.ndarray, starts: np.ndarray, order: np.ndarray) -> np.ndarray:
    """(E, nodes) int64 node ids of E elements of one type: node k of element e is
    ``words[starts[e] + order[k]]`` (``order``: the frd position of each .inp node)."""
    out = np.empty((starts.size, order.size), np.int64)
    for e in range(starts.size):
        for k in range(order.size):
            out[e, k] = words[starts[e] + order[k]]
    return out


@nb.njit(cache=True, nogil=True)
def lookup(table: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``table[ids]`` for C-contiguous int64 ``ids`` of any shape, False for an id outside the
    table (negative or past its end)."""
    out = np.empty(ids.shape, np.bool_)
    flat, hits = ids.reshape(-1), out.reshape(-1)
    for i in range(flat.size):
        hits[i] = 0 <= flat[i] < table.size and table[flat[i]]
    return out


@nb.njit(cache=True, nogil=True)
def ascii_elements(body: np.ndarray, width: int, count: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """The type codes (one per `` -1`` record) and the positive node ids (all `` -2`` records
    in order, ``count`` fields of ``width`` a record) of an ASCII element block ``body``; False
    (and nothing) unless every line is in ccx's form, for the caller's own decoding."""
    lines = rows = start = 0  # lines, and those that may be -2 records
    for end in range(body.size):
        if body[end] == 10:
            lines += 1
            rows += end - start >= 3 and body[start + 2] == _ZERO + 2
            start = end + 1
    types = np.empty(lines, np.int64)
    words = np.empty(rows * count, np.int64)
    nt = nw = 0
    start = 0
    for end in range(body.size):
        if body[end] != 10:
            continue
        size = end - start
        if size < 3 or body[start] != _SPACE or body[start + 1] != _MINUS:
            return types[:0], words[:0], False
        kind = body[start + 2]
        if kind == _ZERO + 1:
            if size < 3 + width + 5:
                return types[:0], words[:0], False
            code = _field(body, start + 3 + width, start + 8 + width)
            if code < 0:
                return types[:0], words[:0], False
            types[nt] = code
            nt += 1
        elif kind == _ZERO + 2:
            for k in range(count):
                first = start + 3 + k * width
                if first + width > end:
                    if first < end:  # a field cut by the line's end
                        return types[:0], words[:0], False
                    break
                node = _field(body, first, first + width)
                if node < 0:
                    return types[:0], words[:0], False
                if node > 0:
                    words[nw] = node
                    nw += 1
        else:
            return types[:0], words[:0], False
        start = end + 1
    return types[:nt], words[:nw], start == body.size


@nb.njit(cache=True, nogil=True)
def contact_frame(
    ids: np.ndarray,
    vals: np.ndarray,
    words: np.ndarray,
    cols: np.ndarray,
    before_ids: np.ndarray,
    before: np.ndarray,
    compact: bool,
) -> tuple:
    """A CONTACT block's node ids (n,) and (n, components) values (views of a binary block's
    int32 ids and float32/float64 values, or decoded ASCII) as a frame, in one call.

    Returns whether the node list is ``before_ids`` (the block before's); the flat index of
    the first non-finite value (-1 if none) and how many there are; the rows with a nonzero
    CSLIP; the kept rows' int64 ids, float64 CPRESS, CSLIP1, CSLIP2 and |(CSHEAR1, CSHEAR2)|
    (empty without shear). Kept: every row, or if ``compact`` and the node list is the same,
    the rows with a nonzero CPRESS, CSLIP or CSHEAR or with ``before`` (a nonzero CSLIP in the
    block before). ``cols``: the columns of CPRESS, CSLIP1, CSLIP2, CSHEAR1, CSHEAR2 (-1: no
    shear). ``words``: the block as (n, 1 + components) int32 words when its values are
    float32 (a row whose value words are all 0 holds +0.0 only and is not decoded), else (0, 0).
    """
    n, nc = vals.shape
    same = before_ids.size == n
    prior = before.size == n  # ``before`` may be of this node list
    if words.shape[0] == n:  # one pass over the words: the node list and the nonzero rows
        rows = np.empty(n, np.int64)  # the rows to decode: those with a nonzero word or before
        m = np.int64(0)  # not a literal 0: _frame compiles once, for int64
        for r in range(n):
            if same and words[r, 0] != before_ids[r]:
                same = False
            bits = 0
            if nc == 6:  # ccx's CONTACT rows: constant bounds, unrolled
                for c in range(1, 7):
                    bits |= words[r, c]
            else:
                for c in range(1, nc + 1):
                    bits |= words[r, c]
            if bits != 0 or (prior and before[r]):
                rows[m] = r
                m += 1
    else:
        rows, m = np.arange(n), n  # every row decoded
        for r in range(n if same else 0):
            if ids[r] != before_ids[r]:
                same = False
                break
    return _frame(ids, vals, cols, rows, m, same, before, compact)


@nb.njit(cache=True, nogil=True)
def ascii_frame(
    text: np.ndarray,
    width: int,
    nc: int,
    cols: np.ndarray,
    ids: np.ndarray,
    before_ids: np.ndarray,
    before: np.ndarray,
    compact: bool,
) -> tuple:
    """:func:`contact_frame` of the (n, row bytes) uint8 `` -1`` rows ``text`` of an ASCII
    CONTACT block, decoded in the same pass: the node ids are written to ``ids`` (n,) first
    (``before_ids`` may be ``ids`` itself), a row of zeros only is compared with their text
    and not decoded. Returns False (and an empty frame) if a row is not in ccx's form (the
    caller decodes the rows with :func:`parse_rows` and numpy instead), else True and the
    frame."""
    n = text.shape[0]
    vals = np.zeros((n, nc), np.float64)
    rows = np.empty(n, np.int64)  # the rows to decode: those not all zero text, or before
    same = before_ids.size == n
    prior = before.size == n
    m = np.int64(0)  # as in contact_frame
    ok = True
    for r in range(n):
        row = text[r]
        node = _id10(row) if width == 10 else _field(row, 3, 3 + width)
        ids[r] = node
        zero = _zeros(row, width)
        if not (_marks(row, width) & (node >= 0) and (zero or _values(row, width, vals[r]))):
            ok = False
            break
        if same and ids[r] != before_ids[r]:
            same = False
        if not zero or (prior and before[r]):
            rows[m] = r
            m += 1
    if not ok:  # an empty frame; one call with no constant argument: _frame compiles once
        n = m = np.int64(0)
    return ok, _frame(ids[:n], vals[:n], cols, rows[:n], m, same, before[:n], compact)


@nb.njit(cache=True, nogil=True)
def _frame(
    ids: np.ndarray,
    vals: np.ndarray,
    cols: np.ndarray,
    rows: np.ndarray,
    m: int,
    same: bool,
    before: np.ndarray,
    compact: bool,
) -> tuple:
    """The frame of :func:`contact_frame` once the first ``m`` of ``rows`` are the rows to
    decode (every other row holds zeros only and is not ``before``) and ``same`` is known."""
    n, nc = vals.shape
    p, s1, s2, t1, t2 = cols[0], cols[1], cols[2], cols[3], cols[4]
    old = compact and same  # ``before`` is of this node list
    first, count, kept = -1, 0, 0
    moving = np.zeros(n, np.bool_)
    for j in range(m):
        r = rows[j]
        zero = 0.0
        for c in range(nc):
            zero += vals[r, c] * 0.0  # NaN if a value is NaN or infinite
        if zero != 0.0:
            for c in range(nc):
                if not np.isfinite(vals[r, c]):
                    count += 1
                    if first < 0:
                        first = r * nc + c
        moving[r] = vals[r, s1] != 0 or vals[r, s2] != 0
        pressed = vals[r, p] != 0 or (t1 >= 0 and (vals[r, t1] != 0 or vals[r, t2] != 0))
        if moving[r] or pressed or (old and before[r]):
            rows[kept] = r  # kept <= j: in place
            kept += 1
    if old:
        m = kept
    else:
        rows, m = np.arange(n), n
    out = np.empty(m, np.int64)
    pressure, slip1, slip2 = np.empty(m), np.empty(m), np.empty(m)
    shear = np.empty(m if t1 >= 0 else 0)
    for j in range(m):
        r = rows[j]
        out[j] = ids[r]
        pressure[j], slip1[j], slip2[j] = vals[r, p], vals[r, s1], vals[r, s2]
        if t1 >= 0:
            shear[j] = math.hypot(np.float64(vals[r, t1]), np.float64(vals[r, t2]))
    return same, first, count, moving, out, pressure, slip1, slip2, shear
