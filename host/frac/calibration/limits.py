"""The plausibility table: every numeric calibration key, the range it may take, its unit and why.

One row per key (dotted TOML path). A list of four corners has one row for all four entries;
a table of fuzzy sets has one row ``<table>.*`` for every vertex of every set. The loader
(:mod:`frac.calibration`) checks each value against its row as it reads it, and
``docs/calibration.md`` shows the table beside the default values (generated from this module
by ``python -m frac.codegen``; CI proves it fresh).

A range is *physical plausibility* first (a road vehicle, an actuator, an ECU): values outside
it are typing errors or unit mix-ups. Where a consumer is narrower (the fixed-point formats of
docs/fixed-point.md, the DBC, the ISO 2631 filters) the row says so; limits that depend on
several keys together (ψ²/γ, the RK4 step) are checked after the table by the consumers' own
code (:mod:`frac.calibration.consumers`).

Adding a calibration key: add its row here (``tests/python/test_calibration.py`` fails for a
key without one, and for a default value outside its row).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """Allowed closed range ``[lo, hi]`` of one key, in ``unit``; ``whole``: a whole number.

    ``bounds`` (when given) supplies ``(lo, hi)`` from another source of truth (the DBC) at first
    use; ``lo`` and ``hi`` are then ignored.
    """

    lo: float
    hi: float
    unit: str
    reason: str
    whole: bool = False
    bounds: Callable[[], tuple[float, float]] | None = None

    def range(self) -> tuple[float, float]:
        return self.bounds() if self.bounds is not None else (self.lo, self.hi)

    def violation(self, key: str, value: float) -> str | None:
        """None when ``value`` is allowed, else the one-line message naming key, value and range."""
        lo, hi = self.range()
        unit = f" {self.unit}" if self.unit else ""
        if not math.isfinite(value):
            return f"'{key}' must be a finite number, got {value!r}"
        if self.whole and value != math.floor(value):
            return f"'{key}' = {value:g}{unit} must be a whole number ({self.reason})"
        if lo <= value <= hi:
            return None
        if lo == hi:
            return f"'{key}' = {value:g}{unit} must be {lo:g}{unit} ({self.reason})"
        return f"'{key}' = {value:g}{unit} is outside the allowed range {lo:g} .. {hi:g}{unit} ({self.reason})"


@functools.cache
def _dbc_maximum(message: str, signal: str) -> float:
    from frac import can_contract as cc

    value = cc.load_database().get_message_by_name(message).get_signal_by_name(signal).maximum
    if value is None:
        raise cc.CanContractError(f"{message}.{signal} declares no maximum in the DBC")
    return float(value)


def _dbc_exact(message: str, signal: str) -> Callable[[], tuple[float, float]]:
    def bounds() -> tuple[float, float]:
        m = _dbc_maximum(message, signal)
        return (m, m)

    return bounds


def _dbc_up_to(message: str, signal: str, lo: float) -> Callable[[], tuple[float, float]]:
    return lambda: (lo, _dbc_maximum(message, signal))


_DBC_SENSOR = "the DBC (dbc/frac.dbc, Sensor* frames) fixes the sensors' range and scaling"
_Q16 = "Q16.16 of the fixed-point law: < 32768"

#: key -> allowed range; the one table of physical plausibility (docs/calibration.md renders it)
LIMITS: dict[str, Limit] = {
    # [vehicle], Appendix C
    "vehicle.sprung_mass_kg": Limit(50.0, 50_000.0, "kg", "a light car body to a truck cab and body"),
    "vehicle.pitch_inertia_kg_m2": Limit(10.0, 500_000.0, "kg m²", "sprung body about the lateral axis"),
    "vehicle.roll_inertia_kg_m2": Limit(10.0, 500_000.0, "kg m²", "sprung body about the longitudinal axis"),
    "vehicle.unsprung_mass_kg": Limit(5.0, 2_000.0, "kg", "wheel, hub and brake of one corner"),
    "vehicle.damping_n_s_per_m": Limit(0.0, 100_000.0, "N s/m", "passive damper; 0 = none"),
    "vehicle.stiffness_n_per_m": Limit(
        1_000.0, 500_000.0, "N/m", "suspension spring; K0 = k is Q20.12 in the fixed-point law: < 524288"
    ),
    "vehicle.tyre_stiffness_n_per_m": Limit(10_000.0, 5_000_000.0, "N/m", "tyre vertical stiffness"),
    "vehicle.cg_to_front_axle_m": Limit(0.1, 10.0, "m", "a: centre of gravity to the front axle"),
    "vehicle.cg_to_rear_axle_m": Limit(0.1, 10.0, "m", "b: centre of gravity to the rear axle"),
    "vehicle.cg_to_left_side_m": Limit(0.1, 3.0, "m", "c: centre of gravity to the left wheels"),
    "vehicle.cg_to_right_side_m": Limit(0.1, 3.0, "m", "d: centre of gravity to the right wheels"),
    "vehicle.speed_m_per_s": Limit(0.1, 100.0, "m/s", "constant forward speed (the rear input lags by (a+b)/v)"),
    "vehicle.gravity_m_per_s2": Limit(1.0, 30.0, "m/s²", "static tyre loads only (Earth: 9.78 .. 9.83)"),
    # [actuator]
    "actuator.force_limit_n": Limit(
        1.0,
        math.nan,
        "N",
        "whole newtons up to the DBC's ActuatorCmd range (1 N per LSB)",
        whole=True,
        bounds=_dbc_up_to("ActuatorCmd", "ForceFL", 1.0),
    ),
    # [timing]
    "timing.control_rate_hz": Limit(
        500.0,
        2_500.0,
        "Hz",
        "ISO 2631 Wk metrics need >= 5 x 100 Hz; above 2.5 kHz the DBC's frames of one period would not fit "
        "the CAN FD bus with margin (frac busload)",
    ),
    "timing.plant_substeps": Limit(
        1.0, 100.0, "", "RK4 steps per control period; each adds 2 road samples per period", whole=True
    ),
    # [sensors]: the DBC is the one source of the frames' ranges
    "sensors.deflection_range_m": Limit(
        math.nan, math.nan, "m", _DBC_SENSOR, bounds=_dbc_exact("SensorFL", "Deflection")
    ),
    "sensors.deflection_rate_range_m_per_s": Limit(
        math.nan, math.nan, "m/s", _DBC_SENSOR, bounds=_dbc_exact("SensorFL", "DeflectionRate")
    ),
    "sensors.velocity_range_m_per_s": Limit(
        math.nan, math.nan, "m/s", _DBC_SENSOR, bounds=_dbc_exact("SensorFL", "Velocity")
    ),
    # [frac], Appendix B and docs/control-law.md
    "frac.reference_time_constant_s": Limit(
        0.01, 7.9, "s", "tau0 of eq. 36; Q4.28 holds < 8 s, 1/tau0 in Q8.24 < 128 1/s"
    ),
    "frac.eps_d": Limit(1e-4, 1.0, "m/s", "boundary layer on |sigma| (eq. 12); 1/eps_d in Q16.16"),
    "frac.eps_p": Limit(1e-4, 0.9, "", "dead zone of eqs. 14-15; < 1 so that n sigma fits Q2.30"),
    "frac.alpha1": Limit(0.0, 10.0, "", "adaptation gain of eq. 14; T alpha1 must fit Q-4.36 (< 1/32)"),
    "frac.gamma": Limit(0.01, 100.0, "1/m", "eq. 13; gamma S_max < 32768 (exp argument, Q16.16)"),
    "frac.psi": Limit(0.0, 100.0, "", "eq. 13; psi^2/gamma in Q16.16 N"),
    "frac.B1": Limit(0.0, 10_000.0, "N s/m", f"robust gain of eq. 13; {_Q16}"),
    "frac.rho_hat_initial": Limit(
        0.0, math.nan, "", "rho_hat(0) <= rho_hat_max", bounds=_dbc_up_to("EcuRhoHat", "RhoHatFL", 0.0)
    ),
    "frac.rho_hat_max": Limit(
        0.0,
        math.nan,
        "",
        "projection bound of eq. 14 (Q6.26: < 32), up to the DBC's EcuRhoHat range so the status frames never saturate",
        bounds=_dbc_up_to("EcuRhoHat", "RhoHatFL", 0.0),
    ),
    "frac.rho_hat_leakage_per_s": Limit(0.0, 10.0, "1/s", "sigma-modification; T leakage must fit Q-4.36"),
    "frac.sigma_integral_max_m": Limit(0.001, 31.0, "m", "clamp of the integral of |sigma|; Q6.26: < 32"),
    "frac.nominal_stiffness_n_per_m": Limit(0.0, 500_000.0, "N/m", "K0 per corner; Q20.12: < 524288"),
    "frac.nominal_damping_n_s_per_m": Limit(0.0, 100_000.0, "N s/m", "C0 per corner; Q20.12: < 524288"),
    "frac.nominal_mass_kg": Limit(1.0, 30_000.0, "kg", f"M0 per corner, > 0; {_Q16} kg"),
    "frac.constant_kd_n_s_per_m": Limit(1.0, 100_000.0, "N s/m", "K_D of the constant-gains mode; Q18.14"),
    "frac.constant_lambda_per_s": Limit(0.01, 100.0, "1/s", "lambda of the constant-gains mode; Q8.24: < 128"),
    # [frac.schedule], Table 1
    "frac.schedule.SF1_per_s": Limit(1.0, 10_000.0, "1/s", "input scale of z = (-de/dt / e) / SF1; Q16.16"),
    "frac.schedule.SF2_KD": Limit(1e-3, 100.0, "", "K_D = SF2_KD x centroid; K_D in Q18.14 < 131072 N s/m"),
    "frac.schedule.SF2_lambda": Limit(1e-4, 10.0, "", "lambda = SF2_lambda x centroid; lambda in Q8.24 < 128 1/s"),
    "frac.schedule.input_sets.*": Limit(-2.0, 2.0, "", "vertices on the normalised input universe [-1, 1]"),
    "frac.schedule.lambda_sets.*": Limit(0.0, 10_000.0, "", "raw lambda universe (x SF2_lambda); lambda >= 0"),
    "frac.schedule.kd_sets.*": Limit(0.0, 1_000_000.0, "", "raw K_D universe (x SF2_KD); K_D >= 0"),
    # [flc], Appendix D
    "flc.error_range_m": Limit(1e-4, 1.0, "m", "e normalised by this, clamped to [-1, 1]"),
    "flc.error_rate_range_m_per_s": Limit(1e-3, 10.0, "m/s", "de/dt normalised by this"),
    "flc.force_range_n": Limit(1.0, 100_000.0, "N", "output universe [-1, 1] x this (clamped by the actuator)"),
    "flc.input_sets.*": Limit(-2.0, 2.0, "", "vertices on the normalised universe [-1, 1]"),
    "flc.output_sets.*": Limit(-2.0, 2.0, "", "vertices on the normalised output universe (x force_range_n)"),
    # [pid], figure 14 baseline
    "pid.kp_n_per_m": Limit(0.0, 1e7, "N/m", "proportional gain on x_tilde"),
    "pid.ki_n_per_m_s": Limit(0.0, 1e7, "N/(m s)", "integral gain"),
    "pid.kd_n_s_per_m": Limit(0.0, 1e6, "N s/m", "derivative gain"),
    "pid.integral_limit_m_s": Limit(1e-6, 10.0, "m s", "anti-windup clamp of the integral of e"),
}


def limit(key: str) -> Limit:
    """The row of ``key`` (a dotted key, or ``<table>.*`` for fuzzy-set vertices)."""
    try:
        return LIMITS[key]
    except KeyError:
        raise LookupError(f"calibration key '{key}' has no row in frac/calibration/limits.py (add one)") from None
