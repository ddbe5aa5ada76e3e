"""Closed-loop runs: the paper's claims on the limited ramp, bounds, batch consistency, and the
sine-dwell FRF of the passive car against the independently assembled linear model."""

from __future__ import annotations

import numpy as np
import pytest

from frac.calibration import load_calibration
from frac.frf.closed_loop import measure_frequency_response
from frac.linear_model import LinearFullCar
from frac.plant import PlantParams
from frac.road import make_road
from frac.simulate import SimulationError, simulate

LIMIT_N = 4000.0


@pytest.fixture(scope="module")
def ramp_metrics():
    """The paper's claims on the ramp are claims about the paper's law: comfort.toml. The default
    calibration trades some of this ramp comfort for road holding (tests/python/test_road_holding.py)."""
    paper = load_calibration("comfort")
    road = make_road("ramp", paper.vehicle)
    return {c: simulate(paper, c, road, road.default_duration_s).metrics() for c in ("passive", "flc", "frac")}


@pytest.mark.parametrize("key", ["bounce_acc_rms_m_s2", "pitch_acc_rms_rad_s2", "roll_acc_rms_rad_s2",
                                 "bounce_acc_wk_rms_m_s2", "pitch_peak_rad", "roll_peak_rad"])  # fmt: skip
def test_frac_attenuates_body_motion_more_than_passive_and_flc_on_the_ramp(ramp_metrics, key):
    frac, flc, passive = ramp_metrics["frac"][key], ramp_metrics["flc"][key], ramp_metrics["passive"][key]
    # at least 10 % below the FLC and 30 % below passive (measured: 20-85 % and 40-95 %)
    assert frac < 0.9 * flc, (frac, flc)
    assert frac < 0.7 * passive, (frac, passive)


def test_frac_on_the_ramp_has_no_overshoot_no_gap_loss_no_chattering(ramp_metrics):
    m = ramp_metrics["frac"]
    height = 0.05
    assert m["bounce_peak_m"] <= height * 1.02  # the passive car overshoots by ~40 %
    assert ramp_metrics["passive"]["bounce_peak_m"] > height * 1.3
    assert m["gap_loss_corners"] == 0 and m["deflection_residual_m_max"] < 1e-4
    assert m["chatter_reversals_total"] == 0
    assert m["force_peak_n_max"] < LIMIT_N


@pytest.mark.parametrize(
    "road_name, options",
    [("bump", {"height_m": 0.1}), ("pothole", {}), ("left-bump", {}), ("iso8608", {"road_class": "D"})],
)
def test_frac_stays_bounded_and_within_the_actuator_limit(calibration, road_name, options):
    road = make_road(road_name, calibration.vehicle, **options)
    r = simulate(calibration, "frac", road, min(road.default_duration_s, 6.0))
    forces = r.signals["force_applied_n"]
    assert np.all(np.isfinite(forces)) and np.max(np.abs(forces)) <= LIMIT_N
    assert np.max(np.abs(r.signals["bounce_m"])) < 0.2
    assert np.max(r.signals["ctrl_rho_hat"]) <= calibration.frac.rho_hat_max
    # the unsaturated law never asks for more than a few times the limit on these roads
    assert np.max(np.abs(r.signals["ctrl_force_unsat_n"])) < 3 * LIMIT_N


def test_batch_of_identical_cars_equals_single_runs(calibration):
    road = make_road("bump", calibration.vehicle)
    single = simulate(calibration, "frac", road, 1.5)
    batch = simulate(calibration, "frac", road, 1.5, n_cars=3)
    for name in ("bounce_m", "force_applied_n", "deflection_m"):
        for car in range(3):
            assert np.array_equal(batch.signals[name][:, car], single.signals[name][:, 0]), name


def test_rear_wheels_see_the_ramp_wheelbase_over_speed_later(calibration):
    road = make_road("ramp", calibration.vehicle)
    r = simulate(calibration, "passive", road, 2.0)
    z = r.signals["road_height_m"][:, 0]
    t_front = r.t_s[np.argmax(z[:, 0] > 0.025)]
    t_rear = r.t_s[np.argmax(z[:, 2] > 0.025)]
    v = calibration.vehicle
    assert t_rear - t_front == pytest.approx(v.wheelbase_m / v.speed_m_per_s, abs=1.5e-3)


@pytest.mark.parametrize("f_hz", [1.0, 1.3, 4.0, 8.2])
def test_passive_sine_dwell_matches_linear_model_frf(calibration, f_hz):
    fr = measure_frequency_response(calibration, "passive", "heave", [f_hz], amplitude_m=0.002, settle_s=3.0)
    lin = LinearFullCar.from_calibration(calibration)
    h = lin.frequency_response(np.array([f_hz]), ["bounce_m", "bounce_acceleration_m_per_s2"])[0]
    heave = np.abs(h[:, :4].sum(axis=1))  # all four road inputs in phase
    assert fr.gains["bounce_m"][0] == pytest.approx(heave[0], rel=0.01)
    assert fr.gains["bounce_acc_m_s2"][0] == pytest.approx(heave[1], rel=0.01)


def test_bad_requests_are_one_line_errors(calibration):
    road = make_road("ramp", calibration.vehicle)
    with pytest.raises(SimulationError, match="duration"):
        simulate(calibration, "passive", road, -1.0)
    with pytest.raises(SimulationError, match="unknown signal"):
        simulate(calibration, "passive", road, 0.1, record=["nope"])
    with pytest.raises(SimulationError, match="roads given"):
        simulate(calibration, "passive", [road, road], 0.1, n_cars=3)


def test_tyre_load_ratios_divide_by_the_laden_static_load(calibration):
    """With a payload (or a lighter body) the ratios use that car's own static load, not the unladen one."""
    from frac.plant import Imperfections

    v = calibration.vehicle
    g, unsprung = v.gravity_m_per_s2, sum(v.unsprung_mass_kg)
    variants = [Imperfections(), Imperfections(payload_kg=400.0, payload_forward_m=-0.5),
                Imperfections(sprung_mass_scale=0.7)]
    bodies = [v.sprung_mass_kg, v.sprung_mass_kg + 400.0, 0.7 * v.sprung_mass_kg]
    still = simulate(calibration, "passive", make_road("ramp", v, height_m=0.0), 1.0, imperfections=variants)
    assert still.static_tyre_load_n.sum(axis=1) == pytest.approx([(m + unsprung) * g for m in bodies], rel=1e-12)
    assert still.static_tyre_load_n[1, 2] > still.static_tyre_load_n[0, 2] * 1.2  # payload behind the CG: rear
    for car in range(3):  # a laden car at rest is in its own static equilibrium: no dynamic load
        assert np.max(np.abs(still.signals["dynamic_tyre_force_n"][:, car])) < 1e-9
        assert still.metrics(car)["tyre_load_rms_ratio_max"] < 1e-12
    mild = simulate(calibration, "passive", make_road("bump", v, height_m=0.08), 3.0, imperfections=variants[1])
    m = mild.metrics()
    drop = -np.min(mild.signals["dynamic_tyre_force_n"][:, 0], axis=0)
    laden = np.array(PlantParams.from_calibration(calibration, variants[1]).static_tyre_load_n())
    assert m["tyre_unload_peak_ratio_max"] == pytest.approx(np.max(drop / laden), rel=1e-12)
    assert m["tyre_unload_peak_ratio_max"] < 1.0
    # measured 0.84 laden; divided by the unladen load it read 1.23, a false lift-off
    assert np.max(drop / np.array(v.static_tyre_load_n())) > 1.0
