"""The FRAC law with λ and K_D frozen, as a linear state space per corner (docs/tuning.md §2).

With λ and K_D constant, the robust term u_d and the adaptive term u_p left out (both are
idle on random roads: ≤ 0.7 N and ≤ 0.5 N RMS, issue 9) and the force limit not reached,
the law of docs/control-law.md §3 is linear in a corner's measurements ``m = [δ, δ̇, v]``.
Its states are the reference filters ``q = LPF_τ0(v)``, ``r = LPF_τ0(δ)`` and the damping split
``b = LPF_fc(δ̇)`` (absent when f_c = 0: then b stays 0 and C0_hi acts on all of δ̇):

    x̃ = −τ0 q − r,   ẋ_d = (−δ − x̃)/τ0,   x̃̇ = ẋ_d − v,   ẍ_d = (v − δ̇ − ẋ_d)/τ0,
    σ = x̃̇ + λ x̃,    ẍ_r = ẍ_d + λ x̃̇,
    u = K0 δ + C0 b + C0_hi (δ̇ − b) + M0 ẍ_r + K_D σ.

The discrete filters of the controller (ZOH coefficients β = 1 − e^(−T/τ0),
β_c = 1 − e^(−2π f_c T)) are the exact samples of these continuous lags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.corners import N_CORNERS
from frac.tune.params import LawPoint

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CornerLaw:
    """``η̇ = a η + b m``, ``u = c η + d m`` with ``m = [δ, δ̇, v]`` (m, m/s, m/s) and u in N."""

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray

    @property
    def n_states(self) -> int:
        return int(self.a.shape[0])

    @staticmethod
    def passive() -> CornerLaw:
        return CornerLaw(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)), np.zeros((1, 3)))


def corner_law(point: LawPoint, stiffness_n_per_m: float, damping_n_s_per_m: float, mass_kg: float) -> CornerLaw:
    """The linear law of one corner with vehicle spring k, damper c and nominal mass M0."""
    tau, lam, kd = point.tau0, point.lam, point.kd
    k0 = point.k0_share * stiffness_n_per_m
    c0 = point.c0_share * damping_n_s_per_m
    c0_hi = point.c0_hi * damping_n_s_per_m

    def row(q: float, r: float, delta: float, rate: float, v: float) -> FloatArray:
        return np.array([q, r, delta, rate, v])  # over [q, r, δ, δ̇, v]

    x_t = row(-tau, -1, 0, 0, 0)
    xd_dot = (row(0, 0, -1, 0, 0) - x_t) / tau
    xt_dot = xd_dot - row(0, 0, 0, 0, 1)
    xd_ddot = (row(0, 0, 0, 0, 1) - row(0, 0, 0, 1, 0) - xd_dot) / tau
    sigma = xt_dot + lam * x_t
    xr_ddot = xd_ddot + lam * xt_dot
    u = k0 * row(0, 0, 1, 0, 0) + mass_kg * xr_ddot + kd * sigma + c0_hi * row(0, 0, 0, 1, 0)
    a = np.array([[-1 / tau, 0.0], [0.0, -1 / tau]])
    b = np.array([[0.0, 0.0, 1 / tau], [1 / tau, 0.0, 0.0]])  # q̇ = (v − q)/τ0, ṙ = (δ − r)/τ0
    c = u[:2][None, :]
    if point.split_hz > 0.0:
        wc = 2.0 * math.pi * point.split_hz  # ḃ = ω_c (δ̇ − b); u += (C0 − C0_hi) b
        a = np.block([[a, np.zeros((2, 1))], [np.zeros((1, 2)), np.array([[-wc]])]])
        b = np.vstack([b, [[0.0, wc, 0.0]]])
        c = np.hstack([c, [[c0 - c0_hi]]])
    return CornerLaw(a, b, c, u[2:][None, :])


def car_law(point: LawPoint, cal: Calibration) -> list[CornerLaw]:
    """The four corners' laws for the vehicle of ``cal`` and its nominal masses M0."""
    v = cal.vehicle
    return [corner_law(point, v.stiffness_n_per_m[i], v.damping_n_s_per_m[i], cal.frac.nominal_mass_kg[i])
            for i in range(N_CORNERS)]  # fmt: skip


def passive_law() -> list[CornerLaw]:
    return [CornerLaw.passive() for _ in range(N_CORNERS)]
