"""What ``frac report`` runs: the configuration (full or quick) and the controllers ("series") it compares.

:data:`FULL` is the report of record (``frac report``); :data:`QUICK` (``frac report --quick``)
runs the same sections with shorter records, a coarser frequency grid and fewer frontier points,
for CI and for a first look. Every figure and claim is computed from the runs; nothing is typed in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from frac.calibration import Calibration
from frac.frf.closed_loop import DwellSettings
from frac.frontier.measure import STANDARD_CASES, RoadCase


@dataclass(frozen=True)
class ReportConfig:
    """Every knob of a report run (seconds, Hz, kg)."""

    name: str
    frf_per_octave: float = 6.0
    frf_passes: int = 1
    frf_mode_points: bool = True
    frf_settings: DwellSettings = field(default_factory=DwellSettings)
    frf_f_range_hz: tuple[float, float] = (0.5, 20.0)
    payloads_kg: tuple[float, ...] = (0.0, 150.0, 300.0)
    road_cases: tuple[RoadCase, ...] = STANDARD_CASES
    random_seeds: tuple[int, ...] = (0, 1, 2)
    random_duration_s: float = 60.0
    psd_resolution_hz: float = 0.125
    frontier_costs: tuple[str, ...] = ("unweighted", "wk")
    map_cost: str = "wk"
    map_travel_scales: tuple[float, ...] = (0.85, 1.0, 1.2)
    map_tyre_scales: tuple[float, ...] = (0.9, 1.0, 1.1)
    hil_duration_s: float = 1.0
    fixed_random_duration_s: float = 10.0
    workers: int = 1

    def as_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "frf_per_octave": self.frf_per_octave,
            "frf_passes": self.frf_passes,
            "frf_mode_points": self.frf_mode_points,
            "frf_settle_s": self.frf_settings.settle_s,
            "frf_periods": self.frf_settings.periods,
            "frf_amplitude_m": self.frf_settings.amplitude_m,
            "frf_max_road_velocity_m_s": self.frf_settings.max_road_velocity_m_s,
            "frf_f_range_hz": list(self.frf_f_range_hz),
            "payloads_kg": list(self.payloads_kg),
            "road_cases": [c.key for c in self.road_cases],
            "random_seeds": list(self.random_seeds),
            "random_duration_s": self.random_duration_s,
            "frontier_costs": list(self.frontier_costs),
            "map_cost": self.map_cost,
            "map_travel_scales": list(self.map_travel_scales),
            "map_tyre_scales": list(self.map_tyre_scales),
            "hil_duration_s": self.hil_duration_s,
            "fixed_random_duration_s": self.fixed_random_duration_s,
        }


FULL = ReportConfig("full")
QUICK = ReportConfig(
    "quick",
    frf_per_octave=4.0,
    frf_passes=0,
    frf_mode_points=False,
    frf_settings=DwellSettings(settle_s=2.0, periods=2),
    payloads_kg=(0.0, 300.0),
    random_seeds=(0,),
    random_duration_s=12.0,
    psd_resolution_hz=0.25,
    frontier_costs=("wk",),
    map_travel_scales=(1.0,),
    map_tyre_scales=(1.0,),
    hil_duration_s=0.7,
    fixed_random_duration_s=2.0,
)

#: colours of the baselines and of the FRAC calibrations, in order
BASELINE_STYLE = {"passive": "black", "flc": "tab:orange", "pid": "tab:green"}
FRAC_COLOURS = ("tab:blue", "tab:purple", "tab:red", "tab:brown", "tab:cyan", "tab:olive")
BASELINE_LABELS = {"passive": "passive", "flc": "FLC", "pid": "PID"}


@dataclass(frozen=True)
class Series:
    """One line of the report: a controller with one of the calibrations.

    ``key`` names files and JSON entries (``frac@comfort``), ``label`` the legend (``FRAC (comfort)``).
    """

    key: str
    label: str
    controller: str
    calibration: int
    colour: str
    dashed: bool = False
    style: dict[str, object] = field(default_factory=dict, compare=False)

    def line_style(self) -> dict[str, object]:
        return {"color": self.colour, "ls": "--" if self.dashed else "-"}


def calibration_names(cals: list[Calibration]) -> list[str]:
    """The file stem of each calibration (``default``, ``comfort``), made unique with ``#2``, ``#3``."""
    names: list[str] = []
    for cal in cals:
        stem = Path(cal.source).stem if cal.source else "default"
        name, n = stem, 2
        while name in names:
            name, n = f"{stem}#{n}", n + 1
        names.append(name)
    return names


def series_for(cals: list[Calibration], names: list[str]) -> tuple[list[Series], list[Series], list[Series]]:
    """(baselines, FRAC float per calibration, FRAC fixed-point per calibration)."""
    baselines = [Series(n, BASELINE_LABELS[n], n, 0, c) for n, c in BASELINE_STYLE.items()]
    several = len(cals) > 1
    floats, fixed = [], []
    for i, name in enumerate(names):
        suffix = f" ({name})" if several else ""
        colour = FRAC_COLOURS[i % len(FRAC_COLOURS)]
        floats.append(Series(f"frac@{name}" if several else "frac", f"FRAC{suffix}", "frac", i, colour))
        fixed.append(
            Series(
                f"frac-fixed@{name}" if several else "frac-fixed",
                f"FRAC fixed-point{suffix}",
                "frac-fixed",
                i,
                colour,
                dashed=True,
            )
        )
    return baselines, floats, fixed
