"""The float reference of the FRAC law against an independent vector-form evaluation of eqs. 3-15, 36."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frac.calibration import load_calibration
from frac.controllers import FracController

CAL = load_calibration("comfort")  # the paper's law: eqs. 3-15 with no damping split
DEFAULT = load_calibration()
T = CAL.timing.control_period_s
TAU = CAL.frac.reference_time_constant_s


def _trajectory(duration_s: float, bias_v: float = 0.0):
    """Smooth upper-end x(t) and unsprung y(t) with exact derivatives, and what the sensors report."""
    t = np.arange(0.0, duration_s, T)
    w1, w2 = 2 * np.pi * 1.3, 2 * np.pi * 8.5
    x = 0.02 * np.sin(w1 * t) + 0.004 * np.sin(w2 * t + 0.3)
    xd = 0.02 * w1 * np.cos(w1 * t) + 0.004 * w2 * np.cos(w2 * t + 0.3)
    y = 0.03 * np.sin(w1 * t + 0.5) + 0.006 * np.sin(w2 * t)
    yd = 0.03 * w1 * np.cos(w1 * t + 0.5) + 0.006 * w2 * np.cos(w2 * t)
    return t, x, xd, y, yd, x - y, xd - yd, xd + bias_v


def _run(ctrl: FracController, delta, delta_dot, v):
    n = len(delta)
    out = {name: np.zeros((n, 4)) for name in ["u", *ctrl.diagnostics()]}
    for k in range(n):
        d = np.full((1, 4), delta[k])
        out["u"][k] = ctrl.step(d, np.full((1, 4), delta_dot[k]), np.full((1, 4), v[k]))[0]
        for name, val in ctrl.diagnostics().items():
            out[name][k] = val[0]
    return out


def _exact_reference(t, y, x0):
    """x_ref = y/(τ s + 1) by fine-step integration (independent of the controller's filters).

    Started at x_ref(0) = x(0): the controller's zero filter states mean x̃(0) = 0.
    """
    sub = 20
    h = T / sub
    xr = np.zeros_like(y)
    state = x0
    for k in range(len(t)):
        xr[k] = state
        if k + 1 < len(t):
            for j in range(sub):
                yy = y[k] + (y[k + 1] - y[k]) * (j + 0.5) / sub
                state += h * (yy - state) / TAU
    return xr


def test_tracking_error_matches_exact_reference_filter():
    t, x, _, y, _, delta, delta_dot, v = _trajectory(6.0)
    out = _run(FracController(CAL), delta, delta_dot, v)
    x_tilde_exact = _exact_reference(t, y, x[0]) - x
    err = np.max(np.abs(out["x_tilde_m"][:, 0] - x_tilde_exact))
    # one period of lag on signals of amplitude ~0.2 m/s: bound T * max|v| (+ integration slack)
    assert err <= 1.2 * T * np.max(np.abs(v)), f"x_tilde error {err:.2e} m"


def test_velocity_sensor_bias_gives_bounded_offset_not_drift():
    bias = 0.01  # m/s
    *_, delta, delta_dot, v = _trajectory(20.0, bias_v=bias)
    _, _, _, _, _, _, _, v_true = _trajectory(20.0)
    biased = _run(FracController(CAL), delta, delta_dot, v)["x_tilde_m"][:, 0]
    clean = _run(FracController(CAL), delta, delta_dot, v_true)["x_tilde_m"][:, 0]
    offset = biased - clean
    # integrating the bias would give 0.2 m after 20 s; the filter gives -τ·bias, settled
    assert abs(offset[-1] + TAU * bias) < 1e-4
    assert np.max(np.abs(offset)) <= TAU * bias * 1.001


def _vector_form_forces(out, delta, delta_dot):
    """Eq. 5 with the 3-vector p(t) of eq. 15 and u_d of eq. 12, adaptation of eqs. 13-14, recomputed here."""
    g = CAL.frac
    K0, C0, M0 = g.nominal_stiffness_n_per_m[0], g.nominal_damping_n_s_per_m[0], g.nominal_mass_kg[0]
    rho_hat, s_int = g.rho_hat_initial, 0.0
    forces = np.zeros(len(delta))
    for k in range(len(delta)):
        sigma = out["sigma_m_s"][k, 0]
        lam, kd = out["lambda_per_s"][k, 0], out["kd_n_s_per_m"][k, 0]
        assert sigma == pytest.approx(out["x_tilde_dot_m_s"][k, 0] + lam * out["x_tilde_m"][k, 0], abs=1e-12)
        yr = np.array([delta[k], delta_dot[k], out["xr_ddot_m_s2"][k, 0]])
        yts = yr * sigma
        norm = np.linalg.norm(yts)
        p = yts / norm * rho_hat if norm > g.eps_p else yts / g.eps_p * rho_hat
        rho_d1 = g.B1 * abs(sigma)
        rho_d2 = g.psi**2 / g.gamma * (math.exp(-g.gamma * s_int) - math.exp(-2 * g.gamma * s_int))
        rho_d = rho_d1 + rho_d2
        u_d = sigma / abs(sigma) * rho_d if abs(sigma) > g.eps_d else sigma / g.eps_d * rho_d
        forces[k] = yr @ (np.array([K0, C0, M0]) + p) + u_d + kd * sigma
        if norm > g.eps_p:
            rho_hat = min(g.rho_hat_max, rho_hat + T * g.alpha1 * norm)
        s_int = min(g.sigma_integral_max_m, s_int + T * abs(sigma))
    return forces


def test_force_equals_vector_form_of_eqs_5_12_15():
    _, _, _, _, _, delta, delta_dot, v = _trajectory(3.0)
    out = _run(FracController(CAL), delta, delta_dot, v)
    expected = _vector_form_forces(out, delta, delta_dot)
    assert np.max(np.abs(out["force_unsat_n"][:, 0] - expected)) < 1e-6
    assert np.max(out["rho_hat"][:, 0]) > 0.0, "adaptation never ran: the check above would be trivial"


def test_zero_input_gives_zero_force_and_no_adaptation():
    ctrl = FracController(CAL)
    z = np.zeros((1, 4))
    for _ in range(100):
        assert np.all(ctrl.step(z, z, z) == 0.0)
    assert np.all(ctrl.rho_hat == CAL.frac.rho_hat_initial)


def test_passive_mode_outputs_zero_and_freezes_adaptation():
    _, _, _, _, _, delta, delta_dot, v = _trajectory(1.0)
    ctrl = FracController(CAL, mode="passive")
    out = _run(ctrl, delta, delta_dot, v)
    assert np.all(out["u"] == 0.0)
    assert np.all(out["rho_hat"] == CAL.frac.rho_hat_initial)
    assert np.max(np.abs(out["force_unsat_n"])) > 10.0  # the law still runs, its output is just not applied


def test_reset_adaptation_keeps_filters():
    _, _, _, _, _, delta, delta_dot, v = _trajectory(1.0)
    ctrl = FracController(CAL)
    _run(ctrl, delta, delta_dot, v)
    q = ctrl.q.copy()
    ctrl.reset_adaptation()
    assert np.all(ctrl.rho_hat == CAL.frac.rho_hat_initial) and np.all(ctrl.sigma_integral == 0.0)
    assert np.array_equal(ctrl.q, q)


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite), min_size=1, max_size=40))
def test_output_bounded_and_states_in_range_for_any_finite_input(samples):
    ctrl = FracController(CAL)
    limit = CAL.actuator.force_limit_n
    for d, dd, v in samples:
        u = ctrl.step(np.full((1, 4), d), np.full((1, 4), dd), np.full((1, 4), v))
        assert np.all(np.abs(u) <= limit)
        assert np.all(np.isfinite(u))
        assert np.all((ctrl.rho_hat >= 0) & (ctrl.rho_hat <= CAL.frac.rho_hat_max))
        assert np.all((ctrl.sigma_integral >= 0) & (ctrl.sigma_integral <= CAL.frac.sigma_integral_max_m))


def _split_run(cal, n: int = 4000, f_hz: float = 9.0):  # type: ignore[no-untyped-def]
    """Deflection rate a sine at f_hz (deflection its integral, v = 0), one car: forces and the state b."""
    t = np.arange(n) * cal.timing.control_period_s
    dd = 0.1 * np.sin(2 * math.pi * f_hz * t)
    d = 0.1 / (2 * math.pi * f_hz) * (1 - np.cos(2 * math.pi * f_hz * t))
    ctrl = FracController(cal, mode="constant-gains")
    forces, b = np.zeros((n, 4)), np.zeros((n, 4))
    for k in range(n):
        b[k] = ctrl.b[0]
        z = np.zeros((1, 4))
        forces[k] = ctrl.step(np.full((1, 4), d[k]), np.full((1, 4), dd[k]), z)[0]
    return dd, forces, b


def test_damping_split_state_is_the_first_order_low_pass_of_the_deflection_rate():
    g = DEFAULT.frac
    assert g.damping_split_hz > 0.0
    for f_hz in (2.0, 24.25, 60.0):
        dd, _, b = _split_run(DEFAULT, f_hz=f_hz)
        tail = slice(len(dd) // 2, None)
        gain = np.sqrt(np.mean(b[tail, 0] ** 2) / np.mean(dd[tail] ** 2))
        expected = 1.0 / math.sqrt(1.0 + (f_hz / g.damping_split_hz) ** 2)
        assert gain == pytest.approx(expected, rel=0.02), f_hz  # ZOH discretisation: < 1 % at 60 Hz


def test_damping_split_with_equal_dampings_is_no_split_and_f_c_0_is_the_paper_law():
    c_veh = DEFAULT.vehicle.damping_n_s_per_m
    equal = dataclasses.replace(DEFAULT, frac=dataclasses.replace(
        DEFAULT.frac, nominal_damping_n_s_per_m=c_veh, nominal_damping_above_split_n_s_per_m=c_veh))  # fmt: skip
    no_split = dataclasses.replace(equal, frac=dataclasses.replace(equal.frac, damping_split_hz=0.0))
    _, f_equal, b_equal = _split_run(equal)
    _, f_none, b_none = _split_run(no_split)
    assert np.max(np.abs(b_equal)) > 0.01 and np.all(b_none == 0.0)  # the filter runs only with a split
    np.testing.assert_allclose(f_equal, f_none, rtol=0, atol=1e-9)  # C0 b + C0 (dd - b) = C0 dd
    _, f_default, _ = _split_run(DEFAULT)
    assert np.max(np.abs(f_default - f_equal)) > 10.0  # and the default's split does change the force
