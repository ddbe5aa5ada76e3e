"""Time-domain figures of a controller on the frontier's roads (what a controller is placed on the frontier by).

:func:`measure` runs one controller through :func:`frac.simulate.simulate` on an ISO 8608 road
(the default ``iso8608`` road of ``frac simulate``: coherent left/right tracks, rear delayed),
one car per seed in a single batch, and pools the seeds: RMS figures are the root of the mean
square over every sample of every seed, peaks the largest over all seeds. The standard cases
are ISO C at 20 m/s and ISO D at 10 m/s, seeds 0, 1, 2, 60 s each (:data:`STANDARD_CASES`).
Per-car figures come from :meth:`frac.simulate.SimulationResult.metrics` (docs/metrics.md);
only the RMS travel is taken from the recorded deflections with :func:`frac.metrics.rms`.
:func:`measure_passive` caches the passive figures per vehicle, road and seeds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.controllers import Controller
from frac.corners import CORNERS
from frac.frontier.errors import FrontierError
from frac.metrics import rms
from frac.resources import Limits
from frac.road import make_road
from frac.simulate import ProgressCallback, SimulationResult, simulate

FloatArray = NDArray[np.float64]

DEFAULT_SEEDS = (0, 1, 2)
DEFAULT_DURATION_S = 60.0


@dataclass(frozen=True)
class RoadCase:
    """An ISO 8608 class driven at a constant speed."""

    road_class: str
    speed_m_per_s: float

    @property
    def label(self) -> str:
        return f"ISO {self.road_class} @ {self.speed_m_per_s:g} m/s"

    @property
    def key(self) -> str:
        """File-name friendly: ``C20``."""
        return f"{self.road_class}{self.speed_m_per_s:g}".replace(".", "p")


STANDARD_CASES = (RoadCase("C", 20.0), RoadCase("D", 10.0))


@dataclass(frozen=True, eq=False)
class Measurement:
    """Pooled time-domain figures of one controller on one road case (per-corner arrays FL, FR, RL, RR)."""

    controller: str
    case: RoadCase
    seeds: tuple[int, ...]
    duration_s: float
    travel_rms_m: FloatArray
    travel_peak_m: FloatArray
    tyre_load_rms_ratio: FloatArray
    tyre_unload_peak_ratio: FloatArray
    heave_acc_rms_m_s2: float
    heave_acc_wk_rms_m_s2: float
    attitude_acc_rms_rad_s2: FloatArray  # pitch, roll
    force_rms_n: FloatArray

    def as_dict(self) -> dict[str, object]:
        return {
            "controller": self.controller,
            "road_class": self.case.road_class,
            "speed_m_per_s": self.case.speed_m_per_s,
            "seeds": list(self.seeds),
            "duration_s": self.duration_s,
            "heave_acc_rms_m_s2": self.heave_acc_rms_m_s2,
            "heave_acc_wk_rms_m_s2": self.heave_acc_wk_rms_m_s2,
            "travel_rms_m": self.travel_rms_m.tolist(),
            "travel_peak_m": self.travel_peak_m.tolist(),
            "tyre_load_rms_ratio": self.tyre_load_rms_ratio.tolist(),
            "tyre_unload_peak_ratio": self.tyre_unload_peak_ratio.tolist(),
            "attitude_acc_rms_rad_s2": self.attitude_acc_rms_rad_s2.tolist(),
            "force_rms_n": self.force_rms_n.tolist(),
        }


def _pooled_rms(per_car: object) -> FloatArray:
    """Root of the mean square over cars of equal-length records: (N,) or (N, k) per-car RMS -> () or (k,)."""
    return np.asarray(np.sqrt(np.mean(np.square(np.asarray(per_car, dtype=np.float64)), axis=0)))


def measure(
    calibration: Calibration,
    controller: str | Controller,
    case: RoadCase,
    *,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    duration_s: float = DEFAULT_DURATION_S,
    label: str | None = None,
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> Measurement:
    """Run ``controller`` (a name, or a :class:`Controller` built for ``len(seeds)`` cars) and pool the seeds.

    ``limits``: memory and time of the run (:mod:`frac.resources`; default: the defaults)."""
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise FrontierError("need at least one seed")
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise FrontierError(f"duration must be > 0 s, got {duration_s!r}")
    roads = [
        make_road("iso8608", calibration.vehicle, road_class=case.road_class, seed=s, speed_m_per_s=case.speed_m_per_s)
        for s in seeds
    ]
    result = simulate(calibration, controller, roads, duration_s, record_diagnostics=False, progress=progress,
                      limits=limits)  # fmt: skip
    name = label or (controller if isinstance(controller, str) else controller.name)
    return measurement_of(result, case, seeds, name)


def measurement_of(result: SimulationResult, case: RoadCase, seeds: Sequence[int], label: str,
                   cars: Sequence[int] | None = None) -> Measurement:  # fmt: skip
    """The pooled :class:`Measurement` of cars ``cars`` (default: all) of a run, one car per seed of ``case``."""
    cars = list(range(result.n_cars)) if cars is None else list(cars)
    if len(cars) != len(seeds):
        raise FrontierError(f"{len(cars)} cars for {len(seeds)} seeds: one car per seed")
    per_car = [result.metrics(i) for i in cars]

    def corners(name: str) -> FloatArray:
        return np.array([[m[f"{name}_{c}"] for c in CORNERS] for m in per_car])

    deflection = result.signals["deflection_m"]  # (K, N, 4)
    return Measurement(
        controller=label,
        case=case,
        seeds=tuple(int(s) for s in seeds),
        duration_s=float(result.settings["duration_s"]),  # type: ignore[arg-type]
        travel_rms_m=_pooled_rms([np.asarray(rms(deflection[:, i])) for i in cars]),
        travel_peak_m=np.max(corners("deflection_peak_m"), axis=0),
        tyre_load_rms_ratio=_pooled_rms(corners("tyre_load_rms_ratio")),
        tyre_unload_peak_ratio=np.max(corners("tyre_unload_peak_ratio"), axis=0),
        heave_acc_rms_m_s2=float(_pooled_rms([m["bounce_acc_rms_m_s2"] for m in per_car])),
        heave_acc_wk_rms_m_s2=float(_pooled_rms([m["bounce_acc_wk_rms_m_s2"] for m in per_car])),
        attitude_acc_rms_rad_s2=_pooled_rms([[m["pitch_acc_rms_rad_s2"], m["roll_acc_rms_rad_s2"]] for m in per_car]),
        force_rms_n=_pooled_rms(corners("force_rms_n")),
    )


#: Passive measurements already made: (vehicle, timing, case, seeds, duration) -> Measurement.
_PASSIVE_CACHE: dict[tuple[object, ...], Measurement] = {}


def measure_passive(
    calibration: Calibration,
    case: RoadCase,
    *,
    seeds: Sequence[int] = DEFAULT_SEEDS,
    duration_s: float = DEFAULT_DURATION_S,
    progress: ProgressCallback | None = None,
    limits: Limits | None = None,
) -> Measurement:
    """:func:`measure` of the passive car, computed once per (vehicle, timing, road case, seeds, duration)."""
    key = (calibration.vehicle, calibration.timing, case, tuple(int(s) for s in seeds), float(duration_s))
    if key not in _PASSIVE_CACHE:
        _PASSIVE_CACHE[key] = measure(calibration, "passive", case, seeds=seeds, duration_s=duration_s,
                                      progress=progress, limits=limits)  # fmt: skip
    return _PASSIVE_CACHE[key]
