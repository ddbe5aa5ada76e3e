"""Time-domain check of a calibration: the real law (fuzzy schedule, robust and adaptive terms, force limit,
discrete filters) in :func:`frac.simulate.simulate`, against the passive car on the same roads.

For each road case one batch per controller: one car per (payload, seed), the payload as
:class:`frac.plant.Imperfections` (the controller is not told); seeds pooled per payload with
:func:`frac.frontier.measure.measurement_of`. The limited ramp is one more batch (one car per
payload) over the road's default duration. Every figure is returned as a ratio to passive, in the
shape of :class:`frac.tune.problem.Ratios`' random-road and ramp parts, so it can be set beside
the linear prediction.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from frac.calibration import Calibration
from frac.frontier.measure import Measurement, RoadCase, measurement_of
from frac.metrics import rms
from frac.plant import Imperfections
from frac.road import make_road
from frac.simulate import ProgressCallback, simulate

DEFAULT_VERIFY_DURATION_S = 20.0
DEFAULT_VERIFY_SEEDS = (0,)

#: ``progress(label)`` -> a per-run progress callback (or None)
ProgressFactory = Callable[[str], ProgressCallback | None]


@dataclass(frozen=True, eq=False)
class TimeDomainFigures:
    """Per car label: random-road measurements (per road key) of the law and of passive, and the ramp RMS acc."""

    law: dict[str, dict[str, Measurement]]
    passive: dict[str, dict[str, Measurement]]
    ramp_acc_rms_m_s2: dict[str, float]
    passive_ramp_acc_rms_m_s2: dict[str, float]
    duration_s: float
    seeds: tuple[int, ...]

    def ratios(self, car: str) -> dict[str, object]:
        law, ref = self.law[car], self.passive[car]
        return {
            "heave_acc_rms": {k: law[k].heave_acc_rms_m_s2 / ref[k].heave_acc_rms_m_s2 for k in law},
            "heave_acc_wk_rms": {k: law[k].heave_acc_wk_rms_m_s2 / ref[k].heave_acc_wk_rms_m_s2 for k in law},
            "tyre_load_rms": {k: (law[k].tyre_load_rms_ratio / ref[k].tyre_load_rms_ratio).tolist() for k in law},
            "travel_rms": {k: (law[k].travel_rms_m / ref[k].travel_rms_m).tolist() for k in law},
            "tyre_unload_peak": {k: (law[k].tyre_unload_peak_ratio / ref[k].tyre_unload_peak_ratio).tolist()
                                 for k in law},
            "travel_peak": {k: (law[k].travel_peak_m / ref[k].travel_peak_m).tolist() for k in law},
            "ramp_acc_rms": self.ramp_acc_rms_m_s2[car] / self.passive_ramp_acc_rms_m_s2[car],
        }

    def as_dict(self) -> dict[str, object]:
        return {"duration_s": self.duration_s, "seeds": list(self.seeds),
                "cars": {car: {"ratios_vs_passive": self.ratios(car),
                               "law": {k: m.as_dict() for k, m in self.law[car].items()},
                               "passive": {k: m.as_dict() for k, m in self.passive[car].items()},
                               "ramp_acc_rms_m_s2": self.ramp_acc_rms_m_s2[car],
                               "passive_ramp_acc_rms_m_s2": self.passive_ramp_acc_rms_m_s2[car]}
                         for car in self.law}}  # fmt: skip


def car_label(payload_kg: float) -> str:
    """The label of a car of the batch (as :attr:`frac.tune.closed_loop.LinearCar.label`)."""
    return "nominal" if payload_kg == 0.0 else f"+{payload_kg:g} kg"


def verify(cal: Calibration, payloads_kg: Sequence[float], cases: Sequence[RoadCase], *,
           duration_s: float = DEFAULT_VERIFY_DURATION_S, seeds: Sequence[int] = DEFAULT_VERIFY_SEEDS,
           mode: str = "fuzzy", progress: ProgressFactory | None = None) -> TimeDomainFigures:  # fmt: skip
    """Simulate ``cal``'s FRAC law (``mode``) and passive on every road case and the ramp (module docstring)."""
    from frac.controllers.frac_law import FracController

    seeds = tuple(int(s) for s in seeds)
    layout = [(p, s) for p in payloads_kg for s in seeds]
    imps = [Imperfections(payload_kg=p) for p, _ in layout]
    labels = [car_label(p) for p in payloads_kg]
    law: dict[str, dict[str, Measurement]] = {lab: {} for lab in labels}
    ref: dict[str, dict[str, Measurement]] = {lab: {} for lab in labels}

    def prog(label: str) -> ProgressCallback | None:
        return None if progress is None else progress(label)

    for case in cases:
        roads = [make_road("iso8608", cal.vehicle, road_class=case.road_class, seed=s,
                           speed_m_per_s=case.speed_m_per_s) for _, s in layout]  # fmt: skip
        for name, store in (("frac", law), ("passive", ref)):
            ctrl = FracController(cal, len(layout), mode=mode) if name == "frac" else "passive"
            result = simulate(cal, ctrl, roads, duration_s, imperfections=imps, record_diagnostics=False,
                              progress=prog(f"{name} {case.key}"))  # fmt: skip
            for j, lab in enumerate(labels):
                cars = list(range(j * len(seeds), (j + 1) * len(seeds)))
                store[lab][case.key] = measurement_of(result, case, seeds, name, cars)
    ramp = make_road("ramp", cal.vehicle)
    ramp_imps = [Imperfections(payload_kg=p) for p in payloads_kg]
    ramp_rms: dict[str, dict[str, float]] = {}
    for name in ("frac", "passive"):
        ctrl = FracController(cal, len(payloads_kg), mode=mode) if name == "frac" else "passive"
        result = simulate(cal, ctrl, ramp, ramp.default_duration_s, imperfections=ramp_imps,
                          record=("bounce_acc_m_s2",), record_diagnostics=False, progress=prog(f"{name} ramp"))
        acc = result.signals["bounce_acc_m_s2"]
        ramp_rms[name] = {lab: float(rms(acc[:, j])) for j, lab in enumerate(labels)}
    return TimeDomainFigures(law, ref, ramp_rms["frac"], ramp_rms["passive"], float(duration_s), seeds)


def max_linear_error(linear: dict[str, object], time_domain: dict[str, object]) -> float:
    """Largest |linear − time domain| over every random-road and ramp ratio both have (a ratio to passive)."""
    worst = 0.0
    for key in ("heave_acc_rms", "heave_acc_wk_rms", "tyre_load_rms", "travel_rms"):
        lin, td = linear[key], time_domain[key]
        assert isinstance(lin, dict) and isinstance(td, dict)
        for road in td:
            worst = max(worst, float(np.max(np.abs(np.asarray(lin[road]) - np.asarray(td[road])))))
    return max(worst, abs(float(linear["ramp_acc_rms"]) - float(time_domain["ramp_acc_rms"])))  # type: ignore[arg-type]
