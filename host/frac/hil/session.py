"""One HIL run from start to finish: bus, ECU, bus log, plant node, results (``frac hil`` and the Python API).

:func:`run_hil` opens the bus, starts (or attaches to) the ECU, runs the plant node and returns a
:class:`HilResult`. On any error it still closes the log (flushed) and stops the ECU, and
raises :class:`HilRunError` whose ``partial`` holds everything recorded up to the failing
cycle, so the caller can write it (the CLI does: no data already produced is lost).

ECU choices (:attr:`HilConfig.ecu`):

* ``in-process`` (default on ``virtual``): the C application in this process behind a bus
  adapter (:class:`~frac.hil.inprocess_ecu.InProcessEcuNode`), calibration = the plant's
  (``embedded``, its name in FRAC 0.1, is accepted with a FracDeprecationWarning);
* ``process`` (default on ``socketcan``): ``frac-ecu`` started by the harness, built-in
  calibration; in lockstep it runs on the bench's virtual clock (``--test-virtual-clock``) and a
  reference ECU in this process mirrors it (exact frame counts, mismatch check); in real time it
  runs on its own tick (the production arrangement), without a reference;
* ``external``: an ECU already on the bus (a board on ``can0``); no reference unless asked.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import can
import numpy as np

from frac import current_name
from frac.calibration import Calibration
from frac.hil.bus import BusLog, BusOptions, open_bus
from frac.hil.ecu_process import EcuProcess, ExternalEcu, find_ecu
from frac.hil.errors import EcuError, HilError
from frac.hil.faults import Fault, FaultInjector
from frac.hil.frames import StatusRecord
from frac.hil.inprocess_ecu import InProcessEcuNode, wall_clock_us
from frac.hil.latency import RealTimeReport
from frac.hil.plant_node import TIMINGS, NodeSettings, PlantNode
from frac.hil.tester import Tester, TesterAction
from frac.plant import Imperfections
from frac.resources import SECONDS_PER_HIL_CYCLE, Estimate, Limits, estimate_run, plan
from frac.road import Road
from frac.sil.ecu import InProcessEcu
from frac.sil.library import SilError
from frac.sil.params import ParamsBlock, make_params
from frac.simulate import ALL_SIGNALS, SimulationResult, recorded_per_car_step

#: RAM per cycle besides the recording: forces, command counts, ECU status series, status records
HIL_BYTES_PER_CYCLE = 400
CONTROLLER_NAME = "frac-fixed"  # the same law as `frac simulate --controller frac-fixed`: results compare by name
#: frac-ecu's TEST mode: the control step runs on the bench's TestClock frames (lockstep runs only)
VIRTUAL_CLOCK_ARGS = ("--test-virtual-clock",)
ECU_KINDS = ("in-process", "process", "external")
#: old ECU kind names, accepted for one release with a DeprecationWarning
DEPRECATED_ECU_KINDS = {"embedded": "in-process"}


class HilRunError(HilError):
    """A run that stopped early; ``partial`` is the :class:`HilResult` of the cycles completed."""

    def __init__(self, message: str, partial: HilResult | None) -> None:
        super().__init__(message)
        self.partial = partial


@dataclass
class HilConfig:
    """Everything a HIL run needs besides the calibration. Times in seconds."""

    road: Road
    duration_s: float
    interface: str = "virtual"  # any python-can interface, or "config" (~/.canrc, $CAN_INTERFACE)
    channel: str = "vcan0"
    bus_options: BusOptions = field(default_factory=BusOptions)  # bit rates, interface keywords
    ecu: str | None = None  # in-process | process | external; None: in-process on virtual, process on socketcan
    ecu_path: Path | None = None  # frac-ecu binary (process); None: FRAC_ECU or build/host, built on demand
    reference: bool | None = None  # reference ECU in this process; None: on for process, off for external
    timing: str = "lockstep"
    time_scale: float = 1.0
    response_timeout_s: float = 2.0
    actuator_timeout_cycles: int = 3
    faults: Sequence[Fault] = ()
    tester: Sequence[TesterAction] = ()
    imperfections: Imperfections | None = None
    log_path: Path | None = None  # bus log without suffix (the format adds it); None: no log
    log_format: str = "log"
    log_start_s: float | None = None  # wall-clock time the lockstep log starts at; None: when it is opened
    ecu_ready_timeout_s: float = 10.0
    progress: Callable[[float], None] | None = None
    stop: threading.Event | None = None  # set it to end the run at the next cycle (as an interrupt)
    rt_priority: int = 0  # real time: SCHED_FIFO priority for the plant node (0: not asked)
    cpu: int | None = None  # real time: pin the plant node to this CPU (None: not asked)
    limits: Limits | None = None  # memory and time (frac.resources); None: the defaults, never streamed
    xcp: Any = None  # frac.xcp.hil.XcpAttachment: the in-process ECU's XCP slave, a session, DAQ (--xcp-log)

    def resolved_ecu(self) -> str:
        default = {"virtual": "in-process", "socketcan": "process"}.get(self.interface, "external")
        kind = self.ecu or default  # an adapter other than SocketCAN: the bench's real ECU
        kind = current_name(kind, DEPRECATED_ECU_KINDS, "ECU kind")
        if kind not in ECU_KINDS:
            raise HilError(f"unknown ECU kind {kind!r}; choose one of {', '.join(ECU_KINDS)}")
        if kind == "process" and self.interface != "socketcan":
            raise HilError("frac-ecu is a SocketCAN process: --ecu needs --interface socketcan (the virtual bus runs "
                           "the ECU in-process)")  # fmt: skip
        if kind == "in-process" and self.interface != "virtual":
            raise HilError("the in-process ECU lives on the python-can virtual bus; on socketcan the harness starts "
                           "frac-ecu or uses --external-ecu")  # fmt: skip
        return kind

    def check(self, cal: Calibration | None = None) -> str:
        """One-line HilError for any option that cannot run; with ``cal`` also the fault windows and tester
        times against the run and its memory and time (:mod:`frac.resources`). Returns ``"ram"`` or
        ``"disk"`` (where the recording goes; ``"ram"`` without ``cal``)."""
        if self.timing not in TIMINGS:
            raise HilError(f"unknown timing {self.timing!r}; choose one of {', '.join(TIMINGS)}")
        if not np.isfinite(self.duration_s) or self.duration_s <= 0:
            raise HilError(f"duration must be > 0 s, got {self.duration_s}")
        if not np.isfinite(self.time_scale) or self.time_scale <= 0:
            raise HilError(f"time scale must be > 0, got {self.time_scale}")
        if not np.isfinite(self.response_timeout_s) or self.response_timeout_s <= 0:
            raise HilError(f"response timeout must be > 0 s, got {self.response_timeout_s}")
        if self.actuator_timeout_cycles < 1:
            raise HilError(f"actuator timeout must be >= 1 cycle, got {self.actuator_timeout_cycles}")
        if not 0 <= self.rt_priority <= 99:
            raise HilError(f"real-time priority must be 0..99, got {self.rt_priority}")
        if self.cpu is not None and self.cpu not in os.sched_getaffinity(0):
            raise HilError(f"CPU {self.cpu} is not available to this process (have {sorted(os.sched_getaffinity(0))})")
        if any(f.kind == "ecu_kill" for f in self.faults) and self.resolved_ecu() == "external":
            raise HilError("fault ecu_kill needs an ECU the harness runs (not --external-ecu)")
        self.resolved_ecu()
        if cal is None:
            return "ram"
        period = cal.timing.control_period_s
        n_cycles = round(self.duration_s / period)
        for fault in self.faults:
            fault.check_in_run(period, n_cycles)
        for action in self.tester:
            if round(action.time_s / period) >= n_cycles:
                raise HilError(f"tester action {action.describe()} is at or after the run's end "
                               f"({self.duration_s:g} s)")  # fmt: skip
        return plan(self.estimate(cal), self.limits or Limits.default())

    def estimate(self, cal: Calibration) -> Estimate:
        """What the run will need: the recording of ``frac simulate`` plus the bus's per-cycle arrays."""
        period = cal.timing.control_period_s
        wall = period / self.time_scale if self.timing == "realtime" else 0.0
        need = estimate_run(
            f"the HIL run of {self.duration_s:g} s", duration_s=self.duration_s, period_s=period,
            substeps=cal.timing.plant_substeps, n_cars=1,
            recorded_per_car_step=recorded_per_car_step(ALL_SIGNALS, False),
            other_bytes_per_step=HIL_BYTES_PER_CYCLE, seconds_per_step=max(wall, SECONDS_PER_HIL_CYCLE),
        )  # fmt: skip
        if self.resolved_ecu() == "process":
            need = replace(need, seconds=need.seconds + self.ecu_ready_timeout_s)  # the ECU may take that to start
        return replace(need, seconds=need.seconds + self.response_timeout_s)  # a silent ECU: one wait, then an error


@dataclass
class HilResult:
    """A HIL run: the plant's time series (same signals as ``frac simulate``) plus what the bus told."""

    simulation: SimulationResult
    forces_raw: np.ndarray  # (K, 4) int32: the ActuatorCmd newtons applied in each cycle
    commands_per_cycle: np.ndarray  # (K,) int16: valid ActuatorCmd frames received in each cycle
    status: list[StatusRecord]
    status_cycle: list[int]  # cycle in which each status record arrived
    ecu_counters: dict[str, int]
    reference_counters: dict[str, int]
    harness: dict[str, int]
    faults: list[dict[str, object]]
    realtime: RealTimeReport | None
    settings: dict[str, Any]
    completed_cycles: int
    first_mismatch: str = ""
    error: str | None = None
    bus_log: Path | None = None
    timings_s: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Everything but the time series, JSON-ready (written as hil.json)."""
        return {
            "settings": self.settings,
            "completed_cycles": self.completed_cycles,
            "error": self.error,
            "bus_log": str(self.bus_log) if self.bus_log else None,
            "harness": self.harness,
            "ecu_counters": self.ecu_counters,
            "reference_counters": self.reference_counters,
            "first_reference_mismatch": self.first_mismatch or None,
            "faults": self.faults,
            "status_frames": len(self.status),
            "realtime": self.realtime.as_dict() if self.realtime else None,
            "timings_s": self.timings_s,
        }


def _law_params(cal: Calibration) -> ParamsBlock:
    try:
        return make_params(cal)
    except ValueError as exc:
        raise EcuError(f"cannot build the law parameters of the calibration: {exc}") from None


def _in_process_ecu(params: ParamsBlock | None) -> InProcessEcu:
    """The C application in this process (``params=None``: frac-ecu's built-in calibration)."""
    try:
        return InProcessEcu(params)
    except SilError as exc:
        raise EcuError(str(exc)) from None


def _ecu_endpoint(cfg: HilConfig, cal: Calibration, kind: str, bus: can.BusABC) -> tuple[Any, InProcessEcu | None]:
    """The ECU node and the reference ECU (or None)."""
    if kind == "in-process":
        return InProcessEcuNode(bus, _in_process_ecu(_law_params(cal))), None
    lockstep = cfg.timing == "lockstep"
    want_reference = cfg.reference if cfg.reference is not None else kind == "process"
    # frac-ecu's calibration (frac_default_params); a reference mirrors a virtual clock only
    reference = _in_process_ecu(None) if want_reference and lockstep else None
    if kind == "process":
        # lockstep: the bench's TestClock; real time: frac-ecu's own tick, at the bench's time scale (test option)
        if lockstep:
            args: tuple[str, ...] = VIRTUAL_CLOCK_ARGS
        elif cfg.time_scale == 1.0:
            args = ()
        elif 0.1 <= cfg.time_scale <= 10.0:
            args = ("--test-time-scale", repr(cfg.time_scale))
        else:
            raise HilError(f"frac-ecu runs its own clock at a time scale of 0.1 .. 10, not {cfg.time_scale:g}")
        proc = EcuProcess(find_ecu(cfg.ecu_path), cfg.channel, ready_timeout_s=cfg.ecu_ready_timeout_s,
                          extra_args=args)  # fmt: skip
        return proc, reference
    return ExternalEcu(), reference


def run_hil(cal: Calibration, cfg: HilConfig) -> HilResult:
    """Run one HIL scenario; :class:`HilRunError` (with ``partial``) if it cannot finish."""
    streamed = cfg.check(cal) == "disk"
    spill_dir = (cfg.limits.spill_dir if cfg.limits is not None else None) if streamed else None
    kind = cfg.resolved_ecu()
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    if kind == "process":
        find_ecu(cfg.ecu_path)  # a missing binary is reported before the bus is touched
    bus = open_bus(cfg.interface, cfg.channel, cfg.bus_options)
    log: BusLog | None = None
    node: PlantNode | None = None
    ecu: Any = None
    ecu_bus: can.BusABC | None = None
    reference: InProcessEcu | None = None
    error: BaseException | None = None
    ecu_counters: dict[str, int] = {}
    try:
        log = (BusLog(cfg.log_path, cfg.log_format, cfg.channel, start_s=cfg.log_start_s)
               if cfg.log_path is not None else None)  # fmt: skip
        ecu_bus = open_bus("virtual", cfg.channel) if kind == "in-process" else None
        ecu, reference = _ecu_endpoint(cfg, cal, kind, ecu_bus if ecu_bus is not None else bus)
        period = cal.timing.control_period_s
        n_cycles = round(cfg.duration_s / period)
        node = PlantNode(
            cal, cfg.road, cfg.duration_s, bus, ecu,
            imperfections=cfg.imperfections, log=log,
            injector=FaultInjector(cfg.faults, period, n_cycles),
            tester=Tester(cfg.tester, period), reference=reference,
            settings=NodeSettings(cfg.timing, cfg.response_timeout_s, cfg.time_scale, cfg.actuator_timeout_cycles,
                                  rt_priority=cfg.rt_priority, cpu=cfg.cpu),
            channel=cfg.channel, progress=cfg.progress, stop=cfg.stop, spill_dir=spill_dir,
        )  # fmt: skip
        if cfg.xcp is not None:
            if not isinstance(ecu, InProcessEcuNode) or cfg.timing != "lockstep":
                raise HilError("XCP in a HIL run needs the in-process ECU in lockstep timing")
            cfg.xcp.attach(ecu, node)
        if isinstance(ecu, EcuProcess):
            t0 = time.perf_counter()
            ecu.start()
            timings["ecu_start_s"] = time.perf_counter() - t0
        elif isinstance(ecu, InProcessEcuNode) and cfg.timing == "realtime":
            # its own tick on the wall clock, as on a car; its clock runs at the bench's time scale
            wall = wall_clock_us()
            ecu.start_thread(period / cfg.time_scale, lambda: int(wall() * cfg.time_scale))
        t0 = time.perf_counter()
        try:
            node.run()
        finally:
            timings["run_s"] = time.perf_counter() - t0
            if cfg.xcp is not None and cfg.xcp.attached:
                cfg.xcp.finish()
    except BaseException as exc:
        error = exc
    finally:
        if node is not None and not getattr(ecu, "synchronous", True):
            with contextlib.suppress(HilError):  # the rest of the traffic, for the log
                node._take(node._drain(), node.completed, wall=cfg.timing == "realtime")
        if ecu is not None:
            try:
                ecu_counters = ecu.close()
            except (HilError, OSError):
                ecu_counters = {}
        if log is not None:
            log.close()
        bus.shutdown()
        if ecu_bus is not None:
            ecu_bus.shutdown()
    timings["total_s"] = time.perf_counter() - t_start
    result = _result(cal, cfg, kind, node, ecu_counters, reference, log, timings, error) if node is not None else None
    if error is not None:
        if isinstance(error, HilError):
            raise HilRunError(str(error), result) from None
        if isinstance(error, KeyboardInterrupt):
            raise HilRunError("interrupted", result) from error
        raise error
    assert result is not None
    return result


def _error_text(error: BaseException | None) -> str | None:
    if error is None:
        return None
    if isinstance(error, KeyboardInterrupt):
        return "interrupted"
    return str(error) or type(error).__name__


def _result(
    cal: Calibration,
    cfg: HilConfig,
    kind: str,
    node: PlantNode,
    ecu_counters: dict[str, int],
    reference: InProcessEcu | None,
    log: BusLog | None,
    timings: dict[str, float],
    error: BaseException | None,
) -> HilResult:
    k = node.completed
    period = cal.timing.control_period_s
    settings: dict[str, Any] = {
        "duration_s": k * period,
        "requested_duration_s": cfg.duration_s,
        "control_period_s": period,
        "n_cars": 1,
        "interface": cfg.interface,
        "channel": cfg.channel,
        "bus_options": {k: str(v) for k, v in cfg.bus_options.bus_kwargs().items()},
        "ecu": kind,
        "reference_ecu": reference is not None,
        "timing": cfg.timing,
        "time_scale": cfg.time_scale,
        "response_timeout_s": cfg.response_timeout_s,
        "actuator_timeout_cycles": cfg.actuator_timeout_cycles,
        "tester": [a.describe() for a in cfg.tester],
        "faults": [f.describe() for f in cfg.faults],
    }
    sim = SimulationResult(
        controller=CONTROLLER_NAME,
        road=cfg.road.name,
        t_s=np.arange(k) * period,
        signals=node.signals(),
        static_tyre_load_n=node.plant.static_tyre_load_n(),
        settings=settings,
        transient_road=cfg.road.transient,
    )
    harness = node.counters.as_dict()
    harness["flood_frames"] = node.injector.flood_frames
    if log is not None:
        harness["logged_frames"] = log.frames
    return HilResult(
        simulation=sim,
        forces_raw=node.forces_raw[:k].copy(),
        commands_per_cycle=node.commands[:k].copy(),
        status=list(node.status.records),
        status_cycle=list(node.status_cycle),
        ecu_counters=ecu_counters,
        reference_counters=reference.counters() if reference is not None else {},
        harness=harness,
        faults=node.injector.summary(),
        realtime=node.realtime if cfg.timing == "realtime" else None,
        settings=settings,
        completed_cycles=k,
        first_mismatch=node.first_mismatch,
        error=_error_text(error),
        bus_log=log.path if log is not None else None,
        timings_s=timings,
    )
