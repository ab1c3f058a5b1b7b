"""Calibration (docs/method.md section 6) on the real POC-like and SKS-like ccx samples."""

from __future__ import annotations

import json
import tomllib
import warnings

import numpy as np
import pytest
from clirun import run_cli
from paths import SAMPLES, sample

import wearpost
from wearpost.calibration import calibrate, parse_volume
from wearpost.errors import WearpostError
from wearpost.laws import MM3_PER_NM, make_law
from wearpost.quadrature import integrate

PLAN = SAMPLES / "calibration.toml"
MEASURED = {"POC": (0.44, 6e4), "SKS": (86.69, 5e6)}  # mm^3, cycles (paper Table 5)


@pytest.fixture(scope="module")
def shipped():
    """The shipped counter-example: the paper's volumes on rigs that are not the paper's,
    whose fitted crossing terms come out negative (and warned about)."""
    sample("pop/pop_recip.frd"), sample("sks/sks_eight.frd")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cal = calibrate(PLAN)
    return cal, [str(w.message) for w in caught]


@pytest.fixture(scope="module")
def shipped_fits(shipped):
    return shipped[0].fits


def test_wrong_signs_are_one_warning_each_naming_law_and_constant(shipped):
    cal, messages = shipped
    wrong = {("sigma_linear", "k_m"), ("sigma_exp", "B"), ("cs_linear", "k_m")}
    for law, const in wrong:
        assert cal.fits[law].law.constants[const] < 0
        hits = [m for m in messages if f"the fitted {law} has {const} = " in m]
        assert len(hits) == 1 and "more crossing, less wear" in hits[0], messages
        assert str(PLAN) in hits[0] and "\n" not in hits[0]
    assert len([m for m in messages if "< 0:" in m]) == len(wrong)


@pytest.fixture(scope="module")
def integrals():
    """I0 = N integral(Lambda) dA and I1 = N integral(sigma* Lambda) dA per test [N mm]."""
    out = {}
    for name, file in (("POC", "pop/pop_recip.frd"), ("SKS", "sks/sks_eight.frd")):
        h = wearpost.read(sample(file))
        f = wearpost.analyze(h, []).fields
        n = MEASURED[name][1]
        lam = f["tribological_intensity"]
        out[name] = (n * integrate(h.surface, lam), n * integrate(h.surface, f["sigma_star"] * lam))
    return out


@pytest.mark.parametrize("law", ["sigma_linear", "sigma_exp", "cs_linear"])
def test_two_unknowns_reproduce_both_measured_volumes(shipped_fits, law):
    fit = shipped_fits[law]
    assert fit.converged and fit.tests == ("POC", "SKS")
    for test, (volume, _) in MEASURED.items():
        assert fit.predicted[test] == pytest.approx(volume, rel=1e-6)


def test_archard_is_the_closed_form_on_poc_alone(shipped_fits, integrals):
    i0 = integrals["POC"][0]
    k = 0.44 / i0  # mm^2/N: sum(I0 V) / sum(I0^2) with one test
    fit = shipped_fits["archard"]
    assert fit.tests == ("POC",)
    assert fit.law.constants["k"] == pytest.approx(k * 1e-6, rel=1e-9)
    assert fit.predicted["POC"] == pytest.approx(0.44, rel=1e-9)
    assert fit.predicted["SKS"] == pytest.approx(k * integrals["SKS"][0], rel=1e-9)


def test_sigma_linear_is_the_linear_solve(shipped_fits, integrals):
    a = np.array([integrals["POC"], integrals["SKS"]])
    k_n, k_m = np.linalg.solve(a, [0.44, 86.69])  # mm^2/N
    c = shipped_fits["sigma_linear"].law.constants
    assert (c["k_n"], c["k_m"]) == pytest.approx((k_n * 1e-6, k_m * 1e-6), rel=1e-7)


@pytest.mark.slow
def test_nonlinear_fits_recover_known_constants(tmp_path):
    """Volumes made by known constants on the real samples; the fit must find them again."""
    truth = {
        "sigma_exp": {"A": -19.55, "B": 0.34},
        "cs_power": {"k_0": 4e-6 * MM3_PER_NM, "m": 0.35},
    }
    laws = {
        "sigma_exp": wearpost.preset("paper")["sigma_exp"].with_constants(**truth["sigma_exp"]),
        "cs_power": make_law("cs_power", "cs_power", {"k_0": "4e-6 mm^3/(N m)", "m": 0.35}),
    }
    for name, law in laws.items():
        lines = [f'[fit.{name}]\nkind = "{law.kind.name}"\n']
        if name == "cs_power":
            lines.append('k_0 = "1e-6 mm^3/(N m)"\nm = 1.0\n')  # start away from the truth
        else:
            lines.append("A = -18.0\nB = 0.1\n")
        for test, file in (("POC", "pop/pop_recip.frd"), ("SKS", "sks/sks_eight.frd")):
            path = sample(file)
            n = MEASURED[test][1]
            v = wearpost.analyze(wearpost.read(path), [law], cycles=n).wear[name].volume
            lines.append(
                f'[[test]]\nname = "{test}"\nfile = "{path}"\nvolume = "{v!r} mm^3"\ncycles = {n}\n'
            )
        plan = tmp_path / f"{name}.toml"
        plan.write_text("\n".join(lines))
        fit = calibrate(plan).fits[name]
        for const, value in truth[name].items():
            assert fit.law.constants[const] == pytest.approx(value, rel=1e-6), (name, const)


@pytest.mark.slow
def test_cli_calibrate_then_run_with_its_preset(tmp_path):
    sample("sks/sks_eight.frd")
    wear = tmp_path / "wear.toml"
    proc = run_cli("calibrate", PLAN, "-o", wear)
    assert proc.returncode == 0, proc.stderr
    assert "sigma_linear" in proc.stdout and "86.69" in proc.stdout
    assert f"wrote {wear}" in proc.stdout
    # the options the fields were made with, the defaults' numbers included
    options = tomllib.loads(wear.read_text())["options"]
    assert options == {"ml_axis": [1.0, 0.0, 0.0], "pressure_rule": "trapezoid",
                       "orientation": "axial", "sigma_measure": "time", "slip_tol": 1e-4,
                       "p_min": 0.0}  # fmt: skip
    proc = run_cli("calibrate", PLAN, "--json")  # like info --json: printed, no file
    assert proc.returncode == 0, proc.stderr
    fits = json.loads(proc.stdout)["fits"]
    assert set(fits) == {"archard", "sigma_linear", "sigma_exp", "cs_linear"}
    out = tmp_path / "sks"
    proc = run_cli("run", SAMPLES / "sks" / "sks_eight.frd", "--config", wear, "--cycles", "5e6",
                   "-o", out, "-q")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["wear"]) == set(fits)
    for law in ("sigma_linear", "sigma_exp", "cs_linear"):
        assert summary["wear"][law]["volume"] == pytest.approx(86.69, rel=1e-6)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace('"0.44 mm^3"', '"0.44"'), "needs a unit"),
        (lambda t: t.replace('tests = ["POC"]', 'tests = ["PIN"]'), "unknown test PIN"),
        (lambda t: t.replace("cycles = 6e4", "cycles = 0"), "cycles must be positive"),
        (
            lambda t: t.replace("cycles = 6e4", "cycles = 6e4\nsliding_scale = -1"),
            "sliding_scale must be positive",
        ),
        (lambda t: t.replace('file = "pop/pop_recip.frd"', 'file = "pop/none.frd"'), "none.frd"),
        (lambda t: t + "\n[fit.mine]\n", "not a law of the config"),
        (lambda t: t.replace("[[test]]", "[[tests]]"), "unknown key tests"),
        (
            lambda t: t.replace("[fit.sigma_linear]", '[fit.sigma_linear]\ntests = ["SKS"]'),
            "need at least 2 tests, got 1",
        ),
    ],
)
@pytest.mark.slow
def test_bad_plans_are_one_line_exit_2(tmp_path, edit, message):
    sample("sks/sks_eight.frd")
    plan = tmp_path / "plan.toml"
    plan.write_text(edit(PLAN.read_text()).replace('file = "', f'file = "{SAMPLES}/'))
    proc = run_cli("calibrate", plan, "-o", tmp_path / "wear.toml")
    assert proc.returncode == 2, proc.stderr
    # the fits before the bad one may warn of their wrong signs (one line each)
    errors = [ln for ln in proc.stderr.splitlines() if not ln.startswith("wearpost: warning:")]
    assert len(errors) == 1 and message in errors[0], proc.stderr
    assert str(plan) in errors[0] or "none.frd" in errors[0]  # names the file at fault
    assert not (tmp_path / "wear.toml").exists()


@pytest.mark.slow
def test_sliding_scale_counts_as_more_cycles(tmp_path, shipped_fits):
    """A history repeated s times per test cycle over N/s cycles is the same test."""
    plan = tmp_path / "plan.toml"
    text = PLAN.read_text().replace('file = "', f'file = "{SAMPLES}/')
    plan.write_text(text.replace("cycles = 6e4", "cycles = 1.5e4\nsliding_scale = 4"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the counter-example's wrong signs, tested above
        scaled = calibrate(plan)
    assert scaled.tests[0].sliding_scale == 4.0
    for name, fit in shipped_fits.items():
        for const, value in fit.law.constants.items():
            assert scaled.fits[name].law.constants[const] == pytest.approx(value, rel=1e-9)


def test_volume_units():
    assert parse_volume("0.44 mm^3", wearpost.Units()) == pytest.approx(0.44)
    assert parse_volume("0.44 cm^3", wearpost.Units()) == pytest.approx(440.0)
    assert parse_volume("0.44 mm^3", wearpost.Units("m", "N")) == pytest.approx(0.44e-9)
    with pytest.raises(WearpostError):
        parse_volume("0.44", wearpost.Units())
