"""The in-process ECU as a node on a python-can bus: the default ECU of ``frac hil``.

:class:`InProcessEcuNode` is the small bus adapter around :class:`~frac.sil.ecu.InProcessEcu` (the C
application of ``frac-ecu`` in this process). Two ways to run it, like ``frac-ecu``:

* lockstep (``service()``, pumped by the plant node): a TEST bench on a virtual clock, the twin of
  ``frac-ecu --test-virtual-clock`` (:class:`~frac.hil.virtual_clock.VirtualClockPort`): every
  pending frame the ``frac-ecu`` port would accept goes to the application stamped with the
  virtual clock, each TestClock frame runs one control step, and what the application transmits
  goes back on the same bus. Synchronous and deterministic.
* real time (``start_thread()``): the production arrangement, the ECU's own periodic tick on the
  wall clock in a thread; frames are stamped with the wall clock when they arrive.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import can

from frac.hil.errors import EcuError
from frac.hil.frames import ecu_port_accepts
from frac.hil.virtual_clock import VirtualClockPort
from frac.sil.ecu import InProcessEcu


class InProcessEcuNode:
    """:class:`~frac.sil.ecu.InProcessEcu` as a node on a python-can bus (the default ECU of ``frac hil``).

    Frames the ``frac-ecu`` port would filter out (other IDs, 29-bit) never reach the application.
    While ``killed`` the node reads and discards every frame and sends nothing (a dead ECU);
    ``restart()`` powers it on again (clock back to 0).
    """

    synchronous = True  # when pumped with service(): its answers are on the bus when service() returns
    name = "in-process"

    def __init__(self, bus: can.BusABC, ecu: InProcessEcu) -> None:
        self.bus = bus
        self.ecu = ecu
        self.port = VirtualClockPort(ecu)
        self.killed = False
        self.frames_in = 0
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread_error: BaseException | None = None

    @property
    def frames_filtered(self) -> int:
        return self.port.filtered

    def _send_answers(self) -> None:
        for out in self.ecu.pop_tx():
            self.bus.send(out)

    def _handle(self, msg: can.Message) -> None:
        self.frames_in += 1
        if self.killed:
            return
        if self.port.feed(msg):
            self._send_answers()

    def service(self) -> None:
        """Process every frame waiting on the bus (returns when the queue is empty)."""
        with self._lock:
            while (msg := self.bus.recv(0.0)) is not None:
                self._handle(msg)

    def start_thread(self, period_s: float, clock_us: Callable[[], int] | None = None) -> None:
        """Serve the bus from a thread until :meth:`stop_thread`: the ECU's own tick every ``period_s`` of the
        wall clock (real-time runs); ``clock_us`` gives the ECU's microseconds (default: from now)."""
        self.synchronous = False
        self._stop.clear()
        now_us = clock_us or wall_clock_us()

        def loop() -> None:
            try:
                next_tick = time.perf_counter() + period_s
                while not self._stop.is_set():
                    msg = self.bus.recv(max(0.0, next_tick - time.perf_counter()))
                    with self._lock:
                        if msg is not None:
                            self.frames_in += 1
                            if not self.killed and ecu_port_accepts(msg):
                                self.ecu.on_frame(msg, now_us())
                            elif not ecu_port_accepts(msg):
                                self.port.filtered += 1
                        if time.perf_counter() >= next_tick:
                            next_tick += period_s
                            if not self.killed:
                                self.ecu.tick(now_us())
                                self._send_answers()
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
            self.port.restart()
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
