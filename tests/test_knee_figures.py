"""The paper's knee figures and Table 7 for the shipped knee run (sample_outputs/knee/):
per-compartment curves over % gait (the data plotted, read back from the figure), the
volume table of report.html, and the README's knee pictures and table."""

from __future__ import annotations

import re
import shlex

import h5py
import numpy as np
import pytest
from clirun import invoke_cli
from paths import ROOT, SAMPLES, sample
from test_plots import image
from test_report import Page

from wearpost import plots

pytestmark = pytest.mark.render

REGIONS = ["MEDIAL", "LATERAL"]
LAWS = ["archard", "sigma_linear", "sigma_exp"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """``wearpost run knee.frd`` with the two compartments as regions, and its report."""
    out = tmp_path_factory.mktemp("knee")
    deck = sample("knee/knee.inp")
    surfaces = [a for r in REGIONS for a in ("--surface", f"{deck}:{r}")]
    proc = invoke_cli("run", sample("knee/knee.frd"), *surfaces, "-o", out, "-q")
    assert proc.returncode == 0, proc.stderr
    proc = invoke_cli("report", out)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module")
def run(folder):
    return plots.load_run(folder / "knee.h5")


def deck_frame_times() -> np.ndarray:
    """% gait of the baseline and every written increment of the deck's last step (the
    cycle): 0 and the step times of its *TIME POINTS set (each a written increment), over
    the step's period on its *STATIC line."""
    deck = (SAMPLES / "knee" / "knee.inp").read_text()
    last = deck.split("*STEP")[-1]
    period = float(re.search(r"\*STATIC\n([^*\n]+)", last).group(1).split(",")[1])
    name = re.search(r"\*CONTACT FILE, TIME POINTS=(\w+)", last).group(1)
    rows = re.search(rf"\*TIME POINTS, NAME={name}\n([^*]+)", deck).group(1)
    times = [float(v) for v in rows.replace(",", " ").split()]
    return 100.0 * np.r_[0.0, times] / period


def lines(fig) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """label -> (x, y) of every line of a curve figure."""
    return {ln.get_label(): (ln.get_xdata(), ln.get_ydata()) for ln in fig.axes[0].get_lines()}


@pytest.mark.parametrize("quantity", ["contact_area", "max_pressure"])
def test_per_compartment_curves_plot_the_h5_values_over_the_decks_increments(run, quantity):
    drawn = lines(plots.curve_figure([run], quantity))
    gait = deck_frame_times()
    with h5py.File(run.path) as f:
        in_cycle = f["frames/in_cycle"][()].astype(bool)
        frames = np.r_[np.flatnonzero(in_cycle)[0] - 1, np.flatnonzero(in_cycle)]
        # the baseline and every increment of the cycle (at least the 40 steps of 2.5 %)
        assert len(frames) == len(gait) > 40
        expected = {"knee": f[f"frames/{quantity}"][()][frames]}
        for region in REGIONS:
            expected[f"knee {region}"] = f[f"regions/{region}/frames/{quantity}"][()][frames]
    tag = " (rim)" if quantity == "contact_area" else ""
    for label, values in expected.items():
        x, y = drawn[label + tag]
        # % gait from the .frd's times (total time, 10 digits) against the deck's step times
        np.testing.assert_allclose(x, gait, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(y, values)
    # the medial compartment carries the larger share at the first force peak (15 %)
    peak = int(np.argmin(np.abs(gait - 15.0)))
    assert expected["knee MEDIAL"][peak] > expected["knee LATERAL"][peak]


def test_table_7_rows_add_up_and_give_the_difference_from_archard(folder):
    with h5py.File(folder / "knee.h5") as f:
        volume = {
            (part, law): float(f[f"{prefix}wear/{law}"].attrs["volume"])
            for part, prefix in [*((r, f"regions/{r}/") for r in REGIONS), ("total", "")]
            for law in LAWS
        }
    for law in LAWS:
        parts = sum(volume[r, law] for r in REGIONS)
        assert parts == pytest.approx(volume["total", law], rel=1e-9, abs=0)
    page = Page((folder / "report.html").read_text(encoding="utf-8"))
    header, *rows = page.sections["knee"]["tables"]["volumes"]
    parts = [*REGIONS, "total"]
    assert header == ["law", *(h for p in parts for h in (f"{p} volume [mm^3]",
                                                          f"{p} vs archard [%]"))]  # fmt: skip
    assert [r[0] for r in rows] == LAWS
    for row in rows:
        law = row[0]
        for i, part in enumerate(parts):
            v, pct = float(row[1 + 2 * i]), float(row[2 + 2 * i])
            assert v == pytest.approx(volume[part, law], rel=1e-5)
            against = (volume[part, law] / volume[part, "archard"] - 1.0) * 100.0
            assert pct == pytest.approx(against, rel=1e-5, abs=1e-9)


def test_report_has_a_row_per_region_and_the_total(folder):
    page = Page((folder / "report.html").read_text(encoding="utf-8"))
    header, *rows = page.sections["knee"]["tables"]["regions"]
    assert [r[0] for r in rows] == [*REGIONS, "total"]
    with h5py.File(folder / "knee.h5") as f:
        for row in rows:
            prefix = "" if row[0] == "total" else f"regions/{row[0]}/"
            area = f[f"{prefix}frames/contact_area"][()]
            assert float(row[2]) == pytest.approx(area.max(), rel=1e-5)


def readme_knee() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("## The knee")
    return text[start : text.index("\n## ", start + 1)]


def test_readme_knee_pictures_and_table_are_made_by_its_commands(tmp_path, monkeypatch):
    section = readme_knee()
    commands, table = re.findall(r"```\n(.*?)```", section, re.S)[:2]
    docs = sorted((ROOT / "docs").glob("knee_*.png"))
    assert len(docs) >= 4
    (tmp_path / "sample_outputs").symlink_to(SAMPLES)
    monkeypatch.chdir(tmp_path)
    for command in commands.splitlines():
        proc = invoke_cli(*shlex.split(command, comments=True)[1:])
        assert proc.returncode == 0, (command, proc.stderr)
    for png in docs:
        assert png.stat().st_size < 150_000, png.name
        assert f"(docs/{png.name})" in section
        made, shipped = image(tmp_path / "out" / "docs" / png.name), image(png)
        assert made.shape == shipped.shape, png.name
        assert np.abs(made - shipped).mean() < 0.01, png.name
    prompt, *printed = table.splitlines()
    proc = invoke_cli(*shlex.split(prompt.removeprefix("$ "))[1:])
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == printed
