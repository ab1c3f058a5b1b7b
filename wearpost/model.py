"""ContactHistory: the one data model between the readers and the analysis.

A reader turns a solver file into a :class:`ContactHistory`; everything after that (kernel,
laws, quadrature, outputs) reads only this. Conventions (docs/method.md section 1):

- ``Surface``: the bearing (slave, polyethylene) surface. Nodes ``0..N-1`` with the solver's
  node labels, reference coordinates and faces keyed by meshio cell type (``triangle``,
  ``triangle6``, ``quad``, ``quad8``) as 0-based indices into the surface nodes. Face nodes
  are ordered so that the right-hand-rule normal points OUT of the polyethylene body (toward
  the counterface). Nodal normals are the area-weighted means of the adjacent face normals.
- Frames ``k = 0..K-1``: solver output increments with total time and step number.
- ``pressure[k, i]``: contact pressure (CPRESS) as the solver wrote it (may be slightly
  negative near contact for node-to-surface contact; the kernel clips it to 0).
- ``slip[k, i, :]``: ACCUMULATED relative tangential displacement as a global 3-vector
  (the reader converts CSLIP1/CSLIP2 from the solver's tangent basis).
- ``units``: a :class:`~wearpost.units.Units` system; pressure is force/length^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .errors import WearpostError
from .units import Units

#: nodes per face for each supported face type (meshio names)
FACE_TYPES: dict[str, int] = {"triangle": 3, "triangle6": 6, "quad": 4, "quad8": 8}
#: corner nodes per face type (the first ones, in the meshio/VTK node order)
FACE_CORNERS: dict[str, int] = {"triangle": 3, "triangle6": 3, "quad": 4, "quad8": 4}

#: the largest magnitude of a coordinate, time, pressure, slip or shear that a model can mean,
#: in any of wearpost's units (1e15 mm is 1e9 km, 1e15 Pa is 1e6 GPa); a larger or non-finite
#: value is refused, which also keeps every product the analysis forms (p d, its square, a
#: depth times an area) far inside float64. The readers check it first, naming the frame.
MAX_VALUE = 1e15
#: the largest step number (the solvers write 32-bit integers)
MAX_STEP = 2**31 - 1


def face_area_vectors(coordinates: np.ndarray, faces: dict[str, np.ndarray]) -> list[np.ndarray]:
    """Area vectors (area times outward unit normal) of the faces' corner polygons, per type."""
    out = []
    for ftype, conn in faces.items():
        corners = coordinates[conn[:, : FACE_CORNERS[ftype]]]  # (M, c, 3)
        nxt = np.roll(corners, -1, axis=1)
        out.append(0.5 * np.cross(corners, nxt).sum(axis=1))
    return out


@dataclass(frozen=True, eq=False)
class Surface:
    """The bearing surface: nodes, reference coordinates, faces and outward nodal normals."""

    node_ids: np.ndarray  # (N,) int64 solver node labels
    coordinates: np.ndarray  # (N, 3) float64, reference configuration [length]
    faces: dict[str, np.ndarray]  # cell type -> (M, nodes per face) int64 indices
    normals: np.ndarray = field(init=False)  # (N, 3) outward unit normals
    #: cell type -> (M,) region index of each face (into ``region_names``), or None
    regions: dict[str, np.ndarray] | None = None
    region_names: tuple[str, ...] = ()  # the regions (compartments), docs/method.md section 8

    def __post_init__(self) -> None:
        ids = np.ascontiguousarray(self.node_ids, dtype=np.int64)
        xyz = np.ascontiguousarray(self.coordinates, dtype=np.float64)
        n = ids.shape[0]
        if ids.ndim != 1 or n == 0:
            raise WearpostError("the contact surface has no nodes")
        if xyz.shape != (n, 3):
            raise WearpostError(f"coordinates have shape {xyz.shape}, expected ({n}, 3)")
        if len(np.unique(ids)) != n:
            raise WearpostError("the contact surface repeats node ids")
        bad = ~(np.abs(xyz) <= MAX_VALUE).all(axis=1)  # NaN too
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise WearpostError(
                f"bad node coordinates: {int(bad.sum())} nodes are NaN/inf or beyond "
                f"{MAX_VALUE:g} in magnitude, e.g. node {ids[i]} at {xyz[i].tolist()}"
            )
        faces = {}
        for ftype, conn in self.faces.items():
            if ftype not in FACE_TYPES:
                raise WearpostError(f"unsupported face type {ftype!r}")
            conn = np.ascontiguousarray(conn, dtype=np.int64)
            if conn.size == 0:
                continue
            if conn.ndim != 2 or conn.shape[1] != FACE_TYPES[ftype]:
                raise WearpostError(f"{ftype} faces must have {FACE_TYPES[ftype]} nodes each")
            if conn.min() < 0 or conn.max() >= n:
                raise WearpostError(f"{ftype} faces refer to nodes outside the surface")
            faces[ftype] = conn
        if not faces:
            raise WearpostError("the contact surface has no faces")
        used = np.zeros(n, dtype=bool)
        normals = np.zeros((n, 3))
        for conn, avec in zip(faces.values(), face_area_vectors(xyz, faces), strict=True):
            used[conn.ravel()] = True
            for j in range(conn.shape[1]):
                np.add.at(normals, conn[:, j], avec)
        if not used.all():
            raise WearpostError(f"{int((~used).sum())} surface nodes belong to no face")
        length = np.linalg.norm(normals, axis=1)
        if (length <= 0).any():
            raise WearpostError("the contact surface has degenerate faces (zero normal)")
        regions = self._checked_regions(faces)
        names = tuple(self.region_names)
        for name, value in (
            ("node_ids", ids), ("coordinates", xyz), ("faces", faces), ("regions", regions),
            ("region_names", names),
        ):  # fmt: skip
            object.__setattr__(self, name, value)
        object.__setattr__(self, "normals", normals / length[:, None])

    def _checked_regions(self, faces: dict[str, np.ndarray]) -> dict[str, np.ndarray] | None:
        """The region labels, one per face of ``faces``; every region must have a face."""
        names = tuple(self.region_names)
        if self.regions is None:
            if names:
                raise WearpostError("region names are given without the faces' region labels")
            return None
        if not names or len(set(names)) != len(names) or not all(names):
            raise WearpostError(f"region names must be unique and non-empty, got {names}")
        if any("/" in name for name in names):
            raise WearpostError(f"a region name may not contain '/': {names}")
        labels = {}
        for ftype, conn in faces.items():
            lab = np.ascontiguousarray(self.regions.get(ftype, ()), dtype=np.int64)
            if lab.shape != (conn.shape[0],):
                raise WearpostError(
                    f"{ftype} faces: {lab.size} region labels for {conn.shape[0]} faces"
                )
            if lab.size and (lab.min() < 0 or lab.max() >= len(names)):
                raise WearpostError(f"{ftype} faces have region labels outside 0..{len(names) - 1}")
            labels[ftype] = lab
        counts = np.bincount(np.concatenate(list(labels.values())), minlength=len(names))
        if (counts == 0).any():
            empty = ", ".join(n for n, c in zip(names, counts, strict=True) if c == 0)
            raise WearpostError(f"region {empty} has no faces")
        return labels

    @property
    def n_nodes(self) -> int:
        return int(self.node_ids.shape[0])

    @property
    def n_faces(self) -> int:
        return sum(int(c.shape[0]) for c in self.faces.values())

    @property
    def face_regions(self) -> dict[str, np.ndarray]:
        """cell type -> (M,) region index of each face; all 0 (one region) without regions."""
        if self.regions is not None:
            return self.regions
        return {ftype: np.zeros(len(conn), dtype=np.int64) for ftype, conn in self.faces.items()}


@dataclass(frozen=True, eq=False)
class ContactHistory:
    """Contact pressure and accumulated slip of the surface nodes over the solver's frames.

    Validated when built: times, pressures, slips and shears finite and at most
    :data:`MAX_VALUE` in magnitude [model units], steps integers 0..:data:`MAX_STEP`;
    errors name ``source``.
    """

    surface: Surface
    time: np.ndarray  # (K,) float64 total time of each frame
    step: np.ndarray  # (K,) int64 step number of each frame
    pressure: np.ndarray  # (K, N) float64 contact pressure [force/length^2]
    slip: np.ndarray  # (K, N, 3) float64 accumulated slip, global vectors [length]
    units: Units = field(default_factory=Units)  # or its text, "mm-N" (Units.parse)
    source: str = ""  # the file it came from, for messages
    shear: np.ndarray | None = None  # (K, N) shear traction magnitude [force/length^2]

    def __post_init__(self) -> None:
        src = self.source or None
        if isinstance(self.units, str):
            try:
                object.__setattr__(self, "units", Units.parse(self.units))
            except WearpostError as err:
                raise err.located(src) from None
        elif not isinstance(self.units, Units):
            raise WearpostError(f"units must be Units or text like 'mm-N', not {self.units!r}", src)
        time = np.ascontiguousarray(self.time, dtype=np.float64)
        step = _step_numbers(self.step, src)
        p = np.ascontiguousarray(self.pressure, dtype=np.float64)
        s = np.ascontiguousarray(self.slip, dtype=np.float64)
        k, n = time.shape[0], self.surface.n_nodes
        if k == 0:
            raise WearpostError("no frames with contact output", src)
        if time.shape != (k,) or step.shape != (k,):
            raise WearpostError("time and step must be 1-D arrays of one length", src)
        if p.shape != (k, n):
            raise WearpostError(f"pressure has shape {p.shape}, expected ({k}, {n})", src)
        if s.shape != (k, n, 3):
            raise WearpostError(f"slip has shape {s.shape}, expected ({k}, {n}, 3)", src)
        arrays = {"time": time, "pressure": p, "slip": s}
        if self.shear is not None:
            arrays["shear"] = np.ascontiguousarray(self.shear, dtype=np.float64)
            if arrays["shear"].shape != (k, n):
                raise WearpostError(
                    f"shear has shape {arrays['shear'].shape}, expected ({k}, {n})", src
                )
        for name, arr in arrays.items():
            _check_values(name, arr, self.surface.node_ids, src)
        for name, value in {**arrays, "step": step}.items():
            object.__setattr__(self, name, value)

    @property
    def n_frames(self) -> int:
        return int(self.time.shape[0])

    @property
    def steps(self) -> list[int]:
        """The step numbers present, in order of appearance."""
        return list(dict.fromkeys(self.step.tolist()))


def _step_numbers(step: npt.ArrayLike, source: str | None) -> np.ndarray:
    """``step`` as int64; anything but integers 0..MAX_STEP is an error."""
    try:
        values = np.asarray(step, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise WearpostError(f"step numbers must be integers 0 to {MAX_STEP}", source) from None
    bad = ~((values >= 0) & (values <= MAX_STEP) & (values == np.round(values)))
    if bad.any():
        j = int(np.flatnonzero(bad.ravel())[0])
        raise WearpostError(
            f"step {values.ravel()[j]:g} of frame {j + 1} is not an integer 0 to {MAX_STEP}",
            source,
        )
    return values.astype(np.int64)


def _check_values(name: str, values: np.ndarray, node_ids: np.ndarray, source: str | None) -> None:
    """Raise if ``values`` (K, ...) hold NaN/inf or a magnitude beyond MAX_VALUE, naming the
    first frame (and node, for per-node values) and the value."""
    if values.size == 0 or -MAX_VALUE <= values.min() and values.max() <= MAX_VALUE:
        return  # two reductions (a NaN fails both): no temporary of the values' size
    bad = ~(np.abs(values) <= MAX_VALUE)  # NaN too
    at = tuple(int(i) for i in np.argwhere(bad)[0])
    where = f"frame {at[0] + 1}" + (f", node {node_ids[at[1]]}" if len(at) > 1 else "")
    infinite = ~np.isfinite(values)
    if infinite[at]:
        what = f"{int(infinite.sum())} NaN/inf values (first in {where})"
    else:
        count = int((bad & ~infinite).sum())
        what = (
            f"{count} values beyond {MAX_VALUE:g} in magnitude (first in {where}: {values[at]:g})"
        )
    raise WearpostError(f"{name} has {what}", source)
