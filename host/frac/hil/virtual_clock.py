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
"""

from __future__ import annotations

import can

from frac import can_contract as cc
from frac.hil.frames import TEST_CLOCK_ID, ecu_port_accepts
from frac.sil.ecu import InProcessEcu

_TEST_CLOCK_LENGTH = cc.load_database().get_message_by_frame_id(TEST_CLOCK_ID).length


def is_test_clock(msg: can.Message) -> bool:
    """True for a frame on the TestClock ID (standard, data, not an error frame)."""
    return (msg.arbitration_id == TEST_CLOCK_ID and not msg.is_extended_id and not msg.is_error_frame
            and not msg.is_remote_frame)  # fmt: skip


class VirtualClockPort:
    """An :class:`~frac.sil.ecu.InProcessEcu` whose control step runs on TestClock frames."""

    def __init__(self, ecu: InProcessEcu) -> None:
        self.ecu = ecu
        self.now_us = 0
        self.steps = 0
        self.bad_clock_frames = 0
        self.filtered = 0

    def restart(self) -> None:
        """Power-on: the application re-initialised, the clock back to 0."""
        self.ecu.restart()
        self.now_us = 0

    def feed(self, msg: can.Message) -> bool:
        """Hand one bus frame to the ECU as frac-ecu --test-virtual-clock would; True if it ran a control step."""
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
            self.ecu.tick(time_us)
            self.steps += 1
            return True
        if not ecu_port_accepts(msg):
            self.filtered += 1
            return False
        self.ecu.on_frame(msg, self.now_us)
        return False
