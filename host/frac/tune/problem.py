"""The tuning problem: comfort to maximise and the constraints, over a batch of cars and roads.

Every figure is a ratio to the passive car of the same payload on the same road (the
frequency-domain passive of :class:`frac.tune.closed_loop.LinearCar`). Comfort is the mean,
over cars and roads, of ``(RMS heave acc. ratio + RMS Wk heave acc. ratio) / 2`` — smaller is
better (1 = passive). A constraint is a limit on a ratio, applied to every car, road and
corner it has; :meth:`Problem.evaluate` returns each entry as ``figure / limit`` (feasible
when every entry ≤ 1) and an unstable closed loop as :data:`UNSTABLE_USAGE` on every entry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from frac.calibration import Calibration
from frac.frontier.measure import RoadCase
from frac.tune.closed_loop import LinearCar, LinearFigures
from frac.tune.errors import TuneError
from frac.tune.linear_law import car_law, passive_law
from frac.tune.params import LawPoint

FloatArray = NDArray[np.float64]

#: usage of every constraint entry (and comfort) reported for an unstable closed loop
UNSTABLE_USAGE = 10.0


@dataclass(frozen=True)
class Constraints:
    """Limits as ratios to passive; ``None`` switches one off (stability is always required)."""

    tyre_load_rms: float | None = 1.0  # RMS dynamic tyre load, every corner, car and road
    travel_rms: float | None = 1.05  # RMS suspension travel, every corner, car and road
    tyre_peak: float | None = 1.0  # heave-dwell tyre-load peak 5-14 Hz, every corner and car
    bounce_gain: float | None = 0.4  # heave-dwell |bounce / road| at 1 Hz, every car
    ramp_acc: float | None = 0.5  # limited ramp, RMS heave acceleration, every car

    def __post_init__(self) -> None:
        for name, value in self.as_dict().items():
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise TuneError(f"constraint {name} must be a ratio > 0 (or off), got {value!r}")

    def as_dict(self) -> dict[str, float | None]:
        return {"tyre_load_rms": self.tyre_load_rms, "travel_rms": self.travel_rms, "tyre_peak": self.tyre_peak,
                "bounce_gain": self.bounce_gain, "ramp_acc": self.ramp_acc}  # fmt: skip


@dataclass(frozen=True, eq=False)
class Ratios:
    """One car's figures over passive's: per road (acc, Wk, tyre (4,), travel (4,)), then dwell and ramp."""

    acc: dict[str, float]
    wk: dict[str, float]
    tyre: dict[str, FloatArray]
    travel: dict[str, FloatArray]
    bounce_gain: float
    tyre_peak: FloatArray
    ramp_acc: float

    def as_dict(self) -> dict[str, object]:
        return {"heave_acc_rms": self.acc, "heave_acc_wk_rms": self.wk,
                "tyre_load_rms": {k: v.tolist() for k, v in self.tyre.items()},
                "travel_rms": {k: v.tolist() for k, v in self.travel.items()},
                "bounce_gain_1hz": self.bounce_gain, "heave_dwell_tyre_peak": self.tyre_peak.tolist(),
                "ramp_acc_rms": self.ramp_acc}  # fmt: skip


def ratios(f: LinearFigures, p: LinearFigures) -> Ratios:
    r = f.roads
    q = p.roads
    return Ratios(
        acc={k: r[k].heave_acc_rms_m_s2 / q[k].heave_acc_rms_m_s2 for k in r},
        wk={k: r[k].heave_acc_wk_rms_m_s2 / q[k].heave_acc_wk_rms_m_s2 for k in r},
        tyre={k: r[k].tyre_load_rms_ratio / q[k].tyre_load_rms_ratio for k in r},
        travel={k: r[k].travel_rms_m / q[k].travel_rms_m for k in r},
        bounce_gain=f.bounce_gain_1hz / p.bounce_gain_1hz,
        tyre_peak=f.tyre_peak_n_per_m / p.tyre_peak_n_per_m,
        ramp_acc=f.ramp_acc_rms_m_s2 / p.ramp_acc_rms_m_s2,
    )


@dataclass(frozen=True, eq=False)
class Candidate:
    """One evaluated law: comfort, the constraint usage vector, the worst corners, and each car's ratios."""

    point: LawPoint
    stable: bool
    comfort: float
    usage: FloatArray
    worst_tyre: float
    worst_travel: float
    cars: dict[str, Ratios] = field(default_factory=dict)
    max_real_pole_per_s: float = math.nan

    @property
    def feasible(self) -> bool:
        return self.stable and bool(np.all(self.usage <= 1.0))

    @property
    def max_usage(self) -> float:
        return float(np.max(self.usage)) if self.usage.size else 0.0

    def as_dict(self) -> dict[str, object]:
        return {"parameters": self.point.as_dict(), "stable": self.stable, "feasible": self.feasible,
                "comfort": self.comfort, "worst_corner_tyre_load_rms": self.worst_tyre,
                "worst_corner_travel_rms": self.worst_travel, "max_constraint_usage": self.max_usage,
                "max_real_pole_per_s": self.max_real_pole_per_s,
                "cars": {k: r.as_dict() for k, r in self.cars.items()}}  # fmt: skip


class Problem:
    """Cars (the calibration's vehicle with each payload) over road cases, under ``constraints``."""

    def __init__(self, cal: Calibration, payloads_kg: Sequence[float], cases: Sequence[RoadCase],
                 constraints: Constraints, grid_points: int = 401) -> None:  # fmt: skip
        if not payloads_kg or not cases:
            raise TuneError("need at least one payload and one road")
        self.cal = cal
        self.constraints = constraints
        self.cars = [LinearCar(cal, p, cases, grid_points) for p in payloads_kg]
        self.passive = [car.figures(passive_law()) for car in self.cars]
        self.cases = tuple(cases)

    def figures(self, point: LawPoint) -> list[LinearFigures]:
        law = car_law(point, self.cal)
        return [car.figures(law) for car in self.cars]

    def evaluate(self, point: LawPoint) -> Candidate:
        figs = self.figures(point)
        pole = max(f.max_real_pole_per_s for f in figs)
        n_usage = self.usage_size
        if not all(f.stable for f in figs):
            return Candidate(point, False, UNSTABLE_USAGE, np.full(n_usage, UNSTABLE_USAGE), math.inf, math.inf,
                             max_real_pole_per_s=pole)  # fmt: skip
        cars = {car.label: ratios(f, p) for car, f, p in zip(self.cars, figs, self.passive, strict=True)}
        c = self.constraints
        comfort = float(np.mean([0.5 * (r.acc[k] + r.wk[k]) for r in cars.values() for k in r.acc]))
        usage: list[FloatArray] = []
        for r in cars.values():
            for k in r.acc:
                if c.tyre_load_rms is not None:
                    usage.append(r.tyre[k] / c.tyre_load_rms)
                if c.travel_rms is not None:
                    usage.append(r.travel[k] / c.travel_rms)
            if c.tyre_peak is not None:
                usage.append(r.tyre_peak / c.tyre_peak)
            if c.bounce_gain is not None:
                usage.append(np.array([r.bounce_gain / c.bounce_gain]))
            if c.ramp_acc is not None:
                usage.append(np.array([r.ramp_acc / c.ramp_acc]))
        worst_tyre = max(float(np.max(v)) for r in cars.values() for v in r.tyre.values())
        worst_travel = max(float(np.max(v)) for r in cars.values() for v in r.travel.values())
        vec = np.concatenate(usage) if usage else np.zeros(0)
        return Candidate(point, True, comfort, vec, worst_tyre, worst_travel, cars, pole)

    @property
    def usage_size(self) -> int:
        c = self.constraints
        per_road = 4 * ((c.tyre_load_rms is not None) + (c.travel_rms is not None))
        per_car = 4 * (c.tyre_peak is not None) + (c.bounce_gain is not None) + (c.ramp_acc is not None)
        return len(self.cars) * (len(self.cases) * per_road + per_car)
