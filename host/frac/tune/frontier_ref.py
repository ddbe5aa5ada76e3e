"""The LQR frontier (:mod:`frac.frontier`) at the tuner's budgets, in the tuner's comfort measure.

For the nominal car and each road case, :meth:`frac.frontier.Frontier.best_at` is solved at
passive's budget scaled uniformly over the corners — RMS travel × ``travel``, RMS dynamic tyre
load × ``tyre``, pitch and roll acceleration ≤ passive (the frontier's standard budget,
docs/frontier.md §3) — for the unweighted and the Wk heave cost. A budget's comfort is the
tuner's: the mean over roads of (heave ratio + Wk heave ratio) / 2. "Every corner ≤ s × passive"
is exactly the tuner's "worst corner ≤ s", so a frontier point and a candidate at the same
abscissa have the same budget (the candidate's attitude is not limited: where it spends pitch or
roll, the frontier there is conservative).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from frac.calibration import Calibration
from frac.frontier.budget import Frontier
from frac.frontier.lqr import HEAVE_COSTS
from frac.frontier.measure import RoadCase
from frac.frontier.spectra import RoadSpectrum


@dataclass(frozen=True)
class FrontierPoint:
    travel_scale: float
    tyre_scale: float
    comfort: float  # mean over roads of (heave + Wk heave) / 2, ratio to passive; nan where infeasible
    feasible: bool

    def as_dict(self) -> dict[str, object]:
        return {"travel_scale": self.travel_scale, "tyre_scale": self.tyre_scale, "comfort": self.comfort,
                "feasible": self.feasible}  # fmt: skip


def frontier_points(cal: Calibration, cases: Sequence[RoadCase], budgets: Sequence[tuple[float, float]],
                    step: Callable[[str], None] | None = None) -> list[FrontierPoint]:  # fmt: skip
    """The frontier's comfort at each (travel scale, tyre scale) budget (module docstring)."""
    frontiers = [Frontier(cal, RoadSpectrum.for_vehicle(cal.vehicle, c.road_class, c.speed_m_per_s)) for c in cases]
    out = []
    for n, (travel, tyre) in enumerate(budgets):
        ratios, feasible = [], True
        for f in frontiers:
            budget = f.passive_budget.scaled(travel, tyre)
            for h in HEAVE_COSTS:
                p = f.best_at(budget, h)
                feasible &= p.feasible
                ratios.append(p.heave_rms_m_s2 / f.passive_heave(h))
        comfort = float(np.mean(ratios)) if feasible else float("nan")
        out.append(FrontierPoint(travel, tyre, comfort, feasible))
        if step is not None:
            step(f"frontier {n + 1}/{len(budgets)}: travel ≤ {travel:g}×, tyre load ≤ {tyre:g}× passive: "
                 f"comfort {comfort:.3f}")  # fmt: skip
    return out


def budgets_around(travel_limit: float, tyre_limit: float) -> list[tuple[float, float]]:
    """Budgets for the two plot panels: tyre load swept at the travel limit, travel swept at the tyre limit."""
    tyre = [(travel_limit, s * tyre_limit) for s in (0.9, 1.0, 1.1)]
    travel = [(s * travel_limit, tyre_limit) for s in (0.9, 1.15)]
    return tyre + travel
