"""The .frd block decoders: what the record loop of readers/_frd_parser.py makes of the
blocks it keeps: the node block (2C), the element block (3C) and the 100C result blocks
(CONTACT becomes a frame, any other dataset is skipped by its size), each decoded whole or
from the pieces the parser reads, and for a ``lean`` parse the element blocks checked on the
scan and read again after it. The file access they read through (text records, exact binary
reads, ASCII extents, pieces of _CHUNK/_PIECE/_ROWS bytes), the record loop and the entry
points parse() and coordinates() are in readers/_frd_parser.py; row tables and row decoders
in readers/_frd_rows.py.

Layout (cgx manual, "Result Format", checked against ccx 2.20 runs):

- ``1PSTEP`` before each result block: load case counter, increment, step.
- ``100C`` header: time (cols 13-24), rows (25-36), format flag (74-75); then ``-4`` with the
  dataset name and ``-5`` per component (name in cols 6-13; IEXIST = 1 in cols 34-38 marks a
  component that is computed by the viewer and not stored, e.g. DISP ``ALL``).
- ASCII rows: `` -1``, node id (I5 short, I10 long), E12.5 values. Binary rows: int32 node id
  and float32/float64 values; binary elements: int32 id, type, group, material, node ids.
- frd element node order equals the .inp order except he20 (frd writes nodes 1-12, 17-20,
  13-16 of the C3D20) and pe15 (nodes 1-9, 13-15, 10-12 of the C3D15); this reader returns
  .inp order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np

from ._contact import ContactFrame
from ._frd_kernels import (
    ascii_elements,
    ascii_frame,
    contact_frame,
    element_starts,
)
from ._frd_rows import (
    _NODE_COUNTS,
    _NODES,
    _VOLUME_TYPES,
    _ascii_rows,
    _count,
    _element_lines,
    _float64,
    _group,
    _joined,
    _rows,
    _text_table,
    _text_values,
    _words,
)

#: the CONTACT components wearpost needs
_NEEDED = ("CPRESS", "CSLIP1", "CSLIP2")
#: the int32 words of a CONTACT block whose values are not float32
_NO_WORDS = np.zeros((0, 0), np.int32)
#: no node list: a CONTACT block compared with nothing
_NO_IDS = np.zeros(0, np.int64)
_NO_ROWS = np.zeros(0, bool)


class _Whole(Exception):
    """A block that its pieces do not decode as ccx writes it: decoded whole instead, for the
    exact error (or the rarer form it is in)."""


def _near(
    parts: Iterator[dict[str, np.ndarray]],
    known: Callable[[np.ndarray], np.ndarray],
    active: Callable[[np.ndarray], np.ndarray],
) -> tuple[dict[str, list[np.ndarray]], dict[str, int]]:
    """Of the element groups ``parts`` (name -> connectivity) of one block: the elements of
    each type with an ``active`` node, and the first node of each type that is not ``known``."""
    block: dict[str, list[np.ndarray]] = {}
    stray: dict[str, int] = {}
    for part in parts:
        for name, conn in part.items():
            bad = ~known(conn)
            if bad.any() and name not in stray:
                stray[name] = int(conn[bad].flat[0])
            block.setdefault(name, []).append(conn[active(conn).any(axis=1)])
    return block, stray


def _node_type(fmt: int) -> np.dtype:
    """A binary node row: int32 id, float32 (format 2) or float64 coordinates."""
    return np.dtype([("id", "<i4"), ("xyz", "<f4" if fmt == 2 else "<f8", 3)])


class _Blocks:
    """The block decoders of :class:`readers._frd_parser._Parser`, which holds the open file,
    the state of the pass (its ``__init__``) and the file access they call (``error``,
    ``short``, ``line``, ``exact``, ``skip``, ``extent``, ``ascii_body``, ``promised``,
    ``text_rows``, ``binary_rows``, ``element_pieces``)."""

    def nodes(self, header: bytes, at: int) -> tuple[np.ndarray, np.ndarray]:
        """The 2C block: node ids and coordinates."""
        n, fmt = _count(header), int(header[36:])
        if fmt >= 2:
            dt = _node_type(fmt)
            rec = np.frombuffer(self.exact(n * dt.itemsize, "node", at), dt)
            return rec["id"].astype(np.int64), _float64(rec["xyz"])
        width = 5 if fmt == 0 else 10
        body = self.ascii_body((n or 0) * (width + 40), True, "node", at, n is not None)
        ids, xyz = _ascii_rows(body, width, 3)
        if n is not None and len(ids) != n:
            raise ValueError(f"{len(ids)} node rows, the header says {n}")
        return ids, xyz

    def node_ids(self, header: bytes, at: int) -> np.ndarray:
        """The 2C block's node ids, decoded in pieces (the coordinates only checked); the rows
        are noted in ``node_blocks`` for :func:`coordinates`."""
        n, fmt = _count(header), int(header[36:])
        start = self.f.tell()
        if fmt >= 2:
            dt = _node_type(fmt)
            pieces = self.binary_rows(n, dt.itemsize, "node", at)
            ids = np.empty(n, np.int64)
            for r, data in pieces:
                ids[r : r + len(data) // dt.itemsize] = np.frombuffer(data, dt)["id"]
            self.node_blocks.append((start, n, fmt))
            return ids
        width = 5 if fmt == 0 else 10
        first, end = self.extent((n or 0) * (width + 40), "node", at, n is not None)
        after = self.f.tell()
        rows, rest = divmod(end - first, width + 40)
        try:
            if rest or n not in (None, rows):
                raise _Whole
            ids = np.empty(rows, np.int64)
            for r, piece, _ in self.text_rows(first, rows, width, 3):
                ids[r : r + len(piece)] = piece
        except (_Whole, ValueError):
            self.f.seek(start)
            ids = self.nodes(header, at)[0]  # raises the whole block's error
        else:
            self.f.seek(after)
        self.node_blocks.append((first, len(ids), fmt))
        return ids

    def elements(self, header: bytes, at: int) -> dict[str, np.ndarray]:
        """The 3C block: volume elements by CalculiX type name."""
        n, fmt = _count(header), int(header[36:])
        if fmt >= 2:
            start = self.f.tell()
            if n * 4 * (4 + 2) > self.size - start:  # at least 6 words (be2) per element
                raise self.short("element", at, f"{self.size - start} bytes for {n} elements")
            data = self.f.read(n * 4 * (4 + 8))  # 12 words a he8; more if the walk needs them
            types, starts, walked, i = element_starts(_words(data), n, _NODE_COUNTS)
            if walked < n or i > len(data) // 4:  # at most 24 words (he20) an element
                data += self.f.read(n * 4 * (4 + 20) - len(data))
                types, starts, walked, i = element_starts(_words(data), n, _NODE_COUNTS)
            words = _words(data)
            if walked < n:
                if i + 4 > len(words):
                    raise self.short("element", at, f"{walked} of {n} elements")
                raise ValueError(f"unknown element type code {int(words[i + 1])}")
            if i > len(words):
                raise self.short("element", at, f"{n - 1} of {n} elements")
            self.f.seek(start + 4 * i)
            return _group(types, starts, words)
        width = 5 if fmt == 0 else 10
        per_element = 2 * width + 19 + 2 * (4 + 10 * width)  # up to he20: -1 and two -2 lines
        body = self.ascii_body((n or 0) * per_element, True, "element", at, False)
        count = 10 if width == 10 else 15
        types, words, done = ascii_elements(np.frombuffer(body, np.uint8), width, count)
        if not done:
            types, words = _element_lines(body, width, count, n)
        del body  # the text, before the connectivity is built
        if n not in (None, len(types)):
            raise ValueError(f"{len(types)} element records, the header says {n}")
        unknown = set(np.unique(types).tolist()) - set(_NODES)
        if unknown:
            raise ValueError(f"unknown element type code {min(unknown)}")
        nn = _NODE_COUNTS[types]
        if nn.sum() != len(words):
            raise ValueError("element node counts do not match their types")
        return _group(types, np.cumsum(nn) - nn, words)

    def element_extent(self, header: bytes, at: int) -> tuple[int, int, int] | None:
        """An ASCII 3C block's data lines and end: file offsets (start, end, after the -3
        line), searched for as :meth:`elements` does; None for a binary block."""
        n, fmt = _count(header), int(header[36:])
        if fmt >= 2:
            return None
        width = 5 if fmt == 0 else 10
        per_element = 2 * width + 19 + 2 * (4 + 10 * width)  # as :meth:`elements`
        return (*self.extent((n or 0) * per_element, "element", at, False), self.f.tell())

    def skim_elements(self, header: bytes, at: int) -> None:
        """Note the 3C block in ``element_blocks`` for :meth:`near_elements`, which decodes and
        checks it: an ASCII block is only delimited here, a binary one is walked (decoded in
        pieces, kept nowhere) to find its end."""
        start = self.f.tell()
        extent = self.element_extent(header, at)
        if extent is not None:
            self.f.seek(extent[2])
        else:
            self.f.seek(start)
            try:
                for _ in self.element_pieces(header, at, extent):
                    pass
            except _Whole:
                self.f.seek(start)
                self.elements(header, at)  # raises the whole block's error, or reads another form
        self.element_blocks.append((header, at, start, extent))

    def near_elements(
        self, known: Callable[[np.ndarray], np.ndarray], active: Callable[[np.ndarray], np.ndarray]
    ) -> tuple[dict[str, np.ndarray], dict[str, int]]:
        """The noted element blocks read (again): the elements with a node that is ``active``
        (every type listed, in the order :meth:`elements` gives them block by block), and the
        first node of each type that is not ``known``. A block that its pieces do not decode
        is decoded whole, for its error or its rarer form."""
        near: dict[str, list[np.ndarray]] = {}
        stray: dict[str, int] = {}
        for header, at, start, extent in self.element_blocks:
            self.f.seek(start)
            try:
                pieces = (_group(*piece) for piece in self.element_pieces(header, at, extent))
                block, strays = _near(pieces, known, active)
            except _Whole:
                self.f.seek(start)
                try:
                    block, strays = _near(iter([self.elements(header, at)]), known, active)
                except (ValueError, IndexError) as err:
                    raise self.error(f"malformed record at byte {at}: {err}") from None
            for name, _ in _VOLUME_TYPES.values():
                if name in block:
                    near.setdefault(name, []).extend(block[name])
                if name in strays:
                    stray.setdefault(name, strays[name])
        return {name: _joined(c) for name, c in near.items()}, stray

    def results(self, header: bytes, at: int, pstep: tuple[int, int] | None) -> ContactFrame | None:
        """A 100C block: a ContactFrame for CONTACT, None (skipped) for any other dataset."""
        time, rows, fmt = float(header[12:24]), _rows(header[24:36]), int(header[73:75])
        if not math.isfinite(time):
            raise ValueError(f"the 100C header's time is {time}")
        head = self.line()
        if not head.startswith(b" -4"):
            raise ValueError("no -4 record after the 100C header")
        start = at + len(header) + len(head)  # the file offset of the rows
        name, comps, lines = self.components(head, start)
        start += len(lines)
        binary = fmt >= 2
        size = 4 if fmt == 2 else 8
        width = 5 if fmt == 0 else 10
        nbytes = rows * (4 + size * len(comps)) if binary else rows * (width + 4 + 12 * len(comps))
        if name == "CONTACT":
            self.contact_blocks.append((time, pstep[1] if pstep else None, comps))
        if name != "CONTACT" or self.headers_only:
            if binary:
                self.skip(nbytes, name, at)
            else:
                self.ascii_body(nbytes, False, name, at, True)
            return None
        missing = [c for c in _NEEDED if c not in comps]
        if missing:
            raise self.error(
                f"the CONTACT block at byte {at} lacks {', '.join(missing)} "
                f"(it has {', '.join(comps) or 'no components'})"
            )
        if pstep is None:
            raise self.error(f"the CONTACT block at byte {at} has no 1PSTEP record before it")
        sheared = "CSHEAR1" in comps and "CSHEAR2" in comps
        shear_cols = [comps.index("CSHEAR1"), comps.index("CSHEAR2")] if sheared else [-1, -1]
        cols = np.array([comps.index(c) for c in _NEEDED] + shear_cols)
        fresh = not self.node_lists  # the first CONTACT block: no slip before it
        # the block's pieces compared with the node list before: compacted only if all match,
        # so a block that differs after a piece that matched is read again, compared with none
        for listed in (not fresh and len(self.ids) == rows, False):
            self.f.seek(start)
            parts, bad = [], (-1, -1, 0, 0)  # (row, column, node, count) of non-finite values
            node_list, same, matched = self.ids, listed or fresh, False
            for r, k, data in self.contact_pieces(start, rows, comps, fmt, name, at):
                into = None
                if fresh:
                    if not r:  # the block checked: its row count is real
                        node_list = np.empty(rows, np.int64)
                    into = before_ids = node_list[r : r + k]
                    before = np.zeros(k, bool)
                elif listed:
                    before_ids, before = self.ids[r : r + k], self.moving[r : r + k]
                else:
                    before_ids, before = _NO_IDS, _NO_ROWS
                ids, piece = self.contact_piece(data, width, cols, into, before_ids, before)
                same &= piece[0]
                matched |= piece[0]
                row, col = divmod(piece[1], len(comps))
                if piece[1] >= 0 and bad[0] < 0:
                    bad = (r + row, col, int(ids[row]), 0)
                bad = (*bad[:3], bad[3] + piece[2])
                parts.append(piece[3:])
            if same or not matched or not self.compact:  # no piece compacted by mistake
                break
        if bad[0] >= 0:
            raise self.error(
                f"NaN/inf in the CONTACT block at byte {at} (step {pstep[1]}, increment "
                f"{pstep[0]}): {comps[bad[1]]} of node {bad[2]} ({bad[3]} bad values)"
            )
        moving, kept, p, s1, s2, shear = (_joined(list(a)) for a in zip(*parts, strict=True))
        if fresh or not same:  # a block of a new node list is compacted only if the first
            self.ids = node_list if fresh else kept
            self.node_lists.append((pstep[1], pstep[0], self.ids))
        if len(kept) == rows:
            kept = self.ids  # frames of one node list share its array
        self.moving = moving
        return ContactFrame(time, pstep[1], pstep[0], kept, p, s1, s2, shear if sheared else None)

    def components(self, head: bytes, here: int) -> tuple[str, tuple[str, ...], bytes]:
        """The dataset name of a block's -4 record ``head``, the names of the stored
        components of its -5 records (read here, from file offset ``here``) and those records'
        bytes: the ones of the block before when its records are the same bytes (read in one
        call)."""
        known = self.datasets.get(head)
        if known is not None:
            if self.f.read(len(known[2])) == known[2]:
                return known
            self.f.seek(here)
        name = head[5:13].strip().decode("ascii", "replace")
        comps, lines = [], []
        for _ in range(int(head[13:18])):
            comp = self.line()
            lines.append(comp)
            if not comp.startswith(b" -5"):
                raise ValueError(f"the {name} block has fewer -5 records than it announces")
            if comp[33:38].strip() != b"1":  # IEXIST = 1: not stored
                comps.append(comp[5:13].strip().decode("ascii", "replace"))
        self.datasets[head] = name, tuple(comps), b"".join(lines)
        return self.datasets[head]

    def contact_piece(
        self,
        data: np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray],
        width: int,
        cols: np.ndarray,
        into: np.ndarray | None,
        before_ids: np.ndarray,
        before: np.ndarray,
    ) -> tuple[np.ndarray, tuple]:
        """The node ids and the :func:`contact_frame` of a piece of :meth:`contact_pieces`
        (ASCII text decoded in the same call, by :func:`ascii_frame`, unless a row is not in
        ccx's form); the node ids are written to ``into`` first if given (``before_ids`` may
        be ``into``)."""
        if isinstance(data, tuple):
            ids, vals, words = data
        else:
            ids = np.empty(len(data), np.int64) if into is None else into
            nc = (data.shape[1] - 4 - width) // 12
            ok, piece = ascii_frame(data, width, nc, cols, ids, before_ids, before, self.compact)
            if ok:
                return ids, piece
            ids, vals = _text_values(data, width)
            words = _NO_WORDS
        if into is not None:
            into[:] = ids
        return ids, contact_frame(ids, vals, words, cols, before_ids, before, self.compact)

    def contact_pieces(
        self, start: int, rows: int, comps: tuple[str, ...], fmt: int, name: str, at: int
    ) -> Iterator[tuple[int, int, np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]]]:
        """(first row, rows, piece) of the CONTACT block's rows from file offset ``start`` (the
        file position), a piece at a time: a binary piece as (node ids, values, int32 words or
        _NO_WORDS), views of the bytes read; ASCII rows as their (rows, row bytes) uint8 text,
        or decoded as a binary piece (in one piece) when they are not as the header promises."""
        nc = len(comps)
        if fmt == 2:  # int32 id and float32 values: words
            for r, data in self.binary_rows(rows, 4 * (1 + nc), name, at):
                words = np.frombuffer(data, "<i4").reshape(-1, 1 + nc)
                values = np.frombuffer(data, "<f4").reshape(-1, 1 + nc)[:, 1:]
                yield r, len(words), (words[:, 0], values, words)
            return
        if fmt >= 2:
            dt = np.dtype([("id", "<i4"), ("v", "<f8", nc)])
            for r, data in self.binary_rows(rows, dt.itemsize, name, at):
                rec = np.frombuffer(data, dt)
                yield r, len(rec), (rec["id"], rec["v"], _NO_WORDS)
            return
        width = 5 if fmt == 0 else 10
        nbytes = rows * (width + 4 + 12 * nc)
        text = self.ended(start, nbytes)
        if text is not None:  # one piece, read with its end line
            yield 0, rows, _text_table(text, width + 4 + 12 * nc)
            return
        if self.promised(nbytes):
            end = self.f.tell()
            for r, text in self.text_pieces(start, rows, width + 4 + 12 * nc):
                yield r, len(text), text
            self.f.seek(end)
            return
        self.f.seek(start)  # not as promised: searched for its end
        ids, vals = _ascii_rows(self.ascii_body(nbytes, True, name, at, False), width, nc)
        if len(ids) != rows:
            raise ValueError(f"{len(ids)} CONTACT rows, the header says {rows}")
        yield 0, len(ids), (ids, vals, _NO_WORDS)
