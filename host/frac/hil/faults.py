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

Attacks (a node on the bus that should not be sending what it sends, docs/security.md):

    rate_flood:corner=FL,t=1-1.1,per_cycle=4     FL's frame 4 times per cycle, the copies with the next counters
    forged_sensor:corner=RR,t=1-1.1,offset=0.01  a forged RR frame (same counter, Deflection + 1 cm) before each
    implausible:corner=FL,t=1-1.2,amplitude=0.16 FL's Deflection alternates +-0.16 m from frame to frame
    forged_command:t=1-1.1,mode=passive          TesterCmd asking for PASSIVE, MAC made with a wrong key
    replay:t=1.5                                 the last TesterCmd sent before 1.5 s, sent again
    replay:t=1.5,frame=first                     the run's first TesterCmd, sent again (a stale command)
    masquerade:t=1-1.1,id=0x100                  frames on the ECU's own ActuatorCmd ID (CRC and counter valid)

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

from frac import can_contract as cc
from frac.controllers.base import ControllerError
from frac.controllers.frac_law import MODES, resolve_mode
from frac.crc8 import frame_crc
from frac.hil.errors import SpecError
from frac.hil.frames import (
    CONTRACT_IDS,
    CORNERS,
    ECU_TX_IDS,
    SENSOR_DECLARED_MAX,
    SensorValues,
    copy_message,
    corners_from_text,
    sensor_value_in_range,
    tester_frame,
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


def _default_amplitude(fault: Fault) -> None:
    """implausible without amplitude=: the signal's declared bound (the parser cannot know the signal)."""
    if fault.value("amplitude") is None:
        fault._values["amplitude"] = SENSOR_DECLARED_MAX[str(fault.value("signal"))]


def _command_mode(text: str) -> cc.Mode:
    try:
        return cc.Mode(MODES[resolve_mode(text)])
    except ControllerError:
        raise ValueError(f"is not a mode; choose one of {', '.join(MODES)}") from None


def _recorded_frame(text: str) -> str:
    if text not in ("last", "first"):
        raise ValueError("is not a recorded frame; choose last or first")
    return text


def _ecu_tx_id(text: str) -> int:
    fid = _integer(0, 0x7FF)(text)
    if fid not in ECU_TX_IDS:
        raise ValueError(f"is not one of the ECU's transmit IDs ({', '.join(f'0x{i:X}' for i in ECU_TX_IDS)})")
    return fid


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
    # attacks: a node on the bus sending what it should not (docs/security.md)
    "rate_flood": FaultKind(
        "each frame is sent `per_cycle` times in its cycle, the copies with the counters that follow "
        "(a node racing the sensor on its ID)",
        FRAMES,
        {"per_cycle": Option("4", _integer(2, 10000))},
    ),
    "forged_sensor": FaultKind(
        "before each frame, a forged one with the same counter and `signal` moved by `offset`",
        SENSORS,
        {"signal": Option("Deflection", _sensor_signal), "offset": Option("0.01", _number_or_default)},
    ),
    "implausible": FaultKind(
        "`signal` alternates between +`amplitude` and -`amplitude` from frame to frame "
        "(default amplitude: the declared bound)",
        SENSORS,
        {"signal": Option("Deflection", _sensor_signal), "amplitude": Option("", _number_or_default)},
        _default_amplitude,
    ),
    "forged_command": FaultKind(
        "a TesterCmd asking for `mode` every cycle, its MAC made with a wrong key",
        BUS,
        {"mode": Option("passive", _command_mode)},
    ),
    "replay": FaultKind(
        "the `frame` (last or first) TesterCmd sent before the cycle is sent again, each cycle of the window",
        BUS,
        {"frame": Option("last", _recorded_frame)},
    ),
    "masquerade": FaultKind(
        "`per_cycle` frames on the ECU's own transmit ID `id`, with a valid CRC and counter",
        BUS,
        {"id": Option("0x100", _ecu_tx_id), "per_cycle": Option("1", _integer(1, 1000))},
    ),
}
#: the key an attacker guesses with (forged_command): not the ECU's
FORGER_KEY = bytes(16)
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

    def float_value(self, name: str) -> float:
        """A number option (forged_sensor offset, implausible amplitude); empty means the signal's declared bound."""
        value = self.value(name)
        return SENSOR_DECLARED_MAX[str(self.value("signal"))] if value is None else float(value)  # type: ignore[arg-type]

    def command_mode(self) -> cc.Mode:
        mode = self.value("mode")
        assert isinstance(mode, cc.Mode)
        return mode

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
        self.attack_frames = 0
        self._windows = [a.cycles for a in self._active]
        self._last_tester: can.Message | None = None
        self._first_tester: can.Message | None = None
        self._masquerade_counter = 0
        self._forged_freshness = 1 << 40  # far ahead of any tester: a forger does not know the freshness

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

    def bus_attacks(self, k: int) -> list[can.Message]:
        """This cycle's attack frames that stand alone: forged commands, replays, masquerades."""
        out: list[can.Message] = []
        for a in self._active:
            kind = a.fault.kind
            if kind not in ("forged_command", "replay", "masquerade") or not a.selects(k):
                continue
            if kind == "forged_command":
                self._forged_freshness += 1
                out.append(tester_frame(a.fault.command_mode(), False, self._forged_freshness % 16,
                                        self._forged_freshness, FORGER_KEY))  # fmt: skip
            elif kind == "replay":
                recorded = self._first_tester if a.fault.option("frame") == "first" else self._last_tester
                if recorded is not None:
                    out.append(copy_message(recorded))
                else:
                    a.applied -= 1  # nothing recorded yet: nothing sent
            else:
                fid = a.fault.int_value("id")
                name = cc.message_for_id(fid)
                zeros = {s.name: 0 for s in cc.load_database().get_message_by_name(name).signals
                         if s.name not in (cc.CRC_SIGNAL, cc.COUNTER_SIGNAL)}  # fmt: skip
                for _ in range(a.fault.int_value("per_cycle")):
                    out.append(cc.encode_frame(name, zeros, self._masquerade_counter).to_can_message())
                    self._masquerade_counter = (self._masquerade_counter + 1) % cc.COUNTER_MODULO
        self.attack_frames += len(out)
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
            elif kind == "implausible" and a.selects(k):
                sign = 1.0 if a.applied % 2 else -1.0
                values = values.with_signal(str(a.fault.value("signal")), sign * a.fault.float_value("amplitude"))
        return values

    def counter_frozen(self, corner: str | None, k: int) -> bool:
        """True when the frame of ``corner`` (None: TesterCmd) must reuse the previous alive counter."""
        return any(a.selects(k) for a in self._matching("frozen_counter", k, corner))

    def frames(self, corner: str | None, k: int, msg: can.Message) -> list[can.Message]:
        """What goes on the bus for one encoded frame of ``corner`` (None: TesterCmd) in cycle ``k``."""
        if corner is None:
            self._last_tester = msg  # what a replay sends
            self._first_tester = self._first_tester or msg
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
        for a in self._matching("rate_flood", k, corner):
            if a.selects(k):
                out += [_with_counter(msg, (msg.data[1] + i) % cc.COUNTER_MODULO)
                        for i in range(1, a.fault.int_value("per_cycle"))]  # fmt: skip
        for a in self._matching("forged_sensor", k, corner):
            if a.selects(k) and corner is not None:
                out.insert(0, _forged_sensor(corner, msg, a.fault))
        self.attack_frames += len(out) - 1
        return out

    def summary(self) -> list[dict[str, object]]:
        """Per fault: its description, window in cycles, and how many frames (cycles) it affected."""
        return [
            {"fault": a.fault.describe(), "cycles": [a.cycles.start, a.cycles.stop], "affected": a.applied}
            for a in self._active
        ]


def _with_counter(msg: can.Message, counter: int) -> can.Message:
    """A copy of a contract frame with another alive counter, CRC recomputed (what a racing node sends)."""
    data = bytearray(msg.data)
    data[1] = (data[1] & 0xF0) | (counter & 0x0F)
    data[0] = frame_crc(msg.arbitration_id, data)
    return copy_message(msg, data=bytes(data))


def _forged_sensor(corner: str, msg: can.Message, fault: Fault) -> can.Message:
    """The genuine sensor frame's values with ``signal`` moved by ``offset``, same counter, valid CRC."""
    f = cc.decode_sensor_frame(msg.arbitration_id, bytes(msg.data))
    values = SensorValues(f.deflection_m, f.deflection_rate_m_s, f.velocity_m_s, f.fault)
    signal = fault.option("signal")
    current = {"Deflection": f.deflection_m, "DeflectionRate": f.deflection_rate_m_s, "Velocity": f.velocity_m_s}
    values = values.with_signal(signal, current[signal] + fault.float_value("offset"))
    return cc.encode_sensor_frame(corner, values.deflection_m, values.deflection_rate_m_s, values.velocity_m_s,
                                  f.counter, values.fault).to_can_message()  # fmt: skip


def parse_faults(texts: Sequence[str]) -> list[Fault]:
    return [parse_fault(t) for t in texts]
