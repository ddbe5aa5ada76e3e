"""The 7-DOF full car of the paper (Appendix E, C, A), nonlinear as written, batched.

State vector of one car, shape ``(14,)``, order fixed (other modules index it)::

    [y, θ, α, y1, y2, y3, y4, ẏ, θ̇, α̇, ẏ1, ẏ2, ẏ3, ẏ4]

body bounce (m, up), pitch (rad, nose up), roll (rad, right side up), unsprung
displacements FL, FR, RL, RR (m, up), then their velocities. Coordinates are about
static equilibrium: gravity does not appear. A batch of ``N`` cars is ``(N, 14)``.

Equations (docs/plant.md): corner upper ends ``x_i = y + l_i sinθ + s_i sinα`` with
``l = (a, a, −b, −b)``, ``s = (−c, d, −c, d)``; suspension force
``F_i = k_i Δ_i + c_i Δ̇_i + Fc_i tanh(Δ̇_i / v_s)`` with ``Δ_i = x_i − y_i``;

    M ÿ   = −Σ F_i + Σ u_i
    Iθ θ̈  = −Σ l_i cosθ F_i + Σ l_i u_i
    Iα α̈  = −Σ s_i cosα F_i + Σ s_i u_i
    m_i ÿ_i = F_i − kt_i (y_i − z_i) − u_i

``u_i`` is the applied actuator force, ``clamp(commanded, ±force_limit_n)``; ``u_i > 0``
pushes the body up and the wheel down.

The kernels are numba ``@njit`` functions that loop over the batch; every car may
have its own parameters (:class:`PlantArrays`). :class:`FullCarPlant` is the
Python-facing wrapper used by the simulation runner.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numba import njit

from frac.calibration import Calibration
from frac.corners import CORNERS, N_CORNERS

STATE_SIZE = 14
N_DOF = 7
STATE_NAMES = (
    "y", "theta", "alpha", "y1", "y2", "y3", "y4",
    "y_dot", "theta_dot", "alpha_dot", "y1_dot", "y2_dot", "y3_dot", "y4_dot",
)  # fmt: skip
BOUNCE, PITCH, ROLL = 0, 1, 2
FIRST_WHEEL = 3  # state[:, 3:7] are y1..y4
VELOCITY_OFFSET = 7  # state[:, 7 + j] is the rate of state[:, j]

#: Largest |h·λ| accepted for an RK4 sub-step (real-axis limit of RK4 is 2.785).
RK4_STABILITY_MARGIN = 2.5

Corners = tuple[float, float, float, float]


class PlantError(ValueError):
    """Unusable plant parameters or inputs; the message is one line."""


# ---------------------------------------------------------------------------
# Parameters


def _check_corners(name: str, value: Sequence[float], *, positive: bool) -> Corners:
    if len(value) != N_CORNERS:
        raise PlantError(f"{name} must have 4 entries (FL, FR, RL, RR), got {len(value)}")
    out = tuple(float(v) for v in value)
    for i, v in enumerate(out):
        if not math.isfinite(v) or (v <= 0.0 if positive else v < 0.0):
            bound = "> 0" if positive else ">= 0"
            raise PlantError(f"{name}[{CORNERS[i]}] must be finite and {bound}, got {v!r}")
    return out  # type: ignore[return-value]


def _check_scalar(name: str, value: float, *, positive: bool = False, non_negative: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise PlantError(f"{name} must be finite, got {v!r}")
    if positive and v <= 0.0:
        raise PlantError(f"{name} must be > 0, got {v!r}")
    if non_negative and v < 0.0:
        raise PlantError(f"{name} must be >= 0, got {v!r}")
    return v


@dataclass(frozen=True)
class Imperfections:
    """Ways the real car differs from the calibration; all off by default. The controller is never told.

    - ``coulomb_friction_n``: per-damper dry friction amplitude ``Fc`` (N). It adds
      ``Fc·tanh(Δ̇ / v_s)`` to the suspension force, opposing the deflection rate.
    - ``friction_regularising_speed_m_per_s``: ``v_s`` (m/s). The tanh reaches 76 % of ``Fc``
      at ``v_s`` and 99.5 % at ``3 v_s``; it keeps the right-hand side smooth for RK4. Its
      slope at rest, ``Fc / v_s`` (N s/m), must stay resolvable by the step (checked by
      :class:`FullCarPlant`).
    - ``spring_scale`` / ``damper_scale``: per-corner factors on ``k_i`` and ``c_i``
      (0.7 = a spring 30 % softer; 0 = a damper that has lost all its oil).
    - ``payload_kg`` at ``payload_forward_m`` (+ forward) and ``payload_right_m`` (+ right) from
      the nominal centre of mass: a point mass. The sprung mass, the CG (hence a, b, c, d)
      and the pitch and roll inertias are recomputed (parallel-axis theorem).
    - ``sprung_mass_scale``, ``pitch_inertia_scale``, ``roll_inertia_scale``: factors on the
      body's own mass and inertias (before any payload), e.g. for Monte-Carlo spreads of the
      build; ``tyre_stiffness_scale``: one factor on the four tyre rates.

    The static tyre loads follow the plant's own mass and CG (:meth:`PlantParams.static_tyre_load_n`).
    """

    coulomb_friction_n: Corners = (0.0, 0.0, 0.0, 0.0)
    friction_regularising_speed_m_per_s: float = 0.01
    spring_scale: Corners = (1.0, 1.0, 1.0, 1.0)
    damper_scale: Corners = (1.0, 1.0, 1.0, 1.0)
    payload_kg: float = 0.0
    payload_forward_m: float = 0.0
    payload_right_m: float = 0.0
    sprung_mass_scale: float = 1.0
    pitch_inertia_scale: float = 1.0
    roll_inertia_scale: float = 1.0
    tyre_stiffness_scale: float = 1.0

    def __post_init__(self) -> None:
        _check_corners("coulomb_friction_n", self.coulomb_friction_n, positive=False)
        _check_scalar("friction_regularising_speed_m_per_s", self.friction_regularising_speed_m_per_s, positive=True)
        _check_corners("spring_scale", self.spring_scale, positive=True)
        _check_corners("damper_scale", self.damper_scale, positive=False)
        _check_scalar("payload_kg", self.payload_kg, non_negative=True)
        _check_scalar("payload_forward_m", self.payload_forward_m)
        _check_scalar("payload_right_m", self.payload_right_m)
        for name in ("sprung_mass_scale", "pitch_inertia_scale", "roll_inertia_scale", "tyre_stiffness_scale"):
            _check_scalar(name, getattr(self, name), positive=True)


@dataclass(frozen=True)
class PlantParams:
    """Physical parameters of ONE car as the plant sees them (SI units, corners FL, FR, RL, RR).

    Geometry is measured from the true centre of mass (after any payload shift).
    Build it with :meth:`from_calibration`; stack several with :func:`stack_params`.
    """

    sprung_mass_kg: float
    pitch_inertia_kg_m2: float
    roll_inertia_kg_m2: float
    unsprung_mass_kg: Corners
    stiffness_n_per_m: Corners
    damping_n_s_per_m: Corners
    tyre_stiffness_n_per_m: Corners
    cg_to_front_axle_m: float
    cg_to_rear_axle_m: float
    cg_to_left_side_m: float
    cg_to_right_side_m: float
    force_limit_n: float
    coulomb_friction_n: Corners = (0.0, 0.0, 0.0, 0.0)
    friction_regularising_speed_m_per_s: float = 0.01
    gravity_m_per_s2: float = 9.81
    imperfections: Imperfections = field(default_factory=Imperfections, compare=False)

    def __post_init__(self) -> None:
        for name in ("sprung_mass_kg", "pitch_inertia_kg_m2", "roll_inertia_kg_m2", "cg_to_front_axle_m",
                     "cg_to_rear_axle_m", "cg_to_left_side_m", "cg_to_right_side_m", "force_limit_n",
                     "friction_regularising_speed_m_per_s", "gravity_m_per_s2"):  # fmt: skip
            _check_scalar(name, getattr(self, name), positive=True)
        for name in ("unsprung_mass_kg", "stiffness_n_per_m", "tyre_stiffness_n_per_m"):
            _check_corners(name, getattr(self, name), positive=True)
        for name in ("damping_n_s_per_m", "coulomb_friction_n"):
            _check_corners(name, getattr(self, name), positive=False)

    @classmethod
    def from_calibration(cls, calibration: Calibration, imperfections: Imperfections | None = None) -> PlantParams:
        """The car of ``calibration.vehicle`` with ``imperfections`` applied (none by default)."""
        imp = imperfections if imperfections is not None else Imperfections()
        v = calibration.vehicle
        m_body, m_pay = v.sprung_mass_kg * imp.sprung_mass_scale, imp.payload_kg
        m_total = m_body + m_pay
        dx, dy = imp.payload_forward_m, imp.payload_right_m
        shift_x = m_pay * dx / m_total  # CG moves forward by this (m)
        shift_y = m_pay * dy / m_total  # CG moves right by this (m)
        a = v.cg_to_front_axle_m - shift_x
        b = v.cg_to_rear_axle_m + shift_x
        c = v.cg_to_left_side_m + shift_y
        d = v.cg_to_right_side_m - shift_y
        if min(a, b, c, d) <= 0.0:
            raise PlantError(
                f"payload {m_pay:g} kg at ({dx:g} m forward, {dy:g} m right) moves the centre of mass "
                "outside the wheelbase or track"
            )
        i_pitch, i_roll = v.pitch_inertia_kg_m2 * imp.pitch_inertia_scale, v.roll_inertia_kg_m2 * imp.roll_inertia_scale
        pitch_inertia = i_pitch + m_body * shift_x**2 + m_pay * (dx - shift_x) ** 2
        roll_inertia = i_roll + m_body * shift_y**2 + m_pay * (dy - shift_y) ** 2
        return cls(
            sprung_mass_kg=m_total,
            pitch_inertia_kg_m2=pitch_inertia,
            roll_inertia_kg_m2=roll_inertia,
            unsprung_mass_kg=v.unsprung_mass_kg,
            stiffness_n_per_m=_scaled(v.stiffness_n_per_m, imp.spring_scale),
            damping_n_s_per_m=_scaled(v.damping_n_s_per_m, imp.damper_scale),
            tyre_stiffness_n_per_m=_scaled(v.tyre_stiffness_n_per_m, (imp.tyre_stiffness_scale,) * 4),
            cg_to_front_axle_m=a,
            cg_to_rear_axle_m=b,
            cg_to_left_side_m=c,
            cg_to_right_side_m=d,
            force_limit_n=calibration.actuator.force_limit_n,
            coulomb_friction_n=imp.coulomb_friction_n,
            friction_regularising_speed_m_per_s=imp.friction_regularising_speed_m_per_s,
            gravity_m_per_s2=v.gravity_m_per_s2,
            imperfections=imp,
        )

    def static_tyre_load_n(self) -> Corners:
        """Static vertical tyre load of each corner of THIS car (N): its sprung share by the lever rule on its
        own a, b, c, d, plus the unsprung mass, times g. With a payload or a scaled body this is the laden load,
        which is what dynamic tyre-load ratios must be divided by."""
        a, b = self.cg_to_front_axle_m, self.cg_to_rear_axle_m
        c, d = self.cg_to_left_side_m, self.cg_to_right_side_m
        front, rear, left, right = b / (a + b), a / (a + b), d / (c + d), c / (c + d)
        m = self.sprung_mass_kg
        share = (m * front * left, m * front * right, m * rear * left, m * rear * right)
        g = self.gravity_m_per_s2
        return tuple((s + mu) * g for s, mu in zip(share, self.unsprung_mass_kg, strict=True))  # type: ignore[return-value]

    @property
    def longitudinal_arm_m(self) -> Corners:
        """Signed arm l_i of each corner: +a front, −b rear (m)."""
        a, b = self.cg_to_front_axle_m, self.cg_to_rear_axle_m
        return (a, a, -b, -b)

    @property
    def lateral_arm_m(self) -> Corners:
        """Signed arm s_i of each corner: −c left, +d right (m)."""
        c, d = self.cg_to_left_side_m, self.cg_to_right_side_m
        return (-c, d, -c, d)

    def as_arrays(self, n_cars: int = 1) -> PlantArrays:
        """This car repeated ``n_cars`` times as a batch."""
        if n_cars < 1:
            raise PlantError(f"n_cars must be >= 1, got {n_cars}")
        return stack_params([self] * n_cars)

    def fastest_rate_per_s(self) -> float:
        """Estimate of the largest |eigenvalue| (1/s): a wheel on spring plus tyre, with damper and friction slope."""
        rates = []
        for i in range(N_CORNERS):
            m = self.unsprung_mass_kg[i]
            omega = math.sqrt((self.stiffness_n_per_m[i] + self.tyre_stiffness_n_per_m[i]) / m)
            c_eff = self.damping_n_s_per_m[i] + self.coulomb_friction_n[i] / self.friction_regularising_speed_m_per_s
            rates.append(math.hypot(omega, c_eff / m))
        return max(rates)


def _scaled(values: Corners, scale: Corners) -> Corners:
    return tuple(v * s for v, s in zip(values, scale, strict=True))  # type: ignore[return-value]


class PlantArrays(NamedTuple):
    """Parameters of a batch of N cars, one row per car (what the numba kernels take).

    Scalars have shape ``(N,)``, per-corner values ``(N, 4)``; all float64, C-contiguous.
    """

    sprung_mass_kg: np.ndarray  # (N,)
    pitch_inertia_kg_m2: np.ndarray  # (N,)
    roll_inertia_kg_m2: np.ndarray  # (N,)
    unsprung_mass_kg: np.ndarray  # (N, 4)
    stiffness_n_per_m: np.ndarray  # (N, 4)
    damping_n_s_per_m: np.ndarray  # (N, 4)
    tyre_stiffness_n_per_m: np.ndarray  # (N, 4)
    longitudinal_arm_m: np.ndarray  # (N, 4) l_i = a, a, -b, -b
    lateral_arm_m: np.ndarray  # (N, 4) s_i = -c, d, -c, d
    coulomb_friction_n: np.ndarray  # (N, 4)
    friction_regularising_speed_m_per_s: np.ndarray  # (N,)
    force_limit_n: np.ndarray  # (N,)


def stack_params(variants: Sequence[PlantParams]) -> PlantArrays:
    """Stack single-car parameter sets into one batch (row n = ``variants[n]``)."""
    if len(variants) == 0:
        raise PlantError("at least one car is needed")

    def col(get: Callable[[PlantParams], object]) -> np.ndarray:
        return np.ascontiguousarray([get(p) for p in variants], dtype=np.float64)

    return PlantArrays(
        sprung_mass_kg=col(lambda p: p.sprung_mass_kg),
        pitch_inertia_kg_m2=col(lambda p: p.pitch_inertia_kg_m2),
        roll_inertia_kg_m2=col(lambda p: p.roll_inertia_kg_m2),
        unsprung_mass_kg=col(lambda p: p.unsprung_mass_kg),
        stiffness_n_per_m=col(lambda p: p.stiffness_n_per_m),
        damping_n_s_per_m=col(lambda p: p.damping_n_s_per_m),
        tyre_stiffness_n_per_m=col(lambda p: p.tyre_stiffness_n_per_m),
        longitudinal_arm_m=col(lambda p: p.longitudinal_arm_m),
        lateral_arm_m=col(lambda p: p.lateral_arm_m),
        coulomb_friction_n=col(lambda p: p.coulomb_friction_n),
        friction_regularising_speed_m_per_s=col(lambda p: p.friction_regularising_speed_m_per_s),
        force_limit_n=col(lambda p: p.force_limit_n),
    )


# ---------------------------------------------------------------------------
# Numba kernels (float64, C-contiguous arrays; no validation inside)
#
# Speed: the kernels copy one car's parameters into a small 1-D scratch vector and
# evaluate the derivative on 1-D scratch arrays. Reading the (N, 4) parameter arrays
# inside the derivative's branches makes numba emit reference counting in the hot
# loop (about 8x slower, measured).

# Layout of the per-car scratch vector filled by _load_car.
_ARM_L = 0  # [0:4] l_i (m)
_ARM_S = 4  # [4:8] s_i (m)
_K = 8  # [8:12] k_i (N/m)
_C = 12  # [12:16] c_i (N s/m)
_FC = 16  # [16:20] Coulomb friction Fc_i (N)
_KT = 20  # [20:24] kt_i (N/m)
_MU = 24  # [24:28] m_i (kg)
_M = 28  # M (kg)
_I_PITCH = 29  # Iθ (kg m²)
_I_ROLL = 30  # Iα (kg m²)
_VS = 31  # v_s (m/s)
_LIMIT = 32  # actuator force limit (N)
_CAR_SIZE = 33


@njit(cache=True, error_model="numpy", inline="always")
def _load_car(p: PlantArrays, n: int, car: np.ndarray) -> None:
    for i in range(4):
        car[_ARM_L + i] = p.longitudinal_arm_m[n, i]
        car[_ARM_S + i] = p.lateral_arm_m[n, i]
        car[_K + i] = p.stiffness_n_per_m[n, i]
        car[_C + i] = p.damping_n_s_per_m[n, i]
        car[_FC + i] = p.coulomb_friction_n[n, i]
        car[_KT + i] = p.tyre_stiffness_n_per_m[n, i]
        car[_MU + i] = p.unsprung_mass_kg[n, i]
    car[_M] = p.sprung_mass_kg[n]
    car[_I_PITCH] = p.pitch_inertia_kg_m2[n]
    car[_I_ROLL] = p.roll_inertia_kg_m2[n]
    car[_VS] = p.friction_regularising_speed_m_per_s[n]
    car[_LIMIT] = p.force_limit_n[n]


@njit(cache=True, error_model="numpy", inline="always")
def _clamp_row(u_cmd: np.ndarray, n: int, limit: float, u_applied: np.ndarray) -> None:
    """Actuator: applied force = clamp(commanded, ±limit)."""
    for i in range(4):
        u_applied[i] = min(max(u_cmd[n, i], -limit), limit)


@njit(cache=True, error_model="numpy", inline="always")
def _suspension_force(car: np.ndarray, i: int, deflection: float, rate: float) -> float:
    """F_i = k Δ + c Δ̇ + Fc tanh(Δ̇ / v_s) (N): pushes the body down and the wheel up when positive."""
    force = car[_K + i] * deflection + car[_C + i] * rate
    fc = car[_FC + i]
    if fc != 0.0:
        force += fc * math.tanh(rate / car[_VS])
    return force


@njit(cache=True, error_model="numpy", inline="always")
def _car_derivative(s: np.ndarray, z: np.ndarray, u: np.ndarray, car: np.ndarray, out: np.ndarray) -> None:
    """d(state)/dt of one car: ``s`` (14,), road ``z`` (4,) m, APPLIED force ``u`` (4,) N, params ``car``."""
    sin_th, cos_th = math.sin(s[1]), math.cos(s[1])
    sin_al, cos_al = math.sin(s[2]), math.cos(s[2])
    force_sum = 0.0
    pitch_moment = 0.0
    roll_moment = 0.0
    for i in range(4):
        arm_l = car[_ARM_L + i]
        arm_s = car[_ARM_S + i]
        upper = s[0] + arm_l * sin_th + arm_s * sin_al
        upper_rate = s[7] + arm_l * cos_th * s[8] + arm_s * cos_al * s[9]
        f_susp = _suspension_force(car, i, upper - s[3 + i], upper_rate - s[10 + i])
        force_sum += u[i] - f_susp
        pitch_moment += arm_l * u[i] - arm_l * cos_th * f_susp
        roll_moment += arm_s * u[i] - arm_s * cos_al * f_susp
        tyre = car[_KT + i] * (s[3 + i] - z[i])
        out[10 + i] = (f_susp - tyre - u[i]) / car[_MU + i]
    for j in range(7):
        out[j] = s[7 + j]
    out[7] = force_sum / car[_M]
    out[8] = pitch_moment / car[_I_PITCH]
    out[9] = roll_moment / car[_I_ROLL]


@njit(cache=True, error_model="numpy", inline="always")
def _row_derivative(
    state: np.ndarray, z: np.ndarray, u_cmd: np.ndarray, params: PlantArrays, n: int,
    car: np.ndarray, s: np.ndarray, zr: np.ndarray, u: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Car ``n``: load its parameters into ``car``, state into ``s``, road into ``zr``, the applied
    (clamped) force into ``u``, and its derivative into ``out`` (scratch arrays owned by the caller)."""
    _load_car(params, n, car)
    _clamp_row(u_cmd, n, car[_LIMIT], u)
    for i in range(4):
        zr[i] = z[n, i]
    for j in range(14):
        s[j] = state[n, j]
    _car_derivative(s, zr, u, car, out)


@njit(cache=True, error_model="numpy")
def state_derivative_into(state: np.ndarray, z: np.ndarray, u_cmd: np.ndarray, params: PlantArrays,
                          out: np.ndarray) -> None:  # fmt: skip
    """Write d(state)/dt (N, 14) into ``out`` for road ``z`` (N, 4) m and commanded force ``u_cmd`` (N, 4) N."""
    car = np.empty(_CAR_SIZE)
    s = np.empty(14)
    zr = np.empty(4)
    u = np.empty(4)
    d = np.empty(14)
    for n in range(state.shape[0]):
        _row_derivative(state, z, u_cmd, params, n, car, s, zr, u, d)
        for j in range(14):
            out[n, j] = d[j]


def state_derivative(state: np.ndarray, z: np.ndarray, u_cmd: np.ndarray, params: PlantArrays) -> np.ndarray:
    """d(state)/dt, shape (N, 14), of the nonlinear plant; ``u_cmd`` is clamped to the actuator limit first."""
    state = np.ascontiguousarray(state, dtype=np.float64)
    out = np.empty_like(state)
    state_derivative_into(
        state, np.ascontiguousarray(z, dtype=np.float64), np.ascontiguousarray(u_cmd, dtype=np.float64), params, out
    )
    return out


#: rows of the scratch block of :func:`rk4_step_work` (each row at least ``_CAR_SIZE`` wide)
_RK4_WORK_ROWS = 11


@njit(cache=True)
def rk4_work() -> np.ndarray:
    """Scratch for :func:`rk4_step_work`, :func:`advance_work` and :func:`record_outputs_work` (allocate once)."""
    return np.empty((_RK4_WORK_ROWS, _CAR_SIZE))


@njit(cache=True, error_model="numpy")
def rk4_step(state: np.ndarray, z0: np.ndarray, zmid: np.ndarray, z1: np.ndarray, u_cmd: np.ndarray, h: float,
             params: PlantArrays) -> None:  # fmt: skip
    """Advance ``state`` (N, 14) IN PLACE by one classic RK4 step of ``h`` seconds.

    ``u_cmd`` (N, 4) N is held over the step (zero-order hold) and clamped to ±force_limit_n;
    ``z0``, ``zmid``, ``z1`` (N, 4) m are the road heights at t, t + h/2, t + h. Arrays must be
    float64 and C-contiguous (this is a numba kernel: callable from Python and from jitted code).
    Cars are independent: car n's result does not depend on the other rows (bit for bit).
    """
    rk4_step_work(state, z0, zmid, z1, u_cmd, h, params, rk4_work())


@njit(cache=True, error_model="numpy")
def rk4_step_work(state: np.ndarray, z0: np.ndarray, zmid: np.ndarray, z1: np.ndarray, u_cmd: np.ndarray, h: float,
                  params: PlantArrays, work: np.ndarray) -> None:  # fmt: skip
    """:func:`rk4_step` with caller-owned scratch ``work`` (:func:`rk4_work`): no allocation (compiled loops)."""
    car = work[0]
    u = work[1, :4]
    za = work[2, :4]
    zb = work[3, :4]
    zc = work[4, :4]
    s = work[5, :14]
    tmp = work[6, :14]
    k1 = work[7, :14]
    k2 = work[8, :14]
    k3 = work[9, :14]
    k4 = work[10, :14]
    half = 0.5 * h
    sixth = h / 6.0
    for n in range(state.shape[0]):
        _load_car(params, n, car)
        _clamp_row(u_cmd, n, car[_LIMIT], u)
        for i in range(4):
            za[i] = z0[n, i]
            zb[i] = zmid[n, i]
            zc[i] = z1[n, i]
        for j in range(14):
            s[j] = state[n, j]
        _car_derivative(s, za, u, car, k1)
        for j in range(14):
            tmp[j] = s[j] + half * k1[j]
        _car_derivative(tmp, zb, u, car, k2)
        for j in range(14):
            tmp[j] = s[j] + half * k2[j]
        _car_derivative(tmp, zb, u, car, k3)
        for j in range(14):
            tmp[j] = s[j] + h * k3[j]
        _car_derivative(tmp, zc, u, car, k4)
        for j in range(14):
            state[n, j] = s[j] + sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, error_model="numpy")
def _all_finite(x: np.ndarray) -> bool:
    for v in x.ravel():  # noqa: SIM110 (a plain loop is what numba compiles best)
        if not math.isfinite(v):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _advance(state: np.ndarray, z_half: np.ndarray, u_cmd: np.ndarray, h: float, substeps: int,
             params: PlantArrays) -> int:  # fmt: skip
    """One control period: ``substeps`` RK4 steps. Returns 0, or 1 / 2 for a non-finite command / road."""
    return advance_work(state, z_half, u_cmd, h, substeps, params, rk4_work())


@njit(cache=True, error_model="numpy")
def advance_work(state: np.ndarray, z_half: np.ndarray, u_cmd: np.ndarray, h: float, substeps: int,
                 params: PlantArrays, work: np.ndarray) -> int:  # fmt: skip
    """:func:`_advance` with caller-owned scratch ``work`` (:func:`rk4_work`): what a compiled loop calls."""
    if not _all_finite(u_cmd):
        return 1
    if not _all_finite(z_half):
        return 2
    for j in range(substeps):
        rk4_step_work(state, z_half[2 * j], z_half[2 * j + 1], z_half[2 * j + 2], u_cmd, h, params, work)
    return 0


@njit(cache=True, error_model="numpy")
def corner_measurements_into(state: np.ndarray, params: PlantArrays, deflection: np.ndarray,
                             deflection_rate: np.ndarray, upper_velocity: np.ndarray) -> None:  # fmt: skip
    """Write what each corner senses into the three (N, 4) arrays (see :func:`corner_measurements`)."""
    for n in range(state.shape[0]):
        s = state[n]
        cos_th = math.cos(s[1])
        cos_al = math.cos(s[2])
        sin_th = math.sin(s[1])
        sin_al = math.sin(s[2])
        for i in range(4):
            arm_l = params.longitudinal_arm_m[n, i]
            arm_s = params.lateral_arm_m[n, i]
            upper = s[0] + arm_l * sin_th + arm_s * sin_al
            upper_rate = s[7] + arm_l * cos_th * s[8] + arm_s * cos_al * s[9]
            deflection[n, i] = upper - s[3 + i]
            deflection_rate[n, i] = upper_rate - s[10 + i]
            upper_velocity[n, i] = upper_rate


def corner_measurements(
    state: np.ndarray, params: PlantArrays, out: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What a corner can sense, each (N, 4): deflection Δ = x − y_i (m), its rate (m/s), upper-end velocity ẋ (m/s).

    Exact (noise-free) values from the true geometry; sensor models live elsewhere.
    Pass ``out`` (three preallocated (N, 4) float64 arrays) to avoid allocation.
    """
    n_cars = state.shape[0]
    if out is None:
        out = (np.empty((n_cars, 4)), np.empty((n_cars, 4)), np.empty((n_cars, 4)))
    corner_measurements_into(state, params, out[0], out[1], out[2])
    return out


class PlantOutputs(NamedTuple):
    """Derived signals of a batch at one instant. Per-corner fields (N, 4); body accelerations (N,)."""

    upper_position_m: np.ndarray  # x_i
    upper_velocity_m_per_s: np.ndarray  # ẋ_i
    upper_acceleration_m_per_s2: np.ndarray  # ẍ_i
    deflection_m: np.ndarray  # Δ_i = x_i − y_i
    deflection_rate_m_per_s: np.ndarray  # Δ̇_i
    unsprung_position_m: np.ndarray  # y_i
    unsprung_velocity_m_per_s: np.ndarray  # ẏ_i
    unsprung_acceleration_m_per_s2: np.ndarray  # ÿ_i
    suspension_force_n: np.ndarray  # F_i = kΔ + cΔ̇ + friction, on the wheel upward
    dynamic_tyre_force_n: np.ndarray  # kt_i (z_i − y_i), positive = more tyre load
    commanded_force_n: np.ndarray  # u_i as commanded
    applied_force_n: np.ndarray  # u_i after the actuator limit
    road_height_m: np.ndarray  # z_i
    bounce_acceleration_m_per_s2: np.ndarray  # ÿ, (N,)
    pitch_acceleration_rad_per_s2: np.ndarray  # θ̈, (N,)
    roll_acceleration_rad_per_s2: np.ndarray  # α̈, (N,)

    @classmethod
    def empty(cls, n_cars: int) -> PlantOutputs:
        """Preallocated outputs for ``n_cars`` cars, to pass to :func:`record_outputs` every step."""
        corner = [np.zeros((n_cars, 4)) for _ in range(13)]
        body = [np.zeros(n_cars) for _ in range(3)]
        return cls(*corner, *body)


@njit(cache=True, error_model="numpy")
def record_outputs(state: np.ndarray, z: np.ndarray, u_cmd: np.ndarray, params: PlantArrays,
                   out: PlantOutputs) -> None:  # fmt: skip
    """Fill ``out`` with the derived signals of ``state`` (N, 14) under road ``z`` and command ``u_cmd`` (N, 4)."""
    record_outputs_work(state, z, u_cmd, params, out, rk4_work())


@njit(cache=True, error_model="numpy")
def record_outputs_work(state: np.ndarray, z: np.ndarray, u_cmd: np.ndarray, params: PlantArrays,
                        out: PlantOutputs, work: np.ndarray) -> None:  # fmt: skip
    """:func:`record_outputs` with caller-owned scratch ``work`` (:func:`rk4_work`): no allocation."""
    car = work[0]
    s = work[5, :14]
    zr = work[2, :4]
    u = work[1, :4]
    deriv = work[7, :14]
    for n in range(state.shape[0]):
        _row_derivative(state, z, u_cmd, params, n, car, s, zr, u, deriv)
        sin_th, cos_th = math.sin(s[1]), math.cos(s[1])
        sin_al, cos_al = math.sin(s[2]), math.cos(s[2])
        for i in range(4):
            arm_l = car[_ARM_L + i]
            arm_s = car[_ARM_S + i]
            upper = s[0] + arm_l * sin_th + arm_s * sin_al
            upper_rate = s[7] + arm_l * cos_th * s[8] + arm_s * cos_al * s[9]
            upper_acc = (deriv[7] + arm_l * (cos_th * deriv[8] - sin_th * s[8] * s[8])
                         + arm_s * (cos_al * deriv[9] - sin_al * s[9] * s[9]))  # fmt: skip
            deflection = upper - s[3 + i]
            rate = upper_rate - s[10 + i]
            out.upper_position_m[n, i] = upper
            out.upper_velocity_m_per_s[n, i] = upper_rate
            out.upper_acceleration_m_per_s2[n, i] = upper_acc
            out.deflection_m[n, i] = deflection
            out.deflection_rate_m_per_s[n, i] = rate
            out.unsprung_position_m[n, i] = s[3 + i]
            out.unsprung_velocity_m_per_s[n, i] = s[10 + i]
            out.unsprung_acceleration_m_per_s2[n, i] = deriv[10 + i]
            out.suspension_force_n[n, i] = _suspension_force(car, i, deflection, rate)
            out.dynamic_tyre_force_n[n, i] = car[_KT + i] * (zr[i] - s[3 + i])
            out.commanded_force_n[n, i] = u_cmd[n, i]
            out.applied_force_n[n, i] = u[i]
            out.road_height_m[n, i] = zr[i]
        out.bounce_acceleration_m_per_s2[n] = deriv[7]
        out.pitch_acceleration_rad_per_s2[n] = deriv[8]
        out.roll_acceleration_rad_per_s2[n] = deriv[9]


def mechanical_energy_j(state: np.ndarray, z: np.ndarray, params: PlantArrays) -> np.ndarray:
    """Kinetic + spring + tyre energy (J) of each car, shape (N,): ½q̇ᵀMq̇ + ½Σk_iΔ_i² + ½Σkt_i(y_i − z_i)².

    Conserved by the undamped, unforced, friction-free plant on a fixed road.
    """
    s = np.asarray(state, dtype=np.float64)
    p = params
    body = p.sprung_mass_kg * s[:, 7] ** 2 + p.pitch_inertia_kg_m2 * s[:, 8] ** 2 + p.roll_inertia_kg_m2 * s[:, 9] ** 2
    kinetic = 0.5 * (body + np.sum(p.unsprung_mass_kg * s[:, 10:14] ** 2, axis=1))
    upper = s[:, :1] + p.longitudinal_arm_m * np.sin(s[:, 1:2]) + p.lateral_arm_m * np.sin(s[:, 2:3])
    spring = 0.5 * np.sum(p.stiffness_n_per_m * (upper - s[:, 3:7]) ** 2, axis=1)
    tyre = 0.5 * np.sum(p.tyre_stiffness_n_per_m * (s[:, 3:7] - z) ** 2, axis=1)
    return kinetic + spring + tyre


# ---------------------------------------------------------------------------
# Python-facing plant


class FullCarPlant:
    """N full cars advanced one control period at a time (RK4 sub-steps, actuator force held).

    Typical loop (1 kHz)::

        plant = FullCarPlant(cal)                       # or FullCarPlant(cal, [imp1, imp2, ...])
        t_road = plant.time_s + plant.road_sample_offsets_s   # (2*substeps+1,) instants to sample the road
        plant.step(u_cmd, z_half)                       # u_cmd (N, 4) N, z_half (2*substeps+1, N, 4) m
        deflection, rate, velocity = plant.corner_measurements()

    ``state`` is the live (N, 14) array; writing to it changes the plant.
    """

    def __init__(
        self,
        calibration: Calibration,
        imperfections: Imperfections | Sequence[Imperfections] | None = None,
        n_cars: int | None = None,
    ) -> None:
        if imperfections is None or isinstance(imperfections, Imperfections):
            count = 1 if n_cars is None else n_cars
            variants = [PlantParams.from_calibration(calibration, imperfections)] * max(count, 0)
        else:
            variants = [PlantParams.from_calibration(calibration, imp) for imp in imperfections]
            if n_cars is not None and n_cars != len(variants):
                raise PlantError(f"n_cars={n_cars} but {len(variants)} imperfection sets were given")
        if len(variants) < 1:
            raise PlantError(f"n_cars must be >= 1, got {n_cars}")
        self._init(variants, calibration.timing.control_period_s, calibration.timing.plant_substeps)

    @classmethod
    def from_params(
        cls, params: PlantParams | Sequence[PlantParams], control_period_s: float, substeps: int = 1
    ) -> FullCarPlant:
        """A plant from explicit per-car parameters (one set, or one per car)."""
        variants = [params] if isinstance(params, PlantParams) else list(params)
        if not variants:
            raise PlantError("at least one car is needed")
        plant = cls.__new__(cls)
        plant._init(variants, control_period_s, substeps)
        return plant

    def _init(self, variants: list[PlantParams], control_period_s: float, substeps: int) -> None:
        period = _check_scalar("control_period_s", control_period_s, positive=True)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise PlantError(f"substeps must be an integer >= 1, got {substeps!r}")
        self.variants: tuple[PlantParams, ...] = tuple(variants)
        self.params: PlantArrays = stack_params(variants)
        self.n_cars = len(variants)
        self.control_period_s = period
        self.substeps = substeps
        self.step_s = period / substeps
        worst = max(self.variants, key=lambda p: p.fastest_rate_per_s())
        if self.step_s * worst.fastest_rate_per_s() > RK4_STABILITY_MARGIN:
            raise PlantError(
                f"RK4 step {self.step_s:g} s is too long for the fastest corner dynamics "
                f"({worst.fastest_rate_per_s():.0f} 1/s, e.g. friction slope Fc/v_s); raise plant_substeps "
                "or friction_regularising_speed_m_per_s"
            )
        self.road_points_per_step = 2 * substeps + 1
        self.road_sample_offsets_s = np.arange(self.road_points_per_step) * (0.5 * self.step_s)
        self._state = np.zeros((self.n_cars, STATE_SIZE))
        self._command = np.zeros((self.n_cars, N_CORNERS))
        self._road = np.zeros((self.n_cars, N_CORNERS))
        self._work = rk4_work()  # RK4 scratch owned by the plant: a step allocates nothing in the kernel
        self._steps = 0

    @property
    def time_s(self) -> float:
        """Simulated time (s): completed steps x control period."""
        return self._steps * self.control_period_s

    @property
    def state(self) -> np.ndarray:
        """The live state, (N, 14), order ``STATE_NAMES``."""
        return self._state

    @property
    def road_height_m(self) -> np.ndarray:
        """Road heights (N, 4) m at the current time (last point of the last ``z_half``)."""
        return self._road

    @property
    def commanded_force_n(self) -> np.ndarray:
        """The command (N, 4) N held during the last step."""
        return self._command

    def reset(self, state: np.ndarray | None = None, road_height_m: np.ndarray | None = None) -> None:
        """Back to time 0: ``state`` (N, 14) (default rest), road (N, 4) m (default 0), command 0."""
        self._state[...] = 0.0 if state is None else self._checked(state, (self.n_cars, STATE_SIZE), "state")
        self._road[...] = 0.0 if road_height_m is None else self._checked(
            road_height_m, (self.n_cars, N_CORNERS), "road_height_m"
        )
        self._command[...] = 0.0
        self._steps = 0

    def step(self, u_cmd: np.ndarray, z_half: np.ndarray) -> None:
        """Advance one control period with ``u_cmd`` (N, 4) N held; road at the half-step points.

        ``z_half`` (2*substeps+1, N, 4) m: road heights at ``time_s + road_sample_offsets_s``.
        """
        u = np.ascontiguousarray(u_cmd, dtype=np.float64)
        z = np.ascontiguousarray(z_half, dtype=np.float64)
        if u.shape != self._command.shape:
            raise PlantError(f"u_cmd must have shape {self._command.shape}, got {u.shape}")
        if z.shape != (self.road_points_per_step, self.n_cars, N_CORNERS):
            raise PlantError(
                f"z_half must have shape {(self.road_points_per_step, self.n_cars, N_CORNERS)}, got {z.shape}"
            )
        code = advance_work(self._state, z, u, self.step_s, self.substeps, self.params, self._work)
        if code == 1:
            raise PlantError("u_cmd contains a non-finite force")
        if code == 2:
            raise PlantError("z_half contains a non-finite road height")
        self._command[...] = u
        self._road[...] = z[-1]
        self._steps += 1

    def corner_measurements(
        self, out: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(deflection m, deflection rate m/s, upper-end velocity m/s), each (N, 4), of the current state."""
        return corner_measurements(self._state, self.params, out)

    def outputs(self, out: PlantOutputs | None = None) -> PlantOutputs:
        """Derived signals now; accelerations use the last command (held) and the current road."""
        if out is None:
            out = PlantOutputs.empty(self.n_cars)
        record_outputs(self._state, self._road, self._command, self.params, out)
        return out

    def static_tyre_load_n(self) -> np.ndarray:
        """Static tyre loads (N, 4) N of every car as built (laden with its payload, scaled body)."""
        return np.array([p.static_tyre_load_n() for p in self.variants])

    def energy_j(self) -> np.ndarray:
        """Mechanical energy (J) of each car, (N,), see :func:`mechanical_energy_j`."""
        return mechanical_energy_j(self._state, self._road, self.params)

    def _checked(self, value: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != shape:
            raise PlantError(f"{name} must have shape {shape}, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise PlantError(f"{name} contains a non-finite value")
        return arr


def mirrored(params: PlantParams) -> PlantParams:
    """The left/right mirror image of a car: c ↔ d and per-corner values FL ↔ FR, RL ↔ RR."""

    def swap(v: Corners) -> Corners:
        return (v[1], v[0], v[3], v[2])

    imp = params.imperfections

    return replace(
        params,
        unsprung_mass_kg=swap(params.unsprung_mass_kg),
        stiffness_n_per_m=swap(params.stiffness_n_per_m),
        damping_n_s_per_m=swap(params.damping_n_s_per_m),
        tyre_stiffness_n_per_m=swap(params.tyre_stiffness_n_per_m),
        coulomb_friction_n=swap(params.coulomb_friction_n),
        cg_to_left_side_m=params.cg_to_right_side_m,
        cg_to_right_side_m=params.cg_to_left_side_m,
        imperfections=replace(
            imp,
            coulomb_friction_n=swap(imp.coulomb_friction_n),
            spring_scale=swap(imp.spring_scale),
            damper_scale=swap(imp.damper_scale),
            payload_right_m=-imp.payload_right_m,
        ),
    )
