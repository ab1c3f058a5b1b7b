"""The command line's shared options (click), and the run config they make: the readers'
``[input]`` options from the registry, the analysis options, --config/--preset/--law/--set."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import click
from click.core import ParameterSource

from .analysis import Options
from .config import Config, load
from .errors import WearpostError
from .laws import Law, law_named, parse_constant
from .readers import Option as InputOption
from .readers import options as registry_options
from .terminal import warn


def _input_options() -> dict[str, InputOption]:
    """The ``[input]`` options of the registered readers (:func:`readers.options`); a
    plugin's warnings (loaded now, before any command runs) each one line on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = registry_options()
    for warning in caught:
        warn(warning.message)
    return found


#: how to read the solver file: wearpost's own options and the readers' (``--NAME``)
INPUT_OPTIONS = _input_options()


#: what a repeatable option that makes regions says on top of its readers' help
_REPEAT = (
    "Repeat it for regions (e.g. medial and lateral): each is a region, their union the total."
)


def input_options(info: bool = False):
    """A click option for each ``[input]`` option (only those ``info`` takes, for ``info``)."""

    def decorate(fn):
        for o in reversed(INPUT_OPTIONS.values()):
            if o.info or not info:
                fn = click.option(
                    f"--{o.name.replace('_', '-')}", o.name, default=o.default,
                    type=click.Choice(o.choices, case_sensitive=False) if o.choices else None,
                    multiple=o.multiple, metavar=o.metavar, show_default=o.default is not None,
                    help=f"{o.help} {_REPEAT}" if o.multiple and o.regions else o.help,
                )(fn)  # fmt: skip
        return fn

    return decorate


def build_laws(
    laws: dict[str, Law], names: tuple[str, ...], settings: tuple[str, ...]
) -> dict[str, Law]:
    """``laws`` (or the ``names`` among them: a law kind with defaults by its name too) with
    ``LAW.CONST=VALUE [UNIT]`` set."""
    laws = dict(laws)
    for name in names:
        laws[name] = law_named(name, laws)
    for text in settings:
        key, sep, value = text.partition("=")
        law_name, dot, const = key.strip().partition(".")
        if not sep or not dot or law_name not in laws:
            raise WearpostError(f"--set {text!r}: give LAW.CONSTANT=VALUE [UNIT]")
        if names and law_name not in names:
            raise WearpostError(
                f"--set {text!r}: law {law_name} is not run (--law {','.join(names)})"
            )
        law = laws[law_name]
        number = parse_constant(law_name, law.kind.constant(const), value.strip())
        laws[law_name] = law.with_constants(**{const: number})
    return {n: laws[n] for n in (names or laws)}


#: command-line parameters that override a config's [options] when given (and [input]'s)
OPTION_PARAMS = (
    "cycles", "steps", "time_window", "ml_axis", "pressure_rule", "orientation",
    "sigma_measure", "slip_tol", "p_min", "area_threshold", "area_estimator",
)  # fmt: skip


def config_from_command_line(ctx: click.Context, config_file: Path | None) -> Config:
    """The ``--config`` file (or the defaults) with the options given on the command line
    on top, then ``--law`` and ``--set``."""

    def given(name: str) -> bool:
        return ctx.get_parameter_source(name) == ParameterSource.COMMANDLINE

    table: dict = {
        "options": {n: ctx.params[n] for n in OPTION_PARAMS if given(n)},
        "input": {n: ctx.params[n] for n in INPUT_OPTIONS if given(n)},
    }
    if given("preset_name"):
        table["preset"] = ctx.params["preset_name"]
    base = load(config_file) if config_file is not None else Config()
    config = base.updated(table, where="command line")
    laws = build_laws(config.laws, ctx.params.get("law_names", ()), ctx.params.get("settings", ()))
    return dataclasses.replace(config, laws=laws)


_DEFAULTS = Options()


def file_option(*decls: str, help: str):
    """An optional file-path option (no folders), default None."""
    return click.option(
        *decls, type=click.Path(dir_okay=False, path_type=Path), default=None, help=help
    )


def folder_option(help: str, required: bool = False):
    """``-o/--output``: the folder a command writes to."""
    return click.option(
        "-o", "--output", type=click.Path(file_okay=False, path_type=Path), default=None,
        required=required, help=help,
    )  # fmt: skip


def default_option(*decls: str, field: str, **kwargs):
    """A click option whose default is the analysis default of ``Options.<field>``."""
    return click.option(*decls, default=getattr(_DEFAULTS, field), show_default=True, **kwargs)


def config_options(fn):
    """--config, --preset, --law and --set: which laws with which constants."""
    for option in reversed((
        click.option(
            "--config", "config_file", type=click.Path(dir_okay=False, path_type=Path),
            default=None,
            help="TOML file of laws, constants, options and input settings (see README); "
            "options given here override it.",
        ),
        click.option(
            "--preset", "preset_name", default="paper", show_default=True,
            help="Named set of wear laws and constants.",
        ),
        click.option(
            "--law", "law_names", multiple=True,
            help="Compute only this law (repeatable) [default: all].",
        ),
        click.option(
            "--set", "settings", multiple=True, metavar="LAW.CONST=VALUE [UNIT]",
            help="Override a constant, e.g. 'archard.k=3e-7 mm^3/(N m)' (repeatable).",
        ),
    )):  # fmt: skip
        fn = option(fn)
    return fn
