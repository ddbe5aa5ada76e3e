"""Fault injection on the HIL bus: which frames to tamper with, when, and how.

A :class:`Fault` is a kind, its targets (corners' sensor frames, or TesterCmd), a window of
control cycles and kind-specific options. From the command line (``frac hil --fault SPEC``,
repeatable)::

    KIND:key=value,key=value,...

    drop:corner=FL,t=1.0-1.5             FL sensor frames not sent from 1.0 s to 1.5 s
    drop:corner=FL,t=1.0-2.0,every=3     every 3rd FL frame in the window
    delay:corner=RR,t=1-1.2,by=2         RR frames sent 2 cycles late
    duplicate:corner=FR,t=1-1.1          each FR frame sent twice
    bad_crc:corner=RL,cycles=500-520     CRC byte wrong
    frozen_counter:corner=FL,t=1-1.1     alive counter stops advancing
    wrong_dlc:corner=FL,t=1-1.1,length=12  12-byte payload instead of 8
    out_of_range:corner=FL+FR,t=1-1.05,signal=Deflection,value=0.2
    sensor_fault:corner=RR,t=1-1.2       SensorFault bit set
    freeze:corner=FL,t=1-3               measurements stuck at the window's first values
    flood:t=1-2,per_cycle=20,ids=0x400-0x4FF   unrelated frames each cycle
    ecu_kill:t=1.0-1.5                   ECU killed at 1.0 s, restarted at 1.5 s (t=1.0- : never)
    drop:message=TesterCmd,t=2-2.1       tester frames lost

Windows: ``t=A-B`` in seconds of simulated time, or ``cycles=A-B`` (control cycle indices), the
end exclusive; ``t=A`` is the one cycle at A; ``t=A-`` runs to the end. A cycle ``k`` is the
period starting at ``k·T``; its frames are sent in the order tester, flood, delayed, FL, FR,
RL, RR. ``delay`` counts cycles in both timing modes (the frame goes out with cycle ``k+by``,
before that cycle's own frames).

The ECU's documented reactions (docs/ecu.md) are in docs/hil.md, "Fault injection".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import can

from frac.hil.errors import SpecError
from frac.hil.frames import (
    CONTRACT_IDS,
    CORNERS,
    SENSOR_DECLARED_MAX,
    SensorValues,
    copy_message,
    corners_from_text,
    sensor_value_in_range,
)

# --------------------------------------------------------------------------- the kinds, as a table

#: what a kind acts on: frames of corners or TesterCmd, sensor values of corners, or the whole bus / ECU
FRAMES, SENSORS, BUS = "frames", "sensors", "bus"


@dataclass(frozen=True)
class Option:
    """One option of a fault kind: its default text and the parser that turns text into its value.

    ``parse(text)`` returns the value or raises ValueError with a message that names the allowed
    values (the fault's name is added in front).
    """

    default: str
    parse: Callable[[str], object]


@dataclass(frozen=True)
class FaultKind:
    """One row of :data:`FAULT_KINDS`. ``check(fault)`` is the rule across options (ValueError with the
    message), run after every option parsed; ``does`` is the one-line help."""

    does: str
    targets: str
    options: Mapping[str, Option] = field(default_factory=dict)
    check: Callable[[Fault], None] | None = None


def _integer(lo: int, hi: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text, 0)
        except ValueError:
            raise ValueError("is not an integer") from None
        if not lo <= value <= hi:
            raise ValueError(f"outside {lo}..{hi}")
        return value

    return parse


_FD_LENGTHS = (*range(9), 12, 16, 20, 24, 32, 48, 64)


def _dlc_length(text: str) -> int:
    length = _integer(0, 64)(text)
    if length == 8 or length not in _FD_LENGTHS:
        raise ValueError("is not a CAN FD length other than 8")
    return length


def _sensor_signal(text: str) -> str:
    if text not in SENSOR_DECLARED_MAX:
        raise ValueError(f"must be one of {', '.join(SENSOR_DECLARED_MAX)}")
    return text


def _number_or_default(text: str) -> float | None:
    if text == "":
        return None  # the kind's check fills in the default
    try:
        value = float(text)
    except ValueError:
        raise ValueError("is not a number") from None
    if not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


def _flood_ids(text: str) -> tuple[int, ...]:
    try:
        lo_text, _, hi_text = text.partition("-")
        lo = int(lo_text, 0)
        hi = int(hi_text, 0) if hi_text else lo
    except ValueError:
        raise ValueError("is not ID or ID-ID (e.g. 0x400-0x4FF)") from None
    if not 0 <= lo <= hi <= 0x7FF:
        raise ValueError("must lie in 0x000..0x7FF, low to high")
    ids = tuple(i for i in range(lo, hi + 1) if i not in CONTRACT_IDS)
    if not ids:
        raise ValueError("holds only contract IDs; flood frames must be unrelated")
    return ids


def _out_of_range_check(fault: Fault) -> None:
    """The value must really be out of the DBC range once encoded (the ECU's check): else nothing is injected."""
    signal = fault.value("signal")
    value = fault.value("value")
    if value is None:
        return
    if sensor_value_in_range(str(signal), float(value)):  # type: ignore[arg-type]
        bound = SENSOR_DECLARED_MAX[str(signal)]
        raise ValueError(f"value={fault.option('value')} is inside {signal}'s DBC range -{bound:g} .. {bound:g} "
                         f"once encoded, so nothing would be injected: give |value| > {bound:g}")  # fmt: skip


#: kind -> what it does, what it targets, its options (default and parser) and cross-option rule.
#: A new kind is one row here plus its action in FaultInjector.
FAULT_KINDS: dict[str, FaultKind] = {
    "drop": FaultKind("the frames are not sent", FRAMES),
    "delay": FaultKind("the frames are sent `by` cycles later", FRAMES, {"by": Option("1", _integer(1, 1000))}),
    "duplicate": FaultKind(
        "each frame is sent `copies` more times right after it", FRAMES, {"copies": Option("1", _integer(1, 10))}
    ),
    "bad_crc": FaultKind("the CRC byte (byte 0) is wrong", FRAMES),
    "frozen_counter": FaultKind("the alive counter stops advancing (same counter as the last frame sent)", FRAMES),
    "wrong_dlc": FaultKind(
        "the payload is `length` bytes (default 12) instead of 8", FRAMES, {"length": Option("12", _dlc_length)}
    ),
    "out_of_range": FaultKind(
        "`signal` is sent as `value` (default 1.1 x its declared bound; must be outside the DBC range)",
        SENSORS,
        {"signal": Option("Deflection", _sensor_signal), "value": Option("", _number_or_default)},
        _out_of_range_check,
    ),
    "sensor_fault": FaultKind("the SensorFault bit is set (values sent as 0)", SENSORS),
    "freeze": FaultKind(
        "the measurements stay at their values of the window's first cycle; counter and CRC fine", SENSORS
    ),
    "flood": FaultKind(
        "`per_cycle` frames of unrelated IDs (`ids`) every cycle",
        BUS,
        {"per_cycle": Option("20", _integer(1, 10000)), "ids": Option("0x400-0x4FF", _flood_ids)},
    ),
    "ecu_kill": FaultKind("the ECU is killed at the window's start and restarted at its end", BUS),
}
TESTER_MESSAGE = "TesterCmd"
_WINDOW_KEYS = {"t", "cycles"}
_TARGET_KEYS = {"corner", "message"}
_COMMON_KEYS = {"every"}
#: cycles after a fault window during which the ECU may still answer irregularly (timeouts count 3 steps)
SETTLE_CYCLES = 4
#: end_cycle of ``cycles=A-`` (to the end of the run)
OPEN_END_CYCLE = 10**12


@dataclass(frozen=True)
class Window:
    """Cycles ``[start, end)`` of a fault; given in seconds (``start_s``) or cycles (``start_cycle``)."""

    start_s: float | None = None
    end_s: float | None = None  # None with start_s: one cycle; inf: to the end
    start_cycle: int | None = None
    end_cycle: int | None = None

    def cycles(self, period_s: float, n_cycles: int) -> range:
        """The window as control-cycle indices, clipped to the run."""
        start, end = self._bounds(period_s, n_cycles)
        return range(max(0, start), max(0, min(end, n_cycles)))

    def _bounds(self, period_s: float, n_cycles: int) -> tuple[int, int]:
        if self.start_cycle is not None:
            return self.start_cycle, self.start_cycle + 1 if self.end_cycle is None else self.end_cycle
        assert self.start_s is not None
        start = round(self.start_s / period_s)
        if self.end_s is None:
            return start, start + 1
        return start, n_cycles if self.end_s == math.inf else round(self.end_s / period_s)

    @property
    def open_end(self) -> bool:
        return self.end_s == math.inf or self.end_cycle == OPEN_END_CYCLE

    def problem_in_run(self, period_s: float, n_cycles: int) -> str | None:
        """None when the window lies inside a run of ``n_cycles`` cycles of ``period_s``, else why not."""
        start, end = self._bounds(period_s, n_cycles)
        run_end = f"the run's end ({n_cycles} cycles, {n_cycles * period_s:g} s)"
        if start >= n_cycles:
            return f"window {self.describe()} starts at or after {run_end}"
        if not self.open_end and end > n_cycles:
            return f"window {self.describe()} ends after {run_end}; end it earlier, or write START- for 'to the end'"
        if end <= start:
            return f"window {self.describe()} covers no control cycle (period {period_s * 1e3:g} ms)"
        return None

    def describe(self) -> str:
        if self.start_cycle is not None:
            end_c = "" if self.end_cycle in (None, OPEN_END_CYCLE) else self.end_cycle
            return f"cycles {self.start_cycle}-{end_c}" if self.end_cycle is not None else f"cycle {self.start_cycle}"
        end = "" if self.end_s is None else ("end" if self.end_s == math.inf else f"{self.end_s:g}")
        return f"t {self.start_s:g}-{end} s" if self.end_s is not None else f"t {self.start_s:g} s"


@dataclass(frozen=True)
class Fault:
    """One fault: ``kind`` (see :data:`FAULT_KINDS`), targets, window, options (text, parsed per kind's table)."""

    kind: str
    window: Window
    corners: tuple[str, ...] = ()
    tester: bool = False
    every: int = 1
    options: dict[str, str] = field(default_factory=dict)
    _values: dict[str, object] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        spec = FAULT_KINDS.get(self.kind)
        if spec is None:
            raise SpecError(f"unknown fault kind {self.kind!r}; choose one of {', '.join(FAULT_KINDS)}")
        if self.every < 1:
            raise SpecError(f"fault {self.kind}: every must be >= 1, got {self.every}")
        if spec.targets == BUS:
            if self.corners or self.tester:
                raise SpecError(f"fault {self.kind} acts on the whole bus/ECU: no corner= or message=")
        elif not self.corners and not self.tester:
            raise SpecError(f"fault {self.kind} needs corner=FL|FR|RL|RR|all (or message=TesterCmd)")
        if self.tester and spec.targets == SENSORS:
            raise SpecError(f"fault {self.kind} changes sensor values: it needs corner=, not message=TesterCmd")
        unknown = set(self.options) - set(spec.options)
        if unknown:
            raise SpecError(f"fault {self.kind}: unknown option(s) {', '.join(sorted(unknown))}")
        for name, opt in spec.options.items():
            text = self.options.get(name, opt.default)
            try:
                self._values[name] = opt.parse(text)
            except ValueError as exc:
                raise SpecError(f"fault {self.kind}: {name}={text} {exc}") from None
        if spec.check is not None:
            try:
                spec.check(self)
            except ValueError as exc:
                raise SpecError(f"fault {self.kind}: {exc}") from None

    def option(self, name: str) -> str:
        """The option's text as given (or its default)."""
        return self.options.get(name, FAULT_KINDS[self.kind].options[name].default)

    def value(self, name: str) -> object:
        """The option's parsed value (:data:`FAULT_KINDS` row of the kind)."""
        return self._values[name]

    def int_value(self, name: str) -> int:
        value = self._values[name]
        assert isinstance(value, int)
        return value

    def out_of_range_value(self) -> float:
        value = self.value("value")
        return 1.1 * SENSOR_DECLARED_MAX[str(self.value("signal"))] if value is None else float(value)  # type: ignore[arg-type]

    def flood_ids(self) -> tuple[int, ...]:
        ids = self.value("ids")
        assert isinstance(ids, tuple)
        return ids

    def check_in_run(self, period_s: float, n_cycles: int) -> None:
        """SpecError unless the window lies inside the run (a window beyond it would inject nothing)."""
        problem = self.window.problem_in_run(period_s, n_cycles)
        if problem is not None:
            raise SpecError(f"fault {self.describe()}: {problem}")

    def describe(self) -> str:
        target = "TesterCmd" if self.tester else "+".join(self.corners)
        opts = ",".join(f"{k}={v}" for k, v in sorted(self.options.items()))
        every = f"every {self.every}" if self.every > 1 else ""
        parts = [p for p in (target, self.window.describe(), every, opts) if p]
        return f"{self.kind}: " + ", ".join(parts)


def _parse_window(key: str, text: str) -> Window:
    start_text, dash, end_text = text.partition("-")
    try:
        if key == "cycles":
            start = int(start_text)
            end = None if not dash else (OPEN_END_CYCLE if not end_text else int(end_text))
            if start < 0 or (end is not None and end <= start):
                raise ValueError
            return Window(start_cycle=start, end_cycle=end)
        start_s = float(start_text)
        end_s = None if not dash else (math.inf if not end_text else float(end_text))
        if not math.isfinite(start_s) or (end_s is not None and end_text and not math.isfinite(end_s)):
            raise ValueError
        if start_s < 0 or (end_s is not None and end_s <= start_s):
            raise ValueError
        return Window(start_s=start_s, end_s=end_s)
    except ValueError:
        unit = "cycle indices" if key == "cycles" else "seconds"
        raise SpecError(
            f"{key}={text!r}: want START-END in {unit}, finite, START < END (or START, or START-)"
        ) from None


def parse_fault(text: str) -> Fault:
    """A :class:`Fault` from ``KIND:key=value,...`` (module docstring); :class:`SpecError` otherwise."""
    kind, _, rest = text.strip().partition(":")
    kind = kind.strip().lower().replace("-", "_")
    if kind not in FAULT_KINDS:
        raise SpecError(f"fault {text!r}: unknown kind {kind!r}; choose one of {', '.join(FAULT_KINDS)}")
    window: Window | None = None
    corners: tuple[str, ...] = ()
    tester = False
    every = 1
    options: dict[str, str] = {}
    for item in (p.strip() for p in rest.split(",") if p.strip()):
        key, eq, value = item.partition("=")
        key = key.strip().lower()
        value = value.strip()
        if not eq:
            raise SpecError(f"fault {text!r}: {item!r} is not key=value")
        if key in _WINDOW_KEYS:
            if window is not None:
                raise SpecError(f"fault {text!r}: give one window (t= or cycles=)")
            window = _parse_window(key, value)
        elif key == "corner":
            try:
                corners = corners_from_text(value)
            except ValueError as exc:
                raise SpecError(f"fault {text!r}: {exc}") from None
        elif key == "message":
            if value.lower() in ("testercmd", "tester"):
                tester = True
            elif value.startswith("Sensor") and value[6:] in CORNERS:
                corners = tuple(sorted({*corners, value[6:]}, key=CORNERS.index))
            else:
                raise SpecError(f"fault {text!r}: message={value!r}; use TesterCmd or SensorFL..SensorRR")
        elif key == "every":
            try:
                every = int(value)
            except ValueError:
                raise SpecError(f"fault {text!r}: every={value!r} is not an integer") from None
        else:
            options[key] = value
    if window is None:
        raise SpecError(f"fault {text!r}: needs a window, t=START-END (s) or cycles=START-END")
    return Fault(kind, window, corners, tester, every, options)


# --------------------------------------------------------------------------- application during a run


@dataclass
class _Active:
    fault: Fault
    cycles: range
    hits: int = 0  # frames seen in the window (for `every`)
    applied: int = 0  # frames (or cycles, for flood/ecu_kill) actually affected
    frozen: dict[str, SensorValues] = field(default_factory=dict)

    def selects(self, k: int) -> bool:
        if k not in self.cycles:
            return False
        self.hits += 1
        if (self.hits - 1) % self.fault.every != 0:
            return False
        self.applied += 1
        return True


class FaultInjector:
    """Applies a list of faults cycle by cycle. The plant node asks it at each stage of building a cycle."""

    def __init__(self, faults: Iterable[Fault], period_s: float, n_cycles: int) -> None:
        self.period_s = period_s
        self.n_cycles = n_cycles
        self._active = [_Active(f, f.window.cycles(period_s, n_cycles)) for f in faults]
        self._delayed: dict[int, list[can.Message]] = {}
        self._flood_next = 0
        self.flood_frames = 0
        self._windows = [a.cycles for a in self._active]

    @property
    def faults(self) -> list[Fault]:
        return [a.fault for a in self._active]

    def _matching(self, kind: str, k: int, corner: str | None) -> list[_Active]:
        out = []
        for a in self._active:
            if a.fault.kind != kind or k not in a.cycles:
                continue
            if (corner is None and a.fault.tester) or (corner is not None and corner in a.fault.corners):
                out.append(a)
        return out

    def affects(self, k: int, settle: int = SETTLE_CYCLES) -> bool:
        """True while a fault window is open at cycle ``k`` or closed less than ``settle`` cycles ago."""
        return any(w.start <= k < w.stop + settle for w in self._windows if len(w))

    def ecu_events(self, k: int) -> list[str]:
        """``"kill"`` at an ecu_kill window's first cycle, ``"restart"`` at the cycle after its last."""
        events = []
        for a in self._active:
            if a.fault.kind != "ecu_kill" or not len(a.cycles):
                continue
            if k == a.cycles.start:
                a.applied += 1
                events.append("kill")
            elif k == a.cycles.stop and a.cycles.stop < self.n_cycles:
                events.append("restart")
        return events

    def flood(self, k: int) -> list[can.Message]:
        """This cycle's unrelated frames."""
        out: list[can.Message] = []
        for a in self._active:
            if a.fault.kind != "flood" or not a.selects(k):
                continue
            ids = a.fault.flood_ids()
            for _ in range(a.fault.int_value("per_cycle")):
                fid = ids[self._flood_next % len(ids)]
                payload = bytes((self._flood_next >> s) & 0xFF for s in (0, 8, 16, 24, 0, 8, 16, 24))
                out.append(can.Message(arbitration_id=fid, data=payload, is_extended_id=False, is_fd=True,
                                       bitrate_switch=True))  # fmt: skip
                self._flood_next += 1
        self.flood_frames += len(out)
        return out

    def delayed(self, k: int) -> list[can.Message]:
        """Frames held back by ``delay`` that are due in cycle ``k``."""
        return self._delayed.pop(k, [])

    def sensor_values(self, corner: str, k: int, values: SensorValues) -> SensorValues:
        """The values a corner's sensor reports (freeze, out_of_range, sensor_fault)."""
        for a in self._active:
            if corner not in a.fault.corners or k not in a.cycles:
                continue
            kind = a.fault.kind
            if kind == "freeze":
                a.hits += 1
                a.applied += 1
                values = a.frozen.setdefault(corner, values)
            elif kind == "out_of_range" and a.selects(k):
                values = values.with_signal(str(a.fault.value("signal")), a.fault.out_of_range_value())
            elif kind == "sensor_fault" and a.selects(k):
                values = SensorValues(0.0, 0.0, 0.0, fault=True)
        return values

    def counter_frozen(self, corner: str | None, k: int) -> bool:
        """True when the frame of ``corner`` (None: TesterCmd) must reuse the previous alive counter."""
        return any(a.selects(k) for a in self._matching("frozen_counter", k, corner))

    def frames(self, corner: str | None, k: int, msg: can.Message) -> list[can.Message]:
        """What goes on the bus for one encoded frame of ``corner`` (None: TesterCmd) in cycle ``k``."""
        for a in self._matching("bad_crc", k, corner):
            if a.selects(k):
                crc_broken = bytearray(msg.data)
                crc_broken[0] ^= 0x5A
                msg = copy_message(msg, data=bytes(crc_broken))
        for a in self._matching("wrong_dlc", k, corner):
            if a.selects(k):
                length = a.fault.int_value("length")
                msg = copy_message(msg, data=bytes(msg.data)[:length].ljust(length, b"\x00"))
        for a in self._matching("drop", k, corner):
            if a.selects(k):
                return []
        for a in self._matching("delay", k, corner):
            if a.selects(k):
                self._delayed.setdefault(k + a.fault.int_value("by"), []).append(msg)
                return []
        out = [msg]
        for a in self._matching("duplicate", k, corner):
            if a.selects(k):
                out += [copy_message(msg) for _ in range(a.fault.int_value("copies"))]
        return out

    def summary(self) -> list[dict[str, object]]:
        """Per fault: its description, window in cycles, and how many frames (cycles) it affected."""
        return [
            {"fault": a.fault.describe(), "cycles": [a.cycles.start, a.cycles.stop], "affected": a.applied}
            for a in self._active
        ]


def parse_faults(texts: Sequence[str]) -> list[Fault]:
    return [parse_fault(t) for t in texts]
