"""Run configuration: which laws with which constants, analysis options, how to read input.

A TOML file (``wearpost run --config case.toml``)::

    preset = "paper"                     # start from a named set of laws (optional)
    laws_only = ["archard", "my_cs"]     # run only these (optional)

    [input]                              # how to read the solver file (optional): the
                                         # readers' options (readers.options)
    units = "mm-N"
    surface = "deck.inp:BEARING"         # or a .fil slave surface name; a list: regions
    field_map = "CPRESS=p,slip=s"        # VTK point-data names (see README)
    split = "x"                          # regions x- and x+ (instead of several surfaces)
    region_field = "compartment"         # VTK: regions by a point-data label array

    [options]                            # analysis options, as on the command line
    cycles = 5e6
    steps = "2-37"
    ml_axis = "x"

    [loop]                               # `wearpost batch` of decks: a wear loop a case
    updates = 5                          # (wearpost iterate's options)
    cycles_per_update = 1e6
    surface = "BEARING"                  # the deck's bearing *SURFACE
    ccx = "ccx"                          # optional, as ccx_timeout [s]

    [laws.archard]                       # a preset law: override constants
    k = "2.814e-7 mm^3/(N m)"

    [laws.my_cs]                         # a new law: kind + all constants
    kind = "cs_power"
    k_0 = "1.2e-6 mm^3/(N m)"
    m = 0.6

Wear factors are text with their unit; a bare number is refused. Without a preset and
without laws, the paper preset is used; with laws and no preset, just those laws.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, fields, replace
from os import PathLike
from pathlib import Path

import tomli_w

from .analysis import Options
from .contact import AREA_ESTIMATORS
from .cycle import parse_steps, parse_time_window
from .errors import WearpostError
from .kernel import ORIENTATION_RULES, PRESSURE_RULES, SIGMA_MEASURES
from .laws import Law, make_law, preset
from .readers import Option
from .readers import options as input_options

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_TOP_KEYS = {"preset", "laws_only", "input", "options", "laws", "loop"}
_LOOP_KEYS = {"updates": int, "cycles_per_update": float, "surface": str, "ccx": str,
              "ccx_timeout": float}  # fmt: skip


def parse_axis(value) -> tuple[float, float, float]:
    """``"x"``, ``"1,0,0"`` or ``[1, 0, 0]`` -> a 3-vector."""
    if isinstance(value, str) and value.lower() in _AXES:
        return _AXES[value.lower()]
    try:
        parts = value.split(",") if isinstance(value, str) else value
        vec = tuple(float(v) for v in parts)
    except (TypeError, ValueError):
        vec = ()
    if len(vec) != 3:
        raise WearpostError(f"ml_axis {value!r}: give x, y, z or three numbers like 1,0,0")
    if not any(vec):
        raise WearpostError(f"ml_axis {value!r} is the zero vector: give a direction")
    return vec


def _option(name: str, value):
    """An ``[options]`` value (TOML or command-line text) as :class:`Options` holds it."""
    if value is None:
        return None
    if name == "steps":
        return parse_steps(value) if isinstance(value, str) else [int(v) for v in value]
    if name == "time_window":
        return parse_time_window(value) if isinstance(value, str) else tuple(map(float, value))
    if name == "ml_axis":
        return parse_axis(value)
    if name in _CHOICES:
        if value not in _CHOICES[name]:
            raise WearpostError(f"{name} {value!r}: give one of {', '.join(_CHOICES[name])}")
        return str(value)
    if name == "subdivisions":
        return int(value)
    return float(value)


def _input(table: Mapping, known: Mapping[str, Option]) -> dict:
    """An ``[input]`` table checked against the ``known`` options (:func:`readers.options`):
    each value parsed by its option, a repeatable one's one value (text) or a list of two or
    more (none: not given); at most one way to make the regions (``split``, several
    surfaces, a reader's ``region_field``)."""
    bad = set(table) - set(known)
    if bad:
        raise WearpostError(
            f"unknown [input] key {', '.join(sorted(bad))} (known: {', '.join(sorted(known))})"
        )
    out = {}
    for name, value in table.items():
        option = known[name]
        if option.multiple and not isinstance(value, str):
            values = [option.parse(v) for v in value]
            if values:
                out[name] = values[0] if len(values) == 1 else values
        else:
            out[name] = option.parse(value)
    # the options given that make regions, one that makes them by itself (not by several
    # values) first
    makers = sorted(
        (o for n, o in known.items() if n in out and o.regions
         and not (o.multiple and isinstance(out[n], str))),
        key=lambda o: o.multiple,
    )  # fmt: skip
    if len(makers) > 1:
        other = f"several {makers[1].name}s" if makers[1].multiple else makers[1].name
        raise WearpostError(f"{makers[0].name} makes the regions: give it without {other}")
    return out


def _loop(table: dict) -> dict:
    """A ``[loop]`` table with its values checked and typed (see :data:`_LOOP_KEYS`)."""
    bad = set(table) - set(_LOOP_KEYS)
    if bad:
        raise WearpostError(
            f"unknown [loop] key {', '.join(sorted(bad))} (known: {', '.join(_LOOP_KEYS)})"
        )
    out = {k: _LOOP_KEYS[k](v) for k, v in table.items()}
    if "updates" in out and not (out["updates"] == float(table["updates"]) and out["updates"] >= 1):
        raise WearpostError(f"[loop] updates must be a whole number >= 1, not {table['updates']}")
    for key in ("cycles_per_update", "ccx_timeout"):
        if key in out and not (math.isfinite(out[key]) and out[key] > 0):
            raise WearpostError(f"[loop] {key} must be finite and > 0, not {out[key]}")
    return out


_OPTION_NAMES = tuple(f.name for f in fields(Options))
_CHOICES = {
    "pressure_rule": PRESSURE_RULES,
    "orientation": ORIENTATION_RULES,
    "sigma_measure": SIGMA_MEASURES,
    "area_estimator": AREA_ESTIMATORS,
}


@dataclass(frozen=True)
class Config:
    """Laws, options and input settings of a run (see the module docstring)."""

    laws: dict[str, Law] = field(default_factory=lambda: preset("paper"))
    options: Options = field(default_factory=Options)
    input: dict[str, str] = field(default_factory=dict)  # readers.options(): format, ...
    loop: dict = field(default_factory=dict)  # a deck case's wear loop: updates, ...
    source: str = ""  # the file it came from, for messages

    def updated(self, table: Mapping, where: str | None = None) -> Config:
        """This config with a TOML-style ``table`` applied on top (a case's overrides);
        ``where`` names the table's origin in messages [default: this config's file]."""
        where = where or self.source or None
        unknown = set(table) - _TOP_KEYS
        if unknown:
            raise WearpostError(
                f"unknown config key {', '.join(sorted(unknown))} "
                f"(known: {', '.join(sorted(_TOP_KEYS))})",
                where,
            )
        try:
            laws = preset(table["preset"]) if "preset" in table else dict(self.laws)
            for name, values in table.get("laws", {}).items():
                values = dict(values)
                base = laws.get(name)
                kind = values.pop("kind", base.kind.name if base else name)
                if base is not None and base.kind.name != kind:
                    base = None
                laws[name] = make_law(name, kind, values, base)
            if "laws_only" in table:
                missing = [n for n in table["laws_only"] if n not in laws]
                if missing:
                    raise WearpostError(
                        f"laws_only names unknown law {', '.join(missing)} "
                        f"(known: {', '.join(laws)})"
                    )
                laws = {n: laws[n] for n in table["laws_only"]}
                if not laws:
                    raise WearpostError("laws_only is empty: no wear laws to compute")
            opts = dict(table.get("options", {}))
            bad = set(opts) - set(_OPTION_NAMES)
            if bad:
                raise WearpostError(
                    f"unknown option {', '.join(sorted(bad))} (known: {', '.join(_OPTION_NAMES)})"
                )
            options = replace(self.options, **{k: _option(k, v) for k, v in opts.items()})
            inp = _input({**self.input, **table.get("input", {})}, input_options())
            loop = _loop({**self.loop, **table.get("loop", {})})
        except WearpostError as err:
            raise err.located(where) from None
        except (TypeError, ValueError, AttributeError) as err:
            raise WearpostError(f"bad config value: {err}", where) from None
        return Config(laws, options, inp, loop, self.source)

    def to_dict(self) -> dict:
        """The config as TOML-ready data (factors as text in mm^3/(N m)); loading it again
        gives the same config."""
        opts = {}
        for name in _OPTION_NAMES:
            v = getattr(self.options, name)
            if v is not None:
                opts[name] = list(v) if isinstance(v, tuple) else v
        laws = {
            name: {"kind": law.kind.name, **law.describe_constants()}
            for name, law in self.laws.items()
        }
        loop = {"loop": dict(self.loop)} if self.loop else {}  # a run's config has none
        return {"input": dict(self.input), "options": opts, "laws": laws, **loop}


def read_toml(path: str | PathLike[str], what: str, keys: Collection[str]) -> dict:
    """The tables of the TOML file ``path`` (a ``what``: "config file", ...), whose top-level
    keys must be among ``keys``; a missing file, bad TOML or unknown key is a WearpostError."""
    path = Path(path)
    try:
        table = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise WearpostError(f"no such {what}", path) from None
    except tomllib.TOMLDecodeError as err:
        raise WearpostError(f"not valid TOML: {err}", path) from None
    unknown = set(table) - set(keys)
    if unknown:
        raise WearpostError(
            f"unknown key {', '.join(sorted(unknown))} (known: {', '.join(sorted(keys))})", path
        )
    return table


def load(path: str | PathLike[str]) -> Config:
    """A config from a TOML file."""
    table = read_toml(path, "config file", _TOP_KEYS)
    own_laws = "laws" in table and "preset" not in table  # a file's own laws replace the paper's
    return Config(laws={} if own_laws else preset("paper"), source=str(path)).updated(table)


def dumps(config: Config | Mapping) -> str:
    """TOML text of a config (or of its :meth:`Config.to_dict`)."""
    data = config.to_dict() if isinstance(config, Config) else config
    return tomli_w.dumps({k: v for k, v in data.items() if v})
