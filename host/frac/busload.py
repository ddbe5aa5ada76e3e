"""Worst-case bus load of the FRAC CAN contract, computed from the DBC.

Bit rates come from the DBC's bus attributes ``Baudrate`` (nominal / arbitration
rate, bit/s) and ``BaudrateCANFD`` (data-phase rate, bit/s); each message's frame
format from ``VFrameFormat``, bit-rate switching from ``CANFD_BRS``, its payload
length from the DLC, and its period from ``GenMsgCycleTime`` (cyclic) or
``GenMsgDelayTime`` (the minimum gap of a spontaneous message). Only 11-bit IDs.

Classic CAN, worst case with bit stuffing (Davis, Burns, Bril, Lukkien 2007), for
``s`` data bytes::

    bits = 8 s + 47 + floor((34 + 8 s - 1) / 4)

(34 stuffable header/CRC bits, 13 unstuffed trailer bits including the 3-bit
interframe space); 135 bits for 8 bytes.

CAN FD (ISO 11898-1:2015 base format), split by rate:

* arbitration phase at the nominal rate: SOF, ID(11), RRS, IDE, FDF, res, BRS =
  17 bits, plus their worst-case dynamic stuff bits (at most 4; counted at the
  nominal rate, conservative for the one after BRS);
* data phase at the data rate (at the nominal rate when BRS is off): ESI, DLC(4),
  8 s data bits, the remaining dynamic stuff bits ``floor((22 + 8 s - 1) / 4) - 4``,
  stuff count (4), CRC (17 bits for s <= 16, else 21) and its fixed stuff bits
  (one before the stuff count and one after every 4th bit: 6 for CRC-17, 7 for CRC-21);
* back at the nominal rate: CRC delimiter (conservatively all nominal), ACK slot,
  ACK delimiter, EOF(7), interframe space(3) = 13 bits.

Load of a message = worst-case frame time / period; the bus load is the sum.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from cantools.database.can import Database, Message

from frac.can_contract import XCP_MESSAGES, load_database, message_period_ms, uses_bit_rate_switch

FD_DLC_BYTES = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
CLASSIC_MAX_BYTES = 8


class BusLoadError(ValueError):
    """A DBC whose timing cannot be evaluated (missing bit rate, period or bad length)."""


@dataclass(frozen=True)
class BusTiming:
    """Bit rates in bit/s: ``nominal_bps`` (arbitration), ``data_bps`` (CAN FD data phase)."""

    nominal_bps: float
    data_bps: float | None = None

    def label(self) -> str:
        if self.data_bps is None:
            return f"classic {self.nominal_bps / 1e3:g} kbit/s"
        return f"FD {self.nominal_bps / 1e6:g}/{self.data_bps / 1e6:g} Mbit/s"


@dataclass(frozen=True)
class FrameBits:
    """Worst-case bits of one frame at each rate."""

    nominal_bits: int
    data_bits: int

    def duration_us(self, timing: BusTiming, brs: bool = True) -> float:
        data_rate = timing.data_bps if brs and timing.data_bps else timing.nominal_bps
        return 1e6 * (self.nominal_bits / timing.nominal_bps + self.data_bits / data_rate)

    @property
    def total_bits(self) -> int:
        return self.nominal_bits + self.data_bits


@dataclass(frozen=True)
class MessageLoad:
    name: str
    frame_id: int
    payload_bytes: int
    is_fd: bool
    period_ms: float
    bits: FrameBits
    frame_us: float

    @property
    def load(self) -> float:
        """Fraction of bus time (0..1)."""
        return self.frame_us / (1e3 * self.period_ms)


def classic_frame_bits(payload_bytes: int) -> FrameBits:
    """Worst-case stuffed length of a classic CAN data frame with an 11-bit ID."""
    if not 0 <= payload_bytes <= CLASSIC_MAX_BYTES:
        raise BusLoadError(f"classic CAN carries 0..8 bytes, not {payload_bytes}")
    s = payload_bytes
    return FrameBits(nominal_bits=8 * s + 47 + (34 + 8 * s - 1) // 4, data_bits=0)


def fd_frame_bits(payload_bytes: int) -> FrameBits:
    """Worst-case stuffed length of a CAN FD data frame with an 11-bit ID, split by rate."""
    if payload_bytes not in FD_DLC_BYTES:
        raise BusLoadError(f"CAN FD carries {FD_DLC_BYTES} bytes, not {payload_bytes}")
    s = payload_bytes
    arbitration, arbitration_stuff = 17, 4
    trailer = 1 + 1 + 1 + 7 + 3  # CRC delimiter, ACK slot, ACK delimiter, EOF, IFS
    dynamic = 22 + 8 * s  # SOF .. end of data field
    data_stuff = (dynamic - 1) // 4 - arbitration_stuff
    crc_bits = 17 if s <= 16 else 21
    fixed_stuff = 6 if s <= 16 else 7
    data = 1 + 4 + 8 * s + data_stuff + 4 + crc_bits + fixed_stuff
    return FrameBits(nominal_bits=arbitration + arbitration_stuff + trailer, data_bits=data)


def timing_from_db(db: Database) -> BusTiming:
    """Bit rates declared by the DBC attributes Baudrate and BaudrateCANFD."""
    attrs = db.dbc.attributes if db.dbc else {}
    definitions = db.dbc.attribute_definitions if db.dbc else {}

    def value(name: str) -> float | None:
        if name in attrs:
            return float(attrs[name].value)
        default = definitions[name].default_value if name in definitions else None
        if isinstance(default, int | float | str):
            return float(default)
        return None

    nominal = value("Baudrate")
    if not nominal:
        raise BusLoadError("DBC declares no Baudrate (nominal bit rate) attribute")
    data = value("BaudrateCANFD")
    if any(m.is_fd for m in db.messages) and not data:
        raise BusLoadError("DBC has CAN FD messages but no BaudrateCANFD attribute")
    return BusTiming(nominal_bps=nominal, data_bps=data or None)


def message_load(message: Message, timing: BusTiming, force_classic: bool = False) -> MessageLoad:
    """Worst-case load of one message at ``timing`` (``force_classic``: as a classic frame)."""
    period = message_period_ms(message)
    if not period:
        raise BusLoadError(f"{message.name}: no GenMsgCycleTime or GenMsgDelayTime")
    is_fd = message.is_fd and not force_classic
    if is_fd and timing.data_bps is None:
        raise BusLoadError(f"{message.name} is CAN FD but the timing has no data bit rate")
    length = message.length
    if not is_fd and message.name in XCP_MESSAGES:
        length = CLASSIC_MAX_BYTES  # XCP on classic CAN: MAX_CTO = MAX_DTO = 8 (docs/xcp.md section 2)
    if is_fd:
        bits = fd_frame_bits(length)
    else:  # a payload beyond 8 bytes needs ceil(n / 8) classic frames (the comparison's what-if)
        n_frames = -(-length // CLASSIC_MAX_BYTES)
        last = length - CLASSIC_MAX_BYTES * (n_frames - 1)
        one, tail = classic_frame_bits(CLASSIC_MAX_BYTES), classic_frame_bits(last)
        bits = FrameBits((n_frames - 1) * one.nominal_bits + tail.nominal_bits, 0)
    brs = is_fd and uses_bit_rate_switch(message)
    return MessageLoad(message.name, message.frame_id, length, is_fd, period, bits,
                       bits.duration_us(timing, brs=brs))


def bus_loads(db: Database, timing: BusTiming | None = None, force_classic: bool = False) -> list[MessageLoad]:
    """Per-message worst-case loads, in CAN-ID (priority) order."""
    timing = timing or timing_from_db(db)
    return [message_load(m, timing, force_classic) for m in sorted(db.messages, key=lambda m: m.frame_id)]


def total_load(loads: list[MessageLoad]) -> float:
    """Sum of the message loads (fraction of bus time, 0..1 and beyond)."""
    return sum(m.load for m in loads)


def format_table(loads: list[MessageLoad], timing: BusTiming) -> str:
    """Table per message: ID, bytes, period, worst-case bits, frame time, load; then the total."""
    lines = [
        f"Bus timing: {timing.label()} (worst-case bit stuffing, 11-bit IDs)",
        f"{'message':<12} {'ID':>5} {'bytes':>5} {'period ms':>9} {'bits nom+data':>14} {'frame us':>9} {'load %':>7}",
    ]
    for m in loads:
        bits = f"{m.bits.nominal_bits}+{m.bits.data_bits}" if m.is_fd else f"{m.bits.nominal_bits}"
        lines.append(f"{m.name:<12} {m.frame_id:>#5x} {m.payload_bytes:>5} {m.period_ms:>9g} {bits:>14} "
                     f"{m.frame_us:>9.2f} {100 * m.load:>7.2f}")
    lines.append(f"{'total':<12} {'':>5} {'':>5} {'':>9} {'':>14} {'':>9} {100 * total_load(loads):>7.2f}")
    return "\n".join(lines)


def busload_report(dbc_path: str | Path | None = None) -> str:
    """The bus-load table at the DBC's declared bit rates (default DBC: frac.can_contract)."""
    db = load_database(dbc_path)
    timing = timing_from_db(db)
    return format_table(bus_loads(db, timing), timing)


ALTERNATIVES = (
    (BusTiming(500e3), True),
    (BusTiming(1e6), True),
    (BusTiming(500e3, 2e6), False),
    (BusTiming(500e3, 4e6), False),
    (BusTiming(500e3, 5e6), False),
    (BusTiming(1e6, 2e6), False),
    (BusTiming(1e6, 4e6), False),
    (BusTiming(1e6, 5e6), False),
)


def compare_timings(dbc_path: str | Path | None = None) -> str:
    """Total worst-case load of the DBC's messages under alternative bit rates."""
    db = load_database(dbc_path)
    lines = [f"{'timing':<24} {'total load %':>12}"]
    for timing, classic in ALTERNATIVES:
        lines.append(f"{timing.label():<24} {100 * total_load(bus_loads(db, timing, classic)):>12.2f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m frac.busload", description=__doc__.splitlines()[0])
    parser.add_argument("--dbc", type=Path, default=None, help="DBC file (default: the repository's dbc/frac.dbc)")
    parser.add_argument("--compare", action="store_true",
                        help="also show the total load under classic CAN and other CAN FD bit rates")
    args = parser.parse_args(argv)
    print(busload_report(args.dbc))
    if args.compare:
        print()
        print(compare_timings(args.dbc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
