"""Eq. 5 with increments of unequal size (docs/method.md sections 3.3 and 7.5): the kernel's
``measure`` against the plain-numpy reference, the invariance of sigma* when increments are
cut unevenly, and the paper's eq. 5 wherever the increments are equal."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paths import sample
from reference import reference_fields

import wearpost
from wearpost.errors import WearpostError
from wearpost.kernel import SIGMA_MEASURES, crossing_fields

Z = np.array([[0.0, 0.0, 1.0]])
#: the fields of a node that depend on the path and the pressures only, whatever the cut
PATH_FIELDS = ("tribological_intensity", "sigma_star", "cross_shear", "sliding_distance")


def strokes(n1: int, n2: int, t2: float = 1.0):
    """3 mm along y in n1 increments, then 1 mm along x in n2 (pressure 1, end rule): times
    0..1 for the first stroke and 1..1 + t2 for the second."""
    pts = [(0.0, 3.0 * j / n1) for j in range(n1 + 1)] + [(j / n2, 3.0) for j in range(1, n2 + 1)]
    s = np.zeros((len(pts), 1, 3))
    s[:, 0, :2] = pts
    time = np.r_[np.linspace(0, 1, n1 + 1), 1 + t2 * np.arange(1, n2 + 1) / n2]
    return np.ones((len(pts), 1)), s, time


def sigma_star(history, measure: str) -> float:
    p, s, time = history
    fields = crossing_fields(p, s, Z, pressure_rule="end", measure=measure, time=time)
    return fields["sigma_star"][0]


def test_the_second_stroke_cut_finer_in_the_same_time_keeps_sigma_star():
    # sqrt(6) w2 / (w1 + w2) = sqrt(6) / 4 for 3 and 1 mm cut alike (docs/method.md 7.3)
    alike, finer = strokes(10, 10), strokes(10, 20)  # the same motion, cut twice as fine
    assert sigma_star(alike, "count") == pytest.approx(np.sqrt(6) / 4, abs=1e-12)
    assert sigma_star(alike, "time") == pytest.approx(np.sqrt(6) / 4, abs=1e-12)
    assert sigma_star(finer, "time") == pytest.approx(np.sqrt(6) / 4, abs=1e-12)
    # per mm of sliding the second stroke is a quarter of the path, not half: 4 x 3/4 x 1/4
    assert sigma_star(alike, "sliding") == pytest.approx(np.sqrt(3) / 2, abs=1e-12)
    assert sigma_star(finer, "sliding") == pytest.approx(np.sqrt(3) / 2, abs=1e-12)
    # the literal n_i moves it: 0.530 (docs/method.md 3.5)
    assert sigma_star(finer, "count") == pytest.approx(np.sqrt(9 / 32), abs=1e-12)
    # the same path driven twice as slowly over its second stroke is another motion in
    # time: its 20 increments as long as the first stroke's, eq. 5 as the paper writes it
    slow = strokes(10, 20, t2=2.0)
    assert sigma_star(slow, "time") == pytest.approx(sigma_star(finer, "count"), abs=1e-12)


@st.composite
def timed_histories(draw):
    k = draw(st.integers(2, 12))
    n = draw(st.integers(1, 30))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    p = rng.uniform(-0.5, 2.0, (k, n))
    p[rng.random((k, n)) < 0.2] = 0.0
    s = np.cumsum(rng.normal(0, 1, (k, n, 3)), axis=0)
    normals = rng.normal(0, 1, (n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[:, 0] *= 0.3  # keep the x axis off the normals
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    time = np.cumsum(rng.uniform(0.01, 3.0, k))
    return p, s, normals, time


@settings(max_examples=100, deadline=None)
@given(timed_histories(), st.sampled_from(sorted(SIGMA_MEASURES)), st.booleans(), st.booleans())
def test_kernel_matches_numpy_reference_for_every_measure(h, measure, end_rule, paper):
    p, s, normals, time = h
    rules = ("end" if end_rule else "trapezoid", "paper" if paper else "axial")
    f = crossing_fields(p, s, normals, (1, 0, 0), *rules, 1e-9, measure=measure, time=time)
    r = reference_fields(p, s, normals, (1, 0, 0), end_rule, paper, 1e-9,
                         measure=measure, time=time)  # fmt: skip
    np.testing.assert_allclose(f["sigma_star"], r["sigma_star"], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(f["tribological_intensity"], r["lam"], rtol=1e-12)


def cut(p, s, time, rng, pieces: int, same_fractions: bool):
    """The history with each increment cut into 1..pieces parts along its own straight slip;
    the new frames have the end pressure where the node is in contact at the start (so the
    end rule sees the same p over every part) and 0 where not (no part counts); the times cut
    at the slip's fractions, or at fractions of their own."""
    rows_p, rows_s, rows_t = [p[:1]], [s[:1]], [time[:1]]
    for j in range(1, len(time)):
        m = int(rng.integers(1, pieces + 1))
        f = np.sort(rng.uniform(0, 1, m - 1))
        g = f if same_fractions else np.sort(rng.uniform(0, 1, m - 1))
        inside = np.where(p[j - 1 : j] > 0, p[j : j + 1], 0.0)
        for a, b in zip(np.r_[f, 1.0], np.r_[g, 1.0], strict=True):
            rows_p.append(inside if a < 1.0 else p[j : j + 1])
            rows_s.append(s[j - 1 : j] + a * (s[j : j + 1] - s[j - 1 : j]))
            rows_t.append([time[j - 1] + b * (time[j] - time[j - 1])])
    return np.concatenate(rows_p), np.concatenate(rows_s), np.concatenate(rows_t)


@settings(max_examples=100, deadline=None)
@given(timed_histories(), st.integers(0, 2**32 - 1), st.integers(2, 5))
def test_an_uneven_cut_keeps_every_path_field_with_time_and_sliding(h, seed, pieces):
    p, s, normals, time = h
    rng = np.random.default_rng(seed)
    for measure, same in (("time", True), ("sliding", False)):
        a = crossing_fields(p, s, normals, (1, 0, 0), "end", measure=measure, time=time)
        p2, s2, t2 = cut(p, s, time, rng, pieces, same)
        b = crossing_fields(p2, s2, normals, (1, 0, 0), "end", measure=measure, time=t2)
        for name in PATH_FIELDS:
            np.testing.assert_allclose(b[name], a[name], rtol=1e-9, atol=1e-12, err_msg=name)


def test_equal_increments_give_the_papers_eq5_on_a_real_cycle():
    # sks_eight: 32 increments of 1/32 each, so time is the literal count to rounding
    history = wearpost.read(sample("sks/sks_eight.frd"))
    by = {m: wearpost.analyze(history, sigma_measure=m).fields for m in ("time", "count")}
    np.testing.assert_allclose(by["time"]["sigma_star"], by["count"]["sigma_star"], rtol=1e-12)
    assert by["time"]["sigma_star"].max() > 0.5


def test_a_time_that_does_not_grow_is_an_error_for_the_time_measure_only():
    p, s, time = strokes(3, 3)
    time[4] = time[3]
    with pytest.raises(WearpostError, match=r"frame 4 \(t = 1\) does not come after frame 3"):
        crossing_fields(p, s, Z, measure="time", time=time, source="case.frd")
    for measure in ("sliding", "count"):
        crossing_fields(p, s, Z, measure=measure, time=time)
