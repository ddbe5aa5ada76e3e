"""Closed-loop runs: plant + road + controller, one car or a batch, at the control rate.

Each control period ``k`` (time ``t_k = k·T``):

1. the corners' sensors are read from the plant state (deflection, its rate, upper-end velocity);
2. the controller turns them into commanded forces;
3. the sample ``k`` is recorded: state at ``t_k`` and the force commanded at ``t_k``
   (accelerations are computed with that force, as it is applied from ``t_k`` on);
4. the plant advances to ``t_{k+1}`` with the force held (zero-order hold), RK4 sub-steps.

The controller therefore sees the state at the start of the period it acts on, like an
ECU that samples, computes and writes its output within the period.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frac.calibration import Calibration
from frac.controllers import Controller, make_controller
from frac.corners import CORNERS
from frac.metrics import ride_metrics
from frac.plant import FullCarPlant, Imperfections, PlantOutputs, record_outputs
from frac.resources import ROAD_BLOCK_STEPS, Estimate, Limits, estimate_run, plan
from frac.road import Road

#: Signals recorded by default: name -> (PlantOutputs field or state column, per-corner?)
BODY_SIGNALS = {
    "bounce_m": 0,
    "pitch_rad": 1,
    "roll_rad": 2,
    "bounce_velocity_m_s": 7,
    "pitch_rate_rad_s": 8,
    "roll_rate_rad_s": 9,
}
OUTPUT_SIGNALS = {
    "bounce_acc_m_s2": "bounce_acceleration_m_per_s2",
    "pitch_acc_rad_s2": "pitch_acceleration_rad_per_s2",
    "roll_acc_rad_s2": "roll_acceleration_rad_per_s2",
    "deflection_m": "deflection_m",
    "deflection_rate_m_s": "deflection_rate_m_per_s",
    "upper_position_m": "upper_position_m",
    "upper_velocity_m_s": "upper_velocity_m_per_s",
    "unsprung_position_m": "unsprung_position_m",
    "dynamic_tyre_force_n": "dynamic_tyre_force_n",
    "road_height_m": "road_height_m",
    "force_commanded_n": "commanded_force_n",
    "force_applied_n": "applied_force_n",
}
ALL_SIGNALS = (*BODY_SIGNALS, *OUTPUT_SIGNALS)
#: most diagnostics values a controller records per car and period (FRAC: 10 signals x 4 corners)
MAX_DIAGNOSTICS_PER_CAR = 40

ProgressCallback = Callable[[float], None]


class SimulationError(ValueError):
    """A simulation that cannot be set up as asked; one-line message."""


@dataclass
class SimulationResult:
    """Time series of one run. Body signals ``(K, N)``, corner signals ``(K, N, 4)``, ``t_s`` ``(K,)``."""

    controller: str
    road: str
    t_s: np.ndarray
    signals: dict[str, np.ndarray]
    static_tyre_load_n: np.ndarray  # (N, 4)
    settings: dict[str, object] = field(default_factory=dict)

    @property
    def control_period_s(self) -> float:
        return float(self.t_s[1] - self.t_s[0]) if len(self.t_s) > 1 else 1e-3

    @property
    def n_cars(self) -> int:
        return int(self.static_tyre_load_n.shape[0])

    def metrics(self, car: int = 0) -> dict[str, float]:
        """Ride and handling figures of car ``car`` (see docs/metrics.md)."""
        s = self.signals
        need = ("bounce_m", "pitch_rad", "roll_rad", "bounce_acc_m_s2", "pitch_acc_rad_s2", "roll_acc_rad_s2")
        missing = [n for n in (*need, "deflection_m", "dynamic_tyre_force_n", "force_applied_n") if n not in s]
        if missing:
            raise SimulationError(f"metrics need signals that were not recorded: {', '.join(missing)}")
        return ride_metrics(
            t_s=self.t_s,
            bounce_m=s["bounce_m"][:, car],
            pitch_rad=s["pitch_rad"][:, car],
            roll_rad=s["roll_rad"][:, car],
            bounce_acc_m_s2=s["bounce_acc_m_s2"][:, car],
            pitch_acc_rad_s2=s["pitch_acc_rad_s2"][:, car],
            roll_acc_rad_s2=s["roll_acc_rad_s2"][:, car],
            deflection_m=s["deflection_m"][:, car],
            tyre_force_n=s["dynamic_tyre_force_n"][:, car],
            static_load_n=self.static_tyre_load_n[car],
            force_n=s["force_applied_n"][:, car],
            tail_s=min(0.5, 0.25 * len(self.t_s) * self.control_period_s),
        )

    def car(self, index: int) -> dict[str, np.ndarray]:
        """All signals of one car: body ``(K,)``, corners ``(K, 4)``."""
        return {name: arr[:, index] for name, arr in self.signals.items()}


def recorded_per_car_step(names: Sequence[str] | None, diagnostics: bool) -> int:
    """float64 values a :class:`Recorder` of ``names`` (and diagnostics) stores per car and period."""
    names = list(names or ())
    n = sum(1 if name in BODY_SIGNALS else 4 for name in names)
    return n + (MAX_DIAGNOSTICS_PER_CAR if diagnostics and names else 0)


class Recorder:
    """Preallocated time series of a run: plant signals by name, plus any diagnostics dict per step.

    ``record(k, plant, z, u, diagnostics)`` stores sample ``k``: the plant state now, the derived
    outputs under road ``z`` (N, 4) and command ``u`` (N, 4), and each diagnostics array (N, 4)
    as ``ctrl_<name>``. Used by closed-loop simulation and by the HIL plant node alike.
    With ``spill_dir`` every array is a memory-mapped ``.npy`` file there instead of RAM
    (:mod:`frac.resources`: recordings beyond the memory limit).
    """

    def __init__(self, names: Sequence[str] | None, n_steps: int, n_cars: int, spill_dir: Path | None = None) -> None:
        self.names = [] if names is None else list(names)
        unknown = [s for s in self.names if s not in ALL_SIGNALS]
        if unknown:
            raise SimulationError(f"unknown signal(s) {', '.join(unknown)}; known: {', '.join(ALL_SIGNALS)}")
        self.n_steps = n_steps
        self.spill_dir = spill_dir
        self._out = PlantOutputs.empty(n_cars)
        self._rec: dict[str, np.ndarray] = {}
        for name in self.names:
            shape = (n_cars,) if name in BODY_SIGNALS else getattr(self._out, OUTPUT_SIGNALS[name]).shape
            self._rec[name] = self._zeros(name, (n_steps, *shape))
        self._body = [(self._rec[nm], col) for nm, col in BODY_SIGNALS.items() if nm in self._rec]
        self._fields = [(self._rec[nm], getattr(self._out, f)) for nm, f in OUTPUT_SIGNALS.items() if nm in self._rec]
        self._diag: dict[str, np.ndarray] = {}

    @property
    def active(self) -> bool:
        return bool(self.names)

    def record(
        self, k: int, plant: FullCarPlant, z: np.ndarray, u: np.ndarray, diagnostics: dict[str, np.ndarray] | None
    ) -> None:
        state = plant.state
        record_outputs(state, z, u, plant.params, self._out)
        for arr, col in self._body:
            arr[k] = state[:, col]
        for arr, src in self._fields:
            arr[k] = src
        for name, val in (diagnostics or {}).items():
            if name not in self._diag:
                self._diag[name] = self._zeros(f"ctrl_{name}", (self.n_steps, *np.shape(val)))
            self._diag[name][k] = val

    def _zeros(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        if self.spill_dir is None:
            return np.zeros(shape)
        return np.lib.format.open_memmap(self.spill_dir / f"{id(self):x}-{name}.npy", mode="w+", shape=shape)

    def signals(self, n_steps: int | None = None) -> dict[str, np.ndarray]:
        """The recorded arrays (the first ``n_steps`` samples if given, e.g. of an interrupted run)."""
        out = {**self._rec, **{f"ctrl_{name}": arr for name, arr in self._diag.items()}}
        return out if n_steps is None else {k: v[:n_steps] for k, v in out.items()}


def road_samples(roads: Sequence[Road], n_steps: int, plant: FullCarPlant) -> np.ndarray:
    """Road heights at every half sub-step of the run: shape ``(n_steps*2*substeps + 1, N, 4)``.

    One road shared by all cars is returned as a broadcast view (no per-car copy): a 10 s run
    of 1024 cars would otherwise hold 650 MB of identical heights.
    """
    h = 0.5 * plant.step_s
    n_half = n_steps * 2 * plant.substeps + 1
    t = np.arange(n_half) * h
    if len(roads) == 1:
        z = roads[0].heights(t)
        return np.broadcast_to(z[:, None, :], (n_half, plant.n_cars, 4))
    if len(roads) != plant.n_cars:
        raise SimulationError(f"{len(roads)} roads given for {plant.n_cars} cars (give one, or one per car)")
    return np.ascontiguousarray(np.stack([r.heights(t) for r in roads], axis=1))


class RoadWindows:
    """The road heights of each control period: ``window(k)`` is ``(2*substeps + 1, N, 4)`` for period ``k``.

    In memory (``block_steps=None``) it slices :func:`road_samples` of the whole run, computed once;
    with ``block_steps`` it computes ``block_steps`` periods at a time (recordings streamed to disk,
    :mod:`frac.resources`), so a long run never holds its whole road.
    """

    def __init__(self, roads: Sequence[Road], n_steps: int, plant: FullCarPlant, block_steps: int | None = None):
        self.roads = list(roads)
        self.n_steps = n_steps
        self.plant = plant
        self.stride = 2 * plant.substeps
        self.block_steps = block_steps
        self._first = 0
        self._z = road_samples(self.roads, n_steps, plant) if block_steps is None else self._block(0)

    def _block(self, first: int) -> np.ndarray:
        last = min(self.n_steps, first + int(self.block_steps or self.n_steps))
        self._first = first
        h = 0.5 * self.plant.step_s
        t = np.arange(first * self.stride, last * self.stride + 1) * h
        if len(self.roads) == 1:
            z = self.roads[0].heights(t)
            return np.broadcast_to(z[:, None, :], (t.size, self.plant.n_cars, 4))
        return np.ascontiguousarray(np.stack([r.heights(t) for r in self.roads], axis=1))

    def window(self, k: int) -> np.ndarray:
        if self.block_steps is not None and not self._first <= k < self._first + self.block_steps:
            self._z = self._block(k)
        i = (k - self._first) * self.stride
        return self._z[i : i + self.stride + 1]


def estimate_simulation(
    cal: Calibration, duration_s: float, n_cars: int, n_roads: int, record: Sequence[str] | None, diagnostics: bool
) -> Estimate:
    """What :func:`simulate` will need (:mod:`frac.resources`)."""
    return estimate_run(
        f"the simulation of {n_cars} car(s) over {duration_s:g} s",
        duration_s=duration_s, period_s=cal.timing.control_period_s, substeps=cal.timing.plant_substeps,
        n_cars=n_cars, n_roads=n_roads, recorded_per_car_step=recorded_per_car_step(record, diagnostics),
    )  # fmt: skip


def simulate(
    cal: Calibration,
    controller: str | Controller,
    road: Road | Sequence[Road],
    duration_s: float,
    *,
    n_cars: int | None = None,
    imperfections: Imperfections | Sequence[Imperfections] | None = None,
    record: Sequence[str] | None = ALL_SIGNALS,
    record_diagnostics: bool = True,
    progress: ProgressCallback | None = None,
    commands: Callable[[int, Controller], None] | None = None,
    limits: Limits | None = None,
) -> SimulationResult:
    """Run ``controller`` on ``road`` for ``duration_s`` seconds; return the recorded signals.

    ``road`` is one road for every car or one per car; ``imperfections`` one set for every
    car or one per car (then ``n_cars`` follows). ``record=None`` records nothing (for
    benchmarks). ``commands(k, controller)`` is called before step ``k`` (e.g. to switch mode).
    Before anything is allocated the run's memory and time are held against ``limits``
    (default :meth:`Limits.default`: refuse beyond, never stream; :mod:`frac.resources`).
    """
    if not np.isfinite(duration_s) or duration_s <= 0:
        raise SimulationError(f"duration must be > 0 s, got {duration_s}")
    roads = [road] if isinstance(road, Road) else list(road)
    if not roads:
        raise SimulationError("no road given")
    if n_cars is None:
        if imperfections is not None and not isinstance(imperfections, Imperfections):
            n_cars = len(imperfections)
        else:
            n_cars = len(roads)
    plant = FullCarPlant(cal, imperfections, n_cars=n_cars)
    n = plant.n_cars
    if len(roads) not in (1, n):
        raise SimulationError(f"{len(roads)} roads given for {n} cars (give one, or one per car)")
    budget = limits if limits is not None else Limits.default()
    need = estimate_simulation(cal, duration_s, n, len(roads), record, record_diagnostics)
    streamed = plan(need, budget) == "disk"
    ctrl = make_controller(controller, cal, n) if isinstance(controller, str) else controller
    if ctrl.n_cars != n:
        raise SimulationError(f"controller drives {ctrl.n_cars} cars, plant has {n}")
    ctrl.reset()
    period = cal.timing.control_period_s
    n_steps = need.n_steps
    road_windows = RoadWindows(roads, n_steps, plant, ROAD_BLOCK_STEPS if streamed else None)
    recorder = Recorder(record, n_steps, n, budget.spill_dir if streamed else None)
    meas = (np.zeros((n, 4)), np.zeros((n, 4)), np.zeros((n, 4)))
    report_every = max(1, n_steps // 20)
    for k in range(n_steps):
        if commands is not None:
            commands(k, ctrl)
        plant.corner_measurements(meas)
        u = ctrl.step(*meas)
        z_half = road_windows.window(k)
        if recorder.active:
            recorder.record(k, plant, z_half[0], u, ctrl.diagnostics() if record_diagnostics else None)
        plant.step(u, z_half)
        if progress is not None and (k + 1) % report_every == 0:
            progress((k + 1) / n_steps)
    static = np.tile(np.array(cal.vehicle.static_tyre_load_n()), (n, 1))
    return SimulationResult(
        controller=ctrl.name if isinstance(controller, Controller) else controller,
        road=roads[0].name,
        t_s=np.arange(n_steps) * period,
        signals=recorder.signals(),
        static_tyre_load_n=static,
        settings={"duration_s": n_steps * period, "control_period_s": period, "n_cars": n},
    )


def stderr_progress(label: str, min_interval_s: float = 0.5) -> ProgressCallback:
    """A progress callback printing ``label  42%`` to stderr, at most every ``min_interval_s``."""
    last = [0.0]
    start = time.perf_counter()

    def report(fraction: float) -> None:
        now = time.perf_counter()
        if fraction >= 1.0 or now - last[0] >= min_interval_s:
            last[0] = now
            end = "\n" if fraction >= 1.0 else "\r"
            sys.stderr.write(f"  {label:<28s} {fraction * 100:5.1f}%  {now - start:6.1f} s{end}")
            sys.stderr.flush()

    return report


__all__ = [
    "ALL_SIGNALS",
    "CORNERS",
    "SimulationError",
    "SimulationResult",
    "road_samples",
    "simulate",
    "stderr_progress",
]
