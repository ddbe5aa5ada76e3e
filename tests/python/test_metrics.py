"""Ride/handling metrics on signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from frac.calibration import load_calibration
from frac.metrics import (
    HEADLINE_KEYS,
    RIDE_METRIC_KEYS,
    MetricsError,
    chatter_reversals,
    chatter_rms_n_per_s,
    gap_loss,
    peak_abs,
    residual_deflection_m,
    ride_metrics,
    rms,
    sample_rate_hz,
    settling_time_s,
    tyre_load_rms_ratio,
    tyre_unload_peak_ratio,
)

FS = 1000.0


def _time(duration_s: float) -> np.ndarray:
    return np.arange(round(duration_s * FS)) / FS


# --- amplitude ------------------------------------------------------------------------


def test_rms_of_sine_is_amplitude_over_root_two_and_peak_is_amplitude() -> None:
    t = _time(4.0)  # 8 whole periods of 2 Hz, endpoint excluded
    x = 0.03 * np.sin(2 * np.pi * 2.0 * t)
    assert rms(x) == pytest.approx(0.03 / math.sqrt(2), rel=1e-12)
    assert peak_abs(-x) == pytest.approx(0.03, rel=1e-12)  # a sample falls on every crest
    both = np.column_stack([x, 2 * x + 0.01])
    assert np.asarray(rms(both)) == pytest.approx([0.03 / math.sqrt(2), math.sqrt(0.06**2 / 2 + 0.01**2)])


def test_non_uniform_time_is_refused() -> None:
    t = _time(1.0)
    assert sample_rate_hz(t) == pytest.approx(1000.0)
    t[500] += 1e-4
    with pytest.raises(MetricsError, match="uniformly sampled"):
        sample_rate_hz(t)


# --- settling -------------------------------------------------------------------------


def test_settling_time_of_decaying_exponential_is_tau_ln_50() -> None:
    t = _time(5.0)
    tau = 0.4
    x = 0.05 * np.exp(-t / tau)
    # 2 % band of the 0.05 peak around 0: 0.05 exp(-t/τ) = 0.001  ->  t = τ ln 50 = 1.5648 s
    assert settling_time_s(t, x, band_percent=2.0, target=0.0) == pytest.approx(tau * math.log(50.0), abs=1e-5)
    assert settling_time_s(t, x, band_abs=0.005, target=0.0) == pytest.approx(tau * math.log(10.0), abs=1e-5)


def test_settling_time_of_damped_oscillation_lies_within_last_envelope_period() -> None:
    t = _time(10.0)
    zeta, wn = 0.2, 2 * np.pi * 1.2
    wd = wn * math.sqrt(1 - zeta**2)
    x = 1.0 + np.exp(-zeta * wn * t) * np.cos(wd * t)  # settles to 1 with overshoot
    ts = settling_time_s(t, x)  # target = final value, 2 % of the peak deviation (1.0)
    envelope_crossing = math.log(50.0) / (zeta * wn)  # 2.594 s
    assert envelope_crossing - math.pi / wd <= ts <= envelope_crossing


def test_settling_time_edge_cases() -> None:
    t = _time(2.0)
    assert settling_time_s(t, np.zeros(t.size), band_abs=0.1) == 0.0  # never leaves the band
    assert math.isnan(settling_time_s(t, t.copy(), band_abs=0.1, target=0.0))  # still outside at the end
    with pytest.raises(MetricsError, match="band_percent"):
        settling_time_s(t, t, band_percent=0.0)


# --- working space --------------------------------------------------------------------


def test_gap_loss_flags_only_the_corner_that_does_not_return() -> None:
    t = _time(6.0)
    decay = 0.04 * np.exp(-t / 0.3) * np.cos(2 * np.pi * 1.5 * t)
    stuck = decay + 0.005 * (1 - np.exp(-t / 0.3))  # settles 5 mm away from zero
    deflection = np.column_stack([decay, stuck, -decay, decay])
    residual = np.asarray(residual_deflection_m(t, deflection, tail_s=0.5))
    assert residual == pytest.approx([0.0, 0.005, 0.0, 0.0], abs=1e-6)
    assert gap_loss(t, deflection, tolerance_m=0.002).tolist() == [False, True, False, False]
    assert gap_loss(t, deflection, tolerance_m=0.006).tolist() == [False, False, False, False]


# --- road holding ---------------------------------------------------------------------


def test_tyre_load_ratios_of_sinusoidal_dynamic_load() -> None:
    t = _time(2.0)
    static = np.array([3000.0, 3000.0, 2500.0, 2500.0])
    dynamic = np.column_stack([0.3 * s * np.sin(2 * np.pi * 5.0 * t) for s in static])
    dynamic[:, 3] = np.minimum(dynamic[:, 3], 0.1 * 2500.0)  # clipped positive half: unload still 0.3
    ratio = tyre_load_rms_ratio(dynamic, static)
    assert ratio[:3] == pytest.approx([0.3 / math.sqrt(2)] * 3, rel=1e-9)
    assert tyre_unload_peak_ratio(dynamic, static) == pytest.approx([0.3] * 4, rel=1e-9)
    with pytest.raises(MetricsError, match="static_load_n"):
        tyre_load_rms_ratio(dynamic, np.array([3000.0, 0.0, 1.0, 1.0]))


# --- actuator -------------------------------------------------------------------------


def test_chatter_rms_of_ramp_is_its_slope() -> None:
    t = _time(1.0)
    force = np.column_stack([2500.0 * t, -800.0 * t])
    assert np.asarray(chatter_rms_n_per_s(t, force)) == pytest.approx([2500.0, 800.0], rel=1e-9)


def test_chatter_rms_of_sine_is_amplitude_omega_over_root_two() -> None:
    t = _time(2.0)
    f, amplitude = 3.0, 1000.0
    force = amplitude * np.sin(2 * np.pi * f * t)
    # first difference of a sampled sine: amplitude (2/dt) sin(ω dt / 2), within 0.01 % of A ω here
    assert chatter_rms_n_per_s(t, force) == pytest.approx(amplitude * 2 * np.pi * f / math.sqrt(2), rel=1e-3)


def test_chatter_reversals_count_switching_not_smooth_oscillation() -> None:
    t = _time(2.0)
    smooth = 4000.0 * np.sin(2 * np.pi * 10.0 * t)  # full-scale 10 Hz: smooth, must count 0
    spikes = 500.0 * np.sin(2 * np.pi * 1.0 * t)
    spikes[[100, 300, 700, 900, 1200, 1500, 1800]] += 100.0  # 7 isolated one-sample spikes of 100 N
    chatter = 300.0 * np.sin(2 * np.pi * 1.0 * t) + 40.0 * (-1.0) ** np.arange(t.size)  # ±40 N every sample
    counts = chatter_reversals(t, np.column_stack([smooth, spikes, chatter]))
    assert counts.tolist() == [0, 7, t.size - 2]


# --- the whole run --------------------------------------------------------------------


@pytest.fixture(scope="module")
def synthetic_run() -> dict[str, np.ndarray]:
    t = _time(12.0)
    ramp_in = np.clip((t - 0.5) / 0.25, 0.0, 1.0)
    bounce = 0.05 * ramp_in
    acc = 0.8 * np.sin(2 * np.pi * 5.0 * t)
    deflection = np.column_stack([0.02 * np.exp(-t) * np.sin(2 * np.pi * 1.3 * t)] * 4)
    deflection[:, 2] += 0.004
    static = np.array(load_calibration().vehicle.static_tyre_load_n())
    tyre = 0.1 * static * np.sin(2 * np.pi * 9.0 * t)[:, None]
    force = np.column_stack([1000.0 * np.sin(2 * np.pi * 1.0 * t) * (k + 1) for k in range(4)])
    return {"t": t, "bounce": bounce, "acc": acc, "deflection": deflection, "static": static, "tyre": tyre,
            "force": force}


def test_ride_metrics_returns_every_stable_key_with_consistent_values(synthetic_run: dict[str, np.ndarray]) -> None:
    r = synthetic_run
    t = r["t"]
    out = ride_metrics(
        t, r["bounce"], 0.1 * r["bounce"], 0.0 * t, r["acc"], 2 * r["acc"], 0.0 * t,
        r["deflection"], r["tyre"], r["static"], r["force"],
    )
    assert tuple(out) == RIDE_METRIC_KEYS
    assert all(isinstance(v, float) for v in out.values())
    assert set(HEADLINE_KEYS) <= set(out)
    assert out["bounce_peak_m"] == pytest.approx(0.05)
    assert out["pitch_peak_rad"] == pytest.approx(0.005)
    assert out["bounce_acc_rms_m_s2"] == pytest.approx(0.8 / math.sqrt(2), rel=1e-9)
    assert out["pitch_acc_rms_rad_s2"] == pytest.approx(1.6 / math.sqrt(2), rel=1e-9)
    # Wk at 5 Hz is 1.039; the 0.4 Hz high-pass start-up transient costs < 1 % over 12 s
    assert out["bounce_acc_wk_rms_m_s2"] == pytest.approx(1.039 * 0.8 / math.sqrt(2), rel=0.01)
    assert out["vdv_m_s175"] == pytest.approx(1.039 * 0.8 * (3 / 8 * 12.0) ** 0.25, rel=0.01)
    assert out["bounce_settling_s"] == pytest.approx(0.5 + 0.25 * 0.98, abs=1e-6)  # ramp enters the 2 % band
    assert out["deflection_residual_m_RL"] == pytest.approx(0.004, abs=1e-6)
    assert out["gap_loss_corners"] == 1.0
    d = r["deflection"]
    assert out["deflection_rms_m_RL"] == pytest.approx(float(np.sqrt(np.mean(d[:, 2] ** 2))), rel=1e-12)
    assert out["deflection_rms_m_RL"] > out["deflection_rms_m_FL"]  # the 4 mm offset counts as travel
    assert out["deflection_rms_m_max"] == out["deflection_rms_m_RL"]
    assert out["deflection_peak_m_FL"] == pytest.approx(float(np.max(np.abs(d[:, 0]))), rel=1e-12)
    assert out["tyre_load_rms_ratio_max"] == pytest.approx(0.1 / math.sqrt(2), rel=1e-3)
    assert out["force_peak_n_RR"] == pytest.approx(4000.0) and out["force_peak_n_max"] == pytest.approx(4000.0)
    assert out["chatter_rms_n_per_s_FL"] == pytest.approx(1000.0 * 2 * math.pi / math.sqrt(2), rel=1e-3)
    assert out["chatter_reversals_total"] == 0.0


def test_gap_loss_is_reported_only_for_a_transient_road(synthetic_run: dict[str, np.ndarray]) -> None:
    r = synthetic_run
    t = r["t"]
    args = (t, r["bounce"], 0.0 * t, 0.0 * t, r["acc"], 0.0 * t, 0.0 * t, r["deflection"], r["tyre"], r["static"],
            r["force"])  # fmt: skip
    random_road = ride_metrics(*args, transient_road=False)
    assert "gap_loss_corners" not in random_road
    assert tuple(random_road) == tuple(k for k in RIDE_METRIC_KEYS if k != "gap_loss_corners")
    assert random_road["deflection_residual_m_RL"] == pytest.approx(0.004, abs=1e-6)  # the measurement stays


def test_ride_metrics_rejects_wrong_shapes_with_one_line(synthetic_run: dict[str, np.ndarray]) -> None:
    r = synthetic_run
    t = r["t"]
    with pytest.raises(MetricsError, match=r"'deflection_m' must have shape \(12000, 4\)") as info:
        ride_metrics(t, r["bounce"], t, t, t, t, t, r["deflection"][:, :3], r["tyre"], r["static"], r["force"])
    assert "\n" not in str(info.value)
    with pytest.raises(MetricsError, match="'roll_rad' must have 12000 samples"):
        ride_metrics(t, r["bounce"], t, t[:-1], t, t, t, r["deflection"], r["tyre"], r["static"], r["force"])
