"""The in-process ECU as a node on a python-can bus: the default ECU of ``frac hil``.

:class:`InProcessEcuNode` is the small bus adapter around :class:`~frac.sil.ecu.InProcessEcu` (the C
application of ``frac-ecu`` in this process): ``service()`` hands every pending frame the
``frac-ecu`` port would accept to the application and sends what it transmits back on the same
bus. Pumped by the plant node (lockstep) this is synchronous and deterministic; ``start_thread()``
runs the same loop in a thread on the wall clock (real-time runs).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import can

from frac.hil.errors import EcuError
from frac.hil.frames import ecu_port_accepts
from frac.sil.ecu import InProcessEcu
from frac.sil.xcp import InProcessXcp
from frac.xcp.frames import is_xcp_request


class InProcessEcuNode:
    """:class:`~frac.sil.ecu.InProcessEcu` as a node on a python-can bus (the default ECU of ``frac hil``).

    ``clock_us()`` gives the ECU's time (the plant node passes simulated time). Frames the
    ``frac-ecu`` port would filter out (other IDs, 29-bit) never reach the application. While
    ``killed`` the node reads and discards every frame and sends nothing (a dead ECU);
    ``restart()`` powers it on again.
    """

    synchronous = True  # when pumped with service(): its answers are on the bus when service() returns
    name = "in-process"

    def __init__(
        self, bus: can.BusABC, ecu: InProcessEcu, clock_us: Callable[[], int], xcp: InProcessXcp | None = None
    ) -> None:
        self.bus = bus
        self.ecu = ecu
        self.xcp = xcp  # the ECU's XCP slave (docs/xcp.md section 11), None: no XCP on this ECU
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
        if self.xcp is not None:
            if not (ecu_port_accepts(msg) or is_xcp_request(msg)):
                self.frames_filtered += 1
                return
            self.xcp.on_frame(msg, self.clock_us())
            for out in self.ecu.pop_tx() + self.xcp.pop_tx():
                self.bus.send(out)
            self.xcp.service_store()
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

        self._thread = threading.Thread(target=loop, name="frac-inprocess-ecu", daemon=True)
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
            raise EcuError(f"in-process ECU thread failed {where}: {self._thread_error}")

    def kill(self) -> None:
        with self._lock:
            self.killed = True

    def restart(self) -> None:
        with self._lock:
            self.ecu.restart()
            if self.xcp is not None:
                self.xcp.attach()
            self.killed = False

    def wait_ready(self, timeout_s: float = 0.0) -> None:
        """Nothing to wait for: the application is initialised in the constructor."""

    def close(self) -> dict[str, int]:
        """Stop serving; the application's counters."""
        self.stop_thread()
        return self.ecu.counters()


def wall_clock_us(start: float | None = None) -> Callable[[], int]:
    """A microsecond clock from ``time.perf_counter`` (for real-time runs of the in-process ECU)."""
    t0 = time.perf_counter() if start is None else start
    return lambda: int((time.perf_counter() - t0) * 1e6)
