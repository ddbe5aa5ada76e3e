"""The plant node: the 7-DOF car as the sensors and actuators on the HIL bus.

Each control cycle ``k`` (simulated time ``t_k = k·T``), in this order:

1. ECU fault events of the cycle (kill / restart), then the frames: TesterCmd (if an action is
   due), flood frames, attack frames (forged commands, replays, masquerades), delayed frames
   that are due, and the four sensor frames FL, FR, RL, RR from the plant state at ``t_k``
   (each through the fault injector); in lockstep last the TestClock frame of ``t_k``;
2. the frames go on the bus (and into the bus log, and into the reference ECU if there is one);
3. the node collects the ECU's answer: ActuatorCmd and the status frames;
4. the plant advances to ``t_{k+1}`` with the force of the cycle's last valid ActuatorCmd
   (zero-order hold), recorded exactly as :func:`frac.simulate.simulate` records (``Recorder``).

**Lockstep** (default) is a TEST bench on a virtual clock (:mod:`frac.hil.virtual_clock`): the
ECU's control step runs on the cycle's TestClock frame, never on a sensor frame, so every cycle
brings exactly one step whatever the faults. The node waits for the answer of the current cycle:
for the in-process ECU the answer is on the bus when its ``service()`` returns; for an ECU in
another process (``frac-ecu --test-virtual-clock``) the node waits for as many frames as the
**reference ECU** (the same C application in this process, fed the same frames) sent; without a
reference (``--external-ecu``) it waits for one ActuatorCmd. No answer within
``response_timeout_s`` is a :class:`HilTimeoutError` naming the cycle (never a hang); inside fault
windows a missing answer is expected and not an error.

**Real time** runs the same cycle on ABSOLUTE wall-clock deadlines ``t0 + k·T/scale``: the node
sleeps to the deadline, sends, and takes what arrives before the next deadline; the ECU runs on
its own periodic tick (production arrangement), no TestClock. A command that has not arrived by
then is a deadline miss (the actuator keeps its previous command).

The actuators check each ActuatorCmd's CRC (a bad one is ignored and counted) and fall back to
0 N after ``actuator_timeout_cycles`` cycles without a valid command (their own timeout,
docs/ecu.md section 4).
"""

from __future__ import annotations

import collections
import contextlib
import gc
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import can
import numpy as np

from frac.calibration import Calibration
from frac.can_contract import counter_delta, counter_next, counter_previous
from frac.corners import CORNERS
from frac.hil.bus import BusLog
from frac.hil.errors import BusError, HilTimeoutError
from frac.hil.faults import FaultInjector
from frac.hil.frames import (
    ACTUATOR_ID,
    ECU_TX_IDS,
    SENSOR_IDS,
    TESTER_ID,
    SensorValues,
    StatusAssembler,
    actuator_command,
    forces_raw,
    sensor_frame,
    virtual_clock_frame,
)
from frac.hil.latency import RealTimeMonitor, RealTimeReport
from frac.hil.tester import Tester
from frac.hil.virtual_clock import VirtualClockPort
from frac.plant import FullCarPlant, Imperfections
from frac.resources import ROAD_BLOCK_STEPS
from frac.road import Road
from frac.sil.ecu import InProcessEcu
from frac.simulate import ALL_SIGNALS, Recorder, RoadWindows

TIMINGS = ("lockstep", "realtime")
_POLL_S = 0.05  # longest single blocking receive, so a dead ECU process is noticed quickly
_SENSOR_ID_SET = frozenset(SENSOR_IDS.values())
_STALE_CYCLES = 50  # real time without a reference: an unanswered cycle older than this is given up
_MAX_LATE_READS = 64  # frames read past the next deadline before the cycle moves on


def enter_realtime(cpu: int | None, priority: int) -> tuple[str, Callable[[], None]]:
    """Pin this process to ``cpu`` and ask for SCHED_FIFO ``priority`` where asked and permitted.

    Returns a one-line description of what the node got (saying what was refused and why) and a
    function that puts affinity and policy back as they were.
    """
    said: list[str] = []
    undo: list[Callable[[], None]] = []
    if cpu is not None:
        try:
            before = os.sched_getaffinity(0)
            os.sched_setaffinity(0, {cpu})
            undo.append(lambda: os.sched_setaffinity(0, before))
            said.append(f"pinned to CPU {cpu}")
        except (OSError, ValueError) as exc:
            said.append(f"CPU {cpu} affinity refused ({getattr(exc, 'strerror', None) or exc})")
    else:
        said.append("CPU affinity not asked (--cpu)")
    if priority > 0:
        try:
            policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            undo.append(lambda: os.sched_setscheduler(0, policy, param))
            said.append(f"SCHED_FIFO priority {priority}")
        except (OSError, AttributeError) as exc:
            said.append(f"SCHED_FIFO {priority} not permitted ({getattr(exc, 'strerror', None) or exc})")
    else:
        said.append("normal scheduling (SCHED_FIFO not asked, --rt-priority)")
    said.append("GC off in the loop")

    def restore() -> None:
        for fn in reversed(undo):
            with contextlib.suppress(OSError):
                fn()

    return ", ".join(said), restore


class EcuEndpoint(Protocol):
    """What the plant node needs from the ECU it talks to (in-process, process or external)."""

    synchronous: bool
    killed: bool
    name: str

    def service(self) -> None: ...
    def check(self, where: str) -> None: ...
    def kill(self) -> None: ...
    def restart(self) -> None: ...


@dataclass
class NodeSettings:
    """Timing of the plant node. Times in seconds."""

    timing: str = "lockstep"
    response_timeout_s: float = 2.0
    time_scale: float = 1.0  # real time: wall-clock period = control period / time_scale
    actuator_timeout_cycles: int = 3
    fault_wait_s: float = 0.05  # lockstep without reference: wait for an answer inside fault windows
    spin_s: float = 200e-6  # real time: sleep to this long before each deadline, then spin to it
    rt_priority: int = 0  # real time: SCHED_FIFO priority to ask for (0: leave the scheduler alone)
    cpu: int | None = None  # real time: pin the plant node to this CPU (None: leave affinity alone)


@dataclass
class _Pending:
    """Real time: a cycle whose ActuatorCmd(s) have not all arrived."""

    cycle: int
    sent_s: float
    remaining: int
    answered: bool = False


@dataclass
class HarnessCounters:
    """What the plant node counted (frames and decisions), by name."""

    frames_sent: int = 0
    frames_received: int = 0
    sensor_frames: int = 0
    tester_frames: int = 0
    actuator_commands: int = 0
    actuator_rejected: int = 0  # bad CRC / malformed ActuatorCmd, ignored by the actuators
    actuator_lost: int = 0  # gaps in the ActuatorCmd alive counter
    actuator_timeouts: int = 0  # cycles at 0 N because no valid command came for actuator_timeout_cycles
    cycles_without_command: int = 0
    cycles_with_extra_commands: int = 0
    status_frames: int = 0
    status_bad: int = 0
    foreign_frames: int = 0  # frames of IDs the ECU does not send
    reference_mismatches: int = 0  # ECU frames that differ from the reference ECU's
    ecu_kills: int = 0
    ecu_restarts: int = 0
    log_timestamps_held: int = 0  # frames logged at the previous frame's time (they were seen after a later one)
    extra: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, int]:
        out = {k: v for k, v in vars(self).items() if k != "extra"}
        out.update(self.extra)
        return out


class PlantNode:
    """One car on a CAN bus against an ECU; run it with :meth:`run`, read the arrays afterwards."""

    def __init__(
        self,
        cal: Calibration,
        road: Road,
        duration_s: float,
        bus: can.BusABC,
        ecu: EcuEndpoint,
        *,
        imperfections: Imperfections | None = None,
        log: BusLog | None = None,
        injector: FaultInjector | None = None,
        tester: Tester | None = None,
        reference: InProcessEcu | None = None,
        settings: NodeSettings | None = None,
        channel: str = "",
        progress: Callable[[float], None] | None = None,
        stop: threading.Event | None = None,
        spill_dir: Path | None = None,
        on_cycle: Callable[[int], None] | None = None,
    ) -> None:
        self.settings = settings or NodeSettings()
        self.on_cycle = on_cycle  # called at the start of every lockstep cycle (XCP actions, frac.xcp.hil)
        if self.settings.timing not in TIMINGS:
            raise ValueError(f"unknown timing {self.settings.timing!r}; choose one of {', '.join(TIMINGS)}")
        self.cal = cal
        self.bus = bus
        self.ecu = ecu
        self.log = log
        self.reference = reference
        self._ref_port = VirtualClockPort(reference) if reference is not None else None
        self.channel = channel
        self.progress = progress
        self.stop = stop
        self.period_s = cal.timing.control_period_s
        self.plant = FullCarPlant(cal, imperfections, n_cars=1)
        self.n_steps = round(duration_s / self.period_s)
        self.injector = injector or FaultInjector((), self.period_s, self.n_steps)
        self.tester = tester or Tester((), self.period_s)
        # spill_dir: the recording streams to disk there and the road is computed in blocks (frac.resources)
        self._road = RoadWindows([road], self.n_steps, self.plant, None if spill_dir is None else ROAD_BLOCK_STEPS)
        self.recorder = Recorder(ALL_SIGNALS, self.n_steps, 1, spill_dir)
        self.road_name = road.name
        self._meas = (np.zeros((1, 4)), np.zeros((1, 4)), np.zeros((1, 4)))
        self._warm_up()
        self._counters = [0, 0, 0, 0]
        self._clock_counter = 0
        self._u_raw: tuple[int, int, int, int] = (0, 0, 0, 0)
        self._u = np.zeros((1, 4))
        self._silent_cycles = 0
        self._last_act_counter: int | None = None
        self._ref_alive = True
        self.forces_raw = np.zeros((self.n_steps, 4), dtype=np.int32)
        self.commands = np.zeros(self.n_steps, dtype=np.int16)
        self.status = StatusAssembler()
        self.status_cycle: list[int] = []  # cycle in which each status record arrived
        self.counters = HarnessCounters()
        self.completed = 0
        self.first_mismatch = ""
        self.realtime: RealTimeReport | None = None
        self._now_us = 0
        self._log_seq = 0
        self._log_slots = max(0, round(self.period_s * 1e6) - 1)  # µs of a cycle after its first
        self._log_last = 0.0

    def _warm_up(self) -> None:
        """Run the numba kernels once before the first cycle (their JIT or cache load can take seconds in a
        VM, which must not count as the ECU's response time), then put the plant back to rest."""
        zero = np.zeros((1, 4))
        self.plant.corner_measurements(self._meas)
        z = self._road.window(0)
        self.recorder.record(0, self.plant, z[0], zero, None)
        self.plant.step(zero, z)
        self.plant.reset()

    # ------------------------------------------------------------------ building and sending a cycle
    def _ecu_events(self, k: int) -> None:
        for event in self.injector.ecu_events(k):
            if event == "kill":
                self.ecu.kill()
                self.counters.ecu_kills += 1
                self._ref_alive = False
            else:
                self.ecu.restart()
                self.counters.ecu_restarts += 1
                if self._ref_port is not None:
                    self._ref_port.restart()
                self._ref_alive = True

    def _cycle_frames(self, k: int) -> list[can.Message]:
        inj = self.injector
        frames: list[can.Message] = []
        if k in self.tester.by_cycle:
            tmsg = self.tester.frame(k, freeze_counter=inj.counter_frozen(None, k))
            if tmsg is not None:
                frames += inj.frames(None, k, tmsg)
        frames += inj.flood(k)
        frames += inj.bus_attacks(k)
        frames += inj.delayed(k)
        self.plant.corner_measurements(self._meas)
        d, r, v = self._meas
        for j, corner in enumerate(CORNERS):
            values = inj.sensor_values(corner, k, SensorValues(float(d[0, j]), float(r[0, j]), float(v[0, j])))
            frozen = inj.counter_frozen(corner, k)
            counter = counter_previous(self._counters[j]) if frozen else self._counters[j]
            if not frozen:
                self._counters[j] = counter_next(counter)
            frames += inj.frames(corner, k, sensor_frame(corner, values, counter))
        if self.settings.timing == "lockstep":
            # the ECU's step of this cycle, at the end of its period: frames of cycle k are stamped with the time
            # of the previous step, k*T, and the step that uses them runs at (k+1)*T (docs/hil.md, "Virtual clock")
            tick_us = round((k + 1) * self.period_s * 1e6)
            frames.append(virtual_clock_frame(tick_us, self._clock_counter))
            self._clock_counter = counter_next(self._clock_counter)
        return frames

    def _log(self, msg: can.Message, is_rx: bool, wall: bool) -> None:
        """Log one frame; timestamps never decrease along the log, whatever the traffic.

        Lockstep: simulated time, frames 1 µs apart in the order the node saw them, the ones past
        the cycle's last microsecond sharing it (a flood of more frames than the period has µs must
        not spill into the next cycle). Real time: the wall clock, received frames at their receive
        time, held at the last logged time when the node logs them after a later frame (counted).
        """
        if self.log is None:
            return
        if wall:
            ts = time.time() if not is_rx or not msg.timestamp else msg.timestamp
        else:  # lockstep: wall-clock start + simulated time, frames 1 µs apart in the order the node saw them
            ts = (self.log.start_us + self._now_us + min(self._log_seq, self._log_slots)) * 1e-6
            self._log_seq += 1
        if ts < self._log_last:
            ts = self._log_last
            self.counters.log_timestamps_held += 1
        self._log_last = ts
        self.log.write(msg, ts, is_rx)

    def _send(self, frames: list[can.Message], k: int, wall: bool) -> None:
        feed = self._ref_port is not None and self._ref_alive
        for msg in frames:
            try:
                self.bus.send(msg)
            except can.CanError as exc:
                raise BusError(f"sending 0x{msg.arbitration_id:X} on {self.channel} failed at cycle {k}: "
                               f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None  # fmt: skip
            self.counters.frames_sent += 1
            if msg.arbitration_id in _SENSOR_ID_SET:
                self.counters.sensor_frames += 1
            elif msg.arbitration_id == TESTER_ID:
                self.counters.tester_frames += 1
            if feed:
                assert self._ref_port is not None
                self._ref_port.feed(msg)
            self._log(msg, is_rx=False, wall=wall)

    # ------------------------------------------------------------------ receiving
    def _recv(self, timeout_s: float) -> can.Message | None:
        try:
            return self.bus.recv(timeout_s)
        except can.CanError as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise BusError(f"receiving on {self.channel} failed: {first}") from None

    def _drain(self) -> list[can.Message]:
        out = []
        while (msg := self._recv(0.0)) is not None:
            out.append(msg)
        return out

    def _timeout(self, k: int, what: str) -> HilTimeoutError:
        self.ecu.check(f"at cycle {k} (t = {k * self.period_s:.3f} s)")
        where = f" on {self.channel}" if self.channel else ""
        return HilTimeoutError(f"no answer from the ECU for cycle {k} (t = {k * self.period_s:.3f} s): {what} "
                               f"within {self.settings.response_timeout_s:g} s; is an ECU running{where}?")  # fmt: skip

    def _recv_frames(self, k: int, n_ecu_frames: int) -> list[can.Message]:
        """Lockstep: receive until ``n_ecu_frames`` frames with ECU IDs have arrived."""
        got: list[can.Message] = []
        n = 0
        deadline = time.monotonic() + self.settings.response_timeout_s
        while n < n_ecu_frames:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise self._timeout(k, f"{n} of the {n_ecu_frames} frames the reference ECU sent")
            msg = self._recv(min(remaining, _POLL_S))
            if msg is None:
                self.ecu.check(f"at cycle {k} (t = {k * self.period_s:.3f} s)")
                continue
            got.append(msg)
            if msg.arbitration_id in ECU_TX_IDS and not msg.is_extended_id:
                n += 1
        return got

    def _recv_first_command(self, k: int, wait_s: float, required: bool) -> list[can.Message]:
        """Lockstep without a reference: wait for one ActuatorCmd (then take what is already there)."""
        got: list[can.Message] = []
        deadline = time.monotonic() + wait_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                if required:
                    raise self._timeout(k, "no ActuatorCmd")
                return got
            msg = self._recv(min(remaining, _POLL_S))
            if msg is None:
                self.ecu.check(f"at cycle {k} (t = {k * self.period_s:.3f} s)")
                continue
            got.append(msg)
            if msg.arbitration_id == ACTUATOR_ID and not msg.is_extended_id:
                return got + self._drain()

    def _compare(self, k: int, got: list[can.Message], expected: list[can.Message]) -> None:
        ecu_frames = [m for m in got if m.arbitration_id in ECU_TX_IDS and not m.is_extended_id]
        for g, e in zip(ecu_frames, expected, strict=False):
            if g.arbitration_id != e.arbitration_id or bytes(g.data) != bytes(e.data):
                self.counters.reference_mismatches += 1
                if not self.first_mismatch:
                    self.first_mismatch = (
                        f"cycle {k}: 0x{g.arbitration_id:X} {bytes(g.data).hex()} from the ECU, "
                        f"0x{e.arbitration_id:X} {bytes(e.data).hex()} from the reference"
                    )

    def _take(self, msgs: list[can.Message], k: int, wall: bool) -> tuple[tuple[int, int, int, int] | None, int]:
        """Log and interpret received frames; the last valid command of them and how many there were."""
        latest = None
        n = 0
        for msg in msgs:
            self.counters.frames_received += 1
            self._log(msg, is_rx=True, wall=wall)
            cmd = self._command(msg)
            if cmd is not None:
                latest = cmd
                n += 1
        return latest, n

    def _command(self, msg: can.Message) -> tuple[int, int, int, int] | None:
        if msg.is_extended_id:
            self.counters.foreign_frames += 1
            return None
        if msg.arbitration_id == ACTUATOR_ID:
            cmd = actuator_command(msg)
            if cmd is None or not cmd.crc_ok:
                self.counters.actuator_rejected += 1
                return None
            if self._last_act_counter is not None:
                gap = counter_delta(self._last_act_counter, cmd.counter) - 1
                if gap > 0:
                    self.counters.actuator_lost += gap
            self._last_act_counter = cmd.counter
            self.counters.actuator_commands += 1
            return forces_raw(cmd)
        before = len(self.status.records)
        bad_before = self.status.bad_frames
        if self.status.feed(msg):
            self.counters.status_frames += 1
            self.counters.status_bad += self.status.bad_frames - bad_before
            self.status_cycle += [self.completed] * (len(self.status.records) - before)
            if len(self.status.records) > before:
                self.tester.sync(self.status.records[-1].freshness_latest)
            return None
        self.counters.foreign_frames += 1
        return None

    # ------------------------------------------------------------------ applying and stepping
    def _apply_and_step(self, k: int, latest: tuple[int, int, int, int] | None, n_commands: int) -> None:
        self.commands[k] = min(n_commands, np.iinfo(np.int16).max)
        if n_commands == 0:
            self.counters.cycles_without_command += 1
        elif n_commands > 1:
            self.counters.cycles_with_extra_commands += 1
        if latest is not None:
            self._u_raw = latest
            self._silent_cycles = 0
        else:
            self._silent_cycles += 1
            if self._silent_cycles == self.settings.actuator_timeout_cycles:
                self.counters.actuator_timeouts += 1
            if self._silent_cycles >= self.settings.actuator_timeout_cycles:
                self._u_raw = (0, 0, 0, 0)
        self.forces_raw[k] = self._u_raw
        u = self._u
        u[0, :] = self._u_raw
        z_half = self._road.window(k)
        self.recorder.record(k, self.plant, z_half[0], u, None)
        self.plant.step(u, z_half)
        self.completed = k + 1

    def _report_progress(self, k: int) -> None:
        # A stop request (SIGTERM/SIGINT in the CLI) ends the run at a cycle boundary even where the
        # signal handler's own KeyboardInterrupt was swallowed (e.g. raised inside a finaliser).
        if self.stop is not None and self.stop.is_set():
            raise KeyboardInterrupt
        if self.progress is not None and (k + 1) % max(1, self.n_steps // 20) == 0:
            self.progress((k + 1) / self.n_steps)

    # ------------------------------------------------------------------ the loops
    def run(self) -> None:
        """Run every cycle; on an exception ``completed`` tells how many cycles are in the arrays."""
        if self.settings.timing == "lockstep":
            self._run_lockstep()
        else:
            self._run_realtime()

    def _run_lockstep(self) -> None:
        s = self.settings
        for k in range(self.n_steps):
            self._now_us = round(k * self.period_s * 1e6)
            self._log_seq = 0
            if self.on_cycle is not None:
                self.on_cycle(k)
            self._ecu_events(k)
            self._send(self._cycle_frames(k), k, wall=False)
            if self.ecu.synchronous:
                self.ecu.service()
                got = self._drain()
            elif self.reference is not None:
                expected = self.reference.pop_tx() if self._ref_alive else []
                got = self._recv_frames(k, len(expected))
                self._compare(k, got, expected)
            elif self.ecu.killed:
                got = self._drain()
            else:
                affected = self.injector.affects(k)
                got = self._recv_first_command(k, s.fault_wait_s if affected else s.response_timeout_s, not affected)
            latest, n = self._take(got, k, wall=False)
            self._apply_and_step(k, latest, n)
            self._report_progress(k)

    def _run_realtime(self) -> None:
        s = self.settings
        wall_period = self.period_s / s.time_scale
        setup, restore = enter_realtime(s.cpu, s.rt_priority)
        monitor = RealTimeMonitor(wall_period, s.time_scale, self.n_steps, setup)
        pending: collections.deque[_Pending] = collections.deque()
        gc.collect()
        gc_was_enabled = gc.isenabled()
        gc.disable()  # no collector pause inside the loop; everything of the run is allocated already
        t0 = time.perf_counter() + 0.02
        last_answer = t0
        try:
            for k in range(self.n_steps):
                deadline = t0 + k * wall_period
                now = time.perf_counter()
                if deadline - now > s.spin_s:
                    time.sleep(deadline - now - s.spin_s)
                while time.perf_counter() < deadline:
                    pass  # the short spin: a sleep's wake-up error is not in the deadline
                monitor.woke(deadline, time.perf_counter())
                self._now_us = round(k * self.period_s * 1e6)
                self._ecu_events(k)
                self._send(self._cycle_frames(k), k, wall=True)
                sent = time.perf_counter()
                if self.reference is not None:
                    expected = self.reference.pop_tx() if self._ref_alive else []
                    n_expected = sum(1 for m in expected if m.arbitration_id == ACTUATOR_ID)
                else:
                    n_expected = 0 if self.ecu.killed else 1
                if n_expected:
                    pending.append(_Pending(k, sent, n_expected))
                while self.reference is None and pending and pending[0].cycle < k - _STALE_CYCLES:
                    pending.popleft()  # without a reference the FIFO may hold a cycle the ECU never answered
                next_deadline = deadline + wall_period
                latest: tuple[int, int, int, int] | None = None
                n = 0
                reads = 0
                while True:  # everything already there (late answers too), then wait for this cycle's answer
                    waiting = bool(pending) and pending[-1].cycle == k
                    remaining = next_deadline - time.perf_counter()
                    if remaining <= 0 and reads >= _MAX_LATE_READS:
                        break  # past the next deadline: the rest next cycle (an ECU on its own clock never pauses)
                    reads += 1
                    msg = self._recv(min(remaining, _POLL_S) if waiting and remaining > 0 else 0.0)
                    if msg is None:
                        if waiting and remaining > 0:
                            continue
                        break
                    got, n_got = self._take([msg], k, wall=True)
                    if got is None:
                        continue
                    latest, n = got, n + n_got
                    last_answer = time.perf_counter()
                    if not pending:
                        continue  # an answer nobody expected (counted by the reference check, if any)
                    head = pending[0]
                    if not head.answered:
                        head.answered = True
                        monitor.answered(last_answer - head.sent_s, on_time=head.cycle == k)
                    head.remaining -= 1
                    if head.remaining <= 0:
                        pending.popleft()
                if pending and pending[-1].cycle == k and not pending[-1].answered:
                    monitor.missed()
                self.ecu.check(f"at cycle {k} (t = {k * self.period_s:.3f} s)")
                silent = time.perf_counter() - last_answer
                if (silent > s.response_timeout_s and not self.ecu.killed and n_expected
                        and not self.injector.affects(k)):  # fmt: skip
                    raise self._timeout(k, f"no ActuatorCmd for {silent:.1f} s")
                self._apply_and_step(k, latest, n)
                self._report_progress(k)
        finally:
            if gc_was_enabled:
                gc.enable()
            restore()
            self.realtime = monitor.report()

    # ------------------------------------------------------------------ results
    def signals(self) -> dict[str, np.ndarray]:
        """Plant signals of the completed cycles plus the ECU status series (held per cycle), car axis 1."""
        k = self.completed
        out = self.recorder.signals(k)
        mode = np.full((k, 1), np.nan)
        fault = np.full((k, 1, 4), np.nan)
        sat = np.full((k, 1, 4), np.nan)
        rho = np.full((k, 1, 4), np.nan)
        rho_d = np.full((k, 1, 4), np.nan)
        for rec, c in zip(self.status.records, self.status_cycle, strict=False):
            if c >= k:
                continue
            mode[c:, 0] = rec.mode
            fault[c:, 0] = rec.corner_fault
            sat[c:, 0] = rec.force_saturated
            if rec.rho_hat is not None:
                rho[c:, 0] = rec.rho_hat
            if rec.rho_hat_d_n is not None:
                rho_d[c:, 0] = rec.rho_hat_d_n
        out.update(
            ecu_mode=mode,
            ecu_corner_fault=fault,
            ecu_force_saturated=sat,
            ecu_rho_hat=rho,
            ecu_rho_hat_d_n=rho_d,
            ecu_commands=self.commands[:k].astype(np.float64).reshape(k, 1),
        )
        return out
