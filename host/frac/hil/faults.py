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

from collections.abc import Iterable, Sequence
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
    tester_frame,
)

#: kind -> (what it does, options with defaults)
FAULT_KINDS: dict[str, tuple[str, dict[str, str]]] = {
    "drop": ("the frames are not sent", {}),
    "delay": ("the frames are sent `by` cycles later", {"by": "1"}),
    "duplicate": ("each frame is sent `copies` more times right after it", {"copies": "1"}),
    "bad_crc": ("the CRC byte (byte 0) is wrong", {}),
    "frozen_counter": ("the alive counter stops advancing (same counter as the last frame sent)", {}),
    "wrong_dlc": ("the payload is `length` bytes (default 12) instead of 8", {"length": "12"}),
    "out_of_range": ("`signal` is sent as `value` (default 1.1 x its declared bound)", {"signal": "Deflection"}),
    "sensor_fault": ("the SensorFault bit is set (values sent as 0)", {}),
    "freeze": ("the measurements stay at their values of the window's first cycle; counter and CRC fine", {}),
    "flood": ("`per_cycle` frames of unrelated IDs (`ids`) every cycle", {"per_cycle": "20", "ids": "0x400-0x4FF"}),
    "ecu_kill": ("the ECU is killed at the window's start and restarted at its end", {}),
    "rate_flood": ("each frame is sent `per_cycle` times in its cycle, the copies with the counters that follow "
                   "(a node racing the sensor on its ID)", {"per_cycle": "4"}),
    "forged_sensor": ("before each frame, a forged one with the same counter and `signal` moved by `offset`",
                      {"signal": "Deflection", "offset": "0.01"}),
    "implausible": ("`signal` alternates between +`amplitude` and -`amplitude` from frame to frame "
                    "(default amplitude: the declared bound)", {"signal": "Deflection", "amplitude": ""}),
    "forged_command": ("a TesterCmd asking for `mode` every cycle, its MAC made with a wrong key",
                       {"mode": "passive"}),
    "replay": ("the `frame` (last or first) TesterCmd sent before the cycle is sent again, each cycle of the window",
               {"frame": "last"}),
    "masquerade": ("`per_cycle` frames on the ECU's own transmit ID `id`, with a valid CRC and counter",
                   {"id": "0x100", "per_cycle": "1"}),
}
SENSOR_ONLY = {"out_of_range", "sensor_fault", "freeze", "forged_sensor", "implausible"}
BUS_WIDE = {"flood", "ecu_kill", "forged_command", "replay", "masquerade"}
#: the key an attacker guesses with (forged_command): not the ECU's
FORGER_KEY = bytes(16)
TESTER_MESSAGE = "TesterCmd"
_WINDOW_KEYS = {"t", "cycles"}
_TARGET_KEYS = {"corner", "message"}
_COMMON_KEYS = {"every"}
#: cycles after a fault window during which the ECU may still answer irregularly (timeouts count 3 steps)
SETTLE_CYCLES = 4


@dataclass(frozen=True)
class Window:
    """Cycles ``[start, end)`` of a fault; given in seconds (``start_s``) or cycles (``start_cycle``)."""

    start_s: float | None = None
    end_s: float | None = None  # None with start_s: one cycle; inf: to the end
    start_cycle: int | None = None
    end_cycle: int | None = None

    def cycles(self, period_s: float, n_cycles: int) -> range:
        """The window as control-cycle indices, clipped to the run."""
        if self.start_cycle is not None:
            start = self.start_cycle
            end = self.start_cycle + 1 if self.end_cycle is None else self.end_cycle
        else:
            assert self.start_s is not None
            start = round(self.start_s / period_s)
            end = start + 1 if self.end_s is None else (n_cycles if self.end_s == float("inf")
                                                           else round(self.end_s / period_s))  # fmt: skip
        return range(max(0, start), max(0, min(end, n_cycles)))

    def describe(self) -> str:
        if self.start_cycle is not None:
            return f"cycles {self.start_cycle}-{'' if self.end_cycle is None else self.end_cycle}"
        end = "" if self.end_s is None else ("end" if self.end_s == float("inf") else f"{self.end_s:g}")
        return f"t {self.start_s:g}-{end} s" if self.end_s is not None else f"t {self.start_s:g} s"


@dataclass(frozen=True)
class Fault:
    """One fault: ``kind`` (see :data:`FAULT_KINDS`), targets, window, options (strings, parsed per kind)."""

    kind: str
    window: Window
    corners: tuple[str, ...] = ()
    tester: bool = False
    every: int = 1
    options: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise SpecError(f"unknown fault kind {self.kind!r}; choose one of {', '.join(FAULT_KINDS)}")
        if self.every < 1:
            raise SpecError(f"fault {self.kind}: every must be >= 1, got {self.every}")
        if self.kind in BUS_WIDE:
            if self.corners or self.tester:
                raise SpecError(f"fault {self.kind} acts on the whole bus/ECU: no corner= or message=")
        elif not self.corners and not self.tester:
            raise SpecError(f"fault {self.kind} needs corner=FL|FR|RL|RR|all (or message=TesterCmd)")
        if self.tester and self.kind in SENSOR_ONLY:
            raise SpecError(f"fault {self.kind} changes sensor values: it needs corner=, not message=TesterCmd")
        unknown = set(self.options) - set(FAULT_KINDS[self.kind][1]) - ({"value"} if self.kind == "out_of_range"
                                                                         else set())  # fmt: skip
        if unknown:
            raise SpecError(f"fault {self.kind}: unknown option(s) {', '.join(sorted(unknown))}")
        self._validate_options()

    def option(self, name: str) -> str:
        return self.options.get(name, FAULT_KINDS[self.kind][1].get(name, ""))

    def int_option(self, name: str, lo: int, hi: int) -> int:
        text = self.option(name)
        try:
            value = int(text, 0)
        except ValueError:
            raise SpecError(f"fault {self.kind}: {name}={text!r} is not an integer") from None
        if not lo <= value <= hi:
            raise SpecError(f"fault {self.kind}: {name}={value} outside {lo}..{hi}")
        return value

    def _validate_options(self) -> None:
        if self.kind == "delay":
            self.int_option("by", 1, 1000)
        elif self.kind == "duplicate":
            self.int_option("copies", 1, 10)
        elif self.kind == "wrong_dlc":
            length = self.int_option("length", 0, 64)
            if length == 8 or length not in (*range(9), 12, 16, 20, 24, 32, 48, 64):
                raise SpecError(f"fault wrong_dlc: length={length} is not a CAN FD length other than 8")
        elif self.kind == "out_of_range":
            if self.option("signal") not in SENSOR_DECLARED_MAX:
                raise SpecError(f"fault out_of_range: signal must be one of {', '.join(SENSOR_DECLARED_MAX)}")
            self.out_of_range_value()
        elif self.kind == "flood":
            self.int_option("per_cycle", 1, 10000)
            self.flood_ids()
        elif self.kind == "rate_flood":
            self.int_option("per_cycle", 2, 10000)
        elif self.kind in ("forged_sensor", "implausible"):
            if self.option("signal") not in SENSOR_DECLARED_MAX:
                raise SpecError(f"fault {self.kind}: signal must be one of {', '.join(SENSOR_DECLARED_MAX)}")
            self.float_option("offset" if self.kind == "forged_sensor" else "amplitude")
        elif self.kind == "forged_command":
            self.command_mode()
        elif self.kind == "replay" and self.option("frame") not in ("last", "first"):
            raise SpecError(f"fault replay: frame={self.option('frame')!r}; choose last or first")
        elif self.kind == "masquerade":
            self.int_option("per_cycle", 1, 1000)
            if self.int_option("id", 0, 0x7FF) not in ECU_TX_IDS:
                ids = ", ".join(f"0x{i:X}" for i in ECU_TX_IDS)
                raise SpecError(f"fault masquerade: id={self.option('id')} is not one of the ECU's transmit IDs "
                                f"({ids})")

    def out_of_range_value(self) -> float:
        signal = self.option("signal")
        if "value" not in self.options:
            return 1.1 * SENSOR_DECLARED_MAX[signal]
        try:
            return float(self.options["value"])
        except ValueError:
            raise SpecError(f"fault out_of_range: value={self.options['value']!r} is not a number") from None

    def float_option(self, name: str) -> float:
        """A number option; an empty default means the signal's declared bound."""
        text = self.option(name)
        if text == "":
            return SENSOR_DECLARED_MAX[self.option("signal")]
        try:
            value = float(text)
        except ValueError:
            raise SpecError(f"fault {self.kind}: {name}={text!r} is not a number") from None
        if value != value or abs(value) == float("inf"):
            raise SpecError(f"fault {self.kind}: {name}={text!r} is not a finite number")
        return value

    def command_mode(self) -> cc.Mode:
        try:
            return cc.Mode(MODES[resolve_mode(self.option("mode"))])
        except ControllerError:
            choices = ", ".join(MODES)
            raise SpecError(f"fault forged_command: mode={self.option('mode')!r}; choose one of {choices}") from None

    def flood_ids(self) -> tuple[int, ...]:
        text = self.option("ids")
        try:
            lo_text, _, hi_text = text.partition("-")
            lo = int(lo_text, 0)
            hi = int(hi_text, 0) if hi_text else lo
        except ValueError:
            raise SpecError(f"fault flood: ids={text!r} is not ID or ID-ID (e.g. 0x400-0x4FF)") from None
        if not 0 <= lo <= hi <= 0x7FF:
            raise SpecError(f"fault flood: ids={text!r} must lie in 0x000..0x7FF, low to high")
        ids = tuple(i for i in range(lo, hi + 1) if i not in CONTRACT_IDS)
        if not ids:
            raise SpecError(f"fault flood: ids={text!r} holds only contract IDs; flood frames must be unrelated")
        return ids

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
            end = (None if not dash else (10**12 if not end_text else int(end_text)))
            if start < 0 or (end is not None and end <= start):
                raise ValueError
            return Window(start_cycle=start, end_cycle=end)
        start_s = float(start_text)
        end_s = None if not dash else (float("inf") if not end_text else float(end_text))
        if start_s < 0 or (end_s is not None and end_s <= start_s):
            raise ValueError
        return Window(start_s=start_s, end_s=end_s)
    except ValueError:
        unit = "cycle indices" if key == "cycles" else "seconds"
        raise SpecError(f"{key}={text!r}: want START-END in {unit}, START < END (or START, or START-)") from None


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
            for _ in range(a.fault.int_option("per_cycle", 1, 10000)):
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
                fid = a.fault.int_option("id", 0, 0x7FF)
                name = cc.message_for_id(fid)
                zeros = {s.name: 0 for s in cc.load_database().get_message_by_name(name).signals
                         if s.name not in (cc.CRC_SIGNAL, cc.COUNTER_SIGNAL)}  # fmt: skip
                for _ in range(a.fault.int_option("per_cycle", 1, 1000)):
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
                values = values.with_signal(a.fault.option("signal"), a.fault.out_of_range_value())
            elif kind == "sensor_fault" and a.selects(k):
                values = SensorValues(0.0, 0.0, 0.0, fault=True)
            elif kind == "implausible" and a.selects(k):
                sign = 1.0 if a.applied % 2 else -1.0
                values = values.with_signal(a.fault.option("signal"), sign * a.fault.float_option("amplitude"))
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
                length = a.fault.int_option("length", 0, 64)
                msg = copy_message(msg, data=bytes(msg.data)[:length].ljust(length, b"\x00"))
        for a in self._matching("drop", k, corner):
            if a.selects(k):
                return []
        for a in self._matching("delay", k, corner):
            if a.selects(k):
                self._delayed.setdefault(k + a.fault.int_option("by", 1, 1000), []).append(msg)
                return []
        out = [msg]
        for a in self._matching("duplicate", k, corner):
            if a.selects(k):
                out += [copy_message(msg) for _ in range(a.fault.int_option("copies", 1, 10))]
        for a in self._matching("rate_flood", k, corner):
            if a.selects(k):
                out += [_with_counter(msg, (msg.data[1] + i) % cc.COUNTER_MODULO)
                        for i in range(1, a.fault.int_option("per_cycle", 2, 10000))]  # fmt: skip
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
    values = values.with_signal(signal, current[signal] + fault.float_option("offset"))
    return cc.encode_sensor_frame(corner, values.deflection_m, values.deflection_rate_m_s, values.velocity_m_s,
                                  f.counter, values.fault).to_can_message()  # fmt: skip


def parse_faults(texts: Sequence[str]) -> list[Fault]:
    return [parse_fault(t) for t in texts]
