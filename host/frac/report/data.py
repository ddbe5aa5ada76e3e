"""Everything one report holds: the runs, the frontier, the evidence, and how long each stage took."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from frac.calibration import Calibration
from frac.frf.closed_loop import FrequencyResponse
from frac.frontier.budget import BudgetPoint, Frontier, FrontierDistance
from frac.report.config import ReportConfig, Series
from frac.report.evidence import FixedVsFloat, SilVsHil
from frac.report.runs import RandomRoadSummary
from frac.simulate import SimulationResult


@dataclass
class ReportData:
    """The inputs of every section; keys are :attr:`Series.key` and :attr:`RoadCase.key`."""

    cfg: ReportConfig
    cals: list[Calibration]
    names: list[str]
    baselines: list[Series]
    floats: list[Series]
    fixed: list[Series]
    ramp: dict[str, SimulationResult] = field(default_factory=dict)
    frf: dict[str, dict[tuple[str, float], FrequencyResponse]] = field(default_factory=dict)
    random: dict[str, dict[str, RandomRoadSummary]] = field(default_factory=dict)
    frontiers: dict[str, Frontier] = field(default_factory=dict)
    map_points: dict[tuple[str, str, float, float], BudgetPoint] = field(default_factory=dict)
    distances: dict[str, dict[str, FrontierDistance]] = field(default_factory=dict)
    fixed_vs_float: dict[str, list[FixedVsFloat]] = field(default_factory=dict)  # FRAC series key -> roads
    sil_vs_hil: SilVsHil | None = None
    fam_error: dict[str, dict[str, float]] = field(default_factory=dict)  # FRAC series key -> errors
    target: dict[str, Any] | None = None
    modes: list[tuple[str, float]] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)

    @property
    def compared(self) -> list[Series]:
        """Passive, FLC, PID and every FRAC calibration (float): the lines of most figures."""
        return [*self.baselines, *self.floats]

    def series(self, key: str) -> Series:
        for s in (*self.baselines, *self.floats, *self.fixed):
            if s.key == key:
                return s
        raise KeyError(key)
