"""The results of one analysis: :class:`WearResult` and its parts, the ``.h5`` file that holds
all of it (:meth:`WearResult.save`, :func:`load`: the loaded result equals the saved one field
for field), and its views for pipelines: an xarray Dataset, a pyvista surface (what the
``.vtu`` holds) and a pandas DataFrame of the frame curves.

The file stores the contact history too (``/history``), so a saved result can be rescaled to
other cycles or analysed again with other laws without its solver file. Units: every dataset
has a ``units`` attribute; L and F below are the model's length and force units.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import h5py
import numpy as np

from . import __version__, contact
from .cycle import Cycle
from .errors import WearpostError
from .kernel import FIELDS
from .laws import Law, kind
from .model import ContactHistory, Surface, Units
from .readers.dat import belongs_to
from .regions import node_regions, region_surface

if TYPE_CHECKING:
    import pandas
    import pyvista
    import xarray

#: the layout version of the .h5 files this module writes (1: before /history was stored)
SCHEMA = 2

#: units of the per-node fields, by name (L, F: the model's units; see :meth:`Units.text`)
FIELD_UNITS = {
    **FIELDS, "pmo_direction": "1", "max_pressure": "F/L^2", "frictional_work": "F/L",
}  # fmt: skip
#: the frame curves that the .dat also gives, summed over its pairs (``solver_*``) and per
#: pair (``solver_pair_*``)
_TOTALS = {"contact_area": "L^2", "normal_force": "F", "shear_force": "F"}
#: units of the frame curves
FRAME_UNITS = {
    **_TOTALS, "max_pressure": "F/L^2", "mean_pressure": "F/L^2", "centre_of_pressure": "L",
    "in_cycle": "1", **{f"solver_{k}": u for k, u in _TOTALS.items()},
    "solver_centre_of_pressure": "L", "solver_mean_normal": "1",
    **{f"solver_pair_{k}": u for k, u in _TOTALS.items()},
}  # fmt: skip
#: the frame time: CalculiX's total time (the sum of the step time periods), in whatever unit
#: the deck's loads mean; seconds only if the deck says so
TIME_UNIT = "deck time unit"
TIME_MEANING = "total time as the solver writes it (the sum of the step time periods)"


@dataclass(frozen=True)
class Options:
    """Analysis options (the command line's, with the same defaults)."""

    cycles: float = 1e6
    steps: list[int] | None = None
    time_window: tuple[float, float] | None = None
    ml_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    pressure_rule: str = "trapezoid"
    orientation: str = "axial"
    sigma_measure: str = "time"  # the size of an increment in eq. 5: time, sliding or count
    slip_tol: float | None = None  # [length]; None: 0.1 micrometre
    p_min: float = 0.0  # [pressure] for the sliding distance under load
    area_threshold: float = 0.0  # [pressure] contact-area threshold
    subdivisions: int = 8  # contact-area sub-grid per face edge
    area_estimator: str = contact.AREA_ESTIMATORS[0]  # see contact.AREA_ESTIMATORS


@dataclass(frozen=True)
class LawResult:
    """One law's wear: depth per cycle and after ``cycles`` [length], volume [length^3]."""

    law: Law
    depth_per_cycle: np.ndarray
    depth: np.ndarray
    volume: float
    max_depth: float
    nodes_clipped: int = 0  # sigma_exp: nodes in contact whose sigma* was raised to its minimum


@dataclass(frozen=True, eq=False)
class RegionResult:
    """One region of the surface (docs/method.md section 8): the union's per-node fields and
    depths at its nodes, and the quadrature of its faces only (frames, volumes)."""

    surface: Surface  # the region's faces as a surface of their own
    nodes: np.ndarray  # (n,) indices of its nodes into the analysed surface
    fields: dict[str, np.ndarray]  # the union's per-node fields at its nodes
    frames: dict[str, np.ndarray]  # per frame of the whole history, over its faces
    wear: dict[str, LawResult]  # depths at its nodes, volume over its faces


@dataclass(frozen=True, eq=False)
class WearResult:
    """Everything ``analyze`` computed, as arrays (the outputs write exactly this). Two
    results are ``==`` when every field is: :func:`differences` names those that are not."""

    history: ContactHistory
    cycle: Cycle
    options: Options
    fields: dict[str, np.ndarray]  # per node, see FIELD_UNITS
    frames: dict[str, np.ndarray]  # per frame of the whole history, see FRAME_UNITS
    wear: dict[str, LawResult] = field(default_factory=dict)
    regions: dict[str, RegionResult] = field(default_factory=dict)  # by region name
    solver_pairs: tuple[str, ...] = ()  # the .dat's contact pairs of frames["solver_pair_*"]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, WearResult) and not differences(self, other)

    def save(
        self, path: str | os.PathLike[str], case: str = "", summary: dict | None = None
    ) -> None:
        """Write the result to the HDF5 file ``path`` (the layout in the README), with the
        case name and the run's summary (summary.json's dict) as root attributes."""
        _save(self, Path(path), case, summary)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> WearResult:
        """The result a ``.h5`` file of :meth:`save` holds."""
        return load(path)

    def summary(self, case: str = "", config: Mapping | None = None) -> dict:
        """The run's scalars, what summary.json holds (:func:`wearpost.summary.summarize`):
        ranges of the frame curves over the cycle, means, each law's volume [length^3] and
        max depth [length], the solver's totals, per region; with ``config`` where given."""
        from .summary import summarize

        return summarize(self, case, config)

    def units_of(self, name: str) -> str:
        """The unit of a per-node field, a frame curve or ``depth`` (``"mm"``, ``"N/mm"``)."""
        if name == "time":
            return TIME_UNIT
        table = {**FRAME_UNITS, **FIELD_UNITS, "depth": "L", "depth_per_cycle": "L"}
        return self.units.text(table.get(name, "1"))

    @property
    def units(self) -> Units:
        return self.history.units

    def to_xarray(self) -> xarray.Dataset:
        """The result as an xarray Dataset: dims ``node``, ``frame``, ``law`` (and
        ``component`` for vectors, ``pair`` for the .dat's pairs, ``region``), the node ids,
        frame numbers, times and law names as coordinates, every unit in the ``units`` attr
        (needs the ``interop`` extra)."""
        from .interop import to_xarray

        return to_xarray(self)

    def to_pyvista(self) -> pyvista.UnstructuredGrid:
        """The surface with every per-node field, the normals, node ids, each law's depth
        (``depth_<law>``) and the regions: what the ``.vtu`` holds, units as VTK's per-array
        UNITS_LABEL."""
        from .interop import to_pyvista

        return to_pyvista(self)

    def frame_table(self, region: str | None = None) -> pandas.DataFrame:
        """The frame curves (of the surface, or of ``region``) as a DataFrame, one row a frame
        (index: frame number from 1), vectors as ``<name>_x``..., units in ``.attrs``."""
        from .interop import frame_table

        return frame_table(self, region)


def lambda_weighted_mean(fields: Mapping[str, np.ndarray], name: str) -> float:
    """sum(Lambda x) / sum(Lambda) of the per-node field ``name`` over the nodes of
    ``fields`` (the paper's insert-average sigma*); 0 without tribological intensity."""
    lam = fields["tribological_intensity"]
    total = lam.sum()
    return float((lam * fields[name]).sum() / total) if total > 0 else 0.0


def differences(a, b, where: str = "result") -> list[str]:
    """The paths (``result.wear.archard.depth``) where ``a`` and ``b`` differ: dataclasses
    field by field, mappings key by key, arrays by shape, dtype kind and value (NaN equal)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [where]
        pairs = [(getattr(a, f.name), getattr(b, f.name), f.name) for f in dataclasses.fields(a)]
        return [d for x, y, name in pairs for d in differences(x, y, f"{where}.{name}")]
    if isinstance(a, Mapping):
        if not isinstance(b, Mapping) or list(a) != list(b):
            return [where]
        return [d for k in a for d in differences(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        nan = a.dtype.kind in "fc" and b.dtype.kind in "fc"
        same = a.dtype.kind == b.dtype.kind and np.array_equal(a, b, equal_nan=nan)
        return [] if same else [where]
    return [] if a == b or (a != a and b != b) else [where]  # NaN scalars equal


def _dataset(group: h5py.Group, name: str, data, units: str, **attrs) -> h5py.Dataset:
    data = np.asarray(data)
    big = data.size > 4096  # the history: compressed, losslessly
    opts = {"compression": "gzip", "shuffle": True} if big else {}
    ds = group.create_dataset(name, data=data, **opts)
    ds.attrs["units"] = units
    for k, v in attrs.items():
        ds.attrs[k] = v
    return ds


def _frame_attrs(result: WearResult, name: str, pairs: list[str]) -> dict:
    """What names the origin of a frame curve: the area estimator, the .dat's pairs."""
    if name in ("contact_area", "normal_force", "mean_pressure", "centre_of_pressure"):
        return {"estimator": result.options.area_estimator}
    if name.startswith("solver_"):
        return {"from": "ccx .dat contact totals", "pairs": json.dumps(pairs)}
    return {}


def _save(result: WearResult, path: Path, case: str, summary: dict | None) -> None:
    h, u = result.history, result.units
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w", track_order=True) as f:
        for key, value in {
            "wearpost_version": __version__, "schema": SCHEMA, "source": h.source,
            "case": case, "length_unit": u.length, "force_unit": u.force,
            "summary": json.dumps(summary or {}, allow_nan=False),
            "options": json.dumps(dataclasses.asdict(result.options)),
            "solver_pairs": json.dumps(list(result.solver_pairs)),
        }.items():  # fmt: skip
            f.attrs[key] = value
        s = f.create_group("surface", track_order=True)
        s.attrs["region_names"] = json.dumps(list(h.surface.region_names))
        _dataset(s, "node_ids", h.surface.node_ids, "1")
        _dataset(s, "coordinates", h.surface.coordinates, u.length)
        _dataset(s, "normals", h.surface.normals, "1")
        _per_face(s, "faces", h.surface.faces)
        names = json.dumps(list(h.surface.region_names))
        if h.surface.regions is not None:
            _per_face(s, "face_region", h.surface.regions, names=names)
            _dataset(s, "region", node_regions(h.surface), "1", names=names)
        hist = f.create_group("history", track_order=True)
        _dataset(hist, "pressure", h.pressure, u.pressure)
        _dataset(hist, "slip", h.slip, u.length, meaning="accumulated slip, global vectors")
        if h.shear is not None:
            _dataset(hist, "shear", h.shear, u.pressure, meaning="shear traction magnitude")
        fr = f.create_group("frames", track_order=True)
        _dataset(fr, "time", h.time, TIME_UNIT, meaning=TIME_MEANING)
        _dataset(fr, "step", h.step, "1")
        _frame_group(fr, result, result.frames, list(result.solver_pairs))
        fl = f.create_group("fields", track_order=True)
        for name, values in result.fields.items():
            _dataset(fl, name, values, result.units_of(name))
        w = f.create_group("wear", track_order=True)
        for name, r in result.wear.items():
            g = _law_group(w, name, r, result)
            _dataset(g, "depth", r.depth, u.length, cycles=result.options.cycles)
            _dataset(g, "depth_per_cycle", r.depth_per_cycle, u.length)
        for name, r in result.regions.items():
            g = f.create_group(f"regions/{name}", track_order=True)
            g.attrs["index"] = h.surface.region_names.index(name)
            g.attrs["faces"] = r.surface.n_faces
            g.attrs["mean_sigma_star"] = lambda_weighted_mean(r.fields, "sigma_star")
            g.attrs["mean_cross_shear"] = lambda_weighted_mean(r.fields, "cross_shear")
            _dataset(g, "nodes", r.nodes, "1")
            pairs = [p for p in result.solver_pairs if belongs_to(p, name)]
            _frame_group(g.create_group("frames", track_order=True), result, r.frames, pairs)
            laws = g.create_group("wear", track_order=True)
            for law, lr in r.wear.items():
                _law_group(laws, law, lr, result)


def _frame_group(group: h5py.Group, result: WearResult, frames: Mapping, pairs: list[str]):
    for name, values in frames.items():
        _dataset(group, name, values, result.units_of(name), **_frame_attrs(result, name, pairs))


def _per_face(group: h5py.Group, name: str, arrays: Mapping[str, np.ndarray], **attrs) -> None:
    """Per-face arrays: one dataset ``name`` (attr ``cell_type``) for one face type, else a
    group ``name/<cell_type>``."""
    if len(arrays) == 1:
        ((ftype, values),) = arrays.items()
        _dataset(group, name, values, "1", cell_type=ftype, **attrs)
        return
    g = group.create_group(name, track_order=True)
    for ftype, values in arrays.items():
        _dataset(g, ftype, values, "1", cell_type=ftype, **attrs)


def _law_group(parent: h5py.Group, name: str, r: LawResult, result: WearResult) -> h5py.Group:
    """A law's group: formula, constants (as text, and ``values``: exact, factors in m^2/N),
    cycles, volume, max depth, clipped nodes and units as attrs."""
    u = result.units
    constants = {k: np.asarray(v).tolist() for k, v in r.law.constants.items()}
    group = parent.create_group(name, track_order=True)
    for key, value in {
        "law": r.law.name, "kind": r.law.kind.name, "notes": r.law.notes,
        "formula": r.law.formula, "constants": json.dumps(r.law.describe_constants()),
        "values": json.dumps(constants), "cycles": result.options.cycles, "volume": r.volume,
        "max_depth": r.max_depth, "nodes_clipped": r.nodes_clipped,
        "units": json.dumps({"depth": u.length, "volume": f"{u.length}^3"}),
    }.items():  # fmt: skip
        group.attrs[key] = value
    return group


def load(path: str | os.PathLike[str]) -> WearResult:
    """The :class:`WearResult` a ``wearpost run`` ``.h5`` file holds (equal to what
    ``analyze`` returned); a file that is not one is a WearpostError naming it."""
    with _open(path) as f:
        try:
            return _read(f, Path(path))
        except KeyError as err:
            raise WearpostError(f"not a wearpost .h5 file: {err.args[0]}", path) from None


def load_summary(path: str | os.PathLike[str]) -> dict:
    """The run's summary (summary.json's dict) that a ``.h5`` file keeps; its ``case``."""
    with _open(path) as f:
        try:
            return json.loads(f.attrs["summary"])
        except (KeyError, ValueError):
            raise WearpostError("not a wearpost .h5 file: no summary", path) from None


def _open(path: str | os.PathLike[str]) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except FileNotFoundError:
        raise WearpostError("no such file", path) from None
    except OSError:
        raise WearpostError("not an HDF5 file (give the .h5 of wearpost run)", path) from None


def _read(f: h5py.File, path: Path) -> WearResult:
    if f.attrs.get("schema", 1) < SCHEMA or "history" not in f:
        raise WearpostError(
            "written by an older wearpost: it holds no contact history (run it again)", path
        )
    units = Units(str(f.attrs["length_unit"]), str(f.attrs["force_unit"]))
    s = f["surface"]
    names = tuple(json.loads(s.attrs["region_names"]))
    surface = Surface(
        s["node_ids"][()], s["coordinates"][()], _read_per_face(s["faces"]),
        _read_per_face(s["face_region"]) if "face_region" in s else None, names,
    )  # fmt: skip
    h, fr = f["history"], f["frames"]
    history = ContactHistory(
        surface, fr["time"][()], fr["step"][()], h["pressure"][()], h["slip"][()], units,
        str(f.attrs["source"]), h["shear"][()] if "shear" in h else None,
    )  # fmt: skip
    frames = {k: ds[()] for k, ds in fr.items() if k not in ("time", "step")}
    cyc = np.flatnonzero(frames["in_cycle"])
    fields = {k: ds[()] for k, ds in f["fields"].items()}
    wear = {
        name: _read_law(g, g["depth_per_cycle"][()], g["depth"][()])
        for name, g in f["wear"].items()
    }
    regions = {}
    for name, g in f.get("regions", {}).items():
        part, nodes = region_surface(surface, int(g.attrs["index"]))
        regions[name] = RegionResult(
            surface=part, nodes=nodes, fields={k: v[nodes] for k, v in fields.items()},
            frames={k: ds[()] for k, ds in g["frames"].items()},
            wear={law: _read_law(lg, wear[law].depth_per_cycle[nodes], wear[law].depth[nodes])
                  for law, lg in g["wear"].items()},
        )  # fmt: skip
    return WearResult(
        history, Cycle(int(cyc[0]), int(cyc[-1])), _options(json.loads(f.attrs["options"])),
        fields, frames, wear, regions, tuple(json.loads(f.attrs["solver_pairs"])),
    )  # fmt: skip


def _read_per_face(node: h5py.Group | h5py.Dataset) -> dict[str, np.ndarray]:
    parts = [node] if isinstance(node, h5py.Dataset) else list(node.values())
    return {str(ds.attrs["cell_type"]): ds[()] for ds in parts}


def _read_law(g: h5py.Group, depth_per_cycle: np.ndarray, depth: np.ndarray) -> LawResult:
    values = {
        k: np.asarray(v, dtype=np.float64) if isinstance(v, list) else float(v)
        for k, v in json.loads(g.attrs["values"]).items()
    }
    law = Law(str(g.attrs["law"]), kind(str(g.attrs["kind"])), values, str(g.attrs["notes"]))
    return LawResult(
        law, depth_per_cycle, depth, float(g.attrs["volume"]), float(g.attrs["max_depth"]),
        int(g.attrs["nodes_clipped"]),
    )  # fmt: skip


def _options(saved: dict) -> Options:
    """Options from their JSON: the tuple fields back to tuples."""
    tuples = {f.name for f in dataclasses.fields(Options) if "tuple" in str(f.type)}
    return Options(**{k: tuple(v) if k in tuples and v is not None else v
                      for k, v in saved.items()})  # fmt: skip
