"""The kernel against docs/method.md section 7's closed forms (to 1e-9) and, by property tests,
against the plain-numpy reference in tests/reference.py."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import reference_fields

from wearpost import kernel
from wearpost.errors import WearpostError
from wearpost.kernel import crossing_fields

Z = np.array([[0.0, 0.0, 1.0]])


def path_history(points, pressure=1.0):
    """One node on a plane z=0 (normal +z) following ``points`` (K, 2) of accumulated slip."""
    pts = np.asarray(points, float)
    s = np.zeros((len(pts), 1, 3))
    s[:, 0, :2] = pts
    return np.full((len(pts), 1), pressure), s


def circle(n_inc, radius=1.0, turns=1.0):
    t = np.linspace(0.0, 2 * np.pi * turns, n_inc + 1)
    return np.stack([radius * np.cos(t), radius * np.sin(t)], axis=1)


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 135.0, 179.0])
def test_straight_and_reciprocating_slip(angle):
    u = np.array([np.cos(np.deg2rad(angle)), np.sin(np.deg2rad(angle))])
    stroke = np.linspace(0, 2.0, 11)
    back_and_forth = np.concatenate([stroke, stroke[::-1][1:], stroke[1:]])
    p, s = path_history(back_and_forth[:, None] * u, pressure=3.0)
    f = crossing_fields(p, s, Z)
    assert f["sigma_star"][0] == pytest.approx(0.0, abs=1e-9)
    assert f["cross_shear"][0] == pytest.approx(0.0, abs=1e-9)
    assert f["dominant_orientation"][0] == pytest.approx(np.deg2rad(angle) % np.pi, abs=1e-9)
    # Lambda = p * path length (3 strokes of 2.0)
    assert f["tribological_intensity"][0] == pytest.approx(3.0 * 6.0, rel=1e-12)
    assert f["n_active"][0] == 30


def test_uniform_circular_slip_tends_to_worst_case():
    p, s = path_history(circle(4000))
    f = crossing_fields(p, s, Z)
    assert f["sigma_star"][0] == pytest.approx(1.0, abs=1e-3)
    assert f["cross_shear"][0] == pytest.approx(0.5, abs=1e-9)
    # chord length of a 4000-gon of radius 1
    assert f["tribological_intensity"][0] == pytest.approx(4000 * 2 * np.sin(np.pi / 4000))


@pytest.mark.parametrize("orientation", ["axial", "paper"])
@pytest.mark.parametrize("n", [2, 10, 64])
def test_two_perpendicular_strokes(n, orientation):
    # stroke 1 along y (90 deg) with pressure 3, stroke 2 along x with pressure 1, unit steps
    w1, w2 = 3.0, 1.0
    pts = [(0.0, 0.0)] + [(0.0, float(j)) for j in range(1, n // 2 + 1)]
    pts += [(float(j), n // 2) for j in range(1, n // 2 + 1)]
    p, s = path_history(pts)
    p[: n // 2 + 1] = w1
    p[n // 2 + 1 :] = w2
    # the junction increment averages w1 and w2 under the trapezoid rule; use the end rule
    f = crossing_fields(p, s, Z, pressure_rule="end", orientation=orientation)
    if orientation == "axial":
        assert f["dominant_orientation"][0] == pytest.approx(np.pi / 2, abs=1e-9)
        assert f["sigma_star"][0] == pytest.approx(np.sqrt(6) * w2 / (w1 + w2), abs=1e-9)
    assert f["cross_shear"][0] == pytest.approx(w2 / (w1 + w2), abs=1e-9)


def test_refining_increments_keeps_fields():
    coarse = crossing_fields(*path_history(circle(400, turns=0.5)), Z)
    fine = crossing_fields(*path_history(circle(4000, turns=0.5)), Z)
    for name in ("sigma_star", "cross_shear"):
        assert fine[name][0] == pytest.approx(coarse[name][0], rel=1e-3)
    assert fine["tribological_intensity"][0] == pytest.approx(np.pi, rel=1e-5)
    assert coarse["tribological_intensity"][0] == pytest.approx(np.pi, rel=1e-5)


def test_flat_plate_constant_pressure():
    # Lambda = p L for every node of a plate sliding a distance L along x
    k, n, p0, length = 21, 5, 2.5, 4.0
    s = np.zeros((k, n, 3))
    s[:, :, 0] = np.linspace(0, length, k)[:, None]
    f = crossing_fields(np.full((k, n), p0), s, np.tile(Z, (n, 1)))
    np.testing.assert_allclose(f["tribological_intensity"], p0 * length, rtol=1e-12)
    np.testing.assert_allclose(f["sliding_distance"], length, rtol=1e-12)


def test_open_contact_does_not_count():
    # in contact 0-2, open 2-4 (slip jumps while open), in contact again 4-6
    pts = [(0, 0), (1, 0), (2, 0), (9, 0), (20, 0), (21, 0), (22, 0)]
    p, s = path_history(pts)
    p[3, 0] = 0.0
    f = crossing_fields(p, s, Z, pressure_rule="end")
    assert f["sliding_distance"][0] == pytest.approx(4.0)
    assert f["n_active"][0] == 4


def test_normal_slip_is_removed_and_ml_axis_sets_zero():
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.0, 2.0, 1.0]])
    s = pts[:, None, :]
    f = crossing_fields(np.ones((3, 1)), s, Z, ml_axis=(0.0, 1.0, 0.0))
    assert f["tribological_intensity"][0] == pytest.approx(2.0)
    assert f["dominant_orientation"][0] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(np.abs(f["pmo_direction"][0]), [0, 1, 0], atol=1e-12)


def test_ml_axis_along_normal_is_an_error():
    with pytest.raises(WearpostError, match="ml-axis"):
        crossing_fields(*path_history(circle(8)), Z, ml_axis=(0, 0, 1))


def test_axis_angles_are_numpys_arctan2_folded_to_half_a_turn():
    """The kernel's own atan of an increment's direction against numpy's arctan2 folded to
    [0, pi), to 1 ulp of pi: the axes and the diagonals of each quadrant, signed zeros, the
    bounds of the atan's reduction, angles a rounding below pi (which fold to 0) and seeded
    random directions from 1e-150 to 1e150 long."""
    rng = np.random.default_rng(7)
    edges = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (-0.0, 1.0), (1.0, -0.0),
             (-1.0, -0.0), (-0.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0),
             (1.0, 0.66), (1.0, np.nextafter(0.66, 1)), (1.0, 1 + np.sqrt(2)), (-1.0, 1e-300),
             (1.0, -1e-300), (-1e-200, 1e-200), (3e-300, -5e-300)]  # fmt: skip
    scale = 10.0 ** rng.uniform(-150, 150, 20000)
    u = np.r_[[e[0] for e in edges], rng.normal(size=scale.size) * scale]
    v = np.r_[[e[1] for e in edges], rng.normal(size=scale.size) * scale]
    theta = u.copy()
    kernel._axis_angles(theta, v, len(u))
    expected = np.arctan2(v, u)
    expected[expected < 0.0] += np.pi
    expected[expected >= np.pi] = 0.0
    np.testing.assert_allclose(theta, expected, rtol=0.0, atol=np.spacing(np.pi))
    assert ((theta >= 0.0) & (theta < np.pi)).all()


@st.composite
def histories(draw):
    k = draw(st.integers(2, 12))
    n = draw(st.integers(1, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    p = rng.uniform(-0.5, 2.0, (k, n))  # negatives: clipped, and open increments
    p[rng.random((k, n)) < 0.2] = 0.0
    s = np.cumsum(rng.normal(0, 1, (k, n, 3)), axis=0)
    normals = rng.normal(0, 1, (n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    axis = rng.normal(0, 1, 3)
    return p, s, normals, axis, rng.normal(0, 1, (k, n))


@settings(max_examples=150, deadline=None)
@given(histories(), st.booleans(), st.booleans(), st.sampled_from([0.0, 0.3]))
@pytest.mark.slow
def test_kernel_matches_numpy_reference(h, end_rule, paper, p_min):
    p, s, normals, axis, tau = h
    e1 = axis - (normals @ axis)[:, None] * normals
    if (np.linalg.norm(e1, axis=1) < 1e-3 * np.linalg.norm(axis)).any():
        return  # axis (nearly) normal to the surface: an error case, tested above
    f = crossing_fields(
        p, s, normals, axis, "end" if end_rule else "trapezoid", "paper" if paper else "axial",
        1e-9, p_min, tau,
    )  # fmt: skip
    r = reference_fields(p, s, normals, axis, end_rule, paper, 1e-9, p_min, tau)
    # the one-pass kernel (algebraic doubled angles) against the reference's trigonometry:
    # equal to rounding, 1e-12 relative; the atol is for fields the reference gives as 0
    np.testing.assert_allclose(f["frictional_work"], r["work"], rtol=1e-12)
    np.testing.assert_allclose(f["tribological_intensity"], r["lam"], rtol=1e-12)
    np.testing.assert_array_equal(f["n_active"], r["n"])
    np.testing.assert_allclose(f["sliding_distance"], r["dist"], rtol=1e-12)
    np.testing.assert_allclose(f["cross_shear"], r["cs"], rtol=1e-12, atol=1e-13)
    assert (f["cross_shear"] >= 0).all()  # CS^m of a law must not see a rounding -1e-17
    np.testing.assert_allclose(f["sigma_star"], r["sigma_star"], rtol=1e-12, atol=1e-13)
    # orientations are angles: compare on the circle of axes
    diff = np.angle(np.exp(2j * (f["dominant_orientation"] - r["thetabar"]))) / 2
    np.testing.assert_allclose(diff, 0.0, atol=1e-13)


@settings(max_examples=50, deadline=None)
@given(histories(), st.booleans(), st.booleans(), st.integers(0, 2**32 - 1))
def test_a_node_has_the_same_bits_in_any_block_with_or_without_shear(h, end_rule, paper, seed):
    """The kernel sweeps blocks of nodes, in threads on a large surface, and sums the frictional
    work in the same pass: a node's fields must not depend on its block, its place in it, its
    thread or the shear."""
    p, s, normals, _, tau = h
    axis = np.array([1.0, 0.0, 0.0])
    if (np.linalg.norm(axis - (normals @ axis)[:, None] * normals, axis=1) < 1e-3).any():
        return
    order = np.random.default_rng(seed).permutation(p.shape[1])
    rules = ("end" if end_rule else "trapezoid", "paper" if paper else "axial", 1e-9, 0.3)
    a = crossing_fields(p, s, normals, axis, *rules, tau)
    b = crossing_fields(p[:, order], s[:, order], normals[order], axis, *rules, tau[:, order])
    c = crossing_fields(p, s, normals, axis, *rules)
    reps = 2 * kernel._THREAD_NODES // p.shape[1] + 1  # two threads or more, many blocks
    tiled = (np.tile(p, (1, reps)), np.tile(s, (1, reps, 1)), np.tile(normals, (reps, 1)))
    big = crossing_fields(*tiled, axis, *rules, np.tile(tau, (1, reps)))
    assert set(a) == set(c) | {"frictional_work"}
    for name, value in a.items():
        np.testing.assert_array_equal(b[name], value[order])
        np.testing.assert_array_equal(big[name], np.concatenate([value] * reps))
        if name in c:
            np.testing.assert_array_equal(c[name], value)


@settings(max_examples=50, deadline=None)
@given(histories(), st.floats(0.1, 10.0), st.floats(0.1, 10.0))
def test_sigma_star_and_cs_are_scale_invariant(h, kp, ks):
    p, s, normals, _, _ = h
    axis = np.array([1.0, 0.0, 0.0])
    if (np.linalg.norm(axis - (normals @ axis)[:, None] * normals, axis=1) < 1e-3).any():
        return
    a = crossing_fields(p, s, normals, axis, slip_tol=1e-12)
    b = crossing_fields(kp * p, ks * s, normals, axis, slip_tol=1e-12)
    np.testing.assert_allclose(b["sigma_star"], a["sigma_star"], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(b["cross_shear"], a["cross_shear"], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(
        b["tribological_intensity"], kp * ks * a["tribological_intensity"], rtol=1e-10
    )


def test_a_long_cycle_goes_in_chunks_of_nodes_with_the_same_bits():
    """Over 2**17 / (K - 1) nodes the kernel takes the surface in chunks; a node's fields are
    those it has alone, and the reference's."""
    rng = np.random.default_rng(12)
    k, n = 1001, 400  # chunks of 131 nodes
    p = rng.uniform(-0.5, 2.0, (k, n))
    s = np.cumsum(rng.normal(0, 1, (k, n, 3)), axis=0)
    normals = np.tile([0.0, 0.6, 0.8], (n, 1))
    assert n > kernel._CHUNK_INCREMENTS // (k - 1)
    f = crossing_fields(p, s, normals, slip_tol=1e-9)
    r = reference_fields(p[:, :3], s[:, :3], normals[:3], slip_tol=1e-9)
    np.testing.assert_allclose(f["sigma_star"][:3], r["sigma_star"], rtol=1e-12)
    for i in rng.choice(n, 20, replace=False):
        alone = crossing_fields(p[:, [i]], s[:, [i]], normals[[i]], slip_tol=1e-9)
        for name, value in alone.items():
            np.testing.assert_array_equal(f[name][i], value[0])
