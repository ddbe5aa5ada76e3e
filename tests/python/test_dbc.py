"""The DBC contract: loads strictly, passes the contract checks, matches the calibration,
and the Python frame helpers encode/decode exactly as cantools does."""

from __future__ import annotations

import math
from pathlib import Path

import cantools
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frac import can_contract as cc
from frac.calibration import load_calibration

DBC_PATH = Path(__file__).resolve().parents[2] / "dbc" / "frac.dbc"
DBC_TEXT = DBC_PATH.read_text(encoding="utf-8")
EXPECTED_MESSAGES = {
    0x100: "ActuatorCmd", 0x110: "SensorFL", 0x111: "SensorFR", 0x112: "SensorRL", 0x113: "SensorRR",
    0x200: "TesterCmd", 0x300: "EcuStatus", 0x301: "EcuRhoHat", 0x302: "EcuRhoHatD",
    0x6F0: "XcpRequest", 0x6F1: "XcpResponse", 0x7F0: "TestClock",
}


@pytest.fixture(scope="module")
def db() -> cantools.database.can.Database:
    return cc.load_database(DBC_PATH)


def _broken(old: str, new: str) -> cantools.database.can.Database:
    assert old in DBC_TEXT, f"test fixture out of date: {old!r} not in the DBC"
    return cantools.database.load_string(DBC_TEXT.replace(old, new, 1), database_format="dbc", strict=False)


# ---------------------------------------------------------------- structure


def test_dbc_loads_in_strict_mode_with_the_twelve_messages(db):
    assert {m.frame_id: m.name for m in db.messages} == EXPECTED_MESSAGES
    assert {n.name for n in db.nodes} == {
        "SENSOR_FL", "SENSOR_FR", "SENSOR_RL", "SENSOR_RR", "ECU",
        "ACTUATOR_FL", "ACTUATOR_FR", "ACTUATOR_RL", "ACTUATOR_RR", "TESTER",
    }


def test_dbc_has_no_contract_violations(db):
    assert cc.contract_violations(db) == []


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (" SG_ Velocity : 48|16@1- (0.0001,0) [-2.5|2.5] \"m/s\" ECU\n\nBO_ 273",
         " SG_ Velocity : 40|16@1- (0.0001,0) [-2.5|2.5] \"m/s\" ECU\n\nBO_ 273", "Velocity overlaps DeflectionRate"),
        ('BA_ "GenMsgCycleTime" BO_ 768 10;', "", "EcuStatus: cyclic message without GenMsgCycleTime"),
        ('BA_ "GenMsgDelayTime" BO_ 512 10;', "", "TesterCmd: spontaneous message without GenMsgDelayTime"),
        ("Deflection : 16|16@1- (0.000005,0) [-0.16|0.16]", "Deflection : 16|16@1- (0.000005,0) [-0.2|0.16]",
         "SensorFL.Deflection: declared minimum needs raw -40000"),
        ("ForceFL : 12|13@1- (1,0) [-4000|4000]", "ForceFL : 12|13@1- (1,0) [-4000|4000.5]",
         "ActuatorCmd.ForceFL: declared maximum is not on the factor grid"),
        ("RhoHatFL : 12|13@1+ (0.005,0) [0|25]", "RhoHatFL : 12|13@1+ (0.005,0) [-1|25]",
         "EcuRhoHat.RhoHatFL: declared minimum needs raw -200"),
        (" SG_ Counter : 8|4@1+ (1,0) [0|15] \"\" TESTER\n SG_ Mode",
         " SG_ Counter : 14|2@1+ (1,0) [0|3] \"\" TESTER\n SG_ Mode", "EcuStatus.Counter: must be unsigned"),
        (" SG_ Crc : 0|8@1+ (1,0) [0|255] \"\" ECU\n SG_ Counter : 8|4@1+ (1,0) [0|15] \"\" ECU\n SG_ ModeRequest",
         " SG_ Counter : 8|4@1+ (1,0) [0|15] \"\" ECU\n SG_ ModeRequest", "TesterCmd: no Crc signal"),
        ("BO_ 770 EcuRhoHatD: 8 ECU", "BO_ 770 EcuRhoHatD: 20 ECU", "EcuRhoHatD: payload 20 bytes"),
        ("BA_ \"GenMsgSendType\" BO_ 769 0;", "BA_ \"GenMsgSendType\" BO_ 769 2;",
         "EcuRhoHat: GenMsgSendType must be Cyclic or Spontaneous"),
    ],
    ids=["overlap", "no-cycle-time", "no-min-gap", "range-beyond-bits", "off-grid", "unsigned-negative-min",
         "counter-moved", "crc-missing", "payload-20", "send-type"],
)
def test_contract_check_catches_a_broken_dbc(old, new, expected):
    problems = cc.contract_violations(_broken(old, new))
    assert any(expected in p for p in problems), problems


def test_cantools_strict_mode_also_rejects_overlap():
    bad = DBC_TEXT.replace(" SG_ Velocity : 48|16@1-", " SG_ Velocity : 40|16@1-", 1)
    with pytest.raises(cantools.database.errors.Error):
        cantools.database.load_string(bad, database_format="dbc", strict=True)


def test_every_message_has_crc_in_byte0_and_counter_in_byte1_low_nibble(db):
    for m in db.messages:
        if m.name in cc.XCP_MESSAGES:  # transport frames: XCP has its own checks (docs/xcp.md section 10)
            assert [s.name for s in m.signals] in (["XcpCommand"], ["XcpPid"]) and m.length == 64
            continue
        crc, counter = m.get_signal_by_name("Crc"), m.get_signal_by_name("Counter")
        assert (crc.start, crc.length, crc.byte_order, crc.is_signed) == (0, 8, "little_endian", False), m.name
        assert (counter.start, counter.length, counter.byte_order, counter.is_signed) == (
            8, 4, "little_endian", False), m.name
        assert m.length == (16 if m.name in ("TesterCmd", "EcuStatus") else 8), m.name
        assert m.is_fd and not m.is_extended_frame, m.name


def test_senders_and_receivers(db):
    for corner in cc.CORNERS:
        m = db.get_message_by_name(f"Sensor{corner}")
        assert m.senders == [f"SENSOR_{corner}"]
        assert all(s.receivers == ["ECU"] for s in m.signals)
    assert db.get_message_by_name("ActuatorCmd").senders == ["ECU"]
    assert db.get_message_by_name("TesterCmd").senders == ["TESTER"]
    for name in ("EcuStatus", "EcuRhoHat", "EcuRhoHatD"):
        assert db.get_message_by_name(name).senders == ["ECU"]


# ---------------------------------------------------------------- agreement with the calibration


def test_ranges_and_rates_match_the_calibration(db):
    cal = load_calibration()
    period_ms = 1000.0 / cal.timing.control_rate_hz
    for corner in cc.CORNERS:
        m = db.get_message_by_name(f"Sensor{corner}")
        assert m.cycle_time == period_ms
        for name, limit in (("Deflection", cal.sensors.deflection_range_m),
                            ("DeflectionRate", cal.sensors.deflection_rate_range_m_per_s),
                            ("Velocity", cal.sensors.velocity_range_m_per_s)):
            s = m.get_signal_by_name(name)
            assert (s.minimum, s.maximum) == (-limit, limit), name
    act = db.get_message_by_name("ActuatorCmd")
    assert act.cycle_time == period_ms
    for c in cc.CORNERS:
        s = act.get_signal_by_name(f"Force{c}")
        assert (s.minimum, s.maximum) == (-cal.actuator.force_limit_n, cal.actuator.force_limit_n)
        assert db.get_message_by_name("EcuRhoHat").get_signal_by_name(f"RhoHat{c}").maximum == cal.frac.rho_hat_max


def test_rho_hat_d_range_covers_b1_sigma_at_4_m_s_plus_rho_d2_max(db):
    cal = load_calibration()
    needed = cal.frac.B1 * 4.0 + cal.frac.psi**2 / (4.0 * cal.frac.gamma)  # 40.25 N
    for c in cc.CORNERS:
        assert db.get_message_by_name("EcuRhoHatD").get_signal_by_name(f"RhoHatD{c}").maximum >= needed


def test_resolutions_match_real_sensors_and_1_newton(db):
    s = db.get_message_by_name("SensorFL")
    assert s.get_signal_by_name("Deflection").scale <= 5e-6
    assert s.get_signal_by_name("DeflectionRate").scale <= 1e-4
    assert s.get_signal_by_name("Velocity").scale <= 1e-4
    assert db.get_message_by_name("ActuatorCmd").get_signal_by_name("ForceFL").scale <= 1.0


def test_mode_enum_matches_the_dbc_value_tables(db):
    status = db.get_message_by_name("EcuStatus").get_signal_by_name("Mode").choices
    request = db.get_message_by_name("TesterCmd").get_signal_by_name("ModeRequest").choices
    assert {int(k): str(v) for k, v in status.items()} == {m.value: m.name for m in cc.Mode}
    assert {int(k): str(v) for k, v in request.items()} == {
        **{m.value: m.name for m in cc.Mode}, cc.MODE_REQUEST_KEEP: "KEEP"}
    # the law's mode names (frac.controllers.frac_law.MODES) carry the same raw values
    from frac.controllers.frac_law import MODES

    assert {name: cc.Mode(value).name for name, value in MODES.items()} == {
        "passive": "PASSIVE", "constant-gains": "FRAC_CONSTANT_GAINS", "fuzzy": "FRAC_FUZZY"}


def test_status_value_tables_are_the_python_names(db):
    """The EcuStatus value tables (C: static-asserted against the ECU's enums) are the names frac.can_contract uses."""
    status = db.get_message_by_name("EcuStatus")
    tables = {"TesterVerdict": cc.TESTER_VERDICTS, "ModeReason": cc.MODE_REASONS,
              **{f"E2eStatus{c}": cc.E2E_STATUSES for c in cc.CORNERS},
              **{f"Degrade{c}": cc.DEGRADE_REASONS for c in cc.CORNERS}}
    for signal, names in tables.items():
        choices = status.get_signal_by_name(signal).choices
        assert [str(choices[i]) for i in range(len(choices))] == list(names), signal


def test_default_dbc_path_is_the_repository_file_and_env_override(monkeypatch, tmp_path):
    monkeypatch.delenv(cc.DBC_ENV_VAR, raising=False)
    assert cc.default_dbc_path().resolve() == DBC_PATH
    monkeypatch.setenv(cc.DBC_ENV_VAR, str(tmp_path / "missing.dbc"))
    with pytest.raises(cc.CanContractError, match="is not a file"):
        cc.default_dbc_path()


# ---------------------------------------------------------------- helpers vs cantools


@settings(max_examples=200, deadline=None)
@given(
    d=st.floats(-0.16, 0.16), r=st.floats(-2.5, 2.5), v=st.floats(-2.5, 2.5),
    counter=st.integers(0, 15), corner=st.sampled_from(cc.CORNERS),
)
def test_sensor_frame_matches_cantools_and_round_trips_within_half_lsb(d, r, v, counter, corner):
    frame = cc.encode_sensor_frame(corner, d, r, v, counter)
    message = cc.load_database(DBC_PATH).get_message_by_name(f"Sensor{corner}")
    expected = message.encode({"Crc": frame.data[0], "Counter": counter, "SensorFault": 0,
                               "Deflection": d, "DeflectionRate": r, "Velocity": v}, strict=True)
    assert frame.data == expected
    got = cc.decode_sensor_frame(frame.arbitration_id, frame.data)
    assert got.crc_ok and got.counter == counter and got.corner == corner and not got.fault
    assert abs(got.deflection_m - d) <= 2.5e-6 + 1e-12
    assert abs(got.deflection_rate_m_s - r) <= 0.5e-4 + 1e-12
    assert abs(got.velocity_m_s - v) <= 0.5e-4 + 1e-12
    assert frame.out_of_range == () and got.out_of_range == ()


@settings(max_examples=200, deadline=None)
@given(forces=st.lists(st.floats(-4000.0, 4000.0), min_size=4, max_size=4), counter=st.integers(0, 15))
def test_actuator_frame_matches_cantools_and_round_trips_within_half_newton(forces, counter):
    frame = cc.encode_actuator_frame(forces, counter)
    message = cc.load_database(DBC_PATH).get_message_by_name("ActuatorCmd")
    physical = {f"Force{c}": f for c, f in zip(cc.CORNERS, forces, strict=True)}
    assert frame.data == message.encode({"Crc": frame.data[0], "Counter": counter, **physical}, strict=True)
    got = cc.decode_actuator_frame(frame.data)
    assert got.crc_ok and got.counter == counter
    assert max(abs(a - b) for a, b in zip(got.forces_n, forces, strict=True)) <= 0.5


def test_half_lsb_ties_round_half_to_even_like_cantools():
    frame = cc.encode_actuator_frame([0.5, 1.5, 2.5, -2.5], 0)
    assert cc.decode_actuator_frame(frame.data).forces_n == (0.0, 2.0, 2.0, -2.0)


def test_out_of_range_is_reported_and_bits_saturate():
    frame = cc.encode_sensor_frame("RL", 0.161, -9.0, 2.5, 3)
    assert frame.out_of_range == ("Deflection", "DeflectionRate")
    assert frame.saturated == ("DeflectionRate",)
    got = cc.decode_sensor_frame(frame.arbitration_id, frame.data)
    assert got.deflection_m == pytest.approx(0.161, abs=2.5e-6)
    assert got.deflection_rate_m_s == pytest.approx(-3.2768)
    assert got.out_of_range == ("Deflection", "DeflectionRate")
    assert cc.decode_actuator_frame(cc.encode_actuator_frame([9e9, -9e9, 4000, 0], 0).data).forces_n == (
        4095.0, -4096.0, 4000.0, 0.0)


def test_wrong_id_or_corruption_fails_the_crc():
    aid, data = cc.encode_sensor_frame("FL", 0.01, 0.2, -0.3, 5)
    assert not cc.decode_sensor_frame(aid + 1, data).crc_ok  # SensorFR layout, wrong data ID
    corrupted = bytes([data[0], data[1], data[2] ^ 0x01, *data[3:]])
    assert not cc.decode_sensor_frame(aid, corrupted).crc_ok


def test_status_rho_and_tester_frames_round_trip():
    s = cc.decode_ecu_status(cc.encode_ecu_status(
        cc.Mode.FRAC_CONSTANT_GAINS, [True, False, True, False], [False, False, False, True], 2**32 - 1, 9).data)
    assert (s.mode, s.corner_fault, s.force_saturated, s.cycle_counter, s.counter, s.crc_ok) == (
        cc.Mode.FRAC_CONSTANT_GAINS, (True, False, True, False), (False, False, False, True), 2**32 - 1, 9, True)
    rho = cc.decode_rho_hat(cc.encode_rho_hat([0.0, 25.0, 12.3456, 1.0], 4).data)
    assert rho.values == pytest.approx((0.0, 25.0, 12.345, 1.0), abs=1e-9) and rho.crc_ok
    rho_d = cc.decode_rho_hat(cc.encode_rho_hat([40.25, 0.25, 0.0, 80.0], 4, d=True).data, d=True)
    assert rho_d.values == pytest.approx((40.25, 0.25, 0.0, 80.0), abs=1e-9) and rho_d.crc_ok
    t = cc.decode_tester_command(cc.encode_tester_command(None, True, 15, 0x1234567).data)
    assert (t.mode, t.reset_adaptation, t.counter, t.crc_ok, t.freshness) == (None, True, 15, True, 0x234567)
    t = cc.decode_tester_command(cc.encode_tester_command(cc.Mode.PASSIVE, False, 0, 1).data)
    assert (t.mode, t.reset_adaptation, len(t.tag)) == (cc.Mode.PASSIVE, False, 5)
    fields = {"masquerade": True, "mode_reason": "TESTER_CMD", "tester_verdict": "REPLAY",
              "e2e_status": ("VALID", "ERROR", "NOT_AVAILABLE", "REPEATED"),
              "degrade": ("NONE", "STUCK", "TIMEOUT", "TOO_FAST"), "ramp": (False, True, True, False),
              "freshness_latest": 0xFFFFFF, "tester_lockout": True, "key_missing": True}
    s = cc.decode_ecu_status(cc.encode_ecu_status(cc.Mode.PASSIVE, [False] * 4, [False] * 4, 7, 1, **fields).data)
    assert {k: getattr(s, k) for k in fields} == fields and s.crc_ok
    assert cc.decode_test_clock(cc.encode_test_clock(2**32 + 5, 3).data) == (5, True)


def test_encoded_frame_unpacks_and_converts_to_a_can_fd_message():
    frame = cc.encode_actuator_frame([1.0, 2.0, 3.0, 4.0], 1)
    aid, data = frame
    msg = frame.to_can_message()
    assert (aid, msg.arbitration_id, msg.is_fd, msg.bitrate_switch, msg.is_extended_id) == (0x100, 0x100, True,
                                                                                              True, False)
    assert bytes(msg.data) == data


def test_counter_helpers_wrap_at_16():
    assert [cc.counter_next(c) for c in (0, 14, 15)] == [1, 15, 0]
    assert cc.counter_delta(15, 0) == 1 and cc.counter_delta(3, 3) == 0 and cc.counter_delta(4, 3) == 15


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: cc.encode_sensor_frame("XX", 0, 0, 0, 0), "corner 'XX'"),
        (lambda: cc.encode_sensor_frame("FL", 0, 0, 0, 16), "alive counter 16"),
        (lambda: cc.encode_sensor_frame("FL", math.nan, 0, 0, 0), "not a finite number"),
        (lambda: cc.encode_actuator_frame([0, 0, 0], 0), "need 4 values"),
        (lambda: cc.encode_ecu_status(7, [0] * 4, [0] * 4, 0, 0), "is not a Mode"),
        (lambda: cc.encode_ecu_status(0, [0] * 4, [0] * 4, -1, 0), "cycle_counter"),
        (lambda: cc.decode_actuator_frame(bytes(7)), "payload is 7 bytes"),
        (lambda: cc.decode_sensor_frame(0x100, bytes(8)), "not a sensor frame"),
        (lambda: cc.decode_sensor_frame(0x7FF, bytes(8)), "not in the contract DBC"),
        (lambda: cc.encode_frame("TesterCmd", {"ModeRequest": 0}, 0), "missing signals ['Freshness', 'Mac', 'Reset"),
    ],
)
def test_bad_input_raises_one_line_value_error(call, message):
    with pytest.raises(ValueError, match=None) as info:
        call()
    assert isinstance(info.value, cc.CanContractError)
    assert message in str(info.value) and "\n" not in str(info.value)
