"""A test rig around the C ECU application (the SIL export, :class:`frac.sil.ecu.InProcessEcu`).

Frames are built here from raw DBC integers (exact, no physical rounding) and sealed with the
contract CRC; TesterCmds are authenticated with :mod:`frac.can_contract` (the Python SecOC side).
Time is explicit: sensor frames of period ``k`` arrive at ``k*T + 100 us + 50 us * corner`` and the
ECU's tick of period ``k`` runs at ``(k+1)*T``, as on a real ECU whose frames arrive early in its
period. Used by tests/python/test_ecu_safety.py and its mutation check (tests/mutation/).
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field

import can

from frac import can_contract as cc
from frac.crc8 import frame_crc
from frac.secoc import DEVELOPMENT_KEY
from frac.sil.ecu import FLAG_BRS, FLAG_FD, InProcessEcu, message_from_wire
from frac.sil.params import ParamsBlock

PERIOD_US = 1000
SENSOR_IDS = (0x110, 0x111, 0x112, 0x113)
FD_BRS = FLAG_FD | FLAG_BRS


def sensor_frame(corner: int, counter: int, d: int, r: int = 0, v: int = 0, *, fault: bool = False,
                 reserved: int = 0, seal: bool = True) -> can.Message:  # fmt: skip
    """SensorFL..RR from raw integers (deflection 5 um, rates 0.1 mm/s); ``reserved``: bits 13..15 (0..7)."""
    data = bytearray(struct.pack("<BBhhh", 0, (counter & 15) | (0x10 if fault else 0) | (reserved & 7) << 5, d, r, v))
    if seal:
        data[0] = frame_crc(SENSOR_IDS[corner], data)
    return message_from_wire(SENSOR_IDS[corner], FD_BRS, bytes(data))


def reseal(msg: can.Message, data: bytes | bytearray) -> can.Message:
    """``msg`` with payload ``data`` and a correct CRC."""
    out = bytearray(data)
    out[0] = frame_crc(msg.arbitration_id, out)
    return message_from_wire(msg.arbitration_id, FD_BRS, bytes(out))


@dataclass
class EcuRig:
    """One ECU application, its clock and the senders' counters; every transmitted frame kept in ``tx``."""

    params: ParamsBlock | None = None
    ecu: InProcessEcu = field(init=False)
    k: int = 0  # the current period
    counters: list[int] = field(default_factory=lambda: [0, 0, 0, 0])
    tester_counter: int = 0
    freshness: int = 0
    tx: list[can.Message] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.ecu = InProcessEcu(self.params)

    # ------------------------------------------------------------------ time
    def at(self, offset_us: int) -> int:
        """The time ``offset_us`` into the current period."""
        return self.k * PERIOD_US + offset_us

    def feed(self, msg: can.Message, offset_us: int = 500) -> None:
        self.ecu.on_frame(msg, self.at(offset_us))

    def tick(self) -> tuple[int, int, int, int]:
        """The ECU's tick closing the current period; its ActuatorCmd's forces."""
        assert self.ecu.tick((self.k + 1) * PERIOD_US)
        self.k += 1
        out = self.ecu.pop_tx()
        self.tx += out
        (cmd,) = [m for m in out if m.arbitration_id == 0x100]
        return tuple(round(x) for x in cc.decode_actuator_frame(bytes(cmd.data)).forces_n)  # type: ignore[return-value]

    # ------------------------------------------------------------------ frames
    def sensor(self, corner: int, d: int, r: int = 0, v: int = 0, *, offset_us: int | None = None,
               **kw: object) -> None:  # fmt: skip
        """The corner's next frame (running counter)."""
        msg = sensor_frame(corner, self.counters[corner], d, r, v, **kw)  # type: ignore[arg-type]
        self.counters[corner] = (self.counters[corner] + 1) % 16
        self.feed(msg, 100 + 50 * corner if offset_us is None else offset_us)

    def period(self, samples: Iterable[tuple[int, int, int] | None]) -> tuple[int, int, int, int]:
        """One period: each corner's sample (None: no frame), then the tick."""
        for corner, s in enumerate(samples):
            if s is not None:
                self.sensor(corner, *s)
        return self.tick()

    def tester(self, mode: cc.Mode | None, reset: bool = False, *, key: bytes | None = None,
               freshness: int | None = None) -> can.Message:  # fmt: skip
        """An authenticated TesterCmd with the next freshness (or the given one), not yet sent."""
        if freshness is None:
            self.freshness += 1
            freshness = self.freshness
        frame = cc.encode_tester_command(mode, reset, self.tester_counter, freshness,
                                         key=DEVELOPMENT_KEY if key is None else key)  # fmt: skip
        self.tester_counter = (self.tester_counter + 1) % 16
        return frame.to_can_message()

    # ------------------------------------------------------------------ observations
    def counter(self, name: str) -> int:
        return self.ecu.counters()[name]

    def status(self) -> cc.EcuStatus:
        """The last EcuStatus sent."""
        frames = [m for m in self.tx if m.arbitration_id == 0x300]
        assert frames, "no EcuStatus yet"
        return cc.decode_ecu_status(bytes(frames[-1].data))

    def run_to_status(self, samples: tuple[tuple[int, int, int] | None, ...]) -> cc.EcuStatus:
        """Periods with the same samples until the next EcuStatus; that status."""
        while True:
            self.period(samples)
            if self.k % 10 == 0:
                return self.status()


#: a plausible moving sample of period k (deflection 0.2 mm per ms with a consistent 0.2 m/s rate)
def moving(k: int, corner: int = 0) -> tuple[int, int, int]:
    phase = (k + 37 * corner) % 400
    up = phase < 200
    return 40 * (phase if up else 400 - phase) - 4000, 2000 if up else -2000, (k * 7 + corner * 331) % 2000 - 1000


def moving_set(k: int) -> tuple[tuple[int, int, int], ...]:
    return tuple(moving(k, c) for c in range(4))
