"""Drift-free tracking error of eq. 36 from a corner's own sensors (docs/control-law.md section 2).

The reference is ``x_ref = y / (τ0 s + 1)``. With ``q = LPF(ẋ)`` and ``r = LPF(δ)`` (both
first-order lags of time constant τ0) the tracking error is ``x̃ = x_ref − x = −τ0 q − r``:
two stable filters of measured signals, no integrator, so nothing drifts.
"""

from __future__ import annotations

import math

from numba import njit


def filter_coefficient(period_s: float, time_constant_s: float) -> float:
    """Exact zero-order-hold coefficient β = 1 − exp(−T/τ) of the first-order lag."""
    return 1.0 - math.exp(-period_s / time_constant_s)


def split_coefficient(period_s: float, split_hz: float) -> float:
    """β_c = 1 − exp(−2π f_c T) of the damping-split low-pass (docs/control-law.md §3); 0 when f_c = 0 (no split)."""
    return 0.0 if split_hz == 0.0 else 1.0 - math.exp(-2.0 * math.pi * split_hz * period_s)


@njit(cache=True, inline="always")
def tracking_errors(
    delta: float, delta_dot: float, v: float, q: float, r: float, tau: float
) -> tuple[float, float, float]:
    """Return ``(x̃, x̃̇, ẍ_d)`` from deflection, its rate, upper-end velocity and the filter states.

    ``ẋ_d = (−δ − x̃)/τ0``, ``x̃̇ = ẋ_d − v``, ``ẍ_d = (v − δ̇ − ẋ_d)/τ0``.
    """
    x_tilde = -tau * q - r
    xd_dot = (-delta - x_tilde) / tau
    x_tilde_dot = xd_dot - v
    xd_ddot = (v - delta_dot - xd_dot) / tau
    return x_tilde, x_tilde_dot, xd_ddot
