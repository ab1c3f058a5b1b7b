"""The .frd parser (ASCII and binary): nodes, volume elements and CONTACT blocks, record by
record (readers/frd.py makes the contact history of them). Here: the entry points parse() and
coordinates(), the record loop, and the file access (text records, exact binary reads, the
extent of an ASCII block, and the pieces of _CHUNK/_ROWS/_PIECE bytes a block is read in);
the decoder of each block and the file layout are in readers/_frd_blocks.py, row tables and
row decoders in readers/_frd_rows.py.

The file is streamed record by record. Only the node block (2C), the element block (3C) and
the CONTACT result blocks are decoded (by the numba kernels of _frd_kernels.py); every other
result block is skipped without tokenizing, by seeking past the size its header promises (an
ASCII one must have its ``-3`` end line there, else it is searched for). A CONTACT block is
read once, in pieces in one reused buffer (_ROWS bytes of a binary block, _CHUNK of ASCII
text: no block is ever whole in memory; an ASCII block of one piece is read with its end line
in one call), and becomes a frame in one kernel call a piece: binary values are viewed where
they were read, not converted (a float32 row of zero words is not even decoded), ASCII text is
decoded in the same call (a row of zeros only is compared with their text). Each block header
carries its own format flag (0/1 ASCII short or long, 2 binary float32, 3 binary float64
values), so ASCII and binary blocks can be mixed. The per-block work in Python is a few
records: the -5 records of a block that repeats the one before are compared, not parsed, and
the file position is asked for only after a block.

What wearpost.read needs is parsed ``lean``: the node block is decoded in pieces and checked,
but only the node ids are kept (each in 1..MAX_NODE_ID, else refused); an ASCII element block is
only delimited on the scan (a binary one walked to its end); after the scan the element
blocks are decoded, checked and kept only for the elements that touch a node of nonzero contact
output, and at the end only the bearing surface's coordinates are read (block offsets are
known, rows have a fixed size). A block that its pieces do not decode as ccx writes it is
decoded whole, as before, for the same error.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import BinaryIO

import numpy as np

from wearpost.errors import WearpostError

from . import Progress
from ._contact import MAX_NODE_ID, ContactFrame, active_node_ids
from ._frd_blocks import _NO_IDS, _NO_ROWS, _Blocks, _node_type, _Whole
from ._frd_kernels import (
    ascii_elements,
    element_starts,
    end_line,
)
from ._frd_rows import (
    _NODE_COUNTS,
    _ascii_rows,
    _count,
    _float64,
    _joined,
    _known,
    _text_table,
    _text_values,
    _words,
)

#: the longest header line read [bytes]
_MAXLINE = 256
#: bytes an ASCII block is searched or decoded in at a time
_CHUNK = 1 << 18
#: bytes an element block is decoded in at a time
_PIECE = 1 << 16
#: bytes of the rows of a binary node or CONTACT block decoded at a time (one reused buffer)
_ROWS = 1 << 18
#: the end line of a block as ccx writes it
_END = b" -3\n"


@dataclass(frozen=True, eq=False)
class FrdData:
    """What :func:`parse` keeps of a .frd file."""

    node_ids: np.ndarray  # (N,) int64 node labels
    coordinates: np.ndarray  # (N, 3) float64 reference coordinates [length]; (0, 3) if lean
    #: C3D8, C3D20, ... -> (E, nn) int64 node ids, .inp order; if lean, only the elements with
    #: a node of nonzero contact output (every type still listed, in the same order)
    elements: dict[str, np.ndarray]
    frames: list[ContactFrame]  # one per CONTACT block, in file order
    program: dict[str, str] = field(default_factory=dict)  # 1U records: PGM, VERSION, ...
    #: (time, step or None, components) of each CONTACT block, read from its headers
    contact_blocks: list[tuple[float, int | None, tuple[str, ...]]] = field(default_factory=list)
    #: (file offset, rows, format flag) of each node block's rows, for :func:`coordinates`
    node_blocks: list[tuple[int, int, int]] = field(default_factory=list)


class _Parser(_Blocks):
    """One pass over an open .frd file: its state, the file access and the record loop (the
    block decoders are :class:`_Blocks`)."""

    def __init__(
        self,
        f: BinaryIO,
        path: Path,
        size: int,
        progress: Progress | None,
        headers_only: bool,
        compact: bool,
        lean: bool,
    ) -> None:
        self.f, self.path, self.size, self.progress = f, path, size, progress
        self.headers_only, self.compact, self.lean = headers_only, compact, lean
        self.node_blocks: list[tuple[int, int, int]] = []
        self.buffer = bytearray()  # the piece of a binary block being decoded, reused
        #: (header, byte, offset after the header, ASCII extent) of each element block
        self.element_blocks: list[tuple[bytes, int, int, tuple | None]] = []
        self.program: dict[str, str] = {}
        #: -4 record -> (dataset name, stored components, the -5 records' bytes) last read
        self.datasets: dict[bytes, tuple[str, tuple[str, ...], bytes]] = {}
        self.contact_blocks: list[tuple[float, int | None, tuple[str, ...]]] = []
        self.ids = np.zeros(0, np.int64)  # the node list of the last CONTACT block
        self.moving = np.zeros(0, bool)  # its rows with a nonzero CSLIP
        #: (step, increment, node ids) of each CONTACT block whose node list is new
        self.node_lists: list[tuple[int, int, np.ndarray]] = []

    def error(self, what: str) -> WearpostError:
        return WearpostError(what, self.path)

    def line(self) -> bytes:
        """The next text record, with its newline."""
        line = self.f.readline(_MAXLINE)
        if not line:
            raise self.error("truncated: the file ends without the 9999 end record")
        if not line.endswith(b"\n"):
            at = self.f.tell() - len(line)
            if self.f.tell() >= self.size:
                raise self.error(f"truncated: the file ends inside the record at byte {at}")
            raise self.error(f"malformed record at byte {at}: {line[:30]!r}")
        return line

    def short(self, what: str, at: int, detail: str) -> WearpostError:
        return self.error(
            f"truncated: the binary {what} block at byte {at} is shorter than its header "
            f"promises ({detail})"
        )

    def exact(self, nbytes: int, what: str, at: int) -> bytes:
        """The next ``nbytes`` of a binary block (no more than the file has left: a corrupt
        header count must not allocate)."""
        left = self.size - self.f.tell()
        if nbytes > left:
            raise self.short(what, at, f"{left} of {nbytes} bytes")
        data = self.f.read(nbytes)
        if len(data) < nbytes:
            raise self.short(what, at, f"{len(data)} of {nbytes} bytes")
        return data

    def skip(self, nbytes: int, what: str, at: int) -> None:
        """Seek past a binary block."""
        self.f.seek(nbytes, 1)
        if self.f.tell() > self.size:
            raise self.short(what, at, f"{self.size - self.f.tell() + nbytes} of {nbytes} bytes")

    def extent(self, estimate: int, what: str, at: int, exact: bool) -> tuple[int, int]:
        """The file offsets (start, end) of the data lines of an ASCII block up to its -3 line
        (consumed).

        ``exact``: ``estimate`` is the size [bytes] the header promises, and the block ends by
        it when its -3 line starts there. Otherwise, or when it does not, the block is searched
        for the end line by chunks (the first one ``estimate`` long, at most _CHUNK) without
        splitting or parsing the data.
        """
        f = self.f
        start = f.tell()
        if exact:
            if self.promised(estimate):
                return start, start + estimate
            f.seek(start)
        carry = b"\n"  # the line start before the first data line
        want = min(estimate + 64, _CHUNK)
        while True:
            chunk = f.read(want)
            if not chunk:
                raise self.error(f"truncated: the {what} block at byte {at} has no -3 end record")
            head = f.tell() - len(chunk)  # file offset of the chunk
            edge = (carry + chunk[:3]).find(b"\n -3")  # an end line whose newline is carried
            i = edge - len(carry) if edge >= 0 else end_line(np.frombuffer(chunk, np.uint8))
            if edge >= 0 or i >= 0:
                end = head + i + 1  # file offset of the -3 line
                f.seek(end)
                f.readline(_MAXLINE)
                return start, end
            carry = (carry + chunk)[-3:] if len(chunk) < 3 else chunk[-3:]
            want = _CHUNK

    def ascii_body(self, estimate: int, keep: bool, what: str, at: int, exact: bool) -> bytes:
        """The data lines of an ASCII block (:meth:`extent`) in one piece; b"" if not ``keep``."""
        start, end = self.extent(estimate, what, at, exact)
        if not keep:
            return b""
        after = self.f.tell()
        self.f.seek(start)
        body = self.f.read(end - start)
        self.f.seek(after)
        return body

    def ended(self, start: int, nbytes: int) -> memoryview | None:
        """The next ``nbytes`` (at most _CHUNK) from file offset ``start`` (the file position)
        in the reused buffer, read in one call with the `` -3`` line after them (consumed), if
        they end a line and that line follows; else None, the file position unchanged
        (:meth:`promised` decides)."""
        if nbytes > _CHUNK:
            return None
        end = nbytes + len(_END)
        if len(self.buffer) < end:
            self.buffer = bytearray(end)
        view = memoryview(self.buffer)
        got = self.f.readinto(view[:end])
        if got == end and view[nbytes:end] == _END and (not nbytes or view[nbytes - 1] == 10):
            return view[:nbytes]
        self.f.seek(start)
        return None

    def promised(self, nbytes: int) -> bool:
        """Whether the file has ``nbytes`` more and a -3 line after them (consumed if so)."""
        f = self.f
        if nbytes > self.size - f.tell():
            return False
        last = b""
        if nbytes:
            f.seek(nbytes - 1, 1)
            last = f.read(1)
        return last in (b"", b"\n") and f.readline(_MAXLINE).startswith(b" -3")

    def text_rows(
        self, start: int, rows: int, width: int, nval: int
    ) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
        """(first row, node ids, values) of the ``rows`` data rows of an ASCII block from file
        offset ``start``, decoded _CHUNK bytes at a time (one empty piece if there are none)."""
        for r, text in self.text_pieces(start, rows, 3 + width + 12 * nval + 1):
            yield r, *_text_values(text, width)

    def text_pieces(self, start: int, rows: int, size: int) -> Iterator[tuple[int, np.ndarray]]:
        """(first row, (n, size) uint8 text) of the ``rows`` data rows of ``size`` bytes of an
        ASCII block from file offset ``start``, _CHUNK bytes at a time in one reused buffer
        (valid until the next piece; one empty piece if there are none)."""
        step = max(1, _CHUNK // size)
        if len(self.buffer) < min(step, rows) * size:
            self.buffer = bytearray(min(step, rows) * size)
        self.f.seek(start)
        for r in range(0, max(rows, 1), step):
            got = self.f.readinto(memoryview(self.buffer)[: min(step, rows - r) * size])
            yield r, _text_table(memoryview(self.buffer)[:got], size)

    def binary_rows(
        self, rows: int, size: int, what: str, at: int
    ) -> Iterator[tuple[int, memoryview]]:
        """(first row, bytes) of the next ``rows`` rows of ``size`` bytes of a binary block,
        _ROWS bytes at a time in one reused buffer (valid until the next piece; one empty
        piece if there are none). A block the file is too short for is refused here, before
        any piece is read or anything allocated."""
        nbytes, left = rows * size, self.size - self.f.tell()
        if nbytes > left:
            raise self.short(what, at, f"{left} of {nbytes} bytes")
        return self._binary_pieces(rows, size, what, at)

    def _binary_pieces(
        self, rows: int, size: int, what: str, at: int
    ) -> Iterator[tuple[int, memoryview]]:
        step = max(1, _ROWS // size)
        if len(self.buffer) < min(step, rows) * size:
            self.buffer = bytearray(min(step, rows) * size)
        for r in range(0, max(rows, 1), step):
            want = min(step, rows - r) * size
            got = self.f.readinto(memoryview(self.buffer)[:want])
            if got < want:
                raise self.short(what, at, f"{r * size + got} of {rows * size} bytes")
            yield r, memoryview(self.buffer)[:want]

    def element_pieces(
        self, header: bytes, at: int, extent: tuple[int, int, int] | None
    ) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The 3C block (after its header; ASCII: its :meth:`element_extent`) a piece of whole
        elements at a time (_PIECE bytes at most): their type codes, the positions of their
        first node ids in the node id words, and the words (:func:`_group` makes volume
        elements of them); raises _Whole for a block not in ccx's form, which
        :meth:`elements` decodes (or refuses) whole."""
        n, fmt = _count(header), int(header[36:])
        f = self.f
        if fmt >= 2:
            pos = f.tell()
            if n * 4 * (4 + 2) > self.size - pos:
                raise _Whole
            done = 0
            while done < n:
                words = _words(f.read(_PIECE))
                cap = min(n - done, len(words) // 6 + 1)  # at least 6 words (be2) an element
                types, starts, walked, i = element_starts(words, cap, _NODE_COUNTS)
                if i > len(words):  # the last element's node ids reach past the piece
                    walked -= 1
                    i = int(starts[walked]) - 4 if walked else 0
                if walked <= 0:
                    raise _Whole
                yield types[:walked], starts[:walked], words
                done, pos = done + walked, pos + 4 * i
                f.seek(pos)
            return
        width = 5 if fmt == 0 else 10
        first, end, after = extent
        count, total = (10 if width == 10 else 15), 0
        f.seek(first)
        while f.tell() < end:
            pos = f.tell()
            body = f.read(min(_PIECE, end - pos))
            cut = len(body)
            if pos + cut < end:  # cut before the last element record that starts in it
                cut = body.rfind(b"\n -1") + 1
                if cut <= 0:
                    raise _Whole
                f.seek(pos + cut)
            types, words, done = ascii_elements(np.frombuffer(body, np.uint8, cut), width, count)
            if not done or (types.size and types.max() >= _NODE_COUNTS.size):
                raise _Whole
            nn = _NODE_COUNTS[types]  # types >= 0: read digits; 0 for a code not in _NODES
            if nn.sum() != len(words) or not nn.all():
                raise _Whole
            total += len(types)
            yield types, np.cumsum(nn) - nn, words
        if n not in (None, total):
            raise _Whole
        f.seek(after)

    def run(self) -> FrdData:
        ids, xyz, frames = [], [], []
        parts: dict[str, list[np.ndarray]] = {}
        pstep = None  # (increment, step) of the last 1PSTEP record
        first = True
        after = None  # the offset after the last record if it was one line, else None
        while True:
            at = self.f.tell() if after is None else after
            after = None
            if self.progress is not None:
                self.progress(at, self.size)
            try:
                line = self.line()
            except WearpostError:
                if first:
                    raise self.error("not a CalculiX .frd file (no 1C/2C header)") from None
                raise
            key = line[:6].strip()
            if first and key not in (b"1C", b"2C"):
                raise self.error("not a CalculiX .frd file (no 1C/2C header)")
            first = False
            try:
                if key == b"9999":
                    break
                if key == b"1U":
                    word, _, value = line[6:].decode("ascii", "replace").partition(" ")
                    self.program.setdefault(word.strip(), value.strip())
                if key in (b"1C", b"1U", b"1P"):
                    after = at + len(line)
                if key in (b"1C", b"1U"):
                    continue
                if key == b"1P":
                    if line[4:10] == b"1PSTEP":
                        pstep = (int(line[36:48]), int(line[48:60]))
                elif key == b"2C" and self.lean:
                    ids.append(self.node_ids(line, at))
                elif key == b"2C":
                    i, x = self.nodes(line, at)
                    ids.append(i)
                    xyz.append(x)
                elif key == b"3C" and self.lean:
                    self.skim_elements(line, at)
                elif key == b"3C":
                    for name, conn in self.elements(line, at).items():
                        parts.setdefault(name, []).append(conn)
                elif key == b"100C":
                    frame = self.results(line, at, pstep)
                    pstep = None
                    if frame is not None:
                        frames.append(frame)
                else:
                    raise ValueError(f"unknown record {line[:12]!r}")
            except (ValueError, IndexError) as err:
                raise self.error(f"malformed record at byte {at}: {err}") from None
        if not ids:
            raise self.error("no node block (2C)")
        node_ids = _joined(ids)
        known = _known(node_ids)
        lists = []  # the first stray node of a CONTACT block's node list
        for step, inc, used in self.node_lists:
            bad = ~known(used)
            if bad.any():
                lists.append((f"CONTACT row (step {step}, increment {inc})", int(used[bad][0])))
        self.node_lists, self.ids, self.moving = [], _NO_IDS, _NO_ROWS  # before the mesh's pass
        self.buffer = bytearray()  # the pieces' buffer too
        if self.lean:
            active = active_node_ids(frames)
            active = _known(active[known(active)], node_ids)  # stray ids are refused below
            elements, strays = self.near_elements(known, active)
        else:
            elements = {name: _joined(c) for name, c in parts.items()}
            strays = {}
            for name, conn in elements.items():
                bad = ~known(conn)
                if bad.any():
                    strays[name] = int(conn[bad].flat[0])
        checks = [(f"{name} element", strays[name]) for name in elements if name in strays]
        checks += lists
        if checks:
            what, node = checks[0]
            raise self.error(f"a {what} refers to node {node}, which is not in the node table")
        bad = np.flatnonzero((node_ids < 1) | (node_ids > MAX_NODE_ID)) if self.lean else ()
        if len(bad):  # as check_input refuses it (a lean parse keeps no row of it)
            raise self.error(
                f"the node table has node id {int(node_ids[bad[0]])}, outside 1..{MAX_NODE_ID}"
            )
        coordinates = _joined(xyz) if xyz else np.zeros((0, 3))
        return FrdData(
            node_ids, coordinates, elements, frames, self.program, self.contact_blocks,
            self.node_blocks,
        )  # fmt: skip


def parse(
    path: str | PathLike[str],
    progress: Progress | None = None,
    headers_only: bool = False,
    compact: bool = False,
    lean: bool = False,
) -> FrdData:
    """Nodes, volume elements (.inp node order) and CONTACT frames of a CalculiX .frd file.

    Values keep the file's units (wearpost assumes mm, N, MPa). Raises WearpostError naming
    the file for an empty, truncated or malformed file. ``progress(done, total)`` [bytes] is
    called before each record. ``headers_only``: CONTACT blocks are skipped by their size
    like every other result block (``frames`` stays empty, ``contact_blocks`` is filled).
    ``compact``: the first CONTACT block, and one with the node list of the block before it,
    keep only the rows that can change a history: they drop the all-zero rows (CPRESS, CSLIP,
    CSHEAR) of nodes whose CSLIP was zero in that block before too (or that have no block
    before), which history_from_frames would give p = 0 and their previous slip, zero, as it
    gives a node without a row. ``lean``: the mesh is checked as it is read but not kept
    whole: ``coordinates`` is empty (:func:`coordinates` reads those of chosen nodes) and
    ``elements`` holds only the elements with a node of nonzero contact output, read again
    after the scan (every block is decoded in pieces: peak memory about that of the frames).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError:
        raise WearpostError("no such file", path) from None
    if size == 0:
        raise WearpostError("empty file", path)
    with open(path, "rb") as f:
        return _Parser(f, path, size, progress, headers_only, compact, lean).run()


def coordinates(path: str | PathLike[str], data: FrdData, rows: np.ndarray) -> np.ndarray:
    """(len(rows), 3) float64 coordinates [length] of the rows ``rows`` (ascending) of the
    node table of a lean :func:`parse`, read again from its node blocks, piece by piece."""
    out = np.empty((len(rows), 3))
    base = 0
    with open(path, "rb") as f:
        for start, n, fmt in data.node_blocks:
            width = 5 if fmt == 0 else 10
            size = _node_type(fmt).itemsize if fmt >= 2 else width + 40
            step = max(1, (_ROWS if fmt >= 2 else _CHUNK) // size)
            lo, hi = np.searchsorted(rows, [base, base + n])
            here, into = rows[lo:hi] - base, out[lo:hi]
            for piece in np.unique(here // step):
                first = int(piece) * step
                sel = (here >= first) & (here < first + step)
                f.seek(start + first * size)
                buf = f.read(min(step, n - first) * size)
                if fmt >= 2:
                    xyz = _float64(np.frombuffer(buf, _node_type(fmt))["xyz"][here[sel] - first])
                else:
                    xyz = _ascii_rows(buf, width, 3)[1][here[sel] - first]
                into[sel] = xyz
            base += n
    return out
