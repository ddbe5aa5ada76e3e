"""The frontier's Pareto set for one road, the placement of measured controllers on it, and ``frontier.json``.

:func:`pareto_set` solves :meth:`Frontier.best_at` on a grid of budgets that scale passive's
own: RMS travel × ``travel_scale`` and RMS dynamic tyre load × ``tyre_scale`` on every corner,
pitch and roll acceleration at most passive's. Every budget is solved from θ = 0 (warm starts
from a neighbour stall: see :meth:`Frontier.best_at`). :func:`road_document` assembles one
road's part of ``frontier.json``; :func:`write_json` writes the file atomically (a temporary name, then a rename).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from frac.frontier.budget import HEAVE_COSTS, BudgetPoint, Frontier, FrontierDistance
from frac.frontier.measure import Measurement
from frac.results_dir import json_clean as _clean
from frac.results_dir import write_json_atomic

DEFAULT_TRAVEL_SCALES = (0.7, 0.85, 1.0, 1.2, 1.4)
DEFAULT_TYRE_SCALES = (0.9, 1.0, 1.1)

StepCallback = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class ParetoPoint:
    """The frontier at passive's budget scaled by ``travel_scale`` and ``tyre_scale``, for each heave cost."""

    travel_scale: float
    tyre_scale: float
    points: dict[str, BudgetPoint]

    def as_dict(self, frontier: Frontier) -> dict[str, object]:
        return {
            "travel_scale": self.travel_scale,
            "tyre_scale": self.tyre_scale,
            **{h: {**p.as_dict(), "gain_pp": frontier.gain_pp(p)} for h, p in self.points.items()},
        }


def pareto_set(
    frontier: Frontier,
    travel_scales: Sequence[float] = DEFAULT_TRAVEL_SCALES,
    tyre_scales: Sequence[float] = DEFAULT_TYRE_SCALES,
    *,
    heave_costs: Sequence[str] = HEAVE_COSTS,
    step: StepCallback | None = None,
) -> list[ParetoPoint]:
    """The frontier on the grid of budget scales (tyre scale outer, travel scale inner)."""
    out: list[ParetoPoint] = []
    total = len(travel_scales) * len(tyre_scales)
    for tyre in tyre_scales:
        for travel in travel_scales:
            budget = frontier.passive_budget.scaled(travel, tyre)
            points = {h: frontier.best_at(budget, h) for h in heave_costs}
            out.append(ParetoPoint(float(travel), float(tyre), points))
            if step is not None:
                gains = ", ".join(f"{h} {frontier.gain_pp(p):+.1f} %{'' if p.feasible else ' (infeasible)'}"
                                  for h, p in points.items())  # fmt: skip
                step(f"frontier {len(out)}/{total}: travel x{travel:g}, tyre load x{tyre:g}: {gains}")
    return out


def passive_check(frontier: Frontier, passive: Measurement) -> dict[str, float]:
    """Relative difference (time domain / frequency domain − 1) of every passive RMS figure."""
    f = frontier.passive
    pairs = {
        "heave_acc_rms": (passive.heave_acc_rms_m_s2, f.heave_acc_rms_m_s2),
        "heave_acc_wk_rms": (passive.heave_acc_wk_rms_m_s2, f.heave_acc_wk_rms_m_s2),
    }
    for i, c in enumerate(frontier.model.corners):
        pairs[f"travel_rms_{c}"] = (passive.travel_rms_m[i], f.travel_rms_m[i])
        pairs[f"tyre_load_rms_{c}"] = (passive.tyre_load_rms_ratio[i], f.tyre_load_rms_ratio[i])
    for i, a in enumerate(frontier.model.attitude):
        pairs[f"{a}_acc_rms"] = (passive.attitude_acc_rms_rad_s2[i], f.attitude_acc_rms_rad_s2[i])
    return {k: float(t / q - 1.0) for k, (t, q) in pairs.items()}


def road_document(
    frontier: Frontier,
    *,
    pareto: Sequence[ParetoPoint],
    at_passive: Mapping[str, BudgetPoint],
    heave_only_at_passive: Mapping[str, BudgetPoint],
    measurements: Mapping[str, Measurement],
    distances: Mapping[str, FrontierDistance],
    passive_measured: Measurement | None,
) -> dict[str, object]:
    """One road's entry of ``frontier.json`` (the layout is documented in docs/frontier.md §7)."""
    sp = frontier.spectrum
    doc: dict[str, object] = {
        "road": {
            "road_class": sp.road_class, "speed_m_per_s": sp.speed_m_per_s, "band_hz": list(sp.band_hz),
            "rear_delay_s": sp.delay_s, "coherence": sp.coherence, "track_width_m": sp.track_width_m,
            "waviness": sp.waviness,
        },
        "design": {
            "control_weight": frontier.control_weight, "road_pole_rad_s": frontier.road_pole_rad_s,
            "grid_points": int(frontier.grid.f_hz.size),
        },
        "passive_frequency_domain": frontier.passive.as_dict(),
        "at_passive_budget": {h: {**p.as_dict(), "gain_pp": frontier.gain_pp(p)} for h, p in at_passive.items()},
        "heave_only_at_passive_budget": {
            h: {**p.as_dict(), "gain_pp": frontier.gain_pp(p)} for h, p in heave_only_at_passive.items()
        },
        "pareto": [p.as_dict(frontier) for p in pareto],
        "passive_time_vs_frequency": None if passive_measured is None else passive_check(frontier, passive_measured),
        "controllers": {
            name: {"measured": m.as_dict(), **({"distance": distances[name].as_dict()} if name in distances else {})}
            for name, m in measurements.items()
        },
    }  # fmt: skip
    return {k: _clean(v) for k, v in doc.items()}


def write_json(doc: Mapping[str, object], path: Path) -> Path:
    """Write ``doc`` as indented JSON to ``path`` atomically (:func:`frac.results_dir.write_json_atomic`)."""
    return write_json_atomic(path, _clean(dict(doc)), indent=1)
