"""What the solver readers share: nodal contact frames -> bearing surface -> ContactHistory.

A format module parses its file into node coordinates, volume elements and
:class:`ContactFrame` s (CPRESS, CSLIP1, CSLIP2 keyed by node id, in the solver's tangent
basis) and calls :func:`history_from_frames`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numba as nb
import numpy as np

from wearpost import regions
from wearpost.errors import WearpostError
from wearpost.model import MAX_VALUE, ContactHistory, Surface, Units
from wearpost.regions import FaceSet

from . import inp
from .faces import boundary_faces_on

#: |cos| of the angle between global x and the normal above which global z is used (0.1 deg)
_NEAR_NORMAL = np.cos(np.deg2rad(0.1))
#: the largest magnitude of a coordinate, CPRESS, CSLIP, CSHEAR or time (the model's bound)
LIMIT = MAX_VALUE
#: node ids are positive int32 numbers, as CalculiX and Abaqus write them
MAX_NODE_ID = 2**31 - 1


@dataclass(frozen=True, eq=False)
class ContactFrame:
    """One solver frame's contact rows. Arrays are (m,) and keyed by ``node_ids``."""

    time: float
    step: int
    increment: int
    node_ids: np.ndarray  # int64 node labels, any order
    pressure: np.ndarray  # CPRESS [force/length^2]
    slip1: np.ndarray | None  # CSLIP1 [length], solver tangent direction t1
    slip2: np.ndarray | None  # CSLIP2 [length], solver tangent direction t2
    shear: np.ndarray | None = None  # |(CSHEAR1, CSHEAR2)| [force/length^2], where given
    slip: np.ndarray | None = None  # (m, 3) global slip [length], instead of slip1/slip2

    def moving(self) -> np.ndarray:
        """(m,) True where the slip is nonzero."""
        if self.slip is not None:
            return (self.slip != 0).any(axis=1)
        return (self.slip1 != 0) | (self.slip2 != 0)


def tangent_basis(master_normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The CalculiX/Abaqus tangent basis (t1, t2) at nodes with master normals n_m (N, 3).

    t1 = normalized projection of global x on the plane normal to n_m (global z instead when
    x is within 0.1 deg of n_m); t2 = n_m x t1. Measured on ccx 2.20 (CALCULIX-NOTES.md).
    """
    n = master_normal / np.linalg.norm(master_normal, axis=1, keepdims=True)
    a = np.zeros_like(n)
    near = np.abs(n[:, 0]) > _NEAR_NORMAL
    a[~near, 0] = 1.0
    a[near, 2] = 1.0
    t1 = a - np.einsum("ij,ij->i", a, n)[:, None] * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def _beyond(values: np.ndarray) -> int:
    """Index of the first value that is non-finite or beyond :data:`LIMIT`, -1 if none."""
    bad = np.flatnonzero(~(np.abs(values) <= LIMIT))
    return int(bad[0]) if bad.size else -1


def _within(values: np.ndarray, low: float, high: float) -> bool:
    """True if every value is in [low, high] (False for a NaN)."""
    return not values.size or bool(values.min() >= low and values.max() <= high)


def _frames_within(frames: Sequence[ContactFrame]) -> bool:
    """True if every frame's node ids are in 1..MAX_NODE_ID, its time and values within
    :data:`LIMIT`, steps do not decrease and times increase within a step (what
    :func:`check_input` refuses, tested on all frames at once)."""
    if not frames:
        return True
    time = np.array([f.time for f in frames])
    step = np.array([f.step for f in frames])
    later = step[1:] == step[:-1]
    if not (_within(time, -LIMIT, LIMIT) and (np.diff(step) >= 0).all()):
        return False
    if not (time[1:][later] > time[:-1][later]).all():
        return False
    for name in ("node_ids", "pressure", "slip1", "slip2", "slip", "shear"):
        parts = [v.ravel() for f in frames if (v := getattr(f, name)) is not None]
        low, high = (1, MAX_NODE_ID) if name == "node_ids" else (-LIMIT, LIMIT)
        if parts and not _within(np.concatenate(parts), low, high):
            return False
    return True


def check_input(
    source: str | PathLike[str],
    node_ids: np.ndarray,
    surface_ids: np.ndarray,
    coordinates: np.ndarray,
    frames: Sequence[ContactFrame],
) -> None:
    """Refuse, in one line naming the file (and the frame, node and variable), what no model
    can mean: a node id outside 1..MAX_NODE_ID, a surface node coordinate (``coordinates``
    of ``surface_ids``) or a frame's time, CPRESS, CSLIP or CSHEAR that is non-finite or
    beyond :data:`LIMIT`, a step number that decreases from frame to frame, and a time that
    does not increase within a step (a repeated or swapped block)."""
    if _within(node_ids, 1, MAX_NODE_ID) and _within(coordinates, -LIMIT, LIMIT):
        if _frames_within(frames):
            return  # every value in range: the checks below would find nothing
    for what, ids in [("node table", node_ids)] + [
        (f"frame {j + 1}", f.node_ids) for j, f in enumerate(frames)
    ]:
        bad = np.flatnonzero((ids < 1) | (ids > MAX_NODE_ID))
        if bad.size:
            raise WearpostError(
                f"the {what} has node id {int(ids[bad[0]])}, outside 1..{MAX_NODE_ID}", source
            )
    i = _beyond(coordinates.ravel())
    if i >= 0:
        raise WearpostError(
            f"coordinate {'xyz'[i % 3]} of surface node {int(surface_ids[i // 3])} is "
            f"{coordinates.flat[i]:g}, beyond what a model can mean (|x| <= {LIMIT:g})",
            source,
        )
    for j, f in enumerate(frames):
        where = f"frame {j + 1} (step {f.step}, increment {f.increment}, time {f.time:g})"
        if _beyond(np.array([f.time])) >= 0:
            raise WearpostError(f"{where}: the time is beyond |t| <= {LIMIT:g}", source)
        if j and f.step < frames[j - 1].step:
            raise WearpostError(
                f"{where} follows a frame of step {frames[j - 1].step}: steps must not "
                "decrease (a swapped or repeated block?)",
                source,
            )
        if j and f.step == frames[j - 1].step and not f.time > frames[j - 1].time:
            raise WearpostError(
                f"{where} follows a frame at time {frames[j - 1].time:g}: times must increase "
                "within a step (a swapped or repeated block?)",
                source,
            )
        for name, values in (
            ("CPRESS", f.pressure), ("CSLIP1", f.slip1), ("CSLIP2", f.slip2),
            ("slip", f.slip), ("CSHEAR", f.shear),
        ):  # fmt: skip
            i = -1 if values is None else _beyond(values.ravel())
            if i >= 0:
                row = i // (values.size // len(values))
                raise WearpostError(
                    f"{where}: {name} of node {int(f.node_ids[row])} is {values.flat[i]:g}, "
                    f"beyond what a model can mean (|value| <= {LIMIT:g})",
                    source,
                )


def active_node_ids(frames: Sequence[ContactFrame]) -> np.ndarray:
    """Sorted ids of the nodes with a nonzero CPRESS or CSLIP in some frame."""
    hits = [f.node_ids[(f.pressure != 0) | f.moving()] for f in frames]
    return np.unique(np.concatenate(hits)) if hits else np.zeros(0, dtype=np.int64)


def contact_faces(
    source: str | PathLike[str],
    elements: Mapping[str, np.ndarray],
    frames: Sequence[ContactFrame],
    surface: str | Sequence[str] | None = None,
) -> FaceSet:
    """The bearing surface's faces as node ids, keyed by face type.

    ``surface`` is ``"deck.inp:NAME"`` (a *SURFACE of the input deck), or several such
    names: their union, one region a surface named NAME (docs/method.md section 8); by default
    the boundary faces of the volume mesh whose nodes all carry nonzero contact output in
    some frame (CalculiX writes zero rows for many nodes off the slave surface).
    """
    if surface is not None:
        named: dict[str, dict[str, np.ndarray]] = {}
        for text in [surface] if isinstance(surface, str) else surface:
            deck, name = inp.split_surface(text)
            if not deck or not name:
                raise WearpostError(f"--surface must be DECK.inp:NAME, got {text!r}", source)
            if name in named:
                raise WearpostError(f"--surface {text}: a second region named {name}", source)
            named[name] = inp.surface_faces(Path(deck), name)
        if len(named) == 1:
            return FaceSet(*named.values())
        return regions.union(named, source)
    if not elements:
        raise WearpostError("no volume elements to find the contact surface on", source)
    faces = boundary_faces_on(elements, active_node_ids(frames))
    if not faces:
        raise WearpostError(
            "no boundary face has contact output on all its nodes "
            "(give the bearing surface with --surface DECK.inp:NAME)",
            source,
        )
    return FaceSet(faces)


def _surface(
    source: str | PathLike[str],
    node_ids: np.ndarray,
    coordinates: np.ndarray,
    face_set: FaceSet,
    frames: Sequence[ContactFrame],
) -> Surface:
    """The Surface of ``face_set`` (node ids), its nodes placed by the file's node table
    (``node_ids``, ``coordinates`` [length]), after :func:`check_input`."""
    node_ids = np.asarray(node_ids, dtype=np.int64)
    order = np.argsort(node_ids)
    sorted_ids = node_ids[order]
    faces = face_set.faces
    surf_ids = np.unique(np.concatenate([np.asarray(c).ravel() for c in faces.values()]))
    pos = np.searchsorted(sorted_ids, surf_ids).clip(max=len(sorted_ids) - 1)
    missing = sorted_ids[pos] != surf_ids
    if missing.any():
        raise WearpostError(
            f"{int(missing.sum())} surface nodes are not in the file's node table "
            f"(e.g. node {int(surf_ids[missing][0])}): wrong surface or deck?",
            source,
        )
    xyz = np.asarray(coordinates)[order[pos]]
    check_input(source, node_ids, surf_ids, xyz, frames)
    local = {ft: np.searchsorted(surf_ids, np.asarray(c)) for ft, c in faces.items()}
    return Surface(surf_ids, xyz, local, face_set.labels, face_set.names)


def _frame_arrays(
    source: str | PathLike[str], surface_ids: np.ndarray, frames: Sequence[ContactFrame]
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The frames' rows on the surface nodes ``surface_ids`` (sorted): (k, n) CPRESS
    [force/length^2], (k, n, 3) (CSLIP1, CSLIP2, 0) or, as the first frame gives it, global
    slip [length], and (k, n) CSHEAR [force/length^2] if every frame has it. A node
    missing from a frame has p = 0 and keeps its previous slip (docs/method.md section 1)."""
    k, n = len(frames), len(surface_ids)
    pressure = np.zeros((k, n))
    glob = frames[0].slip is not None
    slip = np.zeros((k, n, 3))
    shear = np.zeros((k, n)) if all(f.shear is not None for f in frames) else None
    seen = np.zeros(n, dtype=bool)
    none = np.zeros(0)
    for j, f in enumerate(frames):
        s = (f.slip[:, 0], f.slip[:, 1], f.slip[:, 2]) if glob else (f.slip1, f.slip2, none)
        _place(
            surface_ids, np.asarray(f.node_ids, dtype=np.int64), f.pressure, *s,
            none if shear is None else f.shear, pressure[j], slip[j], slip[j - 1] if j else slip[j],
            none if shear is None else shear[j], seen,
        )  # fmt: skip
    if not seen.any():
        raise WearpostError("no CONTACT row belongs to the chosen surface: wrong node set?", source)
    return pressure, slip, shear


@nb.njit(cache=True, nogil=True)
def _place(
    surface_ids: np.ndarray,
    ids: np.ndarray,
    p: np.ndarray,
    s1: np.ndarray,
    s2: np.ndarray,
    s3: np.ndarray,
    t: np.ndarray,
    pressure: np.ndarray,
    slip: np.ndarray,
    previous: np.ndarray,
    shear: np.ndarray,
    seen: np.ndarray,
) -> None:
    """One frame's rows (node ids ``ids``; CPRESS ``p``, slip components ``s1``, ``s2`` and
    ``s3`` (empty: 0), CSHEAR ``t``) into its (n,) ``pressure``, (n, 3) ``slip`` (first
    ``previous``, the frame before's) and (n,) ``shear`` (empty: none) on the sorted
    ``surface_ids``; ``seen`` marks the surface nodes with a row."""
    for i in range(slip.shape[0]):  # not ``slip[:] = previous``: its shape check's message
        for c in range(3):  # costs 4 s of numba's compile (string formatting)
            slip[i, c] = previous[i, c]
    last = len(surface_ids) - 1
    if last < 0:
        return
    for r in range(ids.size):
        lo, hi = 0, last + 1  # np.searchsorted(surface_ids, ids[r]), whose compile costs 0.4 s
        while lo < hi:
            mid = (lo + hi) // 2
            if surface_ids[mid] < ids[r]:
                lo = mid + 1
            else:
                hi = mid
        at = min(lo, last)
        if surface_ids[at] != ids[r]:
            continue
        seen[at] = True
        pressure[at] = p[r]
        slip[at, 0], slip[at, 1] = s1[r], s2[r]
        if s3.size:
            slip[at, 2] = s3[r]
        if shear.size:
            shear[at] = t[r]


@nb.njit(cache=True, nogil=True)
def _to_global(slip: np.ndarray, t1: np.ndarray, t2: np.ndarray) -> None:
    """(k, n, 3) slip (CSLIP1, CSLIP2, 0) to CSLIP1 t1 + CSLIP2 t2 in place ((n, 3) bases)."""
    for j in range(slip.shape[0]):
        for i in range(slip.shape[1]):
            a, b = slip[j, i, 0], slip[j, i, 1]
            for c in range(3):
                slip[j, i, c] = a * t1[i, c] + b * t2[i, c]


def history_from_frames(
    source: str | PathLike[str],
    node_ids: np.ndarray,
    coordinates: np.ndarray,
    faces: Mapping[str, np.ndarray] | FaceSet,
    frames: Sequence[ContactFrame],
    units: Units | None = None,
) -> ContactHistory:
    """Assemble a ContactHistory on the surface given by ``faces`` (node ids per face type,
    or a :class:`~wearpost.regions.FaceSet` with the faces' regions).

    Nodes missing from a frame have p = 0 and keep their previous slip (docs/method.md section 1).
    CSLIP1/CSLIP2 are converted to global vectors in the basis of the master normal
    n_m = -n_i; frames that carry global ``slip`` vectors give them as they are.
    """
    if not frames:
        raise WearpostError(
            "no CONTACT blocks (request them with *CONTACT FILE or *CONTACT OUTPUT)", source
        )
    face_set = faces if isinstance(faces, FaceSet) else FaceSet(dict(faces))
    surface = _surface(source, node_ids, coordinates, face_set, frames)
    pressure, slip, shear = _frame_arrays(source, surface.node_ids, frames)
    moved = slip.any()
    if frames[0].slip is None:  # (CSLIP1, CSLIP2) to global vectors, in place
        _to_global(slip, *tangent_basis(-surface.normals))
    if not moved:
        warnings.warn(
            f"{source}: slip is zero in every frame, so every wear depth is zero "
            "(CalculiX computes CSLIP only when the interaction has *FRICTION)",
            stacklevel=2,
        )
    return ContactHistory(
        surface=surface,
        time=np.array([f.time for f in frames]),
        step=np.array([f.step for f in frames]),
        pressure=pressure,
        slip=slip,
        shear=shear,
        units=units or Units(),
        source=str(source),
    )
