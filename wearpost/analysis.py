"""The pipeline in one call: ContactHistory -> cycle -> kernel -> laws -> quadrature, contact."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from . import contact, quadrature, regions
from .cycle import select_cycle
from .errors import WearpostError
from .kernel import crossing_fields
from .laws import Law, preset
from .model import ContactHistory
from .readers import dat
from .results import LawResult, Options, RegionResult, WearResult

#: default slip tolerance per increment: 0.1 micrometre, in metres
SLIP_TOL_M = 1e-7


def _frame_curves(
    quad: quadrature.SurfaceQuadrature, pressure: np.ndarray, opts: Options,
    rim: np.ndarray | None,
) -> dict[str, np.ndarray]:  # fmt: skip
    """Contact area, force, pressures and centre of pressure of each frame on ``quad``;
    ``rim``: the rim estimator's edge field at its nodes (None for the other estimators)."""
    return contact.frame_contact(
        quad, pressure, opts.area_threshold, opts.subdivisions, opts.area_estimator, rim
    )


def _solver_totals(history: ContactHistory) -> list[dat.ContactTotals]:
    """The ccx .dat contact totals beside the history's .frd at its frames, per pair; none
    without such a file, a one-line warning when they cannot be matched to the frames."""
    path = dat.beside(history.source) if history.source else None
    if path is None:
        return []
    try:
        return dat.frame_totals(path, history.time)
    except WearpostError as err:
        warnings.warn(str(err), stacklevel=3)
        return []


def _law_result(
    law: Law, h: np.ndarray, cycles: float, fields: Mapping[str, np.ndarray],
    quad: quadrature.SurfaceQuadrature,
) -> LawResult:  # fmt: skip
    """A law's result from its depth per cycle ``h`` at the nodes of ``quad`` [length]."""
    depth = cycles * h
    return LawResult(
        law=law,
        depth_per_cycle=h,
        depth=depth,
        volume=float(quadrature.integrate(quad, depth)),
        max_depth=float(depth.max()),
        nodes_clipped=law.nodes_clipped(fields) or 0,
    )


def _regions(
    history: ContactHistory, p: np.ndarray, fields: dict[str, np.ndarray],
    wear: dict[str, LawResult], opts: Options, rim: np.ndarray | None,
) -> dict[str, RegionResult]:  # fmt: skip
    """Every region of the surface: its faces' integrals, the union's values at its nodes.
    ``p`` is the cycle's pressure (baseline first); a region never in contact is an error.

    The frame curves are the integrals over the region's faces of the fields of the whole
    surface: the ``rim`` estimator's contact edge is reconstructed once on the union
    (``rim``), so a contact patch that crosses a region border is not cut there, and the
    regions' areas, forces and moments add up to the total's.
    """
    out = {}
    for index, name in enumerate(history.surface.region_names):
        surface, nodes = regions.region_surface(history.surface, index)
        if not (p[:, nodes] > 0).any():
            raise WearpostError(
                f"region {name} is not in contact in the cycle (no pressure on its "
                f"{nodes.size} nodes)",
                history.source,
            )
        quad = quadrature.SurfaceQuadrature(surface)
        at = {k: v[nodes] for k, v in fields.items()}
        out[name] = RegionResult(
            surface=surface,
            nodes=nodes,
            fields=at,
            frames=_frame_curves(
                quad, history.pressure[:, nodes], opts, None if rim is None else rim[:, nodes]
            ),
            wear={
                law: _law_result(r.law, r.depth_per_cycle[nodes], opts.cycles, at, quad)
                for law, r in wear.items()
            },
        )
    return out


def analyze(
    history: ContactHistory,
    laws: Mapping[str, Law] | Sequence[Law] | None = None,
    options: Options | None = None,
    **overrides,
) -> WearResult:
    """Wear of one contact history. ``laws``: default the paper preset; ``options`` or keyword
    overrides of its fields (``cycles=5e6``, ``steps=[2]``, ...). The result's options hold
    the slip tolerance used: the default 0.1 micrometre in the model's length unit."""
    opts = replace(options or Options(), **overrides)
    if laws is None:
        laws = preset("paper")
    laws = dict(laws) if isinstance(laws, Mapping) else {law.name: law for law in laws}
    if not 0 < opts.cycles < math.inf:
        raise WearpostError(f"cycles must be positive and finite, got {opts.cycles}")
    cycle = select_cycle(history, opts.steps, opts.time_window)
    p, s = cycle.stack(history)
    for name in ("slip_tol", "p_min"):
        value = getattr(opts, name)
        if value is not None and not 0 <= value < math.inf:
            raise WearpostError(f"--{name.replace('_', '-')} must be >= 0 and finite, got {value}")
    if opts.slip_tol is None:  # the default, recorded in the result as the value used
        default = SLIP_TOL_M / history.units.metres
        opts = replace(opts, slip_tol=float(f"{default:.12g}"))  # 1e-4 mm, not 9.99...e-05
    surface = history.surface
    fields = crossing_fields(
        p, s, surface.normals, np.asarray(opts.ml_axis, dtype=float),
        opts.pressure_rule, opts.orientation, opts.slip_tol, opts.p_min,
        None if history.shear is None else cycle.rows(history.shear), history.source or None,
        opts.sigma_measure, cycle.rows(history.time),
    )  # fmt: skip
    fields["max_pressure"] = np.clip(p[1:], 0.0, None).max(axis=0)
    quad = quadrature.SurfaceQuadrature(surface)
    rim = None
    if opts.area_estimator == "rim":
        rim = contact.rim_field(quad, history.pressure, opts.area_threshold)
    frames = _frame_curves(quad, history.pressure, opts, rim)
    frames["in_cycle"] = np.zeros(history.n_frames, dtype=bool)
    frames["in_cycle"][cycle.frames] = True
    pairs = _solver_totals(history)
    if pairs:
        frames.update(dat.solver_frames(pairs))
    wear = {
        name: _law_result(law, law.depth(fields, history.units), opts.cycles, fields, quad)
        for name, law in laws.items()
    }
    by_region = _regions(history, p, fields, wear, opts, rim)
    for name, region in by_region.items():  # a compartment = the .dat pairs of its slave
        own = [pair for pair in pairs if dat.belongs_to(pair.name, name)]
        if own:
            region.frames.update(dat.solver_frames(own))
    names = tuple(pair.name for pair in pairs)
    return WearResult(history, cycle, opts, fields, frames, wear, by_region, names)
