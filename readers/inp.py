"""A small CalculiX/Abaqus input deck reader: nodes, solid elements, sets and surfaces.

Only what wearpost needs to find the bearing surface. The deck is read as keyword blocks
(:func:`blocks`: keywords and parameter names case-insensitive, ``**`` comments, keyword lines
continued after a trailing comma, ``*INCLUDE, INPUT=`` relative to the including file), then
*NODE, *ELEMENT, *ELSET, *NSET and *SURFACE blocks are kept (:func:`read_deck`). Set and surface
names compare as ccx does: blanks removed, upper case.

Speed: only keyword lines are visited one by one; the data between them is kept as text.
*NODE and *ELEMENT data in plain layouts (``id, x, y, z`` lines; comma-separated integers)
are decoded by numpy's C parser in one call per block (:func:`_numbers`); any other text is
read line by line in Python, as the fallback, which also names the line of a bad number.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import cached_property
from os import PathLike
from pathlib import Path

import numpy as np

from wearpost.errors import WearpostError

from .faces import boundary_faces_on, element_set_faces, element_type

#: deepest *INCLUDE nesting accepted (deeper is taken for a file including itself)
_MAX_INCLUDE = 20
_FACE_LABEL = re.compile(r"S(\d+)")
#: the ends of int64: an id at either is refused (numpy's text parser clamps to them)
_INT64 = np.iinfo(np.int64)
#: line breaks of ``str.splitlines`` other than ``\n``
_BREAKS = "\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"
#: a line that begins (after blanks) with ``*``, a keyword or a comment, from the line break
#: before it (a leading literal lets ``re`` skip to each line break fast)
_STAR = re.compile(r"\n[^\S\n]*\*")


@dataclass(frozen=True)
class Block:
    """One keyword with its parameters and data lines."""

    keyword: str  # upper case, single blanks: "NODE", "SURFACE INTERACTION"
    params: dict[str, str]  # upper-case names -> values as written ("" for a flag)
    chunks: list[tuple[Path, int, str]]  # (file, first line number, text) of the data lines
    source: Path  # the file the keyword line is in
    line: int  # its line number there

    def numbered(self) -> Iterator[tuple[Path, int, str]]:
        """(file, line number, stripped line) of the data lines, blank ones left out."""
        for source, first, text in self.chunks:
            for no, line in enumerate(text.split("\n"), start=first):
                if line := line.strip():
                    yield source, no, line

    @cached_property
    def data(self) -> list[str]:
        """The stripped data lines, blank ones left out."""
        return [line for _, _, line in self.numbered()]


def _name(text: str) -> str:
    """A set or surface name as ccx compares it."""
    return "".join(text.split()).upper()


def _fields(line: str) -> list[str]:
    return [f for f in (f.strip() for f in line.split(",")) if f]


def _keyword_line(line: str) -> tuple[str, dict[str, str]]:
    head, *rest = line[1:].split(",")
    params = {}
    for item in rest:
        key, _, value = item.partition("=")
        if key.strip():
            params[_name(key)] = value.strip().strip('"')
    return " ".join(head.split()).upper(), params


def _read(path: Path, depth: int) -> str:
    """The file's text, every line break as ``\\n`` (the breaks of ``str.splitlines``)."""
    if depth > _MAX_INCLUDE:
        raise WearpostError("*INCLUDE nested too deeply (does a file include itself?)", path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        what = "no such deck" if depth == 0 else "no such include file"
        raise WearpostError(what, path) from None
    except OSError as err:
        raise WearpostError(f"cannot read the deck: {err.strerror}", path) from None
    return "\n".join(text.splitlines()) if any(c in text for c in _BREAKS) else text


def _segments(
    path: Path, depth: int = 0
) -> Iterator[tuple[tuple[str, dict[str, str]] | None, str, Path, int]]:
    """The deck as (keyword and params, "", file, line number) for each keyword line and
    (None, text, file, first line number) for the data lines between them, ``**`` comments
    dropped, *INCLUDE files expanded in place. Only keyword lines are visited one by one."""
    text = _read(path, depth)
    size, pos, no = len(text), 0, 1  # pos: where line ``no`` starts
    for match in _STAR.finditer("\n" + text):
        start = match.start()  # in ``text``, where the line starts
        if start < pos:  # a continuation line of the keyword before
            continue
        if start > pos:
            yield None, text[pos:start], path, no
        no += text.count("\n", pos, start)
        first, end = no, _line_end(text, start)
        line, pos, no = text[start:end].strip(), end + 1, no + 1
        if line.startswith("**"):
            continue
        while line.endswith(",") and pos < size:  # keyword line continues
            end = _line_end(text, pos)
            nxt = text[pos:end].strip()
            if nxt.startswith("*"):
                break
            line, pos, no = line + nxt, end + 1, no + 1
        keyword, params = _keyword_line(line)
        if keyword == "INCLUDE":
            if not params.get("INPUT"):
                raise WearpostError(f"*INCLUDE without INPUT= (line {first})", path)
            yield from _segments(path.parent / params["INPUT"], depth + 1)
            continue
        yield (keyword, params), "", path, first
    if pos < size:
        yield None, text[pos:], path, no


def _line_end(text: str, start: int) -> int:
    end = text.find("\n", start)
    return len(text) if end < 0 else end


def blocks(deck: str | PathLike[str]) -> Iterator[Block]:
    """The deck's keyword blocks in order, *INCLUDE files expanded in place."""
    block = None
    for head, text, source, no in _segments(Path(deck)):
        if head is not None:
            if block is not None:
                yield block
            block = Block(*head, [], source, no)
        elif block is not None:
            block.chunks.append((source, no, text))
    if block is not None:
        yield block


@dataclass(frozen=True)
class SurfaceDef:
    """A *SURFACE as the deck writes it: (set name or id, face label) lines, or node refs."""

    type: str  # "ELEMENT" or "NODE" (others are kept to be refused by name)
    lines: list[tuple[str, str]] = field(default_factory=list)  # (ref, label or "")


@dataclass(frozen=True, eq=False)
class Deck:
    """Nodes, solid elements, sets and surfaces of an input deck (solver labels throughout)."""

    path: Path
    node_ids: np.ndarray  # (N,) int64
    coordinates: np.ndarray  # (N, 3) float64
    elements: dict[str, tuple[np.ndarray, np.ndarray]]  # ccx type -> (ids (E,), nodes (E, n))
    elsets: dict[str, np.ndarray]
    nsets: dict[str, np.ndarray]
    surfaces: dict[str, SurfaceDef]

    def surface_faces(self, name: str) -> dict[str, np.ndarray]:
        """Faces of *SURFACE ``name`` as node ids, outward ordered, keyed by face type."""
        key = _name(name)
        if key not in self.surfaces:
            known = ", ".join(sorted(self.surfaces)) or "none"
            raise WearpostError(f"no *SURFACE named {name!r} (the deck has: {known})", self.path)
        definition = self.surfaces[key]
        if not definition.lines:
            raise WearpostError(f"surface {key} lists no elements or nodes", self.path)
        if definition.type == "NODE":
            return self._node_surface(key, definition)
        if definition.type == "ELEMENT":
            return self._element_surface(key, definition)
        raise WearpostError(
            f"surface {key} has TYPE={definition.type}; wearpost reads TYPE=ELEMENT or NODE",
            self.path,
        )

    def _members(self, ref: str, sets: dict[str, np.ndarray], what: str, key: str) -> np.ndarray:
        try:
            return np.array([_int64(ref)], dtype=np.int64)
        except OverflowError:
            raise WearpostError(
                f"surface {key}: {what} id {ref} is out of range", self.path
            ) from None
        except ValueError:
            pass
        if _name(ref) not in sets:
            raise WearpostError(
                f"surface {key} refers to {what} set {ref!r}, which the deck does not define",
                self.path,
            )
        return sets[_name(ref)]

    def _element_surface(self, key: str, definition: SurfaceDef) -> dict[str, np.ndarray]:
        labels = {label for _, label in definition.lines}
        faces = {label: _FACE_LABEL.fullmatch(label.upper()) for label in labels}
        try:  # every line an element id and a face label: one numpy call
            if not all(faces.values()):
                raise ValueError
            ids_all = np.array([ref for ref, _ in definition.lines], dtype=np.int64)
            number = {label: int(match[1]) for label, match in faces.items() if match}
            face_all = np.array([number[label] for _, label in definition.lines])
        except (ValueError, OverflowError):  # element sets, or the line at fault
            ids_all, face_all = self._element_lines(key, definition)
        if not self.elements or not ids_all.size:
            what = (
                "its element sets are empty" if self.elements else "the deck has no solid elements"
            )
            raise WearpostError(f"surface {key} has no faces: {what}", self.path)
        try:
            return element_set_faces(self.elements, ids_all, face_all, "the deck")
        except WearpostError as err:
            raise WearpostError(f"surface {key}: {err.reason}", self.path) from None

    def _element_lines(self, key: str, definition: SurfaceDef) -> tuple[np.ndarray, np.ndarray]:
        """(element ids, face numbers) of an element surface, its lines one by one."""
        ids, numbers = [], []
        for ref, label in definition.lines:
            match = _FACE_LABEL.fullmatch(label.upper())
            if match is None:
                raise WearpostError(
                    f"surface {key}: face label {label or '(none)'!r} of {ref!r} is not a "
                    "solid element face S1..S6",
                    self.path,
                )
            members = self._members(ref, self.elsets, "element", key)
            ids.append(members)
            numbers.append(np.full(len(members), int(match[1])))
        return np.concatenate(ids), np.concatenate(numbers)

    def _node_surface(self, key: str, definition: SurfaceDef) -> dict[str, np.ndarray]:
        nodes = np.concatenate(
            [self._members(ref, self.nsets, "node", key) for ref, _ in definition.lines]
        )
        faces = boundary_faces_on({t: conn for t, (_, conn) in self.elements.items()}, nodes)
        if not faces:
            raise WearpostError(
                f"node surface {key}: no boundary face of the mesh has all its nodes in it",
                self.path,
            )
        return faces


def _bad_number(block: Block, source: Path, no: int, err: Exception) -> WearpostError:
    return WearpostError(
        f"bad number in the *{block.keyword} block of line {block.line}, at line {no}: {err}",
        source,
    )


#: a sign that no digit or point follows
_LONE_SIGN = re.compile(r"[-+](?![0-9.])")


def _numbers(text: str, dtype: type) -> np.ndarray | None:
    """The comma-separated numbers of ``text`` by numpy's C parser in one call (for floats the
    doubles ``float()`` gives), or None for anything it cannot read to the end, a clamped
    integer, a float that is not finite: the line-by-line fallback then reads it, and names
    the line of a bad number."""
    if _LONE_SIGN.search(text):  # numpy reads a sign without digits as 0
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)  # numpy < 2: unread text
        try:
            values = np.fromstring(text, dtype=dtype, sep=",")
        except (ValueError, DeprecationWarning):
            return None
    if dtype is np.int64:
        edge = (values == _INT64.min) | (values == _INT64.max)
        return None if edge.any() else values
    return values if np.isfinite(values).all() else None


def _node_rows(text: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(ids, (n, 3) coordinates) of *NODE lines that are all ``id, x, y, z``, or None for any
    other layout (the fallback reads those)."""
    lines = text.rstrip("\n").split("\n")
    if not all(line.count(",") == 3 for line in lines):
        return None
    ids = _numbers(",".join(line.partition(",")[0] for line in lines), np.int64)
    xyz = _numbers(",".join(line.partition(",")[2] for line in lines), np.float64)
    if ids is None or xyz is None or ids.size != len(lines) or xyz.size != 3 * len(lines):
        return None
    return ids, xyz.reshape(-1, 3)


def _int64(text: str) -> int:
    """``int(text)``, refused (OverflowError) outside int64."""
    value = int(text)
    if not _INT64.min < value < _INT64.max:
        raise OverflowError(f"{text.strip()!r} is out of range")
    return value


def _joined(parts: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)


def _node_lines(block: Block, source: Path, first: int, text: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_node_rows` line by line: missing coordinates are 0, fields after the fourth
    are not read; a bad line is reported by its number."""
    ids, xyz = [], []
    for no, line in enumerate(text.split("\n"), start=first):
        values = _fields(line)
        if not values:
            if line.strip():
                raise _bad_number(block, source, no, ValueError("no node id"))
            continue
        try:
            ids.append(_int64(values[0]))
            coordinates = [float(v) for v in values[1:4]]
        except (ValueError, OverflowError) as err:
            raise _bad_number(block, source, no, err) from None
        xyz.append(coordinates + [0.0] * (3 - len(coordinates)))
    return np.array(ids, dtype=np.int64), np.array(xyz, dtype=np.float64).reshape(-1, 3)


def _element_numbers(block: Block) -> np.ndarray:
    """The numbers of an *ELEMENT block line by line; a bad line is reported by its number."""
    values = []
    for source, no, line in block.numbered():
        try:
            values += [_int64(v) for v in line.replace(",", " ").split()]
        except (ValueError, OverflowError) as err:
            raise _bad_number(block, source, no, err) from None
    return np.array(values, dtype=np.int64)


def _surface_lines(text: str) -> list[tuple[str, str]]:
    """(ref, face label or "") of *SURFACE data lines, empty fields skipped."""
    lines = text.strip().split("\n")
    rows = [line.split(",") for line in lines]
    if all(len(row) == 2 for row in rows):  # "ref, label" on every line: no field by field
        pairs = [(ref.strip(), label.strip()) for ref, label in rows]
        if all(ref and label for ref, label in pairs):
            return pairs
    fields = [values for values in map(_fields, lines) if values]
    return [(values[0], values[1] if len(values) > 1 else "") for values in fields]


class _Builder:
    """Collects the blocks wearpost reads into arrays."""

    def __init__(self) -> None:
        self.node_ids: list[np.ndarray] = []
        self.coordinates: list[np.ndarray] = []
        self.elements: dict[str, list[np.ndarray]] = {}
        self.sets: dict[str, dict[str, list[np.ndarray]]] = {"ELSET": {}, "NSET": {}}
        self.surfaces: dict[str, SurfaceDef] = {}

    def add(self, block: Block) -> None:
        handler = {
            "NODE": self._node,
            "ELEMENT": self._element,
            "ELSET": self._set,
            "NSET": self._set,
            "SURFACE": self._surface,
        }.get(block.keyword)
        if handler is not None:
            handler(block)

    def _add_to_set(self, kind: str, name: str, ids: np.ndarray) -> None:
        self.sets[kind].setdefault(_name(name), []).append(np.asarray(ids, dtype=np.int64))

    def _node(self, block: Block) -> None:
        start = len(self.node_ids)
        for source, first, text in block.chunks:
            table = _node_rows(text) or _node_lines(block, source, first, text)
            self.node_ids.append(table[0])
            self.coordinates.append(table[1])
        if "NSET" in block.params:
            self._add_to_set("NSET", block.params["NSET"], _joined(self.node_ids[start:]))

    def _element(self, block: Block) -> None:
        etype = block.params.get("TYPE", "").upper()
        if not etype:
            raise WearpostError(f"*ELEMENT without TYPE= (line {block.line})", block.source)
        kind = element_type(etype)
        if kind is None:
            return  # beams, shells, springs...: no solid faces
        text = "\n".join(text for _, _, text in block.chunks)
        values = _numbers(text.replace(",\n", ",").replace("\n", ","), np.int64)
        if values is None:
            values = _element_numbers(block)
        if values.size % (kind[1] + 1):
            raise WearpostError(
                f"*ELEMENT, TYPE={etype} at line {block.line}: {values.size} numbers do not "
                f"make whole elements of an id and {kind[1]} nodes",
                block.source,
            )
        rows = values.reshape(-1, kind[1] + 1)
        self.elements.setdefault(etype, []).append(rows)
        if "ELSET" in block.params:
            self._add_to_set("ELSET", block.params["ELSET"], rows[:, 0])

    def _set(self, block: Block) -> None:
        kind = block.keyword
        name = block.params.get(kind, "")
        if not name:
            raise WearpostError(f"*{kind} without {kind}= (line {block.line})", block.source)
        if "GENERATE" in block.params:
            for source, no, line in block.numbered():
                try:
                    first, last, *step = (int(v) for v in _fields(line))
                    ids = np.arange(first, last + 1, step[0] if step else 1)
                except (ValueError, OverflowError, ZeroDivisionError) as err:
                    raise _bad_number(block, source, no, err) from None
                self._add_to_set(kind, name, ids)
            return
        fields = [f for line in block.data for f in _fields(line)]
        try:
            self._add_to_set(kind, name, np.array(fields, dtype=np.int64))
            return
        except (ValueError, OverflowError):
            pass  # set names among the ids, or a bad number: one by one
        ids = []
        for source, no, line in block.numbered():
            for value in _fields(line):
                try:
                    ids.append(_int64(value))
                except OverflowError as err:
                    raise _bad_number(block, source, no, err) from None
                except ValueError:
                    other = self.sets[kind].get(_name(value))
                    if other is None:
                        raise WearpostError(
                            f"*{kind} {name} (line {block.line}) includes the undefined set "
                            f"{value!r}",
                            block.source,
                        ) from None
                    self._add_to_set(kind, name, np.concatenate(other))
        self._add_to_set(kind, name, np.array(ids, dtype=np.int64))

    def _surface(self, block: Block) -> None:
        name = block.params.get("NAME", "")
        if not name:
            raise WearpostError(f"*SURFACE without NAME= (line {block.line})", block.source)
        stype = block.params.get("TYPE", "ELEMENT").upper()
        previous = self.surfaces.setdefault(_name(name), SurfaceDef(stype))
        if previous.type != stype:
            raise WearpostError(
                f"surface {_name(name)} is defined as TYPE={previous.type} and TYPE={stype}",
                block.source,
            )
        for _, _, text in block.chunks:
            previous.lines.extend(_surface_lines(text))

    def deck(self, path: Path) -> Deck:
        elements = {}
        for etype, parts in self.elements.items():
            rows = np.concatenate(parts)
            elements[etype] = (rows[:, 0], rows[:, 1:])
        ids = np.concatenate([e[0] for e in elements.values()]) if elements else np.zeros(0)
        unique, counts = np.unique(ids, return_counts=True)
        if (counts > 1).any():
            raise WearpostError(f"element {int(unique[counts > 1][0])} is defined twice", path)
        return Deck(
            path=path,
            node_ids=_joined(self.node_ids),
            coordinates=np.concatenate(self.coordinates) if self.coordinates else np.zeros((0, 3)),
            elements=elements,
            elsets={k: np.concatenate(v) for k, v in self.sets["ELSET"].items()},
            nsets={k: np.concatenate(v) for k, v in self.sets["NSET"].items()},
            surfaces=self.surfaces,
        )


def read_deck(deck: str | PathLike[str]) -> Deck:
    """Read the nodes, solid elements, sets and surfaces of a CalculiX/Abaqus input deck."""
    builder = _Builder()
    for block in blocks(deck):
        builder.add(block)
    return builder.deck(Path(deck))


def split_surface(text: str) -> tuple[str | None, str]:
    """A surface choice as (deck path, surface name): ``"deck.inp:NAME"`` splits at its last
    colon (so a drive letter stays in the path), a bare ``NAME`` (a .fil slave surface) gives
    (None, NAME). Either part may be empty; the reader that reads the deck says if it is."""
    deck, sep, name = text.rpartition(":")
    return (deck, name) if sep else (None, text)


def surface_faces(deck: Path, name: str) -> dict[str, np.ndarray]:
    """Faces of the deck's *SURFACE ``name`` as node ids (solver labels), keyed by face type.

    TYPE=ELEMENT surfaces give the faces S1..S6 of their elements; TYPE=NODE surfaces the
    boundary faces of the deck's solid mesh whose nodes all lie in the node set. Faces are
    ordered with outward normals (:mod:`.faces`).
    """
    return read_deck(deck).surface_faces(name)


def node_lines(deck: str | PathLike[str]) -> dict[Path, dict[int, int]]:
    """Where the deck's *NODE data lines are: file -> {1-based line number: node id}, over the
    deck and its *INCLUDE files (for rewriting node coordinates in place)."""
    out: dict[Path, dict[int, int]] = {}
    for block in blocks(deck):
        if block.keyword != "NODE":
            continue
        for source, no, line in block.numbered():
            try:
                out.setdefault(source, {})[no] = int(_fields(line)[0])
            except (IndexError, ValueError):
                raise WearpostError(f"bad *NODE line {no}: {line[:40]!r}", source) from None
    return out
