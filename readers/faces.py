"""Faces of CalculiX solid elements: *SURFACE / *DLOAD face numbers and the mesh boundary.

What the readers (and ``wearpost update``, for the deck's mesh) know of element topology.

Node numbers below are 1-based positions in the element's .inp connectivity (CalculiX node
order). The face numbers S1..S6 are those of the ccx manual (section "Facial distributed
loading"); its node lists are not consistently oriented, so each face here is listed with its
corners in the order whose right-hand normal points OUT of the element (checked against the
reaction of a ccx pressure load on each face, tests/test_faces.py). Mid-edge nodes follow in
the meshio order of the face's edges (corner 0-1, 1-2, ... back to 0).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from wearpost.errors import WearpostError
from wearpost.model import FACE_CORNERS

#: outward corner cycles of the faces S1, S2, ... of each element family
_FACES: dict[str, tuple[tuple[int, ...], ...]] = {
    # manual: 1-2-3-4, 5-8-7-6, 1-5-6-2, 2-6-7-3, 3-7-8-4, 4-8-5-1 (all inward): reversed
    "hex": ((1, 4, 3, 2), (5, 6, 7, 8), (1, 2, 6, 5), (2, 3, 7, 6), (3, 4, 8, 7), (4, 1, 5, 8)),
    # manual: 1-2-3, 1-4-2, 2-4-3, 3-4-1 (all inward): reversed
    "tet": ((1, 3, 2), (1, 2, 4), (2, 3, 4), (3, 1, 4)),
    # manual: 1-2-3 (inward, reversed), 4-5-6, 1-2-5-4, 2-3-6-5, 3-1-4-6 (outward)
    "wedge": ((1, 3, 2), (4, 5, 6), (1, 2, 5, 4), (2, 3, 6, 5), (3, 1, 4, 6)),
}

#: corner nodes of each family
CORNERS = {"hex": 8, "tet": 4, "wedge": 6}

# fmt: off
#: mid-edge node of each corner pair in the quadratic elements (C3D20, C3D10, C3D15)
MIDS: dict[str, dict[tuple[int, int], int]] = {
    "hex": {(1, 2): 9, (2, 3): 10, (3, 4): 11, (4, 1): 12, (5, 6): 13, (6, 7): 14,
            (7, 8): 15, (8, 5): 16, (1, 5): 17, (2, 6): 18, (3, 7): 19, (4, 8): 20},
    "tet": {(1, 2): 5, (2, 3): 6, (3, 1): 7, (1, 4): 8, (2, 4): 9, (3, 4): 10},
    "wedge": {(1, 2): 7, (2, 3): 8, (3, 1): 9, (4, 5): 10, (5, 6): 11, (6, 4): 12,
              (1, 4): 13, (2, 5): 14, (3, 6): 15},
}
# fmt: on

#: CalculiX solid element type -> (family, nodes per element)
ELEMENT_TYPES: dict[str, tuple[str, int]] = {
    "C3D4": ("tet", 4),
    "C3D10": ("tet", 10),
    "C3D8": ("hex", 8),
    "C3D8R": ("hex", 8),
    "C3D8I": ("hex", 8),
    "C3D20": ("hex", 20),
    "C3D20R": ("hex", 20),
    "C3D6": ("wedge", 6),
    "C3D15": ("wedge", 15),
}

#: (corners, quadratic) -> meshio face type
_FACE_TYPE = {
    (3, False): "triangle",
    (3, True): "triangle6",
    (4, False): "quad",
    (4, True): "quad8",
}


def _face_table(family: str, quadratic: bool) -> list[tuple[str, np.ndarray]]:
    """(face type, 0-based local node indices) of the faces S1, S2, ... of a family."""
    mids = {frozenset(k): v for k, v in MIDS[family].items()}
    table = []
    for corners in _FACES[family]:
        nodes = list(corners)
        if quadratic:
            edges = zip(corners, corners[1:] + corners[:1], strict=True)
            nodes += [mids[frozenset(e)] for e in edges]
        table.append((_FACE_TYPE[len(corners), quadratic], np.array(nodes) - 1))
    return table


#: (family, quadratic) -> faces S1, S2, ... as (face type, local node indices)
_TABLES = {(f, q): _face_table(f, q) for f in _FACES for q in (False, True)}


def element_type(etype: str) -> tuple[str, int] | None:
    """(family, nodes per element) of a CalculiX solid element type name, None if not one."""
    return ELEMENT_TYPES.get(etype.strip().upper())


def _table(etype: str, connectivity: np.ndarray) -> list[tuple[str, np.ndarray]]:
    kind = element_type(etype)
    if kind is None:
        raise WearpostError(
            f"element type {etype!r} has no solid faces (known: {', '.join(ELEMENT_TYPES)})"
        )
    family, nn = kind
    if connectivity.ndim != 2 or connectivity.shape[1] != nn:
        raise WearpostError(
            f"{etype.upper()} elements have {nn} nodes, got connectivity of shape "
            f"{connectivity.shape}"
        )
    return _TABLES[family, nn > CORNERS[family]]


def element_faces(etype: str, connectivity: np.ndarray, face: int) -> tuple[str, np.ndarray]:
    """Face S``face`` (1-based) of every element: (face type, (E, nodes per face) node ids).

    Nodes are ordered with the right-hand normal pointing out of the element, corners first,
    then mid-edge nodes in meshio order.
    """
    conn = np.asarray(connectivity, dtype=np.int64)
    table = _table(etype, conn)
    if not 1 <= face <= len(table):
        raise WearpostError(
            f"face S{face} does not exist on {etype.upper()} elements (S1..S{len(table)})"
        )
    ftype, local = table[face - 1]
    return ftype, conn[:, local]


def _all_faces(elements: Mapping[str, np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """(face type, (M, nodes per face) node ids) of the faces of every solid element, one
    entry per element type and face type, all elements' S1 first, then S2, ..."""
    out = []
    for etype, connectivity in elements.items():
        if element_type(etype) is None:
            continue
        conn = np.asarray(connectivity, dtype=np.int64)
        if conn.size == 0:
            continue
        table = _table(etype, conn)
        for ftype in dict.fromkeys(f for f, _ in table):
            local = np.array([nodes for f, nodes in table if f == ftype])
            out.append((ftype, conn[:, local].transpose(1, 0, 2).reshape(-1, local.shape[1])))
    return out


def _single(groups: list[tuple[str, np.ndarray]]) -> np.ndarray:
    """Whether each face of ``groups`` (concatenated) is the only one with its corners."""
    keys = []
    for ftype, face in groups:
        corners = FACE_CORNERS[ftype]
        key = np.full((len(face), 4), -1, dtype=np.int64)  # triangles padded to four entries
        key[:, 4 - corners :] = np.sort(face[:, :corners], axis=1)
        keys.append(key)
    key = np.concatenate(keys)
    order = np.lexsort(key.T[::-1])
    ordered = key[order]
    new = np.ones(len(key) + 1, dtype=bool)
    new[1:-1] = (ordered[1:] != ordered[:-1]).any(axis=1)
    starts = np.flatnonzero(new)
    single = np.zeros(len(key), dtype=bool)
    single[order[starts[:-1][np.diff(starts) == 1]]] = True
    return single


def _boundary(groups: list[tuple[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The faces of ``groups`` that belong to one element, by face type."""
    if not groups:
        return {}
    single = _single(groups)
    out: dict[str, list[np.ndarray]] = {}
    at = 0
    for ftype, face in groups:
        keep = single[at : at + len(face)]
        at += len(face)
        if keep.any():
            out.setdefault(ftype, []).append(face[keep])
    return {ftype: np.concatenate(parts) for ftype, parts in out.items()}


def boundary_faces(elements: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Faces of the volume mesh that belong to exactly one element, outward, by face type.

    ``elements`` maps CalculiX element types to (E, nodes) node ids. Faces are matched by their
    sorted corner ids across all element types; types without solid faces are skipped.
    """
    return _boundary(_all_faces(elements))


def boundary_faces_on(
    elements: Mapping[str, np.ndarray], nodes: np.ndarray
) -> dict[str, np.ndarray]:
    """The :func:`boundary_faces` of ``elements`` whose nodes all lie in ``nodes`` (node ids),
    by face type; types with no such face are left out.

    Only faces whose corners all lie in ``nodes`` are matched (a face that shares its corners
    with one of them has them in ``nodes`` too), so a few nodes on a big mesh are cheap."""
    nodes = np.asarray(nodes)
    groups = []
    for ftype, face in _all_faces(elements):
        near = face[np.isin(face[:, : FACE_CORNERS[ftype]], nodes).all(axis=1)]
        if len(near):
            groups.append((ftype, near))
    out = {}
    for ftype, face in _boundary(groups).items():
        mids = face[:, FACE_CORNERS[ftype] :]
        if mids.size:  # quadratic faces: their mid-edge nodes too
            face = face[np.isin(mids, nodes).all(axis=1)]
        if len(face):
            out[ftype] = face
    return out


def element_set_faces(
    elements: Mapping[str, tuple[np.ndarray, np.ndarray]],
    element_ids: np.ndarray,
    numbers: np.ndarray,
    mesh: str = "the mesh",
) -> dict[str, np.ndarray]:
    """Face S``numbers[i]`` of element ``element_ids[i]``, as node ids, outward, by face type;
    a face listed twice is kept once, in its first order.

    ``elements`` maps CalculiX element types to (ids (E,), nodes (E, n)). Raises
    WearpostError (naming no file; ``mesh`` is what the message calls ``elements``) for no
    elements, an element that is not in ``elements`` or a face number its type does not have.
    """
    element_ids = np.asarray(element_ids, dtype=np.int64)
    numbers = np.asarray(numbers, dtype=np.int64)
    types = list(elements)
    if not types:
        raise WearpostError(f"{mesh} has no solid elements")
    known = np.concatenate([elements[t][0] for t in types])
    kind = np.repeat(np.arange(len(types)), [len(elements[t][0]) for t in types])
    row = np.concatenate([np.arange(len(elements[t][0])) for t in types])
    order = np.argsort(known)
    at = order[np.searchsorted(known, element_ids, sorter=order).clip(max=len(known) - 1)]
    found = known[at] == element_ids
    if not found.all():
        missing = np.unique(element_ids[~found])
        raise WearpostError(
            f"element {int(missing[0])} is not a solid element of {mesh}"
            + (f" ({len(missing)} such elements)" if len(missing) > 1 else "")
        )
    kind, row = kind[at], row[at]
    out: dict[str, list[np.ndarray]] = {}
    for t, number in sorted(set(zip(kind.tolist(), numbers.tolist(), strict=True))):
        pick = (kind == t) & (numbers == number)
        ftype, nodes = element_faces(types[t], elements[types[t]][1][row[pick]], number)
        out.setdefault(ftype, []).append(nodes)
    return {ftype: _unique_faces(np.concatenate(parts)) for ftype, parts in out.items()}


def _unique_faces(faces: np.ndarray) -> np.ndarray:
    """The faces, each node set once, in their first order."""
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return faces[np.sort(first)]
