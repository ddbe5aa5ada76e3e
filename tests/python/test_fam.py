"""Exact Mamdani inference: against a sampled-universe centroid (scikit-fuzzy) and the rules' symmetry."""

from __future__ import annotations

import numpy as np
import pytest

from frac.calibration import load_calibration
from frac.fam import FlcFam, ScheduleFam, clipped_union_centroid

skfuzzy = pytest.importorskip("skfuzzy")


@pytest.fixture(scope="module")
def cal():
    """The paper's Table 1 (comfort.toml): the default calibration flattens the K_D sets."""
    return load_calibration("comfort")


@pytest.fixture(scope="module")
def schedule(cal):
    return ScheduleFam.from_calibration(cal.frac.schedule)


def _sampled_centroid(tris: np.ndarray, heights: np.ndarray, n: int = 400_001) -> float:
    lo, hi = tris[:, 0].min(), tris[:, 2].max()
    y = np.linspace(lo, hi, n)
    agg = np.zeros_like(y)
    for (left, peak, right), h in zip(tris, heights, strict=True):
        if h > 0:
            agg = np.maximum(agg, np.minimum(h, skfuzzy.trimf(y, [left, peak, right])))
    return float(skfuzzy.defuzz(y, agg, "centroid"))


def test_exact_centroid_matches_sampled_universe_within_1e_5_of_span():
    rng = np.random.default_rng(1)
    tris = np.array([[0.0, 1.0, 2.0], [1.0, 2.0, 3.0], [1.5, 2.5, 4.0], [3.0, 3.5, 4.0]])
    worst = 0.0
    for _ in range(60):
        heights = rng.uniform(0, 1, 4) * (rng.uniform(0, 1, 4) > 0.3)
        if heights.max() == 0:
            heights[0] = 0.5
        exact = clipped_union_centroid(tris, heights)
        worst = max(worst, abs(exact - _sampled_centroid(tris, heights)) / 4.0)
    assert worst <= 1e-5, f"exact vs sampled centroid differ by {worst:.2e} of span"


def test_single_fully_fired_symmetric_set_returns_its_peak(schedule):
    # z = -1, 0, +1 fire exactly one input set at 1 -> M/VB/M for lambda, M/VS/M for K_D
    assert schedule.gains(0.0) == pytest.approx((200 * 0.05, 800.0), rel=1e-12)
    assert schedule.gains(1.0) == pytest.approx((100 * 0.05, 1600.0), rel=1e-12)
    assert schedule.gains(-1.0) == pytest.approx((100 * 0.05, 1600.0), rel=1e-12)


def test_schedule_is_even_in_its_input(schedule):
    z = np.linspace(0, 1, 201)
    lam_p, kd_p = schedule.gains_many(z)
    lam_n, kd_n = schedule.gains_many(-z)
    assert np.max(np.abs(lam_p - lam_n)) < 1e-12
    assert np.max(np.abs(kd_p - kd_n)) < 1e-9


def test_schedule_gains_stay_inside_output_universes(schedule):
    lam, kd = schedule.gains_many(np.linspace(-1, 1, 2001))
    assert lam.min() >= 5.0 - 1e-12 and lam.max() <= 10.0 + 1e-12
    assert kd.min() >= 800.0 - 1e-9 and kd.max() <= 1600.0 + 1e-9


def test_schedule_input_saturates_instead_of_dividing_near_zero(schedule):
    assert schedule.input_of(0.0, 0.0) == 1.0  # 0/0 is defined
    assert schedule.input_of(0.0, -1e-9) == 1.0
    assert schedule.input_of(1e-12, 1.0) == -1.0  # -ė·e < 0 -> -1
    assert schedule.input_of(0.01, -0.5) == pytest.approx(0.5)  # -ė/e = 50 1/s, SF1 = 100
    assert schedule.input_of(-0.01, -0.5) == pytest.approx(-0.5)


def test_gains_are_continuous_through_a_zero_crossing_of_the_error(schedule):
    # e(t) = 0.01 cos(2π t), crossing zero at t = 0.25 with ė ≠ 0
    t = np.linspace(0.2, 0.3, 2001)
    e = 0.01 * np.cos(2 * np.pi * t)
    e_dot = -0.02 * np.pi * np.sin(2 * np.pi * t)
    kd = np.array([schedule.gains(schedule.input_of(a, b))[1] for a, b in zip(e, e_dot, strict=True)])
    # a jump to the Z rule (VS) would be 800 N s/m in one sample; continuity keeps steps small
    assert np.max(np.abs(np.diff(kd))) < 20.0, "K_D jumps at the zero crossing"


def test_flc_is_odd_and_zero_at_rest(cal):
    flc = FlcFam.from_calibration(cal.flc)
    assert flc.force(0.0, 0.0) == pytest.approx(0.0, abs=1e-9)
    rng = np.random.default_rng(2)
    for e, d in rng.uniform(-0.08, 0.08, (50, 2)) * [1, 10]:
        assert flc.force(-e, -d) == pytest.approx(-flc.force(e, d), abs=1e-9)
    assert flc.force(1.0, 1.0) == pytest.approx(cal.flc.force_range_n)  # PB/PB -> PB peak


def test_flc_force_grows_with_error(cal):
    flc = FlcFam.from_calibration(cal.flc)
    forces = [flc.force(e, 0.0) for e in np.linspace(-0.05, 0.05, 101)]
    assert np.all(np.diff(forces) >= -1e-9)


def test_dense_table_is_within_1e_6_of_span_of_the_exact_centroid(schedule):
    from frac.fam import dense_lookup

    table_l, table_k = schedule.dense_tables()
    z = np.random.default_rng(3).uniform(-1, 1, 20_000)
    exact_l, exact_k = schedule.gains_many(z)
    dense_l = np.array([dense_lookup(v, table_l) for v in z]) * schedule.sf2_lambda
    dense_k = np.array([dense_lookup(v, table_k) for v in z]) * schedule.sf2_kd
    err_l = np.max(np.abs(dense_l - exact_l)) / (exact_l.max() - exact_l.min())
    err_k = np.max(np.abs(dense_k - exact_k)) / (exact_k.max() - exact_k.min())
    assert err_l < 1e-6 and err_k < 1e-6, (err_l, err_k)
