"""The ECU application running IN this process: libfrac_sil.so's ``frac_sil_ecu_*`` entry points.

:class:`SilEcu` is the C application of ``frac-ecu`` (firmware/src/frac_app.c) behind the
entry points of firmware/src/frac_sil_app.c: frames in (``on_frame``, with the caller's clock
in microseconds), frames out (``pop_tx``: the port's transmit queue), counters by name. It is
the same code and, with ``params=None``, the same calibration as the ``frac-ecu`` binary
(``frac_default_params``); with a :class:`~frac.firmware.ParamsBlock` it runs a user's
calibration like the SIL controller.

:class:`EmbeddedEcu` is the small bus adapter that makes it a node on a python-can bus:
``service()`` hands every pending frame the ``frac-ecu`` port would accept to the application
and sends what it transmits back on the same bus. Pumped by the plant node (lockstep) this is
synchronous and deterministic; ``start_thread()`` runs the same loop in a thread on the wall
clock (real-time runs).

The library is found and built by :mod:`frac.firmware` (``$FRAC_SIL_LIBRARY`` or build/sil).
"""

from __future__ import annotations

import ctypes
import threading
import time
from collections.abc import Callable
from pathlib import Path

import can

from frac.firmware import FirmwareError, ParamsBlock, declare_functions, load_library
from frac.hil.errors import EcuError
from frac.hil.frames import ecu_port_accepts, message_from_wire, wire_flags

ABI_VERSION = 1
TRIGGERS = {"lockstep": 0, "timer": 1}
CORNER_STATES = ("INIT", "OK", "FAULT")
MAX_PAYLOAD = 64

_P = ctypes.c_void_p
_U32 = ctypes.c_uint32


def _declare(cdll: ctypes.CDLL) -> None:
    sig: dict[str, tuple[object, list[object]]] = {
        "frac_sil_ecu_abi_version": (_U32, []),
        "frac_sil_ecu_size": (ctypes.c_size_t, []),
        "frac_sil_ecu_tx_capacity": (_U32, []),
        "frac_sil_ecu_init": (ctypes.c_bool, [_P, _P, _U32]),
        "frac_sil_ecu_on_frame": (None, [_P, _U32, _U32, ctypes.c_char_p, _U32, _U32]),
        "frac_sil_ecu_poll": (None, [_P, _U32]),
        "frac_sil_ecu_tick": (ctypes.c_bool, [_P, _U32]),
        "frac_sil_ecu_tx_pending": (_U32, [_P]),
        "frac_sil_ecu_tx_pop": (ctypes.c_int32, [_P, _P, _P, _P]),
        "frac_sil_ecu_tx_overflow": (_U32, [_P]),
        "frac_sil_ecu_counter_count": (_U32, []),
        "frac_sil_ecu_counter_name": (ctypes.c_char_p, [_U32]),
        "frac_sil_ecu_counter_value": (_U32, [_P, _U32]),
        "frac_sil_ecu_corner_state": (_U32, [_P, _U32]),
        "frac_sil_ecu_cycle_counter": (_U32, [_P]),
        "frac_sil_ecu_mode": (_U32, [_P]),
    }
    declare_functions(
        cdll, sig, lambda name: EcuError(f"the SIL library does not export {name}() (frac_sil_app.c); rebuild it")
    )


class SilEcu:
    """One ECU application instance in this process (lockstep or timer trigger)."""

    def __init__(
        self, params: ParamsBlock | None = None, trigger: str = "lockstep", library: Path | None = None
    ) -> None:
        if trigger not in TRIGGERS:
            raise EcuError(f"unknown ECU trigger {trigger!r}; choose one of {', '.join(TRIGGERS)}")
        try:
            lib = load_library(library)
        except FirmwareError as exc:
            raise EcuError(str(exc)) from None
        self._c = lib.cdll
        _declare(self._c)
        version = int(self._c.frac_sil_ecu_abi_version())
        if version != ABI_VERSION:
            raise EcuError(f"{lib.path.name}: frac_sil_ecu ABI version {version}, the harness expects {ABI_VERSION}")
        size = int(self._c.frac_sil_ecu_size())
        self._mem = (ctypes.c_uint64 * ((size + 7) // 8))()
        self._ptr = ctypes.addressof(self._mem)
        self._params = params  # the C struct keeps a pointer: keep the block alive
        self._trigger = TRIGGERS[trigger]
        self._id = _U32()
        self._flags = _U32()
        self._data = (ctypes.c_uint8 * MAX_PAYLOAD)()
        self._pop_args = (self._ptr, ctypes.byref(self._id), ctypes.byref(self._flags), self._data)
        self.counter_names = tuple(
            self._c.frac_sil_ecu_counter_name(i).decode("ascii") for i in range(self._c.frac_sil_ecu_counter_count())
        )
        self.restarts = 0
        self.restart(first=True)

    def restart(self, first: bool = False) -> None:
        """Power-on: empty queue, application initialised (corners INIT, law FUZZY, counters 0)."""
        params = self._params.address if self._params is not None else None
        if not self._c.frac_sil_ecu_init(self._ptr, params, self._trigger):
            raise EcuError("the ECU application refused its parameters (frac_app_init returned false)")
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
        """Timer trigger: one control step with the latest samples; False in lockstep."""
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

    @property
    def cycle_counter(self) -> int:
        return int(self._c.frac_sil_ecu_cycle_counter(self._ptr))

    @property
    def mode(self) -> int:
        return int(self._c.frac_sil_ecu_mode(self._ptr))


class EmbeddedEcu:
    """:class:`SilEcu` as a node on a python-can bus (the default ECU of ``frac hil``).

    ``clock_us()`` gives the ECU's time (the plant node passes simulated time). Frames the
    ``frac-ecu`` port would filter out (other IDs, 29-bit) never reach the application. While
    ``killed`` the node reads and discards every frame and sends nothing (a dead ECU);
    ``restart()`` powers it on again.
    """

    synchronous = True  # when pumped with service(): its answers are on the bus when service() returns
    name = "embedded"

    def __init__(self, bus: can.BusABC, ecu: SilEcu, clock_us: Callable[[], int]) -> None:
        self.bus = bus
        self.ecu = ecu
        self.clock_us = clock_us
        self.killed = False
        self.frames_in = 0
        self.frames_filtered = 0
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread_error: BaseException | None = None

    def _handle(self, msg: can.Message) -> None:
        self.frames_in += 1
        if self.killed:
            return
        if not ecu_port_accepts(msg):
            self.frames_filtered += 1
            return
        self.ecu.on_frame(msg, self.clock_us())
        for out in self.ecu.pop_tx():
            self.bus.send(out)

    def service(self) -> None:
        """Process every frame waiting on the bus (returns when the queue is empty)."""
        with self._lock:
            while (msg := self.bus.recv(0.0)) is not None:
                self._handle(msg)

    def start_thread(self, poll_s: float = 0.02) -> None:
        """Serve the bus from a background thread until :meth:`stop_thread` (real-time runs)."""
        self.synchronous = False
        self._stop.clear()

        def loop() -> None:
            try:
                while not self._stop.is_set():
                    msg = self.bus.recv(poll_s)
                    if msg is not None:
                        with self._lock:
                            self._handle(msg)
            except BaseException as exc:  # reported by check()
                self._thread_error = exc

        self._thread = threading.Thread(target=loop, name="frac-embedded-ecu", daemon=True)
        self._thread.start()

    def stop_thread(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=2.0)
            self._thread = None
        self.synchronous = True

    def check(self, where: str) -> None:
        """Raise :class:`EcuError` if the serving thread died."""
        if self._thread_error is not None:
            raise EcuError(f"embedded ECU thread failed {where}: {self._thread_error}")

    def kill(self) -> None:
        with self._lock:
            self.killed = True

    def restart(self) -> None:
        with self._lock:
            self.ecu.restart()
            self.killed = False

    def wait_ready(self, timeout_s: float = 0.0) -> None:
        """Nothing to wait for: the application is initialised in the constructor."""

    def close(self) -> dict[str, int]:
        """Stop serving; the application's counters."""
        self.stop_thread()
        return self.ecu.counters()


def wall_clock_us(start: float | None = None) -> Callable[[], int]:
    """A microsecond clock from ``time.perf_counter`` (for real-time runs of the embedded ECU)."""
    t0 = time.perf_counter() if start is None else start
    return lambda: int((time.perf_counter() - t0) * 1e6)
