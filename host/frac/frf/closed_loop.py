"""``frac frf``: frequency responses of the closed loop by sine dwell (paper figures 11-15).

Nonlinear controllers have no transfer function, so the response is *measured*: one
sine-dwell simulation per frequency, at a stated road amplitude, and the gain of each
output over the road input is fitted on the steady-state part (:func:`frac.frf.estimators.sine_dwell`).
All frequencies run together as one batch (one car per frequency), so a sweep costs one
simulation.

Three excitations, each exciting the motions the paper plots:

* ``heave`` (all four wheels in phase): bounce, bounce acceleration, tyre loads (figs. 11, 13);
* ``pitch`` (front and rear in anti-phase): pitch acceleration (fig. 12a);
* ``roll`` (left and right in anti-phase): roll acceleration (fig. 12b).

Amplitude: a dwell is only meaningful at a stated amplitude. The default, 10 mm at
0.5 Hz falling to keep road *velocity* at or below 0.1 m/s at high frequency
(``A(f) = min(A0, v_max / (2πf))``), keeps every controller inside the ±4000 N limit and
the suspension inside its working space, like a road of moderate quality.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from frac.calibration import Calibration
from frac.corners import CORNERS
from frac.frf.estimators import sine_dwell
from frac.resources import Limits
from frac.road import make_road
from frac.simulate import ProgressCallback, simulate

EXCITATION_OUTPUTS: dict[str, dict[str, str]] = {
    "heave": {
        "bounce_m": "body bounce / road (m/m)",
        "bounce_acc_m_s2": "body acceleration / road (m/s² per m)",
        **{f"dynamic_tyre_force_n_{c}": f"dynamic tyre load {c} / road (N/m)" for c in CORNERS},
    },
    "pitch": {"pitch_acc_rad_s2": "pitch acceleration / road (rad/s² per m)"},
    "roll": {"roll_acc_rad_s2": "roll acceleration / road (rad/s² per m)"},
}


def default_frequencies_hz(f_min: float = 0.5, f_max: float = 20.0, per_octave: int = 4) -> np.ndarray:
    """Logarithmically spaced frequencies, ``per_octave`` points per octave, endpoints included."""
    n = max(2, round(math.log2(f_max / f_min) * per_octave) + 1)
    return np.geomspace(f_min, f_max, n)


#: the signals a sine dwell records (the outputs of EXCITATION_OUTPUTS and the road)
RECORDED = (
    "bounce_m", "bounce_acc_m_s2", "pitch_acc_rad_s2", "roll_acc_rad_s2", "dynamic_tyre_force_n", "road_height_m"
)  # fmt: skip
SETTLE_S = 4.0
PERIODS = 6


def dwell_duration_s(frequencies_hz: Sequence[float] | np.ndarray, settle_s: float = SETTLE_S, periods: int = PERIODS
                     ) -> float:  # fmt: skip
    """Simulated time of a dwell batch: settling plus ``periods`` periods of the lowest frequency, s."""
    return settle_s + periods / float(np.min(frequencies_hz))


def dwell_amplitude_m(f_hz: float, amplitude_m: float, max_road_velocity_m_s: float) -> float:
    """Road amplitude at ``f_hz``: ``min(amplitude_m, v_max / (2π f))``."""
    return min(amplitude_m, max_road_velocity_m_s / (2 * math.pi * f_hz))


@dataclass
class FrequencyResponse:
    """Gains per output (arrays over ``frequencies_hz``) of one controller and excitation."""

    controller: str
    excitation: str
    frequencies_hz: np.ndarray
    amplitudes_m: np.ndarray
    gains: dict[str, np.ndarray]
    distortion: dict[str, np.ndarray]


def measure_frequency_response(
    cal: Calibration,
    controller: str,
    excitation: str,
    frequencies_hz: Sequence[float] | np.ndarray,
    *,
    amplitude_m: float = 0.01,
    max_road_velocity_m_s: float = 0.1,
    settle_s: float = SETTLE_S,
    periods: int = PERIODS,
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> FrequencyResponse:
    """Sine-dwell gains of the outputs of ``excitation`` for ``controller``, one batch run."""
    if excitation not in EXCITATION_OUTPUTS:
        raise ValueError(f"unknown excitation {excitation!r}; choose from {', '.join(EXCITATION_OUTPUTS)}")
    freqs = np.asarray(frequencies_hz, dtype=np.float64)
    amps = np.array([dwell_amplitude_m(f, amplitude_m, max_road_velocity_m_s) for f in freqs])
    roads = [
        make_road("sine", cal.vehicle, frequency_hz=float(f), amplitude_m=float(a), excitation=excitation)
        for f, a in zip(freqs, amps, strict=True)
    ]
    duration = dwell_duration_s(freqs, settle_s, periods)
    result = simulate(cal, controller, roads, duration, record_diagnostics=False, progress=progress, record=RECORDED,
                      limits=limits)  # fmt: skip
    t = result.t_s
    gains: dict[str, np.ndarray] = {}
    distortion: dict[str, np.ndarray] = {}
    for name in EXCITATION_OUTPUTS[excitation]:
        g = np.zeros(freqs.size)
        dist = np.zeros(freqs.size)
        for i, f in enumerate(freqs):
            u = result.signals["road_height_m"][:, i, 0]
            if name.startswith("dynamic_tyre_force_n_"):
                y = result.signals["dynamic_tyre_force_n"][:, i, CORNERS.index(name.rsplit("_", 1)[1])]
            else:
                y = result.signals[name][:, i]
            est = sine_dwell(t, u, y, float(f), steady_from_s=settle_s)
            g[i] = est.gain
            dist[i] = est.output_distortion
        gains[name] = g
        distortion[name] = dist
    return FrequencyResponse(controller, excitation, freqs, amps, gains, distortion)
