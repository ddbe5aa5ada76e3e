"""The ECU application exports of libfrac_sil.so (firmware/ports/sil/frac_sil_ecu.c): the ECU in this process.

:class:`InProcessEcu` is the C application of ``frac-ecu`` (firmware/src/frac_app.c) behind the
``frac_sil_ecu_*`` entry points: frames in (``on_frame``, with the caller's clock in
microseconds), the control step (``tick``: the port's periodic timer, the ONLY thing that runs a
step), frames out (``pop_tx``: the port's transmit queue), counters, limits and rx IDs by name. It
is the same code and, with ``params=None``, the same calibration as the ``frac-ecu`` binary
(``frac_default_params``), and the same key (the public development key); with a
:class:`~frac.sil.params.ParamsBlock` it runs a user's calibration like the SIL controller.
:mod:`frac.hil.inprocess_ecu` makes it a node on a bus.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import can

from frac.sil.library import CSignatures, SilError, declare_functions, load_library
from frac.sil.params import ParamsBlock

ABI_VERSION = 2
CORNER_STATES = ("INIT", "OK", "FAULT")
#: frac_app_fault_reason = the DBC value table of EcuStatus.Degrade*
FAULT_REASONS = ("NONE", "TIMEOUT", "SENSOR_FAULT", "OUT_OF_RANGE", "BAD_FRAMES", "TOO_FAST", "IMPLAUSIBLE",
                 "STUCK", "NOT_STARTED")
MAX_PAYLOAD = 64

#: the ``flags`` argument of frac_sil_ecu_on_frame / _tx_pop: FRAC_CAN_FLAG_* of firmware/include/frac_port.h
FLAG_FD = 0x01
FLAG_BRS = 0x02
FLAG_ESI = 0x04
FLAG_EXT = 0x08
FLAG_RTR = 0x10
FLAG_ERR = 0x20


class InProcessEcuError(SilError):
    """The in-process ECU cannot be created or refuses its parameters; one line."""


#: each flag bit and the can.Message attribute it stands for
_FLAG_ATTRIBUTES = (
    (FLAG_FD, "is_fd"),
    (FLAG_BRS, "bitrate_switch"),
    (FLAG_ESI, "error_state_indicator"),
    (FLAG_EXT, "is_extended_id"),
    (FLAG_RTR, "is_remote_frame"),
    (FLAG_ERR, "is_error_frame"),
)


def wire_flags(msg: can.Message) -> int:
    """The ``FRAC_CAN_FLAG_*`` bits of a python-can message."""
    return sum(bit for bit, attribute in _FLAG_ATTRIBUTES if getattr(msg, attribute))


def message_from_wire(arbitration_id: int, flags: int, data: bytes, timestamp: float = 0.0) -> can.Message:
    """A python-can message from an ID, ``FRAC_CAN_FLAG_*`` bits and a payload."""
    kinds = {attribute: bool(flags & bit) for bit, attribute in _FLAG_ATTRIBUTES}
    return can.Message(timestamp=timestamp, arbitration_id=arbitration_id, data=data, **kinds)

_P = ctypes.c_void_p
_U32 = ctypes.c_uint32

_ECU_SIGNATURES: CSignatures = {
    "frac_sil_ecu_abi_version": (_U32, []),
    "frac_sil_ecu_size": (ctypes.c_size_t, []),
    "frac_sil_ecu_tx_capacity": (_U32, []),
    "frac_sil_ecu_init": (ctypes.c_bool, [_P, _P, ctypes.c_uint64]),
    "frac_sil_ecu_on_frame": (None, [_P, _U32, _U32, ctypes.c_char_p, _U32, _U32]),
    "frac_sil_ecu_poll": (None, [_P, _U32]),
    "frac_sil_ecu_tick": (ctypes.c_bool, [_P, _U32]),
    "frac_sil_ecu_tx_pending": (_U32, [_P]),
    "frac_sil_ecu_tx_pop": (ctypes.c_int32, [_P, _P, _P, _P]),
    "frac_sil_ecu_tx_overflow": (_U32, [_P]),
    "frac_sil_ecu_counter_count": (_U32, []),
    "frac_sil_ecu_counter_name": (ctypes.c_char_p, [_U32]),
    "frac_sil_ecu_counter_value": (_U32, [_P, _U32]),
    "frac_sil_ecu_counter_is_rejection": (_U32, [_U32]),
    "frac_sil_ecu_constant_count": (_U32, []),
    "frac_sil_ecu_constant_name": (ctypes.c_char_p, [_U32]),
    "frac_sil_ecu_constant_value": (ctypes.c_int64, [_U32]),
    "frac_sil_ecu_rx_id": (_U32, [_U32]),
    "frac_sil_ecu_corner_state": (_U32, [_P, _U32]),
    "frac_sil_ecu_corner_reason": (_U32, [_P, _U32]),
    "frac_sil_ecu_corner_force": (ctypes.c_int32, [_P, _U32]),
    "frac_sil_ecu_cycle_counter": (_U32, [_P]),
    "frac_sil_ecu_mode": (_U32, [_P]),
    "frac_sil_ecu_tester_freshness": (ctypes.c_uint64, [_P]),
}


class InProcessEcu:
    """One ECU application instance in this process; ``restored_freshness``: the TesterCmd freshness reservation
    the ECU restarts from (0: a fresh key; as a bench without NVM)."""

    def __init__(
        self, params: ParamsBlock | None = None, library: Path | None = None, restored_freshness: int = 0
    ) -> None:
        if not isinstance(restored_freshness, int) or not 0 <= restored_freshness < 1 << 64:
            raise InProcessEcuError(f"restored_freshness {restored_freshness!r} is not an int in 0..2^64-1")
        lib = load_library(library)
        self._c = lib.cdll
        declare_functions(
            self._c, _ECU_SIGNATURES,
            lambda name: InProcessEcuError(f"the SIL library does not export {name}() (frac_sil_ecu.c); rebuild it"),
        )  # fmt: skip
        version = int(self._c.frac_sil_ecu_abi_version())
        if version != ABI_VERSION:
            raise InProcessEcuError(
                f"{lib.path.name}: frac_sil_ecu ABI version {version}, the harness expects {ABI_VERSION}"
            )
        size = int(self._c.frac_sil_ecu_size())
        self._mem = (ctypes.c_uint64 * ((size + 7) // 8))()
        self._ptr = ctypes.addressof(self._mem)
        self._params = params  # the C struct keeps a pointer: keep the block alive
        self.restored_freshness = restored_freshness
        self._id = _U32()
        self._flags = _U32()
        self._data = (ctypes.c_uint8 * MAX_PAYLOAD)()
        self._pop_args = (self._ptr, ctypes.byref(self._id), ctypes.byref(self._flags), self._data)
        n_counters = self._c.frac_sil_ecu_counter_count()
        self.counter_names = tuple(self._c.frac_sil_ecu_counter_name(i).decode("ascii") for i in range(n_counters))
        #: the counters of rejected frames: each frame is in exactly one of them, or in rx_accepted
        self.rejection_counters = tuple(
            name for i, name in enumerate(self.counter_names) if self._c.frac_sil_ecu_counter_is_rejection(i)
        )
        #: the application's documented limits (FRAC_APP_*, FRAC_OUTPUT_*) by C name
        self.constants = {
            self._c.frac_sil_ecu_constant_name(i).decode("ascii"): int(self._c.frac_sil_ecu_constant_value(i))
            for i in range(self._c.frac_sil_ecu_constant_count())
        }
        #: the IDs of the application's rx table (what frac-ecu's kernel filter passes)
        self.rx_ids = tuple(int(self._c.frac_sil_ecu_rx_id(i)) for i in range(self.constants["FRAC_APP_RX_MESSAGES"]))
        self.restarts = 0
        self.restart(first=True)

    def restart(self, first: bool = False) -> None:
        """Power-on: empty queue, application initialised (corners INIT, law FUZZY, counters 0)."""
        params = self._params.address if self._params is not None else None
        if not self._c.frac_sil_ecu_init(self._ptr, params, self.restored_freshness):
            raise InProcessEcuError("the ECU application refused its parameters (frac_app_init returned false)")
        if not first:
            self.restarts += 1

    def on_frame(self, msg: can.Message, now_us: int) -> None:
        """Hand one received frame to the application at time ``now_us`` (µs, taken modulo 2^32)."""
        data = bytes(msg.data)
        self._c.frac_sil_ecu_on_frame(
            self._ptr, msg.arbitration_id, wire_flags(msg), data, len(data), now_us & 0xFFFFFFFF
        )

    def poll(self, now_us: int) -> None:
        self._c.frac_sil_ecu_poll(self._ptr, now_us & 0xFFFFFFFF)

    def tick(self, now_us: int) -> bool:
        """The port's periodic timer: one control step at ``now_us`` with the newest accepted samples."""
        return bool(self._c.frac_sil_ecu_tick(self._ptr, now_us & 0xFFFFFFFF))

    def pop_tx(self, timestamp: float = 0.0) -> list[can.Message]:
        """Every frame the application transmitted since the last call, oldest first."""
        out = []
        pop = self._c.frac_sil_ecu_tx_pop
        while (n := pop(*self._pop_args)) >= 0:
            out.append(message_from_wire(self._id.value, self._flags.value, bytes(self._data[:n]), timestamp))
        return out

    def counters(self) -> dict[str, int]:
        """Every ``frac_app_counters`` field by name, plus ``cycle_counter``, ``tx_overflow``, ``restarts``."""
        value = self._c.frac_sil_ecu_counter_value
        out = {name: int(value(self._ptr, i)) for i, name in enumerate(self.counter_names)}
        out["cycle_counter"] = self.cycle_counter
        out["tx_overflow"] = int(self._c.frac_sil_ecu_tx_overflow(self._ptr))
        out["restarts"] = self.restarts
        return out

    def corner_states(self) -> tuple[str, str, str, str]:
        """Health of the four corners: ``INIT``, ``OK`` or ``FAULT``."""
        return tuple(CORNER_STATES[self._c.frac_sil_ecu_corner_state(self._ptr, i)] for i in range(4))  # type: ignore[return-value]

    def corner_reasons(self) -> tuple[str, str, str, str]:
        """The last fault reason of each corner (kept after a recovery): a name of :data:`FAULT_REASONS`."""
        return tuple(FAULT_REASONS[self._c.frac_sil_ecu_corner_reason(self._ptr, i)] for i in range(4))  # type: ignore[return-value]

    def corner_forces(self) -> tuple[int, int, int, int]:
        """The forces last commanded (after the output stage), N."""
        return tuple(int(self._c.frac_sil_ecu_corner_force(self._ptr, i)) for i in range(4))  # type: ignore[return-value]

    @property
    def tester_freshness(self) -> int:
        """Freshness value of the last accepted TesterCmd."""
        return int(self._c.frac_sil_ecu_tester_freshness(self._ptr))

    @property
    def cycle_counter(self) -> int:
        return int(self._c.frac_sil_ecu_cycle_counter(self._ptr))

    @property
    def mode(self) -> int:
        return int(self._c.frac_sil_ecu_mode(self._ptr))
