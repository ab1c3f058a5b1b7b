"""Physics on the real ccx sample runs (sample_outputs/): Hertz, ASCII = binary, the contact
rule across lift-off, the tangent basis, and load balance. Expected values come from the
imposed motion or Hertz theory (sample_outputs/expected.json, written by regenerate.py from
the deck parameters, not from the solver output)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from paths import SAMPLES, sample

import wearpost
from wearpost.cycle import Cycle


def expected(case: str) -> dict:
    return json.loads(sample("expected.json").read_text())[case]


@pytest.fixture(scope="module")
def hertz():
    return wearpost.read(sample("hertz/hertz.frd"))


def test_hertz_pressure_and_contact_radius(hertz):
    e = expected("hertz")
    last = hertz.n_frames - 1
    result = wearpost.analyze(hertz)
    frames = result.frames
    p0, a = e["hertz"]["p0"], e["hertz"]["a"]
    assert frames["max_pressure"][last] == pytest.approx(p0, rel=0.10)
    # quarter model: A = pi a^2 / 4
    radius = np.sqrt(4 * frames["contact_area"][last] / np.pi)
    assert radius == pytest.approx(a, rel=0.10)
    assert frames["normal_force"][last] == pytest.approx(e["load_N_quarter"], rel=0.05)
    # centre of pressure of a quarter Hertz patch p0 sqrt(1 - r^2/a^2), r < a, 0 < phi < pi/2:
    # x_c = int p r^2 cos(phi) / int p r = (pi a^3 / 16) / (pi a^2 / 6) = 3 a / 8 = y_c
    np.testing.assert_allclose(frames["centre_of_pressure"][last, :2], 3 * a / 8, rtol=0.10)


@pytest.fixture(scope="module")
def sks_pair():
    a = wearpost.analyze(wearpost.read(sample("sks/sks_eight.frd")))
    b = wearpost.analyze(wearpost.read(sample("sks/sks_eight_bin.frd")))
    return a, b


def test_ascii_and_binary_frd_give_the_same_wear(sks_pair):
    a, b = sks_pair
    ha, hb = a.history, b.history
    np.testing.assert_array_equal(ha.surface.node_ids, hb.surface.node_ids)
    np.testing.assert_array_equal(ha.time, hb.time)
    # ASCII E12.5 keeps 6 significant digits (half-ulp 5e-6 relative), float32 7: slip
    # increments of ~0.1 mm taken from accumulated slips of a few mm carry up to ~1e-4
    # relative error, so nodal fields agree to 1e-3 of their range and volumes to 1e-4.
    for name in ("tribological_intensity", "sigma_star", "cross_shear", "sliding_distance"):
        fa, fb = a.fields[name], b.fields[name]
        np.testing.assert_allclose(fa, fb, rtol=0, atol=1e-3 * np.abs(fa).max(), err_msg=name)
    for law in a.wear:
        assert b.wear[law].volume == pytest.approx(a.wear[law].volume, rel=1e-4)


def test_sks_normal_force_balances_the_load(sks_pair):
    a, _ = sks_pair
    load = expected("sks")["load_N"]
    cyc = a.cycle.frames
    np.testing.assert_allclose(a.frames["normal_force"][cyc], load, rtol=0.10)


def test_sks_eight_path_crosses_and_pop_does_not():
    sks = wearpost.analyze(wearpost.read(sample("sks/sks_eight.frd")))
    pop = wearpost.analyze(wearpost.read(sample("pop/pop_recip.frd")))
    lam_s = sks.fields["tribological_intensity"]
    lam_p = pop.fields["tribological_intensity"]
    # Lambda-weighted mean sigma*: reciprocating sliding is no crossing
    mean = lambda r, lam: float((r.fields["sigma_star"] * lam).sum() / lam.sum())  # noqa: E731
    assert mean(pop, lam_p) < 0.05
    assert mean(sks, lam_s) > 0.2
    e = expected("pop")
    busy = lam_p > 0.5 * lam_p.max()
    theta = np.degrees(pop.fields["dominant_orientation"][busy])
    np.testing.assert_allclose(theta, e["theta_bar_deg_with_e1_global_x"], atol=2.0)
    assert pop.fields["cross_shear"][busy].max() < 0.02


def test_contact_rule_across_lift_off():
    e = expected("retouch")
    history = wearpost.read(sample("retouch/retouch.frd"))
    result = wearpost.analyze(history, steps=history.steps)  # the whole history
    travel = e["in_contact_sliding_mm"]
    d = result.fields["sliding_distance"]
    loaded = d > 0
    # every bearing node slides at most the plate travel while in contact, less the block's
    # elastic shear at each start and reversal
    assert d[loaded].max() <= travel * 1.01
    assert np.median(d[loaded]) == pytest.approx(travel, rel=0.15)
    # the naive difference over every increment counts the jump of CSLIP on re-contact
    ds = np.diff(np.concatenate([np.zeros((1,) + history.slip.shape[1:]), history.slip]), axis=0)
    naive = np.linalg.norm(ds, axis=2).sum(axis=0)
    assert np.median(naive[loaded]) > 1.4 * travel


def test_cslip_basis_gives_the_imposed_global_slip():
    e = expected("basis")
    history = wearpost.read(sample("basis/basis.frd"))
    n = np.asarray(e["slave_normal"])
    np.testing.assert_allclose(history.surface.normals.mean(axis=0), n, atol=1e-6)
    for k, slide in enumerate(e["slides"], start=2):
        frames = np.flatnonzero(history.step == history.steps[k - 1])
        c = Cycle(int(frames[0]), int(frames[-1]))
        slip = history.slip[c.last] - history.slip[c.baseline]  # (N, 3) over the step
        mean = slip.mean(axis=0)
        want = np.asarray(slide["slave_slip_global_mm"])
        cos = mean @ want / np.linalg.norm(mean) / np.linalg.norm(want)
        assert np.degrees(np.arccos(min(cos, 1.0))) < 1.0, (k, mean, want)
        assert np.linalg.norm(mean) == pytest.approx(np.linalg.norm(want), rel=0.10)


def test_samples_stay_small():
    # the budget of a clone's sample folder: 21 MB of sphere/pin/Hertz/paper cases and 28 MB
    # of the knee (two decks of rigid condyle meshes, the ASCII .frd and its binary mirror
    # twin, each with the 214 increments the cycle needs: ccx writes every *TIME POINTS time)
    total = sum(p.stat().st_size for p in SAMPLES.rglob("*") if p.is_file())
    assert total < 52e6


def test_shear_traction_is_coulomb_friction_where_sliding():
    # the .frd CONTACT block's |(CSHEAR1, CSHEAR2)| over CPRESS is the deck's friction
    # coefficient at sliding nodes (rim nodes average integration points, so take the median)
    h = wearpost.read(sample("sks/sks_eight.frd"))
    mu = expected("sks")["friction_mu"]
    loaded = h.pressure > 1.0
    assert np.median(h.shear[loaded] / h.pressure[loaded]) == pytest.approx(mu, rel=1e-3)
    fields = wearpost.analyze(h).fields
    work, lam = fields["frictional_work"], fields["tribological_intensity"]
    on = lam > 0.05 * lam.max()
    # W_f / Lambda is mu where tau = mu p holds over each increment: within 5% (measured +2.3%)
    assert np.median(work[on] / lam[on]) == pytest.approx(mu, rel=0.05)
