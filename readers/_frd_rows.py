"""CalculiX .frd tables and row decoding: element type codes and node orders, the ASCII and
binary rows of a block into arrays (the numba kernels of _frd_kernels.py first, numpy where
they leave a row), header counts, and node-id lookups (readers/_frd_parser.py and
_frd_blocks.py use them)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._frd_kernels import (
    connectivity,
    lookup,
    parse_rows,
)

#: frd element type code -> (CalculiX volume element name, nodes); other types are skipped
_VOLUME_TYPES: dict[int, tuple[str, int]] = {
    1: ("C3D8", 8),
    2: ("C3D6", 6),
    3: ("C3D4", 4),
    4: ("C3D20", 20),
    5: ("C3D15", 15),
    6: ("C3D10", 10),
}
#: nodes of every frd element type code (7-12: tr3, tr6, qu4, qu8, be2, be3)
_NODES: dict[int, int] = {code: nn for code, (_, nn) in _VOLUME_TYPES.items()} | {
    7: 3,
    8: 6,
    9: 4,
    10: 8,
    11: 2,
    12: 3,
}
#: _NODES as an array indexed by type code (0: unknown), for the numba element walk
_NODE_COUNTS = np.zeros(max(_NODES) + 1, np.int64)
_NODE_COUNTS[list(_NODES)] = list(_NODES.values())
#: frd node position of each .inp node, by volume type code (he20 and pe15 differ)
_TO_INP: dict[int, np.ndarray] = {code: np.arange(nn) for code, (_, nn) in _VOLUME_TYPES.items()}
_TO_INP |= {4: np.r_[0:12, 16:20, 12:16], 5: np.r_[0:9, 12:15, 9:12]}


def _ascii_rows(body: bytes, width: int, nval: int) -> tuple[np.ndarray, np.ndarray]:
    """Node ids (n,) and values (n, nval) of fixed-width `` -1`` rows (ids I<width>, E12.5):
    the numba parser, and numpy for the rows it leaves (any other number form, or malformed)."""
    return _text_values(_text_table(body, 3 + width + 12 * nval + 1), width)


def _text_table(body: bytes | memoryview, row: int) -> np.ndarray:
    """The bytes of fixed-width data rows of ``row`` bytes as an (n, row) uint8 array."""
    n, rest = divmod(len(body), row)
    if rest:
        raise ValueError(f"data rows are not all {row} bytes long")
    table = np.frombuffer(body, np.uint8).reshape(n, row)
    table.flags.writeable = False  # read-only whatever the buffer: one numba type, one compile
    return table


def _text_values(a: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_ascii_rows` of the (n, row bytes) uint8 rows ``a``."""
    ids, vals, odd = parse_rows(a, width, (a.shape[1] - 4 - width) // 12)
    if odd.size:
        ids[odd], vals[odd] = _text_rows(a[odd], width)
    return ids, vals


def _text_rows(a: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Node ids and values of the (n, row bytes) `` -1`` rows ``a``, decoded by numpy."""
    if not ((a[:, -1] == ord("\n")).all() and (a[:, 1:3] == (ord("-"), ord("1"))).all()):
        raise ValueError(f"data rows are not all ' -1' records of {a.shape[1]} bytes")
    ids = np.ascontiguousarray(a[:, 3 : 3 + width]).view(f"S{width}").ravel()
    vals = np.ascontiguousarray(a[:, 3 + width : -1]).view("S12")
    return ids.astype(np.int64), vals.astype(np.float64)


def _float64(values: np.ndarray) -> np.ndarray:
    """Binary float32/float64 values as float64; a signalling NaN stays NaN, silently (the
    reader reports non-finite values itself)."""
    with np.errstate(invalid="ignore"):
        return values.astype(np.float64)


def _words(data: bytes) -> np.ndarray:
    """The whole int32 words of a binary block's bytes."""
    return np.frombuffer(data, "<i4", len(data) // 4)


def _fixed_ints(lines: list[bytes], start: int, width: int, count: int) -> np.ndarray:
    """(len(lines), count) right-aligned integers from column ``start``; blank fields are 0."""
    end = start + width * count
    buf = b"".join(line[:end].ljust(end) for line in lines)
    a = np.frombuffer(buf, np.uint8).reshape(len(lines), end)[:, start:]
    a = a.reshape(len(lines), count, width).copy()
    last = a[..., -1]
    last[last == ord(" ")] = ord("0")
    return a.view(f"S{width}")[..., 0].astype(np.int64)


def _element_lines(
    body: bytes, width: int, count: int, n: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """Type codes and positive node ids of an ASCII element block of ``n`` elements (header),
    decoded line by line (what :func:`ascii_elements` leaves: any other form, or malformed)."""
    lines = body.split(b"\n")[:-1]
    heads = [line for line in lines if line[:3] == b" -1"]
    rows = [line for line in lines if line[:3] == b" -2"]
    if n not in (None, len(heads)) or len(heads) + len(rows) != len(lines):
        raise ValueError(f"{len(heads)} element records, the header says {n}")
    ids = _fixed_ints(rows, 3, width, count).ravel()
    return _fixed_ints(heads, 3 + width, 5, 1)[:, 0], ids[ids > 0]


def _group(types: np.ndarray, starts: np.ndarray, words: np.ndarray) -> dict[str, np.ndarray]:
    """Volume elements by CalculiX name, in .inp node order, from per-element type codes and
    the positions of their first node id in ``words``."""
    out = {}
    for code, (name, _) in _VOLUME_TYPES.items():
        first = starts[types == code]
        if first.size:
            out[name] = connectivity(words, first, _TO_INP[code])
    return out


def _joined(parts: list[np.ndarray]) -> np.ndarray:
    """The blocks' arrays end to end (the one array itself if there is one: no copy)."""
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _count(header: bytes) -> int | None:
    """The row count of a 2C/3C header; None when blank (cgx leaves it blank in ASCII)."""
    field = header[24:36].strip()
    if not field and int(header[36:]) >= 2:
        raise ValueError("a binary block without its row count")
    return _rows(field) if field else None


def _rows(field: bytes) -> int:
    """A header's row count, which must not be negative."""
    rows = int(field)
    if rows < 0:
        raise ValueError(f"a negative row count ({rows})")
    return rows


def _known(ids: np.ndarray, among: np.ndarray | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """A test of node ids (int64, any shape) against ``ids``: True where an id is in ``ids``.
    A lookup table when the ids of ``among`` (the node table, holding ``ids``; default
    ``ids``) are dense (at most 4 table bytes an id), else a sorted search."""
    span = ids if among is None else among
    top = int(span.max(initial=0))
    if span.min(initial=1) >= 0 and top <= 4 * len(span):
        table = np.zeros(top + 1, bool)
        table[ids] = True
        # flat ids, so that lookup compiles once
        return lambda used: lookup(table, np.ravel(np.asarray(used, np.int64))).reshape(
            np.shape(used)
        )
    known = np.sort(ids)
    if not known.size:
        return lambda used: np.zeros(np.shape(used), bool)
    return lambda used: known[np.searchsorted(known, used).clip(max=len(known) - 1)] == used
