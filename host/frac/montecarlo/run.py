"""One Dask task: a chunk of cars of one study under one controller, as one compiled batch.

The chunk's cars are simulated together (one ``simulate`` call, one compiled loop: cars are
independent rows, bit for bit) on their own roads, and reduced to one table row per car:
the car's sampled parameters and its ride metrics (docs/metrics.md).
"""

from __future__ import annotations

import functools
from typing import Any

from frac.calibration import Calibration, load_calibration
from frac.montecarlo.sample import draw_car
from frac.montecarlo.spec import StudySpec
from frac.resources import Limits
from frac.road import make_road
from frac.simulate import simulate

#: the signals the ride metrics need (nothing else is recorded)
METRIC_SIGNALS = ("bounce_m", "pitch_rad", "roll_rad", "bounce_acc_m_s2", "pitch_acc_rad_s2", "roll_acc_rad_s2",
                  "deflection_m", "dynamic_tyre_force_n", "force_applied_n")  # fmt: skip


@functools.cache
def _calibration(path: str | None) -> Calibration:
    return load_calibration(path)


def run_chunk(spec: StudySpec, calibration: str | None, controller: str, first: int, stop: int,
              limits: Limits | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """Rows for cars ``first .. stop-1`` under ``controller``: parameters, road and every ride metric.

    ``limits``: memory and time one task may take (:mod:`frac.resources`; default its defaults).
    """
    cal = _calibration(calibration)
    draws = [draw_car(spec, car) for car in range(first, stop)]
    roads = [make_road("iso8608", cal.vehicle, road_class=d.values["road_class"], seed=d.road_seed,
                       speed_m_per_s=d.values["speed_m_per_s"]) for d in draws]  # fmt: skip
    result = simulate(cal, controller, roads, spec.duration_s, imperfections=[d.imperfections() for d in draws],
                      record=METRIC_SIGNALS, record_diagnostics=False, limits=limits)  # fmt: skip
    return [{"controller": controller, **d.columns(), **result.metrics(i)} for i, d in enumerate(draws)]
