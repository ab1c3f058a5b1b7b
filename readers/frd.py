"""CalculiX .frd results (ASCII and binary): the contact history of a .frd, and what a file
holds. The file is parsed by readers/_frd_parser.py (the way it is read is described there,
its layout in readers/_frd_blocks.py): nodes, volume elements and the CONTACT blocks, one
frame each; the bearing surface is a deck's *SURFACE or the boundary faces whose nodes all
carry contact output. The mesh is not kept whole: the parser keeps the node ids and the
elements that touch a node of nonzero contact output, and the surface nodes' coordinates are
read again."""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike

import numpy as np

from wearpost.errors import WearpostError
from wearpost.model import ContactHistory, Units

from . import DECK_SURFACE, Progress, Reader, register, surface_decks
from ._contact import contact_faces, history_from_frames
from ._frd_parser import coordinates, parse


def read(
    path: str | PathLike[str],
    surface: str | Sequence[str] | None = None,
    units: Units | None = None,
    progress: Progress | None = None,
) -> ContactHistory:
    """A ContactHistory from a .frd file: CONTACT frames on the bearing surface.

    ``surface`` is ``"deck.inp:NAME"`` (a *SURFACE of the deck), or several: their union,
    one region each; by default the mesh boundary faces with contact output on all their
    nodes. ``units`` defaults to mm-N.
    """
    data = parse(path, progress, compact=True, lean=True)
    frames = data.frames
    if not frames:
        raise WearpostError("no CONTACT blocks: request them with *CONTACT FILE, CDIS, CSTR", path)
    faces = contact_faces(path, data.elements, frames, surface)
    surface_ids = np.unique(np.concatenate([np.ravel(c) for c in faces.faces.values()]))
    ids = data.node_ids  # every one in 1..MAX_NODE_ID (the lean parse refuses any other)
    rows = np.flatnonzero(np.isin(ids, surface_ids))
    xyz = coordinates(path, data, rows)
    ids = ids[rows]
    del data  # the whole node table, before the history is built
    return history_from_frames(path, ids, xyz, faces, frames, units)


def info(path: str | PathLike[str]) -> dict:
    """What a .frd holds: mesh counts, and the CONTACT blocks' headers (their data skipped)."""
    data = parse(path, headers_only=True)
    times = [t for t, _, _ in data.contact_blocks]
    version = data.program.get("VERSION", "")
    return {
        "solver": data.program.get("PGM", "CalculiX"),
        "version": version.removeprefix("Version").strip() or None,
        "nodes": len(data.node_ids),
        "elements": {name: len(conn) for name, conn in data.elements.items()},
        "steps": sorted({s for _, s, _ in data.contact_blocks if s is not None}),
        "frames": {"count": len(times), "time": [min(times), max(times)] if times else []},
        "contact_surfaces": [],
        "contact_variables": list(dict.fromkeys(c for *_, cs in data.contact_blocks for c in cs)),
    }


register(
    Reader(
        "frd", (".frd",), read, "CalculiX results (ASCII and binary)", info,
        options=(DECK_SURFACE,), depends=surface_decks,
    )
)  # fmt: skip
