"""Real-time figures of a HIL run: ECU response latency, wake-up jitter, deadline misses.

* **latency** of cycle ``k``: from the plant node's send of the cycle's last sensor frame to its
  receipt of the ActuatorCmd that answers that set (``time.perf_counter``, so it includes both
  nodes' Python/driver overhead: it is the round trip the plant sees).
* **lateness**: how late the plant woke for cycle ``k`` against its ABSOLUTE deadline
  ``t0 + k·T/scale`` (never re-anchored); a slow start shows here for every later cycle only
  if the node never catches up.
* **jitter**: how far each wake-up interval is from the period, ``|(w_k − w_{k−1}) − T/scale|``:
  the true cycle-to-cycle jitter (a constant lateness has none).
* **deadline miss**: cycle ``k``'s command had not arrived when the plant had to apply it
  (at the next deadline); the actuator then keeps its previous command.
* **overrun**: the plant itself woke more than one period after a deadline.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Stats:
    """Median, 99th percentile and maximum of a sample, in milliseconds."""

    n: int
    median_ms: float
    p99_ms: float
    max_ms: float

    @classmethod
    def of(cls, samples_s: list[float]) -> Stats | None:
        if not samples_s:
            return None
        a = np.asarray(samples_s) * 1e3
        return cls(len(a), float(np.median(a)), float(np.percentile(a, 99)), float(np.max(a)))

    def line(self) -> str:
        return f"median {self.median_ms:.3f} ms, p99 {self.p99_ms:.3f} ms, max {self.max_ms:.3f} ms (n={self.n})"


@dataclass(frozen=True)
class RealTimeReport:
    """Summary of a real-time run (``frac hil --timing realtime``)."""

    cycles: int
    period_s: float  # wall-clock period: control period / time_scale
    time_scale: float
    latency: Stats | None
    jitter: Stats | None
    deadline_misses: int
    late_commands: int
    missing_commands: int
    overruns: int
    lateness: Stats | None = None
    setup: str = ""  # what the node got: affinity, scheduling policy, GC (said when not permitted)
    failed_cycles: int = 0  # cycles with a deadline miss OR an overrun: the cycles that did not keep real time

    @property
    def miss_fraction(self) -> float:
        """Deadline misses / cycles (0 for an empty run)."""
        return self.deadline_misses / self.cycles if self.cycles else 0.0

    @property
    def failed_fraction(self) -> float:
        """Cycles that did not keep real time (a deadline miss or an overrun) / cycles (0 for an empty run)."""
        return self.failed_cycles / self.cycles if self.cycles else 0.0

    def verdict(self, max_missed_fraction: float) -> str | None:
        """One line when more than ``max_missed_fraction`` (e.g. 0.001) of the cycles did not keep real time:
        their command was late or missing, or the plant itself woke more than one period late (an answer
        that was "on time" only because the plant was late too is not real time). None otherwise."""
        if self.failed_fraction <= max_missed_fraction:
            return None
        return (f"real time FAILED: {self.failed_cycles} of {self.cycles} deadlines missed "
                f"({100 * self.failed_fraction:.2f} % > {100 * max_missed_fraction:g} %: {self.deadline_misses} "
                f"commands late or missing, {self.overruns} plant wake-ups more than a period late)")  # fmt: skip

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def lines(self) -> list[str]:
        rate = 1 / self.period_s
        out = [f"real time: {self.cycles} cycles at {rate:.0f} Hz wall clock (time scale {self.time_scale:g})"]
        if self.setup:
            out.append(f"  plant node: {self.setup}")
        out.append(f"  cycle latency (sensor frames sent -> ActuatorCmd received): "
                   f"{self.latency.line() if self.latency else 'no answer measured'}")  # fmt: skip
        late = self.lateness.line() if self.lateness else "n/a"
        jitter = self.jitter.line() if self.jitter else "n/a"
        out.append(f"  wake-up lateness against the absolute deadline: {late}")
        out.append(f"  jitter (wake-up interval - period):              {jitter}")
        out.append(f"  deadline misses {self.deadline_misses} = {100 * self.miss_fraction:.3f} % (late commands "
                   f"{self.late_commands}, never answered {self.missing_commands}), "
                   f"plant overruns {self.overruns}; cycles that missed real time {self.failed_cycles} = "
                   f"{100 * self.failed_fraction:.3f} %")  # fmt: skip
        return out


class RealTimeMonitor:
    """Collects the samples of :class:`RealTimeReport` during a run."""

    def __init__(self, period_s: float, time_scale: float, n_cycles: int = 0, setup: str = "") -> None:
        self.period_s = period_s
        self.time_scale = time_scale
        self.setup = setup
        self.latency_s: list[float] = []
        self.jitter_s: list[float] = []
        # preallocated, so recording a cycle allocates nothing (lists above only grow when they must)
        self._lateness = np.zeros(max(n_cycles, 1))
        self._jitter = np.zeros(max(n_cycles, 1))
        self._last_wake: float | None = None
        self.deadline_misses = 0
        self.late_commands = 0
        self.overruns = 0
        self.failed_cycles = 0
        self.cycles = 0
        self._cycle_failed = False

    def woke(self, deadline: float, now: float) -> None:
        late = max(0.0, now - deadline)
        jitter = 0.0 if self._last_wake is None else abs((now - self._last_wake) - self.period_s)
        self._last_wake = now
        if self.cycles < self._lateness.size:
            self._lateness[self.cycles] = late
            self._jitter[self.cycles] = jitter
        else:
            self.jitter_s.append(jitter)
        self.cycles += 1
        self._cycle_failed = late > self.period_s
        if self._cycle_failed:
            self.overruns += 1
            self.failed_cycles += 1

    def answered(self, latency_s: float, on_time: bool) -> None:
        self.latency_s.append(latency_s)
        if not on_time:
            self.late_commands += 1

    def missed(self) -> None:
        self.deadline_misses += 1
        if not self._cycle_failed:  # an overrun cycle is counted once
            self._cycle_failed = True
            self.failed_cycles += 1

    def report(self) -> RealTimeReport:
        missing = max(0, self.deadline_misses - self.late_commands)
        n = min(self.cycles, self._lateness.size)
        jitter = [*self._jitter[1:n].tolist(), *self.jitter_s]
        return RealTimeReport(self.cycles, self.period_s, self.time_scale, Stats.of(self.latency_s),
                              Stats.of(jitter), self.deadline_misses, self.late_commands, missing,
                              self.overruns, Stats.of(self._lateness[:n].tolist()), self.setup,
                              self.failed_cycles)  # fmt: skip
