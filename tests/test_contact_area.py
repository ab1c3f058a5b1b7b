"""Contact-area estimators: closed forms on synthetic pressure fields, and Hertz at three mesh
sizes solved by ccx (Hertz values from theory, in expected.json; never solver output)."""

from __future__ import annotations

import json
import math
import shutil

import h5py
import numpy as np
import pytest
from clirun import invoke_cli, run_cli
from paths import SAMPLES, sample
from test_quadrature import FACE_TYPES, plate
from wearpost.readers import read
from wearpost.readers.dat import read_contact_totals

from wearpost.analysis import analyze
from wearpost.contact import AREA_ESTIMATORS, contact_area, frame_contact, rim_field
from wearpost.errors import WearpostError
from wearpost.quadrature import SurfaceQuadrature

EXPECTED = json.loads((SAMPLES / "expected.json").read_text())
HERTZ_CASES = ["hertz", "hertz_030", "hertz_060"]  # 0.15, 0.3, 0.6 mm at the contact


@pytest.mark.parametrize("ftype", FACE_TYPES)
def test_tributary_weights_are_positive_and_sum_to_the_area(ftype):
    surface = plate(ftype, 3, 4, 3.0, 2.0)
    quad = SurfaceQuadrature(surface)
    assert (quad.tributary_weights > 0).all()
    assert quad.tributary_weights.sum() == pytest.approx(6.0, rel=1e-13)


@pytest.mark.parametrize("ftype", ["triangle", "quad"])
def test_tributary_of_a_half_loaded_plate(ftype):
    # Uniform grid of step h on [0, L] x [0, W]; loaded: the columns x < L/2. Each node's
    # share is its dual cell (h^2, halved on the border), so the loaded columns 0..n/2-1
    # cover (L/2 - h/2) W.
    L, W, n = 4.0, 2.0, 8
    surface = plate(ftype, n, 4, L, W)
    p = np.where(surface.coordinates[:, 0] < L / 2 - 1e-9, 3.0, 0.0)[None]
    expected = (L / 2 - L / n / 2) * W
    assert contact_area(surface, p, "tributary")[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("ftype", FACE_TYPES)
@pytest.mark.parametrize("subdivisions", [4, 8])
def test_rim_is_exact_where_p_squared_is_linear(ftype, subdivisions):
    # p = sqrt(c (x0 - x)) where positive: q = p^2 is linear, so the interior nodes' gradient
    # is exact, the extrapolation to the nodes beyond the edge is exact and every face
    # type interpolates q exactly: q > 0 exactly on x < x0. The sub-grid's centroid
    # sampling misplaces the edge as for a linear field in the film estimator: at most
    # W h / (2 s) (quads) or 2 W h / s (triangles).
    L, W, nx, x0, c = 5.0, 2.0, 10, 2.43, 7.0
    surface = plate(ftype, nx, 4, L, W)
    p = np.sqrt(np.clip(c * (x0 - surface.coordinates[:, 0]), 0.0, None))[None]
    h = L / nx
    bound = W * h / (2 * subdivisions) if ftype.startswith("quad") else 2 * W * h / subdivisions
    area = contact_area(surface, p, "rim", subdivisions=subdivisions)[0]
    assert abs(area - x0 * W) <= bound


def hertz_field(n: int, a: float = 1.3, p0: float = 50.0, ftype: str = "quad"):
    """p0 sqrt(1 - r^2/a^2) about the centre of [0, 4]^2 on an n x n mesh of ``ftype``."""
    surface = plate(ftype, n, n, 4.0, 4.0)
    x, y = surface.coordinates[:, 0] - 2, surface.coordinates[:, 1] - 2
    return surface, (p0 * np.sqrt(np.clip(1 - (x**2 + y**2) / a**2, 0, None)))[None]


def test_rim_converges_on_an_exact_hertz_field():
    # On an exact Hertzian field (no solver averaging at the rim) the film places the edge
    # within one element (error of order h); rim reconstructs the quadratic q exactly at
    # the nodes (next test) and errs only by the bilinear interpolation of q and the
    # sub-grid's sampling: between h = 0.2 and 0.05 its error falls at least 8x (order
    # >= 1.5; measured 0.79, 0.21, 0.019 %), below the film's at every size. (The
    # tributary area of exact nodal data converges too; on solver output its rim nodes
    # carry averaged pressures: see the Hertz tests.)
    a = 1.3
    errors = {e: [] for e in AREA_ESTIMATORS}
    for n in (20, 40, 80):
        surface, p = hertz_field(n, a)
        for estimator in AREA_ESTIMATORS:
            area = contact_area(surface, p, estimator, subdivisions=8)[0]
            errors[estimator].append(abs(area / (math.pi * a**2) - 1))
    assert errors["rim"][0] / errors["rim"][-1] >= 8
    for k in range(3):
        assert errors["rim"][k] < errors["film"][k]
    assert errors["rim"][-1] < 0.001


@pytest.mark.parametrize("ftype", FACE_TYPES)
def test_rim_on_an_exact_hertz_field_of_every_face_type(ftype):
    # 16 x 16 faces on 4 mm, a = 1.3 mm: 5.2 faces per contact radius. Measured: -1.2 %
    # (triangles), -0.1 % (tri6), -1.3 % (quads), +0.1 % (quad8); the film +8.7 to +32 %.
    # On quadratic faces a face with no node above 0 must count nothing: interpolating
    # negative nodal values with negative corner weights overshoots above 0 (+30 to +39 %
    # when such faces counted).
    a = 1.3
    surface, p = hertz_field(16, a, ftype=ftype)
    rim, film = (contact_area(surface, p, e)[0] / (math.pi * a**2) - 1 for e in ("rim", "film"))
    assert abs(rim) < 0.02 and film > 0.08


@pytest.mark.parametrize("n", [20, 40])
def test_rim_extrapolates_hertz_q_exactly(n):
    # q = p^2 = p0^2 (1 - r^2/a^2) is quadratic: each interior node's quadratic fit over its
    # two face rings is exact, so is its extrapolation to the two rings beyond the interior
    # (every node within half an element of the edge, h = 4/n), and the tangent-plane
    # extrapolation (the force region) lies above it: the tangent of a concave q.
    a, p0 = 1.3, 50.0
    surface, p = hertz_field(n, a, p0)
    x, y = surface.coordinates[:, 0] - 2, surface.coordinates[:, 1] - 2
    exact = p0**2 * (1 - (x**2 + y**2) / a**2)
    rim = rim_field(SurfaceQuadrature(surface), p)[0]
    near = np.hypot(x, y) < a + 2 / n
    np.testing.assert_allclose(rim[near, 0], exact[near], rtol=0, atol=1e-9 * p0**2)
    assert (rim[near, 1] >= exact[near] - 1e-9 * p0**2).all()
    assert (rim[near, 1] > exact[near] + 1.0).any()


@pytest.mark.parametrize("ftype", ["triangle", "quad"])
@pytest.mark.parametrize("seed", range(5))
def test_rim_lies_inside_the_film_on_linear_faces(ftype, seed):
    # With p >= 0 the film counts every linear face with a loaded node whole (p > 0 at
    # every cell centroid of it); rim's q is <= 0 at every unloaded node, so it counts no
    # cell of a face without a loaded node: rim <= film <= the faces with a loaded node.
    # Fields: a few random paraboloid bumps, clipped at 0, plus noise on the loaded nodes.
    rng = np.random.default_rng(seed)
    surface = plate(ftype, 16, 12, 4.0, 3.0)
    x, y = surface.coordinates[:, 0], surface.coordinates[:, 1]
    p = np.zeros((3, surface.n_nodes))
    for k in range(3):
        for cx, cy, r in rng.uniform([0, 0, 0.4], [4, 3, 1.2], (3, 3)):
            p[k] = np.maximum(p[k], 30 * (1 - ((x - cx) ** 2 + (y - cy) ** 2) / r**2))
        p[k] *= 1 + 0.2 * rng.random(surface.n_nodes)
    rim = contact_area(surface, p, "rim")
    film = contact_area(surface, p, "film")
    assert (rim <= film * (1 + 1e-12)).all() and (rim > 0).all()


def test_rim_is_invariant_under_a_rigid_motion():
    # The tangent-plane fits do not depend on where the plate lies: the same area and force,
    # and the centre moved with it. (a = 1.27 mm: the exactly reconstructed q = p^2 of
    # a = 1.3 mm is zero to round-off at some sub-grid samples, which then flip.)
    surface, p = hertz_field(20, a=1.27)
    c, s = math.cos(0.7), math.sin(0.7)
    rotation = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.array(
        [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    )
    shift = np.array([3.0, -2.0, 5.0])
    moved = type(surface)(surface.node_ids, surface.coordinates @ rotation.T + shift, surface.faces)
    before = frame_contact(surface, p)
    after = frame_contact(moved, p)
    assert after["contact_area"][0] == pytest.approx(before["contact_area"][0], rel=1e-9)
    assert after["normal_force"][0] == pytest.approx(before["normal_force"][0], rel=1e-9)
    np.testing.assert_allclose(
        after["centre_of_pressure"][0], rotation @ before["centre_of_pressure"][0] + shift
    )


def test_film_and_tributary_bracket_the_disc():
    # Every node with r < a is loaded: its dual cell (side h) lies in r < a + h/sqrt(2) and
    # the cells cover r < a - h/sqrt(2); the film counts every face with a loaded node, all
    # within r < a + sqrt(2) h, and covers the disc.
    a, n = 1.3, 40
    h = 4.0 / n
    surface, p = hertz_field(n, a)
    trib = contact_area(surface, p, "tributary")[0]
    film = contact_area(surface, p, "film")[0]
    assert math.pi * (a - h / math.sqrt(2)) ** 2 <= trib <= math.pi * (a + h / math.sqrt(2)) ** 2
    assert math.pi * a**2 <= film <= math.pi * (a + math.sqrt(2) * h) ** 2


def test_rim_force_is_taken_over_its_area():
    # Full contact on the 4 x 2 plate at p = 3 + x: the rim area is the plate and its force
    # the integral of p dA, F = 2 (3 x 4 + 4^2/2) = 40, by the sub-grid's midpoint rule
    # (exact for the linear p). The moment int x p dA = 2 (24 + 64/3) less the midpoint
    # rule's error on the quadratic x p: per cell of width d, d^3 (x p)''/24 = d^3/12, over
    # the plate W L d^2/12 with d = 1/s of the unit faces.
    s = 8
    surface = plate("quad", 4, 2, 4.0, 2.0)
    p = (3 + surface.coordinates[:, 0])[None]
    result = frame_contact(surface, p, subdivisions=s, estimator="rim")
    assert result["contact_area"][0] == pytest.approx(8.0, rel=1e-12)
    assert result["normal_force"][0] == pytest.approx(40.0, rel=1e-12)
    moment = 2 * (24 + 64 / 3) - 2 * 4 / (12 * s**2)
    assert result["centre_of_pressure"][0, 0] == pytest.approx(moment / 40, rel=1e-12)


def test_unknown_estimator():
    with pytest.raises(WearpostError, match="unknown contact-area estimator 'carea'"):
        contact_area(plate("quad", 2, 2), np.ones((1, 9)), "carea")


# ---------------------------------------------------------------------------------------
# Hertz, sphere on flat, quarter model, solved by ccx at 0.15, 0.3 and 0.6 mm


def hertz_areas(case: str) -> dict[str, np.ndarray]:
    frd = sample(f"{case}/{case}.frd")
    history = read(frd, surface=f"{frd.with_suffix('.inp')}:BEARING")
    quad = SurfaceQuadrature(history.surface)
    return {e: contact_area(quad, history.pressure, e) for e in AREA_ESTIMATORS}


@pytest.fixture(scope="module")
def hertz_errors() -> dict[str, dict[str, np.ndarray]]:
    """Relative area error against Hertz, per case, per estimator, per frame."""
    out = {}
    for case in HERTZ_CASES:
        theory = np.array(EXPECTED[case]["frame_quarter_contact_area_mm2"])
        out[case] = {e: a / theory - 1 for e, a in hertz_areas(case).items()}
    return out


@pytest.mark.parametrize(
    "case,frame",
    [
        ("hertz", 0), ("hertz", 1), ("hertz_030", 0), ("hertz_030", 1), ("hertz_060", 1),
        pytest.param(
            "hertz_060", 0,
            marks=pytest.mark.xfail(
                strict=True,
                reason="0.6 mm at half load: 2.6 elements per contact radius, rim +15.6 %",
            ),
        ),
    ],
)  # fmt: skip
def test_default_within_10_percent_of_hertz(hertz_errors, case, frame):
    # frame 0: half load, 1: full load (measured: +3.0 / +1.7 % at 0.15 mm, +4.5 / +0.4 %
    # at 0.3 mm, +15.6 / +6.5 % at 0.6 mm)
    assert EXPECTED[case]["element_size_mm"] in (0.15, 0.3, 0.6)
    assert abs(hertz_errors[case][AREA_ESTIMATORS[0]][frame]) <= 0.10


@pytest.mark.parametrize("case", HERTZ_CASES)
def test_centre_of_pressure_of_hertz(case):
    # The quarter contact's centre of pressure lies 3a/8 from each symmetry plane (the
    # integral of p0 sqrt(1 - r^2/a^2) r^2 cos(t) over the quarter disc over F/4): the rim
    # estimator's within 5 % at full load at every size.
    frd = sample(f"{case}/{case}.frd")
    history = read(frd, surface=f"{frd.with_suffix('.inp')}:BEARING")
    centre = frame_contact(history.surface, history.pressure)["centre_of_pressure"][-1]
    a = EXPECTED[case]["frame_hertz_a_mm"][-1]
    np.testing.assert_allclose(centre[:2], 3 * a / 8, rtol=0.05)


def test_default_is_the_best_and_converges(hertz_errors):
    # At full load: the default's error is the smallest at every size, and the finer meshes
    # are better than the coarsest; film and tributary converge monotonically (their
    # error is about one element ring).
    default = AREA_ESTIMATORS[0]
    for case in HERTZ_CASES:
        errs = {e: abs(v[-1]) for e, v in hertz_errors[case].items()}
        assert errs[default] == min(errs.values()), (case, errs)
    full = {e: [abs(hertz_errors[c][e][-1]) for c in HERTZ_CASES] for e in AREA_ESTIMATORS}
    assert max(full[default][:2]) < full[default][2]
    for e in ("film", "tributary"):
        assert full[e][0] < full[e][1] < full[e][2]


# ---------------------------------------------------------------------------------------
# every output names the estimator and carries the solver's totals beside wearpost's


@pytest.mark.parametrize("estimator", AREA_ESTIMATORS)
def test_outputs_name_the_estimator_and_hold_the_dat(tmp_path, estimator):
    frd = sample("hertz/hertz.frd")
    deck = f"{frd.with_suffix('.inp')}:BEARING"
    out = tmp_path / estimator
    proc = invoke_cli("run", frd, "--surface", deck, "--area-estimator", estimator, "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert f"contact area ({estimator})" in proc.stdout
    assert "solver (.dat): contact area" in proc.stdout
    (pair,) = read_contact_totals(frd.with_suffix(".dat"))
    history = read(frd, surface=deck)
    ours = frame_contact(history.surface, history.pressure, estimator=estimator)
    s = json.loads((out / "summary.json").read_text())
    assert s["contact_area_estimator"] == s["options"]["area_estimator"] == estimator
    solver = s["solver_totals"]
    assert solver["pairs"] == ["BEARING/BALL_SURF"]
    assert solver["contact_area"] == pytest.approx([pair.area.min(), pair.area.max()])
    rel = ours["contact_area"] / pair.area - 1
    assert solver["contact_area_difference"]["median"] == pytest.approx(np.median(rel))
    assert solver["contact_area_difference"]["worst"] == pytest.approx(rel[np.argmax(np.abs(rel))])
    with h5py.File(out / "hertz.h5") as f:
        fr = f["frames"]
        for name in ("contact_area", "normal_force", "centre_of_pressure"):
            assert fr[name].attrs["estimator"] == estimator
        np.testing.assert_allclose(fr["contact_area"][()], ours["contact_area"])
        units = {"contact_area": "mm^2", "normal_force": "N", "shear_force": "N"}
        for name, unit in units.items():
            assert fr[f"solver_{name}"].attrs["units"] == unit
            assert fr[f"solver_pair_{name}"].shape == (2, 1)
            assert json.loads(fr[f"solver_{name}"].attrs["pairs"]) == ["BEARING/BALL_SURF"]
        np.testing.assert_array_equal(fr["solver_contact_area"][()], pair.area)
        np.testing.assert_array_equal(fr["solver_normal_force"][()], pair.normal_force)
        np.testing.assert_array_equal(fr["solver_shear_force"][()], pair.shear_force)
        assert fr["solver_centre_of_pressure"].attrs["units"] == "mm"
        # the centres of pressure apart across the .dat's mean normal (one pair: its own)
        d = fr["centre_of_pressure"][()] - pair.centre_of_pressure
        n = pair.mean_normal / np.linalg.norm(pair.mean_normal, axis=1, keepdims=True)
        gap = np.linalg.norm(d - (d * n).sum(axis=1, keepdims=True) * n, axis=1)
    distance = solver["centre_of_pressure_distance"]
    assert distance["median"] == pytest.approx(np.median(gap), rel=1e-3)
    assert distance["worst"] == pytest.approx(gap.max(), rel=1e-3)


def test_no_dat_beside_means_no_solver_totals(tmp_path):
    frd = tmp_path / "hertz.frd"
    shutil.copy(sample("hertz/hertz.frd"), frd)
    proc = invoke_cli("run", frd, "-o", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert "solver (.dat)" not in proc.stdout and "warning" not in proc.stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["solver_totals"] is None
    with h5py.File(tmp_path / "out" / "hertz.h5") as f:
        assert not [k for k in f["frames"] if k.startswith("solver_")]


def test_config_chooses_the_estimator_and_refuses_an_unknown_one(tmp_path):
    frd = sample("hertz/hertz.frd")
    good, bad = tmp_path / "good.toml", tmp_path / "bad.toml"
    good.write_text('[options]\narea_estimator = "tributary"\n')
    bad.write_text('[options]\narea_estimator = "carea"\n')
    proc = invoke_cli("run", frd, "--config", good, "-o", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["contact_area_estimator"] == "tributary"
    assert s["config"]["options"]["area_estimator"] == "tributary"
    proc = run_cli("run", frd, "--config", bad, "-o", tmp_path / "no")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"wearpost: error: {bad}: area_estimator 'carea': give one of rim, film, tributary"
    ]
    assert not (tmp_path / "no").exists()


# ---------------------------------------------------------------------------------------
# the knee sample: two compartments, one .dat pair each


def test_knee_compartments_against_their_dat_pairs():
    # The knee deck's pairs MEDIAL/FEMUR_MEDIAL and LATERAL/FEMUR_LATERAL: with the two slave
    # surfaces as regions, each compartment carries its own pair's totals and the surface
    # their sum; in each compartment the default's area is nearer the .dat's than the
    # film's and the tributary's (median over the cycle's frames).
    frd = sample("knee/knee.frd")
    deck = frd.with_suffix(".inp")
    result = analyze(read(frd, surface=[f"{deck}:MEDIAL", f"{deck}:LATERAL"]))
    pairs = {p.slave: p for p in read_contact_totals(frd.with_suffix(".dat"))}
    assert sorted(result.regions) == sorted(pairs) == ["LATERAL", "MEDIAL"]
    total = pairs["MEDIAL"].area + pairs["LATERAL"].area
    np.testing.assert_allclose(result.frames["solver_contact_area"], total)
    cyc = result.cycle.frames
    history = result.history
    for name, region in result.regions.items():
        pair = pairs[name]
        np.testing.assert_array_equal(region.frames["solver_contact_area"], pair.area)
        touching = cyc[pair.area[cyc] > 0]
        errors = {}
        for estimator in AREA_ESTIMATORS:
            area = contact_area(region.surface, history.pressure[:, region.nodes], estimator)
            errors[estimator] = np.median(np.abs(area[touching] / pair.area[touching] - 1))
        assert errors["rim"] == min(errors.values()), (name, errors)


def test_rim_field_of_a_cycle_is_that_of_each_frame_alone():
    # rim_field reconstructs the frames of a block together (the knee's 216 frames go in
    # several blocks): every frame must get the bits it gets alone
    frd = sample("knee/knee.frd")
    history = read(frd, surface=f"{frd.with_suffix('.inp')}:BEARING")
    quad = SurfaceQuadrature(history.surface)
    whole = rim_field(quad, history.pressure)
    for k in range(history.n_frames):
        assert np.array_equal(rim_field(quad, history.pressure[k : k + 1])[0], whole[k]), k
