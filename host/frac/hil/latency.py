"""Real-time figures of a HIL run: ECU response latency, wake-up jitter, deadline misses.

* **latency** of cycle ``k``: from the plant node's send of the cycle's last sensor frame to its
  receipt of the ActuatorCmd that answers that set (``time.perf_counter``, so it includes both
  nodes' Python/driver overhead: it is the round trip the plant sees).
* **jitter**: how late the plant woke for cycle ``k`` against its ABSOLUTE deadline
  ``t0 + k·T/scale`` (never re-anchored).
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

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def lines(self) -> list[str]:
        rate = 1 / self.period_s
        out = [f"real time: {self.cycles} cycles at {rate:.0f} Hz wall clock (time scale {self.time_scale:g})"]
        out.append(f"  ECU response latency: {self.latency.line() if self.latency else 'no answer measured'}")
        out.append(f"  wake-up jitter:       {self.jitter.line() if self.jitter else 'n/a'}")
        out.append(f"  deadline misses {self.deadline_misses} (late commands {self.late_commands}, never answered "
                   f"{self.missing_commands}), plant overruns {self.overruns}")  # fmt: skip
        return out


class RealTimeMonitor:
    """Collects the samples of :class:`RealTimeReport` during a run."""

    def __init__(self, period_s: float, time_scale: float) -> None:
        self.period_s = period_s
        self.time_scale = time_scale
        self.latency_s: list[float] = []
        self.jitter_s: list[float] = []
        self.deadline_misses = 0
        self.late_commands = 0
        self.overruns = 0
        self.cycles = 0

    def woke(self, deadline: float, now: float) -> None:
        self.cycles += 1
        late = max(0.0, now - deadline)
        self.jitter_s.append(late)
        if late > self.period_s:
            self.overruns += 1

    def answered(self, latency_s: float, on_time: bool) -> None:
        self.latency_s.append(latency_s)
        if not on_time:
            self.late_commands += 1

    def missed(self) -> None:
        self.deadline_misses += 1

    def report(self) -> RealTimeReport:
        missing = max(0, self.deadline_misses - self.late_commands)
        return RealTimeReport(self.cycles, self.period_s, self.time_scale, Stats.of(self.latency_s),
                              Stats.of(self.jitter_s), self.deadline_misses, self.late_commands, missing,
                              self.overruns)  # fmt: skip
