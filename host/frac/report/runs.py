"""The simulations behind the report, each in as few batch runs as the batch simulator allows.

* :func:`ramp_runs` — the limited ramp (paper figure 5), one run per series (figures 6-10);
* :func:`frequency_responses` — sine dwells of every series on the adaptive grid, all excitations
  (and, for passive and FRAC, all payloads) of a controller in its batches (figures 11-15);
* :func:`random_road_runs` — ISO 8608 roads: every road case and seed of a controller is one car of
  one batch; what the report shows (pooled RMS, VDV, PSDs, distributions, the frontier's
  :class:`~frac.frontier.measure.Measurement`) is reduced from it at once and the time series dropped.

The FRF batches use ``frac-dense`` (the Table 1 centroid from 16385 exact samples, equal to the
exact Mamdani within 1e-12 dB on these curves and 2x faster in batches); the time-domain runs use
the exact ``frac``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from frac.calibration import Calibration
from frac.frf.closed_loop import FrequencyResponse, measure_frequency_responses
from frac.frontier.measure import Measurement, RoadCase, measurement_of
from frac.iso2631 import apply_weighting, vibration_dose_value
from frac.metrics import chatter_reversals
from frac.report.config import ReportConfig, Series
from frac.road import make_road
from frac.simulate import ProgressCallback, SimulationResult, simulate

FloatArray = NDArray[np.float64]
Say = Callable[[str], None]
ProgressFactory = Callable[[str], ProgressCallback | None]

#: the signals a random-road run records (what metrics and the reductions need)
RANDOM_SIGNALS = (
    "bounce_m",
    "pitch_rad",
    "roll_rad",
    "bounce_acc_m_s2",
    "pitch_acc_rad_s2",
    "roll_acc_rad_s2",
    "deflection_m",
    "dynamic_tyre_force_n",
    "force_applied_n",
)
#: histogram bins: suspension travel (m) and dynamic tyre load over static load (1)
TRAVEL_BINS_M = np.linspace(-0.12, 0.12, 241)
TYRE_BINS = np.linspace(-1.6, 1.6, 321)
#: which controller runs the frequency-response batches for a series' controller
FRF_CONTROLLER = {"frac": "frac-dense"}
#: inputs measured per controller: PID appears only in figure 14 (heave input)
FRF_EXCITATIONS = {"pid": ("heave",)}


def ramp_road(cal: Calibration) -> object:
    return make_road("ramp", cal.vehicle)


def ramp_runs(
    cals: Sequence[Calibration], series: Sequence[Series], progress: ProgressFactory
) -> dict[str, SimulationResult]:
    """The limited ramp with each series, road default duration (event + 4 s)."""
    road = make_road("ramp", cals[0].vehicle)
    out = {}
    for s in series:
        out[s.key] = simulate(
            cals[s.calibration],
            s.controller,
            road,
            road.default_duration_s,
            record_diagnostics=False,
            progress=progress(f"ramp {s.label}"),
        )
    return out


def frequency_responses(
    cals: Sequence[Calibration],
    series: Sequence[Series],
    cfg: ReportConfig,
    progress: ProgressFactory,
    *,
    payload_keys: Sequence[str] = (),
) -> dict[str, dict[tuple[str, float], FrequencyResponse]]:
    """Every series' responses on the adaptive grid; series in ``payload_keys`` also at every payload (heave)."""
    out: dict[str, dict[tuple[str, float], FrequencyResponse]] = {}
    lo, hi = cfg.frf_f_range_hz
    for s in series:
        controller = FRF_CONTROLLER.get(s.controller, s.controller)
        common: dict[str, Any] = {
            "f_min_hz": lo,
            "f_max_hz": hi,
            "per_octave": cfg.frf_per_octave,
            "refine_modes": cfg.frf_mode_points,
            "passes": cfg.frf_passes,
            "settings": cfg.frf_settings,
        }
        res = measure_frequency_responses(
            cals[s.calibration],
            controller,
            FRF_EXCITATIONS.get(s.controller, ("heave", "pitch", "roll")),
            progress=progress(f"FRF {s.label}"),
            **common,
        )
        if s.key in payload_keys:
            extra = [p for p in cfg.payloads_kg if p != 0.0]
            if extra:
                res |= measure_frequency_responses(
                    cals[s.calibration],
                    controller,
                    ("heave",),
                    payloads_kg=extra,
                    progress=progress(f"FRF {s.label}, payloads"),
                    **common,
                )
        out[s.key] = res
    return out


@dataclass(frozen=True, eq=False)
class RandomRoadSummary:
    """What the report keeps of one series on one road case (seeds pooled)."""

    measurement: Measurement
    vdv_m_s175: float  # mean over seeds of the per-record VDV (equal record lengths)
    tyre_unload_peak_ratio_max: float
    force_peak_n: float
    chatter_reversals: int  # dF/dt sign reversals above 1e4 N/s, all corners and seeds
    psd_frequency_hz: FloatArray
    psd: dict[str, FloatArray]  # Wk heave (m/s²)²/Hz, pitch and roll acceleration (rad/s²)²/Hz
    travel_density: FloatArray  # (len(TRAVEL_BINS_M) - 1,) 1/m, pooled over corners and seeds
    tyre_density: FloatArray  # (len(TYRE_BINS) - 1,) pooled over corners and seeds


def _summaries(
    result: SimulationResult, cases: Sequence[RoadCase], seeds: Sequence[int], label: str, cfg: ReportConfig
) -> dict[str, RandomRoadSummary]:
    fs = 1.0 / result.control_period_s
    nper = round(fs / cfg.psd_resolution_hz)
    out = {}
    for k, case in enumerate(cases):
        cars = list(range(k * len(seeds), (k + 1) * len(seeds)))
        m = measurement_of(result, case, seeds, label, cars)
        s = result.signals
        wk = apply_weighting(s["bounce_acc_m_s2"][:, cars], fs)
        vdv = float(np.mean(np.asarray(vibration_dose_value(wk, fs))))
        psd: dict[str, FloatArray] = {}
        f = np.zeros(0)
        for name, x in (
            ("wk_heave", wk),
            ("pitch_acc", s["pitch_acc_rad_s2"][:, cars]),
            ("roll_acc", s["roll_acc_rad_s2"][:, cars]),
        ):
            f, p = signal.welch(x, fs=fs, nperseg=min(nper, x.shape[0]), axis=0)
            psd[name] = np.mean(p, axis=1)
        deflection = s["deflection_m"][:, cars].ravel()
        static = result.static_tyre_load_n[cars][None, :, :]
        tyre = (s["dynamic_tyre_force_n"][:, cars] / static).ravel()
        travel_density, _ = np.histogram(deflection, TRAVEL_BINS_M, density=True)
        tyre_density, _ = np.histogram(tyre, TYRE_BINS, density=True)
        out[case.key] = RandomRoadSummary(
            measurement=m,
            vdv_m_s175=vdv,
            tyre_unload_peak_ratio_max=float(np.max(m.tyre_unload_peak_ratio)),
            force_peak_n=float(np.max(np.abs(s["force_applied_n"][:, cars]))),
            chatter_reversals=int(
                np.sum(chatter_reversals(result.t_s, s["force_applied_n"][:, cars].reshape(len(result.t_s), -1)))
            ),
            psd_frequency_hz=f,
            psd=psd,
            travel_density=travel_density,
            tyre_density=tyre_density,
        )
    return out


def random_road_runs(
    cals: Sequence[Calibration],
    series: Sequence[Series],
    cfg: ReportConfig,
    progress: ProgressFactory,
    on_done: Callable[[Series, dict[str, RandomRoadSummary]], None] | None = None,
) -> dict[str, dict[str, RandomRoadSummary]]:
    """``{series key: {case key: summary}}``; every case and seed of a series is one car of one batch."""
    cases, seeds = cfg.road_cases, cfg.random_seeds
    out: dict[str, dict[str, RandomRoadSummary]] = {}
    for s in series:
        cal = cals[s.calibration]
        roads = [
            make_road("iso8608", cal.vehicle, road_class=c.road_class, seed=seed, speed_m_per_s=c.speed_m_per_s)
            for c in cases
            for seed in seeds
        ]
        result = simulate(
            cal,
            s.controller,
            roads,
            cfg.random_duration_s,
            record=RANDOM_SIGNALS,
            record_diagnostics=False,
            progress=progress(f"ISO 8608 {s.label}"),
        )
        out[s.key] = _summaries(result, cases, seeds, s.label, cfg)
        del result
        if on_done is not None:
            on_done(s, out[s.key])
    return out
