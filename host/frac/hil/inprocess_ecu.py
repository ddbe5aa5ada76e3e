"""The in-process ECU as a node on a python-can bus: the default ECU of ``frac hil``.

:class:`InProcessEcuNode` is the small bus adapter around :class:`~frac.sil.ecu.InProcessEcu` (the C
application of ``frac-ecu`` in this process). Two ways to run it, like ``frac-ecu``:

* lockstep (``service()``, pumped by the plant node): a TEST bench on a virtual clock, the twin of
  ``frac-ecu --test-virtual-clock`` (:class:`~frac.hil.virtual_clock.VirtualClockPort`): every
  pending frame the ``frac-ecu`` port would accept goes to the application stamped with the
  virtual clock, each TestClock frame runs one control step, and what the application transmits
  goes back on the same bus. Synchronous and deterministic.
* real time (``start_thread(period_s)``): the production arrangement, the ECU's own periodic tick on
  the wall clock in a thread; frames are stamped with the wall clock when they arrive.

With an XCP slave (``xcp``, docs/xcp.md section 11) XCP request frames go to the slave, never to the
application, and its responses and DTOs go on the bus after the ECU's frames. ``start_thread()``
without a period only serves frames from a thread (no own tick): an XCP session between lockstep
cycles, or an ECU with no car (``frac xcp --in-process``).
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
from frac.sil.xcp import InProcessXcp


class InProcessEcuNode:
    """:class:`~frac.sil.ecu.InProcessEcu` as a node on a python-can bus (the default ECU of ``frac hil``).

    Frames the ``frac-ecu`` port would filter out (other IDs, 29-bit) never reach the application.
    ``clock_us`` (optional) stamps the frames a serving thread without a period receives; by default
    they carry the virtual clock, like lockstep frames.
    While ``killed`` the node reads and discards every frame and sends nothing (a dead ECU);
    ``restart()`` powers it on again (clock back to 0).
    """

    synchronous = True  # when pumped with service(): its answers are on the bus when service() returns
    name = "in-process"

    def __init__(
        self,
        bus: can.BusABC,
        ecu: InProcessEcu,
        clock_us: Callable[[], int] | None = None,
        xcp: InProcessXcp | None = None,
    ) -> None:
        self.bus = bus
        self.ecu = ecu
        self.clock_us = clock_us
        self.port = VirtualClockPort(ecu, xcp)
        self.killed = False
        self.frames_in = 0
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread_error: BaseException | None = None

    @property
    def frames_filtered(self) -> int:
        return self.port.filtered

    @property
    def xcp(self) -> InProcessXcp | None:
        """The ECU's XCP slave (docs/xcp.md section 11), None: no XCP on this ECU."""
        return self.port.xcp

    @xcp.setter
    def xcp(self, xcp: InProcessXcp | None) -> None:
        self.port.xcp = xcp

    def _send_answers(self) -> None:
        xcp = self.port.xcp
        for out in self.ecu.pop_tx() + (xcp.pop_tx() if xcp is not None else []):
            self.bus.send(out)
        if xcp is not None:
            xcp.service_store()

    def _handle(self, msg: can.Message, now_us: int | None = None) -> None:
        self.frames_in += 1
        if self.killed:
            return
        if self.port.feed(msg, now_us) or self.port.xcp is not None:  # XCP answers between steps too
            self._send_answers()

    def service(self) -> None:
        """Process every frame waiting on the bus (returns when the queue is empty)."""
        with self._lock:
            while (msg := self.bus.recv(0.0)) is not None:
                self._handle(msg)

    def start_thread(
        self, period_s: float | None = None, clock_us: Callable[[], int] | None = None, poll_s: float = 0.02
    ) -> None:
        """Serve the bus from a thread until :meth:`stop_thread`: the ECU's own tick every ``period_s`` of the
        wall clock (real-time runs); ``clock_us`` gives the ECU's microseconds (default: from now).

        Without ``period_s`` the thread only serves frames (waiting up to ``poll_s`` for each), exactly as
        :meth:`service` would: no own tick, TestClock frames still step."""
        self.synchronous = False
        self._stop.clear()
        if period_s is None:
            self._thread = threading.Thread(target=self._serve_loop, args=(poll_s,), name="frac-inprocess-ecu",
                                            daemon=True)  # fmt: skip
            self._thread.start()
            return
        now_us = clock_us or wall_clock_us()

        def loop() -> None:
            try:
                next_tick = time.perf_counter() + period_s
                while not self._stop.is_set():
                    msg = self.bus.recv(max(0.0, next_tick - time.perf_counter()))
                    with self._lock:
                        if msg is not None:
                            self.frames_in += 1
                            if not self.killed:
                                self.port.deliver(msg, now_us())
                                if self.port.xcp is not None:
                                    self._send_answers()
                            elif not ecu_port_accepts(msg):
                                self.port.filtered += 1
                        if time.perf_counter() >= next_tick:
                            next_tick += period_s
                            if not self.killed:
                                self.port.step(now_us())
                                self._send_answers()
            except BaseException as exc:  # reported by check()
                self._thread_error = exc

        self._thread = threading.Thread(target=loop, name="frac-inprocess-ecu", daemon=True)
        self._thread.start()

    def _serve_loop(self, poll_s: float) -> None:
        try:
            while not self._stop.is_set():
                msg = self.bus.recv(poll_s)
                if msg is not None:
                    with self._lock:
                        self._handle(msg, self.clock_us() if self.clock_us is not None else None)
        except BaseException as exc:  # reported by check()
            self._thread_error = exc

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
