"""Wear constants from measured wear tests (docs/method.md section 6).

Each test c (pin-on-cylinder, knee simulator, ...) is an FE contact history with a measured
volume V_c after N_c test cycles. A law's predicted volume is
V_c(theta) = N_c integral(h(theta)) dA, and its free constants theta are fitted by least
squares on sum_c ((V_c(theta) - V_c) / u_c)^2 (u_c the test's uncertainty, default 1 in the
model's volume unit: the plain least squares of docs/method.md section 6, so Archard's
k = sum(I0 V) / sum(I0^2)).
Constants the depth is proportional to (``LawKind.linear``: k, k_n, k_m, k_0, ...) are solved
in closed form; the others (A, B of sigma_exp, the exponent m of cs_power) by scipy's
nonlinear least squares around them (variable projection). With as many tests as free
constants the fit is exact.

The plan is a TOML file (``wearpost calibrate plan.toml``)::

    config = "wear.toml"          # optional: laws, options and input to start from
    [[test]]
    name = "POC"
    file = "pop/pop_recip.frd"    # relative to the plan
    volume = "0.44 mm^3"
    cycles = 6e4
    sliding_scale = 151.3         # optional: one test cycle = this many modelled histories
    uncertainty = "0.05 mm^3"     # optional
    [test.options]                # optional per-test overrides, as in a config
    [fit.archard]
    tests = ["POC"]               # optional: fit on these tests only (default: all)
    [fit.sigma_exp]
    free = ["A", "B"]             # optional: the constants to fit (default: LawKind.fit)

Without ``[fit]`` tables every law of the config with fittable constants is fitted.

``sliding_scale`` (default 1) is for a history that models part of a test cycle: a steady
stretch of unidirectional sliding standing for a whole revolution (sample_outputs/paper:
181.6 mm of sliding per revolution over a 1.2 mm stretch, 151.3). Each test cycle counts as
that many repetitions of the history, so its Lambda and sliding scale by it while sigma*,
which does not depend on the scale of Lambda, stays the one of the stretch.

A fitted constant with a sign no UHMWPE data supports (a negative wear factor such as
k_m < 0, "more crossing, less wear", or a negative sigma* exponent B) gets a one-line
warning naming the law and the constant (:func:`wrong_signs`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from . import quadrature
from .analysis import WearResult, analyze
from .case import read_case
from .config import Config, dumps, load, read_toml
from .errors import WearpostError
from .laws import Law, make_law
from .units import Units, parse_volume


@dataclass(frozen=True, eq=False)
class WearTest:
    """A measured test: its analysed contact history, the surface's nodal quadrature weights
    [length^2] and the measured volume [length^3] after ``cycles``."""

    name: str
    result: WearResult
    weights: np.ndarray
    volume: float
    cycles: float
    uncertainty: float | None = None
    sliding_scale: float = 1.0  # modelled histories per test cycle

    def predict(self, law: Law) -> float:
        """The volume ``law`` predicts for this test [length^3]."""
        h = law.depth(self.result.fields, self.result.history.units)
        return self.cycles * self.sliding_scale * float(h @ self.weights)


@dataclass(frozen=True)
class Fit:
    """A fitted law: its constants, the tests it used and each test's predicted volume."""

    law: Law
    free: tuple[str, ...]
    tests: tuple[str, ...]
    predicted: dict[str, float]  # by test name, every test of the plan [length^3]
    measured: dict[str, float]
    converged: bool = True

    @property
    def residuals(self) -> dict[str, float]:
        return {n: self.predicted[n] - self.measured[n] for n in self.predicted}


def _with(law: Law, values: Mapping[str, float]) -> Law:
    return law.with_constants(**{k: float(v) for k, v in values.items()})


def fit_law(
    law: Law, tests: Sequence[WearTest], free: Sequence[str] | None = None
) -> tuple[Law, bool]:
    """``law`` with its ``free`` constants (default ``law.kind.fit``) fitted to ``tests``, and
    whether the nonlinear solver converged."""
    free = tuple(free if free is not None else law.kind.fit)
    if not free:
        raise WearpostError(f"law {law.name} ({law.kind.name}) has no constants to fit")
    for name in free:
        const = law.kind.constant(name)
        if const.type == "table":
            raise WearpostError(f"law {law.name}: a table constant ({name}) cannot be fitted")
    if len(tests) < len(free):
        raise WearpostError(
            f"law {law.name}: {len(free)} free constants ({', '.join(free)}) need at least "
            f"{len(free)} tests, got {len(tests)}"
        )
    lin = [c for c in free if c in law.kind.linear]
    nonlin = [c for c in free if c not in law.kind.linear]
    measured = np.array([t.volume for t in tests])
    weight = np.array([1.0 / t.uncertainty if t.uncertainty else 1.0 for t in tests])

    def solve_linear(trial: Law) -> tuple[Law, np.ndarray]:
        """Best linear constants for the other values of ``trial``; its residuals."""
        if lin:
            zero = _with(trial, dict.fromkeys(lin, 0.0))
            v0 = np.array([t.predict(zero) for t in tests])
            cols = [np.array([t.predict(_with(zero, {c: 1.0})) for t in tests]) - v0 for c in lin]
            g = np.stack(cols, axis=1) * weight[:, None]
            theta, *_ = np.linalg.lstsq(g, (measured - v0) * weight, rcond=None)
            trial = _with(trial, dict(zip(lin, theta, strict=True)))
        predicted = np.array([t.predict(trial) for t in tests])
        return trial, (predicted - measured) * weight

    converged = True
    if nonlin:
        lo, hi = np.array([law.kind.constant(c).bounds for c in nonlin]).T
        x0 = np.clip([float(law.constants[c]) for c in nonlin], lo, hi)

        def residual(x):
            return solve_linear(_with(law, dict(zip(nonlin, x, strict=True))))[1]

        sol = least_squares(residual, x0, bounds=(lo, hi), x_scale="jac", ftol=1e-15,
                            xtol=1e-15, gtol=1e-15, max_nfev=2000)  # fmt: skip
        converged = bool(sol.success)
        law = _with(law, dict(zip(nonlin, sol.x, strict=True)))
    return solve_linear(law)[0], converged


@dataclass(frozen=True)
class Calibration:
    """Every fit of a plan, with the tests' measured and predicted volumes."""

    plan: str
    tests: list[WearTest]
    fits: dict[str, Fit]
    config: Config

    def preset(self) -> Config:
        """A config with just the fitted laws (``wearpost run --config`` takes its TOML)."""
        return replace(self.config, laws={n: f.law for n, f in self.fits.items()})

    def to_dict(self) -> dict:
        u = self.tests[0].result.history.units
        return {
            "plan": self.plan,
            "volume_unit": f"{u.length}^3",
            "tests": {
                t.name: {
                    "file": t.result.history.source,
                    "volume": t.volume,
                    "cycles": t.cycles,
                    "sliding_scale": t.sliding_scale,
                }
                for t in self.tests
            },
            "fits": {
                n: {
                    "kind": f.law.kind.name,
                    "free": list(f.free),
                    "tests": list(f.tests),
                    "constants": f.law.describe_constants(),
                    "predicted": f.predicted,
                    "residuals": f.residuals,
                    "converged": f.converged,
                }
                for n, f in self.fits.items()
            },
        }


def _plan_tests(plan: Mapping, where: Path, config: Config, progress) -> list[WearTest]:
    entries = plan.get("test", [])
    if not entries:
        raise WearpostError("no [[test]] tables", where)
    tests: list[WearTest] = []
    for i, entry in enumerate(entries, 1):
        entry = dict(entry)
        name = str(entry.pop("name", f"test{i}"))
        try:
            if name in (t.name for t in tests):
                raise WearpostError(f"two tests are named {name!r}")
            for key in ("file", "volume", "cycles"):
                if key not in entry:
                    raise WearpostError(f"no {key!r}")
            file = where.parent / entry.pop("file")
            cycles = float(entry.pop("cycles"))
            if not cycles > 0:
                raise WearpostError("cycles must be positive")
            scale = float(entry.pop("sliding_scale", 1.0))
            if not 0 < scale < np.inf:
                raise WearpostError("sliding_scale must be positive and finite")
            volume, uncertainty = entry.pop("volume"), entry.pop("uncertainty", None)
            cfg = config.updated(entry, where=f"{where} test {name}")
            units = Units.parse(cfg.input.get("units", "mm-N"))
            volume = parse_volume(volume, units)
            if uncertainty is not None:
                uncertainty = parse_volume(uncertainty, units)
                if not uncertainty > 0:
                    raise WearpostError("uncertainty must be positive")
        except WearpostError as err:
            raise err.located(where, f"test {name}") from None
        except (TypeError, ValueError) as err:
            raise WearpostError(f"test {name}: {err}", where) from None
        history = read_case(file, cfg)
        result = analyze(history, {}, replace(cfg.options, cycles=cycles * scale))
        weights = quadrature.SurfaceQuadrature(history.surface).nodal_weights
        tests.append(WearTest(name, result, weights, volume, cycles, uncertainty, scale))
        if progress is not None:
            progress(name)
    if len({t.result.history.units for t in tests}) > 1:
        raise WearpostError("all tests must use the same model units", where)
    return tests


#: what a negative value of a constant means, for the warning (sigma_linear's and
#: cs_linear's k_m, sigma_exp's B; any other wear factor: _NEGATIVE)
_WRONG_SIGN = dict.fromkeys(("k_m", "B"), "more crossing, less wear, which no UHMWPE data supports")
_NEGATIVE = "a negative wear factor, which no UHMWPE data supports"


def wrong_signs(law: Law, free: Sequence[str]) -> list[str]:
    """The constants among ``free`` that ``law`` has below zero although no UHMWPE data
    supports that sign: any wear factor (k, k_n, k_m, k_0, ...) and sigma_exp's B."""
    return [
        c for c in free
        if (law.kind.constant(c).type == "factor" or (law.kind.name, c) == ("sigma_exp", "B"))
        and float(law.constants[c]) < 0
    ]  # fmt: skip


def calibrate(plan_path: str | PathLike[str], progress=None) -> Calibration:
    """Analyse every test of the plan and fit its laws (see the module docstring)."""
    where = Path(plan_path)
    plan = read_toml(where, "calibration plan", ("config", "test", "fit"))
    config = load(where.parent / plan["config"]) if "config" in plan else Config()
    tests = _plan_tests(plan, where, config, progress)
    by_name = {t.name: t for t in tests}
    fit_tables = plan.get("fit") or {n: {} for n, law in config.laws.items() if law.kind.fit}
    fits = {}
    for name, table in fit_tables.items():
        table = dict(table)
        names = table.pop("tests", list(by_name))
        free = table.pop("free", None)
        kind = table.pop("kind", None)
        missing = [n for n in names if n not in by_name]
        if missing:
            raise WearpostError(
                f"fit {name}: unknown test {', '.join(missing)} (tests: {', '.join(by_name)})",
                where,
            )
        base = config.laws.get(name)
        if base is None or (kind and kind != base.kind.name):
            if kind is None:
                raise WearpostError(f"fit {name}: not a law of the config; give its kind", where)
            base = None
        try:
            law = make_law(name, kind or base.kind.name, table, base)
            free = tuple(free if free is not None else law.kind.fit)
            fitted, converged = fit_law(law, [by_name[n] for n in names], free)
        except WearpostError as err:
            raise err.located(where, f"fit {name}") from None
        for const in wrong_signs(fitted, free):
            value, meaning = fitted.describe_constants()[const], _WRONG_SIGN.get(const, _NEGATIVE)
            value = f"{value:.4g}" if isinstance(value, float) else value
            warnings.warn(
                f"{where}: the fitted {name} has {const} = {value} < 0: {meaning}", stacklevel=2
            )
        for t in tests:
            negative = int((fitted.depth(t.result.fields, t.result.history.units) < 0).sum())
            if negative:
                warnings.warn(
                    f"{where}: the fitted {name} gives negative wear at {negative} nodes of "
                    f"test {t.name}",
                    stacklevel=2,
                )
        fits[name] = Fit(
            fitted, free, tuple(names), {t.name: t.predict(fitted) for t in tests},
            {t.name: t.volume for t in tests}, converged,
        )  # fmt: skip
    return Calibration(str(where), tests, fits, config)


#: the options that change the per-node fields, so the constants hold only with them
FIELD_OPTIONS = ("ml_axis", "pressure_rule", "orientation", "sigma_measure", "slip_tol", "p_min")


def preset_toml(calibration: Calibration) -> str:
    """The fitted laws as a config file, with a header saying where they came from."""
    header = (
        f"# wear constants fitted by `wearpost calibrate {calibration.plan}`\n"
        f"# tests: {', '.join(t.name for t in calibration.tests)}\n"
    )
    data = calibration.preset().to_dict()
    used = calibration.tests[0].result.options  # the values the fitted fields were made with
    options = {k: getattr(used, k) for k in FIELD_OPTIONS}
    options = {k: list(v) if isinstance(v, tuple) else v for k, v in options.items()}
    return header + dumps({"options": options, "laws": data["laws"]})
