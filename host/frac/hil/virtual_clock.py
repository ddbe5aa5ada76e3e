"""TEST ONLY: the virtual clock of a lockstep HIL bench, the harness's twin of ``frac-ecu --test-virtual-clock``.

On a vehicle the ECU's control step runs from its own periodic timer (docs/ecu.md, "Time base"). A
lockstep bench must be deterministic at any simulation speed, so its ECU runs on a VIRTUAL clock
that the harness advances: the plant node sends one ``TestClock`` frame per control cycle, after
the cycle's sensor frames, and the ECU port

* runs one control step (``frac_app_tick``) at the frame's ``TimeUs`` and sets its clock to it;
* stamps every other frame with the clock's value, i.e. the time of the previous step (0 after a
  (re)start), so a fresh sample is one period old at the step that uses it: the worst phase of a
  real ECU whose frame arrived just after its previous tick.

The plant node's cycle ``k`` (sensors sampled at ``k·T``) ends with TestClock ``(k+1)·T``: its
frames are stamped ``k·T`` and the step that uses them runs at ``(k+1)·T``.

:class:`VirtualClockPort` is that port around an in-process ECU (the harness's in-process ECU and
the reference ECU that mirrors ``frac-ecu``); ``frac-ecu --test-virtual-clock``
(firmware/ports/linux/frac_ecu_main.c) does the same in C, so both see the same frames at the same
times. Frames ``frac-ecu``'s kernel filter would drop never reach the application; a TestClock
frame with a bad CRC or layout is ignored and counted (``bad_clock_frames``).

With an XCP slave (:class:`~frac.sil.xcp.InProcessXcp`, docs/xcp.md section 11) the port is the XCP
port's receive path: XCP request frames go to the binding (never to the application's rx checks),
every other accepted frame and each step through the slave, so a step is one DAQ event.
"""

from __future__ import annotations

import can

from frac import can_contract as cc
from frac.hil.frames import TEST_CLOCK_ID, ecu_port_accepts
from frac.sil.ecu import InProcessEcu
from frac.sil.xcp import InProcessXcp
from frac.xcp.frames import is_xcp_request

_TEST_CLOCK_LENGTH = cc.load_database().get_message_by_frame_id(TEST_CLOCK_ID).length


def is_test_clock(msg: can.Message) -> bool:
    """True for a frame on the TestClock ID (standard, data, not an error frame)."""
    return (msg.arbitration_id == TEST_CLOCK_ID and not msg.is_extended_id and not msg.is_error_frame
            and not msg.is_remote_frame)  # fmt: skip


class VirtualClockPort:
    """An :class:`~frac.sil.ecu.InProcessEcu` whose control step runs on TestClock frames."""

    def __init__(self, ecu: InProcessEcu, xcp: InProcessXcp | None = None) -> None:
        self.ecu = ecu
        self.xcp = xcp  # the ECU's XCP slave, None: no XCP on this ECU
        self.now_us = 0
        self.steps = 0
        self.bad_clock_frames = 0
        self.filtered = 0

    def restart(self) -> None:
        """Power-on: the application re-initialised, the clock back to 0."""
        self.ecu.restart()
        if self.xcp is not None:
            self.xcp.attach()
        self.now_us = 0

    def step(self, now_us: int) -> None:
        """One control step at ``now_us`` (through the XCP slave if there is one: its DAQ event)."""
        if self.xcp is not None:
            self.xcp.tick(now_us)
        else:
            self.ecu.tick(now_us)

    def deliver(self, msg: can.Message, now_us: int) -> None:
        """One non-clock frame, stamped ``now_us``, through the port's filter (XCP requests to the slave)."""
        if self.xcp is not None and is_xcp_request(msg):
            self.xcp.on_frame(msg, now_us)  # the binding's: the application never sees an XCP frame
            return
        if not ecu_port_accepts(msg):
            self.filtered += 1
            return
        if self.xcp is not None:
            self.xcp.on_frame(msg, now_us)
        else:
            self.ecu.on_frame(msg, now_us)

    def feed(self, msg: can.Message, now_us: int | None = None) -> bool:
        """Hand one bus frame to the ECU as frac-ecu --test-virtual-clock would; True if it ran a control step.

        ``now_us`` stamps a non-clock frame instead of the virtual clock (an XCP session served from a
        thread on the wall clock, no car)."""
        if is_test_clock(msg):
            data = bytes(msg.data)
            if len(data) != _TEST_CLOCK_LENGTH or not msg.is_fd:
                self.bad_clock_frames += 1
                return False
            time_us, crc_ok = cc.decode_test_clock(data)
            if not crc_ok:
                self.bad_clock_frames += 1
                return False
            self.now_us = time_us
            self.step(time_us)
            self.steps += 1
            return True
        self.deliver(msg, self.now_us if now_us is None else now_us)
        return False
