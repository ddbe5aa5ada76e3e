"""Linear cars for ``frac frontier``: state space with road heights and actuator forces as inputs.

A :class:`CarModel` is ``ẋ = A x + B_z z + B_u u`` with the named outputs
``y = C x + D_z z + D_u u`` the frontier needs: the heave acceleration at the centre of
gravity; per corner the suspension travel, the dynamic tyre load (+ = more load) and the
actuator force; and the body's pitch and roll accelerations (full car only), which a
heave-only cost would otherwise trade away (docs/frontier.md §3). :func:`full_car` takes them
from :class:`frac.linear_model.LinearFullCar`
(the same linearisation the plant is checked against); :func:`quarter_car` is the
two-mass textbook model used to validate the method (tests/python/test_frontier.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.corners import CORNERS
from frac.linear_model import LinearFullCar
from frac.plant import Imperfections, PlantParams

FloatArray = NDArray[np.float64]

HEAVE = "heave_acc_m_s2"


@dataclass(frozen=True, eq=False)
class CarModel:
    """``ẋ = a x + b_z z + b_u u``; outputs ``y = c x + d_z z + d_u u`` named by ``output_names``.

    Shapes: a (n, n), b_z (n, k), b_u (n, k) for k corners; c (n_out, n), d_z / d_u (n_out, k).
    Output order (:meth:`rows`): heave acceleration (m/s²); travel (m), dynamic tyre load (N) and
    actuator force (N) of each corner in ``corners`` order; then the attitude accelerations
    named by ``attitude`` (rad/s², none for a quarter car).
    """

    name: str
    corners: tuple[str, ...]
    attitude: tuple[str, ...]
    a: FloatArray
    b_z: FloatArray
    b_u: FloatArray
    c: FloatArray
    d_z: FloatArray
    d_u: FloatArray
    static_tyre_load_n: FloatArray
    sprung_mass_kg: float

    @property
    def n_corners(self) -> int:
        return len(self.corners)

    @property
    def output_names(self) -> tuple[str, ...]:
        k = self.corners
        return (HEAVE, *(f"travel_{c}_m" for c in k), *(f"tyre_load_{c}_n" for c in k),
                *(f"force_{c}_n" for c in k), *(f"{name}_acc_rad_s2" for name in self.attitude))  # fmt: skip

    def rows(self, group: str) -> slice:
        """Output rows of ``"heave"``, ``"travel"``, ``"tyre"``, ``"force"`` or ``"attitude"``."""
        k = self.n_corners
        bounds = {"heave": (0, 1), "travel": (1, 1 + k), "tyre": (1 + k, 1 + 2 * k), "force": (1 + 2 * k, 1 + 3 * k),
                  "attitude": (1 + 3 * k, 1 + 3 * k + len(self.attitude))}  # fmt: skip
        lo, hi = bounds[group]
        return slice(lo, hi)

    def static_road_response(self) -> FloatArray:
        """X_s (n, k): the equilibrium state per metre of constant road height, ``−a⁻¹ b_z``."""
        return np.asarray(-np.linalg.solve(self.a, self.b_z))


def _force_rows(k: int, n: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    return np.zeros((k, n)), np.zeros((k, k)), np.eye(k)


def static_tyre_load_n(params: PlantParams, gravity_m_per_s2: float) -> FloatArray:
    """Static tyre load per corner of the (possibly laden) car: lever-rule share of its sprung mass plus unsprung."""
    a, b = params.cg_to_front_axle_m, params.cg_to_rear_axle_m
    c, d = params.cg_to_left_side_m, params.cg_to_right_side_m
    front, rear, left, right = b / (a + b), a / (a + b), d / (c + d), c / (c + d)
    share = params.sprung_mass_kg * np.array([front * left, front * right, rear * left, rear * right])
    return np.asarray((share + np.asarray(params.unsprung_mass_kg)) * gravity_m_per_s2)


def full_car(calibration: Calibration, imperfections: Imperfections | None = None) -> CarModel:
    """The 7-DOF full car of the calibration (with ``imperfections``, e.g. a payload), linearised about
    static equilibrium (14 states); tyre-load ratios are to the static load of that car (laden, if so)."""
    car = LinearFullCar.from_calibration(calibration, imperfections)
    names = ("bounce_acceleration_m_per_s2", *(f"deflection_{c}_m" for c in CORNERS),
             *(f"tyre_force_{c}_n" for c in CORNERS))  # fmt: skip
    c, d = car.output_matrices(names)
    ca, da = car.output_matrices(("pitch_acceleration_rad_per_s2", "roll_acceleration_rad_per_s2"))
    fc, fz, fu = _force_rows(len(CORNERS), car.a.shape[0])
    return CarModel(
        name="full car",
        corners=CORNERS,
        attitude=("pitch", "roll"),
        a=car.a,
        b_z=car.b_z,
        b_u=car.b_u,
        c=np.vstack([c, fc, ca]),
        d_z=np.vstack([d[:, :4], fz, da[:, :4]]),
        d_u=np.vstack([d[:, 4:], fu, da[:, 4:]]),
        static_tyre_load_n=static_tyre_load_n(car.params, calibration.vehicle.gravity_m_per_s2),
        sprung_mass_kg=car.params.sprung_mass_kg,
    )


def quarter_car(
    sprung_mass_kg: float,
    unsprung_mass_kg: float,
    stiffness_n_per_m: float,
    damping_n_s_per_m: float,
    tyre_stiffness_n_per_m: float,
    gravity_m_per_s2: float = 9.81,
) -> CarModel:
    """Two-mass quarter car, states ``[x_s, x_u, ẋ_s, ẋ_u]`` (absolute, m and m/s), one road input."""
    ms, mu, k, c, kt = sprung_mass_kg, unsprung_mass_kg, stiffness_n_per_m, damping_n_s_per_m, tyre_stiffness_n_per_m
    a = np.array([[0.0, 0.0, 1.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [-k / ms, k / ms, -c / ms, c / ms],
                  [k / mu, -(k + kt) / mu, c / mu, -c / mu]])  # fmt: skip
    b_z = np.array([[0.0], [0.0], [0.0], [kt / mu]])
    b_u = np.array([[0.0], [0.0], [1.0 / ms], [-1.0 / mu]])
    c_rows = np.vstack([a[2], [1.0, -1.0, 0.0, 0.0], [0.0, -kt, 0.0, 0.0], np.zeros(4)])
    d_z = np.array([[0.0], [0.0], [kt], [0.0]])
    d_u = np.array([[1.0 / ms], [0.0], [0.0], [1.0]])
    return CarModel("quarter car", ("Q",), (), a, b_z, b_u, c_rows, d_z, d_u,
                    np.array([(ms + mu) * gravity_m_per_s2]), ms)  # fmt: skip
