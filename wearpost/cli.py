"""The ``wearpost`` command line (click). Errors are one line on stderr and exit code 2."""

from __future__ import annotations

import functools
import sys
import warnings
from pathlib import Path

import click
from click.core import ParameterSource
from numba.core import event
from tqdm import tqdm

from . import __version__
from .cli_options import (
    INPUT_OPTIONS,
    OPTION_PARAMS,
    config_from_command_line,
    config_options,
    default_option,
    file_option,
    folder_option,
    input_options,
)
from .contact import AREA_ESTIMATORS
from .errors import WearpostError
from .kernel import ORIENTATION_RULES, PRESSURE_RULES, SIGMA_MEASURES
from .terminal import CompileNotice, byte_progress, print_calibration, print_table, warn


def _fail_cleanly(fn):
    """Turn WearpostError / OSError into one line and exit code 2; warnings into one line
    while the command runs (the previous ``warnings.showwarning`` is restored after).
    RuntimeWarnings (numpy's overflow, invalid value) are held back to the end and dropped
    when the command fails: its one error line says what was wrong."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        held: list[str] = []

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, RuntimeWarning):
                held.append(str(message))
            else:
                warn(message)

        before, warnings.showwarning = warnings.showwarning, show
        failed = True
        try:
            result = fn(*args, **kwargs)
            failed = False
            return result
        except WearpostError as err:
            click.echo(f"wearpost: error: {err}", err=True)
            sys.exit(2)
        except OSError as err:
            where = f"{err.filename}: " if err.filename else ""
            click.echo(f"wearpost: error: {where}{err.strerror or err}", err=True)
            sys.exit(2)
        except SystemExit:  # a command's own exit code (batch): it ran
            failed = False
            raise
        finally:
            warnings.showwarning = before
            for text in dict.fromkeys(held) if not failed else ():
                warn(text)

    return wrapper


@click.group()
@click.version_option(__version__, prog_name="wearpost")
def main() -> None:
    """Multidirectional wear of UHMWPE bearings from FE contact histories."""


@main.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@folder_option(help="Output folder [default: ./<case>_wear].")
@input_options()
@click.option(
    "--steps",
    default=None,
    help="Cycle = frames of these steps, e.g. 2-37 or 2,4-6 [default: the last step].",
)
@click.option(
    "--time-window",
    default=None,
    metavar="T0:T1",
    help="Cycle = frames with T0 < t <= T1 (instead of --steps).",
)
@default_option(
    "--cycles",
    field="cycles",
    type=float,
    help="Number of cycles for depth and volume.",
)
@click.option(
    "--ml-axis",
    default="x",
    show_default=True,
    help="Medial-lateral axis (orientation 0 deg): x, y, z or a vector like 1,0,0.",
)
@config_options
@default_option(
    "--pressure-rule",
    field="pressure_rule",
    type=click.Choice(list(PRESSURE_RULES)),
    help="Pressure over an increment: mean of its ends, or the end.",
)
@default_option(
    "--orientation",
    field="orientation",
    type=click.Choice(list(ORIENTATION_RULES)),
    help="Dominant orientation: doubled-angle mean or the paper's.",
)
@default_option(
    "--sigma-measure",
    field="sigma_measure",
    type=click.Choice(list(SIGMA_MEASURES)),
    help="Size of an increment in sigma*'s eq. 5: its duration, its sliding, or 1 (the "
    "paper's count; the same as time for equal increments).",
)
@click.option(
    "--slip-tol",
    type=float,
    default=None,
    help="Slip per increment [length] below which it has no weight [default: 0.1 um].",
)
@default_option(
    "--p-min",
    field="p_min",
    type=float,
    help="Pressure above which sliding counts as under load [pressure units].",
)
@default_option(
    "--area-threshold",
    field="area_threshold",
    type=float,
    help="Contact-area threshold pressure, e.g. 2 for a 2 MPa film [pressure units].",
)
@default_option(
    "--area-estimator",
    field="area_estimator",
    type=click.Choice(list(AREA_ESTIMATORS)),
    help="Contact area: rim (the contact edge reconstructed inside the faces from p^2), "
    "film (interpolated p > threshold) or tributary (the nodal areas of loaded nodes, "
    "Abaqus CAREA); rim's normal force and centre are taken over its area.",
)
@click.option("-q", "--quiet", is_flag=True, help="No table on the terminal.")
@click.option("--plots", is_flag=True, help="Also write the default maps and curves (PNG).")
@click.pass_context
@_fail_cleanly
def run(ctx: click.Context, file: Path, output: Path | None, config_file: Path | None,
        quiet: bool, plots: bool, **_: object) -> None:  # fmt: skip
    """Wear of one solver file: writes <case>.h5, <case>.vtu and summary.json."""
    from .case import run_case

    config = config_from_command_line(ctx, config_file)
    case = file.stem
    outdir = output if output is not None else Path(f"{case}_wear")
    with byte_progress(file) as progress, event.install_listener("numba:compile", CompileNotice()):
        paths, scalars = run_case(file, outdir, config, case, progress)
    written = list(paths.values())
    if plots:
        from .plots import write_plots

        written += write_plots([paths["hdf5"]], outdir)
    if not quiet:
        print_table(scalars)
        click.echo(f"wrote {', '.join(map(str, written))}")


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@folder_option(help="Folder for the PNGs [default: the first file's folder].")
@click.option(
    "--field",
    "fields",
    multiple=True,
    metavar="NAME|depth:LAW",
    help="Map of a /fields dataset (sigma_star, ...) or of a law's depth (repeatable).",
)
@click.option(
    "--curve",
    "curves",
    multiple=True,
    metavar="NAME",
    help="contact_area, max_pressure or normal_force over the cycle, the files overlaid "
    "(repeatable).",
)
@click.option(
    "--view",
    default="normal",
    show_default=True,
    help="Direction from the surface to the eye: normal (the mean outward normal), an axis "
    "like +z or -x, or a vector like 0,0,1.",
)
@click.option(
    "--size",
    type=(click.IntRange(16, 4096), click.IntRange(16, 4096)),
    default=None,
    metavar="W H",
    help="Picture size in pixels [default: 800 600 for maps, 800 500 for curves].",
)
@_fail_cleanly
def plot(files: tuple[Path, ...], output: Path | None, fields: tuple[str, ...],
         curves: tuple[str, ...], view: str, size: tuple[int, int] | None) -> None:  # fmt: skip
    """Maps and curves (PNG) from the .h5 files of wearpost run [default: the default set]."""
    from .plots import parse_view, write_plots

    outdir = output if output is not None else files[0].parent
    paths = write_plots(files, outdir, fields or None, curves or None, parse_view(view), size)
    click.echo(f"wrote {', '.join(map(str, paths))}")


@main.command()
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
@file_option("-o", "--output", help="The HTML file [default: FOLDER/report.html].")
@_fail_cleanly
def report(folder: Path, output: Path | None) -> None:
    """One self-contained report.html of a run folder: its tables and pictures."""
    from .report import write_report

    click.echo(f"wrote {write_report(folder, output)}")


@main.command()
@click.argument("plan", type=click.Path(dir_okay=False, path_type=Path))
@file_option(
    "-o",
    "--output",
    help="Write the fitted laws as a config for `wearpost run --config` [default: none].",
)
@click.option(
    "--json", "as_json", is_flag=True,
    help="Print the fits, residuals and predictions as JSON instead of the tables.",
)  # fmt: skip
@_fail_cleanly
def calibrate(plan: Path, output: Path | None, as_json: bool) -> None:
    """Fit wear constants to measured test volumes (a TOML plan, see README)."""
    import json

    from .calibration import calibrate as run_calibration
    from .calibration import preset_toml
    from .output import write_text

    with tqdm(desc="analysing tests", unit="test", leave=False,
              disable=not sys.stderr.isatty()) as bar:  # fmt: skip
        cal = run_calibration(plan, progress=lambda name: bar.update(1))
    if as_json:
        click.echo(json.dumps(cal.to_dict(), indent=2))
    else:
        print_calibration(cal)
    for name, fit in cal.fits.items():
        if not fit.converged:
            click.echo(f"wearpost: warning: the fit of {name} did not converge", err=True)
    if output is not None:
        click.echo(f"wrote {write_text(output, preset_toml(cal))}", err=as_json)


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@config_options
@default_option("--cycles", field="cycles", type=float, help="Number of cycles.")
@click.option(
    "--reference",
    default="archard",
    show_default=True,
    help="The law the differences are taken against.",
)
@file_option("--csv", "csv_file", help="Also write the table as CSV.")
@file_option("--json", "json_file", help="Also write the table as JSON.")
@click.pass_context
@_fail_cleanly
def compare(ctx: click.Context, files: tuple[Path, ...], config_file: Path | None,
            reference: str, csv_file: Path | None, json_file: Path | None,
            **_: object) -> None:  # fmt: skip
    """Volumes and max depths of several cases x laws, against a reference law (paper
    Table 7). FILES are solver files (analysed here) or wearpost .h5 / summary.json results
    (rescaled to --cycles; an .h5 is analysed again for other laws or --config options)."""
    from . import compare as table
    from .analysis import analyze
    from .case import read_case
    from .output import write_text

    config = config_from_command_line(ctx, config_file)
    given = {n for n in ctx.params if ctx.get_parameter_source(n) == ParameterSource.COMMANDLINE}
    laws_given = bool(given & {"preset_name", "law_names", "settings"})
    cycles = ctx.params["cycles"] if "cycles" in given else None
    request = table.Request.of(config, config_file, laws_given, cycles)
    summaries = []
    for file in tqdm(files, desc="cases", unit="case", leave=False,
                     disable=not sys.stderr.isatty()):  # fmt: skip
        if file.suffix in (".h5", ".json"):
            scalars, note = table.saved_summary(file, request)
            if note:  # rescaled or analysed again: said, never silent
                click.echo(f"wearpost: {file}: {note}", err=True)
            summaries.append(scalars)
            continue
        history = read_case(file, config)
        summaries.append(analyze(history, config.laws, config.options).summary(file.stem))
    rows = table.compare(summaries, reference)
    length = summaries[0]["units"]["length"]
    click.echo(table.to_text(rows, length, reference))
    if csv_file is not None:
        click.echo(f"wrote {write_text(csv_file, table.to_csv(rows, length))}")
    if json_file is not None:
        click.echo(f"wrote {write_text(json_file, table.to_json(rows, length, reference))}")


#: ``run``'s parameters that make a config, which ``batch`` shares
_CONFIG_PARAMS = {*OPTION_PARAMS, *INPUT_OPTIONS, "preset_name", "law_names", "settings",
                  "config_file"}  # fmt: skip


@main.command(params=[p for p in run.params if p.name in _CONFIG_PARAMS])
@click.argument("cases", nargs=-1, required=True, metavar="CASES")
@folder_option(required=True, help="Output folder: <case>/ a case, summary.csv, summary.json.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="A running Dask scheduler, e.g. tcp://head:8786.")  # fmt: skip
@click.option("--cluster", type=click.Choice(["slurm", "pbs", "lsf"]), default=None,
              help="Start a dask-jobqueue cluster (pip install 'wearpost[cluster]').")  # fmt: skip
@click.option("--jobs", type=click.IntRange(1), default=1, show_default=True,
              help="--cluster: batch jobs to submit.")  # fmt: skip
@click.option("--cores", type=click.IntRange(1), default=None,
              help="--cluster: cores per job, one worker each [default: dask config].")  # fmt: skip
@click.option("--memory", default=None,
              help="--cluster: memory per job, e.g. 16GB [default: dask config].")  # fmt: skip
@click.option("--workers", type=click.IntRange(1), default=None,
              help="Local worker processes [default: one a core].")  # fmt: skip
@click.option("--retries", type=click.IntRange(0), default=3, show_default=True,
              help="Runs of a case again after its worker died running it.")  # fmt: skip
@click.option("--pending-timeout", type=click.FloatRange(0, min_open=True), default=300.0,
              show_default=True, metavar="SECONDS",
              help="--cluster: stop when no job has a worker for this long.")  # fmt: skip
@click.option("--force", is_flag=True, help="Recompute cases whose outputs are current.")
@click.pass_context
@_fail_cleanly
def batch(ctx: click.Context, cases: tuple[str, ...], output: Path, config_file: Path | None,
          force: bool, **engine: object) -> None:  # fmt: skip
    """Many solver files on Dask. CASES is a quoted glob ('runs/**/*.frd') or a cases TOML.
    Exit code 0, or 10 + the number of failed cases (at most 110); 2 for bad usage."""
    from .batch import exit_code, find_cases, run_batch

    if len(cases) > 1:  # the shell expanded an unquoted glob into the files it matched
        raise WearpostError(
            f"CASES is one glob or cases file, got {len(cases)} arguments ({cases[0]} "
            f"{cases[1]} ...): quote the glob so that the shell leaves it to wearpost, "
            "e.g. wearpost batch 'runs/**/*.frd'"
        )
    found, cases_config = find_cases(cases[0])
    config = config_from_command_line(ctx, config_file or cases_config)
    keys = ("scheduler", "cluster", "workers", "jobs", "cores", "memory", "retries",
            "pending_timeout")  # fmt: skip
    records = run_batch(found, output, config, force=force, **{k: engine[k] for k in keys})
    failed = [r for r in records if r["status"] == "failed"]
    for r in failed:
        click.echo(f"wearpost: case {r['case']} failed: {r['error']}", err=True)
    skipped = sum(r["status"] == "skipped" for r in records)
    click.echo(f"{len(records)} cases: {len(records) - skipped - len(failed)} run, "
               f"{skipped} skipped (current), {len(failed)} failed; "
               f"wrote {output / 'summary.csv'}, {output / 'summary.json'}")  # fmt: skip
    sys.exit(exit_code(len(failed)))


@main.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@input_options(info=True)
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
@_fail_cleanly
def info(file: Path, as_json: bool, **options: str | None) -> None:
    """What a solver file holds (solver, mesh, steps, frames, contact), without analysing it."""
    import json

    from .readers import info as file_info

    facts = file_info(file, **options)
    if as_json:
        click.echo(json.dumps(facts, indent=2))
        return
    click.echo(f"{file}: {facts.pop('format')} file, {facts.pop('size')} bytes")
    for key, value in facts.items():
        if isinstance(value, dict):
            value = ", ".join(f"{k} {v}" for k, v in value.items())
        elif isinstance(value, list | tuple):
            value = ", ".join(map(str, value))
        click.echo(f"  {key.replace('_', ' '):<18} {'-' if value in (None, '') else value}")


@main.command()
@click.argument("deck", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("result", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--cycles", type=float, required=True, help="Cycles of wear to apply.")
@click.option("--law", default=None, help="The result's law whose depth moves the surface "
              "[default: the run's first].")  # fmt: skip
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="The worn deck (.inp).")  # fmt: skip
@_fail_cleanly
def update(deck: Path, result: Path, cycles: float, law: str | None, output: Path) -> None:
    """Worn deck: DECK with the bearing surface of RESULT (its wearpost .h5) moved inward by
    the depth after --cycles cycles."""
    from .update import update as move

    done = move(deck, result, cycles, output, law)
    click.echo(f"{done.law}: max depth {done.depth.max(initial=0.0):.6g} after {cycles:g} "
               f"cycles; wrote {', '.join(map(str, done.files))}")  # fmt: skip


@main.command(params=[p for p in run.params if p.name in _CONFIG_PARAMS - {"cycles", "surface"}])
@click.argument("deck", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--surface", required=True, metavar="NAME", help="The deck's bearing *SURFACE.")
@click.option("--updates", type=click.IntRange(1), required=True, help="Geometry updates.")
@click.option("--cycles-per-update", type=float, required=True, help="Cycles between updates.")
@click.option("--ccx", default="ccx", show_default=True, help="The CalculiX executable.")
@click.option(
    "--ccx-timeout",
    type=click.FloatRange(0, min_open=True),
    default=3600.0,
    show_default=True,
    help="Seconds one ccx solve may take before the loop stops.",
)
@folder_option(required=True, help="Output folder: update-<i>/ an update, the wear history.")
@click.pass_context
@_fail_cleanly
def iterate(ctx: click.Context, deck: Path, surface: str, updates: int,
            cycles_per_update: float, ccx: str, ccx_timeout: float, output: Path,
            config_file: Path | None, **_: object) -> None:  # fmt: skip
    """Wear loop: solve DECK with ccx, analyse, move the surface, solve again (--updates)."""
    from .iterate import iterate as loop

    config = config_from_command_line(ctx, config_file)
    history = loop(deck, surface, updates, cycles_per_update, output, config, ccx, ccx_timeout)
    click.echo(f"{updates} updates ({history.ran} run, {updates - history.ran} current); "
               f"wrote {', '.join(map(str, history.files))}")  # fmt: skip


if __name__ == "__main__":
    main()
