"""Memory, disk and time a run will need, estimated before anything is allocated, held against documented limits.

A simulated run holds, for its whole length, the road heights under every tyre at every half
sub-step and the recorded signals of every car at every control period. Both grow with
duration x rate x cars (x signals, x sub-steps): a typing error (``--duration 1e9``) used to end
in MemoryError after minutes, or in an 18 GB process. :func:`estimate_run` computes the bytes and
the time from those numbers; :func:`plan` compares them with :class:`Limits`:

* the recording fits the memory limit: it is kept in RAM (the normal case; bit-identical to
  before this module existed);
* it does not, but a folder to stream into is given (the results folder's hidden
  ``.frac-spill/``): the signals are recorded into memory-mapped ``.npy`` files there and the road
  is computed in blocks of :data:`ROAD_BLOCK_STEPS` periods, so RAM stays bounded; the disk must
  hold the recording (checked against the free space);
* otherwise, or when the estimated time exceeds the time limit: :class:`ResourceLimitError`, one
  line naming the need, the limit and the option that raises it.

Limits (docs/results.md): memory ``--max-memory-gb`` (default: half of this machine's RAM),
time ``--max-hours`` (default 24 h). The time estimate uses the speeds measured on the 2-core
development machine (:data:`SECONDS_PER_STEP`, :data:`SECONDS_PER_CAR_STEP`); a busy machine is
slower, so it is meant to catch a wrong order of magnitude, not to predict.
"""

from __future__ import annotations

import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

BYTES_PER_SAMPLE = 8  # float64
GIB = 1 << 30
#: fraction of the machine's RAM a run may use by default
DEFAULT_MEMORY_FRACTION = 0.5
#: used when the machine's RAM cannot be read
FALLBACK_MEMORY_BYTES = 4 * GIB
DEFAULT_MAX_HOURS = 24.0
#: fixed cost of one control period (Python loop, plant, recording), s; measured ~30-120 µs
SECONDS_PER_STEP = 150e-6
#: cost of each car of a batch per period, s; measured 3-12 µs
SECONDS_PER_CAR_STEP = 12e-6
#: each RK4 sub-step beyond the first, per car, s
SECONDS_PER_EXTRA_SUBSTEP = 5e-6
#: one lockstep HIL cycle (frames encoded and decoded, the ECU, the plant, the log), s; measured ~360 µs
SECONDS_PER_HIL_CYCLE = 600e-6
#: periods of road heights computed at a time when a recording streams to disk
ROAD_BLOCK_STEPS = 65_536
#: fewest control periods a run may have (the metrics need two samples; the HIL plant node one before it starts)
MIN_PERIODS = 2
#: share of the free disk a streamed recording may take
DISK_SHARE = 0.9


class ResourceLimitError(ValueError):
    """A run that would need more memory, disk or time than allowed; one line naming the option to raise."""


def physical_memory_bytes() -> int:
    """This machine's RAM, bytes (FALLBACK_MEMORY_BYTES if it cannot be read)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return FALLBACK_MEMORY_BYTES


@dataclass(frozen=True)
class Limits:
    """What a run may use: memory and time, and where a recording beyond the memory limit may stream to."""

    max_memory_bytes: float
    max_seconds: float
    spill_dir: Path | None = None

    @classmethod
    def default(cls, spill_dir: Path | None = None) -> Limits:
        return cls(DEFAULT_MEMORY_FRACTION * physical_memory_bytes(), DEFAULT_MAX_HOURS * 3600.0, spill_dir)

    @classmethod
    def from_options(
        cls, max_memory_gb: float | None, max_hours: float | None, spill_dir: Path | None = None
    ) -> Limits:
        """From ``--max-memory-gb`` and ``--max-hours`` (None: the defaults); ResourceLimitError if not > 0."""
        d = cls.default(spill_dir)
        for name, value in (("--max-memory-gb", max_memory_gb), ("--max-hours", max_hours)):
            if value is not None and not 0.0 < value < math.inf:
                raise ResourceLimitError(f"{name} must be a number > 0, got {value}")
        return cls(
            d.max_memory_bytes if max_memory_gb is None else max_memory_gb * GIB,
            d.max_seconds if max_hours is None else max_hours * 3600.0,
            spill_dir,
        )


def _gb(n: float) -> str:
    return f"{n / GIB:.3g} GB"


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    if s < 3 * 86400:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


@dataclass(frozen=True)
class Estimate:
    """Needs of one run. Bytes are what lives for the whole run; ``seconds`` the wall time expected."""

    what: str
    n_steps: int
    n_cars: int
    recorded_bytes: float  # the signals (RAM, or disk when streamed)
    road_bytes: float  # road heights at every half sub-step (RAM unless streamed)
    other_bytes: float  # per-step arrays that stay in RAM either way
    seconds: float

    @property
    def ram_bytes(self) -> float:
        return self.recorded_bytes + self.road_bytes + self.other_bytes

    @property
    def streamed_ram_bytes(self) -> float:
        """RAM when the recording streams to disk: the road in blocks, the rest as before."""
        return self.other_bytes + self.road_bytes * min(1.0, ROAD_BLOCK_STEPS / max(self.n_steps, 1))


def estimate_run(
    what: str,
    *,
    duration_s: float,
    period_s: float,
    substeps: int,
    n_cars: int,
    recorded_per_car_step: int,
    n_roads: int = 1,
    other_bytes_per_step: float = 0.0,
    seconds_per_step: float | None = None,
) -> Estimate:
    """Needs of a run of ``duration_s`` at ``period_s``: ``recorded_per_car_step`` float64 values per car and
    period, one road per car (``n_roads = n_cars``) or one shared, ``seconds_per_step`` (default: the
    simulation's speed for ``n_cars``)."""
    if not (math.isfinite(duration_s) and duration_s > 0 and math.isfinite(period_s) and period_s > 0):
        raise ResourceLimitError(f"{what}: duration must be > 0 s, got {duration_s}")
    steps = duration_s / period_s
    if steps > 2**62:
        raise ResourceLimitError(f"{what}: {duration_s:g} s is {steps:.3g} control periods: not a run")
    n_steps = round(steps)
    if n_steps < MIN_PERIODS:
        raise ResourceLimitError(f"{what}: {duration_s:g} s is less than {MIN_PERIODS} control periods "
                                 f"({MIN_PERIODS * period_s * 1e3:g} ms): nothing to record")  # fmt: skip
    half_steps = n_steps * 2 * substeps + 1
    road = half_steps * 4 * BYTES_PER_SAMPLE * (3 if n_roads == 1 else 2 * n_roads)  # heights, times, temporaries
    per_step = SECONDS_PER_STEP + n_cars * SECONDS_PER_CAR_STEP if seconds_per_step is None else seconds_per_step
    return Estimate(
        what=what,
        n_steps=n_steps,
        n_cars=n_cars,
        recorded_bytes=float(n_steps) * n_cars * recorded_per_car_step * BYTES_PER_SAMPLE,
        road_bytes=float(road),
        other_bytes=float(n_steps) * other_bytes_per_step,
        seconds=n_steps * (per_step + (substeps - 1) * n_cars * SECONDS_PER_EXTRA_SUBSTEP),
    )


def scaled(estimate: Estimate, runs: int, what: str) -> Estimate:
    """``runs`` runs like ``estimate``, one after the other, all kept (e.g. one per controller)."""
    return Estimate(
        what=what, n_steps=estimate.n_steps, n_cars=estimate.n_cars * runs,
        recorded_bytes=estimate.recorded_bytes * runs, road_bytes=estimate.road_bytes,
        other_bytes=estimate.other_bytes * runs, seconds=estimate.seconds * runs,
    )  # fmt: skip


def plan(estimate: Estimate, limits: Limits) -> str:
    """``"ram"`` or ``"disk"`` (stream the recording to ``limits.spill_dir``); ResourceLimitError beyond the limits."""
    e = estimate
    if e.seconds > limits.max_seconds:
        raise ResourceLimitError(
            f"{e.what} would take about {_duration(e.seconds)} ({e.n_steps:.3g} periods x {e.n_cars} car(s)), more "
            f"than the limit of {_duration(limits.max_seconds)}: shorten --duration, or raise --max-hours"
        )
    if e.ram_bytes <= limits.max_memory_bytes:
        return "ram"
    hint = "shorten --duration or use fewer cars, or raise --max-memory-gb"
    if limits.spill_dir is None or e.streamed_ram_bytes > limits.max_memory_bytes:
        raise ResourceLimitError(
            f"{e.what} needs about {_gb(e.ram_bytes)} of memory ({e.n_steps:.3g} periods x {e.n_cars} car(s)), more "
            f"than the limit of {_gb(limits.max_memory_bytes)}: {hint}"
        )
    where = Path(limits.spill_dir).resolve()
    while not where.exists() and where != where.parent:  # the results folder may not exist yet
        where = where.parent
    free = shutil.disk_usage(where).free
    if e.recorded_bytes > DISK_SHARE * free:
        raise ResourceLimitError(
            f"{e.what} needs about {_gb(e.ram_bytes)}, more than the memory limit of {_gb(limits.max_memory_bytes)}, "
            f"and streaming it to disk needs {_gb(e.recorded_bytes)} where {_gb(free)} are free: {hint}"
        )
    return "disk"


def describe_plan(estimate: Estimate, mode: str) -> str:
    """One line for stderr when a run is long or streams to disk."""
    where = "streamed to disk" if mode == "disk" else "in memory"
    size = estimate.recorded_bytes
    return f"{estimate.what}: about {_duration(estimate.seconds)}, recording {_gb(size)} {where}"
