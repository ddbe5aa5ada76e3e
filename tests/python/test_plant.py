"""The nonlinear 7-DOF plant: rest, statics, energy, modes, symmetry, batching, imperfections, inputs."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from frac.calibration import Calibration
from frac.linear_model import LinearFullCar
from frac.plant import (
    FullCarPlant,
    Imperfections,
    PlantError,
    PlantOutputs,
    PlantParams,
    corner_measurements,
    mechanical_energy_j,
    mirrored,
    rk4_step,
    state_derivative,
)
from frac.robustness import body_scaled

PERIOD_S = 1e-3


def _undamped(params: PlantParams) -> PlantParams:
    return dataclasses.replace(params, damping_n_s_per_m=(0.0, 0.0, 0.0, 0.0))


def _free_response(plant: FullCarPlant, initial: np.ndarray, duration_s: float) -> np.ndarray:
    """States (n_steps + 1, N, 14) of the unforced plant on a flat road."""
    plant.reset(initial)
    n_steps = round(duration_s / plant.control_period_s)
    u = np.zeros((plant.n_cars, 4))
    z = np.zeros((plant.road_points_per_step, plant.n_cars, 4))
    out = np.empty((n_steps + 1, plant.n_cars, 14))
    out[0] = plant.state
    for k in range(n_steps):
        plant.step(u, z)
        out[k + 1] = plant.state
    return out


def _damped_sinusoid_estimate(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """(frequency Hz, damping ratio) of a signal A e^{σt} cos(ω_d t + φ) from zero crossings and peaks.

    Zero crossings of such a signal are exactly π/ω_d apart; the peaks between them fall by e^{σπ/ω_d}.
    The signal is used until it has decayed to 1e-3 of its maximum.
    """
    suffix_max = np.maximum.accumulate(np.abs(x)[::-1])[::-1]
    keep = suffix_max >= 1e-3 * suffix_max[0]
    t, x = t[keep], x[keep]
    k = np.flatnonzero(x[:-1] * x[1:] < 0.0)
    crossings = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    assert crossings.size >= 4, f"only {crossings.size} zero crossings"
    freq = (crossings.size - 1) / (2.0 * (crossings[-1] - crossings[0]))
    peak_t, peak_v = [], []
    for lo, hi in itertools.pairwise(k):
        j = lo + 1 + int(np.argmax(np.abs(x[lo + 1 : hi + 1])))
        y0, y1, y2 = np.abs(x[j - 1 : j + 2])
        shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)  # parabolic peak
        peak_t.append(t[j] + shift * (t[1] - t[0]))
        peak_v.append(y1 - 0.25 * (y0 - y2) * shift)
    sigma = np.polyfit(peak_t, np.log(peak_v), 1)[0]
    omega_d = 2 * np.pi * freq
    return freq, -sigma / math.hypot(sigma, omega_d)


# ---------------------------------------------------------------------------
# Rest, equilibrium, energy


def test_rest_stays_exactly_at_rest_for_10_s(calibration: Calibration) -> None:
    imp = Imperfections(coulomb_friction_n=(100.0,) * 4, payload_kg=150.0, payload_forward_m=0.4)
    plant = FullCarPlant(calibration, [Imperfections(), imp])
    traj = _free_response(plant, np.zeros((2, 14)), 10.0)
    assert np.count_nonzero(traj) == 0


def test_zero_state_is_static_equilibrium(calibration: Calibration) -> None:
    params = PlantParams.from_calibration(calibration, Imperfections(coulomb_friction_n=(50.0,) * 4)).as_arrays(1)
    deriv = state_derivative(np.zeros((1, 14)), np.zeros((1, 4)), np.zeros((1, 4)), params)
    assert np.count_nonzero(deriv) == 0


def test_undamped_energy_drift_is_rk4_truncation_only(calibration: Calibration) -> None:
    """Undamped, unforced: energy is exactly conserved by the ODE; RK4 loses (ωh)⁶/72 per step per mode.

    Bound over 10 s at 1 kHz: |ΔE/E| <= n (ω_max h)⁶ / 72 = 4.4e-6 (ω_max: rear axle hop). The measured
    loss must equal the modal prediction within 1 %, and shrink as h⁵ with 4 sub-steps, which a
    non-conservative model error would not do.
    """
    params = _undamped(PlantParams.from_calibration(calibration))
    rng = np.random.default_rng(1)
    initial = np.zeros((1, 14))
    initial[0, :7] = rng.uniform(-0.01, 0.01, 7)
    drift = {}
    for substeps in (1, 4):
        plant = FullCarPlant.from_params(params, PERIOD_S, substeps)
        plant.reset(initial)
        e0 = plant.energy_j()[0]
        _free_response(plant, initial, 10.0)
        drift[substeps] = (plant.energy_j()[0] - e0) / e0

    modes = LinearFullCar(params).modes()
    omega = np.array([2 * np.pi * m.undamped_frequency_hz for m in modes])
    modal_q = np.linalg.solve(np.array([m.shape for m in modes]).T, initial[0, :7])
    modal_energy = 0.5 * omega**2 * modal_q**2
    wh = omega * PERIOD_S
    predicted = np.sum(modal_energy * ((1 - wh**6 / 72 + wh**8 / 576) ** 10_000 - 1)) / modal_energy.sum()
    bound = 10_000 * wh.max() ** 6 / 72
    assert abs(drift[1]) <= bound
    assert drift[1] == pytest.approx(predicted, rel=0.01), f"drift {drift[1]:.4e} vs RK4 theory {predicted:.4e}"
    assert 800 < drift[1] / drift[4] < 1300, f"h^5 scaling: ratio {drift[1] / drift[4]:.0f} (ideal 1024)"


def test_power_balance_holds_at_large_angles(calibration: Calibration) -> None:
    """At θ, α up to 0.3 rad (where sin/cos matter): dE/dt = −Σ F_diss,i Δ̇_i + Σ u_i (ẏ + l_i θ̇ + s_i α̇ − ẏ_i).

    F_diss = c Δ̇ + Fc tanh(Δ̇/v_s). The actuator's work uses the paper's constant B (arms l_i, s_i without
    cos). dE/dt and Δ̇ are central differences along the plant's own derivative, so this checks the
    kinematics (x_i, ẋ_i) and the force/moment terms against each other.
    """
    imp = Imperfections(coulomb_friction_n=(90.0, 40.0, 0.0, 120.0), friction_regularising_speed_m_per_s=0.05)
    params = PlantParams.from_calibration(calibration, imp)
    arrays = params.as_arrays(8)
    rng = np.random.default_rng(11)
    state = rng.uniform(-0.3, 0.3, (8, 14))
    z = rng.uniform(-0.05, 0.05, (8, 4))
    u = rng.uniform(-3000.0, 3000.0, (8, 4))
    deriv = state_derivative(state, z, u, arrays)
    eps = 1e-6
    de_dt = (mechanical_energy_j(state + eps * deriv, z, arrays) - mechanical_energy_j(state - eps * deriv, z, arrays))
    de_dt /= 2 * eps
    rate = (corner_measurements(state + eps * deriv, arrays)[0] - corner_measurements(state - eps * deriv, arrays)[0])
    rate /= 2 * eps
    assert np.allclose(corner_measurements(state, arrays)[1], rate, rtol=1e-7, atol=1e-9)
    c = np.array(params.damping_n_s_per_m)
    fc = np.array(params.coulomb_friction_n)
    dissipated = np.sum((c * rate + fc * np.tanh(rate / params.friction_regularising_speed_m_per_s)) * rate, axis=1)
    lever_rate = (state[:, 7:8] + np.array(params.longitudinal_arm_m) * state[:, 8:9]
                  + np.array(params.lateral_arm_m) * state[:, 9:10] - state[:, 10:14])  # fmt: skip
    actuator_power = np.sum(u * lever_rate, axis=1)
    scale = np.max(np.abs(dissipated)) + np.max(np.abs(actuator_power))
    assert np.max(np.abs(de_dt - (actuator_power - dissipated))) < 1e-7 * scale


# ---------------------------------------------------------------------------
# Modes from simulated free responses


@pytest.mark.parametrize("damped", [True, False], ids=["damped", "undamped"])
def test_passive_modes_match_linear_eigenvalues(calibration: Calibration, damped: bool) -> None:
    """Free response along each mode (1e-3 m or rad) oscillates at the eigenvalue frequency within 1e-4 (brief: 2 %).

    Damped: start at Re(eigenvector of A), so the response is e^{σt}cos(ω_d t) in every coordinate;
    frequency and damping ratio are estimated from the dominant coordinate. Undamped: damping set to
    zero, start on the mass-normalised mode shape, frequency compared with √(eig(K, M)).
    """
    nominal = PlantParams.from_calibration(calibration)
    params = nominal if damped else _undamped(nominal)
    modes = LinearFullCar(params).modes()
    amplitude = 1e-3
    initial = np.empty((7, 14))
    for k, mode in enumerate(modes):
        if damped:
            initial[k] = amplitude * mode.eigenvector.real
        else:
            initial[k] = np.concatenate([amplitude * mode.shape / np.max(np.abs(mode.shape)), np.zeros(7)])
    plant = FullCarPlant.from_params([params] * 7, PERIOD_S)
    traj = _free_response(plant, initial, 4.0)
    t = np.arange(traj.shape[0]) * PERIOD_S
    reference = {m.name: m for m in LinearFullCar(nominal).modes()}
    for k, mode in enumerate(modes):
        coord = int(np.argmax(mode.energy_fraction))
        freq, zeta = _damped_sinusoid_estimate(t, traj[:, k, coord])
        expected = reference[mode.name].damped_frequency_hz if damped else reference[mode.name].undamped_frequency_hz
        assert freq == pytest.approx(expected, rel=1e-4), f"{mode.name}: {freq:.6f} Hz vs {expected:.4f} Hz"
        expected_zeta = reference[mode.name].damping_ratio if damped else 0.0
        assert zeta == pytest.approx(expected_zeta, rel=1e-3, abs=1e-5), f"{mode.name}: ζ {zeta:.4f}"


# ---------------------------------------------------------------------------
# Statics, symmetry, batching


def test_constant_actuator_force_gives_hand_computed_static_deflection(calibration: Calibration) -> None:
    """u0 = 1000 N at every corner.

    The actuator force is internal (body up, wheel down), so the tyres carry no extra load and the
    wheels stay at 0. Each wheel: k_i Δ_i = u0, so Δ_front = u0/k_f = 62.5 mm, Δ_rear = u0/k_r = 50 mm.
    The body is rigid: sinθ = (Δ_front − Δ_rear)/(a + b), y = Δ_front − a sinθ, α = 0.
    (The paper's constant B against cosθ·F leaves a (1 − cosθ) ~ 2e-5 residual: tolerance 1e-4.)
    """
    v = calibration.vehicle
    u0 = 1000.0
    d_front, d_rear = u0 / v.stiffness_n_per_m[0], u0 / v.stiffness_n_per_m[2]
    theta = math.asin((d_front - d_rear) / v.wheelbase_m)
    bounce = d_front - v.cg_to_front_axle_m * math.sin(theta)
    plant = FullCarPlant(calibration)
    u = np.full((1, 4), u0)
    z = np.zeros((plant.road_points_per_step, 1, 4))
    for _ in range(15_000):
        plant.step(u, z)
    s = plant.state[0]
    assert s[0] == pytest.approx(bounce, rel=1e-4)
    assert s[1] == pytest.approx(theta, rel=1e-4)
    assert abs(s[2]) < 1e-9
    assert np.max(np.abs(s[3:7])) < 1e-6
    deflection, _, _ = plant.corner_measurements()
    assert np.allclose(deflection[0], [d_front, d_front, d_rear, d_rear], rtol=1e-4)
    out = plant.outputs()
    assert np.max(np.abs(out.dynamic_tyre_force_n)) < 0.2  # N, of 150 kN/m tyres


def test_left_right_mirror_symmetry(calibration: Calibration) -> None:
    """Mirrored car (c <-> d, FL <-> FR, RL <-> RR) with mirrored input: same y, θ; roll flips; wheels swap."""
    imp = Imperfections(spring_scale=(0.8, 1.0, 1.1, 0.9), damper_scale=(1.0, 0.6, 1.0, 1.3),
                        coulomb_friction_n=(50.0, 0.0, 20.0, 80.0), payload_kg=200.0, payload_right_m=0.3)  # fmt: skip
    car = PlantParams.from_calibration(calibration, imp)
    plant = FullCarPlant.from_params([car, mirrored(car)], PERIOD_S)
    swap = [1, 0, 3, 2]
    n_steps = 2000
    t = np.arange(n_steps) * PERIOD_S
    bump_fl = 0.05 * np.clip((t - 0.1) / 0.05, 0.0, 1.0)  # 50 mm ramp under FL
    force_rr = 1500.0 * np.sin(2 * np.pi * 3.0 * t)  # 3 Hz on RR
    worst = 0.0
    for k in range(n_steps):
        z = np.zeros((3, 2, 4))
        z[:, 0, 0] = bump_fl[k]
        z[:, 1, swap[0]] = bump_fl[k]
        u = np.zeros((2, 4))
        u[0, 3] = force_rr[k]
        u[1, swap[3]] = force_rr[k]
        plant.step(u, z)
        a, b = plant.state
        expected = np.concatenate([[b[0], b[1], -b[2]], b[3:7][swap], [b[7], b[8], -b[9]], b[10:14][swap]])
        worst = max(worst, np.max(np.abs(a - expected)) / max(np.max(np.abs(a)), 1e-12))
    assert abs(plant.state[0, 2]) > 1e-3  # the input really rolls the car
    assert worst < 1e-12, f"largest mirror mismatch {worst:.2e} of state magnitude"


def test_batch_of_variants_equals_single_runs_bit_for_bit(calibration: Calibration) -> None:
    variants = [
        Imperfections(),
        Imperfections(coulomb_friction_n=(150.0,) * 4),
        Imperfections(spring_scale=(0.7, 1.0, 1.0, 0.8), damper_scale=(0.0, 1.0, 0.5, 1.0)),
        Imperfections(payload_kg=300.0, payload_forward_m=-0.5, payload_right_m=0.3),
    ]
    batch = FullCarPlant(calibration, variants)
    singles = [FullCarPlant(calibration, v) for v in variants]
    rng = np.random.default_rng(3)
    n = len(variants)
    for _ in range(300):
        u = rng.uniform(-6000.0, 6000.0, (n, 4))  # beyond the 4000 N limit on purpose
        z = rng.uniform(-0.02, 0.02, (3, n, 4))
        batch.step(u, z)
        for i, single in enumerate(singles):
            single.step(u[i : i + 1], z[:, i : i + 1])
    stacked = np.vstack([s.state for s in singles])
    assert np.array_equal(batch.state, stacked)
    assert np.count_nonzero(stacked) > 0
    batch_out = batch.outputs()
    for name in PlantOutputs._fields:
        single_field = np.concatenate([getattr(s.outputs(), name) for s in singles])
        assert np.array_equal(getattr(batch_out, name), single_field), name


def test_substeps_sample_the_road_at_half_steps(calibration: Calibration) -> None:
    """substeps = 2: one step() equals two rk4_step() calls on z_half[0:3] and z_half[2:5]."""
    params = PlantParams.from_calibration(calibration)
    plant = FullCarPlant.from_params(params, PERIOD_S, substeps=2)
    assert np.allclose(plant.road_sample_offsets_s, [0, 0.25e-3, 0.5e-3, 0.75e-3, 1e-3], rtol=0, atol=1e-18)
    z = np.linspace(0.0, 0.04, 5)[:, None, None] * np.array([1.0, 0.5, 0.2, 0.1])
    u = np.array([[100.0, -200.0, 300.0, 5000.0]])
    plant.step(u, z)
    manual = np.zeros((1, 14))
    arrays = params.as_arrays(1)
    rk4_step(manual, z[0], z[1], z[2], u, 0.5e-3, arrays)
    rk4_step(manual, z[2], z[3], z[4], u, 0.5e-3, arrays)
    assert np.array_equal(plant.state, manual)
    assert plant.time_s == pytest.approx(1e-3)


# ---------------------------------------------------------------------------
# Actuator, outputs, measurements


def test_actuator_force_is_clamped_to_limit(calibration: Calibration) -> None:
    limit = calibration.actuator.force_limit_n
    arrays = PlantParams.from_calibration(calibration).as_arrays(1)
    zero_s, zero_z = np.zeros((1, 14)), np.zeros((1, 4))
    at_limit = state_derivative(zero_s, zero_z, np.array([[limit, -limit, 0.0, 0.0]]), arrays)
    beyond = state_derivative(zero_s, zero_z, np.array([[3 * limit, -1e9, 0.0, 0.0]]), arrays)
    assert np.array_equal(at_limit, beyond)
    # 4000 N on FL alone: wheel FL accelerates down at u/m = 66.7 m/s²
    assert at_limit[0, 10] == pytest.approx(-limit / 60.0, rel=1e-12)
    plant = FullCarPlant(calibration)
    plant.step(np.array([[9000.0, -9000.0, 10.0, 0.0]]), np.zeros((3, 1, 4)))
    out = plant.outputs()
    assert np.array_equal(out.applied_force_n[0], [limit, -limit, 10.0, 0.0])
    assert np.array_equal(out.commanded_force_n[0], [9000.0, -9000.0, 10.0, 0.0])


def test_outputs_agree_with_state_and_measurements(calibration: Calibration) -> None:
    plant = FullCarPlant(calibration, Imperfections(coulomb_friction_n=(60.0,) * 4), n_cars=3)
    rng = np.random.default_rng(5)
    state = rng.uniform(-0.02, 0.02, (3, 14))
    road = rng.uniform(-0.02, 0.02, (3, 4))
    plant.reset(state, road)
    out = plant.outputs()
    deflection, rate, velocity = plant.corner_measurements()
    assert np.array_equal(out.deflection_m, deflection)
    assert np.array_equal(out.deflection_rate_m_per_s, rate)
    assert np.array_equal(out.upper_velocity_m_per_s, velocity)
    assert np.allclose(out.upper_position_m - out.unsprung_position_m, deflection, rtol=0, atol=1e-15)
    assert np.allclose(out.upper_velocity_m_per_s - out.unsprung_velocity_m_per_s, rate, rtol=0, atol=1e-15)
    kt = np.array(calibration.vehicle.tyre_stiffness_n_per_m)
    assert np.allclose(out.dynamic_tyre_force_n, kt * (road - state[:, 3:7]), rtol=1e-14)
    deriv = state_derivative(state, road, np.zeros((3, 4)), plant.params)
    assert np.array_equal(out.bounce_acceleration_m_per_s2, deriv[:, 7])
    assert np.array_equal(out.roll_acceleration_rad_per_s2, deriv[:, 9])
    assert np.array_equal(out.unsprung_acceleration_m_per_s2, deriv[:, 10:14])
    # upper-end acceleration = d/dt of upper velocity (central difference of the kinematics)
    eps = 1e-7
    ahead = state + eps * deriv
    behind = state - eps * deriv
    numeric = (corner_measurements(ahead, plant.params)[2] - corner_measurements(behind, plant.params)[2]) / (2 * eps)
    assert np.allclose(out.upper_acceleration_m_per_s2, numeric, rtol=1e-6, atol=1e-6)


def test_wheel_pressed_into_road_is_positive_tyre_load(calibration: Calibration) -> None:
    plant = FullCarPlant(calibration)
    plant.reset(road_height_m=np.array([[0.01, 0.0, 0.0, 0.0]]))
    out = plant.outputs()
    assert out.dynamic_tyre_force_n[0, 0] == pytest.approx(1500.0)  # 150 kN/m x 10 mm
    assert out.unsprung_acceleration_m_per_s2[0, 0] == pytest.approx(1500.0 / 60.0)  # pushed up


# ---------------------------------------------------------------------------
# Imperfections


def test_payload_moves_centre_of_mass_and_adds_point_inertia(calibration: Calibration) -> None:
    """300 kg at 0.5 m forward, 0.2 m right of the CG of a 1000 kg body."""
    p = PlantParams.from_calibration(calibration, Imperfections(payload_kg=300.0, payload_forward_m=0.5,
                                                                payload_right_m=0.2))  # fmt: skip
    shift_x, shift_y = 300.0 * 0.5 / 1300.0, 300.0 * 0.2 / 1300.0  # 0.11538 m, 0.04615 m
    assert p.sprung_mass_kg == 1300.0
    assert p.cg_to_front_axle_m == pytest.approx(1.0 - shift_x, rel=1e-12)
    assert p.cg_to_rear_axle_m == pytest.approx(1.2 + shift_x, rel=1e-12)
    assert p.cg_to_left_side_m == pytest.approx(0.7 + shift_y, rel=1e-12)
    assert p.cg_to_right_side_m == pytest.approx(0.8 - shift_y, rel=1e-12)
    # parallel axis: I + M m/(M+m) d²
    assert p.pitch_inertia_kg_m2 == pytest.approx(1600.0 + 1000.0 * 300.0 / 1300.0 * 0.25, rel=1e-12)
    assert p.roll_inertia_kg_m2 == pytest.approx(1400.0 + 1000.0 * 300.0 / 1300.0 * 0.04, rel=1e-12)
    # the new CG balances: body at -shift, payload at (d - shift)
    assert 1000.0 * (-shift_x) + 300.0 * (0.5 - shift_x) == pytest.approx(0.0, abs=1e-12)


def test_a_scaled_body_scales_mass_and_inertias_and_keeps_the_cg(calibration: Calibration) -> None:
    """A body 30 % lighter (robustness case of issue 9): same shape, so M, Iθ, Iα all x 0.7; a, b, c, d unchanged."""
    nominal = PlantParams.from_calibration(calibration)
    for scale in (0.7, 1.3):
        p = PlantParams.from_calibration(calibration, body_scaled(scale))
        assert p.sprung_mass_kg == pytest.approx(scale * nominal.sprung_mass_kg, rel=1e-12)
        assert p.pitch_inertia_kg_m2 == pytest.approx(scale * nominal.pitch_inertia_kg_m2, rel=1e-12)
        assert p.roll_inertia_kg_m2 == pytest.approx(scale * nominal.roll_inertia_kg_m2, rel=1e-12)
        assert (p.cg_to_front_axle_m, p.cg_to_rear_axle_m, p.cg_to_left_side_m, p.cg_to_right_side_m) == (
            nominal.cg_to_front_axle_m, nominal.cg_to_rear_axle_m, nominal.cg_to_left_side_m,
            nominal.cg_to_right_side_m)  # fmt: skip
        # its static loads: the sprung share scales, the unsprung mass does not
        g, mu = calibration.vehicle.gravity_m_per_s2, np.array(calibration.vehicle.unsprung_mass_kg)
        sprung = np.array(nominal.static_tyre_load_n()) - mu * g
        assert np.allclose(p.static_tyre_load_n(), scale * sprung + mu * g, rtol=1e-12)
    with pytest.raises(PlantError, match="sprung_mass_scale must be > 0"):
        Imperfections(sprung_mass_scale=0.0)
    only_mass = PlantParams.from_calibration(calibration, Imperfections(sprung_mass_scale=0.7))
    assert only_mass.pitch_inertia_kg_m2 == nominal.pitch_inertia_kg_m2  # the inertias have their own factors


def test_friction_spring_and_damper_factors_enter_the_suspension_force(calibration: Calibration) -> None:
    imp = Imperfections(coulomb_friction_n=(200.0, 0.0, 0.0, 0.0), friction_regularising_speed_m_per_s=0.01,
                        spring_scale=(1.0, 0.5, 1.0, 1.0), damper_scale=(1.0, 1.0, 0.0, 1.0))  # fmt: skip
    plant = FullCarPlant(calibration, [Imperfections(), imp])
    state = np.zeros((2, 14))
    state[:, 0] = 0.01  # body up 10 mm: every spring stretched 10 mm
    state[:, 7] = 0.02  # body rising at 20 mm/s: every damper extending at 0.02 m/s
    plant.reset(state)
    force = plant.outputs().suspension_force_n
    k = np.array(calibration.vehicle.stiffness_n_per_m)
    c = np.array(calibration.vehicle.damping_n_s_per_m)
    assert np.allclose(force[0], k * 0.01 + c * 0.02, rtol=1e-12)
    expected = k * 0.01 * np.array([1, 0.5, 1, 1]) + c * 0.02 * np.array([1, 1, 0, 1])
    expected[0] += 200.0 * math.tanh(2.0)  # 192.8 N of friction at 2 v_s
    assert np.allclose(force[1], expected, rtol=1e-12)


# ---------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"coulomb_friction_n": (-1.0, 0.0, 0.0, 0.0)}, r"coulomb_friction_n\[FL\] must be finite and >= 0"),
        ({"spring_scale": (1.0, 0.0, 1.0, 1.0)}, r"spring_scale\[FR\] must be finite and > 0"),
        ({"damper_scale": (1.0, 1.0)}, "damper_scale must have 4 entries"),
        ({"friction_regularising_speed_m_per_s": 0.0}, "friction_regularising_speed_m_per_s must be > 0"),
        ({"payload_kg": float("nan")}, "payload_kg must be finite"),
    ],
)
def test_bad_imperfections_are_one_line_errors(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(PlantError, match=message):
        Imperfections(**kwargs)  # type: ignore[arg-type]


def test_bad_plant_inputs_are_one_line_errors(calibration: Calibration) -> None:
    with pytest.raises(PlantError, match="outside the wheelbase"):
        PlantParams.from_calibration(calibration, Imperfections(payload_kg=1000.0, payload_forward_m=3.0))
    with pytest.raises(PlantError, match="too long for the fastest corner dynamics"):
        FullCarPlant(calibration, Imperfections(coulomb_friction_n=(300.0,) * 4,
                                                friction_regularising_speed_m_per_s=1e-4))  # fmt: skip
    with pytest.raises(PlantError, match="n_cars=3 but 2"):
        FullCarPlant(calibration, [Imperfections(), Imperfections()], n_cars=3)
    plant = FullCarPlant(calibration, n_cars=2)
    with pytest.raises(PlantError, match=r"u_cmd must have shape \(2, 4\)"):
        plant.step(np.zeros((1, 4)), np.zeros((3, 2, 4)))
    with pytest.raises(PlantError, match=r"z_half must have shape \(3, 2, 4\)"):
        plant.step(np.zeros((2, 4)), np.zeros((2, 2, 4)))
    with pytest.raises(PlantError, match="non-finite force"):
        plant.step(np.full((2, 4), np.nan), np.zeros((3, 2, 4)))
    with pytest.raises(PlantError, match="non-finite road"):
        plant.step(np.zeros((2, 4)), np.full((3, 2, 4), np.inf))
    assert np.count_nonzero(plant.state) == 0  # rejected steps change nothing
    with pytest.raises(PlantError, match="state must have shape"):
        plant.reset(np.zeros(14))
