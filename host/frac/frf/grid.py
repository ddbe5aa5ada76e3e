"""Frequency grids for sine-dwell responses that resolve the body and the wheel-hop peaks.

A dwell costs a car in a batch, so the grid is chosen, not merely dense:

1. :func:`log_grid` — ``per_octave`` points per octave between the limits (the skeleton);
2. :func:`mode_points` — points across each mode of the linear passive car
   (:meth:`frac.linear_model.LinearFullCar.modes`): ``f_d (1 + k ζ / 2)`` for ``k = −2 … 2``,
   i.e. across the half-power band ``f_d (1 ± ζ)`` in steps of a quarter of it. An active
   controller moves the body modes, so these points are only where the peaks *start*;
3. :func:`refinement_points` — where two neighbouring measured points differ by more than
   ``max_step_db`` in gain or ``max_step_deg`` in phase on any output, the geometric midpoint
   is added and measured in the next pass. This follows the peaks wherever the controller put
   them.

:func:`merge` keeps the union sorted and drops points closer than ``min_ratio`` (relative) to
one already there, so the refinement never measures the same frequency twice.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.linear_model import LinearFullCar
from frac.plant import Imperfections

FloatArray = NDArray[np.float64]

#: two frequencies closer than this ratio count as one point
MIN_RATIO = 1.01
#: steps across a mode, in units of ζ/2 (±ζ around the damped frequency: the half-power band)
MODE_STEPS = tuple(range(-2, 3))


def log_grid(f_min_hz: float, f_max_hz: float, per_octave: float) -> FloatArray:
    """``per_octave`` points per octave from ``f_min_hz`` to ``f_max_hz``, both included."""
    n = max(2, round(math.log2(f_max_hz / f_min_hz) * per_octave) + 1)
    return np.geomspace(f_min_hz, f_max_hz, n)


def mode_points(
    cal: Calibration, f_min_hz: float, f_max_hz: float, imperfections: Imperfections | None = None
) -> FloatArray:
    """Frequencies across every lightly damped mode of the passive linear car, within the limits."""
    points: list[float] = []
    for mode in LinearFullCar.from_calibration(cal, imperfections).modes():
        if mode.overdamped or mode.damping_ratio >= 0.7:
            continue
        for k in MODE_STEPS:
            points.append(mode.damped_frequency_hz * (1.0 + k * mode.damping_ratio / 2.0))
    f = np.array(points, dtype=np.float64)
    return f[(f >= f_min_hz) & (f <= f_max_hz)]


def merge(*grids: Iterable[float], min_ratio: float = MIN_RATIO) -> FloatArray:
    """The sorted union of ``grids``; of points closer than ``min_ratio`` the first one kept wins."""
    kept: list[float] = []
    for grid in grids:
        for f in grid:
            f = float(f)
            if all(max(f, g) / min(f, g) >= min_ratio for g in kept):
                kept.append(f)
    return np.array(sorted(kept), dtype=np.float64)


def refinement_points(
    frequencies_hz: FloatArray,
    gains: Mapping[str, FloatArray],
    phases_rad: Mapping[str, FloatArray],
    *,
    max_step_db: float = 1.0,
    max_step_deg: float = 10.0,
    min_ratio: float = MIN_RATIO,
) -> FloatArray:
    """Geometric midpoints of the neighbour pairs whose gain (dB) or unwrapped phase steps too far on any output."""
    f = np.asarray(frequencies_hz, dtype=np.float64)
    order = np.argsort(f)
    f = f[order]
    too_far = np.zeros(max(f.size - 1, 0), dtype=bool)
    for name, g in gains.items():
        g_db = 20.0 * np.log10(np.maximum(np.asarray(g)[order], 1e-300))
        too_far |= np.abs(np.diff(g_db)) > max_step_db
        if name in phases_rad:
            phase = np.degrees(np.unwrap(np.asarray(phases_rad[name])[order]))
            too_far |= np.abs(np.diff(phase)) > max_step_deg
    mid = np.sqrt(f[:-1] * f[1:])[too_far & (f[1:] / f[:-1] >= min_ratio**2)]
    return np.asarray(mid, dtype=np.float64)


def adaptive_start_grid(
    cal: Calibration,
    f_min_hz: float,
    f_max_hz: float,
    per_octave: float,
    *,
    refine_modes: bool = True,
    imperfections: Imperfections | None = None,
) -> FloatArray:
    """The first pass: the log skeleton plus, if asked, the points across the passive modes."""
    base = log_grid(f_min_hz, f_max_hz, per_octave)
    if not refine_modes:
        return base
    return merge(base, mode_points(cal, f_min_hz, f_max_hz, imperfections))
