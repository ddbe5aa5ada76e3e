"""The adaptive frequency grid of ``frac frf``: where it adds points, and that it resolves the peaks it must."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from frac.cli import main
from frac.frf.closed_loop import measure_frequency_responses
from frac.frf.grid import adaptive_start_grid, log_grid, merge, mode_points, refinement_points
from frac.linear_model import LinearFullCar


def test_log_grid_has_the_asked_density_and_both_ends() -> None:
    f = log_grid(0.5, 20.0, 6)
    assert f[0] == pytest.approx(0.5) and f[-1] == pytest.approx(20.0)
    assert len(f) == round(math.log2(40.0) * 6) + 1
    assert np.allclose(np.diff(np.log2(f)), 1 / 6, rtol=0.02)


def test_mode_points_span_each_half_power_band(calibration) -> None:
    pts = mode_points(calibration, 0.5, 20.0)
    for m in LinearFullCar.from_calibration(calibration).modes():
        lo, hi = m.damped_frequency_hz * (1 - m.damping_ratio), m.damped_frequency_hz * (1 + m.damping_ratio)
        inside = pts[(pts >= lo * 0.999) & (pts <= hi * 1.001)]
        assert len(inside) >= 5, m.name


def test_merge_drops_points_within_one_percent() -> None:
    out = merge([1.0, 2.0], [1.005, 1.5, 2.01])
    assert out.tolist() == [1.0, 1.5, 2.0]


def test_refinement_adds_midpoints_only_where_gain_or_phase_steps() -> None:
    f = np.array([1.0, 2.0, 4.0, 8.0])
    gains = {"y": np.array([1.0, 1.05, 2.0, 2.05])}  # a 5.6 dB step between 2 and 4 Hz
    phases = {"y": np.radians([0.0, 2.0, 4.0, 30.0])}  # a 26 deg step between 4 and 8 Hz
    mid = refinement_points(f, gains, phases, max_step_db=1.0, max_step_deg=10.0)
    assert mid.tolist() == pytest.approx([math.sqrt(8.0), math.sqrt(32.0)])


def test_adaptive_grid_resolves_the_passive_wheel_hop_peak(calibration) -> None:
    """The passive car's measured tyre-load peak at wheel hop is within 0.3 dB of the linear model's true peak."""
    res = measure_frequency_responses(calibration, "passive", ("heave",), f_min_hz=4.0, f_max_hz=16.0, per_octave=4,
                                      passes=1, payloads_kg=(0.0,))  # fmt: skip
    fr = res[("heave", 0.0)]
    fine = np.geomspace(4.0, 16.0, 4001)
    lin = LinearFullCar.from_calibration(calibration)
    h = np.abs(lin.frequency_response(fine, ["tyre_force_FL_n"])[:, 0, :4].sum(axis=1))  # heave: all roads in phase
    true_peak = 20 * np.log10(h.max())
    measured = 20 * np.log10(fr.gains["dynamic_tyre_force_n_FL"].max())
    coarse = log_grid(4.0, 16.0, 4)
    assert len(fr.frequencies_hz) > len(coarse), "the grid was refined"
    assert measured == pytest.approx(true_peak, abs=0.3)
    # the phase is the lead over the road and continuous along the grid
    assert np.max(np.abs(np.diff(fr.phase_deg("dynamic_tyre_force_n_FL")))) < 45.0


def test_start_grid_follows_the_payload(calibration) -> None:
    from frac.plant import Imperfections

    light = adaptive_start_grid(calibration, 0.5, 3.0, 2)
    heavy = adaptive_start_grid(calibration, 0.5, 3.0, 2, imperfections=Imperfections(payload_kg=400.0))
    assert not np.array_equal(light, heavy)


@pytest.mark.slow
def test_frf_payload_option_lowers_the_body_resonance_by_the_mass_ratio(tmp_path: Path) -> None:
    out = tmp_path / "frf"
    assert main(["frf", "--controller", "passive", "--excitation", "heave", "--payload-kg", "0,300", "--f-min", "0.5",
                 "--f-max", "3", "--quiet", "--no-plots", "--out", str(out)]) == 0  # fmt: skip
    doc = json.loads((out / "frf.json").read_text())
    curves = {c["payload_kg"]: c for c in doc["curves"]}
    assert set(curves) == {0.0, 300.0}
    peak = {}
    for p, c in curves.items():
        g = np.array(c["outputs"]["bounce_m"]["gain"])
        assert c["outputs"]["bounce_m"]["gain_db"] == pytest.approx((20 * np.log10(g)).tolist())
        assert c["outputs"]["bounce_m"]["phase_deg"][0] == pytest.approx(0.0, abs=10.0)  # in phase at low frequency
        peak[p] = c["frequencies_hz"][int(np.argmax(g))]
    # body bounce ~ sqrt(k / M): 30 % more mass, about 12 % lower (the peak sits between the body modes)
    assert peak[300.0] / peak[0.0] == pytest.approx(math.sqrt(1000.0 / 1300.0), rel=0.1)
