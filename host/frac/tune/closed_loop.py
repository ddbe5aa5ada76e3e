"""The linear full car under the linearised law: closed-loop state space and its exact figures.

Plant: :func:`frac.frontier.model.full_car` (14 states, outputs heave acceleration, travel,
dynamic tyre load, force, pitch and roll acceleration), laden by a payload if asked. Each
corner's law (:mod:`frac.tune.linear_law`) reads that corner's ``[δ, δ̇, v]``; the sampled law's
timing is kept as two delays per corner, each a first-order Padé section (phase error below
1e-4 rad at 20 Hz): the force is held over the period (zero-order hold: T/2), and the filter
states q, r, b are updated after the output from held samples, so their part of the force lags
a further T/2 (the discrete lag ``η ← η + β (m − η)`` is the exact ZOH sample of the continuous
one). Measured against ``frac simulate`` on the same road: a uniform 1.5 T delay was 3 % off
in RMS heave acceleration for a law with a damping split; these two are within 1 %. Figures (:class:`LinearFigures`):

* random roads: RMS heave acceleration (unweighted and ISO 2631 Wk), travel, dynamic tyre
  load and force per corner, integrated exactly against the ISO 8608 road spectrum with the
  rear delay and the left/right coherence (:mod:`frac.frontier.spectra`, the frontier's grid);
* heave dwell (all four wheels in phase): the 1 Hz bounce gain |bounce / road| and, per
  corner, the peak of |dynamic tyre load / road| over 5–14 Hz (wheel hop);
* the limited ramp of ``frac simulate --road ramp`` (same road object): RMS heave
  acceleration over the road's default duration, sampled at the control rate (first-order-hold
  steps, exact for the piecewise-linear road);
* the largest real part of the closed loop's poles (stable if < 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy import linalg

from frac.calibration import Calibration
from frac.corners import CORNERS, N_CORNERS
from frac.frontier.lqr import frequency_response
from frac.frontier.measure import RoadCase
from frac.frontier.model import CarModel, full_car
from frac.frontier.spectra import RoadSpectrum, SpectralGrid, output_variances
from frac.linear_model import LinearFullCar
from frac.plant import Imperfections
from frac.road import RampRoad, make_road
from frac.tune.linear_law import CornerLaw

FloatArray = NDArray[np.float64]

#: Delays of the sampled law in control periods (module docstring; checked against frac simulate by test_tune.py):
#: the held output, and the extra lag of the filter states (updated after the output, from held samples).
OUTPUT_DELAY_PERIODS = 0.5
FILTER_LAG_PERIODS = 0.5
#: Heave-dwell bands: the bounce gain at this frequency, the tyre-load peak over this band (Hz).
BOUNCE_HZ = 1.0
WHEEL_HOP_BAND_HZ = (5.0, 14.0)
#: A closed loop counts as stable when its largest real pole part is below this (1/s).
STABILITY_LIMIT_PER_S = -1e-6
_MEASUREMENTS = tuple(name for c in CORNERS for name in
                      (f"deflection_{c}_m", f"deflection_rate_{c}_m_per_s", f"upper_velocity_{c}_m_per_s"))  # fmt: skip


@dataclass(frozen=True, eq=False)
class RoadFigures:
    """RMS figures on one random road (per-corner arrays FL, FR, RL, RR)."""

    heave_acc_rms_m_s2: float
    heave_acc_wk_rms_m_s2: float
    travel_rms_m: FloatArray
    tyre_load_rms_ratio: FloatArray
    force_rms_n: FloatArray

    def as_dict(self) -> dict[str, object]:
        return {"heave_acc_rms_m_s2": self.heave_acc_rms_m_s2, "heave_acc_wk_rms_m_s2": self.heave_acc_wk_rms_m_s2,
                "travel_rms_m": self.travel_rms_m.tolist(), "tyre_load_rms_ratio": self.tyre_load_rms_ratio.tolist(),
                "force_rms_n": self.force_rms_n.tolist()}  # fmt: skip


@dataclass(frozen=True, eq=False)
class LinearFigures:
    """Every linear figure of one car under one law (``roads`` keyed by :attr:`RoadCase.key`)."""

    max_real_pole_per_s: float
    roads: dict[str, RoadFigures]
    bounce_gain_1hz: float
    tyre_peak_n_per_m: FloatArray
    ramp_acc_rms_m_s2: float

    @property
    def stable(self) -> bool:
        return self.max_real_pole_per_s < STABILITY_LIMIT_PER_S

    def as_dict(self) -> dict[str, object]:
        return {"max_real_pole_per_s": self.max_real_pole_per_s, "stable": self.stable,
                "roads": {k: r.as_dict() for k, r in self.roads.items()}, "bounce_gain_1hz": self.bounce_gain_1hz,
                "heave_dwell_tyre_peak_n_per_m": self.tyre_peak_n_per_m.tolist(),
                "ramp_acc_rms_m_s2": self.ramp_acc_rms_m_s2}  # fmt: skip


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """``Ẋ = a X + b z``, ``y = c X + d z`` from the four road heights to the :class:`CarModel`'s outputs."""

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray


def _block_diag(blocks: Sequence[FloatArray], rows: int, cols: int) -> FloatArray:
    out = np.zeros((sum(b.shape[0] for b in blocks) if rows < 0 else rows, cols))
    r = c = 0
    for blk in blocks:
        out[r : r + blk.shape[0], c : c + blk.shape[1]] = blk
        r, c = r + blk.shape[0], c + blk.shape[1]
    return out


def _pade_stage(a: FloatArray, u: FloatArray, delay_s: float) -> tuple[FloatArray, FloatArray]:
    """Append a first-order Padé delay to the signals ``u = u @ X`` (k rows) of ``Ẋ = a X``: new states w with
    ``ẇ = (2/T)(u − w)``; returns the grown ``a`` and the delayed signals ``2 w − u`` over the grown state."""
    k, nx = u.shape
    p = 2.0 / delay_s
    grown = np.block([[a, np.zeros((nx, k))], [p * u, -p * np.eye(k)]])
    return grown, np.hstack([-u, 2.0 * np.eye(k)])


def closed_loop(model: CarModel, measurements: FloatArray, laws: Sequence[CornerLaw], period_s: float) -> ClosedLoop:
    """The closed loop of ``model`` with the per-corner ``laws`` on ``measurements`` (12, 14) rows [δ, δ̇, v] per
    corner, sampled every ``period_s`` (module docstring: the filter path lags T/2 more than the direct one, the
    output T/2; first-order Padé sections; ``period_s = 0``: continuous)."""
    n, k = model.a.shape[0], model.n_corners
    ns = sum(law.n_states for law in laws)
    ac = _block_diag([law.a for law in laws], ns, ns)
    bc = _block_diag([law.b for law in laws], ns, 3 * k) @ measurements  # η̇ = ac η + bc x
    cc = _block_diag([law.c for law in laws], k, ns)
    dc = _block_diag([law.d for law in laws], k, 3 * k) @ measurements  # u = cc η + dc x
    a = np.block([[model.a, np.zeros((n, ns))], [bc, ac]])
    filtered = np.hstack([np.zeros((k, n)), cc])
    direct = np.hstack([dc, np.zeros((k, ns))])
    if period_s > 0.0 and ns:
        a, filtered = _pade_stage(a, filtered, FILTER_LAG_PERIODS * period_s)
        direct = np.hstack([direct, np.zeros((k, a.shape[0] - direct.shape[1]))])
    commanded = applied = direct + filtered
    if period_s > 0.0:
        a, applied = _pade_stage(a, commanded, OUTPUT_DELAY_PERIODS * period_s)
        commanded = np.hstack([commanded, np.zeros((k, k))])
    nx = a.shape[0]
    a[:n] += model.b_u @ applied
    b = np.vstack([model.b_z, np.zeros((nx - n, k))])
    # outputs as frac simulate samples them: at t_k with the force commanded at t_k (docs/tuning.md §2)
    c = np.hstack([model.c, np.zeros((model.c.shape[0], nx - n))]) + model.d_u @ commanded
    return ClosedLoop(a, b, c, model.d_z.copy())


@njit(cache=True)
def _foh_outputs(phi: FloatArray, g1: FloatArray, g2: FloatArray, c: FloatArray, d: FloatArray,
                 z: FloatArray, dt: float) -> FloatArray:  # fmt: skip
    n_t = z.shape[0]
    x = np.zeros(phi.shape[0])
    out = np.empty((n_t, c.shape[0]))
    for k in range(n_t):
        out[k] = c @ x + d @ z[k]
        if k + 1 < n_t:
            x = phi @ x + g1 @ z[k] + g2 @ ((z[k + 1] - z[k]) / dt)
    return out


def time_response(loop: ClosedLoop, rows: slice | list[int], z: FloatArray, dt: float) -> FloatArray:
    """Outputs ``rows`` (n_t, n_rows) of the loop, at rest at t = 0, for road heights ``z`` (n_t, 4) sampled every
    ``dt``: first-order-hold steps (exact for a road linear between samples), ``expm`` of the augmented matrix
    ``[[A, B, 0], [0, 0, I], [0, 0, 0]] dt``."""
    n, m = loop.a.shape[0], loop.b.shape[1]
    aug = np.zeros((n + 2 * m, n + 2 * m))
    aug[:n, :n] = loop.a
    aug[:n, n : n + m] = loop.b
    aug[n : n + m, n + m :] = np.eye(m)
    e = linalg.expm(aug * dt)
    return np.asarray(_foh_outputs(e[:n, :n].copy(), e[:n, n : n + m].copy(), e[:n, n + m :].copy(),
                                   np.ascontiguousarray(loop.c[rows]), np.ascontiguousarray(loop.d[rows]),
                                   np.ascontiguousarray(z, dtype=np.float64), float(dt)))  # fmt: skip


def ramp_response(loop: ClosedLoop, row: int, road: RampRoad, t_s: NDArray[np.floating]) -> FloatArray:
    """Output ``row`` of the loop at the uniform times ``t_s`` on the limited ramp ``road`` (at rest before it)."""
    return time_response(loop, [row], np.asarray(road.heights(t_s)), float(t_s[1] - t_s[0]))[:, 0]


class LinearCar:
    """One car of the batch (the calibration's vehicle with a payload) with what every evaluation reuses."""

    def __init__(self, cal: Calibration, payload_kg: float, cases: Sequence[RoadCase], grid_points: int = 401) -> None:
        imp = Imperfections(payload_kg=payload_kg)
        self.payload_kg = payload_kg
        self.model = full_car(cal, imp)
        c, d = LinearFullCar.from_calibration(cal, imp).output_matrices(_MEASUREMENTS)
        assert not np.any(d), "corner measurements have no feed-through"
        self.measurements = c
        self.period_s = cal.timing.control_period_s
        self.cases = tuple(cases)
        self.grids = {case.key: SpectralGrid.build(RoadSpectrum.for_vehicle(cal.vehicle, case.road_class,
                                                                            case.speed_m_per_s), grid_points)
                      for case in self.cases}  # fmt: skip
        self.dwell_f = np.concatenate([[BOUNCE_HZ], np.linspace(*WHEEL_HOP_BAND_HZ, 91)])
        ramp = make_road("ramp", cal.vehicle)
        assert isinstance(ramp, RampRoad)
        self.ramp = ramp
        period = cal.timing.control_period_s
        self.ramp_t = np.arange(round(ramp.default_duration_s / period)) * period

    @property
    def label(self) -> str:
        return "nominal" if self.payload_kg == 0.0 else f"+{self.payload_kg:g} kg"

    def figures(self, laws: Sequence[CornerLaw]) -> LinearFigures:
        m = self.model
        loop = closed_loop(m, self.measurements, laws, self.period_s)
        pole = float(np.max(np.linalg.eigvals(loop.a).real))
        nan4 = np.full(N_CORNERS, math.nan)
        if pole >= 0.0:  # no steady state: figures are meaningless
            bad = RoadFigures(math.inf, math.inf, nan4, nan4, nan4)
            return LinearFigures(pole, {k: bad for k in self.grids}, math.inf, nan4, math.inf)
        roads = {}
        for key, grid in self.grids.items():
            h = frequency_response(loop.a, loop.b, loop.c, loop.d, grid.f_hz)
            heave_wk = h[:, 0:1, :] * grid.wk[:, None, None]
            rms = np.sqrt(np.maximum(output_variances(grid.f_hz, np.concatenate([heave_wk, h], axis=1), grid.s), 0.0))
            tyre = rms[1:][m.rows("tyre")]
            roads[key] = RoadFigures(float(rms[1]), float(rms[0]), rms[1:][m.rows("travel")],
                                     tyre / m.static_tyre_load_n, rms[1:][m.rows("force")])  # fmt: skip
        heave_in = np.sum(loop.b, axis=1, keepdims=True), np.sum(loop.d, axis=1, keepdims=True)
        hd = frequency_response(loop.a, heave_in[0], loop.c, heave_in[1], self.dwell_f)[:, :, 0]
        bounce = float(abs(hd[0, 0]) / (2.0 * math.pi * BOUNCE_HZ) ** 2)  # |acc| / ω² = |bounce|
        tyre_peak = np.max(np.abs(hd[1:, m.rows("tyre")]), axis=0)
        acc = ramp_response(loop, m.rows("heave").start, self.ramp, self.ramp_t)
        return LinearFigures(pole, roads, bounce, tyre_peak, float(np.sqrt(np.mean(acc**2))))
