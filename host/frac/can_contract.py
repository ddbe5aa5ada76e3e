"""The FRAC CAN contract in Python: the DBC, its checks, and frame encode/decode helpers.

One source of truth: ``dbc/frac.dbc`` in the repository (docs/can-contract.md); a wheel carries
a copy made at build time (``frac/_native/frac.dbc``). :func:`default_dbc_path` finds it, in this order:

1. the environment variable ``FRAC_DBC`` (a file path);
2. ``<repo>/dbc/frac.dbc`` next to this source tree (editable install, or run from source);
3. the copy an installed wheel carries (:mod:`frac._resources`);
4. ``dbc/frac.dbc`` in the current directory or any parent (a package without the copy, used
   inside a checkout).

Every helper also takes an explicit ``dbc_path``.

Physical -> raw is cantools' own rule: ``raw = round((value - offset) / factor)`` in
IEEE double arithmetic with Python's round-half-to-even (so 2.5e-6 m on a 5e-6 m
factor gives raw 0, 7.5e-6 m gives 2, and 0.00015 m/s on 1e-4 gives 1 because the
quotient is 1.4999999999999998). The raw value is then saturated to the signal's
bit range. A signal is *out of range* when its transmitted raw value lies outside
the raw image of the declared ``[min, max]``; the sender and the receiver see the
same verdict. Every frame gets its alive counter and CRC (see :mod:`frac.crc8`).
"""

from __future__ import annotations

import enum
import functools
import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cantools
from cantools.database.can import Database, Message, Signal

from frac import secoc
from frac._resources import packaged_file
from frac.corners import CORNERS
from frac.crc8 import frame_crc

DBC_ENV_VAR = "FRAC_DBC"
CRC_SIGNAL = "Crc"  # bits 0..7 (byte 0), unsigned, every message
COUNTER_SIGNAL = "Counter"  # bits 8..11 (byte 1, low nibble), unsigned, every message
CRC_START_BIT, CRC_LENGTH = 0, 8
COUNTER_START_BIT, COUNTER_LENGTH = 8, 4
COUNTER_MODULO = 16  # alive counter 0..15, wraps 15 -> 0
MAX_PAYLOAD_BYTES = 16  # the longest frame of the contract (TesterCmd, EcuStatus); ECU buffers hold 64
CLASSIC_MAX_PAYLOAD_BYTES = 8
#: CAN FD payload lengths a DLC can give, up to MAX_PAYLOAD_BYTES
FD_PAYLOAD_LENGTHS = (2, 3, 4, 5, 6, 7, 8, 12, 16)

SENSOR_MESSAGES = {corner: f"Sensor{corner}" for corner in CORNERS}
ACTUATOR_MESSAGE = "ActuatorCmd"
STATUS_MESSAGE = "EcuStatus"
RHO_HAT_MESSAGE = "EcuRhoHat"
RHO_HAT_D_MESSAGE = "EcuRhoHatD"
TESTER_MESSAGE = "TesterCmd"
#: XCP on CAN FD (docs/xcp.md): transport frames, one XCP packet each; no Crc/Counter (XCP has its own checks)
XCP_REQUEST_MESSAGE = "XcpRequest"
XCP_RESPONSE_MESSAGE = "XcpResponse"
XCP_MESSAGES = frozenset({XCP_REQUEST_MESSAGE, XCP_RESPONSE_MESSAGE})
XCP_PAYLOAD_BYTES = 64  # MAX_CTO = MAX_DTO
TEST_CLOCK_MESSAGE = "TestClock"  # TEST ONLY: the virtual clock of a HIL bench
MODE_REQUEST_KEEP = 3  # TesterCmd.ModeRequest raw value: leave the mode unchanged
#: TesterCmd: the authentic payload is bytes 1..7 (after the CRC), the MAC field's bytes are the MAC's first bytes
TESTER_AUTH_PAYLOAD = slice(1, 8)
#: EcuStatus value tables (dbc/frac.dbc); the ECU's enums are static-asserted against the same tables
E2E_STATUSES = ("VALID", "NO_NEW_DATA", "REPEATED", "WRONG_SEQUENCE", "ERROR", "NOT_AVAILABLE")
DEGRADE_REASONS = ("NONE", "TIMEOUT", "SENSOR_FAULT", "OUT_OF_RANGE", "BAD_FRAMES", "TOO_FAST", "IMPLAUSIBLE",
                   "STUCK", "NOT_STARTED")
TESTER_VERDICTS = ("NONE", "ACCEPTED", "BAD_FRAME", "TOO_FAST", "RESERVED_BITS", "BAD_CRC", "LOCKED_OUT", "NO_KEY",
                   "BAD_MAC", "REPLAY", "STALE", "OUT_OF_WINDOW", "PERSIST_FAILED")
MODE_REASONS = ("POWER_ON", "TESTER_CMD")
#: dbc/frac.dbc next to this source tree (editable install or run from source), the first default
_SOURCE_TREE_DBC = Path(__file__).resolve().parents[2] / "dbc" / "frac.dbc"


class CanContractError(ValueError):
    """Bad input to a contract helper, or a DBC that cannot be found; one line."""


class Mode(enum.IntEnum):
    """Control mode, raw value of EcuStatus.Mode and TesterCmd.ModeRequest."""

    PASSIVE = 0
    FRAC_CONSTANT_GAINS = 1
    FRAC_FUZZY = 2


# --------------------------------------------------------------------------- DBC


def default_dbc_path() -> Path:
    """Locate ``dbc/frac.dbc`` (FRAC_DBC, the source tree, the installed copy, then cwd and its parents)."""
    env = os.environ.get(DBC_ENV_VAR)
    if env:
        path = Path(env)
        if not path.is_file():
            raise CanContractError(f"{DBC_ENV_VAR}={env} is not a file")
        return path
    candidates = [_SOURCE_TREE_DBC]
    packaged = packaged_file("frac.dbc")
    if packaged is not None:
        candidates.append(packaged)
    cwd = Path.cwd().resolve()
    candidates += [d / "dbc" / "frac.dbc" for d in (cwd, *cwd.parents)]
    for path in candidates:
        if path.is_file():
            return path
    raise CanContractError(
        f"dbc/frac.dbc not found: pass dbc_path, set {DBC_ENV_VAR}, or run inside the FRAC repository"
    )


@functools.lru_cache(maxsize=8)
def _load_cached(path: str) -> Database:
    try:
        db = cantools.database.load_file(path, database_format="dbc", strict=True)
    except (cantools.database.UnsupportedDatabaseFormatError, cantools.database.Error, ValueError, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CanContractError(f"{path} is not a DBC cantools can read: {first[:200]}") from None
    if not isinstance(db, Database):
        raise CanContractError(f"{path} is not a CAN database")
    return db


_DEFAULT_DB: dict[tuple[str | None, str], Database] = {}
_SOURCE_TREE_KEY: tuple[str | None, str] = (None, "")


@functools.cache
def _source_tree_has_dbc() -> bool:
    """True when the DBC sits at a fixed place (source tree or installed copy), found before the cwd."""
    return _SOURCE_TREE_DBC.is_file() or packaged_file("frac.dbc") is not None


def load_database(dbc_path: str | Path | None = None) -> Database:
    """The contract DBC loaded by cantools in strict mode (cached per resolved path).

    Without a path the default DBC is located once per (FRAC_DBC, working directory): the
    encode/decode helpers call this every frame, and the file-system search is far slower than
    the frame itself (4x on the HIL cycle here, much more on a VM's shared file system).
    """
    if dbc_path is None:
        env = os.environ.get(DBC_ENV_VAR)
        if env is None and _source_tree_has_dbc():  # found before the working directory is looked at
            key: tuple[str | None, str] = _SOURCE_TREE_KEY
        else:
            key = (env, os.getcwd())
        if key not in _DEFAULT_DB:
            _DEFAULT_DB[key] = load_database(default_dbc_path())
        return _DEFAULT_DB[key]
    path = Path(dbc_path)
    if not path.is_file():
        raise CanContractError(f"DBC file {path} does not exist")
    return _load_cached(str(path.resolve()))


def raw_limits(signal: Signal) -> tuple[int, int]:
    """Smallest and largest raw integer the signal's bits can carry."""
    if signal.is_signed:
        return -(1 << (signal.length - 1)), (1 << (signal.length - 1)) - 1
    return 0, (1 << signal.length) - 1


def signal_bits(signal: Signal) -> list[int]:
    """Payload bit positions (byte * 8 + bit-in-byte, LSB = 0) the signal occupies."""
    if signal.byte_order == "little_endian":
        return [signal.start + i for i in range(signal.length)]
    bits, pos = [], signal.start  # Motorola: start is the MSB, sawtooth numbering
    for _ in range(signal.length):
        bits.append(pos)
        pos = pos + 15 if pos % 8 == 0 else pos - 1
    return bits


def declared_raw_range(signal: Signal) -> tuple[float, float]:
    """The declared [min, max] mapped to raw units, unrounded."""
    if signal.minimum is None or signal.maximum is None:
        raise CanContractError(f"signal {signal.name} has no declared minimum/maximum")
    scale, offset = float(signal.conversion.scale), float(signal.conversion.offset)
    ends = sorted(((signal.minimum - offset) / scale, (signal.maximum - offset) / scale))
    return ends[0], ends[1]


def _check_signal(message: Message, signal: Signal) -> list[str]:
    where = f"{message.name}.{signal.name}"
    problems: list[str] = []
    if signal.is_float:
        problems.append(f"{where}: float signals are not allowed (the ECU codec is integer-only)")
    if signal.minimum is None or signal.maximum is None:
        return [*problems, f"{where}: declared minimum/maximum missing"]
    if signal.minimum > signal.maximum:
        problems.append(f"{where}: minimum {signal.minimum} > maximum {signal.maximum}")
    lo, hi = raw_limits(signal)
    for label, raw in zip(("minimum", "maximum"), declared_raw_range(signal), strict=True):
        if not lo <= round(raw) <= hi:
            problems.append(f"{where}: declared {label} needs raw {raw:.6g}, bits hold {lo}..{hi}")
        elif abs(raw - round(raw)) > 1e-6:
            problems.append(f"{where}: declared {label} is not on the factor grid (raw {raw:.9g})")
    for raw_choice in (signal.choices or {}):
        if not lo <= int(raw_choice) <= hi:
            problems.append(f"{where}: value-table entry {raw_choice} outside raw {lo}..{hi}")
    return problems


def _check_e2e_signal(message: Message, name: str, start: int, length: int) -> list[str]:
    try:
        signal = message.get_signal_by_name(name)
    except KeyError:
        return [f"{message.name}: no {name} signal"]
    if (signal.start, signal.length, signal.byte_order, signal.is_signed) != (start, length, "little_endian", False):
        return [f"{message.name}.{name}: must be unsigned little-endian bits {start}|{length}"]
    if (signal.conversion.scale, signal.conversion.offset) != (1, 0):
        return [f"{message.name}.{name}: must have factor 1, offset 0"]
    return []


def _check_timing(message: Message) -> list[str]:
    if message.send_type == "Cyclic":
        if not message.cycle_time:
            return [f"{message.name}: cyclic message without GenMsgCycleTime"]
        return []
    if message.send_type == "Spontaneous":
        if not message_period_ms(message):
            return [f"{message.name}: spontaneous message without GenMsgDelayTime (minimum gap)"]
        return []
    return [f"{message.name}: GenMsgSendType must be Cyclic or Spontaneous, is {message.send_type}"]


def contract_violations(db: Database) -> list[str]:
    """Every way ``db`` breaks the contract rules (empty list = conforming).

    Checked per message: standard 11-bit ID, 2..8 payload bytes (CAN FD: also 12 or 16), one sender, Crc and
    Counter at their fixed positions, a cycle time (or minimum gap), no two signals on
    one bit, no bit beyond the payload; per signal: integer, declared min/max present,
    representable by the raw bits and on the factor grid.
    """
    problems: list[str] = []
    for message in db.messages:
        if message.name in XCP_MESSAGES:
            problems += _xcp_violations(message)
            continue
        if message.is_extended_frame or message.frame_id > 0x7FF:
            problems.append(f"{message.name}: ID 0x{message.frame_id:X} is not an 11-bit standard ID")
        allowed = FD_PAYLOAD_LENGTHS if message.is_fd else range(2, CLASSIC_MAX_PAYLOAD_BYTES + 1)
        if message.length not in allowed:
            problems.append(f"{message.name}: payload {message.length} bytes, contract allows "
                            f"{'2..8, 12, 16 (CAN FD)' if message.is_fd else '2..8 (classic CAN)'}")
        if len(message.senders) != 1:
            problems.append(f"{message.name}: needs exactly one sender, has {message.senders}")
        problems += _check_e2e_signal(message, CRC_SIGNAL, CRC_START_BIT, CRC_LENGTH)
        problems += _check_e2e_signal(message, COUNTER_SIGNAL, COUNTER_START_BIT, COUNTER_LENGTH)
        problems += _check_timing(message)
        owner: dict[int, str] = {}
        for signal in message.signals:
            for bit in signal_bits(signal):
                if not 0 <= bit < 8 * message.length:
                    problems.append(f"{message.name}.{signal.name}: bit {bit} beyond {message.length}-byte payload")
                    break
                if bit in owner:
                    problems.append(f"{message.name}: {signal.name} overlaps {owner[bit]} at bit {bit}")
                    break
                owner[bit] = signal.name
            problems += _check_signal(message, signal)
    return problems


def _xcp_violations(message: Message) -> list[str]:
    """The rules of an XCP transport frame: 11-bit ID, CAN FD, 64 bytes, one sender, byte 0 = the PID signal."""
    problems: list[str] = []
    if message.is_extended_frame or message.frame_id > 0x7FF:
        problems.append(f"{message.name}: ID 0x{message.frame_id:X} is not an 11-bit standard ID")
    if not message.is_fd or message.length != XCP_PAYLOAD_BYTES:
        problems.append(f"{message.name}: XCP on CAN FD needs a {XCP_PAYLOAD_BYTES}-byte CAN FD frame")
    if len(message.senders) != 1:
        problems.append(f"{message.name}: needs exactly one sender, has {message.senders}")
    if [(s.start, s.length, s.is_signed) for s in message.signals] != [(0, 8, False)]:
        problems.append(f"{message.name}: one unsigned 8-bit signal at bit 0 (the XCP PID / command code)")
    problems += _check_timing(message)
    return problems


def message_period_ms(message: Message) -> float | None:
    """Cycle time (cyclic) or declared minimum gap GenMsgDelayTime (spontaneous), in ms."""
    if message.send_type == "Cyclic":
        return float(message.cycle_time) if message.cycle_time else None
    attr = message.dbc.attributes.get("GenMsgDelayTime") if message.dbc else None
    return float(attr.value) if attr is not None and attr.value else None


def uses_bit_rate_switch(message: Message) -> bool:
    """True when the message is CAN FD with CANFD_BRS = 1."""
    if not message.is_fd or message.dbc is None:
        return False
    attr = message.dbc.attributes.get("CANFD_BRS")
    if attr is not None:
        return int(attr.value) == 1
    definition = message.dbc.attribute_definitions.get("CANFD_BRS") if message.dbc.attribute_definitions else None
    return definition is not None and str(definition.default_value) == "1"


# ------------------------------------------------------------------ counters


def counter_next(counter: int) -> int:
    """The alive counter after ``counter``: +1, wrapping 15 -> 0."""
    return (_check_counter(counter) + 1) % COUNTER_MODULO


def counter_previous(counter: int) -> int:
    """The alive counter before ``counter``: -1, wrapping 0 -> 15 (a frozen counter repeats this one)."""
    return (_check_counter(counter) - 1) % COUNTER_MODULO


def counter_delta(previous: int, current: int) -> int:
    """Frames advanced from ``previous`` to ``current``, 0..15 (0 = repeated frame)."""
    return (_check_counter(current) - _check_counter(previous)) % COUNTER_MODULO


def _check_counter(counter: int) -> int:
    if type(counter) is int and 0 <= counter < COUNTER_MODULO:
        return counter
    if isinstance(counter, bool) or not isinstance(counter, int) or not 0 <= counter < COUNTER_MODULO:
        raise CanContractError(f"alive counter {counter!r} is not an int in 0..{COUNTER_MODULO - 1}")
    return counter


# ------------------------------------------------------------------ generic frames


@functools.cache
def _python_can() -> Any:
    import can  # python-can is needed only by callers that want can.Message objects

    return can


@dataclass(frozen=True)
class EncodedFrame:
    """A frame ready to send. Unpacks as ``arbitration_id, data = frame``.

    ``out_of_range``: signals whose transmitted value is outside the declared range;
    ``saturated``: the subset clipped to the signal's raw bit range.
    """

    arbitration_id: int
    data: bytes
    is_fd: bool
    bitrate_switch: bool
    out_of_range: tuple[str, ...] = ()
    saturated: tuple[str, ...] = ()

    def __iter__(self) -> Iterator[Any]:
        return iter((self.arbitration_id, self.data))

    def to_can_message(self) -> Any:
        """A python-can ``can.Message`` (standard ID, FD/BRS flags from the DBC)."""
        return _python_can().Message(
            arbitration_id=self.arbitration_id,
            data=self.data,
            is_extended_id=False,
            is_fd=self.is_fd,
            bitrate_switch=self.bitrate_switch,
        )


@dataclass(frozen=True)
class DecodedFrame:
    """A received frame: raw integers, physical values (raw * factor + offset), E2E verdict."""

    message: str
    raw: dict[str, int]
    physical: dict[str, float]
    counter: int
    crc_ok: bool
    out_of_range: tuple[str, ...]


def physical_to_raw(signal: Signal, value: float) -> tuple[int, bool]:
    """cantools' rounding of ``value`` to raw, then saturation: (raw, saturated)."""
    return _to_raw(_prepare(signal), value)


def raw_out_of_range(signal: Signal, raw: int) -> bool:
    """True when ``raw`` decodes outside the signal's declared [min, max]."""
    return _out_of_range(_prepare(signal), raw)


@dataclass(frozen=True)
class _PreparedSignal:
    """What encode/decode need of one signal, computed once per DBC."""

    signal: Signal
    raw_min: int  # the bits' range
    raw_max: int
    declared: tuple[int, int] | None  # raw image of the declared [min, max], rounded; None: not declared
    scale_exact: Any  # the conversion's own scale and offset (int or float, as cantools holds them)
    offset_exact: Any


@dataclass(frozen=True)
class _PreparedMessage:
    message: Message
    signals: dict[str, _PreparedSignal]
    value_names: frozenset[str]  # every signal but Crc and Counter
    crc_is_byte_0: bool  # Crc at bits 0..7 little endian (the contract's rule): set byte 0 instead of re-encoding
    brs: bool


#: id(database) -> (the database, kept alive so that its id is never reused; its prepared messages)
_PREPARED: dict[int, tuple[Database, dict[str, _PreparedMessage]]] = {}


def _prepare(signal: Signal) -> _PreparedSignal:
    lo, hi = raw_limits(signal)
    declared = None
    if signal.minimum is not None and signal.maximum is not None:
        d_lo, d_hi = declared_raw_range(signal)
        declared = (round(d_lo), round(d_hi))
    return _PreparedSignal(signal, lo, hi, declared, signal.conversion.scale, signal.conversion.offset)


def _message(name: str, dbc_path: str | Path | None) -> _PreparedMessage:
    """The message ``name`` of the DBC with its signals prepared (once per loaded DBC)."""
    db = load_database(dbc_path)
    entry = _PREPARED.get(id(db))
    if entry is None:
        entry = _PREPARED[id(db)] = (db, {})
    cache = entry[1]
    prepared = cache.get(name)
    if prepared is None:
        message = db.get_message_by_name(name)
        signals = {s.name: _prepare(s) for s in message.signals}
        crc = signals.get(CRC_SIGNAL)
        crc_is_byte_0 = crc is not None and (crc.signal.start, crc.signal.length, crc.signal.byte_order) == (
            CRC_START_BIT, CRC_LENGTH, "little_endian")  # fmt: skip
        prepared = _PreparedMessage(message, signals, frozenset(signals) - {CRC_SIGNAL, COUNTER_SIGNAL},
                                    crc_is_byte_0, uses_bit_rate_switch(message))  # fmt: skip
        cache[name] = prepared
    return prepared


def _to_raw(p: _PreparedSignal, value: float) -> tuple[int, bool]:
    kind = type(value)
    if kind is not float and kind is not int:  # the per-frame path: exact float or int checked first
        if isinstance(value, bool):
            value = int(value)
        elif not isinstance(value, int | float):
            raise CanContractError(f"signal {p.signal.name}: value {value!r} is not a finite number")
    if not math.isfinite(value):
        raise CanContractError(f"signal {p.signal.name}: value {value!r} is not a finite number")
    raw = int(p.signal.conversion.numeric_scaled_to_raw(value))
    clipped = min(max(raw, p.raw_min), p.raw_max)
    return clipped, clipped != raw


def _out_of_range(p: _PreparedSignal, raw: int) -> bool:
    return p.declared is not None and not p.declared[0] <= raw <= p.declared[1]


def encode_frame(
    message_name: str, values: Mapping[str, float], counter: int, *, dbc_path: str | Path | None = None
) -> EncodedFrame:
    """Encode ``values`` (physical, every signal except Crc and Counter) with counter and CRC.

    The one frame encoder of the host side: the HIL harness, the smoke tests and the codec
    vector generator all go through it.
    """
    p = _message(message_name, dbc_path)
    if values.keys() != p.value_names:
        missing, extra = sorted(p.value_names - set(values)), sorted(set(values) - p.value_names)
        raise CanContractError(f"{message_name}: missing signals {missing}, unknown signals {extra}")
    raw: dict[str, int] = {CRC_SIGNAL: 0, COUNTER_SIGNAL: _check_counter(counter)}
    out_of_range, saturated = [], []
    for name, value in values.items():
        sig = p.signals[name]
        r, clipped = _to_raw(sig, value)
        raw[name] = r
        if clipped:
            saturated.append(name)
        if sig.declared is not None and not sig.declared[0] <= r <= sig.declared[1]:
            out_of_range.append(name)
    message = p.message
    data = bytearray(message.encode(raw, scaling=False, strict=False))
    if p.crc_is_byte_0:
        data[0] = frame_crc(message.frame_id, data)
    else:
        raw[CRC_SIGNAL] = frame_crc(message.frame_id, data)
        data = bytearray(message.encode(raw, scaling=False, strict=False))
    return EncodedFrame(
        arbitration_id=message.frame_id,
        data=bytes(data),
        is_fd=message.is_fd,
        bitrate_switch=p.brs,
        out_of_range=tuple(out_of_range),
        saturated=tuple(saturated),
    )


def decode_frame(message_name: str, data: bytes | bytearray, *, dbc_path: str | Path | None = None) -> DecodedFrame:
    """Decode a payload of ``message_name``; checks the length, reports CRC and range."""
    p = _message(message_name, dbc_path)
    message = p.message
    if len(data) != message.length:
        raise CanContractError(f"{message_name}: payload is {len(data)} bytes, DBC says {message.length}")
    decoded = message.decode(bytes(data), decode_choices=False, scaling=False)
    if not isinstance(decoded, dict):  # only container messages decode to a list
        raise CanContractError(f"{message_name}: not a plain signal message")
    raw = {name: int(value) for name, value in decoded.items()}  # type: ignore[arg-type]
    physical: dict[str, float] = {}
    out_of_range = []
    for name, sig in p.signals.items():
        r = raw[name]
        physical[name] = float(r * sig.scale_exact + sig.offset_exact)
        if sig.declared is not None and not sig.declared[0] <= r <= sig.declared[1]:
            out_of_range.append(name)
    return DecodedFrame(
        message=message_name,
        raw=raw,
        physical=physical,
        counter=raw[COUNTER_SIGNAL],
        crc_ok=frame_crc(message.frame_id, data) == raw[CRC_SIGNAL],
        out_of_range=tuple(out_of_range),
    )


def message_for_id(arbitration_id: int, *, dbc_path: str | Path | None = None) -> str:
    """The DBC message name of a CAN ID."""
    try:
        return load_database(dbc_path).get_message_by_frame_id(arbitration_id).name
    except KeyError:
        raise CanContractError(f"CAN ID 0x{arbitration_id:X} is not in the contract DBC") from None


def arbitration_id(message_name: str, *, dbc_path: str | Path | None = None) -> int:
    """The CAN ID of a DBC message."""
    try:
        return _message(message_name, dbc_path).message.frame_id
    except KeyError:
        raise CanContractError(f"message {message_name!r} is not in the contract DBC") from None


# ------------------------------------------------------------------ typed frames


def _corner_message(corner: str) -> str:
    if corner not in SENSOR_MESSAGES:
        raise CanContractError(f"corner {corner!r} is not one of {', '.join(CORNERS)}")
    return SENSOR_MESSAGES[corner]


def _four(values: Sequence[Any], what: str) -> tuple[Any, ...]:
    if len(values) != len(CORNERS):
        raise CanContractError(f"{what}: need 4 values (FL, FR, RL, RR), got {len(values)}")
    return tuple(values)


def _mode(value: object, what: str) -> Mode:
    if isinstance(value, bool) or not isinstance(value, int) or value not in Mode._value2member_map_:
        raise CanContractError(f"{what}: {value!r} is not a Mode ({', '.join(m.name for m in Mode)})")
    return Mode(value)


def _flag(value: object, what: str) -> int:
    if not isinstance(value, bool | int) or value not in (0, 1):
        raise CanContractError(f"{what}: {value!r} is not a bool")
    return int(value)


@dataclass(frozen=True)
class SensorFrame:
    """One corner's measurements as received (SensorFL..SensorRR)."""

    corner: str
    deflection_m: float  # x - x0, up positive
    deflection_rate_m_s: float
    velocity_m_s: float  # upper-end vertical velocity
    fault: bool
    counter: int
    crc_ok: bool
    out_of_range: tuple[str, ...]


def encode_sensor_frame(
    corner: str,
    deflection_m: float,
    deflection_rate_m_s: float,
    velocity_m_s: float,
    counter: int,
    fault: bool = False,
    *,
    dbc_path: str | Path | None = None,
) -> EncodedFrame:
    """A corner sensor frame; values beyond the bits saturate (see ``saturated``)."""
    values = {
        "Deflection": deflection_m,
        "DeflectionRate": deflection_rate_m_s,
        "Velocity": velocity_m_s,
        "SensorFault": _flag(fault, "fault"),
    }
    return encode_frame(_corner_message(corner), values, counter, dbc_path=dbc_path)


def decode_sensor_frame(
    arbitration_id: int, data: bytes | bytearray, *, dbc_path: str | Path | None = None
) -> SensorFrame:
    """Decode a sensor frame by its CAN ID (any of the four corners)."""
    name = message_for_id(arbitration_id, dbc_path=dbc_path)
    corners = {v: k for k, v in SENSOR_MESSAGES.items()}
    if name not in corners:
        raise CanContractError(f"CAN ID 0x{arbitration_id:X} is {name}, not a sensor frame")
    f = decode_frame(name, data, dbc_path=dbc_path)
    p = f.physical
    return SensorFrame(
        corners[name], p["Deflection"], p["DeflectionRate"], p["Velocity"],
        bool(f.raw["SensorFault"]), f.counter, f.crc_ok, f.out_of_range,
    )


@dataclass(frozen=True)
class ActuatorCommand:
    """The ECU's force command, corners FL, FR, RL, RR."""

    forces_n: tuple[float, float, float, float]
    counter: int
    crc_ok: bool
    out_of_range: tuple[str, ...] = ()


def encode_actuator_frame(
    forces_n: Sequence[float], counter: int, *, dbc_path: str | Path | None = None
) -> EncodedFrame:
    """The ActuatorCmd frame for four forces (N, rounded to 1 N half-to-even)."""
    values = dict(zip((f"Force{c}" for c in CORNERS), _four(forces_n, "forces_n"), strict=True))
    return encode_frame(ACTUATOR_MESSAGE, values, counter, dbc_path=dbc_path)


def decode_actuator_frame(data: bytes | bytearray, *, dbc_path: str | Path | None = None) -> ActuatorCommand:
    """Decode an ActuatorCmd payload."""
    f = decode_frame(ACTUATOR_MESSAGE, data, dbc_path=dbc_path)
    forces = tuple(f.physical[f"Force{c}"] for c in CORNERS)
    return ActuatorCommand(forces, f.counter, f.crc_ok, f.out_of_range)  # type: ignore[arg-type]


@dataclass(frozen=True)
class EcuStatus:
    """EcuStatus: mode and why, per-corner flags and states (FL, FR, RL, RR), security state.

    The per-corner names are the DBC's value-table names: ``e2e_status`` from :data:`E2E_STATUSES`,
    ``degrade`` from :data:`DEGRADE_REASONS`; ``tester_verdict`` from :data:`TESTER_VERDICTS`,
    ``mode_reason`` from :data:`MODE_REASONS`.
    """

    mode: Mode | int  # an int only if the ECU sent the undefined raw value 3
    corner_fault: tuple[bool, bool, bool, bool]
    force_saturated: tuple[bool, bool, bool, bool]
    cycle_counter: int
    counter: int
    crc_ok: bool
    masquerade: bool = False
    development_key: bool = False
    mode_reason: str = "POWER_ON"
    adaptation_reset: bool = False
    tester_verdict: str = "NONE"
    e2e_status: tuple[str, str, str, str] = ("VALID",) * 4
    degrade: tuple[str, str, str, str] = ("NONE",) * 4
    ramp: tuple[bool, bool, bool, bool] = (False,) * 4
    freshness_latest: int = 0
    tester_lockout: bool = False
    key_missing: bool = False


def _index(table: tuple[str, ...], name: str, what: str) -> int:
    if name not in table:
        raise CanContractError(f"{what}: {name!r} is not one of {', '.join(table)}")
    return table.index(name)


def _name(table: tuple[str, ...], raw: int) -> str:
    return table[raw] if 0 <= raw < len(table) else f"UNDEFINED_{raw}"


def encode_ecu_status(
    mode: Mode,
    corner_fault: Sequence[bool],
    force_saturated: Sequence[bool],
    cycle_counter: int,
    counter: int,
    *,
    masquerade: bool = False,
    development_key: bool = False,
    mode_reason: str = "POWER_ON",
    adaptation_reset: bool = False,
    tester_verdict: str = "NONE",
    e2e_status: Sequence[str] = ("VALID",) * 4,
    degrade: Sequence[str] = ("NONE",) * 4,
    ramp: Sequence[bool] = (False,) * 4,
    freshness_latest: int = 0,
    tester_lockout: bool = False,
    key_missing: bool = False,
    dbc_path: str | Path | None = None,
) -> EncodedFrame:
    """The EcuStatus frame (cycle_counter: control steps since start, 0..2^32-1); fields as :class:`EcuStatus`."""
    if not isinstance(cycle_counter, int) or not 0 <= cycle_counter < 1 << 32:
        raise CanContractError(f"cycle_counter {cycle_counter!r} is not an int in 0..2^32-1")
    if not isinstance(freshness_latest, int) or not 0 <= freshness_latest < 1 << 24:
        raise CanContractError(f"freshness_latest {freshness_latest!r} is not an int in 0..2^24-1")
    values: dict[str, float] = {
        "Mode": _mode(mode, "mode").value, "CycleCounter": cycle_counter,
        "Masquerade": _flag(masquerade, "masquerade"), "DevelopmentKey": _flag(development_key, "development_key"),
        "ModeReason": _index(MODE_REASONS, mode_reason, "mode_reason"),
        "AdaptationReset": _flag(adaptation_reset, "adaptation_reset"),
        "TesterVerdict": _index(TESTER_VERDICTS, tester_verdict, "tester_verdict"),
        "FreshnessLatest": freshness_latest, "TesterLockout": _flag(tester_lockout, "tester_lockout"),
        "KeyMissing": _flag(key_missing, "key_missing"),
    }  # fmt: skip
    rows = zip(CORNERS, _four(corner_fault, "corner_fault"), _four(force_saturated, "force_saturated"),
               _four(e2e_status, "e2e_status"), _four(degrade, "degrade"), _four(ramp, "ramp"),
               strict=True)  # fmt: skip
    for c, fault, sat, e2e, why, on_ramp in rows:
        values[f"CornerFault{c}"] = _flag(fault, f"corner_fault {c}")
        values[f"ForceSat{c}"] = _flag(sat, f"force_saturated {c}")
        values[f"E2eStatus{c}"] = _index(E2E_STATUSES, e2e, f"e2e_status {c}")
        values[f"Degrade{c}"] = _index(DEGRADE_REASONS, why, f"degrade {c}")
        values[f"Ramp{c}"] = _flag(on_ramp, f"ramp {c}")
    return encode_frame(STATUS_MESSAGE, values, counter, dbc_path=dbc_path)


def decode_ecu_status(data: bytes | bytearray, *, dbc_path: str | Path | None = None) -> EcuStatus:
    """Decode an EcuStatus payload."""
    f = decode_frame(STATUS_MESSAGE, data, dbc_path=dbc_path)
    r = f.raw
    raw_mode = r["Mode"]
    mode: Mode | int = Mode(raw_mode) if raw_mode in Mode._value2member_map_ else raw_mode
    return EcuStatus(
        mode,
        tuple(bool(r[f"CornerFault{c}"]) for c in CORNERS),  # type: ignore[arg-type]
        tuple(bool(r[f"ForceSat{c}"]) for c in CORNERS),  # type: ignore[arg-type]
        r["CycleCounter"], f.counter, f.crc_ok,
        masquerade=bool(r["Masquerade"]), development_key=bool(r["DevelopmentKey"]),
        mode_reason=_name(MODE_REASONS, r["ModeReason"]), adaptation_reset=bool(r["AdaptationReset"]),
        tester_verdict=_name(TESTER_VERDICTS, r["TesterVerdict"]),
        e2e_status=tuple(_name(E2E_STATUSES, r[f"E2eStatus{c}"]) for c in CORNERS),  # type: ignore[arg-type]
        degrade=tuple(_name(DEGRADE_REASONS, r[f"Degrade{c}"]) for c in CORNERS),  # type: ignore[arg-type]
        ramp=tuple(bool(r[f"Ramp{c}"]) for c in CORNERS),  # type: ignore[arg-type]
        freshness_latest=r["FreshnessLatest"], tester_lockout=bool(r["TesterLockout"]),
        key_missing=bool(r["KeyMissing"]),
    )  # fmt: skip


@dataclass(frozen=True)
class CornerEstimates:
    """Per-corner adaptation estimates (EcuRhoHat: rho_hat; EcuRhoHatD: rho_hat_d in N)."""

    values: tuple[float, float, float, float]
    counter: int
    crc_ok: bool
    out_of_range: tuple[str, ...] = ()


def _estimates_signals(message_name: str) -> tuple[str, ...]:
    prefix = "RhoHatD" if message_name == RHO_HAT_D_MESSAGE else "RhoHat"
    return tuple(f"{prefix}{c}" for c in CORNERS)


def encode_rho_hat(
    rho_hat: Sequence[float], counter: int, *, d: bool = False, dbc_path: str | Path | None = None
) -> EncodedFrame:
    """EcuRhoHat (``d=False``: rho_hat, factor 0.005) or EcuRhoHatD (``d=True``: rho_hat_d, 0.01 N)."""
    name = RHO_HAT_D_MESSAGE if d else RHO_HAT_MESSAGE
    values = dict(zip(_estimates_signals(name), _four(rho_hat, "rho_hat"), strict=True))
    return encode_frame(name, values, counter, dbc_path=dbc_path)


def decode_rho_hat(
    data: bytes | bytearray, *, d: bool = False, dbc_path: str | Path | None = None
) -> CornerEstimates:
    """Decode EcuRhoHat (``d=False``) or EcuRhoHatD (``d=True``)."""
    name = RHO_HAT_D_MESSAGE if d else RHO_HAT_MESSAGE
    f = decode_frame(name, data, dbc_path=dbc_path)
    values = tuple(f.physical[s] for s in _estimates_signals(name))
    return CornerEstimates(values, f.counter, f.crc_ok, f.out_of_range)  # type: ignore[arg-type]


def tester_secoc_bits(*, dbc_path: str | Path | None = None) -> tuple[int, int]:
    """(MAC bits, freshness bits) of TesterCmd: the lengths of its Mac and Freshness signals in the DBC."""
    p = _message(TESTER_MESSAGE, dbc_path)
    return p.signals["Mac"].signal.length, p.signals["Freshness"].signal.length


@dataclass(frozen=True)
class TesterCommand:
    """TesterCmd: requested mode (None = keep), adaptation reset, and the SecOC fields as received."""

    mode: Mode | None
    reset_adaptation: bool
    counter: int
    crc_ok: bool
    freshness: int = 0  # the truncated freshness field
    tag: bytes = b""  # the truncated MAC, most significant byte first


def encode_tester_command(
    mode: Mode | None,
    reset_adaptation: bool,
    counter: int,
    freshness: int,
    *,
    key: bytes = secoc.DEVELOPMENT_KEY,
    dbc_path: str | Path | None = None,
) -> EncodedFrame:
    """The authenticated TesterCmd frame; ``mode=None`` sends KEEP (mode unchanged).

    ``freshness`` is the full 64-bit value (its low bits go into the frame); the MAC is AES-CMAC under
    ``key`` over data ID 0x200, payload bytes 1..7 and the freshness (docs/security.md), and the CRC,
    computed last, covers all 16 bytes.
    """
    mac_bits, fv_bits = tester_secoc_bits(dbc_path=dbc_path)
    if not isinstance(freshness, int) or isinstance(freshness, bool) or not 0 <= freshness <= secoc.FRESHNESS_MAX:
        raise CanContractError(f"freshness {freshness!r} is not an int in 0..2^64-1")
    values: dict[str, float] = {
        "ModeRequest": MODE_REQUEST_KEEP if mode is None else _mode(mode, "mode").value,
        "ResetAdaptation": _flag(reset_adaptation, "reset_adaptation"),
        "Freshness": freshness & ((1 << fv_bits) - 1),
        "Mac": 0,
    }
    unsigned = encode_frame(TESTER_MESSAGE, values, counter, dbc_path=dbc_path)
    full = secoc.mac(key, secoc.data_id(unsigned.arbitration_id), unsigned.data[TESTER_AUTH_PAYLOAD], freshness)
    values["Mac"] = int.from_bytes(secoc.truncated_tag(full, mac_bits), "little")
    return encode_frame(TESTER_MESSAGE, values, counter, dbc_path=dbc_path)


def decode_tester_command(data: bytes | bytearray, *, dbc_path: str | Path | None = None) -> TesterCommand:
    """Decode a TesterCmd payload (the MAC is not verified here: that takes the key, see :mod:`frac.secoc`)."""
    f = decode_frame(TESTER_MESSAGE, data, dbc_path=dbc_path)
    mac_bits, _ = tester_secoc_bits(dbc_path=dbc_path)
    raw_mode = f.raw["ModeRequest"]
    mode = None if raw_mode == MODE_REQUEST_KEEP else Mode(raw_mode)
    tag = f.raw["Mac"].to_bytes((mac_bits + 7) // 8, "little")
    return TesterCommand(mode, bool(f.raw["ResetAdaptation"]), f.counter, f.crc_ok, f.raw["Freshness"], tag)


def encode_test_clock(time_us: int, counter: int, *, dbc_path: str | Path | None = None) -> EncodedFrame:
    """TEST ONLY: the TestClock frame that runs one control step of a virtual-clock ECU at ``time_us`` (mod 2^32)."""
    if not isinstance(time_us, int) or isinstance(time_us, bool) or time_us < 0:
        raise CanContractError(f"time_us {time_us!r} is not an int >= 0")
    return encode_frame(TEST_CLOCK_MESSAGE, {"TimeUs": time_us & 0xFFFFFFFF}, counter, dbc_path=dbc_path)


def decode_test_clock(data: bytes | bytearray, *, dbc_path: str | Path | None = None) -> tuple[int, bool]:
    """(TimeUs, crc_ok) of a TestClock payload."""
    f = decode_frame(TEST_CLOCK_MESSAGE, data, dbc_path=dbc_path)
    return f.raw["TimeUs"], f.crc_ok
