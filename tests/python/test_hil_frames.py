"""The HIL harness's frames: IDs from the DBC, malformed-frame handling, status assembly, the ECU port filter.

Encoding itself is frac.can_contract's (tests/python/test_dbc.py, test_codec_vectors.py)."""

from __future__ import annotations

import can
import pytest

from frac import can_contract as cc
from frac.codegen import REPO_ROOT
from frac.crc8 import frame_crc
from frac.hil.frames import (
    ACTUATOR_ID,
    CONTRACT_IDS,
    ECU_RX_IDS,
    SENSOR_IDS,
    TEST_CLOCK_ID,
    TESTER_ID,
    SensorValues,
    StatusAssembler,
    actuator_command,
    ecu_port_accepts,
    sensor_frame,
)
from frac.sil.ecu import message_from_wire, wire_flags


def test_actuator_and_status_decoding_and_malformed_frames() -> None:
    frame = cc.encode_actuator_frame((-4000, -1, 0, 3999), counter=9)
    cmd = actuator_command(frame.to_can_message())
    assert cmd is not None and cmd.forces_n == (-4000.0, -1.0, 0.0, 3999.0) and cmd.counter == 9 and cmd.crc_ok
    broken = bytearray(frame.data)
    broken[3] ^= 1
    bad = actuator_command(can.Message(arbitration_id=0x100, data=bytes(broken), is_fd=True, is_extended_id=False))
    assert bad is not None and not bad.crc_ok
    short = can.Message(arbitration_id=0x100, data=frame.data[:7], is_fd=True, is_extended_id=False)
    assert actuator_command(short) is None
    faults, sats = (True, False, False, True), (False, True, False, False)
    st_frame = cc.encode_ecu_status(cc.Mode.FRAC_CONSTANT_GAINS, faults, sats, 4_000_000_000, 3)
    rho = cc.encode_rho_hat((0.005, 1.0, 24.995, 0.0), 4)
    rho_d = cc.encode_rho_hat((0.01, 0.5, 80.0, 81.91), 5, d=True)
    asm = StatusAssembler()
    for f in (st_frame, rho, rho_d):
        assert asm.feed(f.to_can_message())
    (rec,) = asm.records
    assert (rec.cycle_counter, rec.mode) == (4_000_000_000, 1)
    assert rec.corner_fault == (True, False, False, True) and rec.force_saturated == (False, True, False, False)
    assert rec.rho_hat == pytest.approx((0.005, 1.0, 24.995, 0.0), abs=1e-12)
    assert rec.rho_hat_d_n == pytest.approx((0.01, 0.5, 80.0, 81.91), abs=1e-12)
    assert asm.bad_frames == 0


def test_ids_are_the_dbcs() -> None:
    db = cc.load_database()
    assert {m.name: m.frame_id for m in db.messages} == {
        "ActuatorCmd": ACTUATOR_ID, **{f"Sensor{c}": i for c, i in SENSOR_IDS.items()}, "TesterCmd": TESTER_ID,
        "EcuStatus": 0x300, "EcuRhoHat": 0x301, "EcuRhoHatD": 0x302, "TestClock": TEST_CLOCK_ID,
        "XcpRequest": 0x6F0, "XcpResponse": 0x6F1}  # fmt: skip
    assert {m.frame_id for m in db.messages if m.name not in cc.XCP_MESSAGES} == CONTRACT_IDS
    assert TEST_CLOCK_ID not in ECU_RX_IDS, "a production ECU must never receive the test clock"


def test_every_frame_carries_its_crc_in_byte_0() -> None:
    msg = sensor_frame("RL", SensorValues(0.01, -0.2, 0.3), 11)
    assert msg.data[0] == frame_crc(0x112, msg.data) and msg.data[1] & 0x0F == 11


def test_ecu_port_filter_mirrors_frac_ecu() -> None:
    """frac-ecu installs one exact filter per row of the application's rx table (frac_app_rx_id): the harness's
    filter is that table, read back from the C library; RTR passes, error frames are enabled."""
    src = (REPO_ROOT / "firmware/ports/linux/frac_ecu_main.c").read_text()
    assert "ids[n] = frac_app_rx_id(n)" in src
    from frac.sil.ecu import InProcessEcu

    assert frozenset(InProcessEcu().rx_ids) == ECU_RX_IDS
    passes = {i for i in range(0x800) if ecu_port_accepts(can.Message(arbitration_id=i, is_extended_id=False))}
    assert passes == {0x110, 0x111, 0x112, 0x113, 0x200, 0x100, 0x300, 0x301, 0x302}
    assert not ecu_port_accepts(can.Message(arbitration_id=0x110, is_extended_id=True))
    assert ecu_port_accepts(can.Message(arbitration_id=0x111, is_extended_id=False, is_remote_frame=True))
    assert ecu_port_accepts(can.Message(arbitration_id=0x555, is_error_frame=True))


def test_wire_flags_round_trip() -> None:
    for flags in range(64):
        msg = message_from_wire(0x123, flags, b"\x01\x02")
        assert wire_flags(msg) == flags
